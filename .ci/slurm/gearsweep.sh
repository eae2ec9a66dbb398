#!/usr/bin/env bash
# The real-Slurm test on the one-node cluster of up.sh:
# 1. the script written by `gearsweep slurm` as an array of 4 shards throttled to 2, into a
#    folder whose path holds a space, `#`, a quote and `%` (each must reach sbatch and the shell
#    as data), with --mem, a prelude and a pass-through option: `gearsweep status` reports the
#    dataset complete and it equals a local run;
# 2. one shard's parts deleted: `gearsweep slurm --missing --submit` resubmits exactly that
#    shard in one step, and the dataset is whole again;
# 3. the time limit: one task with a 1-minute limit and the warning 20 s before it, on a sweep
#    of about 70 s: the warning stops the run, which commits its finished runs, and the task
#    requeues itself until the shard completes; the dataset equals a local run.
# usage: gearsweep.sh GEARSWEEP_BINARY PYTHON   (the cluster must be up: source env.sh first)
set -euo pipefail
exe=$(realpath "$1")
py=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
sweep="$root/tests/data/ci-small.toml"
slow="$root/tests/data/ci-timelimit.toml"
work=$(mktemp -d /tmp/gearsweep-slurm-test.XXXXXX)
: "${SLURM_JOB_TIMEOUT:=900}"

wait_job() {
  local id=$1 t0=$SECONDS
  while [ -n "$(squeue -h -j "$id" 2>/dev/null)" ]; do
    if (( SECONDS - t0 > SLURM_JOB_TIMEOUT )); then
      echo "slurm test: job $id still queued after ${SLURM_JOB_TIMEOUT}s"; squeue; exit 1
    fi
    sleep 1
  done
}

check_complete() { # check_complete DIR SHARDS
  local st
  st=$("$exe" status "$1" --shards "$2" --json)
  "$py" - "$st" <<'PY'
import json, sys
s = json.loads(sys.argv[1])
assert s["complete"] and s["failed"] == 0 and s["duplicate_rows"] == 0, s
print(f"slurm test: status complete, {s['done']} runs")
PY
}

part=${GEARSWEEP_SLURM_PARTITION:-debug}
cluster="$work/cluster #1 it's 100%"
fail() { echo "slurm test: FAIL: $*"; squeue; cat "$2"/.logs/slurm-*.out 2>/dev/null | tail -40; exit 1; }

echo "slurm test: local reference runs"
"$exe" run "$sweep" --out "$work/local" --threads 2 --quiet
# The time-limit sweep's reference runs on the node's other core while the cluster works.
"$exe" run "$slow" --out "$work/slow-local" --threads 1 --quiet &
slow_ref=$!

echo "slurm test: array of 4 shards throttled to 2, into '$cluster'"
script=$("$exe" slurm "$sweep" --out "$cluster" --shards 4 --parallel 2 --partition "$part" \
  --mem 500M --sbatch=--comment="gearsweep ci # test" --prelude 'export GEARSWEEP_CI_PRELUDE=ran')
job=$(sbatch --parsable "$script")
wait_job "$job"
check_complete "$cluster" 4
"$py" "$root/.ci/interop/compare.py" "$work/local" "$cluster"
[ "$(ls "$cluster"/.logs/slurm-*.out | wc -l)" -ge 4 ] || fail "not one log per task" "$cluster"
grep -q "gearsweep: task .* shard .* of 4" "$cluster"/.logs/slurm-*.out || fail "no task lines in the logs" "$cluster"
# Captured first: `scontrol | grep -q` under pipefail fails when grep exits before scontrol has
# written every array task's line (SIGPIPE, exit 141), whatever the match.
info=$(scontrol -o show job "$job")
grep -q "Comment=gearsweep ci # test" <<<"$info" || fail "the --sbatch comment did not reach Slurm whole" "$cluster"

echo "slurm test: delete shard 2's parts, resubmit what is missing in one step"
rm -f "$cluster"/runs/part-s00002-* "$cluster"/spectra/part-s00002-*
job=$("$exe" slurm "$sweep" --out "$cluster" --shards 4 --parallel 2 --partition "$part" --missing --submit)
info=$(scontrol -o show job "$job")
grep -Eq "ArrayTaskId=2(%[0-9]+)? " <<<"$info" || fail "--missing did not submit shard 2 alone: $info" "$cluster"
wait_job "$job"
check_complete "$cluster" 4
"$py" "$root/.ci/interop/compare.py" "$work/local" "$cluster"
[ -z "$("$exe" slurm "$sweep" --out "$cluster" --shards 4 --missing --submit)" ] || fail "--missing submitted a complete dataset" "$cluster"

echo "slurm test: time limit 1 min, warning 20 s before it, on about 70 s of runs"
t0=$SECONDS
job=$("$exe" slurm "$slow" --out "$work/slow" --shards 1 --partition "$part" --time 1 --signal USR1@20 --submit)
wait_job "$job"
info=$(scontrol -o show job "$job")
restarts=$(grep -o 'Restarts=[0-9]*' <<<"$info" | cut -d= -f2)
echo "slurm test: the task completed after $restarts requeues in $((SECONDS - t0)) s"
grep -q "JobState=COMPLETED" <<<"$info" || fail "job state: $info" "$work/slow"
[ "${restarts:-0}" -ge 1 ] || fail "the task was never requeued: $info" "$work/slow"
grep -q "interrupted by SIGUSR1" "$work/slow"/.logs/slurm-*.out || fail "no interruption in the log" "$work/slow"
grep -q "requeueing" "$work/slow"/.logs/slurm-*.out || fail "no requeue in the log" "$work/slow"
wait "$slow_ref"
check_complete "$work/slow" 1
"$py" "$root/.ci/interop/compare.py" "$work/slow-local" "$work/slow"
echo "slurm test: ok"
rm -rf "$work"
