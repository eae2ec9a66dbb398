"""Every documented snippet runs: the fenced `sh`, `python` and `sql` blocks of README.md and
docs/SWEEPS.md, executed against a real dataset.

The snippets name the documented sweeps and their datasets (`sweeps/quick.toml` into
`results/quick` or `out/quick`, `sweeps/paper-fig12.toml` into `out/paper-fig12` or
`/shared/fig12`). Here they run in a scratch folder where each of those dataset paths is a copy
of DATASET_DIR (the CI sweep `tests/data/ci-snippets.toml`, which has the same axis columns),
and the two sweep files stand for that CI sweep, so a `run` into a dataset folder resumes it
instead of computing the full sweep. `gearsweep` is the binary under test, `cargo run
--release --` the same binary. `sweeps/` and `tests/` are the repository's; `docs/` is a scratch
folder (so `validate -o docs/VALIDATION.md` writes there). Shell blocks run under
`bash -euo pipefail`, Python blocks with this interpreter, SQL blocks statement by statement in
DuckDB. Only the README's test command (`cargo test --release`, which CI runs itself) is not
executed.

usage: snippets.py GEARSWEEP_BINARY DATASET_DIR WORK_DIR
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

DOCS = ["README.md", "docs/SWEEPS.md"]
DATASETS = ["results/quick", "out/quick", "out/paper-fig12", "shared/fig12"]
REWRITES = [
    ("cargo run --release -- ", "gearsweep "),
    ("sweeps/quick.toml", "tests/data/ci-snippets.toml"),
    ("sweeps/paper-fig12.toml", "tests/data/ci-snippets.toml"),
    ("/shared/fig12", "shared/fig12"),
]
NOT_RUN = {"cargo test --release --locked"}


def blocks(root):
    """(label, language, text) of every fenced block of DOCS in a language we run."""
    for doc in DOCS:
        text = (root / doc).read_text()
        for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
            lang = m.group(1)
            if lang not in ("sh", "python", "sql"):
                continue
            line = text[: m.start()].count("\n") + 1
            yield f"{doc}:{line}", lang, m.group(2)


def run_block(lang, body, work, env):
    for a, b in REWRITES:
        body = body.replace(a, b)
    if lang == "sh":
        cmd = ["bash", "-euo", "pipefail", "-c", body]
    elif lang == "python":
        cmd = [sys.executable, "-c", body]
    else:
        stmts = [s.strip() for s in body.split(";") if s.strip()]
        prog = "import duckdb\n" + "".join(f"print(duckdb.sql({s!r}).fetchall()[:3])\n" for s in stmts)
        cmd = [sys.executable, "-c", prog]
    return subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=1800)


def main():
    exe, dataset, work = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve(), Path(sys.argv[3])
    root = Path(__file__).resolve().parents[2]
    if work.exists():
        shutil.rmtree(work)
    (work / "bin").mkdir(parents=True)
    (work / "docs" / "img").mkdir(parents=True)
    for d in ("sweeps", "tests"):
        (work / d).symlink_to(root / d)
    (work / "bin" / "gearsweep").symlink_to(exe)
    for d in DATASETS:
        (work / d).parent.mkdir(parents=True, exist_ok=True)
        shutil.copytree(dataset, work / d, symlinks=True)
    env = dict(os.environ, PATH=f"{work / 'bin'}{os.pathsep}{os.environ['PATH']}")
    passed = failed = 0
    for label, lang, body in blocks(root):
        if body.strip() in NOT_RUN:
            print(f"snippets: {label} {lang}: not run (CI runs it as its own step)")
            continue
        r = run_block(lang, body, work, env)
        if r.returncode == 0:
            passed += 1
            print(f"snippets: {label} {lang}: ok")
        else:
            failed += 1
            print(f"snippets: {label} {lang}: FAIL (exit {r.returncode})\n{body}\n"
                  f"--- stdout\n{r.stdout[-3000:]}\n--- stderr\n{r.stderr[-3000:]}")
    print(f"snippets: {passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


if __name__ == "__main__":
    main()
