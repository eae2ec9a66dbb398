//! The command line: argument parsing, file reading, exit codes, human and JSON output.
//!
//! Owns: the clap definitions and the exit-status contract — 0 success, 1 engine error,
//! 2 bad input (a message naming file, line, key and rule), 3 some runs failed (sweeps),
//! 75 a sweep run interrupted by a signal (resume with the same command);
//! the flag conventions every subcommand follows (one meaning per short flag: `-o` is `--out`,
//! what a command writes; `-j` is `--threads`; `-q` is `--quiet`; environment defaults
//! `GEARSWEEP_OUT` for a dataset folder and `GEARSWEEP_THREADS` for threads), shell completions
//! and the man page (both generated from these definitions).
//! Each subcommand lives in its own file; this is the only layer that touches the terminal.

/// `println!` for command output: a closed stdout (`gearsweep info … | head`) ends the process
/// quietly with status 0, as a pipeline expects, instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

mod compact;
mod info;
mod k8s;
mod modes;
mod plan;
mod report;
mod resonances;
mod ring;
mod ring_fit;
mod simulate;
mod slurm;
mod status;
mod sweep_run;
mod validate;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

use crate::model::system::System;
use crate::source::SpecError;

/// Sweeps of planetary gear dynamics with a flexible L-shaped ring gear.
#[derive(Debug, Parser)]
#[command(name = "gearsweep", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Derived geometry, kinematics, loads, lumped parameters and design checks of a system.
    Info(SystemArgs),
    /// Natural frequencies at mean mesh stiffness, classified: the lumped model (rigid ring) or
    /// the coupled planetary set with the ring's elastic modes (`--ring modal`).
    Modes(modes::ModesArgs),
    /// Resonance map: sun speeds where ring modes and lumped modes meet mesh harmonics,
    /// with the selection rules (docs/RING.md).
    Resonances(resonances::ResonancesArgs),
    /// The ring body: its section from `[ring.structure]` and the ring modes its
    /// `ring.source` gives, in the columns of the ring-modes table (docs/RING.md).
    Ring(ring::RingArgs),
    /// Fit the dimensions of a system's `[ring.structure]` to the paper's Table 2 (least
    /// squares on the FE frequencies; docs/RING.md).
    RingFit(ring_fit::RingFitArgs),
    /// One coupled run of a system: metrics of its steady window.
    Simulate(simulate::SimulateArgs),
    /// Write an sbatch array script that runs the shards of a sweep on a Slurm cluster.
    Slurm(slurm::SlurmArgs),
    /// Write a Kubernetes Indexed Job manifest that runs the shards of a sweep.
    K8s(k8s::K8sArgs),
    /// Print a schema: input formats `system`, `sweep`; dataset tables `runs`, `spectra`,
    /// `timeseries`.
    Schema {
        /// Which schema: `system`, `sweep`, `runs`, `spectra` or `timeseries`.
        #[arg(default_value = "system")]
        which: String,
    },
    /// Validate a sweep file and show its size, shard split and time/disk estimates.
    Plan(plan::PlanArgs),
    /// Run (one shard of) a sweep into a dataset folder; rerunning resumes.
    Run(sweep_run::RunArgs),
    /// Done / failed / missing runs per shard of a dataset, from its files.
    Status(status::StatusArgs),
    /// Merge small part files of a dataset without changing any value.
    Compact(compact::CompactArgs),
    /// Compute every verification check (published value beside ours) and write the
    /// validation document, docs/VALIDATION.md.
    Validate(validate::ValidateArgs),
    /// Figures (SVG, PNG, CSV) and an index.html from a dataset (docs/REPORT.md).
    Report(report::ReportArgs),
    /// Print a shell completion script, e.g. `gearsweep completions bash > ~/.local/share/bash-completion/completions/gearsweep`.
    Completions {
        /// Shell: bash, elvish, fish, powershell or zsh.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff), e.g. `gearsweep man > ~/.local/share/man/man1/gearsweep.1`;
    /// `--dir DIR` writes one page per subcommand there instead.
    Man {
        /// Folder for `gearsweep.1` and one `gearsweep-COMMAND.1` per subcommand.
        #[arg(long)]
        dir: Option<PathBuf>,
    },
}

#[derive(Debug, clap::Args)]
struct SystemArgs {
    /// System file (TOML), e.g. sweeps/systems/paper-l-ring.toml.
    system: PathBuf,
    /// Override the planet count (planets.count).
    #[arg(long)]
    planets: Option<i64>,
    /// Set any system parameter by key path, e.g. --set planets.enforce_assembly=false
    /// (repeatable; applied after the other options).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Machine-readable JSON on stdout (keys documented in docs/CLI.md).
    #[arg(long)]
    json: bool,
}

/// Failures at the binary edge, mapped to exit codes.
#[derive(Debug)]
pub(crate) enum Failure {
    /// Bad input: exit 2.
    Input(String),
    /// Engine error: exit 1.
    Engine(anyhow::Error),
}

impl From<SpecError> for Failure {
    fn from(e: SpecError) -> Self {
        Self::Input(e.to_string())
    }
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Self::Engine(e)
    }
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Info(a) => info::run(&a),
        Command::Modes(a) => modes::run(&a),
        Command::Resonances(a) => resonances::run(&a),
        Command::Ring(a) => ring::run(&a),
        Command::RingFit(a) => ring_fit::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Slurm(a) => slurm::run(&a),
        Command::K8s(a) => k8s::run(&a),
        Command::Schema { which } => schema(&which),
        Command::Plan(a) => plan::run(&a),
        Command::Status(a) => status::run(&a),
        Command::Compact(a) => compact::run(&a),
        Command::Validate(a) => match validate::run(&a) {
            Ok(validate::Outcome::Ok) => Ok(()),
            Ok(validate::Outcome::SomeFailed) => return ExitCode::from(3),
            Err(e) => Err(e),
        },
        Command::Report(a) => report::run(&a),
        Command::Completions { shell } => completions(shell),
        Command::Man { dir } => man(dir.as_deref()),
        Command::Run(a) => match sweep_run::run(&a) {
            Ok(sweep_run::Outcome::Ok) => Ok(()),
            Ok(sweep_run::Outcome::SomeFailed) => return ExitCode::from(3),
            Ok(sweep_run::Outcome::Interrupted) => {
                return ExitCode::from(sweep_run::EXIT_INTERRUPTED);
            }
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Engine(e)) => {
            eprintln!("error: {}", error_chain(&e));
            ExitCode::from(1)
        }
    }
}

/// An error and its causes on one line, each cause once: a cause whose text the message
/// already holds (`path: No space left on device` over the OS error itself) is not repeated.
fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for c in e.chain() {
        let t = c.to_string();
        if msg.contains(&t) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&t);
    }
    msg
}

fn read_text(path: &Path) -> Result<String, Failure> {
    crate::sweep::plan::read_fs(path)
        .map_err(|e| Failure::Input(format!("{}: cannot read the file: {e}", path.display())))
}

/// A reader for the files a system file names, relative to the system file's folder.
pub(crate) fn reader_beside(file: &Path) -> impl Fn(&str) -> Result<String, String> {
    let base = file.parent().map(Path::to_path_buf).unwrap_or_default();
    move |name: &str| {
        let p = base.join(name);
        crate::sweep::plan::read_fs(&p).map_err(|e| format!("{}: {e}", p.display()))
    }
}

/// Read and validate a system file with the common overrides applied, and load the files it
/// names.
fn load_system(a: &SystemArgs) -> Result<System, Failure> {
    load_system_with(&a.system, &system_overrides(a, None)?)
}

/// `--set KEY=VALUE` arguments as key-path overrides; one without `=` is bad input.
pub(crate) fn parse_sets(raw: &[String]) -> Result<Vec<(String, String)>, Failure> {
    raw.iter()
        .map(|s| {
            s.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| {
                    Failure::Input(format!(
                        "--set {s}: expected KEY=VALUE, e.g. --set errors.sun.eccentricity_um=10"
                    ))
                })
        })
        .collect()
}

/// The key-path overrides of a system command: `--planets N`, `--ring rigid|modal` (`modes`,
/// `resonances`; any other ring model is bad input), then the `--set` ones.
fn system_overrides(a: &SystemArgs, ring: Option<&str>) -> Result<Vec<(String, String)>, Failure> {
    let mut sets = Vec::new();
    if let Some(n) = a.planets {
        sets.push(("planets.count".to_string(), n.to_string()));
    }
    match ring {
        None => {}
        Some(r @ ("rigid" | "modal")) => sets.push(("ring.model".to_string(), format!("\"{r}\""))),
        Some(other) => {
            return Err(Failure::Input(format!(
                "--ring: unknown ring model `{other}` (known: rigid, modal)"
            )));
        }
    }
    sets.extend(parse_sets(&a.sets)?);
    Ok(sets)
}

/// Read, override by key path, validate and attach the named files.
pub(crate) fn load_system_with(path: &Path, sets: &[(String, String)]) -> Result<System, Failure> {
    let text = read_text(path)?;
    let file = path.display().to_string();
    Ok(System::from_toml_str_with_sets(
        &file,
        &text,
        sets,
        &reader_beside(path),
    )?)
}

/// Load and validate the sweep `path` for `shards` array tasks (`slurm`, `k8s`): the shard
/// count must lie in 1..=runs, so no task is empty.
pub(crate) fn load_sharded(path: &Path, shards: u64) -> Result<crate::sweep::plan::Plan, Failure> {
    let plan = crate::sweep::plan::Plan::load(path, true)?;
    plan.check_shard_count(shards)
        .map_err(|rule| Failure::Input(format!("--shards {shards}: {rule}")))?;
    Ok(plan)
}

fn schema(which: &str) -> Result<(), Failure> {
    let s = match which {
        "system" => crate::model::raw::system_schema_json(),
        "sweep" => crate::sweep::spec::sweep_schema_json(),
        t => match crate::sweep::tables::TableKind::parse(t) {
            Some(k) => crate::sweep::tables::table_schema_json(k),
            None => {
                return Err(Failure::Input(format!(
                    "unknown schema `{t}`; known: system, sweep, runs, spectra, timeseries"
                )));
            }
        },
    };
    outln!("{s}");
    Ok(())
}

/// The completion script of `shell` for every subcommand and flag, on stdout.
fn completions(shell: clap_complete::Shell) -> Result<(), Failure> {
    let mut buf = Vec::new();
    clap_complete::generate(shell, &mut Cli::command(), "gearsweep", &mut buf);
    write_stdout(&buf)
}

/// The man page `gearsweep(1)` on stdout, or with `dir` one page per command written there
/// (`gearsweep.1`, `gearsweep-run.1`, …).
fn man(dir: Option<&Path>) -> Result<(), Failure> {
    let engine = |e: std::io::Error| Failure::Engine(e.into());
    if let Some(d) = dir {
        std::fs::create_dir_all(d).map_err(|e| {
            Failure::Input(format!("{}: cannot create the folder: {e}", d.display()))
        })?;
        return clap_mangen::generate_to(Cli::command(), d).map_err(engine);
    }
    let mut buf = Vec::new();
    clap_mangen::Man::new(Cli::command())
        .render(&mut buf)
        .map_err(engine)?;
    write_stdout(&buf)
}

/// Bytes to stdout; a closed stdout ends the process quietly with status 0, as `outln!` does.
fn write_stdout(bytes: &[u8]) -> Result<(), Failure> {
    use std::io::Write as _;
    if std::io::stdout().write_all(bytes).is_err() {
        std::process::exit(0);
    }
    Ok(())
}

fn print_json(v: &serde_json::Value) -> Result<(), Failure> {
    let s = serde_json::to_string_pretty(v).map_err(|e| Failure::Engine(e.into()))?;
    outln!("{s}");
    Ok(())
}

/// A library report as pretty JSON. Through `serde_json::Value`, whose objects (a `BTreeMap`
/// without serde_json's `preserve_order` feature) list their keys in sorted order, so the output
/// does not depend on the order of the report's fields.
fn print_report<T: serde::Serialize>(report: &T) -> Result<(), Failure> {
    let v = serde_json::to_value(report).map_err(|e| Failure::Engine(e.into()))?;
    print_json(&v)
}

/// A library report's text form (`Display`, every line ending in a newline). A closed stdout
/// ends the process quietly with status 0, as `outln!` does.
fn print_text(report: &impl std::fmt::Display) {
    use std::io::Write as _;
    if write!(std::io::stdout(), "{report}").is_err() {
        std::process::exit(0);
    }
}
