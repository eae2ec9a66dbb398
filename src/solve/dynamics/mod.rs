//! The equations of motion of one run.
//!
//! Owns: the dynamic system M q̈ + (C + Ω_c G) q̇ + (K_b − Ω_c² K_Ω) q + Σ_j F_j g_j = f_ext
//! (Lin & Parker 1999 eq. 5 with the mesh springs taken out of K and evaluated nonlinearly),
//! its mesh force law (time-varying stiffness, errors, damping, contact loss, optional backlash
//! and meshing impact; [`mesh`]), the ring modes coupled through the moving contact points
//! ([`ring_coupling`]), the static equilibrium under the mean load, and the hot path of the
//! explicit integrator ([`time_grid`]). Everything the integrator touches per step is
//! preallocated. Built by [`crate::solve::assemble::assemble`]; its modes at mean stiffness are
//! [`crate::solve::mean_modes::MeanModes`], its start [`crate::solve::start`].

pub mod dots;
pub mod mesh;
pub mod ring_coupling;
pub mod time_grid;

use std::f64::consts::PI;

use faer::{Mat, linalg::solvers::Solve};

use crate::model::lumped::{MeshKind, add_rank_one};
use crate::solve::dynamics::mesh::{MeshDyn, MeshState, contact_force};
use crate::solve::dynamics::ring_coupling::RingCoupling;
use crate::solve::inputs::{CycleTable, InputError};
use crate::solve::modal;

/// Errors of a run's solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// The integration produced a non-finite or runaway value.
    #[error(
        "integration diverged at t = {t:.6} s (sun speed {speed_rpm} rpm): {quantity} = {value}"
    )]
    StepDiverged {
        /// Time (s).
        t: f64,
        /// Sun speed (rpm).
        speed_rpm: f64,
        /// Which quantity went bad.
        quantity: String,
        /// Its value.
        value: f64,
    },
    /// The static equilibrium could not be solved (singular stiffness).
    #[error(
        "no static equilibrium: the stiffness matrix is singular ({0}); hold the output \
         (supports.carrier_torsional_n_per_m > 0) or the input"
    )]
    Singular(Singularity),
    /// Modal analysis failed.
    #[error("modal analysis failed: {0}")]
    Modal(#[from] modal::ModalError),
    /// The system does not give what the equations are built from.
    #[error(transparent)]
    Input(#[from] InputError),
    /// Neither the sun nor the carrier is held torsionally.
    #[error(
        "the sun and the carrier are both torsionally free: hold the output with \
         supports.carrier_torsional_n_per_m > 0"
    )]
    TorsionallyFree,
    /// The sun speed gives no mesh frequency.
    #[error(
        "sun speed {speed_rpm} rpm gives no mesh frequency: time integration needs a sun speed > 0"
    )]
    NoMeshFrequency {
        /// Sun speed (rpm).
        speed_rpm: f64,
    },
    /// The time grid needs more steps than [`crate::solve::integrate::MAX_STEPS`].
    #[error(
        "at {speed_rpm} rpm the run needs {total:.3e} time steps (limit {limit}): \
         {steps_per_mesh} steps per mesh cycle over {cycles} mesh cycles; raise the speed or \
         shorten the steady window"
    )]
    TooManySteps {
        /// Sun speed (rpm).
        speed_rpm: f64,
        /// Steps the run would need.
        total: f64,
        /// The limit.
        limit: usize,
        /// Steps per mesh cycle.
        steps_per_mesh: usize,
        /// Mesh cycles (transient + steady).
        cycles: f64,
    },
    /// The Newmark contact iteration did not converge.
    #[error("contact iteration did not converge at t = {t:.6} s (sun speed {speed_rpm} rpm)")]
    NoConvergence {
        /// Time (s).
        t: f64,
        /// Sun speed (rpm).
        speed_rpm: f64,
    },
}

/// How a dense solve found its matrix singular.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Singularity {
    /// The LU factors produced non-finite values.
    #[error("LU produced non-finite values")]
    NonFinite,
    /// The solution does not satisfy a row (a singular matrix gives garbage, not an error).
    #[error("residual {residual:.3e} in row {row}")]
    Residual {
        /// The row.
        row: usize,
        /// Its residual.
        residual: f64,
    },
}
/// The assembled dynamic system of one run: physics read through accessors, the hot-path
/// layout of the linear part private to the solver ([`crate::solve::assemble::assemble`]
/// builds it, so the two forms cannot disagree).
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// DOF count.
    pub(in crate::solve) n: usize,
    /// Inverse of the diagonal mass.
    pub(in crate::solve) mass_inv: Vec<f64>,
    /// Diagonal mass.
    pub(in crate::solve) mass: Vec<f64>,
    /// Linear stiffness (supports, centripetal), dense row-major.
    pub(in crate::solve) k_lin: Vec<f64>,
    /// Linear damping (supports, gyroscopic), dense row-major.
    pub(in crate::solve) c_lin: Vec<f64>,
    /// Constant external force (input torque at the sun, pin-error and carrier offsets).
    pub(in crate::solve) f_ext: Vec<f64>,
    /// Meshes.
    pub(in crate::solve) meshes: Vec<MeshDyn>,
    /// Mesh-cycle tables (shared between meshes of one kind).
    pub(in crate::solve) cycles: Vec<CycleTable>,
    /// Mesh frequency (Hz).
    pub(in crate::solve) f_mesh: f64,
    /// Backlash (m), if back-side contact is modelled.
    pub(in crate::solve) backlash: Option<f64>,
    /// Sun speed (rpm), for error messages.
    pub(in crate::solve) speed_rpm: f64,
    /// Ring modes and their coupling (`None` for a rigid ring).
    pub(in crate::solve) ring: Option<RingCoupling>,
    /// The linear part for the hot path: its diagonal, stiffness …
    pub(in crate::solve) lin_diag_k: Vec<f64>,
    /// … and damping (separate, so that the diagonal pass is packed) …
    pub(in crate::solve) lin_diag_c: Vec<f64>,
    /// … and its off-diagonal entries in compressed rows: `(row, first, end)` for each row
    /// with entries, spanning `lin_off[first..end]`.
    pub(in crate::solve) lin_rows: Vec<(usize, usize, usize)>,
    /// Off-diagonal entries of the linear part (column, stiffness, damping).
    pub(in crate::solve) lin_off: Vec<(usize, f64, f64)>,
}

impl Dynamics {
    /// DOF count: the lumped model's, then one per ring mode.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Diagonal mass (kg, or kg for u = rθ; the ring modes' modal masses last).
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// Linear stiffness (supports, centripetal softening, ring modes; N/m), dense row-major.
    pub fn k_lin(&self) -> &[f64] {
        &self.k_lin
    }

    /// Linear damping (supports, gyroscopic coupling, ring modes; N s/m), dense row-major.
    pub fn c_lin(&self) -> &[f64] {
        &self.c_lin
    }

    /// Constant external force (N): input torque at the sun, pin-error and carrier offsets.
    pub fn f_ext(&self) -> &[f64] {
        &self.f_ext
    }

    /// The meshes: sun–planet meshes, then ring–planet meshes.
    pub fn meshes(&self) -> &[MeshDyn] {
        &self.meshes
    }

    /// Mesh-cycle tables (sun–planet, ring–planet), indexed by [`MeshDyn::cycle`].
    pub fn cycles(&self) -> &[CycleTable] {
        &self.cycles
    }

    /// Mesh frequency (Hz).
    pub fn f_mesh(&self) -> f64 {
        self.f_mesh
    }

    /// Backlash (m), if back-side contact is modelled.
    pub fn backlash(&self) -> Option<f64> {
        self.backlash
    }

    /// Sun speed (rpm).
    pub fn speed_rpm(&self) -> f64 {
        self.speed_rpm
    }

    /// Ring modes and their coupling (`None` for a rigid ring).
    pub fn ring(&self) -> Option<&RingCoupling> {
        self.ring.as_ref()
    }

    /// Evaluate mesh `j` at time `t` for state (q, v).
    #[inline]
    pub fn mesh_state(&self, j: usize, t: f64, q: &[f64], v: &[f64]) -> MeshState {
        let m = &self.meshes[j];
        let mut delta = 0.0;
        let mut delta_dot = 0.0;
        for &(i, g) in &m.g {
            delta += g * q[i];
            delta_dot += g * v[i];
        }
        if let (Some(r), MeshKind::RingPlanet) = (&self.ring, m.kind) {
            for k in 0..r.modes.len() {
                let (g, dg) = r.gradient(k, m.planet, t);
                let i = r.first + k;
                delta += g * q[i];
                delta_dot += g * v[i] + dg * q[i];
            }
        }
        self.mesh_law(j, t, delta, delta_dot)
    }

    /// The mesh law of mesh `j` at time `t` for its elastic deflection `g_dot_q` = g_jᵀ q
    /// (m) and rate `g_dot_v` (m/s): stiffness, errors and their rates added, contact force,
    /// meshing impact ([`Dynamics::mesh_state`] with the gradient products given).
    #[inline]
    pub fn mesh_law(&self, j: usize, t: f64, g_dot_q: f64, g_dot_v: f64) -> MeshState {
        let m = &self.meshes[j];
        let tau = self.f_mesh * t - m.lag;
        let (k, e_te, de_te) = self.cycles[m.cycle].eval(tau);
        let mut e = e_te;
        let mut e_dot = de_te * self.f_mesh;
        for s in &m.sinusoids {
            let (sn, cs) = (s.w * t + s.phi).sin_cos();
            e += s.a * sn;
            e_dot += s.a * s.w * cs;
        }
        if !m.mesh_error.amplitude.is_empty() {
            let (me, dme) = m.mesh_error.eval(tau);
            e += me;
            e_dot += dme * self.f_mesh;
        }
        let delta = e + g_dot_q;
        let delta_dot = e_dot + g_dot_v;
        let (force, lost) = contact_force(k, m.c, delta, delta_dot, self.backlash);
        let mut impact = 0.0;
        if !m.impact.is_empty() && !lost {
            impact = m.impact_mean;
            for (h, &(a, b)) in m.impact.iter().enumerate() {
                let (s, c) = (2.0 * PI * (h + 1) as f64 * tau).sin_cos();
                impact += a * c + b * s;
            }
        }
        MeshState {
            delta,
            delta_dot,
            k,
            force,
            impact,
            lost,
        }
    }

    /// The linear part of the forces, f_ext − K_lin q − C_lin v, into `a`: the diagonal in one
    /// pass, then the off-diagonal entries by compressed rows (two partial sums per row).
    #[inline]
    fn linear_part(&self, q: &[f64], v: &[f64], a: &mut [f64]) {
        let n = self.n;
        let (q, v, a) = (&q[..n], &v[..n], &mut a[..n]);
        let (f, k, c) = (
            &self.f_ext[..n],
            &self.lin_diag_k[..n],
            &self.lin_diag_c[..n],
        );
        for i in 0..n {
            a[i] = f[i] - k[i] * q[i] - c[i] * v[i];
        }
        for &(i, first, end) in &self.lin_rows {
            let (mut sk, mut sc) = (0.0, 0.0);
            for &(j, k, c) in &self.lin_off[first..end] {
                sk += k * q[j];
                sc += c * v[j];
            }
            a[i] -= sk + sc;
        }
    }

    /// Accelerations a = M⁻¹ (f_ext − K q − C v − Σ F_j g_j) at (t, q, v); mesh states into
    /// `states`.
    #[inline]
    pub fn accel(&self, t: f64, q: &[f64], v: &[f64], a: &mut [f64], states: &mut [MeshState]) {
        let n = self.n;
        self.linear_part(q, v, a);
        for j in 0..self.meshes.len() {
            let st = self.mesh_state(j, t, q, v);
            let f = st.force + st.impact;
            let mesh = &self.meshes[j];
            for &(i, g) in &mesh.g {
                a[i] -= f * g;
            }
            if let (Some(r), MeshKind::RingPlanet) = (&self.ring, mesh.kind) {
                for k in 0..r.modes.len() {
                    a[r.first + k] -= f * r.gradient(k, mesh.planet, t).0;
                }
            }
            states[j] = st;
        }
        for i in 0..n {
            a[i] *= self.mass_inv[i];
        }
    }

    /// The full deflection gradient of mesh `j` at time `t` (rigid-body part and ring modes).
    pub fn mesh_gradient(&self, j: usize, t: f64) -> Vec<(usize, f64)> {
        let m = &self.meshes[j];
        let mut g: Vec<(usize, f64)> = m.g.to_vec();
        if let (Some(r), MeshKind::RingPlanet) = (&self.ring, m.kind) {
            for k in 0..r.modes.len() {
                g.push((r.first + k, r.gradient(k, m.planet, t).0));
            }
        }
        g
    }

    /// Stiffness and damping matrices at the mean mesh stiffness with the mesh gradients at
    /// time `t` (the moving contact points make the coupled matrices time dependent).
    pub fn mean_matrices(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let mut k = self.k_lin.clone();
        let mut c = self.c_lin.clone();
        for (j, m) in self.meshes.iter().enumerate() {
            let g = self.mesh_gradient(j, t);
            add_rank_one(&mut k, n, self.cycles[m.cycle].mean(), &g);
            add_rank_one(&mut c, n, m.c, &g);
        }
        (k, c)
    }

    /// Static equilibrium at t = 0 with every mesh in contact at its t = 0 stiffness:
    /// (K_lin + Σ k_j g_j g_jᵀ) q₀ = f_ext − Σ k_j e_j(0) g_j.
    pub fn static_equilibrium(&self) -> Result<Vec<f64>, SolveError> {
        let n = self.n;
        let mut k = self.k_lin.clone();
        let mut f = self.f_ext.clone();
        let zero = vec![0.0; n];
        for j in 0..self.meshes.len() {
            let st = self.mesh_state(j, 0.0, &zero, &zero);
            let g = self.mesh_gradient(j, 0.0);
            add_rank_one(&mut k, n, st.k, &g);
            for &(i, gi) in &g {
                f[i] -= st.k * st.delta * gi;
            }
        }
        solve_dense(&k, &f, n)
    }
}

/// Solve a dense system with faer's partial-pivoting LU (sequential).
pub fn solve_dense(a: &[f64], b: &[f64], n: usize) -> Result<Vec<f64>, SolveError> {
    let m = Mat::<f64>::from_fn(n, n, |i, j| a[i * n + j]);
    let lu = m.partial_piv_lu();
    let rhs = Mat::<f64>::from_fn(n, 1, |i, _| b[i]);
    let x = lu.solve(&rhs);
    let out: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
    if out.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::Singular(Singularity::NonFinite));
    }
    // Residual check: a singular K gives garbage rather than an error.
    let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()))
        * out.iter().fold(0.0f64, |s, v| s.max(v.abs()))
        + b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for i in 0..n {
        let r: f64 = (0..n).map(|j| a[i * n + j] * out[j]).sum::<f64>() - b[i];
        if r.abs() > 1e-6 * scale.max(f64::MIN_POSITIVE) {
            return Err(SolveError::Singular(Singularity::Residual {
                row: i,
                residual: r,
            }));
        }
    }
    Ok(out)
}
