//! Continuation chains (`[continuation]`): the chain columns, `plan`'s chains, bad input,
//! kill -9 and resume bit-identical to an uninterrupted run, and the hysteresis loop of the
//! rigid-ring paper system.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use arrow::array::{Array, Float64Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::common::*;

/// One runs row, the columns these tests read.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    grid: i64,
    run_id: String,
    speed_rpm: f64,
    branch: Option<i64>,
    direction: Option<String>,
    position: Option<i64>,
    predecessor: Option<String>,
    status: String,
    rms_ring_m_s2: f64,
    warnings: String,
}

/// Every runs row of the dataset in `dir`, by grid index.
fn rows(dir: &Path) -> BTreeMap<i64, Row> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir.join("runs")).unwrap() {
        let f = std::fs::File::open(e.unwrap().path()).unwrap();
        for b in ParquetRecordBatchReaderBuilder::try_new(f)
            .unwrap()
            .build()
            .unwrap()
        {
            let b = b.unwrap();
            let col = |n: &str| b.column_by_name(n).unwrap().clone();
            let (gi, id, sp) = (
                col("grid_index"),
                col("run_id"),
                col("operating__sun_speed_rpm"),
            );
            let (br, di, po) = (col("branch"), col("direction"), col("chain_position"));
            let (pr, st, rm, wa) = (
                col("predecessor_run_id"),
                col("status"),
                col("rms_rel_acc_ring_mean_m_s2"),
                col("warnings"),
            );
            let int = |c: &std::sync::Arc<dyn Array>, i: usize| {
                let c = c.as_any().downcast_ref::<Int64Array>().unwrap();
                (!c.is_null(i)).then(|| c.value(i))
            };
            let text = |c: &std::sync::Arc<dyn Array>, i: usize| {
                let c = c.as_any().downcast_ref::<StringArray>().unwrap();
                (!c.is_null(i)).then(|| c.value(i).to_string())
            };
            let num = |c: &std::sync::Arc<dyn Array>, i: usize| {
                if let Some(f) = c.as_any().downcast_ref::<Float64Array>() {
                    if f.is_null(i) { f64::NAN } else { f.value(i) }
                } else {
                    int(c, i).map_or(f64::NAN, |v| v as f64)
                }
            };
            for i in 0..b.num_rows() {
                let r = Row {
                    grid: int(&gi, i).unwrap(),
                    run_id: text(&id, i).unwrap(),
                    speed_rpm: num(&sp, i),
                    branch: int(&br, i),
                    direction: text(&di, i),
                    position: int(&po, i),
                    predecessor: text(&pr, i),
                    status: text(&st, i).unwrap(),
                    rms_ring_m_s2: num(&rm, i),
                    warnings: text(&wa, i).unwrap_or_default(),
                };
                assert!(out.insert(r.grid, r).is_none(), "a run appears twice");
            }
        }
    }
    out
}

/// A cheap chained sweep: N = 3 and 5, `n` speeds from 3000 rpm in 100 rpm steps, both ways.
fn cheap_chains(dir: &Path, n: u32) -> std::path::PathBuf {
    sweep_file(
        dir,
        "chain.toml",
        &format!(
            "[axes]\n\"planets.count\" = [3, 5]\n\"operating.sun_speed_rpm\" = {{ from = 3000, to = {}, step = 100 }}\n[continuation]\naxis = \"operating.sun_speed_rpm\"\ndirection = \"both\"\n{CHEAP}",
            3000 + 100 * (n - 1)
        ),
    )
}

#[test]
fn chains_are_recorded_shown_by_plan_and_sharded_whole() {
    let dir = tempfile::tempdir().unwrap();
    let f = cheap_chains(dir.path(), 4);
    let v = run_json(&["plan", s(&f), "--json", "--calibrate", "0", "--shards", "4"]);
    assert_eq!(
        v["total_runs"], 16,
        "2 planet counts × 2 directions × 4 speeds"
    );
    assert_eq!(v["chains"]["chains"], 4);
    assert_eq!(v["chains"]["runs_per_chain"], 4);
    assert_eq!(v["batch_size"], 1, "a chained sweep commits every run");
    for (i, sh) in v["shards"].as_array().unwrap().iter().enumerate() {
        assert_eq!(sh["start"], 4 * i, "whole chains per shard");
        assert_eq!(sh["runs"], 4);
    }
    let text = ok(&["plan", s(&f), "--calibrate", "0"]);
    assert!(text.contains("continuation: 4 chains of 4 runs"), "{text}");
    // More shards than chains: a chain is never split.
    let o = run(&["plan", s(&f), "--calibrate", "0", "--shards", "5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("whole chains go to shards"));
    let out = dir.path().join("out");
    ok(&["run", s(&f), "--out", s(&out), "-q"]);
    let r = rows(&out);
    assert_eq!(r.len(), 16);
    for (g, row) in &r {
        let (chain, pos) = (g / 4, g % 4);
        assert_eq!(row.status, "ok", "{row:?}");
        assert_eq!(row.branch, Some(chain));
        assert_eq!(row.position, Some(pos));
        let up = chain % 2 == 0;
        assert_eq!(
            row.direction.as_deref(),
            Some(if up { "up" } else { "down" })
        );
        let want_rpm = if up {
            3000 + 100 * pos
        } else {
            3300 - 100 * pos
        };
        assert_eq!(row.speed_rpm, want_rpm as f64);
        match pos {
            0 => assert_eq!(row.predecessor, None),
            _ => assert_eq!(row.predecessor.as_ref(), Some(&r[&(g - 1)].run_id)),
        }
    }
    // An up-run and a down-run at the same speed are two runs.
    let up_3100 = &r[&1];
    let down_3100 = &r[&6];
    assert_eq!((up_3100.speed_rpm, down_3100.speed_rpm), (3100.0, 3100.0));
    assert_ne!(up_3100.run_id, down_3100.run_id);
    let mut ids: Vec<&str> = r.values().map(|x| x.run_id.as_str()).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), 16);
}

/// `status` and `slurm --missing` count a chained dataset split in shards chain by chain, as
/// the planner splits it: 4 chains of 4 runs in 3 shards are runs 0..4, 4..8 and 8..16 (a
/// split run by run, 0..5, 5..10, 10..16, would call shard 0 unfinished after it ran).
#[test]
fn status_and_slurm_count_shards_by_whole_chains() {
    let dir = tempfile::tempdir().unwrap();
    let f = cheap_chains(dir.path(), 4);
    let out = dir.path().join("out");
    ok(&["run", s(&f), "--out", s(&out), "--shard", "0/3", "-q"]);
    let v = status_json(&out, &[]);
    let sh = v["shards"].as_array().unwrap();
    assert_eq!(sh.len(), 3, "the split of the run");
    let want = [(0, 4, 4, 1), (4, 8, 0, 0), (8, 16, 0, 0)];
    for (row, (start, end, done, complete)) in sh.iter().zip(want) {
        assert_eq!(
            (row["start"].as_u64(), row["end"].as_u64()),
            (Some(start), Some(end))
        );
        assert_eq!(row["done"], done, "{row}");
        assert_eq!(row["missing"], end - start - done, "{row}");
        assert_eq!(row["chains"], (end - start) / 4, "{row}");
        assert_eq!(row["complete_chains"], complete, "{row}");
    }
    assert_eq!(v["array"], "1-2");
    assert_eq!(v["chains"]["chains"], 4);
    assert_eq!(v["chains"]["runs_per_chain"], 4);
    assert_eq!(v["chains"]["complete_chains"], 1);
    let text = ok(&["status", s(&out)]);
    assert!(
        text.contains("continuation: 4 chains of 4 runs, 1 complete"),
        "{text}"
    );
    assert!(text.contains("--array=1-2"), "{text}");
    // More shards than chains: refused, naming the rule.
    let o = run(&["status", s(&out), "--shards", "5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("whole chains go to shards"));
    // slurm --missing submits the same shards.
    let script = dir.path().join("a.sbatch");
    let slurm = |script: &Path| {
        ok(&[
            "slurm",
            s(&f),
            "--out",
            s(&out),
            "--shards",
            "3",
            "--missing",
            "--script",
            s(script),
        ]);
        std::fs::read_to_string(script).unwrap()
    };
    assert!(slurm(&script).contains("#SBATCH --array=1-2\n"));
    // Shard 2 (chains 2 and 3) done: only shard 1 is left, for both commands.
    ok(&["run", s(&f), "--out", s(&out), "--shard", "2/3", "-q"]);
    let v = status_json(&out, &[]);
    assert_eq!(v["array"], "1");
    assert_eq!(v["shards"][2]["complete_chains"], 2);
    assert_eq!(v["chains"]["complete_chains"], 3);
    assert!(slurm(&script).contains("#SBATCH --array=1\n"));
    ok(&["run", s(&f), "--out", s(&out), "--shard", "1/3", "-q"]);
    let v = status_json(&out, &[]);
    assert_eq!(
        (v["complete"].as_bool(), v["array"].as_str()),
        (Some(true), Some(""))
    );
    assert_eq!(v["chains"]["complete_chains"], 4);
}

/// The shipped branches sweep plans as its comments say: 4 chains of 346 runs, one per shard.
#[test]
fn shipped_branches_sweep_plans_four_chains() {
    let f = root().join("sweeps/paper-fig12-branches.toml");
    let v = run_json(&["plan", s(&f), "--json", "--calibrate", "0"]);
    assert_eq!(
        v["total_runs"], 1384,
        "2 ring models × 2 directions × 346 speeds"
    );
    assert_eq!(v["chains"]["chains"], 4);
    assert_eq!(v["chains"]["runs_per_chain"], 346);
    assert_eq!(v["shards"].as_array().unwrap().len(), 4);
}

#[test]
fn bad_continuation_input_is_located_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let axes = "[axes]\n\"ring.model\" = [\"rigid\", \"modal\"]\n\"planets.count\" = [3]\n\"operating.sun_speed_rpm\" = [3000, 3100]\n";
    let cases = [
        (
            "not-numeric",
            "[continuation]\naxis = \"ring.model\"\ndirection = \"up\"\n",
            "continuation.axis",
            "must be numeric",
        ),
        (
            "one-run",
            "[continuation]\naxis = \"planets.count\"\ndirection = \"up\"\n",
            "continuation.axis",
            "a chain of one run",
        ),
        (
            "direction",
            "[continuation]\naxis = \"operating.sun_speed_rpm\"\ndirection = \"sideways\"\n",
            "continuation.direction",
            "one of `up`, `down`, `both`",
        ),
        (
            "not-an-axis",
            "[continuation]\naxis = \"operating.load_factor\"\ndirection = \"up\"\n",
            "continuation.axis",
            "must be an [axes] axis",
        ),
        (
            "batch",
            "[continuation]\naxis = \"operating.sun_speed_rpm\"\ndirection = \"up\"\n[output]\nbatch_size = 8\n",
            "output.batch_size",
            "batch_size must be 1",
        ),
    ];
    for (name, body, key, rule) in cases {
        let text = format!("{axes}{body}");
        let f = sweep_file(dir.path(), &format!("{name}.toml"), &text);
        let line = text
            .lines()
            .position(|l| l.starts_with(key.rsplit('.').next().unwrap()))
            .map(|i| i + 3)
            .unwrap();
        let out_dir = dir.path().join(name);
        for args in [
            vec!["plan", s(&f), "--calibrate", "0"],
            vec!["run", s(&f), "--out", s(&out_dir)],
        ] {
            let o = run(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
            assert!(err.contains(s(&f)), "{name}: names the file: {err}");
            assert!(
                err.contains(&format!(":{line}")),
                "{name}: line {line}: {err}"
            );
            assert!(err.contains(key), "{name}: names `{key}`: {err}");
            assert!(err.contains(rule), "{name}: says `{rule}`: {err}");
            assert!(!out_dir.exists(), "{name}: nothing written");
        }
    }
}

#[test]
fn kill_9_during_a_chained_sweep_resumes_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let f = cheap_chains(dir.path(), 30);
    let reference = dir.path().join("ref");
    let t0 = std::time::Instant::now();
    ok(&["run", s(&f), "--out", s(&reference), "--threads", "1", "-q"]);
    let ref_ms = t0.elapsed().as_millis() as u64;
    let want = runs_rows(&reference);
    assert_eq!(want.len(), 120);
    let out_dir = dir.path().join("out");
    let (mut kills, mut partial) = (0, 0);
    // Five kill moments, each a share of the uninterrupted run's time (each attempt resumes
    // what the last left: together 60 % of the work at most, so every attempt is cut short).
    for (attempt, frac) in [6u64, 9, 12, 15, 18].into_iter().enumerate() {
        let args = ["run", s(&f), "--out", s(&out_dir), "--threads", "2", "-q"];
        if run_killed_after(&args, Duration::from_millis((ref_ms * frac / 100).max(5))) {
            kills += 1;
        }
        let got = if out_dir.join("runs").exists() {
            runs_rows(&out_dir)
        } else {
            BTreeMap::new()
        };
        if !got.is_empty() && got.len() < want.len() {
            partial += 1;
        }
        for (g, row) in &got {
            assert_eq!(row, &want[g], "kill {attempt}: run {g} differs");
        }
    }
    ok(&["run", s(&f), "--out", s(&out_dir), "--threads", "2", "-q"]);
    assert_eq!(runs_rows(&out_dir), want, "every run once, bit-identical");
    assert_eq!(status_json(&out_dir, &[])["complete"], true);
    eprintln!("chained kill test: {kills} kills, {partial} partial states");
    assert!(
        kills >= 3 && partial >= 3,
        "{kills} kills, {partial} partial"
    );
}

/// The rigid-ring N = 3 paper system at the default load, 3400–5000 rpm in 200 rpm steps, an
/// up-chain and a down-chain: the up-chain stays on the branch in contact up to 4600 rpm and
/// jumps to the contact-loss branch at 4800 rpm; the down-chain stays on the contact-loss
/// branch down to 3800 rpm and jumps back at 3600 rpm. Measured (rms relative acceleration
/// of the ring meshes, m/s²): 3800 rpm 6 267 up / 38 348 down, 4600 rpm 13 523 / 32 095; the
/// branches agree within 0.7 % at 3400, 3600, 4800 and 5000 rpm (two starts of one orbit:
/// what is left of their transients; 3600 rpm, just after the down-jump, differs most), so
/// the test allows 2 %.
#[test]
fn rigid_paper_system_shows_a_hysteresis_loop_between_up_and_down_chains() {
    let dir = tempfile::tempdir().unwrap();
    let f = sweep_file(
        dir.path(),
        "loop.toml",
        "[set]\n\"planets.enforce_assembly\" = false\n\"ring.model\" = \"rigid\"\n\"planets.count\" = 3\n[axes]\n\"operating.sun_speed_rpm\" = { from = 3400, to = 5000, step = 200 }\n[continuation]\naxis = \"operating.sun_speed_rpm\"\ndirection = \"both\"\n",
    );
    let out = dir.path().join("out");
    ok(&["run", s(&f), "--out", s(&out), "-q"]);
    let r = rows(&out);
    assert_eq!(r.len(), 18);
    let branch = |dir: &str| -> BTreeMap<i64, f64> {
        r.values()
            .filter(|x| x.direction.as_deref() == Some(dir))
            .map(|x| (x.speed_rpm as i64, x.rms_ring_m_s2))
            .collect()
    };
    let (up, down) = (branch("up"), branch("down"));
    for rpm in (3400..=5000).step_by(200) {
        let (u, d) = (up[&rpm], down[&rpm]);
        if (3800..=4600).contains(&rpm) {
            assert!(
                d > 2.0 * u,
                "{rpm} rpm: inside the loop the branches differ: up {u}, down {d}"
            );
        } else {
            assert!(
                rel(u, d) < 0.02,
                "{rpm} rpm: outside the loop one orbit: up {u}, down {d}"
            );
        }
    }
    // The jumps: up between 4600 and 4800 rpm, down between 3800 and 3600 rpm.
    assert!(up[&4800] > 2.0 * up[&4600], "{up:?}");
    assert!(down[&3800] > 2.0 * down[&3600], "{down:?}");
    // The jump runs are the ones the coarse-step warning names.
    let warned: Vec<i64> = r
        .values()
        .filter(|x| x.warnings.contains("continuation: the state changed"))
        .map(|x| x.speed_rpm as i64)
        .collect();
    assert!(
        warned.contains(&3600),
        "the down-jump is warned about: {warned:?}"
    );
}
