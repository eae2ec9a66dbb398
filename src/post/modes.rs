//! The natural-frequency report of `gearsweep modes` ([`ModesReport`], serialisable, with a
//! fixed-width text form): the lumped model (rigid ring, Lin & Parker 1999) at Ω_c = 0 grouped by
//! degeneracy, both at the mean of the mesh stiffness the simulation integrates, or the coupled
//! modal analysis with the ring's elastic modes
//! (`solve::coupled`, docs/RING.md §4), one row per mode.
//!
//! Owns: [`ModesReport::lumped`] (builds and solves the lumped model) and
//! [`ModesReport::coupled`] (solves the coupled eigenproblem of assembled equations of motion).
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
