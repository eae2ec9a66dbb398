//! Physics checks of the rigid-ring coupled run through the library: eccentricity load sharing
//! (the paper's Figs. 4–5), the linear frequency-domain check, and the rigid-ring selection
//! rules of [Parker 2000] with the mesh phases of [Parker & Lin 2004].

use std::f64::consts::PI;

use gearsweep::model::lumped::{LumpedModel, MeshKind};
use gearsweep::model::samples;
use gearsweep::model::system::System;
use gearsweep::post::checks;
use gearsweep::solve::modal::{self, ModeClass};
use gearsweep::solve::run::{Caches, solve};

use crate::common::*;

fn paper(sets: &[(&str, &str)]) -> System {
    paper_system(sets)
}

/// Complex amplitude (re, im) of the DFT line `k` of `x` (one-sided, amplitude-scaled).
fn line(x: &[f64], k: usize) -> (f64, f64) {
    let n = x.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let a = 2.0 * PI * k as f64 * i as f64 / n;
        re += v * a.cos();
        im -= v * a.sin();
    }
    (2.0 * re / n, 2.0 * im / n)
}

/// Sun eccentricity alone, constant mesh stiffness (the paper's Figs. 4–5): every sun–planet
/// mesh force is a sinusoid at the sun's rotation frequency relative to the carrier, branch n
/// lags branch 1 by its planet angle ψ_n, and the branches' sum stays constant to 1 %.
#[test]
fn sun_eccentricity_loads_branches_sinusoidally_and_in_balance() {
    // 8 carrier revolutions hold 8 z_r/z_s = 27 periods of the sun's relative rotation.
    let sys = paper(&[
        ("mesh.time_varying", "\"constant\""),
        ("errors.sun.eccentricity_um", "10"),
        ("solver.steady_revolutions", "8"),
    ]);
    let r = solve(&sys, &Caches::new()).unwrap().response;
    let kin = sys.kinematics().unwrap();
    let window = r.samples as f64 * r.dt;
    let k_line = (kin.f_sun_rel * window).round() as usize;
    assert!(((kin.f_sun_rel * window) - k_line as f64).abs() < 1e-9);
    let sun: Vec<usize> = (0..r.meshes)
        .filter(|&j| r.kinds[j] == MeshKind::SunPlanet)
        .collect();
    let mut phases = Vec::new();
    for &j in &sun {
        let f = r.column(&r.force, j);
        let mean = f.iter().sum::<f64>() / f.len() as f64;
        let ac: Vec<f64> = f.iter().map(|v| v - mean).collect();
        let power: f64 = ac.iter().map(|v| v * v).sum::<f64>() / ac.len() as f64;
        let (re, im) = line(&ac, k_line);
        let amp = (re * re + im * im).sqrt();
        // A sinusoid of amplitude a has mean power a²/2: the line carries ≥ 99 % of the AC power.
        assert!(
            amp * amp / 2.0 >= 0.99 * power,
            "mesh {j}: line {amp}, power {power}"
        );
        phases.push(im.atan2(re));
    }
    for (n, &j) in sun.iter().enumerate().skip(1) {
        let psi = sys.planets().angles[r.planets[j]];
        let lag = (phases[0] - phases[n]).rem_euclid(2.0 * PI);
        let err = (lag - psi).rem_euclid(2.0 * PI);
        let err = err.min(2.0 * PI - err);
        assert!(err < 1e-3, "planet {n}: lag {lag} vs ψ {psi}");
    }
    let total: Vec<f64> = (0..r.samples)
        .map(|i| sun.iter().map(|&j| r.force[i * r.meshes + j]).sum())
        .collect();
    let mean = total.iter().sum::<f64>() / total.len() as f64;
    let spread = total.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
    assert!(spread / mean < 0.01, "sum varies by {}", spread / mean);
}

/// Linear check: constant mesh stiffness, a harmonic transmission error on the sun
/// meshes at five frequencies (one at a system mode); the steady amplitude of the sun–planet
/// mesh force equals the frequency-domain solution (K − ω²M + iωC) X = F to 0.5 %.
#[test]
fn harmonic_response_matches_frequency_domain() {
    // Mesh frequencies (Hz); 371.2 Hz sits on a rotational mode of the paper set at the ISO
    // mean stiffness (`gearsweep modes sweeps/systems/paper-l-ring.toml`).
    let base = paper(&[("mesh.time_varying", "\"iso\"")]);
    let modes = modal::analyse(&LumpedModel::new(&base), 0.0).unwrap();
    let near_mode = modes
        .groups
        .iter()
        .find(|g| g.class == ModeClass::Rotational && g.frequency_hz > 300.0)
        .unwrap()
        .frequency_hz;
    let amp_um = 0.5;
    for f_mesh in [150.0, near_mode, 600.0, 1000.0, 2000.0] {
        // n_s = 60 f_mesh (z_s + z_r)/(z_s z_r).
        let rpm = 60.0 * f_mesh * (48.0 + 162.0) / (48.0 * 162.0);
        let sys = paper(&[
            ("mesh.time_varying", "\"iso\""),
            ("operating.sun_speed_rpm", &format!("{rpm:?}")),
            ("errors.sun_mesh.amplitude_um", &format!("[{amp_um}]")),
            ("solver.transient_decay", "1e-6"),
        ]);
        let c = checks::harmonic_response(&sys, &Caches::new()).unwrap();
        let (got, want) = (c.time_domain, c.frequency_domain);
        assert!(
            rel(got, want) < 5e-3,
            "f_mesh {f_mesh:.2} Hz: time domain {got:.4} N vs frequency domain {want:.4} N"
        );
    }
}

/// [Parker 2000], rigid ring: with tooth-count phasing the l-th mesh
/// harmonic's modal force vanishes on every mode class except the one allowed by
/// k = (l z_s) mod N: k = 0 rotational, k = 1 or N − 1 translational, otherwise planet modes.
#[test]
fn rigid_ring_selection_rules() {
    for (n, zs, zr) in [(3usize, 48u32, 162u32), (5, 48, 162), (4, 49, 163)] {
        let sys = samples::lin_parker_1999(n);
        let sel = checks::rigid_selection(&sys, zs, zr, 5).unwrap();
        assert!(sel.forbidden_cases > 0);
        assert!(
            sel.max_forbidden <= 1e-9,
            "N={n} z_s={zs}: a forbidden mode class gets {:e}",
            sel.max_forbidden
        );
        assert!(sel.max_allowed > 1e-3, "N={n}: allowed classes not excited");
    }
}
