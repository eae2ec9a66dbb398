//! Reading the committed state back: which runs are done or failed ([`Bits`] over grid
//! indices), which batches are damaged (a part of any table missing, truncated, altered or
//! unreadable, checked against the batch's checksum record; quarantined with its siblings),
//! which runs parts are redundant (every row also in a larger part; quarantined), which
//! compactions completed (their sources removed), which channel parts are orphans, which files
//! in the table folders are not parts (stray).

use std::collections::{HashMap, HashSet};
use std::fs::{self, File};
use std::io;
use std::path::Path;
use std::time::Duration;

use arrow::array::{Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::file::metadata::KeyValue;

use super::checksum::{BatchRecord, PartSum, RecordFile, read_records, remove_records};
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
    /// Its checksum record (`None`: unverified).
    pub record: Option<std::path::PathBuf>,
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
    /// Damaged batches found (each named by the first table found damaged).
    pub damaged: Vec<Damage>,
    /// Runs parts whose every row is also in another (larger) part (quarantined when
    /// repairing; counted as duplicate rows otherwise).
    pub redundant: Vec<String>,
    /// Files and folders in the table folders that are not committed parts (`table/name`).
    pub stray: Vec<String>,
    /// Runs parts without a checksum record (written by an engine that kept none): read and
    /// counted, lengths and hashes not checked.
    pub unverified: Vec<String>,
    /// Whether every part was hashed ([`Verify::Full`]).
    pub hashed: bool,
}

/// What is wrong with one part of a batch.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Problem {
    /// The batch's record lists the part but the file is absent.
    Missing,
    /// The file's length differs from the record (truncated or appended to).
    Length,
    /// The file's blake3 differs from the record (altered bytes, e.g. a bit flip).
    Checksum,
    /// A part the batch's record does not list (not written by this batch's commit).
    Unexpected,
    /// The Parquet reader rejects it (message).
    Unreadable(String),
    /// Its footer names another sweep's spec hash.
    WrongSweep,
    /// It holds a grid index outside the plan.
    OutOfRange,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Missing => write!(f, "missing (listed in its checksum record)"),
            Self::Length => write!(f, "length differs from its checksum record (truncated?)"),
            Self::Checksum => write!(f, "blake3 differs from its checksum record (altered bytes)"),
            Self::Unexpected => write!(f, "not listed in its batch's checksum record"),
            Self::Unreadable(m) => write!(f, "unreadable: {m}"),
            Self::WrongSweep => write!(f, "footer names another sweep's spec hash"),
            Self::OutOfRange => write!(f, "holds a grid index outside the plan"),
        }
    }
}

/// A damaged batch: its part name, the table whose part is damaged, and how.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Damage {
    /// Table (`runs`, `spectra`, `timeseries`).
    pub table: &'static str,
    /// Part name.
    pub part: String,
    /// What is wrong.
    pub problem: Problem,
}

/// How much of each part a scan checks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verify {
    /// Lengths against the checksum records (file metadata only) and the runs part's
    /// `grid_index` and `status` columns read.
    Size,
    /// Also the blake3 of every part of every table (reads every byte).
    Full,
    /// [`Verify::Full`] for the parts whose grid range meets this range (a shard's own),
    /// [`Verify::Size`] for the others.
    Range(std::ops::Range<u64>),
}

impl Verify {
    fn full_for(&self, name: &str) -> bool {
        match self {
            Self::Size => false,
            Self::Full => true,
            Self::Range(r) => parse_part_name(name)
                .is_some_and(|(_, _, first, last)| first < r.end && last >= r.start),
        }
    }
}

/// What a scan does besides reading.
#[derive(Debug, Clone)]
pub struct ScanOptions {
    /// Move damaged and redundant parts to `.quarantine/`, remove the sources of completed
    /// compactions, old orphans and old checksum records of vanished parts.
    pub repair: bool,
    /// How much to check.
    pub verify: Verify,
    /// Move stray files out of the table folders into `.quarantine/` (`compact`).
    pub move_stray: bool,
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
fn read_runs_part(path: &Path, spec_hash: &str) -> Result<PartRows, Damage> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let bad = |m: String| damage(TableKind::Runs, &name, Problem::Unreadable(m));
    let meta = File::open(path)
        .map_err(|e| e.to_string())
        .and_then(|f| ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| e.to_string()))
        .map_err(bad)?;
    let h = kv(
        meta.metadata().file_metadata().key_value_metadata(),
        "gearsweep.spec_hash",
    );
    if h.as_deref() != Some(spec_hash) {
        return Err(damage(TableKind::Runs, &name, Problem::WrongSweep));
    }
    read_runs_columns(meta).map_err(bad)
}

/// The `grid_index` and `status` columns and the `merged_from` footer key of a runs part.
fn read_runs_columns(b: ParquetRecordBatchReaderBuilder<File>) -> Result<PartRows, String> {
    let meta = b.metadata().file_metadata().key_value_metadata();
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

fn older_than_orphan_age(path: &Path) -> bool {
    fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|m| m.elapsed().ok())
        .is_some_and(|age| age > ORPHAN_AGE)
}

fn quarantine(layout: &Layout, table: TableKind, name: &str) -> Result<Option<String>, StoreError> {
    let src = layout.table(table).join(name);
    if fs::symlink_metadata(&src).is_err() {
        return Ok(None);
    }
    let q = layout.quarantine();
    fs::create_dir_all(&q).map_err(io_err(&q))?;
    let dest = q.join(format!("{}.{}.{}", table.as_str(), unique_suffix(), name));
    fs::rename(&src, &dest).map_err(io_err(&src))?;
    Ok(Some(dest.display().to_string()))
}

/// The committed part names of a table folder, sorted.
pub(super) fn list_parts(dir: &Path) -> Result<Vec<String>, StoreError> {
    Ok(list_table(dir)?.0)
}

/// (part names, stray names) of a table folder, each sorted: a stray entry is anything that is
/// not a committed part (another name, a dot-file, a folder).
fn list_table(dir: &Path) -> Result<(Vec<String>, Vec<String>), StoreError> {
    let (mut parts, mut stray) = (Vec::new(), Vec::new());
    let rd = match fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok((parts, stray)),
        Err(e) => return Err(io_err(dir)(e)),
    };
    for e in rd {
        let e = e.map_err(io_err(dir))?;
        let n = e.file_name().to_string_lossy().to_string();
        let is_file = e.file_type().is_ok_and(|t| t.is_file());
        if is_file && parse_part_name(&n).is_some() {
            parts.push(n);
        } else {
            stray.push(n);
        }
    }
    parts.sort();
    stray.sort();
    Ok((parts, stray))
}

/// The part names present in each table folder; stray entries recorded in `out.stray` (and
/// moved to `.quarantine/` when `move_stray`).
fn list_tables(
    layout: &Layout,
    move_stray: bool,
    out: &mut ScanResult,
) -> Result<HashMap<&'static str, HashSet<String>>, StoreError> {
    let mut present = HashMap::new();
    for t in TableKind::COMMIT_ORDER {
        let (parts, stray) = list_table(&layout.table(t))?;
        for n in stray {
            out.stray.push(format!("{}/{n}", t.as_str()));
            if move_stray {
                quarantine(layout, t, &n)?;
            }
        }
        present.insert(t.as_str(), parts.into_iter().collect());
    }
    Ok(present)
}

/// Scan the committed state with the cheap checks ([`Verify::Size`]), repairing when `repair`
/// ([`scan_with`]).
pub fn scan(
    layout: &Layout,
    total: u64,
    spec_hash: &str,
    repair: bool,
) -> Result<ScanResult, StoreError> {
    let o = ScanOptions {
        repair,
        verify: Verify::Size,
        move_stray: false,
    };
    scan_with(layout, total, spec_hash, &o)
}

/// Scan the committed runs parts: done and failed runs; damaged batches (a part of any table
/// that does not match the batch's checksum record, or a runs part that does not read back as
/// this sweep's; moved with their siblings to `.quarantine/` when repairing, so their runs are
/// pending again); redundant runs parts (every row also counted from a larger part:
/// quarantined when repairing); completed compactions (their source parts removed); orphan
/// channel parts (ignored; quarantined when older than [`ORPHAN_AGE`]); stray files.
/// Without `repair` nothing is moved or removed.
pub fn scan_with(
    layout: &Layout,
    total: u64,
    spec_hash: &str,
    o: &ScanOptions,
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
        damaged: Vec::new(),
        redundant: Vec::new(),
        stray: Vec::new(),
        unverified: Vec::new(),
        hashed: o.verify == Verify::Full,
    };
    let records = read_records(layout)?;
    let present = list_tables(layout, o.move_stray, &mut out)?;
    let ctx = Ctx {
        layout,
        total,
        spec_hash,
        o,
        records: &records,
        present: &present,
    };
    let (read, claimed) = ctx.read_valid_parts(&mut out)?;
    // A committed merged part claims its sources: finish that compaction.
    let mut live = Vec::new();
    for p in read {
        if claimed.contains(&p.name) {
            if o.repair {
                remove_part(layout, &p.name)?;
                ctx.drop_records(&p.name)?;
                out.merged_removed.push(p.name);
            }
            continue;
        }
        live.push(p);
    }
    ctx.count_live(live, &mut out)?;
    find_orphans(layout, o.repair, &mut out)?;
    if o.repair {
        ctx.remove_stale_records(&out)?;
    }
    Ok(out)
}

/// A runs part that read back as this sweep's.
struct ValidPart {
    name: String,
    grid: Vec<i64>,
    failed: Vec<bool>,
    /// Its checksum record's path (`None` for an unverified part).
    record: Option<std::path::PathBuf>,
}

/// What the steps of one scan share.
struct Ctx<'a> {
    layout: &'a Layout,
    total: u64,
    spec_hash: &'a str,
    o: &'a ScanOptions,
    records: &'a HashMap<String, Vec<RecordFile>>,
    present: &'a HashMap<&'static str, HashSet<String>>,
}

impl Ctx<'_> {
    /// Check and read every runs part: the valid ones, with the source names their footers
    /// claim as merged; the damaged ones recorded in `out.damaged` and quarantined with their
    /// siblings when repairing (else listed by name in `out.quarantined`).
    fn read_valid_parts(
        &self,
        out: &mut ScanResult,
    ) -> Result<(Vec<ValidPart>, HashSet<String>), StoreError> {
        let runs_dir = self.layout.table(TableKind::Runs);
        let mut names: Vec<&String> = self.present[TableKind::Runs.as_str()].iter().collect();
        names.sort();
        let mut read = Vec::new();
        let mut claimed: HashSet<String> = HashSet::new();
        for n in names {
            let checked = self.check_batch(n).and_then(|record| {
                let (grid, failed, merged) = read_runs_part(&runs_dir.join(n), self.spec_hash)?;
                if grid.iter().any(|&x| x < 0 || x as u64 >= self.total) {
                    return Err(damage(TableKind::Runs, n, Problem::OutOfRange));
                }
                Ok((record, grid, failed, merged))
            });
            match checked {
                Ok((record, grid, failed, merged)) => {
                    if record.is_none() {
                        out.unverified.push(n.clone());
                    }
                    claimed.extend(merged.into_iter().filter(|m| m != n));
                    read.push(ValidPart {
                        name: n.clone(),
                        grid,
                        failed,
                        record,
                    });
                }
                Err(d) => self.on_damage(d, out)?,
            }
        }
        Ok((read, claimed))
    }

    fn on_damage(&self, d: Damage, out: &mut ScanResult) -> Result<(), StoreError> {
        if self.o.repair {
            quarantine_part(self.layout, &d.part, out)?;
            self.drop_records(&d.part)?;
        } else {
            out.quarantined.push(d.part.clone());
        }
        out.damaged.push(d);
        Ok(())
    }

    /// Check batch `name` against its checksum records: the runs part's length (and hash when
    /// verifying fully) must match one record, and each channel part that record lists must be
    /// present with its length (and hash); a channel part it does not list is unexpected.
    /// Returns the matching record's path, `None` for a part without records (unverified: its
    /// channel parts must at least open as Parquet).
    fn check_batch(&self, name: &str) -> Result<Option<std::path::PathBuf>, Damage> {
        let runs = self.layout.table(TableKind::Runs).join(name);
        let Some(recs) = self.records.get(name).filter(|r| !r.is_empty()) else {
            self.check_unverified_channels(name)?;
            return Ok(None);
        };
        let full = self.o.verify.full_for(name);
        let actual = if full {
            PartSum::of_file(&runs).map_err(|e| unreadable(TableKind::Runs, name, &e))?
        } else {
            let bytes = fs::metadata(&runs)
                .map_err(|e| unreadable(TableKind::Runs, name, &e))?
                .len();
            PartSum {
                bytes,
                blake3: String::new(),
            }
        };
        let matches = |r: &BatchRecord| {
            r.get(TableKind::Runs)
                .is_some_and(|s| s.bytes == actual.bytes && (!full || s.blake3 == actual.blake3))
        };
        let mut first_err = None;
        for rf in recs {
            let Some(rec) = rf.record.as_ref().filter(|r| matches(r)) else {
                continue;
            };
            match self.check_channels(name, rec, full) {
                Ok(()) => return Ok(Some(rf.path.clone())),
                Err(d) => first_err = first_err.or(Some(d)),
            }
        }
        Err(first_err.unwrap_or_else(|| {
            let sized = recs.iter().any(|rf| {
                rf.record
                    .as_ref()
                    .and_then(|r| r.get(TableKind::Runs))
                    .is_some_and(|s| s.bytes == actual.bytes)
            });
            let p = if sized {
                Problem::Checksum
            } else {
                Problem::Length
            };
            damage(TableKind::Runs, name, p)
        }))
    }

    fn check_channels(&self, name: &str, rec: &BatchRecord, full: bool) -> Result<(), Damage> {
        for t in [TableKind::Spectra, TableKind::Timeseries] {
            let here = self.present[t.as_str()].contains(name);
            let Some(want) = rec.get(t) else {
                if here {
                    return Err(damage(t, name, Problem::Unexpected));
                }
                continue;
            };
            if !here {
                return Err(damage(t, name, Problem::Missing));
            }
            let p = self.layout.table(t).join(name);
            let bytes = fs::metadata(&p).map_err(|e| unreadable(t, name, &e))?.len();
            if bytes != want.bytes {
                return Err(damage(t, name, Problem::Length));
            }
            if full && PartSum::of_file(&p).map_err(|e| unreadable(t, name, &e))? != *want {
                return Err(damage(t, name, Problem::Checksum));
            }
        }
        Ok(())
    }

    /// The channel parts of a batch without records open as Parquet (footer readable).
    fn check_unverified_channels(&self, name: &str) -> Result<(), Damage> {
        for t in [TableKind::Spectra, TableKind::Timeseries] {
            if !self.present[t.as_str()].contains(name) {
                continue;
            }
            let p = self.layout.table(t).join(name);
            File::open(&p)
                .map_err(|e| e.to_string())
                .and_then(|f| {
                    ParquetRecordBatchReaderBuilder::try_new(f)
                        .map(|_| ())
                        .map_err(|e| e.to_string())
                })
                .map_err(|m| damage(t, name, Problem::Unreadable(m)))?;
        }
        Ok(())
    }

    /// Count the live parts, largest first: a part whose every row is already counted is
    /// redundant (quarantined when repairing, else its rows count as duplicates).
    fn count_live(&self, mut live: Vec<ValidPart>, out: &mut ScanResult) -> Result<(), StoreError> {
        live.sort_by(|a, b| b.grid.len().cmp(&a.grid.len()).then(a.name.cmp(&b.name)));
        for p in live {
            let covered = !p.grid.is_empty() && p.grid.iter().all(|&x| out.done.contains(x as u64));
            if covered {
                out.redundant.push(p.name.clone());
                if self.o.repair {
                    quarantine_part(self.layout, &p.name, out)?;
                    self.drop_records(&p.name)?;
                    continue;
                }
            }
            count_rows(out, &p.grid, &p.failed);
            let (shard, ..) = parse_part_name(&p.name).expect("listed parts parse");
            out.parts.push(PartInfo {
                name: p.name,
                rows: p.grid.len(),
                shard,
                record: p.record,
            });
        }
        out.parts.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(())
    }

    /// Remove every checksum record of part `name`.
    fn drop_records(&self, name: &str) -> Result<(), StoreError> {
        if let Some(r) = self.records.get(name) {
            remove_records(r, None)?;
        }
        Ok(())
    }

    /// Remove the records, older than [`ORPHAN_AGE`], that match no live runs part (a
    /// concurrent committer's record, a crash between record and runs part, a part deleted
    /// by hand). Younger ones may belong to a commit in progress.
    fn remove_stale_records(&self, out: &ScanResult) -> Result<(), StoreError> {
        let keep: HashMap<&str, Option<&Path>> = out
            .parts
            .iter()
            .map(|p| (p.name.as_str(), p.record.as_deref()))
            .collect();
        for (name, recs) in self.records {
            let kept = keep.get(name.as_str()).copied().flatten();
            let old: Vec<RecordFile> = recs
                .iter()
                .filter(|r| Some(r.path.as_path()) != kept && older_than_orphan_age(&r.path))
                .cloned()
                .collect();
            remove_records(&old, None)?;
        }
        Ok(())
    }
}

fn damage(t: TableKind, part: &str, problem: Problem) -> Damage {
    Damage {
        table: t.as_str(),
        part: part.to_string(),
        problem,
    }
}

fn unreadable(t: TableKind, part: &str, e: &io::Error) -> Damage {
    let p = if e.kind() == io::ErrorKind::NotFound {
        Problem::Missing
    } else {
        Problem::Unreadable(e.to_string())
    };
    damage(t, part, p)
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
pub(super) fn remove_part(layout: &Layout, name: &str) -> Result<(), StoreError> {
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
            if repair && older_than_orphan_age(&dir.join(&n)) {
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
