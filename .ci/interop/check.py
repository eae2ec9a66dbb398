"""Interop check: pyarrow, pandas, polars and DuckDB read a gearsweep dataset as a dataset with
plain globbing, find the documented columns and types (schemas/{runs,spectra}.v2.json), agree with each
other, and agree with the engine's own report (`gearsweep status --json` for the counts,
`gearsweep simulate --json` for the metric values of a run).

usage: check.py DATASET_DIR GEARSWEEP_BINARY SYSTEM_FILE SET...   (SET: the sweep's [set] pairs)
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import duckdb
import pandas as pd
import polars as pl
import pyarrow.dataset as ds

ARROW = {"float64": "double", "int64": "int64", "string": "string", "bool": "bool",
         "list<float64>": "list<element: double>", "timestamp[us, UTC]": "timestamp[us, tz=UTC]"}


def fail(msg):
    print(f"interop: FAIL: {msg}")
    sys.exit(1)


def main():
    out, exe, system, sets = Path(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4:]
    root = Path(__file__).resolve().parents[2]
    status = json.loads(subprocess.run([exe, "status", str(out), "--json"], check=True,
                                       capture_output=True, text=True).stdout)
    done = status["done"]
    for table in ("runs", "spectra"):
        glob = str(out / table / "*.parquet")
        schema = json.loads((root / "schemas" / f"{table}.v2.json").read_text())
        # Every list of column objects in the schema file (`head`, `status`, `metrics`, ...).
        cols = {c["name"]: c["type"] for v in schema.values() if isinstance(v, list)
                for c in v if isinstance(c, dict) and "name" in c and "type" in c}
        if not cols:
            fail(f"schemas/{table}.v2.json lists no columns")
        t = ds.dataset(str(out / table), format="parquet").to_table()
        for name, ty in cols.items():
            if name not in t.schema.names:
                fail(f"{table}: pyarrow finds no column {name}")
            got = str(t.schema.field(name).type)
            if ARROW.get(ty, ty) != got and not (ty.startswith("list") and got.startswith("list<")):
                fail(f"{table}.{name}: type {got}, schema says {ty}")
        df = pd.read_parquet(out / table)
        pl_df = pl.scan_parquet(glob).collect()
        n_duck = duckdb.sql(f"SELECT count(*) FROM read_parquet('{glob}')").fetchall()[0][0]
        counts = {"pyarrow": t.num_rows, "pandas": len(df), "polars": pl_df.height, "duckdb": n_duck}
        if len(set(counts.values())) != 1:
            fail(f"{table}: readers disagree on the row count: {counts}")
        if table == "runs" and t.num_rows != done:
            fail(f"runs: {t.num_rows} rows but `gearsweep status` reports {done} done")
        print(f"interop: {table}: {t.num_rows} rows, all four readers agree")
    # Values: the run with grid_index 0, re-simulated by the engine.
    runs = pl.scan_parquet(str(out / "runs" / "*.parquet")).filter(pl.col("grid_index") == 0).collect()
    row = runs.row(0, named=True)
    duck = duckdb.sql(
        f"SELECT rms_rel_acc_sun_mean_m_s2, dynamic_factor_ring FROM read_parquet('{out}/runs/*.parquet') "
        "WHERE grid_index = 0").fetchall()[0]
    args = [exe, "simulate", system, "--json"]
    for s in sets:
        args += ["--set", s]
    for k, v in row.items():
        if "__" in k:
            args += ["--set", f"{k.replace('__', '.')}={v}"]
    sim = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
    for k in ("rms_rel_acc_sun_mean_m_s2", "rms_rel_acc_ring_mean_m_s2", "dynamic_factor_sun",
              "dynamic_factor_ring", "load_sharing_sun_max", "f_mesh_hz"):
        a, b = row[k], sim[k]
        if not (a == b or (isinstance(a, float) and math.isclose(a, b, rel_tol=0, abs_tol=0))):
            fail(f"grid_index 0: {k} = {a} in the dataset, {b} from `gearsweep simulate`")
    if duck[0] != row["rms_rel_acc_sun_mean_m_s2"] or duck[1] != row["dynamic_factor_ring"]:
        fail(f"DuckDB values {duck} differ from polars")
    print("interop: grid_index 0 metrics equal `gearsweep simulate` bit for bit")
    print("interop: ok")


if __name__ == "__main__":
    main()
