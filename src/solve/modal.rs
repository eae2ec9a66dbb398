//! Modal analysis at mean mesh stiffness: the generalised symmetric eigenproblem K φ = ω² M φ.
//!
//! Owns: the eigen-solution of the lumped model's dense matrices (the kernel is the ring FE's
//! dense route, `model::ring_fe::eigen::dense_generalized`: Cholesky of M, symmetric eigen of
//! L⁻¹ K L⁻ᵀ, both faer, no internal parallelism), the modal energy shares, the Lin & Parker (1999) mode classification
//! (rotational / translational / planet) and the grouping of degenerate frequencies.

use std::f64::consts::PI;

use faer::Mat;

use crate::model::lumped::{Dofs, LumpedModel};
use crate::model::ring_fe::eigen::{self, EigenError};

/// Errors of the modal analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModalError {
    /// The mass matrix is not symmetric positive definite.
    #[error("the mass matrix is not positive definite (a zero or negative mass or inertia?)")]
    MassNotPositiveDefinite,
    /// The eigen-solver did not converge.
    #[error("the symmetric eigen-solver did not converge")]
    NoConvergence,
    /// A matrix had a non-finite entry.
    #[error("non-finite entry in the {0} matrix")]
    NonFinite(&'static str),
}

/// Lin & Parker (1999) mode classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeClass {
    /// Central members only rotate (simple eigenvalue).
    Rotational,
    /// Central members only translate (degenerate pairs).
    Translational,
    /// Central members at rest (multiplicity N − 3).
    Planet,
    /// None of the above (e.g. unequal spacing or a rotating carrier).
    Mixed,
}

impl ModeClass {
    /// Stable lowercase name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Rotational => "rotational",
            Self::Translational => "translational",
            Self::Planet => "planet",
            Self::Mixed => "mixed",
        }
    }
}

/// Kinetic-energy shares of a mode (each mode is mass-normalised, the shares sum to 1).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct EnergyShares {
    /// Translations x, y of carrier, ring and sun.
    pub central_translation: f64,
    /// Rotations u of carrier, ring and sun.
    pub central_rotation: f64,
    /// All planet DOF.
    pub planets: f64,
}

/// One mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Mass-normalised shape φ (φᵀ M φ = 1) in physical coordinates.
    pub shape: Vec<f64>,
    /// Energy shares.
    pub energy: EnergyShares,
}

/// A group of (numerically) equal frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeGroup {
    /// Mean frequency of the group (Hz).
    pub frequency_hz: f64,
    /// Class of the group's subspace.
    pub class: ModeClass,
    /// Number of modes in the group.
    pub multiplicity: usize,
    /// Indices into [`ModalResult::modes`].
    pub modes: Vec<usize>,
}

/// Result of a modal analysis, modes in ascending frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalResult {
    /// Every mode.
    pub modes: Vec<Mode>,
    /// Degenerate groups, ascending.
    pub groups: Vec<ModeGroup>,
}

/// Relative tolerance that groups two frequencies as one degenerate eigenvalue.
pub const DEGENERACY_RTOL: f64 = 1e-6;
/// Frequencies below this (Hz) count as rigid-body modes (grouped as zero).
pub const RIGID_BODY_HZ: f64 = 1e-3;
/// Energy share below which a DOF class counts as at rest.
pub const AT_REST_SHARE: f64 = 1e-8;

/// Solve K φ = ω² M φ for dense symmetric row-major `k` and SPD `m` (n×n).
/// Returns (ω² ascending, mass-normalised shapes as columns of an n×n row-major matrix).
pub fn generalized_eigen(
    k: &[f64],
    m: &[f64],
    n: usize,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), ModalError> {
    if k.iter().any(|v| !v.is_finite()) {
        return Err(ModalError::NonFinite("stiffness"));
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(ModalError::NonFinite("mass"));
    }
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m[i * n + j]);
    let kk = Mat::<f64>::from_fn(n, n, |i, j| k[i * n + j]);
    eigen::dense_generalized(kk, &mm).map_err(|e| match e {
        EigenError::NotPositiveDefinite => ModalError::MassNotPositiveDefinite,
        EigenError::NoConvergence => ModalError::NoConvergence,
    })
}

/// Modal analysis of the lumped model at mean mesh stiffness and carrier speed `omega_c`
/// (rad/s): K − Ω_c² K_Ω is used, the gyroscopic coupling is left out (undamped,
/// non-gyroscopic eigenproblem; exact for Ω_c = 0 as in Lin & Parker 1999).
pub fn analyse(model: &LumpedModel, omega_c: f64) -> Result<ModalResult, ModalError> {
    let n = model.len();
    let mut k = model.stiffness_matrix();
    if omega_c != 0.0 {
        let kc = model.centripetal_matrix();
        for (a, b) in k.iter_mut().zip(&kc) {
            *a -= omega_c * omega_c * b;
        }
    }
    let m = model.mass_matrix();
    let (lambdas, shapes) = generalized_eigen(&k, &m, n)?;
    let modes: Vec<Mode> = lambdas
        .iter()
        .zip(shapes)
        .map(|(&l, shape)| {
            let energy = energy_shares(&shape, &model.mass);
            Mode {
                frequency_hz: l.max(0.0).sqrt() / (2.0 * PI),
                shape,
                energy,
            }
        })
        .collect();
    let groups = group_modes(&modes);
    Ok(ModalResult { modes, groups })
}

/// Kinetic-energy shares e_i = m_i φ_i² by DOF class (diagonal M).
pub fn energy_shares(shape: &[f64], mass: &[f64]) -> EnergyShares {
    let mut e = EnergyShares::default();
    let mut total = 0.0;
    for (i, (&p, &m)) in shape.iter().zip(mass).enumerate() {
        let v = m * p * p;
        total += v;
        if Dofs::is_central(i) {
            if i % 3 == 2 {
                e.central_rotation += v;
            } else {
                e.central_translation += v;
            }
        } else {
            e.planets += v;
        }
    }
    if total > 0.0 {
        e.central_translation /= total;
        e.central_rotation /= total;
        e.planets /= total;
    }
    e
}

/// Classify summed energy shares of a mode subspace (Lin & Parker 1999, §3).
pub fn classify(e: &EnergyShares) -> ModeClass {
    let central = e.central_translation + e.central_rotation;
    if central < AT_REST_SHARE {
        ModeClass::Planet
    } else if e.central_translation < AT_REST_SHARE * central.max(1.0) {
        ModeClass::Rotational
    } else if e.central_rotation < AT_REST_SHARE * central.max(1.0) {
        ModeClass::Translational
    } else {
        ModeClass::Mixed
    }
}

/// Group ascending modes whose frequencies agree to [`DEGENERACY_RTOL`], and classify each group
/// by its whole subspace (any basis of a degenerate subspace gives the same sums).
pub fn group_modes(modes: &[Mode]) -> Vec<ModeGroup> {
    let mut groups: Vec<ModeGroup> = Vec::new();
    for (i, m) in modes.iter().enumerate() {
        let f = m.frequency_hz;
        let joins = groups.last().is_some_and(|g| {
            let last = modes[*g.modes.last().expect("non-empty group")].frequency_hz;
            (f < RIGID_BODY_HZ && last < RIGID_BODY_HZ)
                || (f - last).abs() <= DEGENERACY_RTOL * f.abs().max(last.abs())
        });
        if joins {
            groups.last_mut().expect("checked").modes.push(i);
        } else {
            groups.push(ModeGroup {
                frequency_hz: 0.0,
                class: ModeClass::Mixed,
                multiplicity: 0,
                modes: vec![i],
            });
        }
    }
    for g in &mut groups {
        let mut e = EnergyShares::default();
        let mut f = 0.0;
        for &i in &g.modes {
            e.central_translation += modes[i].energy.central_translation;
            e.central_rotation += modes[i].energy.central_rotation;
            e.planets += modes[i].energy.planets;
            f += modes[i].frequency_hz;
        }
        g.multiplicity = g.modes.len();
        g.frequency_hz = f / g.multiplicity as f64;
        if g.frequency_hz < RIGID_BODY_HZ {
            g.frequency_hz = 0.0;
        }
        g.class = classify(&e);
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_dof_textbook() {
        // m = diag(1, 1), k = [[2, −1], [−1, 2]]: ω² = 1, 3.
        let (l, s) = generalized_eigen(&[2.0, -1.0, -1.0, 2.0], &[1.0, 0.0, 0.0, 1.0], 2).unwrap();
        assert!((l[0] - 1.0).abs() < 1e-12 && (l[1] - 3.0).abs() < 1e-12);
        let norm: f64 = s[0].iter().map(|v| v * v).sum();
        assert!((norm - 1.0).abs() < 1e-12);
    }

    /// Lin & Parker (1999) §3: planet modes (N ≥ 4) leave the central members at rest, so their
    /// frequencies are those of one planet on its mesh and bearing springs with the central
    /// members held: a 3×3 problem independent of N.
    #[test]
    fn planet_modes_equal_the_3x3_subproblem() {
        use crate::model::lumped::add_rank_one;
        let sys = crate::model::samples::lin_parker_1999(4);
        let full = LumpedModel::new(&sys);
        // Sub-problem on (ζ, η, u) of planet 1, everything else fixed.
        let p = full.dofs.planet(0);
        let mut k = vec![0.0; 9];
        let local = |g: &[(usize, f64)]| -> Vec<(usize, f64)> {
            g.iter()
                .filter(|(i, _)| (p..p + 3).contains(i))
                .map(|&(i, c)| (i - p, c))
                .collect()
        };
        for s in &full.supports {
            add_rank_one(&mut k, 3, s.k, &local(&s.g));
        }
        for m in full.meshes.iter().filter(|m| m.planet == 0) {
            add_rank_one(&mut k, 3, m.k_mean, &local(&m.g));
        }
        let mass = [
            full.mass[p],
            0.0,
            0.0,
            0.0,
            full.mass[p + 1],
            0.0,
            0.0,
            0.0,
            full.mass[p + 2],
        ];
        let (l, _) = generalized_eigen(&k, &mass, 3).unwrap();
        let sub: Vec<f64> = l.iter().map(|v| v.sqrt() / (2.0 * PI)).collect();
        for n in [4, 5, 6] {
            let res = analyse(
                &LumpedModel::new(&crate::model::samples::lin_parker_1999(n)),
                0.0,
            )
            .unwrap();
            let planet: Vec<&ModeGroup> = res
                .groups
                .iter()
                .filter(|g| g.class == ModeClass::Planet)
                .collect();
            assert_eq!(planet.len(), 3, "N = {n}");
            for (g, f) in planet.iter().zip(&sub) {
                assert_eq!(g.multiplicity, n - 3);
                assert!(
                    ((g.frequency_hz - f) / f).abs() < 1e-9,
                    "N={n}: {} vs {f}",
                    g.frequency_hz
                );
            }
        }
    }

    #[test]
    fn non_spd_mass_is_an_error() {
        let e = generalized_eigen(&[1.0, 0.0, 0.0, 1.0], &[1.0, 0.0, 0.0, 0.0], 2).unwrap_err();
        assert_eq!(e, ModalError::MassNotPositiveDefinite);
    }
}
