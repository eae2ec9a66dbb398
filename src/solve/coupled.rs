//! Coupled modal analysis of the planetary set with a flexible ring at mean mesh stiffness
//! (docs/RING.md): frequencies, Lin & Parker classes of the rigid-body part, and the
//! ring's share of each mode's kinetic energy with the ring orders it contains.
//!
//! The contact points move with the carrier, so the coupled matrices depend on the carrier
//! angle; [`analyse`] is the snapshot at t = 0 (planet 1 at the fixed-frame angle 0).
//!
//! Also owns the carrier-frame analysis ([`carrier_modes`], [`carrier_matrices`]): in the
//! carrier frame an axisymmetric ring under contact points that turn with the carrier is time
//! invariant (the ring turns at −Ω_c), so each ring twin pair of order m gains the gyroscopic
//! coupling 2 M m Ω_c and the softening −M m²Ω_c² of a coordinate frame turning at m Ω_c, and
//! the coupled system (with the lumped model's own gyroscopic and centripetal terms) has
//! speed-dependent, possibly complex, eigenvalues (the gyroscopic treatment of Cooley &
//! Parker, "Vibration properties of high-speed planetary gears with gyroscopic effects",
//! Journal of Vibration and Acoustics, 2012; the elastic ring in the carrier frame of Parker &
//! Wu, "Vibration modes of planetary gears with unequally spaced planets and an elastic ring
//! gear", Journal of Sound and Vibration, 2010). At Ω_c = 0 it is [`analyse`].

use std::f64::consts::PI;

use crate::model::lumped::LumpedModel;
use crate::solve::dynamics::Dynamics;
use crate::solve::modal::{self, EnergyShares, ModalError, ModeClass};

/// One coupled mode.
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledMode {
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// Class of the rigid-body part (Lin & Parker 1999), or `Mixed`.
    pub class: ModeClass,
    /// Share of the kinetic energy in the ring modal coordinates.
    pub ring_share: f64,
    /// Ring orders m carrying at least 1 % of the ring's share, largest first: (m, share).
    pub ring_orders: Vec<(u32, f64)>,
}

/// Eigenvalues ω² and mass-normalised shapes of `d` at mean stiffness, gradients at t = 0.
fn eigen(d: &Dynamics) -> Result<(Vec<f64>, Vec<Vec<f64>>), ModalError> {
    let n = d.n;
    let (k, _) = d.mean_matrices(0.0);
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = d.mass[i];
    }
    modal::generalized_eigen(&k, &m, n)
}

/// Coupled modes of `d` (ascending).
pub fn analyse(d: &Dynamics) -> Result<Vec<CoupledMode>, ModalError> {
    let n = d.n;
    let (lambdas, shapes) = eigen(d)?;
    let n_rigid = d.ring.as_ref().map_or(n, |r| r.first);
    Ok(lambdas
        .iter()
        .zip(&shapes)
        .map(|(&l, phi)| {
            let e: Vec<f64> = (0..n).map(|i| d.mass[i] * phi[i] * phi[i]).collect();
            let total: f64 = e.iter().sum();
            let rigid = modal::energy_shares(&phi[..n_rigid], &d.mass[..n_rigid]);
            let ring_e: f64 = e[n_rigid..].iter().sum();
            let ring_share = if total > 0.0 { ring_e / total } else { 0.0 };
            let mut orders: Vec<(u32, f64)> = Vec::new();
            if let Some(r) = &d.ring {
                for (k, md) in r.modes.iter().enumerate() {
                    let v = e[n_rigid + k] / total.max(f64::MIN_POSITIVE);
                    match orders.iter_mut().find(|o| o.0 == md.order) {
                        Some(o) => o.1 += v,
                        None => orders.push((md.order, v)),
                    }
                }
            }
            orders.retain(|o| o.1 >= 0.01 * ring_share.max(f64::MIN_POSITIVE));
            orders.sort_by(|a, b| b.1.total_cmp(&a.1));
            let class = coupled_class(ring_share, &rigid);
            CoupledMode {
                frequency_hz: l.max(0.0).sqrt() / (2.0 * PI),
                class,
                ring_share,
                ring_orders: orders,
            }
        })
        .collect())
}

/// For each ring mode k of `d`, the frequency (Hz) of the coupled mode that carries most of
/// ring mode k's kinetic energy: the ring mode's frequency as shifted by its coupling to the
/// planetary set (used by the `moving-load` resonance map).
pub fn ring_mode_frequencies(d: &Dynamics) -> Result<Vec<f64>, ModalError> {
    let Some(r) = &d.ring else {
        return Ok(Vec::new());
    };
    let n = d.n;
    let (lambdas, shapes) = eigen(d)?;
    Ok((0..r.modes.len())
        .map(|j| {
            let i = r.first + j;
            let best = (0..n)
                .max_by(|&a, &b| {
                    (d.mass[i] * shapes[a][i].powi(2))
                        .total_cmp(&(d.mass[i] * shapes[b][i].powi(2)))
                })
                .unwrap_or(0);
            lambdas[best].max(0.0).sqrt() / (2.0 * PI)
        })
        .collect())
}

/// One fixed-frame line of a carrier-frame mode: the ring order m part travelling forward
/// (e^{i(mθ − ω t)}) or backward is seen by a fixed observer at |f ∓ m f_c|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedLine {
    /// Ring order m.
    pub order: u32,
    /// Frequency in the fixed frame (Hz).
    pub frequency_hz: f64,
    /// Share of the mode's ring kinetic energy on this line (0..=1; the lines of a mode sum to 1).
    pub share: f64,
}

/// One mode of the carrier-frame (time-invariant) coupled system at one carrier speed.
#[derive(Debug, Clone, PartialEq)]
pub struct CarrierMode {
    /// Frequency in the carrier frame |Im λ|/2π (Hz).
    pub frequency_hz: f64,
    /// Re λ (1/s): zero for a stable undamped gyroscopic mode, positive for a divergence or
    /// flutter instability.
    pub growth_per_s: f64,
    /// Class of the rigid-body part (Lin & Parker 1999), or `Mixed`.
    pub class: ModeClass,
    /// Share of the kinetic energy in the ring modal coordinates.
    pub ring_share: f64,
    /// Ring orders carrying at least 1 % of the ring's share, largest first: (m, share).
    pub ring_orders: Vec<(u32, f64)>,
    /// Fixed-frame lines of the ring part, share ≥ 1 %, largest first.
    pub fixed_lines: Vec<FixedLine>,
}

/// The ring modes of `d` paired into carrier-frame twins: (cos index, sin index) of one order
/// m ≥ 1 with equal shape amplitudes R, T and modal masses within 1e-6; each index relative to
/// the first ring DOF. Unpaired modes stay fixed-frame coordinates.
pub fn ring_twins(d: &Dynamics) -> Vec<(usize, usize)> {
    let Some(r) = &d.ring else {
        return Vec::new();
    };
    let modes = &r.modes;
    let mut used = vec![false; modes.len()];
    let mut out = Vec::new();
    for (a, ma) in modes.iter().enumerate() {
        if ma.order == 0 || ma.theta_o != 0.0 || used[a] {
            continue;
        }
        let twin = (0..modes.len())
            .filter(|&b| {
                let mb = &modes[b];
                !used[b]
                    && b != a
                    && mb.order == ma.order
                    && mb.theta_o != 0.0
                    && mb.radial == ma.radial
                    && mb.tangential == ma.tangential
                    && (mb.mass - ma.mass).abs() <= 1e-6 * ma.mass
            })
            .min_by(|&x, &y| {
                (modes[x].omega - ma.omega)
                    .abs()
                    .total_cmp(&(modes[y].omega - ma.omega).abs())
            });
        if let Some(b) = twin {
            used[a] = true;
            used[b] = true;
            out.push((a, b));
        }
    }
    out
}

/// Mass M, gyroscopic G and stiffness K (dense, row-major) of `d` in the carrier frame at
/// carrier speed `omega_c` (rad/s), undamped, every mesh at its mean stiffness.
///
/// The lumped coordinates are already carrier-frame ones (Lin & Parker 1999): their speed
/// terms Ω G_b and −Ω² K_Ω (`lumped`'s matrices, when `gyroscopic`) replace those `d` was built
/// with at `omega_built`. A ring twin pair (q_c, q_s) of order m, W = R (q_c cos mθ + q_s sin mθ)
/// in the fixed frame, becomes p = P(mΩt) q with θ = φ + Ω t, P = [[cos, sin], [−sin, cos]]:
/// its mesh gradient is the t = 0 one for all t, and the transformation adds 2 M m Ω J to G
/// and −M m²Ω² to K (J = [[0, −1], [1, 0]] on (p_c, p_s)); a split pair keeps the stiffnesses of
/// its t = 0 frame. At Ω = 0 this is `d.mean_matrices(0)` without the damping.
pub fn carrier_matrices(
    d: &Dynamics,
    lumped: &LumpedModel,
    gyroscopic: bool,
    omega_built: f64,
    omega_c: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = d.n;
    let (mut k, _) = d.mean_matrices(0.0);
    let mut g = vec![0.0; n * n];
    let nr = lumped.len();
    if gyroscopic {
        let (kc, gb) = (lumped.centripetal_matrix(), lumped.gyroscopic_matrix());
        let dk = omega_built * omega_built - omega_c * omega_c;
        for i in 0..nr {
            for j in 0..nr {
                k[i * n + j] += dk * kc[i * nr + j];
                g[i * n + j] = omega_c * gb[i * nr + j];
            }
        }
    }
    if let Some(r) = &d.ring {
        for (a, b) in ring_twins(d) {
            let (ia, ib) = (r.first + a, r.first + b);
            let mass = 0.5 * (d.mass[ia] + d.mass[ib]);
            let beta = f64::from(r.modes[a].order) * omega_c;
            g[ia * n + ib] -= 2.0 * mass * beta;
            g[ib * n + ia] += 2.0 * mass * beta;
            k[ia * n + ia] -= mass * beta * beta;
            k[ib * n + ib] -= mass * beta * beta;
        }
    }
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = d.mass[i];
    }
    (m, g, k)
}

/// Eigenvalues λ (re, im) with Im λ ≥ 0 and the mass-scaled displacement parts
/// ũ = M^{1/2} u (re, im) of the undamped gyroscopic system M ü + G u̇ + K u = 0 with diagonal
/// M, from the first-order form x = [ũ; ũ̇/s], A = [[0, s I], [−K̃/s, −G̃]],
/// K̃ = M^{−1/2} K M^{−1/2} (likewise G̃), s² the mean diagonal of K̃ (balances the blocks).
type ComplexModes = Vec<((f64, f64), Vec<(f64, f64)>)>;

fn gyroscopic_eigen(m: &[f64], g: &[f64], k: &[f64], n: usize) -> Result<ComplexModes, ModalError> {
    if k.iter().chain(g).any(|v| !v.is_finite()) {
        return Err(ModalError::NonFinite("stiffness"));
    }
    let dm: Vec<f64> = (0..n).map(|i| 1.0 / m[i * n + i].sqrt()).collect();
    if dm.iter().any(|v| !v.is_finite() || *v <= 0.0) {
        return Err(ModalError::MassNotPositiveDefinite);
    }
    let kt = |i: usize, j: usize| dm[i] * k[i * n + j] * dm[j];
    let gt = |i: usize, j: usize| dm[i] * g[i * n + j] * dm[j];
    let s = ((0..n).map(|i| kt(i, i)).sum::<f64>() / n as f64)
        .abs()
        .sqrt()
        .max(1.0);
    let a = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => {
            if j - n == i {
                s
            } else {
                0.0
            }
        }
        (false, true) => -kt(i - n, j) / s,
        (false, false) => -gt(i - n, j - n),
    });
    let evd = a.eigen().map_err(|_| ModalError::NoConvergence)?;
    let (vals, vecs) = (evd.S(), evd.U());
    let mut out: ComplexModes = Vec::new();
    for c in 0..2 * n {
        let l = vals[c];
        // One of each conjugate pair: Im > 0, or a real eigenvalue ≥ 0.
        let scale = l.re.hypot(l.im).max(f64::MIN_POSITIVE);
        let keep = l.im > 1e-12 * scale || (l.im.abs() <= 1e-12 * scale && l.re >= 0.0);
        if keep {
            let u = (0..n).map(|r| (vecs[(r, c)].re, vecs[(r, c)].im)).collect();
            out.push(((l.re, l.im), u));
        }
    }
    out.sort_by(|x, y| x.0.1.total_cmp(&y.0.1));
    Ok(out)
}

/// The carrier-frame modes of `d` at carrier speed `omega_c` (rad/s), ascending in carrier-frame
/// frequency: the exact modes of the simulation's equations at mean mesh stiffness when every
/// ring mode of order m ≥ 1 has an identical twin ([`carrier_matrices`]); `omega_built` is the
/// carrier speed `d`'s speed terms hold (0 if `gyroscopic` is off).
pub fn carrier_modes(
    d: &Dynamics,
    lumped: &LumpedModel,
    gyroscopic: bool,
    omega_built: f64,
    omega_c: f64,
) -> Result<Vec<CarrierMode>, ModalError> {
    let n = d.n;
    let (m, g, k) = carrier_matrices(d, lumped, gyroscopic, omega_built, omega_c);
    let modes = gyroscopic_eigen(&m, &g, &k, n)?;
    let n_rigid = d.ring.as_ref().map_or(n, |r| r.first);
    let twins = ring_twins(d);
    let f_c = omega_c / (2.0 * PI);
    Ok(modes
        .iter()
        .map(|&((re, im), ref u)| {
            let e: Vec<f64> = u.iter().map(|&(a, b)| a * a + b * b).collect();
            let total: f64 = e.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            // |u_i| = |ũ_i|/√m_i: the magnitudes as a real shape for the rigid-body shares.
            let mag: Vec<f64> = (0..n_rigid).map(|i| (e[i] / d.mass[i]).sqrt()).collect();
            let rigid = modal::energy_shares(&mag, &d.mass[..n_rigid]);
            let ring_e: f64 = e[n_rigid..].iter().sum();
            let ring_share = ring_e / total;
            let freq = im / (2.0 * PI);
            let (orders, lines) = match &d.ring {
                Some(r) => ring_content(r, &twins, &u[r.first..], freq, f_c, total),
                None => (Vec::new(), Vec::new()),
            };
            let class = coupled_class(ring_share, &rigid);
            CarrierMode {
                frequency_hz: freq,
                growth_per_s: re,
                class,
                ring_share,
                ring_orders: orders,
                fixed_lines: lines,
            }
        })
        .collect())
}

/// One eigenpair of the carrier-frame system at one carrier speed, for following a branch by
/// its shape ([`carrier_shapes`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CarrierShape {
    /// Frequency in the carrier frame Im λ/2π (Hz).
    pub frequency_hz: f64,
    /// Mass-scaled displacement part ũ = M^{1/2} u (re, im), unit Euclidean norm: ũ_aᴴ ũ_b is
    /// the mass-weighted inner product u_aᴴ M u_b of two modes' displacements.
    pub shape: Vec<(f64, f64)>,
}

/// The eigenpairs of the carrier-frame system of `d` at carrier speed `omega_c` (rad/s), in the
/// order and with the frequencies of [`carrier_modes`] (same matrices, same eigensolver), each
/// with its mass-scaled displacement shape normalised to unit length.
pub fn carrier_shapes(
    d: &Dynamics,
    lumped: &LumpedModel,
    gyroscopic: bool,
    omega_built: f64,
    omega_c: f64,
) -> Result<Vec<CarrierShape>, ModalError> {
    let (m, g, k) = carrier_matrices(d, lumped, gyroscopic, omega_built, omega_c);
    let modes = gyroscopic_eigen(&m, &g, &k, d.n)?;
    Ok(modes
        .into_iter()
        .map(|((_, im), u)| {
            let norm = u
                .iter()
                .map(|&(a, b)| a * a + b * b)
                .sum::<f64>()
                .sqrt()
                .max(f64::MIN_POSITIVE);
            CarrierShape {
                frequency_hz: im / (2.0 * PI),
                shape: u.iter().map(|&(a, b)| (a / norm, b / norm)).collect(),
            }
        })
        .collect())
}

/// Ring orders (share of the mode's energy) and fixed-frame lines (share of the ring energy)
/// of a carrier-frame mode with ring part `u` (mass-scaled, complex) at carrier-frame frequency
/// `f` (Hz). A twin pair with amplitudes A (cos) and B (sin) is the forward wave (A − iB)/2 at
/// |f − m f_c| and the backward wave (A + iB)/2 at f + m f_c; other modes are seen at f.
fn ring_content(
    r: &crate::solve::dynamics::ring_coupling::RingCoupling,
    twins: &[(usize, usize)],
    u: &[(f64, f64)],
    f: f64,
    f_c: f64,
    total: f64,
) -> (Vec<(u32, f64)>, Vec<FixedLine>) {
    let e: Vec<f64> = u.iter().map(|&(a, b)| a * a + b * b).collect();
    let ring_e = e.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let mut orders: Vec<(u32, f64)> = Vec::new();
    for (k, md) in r.modes.iter().enumerate() {
        match orders.iter_mut().find(|o| o.0 == md.order) {
            Some(o) => o.1 += e[k] / total,
            None => orders.push((md.order, e[k] / total)),
        }
    }
    let ring_share = ring_e / total;
    orders.retain(|o| o.1 >= 0.01 * ring_share);
    orders.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut lines: Vec<FixedLine> = Vec::new();
    let mut push = |order: u32, freq: f64, w: f64| {
        let freq = freq.abs();
        match lines
            .iter_mut()
            .find(|l| l.order == order && (l.frequency_hz - freq).abs() <= 1e-9 * freq.max(1.0))
        {
            Some(l) => l.share += w / ring_e,
            None => lines.push(FixedLine {
                order,
                frequency_hz: freq,
                share: w / ring_e,
            }),
        }
    };
    let mut paired = vec![false; u.len()];
    for &(a, b) in twins {
        paired[a] = true;
        paired[b] = true;
        let ((ar, ai), (br, bi)) = (u[a], u[b]);
        let m = f64::from(r.modes[a].order);
        // A − iB and A + iB; |·|²/2 each, so the two lines hold |A|² + |B|².
        let fwd = 0.5 * ((ar + bi).powi(2) + (ai - br).powi(2));
        let bwd = 0.5 * ((ar - bi).powi(2) + (ai + br).powi(2));
        push(r.modes[a].order, f - m * f_c, fwd);
        push(r.modes[a].order, f + m * f_c, bwd);
    }
    for (k, md) in r.modes.iter().enumerate() {
        if !paired[k] {
            push(md.order, f, e[k]);
        }
    }
    lines.retain(|l| l.share >= 0.01);
    lines.sort_by(|a, b| b.share.total_cmp(&a.share));
    (orders, lines)
}

/// Class of a coupled mode: `Mixed` when the ring holds more than half its energy, else the
/// Lin & Parker class of its rigid-body part.
fn coupled_class(ring_share: f64, rigid: &EnergyShares) -> ModeClass {
    if ring_share > 0.5 {
        ModeClass::Mixed
    } else {
        modal::classify(rigid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;
    use crate::solve::inputs::Caches;

    fn equations(sets: &[(&str, &str)]) -> (crate::model::system::System, Dynamics) {
        let sys = samples::paper_l_ring_with(sets);
        let d = crate::solve::run::equations(&sys, &Caches::new()).unwrap();
        (sys, d)
    }

    /// Elastic frequencies (f ≥ RIGID_BODY_HZ) of both analyses.
    fn elastic(f: impl Iterator<Item = f64>) -> Vec<f64> {
        f.filter(|&f| f >= modal::RIGID_BODY_HZ).collect()
    }

    /// At Ω_c = 0 the carrier-frame analysis is the t = 0 coupled analysis: the equations
    /// built at the system's speed with their speed terms taken back out (Ω_c = 0) against the
    /// same equations built without speed terms (`solver.gyroscopic = false`), same K, no G, so
    /// the same frequencies to the eigensolvers' round-off (a nonsymmetric solver on a balanced
    /// first-order form, ≤ 1e-12 relative expected; 1e-9 allowed), flexible and rigid ring.
    #[test]
    fn carrier_frame_at_rest_is_the_coupled_analysis() {
        for model in ["\"modal\"", "\"rigid\""] {
            let (sys, d) = equations(&[("ring.model", model)]);
            let (_, plain) = equations(&[("ring.model", model), ("solver.gyroscopic", "false")]);
            let lumped = LumpedModel::new(&sys);
            let omega = sys.kinematics().unwrap().omega_carrier;
            let a = elastic(analyse(&plain).unwrap().iter().map(|m| m.frequency_hz));
            let c = carrier_modes(&d, &lumped, true, omega, 0.0).unwrap();
            let c = elastic(c.iter().map(|m| m.frequency_hz));
            assert_eq!(a.len(), c.len(), "{model}");
            for (x, y) in a.iter().zip(&c) {
                assert!(((x - y) / x).abs() <= 1e-9, "{model}: {x} vs {y}");
            }
            assert!(c.len() >= 15, "{model}: {} elastic modes", c.len());
        }
    }

    /// With no ring modes the carrier-frame analysis is the lumped (Lin & Parker 1999) model's
    /// at Ω_c = 0 (`modal::analyse`), every mode of each degenerate group.
    #[test]
    fn rigid_carrier_frame_is_the_lumped_analysis() {
        let (sys, d) = equations(&[("ring.model", "\"rigid\"")]);
        let lumped =
            crate::solve::mean_modes::lumped_at_mean_stiffness(&sys, &Caches::new()).unwrap();
        let res = modal::analyse(&lumped, 0.0).unwrap();
        let a = elastic(res.modes.iter().map(|m| m.frequency_hz));
        let omega = sys.kinematics().unwrap().omega_carrier;
        let c = carrier_modes(&d, &LumpedModel::new(&sys), true, omega, 0.0).unwrap();
        let c = elastic(c.iter().map(|m| m.frequency_hz));
        assert_eq!(a.len(), c.len());
        for (x, y) in a.iter().zip(&c) {
            assert!(((x - y) / x).abs() <= 1e-9, "{x} vs {y}");
        }
    }

    /// A twin pair turned into the carrier frame: every ring twin of the paper set pairs
    /// (3ND … 7ND, 1ND, coupling 1), the unpaired coupling-2 mode and the m = 0 modes do not.
    /// With the ring uncoupled from the planets (R = T = 0) and equal twins, a pair of order m at
    /// ω is seen in the carrier frame at exactly |ω ± m Ω_c| (a frame turning at m Ω_c), and
    /// each of those modes has one fixed-frame line, at ω itself (to round-off, 1e-9).
    #[test]
    fn uncoupled_twins_split_by_m_omega_and_return_to_omega() {
        let (sys, mut d) = equations(&[("ring.model", "\"modal\"")]);
        assert_eq!(ring_twins(&d).len(), 8);
        let n = d.n;
        let r = d.ring.as_mut().unwrap();
        for md in &mut r.modes {
            md.radial = 0.0;
            md.tangential = 0.0;
        }
        let first = r.first;
        let orders: Vec<u32> = r.modes.iter().map(|m| m.order).collect();
        let twins = ring_twins(&d);
        for &(a, b) in &twins {
            let (ia, ib) = (first + a, first + b);
            d.k_lin[ib * n + ib] = d.k_lin[ia * n + ia];
        }
        let kin = sys.kinematics().unwrap();
        let omega = 10.0 * kin.omega_carrier;
        let modes =
            carrier_modes(&d, &LumpedModel::new(&sys), true, kin.omega_carrier, omega).unwrap();
        for &(a, _) in &twins {
            let ia = first + a;
            let w = (d.k_lin[ia * n + ia] / d.mass[ia]).sqrt();
            let f0 = w / (2.0 * PI);
            let m = f64::from(orders[a]);
            for want in [(w - m * omega).abs(), w + m * omega] {
                let want = want / (2.0 * PI);
                let got = modes
                    .iter()
                    .min_by(|x, y| {
                        (x.frequency_hz - want)
                            .abs()
                            .total_cmp(&(y.frequency_hz - want).abs())
                    })
                    .unwrap();
                assert!(
                    (got.frequency_hz - want).abs() <= 1e-9 * want,
                    "{got:?} vs {want}"
                );
                assert!(got.ring_share > 1.0 - 1e-9, "{got:?}");
                let line = got.fixed_lines[0];
                assert!(
                    (line.frequency_hz - f0).abs() <= 1e-9 * f0,
                    "{got:?} vs {f0}"
                );
                assert!(line.share > 1.0 - 1e-9, "{got:?}");
            }
        }
    }
}
