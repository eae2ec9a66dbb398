//! `gearsweep slurm SWEEP --out DIR --shards N [--parallel P] [--array LIST | --missing]
//! [--partition NAME] [--time LIMIT] [--mem SIZE] [--signal SIG@SECS] [--sbatch OPT]…
//! [--prelude LINE]… [--threads T] [--bin PATH] [--script PATH] [--submit]`: write an sbatch
//! array script that runs shard `$SLURM_ARRAY_TASK_ID` of N (and submit it with `--submit`).
//!
//! Requeue-safe: a requeued or repeated task reruns into the same folder, which resumes (a run
//! is done iff its row is committed, and a duplicate execution of a shard rewrites identical
//! parts). The shard count is written into the script (`--shards N`): nothing is derived from
//! SLURM_ARRAY_TASK_COUNT, which counts only the submitted indices. `--array` takes the list
//! `gearsweep status` prints; `--missing` computes that list from the dataset itself, so
//! `gearsweep slurm … --missing --submit` resubmits what is still to run in one step. With a
//! time limit, the task gets a warning signal before it (default two minutes), commits its
//! finished runs and requeues itself ([`script`]).

mod script;

use std::path::{Path, PathBuf};

use crate::cli::Failure;
use crate::sweep::plan::Plan;
use crate::sweep::store::{self, Layout, Manifest};

pub(crate) use script::ScriptError;
use script::{Script, TimeLimit, Warning};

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
    #[arg(long, conflicts_with = "missing")]
    array: Option<String>,
    /// Submit only the shards of N that still have runs to do in the dataset DIR.
    #[arg(long)]
    missing: bool,
    /// Slurm partition.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task in Slurm's form, e.g. `02:00:00` or `1-00:00:00`.
    #[arg(long)]
    time: Option<String>,
    /// Memory per task in Slurm's form, e.g. `4G` (sbatch `--mem`).
    #[arg(long)]
    mem: Option<String>,
    /// Warning before the time limit, `SIG@SECONDS` (USR1 or USR2): the task commits its
    /// finished runs and requeues itself. Default with --time: USR1 two minutes before (a
    /// quarter of a limit under 8 minutes); `none` for no warning.
    #[arg(long)]
    signal: Option<String>,
    /// Requeues of a task after warnings, at most (default 20).
    #[arg(long, default_value_t = 20)]
    max_requeues: u32,
    /// Another sbatch option for every task, long form, e.g. `--sbatch=--account=proj`
    /// (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    sbatch: Vec<String>,
    /// A shell line run before the sweep, e.g. `--prelude 'module load gcc/13'` (repeatable,
    /// run in order as written).
    #[arg(long, value_name = "LINE", allow_hyphen_values = true)]
    prelude: Vec<String>,
    /// Worker threads per task (also the task's `--cpus-per-task`). Default 1.
    #[arg(short = 'j', long, default_value_t = 1)]
    threads: usize,
    /// The gearsweep binary the tasks run (default: this one); it must be on a path every
    /// node sees.
    #[arg(long = "bin", value_name = "PATH")]
    bin: Option<PathBuf>,
    /// Where to write the script (default `DIR/.slurm/gearsweep-array.sbatch`).
    #[arg(long)]
    script: Option<PathBuf>,
    /// Submit the script with `sbatch --parsable` and print the job id instead of the path.
    #[arg(long)]
    submit: bool,
}

impl From<ScriptError> for Failure {
    fn from(e: ScriptError) -> Self {
        Self::Input(e.to_string())
    }
}

fn valid_array(list: &str, shards: u64) -> bool {
    !list.is_empty()
        && list.split(',').all(|part| {
            let (a, b) = part.split_once('-').unwrap_or((part, part));
            matches!((a.trim().parse::<u64>(), b.trim().parse::<u64>()), (Ok(a), Ok(b)) if a <= b && b < shards)
        })
}

/// An absolute path as text for the script: UTF-8 and one line.
fn abs_text(flag: &str, p: &Path) -> Result<String, Failure> {
    let a = std::path::absolute(p).map_err(|e| Failure::Input(format!("{}: {e}", p.display())))?;
    let t = a
        .to_str()
        .ok_or_else(|| Failure::Input(format!("{flag} {}: not a UTF-8 path", a.display())))?;
    script::one_line(flag, t)?;
    Ok(t.to_string())
}

/// Folders that are usually local to each node: a path there is not seen by the other nodes.
const NODE_LOCAL: [&str; 5] = [
    "/tmp/",
    "/var/tmp/",
    "/dev/shm/",
    "/run/",
    "/scratch/local/",
];

/// A warning for each path that looks node-local (under [`NODE_LOCAL`] or `$TMPDIR`).
fn node_local_warnings(paths: &[(&str, &str)]) -> Vec<String> {
    let tmpdir = std::env::var("TMPDIR")
        .ok()
        .filter(|t| t.starts_with('/') && t.len() > 1)
        .map(|t| format!("{}/", t.trim_end_matches('/')));
    paths
        .iter()
        .filter(|(_, p)| {
            NODE_LOCAL.iter().any(|l| p.starts_with(l))
                || tmpdir.as_deref().is_some_and(|t| p.starts_with(t))
        })
        .map(|(what, p)| {
            format!(
                "warning: {what} {p} is on a path that is usually local to a node; the tasks on other nodes will not see it{}",
                if *what == "the binary" { " (pass --bin PATH on a shared file system)" } else { "" }
            )
        })
        .collect()
}

/// The shards of `shards` that still have runs to do in the dataset `out` of `plan`.
fn missing_shards(plan: &Plan, out: &Path, shards: u64) -> Result<Vec<u64>, Failure> {
    let layout = Layout::new(out);
    let m = Manifest::read(&layout).map_err(|e| {
        Failure::Input(format!(
            "--missing: {e} (submit without --missing to start it)"
        ))
    })?;
    if m.spec_hash != plan.spec_hash() {
        return Err(Failure::Input(format!(
            "--missing: {} belongs to sweep `{}` (hash {}), not to this sweep file (hash {})",
            out.display(),
            m.name,
            m.spec_hash,
            plan.spec_hash()
        )));
    }
    let sc = store::scan(&layout, m.total, &m.spec_hash, false)
        .map_err(|e| Failure::Engine(e.into()))?;
    Ok((0..shards)
        .filter(|&i| {
            // The planner's split (whole chains of a chained sweep), as the tasks run it.
            let r = plan.shard_range(i, shards);
            sc.done.count_range(r.start, r.end) < r.end - r.start
        })
        .collect())
}

/// The `--array` list: `--array`, the missing shards, or all; `None` if nothing is missing.
fn array_of(a: &SlurmArgs, plan: &Plan) -> Result<Option<String>, Failure> {
    if let Some(l) = &a.array {
        script::one_line("--array", l)?;
        if !valid_array(l, a.shards) {
            return Err(Failure::Input(format!(
                "--array `{l}`: expected shard ids or ranges below {} such as `0,2-3`",
                a.shards
            )));
        }
        return Ok(Some(l.clone()));
    }
    if a.missing {
        let todo = missing_shards(plan, &a.out, a.shards)?;
        return Ok((!todo.is_empty()).then(|| crate::cli::status::array_list(&todo)));
    }
    Ok(Some(format!("0-{}", a.shards - 1)))
}

/// The time limit and the warning before it.
fn limits(a: &SlurmArgs) -> Result<(Option<TimeLimit>, Option<Warning>), Failure> {
    let time = a.time.as_deref().map(TimeLimit::parse).transpose()?;
    let limit = time.as_ref().and_then(|t| t.seconds);
    let warning = match a.signal.as_deref() {
        Some("none") => None,
        Some(s) => Some(Warning::parse(s)?),
        None => limit.map(Warning::default_for),
    };
    if let (Some(w), Some(l)) = (warning, limit)
        && u64::from(w.seconds) >= l
    {
        return Err(Failure::Input(format!(
            "--signal {}@{}: the warning must come before the time limit ({l} s)",
            w.signal, w.seconds
        )));
    }
    Ok((time, warning))
}

/// Check every flag and build the script.
fn build(a: &SlurmArgs, plan: &Plan, array: String) -> Result<Script, Failure> {
    if a.parallel == Some(0) || a.threads == 0 {
        return Err(Failure::Input(
            "--parallel and --threads must be ≥ 1".into(),
        ));
    }
    let (time, warning) = limits(a)?;
    if let Some(m) = &a.mem {
        script::check_mem(m)?;
    }
    if let Some(p) = &a.partition {
        script::one_line("--partition", p)?;
        if p.is_empty() || p.contains(char::is_whitespace) {
            return Err(Failure::Input(format!(
                "--partition `{}`: expected a partition name",
                p.escape_debug()
            )));
        }
    }
    for e in &a.sbatch {
        script::check_extra(e)?;
    }
    for l in &a.prelude {
        script::one_line("--prelude", l)?;
    }
    let exe = match &a.bin {
        Some(b) => abs_text("--bin", b)?,
        None => {
            let e = std::env::current_exe().map_err(|e| {
                Failure::Engine(anyhow::anyhow!("cannot locate the gearsweep binary: {e}"))
            })?;
            abs_text("the binary", &e)?
        }
    };
    let out = abs_text("--out", &a.out)?;
    Ok(Script {
        sweep_name: plan.name().to_string(),
        total: plan.total(),
        shards: a.shards,
        array,
        parallel: a.parallel,
        job_name: script::job_name(plan.name()),
        logs: format!("{}/.logs", out.trim_end_matches('/')),
        threads: a.threads,
        partition: a.partition.clone(),
        time,
        mem: a.mem.clone(),
        warning,
        max_requeues: a.max_requeues,
        extra: a.sbatch.clone(),
        prelude: a.prelude.clone(),
        exe,
        sweep: abs_text("SWEEP", &a.sweep)?,
        out,
    })
    .and_then(|s| {
        // Every #SBATCH value can be written (nothing is written otherwise).
        s.render()?;
        Ok(s)
    })
}

/// Write `text` to `path` (its folder created): a staging file renamed into place, so a
/// reader never sees half a script.
fn write_script(path: &Path, text: &str) -> Result<(), Failure> {
    let err =
        |p: &Path, e: std::io::Error| Failure::Engine(anyhow::anyhow!("{}: {e}", p.display()));
    let parent = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| err(parent, e))?;
    let tmp = parent.join(format!(
        ".{}.{}.tmp",
        path.file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("script"),
        std::process::id()
    ));
    std::fs::write(&tmp, text).map_err(|e| err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(path, e)
    })
}

/// `sbatch --parsable SCRIPT`: the job id.
fn submit(script: &Path) -> Result<String, Failure> {
    let o = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .stdin(std::process::Stdio::null())
        .output()
        .map_err(|e| Failure::Engine(anyhow::anyhow!("cannot run sbatch: {e}")))?;
    if !o.status.success() {
        return Err(Failure::Engine(anyhow::anyhow!(
            "sbatch {} failed ({}): {}",
            script.display(),
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        )));
    }
    let id = String::from_utf8_lossy(&o.stdout);
    Ok(id.trim().split(';').next().unwrap_or_default().to_string())
}

pub(crate) fn run(a: &SlurmArgs) -> Result<(), Failure> {
    // Validate the sweep now, so a bad file fails here and not in every task.
    let plan = crate::cli::load_sharded(&a.sweep, a.shards)?;
    let Some(array) = array_of(a, &plan)? else {
        eprintln!(
            "nothing to submit: every shard of {} in {} shards is done",
            a.out.display(),
            a.shards
        );
        return Ok(());
    };
    let script = build(a, &plan, array)?;
    for w in node_local_warnings(&[
        ("the binary", &script.exe),
        ("the sweep file", &script.sweep),
        ("the dataset folder", &script.out),
    ]) {
        eprintln!("{w}");
    }
    let path = match &a.script {
        Some(p) => std::path::absolute(p)
            .map_err(|e| Failure::Input(format!("--script {}: {e}", p.display())))?,
        None => a.out.join(".slurm").join("gearsweep-array.sbatch"),
    };
    let logs = PathBuf::from(&script.logs);
    std::fs::create_dir_all(&logs)
        .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", logs.display())))?;
    write_script(&path, &script.render()?)?;
    if a.submit {
        let id = submit(&path)?;
        outln!("{id}");
        eprintln!(
            "submitted {} as job {id} (--array={})",
            path.display(),
            script.array
        );
    } else {
        outln!("{}", path.display());
        eprintln!("submit with: sbatch {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests;
