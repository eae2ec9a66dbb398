//! Compaction: consecutive small runs parts of a shard merged into one (values unchanged;
//! parts holding the same runs merged into one row per run), crash-safe through the
//! `gearsweep.merged_from` footer key that [`super::scan`] honours. Sources are removed only
//! after the merged parts were read back from disk and matched their checksum record and the
//! sources' grid indices.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::fs;

use arrow::array::{Array, Int64Array, RecordBatch, UInt32Array};
use arrow::compute::{concat_batches, take_record_batch};

use super::checksum::{
    BatchRecord, PartSum, RecordFile, read_records, remove_records, write_record,
};
use super::commit::fsync_dir;
use super::scan::{list_parts, remove_part};
use super::{
    Layout, PartInfo, ScanOptions, Schemas, StoreError, Verify, commit_file, io_err, parquet_bytes,
    parse_part_name, part_name, read_part, scan_with,
};
use crate::sweep::tables::TableKind;

/// What compaction did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct CompactReport {
    /// Runs parts before (after the scan's repairs).
    pub parts_before: usize,
    /// Runs parts after.
    pub parts_after: usize,
    /// Merged groups written.
    pub merged: usize,
    /// Groups left as they are because the merged name is taken by another part.
    pub skipped: usize,
    /// Rows of runs held by two parts, written once (runs table).
    pub duplicate_rows_merged: u64,
    /// Damaged parts moved to `.quarantine/` (their runs are recomputed by the next `run`).
    pub quarantined: Vec<String>,
    /// Runs parts whose rows another part holds, moved to `.quarantine/`.
    pub redundant: Vec<String>,
    /// Stray files moved from the table folders to `.quarantine/`.
    pub stray_moved: Vec<String>,
}

/// Merge runs of consecutive small parts of each shard (up to `target_rows` runs per part;
/// parts holding common runs always together) without changing any value. First a repairing
/// scan with full verification (damaged batches, redundant parts and stray files to
/// `.quarantine/`). Per group: write the merged spectra, time-series parts, the checksum
/// record and the runs part (in that order, each durable; footers list the sources in
/// `gearsweep.merged_from`); read them back and check them; then delete the sources. A crash
/// before the merged runs part is renamed in leaves orphan channel parts (ignored); a crash
/// after it leaves sources that the next scan removes, and scans count each grid index once
/// meanwhile.
pub fn compact(
    layout: &Layout,
    s: &Schemas,
    total: u64,
    target_rows: usize,
) -> Result<CompactReport, StoreError> {
    let o = ScanOptions {
        repair: true,
        verify: Verify::Full,
        move_stray: true,
    };
    let sc = scan_with(layout, total, &s.spec_hash, &o)?;
    let mut rep = CompactReport {
        parts_before: sc.parts.len(),
        quarantined: sc.quarantined.clone(),
        redundant: sc.redundant.clone(),
        stray_moved: sc.stray.clone(),
        ..Default::default()
    };
    let records = read_records(layout)?;
    let taken: HashSet<String> = sc.parts.iter().map(|p| p.name.clone()).collect();
    for g in groups(&sc.parts, target_rows)
        .iter()
        .filter(|g| g.len() > 1)
    {
        let names: Vec<String> = g.iter().map(|p| p.name.clone()).collect();
        let (shard, batch, _, _) = parse_part_name(&names[0]).expect("parses");
        let first = names
            .iter()
            .filter_map(|n| parse_part_name(n))
            .map(|x| x.2)
            .min();
        let last = names
            .iter()
            .filter_map(|n| parse_part_name(n))
            .map(|x| x.3)
            .max();
        let merged = part_name(shard, batch, first.unwrap_or(0), last.unwrap_or(0));
        if taken.contains(&merged) {
            // Writing it would replace a live part before its rows are merged elsewhere.
            rep.skipped += 1;
            continue;
        }
        rep.duplicate_rows_merged += merge_group(layout, s, &names, &merged, &records)?;
        rep.merged += 1;
    }
    rep.parts_after = list_parts(&layout.table(TableKind::Runs))?.len();
    Ok(rep)
}

/// Groups of parts to merge: in order of first grid index, a part joins the current group if
/// it shares runs with it (always) or belongs to its shard and fits in `target_rows`.
fn groups(parts: &[PartInfo], target_rows: usize) -> Vec<Vec<&PartInfo>> {
    let mut sorted: Vec<(&PartInfo, u64, u64)> = parts
        .iter()
        .filter_map(|p| parse_part_name(&p.name).map(|(_, _, f, l)| (p, f, l)))
        .collect();
    sorted.sort_by(|a, b| (a.1, &a.0.name).cmp(&(b.1, &b.0.name)));
    let mut groups: Vec<Vec<&PartInfo>> = Vec::new();
    let mut group_last = 0u64;
    for (p, first, last) in sorted {
        let join = groups.last().is_some_and(|g| {
            let rows: usize = g.iter().map(|x| x.rows).sum();
            first <= group_last || (g[0].shard == p.shard && rows + p.rows <= target_rows)
        });
        if join {
            groups.last_mut().expect("non-empty").push(p);
            group_last = group_last.max(last);
        } else {
            groups.push(vec![p]);
            group_last = last;
        }
    }
    groups
}

/// Merge the parts `names` into `merged`, check it on disk, delete the sources. Returns the
/// number of runs rows that were held twice.
fn merge_group(
    layout: &Layout,
    s: &Schemas,
    names: &[String],
    merged: &str,
    records: &HashMap<String, Vec<RecordFile>>,
) -> Result<u64, StoreError> {
    let runs = read_sources(layout, TableKind::Runs, names)?;
    let (runs_batch, owner, dups) = dedup(s, TableKind::Runs, runs, None)?;
    let want: BTreeSet<i64> = owner.keys().copied().collect();
    let mut record = BatchRecord {
        part: merged.to_string(),
        ..Default::default()
    };
    for kind in TableKind::COMMIT_ORDER {
        let batch = if kind == TableKind::Runs {
            runs_batch.clone()
        } else {
            let src = read_sources(layout, kind, names)?;
            dedup(s, kind, src, Some(&owner))?.0
        };
        let dest = layout.table(kind).join(merged);
        if batch.num_rows() == 0 && kind != TableKind::Runs {
            if dest.exists() {
                fs::remove_file(&dest).map_err(io_err(&dest))?;
            }
            continue;
        }
        let bytes =
            parquet_bytes(s, kind, &[batch], names).map_err(|source| StoreError::Encode {
                path: merged.to_string(),
                source,
            })?;
        record
            .tables
            .insert(kind.as_str().into(), PartSum::of(&bytes));
        if kind == TableKind::Runs {
            write_record(layout, &record)?;
        }
        commit_file(layout, &dest, &bytes)?;
    }
    if let Err(e) = check_merged(layout, merged, &record, &want) {
        // Withdraw the merged part (it claims the sources): the sources stay as they are.
        remove_part(layout, merged)?;
        return Err(e);
    }
    for kind in TableKind::COMMIT_ORDER.iter().rev() {
        for n in names {
            let p = layout.table(*kind).join(n);
            if p.exists() {
                fs::remove_file(&p).map_err(io_err(&p))?;
            }
        }
        fsync_dir(&layout.table(*kind))?;
    }
    for n in names {
        if let Some(r) = records.get(n) {
            remove_records(r, None)?;
        }
    }
    Ok(dups)
}

/// (source index, batches) of the parts `names` of table `kind` that exist.
fn read_sources(
    layout: &Layout,
    kind: TableKind,
    names: &[String],
) -> Result<Vec<(usize, RecordBatch)>, StoreError> {
    let mut out = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let p = layout.table(kind).join(n);
        if !p.exists() {
            continue;
        }
        let (b, _) = read_part(&p).map_err(|msg| StoreError::Read {
            path: p.display().to_string(),
            msg,
        })?;
        out.extend(b.into_iter().map(|b| (i, b)));
    }
    Ok(out)
}

fn grid_column(b: &RecordBatch) -> Result<&Int64Array, StoreError> {
    b.column_by_name("grid_index")
        .and_then(|c| c.as_any().downcast_ref::<Int64Array>())
        .ok_or_else(|| StoreError::Read {
            path: "grid_index".into(),
            msg: "no int64 grid_index column".into(),
        })
}

/// One batch of the sources' rows ordered by grid index (stable). Runs (`owner = None`): the
/// first row of each grid index, in source order; returns who owns each index and how many
/// rows were dropped. Channel tables: the rows of each grid index from its owner only.
fn dedup(
    s: &Schemas,
    kind: TableKind,
    src: Vec<(usize, RecordBatch)>,
    owner: Option<&HashMap<i64, usize>>,
) -> Result<(RecordBatch, HashMap<i64, usize>, u64), StoreError> {
    let arrow_err = |e: arrow::error::ArrowError| StoreError::Read {
        path: kind.as_str().into(),
        msg: e.to_string(),
    };
    let schema = s.schema(kind).clone();
    let mut rows: Vec<(i64, usize)> = Vec::new(); // (grid index, row in the concatenation)
    let mut owns: HashMap<i64, usize> = HashMap::new();
    let mut dups = 0u64;
    let mut at = 0usize;
    for (i, b) in &src {
        let g = grid_column(b)?;
        for r in 0..b.num_rows() {
            let x = g.value(r);
            let keep = match owner {
                Some(o) => o.get(&x) == Some(i),
                None => match owns.get(&x) {
                    None => {
                        owns.insert(x, *i);
                        true
                    }
                    Some(_) => {
                        dups += 1;
                        false
                    }
                },
            };
            if keep {
                rows.push((x, at + r));
            }
        }
        at += b.num_rows();
    }
    rows.sort_by_key(|&(x, _)| x);
    let batches: Vec<RecordBatch> = src.into_iter().map(|(_, b)| b).collect();
    let all = concat_batches(&schema, &batches).map_err(arrow_err)?;
    let idx = UInt32Array::from_iter_values(rows.iter().map(|&(_, r)| r as u32));
    let out = take_record_batch(&all, &idx).map_err(arrow_err)?;
    Ok((out, owns, dups))
}

/// The merged parts on disk match their record, and the runs part holds exactly the grid
/// indices `want`.
fn check_merged(
    layout: &Layout,
    merged: &str,
    record: &BatchRecord,
    want: &BTreeSet<i64>,
) -> Result<(), StoreError> {
    for (table, sum) in &record.tables {
        let p = layout.root.join(table).join(merged);
        let got = PartSum::of_file(&p).map_err(io_err(&p))?;
        if got != *sum {
            return Err(StoreError::Read {
                path: p.display().to_string(),
                msg: "merged part reads back with another checksum".into(),
            });
        }
    }
    let p = layout.table(TableKind::Runs).join(merged);
    let (batches, _) = read_part(&p).map_err(|msg| StoreError::Read {
        path: p.display().to_string(),
        msg,
    })?;
    let mut got = BTreeSet::new();
    for b in &batches {
        got.extend(grid_column(b)?.values().iter().copied());
    }
    if got != *want {
        return Err(StoreError::Read {
            path: p.display().to_string(),
            msg: format!(
                "merged part holds {} runs, its sources {}",
                got.len(),
                want.len()
            ),
        });
    }
    Ok(())
}
