//! The commit protocol: deterministic part names, durable placement of a file (staging file,
//! fsync, rename or hard link, fsync of the folder), opening a dataset (folders, manifest,
//! frozen spec) and committing one batch (channel parts before the runs part).

use std::fs::{self, File};
use std::io;
use std::path::Path;
use std::time::SystemTime;

use super::checksum::{BatchRecord, PartSum, checksum_dir, write_record};
use super::{
    EncodeError, Layout, Manifest, ORPHAN_AGE, RunRecord, Schemas, StoreError, encode_channels,
    encode_runs, io_err, parquet_bytes,
};
use crate::sweep::plan::Plan;
use crate::sweep::tables::TableKind;

/// Name of a part.
pub fn part_name(shard: u64, batch: u64, first: u64, last: u64) -> String {
    format!("part-s{shard:05}-b{batch:09}-g{first:012}-{last:012}.parquet")
}

/// (shard, batch, first, last) of a part name; `None` for any other name, including a name
/// that parses but is not spelled exactly as [`part_name`] writes it (so a hand-made copy such
/// as `part-s0-b0-g0-3.parquet` is a stray file, not a part).
pub fn parse_part_name(name: &str) -> Option<(u64, u64, u64, u64)> {
    let s = name.strip_prefix("part-s")?.strip_suffix(".parquet")?;
    let (shard, rest) = s.split_once("-b")?;
    let (batch, rest) = rest.split_once("-g")?;
    let (first, last) = rest.split_once('-')?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    if ![shard, batch, first, last].iter().all(|t| digits(t)) {
        return None;
    }
    let v = (
        shard.parse().ok()?,
        batch.parse().ok()?,
        first.parse().ok()?,
        last.parse().ok()?,
    );
    (part_name(v.0, v.1, v.2, v.3) == name).then_some(v)
}

pub(super) fn fsync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir)
        .and_then(|f| f.sync_all())
        .map_err(io_err(dir))
}

pub(super) fn unique_suffix() -> String {
    let nanos = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    format!("{}-{nanos}", std::process::id())
}

/// Durably place `bytes` at `dest`: write to `.staging/` under a unique name, fsync, rename,
/// fsync the destination folder.
pub fn commit_file(layout: &Layout, dest: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    place(layout, dest, bytes, true)
}

/// [`commit_file`], with the fsync of the destination folder only when `sync_dir`. A checksum
/// record skips it: the runs part renamed in after it fsyncs its own folder, and a record
/// whose name a power loss drops leaves its part "unverified", never lost.
pub(super) fn place(
    layout: &Layout,
    dest: &Path,
    bytes: &[u8],
    sync_dir: bool,
) -> Result<(), StoreError> {
    use std::io::Write;
    let staging = layout.staging();
    let fname = dest
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    let table = dest
        .parent()
        .and_then(|p| p.file_name())
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = staging.join(format!("{table}.{fname}.{}.tmp", unique_suffix()));
    {
        let mut f = File::create(&tmp).map_err(io_err(&tmp))?;
        f.write_all(bytes).map_err(io_err(&tmp))?;
        f.sync_all().map_err(io_err(&tmp))?;
    }
    fs::rename(&tmp, dest).map_err(io_err(dest))?;
    if let Some(d) = dest.parent().filter(|_| sync_dir) {
        fsync_dir(d)?;
    }
    Ok(())
}

/// Durably create `dest` with `bytes` unless it exists (staging file, fsync, hard link — which
/// fails if `dest` exists — then remove the staging name). Returns whether it was created.
pub fn create_exclusive(layout: &Layout, dest: &Path, bytes: &[u8]) -> Result<bool, StoreError> {
    use std::io::Write;
    let tmp = layout
        .staging()
        .join(format!("manifest.{}.tmp", unique_suffix()));
    {
        let mut f = File::create(&tmp).map_err(io_err(&tmp))?;
        f.write_all(bytes).map_err(io_err(&tmp))?;
        f.sync_all().map_err(io_err(&tmp))?;
    }
    let created = match fs::hard_link(&tmp, dest) {
        Ok(()) => true,
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => false,
        Err(e) => return Err(io_err(dest)(e)),
    };
    fs::remove_file(&tmp).map_err(io_err(&tmp))?;
    if let Some(d) = dest.parent() {
        fsync_dir(d)?;
    }
    Ok(created)
}

/// Create the folders and the frozen spec of a new dataset, or check that an existing one
/// belongs to this sweep and this layout (batch size, shard count: [`check_manifest`]).
/// `shard_count` is the split this process runs under (1 without sharding); a new dataset
/// records it. `require_existing` is `--resume`. Returns whether it existed.
pub fn open_dataset(
    layout: &Layout,
    plan: &Plan,
    shard_count: u64,
    require_existing: bool,
) -> Result<bool, StoreError> {
    let existed = layout.manifest().exists();
    if existed {
        check_manifest(layout, plan, shard_count)?;
    } else {
        if require_existing {
            return Err(StoreError::NotADataset(format!(
                "--resume: {} holds no dataset (no sweep.json)",
                layout.root.display()
            )));
        }
        check_new_folder(layout)?;
    }
    for d in [
        layout.root.clone(),
        layout.staging(),
        layout.status(),
        layout.quarantine(),
        checksum_dir(layout),
        layout.table(TableKind::Runs),
        layout.table(TableKind::Spectra),
        layout.table(TableKind::Timeseries),
    ] {
        fs::create_dir_all(&d).map_err(io_err(&d))?;
    }
    remove_old_staging(layout);
    if !existed {
        let mut m = Manifest::of(plan);
        m.shard_count = Some(shard_count);
        let m = serde_json::to_string_pretty(&m).expect("manifest serialises");
        create_exclusive(layout, &layout.manifest(), m.as_bytes())?;
        // Two processes creating the folder at once: the first manifest linked in wins; check
        // it is this sweep's, with this layout.
        check_manifest(layout, plan, shard_count)?;
    }
    let frozen_path = layout.root.join("sweep.toml");
    if !frozen_path.exists() {
        let frozen = format!(
            "# gearsweep frozen sweep spec (copied from {}); spec_hash = {}\n# Do not edit: the dataset in this folder was computed from it.\n{}",
            plan.file(),
            plan.spec_hash(),
            plan.text()
        );
        commit_file(layout, &frozen_path, frozen.as_bytes())?;
    }
    super::freeze_inputs(layout, plan)?;
    Ok(existed)
}

/// The dataset's manifest has this code's table version (else [`StoreError::NotADataset`]:
/// parts of two versions would not form one table), names this plan's spec hash (else
/// [`StoreError::WrongSweep`]), its batch size and its shard count (else
/// [`StoreError::LayoutMismatch`]): part names and batch boundaries follow from both, so a
/// process with another layout would commit parts holding runs that parts of the dataset's
/// layout already hold (every reader would see them twice).
fn check_manifest(layout: &Layout, plan: &Plan, shard_count: u64) -> Result<(), StoreError> {
    let m = Manifest::read(layout)?;
    if m.schema_version != crate::sweep::tables::TABLE_SCHEMA_VERSION {
        return Err(StoreError::NotADataset(format!(
            "{} holds dataset tables v{}; this gearsweep writes v{} (other columns): use another --out",
            layout.root.display(),
            m.schema_version,
            crate::sweep::tables::TABLE_SCHEMA_VERSION
        )));
    }
    if m.spec_hash != plan.spec_hash() {
        return Err(StoreError::WrongSweep {
            dir: layout.root.display().to_string(),
            name: m.name,
            hash: m.spec_hash,
        });
    }
    let dir = layout.root.display().to_string();
    if m.batch_size != plan.output().batch_size {
        return Err(StoreError::LayoutMismatch {
            dir,
            what: "output.batch_size".into(),
            dataset: m.batch_size.to_string(),
            this: plan.output().batch_size.to_string(),
            how: format!(
                "set `batch_size = {}` in [output] of the sweep file to continue this dataset, or use another --out",
                m.batch_size
            ),
        });
    }
    match m.shard_count {
        Some(n) if n != shard_count => Err(StoreError::LayoutMismatch {
            dir,
            what: "shard count".into(),
            dataset: n.to_string(),
            this: shard_count.to_string(),
            how: format!(
                "run with `--shard I/{n}` (or `--shards {n}`) to continue this dataset, or use another --out"
            ),
        }),
        _ => Ok(()),
    }
}

/// A folder without a manifest may be used for a new dataset if it is absent, empty, or holds
/// only what another shard creating the same dataset right now writes (its folders, and its
/// frozen spec once renamed in, its frozen inputs); `.logs` and `.slurm` are written by `gearsweep slurm` before
/// the first task runs.
fn check_new_folder(layout: &Layout) -> Result<(), StoreError> {
    const OURS: [&str; 12] = [
        "runs",
        "spectra",
        "timeseries",
        ".staging",
        ".status",
        ".quarantine",
        ".checksums",
        ".logs",
        ".slurm",
        "sweep.toml",
        "sweep.json",
        super::INPUTS_DIR,
    ];
    if !layout.root.exists() {
        return Ok(());
    }
    for e in fs::read_dir(&layout.root).map_err(io_err(&layout.root))? {
        let e = e.map_err(io_err(&layout.root))?;
        if !OURS.contains(&e.file_name().to_string_lossy().as_ref()) {
            return Err(StoreError::NotADataset(format!(
                "{} exists, is not empty and is not a gearsweep dataset (it holds `{}`); use another --out",
                layout.root.display(),
                e.file_name().to_string_lossy()
            )));
        }
    }
    Ok(())
}

/// Remove staging files older than [`ORPHAN_AGE`]: temporary files of processes killed while
/// writing (best effort; a younger file may belong to a live process).
fn remove_old_staging(layout: &Layout) {
    let Ok(rd) = fs::read_dir(layout.staging()) else {
        return;
    };
    for e in rd.flatten() {
        let old = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age > ORPHAN_AGE);
        if old {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// Commit one batch of runs (ordered by grid index): spectra and time-series parts first, then
/// the batch's checksum record ([`BatchRecord`]), the runs part last.
pub fn commit_batch(
    layout: &Layout,
    s: &Schemas,
    name: &str,
    recs: &[&RunRecord],
) -> Result<(), StoreError> {
    let enc = |source: EncodeError| StoreError::Encode {
        path: name.to_string(),
        source,
    };
    let mut record = BatchRecord {
        part: name.to_string(),
        ..Default::default()
    };
    for kind in TableKind::COMMIT_ORDER {
        let batch = match kind {
            TableKind::Runs => Some(encode_runs(s, recs).map_err(enc)?),
            k => encode_channels(s, k, recs).map_err(enc)?,
        };
        let dest = layout.table(kind).join(name);
        match batch {
            Some(b) => {
                let bytes = parquet_bytes(s, kind, &[b], &[]).map_err(enc)?;
                record
                    .tables
                    .insert(kind.as_str().into(), PartSum::of(&bytes));
                if kind == TableKind::Runs {
                    write_record(layout, &record)?;
                }
                commit_file(layout, &dest, &bytes)?;
            }
            None => {
                // A stale part of that name (an earlier attempt with channels) must not stay.
                if dest.exists() {
                    fs::remove_file(&dest).map_err(io_err(&dest))?;
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn part_names_round_trip_and_sort_by_shard_then_index() {
        let n = part_name(3, 17, 1088, 1151);
        assert_eq!(parse_part_name(&n), Some((3, 17, 1088, 1151)));
        assert!(part_name(0, 2, 128, 191) < part_name(0, 10, 640, 703));
        assert!(parse_part_name("part-x.parquet").is_none());
        // Spelled otherwise than `part_name` writes it: a stray copy, not a part.
        assert!(parse_part_name("part-s0-b17-g1088-1151.parquet").is_none());
        assert!(parse_part_name(&format!("{n}.bak")).is_none());
        assert!(parse_part_name(&n.replace("-g", "-g+")).is_none());
    }
}
