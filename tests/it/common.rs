//! Shared helpers: run the binary, write temp system files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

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
