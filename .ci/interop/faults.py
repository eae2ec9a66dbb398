"""Faults as the readers see them: for each case of docs/SWEEPS.md §8 (a deleted, truncated and
bit-flipped part of each table, stray files, parts holding the same runs, layouts that would
duplicate runs, disk full), damage a copy of a complete dataset, apply the documented recovery,
then check that pyarrow, pandas, polars and DuckDB each read every planned run exactly once,
with the values of an uninterrupted `--threads 1` run (shard, wall_time_s and finished_at aside).

usage: faults.py GEARSWEEP_BINARY SWEEP_FILE WORK_DIR
"""
import re
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import duckdb
import pandas as pd
import polars as pl
import pyarrow.dataset as ds

TABLES = ("runs", "spectra", "timeseries")


def fail(msg):
    print(f"faults: FAIL: {msg}")
    sys.exit(1)


def gs(exe, *args, ok=True, **kw):
    p = subprocess.run([exe, *args], capture_output=True, text=True, **kw)
    if ok and p.returncode != 0:
        fail(f"gearsweep {' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return p


def key(table, r):
    return (r["grid_index"],) if table == "runs" else (r["grid_index"], r["channel"], r["planet"])


def rows(folder, table):
    t = ds.dataset(str(folder), format="parquet").to_table()
    t = t.drop_columns([c for c in ("shard", "wall_time_s", "finished_at") if c in t.schema.names])
    out = {}
    for r in t.to_pylist():
        k = key(table, r)
        if k in out:
            fail(f"{folder}: row {k} appears twice")
        out[k] = r
    return out


def check(d, ref, case):
    """All four readers on every table of dataset `d`."""
    for table in TABLES:
        folder = Path(d) / table
        pattern = str(folder / "*.parquet")
        counts = {
            "pyarrow": ds.dataset(str(folder), format="parquet").count_rows(),
            "pandas": len(pd.read_parquet(folder)),
            "polars": pl.scan_parquet(pattern).select(pl.len()).collect().item(),
            "duckdb": duckdb.sql(f"SELECT count(*) FROM read_parquet('{pattern}')").fetchall()[0][0],
        }
        want = len(ref[table])
        if set(counts.values()) != {want}:
            fail(f"{case}: {table}: readers see {counts}, the reference {want} rows")
        distinct = duckdb.sql(
            f"SELECT count(*) FROM (SELECT DISTINCT grid_index"
            f"{'' if table == 'runs' else ', channel, planet'} FROM read_parquet('{pattern}'))"
        ).fetchall()[0][0]
        if distinct != want:
            fail(f"{case}: {table}: DuckDB sees {want - distinct} rows twice")
        if rows(folder, table) != ref[table]:
            fail(f"{case}: {table}: values differ from the uninterrupted run")


def parts(d, table):
    return sorted((Path(d) / table).glob("part-*.parquet"))


def truncate(p):
    b = p.read_bytes()
    p.write_bytes(b[: len(b) - 100])


def flip(p):
    b = bytearray(p.read_bytes())
    b[len(b) // 3] ^= 0x10
    p.write_bytes(bytes(b))


def damage_cases():
    """(name, damage(d), recovery) for the per-table cases."""
    out = []
    for i, table in enumerate(TABLES):
        out.append((f"{table} part deleted", lambda d, t=table, i=i: parts(d, t)[i].unlink(), "run"))
        out.append((f"{table} part truncated", lambda d, t=table, i=i: truncate(parts(d, t)[i]), "run"))
        out.append((f"{table} bit flipped", lambda d, t=table, i=i: flip(parts(d, t)[i + 1]), "run"))
        out.append((f"{table} bit flipped, compact", lambda d, t=table, i=i: flip(parts(d, t)[i]),
                    "compact+run"))

    def stray(d):
        r = parts(d, "runs")
        (Path(d) / "runs" / "notes.txt").write_text("notes\n")
        shutil.copy(r[0], Path(d) / "runs" / ".copy.parquet")
        shutil.copy(r[1], Path(d) / "runs" / "backup-2026.parquet")
        shutil.copy(parts(d, "spectra")[0], Path(d) / "spectra" / "part-s0-b0-g0-1.parquet")
    out.append(("stray files", stray, "compact"))
    return out


def recover(exe, sweep, d, how):
    for step in how.split("+"):
        if step == "run":
            gs(exe, "run", sweep, "--out", d, "--quiet")
        else:
            gs(exe, "compact", d)


def with_timeseries(sweep, work):
    """The sweep file with the time-series table on, its system path made absolute."""
    text = Path(sweep).read_text()
    base = Path(sweep).resolve().parent
    text = re.sub(r'^system = "([^"]+)"', lambda m: f'system = "{(base / m.group(1)).resolve()}"',
                  text, count=1, flags=re.M)
    text = text.replace("[output]", "[output]\ntimeseries = true\ntimeseries_decimation = 16", 1)
    p = Path(work) / "faults.toml"
    p.write_text(text)
    return str(p), text


def layout_cases(exe, sweep, text, work, ref):
    # Parts holding the same runs (another batch size's parts copied in, with their records):
    # status counts the duplicates, compact keeps one row per run.
    batch = int(re.search(r"batch_size = (\d+)", text).group(1))
    other = Path(work) / "other.toml"
    other.write_text(text.replace(f"batch_size = {batch}", f"batch_size = {2 * batch}"))
    a, b = str(Path(work) / "overlap"), str(Path(work) / "overlap-b")
    gs(exe, "run", sweep, "--out", a, "--quiet")
    gs(exe, "run", str(other), "--out", b, "--quiet")
    for t in (*TABLES, ".checksums"):
        shutil.copytree(Path(b) / t, Path(a) / t, dirs_exist_ok=True)
    if '"duplicate_rows": 0' in gs(exe, "status", a, "--json").stdout:
        fail("overlap: status reports no duplicate rows")
    gs(exe, "compact", a, "--target-rows", "5")
    check(a, ref, "overlapping parts, compact")
    print("faults: ok: parts holding the same runs, then compact")
    # Another batch size or shard split into an existing dataset: exit 2, nothing written.
    p = gs(exe, "run", str(other), "--out", a, "--quiet", ok=False)
    if p.returncode != 2 or "batch_size" not in p.stderr:
        fail(f"another batch size: exit {p.returncode}: {p.stderr}")
    s = str(Path(work) / "split")
    gs(exe, "run", sweep, "--out", s, "--shard", "0/2", "--quiet")
    p = gs(exe, "run", sweep, "--out", s, "--shard", "1/3", "--quiet", ok=False)
    if p.returncode != 2 or "--shard I/2" not in p.stderr:
        fail(f"overlapping shard split: exit {p.returncode}: {p.stderr}")
    gs(exe, "run", sweep, "--out", s, "--shard", "1/2", "--quiet")
    check(s, ref, "shard split refused, then completed")
    print("faults: ok: another batch size and an overlapping shard split refused (exit 2)")


def disk_full(exe, sweep, work, ref):
    d = str(Path(work) / "full")
    largest = max(p.stat().st_size for t in TABLES for p in parts(Path(work) / "ref", t))

    def limit():
        # Per file: just below the largest part, so its write fails.
        resource.setrlimit(resource.RLIMIT_FSIZE, (largest - 1, largest - 1))
    p = subprocess.run([exe, "run", sweep, "--out", d, "--threads", "1", "--quiet"],
                       preexec_fn=limit, capture_output=True)
    if p.returncode == 0:
        fail("disk full: the size limit did not stop the run")
    gs(exe, "run", sweep, "--out", d, "--quiet")
    check(d, ref, "disk full, then rerun")
    print("faults: ok: disk full (file-size limit), then rerun")


def main():
    exe, sweep, work = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    sweep, text = with_timeseries(sweep, work)
    ref_dir = str(work / "ref")
    gs(exe, "run", sweep, "--out", ref_dir, "--threads", "1", "--quiet")
    ref = {t: rows(Path(ref_dir) / t, t) for t in TABLES}
    print(f"faults: reference: {len(ref['runs'])} runs, {len(ref['spectra'])} spectra rows, "
          f"{len(ref['timeseries'])} time-series rows")
    for name, damage, how in damage_cases():
        d = work / re.sub(r"\W+", "-", name)
        shutil.copytree(ref_dir, d)
        damage(d)
        recover(exe, sweep, str(d), how)
        check(str(d), ref, name)
        print(f"faults: ok: {name}, recovered by {how}")
    layout_cases(exe, sweep, text, work, ref)
    disk_full(exe, sweep, work, ref)
    print("faults: ok: every case recovered; all four readers see every run once, as the "
          "uninterrupted run")


if __name__ == "__main__":
    main()
