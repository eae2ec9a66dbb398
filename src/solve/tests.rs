//! Tests of the equations of motion that need the whole layer (inputs, assembly, the hot
//! path): the cached and grid time terms against the direct evaluation, the ring-gradient
//! recurrence against sin_cos.

use crate::model::lumped::{Dofs, LumpedModel, MeshKind};
use crate::model::samples;
use crate::rng::SplitMix64;
use crate::solve::assemble::assemble;
use crate::solve::dynamics::Dynamics;
use crate::solve::dynamics::mesh::MeshState;
use crate::solve::dynamics::ring_coupling::RingCoupling;

/// A flexible ring with every time-only term switched on (the last entry, backlash, is not
/// a time term).
const EVERY_TIME_TERM: [(&str, &str); 6] = [
    ("ring.model", "\"modal\""),
    ("errors.sun.eccentricity_um", "10"),
    ("errors.ring.eccentricity_um", "5"),
    ("errors.sun_mesh.amplitude_um", "[0.5, 0.2]"),
    ("mesh.meshing_impact", "true"),
    ("mesh.backlash_um", "20"),
];

fn paper(sets: &[(&str, &str)]) -> Dynamics {
    let sys = samples::paper_l_ring_with(sets);
    let caches = crate::solve::inputs::Caches::new();
    let (s, r) = crate::solve::inputs::cycle_tables(&sys, &caches).unwrap();
    let modes = crate::solve::inputs::ring_modes(&sys);
    assemble(&sys, s, r, modes.as_deref()).unwrap()
}

/// The cached hot path (`eval_time` + `accel_with`) gives the accelerations and mesh states
/// of the direct evaluation (`accel`, one `sin_cos` per term) to round-off, on the flexible
/// ring with every time-only term switched on (eccentricities, mesh error, meshing impact,
/// backlash) and on states that put meshes in and out of contact.
#[test]
fn cached_time_terms_equal_the_direct_evaluation() {
    let d = paper(&EVERY_TIME_TERM);
    assert!(d.ring.as_ref().is_some_and(|r| r.modes.len() == 20));
    assert!(d.meshes.iter().any(|m| !m.impact.is_empty()));
    let q0 = d.static_equilibrium().unwrap();
    let n = d.n;
    let m = d.meshes.len();
    let mut tt = d.time_terms();
    let mut rng = SplitMix64::new(7);
    let (mut a0, mut a1) = (vec![0.0; n], vec![0.0; n]);
    let (mut s0, mut s1) = (vec![MeshState::default(); m], vec![MeshState::default(); m]);
    let mut lost = 0;
    for i in 0..200 {
        let t = 1.234e-4 * i as f64 + 0.37 * rng.next_signed().abs();
        let q: Vec<f64> = q0
            .iter()
            .map(|x| x * (1.0 + 2.0 * rng.next_signed()))
            .collect();
        let v: Vec<f64> = (0..n).map(|_| 1e-3 * rng.next_signed()).collect();
        d.accel(t, &q, &v, &mut a0, &mut s0);
        d.eval_time(t, &mut tt);
        d.accel_with(&tt, &q, &v, &mut a1, &mut s1);
        let scale = a0.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        for k in 0..n {
            assert!(
                (a0[k] - a1[k]).abs() <= 1e-11 * scale,
                "t = {t}, dof {k}: {} vs {}",
                a0[k],
                a1[k]
            );
        }
        for j in 0..m {
            assert_eq!(s0[j].lost, s1[j].lost);
            lost += usize::from(s0[j].lost);
            // Absolute floors: 1e-16 m, 1e-8 N (the forces are ~1e4 N; near contact loss
            // k δ + c δ̇ cancels, so its round-off is absolute, not relative).
            for (x, y, floor) in [
                (s0[j].delta, s1[j].delta, 1e-16),
                (s0[j].force, s1[j].force, 1e-8),
                (s0[j].impact, s1[j].impact, 1e-8),
                (s0[j].k, s1[j].k, 0.0),
            ] {
                assert!((x - y).abs() <= 1e-10 * x.abs() + floor, "{x} vs {y}");
            }
        }
    }
    // The random states exercise both branches of the contact law.
    assert!(lost > 0 && lost < 200 * m, "{lost} of {} lost", 200 * m);
}

/// The half-step grid (tables per mesh cycle, phasors for the sinusoids and the ring
/// modes) gives the time-only terms of the direct evaluation at t_i = i h/2: over three
/// mesh cycles in turn (crossing the re-synchronisation), after a jump, and back.
#[test]
fn time_grid_equals_the_direct_time_terms() {
    let d = paper(&EVERY_TIME_TERM[..5]);
    assert!(d.meshes.iter().any(|m| !m.sinusoids.is_empty()));
    let spm = 64;
    let h = 1.0 / (d.f_mesh * spm as f64);
    let mut grid = d.time_grid(h);
    assert_eq!(grid.period(), 2 * spm);
    let (mut a, mut b) = (d.time_terms(), d.time_terms());
    let indices: Vec<usize> = (0..3 * 2 * spm).chain([5000, 5001, 77, 78]).collect();
    for &i in &indices {
        let t = i as f64 * 0.5 * h;
        d.eval_time(t, &mut a);
        d.eval_time_grid(&mut grid, i, &mut b);
        let close = |x: &[f64], y: &[f64], what: &str| {
            let scale = x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for (u, v) in x.iter().zip(y) {
                assert!(
                    (u - v).abs() <= 1e-11 * scale,
                    "i = {i}, {what}: {u} vs {v}"
                );
            }
        };
        close(&a.k, &b.k, "k");
        close(&a.e, &b.e, "e");
        close(&a.e_dot, &b.e_dot, "e_dot");
        close(&a.impact, &b.impact, "impact");
        close(&a.ring_g, &b.ring_g, "ring_g");
        close(&a.ring_dg, &b.ring_dg, "ring_dg");
        assert_eq!(a.t, b.t);
    }
}

/// The recurrence for cos mθ, sin mθ reproduces the direct gradient of every mode at
/// every planet to 1e-12 of the mode's amplitude over a few carrier revolutions (the direct
/// form itself rounds m θ to about m θ ε). The paper set's m = 0 modes are given a twist
/// T ≠ 0 beside their breathing R, so both paths' m = 0 form G = −sin α_r R + cos α_r T,
/// dG/dt = 0 is exercised (it is checked against that value to 1e-15 of the amplitude).
#[test]
fn ring_gradient_recurrence_matches_sin_cos() {
    let mut d = paper(&[("ring.model", "\"modal\"")]);
    let r = d.ring.as_mut().unwrap();
    let mut twisted = 0;
    for (k, md) in r.modes.iter_mut().enumerate() {
        if md.order == 0 {
            md.tangential = 0.3 + 0.25 * k as f64;
            twisted += 1;
        }
    }
    assert!(twisted >= 3, "{twisted} m = 0 modes");
    r.coef = RingCoupling::coefficients(&r.modes, r.sin_ar, r.cos_ar, r.omega_c);
    let r = d.ring.as_ref().unwrap();
    let nm = r.modes.len();
    let (mut g, mut dg, mut cs) = (
        vec![0.0; nm],
        vec![0.0; nm],
        vec![0.0; 2 * (r.max_order + 1)],
    );
    for i in 0..500 {
        let t = 0.001 * i as f64;
        for p in 0..r.angles.len() {
            r.gradients_into(p, t, &mut g, &mut dg, &mut cs);
            for k in 0..nm {
                let (g0, dg0) = r.gradient(k, p, t);
                let md = &r.modes[k];
                let amp = md.radial.abs() + md.tangential.abs();
                assert!(
                    (g0 - g[k]).abs() <= 1e-12 * amp,
                    "mode {k}: {g0} vs {}",
                    g[k]
                );
                let damp = amp * f64::from(md.order) * r.omega_c;
                assert!((dg0 - dg[k]).abs() <= 1e-12 * damp.max(amp));
                if md.order == 0 {
                    let want = -r.sin_ar * md.radial + r.cos_ar * md.tangential;
                    assert!((g0 - want).abs() <= 1e-15 * amp, "{g0} vs {want}");
                    assert!((g[k] - want).abs() <= 1e-15 * amp, "{} vs {want}", g[k]);
                    assert_eq!((dg0, dg[k]), (0.0, 0.0));
                }
            }
        }
    }
}

/// The m = 0 gradient against the lumped ring's rotation (docs/RING.md §7.3): a rigid rotation
/// θ of the ring is u_r = r_b θ on the lumped coordinate (Lin & Parker's δ_rn has +1 on u_r)
/// and moves the rim at the pitch radius r tangentially by v = r θ = u_r / cos α_r. A twist
/// mode of that tangential amplitude (R = 0, T = 1/cos α_r per unit modal coordinate) at unit
/// modal coordinate must change every ring mesh's δ_rn as u_r = 1 m does: the same sign and
/// value, in the direct and in the hot path (1e-12 relative: one rounding of cos α_r).
#[test]
fn a_twist_mode_enters_the_ring_meshes_as_the_lumped_ring_rotation() {
    let sys = samples::paper_l_ring_with(&[("ring.model", "\"modal\"")]);
    let lumped = LumpedModel::new(&sys);
    let u = Dofs::RING + 2;
    for mesh in lumped
        .meshes
        .iter()
        .filter(|m| m.kind == MeshKind::RingPlanet)
    {
        assert!(mesh.g.contains(&(u, 1.0)), "{:?}", mesh.g);
    }
    let mut d = paper(&[("ring.model", "\"modal\"")]);
    let r = d.ring.as_mut().unwrap();
    let k = r.modes.iter().position(|m| m.order == 0).unwrap();
    r.modes[k].radial = 0.0;
    r.modes[k].tangential = 1.0 / r.cos_ar;
    r.coef = RingCoupling::coefficients(&r.modes, r.sin_ar, r.cos_ar, r.omega_c);
    let q_mode = d.ring.as_ref().unwrap().first + k;
    let n = d.n;
    let t = 0.0123;
    let deltas = |q: &[f64], hot: bool| -> Vec<f64> {
        let (mut a, mut s) = (vec![0.0; n], vec![MeshState::default(); d.meshes.len()]);
        let v = vec![0.0; n];
        if hot {
            let mut tt = d.time_terms();
            d.eval_time(t, &mut tt);
            d.accel_with(&tt, q, &v, &mut a, &mut s);
        } else {
            d.accel(t, q, &v, &mut a, &mut s);
        }
        s.iter().map(|m| m.delta).collect()
    };
    let zero = vec![0.0; n];
    let unit = |i: usize| -> Vec<f64> { (0..n).map(|j| f64::from(u8::from(j == i))).collect() };
    for hot in [false, true] {
        let base = deltas(&zero, hot);
        let rot = deltas(&unit(u), hot);
        let twist = deltas(&unit(q_mode), hot);
        let ring_meshes = lumped.meshes.iter().enumerate();
        for (j, _) in ring_meshes.filter(|(_, m)| m.kind == MeshKind::RingPlanet) {
            let (by_u, by_twist) = (rot[j] - base[j], twist[j] - base[j]);
            assert!(
                (by_u - 1.0).abs() < 1e-12,
                "mesh {j}: u_r = 1 m gives {by_u}"
            );
            assert!(
                (by_twist - by_u).abs() < 1e-12,
                "mesh {j}: {by_twist} vs {by_u}"
            );
        }
    }
}
