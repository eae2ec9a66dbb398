//! The modes of a run's equations of motion at mean mesh stiffness.
//!
//! Owns: [`MeanModes`], the generalised eigenproblem K̄ φ = λ M φ of the assembled system with
//! every mesh at its mean stiffness and the mesh gradients at t = 0 (the moving ring contact
//! makes the coupled matrices time dependent; t = 0 is the configuration the start is built
//! in), and the modal damping rates σ_k = ζ_k ω_k = φ_kᵀ C φ_k / 2 of the mass-normalised
//! shapes. The highest frequency sets the step size ([`crate::solve::integrate::plan`]); the
//! shapes and rates are the modal basis of the start ([`crate::solve::start`]).
//!
//! Also owns [`mean_mesh_stiffness`] and [`lumped_at_mean_stiffness`]: the mean of the mesh
//! stiffness the simulation integrates (PEM, ISO, table or constant) and the Lin & Parker
//! model at it, so that every modal prediction (rigid-ring modes, the resonance map) and the
//! simulation share one stiffness.

use std::f64::consts::PI;

use crate::model::lumped::LumpedModel;
use crate::model::system::System;
use crate::solve::dynamics::{Dynamics, SolveError};
use crate::solve::inputs::{Caches, InputError, cycle_tables};
use crate::solve::modal;

/// The mean sun–planet and ring–planet mesh stiffnesses (k̄_sp, k̄_rp) (N/m) of `system`'s
/// stiffness model: the means over one mesh cycle of the tables the simulation integrates
/// ([`cycle_tables`]; PEM tables from `caches`).
pub fn mean_mesh_stiffness(system: &System, caches: &Caches) -> Result<(f64, f64), InputError> {
    let (s, r) = cycle_tables(system, caches)?;
    Ok((s.mean(), r.mean()))
}

/// The Lin & Parker (1999) model of `system` (rigid ring) with its mesh springs at
/// [`mean_mesh_stiffness`] (supports, bodies and planet angles as the simulation's).
pub fn lumped_at_mean_stiffness(
    system: &System,
    caches: &Caches,
) -> Result<LumpedModel, InputError> {
    let (k_sp, k_rp) = mean_mesh_stiffness(system, caches)?;
    let mut p = *system.lumped();
    p.k_sp = k_sp;
    p.k_rp = k_rp;
    Ok(LumpedModel::from_params(&p, &system.planets().angles))
}

/// Modal data of a [`Dynamics`] at mean mesh stiffness.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanModes {
    /// Mean stiffness matrix K̄ (N/m), dense row-major n × n: the linear part plus every mesh
    /// at its mean stiffness.
    pub k_mean: Vec<f64>,
    /// Damping matrix C (N s/m) with the mesh dampers, dense row-major.
    pub c_mean: Vec<f64>,
    /// Eigenvalues λ_k = ω_k² (rad²/s²), ascending.
    pub lambdas: Vec<f64>,
    /// Mass-normalised shapes φ_k (φ_kᵀ M φ_k = 1).
    pub shapes: Vec<Vec<f64>>,
    /// Modal decay rates σ_k = φ_kᵀ C φ_k / 2 (1/s); NaN for rigid-body modes
    /// (f < [`modal::RIGID_BODY_HZ`]).
    pub sigma: Vec<f64>,
    /// Natural frequencies (Hz), ascending.
    pub natural_hz: Vec<f64>,
    /// Slowest decay rate min_k σ_k (1/s) of the non-rigid modes (∞ if there are none).
    pub slowest_decay: f64,
}

impl MeanModes {
    /// The modes of `d` at mean stiffness.
    pub fn of(d: &Dynamics) -> Result<Self, SolveError> {
        let n = d.n;
        let (k_mean, c_mean) = d.mean_matrices(0.0);
        let mut m_full = vec![0.0; n * n];
        for i in 0..n {
            m_full[i * n + i] = d.mass[i];
        }
        let (lambdas, shapes) = modal::generalized_eigen(&k_mean, &m_full, n)?;
        let natural_hz: Vec<f64> = lambdas
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * PI))
            .collect();
        let mut slowest = f64::INFINITY;
        let mut sigma = vec![f64::NAN; n];
        for (k, (l, phi)) in lambdas.iter().zip(&shapes).enumerate() {
            if l.sqrt() / (2.0 * PI) < modal::RIGID_BODY_HZ {
                continue;
            }
            let mut s = 0.0;
            for i in 0..n {
                for j in 0..n {
                    s += phi[i] * c_mean[i * n + j] * phi[j];
                }
            }
            sigma[k] = 0.5 * s;
            slowest = slowest.min(0.5 * s);
        }
        Ok(Self {
            k_mean,
            c_mean,
            lambdas,
            shapes,
            sigma,
            natural_hz,
            slowest_decay: slowest,
        })
    }

    /// Highest natural frequency (Hz).
    pub fn max_hz(&self) -> f64 {
        self.natural_hz.iter().copied().fold(0.0, f64::max)
    }
}
