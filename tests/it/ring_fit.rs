//! The paper's ring reconstructed: the shipped fitted structure against Table 2, the
//! `ring-fit` command on real files, and the ring structure's rigid limit.

use gearsweep::model::reference::published;
use gearsweep::model::ring::fe_inputs;
use gearsweep::model::ring_fe::{FeOptions, RingFeCache};
use gearsweep::model::ring_fit::{compare, targets};
use gearsweep::model::system::System;
use gearsweep::post::record::OutputOptions;
use gearsweep::post::run::simulate;
use gearsweep::solve::run::Caches;

use crate::common::*;

/// The shipped fitted system with `sets` applied.
fn fitted(sets: &[(&str, &str)]) -> System {
    let path = system("paper-l-ring-fitted.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    System::from_toml_str_with_sets("paper-l-ring-fitted.toml", &text, &sets, &|_| {
        Err("no files".into())
    })
    .unwrap()
}

/// Acceptance of the reconstruction (docs/RING.md §7): on the default FE refinement the
/// shipped structure's modes deviate from Table 2's 20 frequencies by at most 2 % RMS, and
/// its first 20 modes have Table 2's families in Table 2's order, doublets and singles alike.
#[test]
fn fitted_paper_ring_matches_table2() {
    let sys = fitted(&[]);
    let st = sys.ring_body().structure.as_ref().unwrap();
    let (elastic, probes) = fe_inputs(st, sys.material());
    let fe = RingFeCache::new()
        .modes(&st.section, &elastic, &FeOptions::default(), &probes)
        .unwrap();
    let t = targets(&published().paper.table2.modes).unwrap();
    let c = compare(&fe, &t);
    assert!(c.rms <= 0.02, "RMS deviation {:.4}", c.rms);
    assert!(
        c.pattern_matches(),
        "paper {:?}\nfitted {:?}",
        c.pattern_paper,
        c.pattern_fe
    );
}

/// `gearsweep ring-fit … --max-iterations 0 --json` on the shipped file reports the shipped
/// structure as it is (start = fitted) with the same RMS as the library comparison, one
/// residual per Table 2 mode; a key that is not written in the file is a bad input (exit 2).
#[test]
fn ring_fit_command_reports_the_residuals_of_a_system() {
    let path = system("paper-l-ring-fitted.toml");
    let p = path.to_str().unwrap();
    let v = run_json(&["ring-fit", p, "--max-iterations", "0", "--json"]);
    let rows = v["fitted"]["residuals"].as_array().unwrap();
    assert_eq!(rows.len(), 20);
    assert_eq!(v["start"]["rms"], v["fitted"]["rms"]);
    for k in v["keys"].as_array().unwrap() {
        assert_eq!(k["start_mm"], k["fitted_mm"]);
    }
    let rms = v["fitted"]["rms"].as_f64().unwrap();
    assert!(rms <= 0.02, "{rms}");
    let out = run(&["ring-fit", p, "--key", "web.inset_mm", "--max-iterations", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("ring.structure.web.inset_mm"), "{err}");
}

/// Metrics the rigid-limit comparisons read.
const METRICS: [&str; 5] = [
    "rms_rel_acc_sun_mean_m_s2",
    "rms_rel_acc_ring_mean_m_s2",
    "dynamic_factor_sun",
    "dynamic_factor_ring",
    "load_sharing_sun_max",
];

/// The rigid limit of the ring structure (docs/RING.md §7.3): with the structure 100× stiffer
/// (`ring.stiffness_scale` = 100 stands for its E × 100: modal stiffnesses and the static
/// supports alike) the coupled run's metrics equal those of the rigid ring resting on that
/// structure's own static stiffness (the default supports) within 0.5 %; and with no ring
/// mode coupled (`ring.max_frequency_hz` below every mode) the coupled run is the rigid run.
/// Both runs of a pair use the same time step.
#[test]
fn stiff_structure_ring_is_the_rigid_ring_on_its_static_supports() {
    let step = ("solver.steps_per_mesh_cycle", "400");
    let scale = ("ring.stiffness_scale", "100");
    let rigid = fitted(&[step, scale]);
    let k = rigid.ring_body().support.unwrap();
    assert!(rel(rigid.lumped().k_ring, 100.0 * k.radial_n_per_m) < 1e-12);
    let run = |s: &System| simulate(s, &OutputOptions::default(), &Caches::new()).unwrap();
    let a = run(&rigid);
    let b = run(&fitted(&[("ring.model", "\"modal\""), step, scale]));
    for m in METRICS {
        let (x, y) = (a.f64(m), b.f64(m));
        assert!(rel(y, x) < 5e-3, "{m}: rigid {x} vs 100× stiff structure {y}");
    }
    let none = run(&fitted(&[
        ("ring.model", "\"modal\""),
        ("ring.max_frequency_hz", "1.0"),
        step,
        scale,
    ]));
    for m in METRICS {
        assert!(rel(none.f64(m), a.f64(m)) < 1e-9, "{m}");
    }
}
