//! `gearsweep slurm SWEEP --out DIR --shards N [--parallel P] [--array LIST] [--partition NAME]
//! [--time LIMIT] [--threads T] [--script PATH]`: write an sbatch array script that runs shard
//! `$SLURM_ARRAY_TASK_ID` of N with the same binary.
//!
//! Requeue-safe: a requeued or repeated task reruns into the same folder, which resumes (a run
//! is done iff its row is committed, and a duplicate execution of a shard rewrites identical
//! parts). The shard count is written into the script (`--shards N`): nothing is derived from
//! SLURM_ARRAY_TASK_COUNT, which counts only the submitted indices. `--array` takes the list
//! `gearsweep status` prints, to resubmit only the shards still to run.

use std::path::PathBuf;

use crate::cli::Failure;

/// Arguments of `slurm`.
#[derive(Debug, clap::Args)]
pub(crate) struct SlurmArgs {
    /// Sweep file (TOML).
    sweep: PathBuf,
    /// Dataset folder the tasks write into (shared by all tasks).
    #[arg(short = 'o', long, env = "GEARSWEEP_OUT")]
    out: PathBuf,
    /// Number of shards (array tasks 0..N-1).
    #[arg(long)]
    shards: u64,
    /// At most this many tasks at once (the `%P` throttle).
    #[arg(long)]
    parallel: Option<u64>,
    /// Submit only these shard ids, e.g. `1,3-4` (the list `gearsweep status` prints).
    #[arg(long)]
    array: Option<String>,
    /// Slurm partition.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task, e.g. `02:00:00`.
    #[arg(long)]
    time: Option<String>,
    /// Worker threads per task (also the task's `--cpus-per-task`). Default 1.
    #[arg(short = 'j', long, default_value_t = 1)]
    threads: usize,
    /// Where to write the script (default `DIR/.slurm/gearsweep-array.sbatch`).
    #[arg(long)]
    script: Option<PathBuf>,
}

fn valid_array(list: &str, shards: u64) -> bool {
    !list.is_empty()
        && list.split(',').all(|part| {
            let (a, b) = part.split_once('-').unwrap_or((part, part));
            matches!((a.trim().parse::<u64>(), b.trim().parse::<u64>()), (Ok(a), Ok(b)) if a <= b && b < shards)
        })
}

pub(crate) fn run(a: &SlurmArgs) -> Result<(), Failure> {
    // Validate the sweep now, so a bad file fails here and not in every task.
    let plan = crate::cli::load_sharded(&a.sweep, a.shards)?;
    if a.parallel == Some(0) || a.threads == 0 {
        return Err(Failure::Input(
            "--parallel and --threads must be ≥ 1".into(),
        ));
    }
    let array = match &a.array {
        Some(l) if valid_array(l, a.shards) => l.clone(),
        Some(l) => {
            return Err(Failure::Input(format!(
                "--array `{l}`: expected shard ids or ranges below {} such as `0,2-3`",
                a.shards
            )));
        }
        None => format!("0-{}", a.shards - 1),
    };
    let throttle = a.parallel.map(|p| format!("%{p}")).unwrap_or_default();
    let abs = |p: &std::path::Path| -> Result<PathBuf, Failure> {
        std::path::absolute(p).map_err(|e| Failure::Input(format!("{}: {e}", p.display())))
    };
    let sweep = abs(&a.sweep)?;
    let out = abs(&a.out)?;
    let exe = std::env::current_exe()
        .map_err(|e| Failure::Engine(anyhow::anyhow!("cannot locate the gearsweep binary: {e}")))?;
    let logs = out.join(".logs");
    std::fs::create_dir_all(&logs)
        .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", logs.display())))?;
    let script = match &a.script {
        Some(p) => abs(p)?,
        None => out.join(".slurm").join("gearsweep-array.sbatch"),
    };
    if let Some(parent) = script.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", parent.display())))?;
    }
    let q = |p: &std::path::Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# gearsweep sweep `{}`: {} runs in {} shards.\n",
        plan.name(),
        plan.total(),
        a.shards
    ));
    s.push_str(
        "# Written by `gearsweep slurm`; submit with `sbatch THIS_FILE`. Requeue-safe: a task\n",
    );
    s.push_str(
        "# rerun resumes its shard; `gearsweep status DIR` lists the shards still to run.\n",
    );
    s.push_str(&format!(
        "#SBATCH --job-name=gearsweep-{}\n",
        plan.name().replace(char::is_whitespace, "_")
    ));
    s.push_str(&format!("#SBATCH --array={array}{throttle}\n"));
    s.push_str(&format!(
        "#SBATCH --output={}/slurm-%A_%a.out\n",
        logs.display()
    ));
    s.push_str("#SBATCH --open-mode=append\n");
    s.push_str("#SBATCH --requeue\n");
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", a.threads));
    if let Some(p) = &a.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &a.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "exec {} run {} --out {} --shards {} --threads {} --quiet\n",
        q(&exe),
        q(&sweep),
        q(&out),
        a.shards,
        a.threads
    ));
    std::fs::write(&script, s)
        .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", script.display())))?;
    outln!("{}", script.display());
    eprintln!("submit with: sbatch {}", script.display());
    Ok(())
}
