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
//! The balance needs equations that repeat every mesh cycle: no body-rotation sinusoids, and
//! either a rigid ring or a flexible ring taken to the carrier frame. In the fixed frame a
//! flexible ring's contact points move round it, so its equations repeat only after a carrier
//! revolution; but with every ring mode of order m ≥ 1 paired with an exact twin the pair
//! turns with the planets, q = R(mΩ_c t) p, and in p the equations are time-invariant but for
//! the mesh law, with gyroscopic and centrifugal terms ([`Form`]; the carrier-frame analysis
//! of docs/RING.md §2.2 uses the same form). A ring whose twins are split or missing (the
//! shipped Table-2 set) is refused. It finds a periodic solution, not its stability: where
//! the time integration settles on a quasi-periodic or chaotic orbit, or on another of
//! coexisting periodic ones, the two differ.

use std::f64::consts::PI;

use crate::model::lumped::MeshKind;
use crate::solve::dynamics::{Dynamics, SolveError, solve_dense};
use crate::solve::start;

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
        "the harmonic balance needs equations that repeat every mesh cycle: {0} (a rigid \
         ring, or ring modes in exact twins, and no body-rotation errors)"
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

/// The mesh-periodic equations the balance solves: M p̈ + C ṗ + K p + Σ_j g_j F_j = f_ext
/// with constant gradients g_j. For a rigid ring the run's own matrices (p = q). For a flexible
/// ring in the carrier frame: every ring mode of order m ≥ 1 paired with its twin (equal
/// shape amplitudes, mass, stiffness and damping), the pair's fixed-frame coordinates
/// q = R(mΩ_c t) p (the mesh gradient of planet n at θ_n = ψ_n + Ω_c t is then g_j(0) on p),
/// so that with the rotation generator D (q̇ = R (ṗ + D p)) the equations become
/// M p̈ + (C + 2MD) ṗ + (K + CD + MD²) p + Σ_j g_j(0) F_j = f_ext: time-invariant but for
/// the mesh law, the carrier-frame form of the coupled analysis (docs/RING.md §2.2).
struct Form {
    /// Stiffness (N/m), dense row-major.
    k: Vec<f64>,
    /// Damping, gyroscopic terms included (N s/m), dense row-major.
    c: Vec<f64>,
    /// Constant gradient of each mesh (DOF, coefficient).
    grads: Vec<Vec<(usize, f64)>>,
    /// The rotation generator D (row, column, value; empty for a rigid ring).
    rot: Vec<(usize, usize, f64)>,
}

/// Largest relative defect of a commutation or invariance accepted by [`Form::of`]: the
/// round-off of the modal data, far below any physical asymmetry.
const SYMMETRY_REL: f64 = 1e-9;

impl Form {
    fn of(d: &Dynamics) -> Result<Self, BalanceError> {
        if d.meshes().iter().any(|m| !m.sinusoids.is_empty()) {
            return Err(BalanceError::NotMeshPeriodic(
                "body-rotation errors repeat at body frequencies",
            ));
        }
        let Some(r) = d.ring() else {
            return Ok(Self {
                k: d.k_lin().to_vec(),
                c: d.c_lin().to_vec(),
                grads: d.meshes().iter().map(|m| m.g.to_vec()).collect(),
                rot: Vec::new(),
            });
        };
        let rot = start::rotation_generator(d).unwrap_or_default();
        let paired = |i: usize| rot.iter().any(|&(a, _, _)| a == i);
        if r.omega_c != 0.0
            && (0..r.modes.len()).any(|k| r.modes[k].order > 0 && !paired(r.first + k))
        {
            return Err(BalanceError::NotMeshPeriodic(
                "a ring mode of order m ≥ 1 has no twin, so its coupling turns with the planets",
            ));
        }
        let n = d.n();
        if max_abs(&rotate(&rot, d.f_ext())) > SYMMETRY_REL * max_abs(d.f_ext()) {
            return Err(BalanceError::NotMeshPeriodic(
                "an external force acts on the turning ring modes",
            ));
        }
        let mut k = d.k_lin().to_vec();
        let mut c = d.c_lin().to_vec();
        if !commutes(d.k_lin(), &rot, n) || !commutes(d.c_lin(), &rot, n) {
            return Err(BalanceError::NotMeshPeriodic(
                "the ring's matrices are not those of an axisymmetric ring",
            ));
        }
        start::add_rotation_stiffness(&mut k, d.c_lin(), d.mass(), &rot, n);
        for &(l, j, x) in &rot {
            c[l * n + j] += 2.0 * d.mass()[l] * x;
        }
        Ok(Self {
            k,
            c,
            grads: (0..d.meshes().len())
                .map(|j| d.mesh_gradient(j, 0.0))
                .collect(),
            rot,
        })
    }

    /// D x for the rotation generator.
    fn rotate(&self, x: &[f64]) -> Vec<f64> {
        rotate(&self.rot, x)
    }
}

/// D x for a sparse generator D.
fn rotate(rot: &[(usize, usize, f64)], x: &[f64]) -> Vec<f64> {
    start::rotate_by(rot, x, x.len())
}

/// Whether the dense n × n matrix `a` commutes with the sparse generator `rot`
/// (A D = D A to [`SYMMETRY_REL`] of A's largest entry).
fn commutes(a: &[f64], rot: &[(usize, usize, f64)], n: usize) -> bool {
    let scale = max_abs(a) * rot.iter().fold(0.0f64, |s, r| s.max(r.2.abs()));
    let mut ad = vec![0.0; n * n];
    for &(l, j, x) in rot {
        for i in 0..n {
            ad[i * n + j] += a[i * n + l] * x;
        }
        for jj in 0..n {
            ad[l * n + jj] -= x * a[j * n + jj];
        }
    }
    max_abs(&ad) <= SYMMETRY_REL * scale.max(f64::MIN_POSITIVE)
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

/// Each mesh's samples over the cycle: contact force (N), and the force's derivatives in the
/// deflection and its rate, k_j and c_j where the mesh carries force, else 0.
struct MeshSamples {
    force: Vec<Vec<f64>>,
    kd: Vec<Vec<f64>>,
    cd: Vec<Vec<f64>>,
}

/// One balance problem: the equations, their periodic form and the sampled basis.
struct Problem<'a> {
    d: &'a Dynamics,
    form: Form,
    b: Basis,
    /// Residual scale: the largest static force entry |f_ext| (N).
    scale: f64,
}

impl Problem<'_> {
    fn n(&self) -> usize {
        self.d.n()
    }

    /// The linear part's residual and (optionally) Jacobian, exact per harmonic:
    /// R_0 = K a_0 − f_ext; R_al = (K − (lω)²M) a_l + lωC b_l;
    /// R_bl = (K − (lω)²M) b_l − lωC a_l.
    fn linear_part(&self, c: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) {
        let n = self.n();
        let harmonics = (self.b.len() - 1) / 2;
        let m = n * self.b.len();
        let w = 2.0 * PI * self.d.f_mesh();
        let (k, cl, mass) = (&self.form.k, &self.form.c, self.d.mass());
        for i in 0..n {
            r[i] = -self.d.f_ext()[i];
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

    /// The mesh forces' part of the residual by the alternating frequency–time step (module
    /// docs), added to `r`; returns the samples the Jacobian is built from.
    fn mesh_residual(&self, c: &[f64], r: &mut [f64]) -> MeshSamples {
        let (n, b) = (self.n(), &self.b);
        let ns = b.times.len();
        let nm = self.d.meshes().len();
        let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
        let mut out = MeshSamples {
            force: vec![vec![0.0; ns]; nm],
            kd: vec![vec![0.0; ns]; nm],
            cd: vec![vec![0.0; ns]; nm],
        };
        for i in 0..ns {
            state_at(b, c, n, i, &mut q, &mut v);
            for (j, g) in self.form.grads.iter().enumerate() {
                let gq: f64 = g.iter().map(|&(k, x)| x * q[k]).sum();
                let gv: f64 = g.iter().map(|&(k, x)| x * v[k]).sum();
                let st = self.d.mesh_law(j, b.times[i], gq, gv);
                out.force[j][i] = st.force;
                if st.force != 0.0 {
                    out.kd[j][i] = st.k;
                    out.cd[j][i] = self.d.meshes()[j].c;
                }
                let f = st.force + st.impact;
                for p in 0..b.len() {
                    let s = b.weight[p] * b.psi[p][i] * f / ns as f64;
                    for &(dof, x) in g {
                        r[p * n + dof] += s * x;
                    }
                }
            }
        }
        out
    }

    /// The mesh forces' part of the Jacobian, the Hill matrix of the meshes in contact:
    /// ⟨w_p ψ_p (k_j ψ_q + c_j ψ̇_q)⟩ g_j g_jᵀ per block (p, q), added to `jac`.
    fn mesh_jacobian(&self, ms: &MeshSamples, jac: &mut [f64]) {
        let (n, b) = (self.n(), &self.b);
        let nb = b.len();
        let m = n * nb;
        let ns = b.times.len();
        for (j, g) in self.form.grads.iter().enumerate() {
            for p in 0..nb {
                for qb in 0..nb {
                    let mut s = 0.0;
                    for i in 0..ns {
                        s += b.psi[p][i]
                            * (ms.kd[j][i] * b.psi[qb][i] + ms.cd[j][i] * b.dpsi[qb][i]);
                    }
                    s *= b.weight[p] / ns as f64;
                    if s == 0.0 {
                        continue;
                    }
                    for &(ri, gi) in g {
                        for &(ci, gc) in g {
                            jac[(p * n + ri) * m + qb * n + ci] += s * gi * gc;
                        }
                    }
                }
            }
        }
    }

    /// The residual at `c`, its largest entry as a share of the scale, and the mesh samples.
    fn residual(&self, c: &[f64]) -> (Vec<f64>, f64, MeshSamples) {
        let mut r = vec![0.0; c.len()];
        self.linear_part(c, &mut r, None);
        let ms = self.mesh_residual(c, &mut r);
        let res = max_abs(&r) / self.scale;
        (r, res, ms)
    }

    /// The Jacobian at the point whose mesh samples are `ms`.
    fn jacobian(&self, c: &[f64], ms: &MeshSamples) -> Vec<f64> {
        let m = c.len();
        let mut jac = vec![0.0; m * m];
        let mut r = vec![0.0; m];
        self.linear_part(c, &mut r, Some(&mut jac));
        self.mesh_jacobian(ms, &mut jac);
        jac
    }
}

/// Largest |entry| of a slice.
fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |s, v| s.max(v.abs()))
}

/// Newton step: solves J Δ = −R ([`solve_dense`]: faer's partial-pivoting LU with its
/// residual check).
fn newton_step(jac: &[f64], r: &[f64]) -> Result<Vec<f64>, SolveError> {
    let rhs: Vec<f64> = r.iter().map(|v| -v).collect();
    solve_dense(jac, &rhs, r.len())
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
    if s.samples < 4 * s.harmonics + 2 || s.harmonics == 0 {
        return Err(BalanceError::Resolution {
            harmonics: s.harmonics,
            samples: s.samples,
        });
    }
    let form = Form::of(d)?;
    let n = d.n();
    let pb = Problem {
        d,
        form,
        b: Basis::new(s.harmonics, s.samples, d.f_mesh()),
        scale: max_abs(d.f_ext()).max(f64::MIN_POSITIVE),
    };
    let m = n * pb.b.len();
    let mut c = match guess {
        Some(g) if g.len() == m => g.to_vec(),
        _ => {
            let mut c = vec![0.0; m];
            c[..n].copy_from_slice(&d.static_equilibrium()?);
            c
        }
    };
    let (mut r, mut res, mut ms) = pb.residual(&c);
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
        let dx = newton_step(&pb.jacobian(&c, &ms), &r)?;
        let mut t = 1.0;
        loop {
            let trial: Vec<f64> = c.iter().zip(&dx).map(|(a, b)| a + t * b).collect();
            let next = pb.residual(&trial);
            if next.1 < res || t < 1.0 / 256.0 {
                c = trial;
                (r, res, ms) = next;
                break;
            }
            t *= 0.5;
        }
    }
    Ok(orbit(&pb, c, it, res, &ms.force))
}

/// The [`Orbit`] of converged coefficients `c`: per-mesh RMS relative acceleration from the
/// harmonics (for a flexible ring the fixed-frame modal accelerations R (p̈ + 2Dṗ + D²p) seen
/// through g_j(0), as the integration records them), contact-loss shares from the force
/// samples.
fn orbit(
    pb: &Problem<'_>,
    c: Vec<f64>,
    iterations: usize,
    residual: f64,
    forces: &[Vec<f64>],
) -> Orbit {
    let (d, n) = (pb.d, pb.n());
    let h = (pb.b.len() - 1) / 2;
    let w = 2.0 * PI * d.f_mesh();
    // Acceleration coefficients (cos, sin) per harmonic, n each.
    let acc: Vec<(Vec<f64>, Vec<f64>)> = (1..=h)
        .map(|l| {
            let lw = l as f64 * w;
            let (a, b) = (
                &c[(2 * l - 1) * n..2 * l * n],
                &c[2 * l * n..(2 * l + 1) * n],
            );
            // x = a cos + b sin: ẋ = lω (b cos − a sin), ẍ = −(lω)² x.
            let va: Vec<f64> = b.iter().map(|x| lw * x).collect();
            let vb: Vec<f64> = a.iter().map(|x| -lw * x).collect();
            let (dva, dvb) = (pb.form.rotate(&va), pb.form.rotate(&vb));
            let (da, db) = (pb.form.rotate(a), pb.form.rotate(b));
            let (dda, ddb) = (pb.form.rotate(&da), pb.form.rotate(&db));
            let aa = (0..n)
                .map(|i| -lw * lw * a[i] + 2.0 * dva[i] + dda[i])
                .collect();
            let ab = (0..n)
                .map(|i| -lw * lw * b[i] + 2.0 * dvb[i] + ddb[i])
                .collect();
            (aa, ab)
        })
        .collect();
    let rms = pb
        .form
        .grads
        .iter()
        .map(|g| {
            let dot = |x: &[f64]| -> f64 { g.iter().map(|&(i, v)| v * x[i]).sum() };
            let ms: f64 = acc
                .iter()
                .map(|(a, b)| (dot(a).powi(2) + dot(b).powi(2)) / 2.0)
                .sum();
            ms.sqrt()
        })
        .collect();
    let lost = |kind: MeshKind| -> f64 {
        let js: Vec<usize> = (0..d.meshes().len())
            .filter(|&j| d.meshes()[j].kind == kind)
            .collect();
        let ns = pb.b.times.len();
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
    use crate::solve::inputs::Caches;

    /// The shipped Table-2 modal set is refused: its twins are split (0.02–0.2 %) and its
    /// m = 2 coupling mode has no twin, so in no frame do its equations repeat every mesh
    /// cycle. (The balance against the integration: `post::checks`' tests and
    /// docs/VALIDATION.md §14.)
    #[test]
    fn split_twins_are_not_mesh_periodic() {
        let sys = samples::paper_l_ring_with(&[("ring.model", "\"modal\"")]);
        let d = crate::solve::run::equations(&sys, &Caches::new()).unwrap();
        let e = periodic_orbit(&d, &BalanceSettings::default(), None).unwrap_err();
        assert!(matches!(e, BalanceError::NotMeshPeriodic(_)), "{e}");
    }

    /// Too few samples for the harmonics is refused before any work.
    #[test]
    fn resolution_is_checked() {
        let sys = samples::paper_l_ring_with(&[("ring.model", "\"rigid\"")]);
        let d = crate::solve::run::equations(&sys, &Caches::new()).unwrap();
        let s = BalanceSettings {
            harmonics: 8,
            samples: 20,
            ..BalanceSettings::default()
        };
        let e = periodic_orbit(&d, &s, None).unwrap_err();
        assert!(matches!(e, BalanceError::Resolution { .. }), "{e}");
    }
}
