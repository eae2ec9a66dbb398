//! The resonance map from modal forces ([`ForcedMap`], `gearsweep resonances --convention
//! modal-force`): every mode of the simulation's own equations at mean mesh stiffness (rigid
//! ring, or coupled with the ring's elastic modes), each mesh harmonic l, the sun speed where
//! l·f_mesh meets the mode, and how hard the real mesh excitation drives it
//! ([`crate::solve::modal_forces`]), ranked by the response it predicts.
//!
//! Owns: [`ForcedMap::new`], [`ForcedRow`], [`SIGNIFICANT_SHARE`]. The modes are those of
//! `solve::run::prepare` without the start (same stiffness model, supports, gyroscopic and
//! centripetal terms at the system's speed, ring coupling with the contact points at t = 0),
//! so the map and the simulation share one modal model. A mode of the coupled set is labelled
//! by its index, class, ring share and ring orders (`solve::coupled`): a twin pair of ring
//! modes that the loads split into a loaded and an unloaded combination appears as two rows with
//! their own forces, not as one label.

use std::fmt;

use serde::Serialize;

use crate::model::lumped::MeshKind;
use crate::model::raw::Phasing;
use crate::model::system::System;
use crate::post::carrier_branch::CarrierSpeed;
use crate::post::modes::OrderShare;
use crate::post::peaks;
use crate::solve::coupled;
use crate::solve::dynamics::Dynamics;
use crate::solve::dynamics::SolveError;
use crate::solve::inputs::Caches;
use crate::solve::mean_modes::MeanModes;
use crate::solve::modal::ModeClass;
use crate::solve::modal_forces::{Excitation, MeshResponse, mesh_response, modal_forces};

/// A resonance whose predicted response is at least this share of the map's largest is
/// significant; the rest are listed as negligible.
pub const SIGNIFICANT_SHARE: f64 = 0.1;

/// One (mode, harmonic) resonance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForcedRow {
    /// Sun speed where l·f_mesh = f_mode (rpm), f_mode at the system's speed.
    pub sun_speed_rpm: f64,
    /// Sun speed where l·f_mesh meets the mode's branch of the carrier-frame analysis
    /// ([`carrier_speed_rpm`]): the prediction with the speed dependence of the modes (rpm).
    pub carrier_speed_rpm: f64,
    /// Mesh harmonic l.
    pub harmonic: u32,
    /// Mode number (1-based, ascending frequency, rigid-body modes included).
    pub mode: usize,
    /// Modes in its degenerate group.
    pub multiplicity: usize,
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Class of the rigid-body part, or `mixed` when the ring holds more than half the energy.
    pub class: ModeClass,
    /// Share of the kinetic energy in the ring modal coordinates (0..=1).
    pub ring_share: f64,
    /// Ring orders holding ≥ 1 % of the ring's share, largest first.
    pub ring_orders: Vec<OrderShare>,
    /// Modal force |φᵀ F_l| as a share of the largest in the map (0..=1).
    pub force_share: f64,
    /// Predicted largest dynamic mesh deflection at resonance (m).
    pub response_m: f64,
    /// `response_m` as a share of the largest in the map (0..=1).
    pub response_share: f64,
    /// Whether `response_share` ≥ [`SIGNIFICANT_SHARE`].
    pub significant: bool,
    /// The linear response's largest swing below a mesh's static deflection, as a share of
    /// it, at the predicted speed `carrier_speed_rpm` (all modes and harmonics together,
    /// `solve::modal_forces::MeshResponse::opening`) (1): ≥ 1 predicts contact loss, a peak
    /// in the nonlinear regime.
    pub opening: f64,
    /// The peak of the linear response of all modes together nearest the predicted speed
    /// ([`linear_peak`]; significant rows only, `None` for the others or where no curve has a
    /// peak within ±[`LINEAR_SPAN`]).
    pub linear_peak: Option<LinearPeak>,
    /// Whether `linear_peak` lies within [`DISTINCT_SHARE`] of the predicted speed: the row's
    /// resonance is a peak of its own in the map's linear response; `false` where it merges
    /// with a neighbour's or sits on a rising background (significant rows only).
    pub distinct: Option<bool>,
}

/// A local maximum of one curve of the map's linear response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearPeak {
    /// Sun speed of the peak (rpm; vertex of the parabola through the highest sample).
    pub sun_speed_rpm: f64,
    /// The curve: `rim` (peak-to-peak radial displacement of the ring modes at the rim probe),
    /// `acc-sun` or `acc-ring` (mean RMS relative acceleration of those meshes), the names of
    /// the simulated curves of `gearsweep resonances --verify`.
    pub curve: &'static str,
}

/// Half-width of the speed span searched for a row's [`LinearPeak`], as a share of its
/// predicted speed: wider than the ±3 % windows of `resonances --verify`.
pub const LINEAR_SPAN: f64 = 0.04;

/// Geometric step of that search (share of speed): finer than the verification's 0.5 % steps,
/// 41 speeds over the span.
const LINEAR_STEP: f64 = 0.002;

/// A row is a distinct peak when its [`LinearPeak`] is within this share of its predicted
/// speed: the 1 % tolerance of `resonances --verify`.
pub const DISTINCT_SHARE: f64 = 0.01;

impl ForcedRow {
    /// Whether the linear response at the predicted speed opens a mesh (`opening` ≥ 1).
    pub fn contact_loss_predicted(&self) -> bool {
        self.opening >= 1.0
    }
}

/// The modal-force resonance map of one system.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForcedMap {
    /// System name.
    pub system: String,
    /// Planet count N.
    pub planets: usize,
    /// Mesh phasing.
    pub phasing: Phasing,
    /// `rigid` or `modal` ring.
    pub ring: &'static str,
    /// Degrees of freedom.
    pub dof: usize,
    /// Highest mesh harmonic l.
    pub harmonics: u32,
    /// Sun speed the modes are computed at (gyroscopic and centripetal terms) (rpm).
    pub modes_at_rpm: f64,
    /// Rows, ascending in sun speed; rows with a zero modal force (to 1e-9 of the largest) left
    /// out.
    pub resonances: Vec<ForcedRow>,
}

impl ForcedMap {
    /// The map of `sys` (its own ring model) for harmonics 1..=`harmonics`.
    pub fn new(sys: &System, harmonics: u32, caches: &Caches) -> Result<Self, SolveError> {
        let d = crate::solve::run::equations(sys, caches)?;
        let modes = MeanModes::of(&d)?;
        let coupled = coupled::analyse(&d)?;
        let exc = Excitation::new(&d, &modes, harmonics)?;
        let forces = modal_forces(&d, &modes, &exc);
        let fmax = forces.iter().map(|f| f.force).fold(0.0, f64::max);
        let rmax = forces.iter().map(|f| f.response_m).fold(0.0, f64::max);
        let share = |x: f64, m: f64| if m > 0.0 { x / m } else { 0.0 };
        let k = sys.kinematics();
        // n_sun where l f_mesh = f: f_mesh ∝ n_sun.
        let per_rpm = k.map_or(f64::NAN, |k| k.f_mesh / k.f_sun / 60.0);
        let carrier = CarrierSpeed::new(sys, &d, &modes, &exc, per_rpm);
        let mut rows: Vec<ForcedRow> = forces
            .iter()
            .filter(|f| f.force > 1e-9 * fmax)
            .map(|f| {
                let c = &coupled[f.mode];
                let rpm = f.frequency_hz / (f64::from(f.harmonic) * per_rpm);
                let predicted =
                    carrier_speed_rpm(&carrier, f.mode, f.multiplicity, f.harmonic, rpm);
                let at = if predicted.is_finite() {
                    predicted
                } else {
                    rpm
                };
                let opening =
                    mesh_response(&d, &modes, &exc, per_rpm * at).map_or(f64::NAN, |r| r.opening());
                let significant = share(f.response_m, rmax) >= SIGNIFICANT_SHARE;
                ForcedRow {
                    sun_speed_rpm: rpm,
                    carrier_speed_rpm: predicted,
                    harmonic: f.harmonic,
                    mode: f.mode + 1,
                    multiplicity: f.multiplicity,
                    frequency_hz: f.frequency_hz,
                    class: c.class,
                    ring_share: c.ring_share,
                    ring_orders: c
                        .ring_orders
                        .iter()
                        .map(|&(order, share)| OrderShare { order, share })
                        .collect(),
                    force_share: share(f.force, fmax),
                    response_m: f.response_m,
                    response_share: share(f.response_m, rmax),
                    significant,
                    opening,
                    linear_peak: None,
                    distinct: None,
                }
            })
            .collect();
        rows.sort_by(|a, b| a.sun_speed_rpm.total_cmp(&b.sun_speed_rpm));
        LinearCurves::fill_all(&d, &modes, &exc, per_rpm, &mut rows);
        Ok(Self {
            system: sys.name().to_string(),
            planets: sys.planets().count,
            phasing: sys.planets().phasing,
            ring: if d.ring().is_some() { "modal" } else { "rigid" },
            dof: d.n(),
            harmonics,
            modes_at_rpm: sys.operating().sun_speed_rpm,
            resonances: rows,
        })
    }

    /// The significant rows ([`SIGNIFICANT_SHARE`]), ascending in sun speed.
    pub fn significant(&self) -> impl Iterator<Item = &ForcedRow> {
        self.resonances.iter().filter(|r| r.significant)
    }
}

/// The three curves of the linear response at mesh frequency `f_mesh_hz`, in the order of
/// [`peaks::CURVE_NAMES`]: the ring modes' rim-probe displacement, peak-to-peak over
/// a mesh cycle (m; 0 for a rigid ring), and the mean RMS relative acceleration of the sun and
/// of the ring meshes, sqrt(Σ_l (2π l f_mesh)⁴ |δ_j,l|² / 2) (m/s²).
fn linear_levels(d: &Dynamics, r: &MeshResponse, f_mesh_hz: f64) -> [f64; 3] {
    let w = 2.0 * std::f64::consts::PI * f_mesh_hz;
    let mut acc = [(0.0, 0usize); 2];
    for (m, amps) in d.meshes().iter().zip(&r.amplitude_m) {
        let ms: f64 = amps
            .iter()
            .enumerate()
            .map(|(h, &(re, im))| ((h + 1) as f64 * w).powi(4) * (re * re + im * im) / 2.0)
            .sum();
        let k = usize::from(m.kind == MeshKind::RingPlanet);
        acc[k] = (acc[k].0 + ms.sqrt(), acc[k].1 + 1);
    }
    let mean = |(s, c): (f64, usize)| if c > 0 { s / c as f64 } else { 0.0 };
    [r.rim_p2p_m(), mean(acc[0]), mean(acc[1])]
}

/// Fill in [`ForcedRow::linear_peak`] and [`ForcedRow::distinct`] of the significant rows of
/// `rows` that have none (rows of a map of `sys` at `harmonics`, e.g. marked significant anew
/// over a speed range by `resonances --verify`).
pub fn fill_linear_peaks(
    sys: &System,
    harmonics: u32,
    caches: &Caches,
    rows: &mut [ForcedRow],
) -> Result<(), SolveError> {
    if !rows.iter().any(|r| r.significant && r.distinct.is_none()) {
        return Ok(());
    }
    let d = crate::solve::run::equations(sys, caches)?;
    let modes = MeanModes::of(&d)?;
    let exc = Excitation::new(&d, &modes, harmonics)?;
    let per_rpm = sys
        .kinematics()
        .map_or(f64::NAN, |k| k.f_mesh / k.f_sun / 60.0);
    LinearCurves::fill_all(&d, &modes, &exc, per_rpm, rows);
    Ok(())
}

/// The map's linear response of all modes and harmonics together ([`mesh_response`], the
/// map's matrices) as curves over the sun speed.
struct LinearCurves<'a> {
    d: &'a Dynamics,
    modes: &'a MeanModes,
    exc: &'a Excitation,
    /// Mesh frequency per sun rpm (Hz/rpm).
    per_rpm: f64,
}

impl<'a> LinearCurves<'a> {
    /// Sets the linear peaks of `rows` ([`Self::fill`]) from the curves of these matrices.
    fn fill_all(
        d: &'a Dynamics,
        modes: &'a MeanModes,
        exc: &'a Excitation,
        per_rpm: f64,
        rows: &mut [ForcedRow],
    ) {
        let lin = Self {
            d,
            modes,
            exc,
            per_rpm,
        };
        rows.iter_mut().for_each(|r| lin.fill(r));
    }

    /// Sets a significant row's linear peak and whether it is distinct, if not yet set.
    fn fill(&self, r: &mut ForcedRow) {
        if !r.significant || r.distinct.is_some() {
            return;
        }
        let at = predicted_rpm(r);
        r.linear_peak = self.peak(at);
        r.distinct = Some(
            r.linear_peak
                .is_some_and(|p| (p.sun_speed_rpm - at).abs() <= DISTINCT_SHARE * at),
        );
    }

    /// The [`LinearPeak`] nearest the sun speed `at` (rpm): the curves ([`linear_levels`]) on a
    /// geometric grid of [`LINEAR_STEP`] over ±[`LINEAR_SPAN`] of `at`, the local maxima of
    /// each whose prominence is at least that of a simulated peak ([`peaks::MIN_PROMINENCE`]).
    /// `None` if no curve has one in the span.
    fn peak(&self, at: f64) -> Option<LinearPeak> {
        let k = ((1.0 + LINEAR_SPAN).ln() / (1.0 + LINEAR_STEP).ln()).round() as i32;
        let speeds: Vec<f64> = (-k..=k).map(|i| at * (1.0 + LINEAR_STEP).powi(i)).collect();
        let levels: Vec<[f64; 3]> = speeds
            .iter()
            .map(|&n| {
                let f = self.per_rpm * n;
                mesh_response(self.d, self.modes, self.exc, f)
                    .map_or([f64::NAN; 3], |r| linear_levels(self.d, &r, f))
            })
            .collect();
        let mut best: Option<LinearPeak> = None;
        for (c, curve) in peaks::CURVE_NAMES.into_iter().enumerate() {
            let y: Vec<f64> = levels.iter().map(|l| l[c]).collect();
            for i in peaks::local_maxima(&y) {
                let n = peaks::vertex(&speeds[i - 1..=i + 1], &y[i - 1..=i + 1]);
                if best.is_none_or(|b| (n - at).abs() < (b.sun_speed_rpm - at).abs()) {
                    best = Some(LinearPeak {
                        sun_speed_rpm: n,
                        curve,
                    });
                }
            }
        }
        best
    }
}

/// A row's predicted speed: the carrier-frame speed, the map's t = 0 speed where the
/// carrier-frame analysis failed (rpm).
pub fn predicted_rpm(r: &ForcedRow) -> f64 {
    if r.carrier_speed_rpm.is_finite() {
        r.carrier_speed_rpm
    } else {
        r.sun_speed_rpm
    }
}

/// The sun speed n where l·f_mesh(n) equals the carrier-frame frequency f_k(n) of mode k's
/// branch (`solve::coupled::carrier_modes`: the modes of the same equations in the carrier
/// frame, where the contact points stand still, with the gyroscopic and rotating-frame terms at
/// the carrier speed of n), by fixed-point iteration n ← f_k(n)/(l f_mesh per rpm) from the map's
/// speed. The branch is followed by its shape from the map's mode at Ω_c = 0, not by its rank
/// in ascending frequency ([`carrier_branch`](super::carrier_branch): modal assurance criterion
/// over small speed steps, a degenerate group as its subspace, the split member that harmonic l
/// drives hardest), so a crossing of two branches does not switch it. NaN if the analysis fails.
fn carrier_speed_rpm(
    c: &CarrierSpeed<'_>,
    mode: usize,
    multiplicity: usize,
    l: u32,
    rpm: f64,
) -> f64 {
    c.fixed_point(mode, multiplicity, l, rpm)
        .map_or(f64::NAN, |(n, _)| n)
}

/// The text form: a heading line, a column header and one line per row, each ending in a
/// newline.
impl fmt::Display for ForcedMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let phasing = match self.phasing {
            Phasing::ToothCount => "tooth-count",
            Phasing::InPhase => "in-phase",
        };
        writeln!(
            f,
            "{}: {} planets ({phasing}), {} ring, {} DOF, convention modal-force (l·f_mesh = f_mode, \
             modes at mean mesh stiffness, {} rpm), harmonics 1..={}; response = largest dynamic \
             mesh deflection at resonance; open = the linear response's swing below the static mesh \
             deflection at that speed, as a share of it (≥ 1: contact loss predicted)",
            self.system, self.planets, self.ring, self.dof, self.modes_at_rpm, self.harmonics
        )?;
        writeln!(
            f,
            "{:>10}  {:>2}  {:>4}  {:>10}  {:<14}  {:>6}  {:>7}  {:>10}  {:>7}  {:<4}  {:>6}  ring orders",
            "sun rpm",
            "l",
            "mode",
            "f (Hz)",
            "class",
            "ring",
            "force",
            "resp (m)",
            "resp",
            "sig",
            "open"
        )?;
        for r in &self.resonances {
            let orders: Vec<String> = r
                .ring_orders
                .iter()
                .map(|o| format!("m={} {:.1}%", o.order, 100.0 * o.share))
                .collect();
            let label = if r.multiplicity > 1 {
                format!("{}x{}", r.mode, r.multiplicity)
            } else {
                r.mode.to_string()
            };
            writeln!(
                f,
                "{:>10.2}  {:>2}  {:>4}  {:>10.2}  {:<14}  {:>5.1}%  {:>6.2}%  {:>10.3e}  {:>6.2}%  {:<4}  {:>6.2}  {}",
                r.sun_speed_rpm,
                r.harmonic,
                label,
                r.frequency_hz,
                r.class.as_str(),
                100.0 * r.ring_share,
                100.0 * r.force_share,
                r.response_m,
                100.0 * r.response_share,
                if r.significant { "yes" } else { "no" },
                r.opening,
                orders.join(", ")
            )?;
        }
        Ok(())
    }
}
