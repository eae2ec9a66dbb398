"""The manifest `gearsweep k8s` writes: parse it with PyYAML, check the Indexed Job's structure,
then execute it as the Job controller would, without a cluster: the volume is a folder, each
index runs the container's command in the container's working directory with
JOB_COMPLETION_INDEX set, `parallelism` at a time, and one index twice at the same time (a
duplicated pod). The dataset must equal a local run and `gearsweep status` report complete.

usage: k8s.py GEARSWEEP_BINARY SWEEP_FILE(relative to the repo) LOCAL_DATASET WORK_DIR
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).parent))
from compare import table  # noqa: E402


def fail(msg):
    print(f"k8s: FAIL: {msg}")
    sys.exit(1)


def main():
    exe, sweep, local, work = sys.argv[1], sys.argv[2], sys.argv[3], Path(sys.argv[4])
    root = Path(__file__).resolve().parents[2]
    shards, parallel, cpu = 4, 2, 1
    work.mkdir(parents=True, exist_ok=True)
    manifest = work / "job.yaml"
    subprocess.run([exe, "k8s", sweep, "--out", "results/ci", "--shards", str(shards),
                    "--parallel", str(parallel), "--image", "registry.example/gearsweep:ci",
                    "--pvc", "gearsweep-data", "--cpu", str(cpu), "--memory", "512Mi",
                    "--manifest", str(manifest)], check=True, cwd=root, stdout=subprocess.DEVNULL)
    docs = list(yaml.safe_load_all(manifest.read_text()))
    if len(docs) != 1:
        fail(f"{len(docs)} YAML documents, expected one Job")
    job = docs[0]
    spec = job["spec"]
    pod = spec["template"]["spec"]
    expect = {
        "apiVersion": (job["apiVersion"], "batch/v1"),
        "kind": (job["kind"], "Job"),
        "completionMode": (spec["completionMode"], "Indexed"),
        "completions": (spec["completions"], shards),
        "parallelism": (spec["parallelism"], parallel),
        "restartPolicy": (pod["restartPolicy"], "Never"),
        "containers": (len(pod["containers"]), 1),
    }
    for k, (got, want) in expect.items():
        if got != want:
            fail(f"{k} = {got!r}, expected {want!r}")
    if not isinstance(spec.get("backoffLimitPerIndex"), int):
        fail("no backoffLimitPerIndex")
    rules = {r["action"]: r for r in spec["podFailurePolicy"]["rules"]}
    if rules["FailJob"]["onExitCodes"]["values"] != [2] or \
            rules["FailIndex"]["onExitCodes"]["values"] != [3]:
        fail(f"podFailurePolicy: {rules}")
    c = pod["containers"][0]
    cmd = c["command"]
    if cmd[:2] != ["gearsweep", "run"] or "--shards" not in cmd or \
            cmd[cmd.index("--shards") + 1] != str(shards) or \
            cmd[cmd.index("--threads") + 1] != str(cpu):
        fail(f"command {cmd}")
    if c["resources"]["limits"]["cpu"] != str(cpu):
        fail(f"resources {c['resources']}")
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    vols = {v["name"]: v for v in pod["volumes"]}
    (vname, mpath), = mounts.items()
    if vols[vname]["persistentVolumeClaim"]["claimName"] != "gearsweep-data":
        fail(f"volume {vols}")
    if c["workingDir"] != mpath:
        fail(f"workingDir {c['workingDir']} is not the mount {mpath}")
    print(f"k8s: manifest parses: Indexed Job, {shards} completions, parallelism {parallel}, "
          f"volume {vname} at {mpath}")
    # Execute it. The volume holds the repository's sweep and system files at their paths.
    volume = work / "volume"
    shutil.rmtree(volume, ignore_errors=True)
    volume.mkdir()
    shutil.copytree(root / "sweeps", volume / "sweeps")
    (volume / Path(sweep).parent).mkdir(parents=True, exist_ok=True)
    shutil.copy(root / sweep, volume / sweep)
    argv = [exe] + cmd[1:]

    def pod_proc(i):
        env = {"PATH": "/usr/bin:/bin", "JOB_COMPLETION_INDEX": str(i)}
        return subprocess.Popen(argv, cwd=volume, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, text=True)

    pending = list(range(shards))
    wave = 0
    while pending:
        now, pending = pending[:parallel], pending[parallel:]
        procs = [pod_proc(i) for i in now]
        if wave == 0:
            procs.append(pod_proc(now[-1]))  # a duplicated pod of one index
        for p in procs:
            _, err = p.communicate()
            if p.returncode != 0:
                fail(f"pod exited {p.returncode}: {err}")
        wave += 1
    out = volume / cmd[cmd.index("--out") + 1]
    st = json.loads(subprocess.run([exe, "status", str(out), "--shards", str(shards), "--json"],
                                   check=True, capture_output=True, text=True).stdout)
    if not st["complete"] or st["duplicate_rows"] != 0 or st["array"] != "":
        fail(f"status after the job: {st}")
    for name in ("runs", "spectra"):
        if table(str(out), name) != table(local, name):
            fail(f"{name}: the job's dataset differs from the local run")
    print("k8s: job executed (one index twice at once): status complete, dataset equals the "
          "local run")
    print("k8s: ok")


if __name__ == "__main__":
    main()
