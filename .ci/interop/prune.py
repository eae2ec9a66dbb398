"""Pruning check: pyarrow uses the Parquet statistics of a gearsweep dataset's float columns,
so a float predicate skips the row groups (and files) whose min/max exclude it.

1. Every DOUBLE column chunk with a non-null value has min/max statistics pyarrow accepts
   (`has_min_max`), in every runs part.
2. For `rms_rel_acc_ring_mean_m_s2 > t`, with t the median of the parts' maxima, pyarrow keeps
   exactly the row groups whose maximum exceeds t (counted by `ParquetFileFragment.subset`,
   which prunes by statistics), fewer than all, and the filtered scan returns exactly the rows
   above t.

usage: prune.py DATASET_DIR
"""
import statistics
import sys
from pathlib import Path

import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

COL = "rms_rel_acc_ring_mean_m_s2"


def fail(msg):
    print(f"prune: FAIL: {msg}")
    sys.exit(1)


def main():
    out = Path(sys.argv[1])
    files = sorted((out / "runs").glob("*.parquet"))
    if len(files) < 2:
        fail(f"{out}/runs holds {len(files)} parts; the check needs at least 2")
    maxima = []
    for f in files:
        md = pq.ParquetFile(f).metadata
        for g in range(md.num_row_groups):
            rg = md.row_group(g)
            for c in range(rg.num_columns):
                col = rg.column(c)
                st = col.statistics
                if col.physical_type != "DOUBLE" or st is None or st.null_count == rg.num_rows:
                    continue
                if not st.has_min_max:
                    fail(f"{f.name}: column {col.path_in_schema}: statistics without min/max")
        t = pq.read_table(f, columns=[COL]).column(COL)
        maxima.append(pc.max(t).as_py())
    threshold = statistics.median(maxima)
    expr = ds.field(COL) > threshold
    dataset = ds.dataset(str(out / "runs"), format="parquet")
    total = kept = 0
    for frag in dataset.get_fragments():
        frag.ensure_complete_metadata()
        total += frag.num_row_groups
        kept += frag.subset(filter=expr).num_row_groups
    expected = sum(1 for m in maxima if m is not None and m > threshold)
    if kept != expected or kept >= total:
        fail(f"{COL} > {threshold}: pyarrow kept {kept} of {total} row groups, "
             f"statistics say {expected}")
    rows = dataset.to_table(filter=expr).num_rows
    above = sum(pc.sum(pc.greater(pq.read_table(f, columns=[COL]).column(COL), threshold)).as_py() or 0
                for f in files)
    if rows != above:
        fail(f"filtered scan returned {rows} rows, {above} are above {threshold}")
    print(f"prune: {COL} > {threshold:.6g}: pyarrow reads {kept} of {total} row groups "
          f"({rows} rows), as the statistics say")


if __name__ == "__main__":
    main()
