//! Reading a committed run's end state back (the `end_state` column of the runs table), where
//! a resumed continuation chain starts again.

use std::fs::File;

use arrow::array::{Array, Float64Array, Int64Array, ListArray};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use super::{Layout, PartInfo, StoreError, parse_part_name};
use crate::sweep::tables::TableKind;

/// The end state of committed run `g`: read from the runs parts among `parts` whose grid range
/// holds `g` (only the `grid_index` and `end_state` columns). `None` when no part holds the
/// run or its end state is null (a failed run).
pub fn read_end_state(
    layout: &Layout,
    parts: &[PartInfo],
    g: u64,
) -> Result<Option<Vec<f64>>, StoreError> {
    let dir = layout.table(TableKind::Runs);
    for p in parts {
        let Some((_, _, first, last)) = parse_part_name(&p.name) else {
            continue;
        };
        if !(first..=last).contains(&g) {
            continue;
        }
        let path = dir.join(&p.name);
        let read_err = |msg: String| StoreError::Read {
            path: path.display().to_string(),
            msg,
        };
        if let Some(v) = end_state_in(&path, g).map_err(read_err)? {
            return Ok(Some(v));
        }
    }
    Ok(None)
}

/// The end state of run `g` in one runs part (`None`: not there, or null).
fn end_state_in(path: &std::path::Path, g: u64) -> Result<Option<Vec<f64>>, String> {
    let f = File::open(path).map_err(|e| e.to_string())?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| e.to_string())?;
    let schema = b.parquet_schema();
    let find = |n: &str| {
        (0..schema.num_columns())
            .find(|&i| schema.column(i).path().parts()[0] == n)
            .ok_or_else(|| format!("no `{n}` column"))
    };
    let mask = ProjectionMask::leaves(schema, [find("grid_index")?, find("end_state")?]);
    let reader = b.with_projection(mask).build().map_err(|e| e.to_string())?;
    for batch in reader {
        let batch = batch.map_err(|e| e.to_string())?;
        let gi = batch
            .column_by_name("grid_index")
            .and_then(|c| c.as_any().downcast_ref::<Int64Array>())
            .ok_or("grid_index is not int64")?;
        let es = batch
            .column_by_name("end_state")
            .and_then(|c| c.as_any().downcast_ref::<ListArray>())
            .ok_or("end_state is not a list")?;
        for row in 0..batch.num_rows() {
            if gi.value(row) != g as i64 {
                continue;
            }
            if es.is_null(row) {
                return Ok(None);
            }
            let v = es.value(row);
            let v = v
                .as_any()
                .downcast_ref::<Float64Array>()
                .ok_or("end_state values are not float64")?;
            return Ok(Some(v.values().to_vec()));
        }
    }
    Ok(None)
}
