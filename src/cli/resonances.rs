//! `gearsweep resonances SYSTEM [--planets N] [--convention paper|moving-load|modal-force]
//! [--ring rigid|modal] [--harmonics L] [--json]`: the resonance map
//! ([`crate::post::resonance_map::ResonanceMap`], docs/RING.md §2) of the system's ring modes and
//! lumped modes, or, with `modal-force`, the map of the simulation's own modes ranked by the
//! response the mesh excitation predicts ([`crate::post::resonance_forces::ForcedMap`]).
//!
//! The ring modes are those `ring.modes_file` (read relative to the system file's directory) or
//! `ring.source = "analytic"` names, even when `ring.model = "rigid"`.

use std::path::Path;

use super::{Failure, SystemArgs, load_system, load_system_with, print_report, print_text};
use crate::post::resonance::Convention;
use crate::post::resonance_forces::ForcedMap;
use crate::post::resonance_map::{self, ResonanceMap, ResonanceMapError};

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
}

pub(super) fn run(a: &ResonancesArgs) -> Result<(), Failure> {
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
            "--convention: unknown convention `{}` (known: paper, moving-load, modal-force)",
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

/// `--convention modal-force`: the [`ForcedMap`] of the system with its (or `--ring`'s) ring
/// model.
fn forced(a: &ResonancesArgs) -> Result<(), Failure> {
    if !(1..=20).contains(&a.harmonics) {
        return Err(Failure::Input(format!(
            "--harmonics: must be in 1..=20 (got {})",
            a.harmonics
        )));
    }
    let mut sets = Vec::new();
    if let Some(n) = a.system.planets {
        sets.push(("planets.count".to_string(), n.to_string()));
    }
    match a.ring.as_deref() {
        None => {}
        Some(r @ ("rigid" | "modal")) => sets.push(("ring.model".to_string(), format!("\"{r}\""))),
        Some(other) => {
            return Err(Failure::Input(format!(
                "--ring: unknown ring model `{other}` (known: rigid, modal)"
            )));
        }
    }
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
