//! `gearsweep plan SWEEP [--shards N] [--json] [--yes]`: runs per axis, total, shard split,
//! disk and time estimates from a short calibration: a stratified sample of real runs
//! (`runner::calibration_indices`), timed on the threads the sweep would use, with the
//! estimate's two-standard-error band.

use std::path::PathBuf;

use crate::cli::{Failure, print_json};
use crate::sweep::plan::Plan;
use crate::sweep::runner;
use crate::sweep::store::{self, RunRecord, Schemas};
use crate::sweep::tables::TableKind;

/// Wall time after which the calibration starts no further run (it still times at least
/// `runner::CALIBRATION_MIN_RUNS`): a plan stays quick for a sweep of slow runs, at the price
/// of a wider error band.
const CALIBRATION_BUDGET: std::time::Duration = std::time::Duration::from_secs(10);

/// Arguments of `plan`.
#[derive(Debug, clap::Args)]
pub(crate) struct PlanArgs {
    /// Sweep file (TOML), e.g. sweeps/quick.toml.
    sweep: PathBuf,
    /// Shard count to show the split for (default: the sweep file's `[output] shards`, else 1).
    #[arg(long)]
    shards: Option<u64>,
    /// Calibration runs to time (0 ..= 256): a stratified sample over the grid, run on the
    /// estimate's threads; no run starts after 10 s once three are done.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u64).range(0..=256))]
    calibrate: u64,
    /// Threads the time estimate assumes (default: available cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Accept a grid of more than 10^9 runs.
    #[arg(long)]
    yes: bool,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    json: bool,
}

fn bytes_of(s: &Schemas, recs: &[&RunRecord]) -> Result<u64, Failure> {
    let mut n = 0;
    let runs = store::encode_runs(s, recs).map_err(|e| Failure::Engine(anyhow::anyhow!(e)))?;
    n += store::parquet_bytes(s, TableKind::Runs, &[runs], &[])
        .map_err(|e| Failure::Engine(anyhow::anyhow!(e)))?
        .len() as u64;
    for k in [TableKind::Spectra, TableKind::Timeseries] {
        if let Some(b) =
            store::encode_channels(s, k, recs).map_err(|e| Failure::Engine(anyhow::anyhow!(e)))?
        {
            n += store::parquet_bytes(s, k, &[b], &[])
                .map_err(|e| Failure::Engine(anyhow::anyhow!(e)))?
                .len() as u64;
        }
    }
    Ok(n)
}

pub(crate) fn run(a: &PlanArgs) -> Result<(), Failure> {
    let plan = Plan::load(&a.sweep, a.yes)?;
    let shards = a.shards.or(plan.output.shards).unwrap_or(1);
    if shards == 0 {
        return Err(Failure::Input("--shards must be ≥ 1".into()));
    }
    let threads = a.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let cal = runner::calibrate(
        &plan,
        a.calibrate,
        threads,
        CALIBRATION_BUDGET,
        &crate::post::run::simulate,
    );
    let schemas = Schemas::of(&plan);
    let recs: Vec<&RunRecord> = cal.iter().map(|(r, _)| r).collect();
    let secs: Vec<f64> = cal.iter().map(|(_, d)| d.as_secs_f64()).collect();
    let est = runner::wall_estimate(&secs, plan.total, threads);
    let per_run = est.map(|e| e.per_run);
    // Disk: per-row bytes from the growth between 1 and n encoded rows, plus a footer per part.
    let (row_bytes, part_bytes) = if recs.is_empty() {
        (None, None)
    } else {
        let one = bytes_of(&schemas, &recs[..1])?;
        if recs.len() > 1 {
            let all = bytes_of(&schemas, &recs)?;
            let row = all.saturating_sub(one) / (recs.len() as u64 - 1);
            (Some(row.max(1)), Some(one.saturating_sub(row)))
        } else {
            (Some(one), Some(0))
        }
    };
    let parts = plan.total.div_ceil(plan.output.batch_size);
    let disk = row_bytes.map(|r| r * plan.total + part_bytes.unwrap_or(0) * parts);
    let wall = est.map(|e| e.wall);
    let wall_err = est.and_then(|e| e.two_se);
    let dims = plan.dim_summary();
    let shard_list: Vec<serde_json::Value> = (0..shards)
        .map(|i| {
            let r = plan.shard_range(i, shards);
            serde_json::json!({"shard": i, "start": r.start, "end": r.end, "runs": r.end - r.start})
        })
        .collect();
    let failed_cal: Vec<String> = cal
        .iter()
        .filter_map(|(r, _)| {
            r.outcome
                .as_ref()
                .err()
                .map(|e| format!("run {}: {e}", r.grid_index))
        })
        .collect();
    if a.json {
        return print_json(&serde_json::json!({
            "name": plan.name,
            "spec_hash": plan.spec_hash,
            "axes": dims.iter().map(|(k, n)| serde_json::json!({"keys": k, "values": n})).collect::<Vec<_>>(),
            "total_runs": plan.total,
            "batch_size": plan.output.batch_size,
            "parts": parts,
            "shards": shard_list,
            "calibration": {
                "runs": secs.len(),
                "seconds_per_run": per_run,
                "failed": failed_cal,
                "threads": threads,
            },
            "estimate": { "disk_bytes": disk, "wall_seconds": wall, "wall_seconds_2se": wall_err },
        }));
    }
    outln!("sweep {} (spec hash {})", plan.name, &plan.spec_hash[..16]);
    outln!("axes (first varies slowest):");
    for (k, n) in &dims {
        outln!("  {:>10} × {}", n, k.join(" + "));
    }
    outln!("total runs: {}", plan.total);
    outln!(
        "parts: {parts} of ≤ {} runs per shard-batch",
        plan.output.batch_size
    );
    outln!("shards: {shards}");
    for s in shard_list.iter().take(16) {
        outln!(
            "  shard {}: runs [{}, {}) = {}",
            s["shard"],
            s["start"],
            s["end"],
            s["runs"]
        );
    }
    if shards > 16 {
        outln!("  … ({} more)", shards - 16);
    }
    match (per_run, disk, wall) {
        (Some(t), Some(d), Some(w)) => {
            outln!(
                "calibration: {} runs (a stratified sample, {threads} threads), {t:.4} s per run",
                secs.len()
            );
            outln!("estimate: {:.1} MB on disk", d as f64 / 1e6);
            let band = wall_err.map_or(String::new(), |e| {
                format!(" ± {e:.0} s (two standard errors of the sample)")
            });
            outln!(
                "estimate: {:.0} s wall time on {threads} threads ({:.2} h){band}",
                w,
                w / 3600.0
            );
        }
        _ => outln!("calibration: none (--calibrate 0)"),
    }
    for f in failed_cal {
        outln!("calibration run failed: {f}");
    }
    Ok(())
}
