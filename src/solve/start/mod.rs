//! Where a run's time integration starts, and how much transient that start leaves.
//!
//! Owns: the harmonic excitation lines of a run (mesh-stiffness variation on the mean
//! deflection, errors along the lines of action, meshing impact, the planets' mean loads carried
//! round a flexible ring), their steady response on the linear time-invariant (LTI) system at
//! mean stiffness (modal superposition), the start on that response (the linear periodic steady
//! state at t = 0) or, where the LTI response loses contact, at the static equilibrium at rest,
//! the Picard estimate of the free vibration the start leaves in each mode, and the
//! transient length that lets it decay (docs/SOLVER.md, "Start and transient").
//!
//! # Method
//!
//! The system is the Lin & Parker model of [`crate::solve::dynamics`] linearised at mean
//! stiffness: gradients at t = 0, modal damping σ_k = φ_kᵀ C φ_k / 2 as for
//! [`Dynamics::slowest_decay`].
//!
//! **Lines** (`lines.rs`). The excitations of the run as harmonic forces Re(F̂ e^{iωt}): the
//! mesh-stiffness variation acting on the mean deflection, −(k_j(τ_j) − k̄_j) δ̄_j g_j (its DFT
//! lines); the errors along the lines of action, −(k̄_j + iω c_j) ê_j g_j (body-rotation
//! sinusoids, transmission-error table, mesh-cycle error); the meshing-impact lines; and for a
//! flexible ring the mean ring–planet force carried round by the planets,
//! −F̄_rn (G_kn(t) − G_kn(0)) on mode k (order m, at m Ω_c).
//!
//! **LTI steady state** (`response.rs`). In the mass-normalised modes φ_k (K̄ φ = ω_k² M φ)
//! each line gives η_k = Re(φ_kᵀ F̂ e^{iωt} / (ω_k² − ω² + 2iσ_k ω)) (modal superposition), so
//! the periodic response is q₁(t) = q̄ + Σ_ω Re(Q̂(ω) e^{iωt}), Q̂(ω) = Σ_k φ_k x_k(ω), with q̄
//! the mean static state.
//!
//! **Flexible ring** (`mean_state.rs`). The planets carry their mean loads round the ring, so
//! the mean state rotates with them. In the carrier frame it is at rest: the ring-mode twins of
//! each order m turn at m Ω_c (q̇ = D ξ, q̈ = D² ξ, D the rotation generator) while the mesh
//! deflections stay constant, so (K̄ + C_lin D + M D²) ξ = f̄: the static state plus the ring
//! modes' centrifugal inertia −(mΩ_c)² and their damping on the pattern's motion through the
//! ring; the start takes ξ and its velocity D ξ. (Without twins for every excited mode the
//! quasi-static state K̄(t)⁻¹ f̄(t) is used, its velocity by central difference.) These loads
//! are not put through the frozen-gradient modes as lines at m Ω_c: there a deformation that
//! rotates with the planets would look like a load varying under a fixed planet (measured: a
//! start on that response leaves the slowest ring mode half as excited as a start at rest,
//! against 1/80 with the rotating mean state).
//!
//! **Residual, Picard steps** (`picard.rs`). The true steady state differs from q₁ by what the
//! LTI model leaves out. One Picard step of the periodic problem gives the steady response c₁
//! of the diagonal modal model to the residual forces of q₁ in the full equations; the next
//! step gives c₂ from c₁'s residual, and so on ([`PICARD_STEPS`] in all). The residual forces
//! of a response are:
//! * the parametric term −(k_j(t) − k̄_j)(δ_j(t) − δ̄_j) g_j: each stiffness line K_h (harmonic
//!   h ≤ [`TRANSIENT_STIFFNESS_HARMONICS`]) times each deflection line D̂(ω) gives lines at
//!   hω_m ± ω of amplitude −½ K_h D̂ and −½ K_h D̂* (Re(A e^{iat}) Re(B e^{ibt}) =
//!   ½ Re(AB e^{i(a+b)t}) + ½ Re(AB̄ e^{i(a−b)t}));
//! * the modal coupling of the damping left out of the diagonal modal model (non-proportional
//!   mesh and support damping and the gyroscopic terms), −Σ_{k≠m} C_mk iω x_k(ω) on mode m;
//! * only where the quasi-static rotating state is used: the inertia and damping it leaves
//!   out, φ_k F̂ (1/(ω_k² − ω² + 2iσ_k ω) − 1/ω_k²) per moving-load line (an estimate only:
//!   on the frozen-gradient modes, see above).
//!
//! **Start** (`contact.rs`). The linear response stays in contact on every mesh when
//! δ̄_j − Σ_ω |D̂_j(ω)| > 0 (D̂_j the deflection lines of q₁ including the errors) or else when
//! δ̄_j plus a sharp lower bound on the lines of q₁ and the corrections is positive (an inverse
//! FFT of the mesh-periodic lines). Then the start is q₁(0) plus the rotating mean state's
//! velocity plus, per mode, the corrections c₁, c₂, … at t = 0 while they contract
//! (|c_k| ≤ [`PICARD_CONTRACTION`] |c_{k−1}|); otherwise the static equilibrium at rest
//! ([`Dynamics::static_equilibrium`]).
//!
//! **What the start leaves** (`transient.rs`). Mode k's free vibration has amplitude
//! A_k = √(Δη_k² + ((Δη̇_k + σ_k Δη_k)/ω_k)²), (Δη_k, Δη̇_k) the start's offset from the
//! steady state at t = 0, and decays as e^{−σ_k t}. For the periodic start the offset is taken
//! as the size of the last correction it contains, or of the first one it refused if that is
//! larger (the terms after the last one taken sum to less for a series contracting by ½), for
//! the start at rest as its offset from q₁ plus the corrections taken. Its initial size in a
//! channel is A_k times the mode's weight there: ω_k² |g_j·φ_k| for the relative acceleration
//! of mesh j, |g_j·φ_k| for its deflection, the probe's radial displacement of φ_k for the rim.
//! Rigid-body modes are skipped (as for the slowest decay). Not in the estimate: contact loss
//! (the start falls back to rest then), the time variation of the ring gradients in the
//! coupling stiffness, the Picard terms beyond the last one computed. The transient length
//! lets every mode's free vibration decay to a share of the dynamic response
//! ([`transient_time`]).
//!
//! # Sources
//!
//! The lumped model and its mesh gradients: Lin & Parker, "Analytical characterization of the
//! unique properties of planetary gear free vibration", *J. Vib. Acoust.* 121 (1999). Steady
//! response to harmonic lines by modal superposition: Craig & Kurdila, *Fundamentals of
//! Structural Dynamics*, 2nd ed., Wiley, 2006, §10.4. The Picard steps are the fixed-point
//! iteration of the periodic problem about that response (each step solves the diagonal
//! modal model for the previous step's residual). Measured accuracy and cost:
//! docs/SOLVER.md, "Start and transient", and docs/PERFORMANCE.md.
//!
//! # Files
//!
//! `mean_state.rs` (mean static and rotating state), `lines.rs` (excitation lines),
//! `response.rs` (modal model, LTI steady state), `picard.rs` (corrections), `contact.rs`
//! (contact test), `transient.rs` (what the start leaves, transient length); [`start_plan`]
//! runs them in that order.

mod complex;
mod contact;
mod lines;
mod mean_state;
mod picard;
mod response;
mod transient;

#[cfg(test)]
mod tests;

use std::f64::consts::PI;

use crate::solve::dynamics::{Dynamics, SolveError};
use crate::solve::mean_modes::MeanModes;

pub use lines::TRANSIENT_STIFFNESS_HARMONICS;
pub use mean_state::{TWIN_SPLIT, add_rotation_stiffness, apply as rotate_by, rotation_generator};
pub use picard::{PICARD_CONTRACTION, PICARD_PRUNE, PICARD_STEPS};
pub use transient::{ModeTransient, transient_time};

/// The rotation generator of the flexible ring's twin modes (`mean_state.rs`), for the
/// handover of a continuation chain (`solve::handover`).
pub(in crate::solve) fn ring_rotation(d: &Dynamics) -> Option<Vec<(usize, usize, f64)>> {
    mean_state::rotation_generator(d)
}

// The tests reach the contact bound and the rotation generator through `super::*`.
#[cfg(test)]
use contact::lowest_deflection;

use lines::Lines;
use mean_state::MeanState;
use picard::Picard;
use response::{Lti, Modes};
use transient::Left;

/// The start of a run's integration and the free vibration it leaves.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StartPlan {
    /// Start displacements (m).
    pub q: Vec<f64>,
    /// Start velocities (m/s).
    pub v: Vec<f64>,
    /// `true`: the start is the LTI periodic steady state at t = 0; `false`: the static
    /// equilibrium at rest (the LTI response loses contact, so it is no start).
    pub periodic: bool,
    /// `true`: the flexible ring's mean state is the rotating steady state of the planets'
    /// mean loads with the ring modes' inertia and damping (the rotation generator of
    /// `mean_state.rs`); `false`: the quasi-static one (or a rigid ring).
    pub rotating: bool,
    /// Picard steps of the periodic problem the start contains (1 to [`PICARD_STEPS`]; 0 for a
    /// start at rest).
    pub picard_steps: usize,
    /// Per non-rigid mode, the free vibration this start leaves.
    pub modes: Vec<ModeTransient>,
    /// Reference size per channel kind: the largest free vibration of any mode that a start at
    /// the static equilibrium at rest would leave (the size of the dynamic response the
    /// transient criterion is relative to).
    pub scale: [f64; 3],
    /// `true`: `q`, `v` are a continuation chain predecessor's end state
    /// (`solve::handover`); `periodic`, `picard_steps` and `modes` then describe the start
    /// the run would have had on its own, whose transient it keeps.
    pub chained: bool,
}

/// The start of the integration and the free vibration it leaves, mode by mode (the method is
/// in the module documentation).
///
/// Inputs: the run's dynamics `d` and its modes at mean stiffness `mm` ([`MeanModes`]: the
/// mean stiffness and damping, dense n × n, gradients at t = 0, and the modes of that LTI
/// system: eigenvalues ω_k², mass-normalised shapes φ_k and modal decay rates σ_k, not
/// finite for a rigid-body mode, which is skipped).
///
/// Steps: the mean state (static, rotating for a flexible ring), the excitation lines, the
/// LTI steady state of the lines, the Picard corrections, the contact test, then per mode the
/// free vibration each possible start leaves; the start is the periodic one where the
/// response stays in contact, the static equilibrium at rest otherwise.
pub fn start_plan(d: &Dynamics, mm: &MeanModes) -> Result<StartPlan, SolveError> {
    plan_with(d, mm, false)
}

/// The periodic start of [`start_plan`] (the LTI steady state at t = 0 with the Picard
/// corrections it takes) even where that response loses contact, when the plan would start
/// at rest: the "linear steady state" start of a coexistence probe (`post::coexist`).
pub fn linear_start(d: &Dynamics, mm: &MeanModes) -> Result<StartPlan, SolveError> {
    plan_with(d, mm, true)
}

fn plan_with(d: &Dynamics, mm: &MeanModes, periodic_anyway: bool) -> Result<StartPlan, SolveError> {
    let (k_mean, c_mean) = (&mm.k_mean, &mm.c_mean);
    let (lambdas, shapes, sigma) = (&mm.lambdas, &mm.shapes, &mm.sigma);
    let mean = MeanState::new(d, k_mean)?;
    let wm = 2.0 * PI * d.f_mesh;
    let Lines {
        force,
        errors,
        ring,
        kz,
    } = Lines::new(d, &mean, wm);
    let modes = Modes::new(d.n, &mean.grads, c_mean, lambdas, shapes, sigma);
    let pic = Picard {
        wm,
        kz: &kz,
        modes: &modes,
    };
    let lti = Lti::new(d.n, &mean.grads, force, &errors, &modes);
    let series = pic.series(&lti);
    let in_contact = contact::in_contact(&series.defl, &lti.dhat, &mean.dbar, wm);
    let ring_est = transient::ring_estimate(&ring, &modes, mean.rotating);
    let left = Left::new(d, &mean, &modes, &lti, &series.corr, &ring_est);
    let rotating = mean.rotating;
    Ok(if in_contact || periodic_anyway {
        let (q, v) = periodic_state(mean, &lti, &modes, &left.taken);
        StartPlan {
            q,
            v,
            periodic: true,
            rotating,
            picard_steps: left.steps,
            modes: left.periodic,
            scale: left.scale,
            chained: false,
        }
    } else {
        StartPlan {
            q: mean.rest,
            v: vec![0.0; d.n],
            periodic: false,
            rotating,
            picard_steps: 0,
            modes: left.rest,
            scale: left.scale,
            chained: false,
        }
    })
}

/// The periodic start (q, v) at t = 0: the mean state and its velocity, plus the LTI lines,
/// plus per mode the Picard corrections it takes (`taken`, (Δη, Δη̇) per non-rigid mode).
fn periodic_state(
    mean: MeanState,
    lti: &Lti,
    modes: &Modes,
    taken: &[(f64, f64)],
) -> (Vec<f64>, Vec<f64>) {
    let n = mean.q.len();
    let mut q = mean.q;
    let mut v = mean.v;
    for (b, w) in lti.w.iter().enumerate() {
        for i in 0..n {
            q[i] += lti.qhat[b][i].0;
            v[i] -= w * lti.qhat[b][i].1;
        }
    }
    for (mi, &k) in modes.index.iter().enumerate() {
        let (de, dv) = taken[mi];
        for i in 0..n {
            q[i] += modes.shapes[k][i] * de;
            v[i] += modes.shapes[k][i] * dv;
        }
    }
    (q, v)
}
