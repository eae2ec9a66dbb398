#!/usr/bin/env bash
# Accuracy of the start and the transient criterion (docs/SOLVER.md "Start and
# transient"): for each binary given (e.g. one built at an older commit, then the current one),
# the paper set (N = 3, sun eccentricity 10 µm) rigid and flexible ring at 6 speeds, with
# `solver.transient_decay` = 1e-3 (default), 1e-2 and 1e-9; then a table of steps, planned
# transient and the largest relative deviation of the dynamic factors (sun, ring), the sun-side
# load sharing and the largest per-planet sun RMS from the FIRST binary's 1e-9 run (the
# reference, where the start no longer matters), plus how far the binaries' own 1e-9 runs are
# apart (the floor: above ~4000 rpm the meshes lose contact and the window matters).
#
#   bash benches/transient_accuracy.sh /tmp/gearsweep-old target/release/gearsweep
#
# About 10 minutes per binary on one core; the binaries run at the same time (one core each).
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d /tmp/gearsweep-transient.XXXXXX)
trap 'rm -rf "$work"' EXIT
measure() { # binary, output file
  local bin=$1 out=$2; : > "$out"
  for ring in rigid modal; do for rpm in 100 600 1128 2000 4000 7000; do
    for D in 1e-3 1e-2 1e-9; do
      if "$bin" simulate sweeps/systems/paper-l-ring.toml --speed-rpm $rpm \
          --set ring.model="\"$ring\"" --set errors.sun.eccentricity_um=10 \
          --set solver.transient_decay=$D --json > "$out.json" 2>/dev/null; then
        python3 - "$out.json" "$ring" "$rpm" "$D" >> "$out" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
keys = ['rms_rel_acc_sun_mean_m_s2', 'rms_rel_acc_ring_mean_m_s2', 'dynamic_factor_sun',
        'dynamic_factor_ring', 'load_sharing_sun_max', 'rms_rel_acc_sun_max_m_s2']
print(*sys.argv[2:5], d['steps'], d['transient_duration_s'], *[repr(d[k]) for k in keys])
PY
      else
        echo "$ring $rpm $D FAIL" >> "$out"
      fi
    done
  done; done
}
i=0
for bin in "$@"; do
  measure "$bin" "$work/$i.txt" &
  i=$((i + 1))
done
wait
python3 - "$work" "$#" "$@" <<'PY'
import sys
work, n, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def load(f):
    d = {}
    for l in open(f):
        p = l.split()
        if 'FAIL' in l:
            print('failed:', l.strip()); continue
        d[(p[0], int(p[1]), p[2])] = [float(x) for x in p[3:]]
    return d
runs = [load(f'{work}/{i}.txt') for i in range(n)]
ref = runs[0]
# Deviation over the metrics the transient disturbs most: dynamic factors, load sharing, max RMS.
def dev(v, r):
    return max(abs(a - b) / abs(b) for a, b in zip(v[4:], r[4:]) if b != 0)
print('binaries:', *[f'[{i}] {b}' for i, b in enumerate(bins)])
head = ['ring', 'rpm', 'decay'] + sum([[f'steps[{i}]', f't_tr[{i}] s', f'dev[{i}]'] for i in range(n)], []) + ['floor']
print('| ' + ' | '.join(head) + ' |')
print('|' + '---|' * len(head))
for ring in ['rigid', 'modal']:
    for rpm in sorted({k[1] for k in ref}):
        r = ref.get((ring, rpm, '1e-9'))
        if not r:
            continue
        floor = max(dev(x[(ring, rpm, '1e-9')], r) for x in runs if (ring, rpm, '1e-9') in x)
        for D in ['1e-3', '1e-2']:
            row = [ring, str(rpm), D]
            for x in runs:
                v = x.get((ring, rpm, D))
                row += [str(int(v[0])), f'{v[1]:.3f}', f'{dev(v, r):.1e}'] if v else ['–'] * 3
            print('| ' + ' | '.join(row + [f'{floor:.1e}']) + ' |')
PY
