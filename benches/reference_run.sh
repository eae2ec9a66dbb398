#!/usr/bin/env bash
# The reference run (paper set, N = 3, 1128 rpm, sun eccentricity 10 µm, default
# accuracy), rigid and flexible ring, for each binary given, three interleaved repetitions:
# prints steps, transient, CPU time (perf stat task-clock; needs Debian's linux-perf), µs per
# step, the run's own wall time and the headline metrics, then per binary and ring the minimum
# and median CPU time over the repetitions (REPS, default 3; the machine's speed drifts, so
# compare binaries from one invocation, and prefer the minimum).
#
#   bash benches/reference_run.sh /tmp/gearsweep-before target/release/gearsweep
#   REPS=10 bash benches/reference_run.sh /tmp/gearsweep-before target/release/gearsweep
set -euo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp /tmp/reference_run.XXXXXX)
trap 'rm -f "$log" /tmp/ps.$$ /tmp/js.$$' EXIT
for rep in $(seq "${REPS:-3}"); do
for b in "$@"; do for ring in rigid modal; do
  perf stat -e task-clock -x, -o /tmp/ps.$$ $b simulate sweeps/systems/paper-l-ring.toml --set ring.model="\"$ring\"" --set errors.sun.eccentricity_um=10 --json > /tmp/js.$$
  cpu=$(grep task-clock /tmp/ps.$$ | cut -d, -f1)
  python3 -c "
import json; d=json.load(open('/tmp/js.$$')); s=d['steps']; print('$b', '$ring', s, round(d['transient_duration_s'],4), 'cpu_ms', round($cpu,1), 'us/step', round($cpu*1e3/s,2), 'wall_ms', round(d['wall_time_s']*1e3,1), *[round(d[k],6) for k in ['rms_rel_acc_sun_mean_m_s2','rms_rel_acc_ring_mean_m_s2','dynamic_factor_sun','dynamic_factor_ring','load_sharing_sun_max']], d.get('rim_disp_rms_m'), d.get('rim_fluct_p2p_m'))" | tee -a "$log"
done; done; done
python3 - "$log" <<'PY'
import collections, statistics, sys
cpu = collections.defaultdict(list)
for line in open(sys.argv[1]):
    f = line.split()
    cpu[(f[0], f[1], f[2])].append(float(f[5]))
for (b, ring, steps), xs in cpu.items():
    print(f"summary {b} {ring}: {steps} steps, CPU min {min(xs):.1f} ms, median "
          f"{statistics.median(xs):.1f} ms over {len(xs)} runs, "
          f"{min(xs) * 1e3 / int(steps):.2f} us/step at the minimum")
PY
