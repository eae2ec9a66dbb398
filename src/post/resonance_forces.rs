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

use crate::model::raw::Phasing;
use crate::model::system::System;
use crate::post::carrier_branch::CarrierSpeed;
use crate::post::modes::OrderShare;
use crate::solve::coupled;
use crate::solve::dynamics::SolveError;
use crate::solve::inputs::Caches;
use crate::solve::mean_modes::MeanModes;
use crate::solve::modal::ModeClass;
use crate::solve::modal_forces::{Excitation, mesh_response, modal_forces};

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
}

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
                    significant: share(f.response_m, rmax) >= SIGNIFICANT_SHARE,
                    opening,
                }
            })
            .collect();
        rows.sort_by(|a, b| a.sun_speed_rpm.total_cmp(&b.sun_speed_rpm));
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
