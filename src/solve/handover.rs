//! The state one run of a continuation chain hands to the next.
//!
//! Owns: [`Handover`], a run's end state mapped to a form that does not depend on its speed,
//! and back to a start state at another speed; and the relative state change a run makes
//! from its start to its end ([`Handover::change`], the measure of a too coarse step).
//!
//! # Method
//!
//! The coordinates of the lumped model are in the carrier frame and every excitation of the
//! mesh cycle repeats each mesh period T_m = 1/f_mesh. A run's integration ends after an
//! integer number of mesh cycles (the transient and the steady window are both whole mesh
//! cycles), so its end state sits at mesh phase 0, where the next run's integration starts
//! (t = 0). Along a branch the periodic response is a function of the mesh phase
//! θ = 2π f_mesh t, q(t) = Q(θ), so its velocity is q̇ = ω_m dQ/dθ: the handover keeps
//! (q, dq/dθ) and the next run starts from (q, ω_m' dq/dθ) at its own mesh frequency ω_m'
//! (the phases re-synchronised to the new mesh period).
//!
//! A flexible ring's modal coordinates are in the ring's frame, where the planets' mean loads
//! turn with the carrier: the twins of order m (cos and sin shapes) turn at m Ω_c
//! (the rotation generator D of the start's rotating mean state, `start/mean_state.rs`). The
//! handover turns each twin pair back by m Ω_c T (exp(−D T), T the end time), which puts the
//! ring's deformation where the planets are at t = 0. A ring mode without a twin is kept as
//! it is (it does not turn with the planets).
//!
//! Not re-synchronised: excitations that are not periodic in the mesh cycle (body-rotation
//! errors at the sun or carrier rotation frequency); their phase at the handover is that of
//! the predecessor's end.

use crate::solve::dynamics::{Dynamics, SolveError};
use crate::solve::integrate::Response;
use crate::solve::start;

/// A run's end state in the carrier frame at mesh phase 0: displacements and their
/// derivatives per mesh phase.
#[derive(Debug, Clone, PartialEq)]
pub struct Handover {
    /// Displacements (m, ring modal coordinates turned back to the planets' positions at t = 0).
    pub q: Vec<f64>,
    /// Derivatives per mesh phase dq/dθ (m/rad), θ = 2π f_mesh t.
    pub dq_dtheta: Vec<f64>,
}

impl Handover {
    /// The stored form: q then dq/dθ (the `end_state` column).
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = self.q.clone();
        v.extend_from_slice(&self.dq_dtheta);
        v
    }

    /// From the stored form (an even number of values, half of them q).
    pub fn from_slice(v: &[f64]) -> Option<Self> {
        if v.is_empty() || !v.len().is_multiple_of(2) || v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let n = v.len() / 2;
        Some(Self {
            q: v[..n].to_vec(),
            dq_dtheta: v[n..].to_vec(),
        })
    }

    /// The handover of a run of `d` that ended with `r` (its end state at r.steps · dt).
    pub fn of_end(d: &Dynamics, r: &Response) -> Self {
        let wm = 2.0 * std::f64::consts::PI * d.f_mesh;
        let mut q = r.end_q.clone();
        let mut dq: Vec<f64> = r.end_v.iter().map(|v| v / wm).collect();
        let t_end = r.steps as f64 * r.dt;
        turn_ring(d, &mut q, -t_end);
        turn_ring(d, &mut dq, -t_end);
        Self { q, dq_dtheta: dq }
    }

    /// The start (q, v) of a run of `d` from this handover; `None` when the state does not fit
    /// `d` (another number of degrees of freedom).
    pub fn start(&self, d: &Dynamics) -> Option<(Vec<f64>, Vec<f64>)> {
        if self.q.len() != d.n || self.dq_dtheta.len() != d.n {
            return None;
        }
        let wm = 2.0 * std::f64::consts::PI * d.f_mesh;
        Some((
            self.q.clone(),
            self.dq_dtheta.iter().map(|x| x * wm).collect(),
        ))
    }

    /// Relative state change from `from` (this run's start) to `self` (its end):
    /// ‖s_end − s_start‖ / ‖s_end − s_static‖, s = (q, dq/dθ), s_static = (static equilibrium
    /// of `d`, 0): the change of the dynamic state over the step, relative to its size.
    pub fn change(&self, from: &Handover, d: &Dynamics) -> Result<f64, SolveError> {
        let q_static = d.static_equilibrium()?;
        let norm = |a: &[f64], b: &[f64]| -> f64 {
            a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>()
        };
        let zero = vec![0.0; self.dq_dtheta.len()];
        let num = norm(&self.q, &from.q) + norm(&self.dq_dtheta, &from.dq_dtheta);
        let den = norm(&self.q, &q_static) + norm(&self.dq_dtheta, &zero);
        Ok(if den > 0.0 { (num / den).sqrt() } else { 0.0 })
    }
}

/// Turn the ring's twin pairs of `x` by exp(D t) (D the rotation generator; t < 0 turns back).
fn turn_ring(d: &Dynamics, x: &mut [f64], t: f64) {
    let Some(generator) = start::ring_rotation(d) else {
        return;
    };
    // Entries come in pairs (i, j, −w), (j, i, w): η̇_i = −w η_j, η̇_j = w η_i.
    for e in generator.chunks(2) {
        let (i, j, w) = (e[0].0, e[0].1, e[1].2);
        let (s, c) = (w * t).sin_cos();
        let (a, b) = (x[i], x[j]);
        x[i] = c * a - s * b;
        x[j] = s * a + c * b;
    }
}
