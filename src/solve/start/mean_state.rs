//! The mean state a run's start is built on: the mean static state under the mean mesh forces
//! and, for a flexible ring with a turning carrier, the state rotating with the planets (the
//! rotation generator of the ring-mode twins, or the quasi-static state with its velocity by
//! central difference), with the static equilibrium at rest for the fallback start.

use crate::solve::dynamics::{Dynamics, SolveError, solve_dense};

/// Largest relative frequency split of two ring modes still treated as twins by
/// [`rotation_generator`] (the paper set's FE twins differ by 0.02–0.2 %), and the tolerance
/// on the generator's velocity of the quasi-static state against its central difference.
pub const TWIN_SPLIT: f64 = 1e-2;

/// The mean state of a run at t = 0 and the mesh means it is built from.
pub(super) struct MeanState {
    /// Mesh deflection gradients g_j at t = 0 (sparse (DOF, coefficient)), per mesh.
    pub grads: Vec<Vec<(usize, f64)>>,
    /// Mean mesh stiffness k̄_j (N/m), per mesh.
    pub kbar: Vec<f64>,
    /// Mean deflection δ̄_j = ē_j + g_j · q̄ (m) of the mean state, per mesh.
    pub dbar: Vec<f64>,
    /// The mean state q̄ (m): the rotating state ξ where `rotating`, otherwise the mean static
    /// state K̄⁻¹ f̄.
    pub q: Vec<f64>,
    /// Its velocity at t = 0 (m/s): D ξ, the quasi-static state's central difference, or zero
    /// (rigid ring or carrier at rest).
    pub v: Vec<f64>,
    /// The static equilibrium at rest ([`Dynamics::static_equilibrium`], m).
    pub rest: Vec<f64>,
    /// `true`: `q` is the rotating state of [`rotation_generator`]
    /// ([`super::StartPlan::rotating`]).
    pub rotating: bool,
}

impl MeanState {
    /// Mean static state K̄ q̄ = f_ext − Σ_j (k̄_j ē_j + F̄_imp,j) g_j; the static equilibrium at
    /// rest; for a flexible ring the quasi-static velocity and, where the rotation generator
    /// reproduces it (every excited ring mode has its twin), the rotating state.
    pub(super) fn new(d: &Dynamics, k_mean: &[f64]) -> Result<Self, SolveError> {
        let n = d.n;
        let grads: Vec<Vec<(usize, f64)>> = (0..d.meshes.len())
            .map(|j| d.mesh_gradient(j, 0.0))
            .collect();
        let kbar: Vec<f64> = d.meshes.iter().map(|m| d.cycles[m.cycle].mean()).collect();
        let ebar: Vec<f64> = d
            .meshes
            .iter()
            .map(|m| {
                let e = &d.cycles[m.cycle].e;
                e.iter().sum::<f64>() / e.len() as f64
            })
            .collect();
        let f = mean_force(d, &kbar, &ebar, 0.0);
        let qbar = solve_dense(k_mean, &f, n)?;
        let rest = d.static_equilibrium()?;
        let v_rot = quasi_static_velocity(d, &kbar, &ebar)?;
        // Used where D reproduces the quasi-static velocity (every excited ring mode has its
        // twin).
        let rot = rotation_generator(d).filter(|dg| {
            let dq = apply(dg, &qbar, n);
            let scale = v_rot.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            dq.iter()
                .zip(&v_rot)
                .all(|(a, b)| (a - b).abs() <= TWIN_SPLIT * scale)
        });
        let (q, v) = match &rot {
            Some(dg) => rotating_state(d, k_mean, dg, &f)?,
            None => (qbar, v_rot),
        };
        let dbar: Vec<f64> = (0..d.meshes.len())
            .map(|j| ebar[j] + grads[j].iter().map(|&(i, g)| g * q[i]).sum::<f64>())
            .collect();
        Ok(Self {
            grads,
            kbar,
            dbar,
            q,
            v,
            rest,
            rotating: rot.is_some(),
        })
    }
}

/// The mean load f̄(t) = f_ext − Σ_j (k̄_j ē_j + F̄_imp,j) g_j(t) (N), with the mesh gradients
/// at time `t` (s).
fn mean_force(d: &Dynamics, kbar: &[f64], ebar: &[f64], t: f64) -> Vec<f64> {
    let mut f = d.f_ext.clone();
    for (j, m) in d.meshes.iter().enumerate() {
        for (i, g) in d.mesh_gradient(j, t) {
            f[i] -= (kbar[j] * ebar[j] + m.impact_mean) * g;
        }
    }
    f
}

/// The velocity at t = 0 (m/s) of the quasi-static mean state q̄(t) = K̄(t)⁻¹ f̄(t) of a
/// flexible ring, the ring gradients at t, by central difference over ±10⁻⁵ / Ω_c (the carrier
/// orders m Ω_c lie far below the ring modes); zero for a rigid ring or a carrier at rest.
/// (Frozen gradients would instead see the rotating deformation as a load varying at m Ω_c
/// under a fixed planet and predict a spurious mesh-force swing.)
fn quasi_static_velocity(d: &Dynamics, kbar: &[f64], ebar: &[f64]) -> Result<Vec<f64>, SolveError> {
    let n = d.n;
    Ok(match &d.ring {
        Some(r) if r.omega_c != 0.0 => {
            let mean_at = |t: f64| -> Result<Vec<f64>, SolveError> {
                let (k, _) = d.mean_matrices(t);
                solve_dense(&k, &mean_force(d, kbar, ebar, t), n)
            };
            let eps = 1e-5 / r.omega_c.abs();
            let (qp, qm) = (mean_at(eps)?, mean_at(-eps)?);
            qp.iter()
                .zip(&qm)
                .map(|(a, b)| (a - b) / (2.0 * eps))
                .collect()
        }
        _ => vec![0.0; n],
    })
}

/// The rotating mean state (ξ, D ξ) of a flexible ring under the mean load `f`: in the carrier
/// frame ξ is at rest, the ring-mode pairs of each order m turn at m Ω_c (q̇ = D ξ, q̈ = D² ξ
/// with D = `dg` from [`rotation_generator`]), and the mesh deflections are constant (no mesh
/// damping), so (K̄ + C_lin D + M D²) ξ = f̄: the quasi-static state plus the ring modes'
/// centrifugal inertia −(mΩ_c)² and their damping 2ζω mΩ_c on the pattern's motion through the
/// ring.
fn rotating_state(
    d: &Dynamics,
    k_mean: &[f64],
    dg: &[(usize, usize, f64)],
    f: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), SolveError> {
    let n = d.n;
    let mut a = k_mean.to_vec();
    add_rotation_stiffness(&mut a, &d.c_lin, &d.mass, dg, n);
    let xi = solve_dense(&a, f, n)?;
    let v = apply(dg, &xi, n);
    Ok((xi, v))
}

/// The rotation generator D of the ring modes (sparse (row, column, value)): a pattern that
/// turns with the planets, w(θ, t) = w₀(θ − Ω_c t), moves the pair (φ₁, φ₂) of order m with
/// θ_o,2 = θ_o,1 + π/(2m) (the cos and sin twins: equal amplitudes and mass, frequencies
/// within [`TWIN_SPLIT`]; a split pair turns approximately) as
/// η̇₁ = −mΩ_c η₂, η̇₂ = mΩ_c η₁ (cos m(θ − Ω_c t − θ_o) = cos m(θ − θ_o) cos mΩ_c t +
/// sin m(θ − θ_o) sin mΩ_c t). A mode without a twin (or of order 0) does not turn. `None`
/// for a rigid ring or a carrier at rest.
pub fn rotation_generator(d: &Dynamics) -> Option<Vec<(usize, usize, f64)>> {
    let r = d.ring.as_ref().filter(|r| r.omega_c != 0.0)?;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let mut out = Vec::new();
    for (k1, a) in r.modes.iter().enumerate() {
        for (k2, b) in r.modes.iter().enumerate().skip(k1 + 1) {
            if a.order == 0
                || a.order != b.order
                || !close(a.radial, b.radial)
                || !close(a.tangential, b.tangential)
                || !close(a.mass, b.mass)
                || (a.omega - b.omega).abs() > TWIN_SPLIT * a.omega.max(b.omega)
            {
                continue;
            }
            let m = f64::from(a.order);
            let (sn, cs) = (m * (b.theta_o - a.theta_o)).sin_cos();
            if cs.abs() > 1e-9 {
                continue;
            }
            let w = m * r.omega_c * sn.signum();
            out.push((r.first + k1, r.first + k2, -w));
            out.push((r.first + k2, r.first + k1, w));
        }
    }
    Some(out)
}

/// Adds the stiffness terms of motion that turns with the generator `dg` (sparse D) to the
/// dense n × n matrix `a`: C D + M D², with `c` the dense damping and `mass` the diagonal mass
/// (the carrier-frame form of the ring-mode twins, [`rotating_state`] and the harmonic
/// balance's `Form`).
pub fn add_rotation_stiffness(
    a: &mut [f64],
    c: &[f64],
    mass: &[f64],
    dg: &[(usize, usize, f64)],
    n: usize,
) {
    for &(l, j, x) in dg {
        // (C D)[i][j] += C[i][l] D[l][j]; (M D²)[i][j] += M_i D[i][l] D[l][j].
        for i in 0..n {
            a[i * n + j] += c[i * n + l] * x;
        }
        for &(i, l2, y) in dg {
            if l2 == l {
                a[i * n + j] += mass[i] * y * x;
            }
        }
    }
}

/// D x for a sparse D.
pub fn apply(dg: &[(usize, usize, f64)], x: &[f64], n: usize) -> Vec<f64> {
    let mut y = vec![0.0; n];
    for &(i, j, v) in dg {
        y[i] += v * x[j];
    }
    y
}
