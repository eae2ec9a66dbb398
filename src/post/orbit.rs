//! What kind of steady state a run reached: period-k, quasi-periodic or chaotic, from its
//! Poincaré samples (one state sample per excitation period).
//!
//! **Period.** The samples x_0, x_1, … (each a vector of channels) repeat with period k when
//! max_i |x_{i+k} − x_i| ≤ `rel_tol` · s for every channel, s being that channel's scale (the
//! caller's measure of the full-rate signal's size, e.g. its peak-to-peak over the steady
//! window). The smallest such k ≤ `max_period` is the period; k = 1 is a response at the
//! excitation period itself, k ≥ 2 a subharmonic.
//!
//! **Chaos.** A sequence that repeats with no k ≤ `max_period` is tested with the 0–1 test for
//! chaos in its correlation form with the modified mean square displacement (Gottwald &
//! Melbourne, "On the implementation of the 0–1 test for chaos", SIAM J. Appl. Dyn. Syst. 8,
//! 129–145, 2009; the test itself: Gottwald & Melbourne, "A new test for chaos in deterministic
//! systems", Proc. R. Soc. Lond. A 460, 603–611, 2004). For the observable φ_j (the first
//! channel) and a frequency c ∈ (π/5, 4π/5):
//!
//! - p_c(n) = Σ_{j<n} φ_j cos(j c), q_c(n) = Σ_{j<n} φ_j sin(j c);
//! - M_c(n) = mean over j of [p_c(j+n) − p_c(j)]² + [q_c(j+n) − q_c(j)]², n = 1..n_cut,
//!   n_cut = N/10, the mean over j < N − n_cut;
//! - D_c(n) = M_c(n) − (Eφ)² (1 − cos nc)/(1 − cos c) (the oscillating term removed);
//! - K_c = corr(n, D_c(n)), and K = median of K_c over [`C_COUNT`] values of c.
//!
//! K is near 1 for chaotic and near 0 for regular (quasi-periodic) dynamics. The c values are
//! equally spaced and offset by an irrational fraction, so the result is deterministic (the
//! paper draws them at random; equal spacing avoids resonant c = 2πp/q exactly only when the
//! offset is irrational, which is why it is). The test needs a few hundred samples to separate
//! the two clearly: with fewer than [`MIN_SAMPLES_01`] the orbit is [`OrbitKind::Unresolved`].

use serde::Serialize;

use crate::model::lumped::MeshKind;
use crate::solve::integrate::Response;

/// Number of frequencies c of the 0–1 test (the 2009 paper uses 100).
pub const C_COUNT: usize = 100;

/// Fewest Poincaré samples for which the 0–1 test is attempted (n_cut = N/10 ≥ 10 points of
/// the mean square displacement).
pub const MIN_SAMPLES_01: usize = 100;

/// K above which an aperiodic sequence is called chaotic (the midpoint of the test's two
/// limits). Measured by the tests of this module (`cargo test --release --lib orbit --
/// --nocapture`): the logistic map at r = 4 gives K = 0.998 for N = 162 and 1000 samples,
/// Ueda's Duffing attractor 0.997 (N = 300), a two-frequency torus −0.03 (N = 162) and −0.02
/// (N = 1000).
pub const K_CHAOS: f64 = 0.5;

/// Options of the classifier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitOptions {
    /// Repetition tolerance relative to each channel's scale (default 1e-2: ten times the
    /// solver's default transient decay of 1e-3, so an unfinished transient at that level
    /// still reads as periodic).
    pub rel_tol: f64,
    /// Largest subharmonic order looked for (default 8).
    pub max_period: usize,
}

/// [`OrbitOptions::rel_tol`]'s default (its doc says why).
pub const DEFAULT_REL_TOL: f64 = 1e-2;

impl Default for OrbitOptions {
    fn default() -> Self {
        Self {
            rel_tol: DEFAULT_REL_TOL,
            max_period: 8,
        }
    }
}

/// The kind of steady state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrbitKind {
    /// Repeats every `period` excitation periods (1: period-1; ≥ 2: subharmonic).
    Periodic,
    /// Aperiodic with a regular 0–1 test (K < [`K_CHAOS`]).
    QuasiPeriodic,
    /// Aperiodic with K ≥ [`K_CHAOS`].
    Chaotic,
    /// Aperiodic, but too few samples for the 0–1 test.
    Unresolved,
}

impl OrbitKind {
    /// The name written to datasets.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Periodic => "periodic",
            Self::QuasiPeriodic => "quasi-periodic",
            Self::Chaotic => "chaotic",
            Self::Unresolved => "unresolved",
        }
    }
}

/// The classification of one run's steady state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Orbit {
    /// The kind.
    pub kind: OrbitKind,
    /// Period in excitation periods (0 when not periodic).
    pub period: u32,
    /// The 0–1 test's K (NaN when periodic or unresolved).
    pub chaos_k: f64,
    /// Largest repetition error at the period found, or at period 1 when none was, relative to
    /// the channel scale.
    pub repeat_error: f64,
}

/// Classify `samples` (row-major, `channels` values per Poincaré sample), each channel with its
/// `scale` (same units as the channel; a channel of zero scale is ignored).
///
/// # Panics
/// Never for well-formed input; `samples.len()` not a multiple of `channels` or `scale` of the
/// wrong length are caller errors caught by a debug assertion and treated as the shorter length.
pub fn classify(samples: &[f64], channels: usize, scale: &[f64], opts: &OrbitOptions) -> Orbit {
    debug_assert!(
        channels > 0 && samples.len().is_multiple_of(channels) && scale.len() == channels
    );
    let n = samples.len() / channels.max(1);
    let err = |k: usize| repeat_error(samples, channels, scale, k);
    let max_k = opts.max_period.min(n / 2);
    for k in 1..=max_k {
        let e = err(k);
        if e <= opts.rel_tol {
            return Orbit {
                kind: OrbitKind::Periodic,
                period: k as u32,
                chaos_k: f64::NAN,
                repeat_error: e,
            };
        }
    }
    let repeat_error = if n >= 2 { err(1) } else { f64::NAN };
    if n < MIN_SAMPLES_01 {
        return Orbit {
            kind: OrbitKind::Unresolved,
            period: 0,
            chaos_k: f64::NAN,
            repeat_error,
        };
    }
    let phi: Vec<f64> = (0..n).map(|i| samples[i * channels]).collect();
    let k = zero_one_k(&phi);
    Orbit {
        kind: if k >= K_CHAOS {
            OrbitKind::Chaotic
        } else {
            OrbitKind::QuasiPeriodic
        },
        period: 0,
        chaos_k: k,
        repeat_error,
    }
}

/// max over samples i and channels c of |x_{i+k,c} − x_{i,c}| / scale_c (channels of zero or
/// non-finite scale skipped; 0 when nothing is compared).
fn repeat_error(samples: &[f64], channels: usize, scale: &[f64], k: usize) -> f64 {
    let n = samples.len() / channels;
    let mut worst = 0.0f64;
    for i in 0..n.saturating_sub(k) {
        for (c, &s) in scale.iter().enumerate().take(channels) {
            if !(s.is_finite() && s > 0.0) {
                continue;
            }
            let d = (samples[(i + k) * channels + c] - samples[i * channels + c]).abs() / s;
            worst = worst.max(if d.is_nan() { f64::INFINITY } else { d });
        }
    }
    worst
}

/// The 0–1 test's K of the scalar sequence `phi` (module docs): the median of K_c over
/// [`C_COUNT`] frequencies c in (π/5, 4π/5).
pub fn zero_one_k(phi: &[f64]) -> f64 {
    let n = phi.len();
    let n_cut = n / 10;
    if n_cut < 2 {
        return f64::NAN;
    }
    let mean = phi.iter().sum::<f64>() / n as f64;
    // Equal spacing offset by the golden-ratio fraction of a step: deterministic, and no c
    // falls on a rational multiple of π by construction of the offset.
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    let (lo, hi) = (std::f64::consts::PI / 5.0, 4.0 * std::f64::consts::PI / 5.0);
    let step = (hi - lo) / C_COUNT as f64;
    let mut ks: Vec<f64> = (0..C_COUNT)
        .map(|i| lo + (i as f64 + golden) * step)
        .map(|c| k_of_c(phi, mean, c, n_cut))
        .filter(|k| k.is_finite())
        .collect();
    if ks.is_empty() {
        return f64::NAN;
    }
    ks.sort_by(f64::total_cmp);
    let m = ks.len();
    if m % 2 == 1 {
        ks[m / 2]
    } else {
        0.5 * (ks[m / 2 - 1] + ks[m / 2])
    }
}

/// K_c: the correlation of n with the modified mean square displacement D_c(n), n = 1..n_cut.
fn k_of_c(phi: &[f64], mean: f64, c: f64, n_cut: usize) -> f64 {
    let n = phi.len();
    let mut p = Vec::with_capacity(n + 1);
    let mut q = Vec::with_capacity(n + 1);
    let (mut sp, mut sq) = (0.0, 0.0);
    p.push(0.0);
    q.push(0.0);
    for (j, &x) in phi.iter().enumerate() {
        let a = (j + 1) as f64 * c;
        sp += x * a.cos();
        sq += x * a.sin();
        p.push(sp);
        q.push(sq);
    }
    let span = n - n_cut;
    let d: Vec<f64> = (1..=n_cut)
        .map(|lag| {
            let msd = (0..span)
                .map(|j| (p[j + lag] - p[j]).powi(2) + (q[j + lag] - q[j]).powi(2))
                .sum::<f64>()
                / span as f64;
            let osc = mean * mean * (1.0 - (lag as f64 * c).cos()) / (1.0 - c.cos());
            msd - osc
        })
        .collect();
    let xi: Vec<f64> = (1..=n_cut).map(|l| l as f64).collect();
    correlation(&xi, &d)
}

/// Pearson correlation of two equal-length sequences (NaN when either is constant).
fn correlation(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    sxy / (sxx * syy).sqrt()
}

/// Classify the steady window of a run from its mesh deflections sampled once per mesh cycle
/// (every `steps_per_mesh`-th sample, from the first).
///
/// Mesh deflections are carrier-frame quantities: under the mesh-stiffness cycle alone each is
/// periodic in the mesh period, also with a flexible ring whose modes carry the moving planet
/// loads (in the carrier frame the axisymmetric ring is time-invariant). Excitations at other
/// periods (eccentricities, run-outs, split doublets of a real ring) make a linear response
/// that does not repeat from mesh cycle to mesh cycle: it reads as quasi-periodic, which is
/// what it is. One scale for all meshes, the largest peak-to-peak deflection of any mesh, so a
/// mesh that barely fluctuates does not turn rounding into aperiodicity.
pub fn of_response(r: &Response, steps_per_mesh: usize, opts: &OrbitOptions) -> Orbit {
    of_samples(&mesh_samples(r, steps_per_mesh), opts)
}

/// The Poincaré samples [`of_response`] classifies, with the one scale it gives every mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshSamples {
    /// Row-major, `channels` mesh deflections (m) per mesh cycle.
    pub samples: Vec<f64>,
    /// Values per row: the number of meshes (at least 1).
    pub channels: usize,
    /// The largest peak-to-peak deflection of any mesh over every sample of the steady
    /// window, m.
    pub p2p_m: f64,
}

/// The deflections of every mesh at every `steps_per_mesh`-th sample of the steady window of
/// `r` (from the first), and their scale.
pub fn mesh_samples(r: &Response, steps_per_mesh: usize) -> MeshSamples {
    let m = r.meshes;
    let stride = steps_per_mesh.max(1);
    let mut samples = Vec::with_capacity(m * (r.samples / stride + 1));
    for i in (0..r.samples).step_by(stride) {
        samples.extend_from_slice(&r.delta[i * m..(i + 1) * m]);
    }
    let mut p2p_m = 0.0f64;
    for j in 0..m {
        let col = (0..r.samples).map(|i| r.delta[i * m + j]);
        let hi = col.clone().fold(f64::NEG_INFINITY, f64::max);
        let lo = col.fold(f64::INFINITY, f64::min);
        p2p_m = p2p_m.max(hi - lo);
    }
    MeshSamples {
        samples,
        channels: m.max(1),
        p2p_m,
    }
}

/// [`classify`] the samples of [`mesh_samples`], every mesh on their one scale.
pub fn of_samples(s: &MeshSamples, opts: &OrbitOptions) -> Orbit {
    classify(&s.samples, s.channels, &vec![s.p2p_m; s.channels], opts)
}

/// Poincaré samples kept per mesh in the runs table ([`poincare_force`]): the last 32 mesh
/// cycles of the steady window. Enough to show a period-k orbit up to k = 8 four times over
/// and the spread of an aperiodic one in a bifurcation diagram, small beside the spectra.
pub const POINCARE_SAMPLES: usize = 32;

/// The contact force (N) of planet 1's mesh of `kind` once per mesh cycle (every
/// `steps_per_mesh`-th sample from the first of the steady window, the samples
/// [`of_response`] classifies), the last [`POINCARE_SAMPLES`] of them; empty when the run has
/// no such mesh.
pub fn poincare_force(r: &Response, steps_per_mesh: usize, kind: MeshKind) -> Vec<f64> {
    let Some(j) = (0..r.meshes).find(|&j| r.kinds[j] == kind && r.planets[j] == 0) else {
        return Vec::new();
    };
    let all: Vec<f64> = (0..r.samples)
        .step_by(steps_per_mesh.max(1))
        .map(|i| r.force[i * r.meshes + j])
        .collect();
    all[all.len().saturating_sub(POINCARE_SAMPLES)..].to_vec()
}

#[cfg(test)]
mod tests;
