//! The natural-frequency report of `gearsweep modes` ([`ModesReport`], serialisable, with a
//! fixed-width text form): the lumped model (rigid ring, Lin & Parker 1999) at Ω_c = 0 grouped by
//! degeneracy, both at the mean of the mesh stiffness the simulation integrates, or the coupled
//! modal analysis with the ring's elastic modes
//! (`solve::coupled`, docs/RING.md §4), one row per mode.
//!
//! Owns: [`ModesReport::lumped`] (builds and solves the lumped model) and
//! [`ModesReport::coupled`] (solves the coupled eigenproblem of assembled equations of motion),
//! and [`CarrierCampbell`]: the carrier-frame modes at a list of speeds (the data of a Campbell
//! diagram) and the crossings of the mesh harmonics with them.
//! JSON keys: docs/CLI.md.

use std::fmt;

use serde::Serialize;

use crate::model::system::System;
use crate::solve::coupled;
use crate::solve::dynamics::{Dynamics, SolveError};
use crate::solve::inputs::Caches;
use crate::solve::mean_modes;
use crate::solve::modal::{self, ModalError, ModeClass};

/// Which ring model the report is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RingKind {
    /// Rigid ring: the lumped model.
    Rigid,
    /// Modal ring: the lumped model coupled with the ring's elastic modes.
    Modal,
}

/// One frequency group of the lumped model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LumpedRow {
    /// Mean frequency of the group (Hz).
    pub frequency_hz: f64,
    /// Lin & Parker class of the group's subspace.
    pub class: ModeClass,
    /// Number of modes in the group.
    pub multiplicity: usize,
}

/// One ring order's part of a coupled mode's ring energy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderShare {
    /// Ring order m.
    pub order: u32,
    /// Share of the mode's kinetic energy in order m (0..=1).
    pub share: f64,
}

/// One mode of the coupled analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoupledRow {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Class of the rigid-body part, or `mixed` when the ring holds more than half the energy.
    pub class: ModeClass,
    /// Share of the kinetic energy in the ring modal coordinates (0..=1).
    pub ring_share: f64,
    /// Ring orders holding ≥ 1 % of the ring's share, largest first.
    pub ring_orders: Vec<OrderShare>,
}

/// The rows of either analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ModeRows {
    /// Lumped model, one row per frequency group.
    Lumped(Vec<LumpedRow>),
    /// Coupled analysis, one row per mode.
    Coupled(Vec<CoupledRow>),
}

/// Natural frequencies of a system at mean mesh stiffness.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesReport {
    /// System name.
    pub system: String,
    /// Planet count N.
    pub planets: usize,
    /// Ring model.
    pub ring: RingKind,
    /// Ring modes in the coupled model (`None` for the rigid ring).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ring_modes: Option<usize>,
    /// Degrees of freedom.
    pub dof: usize,
    /// The modes.
    pub modes: ModeRows,
    /// Mean sun–planet mesh stiffness k̄_sp of the simulation's stiffness model (N/m), for the
    /// text heading.
    #[serde(skip)]
    pub k_sp_n_per_m: f64,
    /// Mean ring–planet mesh stiffness k̄_rp of the simulation's stiffness model (N/m), for the
    /// text heading.
    #[serde(skip)]
    pub k_rp_n_per_m: f64,
}

impl ModesReport {
    /// The lumped model of `sys` (rigid ring) at Ω_c = 0 with the mesh springs at the mean of
    /// the stiffness the simulation integrates
    /// ([`crate::solve::mean_modes::lumped_at_mean_stiffness`]), grouped by degeneracy.
    pub fn lumped(sys: &System, caches: &Caches) -> Result<Self, SolveError> {
        let model = mean_modes::lumped_at_mean_stiffness(sys, caches)?;
        let res = modal::analyse(&model, 0.0)?;
        let rows = res
            .groups
            .iter()
            .map(|g| LumpedRow {
                frequency_hz: g.frequency_hz,
                class: g.class,
                multiplicity: g.multiplicity,
            })
            .collect();
        let (k_sp, k_rp) = mean_modes::mean_mesh_stiffness(sys, caches)?;
        let mut r = Self::of(
            sys,
            RingKind::Rigid,
            None,
            model.len(),
            ModeRows::Lumped(rows),
        );
        (r.k_sp_n_per_m, r.k_rp_n_per_m) = (k_sp, k_rp);
        Ok(r)
    }

    /// The coupled modal analysis of the assembled equations of motion `d` of `sys` (mean mesh
    /// stiffness, contact points at t = 0) with `ring_modes` ring modes.
    pub fn coupled(sys: &System, d: &Dynamics, ring_modes: usize) -> Result<Self, ModalError> {
        let rows = coupled::analyse(d)?
            .into_iter()
            .map(|m| CoupledRow {
                frequency_hz: m.frequency_hz,
                class: m.class,
                ring_share: m.ring_share,
                ring_orders: m
                    .ring_orders
                    .iter()
                    .map(|&(order, share)| OrderShare { order, share })
                    .collect(),
            })
            .collect();
        Ok(Self::of(
            sys,
            RingKind::Modal,
            Some(ring_modes),
            d.n(),
            ModeRows::Coupled(rows),
        ))
    }

    fn of(
        sys: &System,
        ring: RingKind,
        ring_modes: Option<usize>,
        dof: usize,
        modes: ModeRows,
    ) -> Self {
        Self {
            system: sys.name().to_string(),
            planets: sys.planets().count,
            ring,
            ring_modes,
            dof,
            modes,
            k_sp_n_per_m: sys.lumped().k_sp,
            k_rp_n_per_m: sys.lumped().k_rp,
        }
    }
}

/// One fixed-frame line of a carrier-frame mode ([`coupled::FixedLine`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineShare {
    /// Ring order m.
    pub order: u32,
    /// Frequency a fixed observer (the rim probe) sees (Hz).
    pub frequency_hz: f64,
    /// Share of the mode's ring kinetic energy on this line (0..=1).
    pub share: f64,
}

/// One carrier-frame mode at one speed: a point of the Campbell diagram.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierRow {
    /// Frequency in the carrier frame (Hz).
    pub frequency_hz: f64,
    /// Re λ (1/s): 0 for a stable mode of the undamped gyroscopic system.
    pub growth_per_s: f64,
    /// Class of the rigid-body part, or `mixed` when the ring holds more than half the energy.
    pub class: ModeClass,
    /// Share of the kinetic energy in the ring modal coordinates (0..=1).
    pub ring_share: f64,
    /// Ring orders holding ≥ 1 % of the ring's share, largest first.
    pub ring_orders: Vec<OrderShare>,
    /// Fixed-frame lines of the ring part (share ≥ 1 %), largest first.
    pub fixed_lines: Vec<LineShare>,
}

/// The carrier-frame modes at one sun speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierSpeed {
    /// Sun speed (rpm).
    pub sun_speed_rpm: f64,
    /// Carrier rotation frequency f_c (Hz).
    pub carrier_hz: f64,
    /// Mesh frequency f_mesh = z_r f_c (Hz).
    pub mesh_hz: f64,
    /// Elastic modes (f ≥ [`modal::RIGID_BODY_HZ`]), ascending.
    pub modes: Vec<CarrierRow>,
}

/// A crossing of the mesh harmonic l·f_mesh with a carrier-frame mode branch: the carrier
/// frame is time invariant, so this is where harmonic l resonates with the mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierCrossing {
    /// Sun speed of the crossing (rpm), interpolated linearly between the sampled speeds.
    pub sun_speed_rpm: f64,
    /// Mesh harmonic l.
    pub harmonic: u32,
    /// Branch: 1-based index of the mode in ascending carrier-frame frequency.
    pub branch: usize,
    /// Carrier-frame frequency at the crossing (Hz).
    pub frequency_hz: f64,
}

/// The Campbell data of the carrier-frame analysis (`solve::coupled::carrier_modes`): the modes
/// of the simulation's equations at mean mesh stiffness in the carrier frame, at a list of sun
/// speeds (the carrier speed scales with the sun speed; mesh stiffness and load those of the
/// system).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierCampbell {
    /// System name.
    pub system: String,
    /// Planet count N.
    pub planets: usize,
    /// Ring model.
    pub ring: RingKind,
    /// Degrees of freedom.
    pub dof: usize,
    /// Ring twin pairs taken into the carrier frame (unpaired ring modes stay fixed-frame
    /// coordinates with their t = 0 coupling).
    pub ring_twins: usize,
    /// One entry per speed, in the order given.
    pub speeds: Vec<CarrierSpeed>,
}

impl CarrierCampbell {
    /// The carrier-frame modes of `sys` (its own ring model) at each of `speeds_rpm` (> 0).
    pub fn new(sys: &System, caches: &Caches, speeds_rpm: &[f64]) -> Result<Self, SolveError> {
        let d = crate::solve::run::equations(sys, caches)?;
        let kin = sys.kinematics().ok_or(SolveError::NoMeshFrequency {
            speed_rpm: sys.operating().sun_speed_rpm,
        })?;
        let lumped = crate::model::lumped::LumpedModel::new(sys);
        let gyro = sys.solver().gyroscopic;
        let built = if gyro { kin.omega_carrier } else { 0.0 };
        let per_rpm = kin.omega_carrier / sys.operating().sun_speed_rpm;
        let speeds = speeds_rpm
            .iter()
            .map(|&rpm| {
                let omega = per_rpm * rpm;
                let modes = coupled::carrier_modes(&d, &lumped, gyro, built, omega)?;
                let f_c = omega / (2.0 * std::f64::consts::PI);
                Ok(CarrierSpeed {
                    sun_speed_rpm: rpm,
                    carrier_hz: f_c,
                    mesh_hz: f_c * kin.f_mesh / kin.f_carrier,
                    modes: modes
                        .into_iter()
                        .filter(|m| m.frequency_hz >= modal::RIGID_BODY_HZ)
                        .map(carrier_row)
                        .collect(),
                })
            })
            .collect::<Result<Vec<_>, ModalError>>()?;
        Ok(Self {
            system: sys.name().to_string(),
            planets: sys.planets().count,
            ring: if d.ring().is_some() {
                RingKind::Modal
            } else {
                RingKind::Rigid
            },
            dof: d.n(),
            ring_twins: coupled::ring_twins(&d).len(),
            speeds,
        })
    }

    /// Crossings of l·f_mesh, l = 1..=`harmonics`, with each mode branch between consecutive
    /// sampled speeds (ascending speeds assumed), ascending in speed.
    pub fn crossings(&self, harmonics: u32) -> Vec<CarrierCrossing> {
        let mut out = Vec::new();
        for w in self.speeds.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            for (k, (ma, mb)) in a.modes.iter().zip(&b.modes).enumerate() {
                for l in 1..=harmonics {
                    let l_f = f64::from(l);
                    let (da, db) = (
                        l_f * a.mesh_hz - ma.frequency_hz,
                        l_f * b.mesh_hz - mb.frequency_hz,
                    );
                    if da <= 0.0 && db > 0.0 {
                        let t = da / (da - db);
                        out.push(CarrierCrossing {
                            sun_speed_rpm: a.sun_speed_rpm
                                + t * (b.sun_speed_rpm - a.sun_speed_rpm),
                            harmonic: l,
                            branch: k + 1,
                            frequency_hz: ma.frequency_hz + t * (mb.frequency_hz - ma.frequency_hz),
                        });
                    }
                }
            }
        }
        out.sort_by(|x, y| x.sun_speed_rpm.total_cmp(&y.sun_speed_rpm));
        out
    }
}

/// The carrier-frame report of `gearsweep resonances --convention carrier-frame`: the modes at
/// the system's speed (the last speed of the Campbell data) and the crossings of the mesh
/// harmonics with the mode branches over the other speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierReport {
    /// System name.
    pub system: String,
    /// Planet count N.
    pub planets: usize,
    /// Ring model.
    pub ring: RingKind,
    /// Degrees of freedom.
    pub dof: usize,
    /// Ring twin pairs taken into the carrier frame.
    pub ring_twins: usize,
    /// Highest mesh harmonic of the crossings.
    pub harmonics: u32,
    /// The modes at the system's speed.
    pub at_speed: CarrierSpeed,
    /// Crossings l·f_mesh = f over the sampled range, ascending in speed.
    pub crossings: Vec<CarrierCrossing>,
    /// The Campbell data: the modes at each sampled speed (ascending).
    pub campbell: Vec<CarrierSpeed>,
}

impl CarrierReport {
    /// Split `c` (sampled speeds ascending, then the system's speed last) into the report.
    pub fn new(mut c: CarrierCampbell, harmonics: u32) -> Self {
        let at_speed = c.speeds.pop().unwrap_or(CarrierSpeed {
            sun_speed_rpm: f64::NAN,
            carrier_hz: f64::NAN,
            mesh_hz: f64::NAN,
            modes: Vec::new(),
        });
        let crossings = c.crossings(harmonics);
        Self {
            system: c.system,
            planets: c.planets,
            ring: c.ring,
            dof: c.dof,
            ring_twins: c.ring_twins,
            harmonics,
            at_speed,
            crossings,
            campbell: c.speeds,
        }
    }
}

/// The text form: heading, the modes at speed (one line each, with their leading fixed-frame
/// lines), then the crossings.
impl fmt::Display for CarrierReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.at_speed;
        writeln!(
            f,
            "{}: {} planets, {} ring, {} DOF ({} ring twin pairs in the carrier frame), carrier-frame \
             modes at mean mesh stiffness, {:.2} rpm (f_c = {:.4} Hz, f_mesh = {:.2} Hz)",
            self.system,
            self.planets,
            if self.ring == RingKind::Modal {
                "modal"
            } else {
                "rigid"
            },
            self.dof,
            self.ring_twins,
            s.sun_speed_rpm,
            s.carrier_hz,
            s.mesh_hz
        )?;
        writeln!(
            f,
            "{:>4}  {:>10}  {:>9}  {:<14}  {:>6}  {:<28}  fixed-frame lines",
            "#", "f_c (Hz)", "Re λ", "class", "ring", "ring orders"
        )?;
        for (i, m) in s.modes.iter().enumerate() {
            let orders: Vec<String> = m
                .ring_orders
                .iter()
                .take(3)
                .map(|o| format!("m={} {:.1}%", o.order, 100.0 * o.share))
                .collect();
            let lines: Vec<String> = m
                .fixed_lines
                .iter()
                .take(3)
                .map(|l| {
                    format!(
                        "{:.2} Hz (m={}, {:.0}%)",
                        l.frequency_hz,
                        l.order,
                        100.0 * l.share
                    )
                })
                .collect();
            writeln!(
                f,
                "{:>4}  {:>10.2}  {:>9.2e}  {:<14}  {:>5.1}%  {:<28}  {}",
                i + 1,
                m.frequency_hz,
                m.growth_per_s,
                m.class.as_str(),
                100.0 * m.ring_share,
                orders.join(", "),
                lines.join(", ")
            )?;
        }
        writeln!(
            f,
            "crossings l·f_mesh = f_c, l = 1..={}, {:.2}..{:.2} rpm:",
            self.harmonics,
            self.campbell.first().map_or(f64::NAN, |c| c.sun_speed_rpm),
            self.campbell.last().map_or(f64::NAN, |c| c.sun_speed_rpm)
        )?;
        for c in &self.crossings {
            writeln!(
                f,
                "{:>10.2} rpm  l = {}  branch {:>3}  {:>10.2} Hz",
                c.sun_speed_rpm, c.harmonic, c.branch, c.frequency_hz
            )?;
        }
        Ok(())
    }
}

fn carrier_row(m: coupled::CarrierMode) -> CarrierRow {
    CarrierRow {
        frequency_hz: m.frequency_hz,
        growth_per_s: m.growth_per_s,
        class: m.class,
        ring_share: m.ring_share,
        ring_orders: m
            .ring_orders
            .iter()
            .map(|&(order, share)| OrderShare { order, share })
            .collect(),
        fixed_lines: m
            .fixed_lines
            .iter()
            .map(|l| LineShare {
                order: l.order,
                frequency_hz: l.frequency_hz,
                share: l.share,
            })
            .collect(),
    }
}

fn fmt_lumped(r: &ModesReport, rows: &[LumpedRow], f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "{}: {} planets, rigid ring, {} DOF, mean mesh stiffness k_sp = {:.4e} N/m, k_rp = {:.4e} N/m",
        r.system, r.planets, r.dof, r.k_sp_n_per_m, r.k_rp_n_per_m
    )?;
    writeln!(
        f,
        "{:>4}  {:>12}  {:<14}  {:>12}",
        "#", "f (Hz)", "class", "multiplicity"
    )?;
    for (i, g) in rows.iter().enumerate() {
        writeln!(
            f,
            "{:>4}  {:>12.2}  {:<14}  {:>12}",
            i + 1,
            g.frequency_hz,
            g.class.as_str(),
            g.multiplicity
        )?;
    }
    Ok(())
}

fn fmt_coupled(r: &ModesReport, rows: &[CoupledRow], f: &mut fmt::Formatter<'_>) -> fmt::Result {
    writeln!(
        f,
        "{}: {} planets, modal ring ({} ring modes), {} DOF, coupled at mean mesh stiffness \
         (contact points at t = 0)",
        r.system,
        r.planets,
        r.ring_modes.unwrap_or(0),
        r.dof
    )?;
    writeln!(
        f,
        "{:>4}  {:>12}  {:<14}  {:>10}  ring orders (share of the mode's kinetic energy)",
        "#", "f (Hz)", "class", "ring share"
    )?;
    for (i, m) in rows.iter().enumerate() {
        let orders: Vec<String> = m
            .ring_orders
            .iter()
            .map(|o| format!("m={} {:.2}%", o.order, 100.0 * o.share))
            .collect();
        writeln!(
            f,
            "{:>4}  {:>12.2}  {:<14}  {:>9.1}%  {}",
            i + 1,
            m.frequency_hz,
            m.class.as_str(),
            100.0 * m.ring_share,
            orders.join(", ")
        )?;
    }
    Ok(())
}

/// The text form: a heading line, a column header and one line per row, each ending in a
/// newline.
impl fmt::Display for ModesReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.modes {
            ModeRows::Lumped(rows) => fmt_lumped(self, rows, f),
            ModeRows::Coupled(rows) => fmt_coupled(self, rows, f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;

    /// Lin & Parker (1999), N = 3: 3 + 3 + 3·3 = 18 DOF; the translational groups are pairs.
    #[test]
    fn lumped_report_of_lin_parker() {
        let sys = samples::lin_parker_1999(3);
        let r = ModesReport::lumped(&sys, &Caches::new()).unwrap();
        assert_eq!(r.dof, 18);
        let ModeRows::Lumped(rows) = &r.modes else {
            panic!("lumped rows")
        };
        assert_eq!(rows.iter().map(|g| g.multiplicity).sum::<usize>(), 18);
        assert!(
            rows.iter()
                .filter(|g| g.class == ModeClass::Translational)
                .all(|g| g.multiplicity == 2)
        );
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["ring"], "rigid");
        assert!(v.get("ring_modes").is_none());
        assert_eq!(r.to_string().lines().count(), rows.len() + 2);
    }
}
