//! What the model predicts for the systems of a dataset: the sweep re-planned from its frozen
//! spec, the system of any group of runs, the resonance map in both conventions (docs/RING.md
//! §2, `src/post/resonance.rs`) and the frequencies of the Campbell diagram.
//!
//! Owns: [`locate_plan`] (the frozen `sweep.toml` + the folder its `system` path is relative
//! to, checked against the dataset's spec hash), [`system_with`] (base system + axis values),
//! [`predict`] ([`Predictions`]: free-ring and coupled ring-mode frequencies, lumped modes and
//! their resonance rows), [`carrier_campbell`] (the carrier-frame mode branches against speed).

use std::path::{Path, PathBuf};

use crate::model::ring::RingMode;
use crate::model::system::System;
use crate::post::modes::CarrierCampbell;
use crate::post::resonance::{self, Convention, MapSet, Resonance, SystemMode};
use crate::post::resonance_forces::ForcedMap;
use crate::post::resonance_map::{self, MapModes};
use crate::solve::modal::ModeClass;
use crate::source::SourceMap;
use crate::sweep::keypath;
use crate::sweep::plan::{Plan, raw_from_table};

use super::data::Dataset;

/// The folder the dataset's sweep file was in, from the frozen spec's first line
/// (`# gearsweep frozen sweep spec (copied from FILE); spec_hash = …`, written by the store).
pub fn original_sweep_file(frozen: &str) -> Option<PathBuf> {
    let first = frozen.lines().next()?;
    let rest = first.split_once("(copied from ")?.1;
    let file = rest.rsplit_once("); spec_hash")?.0;
    Some(PathBuf::from(file))
}

/// Re-plan the dataset's sweep from its frozen `sweep.toml`, resolving its `system` path
/// relative to `sweep_dir`, else to the dataset's frozen inputs (`inputs/`, so a dataset
/// copied anywhere re-plans from itself), else to the folder of the sweep file it was copied
/// from (a dataset without frozen inputs); and check that the plan's spec hash is the
/// dataset's. The error says what was tried.
pub fn locate_plan(ds: &Dataset, sweep_dir: Option<&Path>) -> Result<Plan, String> {
    let dir = match sweep_dir.map(Path::to_path_buf) {
        Some(d) => d,
        None => match crate::sweep::store::frozen_sweep_dir(&ds.root) {
            Some(d) => d,
            None => original_sweep_file(&ds.frozen_spec)
                .map(|f| f.parent().map(Path::to_path_buf).unwrap_or_default())
                .ok_or_else(|| {
                    format!(
                        "{}: first line does not name the sweep file it was copied from",
                        ds.root.join("sweep.toml").display()
                    )
                })?,
        },
    };
    let file = ds.root.join("sweep.toml").display().to_string();
    let plan = Plan::from_text(
        &file,
        &ds.frozen_spec,
        &dir,
        true,
        &crate::sweep::plan::read_fs,
    )
    .map_err(|e| {
        format!(
            "cannot re-plan the frozen sweep with its system path relative to `{}` (give \
             --sweep-dir): {e}",
            dir.display()
        )
    })?;
    if plan.spec_hash() != ds.manifest.spec_hash {
        return Err(format!(
            "the frozen sweep re-planned from `{}` has spec hash {} but the dataset {}: the base \
             system or a file it names changed since the sweep ran",
            dir.display(),
            plan.spec_hash(),
            ds.manifest.spec_hash
        ));
    }
    Ok(plan)
}

/// A reader for the files the plan's systems name (relative to `plan.files_dir()`).
pub fn files_reader(plan: &Plan) -> impl Fn(&str) -> Result<String, String> + '_ {
    move |name: &str| {
        let p = plan.files_dir().join(name);
        std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))
    }
}

/// The plan's base system with `sets` (key path, value) applied, validated, files attached;
/// its ring structure analysed through the plan's cache (one FE analysis per distinct ring
/// structure for all the figures of a report, as for a sweep's runs).
pub fn system_with(plan: &Plan, sets: &[(String, toml::Value)]) -> Result<System, String> {
    let mut t = plan.base().clone();
    for (k, v) in sets {
        keypath::set(&mut t, k, v.clone()).map_err(|e| format!("{k}: {e}"))?;
    }
    let raw = raw_from_table(&t).map_err(|(k, r)| format!("{k}: {r}"))?;
    System::from_raw_cached(
        raw,
        &SourceMap::new("report", ""),
        &files_reader(plan),
        plan.ring_cache(),
    )
    .map_err(|e| e.to_string())
}

/// Everything the model predicts for one system (one panel of the report).
#[derive(Debug, Clone)]
pub struct Predictions {
    /// Tooth counts, planet count and phasing.
    pub set: MapSet,
    /// Free-ring modes (the modal table or the analytic ring).
    pub free_modes: Vec<RingMode>,
    /// The same modes with their coupled-system frequencies
    /// (`solve::coupled::ring_mode_frequencies`).
    pub coupled_modes: Vec<RingMode>,
    /// Lumped (rigid-ring) system modes at Ω_c = 0 (degenerate groups; `sys-K` labels are
    /// 1-based indices into this list, rigid-body modes included).
    pub system_modes: Vec<SystemMode>,
    /// Ring-mode resonances, `paper` convention, l = 1 (free-ring frequencies; Table 4).
    pub paper: Vec<Resonance>,
    /// Ring-mode resonances, `moving-load` convention, l = 1 (coupled frequencies).
    pub moving_load: Vec<Resonance>,
    /// System-mode resonances l·f_mesh = f_n, l = 1.
    pub system: Vec<Resonance>,
    /// The modal-force maps (l = 1, `gearsweep resonances --convention modal-force --ring R`)
    /// of the ring models the panel draws, by ring model (`rigid`, `modal`); a model whose map
    /// failed is missing (the notes say why).
    pub forced: Vec<(String, ForcedMap)>,
}

impl Predictions {
    /// Carrier frequency (Hz) at sun speed `rpm`: f_c = (n/60) z_s/(z_s + z_r).
    pub fn f_carrier(&self, rpm: f64) -> f64 {
        let (zs, zr) = (
            f64::from(self.set.sun_teeth),
            f64::from(self.set.ring_teeth),
        );
        rpm / 60.0 * zs / (zs + zr)
    }
}

/// Short label of a ring mode (`3ND-a` → `3ND`).
pub fn short_label(mode: &str) -> String {
    mode.strip_suffix("-a")
        .or_else(|| mode.strip_suffix("-b"))
        .unwrap_or(mode)
        .to_string()
}

/// The predictions for `sys` (its ring modes from `ring.modes_file` or the analytic ring, also
/// when `ring.model = "rigid"`, as `gearsweep resonances` does: [`resonance_map::map_modes`]).
pub fn predict(sys: &System, plan: &Plan) -> Result<Predictions, String> {
    let read = files_reader(plan);
    let MapModes {
        set,
        ring,
        coupled,
        system: system_modes,
    } = resonance_map::map_modes(sys, &read, true).map_err(|e| e.to_string())?;
    let coupled_modes = coupled.unwrap_or_default();
    let paper = resonance::ring_resonances(&set, &ring.modes, Convention::Paper, 1);
    let moving_load: Vec<Resonance> =
        resonance::ring_resonances(&set, &coupled_modes, Convention::MovingLoad, 1)
            .into_iter()
            .filter(|r| r.harmonic == 1)
            .collect();
    let system = resonance::system_resonances(&set, &system_modes, 1);
    Ok(Predictions {
        set,
        free_modes: ring.modes,
        coupled_modes,
        system_modes,
        paper,
        moving_load,
        system,
        forced: Vec::new(),
    })
}

/// The modal-force map (l = 1) of the plan's system with `sets` and `ring.model = ring`: the
/// resonances ranked by the response the real mesh excitation predicts
/// (`post::resonance_forces`).
pub fn forced_map(
    plan: &Plan,
    sets: &[(String, toml::Value)],
    ring: &str,
) -> Result<ForcedMap, String> {
    let mut sets = sets.to_vec();
    sets.push(("ring.model".into(), toml::Value::String(ring.into())));
    let sys = system_with(plan, &sets)?;
    ForcedMap::new(&sys, 1, &crate::solve::run::Caches::new()).map_err(|e| e.to_string())
}

/// Sun speeds of the carrier-frame Campbell data: this many, evenly spaced up to the top speed.
pub const CAMPBELL_SPEEDS: usize = 48;

/// The carrier-frame modes (`post::modes::CarrierCampbell`) of the plan's system with `sets` and
/// `ring.model = ring` at [`CAMPBELL_SPEEDS`] sun speeds evenly spaced in (0, `top_rpm`]: the
/// mode branches of the Campbell diagram, speed dependent through the gyroscopic and
/// rotating-frame terms (docs/RING.md §4).
pub fn carrier_campbell(
    plan: &Plan,
    sets: &[(String, toml::Value)],
    ring: &str,
    top_rpm: f64,
) -> Result<CarrierCampbell, String> {
    let mut sets = sets.to_vec();
    sets.push(("ring.model".into(), toml::Value::String(ring.into())));
    let sys = system_with(plan, &sets)?;
    let speeds: Vec<f64> = (1..=CAMPBELL_SPEEDS)
        .map(|i| top_rpm * i as f64 / CAMPBELL_SPEEDS as f64)
        .collect();
    CarrierCampbell::new(&sys, &crate::solve::run::Caches::new(), &speeds)
        .map_err(|e| e.to_string())
}

/// Name of a lumped mode class for labels.
pub fn class_name(c: ModeClass) -> &'static str {
    c.as_str()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frozen_first_line_names_the_sweep_file() {
        let t =
            "# gearsweep frozen sweep spec (copied from sweeps/quick (1).toml); spec_hash = ab\n";
        assert_eq!(
            original_sweep_file(t),
            Some(PathBuf::from("sweeps/quick (1).toml"))
        );
        assert_eq!(original_sweep_file("name = \"x\"\n"), None);
    }

    #[test]
    fn twins_collapse() {
        assert_eq!(short_label("3ND-a"), "3ND");
        assert_eq!(short_label("NC-up"), "NC-up");
    }
}
