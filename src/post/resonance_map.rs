//! The resonance map of one system as a report: the modes it is built from ([`MapModes`]:
//! tooth counts, free-ring and coupled ring modes, lumped system modes) and the rows of one
//! convention ([`ResonanceMap`], serialisable, with a fixed-width text form). `gearsweep
//! resonances` prints a [`ResonanceMap`]; `report::predict` builds its predictions from the same
//! [`MapModes`].
//!
//! Owns: [`map_modes`] (the one place that gathers the map's inputs from a system),
//! [`ResonanceMap::new`], [`dedupe_twins`] and [`ResonanceMapError`]. The conventions and the
//! selection rules are those of [`crate::post::resonance`] (docs/RING.md §2).

use std::fmt;

use serde::Serialize;

use crate::model::raw::Phasing;
use crate::model::ring::{self, RingMode, RingModel};
use crate::model::system::System;
use crate::post::resonance::{self, Convention, MapSet, Resonance, SystemMode};
use crate::solve::dynamics::SolveError;
use crate::solve::inputs::Caches;
use crate::source::SpecError;

/// Why the map of a system cannot be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResonanceMapError {
    /// The system has no gear set: the map needs tooth counts (bad input).
    #[error("the resonance map needs tooth counts ([gears])")]
    NoGears,
    /// The ring modes file could not be read or parsed, or the analytic ring does not apply
    /// (bad input).
    #[error(transparent)]
    RingModes(SpecError),
    /// Neither `ring.modes_file` nor `ring.source = "analytic"` (bad input).
    #[error("the system names no ring modes (ring.modes_file or ring.source)")]
    NoRingModes,
    /// The coupled modal analysis failed (engine).
    #[error("{message}")]
    Coupled {
        /// What failed (cycle tables, assembly or eigenproblem), in words.
        message: String,
    },
    /// The lumped modal analysis (or the mean stiffness it is built at) failed (engine).
    #[error(transparent)]
    Lumped(#[from] SolveError),
}

impl ResonanceMapError {
    /// Whether the error is the user's input (exit status 2) rather than the engine's (1).
    pub fn is_input(&self) -> bool {
        matches!(self, Self::NoGears | Self::RingModes(_) | Self::NoRingModes)
    }
}

/// The inputs of a system's resonance map.
#[derive(Debug, Clone)]
pub struct MapModes {
    /// Tooth counts, planet count and phasing.
    pub set: MapSet,
    /// Free-ring modes (the modal table or the analytic ring) and where they came from.
    pub ring: RingModel,
    /// The same modes with their coupled-system frequencies
    /// ([`resonance::coupled_ring_modes`]); `None` when not asked for.
    pub coupled: Option<Vec<RingMode>>,
    /// Lumped (rigid-ring) system modes at Ω_c = 0, one per degenerate group (`sys-K` labels are
    /// 1-based indices into this list, rigid-body modes included).
    pub system: Vec<SystemMode>,
}

/// The map's inputs for `sys`: its ring modes from `ring.modes_file` (read through `read`, the
/// path as written) or the analytic ring, also when `ring.model = "rigid"`; the coupled
/// frequencies when `coupled` (a modal analysis of the coupled set); the lumped modes.
pub fn map_modes(
    sys: &System,
    read: &dyn Fn(&str) -> Result<String, String>,
    coupled: bool,
) -> Result<MapModes, ResonanceMapError> {
    let gears = sys.gears().as_ref().ok_or(ResonanceMapError::NoGears)?;
    let ring = ring::load_modes(&sys.ring_input(), read)
        .map_err(ResonanceMapError::RingModes)?
        .ok_or(ResonanceMapError::NoRingModes)?;
    let coupled = if coupled {
        Some(
            resonance::coupled_ring_modes(sys, &ring)
                .map_err(|message| ResonanceMapError::Coupled { message })?,
        )
    } else {
        None
    };
    let system = resonance::lumped_system_modes(sys, &Caches::new())?;
    Ok(MapModes {
        set: MapSet {
            sun_teeth: gears.sun.teeth,
            ring_teeth: gears.ring.teeth,
            planets: sys.planets().count,
            phasing: sys.planets().phasing,
        },
        ring,
        coupled,
        system,
    })
}

/// Which ring-mode frequencies a convention uses: `paper` the free-ring ones (the paper's
/// Table 4), `moving-load` those of the coupled system.
pub fn uses_coupled(convention: Convention) -> bool {
    convention == Convention::MovingLoad
}

/// One row per (type, order, harmonic, sign): the lower twin of a cos/sin pair stands for both
/// (as in the paper's Table 4; the twins differ by < 0.3 %). Rows keep their order.
pub fn dedupe_twins(rows: &[Resonance]) -> Vec<Resonance> {
    let mut out: Vec<Resonance> = Vec::new();
    for r in rows {
        let same = out.iter().any(|o| {
            o.kind == r.kind && o.order == r.order && o.harmonic == r.harmonic && o.sign == r.sign
        });
        if !same {
            out.push(r.clone());
        }
    }
    out
}

/// The resonance map of one system in one convention: what `gearsweep resonances` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceMap {
    /// System name.
    pub system: String,
    /// Planet count N.
    pub planets: usize,
    /// Mesh phasing.
    pub phasing: Phasing,
    /// Sun teeth z_s.
    pub sun_teeth: u32,
    /// Ring teeth z_r.
    pub ring_teeth: u32,
    /// Ring-mode resonance condition.
    pub convention: Convention,
    /// Highest mesh harmonic l.
    pub harmonics: u32,
    /// Where the ring modes came from (`table PATH`, `analytic thin ring`).
    pub ring_source: String,
    /// Which ring-mode frequencies: `free-ring` or `coupled`.
    pub ring_frequencies: &'static str,
    /// Ring-mode and system-mode rows, ascending in sun speed.
    pub resonances: Vec<Resonance>,
}

impl ResonanceMap {
    /// The map of `sys` from its modes in `convention` for harmonics 1..=`harmonics` (and l = 0
    /// for `moving-load`). `modes.coupled` must be present for `moving-load`
    /// ([`uses_coupled`]); without it the free-ring frequencies are used.
    pub fn new(sys: &System, modes: &MapModes, convention: Convention, harmonics: u32) -> Self {
        let (ring_modes, ring_frequencies) = match (&modes.coupled, uses_coupled(convention)) {
            (Some(c), true) => (c.as_slice(), "coupled"),
            _ => (modes.ring.modes.as_slice(), "free-ring"),
        };
        let resonances =
            resonance::resonance_map(&modes.set, ring_modes, convention, harmonics, &modes.system);
        Self {
            system: sys.name().to_string(),
            planets: modes.set.planets,
            phasing: modes.set.phasing,
            sun_teeth: modes.set.sun_teeth,
            ring_teeth: modes.set.ring_teeth,
            convention,
            harmonics,
            ring_source: modes.ring.source.clone(),
            ring_frequencies,
            resonances,
        }
    }
}

fn phasing_name(p: Phasing) -> &'static str {
    match p {
        Phasing::ToothCount => "tooth-count",
        Phasing::InPhase => "in-phase",
    }
}

fn sign_str(s: i32) -> &'static str {
    match s.signum() {
        1 => "+",
        -1 => "-",
        _ => "0",
    }
}

/// The text form: a heading line, a column header and one line per row, each ending in a
/// newline.
impl fmt::Display for ResonanceMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} planets ({}), z_s = {}, z_r = {}, convention {}, harmonics 1..={}, ring \
             modes from {} ({} frequencies)",
            self.system,
            self.planets,
            phasing_name(self.phasing),
            self.sun_teeth,
            self.ring_teeth,
            self.convention.as_str(),
            self.harmonics,
            self.ring_source,
            self.ring_frequencies
        )?;
        writeln!(
            f,
            "{:>10}  {:<20}  {:>3}  {:>2}  {:>2}  {:>10}  {:>5}  {:>10}  {:<4}  reason",
            "sun rpm", "type", "m", "l", "s", "f (Hz)", "k", "mode", "exc"
        )?;
        for r in &self.resonances {
            writeln!(
                f,
                "{:>10.2}  {:<20}  {:>3}  {:>2}  {:>2}  {:>10.2}  {:>5}  {:>10}  {:<4}  {}",
                r.sun_speed_rpm,
                r.kind.as_str(),
                r.order.map_or("-".to_string(), |m| m.to_string()),
                r.harmonic,
                sign_str(r.sign),
                r.frequency_hz,
                r.excitation_order,
                r.mode,
                if r.excitable { "yes" } else { "no" },
                r.reason
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;

    fn no_files(p: &str) -> Result<String, String> {
        Err(format!("{p}: no files in this test"))
    }

    #[test]
    fn analytic_ring_map_in_both_conventions() {
        let sys = samples::paper_l_ring_with(&[("ring.source", "\"analytic\"")]);
        let free = map_modes(&sys, &no_files, false).unwrap();
        assert!(free.coupled.is_none());
        let paper = ResonanceMap::new(&sys, &free, Convention::Paper, 1);
        assert_eq!(paper.ring_frequencies, "free-ring");
        assert_eq!(paper.ring_source, "analytic thin ring");
        assert!(
            paper
                .resonances
                .windows(2)
                .all(|w| w[0].sun_speed_rpm <= w[1].sun_speed_rpm)
        );
        let both = map_modes(&sys, &no_files, true).unwrap();
        let ml = ResonanceMap::new(&sys, &both, Convention::MovingLoad, 1);
        assert_eq!(ml.ring_frequencies, "coupled");
        assert!(ml.resonances.iter().any(|r| r.harmonic == 0));
        let text = ml.to_string();
        assert_eq!(text.lines().count(), ml.resonances.len() + 2);
    }

    #[test]
    fn missing_modes_are_bad_input() {
        let sys = samples::lin_parker_1999(3);
        let e = map_modes(&sys, &no_files, false).unwrap_err();
        assert!(e.is_input(), "{e}");
    }
}
