//! Part checksums: one record per committed batch in `.checksums/` at the dataset root (outside
//! the table folders, so no reader's glob or directory scan sees it), holding the byte length
//! and blake3 hash of each of the batch's parts.
//!
//! A record is named `{part name}.{blake3 of the runs part}.json` and is placed durably after
//! the batch's channel parts and before its runs part, so every committed runs part has a
//! record (datasets written without records read as "unverified"). The runs hash in the name
//! keeps two processes committing the same batch at once from overwriting each other's record:
//! whichever runs part lands last finds its own record. The record lists the channel parts the
//! batch committed (`spectra`, `timeseries`, each absent when the batch had none), so a deleted,
//! truncated or altered channel part is found from its runs part.

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::io::{self, Read};
use std::path::{Path, PathBuf};

use super::commit::place;
use super::{Layout, StoreError, io_err};
use crate::sweep::tables::TableKind;

/// Length and hash of one part file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PartSum {
    /// File length (bytes).
    pub bytes: u64,
    /// Hex blake3 of the whole file.
    pub blake3: String,
}

impl PartSum {
    /// The sum of `bytes`.
    pub fn of(bytes: &[u8]) -> Self {
        Self {
            bytes: bytes.len() as u64,
            blake3: blake3::hash(bytes).to_hex().to_string(),
        }
    }

    /// The sum of the file at `path` (streamed).
    pub fn of_file(path: &Path) -> io::Result<Self> {
        let mut f = fs::File::open(path)?;
        let mut h = blake3::Hasher::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut n = 0u64;
        loop {
            let k = f.read(&mut buf)?;
            if k == 0 {
                break;
            }
            h.update(&buf[..k]);
            n += k as u64;
        }
        Ok(Self {
            bytes: n,
            blake3: h.finalize().to_hex().to_string(),
        })
    }
}

/// The record of one committed batch: the sums of its parts by table name.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BatchRecord {
    /// Part name (the same in every table).
    pub part: String,
    /// Sums by table (`runs`, and `spectra` / `timeseries` when the batch committed them).
    pub tables: BTreeMap<String, PartSum>,
}

impl BatchRecord {
    /// The sum recorded for table `t`, if the batch committed a part there.
    pub fn get(&self, t: TableKind) -> Option<&PartSum> {
        self.tables.get(t.as_str())
    }
}

/// The folder of the records.
pub fn checksum_dir(layout: &Layout) -> PathBuf {
    layout.root.join(".checksums")
}

/// File name of the record of `rec` (part name, runs hash).
fn record_name(rec: &BatchRecord) -> String {
    let h = rec.get(TableKind::Runs).map_or("", |s| s.blake3.as_str());
    format!("{}.{h}.json", rec.part)
}

/// Place the record of a batch (before its runs part is renamed in; fsynced, its folder not:
/// see [`place`]).
pub fn write_record(layout: &Layout, rec: &BatchRecord) -> Result<(), StoreError> {
    let dir = checksum_dir(layout);
    fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let text = serde_json::to_string(rec).expect("record serialises");
    place(layout, &dir.join(record_name(rec)), text.as_bytes(), false)
}

/// One record file on disk.
#[derive(Debug, Clone)]
pub struct RecordFile {
    /// Path of the record.
    pub path: PathBuf,
    /// Its content (`None` if it could not be read or parsed).
    pub record: Option<BatchRecord>,
}

/// Every record, by part name.
pub fn read_records(layout: &Layout) -> Result<HashMap<String, Vec<RecordFile>>, StoreError> {
    let dir = checksum_dir(layout);
    let mut out: HashMap<String, Vec<RecordFile>> = HashMap::new();
    let rd = match fs::read_dir(&dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(io_err(&dir)(e)),
    };
    for e in rd {
        let e = e.map_err(io_err(&dir))?;
        let n = e.file_name().to_string_lossy().to_string();
        let Some(part) = n
            .split_once(".parquet.")
            .map(|(p, _)| format!("{p}.parquet"))
        else {
            continue;
        };
        let record = fs::read_to_string(e.path())
            .ok()
            .and_then(|t| serde_json::from_str::<BatchRecord>(&t).ok())
            .filter(|r| r.part == part);
        out.entry(part).or_default().push(RecordFile {
            path: e.path(),
            record,
        });
    }
    Ok(out)
}

/// Remove every record of part `name` except `keep` (best effort on a vanished file).
pub fn remove_records(
    records: &[RecordFile],
    keep: Option<&Path>,
) -> Result<Vec<String>, StoreError> {
    let mut removed = Vec::new();
    for r in records {
        if Some(r.path.as_path()) == keep {
            continue;
        }
        match fs::remove_file(&r.path) {
            Ok(()) => removed.push(r.path.display().to_string()),
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(io_err(&r.path)(e)),
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_names_carry_the_part_and_the_runs_hash() {
        let mut rec = BatchRecord {
            part: "part-s00000-b000000000-g000000000000-000000000003.parquet".into(),
            ..Default::default()
        };
        rec.tables.insert("runs".into(), PartSum::of(b"abc"));
        let n = record_name(&rec);
        assert!(n.starts_with(&rec.part), "{n}");
        assert!(
            n.contains(&blake3::hash(b"abc").to_hex().to_string()),
            "{n}"
        );
        assert_eq!(rec.get(TableKind::Runs).unwrap().bytes, 3);
        assert!(rec.get(TableKind::Spectra).is_none());
    }
}
