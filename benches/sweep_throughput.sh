#!/usr/bin/env bash
# Sweep throughput of the real binary (issue 7): runs/s on 1 and 2 threads and the 2-thread
# speed-up, on a speed subset of sweeps/paper-fig12.toml (same axes: ring rigid/modal,
# N = 3, 4, 5, sun speed 100–7000 rpm), then optionally the whole 4 146-run sweep.
#
#   bash benches/sweep_throughput.sh            # subset, 1 and 2 threads
#   bash benches/sweep_throughput.sh --quick    # smaller subset (CI)
#   bash benches/sweep_throughput.sh --full     # subset, then all of paper-fig12.toml on 2 threads
#   bash benches/sweep_throughput.sh --compare OLD_BINARY
#                                               # subset on 1 thread, OLD and this build interleaved
#
# Needs `cargo build --release` first. The machine is shared: compare the two thread counts
# from one invocation only. Figures go to docs/PERFORMANCE.md.
set -euo pipefail
cd "$(dirname "$0")/.."
exe="$PWD/target/release/gearsweep"
[ -x "$exe" ] || { echo "build first: cargo build --release" >&2; exit 1; }
step=230
full=0
old=""
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) step=1150 ;;
    --full) full=1 ;;
    --compare) old="$2"; shift; [ -x "$old" ] || { echo "--compare needs a binary" >&2; exit 2; } ;;
    --bench) ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
work=$(mktemp -d /tmp/gearsweep-throughput.XXXXXX)
trap 'rm -rf "$work"' EXIT
cat > "$work/subset.toml" <<TOML
name = "fig12-subset"
system = "$PWD/sweeps/systems/paper-l-ring.toml"
[set]
"planets.enforce_assembly" = false
[axes]
"ring.model" = ["rigid", "modal"]
"planets.count" = [3, 4, 5]
"operating.sun_speed_rpm" = { from = 100, to = 7000, step = $step }
[output]
batch_size = 64
TOML
now() { date +%s.%N; }
if [ -n "$old" ]; then
  for rep in 1 2; do for b in "$old" "$exe"; do
    t0=$(now)
    "$b" run "$work/subset.toml" --out "$work/cmp-$rep-$(basename "$b")-$RANDOM" --threads 1 --quiet
    t1=$(now)
    printf '%s  subset on 1 thread: %.2f s\n' "$b" "$(echo "$t1 - $t0" | bc -l)"
  done; done
  exit 0
fi
declare -A secs
for threads in 1 2; do
  t0=$(now)
  "$exe" run "$work/subset.toml" --out "$work/out$threads" --threads "$threads" --quiet
  t1=$(now)
  secs[$threads]=$(echo "$t1 - $t0" | bc -l)
done
n=$(( 2 * 3 * ( (7000 - 100) / step + 1 ) ))
printf 'subset: %d runs (speed step %d rpm)\n' "$n" "$step"
for threads in 1 2; do
  printf '  %d thread(s): %8.2f s  %8.2f runs/s\n' "$threads" "${secs[$threads]}" \
    "$(echo "$n / ${secs[$threads]}" | bc -l)"
done
printf '  2-thread speed-up: %.2fx\n' "$(echo "${secs[1]} / ${secs[2]}" | bc -l)"
if [ "$full" = 1 ]; then
  t0=$(now)
  "$exe" run sweeps/paper-fig12.toml --out "$work/fig12" --threads 2 --quiet
  t1=$(now)
  s=$(echo "$t1 - $t0" | bc -l)
  printf 'paper-fig12.toml: 4146 runs on 2 threads: %.1f s  %.2f runs/s\n' "$s" "$(echo "4146 / $s" | bc -l)"
fi
