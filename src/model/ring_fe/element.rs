//! The 9-node Lagrangian axisymmetric solid element with one circumferential harmonic m
//! (Wilson 1965; Zienkiewicz & Taylor vol. 2, Fourier analysis of axisymmetric solids).
//!
//! Element of the rectangle [r0, r1] × [z0, z1] (every element of the ring mesh is an
//! axis-aligned rectangle, so the Jacobian is the constant diagonal (Δr/2, Δz/2)). Local node
//! i = a + 3 b sits at ξ = a − 1, η = b − 1 (a, b ∈ {0, 1, 2}; ξ along r, η along z); its
//! shape function is the product of 1-D quadratic Lagrange polynomials. Node DOF order
//! (U, W, V): the symmetric set u_r = U cos mθ, u_z = W cos mθ, u_θ = V sin mθ.
//!
//! Strains (engineering shear), with cos mθ for the first four and sin mθ for the last two:
//! ε_r = U,r; ε_z = W,z; ε_θ = (U + mV)/r; γ_rz = U,z + W,r; γ_rθ = V,r − V/r − mU/r;
//! γ_zθ = V,z − mW/r. The element matrices are returned without the circumferential factor
//! c_m (∫ cos² mθ dθ = 2π for m = 0, π for m ≥ 1), which the assembly applies.

use nalgebra::{SMatrix, SVector};

/// Nodes per element.
pub const NODES: usize = 9;
/// DOF per element (3 per node).
pub const DOF: usize = 27;

/// Element stiffness (27 × 27) without c_m.
pub type ElemK = SMatrix<f64, DOF, DOF>;
/// Element scalar mass ∫ ρ N_i N_j r dr dz (9 × 9), without c_m; the same for U, W and V.
pub type ElemM = SMatrix<f64, NODES, NODES>;

/// Three-point Gauss–Legendre abscissae on [−1, 1].
const GAUSS_X: [f64; 3] = [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4];
/// Three-point Gauss–Legendre weights.
const GAUSS_W: [f64; 3] = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];

/// An axis-aligned rectangular element, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Inner radius, m.
    pub r0: f64,
    /// Outer radius, m.
    pub r1: f64,
    /// Lower axial bound, m.
    pub z0: f64,
    /// Upper axial bound, m.
    pub z1: f64,
}

/// 1-D quadratic Lagrange polynomials on ξ = −1, 0, 1 and their derivatives.
fn lagrange(x: f64) -> ([f64; 3], [f64; 3]) {
    (
        [0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)],
        [x - 0.5, -2.0 * x, x + 0.5],
    )
}

/// Shape functions N_i and their derivatives ∂N_i/∂r, ∂N_i/∂z at (ξ, η) of `e`.
pub fn shape(e: &Rect, xi: f64, eta: f64) -> [[f64; 3]; NODES] {
    let (lr, dlr) = lagrange(xi);
    let (lz, dlz) = lagrange(eta);
    let (jr, jz) = (2.0 / (e.r1 - e.r0), 2.0 / (e.z1 - e.z0));
    let mut out = [[0.0; 3]; NODES];
    for b in 0..3 {
        for a in 0..3 {
            out[a + 3 * b] = [lr[a] * lz[b], dlr[a] * lz[b] * jr, lr[a] * dlz[b] * jz];
        }
    }
    out
}

/// Natural coordinates (ξ, η) of the point (r, z) in `e`.
pub fn natural(e: &Rect, r: f64, z: f64) -> (f64, f64) {
    (
        (2.0 * r - e.r0 - e.r1) / (e.r1 - e.r0),
        (2.0 * z - e.z0 - e.z1) / (e.z1 - e.z0),
    )
}

/// The 3-D isotropic elasticity matrix for strains (ε_r, ε_z, ε_θ, γ_rz, γ_rθ, γ_zθ), Pa.
pub fn elasticity(youngs_pa: f64, poisson: f64) -> SMatrix<f64, 6, 6> {
    let lam = youngs_pa * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
    let mu = youngs_pa / (2.0 * (1.0 + poisson));
    let mut d = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            d[(i, j)] = if i == j { lam + 2.0 * mu } else { lam };
        }
        d[(i + 3, i + 3)] = mu;
    }
    d
}

/// The strain–displacement matrix B (6 × 27) at radius `r` for the shape values `n`.
fn b_matrix(n: &[[f64; 3]; NODES], r: f64, m: f64) -> SMatrix<f64, 6, DOF> {
    let mut b = SMatrix::<f64, 6, DOF>::zeros();
    for (i, &[ni, nr, nz]) in n.iter().enumerate() {
        let (u, w, v) = (3 * i, 3 * i + 1, 3 * i + 2);
        b[(0, u)] = nr;
        b[(1, w)] = nz;
        b[(2, u)] = ni / r;
        b[(2, v)] = m * ni / r;
        b[(3, u)] = nz;
        b[(3, w)] = nr;
        b[(4, u)] = -m * ni / r;
        b[(4, v)] = nr - ni / r;
        b[(5, w)] = -m * ni / r;
        b[(5, v)] = nz;
    }
    b
}

/// The element's matrices for every harmonic at once. B is affine in m (B = B₀ + m B₁: m enters
/// ε_θ, γ_rθ and γ_zθ linearly, see the module doc), so
/// K(m) = ∫∫ Bᵀ D B r dr dz = K₀ + m K₁ + m² K₂ with K₀ = ∫ B₀ᵀ D B₀, K₁ = ∫ (B₀ᵀ D B₁ + B₁ᵀ D B₀),
/// K₂ = ∫ B₁ᵀ D B₁; the mass does not depend on m. Computed once per element and mesh, they
/// turn the assembly of each harmonic into sums (3 × 3 Gauss; without c_m).
#[derive(Debug, Clone, PartialEq)]
pub struct Forms {
    /// K₀ (the m⁰ part of the stiffness).
    pub k0: ElemK,
    /// K₁ (the m¹ part).
    pub k1: ElemK,
    /// K₂ (the m² part).
    pub k2: ElemK,
    /// Scalar mass ∫∫ ρ N Nᵀ r dr dz.
    pub mass: ElemM,
}

impl Forms {
    /// The stiffness of harmonic `m`: K₀ + m K₁ + m² K₂.
    pub fn k(&self, m: u32) -> ElemK {
        let mf = f64::from(m);
        self.k0 + self.k1 * mf + self.k2 * (mf * mf)
    }
}

/// The [`Forms`] of `e`.
pub fn forms(e: &Rect, d: &SMatrix<f64, 6, 6>, density_kg_m3: f64) -> Forms {
    let det = 0.25 * (e.r1 - e.r0) * (e.z1 - e.z0);
    let mut f = Forms {
        k0: ElemK::zeros(),
        k1: ElemK::zeros(),
        k2: ElemK::zeros(),
        mass: ElemM::zeros(),
    };
    for (gx, wx) in GAUSS_X.iter().zip(GAUSS_W) {
        for (gy, wy) in GAUSS_X.iter().zip(GAUSS_W) {
            let n = shape(e, *gx, *gy);
            let r = 0.5 * (e.r0 + e.r1) + 0.5 * gx * (e.r1 - e.r0);
            let w = wx * wy * det * r;
            let b0 = b_matrix(&n, r, 0.0);
            let b1 = b_matrix(&n, r, 1.0) - b0;
            let (db0, db1) = (d * b0, d * b1);
            f.k0 += b0.transpose() * db0 * w;
            f.k1 += (b0.transpose() * db1 + b1.transpose() * db0) * w;
            f.k2 += b1.transpose() * db1 * w;
            let nv = SVector::<f64, NODES>::from_fn(|i, _| n[i][0]);
            f.mass += nv * nv.transpose() * (w * density_kg_m3);
        }
    }
    f
}

/// Stiffness ∫∫ Bᵀ D B r dr dz and scalar mass ∫∫ ρ N Nᵀ r dr dz of `e` for harmonic `m`
/// (3 × 3 Gauss; without the circumferential factor c_m), from its [`Forms`] (the tests'
/// element-level oracle; assembly sums the forms directly).
#[cfg(test)]
pub fn matrices(e: &Rect, m: u32, d: &SMatrix<f64, 6, 6>, density_kg_m3: f64) -> (ElemK, ElemM) {
    let f = forms(e, d, density_kg_m3);
    (f.k(m), f.mass)
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: Rect = Rect {
        r0: 0.2,
        r1: 0.23,
        z0: -0.01,
        z1: 0.03,
    };

    /// The mass integrates the element's volume per radian: Σ_ij M_ij = ρ ∫∫ r dr dz exactly
    /// (3-point Gauss is exact for the linear-in-r integrand; 1e-12 is round-off).
    #[test]
    fn mass_sums_to_the_section_moment() {
        let d = elasticity(210e9, 0.3);
        let (_, m) = matrices(&E, 3, &d, 7850.0);
        let exact = 7850.0 * 0.5 * (E.r1 * E.r1 - E.r0 * E.r0) * (E.z1 - E.z0);
        assert!((m.sum() / exact - 1.0).abs() < 1e-12);
    }

    /// Rigid motions carry no strain energy: axial translation (m = 0: W = 1), rotation about
    /// the axis (m = 0: V = r), translation along x (m = 1: U = 1, V = −1) and tilt about y
    /// (m = 1: U = z, W = −r, V = −z). The field is quadratic at most, so the 9-node element
    /// represents it exactly; 1e-9 of ‖K‖ is round-off.
    #[test]
    fn rigid_motions_are_strain_free() {
        let d = elasticity(210e9, 0.3);
        let coords: Vec<(f64, f64)> = (0..NODES)
            .map(|i| {
                let (a, b) = (i % 3, i / 3);
                (
                    E.r0 + 0.5 * (a as f64) * (E.r1 - E.r0),
                    E.z0 + 0.5 * (b as f64) * (E.z1 - E.z0),
                )
            })
            .collect();
        type Field = fn(f64, f64) -> [f64; 3];
        let cases: [(u32, Field); 4] = [
            (0, |_, _| [0.0, 1.0, 0.0]),
            (0, |r, _| [0.0, 0.0, r]),
            (1, |_, _| [1.0, 0.0, -1.0]),
            (1, |r, z| [z, -r, -z]),
        ];
        for (m, f) in cases {
            let (k, _) = matrices(&E, m, &d, 7850.0);
            let u = SVector::<f64, DOF>::from_fn(|i, _| {
                let (r, z) = coords[i / 3];
                f(r, z)[i % 3]
            });
            let f = k * u;
            assert!(
                f.norm() < 1e-9 * k.norm() * u.norm(),
                "m = {m}: {}",
                f.norm()
            );
        }
    }

    /// K₀ + m K₁ + m² K₂ is the stiffness integrated with B(m) directly (the affine split of
    /// B is exact; 1e-12 of the norm is round-off of sums of 9 Gauss points).
    #[test]
    fn stiffness_forms_equal_the_direct_integral() {
        let d = elasticity(210e9, 0.3);
        let f = forms(&E, &d, 7850.0);
        let det = 0.25 * (E.r1 - E.r0) * (E.z1 - E.z0);
        for m in [0u32, 1, 4, 10] {
            let mut k = ElemK::zeros();
            for (gx, wx) in GAUSS_X.iter().zip(GAUSS_W) {
                for (gy, wy) in GAUSS_X.iter().zip(GAUSS_W) {
                    let n = shape(&E, *gx, *gy);
                    let r = 0.5 * (E.r0 + E.r1) + 0.5 * gx * (E.r1 - E.r0);
                    let b = b_matrix(&n, r, f64::from(m));
                    k += b.transpose() * (d * b) * (wx * wy * det * r);
                }
            }
            let diff = (f.k(m) - k).norm();
            assert!(
                diff <= 1e-12 * k.norm(),
                "m = {m}: {diff:e} of {:e}",
                k.norm()
            );
        }
    }
}
