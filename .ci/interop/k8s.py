"""The manifest `gearsweep k8s` writes: parse it with PyYAML, validate every object strictly
(unknown or missing fields are errors) against the official schemas of three Kubernetes
versions (the `kubernetes-validate` package, which ships them), check the Indexed Job's
structure, then execute it as the Job controller would, without a cluster: the volume is a
folder, the input ConfigMap's items are written into another folder at their paths, each index
runs the container's command in the container's working directory with JOB_COMPLETION_INDEX
set, `parallelism` at a time, and one index twice at the same time (a duplicated pod). The
dataset must equal a local run and `gearsweep status` report complete.

usage: k8s.py GEARSWEEP_BINARY SWEEP_FILE(relative to the repo) LOCAL_DATASET WORK_DIR
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import kubernetes_validate
import yaml

sys.path.insert(0, str(Path(__file__).parent))
from compare import table  # noqa: E402


def fail(msg):
    print(f"k8s: FAIL: {msg}")
    sys.exit(1)


# The oldest version the manifest needs (backoffLimitPerIndex, maxFailedIndexes, FailIndex are
# beta and on by default from 1.29) and two later ones.
VERSIONS = ("1.29.0", "1.31.0", "1.33.0")


def validate(docs):
    for v in VERSIONS:
        for d in docs:
            try:
                kubernetes_validate.validate(d, v, strict=True)
            except kubernetes_validate.ValidationError as e:
                fail(f"{d['kind']} does not validate strictly against Kubernetes {v}: "
                     f"{'.'.join(map(str, e.path))}: {e.message}")
    print(f"k8s: {len(docs)} objects validate strictly against Kubernetes {', '.join(VERSIONS)}")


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
    validate(docs)
    kinds = [d["kind"] for d in docs]
    if kinds != ["ConfigMap", "Job"]:
        fail(f"objects {kinds}, expected the input ConfigMap and the Job")
    cmap, job = docs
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
        "runAsNonRoot": (pod["securityContext"]["runAsNonRoot"], True),
        "maxFailedIndexes": (spec["maxFailedIndexes"], shards),
        "imagePullPolicy": (pod["containers"][0]["imagePullPolicy"], "IfNotPresent"),
    }
    if not isinstance(spec.get("ttlSecondsAfterFinished"), int):
        fail("no ttlSecondsAfterFinished")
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
    claims = [n for n, v in vols.items() if "persistentVolumeClaim" in v]
    maps = [n for n, v in vols.items() if "configMap" in v]
    if len(claims) != 1 or len(maps) != 1 or set(mounts) != set(vols):
        fail(f"volumes {vols}, mounts {mounts}")
    vname, iname = claims[0], maps[0]
    mpath, ipath = mounts[vname], mounts[iname]
    if vols[vname]["persistentVolumeClaim"]["claimName"] != "gearsweep-data":
        fail(f"volume {vols}")
    if vols[iname]["configMap"]["name"] != cmap["metadata"]["name"]:
        fail(f"the pods mount ConfigMap {vols[iname]['configMap']['name']}, the manifest "
             f"holds {cmap['metadata']['name']}")
    if c["workingDir"] != mpath:
        fail(f"workingDir {c['workingDir']} is not the mount {mpath}")
    print(f"k8s: manifest parses: Indexed Job, {shards} completions, parallelism {parallel}, "
          f"volume {vname} at {mpath}, inputs {iname} at {ipath}")
    # Execute it. The volume starts empty: the pods read their inputs from the ConfigMap,
    # whose items the kubelet writes at their paths in the mounted folder.
    volume, inputs = work / "volume", work / "inputs"
    for d in (volume, inputs):
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir()
    for item in vols[iname]["configMap"]["items"]:
        f = inputs / item["path"]
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(cmap["data"][item["key"]])
    argv = [exe] + [str(inputs) + a[len(ipath):] if a.startswith(ipath + "/") else a
                    for a in cmd[1:]]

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
