//! Time integration of a run to steady state.
//!
//! Owns: the step-size and window plan (integer steps per mesh cycle, z_r mesh cycles per
//! carrier revolution, so the steady window is an integer number of carrier revolutions with
//! an integer number of samples), the transient criterion (the slowest damped mode decays by
//! `transient_decay`: t_tr = ln(1/decay) / min_k ζ_k ω_k), and the two schemes measured in
//! `docs/SOLVER.md`:
//!
//! * `rk4`: classical fourth-order Runge–Kutta on (q, v), fixed step (explicit; stable for
//!   ω_max Δt < 2.78, the step keeps ≥ `steps_per_mode_period` steps per period of the highest
//!   mode);
//! * `newmark`: Newmark average acceleration (β = 1/4, γ = 1/2; Newmark 1959), unconditionally
//!   stable for the linear part, with Newton iterations on the piecewise-linear contact law.
//!
//! Starts where `solve::start::start_plan` put the run: on the linear periodic steady state
//! at t = 0, or at the static equilibrium at rest where that state loses contact.

use faer::{Mat, linalg::solvers::Solve};

use crate::model::excitation::SolverSettings;
use crate::model::lumped::MeshKind;
use crate::model::raw::Scheme;
use crate::solve::dynamics::dots::dot;
use crate::solve::dynamics::mesh::MeshState;
use crate::solve::dynamics::time_grid::{TimeGrid, TimeTerms};
use crate::solve::dynamics::{Dynamics, SolveError};
use crate::solve::mean_modes::MeanModes;
use crate::solve::start::{StartPlan, transient_time};

/// The time grid of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Time step (s).
    pub dt: f64,
    /// Steps per mesh cycle.
    pub steps_per_mesh: usize,
    /// Steps discarded as transient (an integer number of mesh cycles).
    pub transient_steps: usize,
    /// Steps recorded (an integer number of carrier revolutions).
    pub steady_steps: usize,
    /// Carrier revolutions recorded.
    pub revolutions: usize,
}

/// Upper bound on the transient, in carrier revolutions (a nearly undamped mode would
/// otherwise ask for an unbounded transient; the cap is reported in the metrics).
pub const MAX_TRANSIENT_REVOLUTIONS: f64 = 20.0;

/// Largest number of time steps one run may take (a guard against, e.g., a sun speed of
/// 0.001 rpm whose carrier revolution would take days to integrate).
pub const MAX_STEPS: usize = 50_000_000;

/// Plan the time grid of a run with `z_r` ring teeth (mesh cycles per carrier revolution):
/// the step from the highest mode of `modes`, the transient from the free vibration `start`
/// leaves (or, for a start without that estimate, from the slowest decay of `modes`).
pub fn plan(
    d: &Dynamics,
    modes: &MeanModes,
    start: &StartPlan,
    s: &SolverSettings,
    z_r: u32,
) -> Result<Plan, SolveError> {
    if d.f_mesh.is_nan() || d.f_mesh <= 0.0 {
        return Err(SolveError::NoMeshFrequency {
            speed_rpm: d.speed_rpm,
        });
    }
    let t_mesh = 1.0 / d.f_mesh;
    let f_max = modes.max_hz();
    let by_modes = (t_mesh * f_max * s.steps_per_mode_period as f64).ceil() as usize;
    let spm = s.steps_per_mesh_cycle.max(by_modes);
    let dt = t_mesh / spm as f64;
    let t_rev = t_mesh * f64::from(z_r);
    let t_tr = if !start.modes.is_empty() {
        transient_time(&start.modes, start.scale, s.transient_decay)
    } else if modes.slowest_decay.is_finite() && modes.slowest_decay > 0.0 {
        (1.0 / s.transient_decay).ln() / modes.slowest_decay
    } else {
        0.0
    }
    .min(MAX_TRANSIENT_REVOLUTIONS * t_rev);
    let transient_cycles = (t_tr / t_mesh).ceil();
    let steady_cycles = (s.steady_revolutions as f64) * f64::from(z_r);
    let total = (transient_cycles + steady_cycles) * spm as f64;
    if total > MAX_STEPS as f64 {
        return Err(SolveError::TooManySteps {
            speed_rpm: d.speed_rpm,
            total,
            limit: MAX_STEPS,
            steps_per_mesh: spm,
            cycles: transient_cycles + steady_cycles,
        });
    }
    Ok(Plan {
        dt,
        steps_per_mesh: spm,
        transient_steps: transient_cycles as usize * spm,
        steady_steps: s.steady_revolutions * z_r as usize * spm,
        revolutions: s.steady_revolutions,
    })
}

/// What the integration records over the steady window, one sample per step, meshes in the
/// order of [`Dynamics::meshes`] (sun meshes, then ring meshes).
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Sample spacing (s).
    pub dt: f64,
    /// Time of the first sample (s).
    pub t0: f64,
    /// Number of samples.
    pub samples: usize,
    /// Number of meshes.
    pub meshes: usize,
    /// Mesh kinds, per mesh.
    pub kinds: Vec<MeshKind>,
    /// Planet of each mesh.
    pub planets: Vec<usize>,
    /// Deflection along the line of action (m), `samples × meshes` row-major.
    pub delta: Vec<f64>,
    /// Mesh contact force (N).
    pub force: Vec<f64>,
    /// Relative acceleration of the two bodies along the line of action g·q̈ (m/s²).
    pub rel_acc: Vec<f64>,
    /// Radial rim displacement at the fixed probe angle (m), one per sample (empty for a
    /// rigid ring): ring modes plus the ring body's translation.
    pub rim: Vec<f64>,
    /// Ring modal coordinates, `samples × modes` row-major (empty for a rigid ring).
    pub modal: Vec<f64>,
    /// Number of ring modes.
    pub modes: usize,
    /// Total steps taken (transient + steady).
    pub steps: usize,
    /// Contact iterations (Newmark) in all; equals the steps for RK4.
    pub iterations: usize,
    /// Displacements at the end, t = steps · dt (m).
    pub end_q: Vec<f64>,
    /// Velocities at the end (m/s).
    pub end_v: Vec<f64>,
}

impl Response {
    /// Column `j` (one mesh) of a `samples × meshes` array.
    pub fn column(&self, data: &[f64], j: usize) -> Vec<f64> {
        (0..self.samples)
            .map(|i| data[i * self.meshes + j])
            .collect()
    }
}

struct Recorder {
    r: Response,
    /// Radial rim displacement of each ring mode per unit modal coordinate at the probe.
    probe: Vec<f64>,
}

impl Recorder {
    fn new(d: &Dynamics, p: &Plan) -> Self {
        let m = d.meshes.len();
        let n = p.steady_steps;
        Self {
            r: Response {
                dt: p.dt,
                t0: p.transient_steps as f64 * p.dt,
                samples: n,
                meshes: m,
                kinds: d.meshes.iter().map(|x| x.kind).collect(),
                planets: d.meshes.iter().map(|x| x.planet).collect(),
                delta: vec![0.0; n * m],
                force: vec![0.0; n * m],
                rel_acc: vec![0.0; n * m],
                rim: if d.ring.is_some() {
                    vec![0.0; n]
                } else {
                    Vec::new()
                },
                modal: vec![0.0; n * d.ring.as_ref().map_or(0, |r| r.modes.len())],
                modes: d.ring.as_ref().map_or(0, |r| r.modes.len()),
                steps: 0,
                iterations: 0,
                end_q: Vec::new(),
                end_v: Vec::new(),
            },
            probe: d.ring.as_ref().map_or(Vec::new(), |r| {
                (0..r.modes.len()).map(|k| r.probe(k)).collect()
            }),
        }
    }

    #[inline]
    fn record(
        &mut self,
        d: &Dynamics,
        i: usize,
        tt: &TimeTerms,
        q: &[f64],
        a: &[f64],
        states: &[MeshState],
    ) {
        let t = tt.t;
        let m = self.r.meshes;
        if let Some(r) = &d.ring {
            // Ring body translation (carrier frame) seen radially at the fixed probe angle.
            let phi = r.measure_angle - r.omega_c * t;
            let mut w = q[crate::model::lumped::Dofs::RING] * phi.cos()
                + q[crate::model::lumped::Dofs::RING + 1] * phi.sin();
            let nm = r.modes.len();
            let qm = &q[r.first..r.first + nm];
            w += dot(&self.probe, qm);
            self.r.modal[i * nm..(i + 1) * nm].copy_from_slice(qm);
            self.r.rim[i] = w;
        }
        for j in 0..m {
            let mut ra = 0.0;
            for (&b, g) in d.meshes[j].bodies.iter().zip(&d.meshes[j].gb) {
                let a = &a[b..b + 3];
                for l in 0..3 {
                    ra += g[l] * a[l];
                }
            }
            if let (Some(r), MeshKind::RingPlanet) = (&d.ring, d.meshes[j].kind) {
                let nm = r.modes.len();
                let p = d.meshes[j].planet;
                ra += dot(&tt.ring_g[p * nm..(p + 1) * nm], &a[r.first..r.first + nm]);
            }
            self.r.delta[i * m + j] = states[j].delta;
            self.r.force[i * m + j] = states[j].force;
            self.r.rel_acc[i * m + j] = ra;
        }
    }
}

fn check(d: &Dynamics, t: f64, q: &[f64]) -> Result<(), SolveError> {
    for (i, &v) in q.iter().enumerate() {
        if !v.is_finite() || v.abs() > 1.0 {
            return Err(SolveError::StepDiverged {
                t,
                speed_rpm: d.speed_rpm,
                quantity: format!(
                    "displacement of {} (q[{i}], m)",
                    crate::model::lumped::Dofs {
                        planets: (d.n / 3).saturating_sub(3)
                    }
                    .label(i)
                ),
                value: v,
            });
        }
    }
    Ok(())
}

/// The start state (q, v): the one of `start` ([`crate::solve::start::start_plan`]), or the
/// static equilibrium at rest for an empty plan ([`StartPlan::default`]).
fn start_state(d: &Dynamics, start: &StartPlan) -> Result<(Vec<f64>, Vec<f64>), SolveError> {
    if start.q.len() == d.n {
        Ok((start.q.clone(), start.v.clone()))
    } else {
        Ok((d.static_equilibrium()?, vec![0.0; d.n]))
    }
}

/// Integrate `d` from `start` over `p` with `scheme`.
pub fn integrate(
    d: &Dynamics,
    start: &StartPlan,
    p: &Plan,
    scheme: Scheme,
) -> Result<Response, SolveError> {
    let (q, v) = start_state(d, start)?;
    match scheme {
        Scheme::Rk4 => rk4(d, p, q, v),
        Scheme::Newmark => newmark(d, p, q, v),
    }
}

/// Classical RK4 (Kutta 1901) on (q, v) as a stepper with its workspace: stages at t,
/// t + h/2 (twice) and t + h. The time-only terms are evaluated once per distinct stage time
/// ([`TimeTerms`]); the last stage's terms are the next step's first. Everything is allocated
/// in [`Rk4::new`]: a step allocates nothing (checked with a counting allocator in
/// `benches/solver.rs`).
#[derive(Debug, Clone)]
pub struct Rk4 {
    /// Step size (s).
    pub h: f64,
    /// Steps taken.
    pub step: usize,
    /// Displacements (m).
    pub q: Vec<f64>,
    /// Velocities (m/s).
    pub v: Vec<f64>,
    /// Accelerations at the start of the current step (valid after [`Rk4::start`]).
    pub a: Vec<f64>,
    /// Mesh states at the start of the current step (valid after [`Rk4::start`]).
    pub states: Vec<MeshState>,
    /// Time-only terms at the start of the current step.
    pub t_start: TimeTerms,
    t_mid: TimeTerms,
    t_end: TimeTerms,
    grid: TimeGrid,
    a2: Vec<f64>,
    a3: Vec<f64>,
    a4: Vec<f64>,
    qt: Vec<f64>,
    vt: Vec<f64>,
    v2: Vec<f64>,
    v3: Vec<f64>,
    scratch: Vec<MeshState>,
}

impl Rk4 {
    /// A stepper of step `h` at t = 0 from (q, v).
    pub fn new(d: &Dynamics, h: f64, q: Vec<f64>, v: Vec<f64>) -> Self {
        let n = d.n;
        let m = d.meshes.len();
        Self {
            h,
            step: 0,
            q,
            v,
            a: vec![0.0; n],
            states: vec![MeshState::default(); m],
            t_start: d.time_terms(),
            t_mid: d.time_terms(),
            t_end: d.time_terms(),
            grid: d.time_grid(h),
            a2: vec![0.0; n],
            a3: vec![0.0; n],
            a4: vec![0.0; n],
            qt: vec![0.0; n],
            vt: vec![0.0; n],
            v2: vec![0.0; n],
            v3: vec![0.0; n],
            scratch: vec![MeshState::default(); m],
        }
    }

    /// First stage of the current step: accelerations and mesh states at t = step h into
    /// `a`, `states` (what the recorder samples).
    #[inline]
    pub fn start(&mut self, d: &Dynamics) {
        d.accel_with(
            &self.t_start,
            &self.q,
            &self.v,
            &mut self.a,
            &mut self.states,
        );
    }

    /// The remaining three stages and the update to t + h (call [`Rk4::start`] first).
    #[inline]
    pub fn finish(&mut self, d: &Dynamics) {
        let n = d.n;
        let h = self.h;
        // Every vector resliced to n, so the loops below carry no bounds checks.
        let (q, v, a1) = (&mut self.q[..n], &mut self.v[..n], &self.a[..n]);
        let (qt, vt) = (&mut self.qt[..n], &mut self.vt[..n]);
        let (v2, v3) = (&mut self.v2[..n], &mut self.v3[..n]);
        let (a2, a3, a4) = (&mut self.a2[..n], &mut self.a3[..n], &mut self.a4[..n]);
        for i in 0..n {
            qt[i] = q[i] + 0.5 * h * v[i];
            vt[i] = v[i] + 0.5 * h * a1[i];
        }
        v2.copy_from_slice(vt);
        d.eval_time_grid(&mut self.grid, 2 * self.step + 1, &mut self.t_mid);
        d.accel_with(&self.t_mid, qt, vt, a2, &mut self.scratch);
        for i in 0..n {
            qt[i] = q[i] + 0.5 * h * v2[i];
            vt[i] = v[i] + 0.5 * h * a2[i];
        }
        v3.copy_from_slice(vt);
        d.accel_with(&self.t_mid, qt, vt, a3, &mut self.scratch);
        for i in 0..n {
            qt[i] = q[i] + h * v3[i];
            vt[i] = v[i] + h * a3[i];
        }
        d.eval_time_grid(&mut self.grid, 2 * self.step + 2, &mut self.t_end);
        d.accel_with(&self.t_end, qt, vt, a4, &mut self.scratch);
        for i in 0..n {
            q[i] += h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + vt[i]);
            v[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
        std::mem::swap(&mut self.t_start, &mut self.t_end);
        self.step += 1;
    }

    /// One whole step.
    #[inline]
    pub fn step(&mut self, d: &Dynamics) {
        self.start(d);
        self.finish(d);
    }
}

fn rk4(d: &Dynamics, p: &Plan, q: Vec<f64>, v: Vec<f64>) -> Result<Response, SolveError> {
    let mut s = Rk4::new(d, p.dt, q, v);
    let mut rec = Recorder::new(d, p);
    let h = p.dt;
    let transient = p.transient_steps;
    let mut step = 0;
    while step < transient + p.steady_steps {
        s.start(d);
        if step >= transient {
            rec.record(d, step - transient, &s.t_start, &s.q, &s.a, &s.states);
        }
        s.finish(d);
        if step % 64 == 63 {
            check(d, (step + 1) as f64 * h, &s.q)?;
        }
        step += 1;
    }
    check(d, step as f64 * h, &s.q)?;
    rec.r.t0 = transient as f64 * h;
    rec.r.steps = step;
    rec.r.iterations = step;
    rec.r.end_q = s.q;
    rec.r.end_v = s.v;
    Ok(rec.r)
}

/// Newmark's β of the average-acceleration rule.
const NEWMARK_BETA: f64 = 0.25;
/// Newmark's γ of the average-acceleration rule.
const NEWMARK_GAMMA: f64 = 0.5;
/// Newton iterations a Newmark step may take before it fails to converge.
const NEWMARK_MAX_ITER: usize = 30;

/// Trial state and Newton workspace of a Newmark step, allocated once before the time-step
/// loop.
struct NewmarkWork {
    /// Step size (s).
    h: f64,
    /// 1 / (β h²) (1/s²): ∂a/∂q of the trial accelerations.
    c0: f64,
    /// γ / (β h) (1/s): ∂v/∂q of the trial velocities.
    c1: f64,
    /// Trial displacements at t + h (m).
    qn: Vec<f64>,
    /// Trial velocities at t + h (m/s).
    vn: Vec<f64>,
    /// Trial accelerations at t + h (m/s²).
    an: Vec<f64>,
    /// Tangent ∂R/∂q of the residual, `n × n` row-major (N/m).
    jac: Vec<f64>,
    /// Residual R (N).
    res: Vec<f64>,
    /// Newton iterations in all.
    iterations: usize,
}

impl NewmarkWork {
    /// The workspace of `n` degrees of freedom for steps of `h` (s).
    fn new(n: usize, h: f64) -> Self {
        Self {
            h,
            c0: 1.0 / (NEWMARK_BETA * h * h),
            c1: NEWMARK_GAMMA / (NEWMARK_BETA * h),
            qn: vec![0.0; n],
            vn: vec![0.0; n],
            an: vec![0.0; n],
            jac: vec![0.0; n * n],
            res: vec![0.0; n],
            iterations: 0,
        }
    }

    /// Trial accelerations `an` (m/s²) and velocities `vn` (m/s) from the trial displacements
    /// `qn` (m) and the step's start (q m, v m/s, a m/s²).
    #[inline]
    fn trial_rates(&mut self, q: &[f64], v: &[f64], a: &[f64]) {
        let (h, c0) = (self.h, self.c0);
        let (qn, vn, an) = (&self.qn, &mut self.vn, &mut self.an);
        for i in 0..q.len() {
            an[i] = c0 * (qn[i] - q[i] - h * v[i]) - (0.5 / NEWMARK_BETA - 1.0) * a[i];
            vn[i] = v[i] + h * ((1.0 - NEWMARK_GAMMA) * a[i] + NEWMARK_GAMMA * an[i]);
        }
    }

    /// Residual `res` (N) and tangent `jac` (N/m) at the trial state at `t1` (s); the trial
    /// mesh states into `states`.
    #[inline]
    fn residual(&mut self, d: &Dynamics, t1: f64, states: &mut [MeshState]) {
        let (n, c0, c1) = (d.n, self.c0, self.c1);
        let (qn, vn, an) = (&self.qn, &self.vn, &self.an);
        let (jac, res) = (&mut self.jac, &mut self.res);
        // Residual R = M a + C v + K q + Σ F g − f.
        for i in 0..n {
            let mut s = d.mass[i] * an[i] - d.f_ext[i];
            for j in 0..n {
                s += d.k_lin[i * n + j] * qn[j] + d.c_lin[i * n + j] * vn[j];
            }
            res[i] = s;
        }
        for i in 0..n * n {
            jac[i] = d.k_lin[i] + c1 * d.c_lin[i];
        }
        for i in 0..n {
            jac[i * n + i] += c0 * d.mass[i];
        }
        for j in 0..d.meshes.len() {
            let st = d.mesh_state(j, t1, qn, vn);
            states[j] = st;
            let mesh = &d.meshes[j];
            let f = st.force + st.impact;
            let g = d.mesh_gradient(j, t1);
            for &(i, gi) in &g {
                res[i] += f * gi;
            }
            let active = st.force != 0.0;
            if active {
                let kt = st.k + c1 * mesh.c;
                crate::model::lumped::add_rank_one(jac, n, kt, &g);
            }
        }
    }

    /// One Newton correction: solves `jac` dx = −`res` and adds dx to `qn`; returns the
    /// largest |dx| and the largest |qn| (m).
    #[inline]
    fn correct(&mut self) -> (f64, f64) {
        let n = self.qn.len();
        let (jac, res, qn) = (&self.jac, &self.res, &mut self.qn);
        let jm = Mat::<f64>::from_fn(n, n, |i, j| jac[i * n + j]);
        let rhs = Mat::<f64>::from_fn(n, 1, |i, _| -res[i]);
        let dx = jm.partial_piv_lu().solve(&rhs);
        let mut norm = 0.0f64;
        let mut scale = 0.0f64;
        for i in 0..n {
            qn[i] += dx[(i, 0)];
            norm = norm.max(dx[(i, 0)].abs());
            scale = scale.max(qn[i].abs());
        }
        (norm, scale)
    }

    /// Newton iterations on the contact law from the step's start (q m, v m/s, a m/s²) to
    /// `t1` (s): the converged displacements into `qn` (m), or [`SolveError::NoConvergence`].
    fn iterate(
        &mut self,
        d: &Dynamics,
        t1: f64,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        states: &mut [MeshState],
    ) -> Result<(), SolveError> {
        self.qn.copy_from_slice(q);
        for _ in 0..NEWMARK_MAX_ITER {
            self.iterations += 1;
            self.trial_rates(q, v, a);
            self.residual(d, t1, states);
            let (norm, scale) = self.correct();
            if !norm.is_finite() {
                break;
            }
            if norm <= 1e-12 * scale.max(1e-9) {
                return Ok(());
            }
        }
        Err(SolveError::NoConvergence {
            t: t1,
            speed_rpm: d.speed_rpm,
        })
    }

    /// Take the converged trial state as the state at `t1` (s): q (m), v (m/s), a (m/s²) and
    /// the mesh states.
    fn accept(
        &mut self,
        d: &Dynamics,
        t1: f64,
        q: &mut [f64],
        v: &mut [f64],
        a: &mut [f64],
        states: &mut [MeshState],
    ) {
        self.trial_rates(q, v, a);
        q.copy_from_slice(&self.qn);
        v.copy_from_slice(&self.vn);
        a.copy_from_slice(&self.an);
        for j in 0..d.meshes.len() {
            states[j] = d.mesh_state(j, t1, q, v);
        }
    }
}

/// Newmark average acceleration with Newton iterations on the contact law.
fn newmark(
    d: &Dynamics,
    p: &Plan,
    mut q: Vec<f64>,
    mut v: Vec<f64>,
) -> Result<Response, SolveError> {
    let n = d.n;
    let m = d.meshes.len();
    let h = p.dt;
    let mut a = vec![0.0; n];
    let mut states = vec![MeshState::default(); m];
    d.accel(0.0, &q, &v, &mut a, &mut states);
    let mut rec = Recorder::new(d, p);
    let mut tt = d.time_terms();
    let transient = p.transient_steps;
    let mut w = NewmarkWork::new(n, h);
    let mut step = 0;
    while step < transient + p.steady_steps {
        let t = step as f64 * h;
        if step >= transient {
            d.eval_time(t, &mut tt);
            rec.record(d, step - transient, &tt, &q, &a, &states);
        }
        let t1 = t + h;
        w.iterate(d, t1, &q, &v, &a, &mut states)?;
        w.accept(d, t1, &mut q, &mut v, &mut a, &mut states);
        if step % 64 == 63 {
            check(d, t1, &q)?;
        }
        step += 1;
    }
    check(d, step as f64 * h, &q)?;
    rec.r.t0 = transient as f64 * h;
    rec.r.steps = step;
    rec.r.iterations = w.iterations;
    rec.r.end_q = q;
    rec.r.end_v = v;
    Ok(rec.r)
}
