//! Reading the committed state back: which runs are done or failed ([`Bits`] over grid
//! indices), which runs parts are damaged (quarantined with their channel siblings), which
//! compactions completed (their sources removed), which channel parts are orphans.

use std::collections::HashSet;
use std::fs::{self, File};
use std::io;
use std::path::Path;
use std::time::Duration;

use arrow::array::{Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::file::metadata::KeyValue;

use super::commit::unique_suffix;
use super::{Layout, StoreError, io_err, parse_part_name};
use crate::sweep::tables::TableKind;

/// A committed runs part.
#[derive(Debug, Clone)]
pub struct PartInfo {
    /// File name.
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Shard from the name.
    pub shard: u64,
}

/// The committed state of a dataset.
#[derive(Debug, Clone)]
pub struct ScanResult {
    /// Done runs (a row in a committed runs part), by grid index.
    pub done: Bits,
    /// Of those, failed.
    pub failed: Bits,
    /// Number of done runs.
    pub n_done: u64,
    /// Number of failed runs.
    pub n_failed: u64,
    /// Valid runs parts.
    pub parts: Vec<PartInfo>,
    /// Parts moved to `.quarantine/` by this scan.
    pub quarantined: Vec<String>,
    /// Rows seen twice (same grid index in two parts; counted once).
    pub duplicates: u64,
    /// Source parts of a completed compaction removed by this scan.
    pub merged_removed: Vec<String>,
    /// Orphan spectra / time-series parts (no runs part of that name) seen.
    pub orphans: Vec<String>,
}

/// The done / failed run indices of a scan (intervals: memory independent of the grid).
pub use crate::sweep::index_set::IndexSet as Bits;

fn kv(meta: Option<&Vec<KeyValue>>, key: &str) -> Option<String> {
    meta?
        .iter()
        .find(|k| k.key == key)
        .and_then(|k| k.value.clone())
}

/// (grid indices, failed flags, `merged_from` names) of a runs part.
type PartRows = (Vec<i64>, Vec<bool>, Vec<String>);

/// Read the grid_index and status columns of a runs part (and check its spec hash).
fn read_runs_part(path: &Path, spec_hash: &str) -> Result<PartRows, String> {
    let f = File::open(path).map_err(|e| e.to_string())?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| e.to_string())?;
    let meta = b.metadata().file_metadata().key_value_metadata();
    let h = kv(meta, "gearsweep.spec_hash");
    if h.as_deref() != Some(spec_hash) {
        return Err(format!("spec hash {h:?} is not this sweep's"));
    }
    let merged: Vec<String> = kv(meta, "gearsweep.merged_from")
        .map(|m| serde_json::from_str(&m).unwrap_or_default())
        .unwrap_or_default();
    let schema = b.parquet_schema();
    let find = |n: &str| {
        (0..schema.num_columns())
            .find(|&i| schema.column(i).path().string() == n)
            .ok_or_else(|| format!("no `{n}` column"))
    };
    let mask = ProjectionMask::leaves(schema, [find("grid_index")?, find("status")?]);
    let reader = b
        .with_projection(mask)
        .with_batch_size(65_536)
        .build()
        .map_err(|e| e.to_string())?;
    let mut gi = Vec::new();
    let mut failed = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| e.to_string())?;
        let g = batch
            .column_by_name("grid_index")
            .and_then(|c| c.as_any().downcast_ref::<Int64Array>())
            .ok_or("grid_index is not int64")?;
        let s = batch
            .column_by_name("status")
            .and_then(|c| c.as_any().downcast_ref::<StringArray>())
            .ok_or("status is not a string")?;
        if g.null_count() > 0 || s.null_count() > 0 {
            return Err("null grid_index or status".into());
        }
        gi.extend(g.values().iter().copied());
        failed.extend(s.iter().map(|v| v != Some("ok")));
    }
    Ok((gi, failed, merged))
}

/// Orphan channel parts older than this are moved to quarantine (younger ones may belong to
/// a concurrent process that has not committed its runs part yet).
pub const ORPHAN_AGE: Duration = Duration::from_secs(600);

fn quarantine(layout: &Layout, table: TableKind, name: &str) -> Result<Option<String>, StoreError> {
    let src = layout.table(table).join(name);
    if !src.exists() {
        return Ok(None);
    }
    let q = layout.quarantine();
    fs::create_dir_all(&q).map_err(io_err(&q))?;
    let dest = q.join(format!("{}.{}.{}", table.as_str(), unique_suffix(), name));
    fs::rename(&src, &dest).map_err(io_err(&src))?;
    Ok(Some(dest.display().to_string()))
}

pub(super) fn list_parts(dir: &Path) -> Result<Vec<String>, StoreError> {
    let mut v = Vec::new();
    let rd = match fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(v),
        Err(e) => return Err(io_err(dir)(e)),
    };
    for e in rd {
        let e = e.map_err(io_err(dir))?;
        let n = e.file_name().to_string_lossy().to_string();
        if parse_part_name(&n).is_some() {
            v.push(n);
        }
    }
    v.sort();
    Ok(v)
}

/// Scan the committed runs parts: done and failed runs, damaged parts (moved with their
/// channel siblings to `.quarantine/`, so their runs are pending again), completed
/// compactions (their source parts removed), orphan channel parts (ignored; quarantined when
/// older than [`ORPHAN_AGE`]). With `repair = false` nothing is moved or removed.
pub fn scan(
    layout: &Layout,
    total: u64,
    spec_hash: &str,
    repair: bool,
) -> Result<ScanResult, StoreError> {
    let mut out = ScanResult {
        done: Bits::new(total),
        failed: Bits::new(total),
        n_done: 0,
        n_failed: 0,
        parts: Vec::new(),
        quarantined: Vec::new(),
        duplicates: 0,
        merged_removed: Vec::new(),
        orphans: Vec::new(),
    };
    let (read, claimed) = read_valid_parts(layout, total, spec_hash, repair, &mut out)?;
    // A committed merged part claims its sources: finish that compaction.
    for (n, g, f) in read {
        if claimed.contains(&n) {
            if repair {
                remove_part(layout, &n)?;
                out.merged_removed.push(n);
            }
            continue;
        }
        count_rows(&mut out, &g, &f);
        let (shard, ..) = parse_part_name(&n).expect("listed parts parse");
        out.parts.push(PartInfo {
            name: n,
            rows: g.len(),
            shard,
        });
    }
    find_orphans(layout, repair, &mut out)?;
    Ok(out)
}

/// (part name, grid indices, failed flags) of the runs parts that read back as this sweep's.
type ValidParts = Vec<(String, Vec<i64>, Vec<bool>)>;

/// Read every runs part: the valid ones with the source names their footers claim as merged;
/// the damaged ones (unreadable, another spec hash, grid index out of range) quarantined with
/// their channel siblings when `repair`, else listed in `out.quarantined` (unreadable ones).
fn read_valid_parts(
    layout: &Layout,
    total: u64,
    spec_hash: &str,
    repair: bool,
    out: &mut ScanResult,
) -> Result<(ValidParts, HashSet<String>), StoreError> {
    let runs_dir = layout.table(TableKind::Runs);
    let mut read = Vec::new();
    let mut claimed: HashSet<String> = HashSet::new();
    for n in list_parts(&runs_dir)? {
        match read_runs_part(&runs_dir.join(&n), spec_hash) {
            Ok((g, f, merged)) => {
                if g.iter().any(|&x| x < 0 || x as u64 >= total) {
                    if repair {
                        quarantine_part(layout, &n, out)?;
                    }
                    continue;
                }
                claimed.extend(merged);
                read.push((n, g, f));
            }
            Err(_) if repair => quarantine_part(layout, &n, out)?,
            Err(_) => out.quarantined.push(n),
        }
    }
    Ok((read, claimed))
}

/// Move part `name` of every table to quarantine, recording where each went.
fn quarantine_part(layout: &Layout, name: &str, out: &mut ScanResult) -> Result<(), StoreError> {
    for t in TableKind::COMMIT_ORDER {
        if let Some(q) = quarantine(layout, t, name)? {
            out.quarantined.push(q);
        }
    }
    Ok(())
}

/// Delete part `name` of every table (the source of a completed compaction).
fn remove_part(layout: &Layout, name: &str) -> Result<(), StoreError> {
    for t in TableKind::COMMIT_ORDER {
        let p = layout.table(t).join(name);
        if p.exists() {
            fs::remove_file(&p).map_err(io_err(&p))?;
        }
    }
    Ok(())
}

/// Count the rows of one valid part into the done and failed sets (a grid index seen before
/// is a duplicate, counted once).
fn count_rows(out: &mut ScanResult, grid: &[i64], failed: &[bool]) {
    for (&x, &bad) in grid.iter().zip(failed) {
        let x = x as u64;
        if out.done.insert(x) {
            out.n_done += 1;
            if bad {
                out.failed.insert(x);
                out.n_failed += 1;
            }
        } else {
            out.duplicates += 1;
        }
    }
}

/// List the channel parts without a live runs part; quarantine those older than
/// [`ORPHAN_AGE`] when `repair`.
fn find_orphans(layout: &Layout, repair: bool, out: &mut ScanResult) -> Result<(), StoreError> {
    let live: HashSet<String> = out.parts.iter().map(|p| p.name.clone()).collect();
    for t in [TableKind::Spectra, TableKind::Timeseries] {
        let dir = layout.table(t);
        for n in list_parts(&dir)? {
            if live.contains(&n) {
                continue;
            }
            out.orphans.push(format!("{}/{n}", t.as_str()));
            let old = fs::metadata(dir.join(&n))
                .and_then(|m| m.modified())
                .ok()
                .and_then(|m| m.elapsed().ok())
                .is_some_and(|age| age > ORPHAN_AGE);
            if repair && old {
                quarantine(layout, t, &n)?;
            }
        }
    }
    Ok(())
}

/// Read every row of a table's parts as record batches (for compaction and tests).
pub fn read_part(path: &Path) -> Result<(Vec<RecordBatch>, Vec<KeyValue>), String> {
    let f = File::open(path).map_err(|e| e.to_string())?;
    let b = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| e.to_string())?;
    let meta = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default();
    let r = b.build().map_err(|e| e.to_string())?;
    let batches = r
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    Ok((batches, meta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits() {
        let mut b = Bits::new(100);
        assert!(b.insert(70));
        assert!(!b.insert(70));
        assert!(b.contains(70));
        assert!(!b.contains(71));
    }
}
