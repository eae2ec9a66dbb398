//! `gearsweep plan SWEEP [--shards N] [--json] [--yes]`: runs per axis, total, shard split,
//! disk and time estimates from a short calibration: a stratified sample of real runs
//! (`runner::calibration_indices`), timed on the threads the sweep would use, with the
//! estimate's two-standard-error band, and the distinct ring structures the runs analyse (once
//! each, priced by the analyses timed so far). The report is `sweep::estimate::PlanEstimate`, printed
//! as JSON (`--json`) or as its text.

use std::path::PathBuf;

use crate::cli::sweep_run::worker_threads;
use crate::cli::{Failure, print_json};
use crate::sweep::estimate;
use crate::sweep::plan::Plan;
use crate::sweep::runner;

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
    /// Threads the time estimate assumes and the calibration runs on (default: available
    /// cores; at most 4 × the cores and at most the runs, as `run` clamps it).
    #[arg(short = 'j', long, env = "GEARSWEEP_THREADS")]
    threads: Option<usize>,
    /// Accept a grid of more than 10^9 runs.
    #[arg(long)]
    yes: bool,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: &PlanArgs) -> Result<(), Failure> {
    let plan = Plan::load(&a.sweep, a.yes)?;
    let shards = a.shards.or(plan.output().shards).unwrap_or(1);
    plan.check_shard_count(shards)
        .map_err(|rule| Failure::Input(format!("--shards {shards}: {rule}")))?;
    let threads = worker_threads(a.threads, plan.total())?;
    let ring_before = (plan.ring_cache().analyses(), plan.ring_cache().seconds());
    let cal = runner::calibrate(
        &plan,
        a.calibrate,
        threads,
        CALIBRATION_BUDGET,
        &runner::Simulate,
    );
    let ring = estimate::RingCost {
        calibration_analyses: plan.ring_cache().analyses() - ring_before.0,
        calibration_seconds: plan.ring_cache().seconds() - ring_before.1,
        analyses: plan.ring_cache().analyses(),
        seconds: plan.ring_cache().seconds(),
    };
    let est = estimate::plan_estimate(&plan, shards, threads, &cal, &ring)
        .map_err(|e| Failure::Engine(e.into()))?;
    if a.json {
        let v = serde_json::to_value(&est).map_err(|e| Failure::Engine(e.into()))?;
        return print_json(&v);
    }
    outln!("{est}");
    Ok(())
}
