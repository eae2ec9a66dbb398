//! The single-degree-of-freedom gear pair with backlash (`solve::sdof`): the jump frequencies
//! of the library's frequency continuation against a harmonic-balance solution of the same
//! oscillator computed here, independently of the library.
//!
//! No published jump frequencies were found for this oscillator (Kahraman & Singh, "Non-linear
//! dynamics of a spur gear pair", J. Sound Vib. 142(1), 49–75, 1990, and Theodossiades &
//! Natsiavas, "Non-linear dynamics of gear-pair systems with periodic stiffness and backlash",
//! J. Sound Vib. 229(2), 287–310, 2000, were searched for tabulated jump frequencies; none
//! were found in the available text), so the reference is a harmonic balance of the same
//! equation: x = x_0 + Σ_{k ≤ H} (a_k cos kθ + b_k sin kθ), θ = Ω τ, the residual projected
//! on 1, cos kθ, sin kθ by sampling (alternating frequency–time), solved by Newton with a finite-difference Jacobian. The
//! branch is followed in the first-harmonic amplitude A = a_1 (b_1 = 0 fixes the phase; Ω and
//! the forcing phase φ are unknowns), so the folds of Ω(A), the jump frequencies, are regular
//! points of the parametrisation and are found as local extrema of Ω(A).
//!
//! Case: ζ = 0.05, b = 1, F_m = 0.1, F_a = 0.02. The linear branch loses contact near its
//! resonance, the response curve bends to lower frequencies (softening), and the continuation
//! jumps up on the way up and down on the way down; x stays above −b (no back-side impact).
//!
//! Tolerance 2 % (the requirement). Measured (`cargo test --release --locked sdof --
//! --nocapture`, see `docs/SOLVER.md`): jump-up Ω = 0.90875 (continuation) against 0.90934
//! (H = 8 balance), 0.07 %; jump-down 0.79875 against 0.79796, 0.10 %; the balance's folds
//! move by < 0.003 % from H = 8 to H = 16; the continuation's resolution is half its step,
//! 0.00125 (0.16 %), and 1024 steps per period give the same jumps as 256. The one-harmonic balance (the describing
//! function of the backlash law) misses the jump-down frequency by 6 % because the orbit with
//! contact loss is far from harmonic, so the check can fail: it does for H = 1.

use gearsweep::post::orbit::{OrbitKind, OrbitOptions, classify};
use gearsweep::solve::sdof::{GearPairOscillator, SdofSettings, largest_jump};

const OSC: GearPairOscillator = GearPairOscillator {
    damping_ratio: 0.05,
    half_backlash: 1.0,
    mean_force: 0.1,
    alternating_force: 0.02,
};

/// Continuation step in Ω (1).
const STEP: f64 = 0.0025;

/// Harmonic balance with `h` harmonics and `n` samples per period.
struct Balance {
    h: usize,
    n: usize,
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl Balance {
    fn new(h: usize, n: usize) -> Self {
        let mut cos = vec![0.0; (h + 1) * n];
        let mut sin = vec![0.0; (h + 1) * n];
        for k in 0..=h {
            for j in 0..n {
                let t = 2.0 * std::f64::consts::PI * (k * j) as f64 / n as f64;
                cos[k * n + j] = t.cos();
                sin[k * n + j] = t.sin();
            }
        }
        Self { h, n, cos, sin }
    }

    /// Unknowns u = [x_0, Ω, φ, a_2..a_h, b_2..b_h]; residual of the 2h + 1 balance equations.
    fn residual(&self, u: &[f64], amp: f64) -> Vec<f64> {
        let (h, n) = (self.h, self.n);
        let (x0, om, phi) = (u[0], u[1], u[2]);
        let a = |k: usize| if k == 1 { amp } else { u[3 + k - 2] };
        let b = |k: usize| if k == 1 { 0.0 } else { u[3 + h - 1 + k - 2] };
        let o = &OSC;
        let mut r = vec![0.0; n];
        for (j, rj) in r.iter_mut().enumerate() {
            let (mut x, mut xd, mut xdd) = (x0, 0.0, 0.0);
            for k in 1..=h {
                let (c, s) = (self.cos[k * n + j], self.sin[k * n + j]);
                let kf = k as f64;
                x += a(k) * c + b(k) * s;
                xd += om * kf * (-a(k) * s + b(k) * c);
                xdd -= om * om * kf * kf * (a(k) * c + b(k) * s);
            }
            let g = if x > o.half_backlash {
                x - o.half_backlash
            } else if x < -o.half_backlash {
                x + o.half_backlash
            } else {
                0.0
            };
            let th = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            *rj = xdd + 2.0 * o.damping_ratio * xd + g
                - o.mean_force
                - o.alternating_force * (th + phi).cos();
        }
        let mut out = vec![r.iter().sum::<f64>() / n as f64];
        for k in 1..=h {
            let pc: f64 = (0..n).map(|j| r[j] * self.cos[k * n + j]).sum();
            let ps: f64 = (0..n).map(|j| r[j] * self.sin[k * n + j]).sum();
            out.push(2.0 * pc / n as f64);
            out.push(2.0 * ps / n as f64);
        }
        out
    }

    /// Newton from `u` at first-harmonic amplitude `amp`; None when it does not converge.
    fn solve(&self, mut u: Vec<f64>, amp: f64) -> Option<Vec<f64>> {
        let m = u.len();
        for _ in 0..40 {
            let r = self.residual(&u, amp);
            if r.iter().all(|v| v.abs() < 1e-12) {
                return Some(u);
            }
            let mut jac = vec![vec![0.0; m]; m];
            for c in 0..m {
                let e = 1e-7 * (1.0 + u[c].abs());
                let (mut up, mut dn) = (u.clone(), u.clone());
                up[c] += e;
                dn[c] -= e;
                let (rp, rd) = (self.residual(&up, amp), self.residual(&dn, amp));
                for (row, (p, d)) in jac.iter_mut().zip(rp.iter().zip(&rd)) {
                    row[c] = (p - d) / (2.0 * e);
                }
            }
            let du = gauss(jac, r)?;
            u.iter_mut().zip(&du).for_each(|(x, d)| *x -= d);
        }
        None
    }

    /// Ω(A) along the branch from A = 0.03 (below resonance, in contact) to where the
    /// parametrisation ends, and its local extrema (parabolic refinement on the A grid).
    fn folds(&self) -> Vec<f64> {
        let a0 = 0.03;
        let mut u = vec![0.0; 3 + 2 * (self.h - 1)];
        u[0] = OSC.mean_force + OSC.half_backlash;
        u[1] = (1.0 - OSC.alternating_force / a0).sqrt();
        let da = 0.0005;
        let mut omegas = Vec::new();
        for i in 0..600 {
            let amp = a0 + i as f64 * da;
            match self.solve(u.clone(), amp) {
                Some(v) if v[1] > 0.0 => {
                    omegas.push(v[1]);
                    u = v;
                }
                _ => break,
            }
        }
        omegas
            .windows(3)
            .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
            .map(|w| {
                // Vertex of the parabola through the three points (equal spacing).
                let (d1, d2) = (w[2] - w[0], w[2] - 2.0 * w[1] + w[0]);
                w[1] - d1 * d1 / (8.0 * d2)
            })
            .collect()
    }
}

/// Gaussian elimination with partial pivoting; None for a singular matrix.
fn gauss(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let m = b.len();
    for c in 0..m {
        let p = (c..m).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..m {
            let f = a[r][c] / a[c][c];
            for k in c..m {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; m];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// The jump-up frequency (up sweep) and the jump-down frequency (down sweep) of the
/// continuation over Ω ∈ [0.70, 1.00] with `steps_per_period` steps per period.
fn continuation_jumps(steps_per_period: usize) -> (f64, f64) {
    let s = SdofSettings {
        steps_per_period,
        ..SdofSettings::default()
    };
    let n = ((1.0 - 0.7) / STEP).round() as usize;
    let up: Vec<f64> = (0..=n).map(|i| 0.7 + i as f64 * STEP).collect();
    let down: Vec<f64> = up.iter().rev().copied().collect();
    let ups = OSC.continuation(&up, OSC.rest(), &s).unwrap();
    let downs = OSC.continuation(&down, OSC.rest(), &s).unwrap();
    for r in ups.iter().chain(&downs) {
        assert_eq!(
            r.back_contact_fraction, 0.0,
            "back-side impact at Ω = {}",
            r.frequency_ratio
        );
        // Every run settles on a period-1 orbit (the classifier's default tolerance, 1 %).
        let scale = [2.0 * r.amplitude, 2.0 * r.amplitude];
        let o = classify(&r.poincare, 2, &scale, &OrbitOptions::default());
        assert!(
            o.kind == OrbitKind::Periodic && o.period == 1,
            "Ω = {}: {:?}",
            r.frequency_ratio,
            o
        );
    }
    let ju = largest_jump(&ups).unwrap();
    let jd = largest_jump(&downs).unwrap();
    println!("up sweep:   {ju:?}");
    println!("down sweep: {jd:?}");
    assert!(ju.amplitude_after > 1.5 * ju.amplitude_before, "{ju:?}");
    assert!(jd.amplitude_after < 0.5 * jd.amplitude_before, "{jd:?}");
    (ju.frequency_ratio(), jd.frequency_ratio())
}

#[test]
fn sdof_jump_frequencies_match_harmonic_balance() {
    let (up, down) = continuation_jumps(256);
    let folds = Balance::new(8, 256).folds();
    let fine = Balance::new(16, 512).folds();
    let one = Balance::new(1, 64).folds();
    println!("continuation: jump-up Ω = {up:.5}, jump-down Ω = {down:.5}");
    println!("balance H = 8: {folds:?}; H = 16: {fine:?}; H = 1: {one:?}");
    assert_eq!(
        folds.len(),
        2,
        "two folds on the softening branch: {folds:?}"
    );
    let (hb_up, hb_down) = (folds[0], folds[1]);
    for (what, td, hb) in [("jump-up", up, hb_up), ("jump-down", down, hb_down)] {
        let rel = (td - hb).abs() / hb;
        println!(
            "{what}: continuation {td:.5}, balance {hb:.5}, {:.3} %",
            100.0 * rel
        );
        assert!(rel < 0.02, "{what}: continuation {td} vs balance {hb}");
    }
    // The balance has converged in H: the folds move by far less than the tolerance.
    for (a, b) in folds.iter().zip(&fine) {
        assert!((a - b).abs() / b < 1e-3, "H = 8 {a} vs H = 16 {b}");
    }
    // The describing function (H = 1) misses the jump-down by more than the tolerance.
    assert!((one[1] - down).abs() / down > 0.02, "H = 1: {one:?}");
}

#[test]
fn sdof_jump_frequencies_converge_in_the_step() {
    // 1024 steps per period against the default 256: the kinks of the contact law are crossed
    // with second-order local error, which must not move a jump by a continuation step.
    let coarse = continuation_jumps(256);
    let fine = continuation_jumps(1024);
    println!("256 steps/period: {coarse:?}; 1024: {fine:?}");
    assert!((coarse.0 - fine.0).abs() <= STEP + 1e-12);
    assert!((coarse.1 - fine.1).abs() <= STEP + 1e-12);
}

#[test]
fn sdof_rejects_bad_parameters() {
    let bad = GearPairOscillator {
        damping_ratio: 0.0,
        ..OSC
    };
    let e = bad
        .run(0.9, OSC.rest(), &SdofSettings::default())
        .unwrap_err();
    assert!(e.to_string().contains("damping_ratio"), "{e}");
    let e = OSC
        .run(-1.0, OSC.rest(), &SdofSettings::default())
        .unwrap_err();
    assert!(e.to_string().contains("frequency_ratio"), "{e}");
}
