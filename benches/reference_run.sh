#!/usr/bin/env bash
# The reference run of issue 7 (paper set, N = 3, 1128 rpm, sun eccentricity 10 µm, default
# accuracy), rigid and flexible ring, for each binary given, three interleaved repetitions:
# prints steps, transient, CPU time (perf stat task-clock; needs Debian's linux-perf), µs per
# step, the run's own wall time and the headline metrics. Compare binaries from one invocation.
#
#   bash benches/reference_run.sh /tmp/gearsweep-before target/release/gearsweep
set -euo pipefail
cd "$(dirname "$0")/.."
for rep in 1 2 3; do
for b in "$@"; do for ring in rigid modal; do
  perf stat -e task-clock -x, -o /tmp/ps.$$ $b simulate sweeps/systems/paper-l-ring.toml --set ring.model="\"$ring\"" --set errors.sun.eccentricity_um=10 --json > /tmp/js.$$
  cpu=$(grep task-clock /tmp/ps.$$ | cut -d, -f1)
  python3 -c "
import json; d=json.load(open('/tmp/js.$$')); s=d['steps']; print('$b', '$ring', s, round(d['transient_duration'],4), 'cpu_ms', round($cpu,1), 'us/step', round($cpu*1e3/s,2), 'wall_ms', round(d['wall_time']*1e3,1), *[round(d[k],6) for k in ['rms_rel_acc_sun_mean','rms_rel_acc_ring_mean','dynamic_factor_sun','dynamic_factor_ring','load_sharing_sun_max']], d.get('rim_disp_rms'), d.get('rim_fluct_p2p'))"
done; done; done
