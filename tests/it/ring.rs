//! Flexible ring: the moving-load signature (the paper's Fig. 8), the paper's Table 5 pattern
//! under in-phase meshing, consistency with the rigid ring, and the elastic-ring selection
//! rules (mesh phases of [Parker & Lin 2004] with moving mesh points; docs/RING.md).

use gearsweep::model::reference::published;
use gearsweep::model::system::System;
use gearsweep::post::checks;
use gearsweep::post::record::OutputOptions;
use gearsweep::post::run::simulate;
use gearsweep::solve::coupled;
use gearsweep::solve::modal;
use gearsweep::solve::run::{Caches, equations, solve};

use crate::common::*;

fn paper(sets: &[(&str, &str)]) -> System {
    paper_system(sets)
}

/// Moving-load signature (the paper's Fig. 8): N = 5, in-phase meshing, the 5ND speed of
/// Table 4, flexible ring. The two largest rim-displacement lines near f_mesh lie at
/// f_mesh ± 5 f_carrier, and the envelope repeats every z_r/(2·5) = 16.2 mesh cycles (the
/// paper: about 16, 10 nodes per carrier revolution).
#[test]
fn five_planets_in_phase_beat_at_5nd() {
    let f8 = &published().paper.fig8;
    let z_r = published().paper.table1.ring_teeth;
    let n = f8.planets as u32;
    let sys = paper(&[
        ("planets.count", &n.to_string()),
        ("planets.phasing", "\"in-phase\""),
        (
            "operating.sun_speed_rpm",
            &format!("{:?}", f8.sun_speed_rpm),
        ),
        ("ring.model", "\"modal\""),
    ]);
    let s = solve(&sys, &Caches::new()).unwrap();
    let kin = sys.kinematics().unwrap();
    let beat = checks::rim_beat(&s, kin.f_mesh, kin.f_carrier, z_r).unwrap();
    let top = beat.top_orders;
    let bin = beat.bin_orders;
    assert!(
        (top[0] - f64::from(z_r - n)).abs() <= bin + 1e-9,
        "lines at orders {top:?}"
    );
    assert!(
        (top[1] - f64::from(z_r + n)).abs() <= bin + 1e-9,
        "lines at orders {top:?}"
    );
    let period_cycles = beat.envelope_period_mesh_cycles;
    let want = f64::from(z_r) / (2.0 * f64::from(n));
    assert!(
        (period_cycles - want).abs() <= f8.period_tolerance_mesh_cycles,
        "envelope period {period_cycles} mesh cycles"
    );
}

/// The paper's Table 5 pattern: with in-phase meshing (equal spacing forced for N = 4, as the
/// paper did), the N-nodal-diameter pair's modal response at its resonance speed (Table 4) is
/// the largest of the 1–5 ND pairs at theirs, for N = 3, 4, 5.
#[test]
fn table5_pattern_in_phase() {
    let reference = &published().paper;
    let speeds: Vec<(u32, f64)> = (1..=5u32)
        .map(|m| (m, reference.nd_speed_rpm(m).unwrap()))
        .collect();
    for n in [3u32, 4, 5] {
        let mut resp = Vec::new();
        for &(m, rpm) in &speeds {
            let sys = paper(&[
                ("planets.count", &n.to_string()),
                ("planets.phasing", "\"in-phase\""),
                ("planets.enforce_assembly", "false"),
                ("operating.sun_speed_rpm", &format!("{rpm:?}")),
                ("ring.model", "\"modal\""),
            ]);
            let out = simulate(&sys, &OutputOptions::default(), &Caches::new()).unwrap();
            let pair = checks::nd_pair_rms(&sys, &out, m);
            resp.push((m, pair));
        }
        let best = resp.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        assert_eq!(best.0, n, "N = {n}: modal responses {resp:?}");
    }
}

/// Consistency: a modal ring made stiff enough is the rigid ring. With the thin-rim modal
/// masses of the shipped table (docs/RING.md) the ring's compliance at the mesh is comparable
/// to the mesh's, so 100× stiffer modes still soften the meshes by several per cent (checked
/// below to lie further from the rigid result); 10⁴× stiffer modes give the rigid-ring metrics to
/// 0.5 %. Both runs use the same time step, so the comparison is not blurred by the step size.
#[test]
fn stiff_modal_ring_equals_rigid_ring() {
    let step = ("solver.steps_per_mesh_cycle", "3000");
    let rigid = simulate(&paper(&[step]), &OutputOptions::default(), &Caches::new()).unwrap();
    let stiff = simulate(
        &paper(&[
            ("ring.model", "\"modal\""),
            ("ring.stiffness_scale", "1e4"),
            step,
        ]),
        &OutputOptions::default(),
        &Caches::new(),
    )
    .unwrap();
    let softer = simulate(
        &paper(&[("ring.model", "\"modal\""), ("ring.stiffness_scale", "100")]),
        &OutputOptions::default(),
        &Caches::new(),
    )
    .unwrap();
    for k in [
        "rms_rel_acc_sun_mean_m_s2",
        "rms_rel_acc_ring_mean_m_s2",
        "dynamic_factor_sun",
        "dynamic_factor_ring",
        "load_sharing_sun_max",
    ] {
        let (a, b) = (rigid.f64(k), stiff.f64(k));
        assert!(rel(b, a) < 5e-3, "{k}: rigid {a} vs 1e4× stiff modal {b}");
    }
    let k = "rms_rel_acc_ring_mean_m_s2";
    assert!(rel(softer.f64(k), rigid.f64(k)) > rel(stiff.f64(k), rigid.f64(k)));
}

/// Consistency: the coupled modal analysis with the ring modes removed equals the rigid
/// (Lin & Parker) analysis.
#[test]
fn coupled_analysis_without_ring_modes_is_the_rigid_analysis() {
    let sys = paper(&[("mesh.time_varying", "\"constant\"")]);
    let d = equations(&sys, &Caches::new()).unwrap();
    let coupled = coupled::analyse(&d).unwrap();
    let omega = sys.kinematics().unwrap().omega_carrier;
    let rigid = modal::analyse(&gearsweep::model::lumped::LumpedModel::new(&sys), omega).unwrap();
    assert_eq!(coupled.len(), rigid.modes.len());
    for (c, m) in coupled.iter().zip(&rigid.modes) {
        assert!((c.frequency_hz - m.frequency_hz).abs() <= 1e-9 * m.frequency_hz.max(1.0));
        assert_eq!(c.ring_share, 0.0);
    }
}

/// Elastic-ring selection rule (mesh phases of [Parker & Lin 2004], moving mesh points): the
/// modal force of harmonic l on a ring mode of order m, at the fixed-frame frequency
/// (l z_r ± m) f_carrier, vanishes (≤ 1e-9 relative) unless (l z_r ± m) ≡ 0 (mod N) with
/// tooth-count phasing, unless m ≡ 0 (mod N) in phase.
#[test]
fn elastic_ring_selection_rules() {
    for phasing in ["tooth-count", "in-phase"] {
        for n in [3usize, 4, 5] {
            let sys = paper(&[
                ("planets.count", &n.to_string()),
                ("planets.phasing", &format!("\"{phasing}\"")),
                ("planets.enforce_assembly", "false"),
                ("ring.model", "\"modal\""),
            ]);
            let sel = checks::elastic_selection(
                &sys,
                published().paper.table1.ring_teeth,
                3,
                &Caches::new(),
            )
            .unwrap();
            assert!(sel.forbidden_cases > 0 && sel.cases == 2 * 4 * 20);
            assert!(
                sel.max_forbidden <= 1e-9,
                "{phasing} N={n}: a forbidden order gets {:e}",
                sel.max_forbidden
            );
            assert!(
                sel.max_allowed > 1e-3,
                "{phasing} N={n}: allowed orders not loaded"
            );
        }
    }
}
