//! The sweep engine end to end: `plan`, `run`, `status`, `compact` on real sweep files, the
//! Parquet read back with the parquet crate's Arrow reader.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::common::*;

const GRID: &str = concat!(
    "[axes]\n\"planets.count\" = [3, 5]\n\"operating.sun_speed_rpm\" = { from = 3100, to = 5000, step = 100 }\n",
    "[set]\n\"solver.transient_decay\" = 0.5\n\"solver.steps_per_mesh_cycle\" = 8\n\"solver.steps_per_mode_period\" = 3\n",
    "[output]\nbatch_size = 4\n"
);

#[test]
fn plan_counts_runs_axes_and_shards() {
    let v = run_json(&[
        "plan",
        s(&root().join("sweeps/quick.toml")),
        "--json",
        "--shards",
        "5",
    ]);
    assert_eq!(v["total_runs"], 92);
    assert_eq!(v["axes"][0]["values"], 2);
    assert_eq!(v["axes"][1]["values"], 2);
    assert_eq!(v["axes"][2]["values"], 23);
    let sh = v["shards"].as_array().unwrap();
    assert_eq!(sh.len(), 5);
    let mut next = 0;
    for (i, x) in sh.iter().enumerate() {
        assert_eq!(x["start"], next);
        assert_eq!(x["start"].as_u64().unwrap(), i as u64 * 92 / 5);
        next = x["end"].as_u64().unwrap();
    }
    assert_eq!(next, 92);
    // The default calibration: a stratified sample of 32 runs (quick.toml's are fast, so only
    // a very slow machine would reach the 10 s budget; it still times at least 3), with its
    // error band.
    let runs = v["calibration"]["runs"].as_u64().unwrap();
    assert!((3..=32).contains(&runs), "{runs} calibration runs");
    assert!(v["estimate"]["wall_seconds_2se"].as_f64().unwrap() >= 0.0);
    assert!(v["estimate"]["disk_bytes"].as_u64().unwrap() > 0);
    assert!(v["estimate"]["wall_seconds"].as_f64().unwrap() >= 0.0);
    let v = run_json(&["plan", s(&root().join("sweeps/paper-fig12.toml")), "--json"]);
    assert_eq!(v["total_runs"], 2 * 3 * 691);
    assert_eq!(v["shards"].as_array().unwrap().len(), 8);
    let v = run_json(&["plan", s(&root().join("sweeps/tolerance.toml")), "--json"]);
    assert_eq!(v["total_runs"], 400);
}

#[test]
fn plan_of_ten_million_runs_is_lazy() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(
        dir.path(),
        "big.toml",
        "[axes]\n\"planets.count\" = [3, 5]\n\"operating.sun_speed_rpm\" = { from = 0.001, to = 5000, step = 0.001 }\n",
    );
    let t = std::time::Instant::now();
    let v = run_json(&["plan", s(&f), "--json", "--shards", "1000"]);
    assert_eq!(v["total_runs"], 10_000_000);
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}

/// (label, sweep body after `name`, expected line, key fragment, rule fragment). `SYS` is the
/// base-system line.
const BAD: &[(&str, &str, usize, &str, &str)] = &[
    ("syntax", "SYS\n[axes\n", 3, "", "syntax"),
    (
        "unknown top-level key",
        "SYS\ncolour = 1\n",
        3,
        "colour",
        "unknown field",
    ),
    (
        "unknown axis key",
        "SYS\n[axes]\n\"planets.cnt\" = [3]\n",
        4,
        "planets.cnt",
        "not a system parameter",
    ),
    (
        "axis not a parameter",
        "SYS\n[axes]\n\"operating.sun_speed_rpm.x\" = [3]\n",
        4,
        "operating.sun_speed_rpm.x",
        "not a system parameter",
    ),
    (
        "wrong value type",
        "SYS\n[axes]\n\"planets.count\" = [\"three\"]\n",
        4,
        "planets.count",
        "wrong type",
    ),
    (
        "mixed value types",
        "SYS\n[axes]\n\"planets.count\" = [3, true]\n",
        4,
        "planets.count",
        "wrong value type",
    ),
    (
        "empty list",
        "SYS\n[axes]\n\"planets.count\" = []\n",
        4,
        "planets.count",
        "at least one value",
    ),
    (
        "empty range",
        "SYS\n[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 50, step = 10 }\n",
        4,
        "operating.sun_speed_rpm",
        "wrong sign",
    ),
    (
        "zero step",
        "SYS\n[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 500, step = 0 }\n",
        4,
        "step",
        "zero",
    ),
    (
        "unknown distribution",
        "SYS\n[random]\nseed = 1\nsamples = 3\n[random.axes]\n\"supports.sun_bearing_n_per_m\" = { distribution = \"gauss\", mean = 1e8, std = 1e7 }\n",
        7,
        "random.axes",
        "unknown variant",
    ),
    (
        "missing base system",
        "[axes]\n\"planets.count\" = [3]\n",
        1,
        "system",
        "missing base system",
    ),
    (
        "base system not found",
        "system = \"no/such/system.toml\"\n",
        2,
        "system",
        "cannot be read",
    ),
    (
        "duplicate axis",
        "SYS\n[axes]\n\"planets.count\" = [3]\n[[zip]]\n\"planets.count\" = [5]\n\"operating.sun_speed_rpm\" = [100]\n",
        6,
        "planets.count",
        "duplicate axis",
    ),
    (
        "zip lengths",
        "SYS\n[[zip]]\n\"planets.count\" = [3, 5]\n\"operating.sun_speed_rpm\" = [100]\n",
        5,
        "operating.sun_speed_rpm",
        "equal lengths",
    ),
    (
        "grid over 10^9",
        "SYS\n[axes]\n\"operating.sun_speed_rpm\" = { from = 0, to = 1000, step = 1e-6 }\n\"planets.count\" = [3, 5]\n",
        3,
        "axes",
        "10^9",
    ),
    (
        "NaN value",
        "SYS\n[axes]\n\"operating.sun_speed_rpm\" = [100.0, nan]\n",
        4,
        "operating.sun_speed_rpm",
        "finite",
    ),
    (
        "NaN in set",
        "SYS\n[set]\n\"operating.sun_speed_rpm\" = nan\n",
        4,
        "operating.sun_speed_rpm",
        "finite",
    ),
    (
        "bad batch size",
        "SYS\n[output]\nbatch_size = 0\n",
        4,
        "output.batch_size",
        "1..=",
    ),
];

#[test]
fn bad_sweep_files_exit_2_with_file_line_key_rule_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (label, body, line, key, rule)) in BAD.iter().enumerate() {
        let text = format!(
            "name = \"bad\"\n{}",
            body.replace("SYS", &format!("system = \"{}\"", paper_file()))
        );
        let f = write(dir.path(), &format!("bad{i}.toml"), &text);
        let out_dir = dir.path().join(format!("out{i}"));
        for cmd in ["plan", "run"] {
            let mut args = vec![cmd, s(&f)];
            if cmd == "run" {
                args.extend(["--out", s(&out_dir)]);
            }
            let out = run(&args);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{label} ({cmd}): {err}");
            assert!(!err.contains("panicked"), "{label}: {err}");
            let loc = format!("bad{i}.toml:{line}:");
            assert!(err.contains(&loc), "{label}: expected `{loc}` in: {err}");
            assert!(err.contains(key), "{label}: expected key `{key}` in: {err}");
            assert!(
                err.contains(rule),
                "{label}: expected rule `{rule}` in: {err}"
            );
            assert!(!out_dir.exists(), "{label}: --out was created");
        }
    }
}

#[test]
fn failed_runs_become_rows_and_the_sweep_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(
        dir.path(),
        "fail.toml",
        &format!(
            "[axes]\n\"planets.count\" = [3, 6]\n\"operating.sun_speed_rpm\" = [3500, 4000, 4500]\n[output]\nbatch_size = 2\n{CHEAP}"
        ),
    );
    let out_dir = dir.path().join("out");
    let out = run(&["run", s(&f), "--out", s(&out_dir), "--threads", "2"]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // stderr is not a terminal here: plain status lines (the first at the start, the last at
    // the end; one every 30 s between).
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("fail.toml shard 0/1: 0/6 runs (0 done before)"),
        "{err}"
    );
    assert!(
        err.contains("fail.toml shard 0/1: 6/6 runs (0 done before), "),
        "{err}"
    );
    assert!(
        err.contains("runs/s, ETA ") && err.contains(", 3 failed"),
        "{err}"
    );
    let rows = runs_rows(&out_dir);
    assert_eq!(rows.len(), 6);
    for (g, row) in &rows {
        if *g < 3 {
            assert!(row.contains("status=StringArray\n[\n  \"ok\",\n]"), "{row}");
        } else {
            assert!(row.contains("\"failed\""), "{row}");
            assert!(row.contains("collide"), "{row}");
        }
    }
    let st = status_json(&out_dir, &[]);
    assert_eq!(st["failed"], 3);
    assert_eq!(st["complete"], true);
    // Rerunning does not retry: failed runs are done runs.
    let out = run(&["run", s(&f), "--out", s(&out_dir)]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 computed now"));
}

#[test]
fn dataset_layout_footer_metadata_and_spectra() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(dir.path(), "grid.toml", GRID);
    let out_dir = dir.path().join("out");
    let out = run(&["run", s(&f), "--out", s(&out_dir), "--threads", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for p in [
        "sweep.toml",
        "sweep.json",
        "runs",
        "spectra",
        "timeseries",
        ".staging",
        ".status",
        ".quarantine",
    ] {
        assert!(out_dir.join(p).exists(), "{p}");
    }
    let frozen = std::fs::read_to_string(out_dir.join("sweep.toml")).unwrap();
    assert!(frozen.contains("spec_hash = "));
    // The sweep names its system by an absolute path: nothing to freeze (docs/SWEEPS.md §3).
    assert!(!out_dir.join("inputs").exists());
    let runs = parts(&out_dir, "runs");
    assert_eq!(runs.len(), 10); // 40 runs, batches of 4
    let (batches, kv) = read_batches(&runs[0]);
    let kv: BTreeMap<_, _> = kv.into_iter().collect();
    assert_eq!(kv["gearsweep.schema_version"], "2");
    assert_eq!(kv["gearsweep.spec_hash"].len(), 64);
    assert_eq!(kv["gearsweep.engine_version"], env!("CARGO_PKG_VERSION"));
    let units: serde_json::Value = serde_json::from_str(&kv["gearsweep.units"]).unwrap();
    assert_eq!(units["operating__sun_speed_rpm"], "rpm");
    assert_eq!(units["f_mesh_hz"], "Hz");
    let schema = batches[0].schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    assert_eq!(
        &names[..8],
        [
            "run_id",
            "grid_index",
            "shard",
            "planets__count",
            "operating__sun_speed_rpm",
            "status",
            "error",
            "warnings"
        ]
    );
    assert_eq!(names[8], "finished_at");
    assert_eq!(
        names.len(),
        9 + gearsweep::sweep::tables::runs_chain().len()
            + gearsweep::post::record::METRIC_COLUMNS.len()
    );
    // Every field names its unit in the Arrow metadata, as the footer's units map does.
    for f in schema.fields() {
        assert_eq!(
            f.metadata().get("unit").map(String::as_str),
            units[f.name()].as_str(),
            "{}",
            f.name()
        );
    }
    assert_eq!(
        schema.field_with_name("f_mesh_hz").unwrap().metadata()["unit"],
        "Hz"
    );
    let meta = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&runs[0]).unwrap())
        .unwrap()
        .metadata()
        .clone();
    let cc = meta.row_group(0).column(0);
    assert!(format!("{:?}", cc.compression()).contains("ZSTD"));
    // Run ids are content hashes: the same system at another grid position has the same id.
    let other = sweep_file(
        dir.path(),
        "swapped.toml",
        &GRID.replace("[3, 5]", "[5, 3]"),
    );
    let out2 = dir.path().join("out2");
    assert!(run(&["run", s(&other), "--out", s(&out2)]).status.success());
    let a = runs_rows(&out_dir);
    let b = runs_rows(&out2);
    let id = |r: &str| r.split(';').next().unwrap().to_string();
    assert_eq!(id(&a[&0]), id(&b[&20]));
    assert_ne!(id(&a[&0]), id(&a[&1]));
    // Rigid ring: relative acceleration and force spectra of planet 1's sun and ring meshes.
    assert_eq!(spectra_rows(&out_dir).len(), 40 * 4);
    // Another sweep into the same folder is refused.
    let out = run(&["run", s(&other), "--out", s(&out_dir)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("belongs to sweep `grid.toml`")
            || String::from_utf8_lossy(&out.stderr).contains("belongs to sweep")
    );
}

#[test]
fn resume_after_deleting_and_damaging_parts() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(dir.path(), "grid.toml", GRID);
    let out_dir = dir.path().join("out");
    assert!(run(&["run", s(&f), "--out", s(&out_dir)]).status.success());
    let full = runs_rows(&out_dir);
    let full_spectra = spectra_rows(&out_dir);
    let runs = parts(&out_dir, "runs");
    std::fs::remove_file(&runs[3]).unwrap();
    // Damage another: truncate it.
    let bytes = std::fs::read(&runs[6]).unwrap();
    std::fs::write(&runs[6], &bytes[..bytes.len() / 2]).unwrap();
    let st = status_json(&out_dir, &[]);
    assert_eq!(st["missing"], 8);
    let out = run(&["run", s(&f), "--out", s(&out_dir), "--resume"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("32 done before, 8 computed now"),
        "{stdout}"
    );
    assert_eq!(runs_rows(&out_dir), full);
    assert_eq!(spectra_rows(&out_dir), full_spectra);
    let q: Vec<_> = std::fs::read_dir(out_dir.join(".quarantine"))
        .unwrap()
        .collect();
    assert_eq!(q.len(), 2, "the damaged runs part and its spectra sibling");
    assert_eq!(status_json(&out_dir, &[])["complete"], true);
    // --resume of a folder without a dataset is bad input.
    let out = run(&[
        "run",
        s(&f),
        "--out",
        s(&dir.path().join("none")),
        "--resume",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn kill_9_at_random_moments_loses_nothing_and_duplicates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(
        dir.path(),
        "kill.toml",
        &format!(
            "[axes]\n\"planets.count\" = [3, 4, 5]\n\"operating.sun_speed_rpm\" = {{ from = 3000, to = 9900, step = 10 }}\n[output]\nbatch_size = 8\n{CHEAP}\"planets.enforce_assembly\" = false\n"
        ),
    );
    let reference = dir.path().join("ref");
    let t0 = std::time::Instant::now();
    let out = run(&["run", s(&f), "--out", s(&reference), "--threads", "1", "-q"]);
    assert!(out.status.success());
    let ref_ms = t0.elapsed().as_millis() as u64;
    let want = runs_rows(&reference);
    let want_spectra = spectra_rows(&reference);
    assert_eq!(want.len(), 3 * 691);
    let out_dir = dir.path().join("out");
    // Deterministic "random" kill moments (SplitMix64 of the attempt), 5–35 % of the time of
    // the uninterrupted single-thread run.
    let mut kills = 0;
    let mut partial = 0;
    for attempt in 0u64..6 {
        let frac = 5 + gearsweep::sweep::rng::splitmix64(attempt) % 31;
        let ms = (ref_ms * frac / 100).max(5);
        let args = ["run", s(&f), "--out", s(&out_dir), "--threads", "2", "-q"];
        if run_killed_after(&args, Duration::from_millis(ms)) {
            kills += 1;
        }
        // The table folders hold committed parts only: temporary files live in `.staging/`,
        // so a reader's `runs/*.parquet` glob never matches a half-written file.
        for t in ["runs", "spectra", "timeseries"] {
            for e in std::fs::read_dir(out_dir.join(t)).into_iter().flatten() {
                let n = e.unwrap().file_name().to_string_lossy().to_string();
                assert!(
                    gearsweep::sweep::store::parse_part_name(&n).is_some(),
                    "{t}/{n} is not a committed part"
                );
            }
        }
        // Whatever is committed is valid and has no duplicate (runs_rows panics on one).
        let got = runs_rows(&out_dir);
        if !got.is_empty() && got.len() < want.len() {
            partial += 1;
        }
        for (g, row) in &got {
            assert_eq!(row, &want[g], "grid index {g} differs after a kill");
        }
    }
    let out = run(&["run", s(&f), "--out", s(&out_dir), "--threads", "2", "-q"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(runs_rows(&out_dir), want);
    assert_eq!(spectra_rows(&out_dir), want_spectra);
    assert_eq!(status_json(&out_dir, &[])["complete"], true);
    eprintln!("kill test: {kills} kills, {partial} partial states checked");
    assert!(
        kills >= 1 && partial >= 1,
        "the kills must interrupt a run ({kills}, {partial})"
    );
}

#[test]
fn shards_run_separately_and_twice_concurrently_equal_one_local_run() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(dir.path(), "grid.toml", GRID);
    let local = dir.path().join("local");
    assert!(
        run(&["run", s(&f), "--out", s(&local), "--threads", "2"])
            .status
            .success()
    );
    let want = runs_rows(&local);
    let want_spectra = spectra_rows(&local);
    let out_dir = dir.path().join("sharded");
    let st = {
        assert!(
            run(&["run", s(&f), "--out", s(&out_dir), "--shard", "0/4"])
                .status
                .success()
        );
        status_json(&out_dir, &["--shards", "4"])
    };
    assert_eq!(st["array"], "1-3");
    assert_eq!(st["shards"][0]["missing"], 0);
    // Shard 1 twice at the same time, shard 2 via SLURM_ARRAY_TASK_ID (count from --shards;
    // SLURM_ARRAY_TASK_COUNT is ignored), shard 3 via JOB_COMPLETION_INDEX.
    let spawn = |args: &[&str], env: &[(&str, &str)]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_gearsweep"));
        c.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
        c.env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX");
        for (k, v) in env {
            c.env(k, v);
        }
        c.spawn().unwrap()
    };
    let a = spawn(
        &[
            "run",
            s(&f),
            "--out",
            s(&out_dir),
            "--shard",
            "1/4",
            "--threads",
            "1",
        ],
        &[],
    );
    let b = spawn(
        &[
            "run",
            s(&f),
            "--out",
            s(&out_dir),
            "--shard",
            "1/4",
            "--threads",
            "2",
        ],
        &[],
    );
    let c = spawn(
        &["run", s(&f), "--out", s(&out_dir), "--shards", "4"],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
        ],
    );
    let d = spawn(
        &["run", s(&f), "--out", s(&out_dir), "--shards", "4"],
        &[("JOB_COMPLETION_INDEX", "3")],
    );
    for ch in [a, b, c, d] {
        let o = ch.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(runs_rows(&out_dir), want);
    assert_eq!(spectra_rows(&out_dir), want_spectra);
    let st = status_json(&out_dir, &["--shards", "4"]);
    assert_eq!(st["complete"], true);
    assert_eq!(st["duplicate_rows"], 0);
    assert_eq!(st["array"], "");
    let text = run(&["status", s(&out_dir), "--shards", "4"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("complete"));
    // An array index without a shard count is bad input.
    let o = Command::new(env!("CARGO_BIN_EXE_gearsweep"))
        .args(["run", s(&f), "--out", s(&out_dir)])
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shards"));
}

#[test]
fn compact_merges_parts_without_changing_values() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(dir.path(), "grid.toml", GRID);
    let out_dir = dir.path().join("out");
    assert!(run(&["run", s(&f), "--out", s(&out_dir)]).status.success());
    let want = runs_rows(&out_dir);
    let want_spectra = spectra_rows(&out_dir);
    assert_eq!(parts(&out_dir, "runs").len(), 10);
    let out = run(&["compact", s(&out_dir), "--target-rows", "16"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(parts(&out_dir, "runs").len(), 3);
    assert_eq!(parts(&out_dir, "spectra").len(), 3);
    assert_eq!(runs_rows(&out_dir), want);
    assert_eq!(spectra_rows(&out_dir), want_spectra);
    assert_eq!(status_json(&out_dir, &[])["complete"], true);
    // A rerun after compaction computes nothing.
    let out = run(&["run", s(&f), "--out", s(&out_dir)]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 computed now"));
}

#[test]
fn interrupted_compaction_is_completed_by_the_next_scan() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(dir.path(), "grid.toml", GRID);
    let out_dir = dir.path().join("out");
    assert!(run(&["run", s(&f), "--out", s(&out_dir)]).status.success());
    let want = runs_rows(&out_dir);
    // Simulate a crash after the merged parts were renamed in but before the sources were
    // deleted: keep copies of the sources, compact, put the copies back.
    let saved: Vec<(PathBuf, Vec<u8>)> = ["runs", "spectra"]
        .iter()
        .flat_map(|t| parts(&out_dir, t))
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    assert!(run(&["compact", s(&out_dir)]).status.success());
    for (p, b) in &saved {
        std::fs::write(p, b).unwrap();
    }
    // Status counts each run once meanwhile; the next run removes the claimed sources.
    let st = status_json(&out_dir, &[]);
    assert_eq!(st["done"], 40);
    let out = run(&["run", s(&f), "--out", s(&out_dir)]);
    assert!(out.status.success());
    assert_eq!(parts(&out_dir, "runs").len(), 1);
    assert_eq!(runs_rows(&out_dir), want);
    assert_eq!(spectra_rows(&out_dir).len(), 40 * 4);
}

#[test]
fn schema_command_prints_table_schemas() {
    let v = run_json(&["schema", "runs"]);
    let metrics = v["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), gearsweep::post::record::METRIC_COLUMNS.len());
    assert_eq!(metrics[0]["name"], "sun_torque_nm");
    assert_eq!(metrics[0]["unit"], "N m");
    let v = run_json(&["schema", "spectra"]);
    assert!(
        v["columns"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["name"] == "frequency_hz")
    );
    assert_eq!(run(&["schema", "nope"]).status.code(), Some(2));
}

#[test]
fn timeseries_table_when_requested() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(
        dir.path(),
        "ts.toml",
        &format!(
            "[axes]\n\"planets.count\" = [3, 5]\n[output]\ntimeseries = true\ntimeseries_decimation = 4\n{CHEAP}"
        ),
    );
    let out_dir = dir.path().join("out");
    assert!(run(&["run", s(&f), "--out", s(&out_dir)]).status.success());
    let ts = parts(&out_dir, "timeseries");
    assert_eq!(ts.len(), 1);
    let (b, _) = read_batches(&ts[0]);
    let names: Vec<String> = b[0]
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(
        names,
        [
            "run_id",
            "grid_index",
            "channel",
            "planet",
            "unit",
            "time_s",
            "revolutions",
            "value"
        ]
    );
    // Force and deflection of every mesh: 2 × 2N channels for N = 3 and N = 5.
    let rows: usize = b.iter().map(|x| x.num_rows()).sum();
    assert_eq!(rows, 4 * 3 + 4 * 5);
}

#[test]
fn all_shards_started_at_once_into_a_fresh_folder() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(dir.path(), "grid.toml", &format!("{GRID}shards = 4\n"));
    let out_dir = dir.path().join("fresh");
    let kids: Vec<_> = (0..4)
        .map(|i| {
            Command::new(env!("CARGO_BIN_EXE_gearsweep"))
                .args(["run", s(&f), "--out", s(&out_dir), "-q"])
                .env_remove("SLURM_ARRAY_TASK_ID")
                .env("JOB_COMPLETION_INDEX", i.to_string())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for k in kids {
        let o = k.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let st = status_json(&out_dir, &[]);
    assert_eq!(st["complete"], true);
    assert_eq!(st["shards"].as_array().unwrap().len(), 4);
}

#[test]
fn inline_system_errors_point_at_the_sweep_file() {
    let dir = tempfile::tempdir().unwrap();
    let sys = std::fs::read_to_string(system("paper-l-ring.toml")).unwrap();
    // Re-root the system file's tables under [system].
    let inline: String = sys
        .lines()
        .map(|l| {
            if let Some(t) = l.strip_prefix('[') {
                format!("[system.{t}")
            } else if l.starts_with("name") || l.starts_with("description") {
                String::new()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let good = format!("name = \"inline\"\n[axes]\n\"planets.count\" = [3, 5]\n{inline}\n");
    let f = write(dir.path(), "inline.toml", &good);
    let v = run_json(&["plan", s(&f), "--json", "--calibrate", "1"]);
    assert_eq!(v["total_runs"], 2);
    let bad = good.replace("teeth = 48", "teeth = 2");
    let line = bad
        .lines()
        .position(|l| l.starts_with("teeth = 2"))
        .unwrap()
        + 1;
    let f = write(dir.path(), "inline-bad.toml", &bad);
    let out = run(&["plan", s(&f)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("inline-bad.toml:{line}:")), "{err}");
    assert!(err.contains("system.gears.sun.teeth"), "{err}");
}

/// A reader for the YAML subset `gearsweep k8s` writes (block mappings, block sequences of
/// mappings, flow or scalar values, `#` comment lines): every `path = value` leaf, sequence
/// items as `[i]`. Panics on a line that does not fit the indentation structure, so a broken
/// nesting fails the test. (CI also parses the manifest with PyYAML and executes it.)
fn yaml_leaves(text: &str) -> BTreeMap<String, String> {
    let mut stack: Vec<(usize, String)> = vec![(0, String::new())];
    let mut items: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeMap::new();
    let mut pending: Option<(usize, String)> = None;
    for (n, raw) in text.lines().enumerate() {
        let body = raw.trim_start();
        if body.is_empty() || body.starts_with('#') {
            continue;
        }
        let indent = raw.len() - body.len();
        if let Some((above, path)) = pending.take() {
            assert!(indent > above, "line {}: `{raw}` should be nested", n + 1);
            stack.push((indent, path));
        }
        while indent < stack.last().unwrap().0 {
            stack.pop();
        }
        assert_eq!(
            indent,
            stack.last().unwrap().0,
            "line {}: `{raw}` is indented inconsistently",
            n + 1
        );
        let (mut prefix, mut key_indent, mut line) =
            (stack.last().unwrap().1.clone(), indent, body);
        if let Some(rest) = body.strip_prefix("- ") {
            let i = items.entry(prefix.clone()).or_insert(0);
            prefix = format!("{prefix}[{i}]");
            *i += 1;
            key_indent = indent + 2;
            line = rest;
            stack.push((key_indent, prefix.clone()));
        }
        let (k, v) = line
            .split_once(':')
            .unwrap_or_else(|| panic!("line {}: `{raw}` has no key", n + 1));
        assert!(
            !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "./-_".contains(c)),
            "line {}: odd key `{k}`",
            n + 1
        );
        let path = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        match v.trim() {
            "" => pending = Some((key_indent, path)),
            v => assert!(
                out.insert(path.clone(), v.to_string()).is_none(),
                "line {}: `{path}` twice",
                n + 1
            ),
        }
    }
    assert!(pending.is_none(), "the manifest ends with an empty block");
    out
}

#[test]
fn k8s_writes_an_indexed_job_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("job.yaml");
    let out = bin()
        .current_dir(root())
        .args([
            "k8s",
            "sweeps/quick.toml",
            "--out",
            "results/quick",
            "--shards",
            "4",
            "--parallel",
            "2",
            "--image",
            "ghcr.io/example/gearsweep:0.1",
            "--cpu",
            "2",
            "--memory",
            "2Gi",
            "--inputs",
            "volume",
            "--manifest",
            s(&file),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&file).unwrap();
    let y = yaml_leaves(&text);
    let get = |k: &str| {
        y.get(k)
            .map(String::as_str)
            .unwrap_or_else(|| panic!("no `{k}` in {y:#?}"))
    };
    assert_eq!(get("apiVersion"), "\"batch/v1\"");
    assert_eq!(get("kind"), "\"Job\"");
    assert_eq!(get("metadata.name"), "\"gearsweep-quick\"");
    assert_eq!(get("spec.completionMode"), "\"Indexed\"");
    assert_eq!(get("spec.completions"), "4");
    assert_eq!(get("spec.parallelism"), "2");
    assert_eq!(get("spec.backoffLimitPerIndex"), "3");
    assert_eq!(get("spec.podFailurePolicy.rules[0].action"), "\"FailJob\"");
    assert_eq!(
        get("spec.podFailurePolicy.rules[0].onExitCodes.values"),
        "[2]"
    );
    assert_eq!(
        get("spec.podFailurePolicy.rules[1].action"),
        "\"FailIndex\""
    );
    assert_eq!(
        get("spec.podFailurePolicy.rules[1].onExitCodes.values"),
        "[3]"
    );
    let pod = "spec.template.spec";
    assert_eq!(get(&format!("{pod}.restartPolicy")), "\"Never\"");
    let c = format!("{pod}.containers[0]");
    assert_eq!(
        get(&format!("{c}.image")),
        "\"ghcr.io/example/gearsweep:0.1\""
    );
    assert_eq!(
        get(&format!("{c}.command")),
        r#"["gearsweep", "run", "sweeps/quick.toml", "--out", "results/quick", "--shards", "4", "--threads", "2"]"#
    );
    assert_eq!(get(&format!("{c}.resources.limits.cpu")), "\"2\"");
    assert_eq!(get(&format!("{c}.resources.requests.memory")), "\"2Gi\"");
    // The volume the pods share: mounted at the working directory, backed by the claim.
    let mount = get(&format!("{c}.volumeMounts[0].mountPath"));
    assert_eq!(get(&format!("{c}.workingDir")), mount);
    assert_eq!(
        get(&format!("{c}.volumeMounts[0].name")),
        get(&format!("{pod}.volumes[0].name"))
    );
    assert_eq!(
        get(&format!("{pod}.volumes[0].persistentVolumeClaim.claimName")),
        "\"gearsweep-data\""
    );
    // No environment entry: Kubernetes sets JOB_COMPLETION_INDEX, which `run` reads.
    assert!(!text.contains("SLURM_ARRAY_TASK_COUNT") && !y.keys().any(|k| k.contains(".env")));
    // Stdout without -o; bad input is exit 2 naming the flag, nothing written.
    let out = bin()
        .current_dir(root())
        .args([
            "k8s",
            "sweeps/quick.toml",
            "--out",
            "r",
            "--shards",
            "2",
            "--image",
            "i:1",
            "--inputs",
            "volume",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        yaml_leaves(&String::from_utf8_lossy(&out.stdout))["spec.parallelism"],
        "2"
    );
    let bad_sweep = write(dir.path(), "bad.toml", "name = \"b\"\n[axes\n");
    for (args, what) in [
        (vec!["--memory", "2GB"], "--memory"),
        (vec!["--shards", "0"], "--shards"),
        (vec!["--cpu", "0"], "--cpu"),
        (vec!["--pvc", "Data_1"], "--pvc"),
        (vec!["--name", "Big Job"], "--name"),
        (vec!["--mount", "data"], "--mount"),
        (vec!["--sweep", s(&bad_sweep)], "bad.toml:2:"),
    ] {
        let target = dir.path().join("bad.yaml");
        let mut a = vec![
            "k8s",
            "sweeps/quick.toml",
            "--out",
            "r",
            "--image",
            "i:1",
            "--manifest",
            s(&target),
        ];
        let mut extra = args.clone();
        if extra[0] == "--sweep" {
            a[1] = extra[1];
            extra.clear();
        }
        if !extra.contains(&"--shards") {
            a.extend(["--shards", "2"]);
        }
        a.extend(extra);
        let o = bin().current_dir(root()).args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(what), "{a:?}: expected `{what}` in {err}");
        assert!(!target.exists(), "{a:?}: wrote the manifest");
    }
}

/// `run --json` reports the shard's counts and the next commands; without it the last line
/// names the results folder and what to run next. `-o`, `-j` and the `GEARSWEEP_OUT` /
/// `GEARSWEEP_THREADS` defaults reach the same arguments.
#[test]
fn run_reports_where_the_results_are_and_takes_its_defaults_from_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(
        dir.path(),
        "g.toml",
        &format!(
            "[axes]\n\"operating.sun_speed_rpm\" = [3000, 3500]\n[output]\nbatch_size = 2\n{CHEAP}"
        ),
    );
    let out_dir = dir.path().join("o");
    let o = bin()
        .args(["run", s(&f), "--json", "-q"])
        .env("GEARSWEEP_OUT", &out_dir)
        .env("GEARSWEEP_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["out"], s(&out_dir));
    assert_eq!(
        (v["in_shard"].as_u64(), v["computed"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(v["next"][0], format!("gearsweep status {}", s(&out_dir)));
    assert_eq!(v["next"][1], format!("gearsweep report {}", s(&out_dir)));
    // Text form, flags instead of the environment: the dataset resumes, nothing to compute.
    let o = run(&["run", s(&f), "-o", s(&out_dir), "-j", "1", "-q"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let last = text.lines().last().unwrap();
    assert_eq!(
        last,
        format!(
            "results in {0}; next: gearsweep status {0}; gearsweep report {0}",
            s(&out_dir)
        ),
        "{text}"
    );
    // status takes the folder from GEARSWEEP_OUT.
    let o = bin()
        .args(["status", "--json"])
        .env("GEARSWEEP_OUT", &out_dir)
        .output()
        .unwrap();
    let st: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(st["done"], 2);
}

/// A frozen input that changed since the dataset was created is refused (exit 2, nothing
/// computed), like a changed sweep: the dataset's runs were computed from the frozen copy.
#[test]
fn a_changed_input_file_is_refused_on_resume() {
    let dir = tempfile::tempdir().unwrap();
    let modes = std::fs::read_to_string(system("paper-l-ring-modes.csv")).unwrap();
    let sys = write(
        dir.path(),
        "sys.toml",
        &std::fs::read_to_string(system("paper-l-ring.toml")).unwrap(),
    );
    write(dir.path(), "paper-l-ring-modes.csv", &modes);
    let f = write(
        dir.path(),
        "m.toml",
        &format!(
            "name = \"m\"\nsystem = \"{}\"\n[axes]\n\"operating.sun_speed_rpm\" = [3000]\n{CHEAP}",
            sys.file_name().unwrap().to_str().unwrap()
        ),
    );
    let out_dir = dir.path().join("o");
    let o = run(&["run", s(&f), "-o", s(&out_dir), "-j", "1", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(out_dir.join("inputs/s/paper-l-ring-modes.csv")).unwrap(),
        modes
    );
    write(
        dir.path(),
        "paper-l-ring-modes.csv",
        &format!("{modes}\n# edited\n"),
    );
    let o = run(&["run", s(&f), "-o", s(&out_dir), "-j", "1", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("differs from its copy") && err.contains("use another --out"),
        "{err}"
    );
}

/// Completions and the man page come from the parser's definitions: they name every
/// subcommand.
#[test]
fn completions_and_man_page_list_every_subcommand() {
    let subs = [
        "run",
        "status",
        "report",
        "slurm",
        "k8s",
        "completions",
        "man",
    ];
    for shell in ["bash", "zsh", "fish"] {
        let o = run(&["completions", shell]);
        assert!(o.status.success(), "{shell}");
        let text = String::from_utf8_lossy(&o.stdout);
        for sub in subs {
            assert!(text.contains(sub), "{shell} completion lacks {sub}");
        }
    }
    assert_eq!(run(&["completions", "tcsh"]).status.code(), Some(2));
    let o = run(&["man"]);
    assert!(o.status.success());
    let page = String::from_utf8_lossy(&o.stdout);
    assert!(
        page.starts_with(".ie") || page.contains(".TH gearsweep"),
        "{page}"
    );
    for sub in subs {
        assert!(page.contains(sub), "man page lacks {sub}");
    }
    let dir = tempfile::tempdir().unwrap();
    assert!(run(&["man", "--dir", s(dir.path())]).status.success());
    assert!(dir.path().join("gearsweep-run.1").is_file());
}
