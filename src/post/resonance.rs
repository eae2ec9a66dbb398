//! The resonance map (Campbell diagram in table form, docs/RING.md §2): at which sun speeds each ring
//! mode and each lumped system mode meets a mesh-harmonic excitation, and whether the selection
//! rules let that excitation drive it.
//!
//! Owns: the two ring-mode conventions, the ring and rigid-ring selection rules and the
//! [`Resonance`] rows. Pure functions of tooth counts, planet count, phasing and frequencies.
//!
//! Kinematics with the ring fixed: f_carrier = f_sun z_s/(z_s + z_r),
//! f_mesh = z_r f_carrier, n_sun = 60 f_sun.
//!
//! - **`paper`** (the paper's Table 4): resonance where l·f_mesh = f_mode, so
//!   n_sun = 60 f_mode (z_s + z_r)/(l z_s z_r).
//! - **`moving-load`** (Parker & Lin 2004 for rings with moving mesh points; docs/RING.md §2):
//!   planet n meets the ring at θ_n = ψ_n + Ω_c t, so harmonic l of the mesh force drives a
//!   mode of order m in the fixed frame at (l z_r ± m) f_carrier; resonance where
//!   (l z_r + s m) f_carrier = f_mode, s = ±1, so n_sun = 60 f_mode (z_s + z_r)/(z_s (l z_r + s m)).
//!   l = 0 (the mean load carried round) drives m at m f_carrier.
//!
//! Selection rules (equally spaced planets ψ_n = 2π(n−1)/N):
//! - tooth-count phasing: the component of sign s of harmonic l drives order m iff
//!   (l z_r + s m) ≡ 0 (mod N) (the planets' contributions Σ_n exp(i 2π (l z_r + s m)(n−1)/N)
//!   add up instead of cancelling); the mean load (l = 0) iff m ≡ 0 (mod N);
//! - in-phase planets (the paper's assumption): iff m ≡ 0 (mod N), for every l and both signs;
//! - lumped system modes (rigid ring, Parker 2000): with k = (l z_s) mod N, k = 0 drives only
//!   rotational modes, k = 1 or N − 1 only translational, other k only planet modes; in-phase
//!   planets drive only rotational modes.

use crate::model::raw::Phasing;
use crate::model::ring::{RingMode, RingModeType};
use crate::solve::modal::ModeClass;

/// Which resonance condition for ring modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Convention {
    /// l·f_mesh = f_mode (the paper's Table 4).
    Paper,
    /// (l z_r ± m) f_carrier = f_mode (mesh points moving with the carrier).
    MovingLoad,
}

impl Convention {
    /// Stable name (`paper`, `moving-load`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::MovingLoad => "moving-load",
        }
    }

    /// Parse a stable name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "paper" => Some(Self::Paper),
            "moving-load" => Some(Self::MovingLoad),
            _ => None,
        }
    }
}

/// What resonates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResonanceKind {
    /// A ring mode of this type.
    Ring(RingModeType),
    /// A lumped (rigid-ring) system mode of this class.
    System(ModeClass),
}

/// Serialised as its stable name ([`ResonanceKind::as_str`]).
impl serde::Serialize for ResonanceKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl ResonanceKind {
    /// Stable name: the ring mode type, or `system-<class>`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Ring(t) => t.as_str(),
            Self::System(ModeClass::Rotational) => "system-rotational",
            Self::System(ModeClass::Translational) => "system-translational",
            Self::System(ModeClass::Planet) => "system-planet",
            Self::System(ModeClass::Mixed) => "system-mixed",
        }
    }
}

/// Tooth counts, planet count and phasing: everything the map depends on besides frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapSet {
    /// Sun teeth z_s.
    pub sun_teeth: u32,
    /// Ring teeth z_r.
    pub ring_teeth: u32,
    /// Planet count N (≥ 1), equally spaced.
    pub planets: usize,
    /// Mesh phasing.
    pub phasing: Phasing,
}

impl MapSet {
    /// Sun speed (rpm) at which the carrier frequency is `f_carrier` (Hz).
    pub fn sun_rpm_for_carrier(&self, f_carrier: f64) -> f64 {
        let (zs, zr) = (f64::from(self.sun_teeth), f64::from(self.ring_teeth));
        60.0 * f_carrier * (zs + zr) / zs
    }

    /// Paper convention: sun speed (rpm) where l·f_mesh = `f` (l ≥ 1):
    /// n_sun = 60 f (z_s + z_r)/(l z_s z_r).
    pub fn paper_speed_rpm(&self, f: f64, l: u32) -> f64 {
        self.sun_rpm_for_carrier(f / (f64::from(l) * f64::from(self.ring_teeth)))
    }

    /// Moving-load convention: sun speed (rpm) where k·f_carrier = `f`, k = l z_r + s m the
    /// excitation order in carrier orders; `None` for k ≤ 0.
    pub fn moving_load_speed_rpm(&self, f: f64, k: i64) -> Option<f64> {
        (k > 0).then(|| self.sun_rpm_for_carrier(f / k as f64))
    }

    /// Excitation order k = l z_r + s m (carrier orders, fixed frame).
    pub fn excitation_order(&self, l: u32, sign: i32, m: u32) -> i64 {
        i64::from(l) * i64::from(self.ring_teeth) + i64::from(sign) * i64::from(m)
    }

    /// Does the component of sign `sign` (±1; 0 for m = 0) of harmonic `l` drive ring order `m`?
    /// Returns the verdict and the reason in words.
    pub fn ring_selection(&self, m: u32, l: u32, sign: i32) -> (bool, String) {
        let n = self.planets as i64;
        if l == 0 {
            let ok = i64::from(m) % n == 0;
            let rel = if ok { "≡" } else { "≢" };
            return (
                ok,
                format!("mean load carried round: m = {m} {rel} 0 (mod {n})"),
            );
        }
        match self.phasing {
            Phasing::InPhase => {
                let ok = i64::from(m) % n == 0;
                let rel = if ok { "≡" } else { "≢" };
                (ok, format!("in-phase planets: m = {m} {rel} 0 (mod {n})"))
            }
            Phasing::ToothCount => {
                let k = self.excitation_order(l, sign.signum(), m);
                let ok = k.rem_euclid(n) == 0;
                let op = if sign < 0 { "−" } else { "+" };
                let rel = if ok { "≡" } else { "≢" };
                (
                    ok,
                    format!(
                        "tooth-count phasing: {l}·{} {op} {m} = {k} {rel} 0 (mod {n})",
                        self.ring_teeth
                    ),
                )
            }
        }
    }

    /// Ring orders in 0..=`max_order` that harmonic `l` (≥ 1) drives through either sign
    /// (the table of docs/RING.md §2).
    pub fn excited_orders(&self, l: u32, max_order: u32) -> Vec<u32> {
        (0..=max_order)
            .filter(|&m| self.ring_selection(m, l, 1).0 || self.ring_selection(m, l, -1).0)
            .collect()
    }

    /// Does harmonic `l` (≥ 1) drive a lumped mode of `class` (rigid ring, Parker 2000)?
    pub fn system_selection(&self, class: ModeClass, l: u32) -> (bool, String) {
        let n = self.planets as u64;
        let k = match self.phasing {
            Phasing::InPhase => 0,
            Phasing::ToothCount => (u64::from(l) * u64::from(self.sun_teeth)) % n,
        };
        let driven = if k == 0 {
            ModeClass::Rotational
        } else if k == 1 || k == n - 1 {
            ModeClass::Translational
        } else {
            ModeClass::Planet
        };
        let how = match self.phasing {
            Phasing::InPhase => "in-phase planets".to_string(),
            Phasing::ToothCount => format!("k = {l}·{} mod {n} = {k}", self.sun_teeth),
        };
        if class == ModeClass::Mixed {
            return (
                true,
                format!("{how}; mixed mode, no selection rule applies"),
            );
        }
        let ok = class == driven;
        (
            ok,
            format!(
                "{how} drives {} modes only{}",
                driven.as_str(),
                if ok { "" } else { "; this one is not" }
            ),
        )
    }
}

/// One resonance: a mode, a harmonic and the sun speed where they meet. Serialised with the
/// keys of docs/CLI.md (`kind` as `type`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Resonance {
    /// Mode label (`3ND-a`; `sys-<k>` for the k-th lumped frequency group).
    pub mode: String,
    /// What resonates.
    #[serde(rename = "type")]
    pub kind: ResonanceKind,
    /// Ring order m (`None` for system modes).
    pub order: Option<u32>,
    /// Mesh harmonic l (0: the mean load carried round, moving-load only).
    pub harmonic: u32,
    /// Sign s of the travelling component (±1); 0 when it does not apply (paper convention,
    /// m = 0, system modes).
    pub sign: i32,
    /// Convention of the row (system modes: `paper`, i.e. l·f_mesh = f_n).
    pub convention: Convention,
    /// Mode frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation frequency at resonance in carrier orders (l z_r for paper/system rows,
    /// l z_r + s m for moving-load rows).
    pub excitation_order: i64,
    /// Sun speed at resonance (rpm).
    pub sun_speed_rpm: f64,
    /// Whether the selection rule lets the excitation drive the mode.
    pub excitable: bool,
    /// The selection rule's reasoning.
    pub reason: String,
}

/// Ring-mode resonances for harmonics 1..=`harmonics` (and l = 0 for `moving-load`), in the
/// order of `modes` then l then sign.
pub fn ring_resonances(
    set: &MapSet,
    modes: &[RingMode],
    convention: Convention,
    harmonics: u32,
) -> Vec<Resonance> {
    let mut out = Vec::new();
    for mode in modes {
        let m = mode.order;
        let row = |l: u32, sign: i32, k: i64, speed: f64, (ok, reason): (bool, String)| Resonance {
            mode: mode.label.clone(),
            kind: ResonanceKind::Ring(mode.kind),
            order: Some(m),
            harmonic: l,
            sign,
            convention,
            frequency_hz: mode.frequency_hz,
            excitation_order: k,
            sun_speed_rpm: speed,
            excitable: ok,
            reason,
        };
        match convention {
            Convention::Paper => {
                for l in 1..=harmonics {
                    let plus = set.ring_selection(m, l, 1);
                    let minus = set.ring_selection(m, l, -1);
                    let sel = if m == 0 || set.phasing == Phasing::InPhase {
                        plus
                    } else {
                        match (plus.0, minus.0) {
                            (true, true) => {
                                (true, format!("{}; {} (both components)", plus.1, minus.1))
                            }
                            (true, false) => (true, format!("{} (the + component)", plus.1)),
                            (false, true) => (true, format!("{} (the − component)", minus.1)),
                            (false, false) => (false, format!("{}; {}", plus.1, minus.1)),
                        }
                    };
                    let k = set.excitation_order(l, 0, m);
                    out.push(row(l, 0, k, set.paper_speed_rpm(mode.frequency_hz, l), sel));
                }
            }
            Convention::MovingLoad => {
                if m > 0 {
                    let speed = set
                        .moving_load_speed_rpm(mode.frequency_hz, i64::from(m))
                        .expect("m > 0");
                    out.push(row(0, 1, i64::from(m), speed, set.ring_selection(m, 0, 1)));
                }
                for l in 1..=harmonics {
                    let signs: &[i32] = if m == 0 { &[0] } else { &[1, -1] };
                    for &s in signs {
                        let k = set.excitation_order(l, s, m);
                        if let Some(speed) = set.moving_load_speed_rpm(mode.frequency_hz, k) {
                            out.push(row(l, s, k, speed, set.ring_selection(m, l, s)));
                        }
                    }
                }
            }
        }
    }
    out
}

/// A lumped system mode for the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemMode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Lin & Parker class.
    pub class: ModeClass,
}

/// The lumped system modes of `sys` at Ω_c = 0 (one per frequency group) as map inputs, at the
/// mean of the mesh stiffness the simulation integrates
/// ([`crate::solve::mean_modes::lumped_at_mean_stiffness`]).
pub fn lumped_system_modes(
    sys: &crate::model::system::System,
    caches: &crate::solve::inputs::Caches,
) -> Result<Vec<SystemMode>, crate::solve::dynamics::SolveError> {
    let lumped = crate::solve::mean_modes::lumped_at_mean_stiffness(sys, caches)?;
    let modal = crate::solve::modal::analyse(&lumped, 0.0)?;
    Ok(modal
        .groups
        .iter()
        .map(|g| SystemMode {
            frequency_hz: g.frequency_hz,
            class: g.class,
        })
        .collect())
}

/// The ring modes of `ring_model` with each frequency replaced by that of the coupled mode
/// carrying most of its kinetic energy (`solve::coupled::ring_mode_frequencies`, the planetary
/// set at mean mesh stiffness): the frequencies the `moving-load` convention uses.
pub fn coupled_ring_modes(
    sys: &crate::model::system::System,
    ring_model: &crate::model::ring::RingModel,
) -> Result<Vec<RingMode>, String> {
    let coupled_sys = sys.clone().with_ring_modes(ring_model.clone());
    let caches = crate::solve::run::Caches::new();
    let d = crate::solve::run::equations(&coupled_sys, &caches).map_err(|e| e.to_string())?;
    let f = crate::solve::coupled::ring_mode_frequencies(&d).map_err(|e| e.to_string())?;
    Ok(ring_model
        .modes
        .iter()
        .zip(f)
        .map(|(m, f)| RingMode {
            frequency_hz: f,
            ..m.clone()
        })
        .collect())
}

/// Frequencies below this (Hz) are rigid-body modes and left out of the map.
pub const RIGID_BODY_HZ: f64 = 1e-3;

/// System-mode resonances l·f_mesh = f_n for l = 1..=`harmonics`, with the rigid-ring selection
/// rule; rigid-body modes (f < [`RIGID_BODY_HZ`]) are skipped. Labels `sys-<k>`, k the 1-based
/// index into `modes`.
pub fn system_resonances(set: &MapSet, modes: &[SystemMode], harmonics: u32) -> Vec<Resonance> {
    let mut out = Vec::new();
    for (i, sm) in modes.iter().enumerate() {
        if sm.frequency_hz < RIGID_BODY_HZ {
            continue;
        }
        for l in 1..=harmonics {
            let (excitable, reason) = set.system_selection(sm.class, l);
            out.push(Resonance {
                mode: format!("sys-{}", i + 1),
                kind: ResonanceKind::System(sm.class),
                order: None,
                harmonic: l,
                sign: 0,
                convention: Convention::Paper,
                frequency_hz: sm.frequency_hz,
                excitation_order: set.excitation_order(l, 0, 0),
                sun_speed_rpm: set.paper_speed_rpm(sm.frequency_hz, l),
                excitable,
                reason,
            });
        }
    }
    out
}

/// The whole map: ring-mode rows in `convention` and system-mode rows, ascending in sun speed.
pub fn resonance_map(
    set: &MapSet,
    ring_modes: &[RingMode],
    convention: Convention,
    harmonics: u32,
    system_modes: &[SystemMode],
) -> Vec<Resonance> {
    let mut rows = ring_resonances(set, ring_modes, convention, harmonics);
    rows.extend(system_resonances(set, system_modes, harmonics));
    rows.sort_by(|a, b| a.sun_speed_rpm.total_cmp(&b.sun_speed_rpm));
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::reference::published;
    use crate::model::samples;

    /// The paper's set (teeth of its Table 1) with `n` planets.
    fn paper_set(n: usize, phasing: Phasing) -> MapSet {
        let t = &published().paper.table1;
        MapSet {
            sun_teeth: t.sun_teeth,
            ring_teeth: t.ring_teeth,
            planets: n,
            phasing,
        }
    }

    fn find<'a>(rows: &'a [Resonance], label: &str, l: u32, sign: i32) -> &'a Resonance {
        rows.iter()
            .find(|r| r.mode == label && r.harmonic == l && r.sign == sign)
            .unwrap_or_else(|| panic!("no row {label} l={l} s={sign}"))
    }

    /// The paper's Table 4 and Table 5's speed column, within the published digits; each
    /// resonance found by the Table 2 frequency of its mode (the shipped modal table's).
    #[test]
    fn paper_convention_reproduces_tables_4_and_5() {
        let modes = samples::paper_modes().modes;
        let rows = ring_resonances(
            &paper_set(3, Phasing::ToothCount),
            &modes,
            Convention::Paper,
            1,
        );
        let paper = &published().paper;
        let tol = paper.table4.speed_tolerance_rpm;
        for p in paper.resonances() {
            let r = rows
                .iter()
                .find(|r| r.frequency_hz == p.frequency_hz && r.harmonic == 1 && r.sign == 0)
                .unwrap_or_else(|| panic!("no row at {} Hz ({})", p.frequency_hz, p.mode));
            assert!(
                (r.sun_speed_rpm - p.speed_rpm).abs() < tol,
                "{}: {} vs {}",
                p.mode,
                r.sun_speed_rpm,
                p.speed_rpm
            );
        }
    }

    /// With moving mesh points 3ND resonates at two speeds either side of the paper's
    /// (derived: n_sun = 60 f (z_s + z_r)/(z_s (z_r ± m)); `selection.moving_load_3nd`), through
    /// the carrier orders z_r ± 3.
    #[test]
    fn moving_load_splits_3nd() {
        let modes = samples::paper_modes().modes;
        let set = paper_set(3, Phasing::ToothCount);
        let rows = ring_resonances(&set, &modes, Convention::MovingLoad, 1);
        let plus = find(&rows, "3ND-a", 1, 1);
        let minus = find(&rows, "3ND-a", 1, -1);
        let split = &published().selection.moving_load_3nd;
        let (z_r, m) = (i64::from(set.ring_teeth), i64::from(split.nodal_diameters));
        assert_eq!(
            (plus.excitation_order, minus.excitation_order),
            (z_r + m, z_r - m)
        );
        let tol = split.tolerance_rpm;
        assert!(
            (plus.sun_speed_rpm - split.speed_plus_rpm).abs() < tol,
            "{plus:?}"
        );
        assert!(
            (minus.sun_speed_rpm - split.speed_minus_rpm).abs() < tol,
            "{minus:?}"
        );
        assert!(plus.excitable && minus.excitable);
        // l = 0: 3ND at 3 f_carrier is driven with 3 planets.
        let mean = find(&rows, "3ND-a", 0, 1);
        assert!(mean.excitable);
        assert!(!find(&rows, "2ND-a", 0, 1).excitable);
    }

    /// The table of ring orders excited by l = 1, 2, 3 (`selection.ring_orders`, orders
    /// 0..=8), tooth-count phasing and in-phase planets.
    #[test]
    fn selection_table() {
        let sel = &published().selection;
        for row in &sel.ring_orders {
            let n = row.planets;
            let tc = paper_set(n, Phasing::ToothCount);
            let ip = paper_set(n, Phasing::InPhase);
            for (i, want) in row.tooth_count.iter().enumerate() {
                let l = i as u32 + 1;
                assert_eq!(tc.excited_orders(l, sel.max_order), *want, "N={n} l={l}");
                assert_eq!(
                    ip.excited_orders(l, sel.max_order),
                    row.in_phase,
                    "N={n} l={l} in phase"
                );
            }
        }
        // Which sign: N = 5, l = 1: m = 2 through 162 − 2 = 160, m = 3 through 162 + 3 = 165.
        let s = paper_set(5, Phasing::ToothCount);
        assert!(s.ring_selection(2, 1, -1).0 && !s.ring_selection(2, 1, 1).0);
        assert!(s.ring_selection(3, 1, 1).0 && !s.ring_selection(3, 1, -1).0);
    }

    #[test]
    fn system_modes_follow_the_rigid_ring_rule() {
        // N = 3, z_s = 48: k = 0 for every l → rotational only.
        let s = paper_set(3, Phasing::ToothCount);
        let modes = [
            SystemMode {
                frequency_hz: 0.0,
                class: ModeClass::Rotational,
            },
            SystemMode {
                frequency_hz: 1000.0,
                class: ModeClass::Rotational,
            },
            SystemMode {
                frequency_hz: 800.0,
                class: ModeClass::Translational,
            },
        ];
        let rows = system_resonances(&s, &modes, 2);
        assert_eq!(rows.len(), 4, "rigid-body mode skipped");
        assert!(find(&rows, "sys-2", 1, 0).excitable);
        assert!(!find(&rows, "sys-3", 1, 0).excitable);
        let r = find(&rows, "sys-2", 2, 0);
        assert!((r.sun_speed_rpm - 60.0 * 1000.0 * 210.0 / (2.0 * 48.0 * 162.0)).abs() < 1e-9);
        // N = 5: l = 1 → k = 48 mod 5 = 3 = N − 2 → planet modes.
        let s5 = paper_set(5, Phasing::ToothCount);
        assert!(s5.system_selection(ModeClass::Planet, 1).0);
        assert!(!s5.system_selection(ModeClass::Rotational, 1).0);
        // l = 2 → k = 96 mod 5 = 1 → translational.
        assert!(s5.system_selection(ModeClass::Translational, 2).0);
        let map = resonance_map(
            &s,
            &samples::paper_modes().modes,
            Convention::Paper,
            2,
            &modes,
        );
        assert!(
            map.windows(2)
                .all(|w| w[0].sun_speed_rpm <= w[1].sun_speed_rpm)
        );
    }
}
