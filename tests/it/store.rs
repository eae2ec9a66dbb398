//! Dataset integrity under faults: layouts that would duplicate runs are refused, compaction
//! never drops a run, stray files, damaged or missing parts of every table and flipped bits are
//! reported by `status` and recovered by `run` / `compact`. After every documented recovery
//! the folder, read as the strictest glob reader does (every `*.parquet` file in a table
//! folder, dot-files included; any other file is an error), holds every run exactly once with
//! the values of an uninterrupted `--threads 1` run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use arrow::array::{Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::common::*;

const TABLES: [&str; 3] = ["runs", "spectra", "timeseries"];

/// 12 cheap runs with the time-series table, `batch_size = B`.
fn sweep(dir: &Path, name: &str, batch: u64) -> PathBuf {
    write(
        dir,
        name,
        &format!(
            "name = \"store\"\nsystem = \"{}\"\n[axes]\n\"operating.sun_speed_rpm\" = {{ from = 3100, to = 4200, step = 100 }}\n{CHEAP}[output]\ntimeseries = true\ntimeseries_decimation = 16\nbatch_size = {batch}\n",
            system("paper-l-ring.toml").display()
        ),
    )
}

/// Row key: (grid_index, channel, planet); runs rows have channel "" and planet 0.
type Key = (i64, String, i64);

/// Every row of a table as a glob reader sees it (every `*.parquet` file, dot-files included),
/// keyed, as text without the `shard` and `wall_time` columns; panics on a file that is not
/// Parquet (pyarrow and pandas fail on it) and on a row seen twice.
fn glob_rows(dir: &Path, table: &str) -> BTreeMap<Key, String> {
    let mut out = BTreeMap::new();
    let Ok(rd) = std::fs::read_dir(dir.join(table)) else {
        return out;
    };
    let mut files: Vec<PathBuf> = rd.map(|e| e.unwrap().path()).collect();
    files.sort();
    for p in files {
        assert!(
            p.extension().is_some_and(|e| e == "parquet"),
            "{} is not a part: a reader of {table}/ fails on it",
            p.display()
        );
        let f = std::fs::File::open(&p).unwrap();
        let r = ParquetRecordBatchReaderBuilder::try_new(f)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .build()
            .unwrap();
        for b in r {
            let b = b.unwrap();
            let col = |n: &str| b.column_by_name(n).cloned();
            let gi = col("grid_index").unwrap();
            let gi = gi.as_any().downcast_ref::<Int64Array>().unwrap();
            let ch = col("channel");
            let pl = col("planet");
            for i in 0..b.num_rows() {
                let key = (
                    gi.value(i),
                    ch.as_ref().map_or(String::new(), |c| {
                        c.as_any()
                            .downcast_ref::<StringArray>()
                            .unwrap()
                            .value(i)
                            .to_string()
                    }),
                    pl.as_ref().map_or(0, |c| {
                        c.as_any().downcast_ref::<Int64Array>().unwrap().value(i)
                    }),
                );
                let mut row = String::new();
                for (f, c) in b.schema().fields().iter().zip(b.columns()) {
                    // The execution columns depend on when and where a run was computed.
                    if !gearsweep::sweep::tables::EXECUTION_COLUMNS.contains(&f.name().as_str()) {
                        row.push_str(&format!("{}={:?};", f.name(), c.slice(i, 1)));
                    }
                }
                assert!(
                    out.insert(key.clone(), row).is_none(),
                    "{table}: row {key:?} appears twice ({})",
                    p.display()
                );
            }
        }
    }
    out
}

type Rows = Vec<BTreeMap<Key, String>>;

fn all_rows(dir: &Path) -> Rows {
    TABLES.iter().map(|t| glob_rows(dir, t)).collect()
}

/// The uninterrupted `--threads 1` reference dataset of `f` in `dir/ref`, and its rows.
fn reference(dir: &Path, f: &Path) -> (PathBuf, Rows) {
    let r = dir.join("ref");
    ok(&["run", s(f), "--out", s(&r), "--threads", "1", "-q"]);
    let rows = all_rows(&r);
    assert_eq!(rows[0].len(), 12);
    assert!(!rows[1].is_empty() && !rows[2].is_empty());
    (r, rows)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

fn part_files(dir: &Path, table: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join(table))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn a_run_with_another_batch_size_or_shard_split_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (f4, f3) = (
        sweep(dir.path(), "b4.toml", 4),
        sweep(dir.path(), "b3.toml", 3),
    );
    let (_, want) = reference(dir.path(), &f4);
    // Another batch size (same spec hash) into a dataset: refused, nothing written.
    let out = dir.path().join("batch");
    ok(&["run", s(&f4), "--out", s(&out), "-q"]);
    let o = run(&["run", s(&f3), "--out", s(&out), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("output.batch_size is 3 here but 4") && err.contains("batch_size = 4"),
        "{err}"
    );
    assert_eq!(all_rows(&out), want);
    // Overlapping shard splits: --shard 1/3 into a dataset split in 2 is refused.
    let out = dir.path().join("split");
    ok(&["run", s(&f4), "--out", s(&out), "--shard", "0/2", "-q"]);
    let o = run(&["run", s(&f4), "--out", s(&out), "--shard", "1/3", "-q"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("shard count is 3 here but 2"), "{err}");
    assert!(err.contains("--shard I/2"), "{err}");
    ok(&["run", s(&f4), "--out", s(&out), "--shard", "1/2", "-q"]);
    assert_eq!(all_rows(&out), want);
    // Both layouts started at once on a fresh folder: the first manifest wins, the other
    // process stops with exit 2, and no run is held twice.
    let out = dir.path().join("concurrent");
    let spawn = |f: &Path| {
        Command::new(env!("CARGO_BIN_EXE_gearsweep"))
            .args(["run", s(f), "--out", s(&out), "-q"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(&f4), spawn(&f3));
    let codes: Vec<Option<i32>> = [a, b]
        .into_iter()
        .map(|c| c.wait_with_output().unwrap().status.code())
        .collect();
    assert!(
        codes.contains(&Some(0)) && codes.contains(&Some(2)),
        "{codes:?}"
    );
    let got = all_rows(&out);
    assert_eq!(got[0].len(), 12);
    for (t, (g, w)) in got.iter().zip(&want).enumerate() {
        for (k, v) in g {
            assert_eq!(Some(v), w.get(k), "{} {k:?}", TABLES[t]);
        }
    }
}

/// Overlapping parts (as two concurrent runs of one shard with different batch sizes left them
/// before such runs were refused): `status` reports the duplicates, `compact --target-rows 10`
/// keeps every run exactly once and deletes nothing it has not rewritten.
#[test]
fn compact_of_overlapping_parts_keeps_every_run_once() {
    // (dataset batch, copied batch, a dataset part deleted first): (2, 4) makes the merged
    // name equal to a source's; (4, 3) leaves partial overlaps (no part covered by another).
    for (mine, theirs, delete) in [(2u64, 4u64, None), (4, 3, Some(1usize))] {
        let dir = tempfile::tempdir().unwrap();
        let fa = sweep(dir.path(), "a.toml", mine);
        let fb = sweep(dir.path(), "b.toml", theirs);
        let (_, want) = reference(dir.path(), &fa);
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        ok(&["run", s(&fa), "--out", s(&a), "-q"]);
        ok(&["run", s(&fb), "--out", s(&b), "-q"]);
        if let Some(k) = delete {
            for t in TABLES {
                std::fs::remove_file(&part_files(&a, t)[k]).unwrap();
            }
        }
        for d in TABLES.iter().chain(&[".checksums"]) {
            copy_dir(&b.join(d), &a.join(d));
        }
        let st = status_json(&a, &[]);
        assert!(st["duplicate_rows"].as_u64().unwrap() > 0, "{st}");
        assert_eq!(st["complete"], false, "{st}");
        assert!(
            st["actions"].to_string().contains("gearsweep compact"),
            "{st}"
        );
        let text = ok(&["status", s(&a)]);
        assert!(
            !text.lines().any(|l| l == "complete") && text.contains("duplicate"),
            "{text}"
        );
        ok(&["compact", s(&a), "--target-rows", "10"]);
        assert_eq!(all_rows(&a), want, "batch {mine} with {theirs}");
        let st = status_json(&a, &["--verify"]);
        assert_eq!(st["complete"], true, "{st}");
        assert_eq!(st["duplicate_rows"], 0, "{st}");
    }
}

#[test]
fn stray_files_are_reported_and_moved_out_by_compact() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep(dir.path(), "s.toml", 4);
    let (r, want) = reference(dir.path(), &f);
    let runs = part_files(&r, "runs");
    std::fs::write(r.join("runs/notes.txt"), "hand-written notes\n").unwrap();
    std::fs::copy(&runs[0], r.join("runs/.copy.parquet")).unwrap();
    std::fs::copy(&runs[1], r.join("runs/backup-2026.parquet")).unwrap();
    let sp = part_files(&r, "spectra");
    std::fs::copy(&sp[0], r.join("spectra/part-s0-b0-g0-3.parquet")).unwrap();
    let st = status_json(&r, &[]);
    let mut stray: Vec<String> = st["stray_files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    stray.sort();
    assert_eq!(
        stray,
        [
            "runs/.copy.parquet",
            "runs/backup-2026.parquet",
            "runs/notes.txt",
            "spectra/part-s0-b0-g0-3.parquet"
        ],
        "{st}"
    );
    assert_eq!(st["complete"], false);
    assert_eq!(
        st["tables"]["spectra"]["stray"][0],
        "part-s0-b0-g0-3.parquet"
    );
    let text = ok(&["status", s(&r)]);
    assert!(text.contains("stray: runs/notes.txt"), "{text}");
    assert!(
        text.contains("action:") && text.contains("compact"),
        "{text}"
    );
    // A `run` leaves the user's files alone; `compact` moves them to .quarantine/.
    ok(&["run", s(&f), "--out", s(&r), "-q"]);
    assert!(r.join("runs/notes.txt").exists());
    let out = ok(&["compact", s(&r)]);
    assert!(out.contains("moved stray file"), "{out}");
    assert_eq!(all_rows(&r), want);
    assert_eq!(status_json(&r, &[])["complete"], true);
    let q = std::fs::read_dir(r.join(".quarantine")).unwrap().count();
    assert_eq!(q, 4, "the stray files are kept in .quarantine/");
}

/// A deleted and a truncated part of each table: `status` names them, `compact` quarantines
/// them (exit 0), the next `run` recomputes their runs.
#[test]
fn deleted_and_truncated_parts_of_every_table_are_found_and_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep(dir.path(), "d.toml", 1);
    let (r, want) = reference(dir.path(), &f);
    let damage = |d: &Path| {
        // One run per batch: batch 2k + 1 of table k deleted, batch 2k truncated (six distinct
        // batches).
        for (k, t) in TABLES.iter().enumerate() {
            let p = part_files(d, t);
            std::fs::remove_file(&p[2 * k + 1]).unwrap();
            let bytes = std::fs::read(&p[2 * k]).unwrap();
            std::fs::write(&p[2 * k], &bytes[..bytes.len() - 100]).unwrap();
        }
    };
    let c = dir.path().join("c");
    copy_dir(&r, &c);
    damage(&r);
    damage(&c);
    let st = status_json(&r, &[]);
    assert_eq!(st["complete"], false, "{st}");
    assert_eq!(st["missing"], 6, "{st}");
    for t in ["spectra", "timeseries"] {
        let d = &st["tables"][t];
        assert_eq!(d["missing_parts"], 1, "{t}: {st}");
        let problems = d["damaged"].to_string();
        assert!(
            problems.contains("\"missing\"") && problems.contains("\"length\""),
            "{t}: {st}"
        );
    }
    assert!(
        st["tables"]["runs"]["damaged"]
            .to_string()
            .contains("length")
    );
    // compact: exit 0, the damaged batches quarantined, the rest merged.
    let out = ok(&["compact", s(&c)]);
    assert!(out.contains("quarantined damaged part"), "{out}");
    let got = all_rows(&c);
    assert_eq!(got[0].len(), 12 - 6);
    for (g, w) in got.iter().zip(&want) {
        for (k, v) in g {
            assert_eq!(Some(v), w.get(k));
        }
    }
    for d in [&r, &c] {
        ok(&["run", s(&f), "--out", s(d), "-q"]);
        assert_eq!(all_rows(d), want);
        assert_eq!(status_json(d, &["--verify"])["complete"], true);
    }
}

/// One flipped bit in a runs part and one in a spectra part: only hashing finds them
/// (`status --verify`, every `compact`, a `run` for its shard's parts); compact does not copy
/// them on, the next `run` recomputes them.
#[test]
fn a_flipped_bit_is_found_by_the_checksum_and_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep(dir.path(), "b.toml", 2);
    let (r, want) = reference(dir.path(), &f);
    let flip = |p: &Path| {
        let mut b = std::fs::read(p).unwrap();
        let i = b.len() / 3; // inside the column chunks, before the footer
        b[i] ^= 0x10;
        std::fs::write(p, b).unwrap();
    };
    flip(&part_files(&r, "runs")[1]);
    flip(&part_files(&r, "spectra")[4]);
    let c = dir.path().join("c");
    copy_dir(&r, &c);
    let st = status_json(&r, &["--verify"]);
    assert_eq!(st["verified"], "blake3");
    let damaged = st["damaged"].as_array().unwrap();
    assert_eq!(damaged.len(), 2, "{st}");
    assert!(damaged.iter().all(|d| d["problem"] == "checksum"), "{st}");
    assert_eq!(st["complete"], false);
    ok(&["compact", s(&c)]);
    let got = all_rows(&c);
    assert_eq!(got[0].len(), 8, "two batches of 2 runs quarantined");
    for (g, w) in got.iter().zip(&want) {
        for (k, v) in g {
            assert_eq!(Some(v), w.get(k), "a flipped value was copied on");
        }
    }
    for d in [&r, &c] {
        ok(&["run", s(&f), "--out", s(d), "-q"]);
        assert_eq!(all_rows(d), want);
        assert_eq!(status_json(d, &["--verify"])["complete"], true);
    }
}

/// Disk full, injected as a file-size limit (`ulimit -f`: the write that crosses it fails and
/// the process is killed by SIGXFSZ, as a full disk stops a run in the middle of a part):
/// what is committed is valid, and the rerun completes the dataset.
#[test]
fn disk_full_then_resume_equals_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep(dir.path(), "full.toml", 2);
    let (r, want) = reference(dir.path(), &f);
    // A file-size limit just below the largest part: the smaller parts commit, the write of
    // the largest fails (the limit is per file, in 512-byte blocks).
    let largest = TABLES
        .iter()
        .flat_map(|t| part_files(&r, t))
        .map(|p| std::fs::metadata(p).unwrap().len())
        .max()
        .unwrap();
    let blocks = (largest - 1) / 512;
    let out = dir.path().join("full");
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f {blocks}; exec \"$0\" run \"$1\" --out \"$2\" --threads 1 -q"
        ))
        .args([env!("CARGO_BIN_EXE_gearsweep"), s(&f), s(&out)])
        .output()
        .unwrap();
    assert!(!o.status.success(), "the limit must stop the run");
    let got = all_rows(&out);
    assert!(got[0].len() < 12, "{} runs committed", got[0].len());
    for (g, w) in got.iter().zip(&want) {
        for (k, v) in g {
            assert_eq!(Some(v), w.get(k));
        }
    }
    ok(&["run", s(&f), "--out", s(&out), "-q"]);
    assert_eq!(all_rows(&out), want);
    assert_eq!(status_json(&out, &["--verify"])["complete"], true);
}
