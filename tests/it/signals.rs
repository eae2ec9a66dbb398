//! `gearsweep run` under SIGTERM, SIGINT and SIGUSR1: the run stops taking runs, commits every
//! finished one (those of unfinished batches too), exits 75 with "resume with the same
//! command", and the resumed dataset equals an uninterrupted run.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// The `N computed now` of `run`'s summary line.
fn computed_now(stdout: &str) -> usize {
    let (head, _) = stdout.split_once(" computed now").expect("a summary line");
    head.rsplit(' ').next().unwrap().parse().unwrap()
}

#[test]
fn a_signal_commits_every_finished_run_and_the_same_command_resumes() {
    let dir = tempfile::tempdir().unwrap();
    // Batches of 7 on 2 threads: a signal almost always finds a batch half done. The sweep
    // file says 4 shards; the runs here are one shard of one.
    let f = sweep_file(
        dir.path(),
        "signals.toml",
        &format!(
            "[axes]\n\"planets.count\" = [3, 4, 5]\n\"operating.sun_speed_rpm\" = {{ from = 3000, to = 9900, step = 10 }}\n[output]\nbatch_size = 7\nshards = 4\n{CHEAP}\"planets.enforce_assembly\" = false\n"
        ),
    );
    let reference = dir.path().join("ref");
    let out = run(&["run", s(&f), "--out", s(&reference), "--threads", "1", "-q"]);
    assert!(out.status.success());
    let want = runs_rows(&reference);
    let out_dir = dir.path().join("out");
    for sig in ["TERM", "INT", "USR1"] {
        let before = runs_rows(&out_dir).len();
        let child = Command::new(env!("CARGO_BIN_EXE_gearsweep"))
            .args(["run", s(&f), "--out", s(&out_dir), "--threads", "2", "-q"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for this invocation's first committed batch, then signal.
        let t0 = Instant::now();
        while runs_rows(&out_dir).len() == before && t0.elapsed() < Duration::from_secs(120) {
            std::thread::sleep(Duration::from_millis(20));
        }
        let k = Command::new("kill")
            .args([&format!("-{sig}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let o = child.wait_with_output().unwrap();
        let (stdout, stderr) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        assert_eq!(o.status.code(), Some(75), "SIG{sig}: {stdout}{stderr}");
        assert!(
            stderr.contains(&format!("interrupted by SIG{sig}"))
                && stderr.contains("resume with the same command"),
            "{stderr}"
        );
        // Nothing finished is lost: every run this invocation computed is committed, each
        // once (runs_rows panics on a duplicate) and equal to the uninterrupted run's.
        let got = runs_rows(&out_dir);
        assert_eq!(
            got.len(),
            before + computed_now(&stdout),
            "SIG{sig}: {stdout}"
        );
        assert!(got.len() < want.len(), "SIG{sig} came after the end");
        for (g, row) in &got {
            assert_eq!(row, &want[g], "grid index {g} differs after SIG{sig}");
        }
        // `status` judges by the shards that ran (one, the whole grid), not by the sweep
        // file's `[output] shards = 4`.
        let st = status_json(&out_dir, &[]);
        assert_eq!(st["shards"].as_array().unwrap().len(), 1, "{st}");
        assert_eq!(st["array"], "0", "{st}");
    }
    let out = run(&["run", s(&f), "--out", s(&out_dir), "--threads", "2", "-q"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(runs_rows(&out_dir), want);
    assert_eq!(spectra_rows(&out_dir), spectra_rows(&reference));
    assert_eq!(status_json(&out_dir, &[])["complete"], true);
}
