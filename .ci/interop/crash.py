"""Crash safety as readers see it: SIGKILL `gearsweep run` at 5 random moments; after each kill
pyarrow, pandas, polars and DuckDB read DIR/runs and DIR/spectra by plain globbing, agree on
the rows, see no file but committed parts in the table folders, no run twice, and only values
equal to an uninterrupted `--threads 1` run; then a rerun completes the dataset, which holds
every planned run exactly once with the reference values.

usage: crash.py GEARSWEEP_BINARY SWEEP_FILE WORK_DIR [SEED]
"""
import glob
import json
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import duckdb
import pandas as pd
import polars as pl
import pyarrow.dataset as ds

PART = re.compile(r"^part-s\d{5}-b\d{9}-g\d{12}-\d{12}\.parquet$")
KILLS = 5


def fail(msg):
    print(f"crash: FAIL: {msg}")
    sys.exit(1)


def rows(d, table):
    """pyarrow rows of a table without the columns that differ between executions, by key."""
    t = ds.dataset(str(Path(d) / table), format="parquet").to_table()
    t = t.drop_columns([c for c in ("shard", "wall_time_s", "finished_at") if c in t.schema.names])
    out = {}
    for r in t.to_pylist():
        k = (r["grid_index"],) if table == "runs" else (r["grid_index"], r["channel"], r["planet"])
        if k in out:
            fail(f"{table}: row {k} appears twice")
        out[k] = r
    return out


def check_readers(d, ref, exe):
    """All four readers on the folder as it is now."""
    for table in ("runs", "spectra"):
        folder = Path(d) / table
        for f in folder.iterdir():
            if not PART.match(f.name):
                fail(f"{table}/ holds `{f.name}`, which is not a committed part")
        pattern = str(folder / "*.parquet")
        if not glob.glob(pattern):
            fail(f"{table}: no part yet (the kill moments are taken after the first commit)")
        n_arrow = ds.dataset(str(folder), format="parquet").count_rows()
        n_pandas = len(pd.read_parquet(folder))
        n_polars = pl.scan_parquet(pattern).select(pl.len()).collect().item()
        n_duck = duckdb.sql(f"SELECT count(*) FROM read_parquet('{pattern}')").fetchall()[0][0]
        counts = {"pyarrow": n_arrow, "pandas": n_pandas, "polars": n_polars, "duckdb": n_duck}
        if len(set(counts.values())) != 1:
            fail(f"{table}: readers disagree: {counts}")
        got = rows(d, table)
        for k, r in got.items():
            if r != ref[table][k]:
                fail(f"{table}: row {k} differs from the uninterrupted run")
        if table == "runs":
            dup = duckdb.sql(f"SELECT count(*) - count(DISTINCT grid_index) FROM "
                             f"read_parquet('{pattern}')").fetchall()[0][0]
            if dup:
                fail(f"runs: DuckDB sees {dup} duplicate grid indices")
            st = json.loads(subprocess.run([exe, "status", d, "--json"], check=True,
                                           capture_output=True, text=True).stdout)
            if st["done"] != len(got):
                fail(f"runs: readers see {len(got)} runs, `gearsweep status` {st['done']}")
            n_runs = len(got)
    return n_runs


def main():
    exe, sweep, work = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else int(time.time())
    rng = random.Random(seed)
    print(f"crash: seed {seed} (rerun with it to repeat the kill moments)")
    work.mkdir(parents=True, exist_ok=True)
    ref_dir, d = str(work / "ref"), str(work / "crash")
    shutil.rmtree(ref_dir, ignore_errors=True)
    shutil.rmtree(d, ignore_errors=True)
    t0 = time.monotonic()
    subprocess.run([exe, "run", sweep, "--out", ref_dir, "--threads", "1", "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    t_ref = time.monotonic() - t0
    ref = {t: rows(ref_dir, t) for t in ("runs", "spectra")}
    total = len(ref["runs"])
    print(f"crash: reference: {total} runs, {len(ref['spectra'])} spectra rows, {t_ref:.2f} s")
    kills, restarts = 0, 0
    while kills < KILLS:
        p = subprocess.Popen([exe, "run", sweep, "--out", d, "--threads", "2", "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        # A random moment after the first committed part (before it the folder holds no part
        # for a glob to match).
        while p.poll() is None and not glob.glob(f"{d}/runs/*.parquet"):
            time.sleep(0.002)
        st = json.loads(subprocess.run([exe, "status", d, "--json"], check=True,
                                       capture_output=True, text=True).stdout) \
            if Path(d, "sweep.json").exists() else {"done": 0}
        left = max(0.0, 1 - st["done"] / total)
        time.sleep(rng.uniform(0.05, 0.9) * left * t_ref / 2)
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()
            kills += 1
            n = check_readers(d, ref, exe)
            print(f"crash: kill {kills}: {n}/{total} runs committed; all four readers ok")
        else:
            if p.returncode != 0:
                fail(f"`gearsweep run` exited {p.returncode}")
            check_readers(d, ref, exe)
            # It finished before the kill: start again from nothing to get the remaining kills.
            restarts += 1
            if restarts > 10:
                fail("the sweep finishes before it can be killed; use a bigger one")
            print(f"crash: the run finished before kill {kills + 1}; starting a fresh folder")
            shutil.rmtree(d)
    subprocess.run([exe, "run", sweep, "--out", d, "--threads", "2", "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    n = check_readers(d, ref, exe)
    got = {t: rows(d, t) for t in ("runs", "spectra")}
    if sorted(k[0] for k in got["runs"]) != list(range(total)):
        fail("the final dataset does not hold every planned run exactly once")
    if got != ref:
        fail("the final dataset differs from the uninterrupted --threads 1 run")
    print(f"crash: ok: {KILLS} kills, final dataset {n} runs exactly once, equal to the "
          "uninterrupted run in every value (shard, wall_time_s and finished_at aside)")


if __name__ == "__main__":
    main()
