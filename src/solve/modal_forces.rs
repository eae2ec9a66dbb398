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
//!
//! The amplitudes are physical: a table x(τ) is x̄ + Σ_l Re(X_l e^{i2πlτ}), X_l = 2 c_l
//! ([`amplitude`]); the mesh error's harmonics (`errors.*_mesh`) are added to the table's
//! transmission error sample by sample, the meshing-impact force's harmonics (`mesh.meshing_impact`)
//! are added to the force, and the mesh damper acts on the error's rate, so the full excitation
//! at circular frequency ω is F_l = −Σ_j g_j (K_l δ̄_j + (k e)_l + I_l + iω c_j E_l)
//! e^{−i2πlγ_j}. Runout sinusoids at body frequencies are not mesh harmonics and are not in
//! the map.
//!
//! **Separation.** A mesh stays in contact while its compression g_jᵀ x + e_j is positive; the
//! linear model holds only there. [`mesh_response`] solves the steady linear response of all
//! modes together at one speed, (K̄ − ω_l²M + iω_l C̄) X_l = F_l, and
//! [`MeshResponse::opening`] is its largest swing below the static deflection as a share of
//! it: ≥ 1 predicts contact loss, where the resonance's peak leaves the linear map (the mean
//! stiffness falls and the peak bends to lower speed with a jump; Kahraman & Singh,
//! "Non-linear dynamics of a spur gear pair", Journal of Sound and Vibration 142, 1990). The
//! parametric terms K_l X (the stiffness fluctuation acting on the dynamic response) are left
//! out, so the opening is that of the linearised excitation.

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

/// Physical complex amplitude X_l = 2 c_l of harmonic l ≥ 1 of a real periodic sequence,
/// c_l = (1/n) Σ_i x_i e^{−i2πl i/n}: x(τ) = x̄ + Σ_l Re(X_l e^{i2πlτ}).
fn amplitude(x: &[f64], l: u32) -> (f64, f64) {
    let n = x.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let a = -2.0 * PI * f64::from(l) * i as f64 / n;
        re += v * a.cos();
        im += v * a.sin();
    }
    (2.0 * re / n, 2.0 * im / n)
}

/// A complex vector as its real and imaginary parts.
pub type ComplexVector = (Vec<f64>, Vec<f64>);

/// Samples per mesh cycle and per harmonic of a constant (one-sample) table.
const SAMPLES_PER_HARMONIC: usize = 64;

/// One mesh's excitation, in the amplitudes of [`amplitude`] per harmonic l = 1..=L.
#[derive(Debug, Clone, PartialEq)]
struct MeshPhasors {
    /// Full gradient g_j at t = 0 (rigid bodies and ring modes).
    g: Vec<(usize, f64)>,
    /// Lag γ_j (mesh cycles).
    lag: f64,
    /// Mesh damping c_j (N s/m).
    c: f64,
    /// Static deflection δ̄_j = g_jᵀ x̄ (m).
    static_m: f64,
    /// K_l δ̄_j + (k e)_l plus the meshing-impact force's harmonic (N), per harmonic.
    force: Vec<(f64, f64)>,
    /// E_l, the error's amplitude (m), per harmonic.
    error: Vec<(f64, f64)>,
}

/// Stiffness and error samples of mesh `j` over one mesh cycle: the cycle table's own samples,
/// or [`SAMPLES_PER_HARMONIC`] per harmonic for a constant (one-sample) table, whose single
/// sample would alias every harmonic onto the mean; the mesh error's harmonics added to the
/// table's transmission error.
fn cycle_samples(d: &Dynamics, j: usize, harmonics: u32) -> (Vec<f64>, Vec<f64>) {
    let m = &d.meshes()[j];
    let table = &d.cycles()[m.cycle];
    let err = &m.mesh_error;
    let top = (harmonics as usize).max(err.amplitude.len());
    let n = if table.k.len() > 1 {
        table.k.len()
    } else {
        SAMPLES_PER_HARMONIC * top
    };
    (0..n)
        .map(|i| {
            let tau = i as f64 / n as f64;
            let (k, e, _) = table.eval(tau);
            (k, e + err.eval(tau).0)
        })
        .unzip()
}

/// Every mesh's excitation about the static equilibrium x̄ at mean stiffness (K̄ x̄ = f_ext),
/// harmonics l = 1..=L: computed once per system ([`Excitation::new`]) and shared by the modal
/// forces, the frequency-domain responses at any speed and the carrier-frame branch ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct Excitation {
    meshes: Vec<MeshPhasors>,
    harmonics: u32,
}

impl Excitation {
    /// The excitation of `d` about its static equilibrium at the mean stiffness of `modes`, for
    /// mesh harmonics 1..=`harmonics`.
    pub fn new(d: &Dynamics, modes: &MeanModes, harmonics: u32) -> Result<Self, SolveError> {
        Ok(Self {
            meshes: mesh_phasors(d, modes, harmonics)?,
            harmonics,
        })
    }

    /// Highest mesh harmonic L.
    pub fn harmonics(&self) -> u32 {
        self.harmonics
    }
}

/// [`Excitation`]'s per-mesh parts.
fn mesh_phasors(
    d: &Dynamics,
    modes: &MeanModes,
    harmonics: u32,
) -> Result<Vec<MeshPhasors>, SolveError> {
    let x = solve_dense(&modes.k_mean, d.f_ext(), d.n())?;
    Ok((0..d.meshes().len())
        .map(|j| {
            let m = &d.meshes()[j];
            let g = d.mesh_gradient(j, 0.0);
            let static_m: f64 = g.iter().map(|&(i, gi)| gi * x[i]).sum();
            let (k, e) = cycle_samples(d, j, harmonics);
            let ke: Vec<f64> = k.iter().zip(&e).map(|(k, e)| k * e).collect();
            let force = (1..=harmonics)
                .map(|l| {
                    let (kr, ki) = amplitude(&k, l);
                    let (er, ei) = amplitude(&ke, l);
                    // Meshing impact a_h cos 2πhτ + b_h sin 2πhτ: amplitude a_h − i b_h.
                    let (ia, ib) = m.impact.get((l - 1) as usize).copied().unwrap_or_default();
                    (kr * static_m + er + ia, ki * static_m + ei - ib)
                })
                .collect();
            let error = (1..=harmonics).map(|l| amplitude(&e, l)).collect();
            MeshPhasors {
                g,
                lag: m.lag,
                c: m.c,
                static_m,
                force,
                error,
            }
        })
        .collect())
}

/// The excitation vector F_l at circular frequency `w` (rad/s) of harmonic l:
/// F_l = −Σ_j g_j (K_l δ̄_j + (k e)_l + i w c_j E_l) e^{−i2πlγ_j} (N).
fn excitation(ph: &[MeshPhasors], n: usize, l: u32, w: f64) -> ComplexVector {
    let (mut vr, mut vi) = (vec![0.0; n], vec![0.0; n]);
    let h = (l - 1) as usize;
    for m in ph {
        let ((fr, fi), (er, ei)) = (m.force[h], m.error[h]);
        let (ar, ai) = (fr - w * m.c * ei, fi + w * m.c * er);
        let (s, c) = (-2.0 * PI * f64::from(l) * m.lag).sin_cos();
        let (pr, pi) = (ar * c - ai * s, ar * s + ai * c);
        for &(i, gi) in &m.g {
            vr[i] -= gi * pr;
            vi[i] -= gi * pi;
        }
    }
    (vr, vi)
}

/// The excitation vectors F_l, l = 1..=L, of `exc` ([`excitation`]), each at the circular
/// frequency 2π l f_mesh of the speed `d` was built for (the frequency enters only through the
/// mesh damper's term on the error).
pub fn excitation_vectors(d: &Dynamics, exc: &Excitation) -> Vec<ComplexVector> {
    (1..=exc.harmonics)
        .map(|l| excitation(&exc.meshes, d.n(), l, 2.0 * PI * f64::from(l) * d.f_mesh()))
        .collect()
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
/// sum) under the mesh harmonics of `exc`, in the order mode, then harmonic. The excitation
/// is taken at the resonance, l f_mesh = f_k (its mesh-damping term is frequency dependent).
pub fn modal_forces(d: &Dynamics, modes: &MeanModes, exc: &Excitation) -> Vec<ModalForce> {
    let n = d.n();
    let ph = &exc.meshes;
    let mut out = Vec::new();
    for r in groups(modes) {
        let w_k = 2.0 * PI * modes.natural_hz[r.start];
        for l in 1..=exc.harmonics {
            let (vr, vi) = excitation(ph, n, l, w_k);
            // Complex response u = Σ_k φ_k P_k/(2σ_k ω_k) of the group at resonance.
            let (mut ur, mut ui) = (vec![0.0; n], vec![0.0; n]);
            let mut p2 = 0.0;
            for k in r.clone() {
                let phi = &modes.shapes[k];
                let pr: f64 = phi.iter().zip(&vr).map(|(p, v)| p * v).sum();
                let pi: f64 = phi.iter().zip(&vi).map(|(p, v)| p * v).sum();
                p2 += pr * pr + pi * pi;
                let w = 2.0 * modes.sigma[k] * 2.0 * PI * modes.natural_hz[k];
                for ((r, i), p) in ur.iter_mut().zip(ui.iter_mut()).zip(phi) {
                    *r += p * pr / w;
                    *i += p * pi / w;
                }
            }
            let response_m = ph
                .iter()
                .map(|m| {
                    let a: f64 = m.g.iter().map(|&(i, gi)| gi * ur[i]).sum();
                    let b: f64 = m.g.iter().map(|&(i, gi)| gi * ui[i]).sum();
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
    out
}

/// The linear steady response of every mesh to the mesh excitation at one speed: the
/// frequency-domain solution of all modes together, (K̄ − ω_l²M + iω_l C̄) X_l = F_l at
/// ω_l = 2π l f_mesh, l = 1..=L, and each mesh's deflection δ_j(τ) = δ̄_j +
/// Σ_l Re((g_jᵀ X_l + E_jl e^{−i2πlγ_j}) e^{i2πlτ}).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshResponse {
    /// Static deflection δ̄_j of each mesh (m).
    pub static_m: Vec<f64>,
    /// Complex amplitude of each mesh's deflection per harmonic, `[mesh][l − 1]` (m).
    pub amplitude_m: Vec<Vec<(f64, f64)>>,
    /// Complex amplitude per harmonic of the ring modes' radial displacement at the rim probe,
    /// Σ_k probe_k X_k,l, `[l − 1]` (m; empty for a rigid ring). The ring body's translation
    /// seen at the probe, which the carrier's turn modulates, is not in it.
    pub rim_m: Vec<(f64, f64)>,
}

/// Samples per mesh cycle and harmonic at which [`MeshResponse::opening`] looks for the least
/// compression.
const OPENING_SAMPLES: usize = 64;

impl MeshResponse {
    /// Largest (δ̄_j − min_τ δ_j(τ)) / δ̄_j over the meshes in compression: the dynamic
    /// swing below the static deflection as a share of it (1); ≥ 1 means the linear response
    /// opens the mesh, so contact loss is predicted (module docs, "Separation").
    pub fn opening(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for (amps, &s) in self.amplitude_m.iter().zip(&self.static_m) {
            if s <= 0.0 {
                continue;
            }
            let swing = harmonic_samples(amps).map(|x| -x).fold(0.0, f64::max);
            worst = worst.max(swing / s);
        }
        worst
    }

    /// Peak-to-peak over a mesh cycle of the ring modes' rim-probe displacement
    /// [`Self::rim_m`] (m; 0 for a rigid ring).
    pub fn rim_p2p_m(&self) -> f64 {
        let (lo, hi) = harmonic_samples(&self.rim_m)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        if hi >= lo { hi - lo } else { 0.0 }
    }
}

/// Σ_l Re(A_l e^{i2πlτ}) of the harmonic amplitudes `amps` (`[l − 1]`) at
/// [`OPENING_SAMPLES`] instants per harmonic of one mesh cycle τ ∈ [0, 1).
fn harmonic_samples(amps: &[(f64, f64)]) -> impl Iterator<Item = f64> + '_ {
    let n = OPENING_SAMPLES * amps.len().max(1);
    (0..n).map(move |i| {
        let tau = i as f64 / n as f64;
        amps.iter()
            .enumerate()
            .map(|(h, &(re, im))| {
                let (sn, cs) = (2.0 * PI * (h + 1) as f64 * tau).sin_cos();
                re * cs - im * sn
            })
            .sum::<f64>()
    })
}

/// [`MeshResponse`] of `d` under `exc` at mesh frequency `f_mesh_hz` (the matrices of
/// `modes`: mean stiffness, the gyroscopic terms at the speed `d` was built for).
pub fn mesh_response(
    d: &Dynamics,
    modes: &MeanModes,
    exc: &Excitation,
    f_mesh_hz: f64,
) -> Result<MeshResponse, SolveError> {
    let n = d.n();
    let ph = &exc.meshes;
    let mut amplitude_m = vec![Vec::with_capacity(exc.harmonics as usize); ph.len()];
    let mut rim_m = Vec::new();
    for l in 1..=exc.harmonics {
        let w = 2.0 * PI * f64::from(l) * f_mesh_hz;
        let (fr, fi) = excitation(ph, n, l, w);
        let x = solve_harmonic(d, modes, w, &fr, &fi)?;
        if let Some(r) = d.ring() {
            let at = |off: usize| -> f64 {
                (0..r.modes.len())
                    .map(|k| r.probe(k) * x[off + r.first + k])
                    .sum()
            };
            rim_m.push((at(0), at(n)));
        }
        for (m, out) in ph.iter().zip(&mut amplitude_m) {
            let (er, ei) = m.error[(l - 1) as usize];
            let (s, c) = (-2.0 * PI * f64::from(l) * m.lag).sin_cos();
            let (mut dr, mut di) = (er * c - ei * s, er * s + ei * c);
            for &(i, gi) in &m.g {
                dr += gi * x[i];
                di += gi * x[i + n];
            }
            out.push((dr, di));
        }
    }
    Ok(MeshResponse {
        static_m: ph.iter().map(|m| m.static_m).collect(),
        amplitude_m,
        rim_m,
    })
}

/// (K̄ − w²M + iwC̄) X = F in the real 2n form [[K̄ − w²M, −wC̄], [wC̄, K̄ − w²M]] [X_r; X_i]
/// = [F_r; F_i]; returns [X_r; X_i].
fn solve_harmonic(
    d: &Dynamics,
    modes: &MeanModes,
    w: f64,
    fr: &[f64],
    fi: &[f64],
) -> Result<Vec<f64>, SolveError> {
    let n = d.n();
    let mut a = vec![0.0; 4 * n * n];
    for i in 0..n {
        for j in 0..n {
            let m = if i == j { w * w * d.mass()[i] } else { 0.0 };
            let kd = modes.k_mean[i * n + j] - m;
            let wc = w * modes.c_mean[i * n + j];
            a[i * 2 * n + j] = kd;
            a[(i + n) * 2 * n + j + n] = kd;
            a[i * 2 * n + j + n] = -wc;
            a[(i + n) * 2 * n + j] = wc;
        }
    }
    let b: Vec<f64> = fr.iter().chain(fi).copied().collect();
    solve_dense(&a, &b, 2 * n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;
    use crate::solve::inputs::Caches;

    /// The single-mode prediction against the frequency-domain solution of all modes: at
    /// l f_mesh = f_k the modal coordinate of the full solution, q_k = φ_kᵀ M X, against the
    /// map's |P_k|/(2σ_k ω_k), for the 12 rows the map ranks highest (flexible ring, N = 3, PEM
    /// stiffness: the ring coupling and the gyroscopic terms make C non-proportional). Measured:
    /// 10 of the 12 within 0.8 %; mode 35 under l = 1 is +11.5 %, its neighbour mode 34
    /// (4550 Hz against 4937 Hz) being driven 2.2 times harder by that harmonic and leaking in
    /// through the off-diagonal damping φ_jᵀ C φ_k. Bounds: every row within 15 % (that
    /// neighbour's leak), the median within 1 %; a lost factor of 2 in the amplitudes fails both.
    #[test]
    fn single_mode_response_is_the_full_solution_at_resonance() {
        let sys = samples::paper_l_ring_with(&[("ring.model", "\"modal\"")]);
        let d = crate::solve::run::equations(&sys, &Caches::new()).unwrap();
        let modes = MeanModes::of(&d).unwrap();
        let n = d.n();
        let exc = Excitation::new(&d, &modes, 2).unwrap();
        let mut forces = modal_forces(&d, &modes, &exc);
        forces.retain(|f| f.multiplicity == 1);
        forces.sort_by(|a, b| b.response_m.total_cmp(&a.response_m));
        let mut devs = Vec::new();
        for f in forces.iter().take(12) {
            let w = 2.0 * PI * f.frequency_hz;
            let (fr, fi) = excitation(&exc.meshes, n, f.harmonic, w);
            let x = solve_harmonic(&d, &modes, w, &fr, &fi).unwrap();
            let phi = &modes.shapes[f.mode];
            let proj =
                |off: usize| -> f64 { (0..n).map(|i| phi[i] * d.mass()[i] * x[i + off]).sum() };
            let full = proj(0).hypot(proj(n));
            let single = f.force / (2.0 * f.sigma * w);
            let dev = full / single - 1.0;
            assert!(
                dev.abs() < 0.15,
                "mode {} l {} at {:.2} Hz: full {full:e} vs single {single:e} ({dev:+.4})",
                f.mode,
                f.harmonic,
                f.frequency_hz
            );
            devs.push(dev.abs());
        }
        devs.sort_by(f64::total_cmp);
        assert!(
            devs[devs.len() / 2] < 0.01,
            "median {:.4}",
            devs[devs.len() / 2]
        );
    }

    /// The amplitude of a sampled cosine and sine is their physical amplitude: A cos 2πlτ gives
    /// X_l = A, A sin 2πlτ gives −iA (x = Re(X e^{i2πlτ})), to round-off.
    #[test]
    fn amplitude_is_physical() {
        let n = 64;
        let c: Vec<f64> = (0..n)
            .map(|i| 3.0 * (2.0 * PI * 2.0 * i as f64 / n as f64).cos())
            .collect();
        let s: Vec<f64> = (0..n)
            .map(|i| 0.5 * (2.0 * PI * i as f64 / n as f64).sin())
            .collect();
        let (cr, ci) = amplitude(&c, 2);
        let (sr, si) = amplitude(&s, 1);
        assert!((cr - 3.0).abs() < 1e-12 && ci.abs() < 1e-12);
        assert!(sr.abs() < 1e-12 && (si + 0.5).abs() < 1e-12);
    }
}
