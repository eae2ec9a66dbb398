//! Static support stiffness of a clamped ring body at its mesh surface: what a rigid ring's
//! supports stand for.
//!
//! The loads act where the meshes act: spread uniformly over the cylinder r = R (the body's
//! inner surface, the teeth's roots) over the rim's width z₀..z₁ (L = z₁ − z₀), the
//! displacements are their work-conjugate averages over that surface. (A load on one circle
//! of the section would be a line load, whose displacement grows without bound as the mesh is
//! refined.) With w_l = ∫ N_l dz / L the nodal weights of the surface (Σ w_l = 1):
//!
//! **Radial** (the ring's bearing stiffness k_r of the lumped model): a force F along x,
//! p_x = F/(2πRL) per unit area, is the m = 1 load p_r = p_x cos θ, p_θ = −p_x sin θ. On the
//! symmetric set (u_r = U cos θ, u_θ = V sin θ) its virtual work is (F/2) Σ w_l (δU_l − δV_l),
//! so the nodal loads are +F w_l/2 on U and −F w_l/2 on V, and the work-conjugate translation
//! is δ = Σ w_l (U_l − V_l)/2 (a rigid translation δ has U = δ, V = −δ). k_r = F/δ.
//!
//! **Torsional**: a tangential force F spread uniformly (moment F R) is the m = 0 torsional
//! load F w_l on V; with V̄ = Σ w_l V_l, k_θ = F R / (V̄ / R) = F R²/V̄ (N·m/rad). The lumped
//! model's torsional support on u = r_l θ is k_θ / r_l².
//!
//! Both are one band Cholesky of the harmonic's stiffness with the clamp applied; a free body
//! (no clamp) has no static stiffness and is an error.
//!
//! **Torsional share of coupled modes**: the clamped m = 0 torsional set has no rigid motion,
//! so its static compliance is the sum over its modes (φ_k of unit modal mass, ω_k; modal
//! expansion of K⁻¹ = Σ φ_k φ_kᵀ / ω_k²): with V̄_k = Σ w_l V_l,k the work-conjugate
//! tangential amplitude of mode k at the surface, V̄ = F Σ_k V̄_k² / ω_k² and
//! 1/k_θ = Σ_k V̄_k² / (ω_k² R²) (rad/(N·m)). The modes a run couples hold the part of that sum
//! over them ([`modal_torsional_compliance`]); the body's support carries the rest
//! ([`SupportStiffness::less_torsional_compliance`]), so support plus modes is 1/k_θ exactly.
//! A coupled torsion mode twists the surface by θ_k = V̄_k / R per unit modal coordinate
//! ([`torsion_surface_tangential`] gives V̄_k), so it must reach the meshes with that twist on
//! the lumped coordinate u = r_l θ for the two parts to add up on u (`model::ring`,
//! `torsion_pitch_tangential`).

use super::assemble::{self, Set};
use super::element;
use super::mesh::Mesh;
use super::section::Section;
use super::{Elastic, Family, FeMode, FeOptions, ModeClass, RingFeError, checked_mesh, eigen};

/// Static stiffness of the clamped body at its mesh surface.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SupportStiffness {
    /// Radial (translational) stiffness k_r = F/δ of a uniform x-load on the surface, N/m.
    pub radial_n_per_m: f64,
    /// Torsional stiffness k_θ = M/φ of a uniform tangential load on the surface, N·m/rad.
    pub torsional_n_m_per_rad: f64,
    /// Radius of the surface the loads act on, m.
    pub radius_m: f64,
}

impl SupportStiffness {
    /// This stiffness with the radial compliance `modal_m_per_n` that coupled modes already
    /// carry taken out: radial 1 / (1/k_r − c), torsional unchanged; `None` when c is not below
    /// 1/k_r (the modes would be more compliant than the static solution).
    pub fn less_radial_compliance(&self, modal_m_per_n: f64) -> Option<Self> {
        let residual = 1.0 / self.radial_n_per_m - modal_m_per_n;
        (residual > 0.0 && residual.is_finite()).then_some(Self {
            radial_n_per_m: 1.0 / residual,
            ..*self
        })
    }

    /// This stiffness with the torsional compliance `modal_rad_per_n_m` (rad/(N·m)) that coupled
    /// m = 0 torsion modes already carry taken out: torsional 1 / (1/k_θ − c), radial
    /// unchanged; `None` when c is not below 1/k_θ.
    pub fn less_torsional_compliance(&self, modal_rad_per_n_m: f64) -> Option<Self> {
        let residual = 1.0 / self.torsional_n_m_per_rad - modal_rad_per_n_m;
        (residual > 0.0 && residual.is_finite()).then_some(Self {
            torsional_n_m_per_rad: 1.0 / residual,
            ..*self
        })
    }

    /// The torsional stiffness on the lumped model's coordinate u = r θ of radius `r_m`
    /// (k_θ / r², N/m).
    pub fn torsional_on_radius(&self, r_m: f64) -> f64 {
        self.torsional_n_m_per_rad / (r_m * r_m)
    }
}

/// The quasi-static radial compliance, m/N, that the m = 1 modes among `modes` add at the mesh
/// circle (probe 0) for a force along x: Σ δ_k²/ω_k² over the symmetric twins of harmonic 1
/// (rigid motions left out), with δ_k = (U − V)/2 of the unit-modal-mass shape at probe 0 (the
/// x-translation of u_r = U cos θ, u_θ = V sin θ averaged round the circle) and ω_k² its modal
/// stiffness per unit modal mass. A mode's antisymmetric twin carries the same compliance
/// along y.
pub fn modal_radial_compliance<'a>(modes: impl IntoIterator<Item = &'a FeMode>) -> f64 {
    modes
        .into_iter()
        .filter(|f| f.harmonic == 1 && f.family == Family::Symmetric)
        .filter(|f| f.class != ModeClass::RigidBody && f.freq_hz > 0.0)
        .filter_map(|f| {
            let [u, v, _] = *f.at_probes.first()?;
            let omega = 2.0 * std::f64::consts::PI * f.freq_hz;
            let delta = 0.5 * (u - v);
            Some(delta * delta / (omega * omega))
        })
        .sum()
}

/// Whether `f` is an elastic m = 0 torsion mode (the clamped torsional set's modes).
fn is_torsion(f: &FeMode) -> bool {
    f.harmonic == 0
        && f.family == Family::Torsional
        && f.class != ModeClass::RigidBody
        && f.freq_hz > 0.0
}

/// The nodal weights of `surface` on the mesh of `section` that `opts` asks for.
fn weights_on(
    section: &Section,
    mat: &Elastic,
    opts: &FeOptions,
    surface: &Surface,
) -> Result<Vec<(usize, f64)>, RingFeError> {
    surface_weights(&checked_mesh(section, mat, opts)?, surface)
}

/// The error of a load surface no element edge lies on: probe 0 at the surface's centre.
fn outside(surface: &Surface) -> RingFeError {
    RingFeError::ProbeOutside {
        index: 0,
        r_m: surface.r_m,
        z_m: 0.5 * (surface.z_min_m + surface.z_max_m),
    }
}

/// V̄ = Σ w_l V_l of the shape of `f` on the weights `weights`, m/√kg.
fn surface_v(weights: &[(usize, f64)], f: &FeMode) -> f64 {
    weights
        .iter()
        .filter_map(|&(node, w)| f.shape.get(node).map(|u| w * u[1]))
        .sum()
}

/// The surface average V̄_k = Σ w_l V_l,k (m/√kg) over `surface` of the tangential amplitude of
/// each m = 0 torsion mode among `modes` (unit modal mass; FE modes of `section` on the mesh
/// `opts` asks for), the same weights as [`support_stiffness`]; `None` for every other mode.
/// The body under such a mode twists by θ = V̄_k / R per unit modal coordinate (the rotation
/// work-conjugate to a moment spread uniformly over the surface).
pub fn torsion_surface_tangential(
    section: &Section,
    mat: &Elastic,
    opts: &FeOptions,
    surface: &Surface,
    modes: &[FeMode],
) -> Result<Vec<Option<f64>>, RingFeError> {
    let weights = weights_on(section, mat, opts, surface)?;
    Ok(modes
        .iter()
        .map(|f| is_torsion(f).then(|| surface_v(&weights, f)))
        .collect())
}

/// The quasi-static torsional compliance, rad/(N·m), that the m = 0 torsion modes among `modes`
/// (FE modes of `section` on the mesh `opts` asks for) add for a moment spread uniformly over
/// `surface` (module docs): Σ V̄_k² / (ω_k² R²), V̄_k = Σ w_l V_l,k the surface average of the
/// unit-modal-mass shape's tangential amplitude, the same weights as [`support_stiffness`].
pub fn modal_torsional_compliance<'a>(
    section: &Section,
    mat: &Elastic,
    opts: &FeOptions,
    surface: &Surface,
    modes: impl IntoIterator<Item = &'a FeMode>,
) -> Result<f64, RingFeError> {
    let weights = weights_on(section, mat, opts, surface)?;
    let r = surface.r_m;
    let sum = modes
        .into_iter()
        .filter(|f| is_torsion(f))
        .map(|f| {
            let v = surface_v(&weights, f);
            let omega = 2.0 * std::f64::consts::PI * f.freq_hz;
            v * v / (omega * omega * r * r)
        })
        .sum();
    Ok(sum)
}

/// The cylinder r = `r_m`, z = `z_min_m`..`z_max_m` of the section where the loads act.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Radius, m.
    pub r_m: f64,
    /// Lower axial bound, m.
    pub z_min_m: f64,
    /// Upper axial bound, m.
    pub z_max_m: f64,
}

/// Three-point Gauss–Legendre abscissae and weights on [−1, 1] (exact for the quadratic edge
/// shape functions).
const GAUSS: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// The nodal weights w_l = ∫ N_l dz / L of `surface` (module docs), by node; [`outside`]
/// when no element edge lies on it.
fn surface_weights(mesh: &Mesh, surface: &Surface) -> Result<Vec<(usize, f64)>, RingFeError> {
    let tol = 1e-9 * surface.r_m.max(1e-3);
    let len = surface.z_max_m - surface.z_min_m;
    let mut w = vec![0.0; mesh.nodes.len()];
    let mut any = false;
    for (rect, nodes) in &mesh.elements {
        // The edge of the element on the cylinder: its inner (ξ = −1) or outer (ξ = +1) side.
        let xi = if (rect.r0 - surface.r_m).abs() <= tol {
            -1.0
        } else if (rect.r1 - surface.r_m).abs() <= tol {
            1.0
        } else {
            continue;
        };
        let inside = rect.z0 >= surface.z_min_m - tol && rect.z1 <= surface.z_max_m + tol;
        if !inside {
            continue;
        }
        any = true;
        let half = 0.5 * (rect.z1 - rect.z0);
        for (eta, gw) in GAUSS {
            let n = element::shape(rect, xi, eta);
            for (l, &node) in nodes.iter().enumerate() {
                w[node] += n[l][0] * gw * half / len;
            }
        }
    }
    if !any {
        return Err(outside(surface));
    }
    Ok(w.into_iter()
        .enumerate()
        .filter(|(_, x)| *x != 0.0)
        .collect())
}

/// Solve harmonic `m`, set `set` of `mesh` (element forms `forms`) for the loads p_c w_l on
/// component c (U, W, V order) of every surface node l, and return the weighted averages
/// (Σ w_l U_l, Σ w_l V_l).
fn solve_at(
    mesh: &Mesh,
    forms: &[element::Forms],
    (m, set): (u32, Set),
    weights: &[(usize, f64)],
    loads: &[(usize, f64)],
) -> Result<(f64, f64), RingFeError> {
    let (map, n) = assemble::dof_map(mesh, set);
    let (mut k, _) = assemble::assemble(mesh, forms, m, &map, n);
    let eigen_err = |source| RingFeError::Eigen {
        harmonic: m,
        source,
    };
    eigen::cholesky(&mut k).map_err(eigen_err)?;
    let mut f = vec![0.0; n];
    for &(node, w) in weights {
        for &(c, p) in loads {
            if let Some(i) = map[3 * node + c] {
                f[i] += w * p;
            }
        }
    }
    eigen::solve(&k, &mut f);
    let avg = |c: usize| -> f64 {
        weights
            .iter()
            .map(|&(node, w)| w * map[3 * node + c].map_or(0.0, |i| f[i]))
            .sum()
    };
    Ok((avg(0), avg(2)))
}

/// The static support stiffness of the clamped body `section` for loads on `surface` (module
/// docs), on the mesh `opts` asks for.
pub fn support_stiffness(
    section: &Section,
    mat: &Elastic,
    opts: &FeOptions,
    surface: &Surface,
) -> Result<SupportStiffness, RingFeError> {
    let mesh = checked_mesh(section, mat, opts)?;
    if mesh.clamped.is_empty() {
        return Err(RingFeError::Free);
    }
    if !(surface.z_max_m > surface.z_min_m && surface.r_m > 0.0) {
        return Err(outside(surface));
    }
    let weights = surface_weights(&mesh, surface)?;
    let d = element::elasticity(mat.youngs_pa, mat.poisson);
    let forms = assemble::forms(&mesh, &d, mat.density_kg_m3);
    // Unit force F = 1 N: +1/2 on U (component 0), −1/2 on V (component 2).
    let (u, v) = solve_at(
        &mesh,
        &forms,
        (1, Set::Full),
        &weights,
        &[(0, 0.5), (2, -0.5)],
    )?;
    let radial_n_per_m = 2.0 / (u - v);
    let (_, vt) = solve_at(&mesh, &forms, (0, Set::Torsional), &weights, &[(2, 1.0)])?;
    let r = surface.r_m;
    Ok(SupportStiffness {
        radial_n_per_m,
        torsional_n_m_per_rad: r * r / vt,
        radius_m: r,
    })
}
