//! `gearsweep run SWEEP -o DIR [-j N] [--shard I/N | --shards N] [--resume] [--yes] [--json]`:
//! run one shard of a sweep into a dataset folder. Exit 0 all runs ok, 3 some failed, 2 bad
//! input (nothing written), 1 engine error, 75 interrupted ([`EXIT_INTERRUPTED`]). The last
//! line says where the results are and what to run next (`--json`: the same as one JSON
//! object).
//!
//! Signals: SIGINT, SIGTERM, SIGUSR1 and SIGUSR2 stop the shard gracefully — no run starts, the
//! runs under way finish, every finished run is committed — and the process exits with
//! [`EXIT_INTERRUPTED`]; the same command resumes. SIGTERM is what Slurm sends at the time
//! limit and Kubernetes on eviction; USR1/USR2 are the early warnings a batch script asks for
//! (`sbatch --signal`). A second SIGINT (Ctrl-C twice) ends the process at once with 130; the
//! committed parts stay, as after any kill.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use signal_hook::consts::{SIGINT, SIGTERM, SIGUSR1, SIGUSR2};

use crate::cli::Failure;
use crate::sweep::plan::Plan;
use crate::sweep::progress::Reporter;
use crate::sweep::runner::{self, EngineError, RunOptions, ShardSel, Stop, Summary};
use crate::sweep::store::{self, Layout, StoreError};

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub(crate) struct RunArgs {
    /// Sweep file (TOML).
    sweep: PathBuf,
    /// Dataset folder (created; rerunning into it resumes).
    #[arg(short = 'o', long, env = "GEARSWEEP_OUT")]
    out: PathBuf,
    /// Worker threads (default: $SLURM_CPUS_PER_TASK in a Slurm task, else the available cores).
    #[arg(short = 'j', long, env = "GEARSWEEP_THREADS")]
    threads: Option<usize>,
    /// Run shard I of N (0-based), e.g. `--shard 2/8`.
    #[arg(long)]
    shard: Option<String>,
    /// Shard count when the index comes from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX
    /// (default: the sweep file's `[output] shards`).
    #[arg(long)]
    shards: Option<u64>,
    /// Resume: the folder must already hold this sweep's dataset.
    #[arg(long)]
    resume: bool,
    /// Accept a grid of more than 10^9 runs.
    #[arg(long)]
    yes: bool,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
    /// The summary as one JSON object on stdout (keys in docs/CLI.md) instead of the text line.
    #[arg(long)]
    json: bool,
}

/// What `run` reports when it ends (the `--json` object; the text form is its last line).
#[derive(Debug, serde::Serialize)]
struct RunReport<'a> {
    /// Sweep name.
    sweep: &'a str,
    /// Dataset folder.
    out: String,
    /// Shard index.
    shard: u64,
    /// Shard count.
    shards: u64,
    /// Runs in this shard.
    in_shard: u64,
    /// Of those, committed before this invocation.
    already_done: u64,
    /// Computed now.
    computed: u64,
    /// Of those, failed.
    failed_now: u64,
    /// Failed runs of the shard in all.
    failed_total: u64,
    /// Damaged parts moved to `.quarantine/`.
    quarantined: &'a [String],
    /// Wall-clock seconds.
    seconds: f64,
    /// The signal that stopped the shard early (resume with the same command), else null.
    interrupted: Option<String>,
    /// The commands to run next.
    next: Vec<String>,
}

/// The commands that come next: see the state, draw the figures (a shard of several: the
/// others must run too).
fn next_steps(out: &str, shard: ShardSel, failed: u64) -> Vec<String> {
    let q = shell_quote(out);
    let mut v = vec![format!("gearsweep status {q}")];
    if shard.count == 1 {
        v.push(format!("gearsweep report {q}"));
    }
    if failed > 0 {
        v.push(format!(
            "read the `error` column of {q}/runs/*.parquet (status = 'failed')"
        ));
    }
    v
}

/// `s` quoted for a POSIX shell when it holds anything but safe characters.
fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+:@%=,".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn parse_shard(s: &str) -> Result<ShardSel, Failure> {
    let bad = || {
        Failure::Input(format!(
            "--shard `{s}`: expected I/N with 0 ≤ I < N, e.g. 0/4"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let index: u64 = i.trim().parse().map_err(|_| bad())?;
    let count: u64 = n.trim().parse().map_err(|_| bad())?;
    if count == 0 || index >= count {
        return Err(bad());
    }
    Ok(ShardSel { index, count })
}

/// The shard: `--shard`, else the array index from the environment with the count from
/// `--shards` or the sweep file (never from SLURM_ARRAY_TASK_COUNT), else all of it.
pub(crate) fn select_shard(
    flag: Option<&str>,
    shards: Option<u64>,
    spec_shards: Option<u64>,
) -> Result<ShardSel, Failure> {
    if let Some(s) = flag {
        return parse_shard(s);
    }
    for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
        if let Ok(v) = std::env::var(var) {
            let index: u64 = v
                .trim()
                .parse()
                .map_err(|_| Failure::Input(format!("${var} = `{v}` is not a shard index")))?;
            let count = shards.or(spec_shards).ok_or_else(|| {
                Failure::Input(format!(
                    "${var} = {index} gives the shard index but no shard count is known: pass --shards N or set `[output] shards` in the sweep file (SLURM_ARRAY_TASK_COUNT is not used: it counts only the submitted indices)"
                ))
            })?;
            if index >= count {
                return Err(Failure::Input(format!(
                    "${var} = {index} is not below the shard count {count}"
                )));
            }
            return Ok(ShardSel { index, count });
        }
    }
    match shards {
        Some(n) if n > 1 => Err(Failure::Input(format!(
            "--shards {n} without a shard index: pass --shard I/{n} or run as an array task"
        ))),
        _ => Ok(ShardSel { index: 0, count: 1 }),
    }
}

/// Exit status of a run stopped by a signal: interrupted, resume with the same command.
/// 75 is `EX_TEMPFAIL` of BSD's sysexits.h, "a temporary failure; the user is invited to
/// retry", and differs from the statuses of success (0), engine errors (1), bad input (2) and
/// failed runs (3).
pub(crate) const EXIT_INTERRUPTED: u8 = 75;

/// The signals that stop a run gracefully.
const STOP_SIGNALS: [i32; 4] = [SIGINT, SIGTERM, SIGUSR1, SIGUSR2];

/// Worker threads without `--threads`: the CPUs Slurm gave the task (`SLURM_CPUS_PER_TASK`,
/// set when the job asked for `--cpus-per-task`; a node without cgroups shows every core to
/// the task), else the cores available.
fn default_threads() -> usize {
    std::env::var("SLURM_CPUS_PER_TASK")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
}

/// `--out` names a folder that exists or can be created (created here, after the plan's
/// checks passed, unless `--resume`, which needs it to exist). Anything else is bad input.
fn check_out(out: &std::path::Path, resume: bool) -> Result<(), Failure> {
    let bad = |why: String| Failure::Input(format!("--out {}: {why}", out.display()));
    match std::fs::metadata(out) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(bad("exists and is not a folder".into())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && !resume => {
            std::fs::create_dir_all(out)
                .map_err(|e| bad(format!("cannot create the dataset folder: {e}")))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Err(bad("--resume needs an existing dataset folder".into()))
        }
        Err(e) => Err(bad(format!("cannot use the folder: {e}"))),
    }
}

/// Threads per available core that `--threads` may ask for: beyond it workers only contend.
const THREADS_PER_CORE: usize = 4;

/// The worker threads for `runs` runs: `--threads` (≥ 1), else [`default_threads`]; at most
/// [`THREADS_PER_CORE`] × the available cores and at most `runs` (at least 1). A flag above
/// either bound is clamped with a warning on stderr.
pub(crate) fn worker_threads(flag: Option<usize>, runs: u64) -> Result<usize, Failure> {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let by_runs = usize::try_from(runs.max(1)).unwrap_or(usize::MAX);
    let Some(asked) = flag else {
        return Ok(default_threads().min(by_runs));
    };
    if asked == 0 {
        return Err(Failure::Input("--threads must be ≥ 1".into()));
    }
    let cap = (THREADS_PER_CORE * cores).min(by_runs);
    if asked > cap {
        eprintln!(
            "warning: --threads {asked} clamped to {cap} (at most {THREADS_PER_CORE} × the {cores} available cores and at most the {runs} runs to compute)"
        );
        return Ok(cap);
    }
    Ok(asked)
}

/// Exit statuses.
pub(crate) enum Outcome {
    /// All ok.
    Ok,
    /// Some runs failed.
    SomeFailed,
    /// Stopped by a signal before the shard's end ([`EXIT_INTERRUPTED`]).
    Interrupted,
}

/// A [`Stop`] that [`STOP_SIGNALS`] request (with their signal number), and a second SIGINT
/// that ends the process at once (status 130 = 128 + SIGINT, the shells' convention).
fn stop_on_signals() -> Result<Stop, Failure> {
    let stop = Stop::new();
    let engine =
        |e: std::io::Error| Failure::Engine(anyhow::anyhow!("cannot set a signal handler: {e}"));
    let second_int = Arc::new(AtomicBool::new(false));
    // Registered first, so the first SIGINT finds it unarmed and then arms it.
    signal_hook::flag::register_conditional_shutdown(SIGINT, 130, second_int.clone())
        .map_err(engine)?;
    signal_hook::flag::register(SIGINT, second_int).map_err(engine)?;
    for sig in STOP_SIGNALS {
        signal_hook::flag::register_usize(sig, stop.flag(), sig as usize).map_err(engine)?;
    }
    Ok(stop)
}

/// `SIGTERM` for 15 and so on.
fn signal_name(sig: usize) -> String {
    i32::try_from(sig)
        .ok()
        .and_then(signal_hook::low_level::signal_name)
        .map_or_else(|| format!("signal {sig}"), str::to_string)
}

/// A store error as bad input (a dataset of another sweep or layout, or no dataset) or as an
/// engine error.
fn store_failure(e: StoreError) -> Failure {
    match e {
        e @ (StoreError::WrongSweep { .. }
        | StoreError::LayoutMismatch { .. }
        | StoreError::NotADataset(_)) => Failure::Input(e.to_string()),
        e => Failure::Engine(e.into()),
    }
}

/// An error of the shard's run as bad input (the store errors [`store_failure`] takes as
/// such) or as an engine error.
fn engine_failure(e: EngineError) -> Failure {
    match e {
        EngineError::Store(
            e @ (StoreError::WrongSweep { .. }
            | StoreError::LayoutMismatch { .. }
            | StoreError::NotADataset(_)),
        ) => Failure::Input(e.to_string()),
        e => Failure::Engine(e.into()),
    }
}

/// The shard's quarantined parts and plausibility warnings, on stderr.
fn print_warnings(s: &Summary) {
    for q in &s.quarantined {
        eprintln!("quarantined damaged part: {q}");
    }
    for w in &s.warning_examples {
        eprintln!("warning: {w}");
    }
    if s.warned_now > s.warning_examples.len() as u64 {
        eprintln!(
            "warning: {} runs computed now have plausibility warnings in all (column `warnings` of the runs table)",
            s.warned_now
        );
    }
}

/// The summary: `report` as one JSON object with `--json` (`json`), else the text lines
/// under `label`, on stdout.
fn print_summary(json: bool, label: &str, s: &Summary, report: &RunReport) -> Result<(), Failure> {
    if json {
        super::print_report(report)?;
    } else {
        outln!(
            "{label}: {} runs in shard, {} done before, {} computed now ({} failed), {} failed in all, {:.2} s",
            s.in_shard,
            s.already_done,
            s.computed,
            s.failed_now,
            s.failed_total,
            s.seconds
        );
        outln!(
            "results in {}; next: {}",
            report.out,
            report.next.join("; ")
        );
    }
    Ok(())
}

/// The exit status of the shard's summary `s`; an interruption is said on stderr.
fn outcome(s: &Summary) -> Outcome {
    if let Some(sig) = s.interrupted {
        let left = s.in_shard - s.already_done - s.computed;
        eprintln!(
            "interrupted by {}: every finished run is committed, {left} of the shard's runs are still to do; resume with the same command",
            signal_name(sig)
        );
        return Outcome::Interrupted;
    }
    if s.failed_total > 0 {
        Outcome::SomeFailed
    } else {
        Outcome::Ok
    }
}

pub(crate) fn run(a: &RunArgs) -> Result<Outcome, Failure> {
    // First, so that a signal during the start-up (plan, scan) finds the handlers in place.
    let stop = stop_on_signals()?;
    let plan = Plan::load(&a.sweep, a.yes)?;
    let shard = select_shard(a.shard.as_deref(), a.shards, plan.output().shards)?;
    let in_shard = plan.shard_range(shard.index, shard.count);
    let threads = worker_threads(a.threads, in_shard.end - in_shard.start)?;
    check_out(&a.out, a.resume)?;
    let layout = Layout::new(&a.out);
    // Freeze the inputs into the dataset (or check them against its frozen copies), then run
    // the sweep re-planned from there: every run reads the copies the dataset keeps.
    store::open_dataset(&layout, &plan, shard.count, a.resume).map_err(store_failure)?;
    let plan = store::replan_frozen(&layout, &plan).map_err(store_failure)?;
    let label = format!("{} shard {}/{}", plan.name(), shard.index, shard.count);
    let reporter = Reporter::new(&label, a.quiet);
    let opts = RunOptions {
        threads,
        shard,
        resume: a.resume,
    };
    // The run function: the solver's, which continues chains.
    let simulate = &runner::Simulate;
    let s = runner::run_shard_until(&plan, &layout, opts, simulate, &reporter, &stop)
        .map_err(engine_failure)?;
    print_warnings(&s);
    let out = a.out.display().to_string();
    let report = RunReport {
        sweep: plan.name(),
        next: next_steps(&out, shard, s.failed_total),
        out,
        shard: shard.index,
        shards: shard.count,
        in_shard: s.in_shard,
        already_done: s.already_done,
        computed: s.computed,
        failed_now: s.failed_now,
        failed_total: s.failed_total,
        quarantined: &s.quarantined,
        seconds: s.seconds,
        interrupted: s.interrupted.map(signal_name),
    };
    print_summary(a.json, &label, &s, &report)?;
    Ok(outcome(&s))
}
