//! The classifier on cases whose orbit is known analytically or from the literature.

use super::*;

/// Iterate the logistic map x ↦ r x (1 − x) from x = 0.3, drop `skip` iterates, keep `n`.
fn logistic(r: f64, skip: usize, n: usize) -> Vec<f64> {
    let mut x = 0.3;
    for _ in 0..skip {
        x = r * x * (1.0 - x);
    }
    (0..n)
        .map(|_| {
            x = r * x * (1.0 - x);
            x
        })
        .collect()
}

/// Poincaré samples (x, ẋ) once per forcing period 2π/Ω of ẍ = f(t, x, ẋ), by RK4 with
/// `steps` steps per period, after `skip` periods.
fn poincare(
    f: impl Fn(f64, f64, f64) -> f64,
    omega: f64,
    (x0, v0): (f64, f64),
    steps: usize,
    skip: usize,
    n: usize,
) -> Vec<f64> {
    let h = 2.0 * std::f64::consts::PI / omega / steps as f64;
    let (mut x, mut v, mut t) = (x0, v0, 0.0);
    let mut out = Vec::with_capacity(2 * n);
    for period in 0..skip + n {
        for _ in 0..steps {
            let (k1x, k1v) = (v, f(t, x, v));
            let (k2x, k2v) = (
                v + 0.5 * h * k1v,
                f(t + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v),
            );
            let (k3x, k3v) = (
                v + 0.5 * h * k2v,
                f(t + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v),
            );
            let (k4x, k4v) = (v + h * k3v, f(t + h, x + h * k3x, v + h * k3v));
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            t += h;
        }
        if period >= skip {
            out.extend([x, v]);
        }
    }
    out
}

/// Peak-to-peak of each of the two channels of `s`.
fn scales(s: &[f64]) -> [f64; 2] {
    let mut sc = [0.0; 2];
    for c in 0..2 {
        let it = s.iter().skip(c).step_by(2);
        let hi = it.clone().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let lo = it.fold(f64::INFINITY, |a, &b| a.min(b));
        sc[c] = hi - lo;
    }
    sc
}

#[test]
fn logistic_map_period_doubling_cascade() {
    // Periods 2 and 4 of the logistic map (r = 3.2 and 3.5 lie inside the 2- and 4-cycle
    // windows, r < 3.449 and 3.449 < r < 3.544); scale 1 = the map's range [0, 1].
    let opts = OrbitOptions::default();
    for (r, period) in [(2.8, 1), (3.2, 2), (3.5, 4)] {
        let x = logistic(r, 2000, 200);
        let o = classify(&x, 1, &[1.0], &opts);
        assert_eq!(
            (o.kind, o.period),
            (OrbitKind::Periodic, period),
            "r = {r}: {o:?}"
        );
    }
}

#[test]
fn logistic_map_at_r4_is_chaotic() {
    // r = 4 is fully chaotic (Lyapunov exponent ln 2). K → 1 as N grows; with the 162 samples
    // of one carrier revolution of the paper set it must still clear the threshold.
    for n in [162, 1000] {
        let x = logistic(4.0, 100, n);
        let o = classify(&x, 1, &[1.0], &OrbitOptions::default());
        eprintln!("logistic r = 4, N = {n}: K = {:.4}", o.chaos_k);
        assert_eq!(o.kind, OrbitKind::Chaotic, "N = {n}: {o:?}");
        assert!(o.chaos_k > 0.8, "N = {n}: K = {}", o.chaos_k);
    }
}

#[test]
fn two_incommensurate_frequencies_are_quasi_periodic() {
    // φ_j = cos(2π a j) + 0.5 cos(2π b j), a the golden-ratio fraction and b = √2 − 1: never
    // repeats, regular (a torus), so K → 0.
    let a = 0.5 * (5f64.sqrt() - 1.0);
    let b = 2f64.sqrt() - 1.0;
    for n in [162, 1000] {
        let phi: Vec<f64> = (0..n)
            .map(|j| {
                let t = 2.0 * std::f64::consts::PI * j as f64;
                (t * a).cos() + 0.5 * (t * b).cos()
            })
            .collect();
        let o = classify(&phi, 1, &[3.0], &OrbitOptions::default());
        eprintln!("two-frequency torus, N = {n}: K = {:.4}", o.chaos_k);
        assert_eq!(o.kind, OrbitKind::QuasiPeriodic, "N = {n}: {o:?}");
        assert!(o.chaos_k < 0.3, "N = {n}: K = {}", o.chaos_k);
    }
}

#[test]
fn too_few_aperiodic_samples_are_unresolved() {
    let x = logistic(4.0, 100, 40);
    let o = classify(&x, 1, &[1.0], &OrbitOptions::default());
    assert_eq!(o.kind, OrbitKind::Unresolved);
    assert!(o.repeat_error > 0.01);
}

#[test]
fn linear_forced_response_is_period_one() {
    // ẍ + 2ζω₀ẋ + ω₀²x = cos Ωt, ζ = 0.05, ω₀ = 1, Ω = 0.8: after 60 periods the free
    // vibration has decayed by e^{−ζω₀ · 60 · 2π/Ω} ≈ 6e-11, so the samples repeat.
    let f = |t: f64, x: f64, v: f64| (0.8 * t).cos() - 0.1 * v - x;
    let s = poincare(f, 0.8, (0.0, 0.0), 200, 60, 40);
    let o = classify(&s, 2, &scales_full(f, 0.8), &OrbitOptions::default());
    assert_eq!((o.kind, o.period), (OrbitKind::Periodic, 1), "{o:?}");
}

/// The full-rate amplitude scale of the linear case: the steady amplitude of x and ẋ,
/// |X| = 1/√((ω₀² − Ω²)² + (2ζω₀Ω)²), peak-to-peak 2|X| and 2Ω|X|.
fn scales_full(_f: impl Fn(f64, f64, f64) -> f64, omega: f64) -> [f64; 2] {
    let amp = 1.0 / ((1.0 - omega * omega).powi(2) + (0.1 * omega).powi(2)).sqrt();
    [2.0 * amp, 2.0 * omega * amp]
}

#[test]
fn principal_parametric_resonance_is_period_two() {
    // ẍ + cẋ + (1 + ε cos 2t) x + x³ = 0 with c = 0.05, ε = 0.4: the excitation (frequency 2)
    // lies in the principal instability tongue of the Mathieu equation (ε/2 = 0.2 > c), so the
    // trivial solution grows until the cubic term bounds it on an orbit at frequency 1: two
    // excitation periods (Nayfeh & Mook, Nonlinear Oscillations, Wiley 1979, §5.7).
    let f = |t: f64, x: f64, v: f64| -0.05 * v - (1.0 + 0.4 * (2.0 * t).cos()) * x - x * x * x;
    let s = poincare(f, 2.0, (0.1, 0.0), 200, 400, 40);
    let sc = scales(&s);
    assert!(
        sc[0] > 0.1,
        "the trivial solution must have lost stability: {sc:?}"
    );
    let o = classify(&s, 2, &sc, &OrbitOptions::default());
    assert_eq!((o.kind, o.period), (OrbitKind::Periodic, 2), "{o:?}");
}

#[test]
fn ueda_duffing_attractor_is_chaotic() {
    // ẍ + 0.05ẋ + x³ = 7.5 cos t: Ueda's chaotic attractor (Ueda, "Randomly transitional
    // phenomena in the system governed by Duffing's equation", J. Stat. Phys. 20, 181–196, 1979).
    let f = |t: f64, x: f64, v: f64| 7.5 * t.cos() - 0.05 * v - x * x * x;
    let s = poincare(f, 1.0, (3.0, 4.0), 400, 50, 300);
    let o = classify(&s, 2, &scales(&s), &OrbitOptions::default());
    eprintln!("Ueda attractor, N = 300: K = {:.4}", o.chaos_k);
    assert_eq!(o.kind, OrbitKind::Chaotic, "{o:?}");
}

/// The Poincaré samples of one mesh: every `steps_per_mesh`-th sample of that mesh's force
/// column (meshes interleaved row-major), the last [`POINCARE_SAMPLES`] of them; none for a
/// mesh kind the run lacks. Force value i·10 + j at sample i of mesh j, so each pick is exact.
#[test]
fn poincare_force_takes_one_sample_per_mesh_cycle_of_planet_1s_mesh() {
    let (samples, meshes, stride) = (400usize, 2usize, 8usize);
    let r = Response {
        dt: 1e-5,
        t0: 0.0,
        samples,
        meshes,
        kinds: vec![MeshKind::SunPlanet, MeshKind::RingPlanet],
        planets: vec![0, 0],
        delta: vec![0.0; samples * meshes],
        force: (0..samples * meshes)
            .map(|k| ((k / meshes) * 10 + k % meshes) as f64)
            .collect(),
        rel_acc: vec![0.0; samples * meshes],
        rim: Vec::new(),
        modal: Vec::new(),
        modes: 0,
        steps: samples,
        iterations: samples,
        end_q: Vec::new(),
        end_v: Vec::new(),
    };
    let ring = poincare_force(&r, stride, MeshKind::RingPlanet);
    assert_eq!(
        ring.len(),
        POINCARE_SAMPLES,
        "50 mesh cycles, the last 32 kept"
    );
    let first = samples / stride - POINCARE_SAMPLES; // cycle 18
    for (k, v) in ring.iter().enumerate() {
        assert_eq!(*v, ((first + k) * stride * 10 + 1) as f64);
    }
    let short = Response {
        samples: 80,
        ..r.clone()
    };
    let sun = poincare_force(&short, stride, MeshKind::SunPlanet);
    assert_eq!(
        sun,
        (0..10)
            .map(|c| (c * stride * 10) as f64)
            .collect::<Vec<_>>()
    );
    let no_ring = Response {
        kinds: vec![MeshKind::SunPlanet; 2],
        ..r
    };
    assert!(poincare_force(&no_ring, stride, MeshKind::RingPlanet).is_empty());
}
