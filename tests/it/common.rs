//! Shared helpers: run the binary, write temp system and sweep files, read a dataset's
//! Parquet tables back.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use arrow::array::{Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// Path of the compiled binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearsweep"))
}

/// Repository root (where `sweeps/` lives).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped system file.
pub fn system(name: &str) -> PathBuf {
    root().join("sweeps/systems").join(name)
}

/// Run the binary with `args`, return its output.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

/// Run and parse stdout as JSON, asserting success.
pub fn run_json(args: &[&str]) -> serde_json::Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Write `text` as `name` into `dir` and return its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write temp file");
    p
}

/// The paper system's text with `from` replaced by `to` (asserting `from` occurs).
pub fn paper_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(system("paper-l-ring.toml")).expect("read paper system");
    assert!(text.contains(from), "`{from}` not in paper-l-ring.toml");
    text.replacen(from, to, 1)
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// The shipped paper system (`sweeps/systems/paper-l-ring.toml`, read from disk) with `sets`
/// (key path, TOML value) applied; the files it names come from the shipped copies.
pub fn paper_system(sets: &[(&str, &str)]) -> gearsweep::model::system::System {
    let text = std::fs::read_to_string(system("paper-l-ring.toml")).unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    gearsweep::model::system::System::from_toml_str_with_sets(
        "paper-l-ring.toml",
        &text,
        &sets,
        &gearsweep::model::samples::embedded,
    )
    .unwrap()
}

/// Write a sweep of `system` with `body` (the sweep file after its `name` and `system` lines)
/// into `dir/name.toml` and run it into `dir/name` on 2 threads; returns the dataset folder.
pub fn run_sweep_of(dir: &Path, name: &str, system: &Path, body: &str) -> PathBuf {
    let sweep = write(
        dir,
        &format!("{name}.toml"),
        &format!(
            "name = \"{name}\"\nsystem = \"{}\"\n{body}",
            system.display()
        ),
    );
    let out = dir.join(name);
    let o = run(&[
        "run",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
        "--quiet",
    ]);
    assert!(
        o.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// The shipped paper system's path as text.
pub fn paper_file() -> String {
    system("paper-l-ring.toml").display().to_string()
}

/// Run the binary with `args`, assert success, return its stdout.
pub fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Start the binary with `args` (output discarded), SIGKILL it after `after` unless it has
/// ended by then, and wait for it; true when it was killed.
pub fn run_killed_after(args: &[&str], after: Duration) -> bool {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let killed = child.try_wait().unwrap().is_none();
    if killed {
        child.kill().unwrap(); // SIGKILL
    }
    child.wait().unwrap();
    killed
}

/// A sweep file in `dir` with the paper system as base.
pub fn sweep_file(dir: &Path, name: &str, body: &str) -> PathBuf {
    write(
        dir,
        name,
        &format!("name = \"{name}\"\nsystem = \"{}\"\n{body}", paper_file()),
    )
}

/// `p` as text (the tests' paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The record batches of one Parquet file and its footer's key–value metadata.
pub fn read_batches(path: &Path) -> (Vec<RecordBatch>, Vec<(String, String)>) {
    let f = std::fs::File::open(path).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|v| {
            v.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    (b.build().unwrap().map(|r| r.unwrap()).collect(), kv)
}

/// The `*.parquet` files of `dir/table`, sorted (none when the folder is missing).
pub fn parts(dir: &Path, table: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join(table))
        .map(|rd| {
            rd.map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// grid_index → (every column but the execution columns `shard`, `wall_time_s` and
/// `finished_at`, as text) over all runs parts;
/// panics on a duplicate grid index.
pub fn runs_rows(dir: &Path) -> BTreeMap<i64, String> {
    let mut out = BTreeMap::new();
    for p in parts(dir, "runs") {
        let (batches, _) = read_batches(&p);
        for b in batches {
            let gi = b
                .column_by_name("grid_index")
                .unwrap()
                .as_any()
                .downcast_ref::<Int64Array>()
                .unwrap()
                .clone();
            for r in 0..b.num_rows() {
                let mut row = String::new();
                for (f, c) in b.schema().fields().iter().zip(b.columns()) {
                    if gearsweep::sweep::tables::EXECUTION_COLUMNS.contains(&f.name().as_str()) {
                        continue;
                    }
                    row.push_str(&format!("{}={:?};", f.name(), c.slice(r, 1)));
                }
                let g = gi.value(r);
                assert!(
                    out.insert(g, row).is_none(),
                    "grid index {g} appears twice ({})",
                    p.display()
                );
            }
        }
    }
    out
}

/// Column `name` of batch `b` as the array type `A` (panics if absent or of another type).
pub fn column<A: Clone + 'static>(b: &RecordBatch, name: &str) -> A {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .as_any()
        .downcast_ref::<A>()
        .unwrap_or_else(|| panic!("column {name} has another type"))
        .clone()
}

/// (grid_index, channel, planet) → row text over all spectra parts; panics on duplicates.
pub fn spectra_rows(dir: &Path) -> BTreeMap<(i64, String, i64), String> {
    let mut out = BTreeMap::new();
    for p in parts(dir, "spectra") {
        for b in read_batches(&p).0 {
            let gi = column::<Int64Array>(&b, "grid_index");
            let ch = column::<StringArray>(&b, "channel");
            let pl = column::<Int64Array>(&b, "planet");
            for r in 0..b.num_rows() {
                let row: String = b
                    .columns()
                    .iter()
                    .map(|c| format!("{:?};", c.slice(r, 1)))
                    .collect();
                let k = (gi.value(r), ch.value(r).to_string(), pl.value(r));
                assert!(
                    out.insert(k.clone(), row).is_none(),
                    "spectra row {k:?} twice"
                );
            }
        }
    }
    out
}

/// `gearsweep status DIR --json` with `extra` flags, asserting success.
pub fn status_json(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["status", s(dir), "--json"];
    args.extend_from_slice(extra);
    run_json(&args)
}

/// Solver settings that make a run cheap (a coarse step and a short transient): these tests
/// exercise the engine with the real solver, not the physics, so accuracy is not the point.
pub const CHEAP: &str = "[set]\n\"solver.transient_decay\" = 0.5\n\"solver.steps_per_mesh_cycle\" = 8\n\"solver.steps_per_mode_period\" = 3\n";
