//! Harmonic balance of the full nonlinear mesh law: the periodic steady state of a run's
//! equations at one speed, with the meshes free to lose contact.
//!
//! Owns: [`periodic_orbit`], the mesh-periodic solution of
//!
//!   M q̈ + C_lin q̇ + K_lin q + Σ_j g_j (F_j(δ_j, δ̇_j, τ_j) + I_j(τ_j)) = f_ext,
//!   δ_j = g_jᵀ q + e_j(τ_j),  τ_j = f_mesh t − γ_j,
//!
//! (the equations of [`crate::solve::dynamics`]: F_j the contact law, zero out of contact,
//! I_j the meshing impact) as a truncated Fourier series in the mesh frequency ω = 2π f_mesh,
//! q(t) = a_0 + Σ_{l=1}^{H} (a_l cos lωt + b_l sin lωt). The linear part is balanced exactly
//! per harmonic; the mesh forces by the alternating frequency–time scheme (Cameron & Griffin,
//! "An alternating frequency/time domain method for calculating the steady-state response of
//! nonlinear dynamic systems", Journal of Applied Mechanics 56, 1989): the state sampled at
//! `samples` instants of one mesh cycle, the forces evaluated there by the simulation's own
//! [`Dynamics::mesh_state`], and projected back on cos lωt, sin lωt. Newton's method on the
//! Galerkin residual, whose Jacobian is the Hill matrix of the meshes in contact:
//! ∂R_p/∂c_q = ⟨w_p ψ_p Σ_j g_j g_jᵀ (k_j ψ_q + c_j ψ̇_q) H_j⟩ over the samples, H_j = 1 where
//! mesh j carries force (the same form gives the linear time-periodic solution when no mesh
//! opens; Kahraman & Singh, "Non-linear dynamics of a spur gear pair", Journal of Sound and
//! Vibration 142, 1990, use this balance for the single pair).
//!
//! The balance needs a mesh-periodic system: a rigid ring (a flexible ring's contact points
//! move round it, so its equations repeat only after a carrier revolution) and no
//! body-rotation sinusoids. It finds a periodic solution, not its stability: where the time
//! integration settles on a quasi-periodic or chaotic orbit, or on another of coexisting
//! periodic ones, the two differ.

use std::f64::consts::PI;

use faer::{Mat, linalg::solvers::Solve};

use crate::model::lumped::MeshKind;
use crate::solve::dynamics::{Dynamics, SolveError};

/// Settings of the balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceSettings {
    /// Harmonics H of the mesh frequency kept in the series.
    pub harmonics: usize,
    /// Samples per mesh cycle of the alternating frequency–time step (≥ 4H + 2).
    pub samples: usize,
    /// Converged when the residual's largest entry is below this share of the largest static
    /// force entry |f_ext| (1).
    pub tolerance: f64,
    /// Newton iterations at the most.
    pub max_iterations: usize,
}

impl Default for BalanceSettings {
    /// 12 harmonics and 512 samples (with contact loss over a third of the cycle the
    /// integration's RMS accelerations are met to 0.2 %, the test below), residual 1e-9 of the
    /// load, 60 Newton iterations (2–20 where the paper set's orbits converge).
    fn default() -> Self {
        Self {
            harmonics: 12,
            samples: 512,
            tolerance: 1e-9,
            max_iterations: 60,
        }
    }
}

/// Errors of the balance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BalanceError {
    /// The equations do not repeat every mesh cycle.
    #[error(
        "the harmonic balance needs equations that repeat every mesh cycle: {0} (use \
         ring.model = \"rigid\" and no body-rotation errors)"
    )]
    NotMeshPeriodic(&'static str),
    /// The settings cannot resolve the series.
    #[error(
        "{samples} samples per mesh cycle cannot resolve {harmonics} harmonics (need ≥ 4H + 2)"
    )]
    Resolution {
        /// Harmonics.
        harmonics: usize,
        /// Samples.
        samples: usize,
    },
    /// Newton's method did not reach the tolerance.
    #[error(
        "no periodic solution found at {speed_rpm} rpm: residual {residual:.3e} of the load \
         after {iterations} Newton iterations"
    )]
    NoConvergence {
        /// Sun speed (rpm).
        speed_rpm: f64,
        /// Residual reached (share of the load).
        residual: f64,
        /// Iterations done.
        iterations: usize,
    },
    /// A linear solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// A periodic orbit of the balance.
#[derive(Debug, Clone, PartialEq)]
pub struct Orbit {
    /// Mesh frequency (Hz).
    pub f_mesh_hz: f64,
    /// Harmonics H.
    pub harmonics: usize,
    /// Fourier coefficients, n each, in the order a_0, a_1, b_1, …, a_H, b_H (m, or m for
    /// u = rθ).
    pub coefficients: Vec<f64>,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Final residual, share of the load (1).
    pub residual: f64,
    /// RMS relative acceleration of each mesh, g_jᵀ q̈ with its mean removed (m/s²).
    pub rms_rel_acc_m_s2: Vec<f64>,
    /// Share of the cycle in which some sun–planet mesh carries no force (1).
    pub contact_loss_sun: f64,
    /// The same for the ring–planet meshes (1).
    pub contact_loss_ring: f64,
}

/// The sampled basis: ψ_p(t_i) and ψ̇_p(t_i) for p = 0 (the mean), then cos, sin of each
/// harmonic; and the projection weights w_p (1 for the mean, 2 for the others).
struct Basis {
    psi: Vec<Vec<f64>>,
    dpsi: Vec<Vec<f64>>,
    weight: Vec<f64>,
    times: Vec<f64>,
}

impl Basis {
    fn new(harmonics: usize, samples: usize, f_mesh: f64) -> Self {
        let w = 2.0 * PI * f_mesh;
        let nb = 2 * harmonics + 1;
        let mut psi = vec![vec![0.0; samples]; nb];
        let mut dpsi = vec![vec![0.0; samples]; nb];
        let times: Vec<f64> = (0..samples)
            .map(|i| i as f64 / (samples as f64 * f_mesh))
            .collect();
        for (i, &t) in times.iter().enumerate() {
            psi[0][i] = 1.0;
            for l in 1..=harmonics {
                let lw = l as f64 * w;
                let (s, c) = (lw * t).sin_cos();
                psi[2 * l - 1][i] = c;
                psi[2 * l][i] = s;
                dpsi[2 * l - 1][i] = -lw * s;
                dpsi[2 * l][i] = lw * c;
            }
        }
        let mut weight = vec![2.0; nb];
        weight[0] = 1.0;
        Self {
            psi,
            dpsi,
            weight,
            times,
        }
    }

    fn len(&self) -> usize {
        self.psi.len()
    }
}

/// State (q, v) at sample `i` from the coefficients `c`.
fn state_at(b: &Basis, c: &[f64], n: usize, i: usize, q: &mut [f64], v: &mut [f64]) {
    q.fill(0.0);
    v.fill(0.0);
    for p in 0..b.len() {
        let (s, ds) = (b.psi[p][i], b.dpsi[p][i]);
        let cp = &c[p * n..(p + 1) * n];
        for k in 0..n {
            q[k] += s * cp[k];
            v[k] += ds * cp[k];
        }
    }
}

/// The linear part's residual and Jacobian, exact per harmonic:
/// R_0 = K a_0 − f_ext; R_al = (K − (lω)²M) a_l + lωC b_l; R_bl = (K − (lω)²M) b_l − lωC a_l.
fn linear_part(d: &Dynamics, b: &Basis, c: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) {
    let n = d.n();
    let harmonics = (b.len() - 1) / 2;
    let m = n * b.len();
    let w = 2.0 * PI * d.f_mesh();
    let (k, cl, mass) = (d.k_lin(), d.c_lin(), d.mass());
    for i in 0..n {
        r[i] = -d.f_ext()[i];
        for j in 0..n {
            r[i] += k[i * n + j] * c[j];
            if let Some(jac) = jac.as_deref_mut() {
                jac[i * m + j] = k[i * n + j];
            }
        }
    }
    for l in 1..=harmonics {
        let lw = l as f64 * w;
        let (ia, ib) = ((2 * l - 1) * n, 2 * l * n);
        for i in 0..n {
            for j in 0..n {
                let kd = k[i * n + j] - if i == j { lw * lw * mass[i] } else { 0.0 };
                let wc = lw * cl[i * n + j];
                r[ia + i] += kd * c[ia + j] + wc * c[ib + j];
                r[ib + i] += kd * c[ib + j] - wc * c[ia + j];
                if let Some(jac) = jac.as_deref_mut() {
                    jac[(ia + i) * m + ia + j] = kd;
                    jac[(ia + i) * m + ib + j] = wc;
                    jac[(ib + i) * m + ib + j] = kd;
                    jac[(ib + i) * m + ia + j] = -wc;
                }
            }
        }
    }
}

/// Each mesh's samples over the cycle: contact force (N), and the force's derivatives in the
/// deflection and its rate, k_j and c_j where the mesh carries force, else 0.
struct MeshSamples {
    force: Vec<Vec<f64>>,
    kd: Vec<Vec<f64>>,
    cd: Vec<Vec<f64>>,
}

/// The mesh forces' part of the residual by the alternating frequency–time step (module
/// docs), added to `r`; returns the samples the Jacobian is built from.
fn mesh_residual(d: &Dynamics, b: &Basis, c: &[f64], r: &mut [f64]) -> MeshSamples {
    let n = d.n();
    let ns = b.times.len();
    let nm = d.meshes().len();
    let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
    let mut out = MeshSamples {
        force: vec![vec![0.0; ns]; nm],
        kd: vec![vec![0.0; ns]; nm],
        cd: vec![vec![0.0; ns]; nm],
    };
    for i in 0..ns {
        state_at(b, c, n, i, &mut q, &mut v);
        for (j, mesh) in d.meshes().iter().enumerate() {
            let st = d.mesh_state(j, b.times[i], &q, &v);
            out.force[j][i] = st.force;
            if st.force != 0.0 {
                out.kd[j][i] = st.k;
                out.cd[j][i] = mesh.c;
            }
            let f = st.force + st.impact;
            for p in 0..b.len() {
                let s = b.weight[p] * b.psi[p][i] * f / ns as f64;
                for &(dof, g) in &mesh.g {
                    r[p * n + dof] += s * g;
                }
            }
        }
    }
    out
}

/// The mesh forces' part of the Jacobian, the Hill matrix of the meshes in contact:
/// ⟨w_p ψ_p (k_j ψ_q + c_j ψ̇_q)⟩ g_j g_jᵀ per block (p, q), added to `jac`.
fn mesh_jacobian(d: &Dynamics, b: &Basis, ms: &MeshSamples, jac: &mut [f64]) {
    let n = d.n();
    let nb = b.len();
    let m = n * nb;
    let ns = b.times.len();
    for (j, mesh) in d.meshes().iter().enumerate() {
        for p in 0..nb {
            for qb in 0..nb {
                let mut s = 0.0;
                for i in 0..ns {
                    s += b.psi[p][i] * (ms.kd[j][i] * b.psi[qb][i] + ms.cd[j][i] * b.dpsi[qb][i]);
                }
                s *= b.weight[p] / ns as f64;
                if s == 0.0 {
                    continue;
                }
                for &(ri, gi) in &mesh.g {
                    for &(ci, gc) in &mesh.g {
                        jac[(p * n + ri) * m + qb * n + ci] += s * gi * gc;
                    }
                }
            }
        }
    }
}

/// Largest |entry| of a slice.
fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |s, v| s.max(v.abs()))
}

/// The residual at the coefficients `c`, its largest entry as a share of `scale`, and the
/// mesh samples.
fn residual(d: &Dynamics, b: &Basis, c: &[f64], scale: f64) -> (Vec<f64>, f64, MeshSamples) {
    let mut r = vec![0.0; c.len()];
    linear_part(d, b, c, &mut r, None);
    let ms = mesh_residual(d, b, c, &mut r);
    let res = max_abs(&r) / scale;
    (r, res, ms)
}

/// The Jacobian at the point whose mesh samples are `ms`.
fn jacobian(d: &Dynamics, b: &Basis, c: &[f64], ms: &MeshSamples) -> Vec<f64> {
    let m = c.len();
    let mut jac = vec![0.0; m * m];
    let mut r = vec![0.0; m];
    linear_part(d, b, c, &mut r, Some(&mut jac));
    mesh_jacobian(d, b, ms, &mut jac);
    jac
}

/// Newton step: solves J Δ = −R with faer's partial-pivoting LU.
fn newton_step(jac: &[f64], r: &[f64]) -> Result<Vec<f64>, SolveError> {
    let m = r.len();
    let a = Mat::<f64>::from_fn(m, m, |i, j| jac[i * m + j]);
    let rhs = Mat::<f64>::from_fn(m, 1, |i, _| -r[i]);
    let x = a.partial_piv_lu().solve(&rhs);
    let out: Vec<f64> = (0..m).map(|i| x[(i, 0)]).collect();
    if out.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::Singular(
            crate::solve::dynamics::Singularity::NonFinite,
        ));
    }
    Ok(out)
}

/// The periodic orbit of `d` at its speed (module docs), Newton from `guess` (coefficients as
/// [`Orbit::coefficients`], e.g. the orbit of a neighbouring speed) or, without one, from
/// the static equilibrium at t = 0. Each step is halved until the residual falls (at most
/// 8 halvings), so a step across a change of the contact pattern cannot run away.
pub fn periodic_orbit(
    d: &Dynamics,
    s: &BalanceSettings,
    guess: Option<&[f64]>,
) -> Result<Orbit, BalanceError> {
    check(d, s)?;
    let n = d.n();
    let h = s.harmonics;
    let b = Basis::new(h, s.samples, d.f_mesh());
    let m = n * (2 * h + 1);
    let mut c = match guess {
        Some(g) if g.len() == m => g.to_vec(),
        _ => {
            let mut c = vec![0.0; m];
            c[..n].copy_from_slice(&d.static_equilibrium()?);
            c
        }
    };
    let scale = max_abs(d.f_ext()).max(f64::MIN_POSITIVE);
    let (mut r, mut res, mut ms) = residual(d, &b, &c, scale);
    let mut it = 0;
    while res > s.tolerance {
        if it == s.max_iterations {
            return Err(BalanceError::NoConvergence {
                speed_rpm: d.speed_rpm(),
                residual: res,
                iterations: it,
            });
        }
        it += 1;
        let dx = newton_step(&jacobian(d, &b, &c, &ms), &r)?;
        let mut t = 1.0;
        loop {
            let trial: Vec<f64> = c.iter().zip(&dx).map(|(a, b)| a + t * b).collect();
            let next = residual(d, &b, &trial, scale);
            if next.1 < res || t < 1.0 / 256.0 {
                c = trial;
                (r, res, ms) = next;
                break;
            }
            t *= 0.5;
        }
    }
    Ok(orbit(d, &b, c, it, res, &ms.force))
}

/// The balance applies to `d` with `s` (module docs).
fn check(d: &Dynamics, s: &BalanceSettings) -> Result<(), BalanceError> {
    if d.ring().is_some() {
        return Err(BalanceError::NotMeshPeriodic(
            "a flexible ring's contact points move round it",
        ));
    }
    if d.meshes().iter().any(|m| !m.sinusoids.is_empty()) {
        return Err(BalanceError::NotMeshPeriodic(
            "body-rotation errors repeat at body frequencies",
        ));
    }
    if s.samples < 4 * s.harmonics + 2 || s.harmonics == 0 {
        return Err(BalanceError::Resolution {
            harmonics: s.harmonics,
            samples: s.samples,
        });
    }
    Ok(())
}

/// The [`Orbit`] of converged coefficients `c`: per-mesh RMS relative acceleration from the
/// harmonics, contact-loss shares from the force samples.
fn orbit(
    d: &Dynamics,
    b: &Basis,
    c: Vec<f64>,
    iterations: usize,
    residual: f64,
    forces: &[Vec<f64>],
) -> Orbit {
    let n = d.n();
    let h = (b.len() - 1) / 2;
    let w = 2.0 * PI * d.f_mesh();
    let rms = d
        .meshes()
        .iter()
        .map(|mesh| {
            let mut ms = 0.0;
            for l in 1..=h {
                let dot = |p: usize| -> f64 { mesh.g.iter().map(|&(i, g)| g * c[p * n + i]).sum() };
                let (ga, gb) = (dot(2 * l - 1), dot(2 * l));
                let lw2 = (l as f64 * w).powi(2);
                ms += lw2 * lw2 * (ga * ga + gb * gb) / 2.0;
            }
            ms.sqrt()
        })
        .collect();
    let lost = |kind: MeshKind| -> f64 {
        let js: Vec<usize> = (0..d.meshes().len())
            .filter(|&j| d.meshes()[j].kind == kind)
            .collect();
        let ns = b.times.len();
        (0..ns)
            .filter(|&i| js.iter().any(|&j| forces[j][i] <= 0.0))
            .count() as f64
            / ns as f64
    };
    Orbit {
        f_mesh_hz: d.f_mesh(),
        harmonics: h,
        iterations,
        residual,
        rms_rel_acc_m_s2: rms,
        contact_loss_sun: lost(MeshKind::SunPlanet),
        contact_loss_ring: lost(MeshKind::RingPlanet),
        coefficients: c,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;
    use crate::post::metrics::rms_ac;
    use crate::solve::inputs::Caches;

    /// The balance against the time integration of the same equations (paper set, N = 3,
    /// rigid ring, fixed torque), mesh by mesh: at 1128 rpm every mesh keeps contact (the
    /// linear time-periodic case), at 2780 and 5612 rpm the ring meshes lose contact for 12 %
    /// and 34 % of the cycle. Measured: RMS relative accelerations within 0.06 %, 0.15 % and
    /// 0.18 %; ring contact-loss shares 0.1230 / 0.1250 and 0.3438 / 0.3438 (balance /
    /// integration). Bounds: 0.6 % (the integration's own step error at the default step,
    /// docs/VALIDATION.md §9) and 0.03 of the cycle (the balance samples 512 instants, the
    /// integration its steady window).
    #[test]
    fn balance_is_the_time_integration_with_and_without_contact_loss() {
        let caches = Caches::new();
        for (rpm, loss) in [(1128.0, 0.0), (2780.0, 0.12), (5612.0, 0.34)] {
            let speed = format!("{rpm}");
            let sys = samples::paper_l_ring_with(&[
                ("ring.model", "\"rigid\""),
                ("operating.sun_speed_rpm", &speed),
            ]);
            let d = crate::solve::run::equations(&sys, &caches).unwrap();
            let o = periodic_orbit(&d, &BalanceSettings::default(), None).unwrap();
            let s = crate::solve::run::solve(&sys, &caches).unwrap();
            let r = &s.response;
            for j in 0..r.meshes {
                let sim = rms_ac(&r.column(&r.rel_acc, j));
                let dev = o.rms_rel_acc_m_s2[j] / sim - 1.0;
                assert!(dev.abs() < 0.006, "{rpm} rpm mesh {j}: {dev:+.5}");
            }
            let sim_loss = |k| crate::post::metrics::type_stats(r, k, 1.0).contact_loss;
            let (ls, lr) = (
                sim_loss(MeshKind::SunPlanet),
                sim_loss(MeshKind::RingPlanet),
            );
            assert!(
                (o.contact_loss_sun - ls).abs() < 0.03,
                "{rpm} rpm sun loss {ls}"
            );
            assert!(
                (o.contact_loss_ring - lr).abs() < 0.03,
                "{rpm} rpm ring loss {lr}"
            );
            assert!(
                (lr - loss).abs() < 0.03,
                "{rpm} rpm: the case's ring loss {lr}"
            );
        }
    }

    /// A flexible ring is refused: its equations repeat only after a carrier revolution.
    #[test]
    fn flexible_ring_is_not_mesh_periodic() {
        let sys = samples::paper_l_ring_with(&[("ring.model", "\"modal\"")]);
        let d = crate::solve::run::equations(&sys, &Caches::new()).unwrap();
        let e = periodic_orbit(&d, &BalanceSettings::default(), None).unwrap_err();
        assert!(matches!(e, BalanceError::NotMeshPeriodic(_)), "{e}");
    }
}
