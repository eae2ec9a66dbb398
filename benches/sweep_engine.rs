//! Sweep-engine benchmarks (harness = false): engine overhead against the solver, metric
//! writing, resume scan, peak RSS.
//!
//! `cargo bench --bench sweep_engine` prints
//! 1. the engine overhead on `sweeps/quick.toml` (target ≤ 2 % of solver time): the plan run
//!    once with the real run function on one thread, timing each solver call, then the same
//!    plan through the same engine with a run function that returns the recorded outputs at no
//!    cost (so everything measured is planning, resolving, hashing, isolation, encoding,
//!    committing and bookkeeping), both in this one process;
//! 2. the time to write the metrics of 100 000 runs through the engine (`run_shard`, zero-cost
//!    run function, 64-run parts, every part fsynced; target ≤ 5 s), and the same rows encoded
//!    in memory only and committed as 1 024-run parts;
//! 3. the resume scan of a 1 000 000-run dataset (target ≤ 10 s);
//! 4. the peak RSS (VmHWM) after sweeps of 500, 5 000 and 50 000 runs (bounded by the batch
//!    size: the last two must not differ).
//!
//! `cargo bench --bench sweep_engine -- --quick` runs the same measurements at a tenth of the
//! sizes (overhead on shard 1 of 8 of quick.toml: 12 rigid-ring runs), in well under a minute, for CI.
//! Inputs are seeded (SplitMix64); figures go to docs/PERFORMANCE.md.

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use gearsweep::model::system::System;
use gearsweep::post::record::{
    Channel, ColumnType, METRIC_COLUMNS, OutputOptions, RunOutput, Value,
};
use gearsweep::solve::run::Caches;
use gearsweep::sweep::plan::Plan;
use gearsweep::sweep::rng::uniform01;
use gearsweep::sweep::runner::{self, Quiet, RunOptions, ShardSel};
use gearsweep::sweep::store::{self, Layout, RunRecord, Schemas};

fn plan(dir: &Path, total: u64, batch: u64) -> Plan {
    let sys = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/sweeps/systems/paper-l-ring.toml"
    );
    let text = format!(
        "name = \"bench\"\nsystem = \"{sys}\"\n[axes]\n\"operating.sun_speed_rpm\" = {{ from = 1, to = {total}, step = 1 }}\n[output]\nbatch_size = {batch}\n"
    );
    Plan::from_text(
        "bench.toml",
        &text,
        dir,
        false,
        &gearsweep::sweep::plan::read_fs,
    )
    .expect("bench plan")
}

fn synthetic(g: u64, planets: usize, spectra: bool) -> RunOutput {
    let u = |d: u64| uniform01(7, g, d);
    let metrics = METRIC_COLUMNS
        .iter()
        .enumerate()
        .map(|(i, c)| match c.ty {
            ColumnType::F64 => Value::F64(u(i as u64) * 100.0),
            ColumnType::I64 => Value::I64((u(i as u64) * 1000.0) as i64),
            ColumnType::ListF64 => Value::ListF64(
                (0..planets)
                    .map(|p| u(100 + i as u64 * 8 + p as u64))
                    .collect(),
            ),
            ColumnType::Str => Value::Str("x".into()),
            ColumnType::Bool => Value::Bool(true),
        })
        .collect();
    let spectra = if spectra {
        vec![Channel {
            name: "rel_acc_ring".into(),
            planet: -1,
            unit: "m/s^2",
            x: (0..256).map(|k| k as f64 * 10.0).collect(),
            x_orders: (0..256).map(|k| k as f64 * 0.5).collect(),
            values: (0..256).map(|k| u(1000 + k)).collect(),
        }]
    } else {
        Vec::new()
    };
    RunOutput {
        metrics,
        spectra,
        timeseries: Vec::new(),
    }
}

/// A zero-cost run function: synthetic outputs seeded by the run's sun speed (the bench plans'
/// only axis, 1, 2, 3, …).
fn synthetic_run(
    spectra: bool,
) -> impl Fn(&System, &OutputOptions, &Caches) -> Result<RunOutput, String> {
    move |s: &System, _, _| Ok(synthetic(s.operating().sun_speed_rpm as u64, 3, spectra))
}

fn one_shard(threads: usize) -> RunOptions {
    RunOptions {
        threads,
        shard: ShardSel { index: 0, count: 1 },
        resume: false,
    }
}

/// Write a dataset by calling `commit_batch` directly (no engine around it).
fn write_direct(layout: &Layout, plan: &Plan) -> f64 {
    store::open_dataset(layout, plan, 1, false).unwrap();
    let s = Schemas::of(plan);
    let t = Instant::now();
    let b = plan.output().batch_size;
    let mut start = 0;
    while start < plan.total() {
        let end = (start + b).min(plan.total());
        let recs: Vec<RunRecord> = (start..end).map(|g| record(g, false)).collect();
        let refs: Vec<&RunRecord> = recs.iter().collect();
        let name = store::part_name(0, start / b, start, end - 1);
        store::commit_batch(layout, &s, &name, &refs).unwrap();
        start = end;
    }
    t.elapsed().as_secs_f64()
}

fn record(g: u64, spectra: bool) -> RunRecord {
    RunRecord {
        grid_index: g,
        run_id: format!("{:064x}", g),
        shard: 0,
        finished_at_us: 1_700_000_000_000_000 + g as i64,
        axes: vec![toml::Value::Integer(g as i64 + 1)],
        outcome: Ok(synthetic(g, 3, spectra)),
        warnings: Vec::new(),
        chain: None,
    }
}

fn du(p: &Path) -> u64 {
    let mut n = 0;
    for e in std::fs::read_dir(p).unwrap() {
        let e = e.unwrap();
        let m = e.metadata().unwrap();
        n += if m.is_dir() { du(&e.path()) } else { m.len() };
    }
    n
}

fn vm_hwm_mb() -> String {
    let kb = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        });
    kb.map_or("?".into(), |k| format!("{:.1}", k as f64 / 1024.0))
}

/// Engine overhead on (a shard of) quick.toml: real solver once (timing each call), then the
/// same plan through the same engine with the recorded outputs returned at no cost.
fn overhead(tmp: &Path, shard: ShardSel) {
    let sweeps = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps"));
    let quick = Plan::load(&sweeps.join("quick.toml"), false).unwrap();
    let opts = RunOptions {
        threads: 1,
        shard,
        resume: false,
    };
    let solver = Mutex::new(Duration::ZERO);
    let recorded = Mutex::new(Vec::new());
    let real = |s: &System, o: &OutputOptions, c: &Caches| {
        let t = Instant::now();
        let r = gearsweep::post::run::simulate(s, o, c);
        *solver.lock().unwrap() += t.elapsed();
        if let Ok(out) = &r {
            recorded.lock().unwrap().push(out.clone());
        }
        r.map_err(|e| e.to_string())
    };
    let t = Instant::now();
    let a = runner::run_shard(&quick, &Layout::new(tmp.join("real")), opts, &real, &Quiet).unwrap();
    let wall_real = t.elapsed().as_secs_f64();
    let solver = solver.into_inner().unwrap().as_secs_f64();
    let recorded = recorded.into_inner().unwrap();
    assert_eq!(a.failed_now, 0, "quick.toml runs must succeed");
    // One thread: the engine calls the run function in index order, so the k-th call gets the
    // k-th recorded output.
    let k = AtomicUsize::new(0);
    let replay = |_: &System, _: &OutputOptions, _: &Caches| -> Result<RunOutput, String> {
        Ok(recorded[k.fetch_add(1, Ordering::Relaxed)].clone())
    };
    let t = Instant::now();
    let b = runner::run_shard(
        &quick,
        &Layout::new(tmp.join("replay")),
        opts,
        &replay,
        &Quiet,
    )
    .unwrap();
    let engine = t.elapsed().as_secs_f64();
    assert_eq!(a.computed, b.computed);
    // The engine's cost is mostly per part (encode, fsync, rename), so a 12-run shard, one part
    // of a few milliseconds against well under a second of solver time, overstates it: the
    // target is judged on the whole of quick.toml (the full bench).
    let target = if shard.count == 1 {
        "target ≤ 2 %"
    } else {
        "smoke check: one part's commit over few runs; the ≤ 2 % target is judged on the full bench"
    };
    println!(
        "engine overhead on quick.toml shard {}/{} ({} runs, 1 thread): solver {solver:.2} s, \
         engine alone (same plan, recorded outputs, zero-cost run function) {engine:.3} s = {:.2} % of solver time \
         ({target}); in the real run: wall {wall_real:.2} s − solver = {:.3} s = {:.2} %",
        shard.index,
        shard.count,
        a.computed,
        100.0 * engine / solver,
        wall_real - solver,
        100.0 * (wall_real - solver) / solver
    );
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (n_write, n_scan, n_rss) = if quick {
        (10_000, 100_000, 5_000)
    } else {
        (100_000, 1_000_000, 50_000)
    };
    let tmp = tempfile::tempdir().unwrap();
    println!(
        "sweep_engine bench ({} mode)",
        if quick { "--quick" } else { "full" }
    );
    // 4. Peak RSS after sweeps of n/100, n/10 and n runs (same batch size, 2 threads,
    // zero-cost run function with one 256-bin spectrum per run). Measured first, before the
    // other benches raise the high-water mark; bounded memory shows as equal figures for the
    // last two.
    let mut hwm = Vec::new();
    for n in [n_rss / 100, n_rss / 10, n_rss] {
        let p = plan(tmp.path(), n, 64);
        let l = Layout::new(tmp.path().join(format!("rss-{n}")));
        runner::run_shard(&p, &l, one_shard(2), &synthetic_run(true), &Quiet).unwrap();
        std::fs::remove_dir_all(&l.root).unwrap();
        hwm.push(format!("{n} runs: {} MB", vm_hwm_mb()));
    }
    println!(
        "peak RSS (VmHWM) after sweeps of {} (64-run batches, 2 threads, spectra on)",
        hwm.join(", then ")
    );
    // 1. Engine overhead.
    overhead(
        tmp.path(),
        if quick {
            ShardSel { index: 1, count: 8 }
        } else {
            ShardSel { index: 0, count: 1 }
        },
    );
    // 2. Metrics of n_write runs through the engine, 64-run parts (the default batch).
    let p = plan(tmp.path(), n_write, 64);
    let l = Layout::new(tmp.path().join("write"));
    let t = Instant::now();
    runner::run_shard(&p, &l, one_shard(2), &synthetic_run(false), &Quiet).unwrap();
    let secs = t.elapsed().as_secs_f64();
    println!(
        "write metrics of {n_write} runs through the engine (64-run parts, fsync each, {} committer threads): {secs:.2} s ({:.0} runs/s, {:.1} MB)",
        runner::COMMITTERS,
        n_write as f64 / secs,
        du(&l.root) as f64 / 1e6
    );
    let l1 = Layout::new(tmp.path().join("write-direct"));
    let secs = write_direct(&l1, &p);
    println!(
        "… the same rows committed one part after another (commit_batch in a loop): {secs:.2} s"
    );
    let t = Instant::now();
    let sc = store::scan(&l, p.total(), p.spec_hash(), true).unwrap();
    println!(
        "resume scan of that dataset ({} parts of 64 runs): {:.2} s",
        sc.parts.len(),
        t.elapsed().as_secs_f64()
    );
    // The same rows encoded to Parquet in memory only (CPU cost without the file system).
    let s = Schemas::of(&p);
    let t = Instant::now();
    let mut bytes = 0usize;
    for start in (0..n_write).step_by(64) {
        let recs: Vec<RunRecord> = (start..(start + 64).min(n_write))
            .map(|g| record(g, false))
            .collect();
        let refs: Vec<&RunRecord> = recs.iter().collect();
        let b = store::encode_runs(&s, &refs).unwrap();
        bytes += store::parquet_bytes(&s, gearsweep::sweep::tables::TableKind::Runs, &[b], &[])
            .unwrap()
            .len();
    }
    println!(
        "encode metrics of {n_write} runs to Parquet in memory (64-run parts, no file system): {:.2} s ({:.1} MB)",
        t.elapsed().as_secs_f64(),
        bytes as f64 / 1e6
    );
    let p = plan(tmp.path(), n_write, 1024);
    let l = Layout::new(tmp.path().join("write1024"));
    let t = Instant::now();
    runner::run_shard(&p, &l, one_shard(2), &synthetic_run(false), &Quiet).unwrap();
    let secs = t.elapsed().as_secs_f64();
    println!(
        "write metrics of {n_write} runs through the engine (1024-run parts): {secs:.2} s ({:.0} runs/s)",
        n_write as f64 / secs
    );
    // 3. Resume scan of n_scan runs (parts of 1024 runs; metrics only).
    let p = plan(tmp.path(), n_scan, 1024);
    let l = Layout::new(tmp.path().join("scan"));
    let gen_secs = write_direct(&l, &p);
    let t = Instant::now();
    let sc = store::scan(&l, p.total(), p.spec_hash(), true).unwrap();
    let scan_secs = t.elapsed().as_secs_f64();
    assert_eq!(sc.n_done, n_scan);
    println!(
        "resume scan of {n_scan} runs in {} parts: {scan_secs:.2} s (dataset written in {gen_secs:.1} s, {:.0} MB)",
        sc.parts.len(),
        du(&l.root) as f64 / 1e6
    );
    println!("peak RSS (VmHWM) after all benches: {} MB", vm_hwm_mb());
}
