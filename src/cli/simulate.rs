//! `gearsweep simulate SYSTEM [--speed-rpm X] [--planets N] [--set key.path=value]... [--json]`:
//! one coupled run, its metrics ([`crate::post::run_report::RunReport`]) printed as a table or
//! JSON (keys = the runs-table metric columns, documented in docs/CLI.md); with `--coexist
//! [--starts N] [--seed S]` the coexistence probe of `post::coexist` instead.

use super::{Failure, load_system_with, print_report, print_text};
use crate::post::coexist::CoexistOptions;
use crate::post::record::OutputOptions;
use crate::post::run::simulate;
use crate::post::run_report::RunReport;

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub(super) struct SimulateArgs {
    /// System file (TOML).
    system: std::path::PathBuf,
    /// Sun speed in rpm (operating.sun_speed_rpm).
    #[arg(long)]
    speed_rpm: Option<f64>,
    /// Planet count (planets.count).
    #[arg(long)]
    planets: Option<i64>,
    /// Set any system parameter by key path, e.g. --set errors.sun.eccentricity_um=10.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Probe coexisting orbits: run from rest, from the linear steady state and from
    /// --starts perturbations of it, and report the distinct orbits reached (docs/CLI.md).
    #[arg(long)]
    coexist: bool,
    /// Perturbed starts of --coexist (1 to 1000; default 4).
    #[arg(long, allow_negative_numbers = true)]
    starts: Option<i64>,
    /// Seed of the perturbations of --coexist (≥ 0; default 1).
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<i64>,
    /// Also write the run's tables (runs, spectra, time series) as a one-run gearsweep dataset
    /// in this folder (created; the same layout and schemas as a sweep's).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
}

/// A TOML literal for a `--set` value: the value itself when it parses as TOML, else a string.
fn toml_literal(v: &str) -> String {
    match toml::from_str::<toml::Table>(&format!("v = {v}")) {
        Ok(_) => v.to_string(),
        Err(_) => toml::Value::String(v.to_string()).to_string(),
    }
}

/// Write the run as a one-run dataset: a sweep with no axes whose `[set]` holds the overrides,
/// executed by the sweep engine (so identity, schemas, footer metadata and the commit protocol
/// are those of every dataset). The engine computes the run itself; results are bit-identical
/// to the printed ones (the solver is deterministic).
fn write_dataset(
    system: &std::path::Path,
    sets: &[(String, String)],
    out: &std::path::Path,
) -> Result<(), Failure> {
    use crate::sweep::{plan::Plan, progress::Reporter, runner, store::Layout};
    let abs = std::path::absolute(system)
        .map_err(|e| Failure::Input(format!("{}: {e}", system.display())))?;
    let mut spec = format!(
        "name = \"simulate\"\nsystem = {}\n[output]\ntimeseries = true\n[set]\n",
        toml::Value::String(abs.display().to_string())
    );
    for (k, v) in sets {
        spec.push_str(&format!(
            "{} = {}\n",
            toml::Value::String(k.clone()),
            toml_literal(v)
        ));
    }
    let tmp = std::env::temp_dir().join(format!("gearsweep-simulate-{}.toml", std::process::id()));
    std::fs::write(&tmp, &spec)
        .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", tmp.display())))?;
    let plan = Plan::load(&tmp, false);
    let _ = std::fs::remove_file(&tmp);
    let plan = plan?;
    let layout = Layout::new(out);
    let reporter = Reporter::new("simulate", true);
    let opts = runner::RunOptions {
        threads: 1,
        shard: runner::ShardSel { index: 0, count: 1 },
        resume: false,
    };
    let s = runner::run_shard(&plan, &layout, opts, &crate::post::run::simulate, &reporter)
        .map_err(|e| Failure::Engine(e.into()))?;
    eprintln!(
        "wrote {} (runs, spectra, timeseries; {} run)",
        out.display(),
        s.computed + s.already_done
    );
    Ok(())
}

pub(super) fn run(a: &SimulateArgs) -> Result<(), Failure> {
    let file = a.system.display().to_string();
    let mut sets = Vec::new();
    if let Some(s) = a.speed_rpm {
        sets.push(("operating.sun_speed_rpm".to_string(), format!("{s:?}")));
    }
    if let Some(n) = a.planets {
        sets.push(("planets.count".to_string(), n.to_string()));
    }
    sets.extend(super::parse_sets(&a.sets)?);
    let coexist = coexist_options(a)?;
    let sys = load_system_with(&a.system, &sets)?;
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    if let Some(opts) = coexist {
        let report = crate::post::coexist::probe(&sys, &crate::solve::run::Caches::new(), &opts)
            .map_err(|e| Failure::Engine(anyhow::anyhow!("{file}: run failed: {e}")))?;
        if a.json {
            return print_report(&report);
        }
        print_text(&report);
        return Ok(());
    }
    if let Some(out) = &a.out {
        write_dataset(&a.system, &sets, out)?;
    }
    let out = simulate(
        &sys,
        &OutputOptions::default(),
        &crate::solve::run::Caches::new(),
    )
    .map_err(|e| Failure::Engine(anyhow::anyhow!("{file}: run failed: {e}")))?;
    let report = RunReport::new(&sys, &out);
    if a.json {
        return print_report(&report);
    }
    print_text(&report);
    Ok(())
}

/// Most perturbed starts of one probe (each is a full run).
const MAX_STARTS: i64 = 1000;

/// The options of `--coexist`, checked: `--starts` ≥ 1, `--seed` ≥ 0, neither without
/// `--coexist`, and no `--out` with it (a probe is several runs, not one dataset row).
fn coexist_options(a: &SimulateArgs) -> Result<Option<CoexistOptions>, Failure> {
    if !a.coexist {
        for (name, given) in [
            ("--starts", a.starts.is_some()),
            ("--seed", a.seed.is_some()),
        ] {
            if given {
                return Err(Failure::Input(format!("{name} needs --coexist")));
            }
        }
        return Ok(None);
    }
    if a.out.is_some() {
        return Err(Failure::Input(
            "--out cannot be combined with --coexist (a probe is several runs)".into(),
        ));
    }
    let starts = a.starts.unwrap_or(4);
    if !(1..=MAX_STARTS).contains(&starts) {
        return Err(Failure::Input(format!(
            "--starts {starts}: must be 1 to {MAX_STARTS} (perturbed starts besides rest and linear)"
        )));
    }
    let seed = a.seed.unwrap_or(1);
    if seed < 0 {
        return Err(Failure::Input(format!("--seed {seed}: must be >= 0")));
    }
    Ok(Some(CoexistOptions {
        perturbed: starts as usize,
        seed: seed as u64,
    }))
}
