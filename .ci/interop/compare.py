"""Compare two gearsweep datasets value for value (runs and spectra), ignoring the columns that
legitimately differ between executions (shard, wall_time_s, finished_at). usage: compare.py DIR_A DIR_B"""
import sys

import pyarrow.dataset as ds


def table(d, name):
    t = ds.dataset(f"{d}/{name}", format="parquet").to_table()
    drop = [c for c in ("shard", "wall_time_s", "finished_at") if c in t.schema.names]
    t = t.drop_columns(drop)
    keys = [k for k in ("grid_index", "channel", "planet") if k in t.schema.names]
    return t.sort_by([(k, "ascending") for k in keys]).to_pylist()


def main():
    a, b = sys.argv[1], sys.argv[2]
    for name in ("runs", "spectra"):
        ta, tb = table(a, name), table(b, name)
        if ta != tb:
            print(f"compare: FAIL: {name} differs ({len(ta)} vs {len(tb)} rows)")
            sys.exit(1)
        print(f"compare: {name}: {len(ta)} rows equal")


if __name__ == "__main__":
    main()
