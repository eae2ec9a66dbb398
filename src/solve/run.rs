//! The front door of the solver: one run of a validated [`System`], from its stiffness model to
//! the recorded steady window.
//!
//! The recipe, in this order and nowhere else: the mesh-cycle tables of the system's stiffness
//! model ([`cycle_tables`]; PEM tables come from the [`Caches`] the caller owns) → the ring
//! modes ([`ring_modes`]) → the equations of motion ([`assemble`]) →
//! their modes at mean stiffness ([`MeanModes`]) → the start ([`crate::solve::start`]) → the
//! step plan ([`crate::solve::integrate::plan`]) → the integration. [`equations`] stops after
//! the assembly (modal analyses of the coupled system), [`prepare`] before the integration,
//! [`solve`] runs it all; [`prepare_from`] and [`solve_from`] are the same recipe with the
//! start taken from a continuation chain predecessor's end state ([`Handover`]).
//! `post::run::simulate` is "solve, then reduce".

use crate::model::raw::RingModelKind;
use crate::model::system::System;
use crate::solve::assemble::assemble;
use crate::solve::dynamics::{Dynamics, SolveError};
pub use crate::solve::handover::Handover;
pub use crate::solve::inputs::Caches;
use crate::solve::inputs::{InputError, cycle_tables, ring_modes};
use crate::solve::integrate::{self, Response};
use crate::solve::mean_modes::MeanModes;
use crate::solve::start::{self, StartPlan};

/// A run ready to integrate: its equations, their modes at mean stiffness, the start and the
/// time grid.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The equations of motion.
    pub dynamics: Dynamics,
    /// Their modes at mean mesh stiffness.
    pub modes: MeanModes,
    /// Where the integration starts and the free vibration that start leaves.
    pub start: StartPlan,
    /// The time grid (step, transient, steady window).
    pub plan: integrate::Plan,
}

/// A solved run before post-processing.
#[derive(Debug, Clone)]
pub struct Solved {
    /// The recorded steady window.
    pub response: Response,
    /// Its time grid.
    pub plan: integrate::Plan,
    /// The equations it solved.
    pub dynamics: Dynamics,
    /// Where it started.
    pub start: StartPlan,
}

/// The equations of motion of `system` (stiffness model, ring modes, assembly).
pub fn equations(system: &System, caches: &Caches) -> Result<Dynamics, SolveError> {
    let (s, r) = cycle_tables(system, caches)?;
    let modes = ring_modes(system);
    if system.ring().model == RingModelKind::Modal && modes.is_none() {
        return Err(InputError::RingModesNotLoaded.into());
    }
    assemble(system, s, r, modes.as_deref())
}

/// The equations of `system`, their modes at mean stiffness, the start and the time grid.
pub fn prepare(system: &System, caches: &Caches) -> Result<Prepared, SolveError> {
    prepare_from(system, caches, None)
}

/// [`prepare`], starting from a continuation chain predecessor's end state `from` when it
/// fits the system ([`Handover::start`]; the start is then marked [`StartPlan::chained`],
/// the time grid and transient are the ones the run would have on its own); else as
/// [`prepare`].
pub fn prepare_from(
    system: &System,
    caches: &Caches,
    from: Option<&Handover>,
) -> Result<Prepared, SolveError> {
    let dynamics = equations(system, caches)?;
    let modes = MeanModes::of(&dynamics)?;
    let mut start = start::start_plan(&dynamics, &modes)?;
    if let Some(h) = from {
        chain_start(&dynamics, &mut start, h);
    }
    let z_r = system.gears().as_ref().map_or(1, |g| g.ring.teeth);
    let plan = integrate::plan(&dynamics, &modes, &start, system.solver(), z_r)?;
    Ok(Prepared {
        dynamics,
        modes,
        start,
        plan,
    })
}

/// Put the state of a continuation chain predecessor's end state `from` into `start` when it
/// fits `dynamics` ([`Handover::start`]), marking the start [`StartPlan::chained`]; else leave
/// `start` as it is.
pub fn chain_start(dynamics: &Dynamics, start: &mut StartPlan, from: &Handover) {
    if let Some((q, v)) = from.start(dynamics) {
        start.q = q;
        start.v = v;
        start.chained = true;
    }
}

/// Prepare and integrate `system`.
pub fn solve(system: &System, caches: &Caches) -> Result<Solved, SolveError> {
    solve_from(system, caches, None)
}

/// Prepare (from `from`, [`prepare_from`]) and integrate `system`.
pub fn solve_from(
    system: &System,
    caches: &Caches,
    from: Option<&Handover>,
) -> Result<Solved, SolveError> {
    let p = prepare_from(system, caches, from)?;
    let response = integrate::integrate(&p.dynamics, &p.start, &p.plan, system.solver().scheme)?;
    Ok(Solved {
        response,
        plan: p.plan,
        dynamics: p.dynamics,
        start: p.start,
    })
}
