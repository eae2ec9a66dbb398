//! Modal forces of the mesh excitation: which modes of a run's equations the meshes actually
//! drive, and how hard.
//!
//! Owns: [`modal_forces`], the complex modal force P_kl = φ_kᵀ F_l of each mode k of
//! [`MeanModes`] (the simulation's own modal basis at mean mesh stiffness, the ring's contact
//! points at t = 0) under harmonic l of the mesh excitation vector, and the response it
//! predicts at resonance.
//!
//! The excitation is that of the simulation, linearised about the static equilibrium x̄ at
//! mean stiffness (K̄ x̄ = f_ext): mesh j carries the force k_j(τ_j) (g_jᵀ x + e_j(τ_j)) along
//! its full gradient g_j (rigid-body part and, for ring meshes, the ring modes), with
//! τ_j = f_mesh t − γ_j. Its fluctuating part at the static deflection δ̄_j = g_jᵀ x̄ is
//! Σ_l [K_lj δ̄_j + (k e)_lj] e^{i2πl(f_mesh t − γ_j)}, with K_lj and (k e)_lj the complex
//! Fourier coefficients of the cycle table (stiffness, stiffness × transmission error). So
//!
//!   F_l = Σ_j g_j (K_l δ̄_j + (k e)_l) e^{−i2πlγ_j},
//!
//! where the phases γ_j hold the planets' spacing and phasing (tooth-count or in-phase, equal
//! or forced spacing) and the sun–ring relative phase: the selection rules of docs/RING.md §2
//! follow from it (they are the check, not the mechanism). A mode of mass-normalised shape φ_k,
//! natural angular frequency ω_k and decay rate σ_k, driven at resonance l f_mesh = f_k,
//! reaches the modal amplitude |q_k| = |P_kl|/(2 σ_k ω_k); its predicted response is the
//! largest dynamic mesh deflection it causes, max_j |g_jᵀ φ_k| |q_k| (m).

use std::f64::consts::PI;

use crate::solve::dynamics::{Dynamics, SolveError, solve_dense};
use crate::solve::mean_modes::MeanModes;
use crate::solve::modal::RIGID_BODY_HZ;

/// The modal force of one mode under one mesh harmonic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalForce {
    /// Index of the (first) mode in [`MeanModes`] (ascending frequency).
    pub mode: usize,
    /// Modes in its degenerate group ([`DEGENERATE_REL`]).
    pub multiplicity: usize,
    /// Natural frequency f_k (Hz).
    pub frequency_hz: f64,
    /// Mesh harmonic l (≥ 1).
    pub harmonic: u32,
    /// |P_kl| = |φ_kᵀ F_l| (N/√kg; φ mass-normalised), of the group's subspace.
    pub force: f64,
    /// Modal decay rate σ_k (1/s).
    pub sigma: f64,
    /// Predicted largest dynamic mesh deflection at resonance, max_j |g_jᵀ u| with
    /// u = Σ_k φ_k P_kl/(2σ_k ω_k) over the group (m).
    pub response_m: f64,
}

/// Complex Fourier coefficient c_l = (1/n) Σ_i x_i e^{−i2πl i/n} of a periodic table.
fn fourier(x: &[f64], l: u32) -> (f64, f64) {
    let n = x.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let a = -2.0 * PI * f64::from(l) * i as f64 / n;
        re += v * a.cos();
        im += v * a.sin();
    }
    (re / n, im / n)
}

/// A complex vector as its real and imaginary parts.
pub type ComplexVector = (Vec<f64>, Vec<f64>);

/// The excitation vectors F_l (real and imaginary parts), l = 1..=`harmonics`, of `d` about its
/// static equilibrium at mean stiffness (`modes.k_mean`).
pub fn excitation_vectors(
    d: &Dynamics,
    modes: &MeanModes,
    harmonics: u32,
) -> Result<Vec<ComplexVector>, SolveError> {
    let n = d.n();
    let x = solve_dense(&modes.k_mean, d.f_ext(), n)?;
    let mut out = vec![(vec![0.0; n], vec![0.0; n]); harmonics as usize];
    for (j, m) in d.meshes().iter().enumerate() {
        let g = d.mesh_gradient(j, 0.0);
        let delta: f64 = g.iter().map(|&(i, gi)| gi * x[i]).sum();
        let table = &d.cycles()[m.cycle];
        let ke: Vec<f64> = table.k.iter().zip(&table.e).map(|(k, e)| k * e).collect();
        for l in 1..=harmonics {
            let (kr, ki) = fourier(&table.k, l);
            let (er, ei) = fourier(&ke, l);
            let (ar, ai) = (kr * delta + er, ki * delta + ei);
            let ph = -2.0 * PI * f64::from(l) * m.lag;
            let (s, c) = ph.sin_cos();
            let (fr, fi) = (ar * c - ai * s, ar * s + ai * c);
            let (vr, vi) = &mut out[(l - 1) as usize];
            for &(i, gi) in &g {
                vr[i] += gi * fr;
                vi[i] += gi * fi;
            }
        }
    }
    Ok(out)
}

/// Consecutive modes whose frequencies agree to [`DEGENERATE_REL`]: one degenerate subspace
/// (twin pairs of an axisymmetric set), whose basis the eigensolver picks arbitrarily.
pub const DEGENERATE_REL: f64 = 1e-6;

/// The elastic modes of `modes` (f ≥ [`RIGID_BODY_HZ`], σ > 0) in degenerate groups
/// ([`DEGENERATE_REL`]), each group a range of mode indices.
fn groups(modes: &MeanModes) -> Vec<std::ops::Range<usize>> {
    let ok = |k: usize| modes.natural_hz[k] >= RIGID_BODY_HZ && modes.sigma[k] > 0.0;
    let mut out: Vec<std::ops::Range<usize>> = Vec::new();
    for k in (0..modes.natural_hz.len()).filter(|&k| ok(k)) {
        match out.last_mut() {
            Some(r)
                if r.end == k && {
                    let f0 = modes.natural_hz[r.start];
                    (modes.natural_hz[k] - f0).abs() <= DEGENERATE_REL * f0
                } =>
            {
                r.end = k + 1
            }
            _ => out.push(k..k + 1),
        }
    }
    out
}

/// Modal forces and predicted responses of every elastic mode group of `modes` (rigid-body
/// modes, f < [`RIGID_BODY_HZ`], and undamped modes left out; a degenerate group counts as
/// one, with the force |P| = (Σ_k |P_kl|²)^½ of its subspace and the response of the modes'
/// sum) under mesh harmonics 1..=`harmonics`, in the order mode, then harmonic.
pub fn modal_forces(
    d: &Dynamics,
    modes: &MeanModes,
    harmonics: u32,
) -> Result<Vec<ModalForce>, SolveError> {
    let n = d.n();
    let f = excitation_vectors(d, modes, harmonics)?;
    let grads: Vec<Vec<(usize, f64)>> = (0..d.meshes().len())
        .map(|j| d.mesh_gradient(j, 0.0))
        .collect();
    let mut out = Vec::new();
    for r in groups(modes) {
        for (l, (vr, vi)) in (1..=harmonics).zip(&f) {
            // Complex response u = Σ_k φ_k P_k/(2σ_k ω_k) of the group at resonance.
            let (mut ur, mut ui) = (vec![0.0; n], vec![0.0; n]);
            let mut p2 = 0.0;
            for k in r.clone() {
                let phi = &modes.shapes[k];
                let pr: f64 = phi.iter().zip(vr).map(|(p, v)| p * v).sum();
                let pi: f64 = phi.iter().zip(vi).map(|(p, v)| p * v).sum();
                p2 += pr * pr + pi * pi;
                let w = 2.0 * modes.sigma[k] * 2.0 * PI * modes.natural_hz[k];
                for ((r, i), p) in ur.iter_mut().zip(ui.iter_mut()).zip(phi) {
                    *r += p * pr / w;
                    *i += p * pi / w;
                }
            }
            let response_m = grads
                .iter()
                .map(|g| {
                    let a: f64 = g.iter().map(|&(i, gi)| gi * ur[i]).sum();
                    let b: f64 = g.iter().map(|&(i, gi)| gi * ui[i]).sum();
                    a.hypot(b)
                })
                .fold(0.0, f64::max);
            out.push(ModalForce {
                mode: r.start,
                multiplicity: r.len(),
                frequency_hz: modes.natural_hz[r.start],
                harmonic: l,
                force: p2.sqrt(),
                sigma: modes.sigma[r.start],
                response_m,
            });
        }
    }
    Ok(out)
}
