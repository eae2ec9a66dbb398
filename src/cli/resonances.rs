//! `gearsweep resonances SYSTEM [--planets N] [--convention paper|moving-load|modal-force]
//! [--ring rigid|modal] [--harmonics L] [--json]`: the resonance map
//! ([`crate::post::resonance_map::ResonanceMap`], docs/RING.md §2) of the system's ring modes and
//! lumped modes, or, with `modal-force`, the map of the simulation's own modes ranked by the
//! response the mesh excitation predicts ([`crate::post::resonance_forces::ForcedMap`]).
//!
//! `--convention carrier-frame` prints the carrier-frame modes and their crossings with the mesh
//! harmonics ([`crate::post::modes::CarrierReport`]); `--verify` checks the modal-force
//! predictions against simulated speed scans at fixed torque ([`crate::sweep::verify`]).
//!
//! The ring modes are those `ring.modes_file` (read relative to the system file's directory) or
//! `ring.source = "analytic"` names, even when `ring.model = "rigid"`.

use std::path::Path;

use super::{Failure, SystemArgs, load_system, load_system_with, print_report, print_text};
use crate::post::modes::{CarrierCampbell, CarrierReport};
use crate::post::resonance::Convention;
use crate::post::resonance_forces::ForcedMap;
use crate::post::resonance_map::{self, ResonanceMap, ResonanceMapError};
use crate::sweep::verify;

/// Arguments of `resonances`.
#[derive(Debug, clap::Args)]
pub(super) struct ResonancesArgs {
    #[command(flatten)]
    system: SystemArgs,
    /// Ring-mode resonance condition: `paper` (l·f_mesh = f_mode, the paper's Table 4),
    /// `moving-load` ((l z_r ± m) f_carrier = f_mode), or `modal-force` (the simulation's own
    /// modes at mean mesh stiffness, l·f_mesh = f_mode, ranked by the predicted response).
    #[arg(long, default_value = "paper")]
    convention: String,
    /// With `modal-force`: the ring model, `rigid` or `modal` (default: the system's
    /// `ring.model`).
    #[arg(long)]
    ring: Option<String>,
    /// Highest mesh harmonic l (1..=20).
    #[arg(long, default_value_t = 1)]
    harmonics: u32,
    /// Check the `modal-force` predictions against the simulation: scan the sun speed around
    /// each significant prediction at fixed torque and report the simulated peaks.
    #[arg(long)]
    verify: bool,
    /// With `--verify`: half-width of the scan around each prediction, percent (`15%` or `15`).
    #[arg(long, default_value = "15%")]
    span: String,
    /// With `--verify`: relative speed step of the scan, percent.
    #[arg(long, default_value = "0.5%")]
    step: String,
    /// With `--verify`: the speed tolerance between a prediction and a peak, percent.
    #[arg(long, default_value = "1%")]
    tolerance: String,
    /// With `--verify`: lowest predicted speed checked (rpm; default half the system's speed).
    #[arg(long)]
    from_rpm: Option<f64>,
    /// With `--verify`: highest predicted speed checked (rpm; default 1.5 × the system's speed).
    #[arg(long)]
    to_rpm: Option<f64>,
    /// With `--verify`: worker threads (default: all cores).
    #[arg(long, short = 'j')]
    threads: Option<usize>,
}

/// A percentage argument (`15%` or `15`) as a fraction.
fn percent(flag: &str, v: &str) -> Result<f64, Failure> {
    let t = v.trim();
    let t = t.strip_suffix('%').unwrap_or(t).trim();
    match t.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 && x < 100.0 => Ok(x / 100.0),
        _ => Err(Failure::Input(format!(
            "--{flag}: `{v}` is not a percentage in (0, 100) (e.g. `15%`)"
        ))),
    }
}

pub(super) fn run(a: &ResonancesArgs) -> Result<(), Failure> {
    if a.verify {
        return verify(a);
    }
    if a.convention == "carrier-frame" {
        return carrier(a);
    }
    let verify_only = [
        ("--from-rpm", a.from_rpm.is_some()),
        ("--to-rpm", a.to_rpm.is_some()),
        ("--threads", a.threads.is_some()),
    ];
    if let Some((flag, _)) = verify_only.iter().find(|f| f.1) {
        return Err(Failure::Input(format!("{flag}: only with --verify")));
    }
    if a.convention == "modal-force" {
        return forced(a);
    }
    if a.ring.is_some() {
        return Err(Failure::Input(
            "--ring: only with --convention modal-force (the other conventions use the ring \
             modes the system names, whatever ring.model says)"
                .into(),
        ));
    }
    let convention = Convention::from_name(&a.convention).ok_or_else(|| {
        Failure::Input(format!(
            "--convention: unknown convention `{}` (known: paper, moving-load, modal-force, \
             carrier-frame)",
            a.convention
        ))
    })?;
    if !(1..=20).contains(&a.harmonics) {
        return Err(Failure::Input(format!(
            "--harmonics: must be in 1..=20 (got {})",
            a.harmonics
        )));
    }
    let sys = load_system(&a.system)?;
    let file = &a.system.system;
    let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    let read = |p: &str| -> Result<String, String> {
        std::fs::read_to_string(dir.join(p)).map_err(|e| e.to_string())
    };
    let modes = resonance_map::map_modes(&sys, &read, resonance_map::uses_coupled(convention))
        .map_err(|e| failure(e, file, &dir, sys.ring().modes_file.as_deref()))?;
    let map = ResonanceMap::new(&sys, &modes, convention, a.harmonics);
    if a.system.json {
        return print_report(&map);
    }
    print_text(&map);
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// The key-path overrides of `--planets` and `--ring`.
fn forced_sets(a: &ResonancesArgs) -> Result<Vec<(String, String)>, Failure> {
    if !(1..=20).contains(&a.harmonics) {
        return Err(Failure::Input(format!(
            "--harmonics: must be in 1..=20 (got {})",
            a.harmonics
        )));
    }
    let sets = super::system_overrides(&a.system, a.ring.as_deref())?;
    Ok(sets)
}

/// `--convention modal-force`: the [`ForcedMap`] of the system with its (or `--ring`'s) ring
/// model.
fn forced(a: &ResonancesArgs) -> Result<(), Failure> {
    let sets = forced_sets(a)?;
    let sys = load_system_with(&a.system.system, &sets)?;
    let caches = crate::solve::run::Caches::new();
    let map = ForcedMap::new(&sys, a.harmonics, &caches)
        .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", a.system.system.display())))?;
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    if a.system.json {
        return print_report(&map);
    }
    print_text(&map);
    Ok(())
}

/// `--verify`: the significant `modal-force` predictions against simulated speed scans at fixed
/// torque ([`verify::verify`]).
fn verify(a: &ResonancesArgs) -> Result<(), Failure> {
    if a.convention != "paper" && a.convention != "modal-force" {
        return Err(Failure::Input(format!(
            "--verify checks the modal-force map; --convention {} cannot be verified",
            a.convention
        )));
    }
    let mut sets = forced_sets(a)?;
    sets.push(("operating.load".to_string(), "\"torque\"".to_string()));
    let file = &a.system.system;
    let sys = load_system_with(file, &sets)?;
    let rpm = sys.operating().sun_speed_rpm;
    let settings = verify::Settings {
        from_rpm: a.from_rpm.unwrap_or(0.5 * rpm),
        to_rpm: a.to_rpm.unwrap_or(1.5 * rpm),
        span: percent("span", &a.span)?,
        step: percent("step", &a.step)?,
        tolerance: percent("tolerance", &a.tolerance)?,
        harmonics: a.harmonics,
        threads: a.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        }),
    };
    let read = |p: &Path| crate::sweep::plan::read_fs(p);
    let src = verify::ScanSource {
        system: file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        dir: file.parent().map(Path::to_path_buf).unwrap_or_default(),
        read: &read,
        sets,
    };
    let caches = crate::solve::run::Caches::new();
    let v = verify::verify(&sys, &src, &settings, &caches).map_err(|e| match e {
        verify::VerifyError::Settings(m) => Failure::Input(m),
        verify::VerifyError::Spec(s) => Failure::from(s),
        other => Failure::Engine(anyhow::anyhow!("{}: {other}", file.display())),
    })?;
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    if a.system.json {
        return print_report(&v);
    }
    print_text(&v);
    Ok(())
}

/// Speeds of the carrier-frame Campbell data: this many, evenly spaced.
const CAMPBELL_SPEEDS: usize = 101;

/// `--convention carrier-frame`: the carrier-frame modes at the system's speed and the
/// crossings of the mesh harmonics with their branches over the speed range
/// ([`CarrierCampbell`]).
fn carrier(a: &ResonancesArgs) -> Result<(), Failure> {
    if a.threads.is_some() {
        return Err(Failure::Input("--threads: only with --verify".into()));
    }
    let sets = forced_sets(a)?;
    let file = &a.system.system;
    let sys = load_system_with(file, &sets)?;
    let rpm = sys.operating().sun_speed_rpm;
    let (lo, hi) = (
        a.from_rpm.unwrap_or(0.5 * rpm),
        a.to_rpm.unwrap_or(1.5 * rpm),
    );
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(Failure::Input(format!(
            "--from-rpm {lo} --to-rpm {hi}: needs 0 < from < to"
        )));
    }
    let mut speeds: Vec<f64> = (0..CAMPBELL_SPEEDS)
        .map(|i| lo + (hi - lo) * i as f64 / (CAMPBELL_SPEEDS - 1) as f64)
        .collect();
    speeds.push(rpm);
    let caches = crate::solve::run::Caches::new();
    let c = CarrierCampbell::new(&sys, &caches, &speeds)
        .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", file.display())))?;
    let report = CarrierReport::new(c, a.harmonics);
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    if a.system.json {
        return print_report(&report);
    }
    print_text(&report);
    Ok(())
}

/// The exit status and message of a map error, naming the files as the user can find them
/// (the modes file relative to the system file's folder `dir`).
fn failure(e: ResonanceMapError, file: &Path, dir: &Path, modes_file: Option<&str>) -> Failure {
    match e {
        ResonanceMapError::NoGears => Failure::Input(format!(
            "{}: the resonance map needs tooth counts ([gears])",
            file.display()
        )),
        ResonanceMapError::NoRingModes => Failure::Input(format!(
            "{}: no ring modes: give ring.modes_file (a CSV of schemas/ring-modes.v1.json) or \
             ring.source = \"analytic\"",
            file.display()
        )),
        ResonanceMapError::RingModes(mut s) => {
            if modes_file == Some(s.file.as_str()) {
                s.file = dir.join(&s.file).display().to_string();
            }
            Failure::from(s)
        }
        ResonanceMapError::Lumped(m) => Failure::Engine(m.into()),
        other => Failure::Engine(anyhow::anyhow!("{other}")),
    }
}
