//! `gearsweep run SWEEP -o DIR [-j N] [--shard I/N | --shards N] [--resume] [--yes] [--json]`:
//! run one shard of a sweep into a dataset folder. Exit 0 all runs ok, 3 some failed, 2 bad
//! input (nothing written), 1 engine error. The last line says where the results are and what
//! to run next (`--json`: the same as one JSON object).

use std::path::PathBuf;

use crate::cli::Failure;
use crate::sweep::plan::Plan;
use crate::sweep::progress::Reporter;
use crate::sweep::runner::{self, EngineError, RunOptions, ShardSel};
use crate::sweep::store::{self, Layout, StoreError};

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub(crate) struct RunArgs {
    /// Sweep file (TOML).
    sweep: PathBuf,
    /// Dataset folder (created; rerunning into it resumes).
    #[arg(short = 'o', long, env = "GEARSWEEP_OUT")]
    out: PathBuf,
    /// Worker threads (default: available cores).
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

/// Exit statuses.
pub(crate) enum Outcome {
    /// All ok.
    Ok,
    /// Some runs failed.
    SomeFailed,
}

pub(crate) fn run(a: &RunArgs) -> Result<Outcome, Failure> {
    let plan = Plan::load(&a.sweep, a.yes)?;
    let shard = select_shard(a.shard.as_deref(), a.shards, plan.output().shards)?;
    let threads = match a.threads {
        Some(0) => return Err(Failure::Input("--threads must be ≥ 1".into())),
        Some(n) => n,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let layout = Layout::new(&a.out);
    // Freeze the inputs into the dataset (or check them against its frozen copies), then run
    // the sweep re-planned from there: every run reads the copies the dataset keeps.
    let store_failure = |e: StoreError| match e {
        e @ (StoreError::WrongSweep { .. } | StoreError::NotADataset(_)) => {
            Failure::Input(e.to_string())
        }
        e => Failure::Engine(e.into()),
    };
    store::open_dataset(&layout, &plan, a.resume).map_err(store_failure)?;
    let plan = store::replan_frozen(&layout, &plan).map_err(store_failure)?;
    let label = format!("{} shard {}/{}", plan.name(), shard.index, shard.count);
    let reporter = Reporter::new(&label, a.quiet);
    let opts = RunOptions {
        threads,
        shard,
        resume: a.resume,
    };
    // The run function: the one line that changes when the solver lands.
    let simulate = &crate::post::run::simulate;
    let s = runner::run_shard(&plan, &layout, opts, simulate, &reporter).map_err(|e| match e {
        EngineError::Store(e @ (StoreError::WrongSweep { .. } | StoreError::NotADataset(_))) => {
            Failure::Input(e.to_string())
        }
        e => Failure::Engine(e.into()),
    })?;
    for q in &s.quarantined {
        eprintln!("quarantined damaged part: {q}");
    }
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
    };
    if a.json {
        super::print_report(&report)?;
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
    Ok(if s.failed_total > 0 {
        Outcome::SomeFailed
    } else {
        Outcome::Ok
    })
}
