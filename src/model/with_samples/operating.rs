//! The load law of `[operating]` on the paper's set: the torque a speed gets, the keys a law
//! needs, and the tooth-load range of the mesh-stiffness models.

use std::f64::consts::PI;

use crate::model::operating::{LoadLaw, MAX_CONTACT_STRESS_PA, MIN_TOOTH_LOAD_N_PER_MM};
use crate::model::samples::{PAPER_L_RING_TOML, embedded, paper_l_ring_with};
use crate::model::system::System;

/// The rated torque of the paper's Table 1: P/ω at the rated speed.
fn rated_torque() -> f64 {
    2958.8e3 / (1128.0 * 2.0 * PI / 60.0)
}

fn with(text: &str, sets: &[(&str, &str)]) -> Result<System, crate::source::SpecError> {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    System::from_toml_str_with_sets("paper-l-ring.toml", text, &sets, &embedded)
}

/// The shipped set holds the rated torque at every speed (default law and as written); the
/// power law gives P/ω_s, 11.28× the rated torque at 100 rpm. Relative 1e-12: the torque is
/// one division, exact to rounding.
#[test]
fn torque_law_keeps_the_rated_torque_and_power_law_the_power() {
    let t = rated_torque();
    for rpm in ["100.0", "1128.0", "7000.0"] {
        let s = paper_l_ring_with(&[("operating.sun_speed_rpm", rpm)]);
        assert_eq!(s.operating().load, LoadLaw::Torque);
        assert!((s.operating().sun_torque / t - 1.0).abs() < 1e-12, "{rpm}");
    }
    let s = paper_l_ring_with(&[
        ("operating.sun_speed_rpm", "100.0"),
        ("operating.load", "\"power\""),
    ]);
    assert!((s.operating().sun_torque / (t * 11.28) - 1.0).abs() < 1e-12);
    // The default law is the torque law: the shipped file without its `load` line.
    let text = PAPER_L_RING_TOML.replace("load = \"torque\"", "");
    let s = with(&text, &[("operating.sun_speed_rpm", "300.0")]).unwrap();
    assert!((s.operating().sun_torque / t - 1.0).abs() < 1e-12);
}

/// A law without what it needs, or a load given twice, names the key.
#[test]
fn a_law_without_its_rated_speed_names_the_key() {
    let no_rated = PAPER_L_RING_TOML.replace("rated_speed_rpm = 1128.0", "");
    let e = with(&no_rated, &[]).unwrap_err();
    assert_eq!(e.key, "operating.rated_speed_rpm");
    assert!(e.rule.contains("load = \"torque\""), "{}", e.rule);
    let torque = no_rated.replace("power_kw = 2958.8", "sun_torque_nm = 25048.3");
    assert!(with(&torque, &[]).is_ok());
    let e = with(&torque, &[("operating.load", "\"power\"")]).unwrap_err();
    assert_eq!(e.key, "operating.rated_speed_rpm");
    let s = with(
        &torque,
        &[
            ("operating.load", "\"power\""),
            ("operating.rated_speed_rpm", "1128.0"),
            ("operating.sun_speed_rpm", "564.0"),
        ],
    )
    .unwrap();
    assert!((s.operating().sun_torque / (2.0 * 25048.3) - 1.0).abs() < 1e-12);
    let e = with(PAPER_L_RING_TOML, &[("operating.sun_torque_nm", "1.0")]).unwrap_err();
    assert_eq!(e.key, "operating.power_kw");
    let e = with(PAPER_L_RING_TOML, &[("operating.rated_speed_rpm", "0.0")]).unwrap_err();
    assert_eq!(e.key, "operating.rated_speed_rpm");
    let e = with(
        PAPER_L_RING_TOML,
        &[
            ("operating.load", "\"power\""),
            ("operating.sun_speed_rpm", "0.0"),
        ],
    )
    .unwrap_err();
    assert_eq!(e.key, "operating.load");
}

/// The rated point of N = 3 and 5 lies in the stiffness models' range; the power law at
/// 100 rpm exceeds the static contact limit and a tenth of the rated torque falls below the
/// ISO load limit: each is a warning of the system, and only then.
#[test]
fn tooth_load_range_warns_outside_and_only_outside() {
    for n in ["3", "5"] {
        let s = paper_l_ring_with(&[("planets.count", n)]);
        let t = s.tooth_load().unwrap();
        assert!(t.in_range(), "N = {n}: {t:?}");
        assert!(s.tooth_load_warning().is_none());
        assert!(s.warnings().iter().all(|w| !w.contains("tooth load")));
    }
    // F_t/b of N = 3 at the rated torque: T_s/(3 r_s b), r_s = 3.8 · 48/2 mm, b = 88 mm.
    let s = paper_l_ring_with(&[]);
    let want = rated_torque() / (3.0 * 0.0912 * 0.088) * 1e-3;
    let got = s.tooth_load().unwrap().per_width_n_per_mm;
    assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
    let hot = paper_l_ring_with(&[
        ("operating.sun_speed_rpm", "100.0"),
        ("operating.load", "\"power\""),
    ]);
    let t = hot.tooth_load().unwrap();
    assert!(t.contact_stress > MAX_CONTACT_STRESS_PA, "{t:?}");
    let w = hot.tooth_load_warning().unwrap();
    assert!(w.contains("contact stress"), "{w}");
    assert!(hot.warnings().contains(&w));
    let low = paper_l_ring_with(&[("operating.power_kw", "100.0")]);
    let t = low.tooth_load().unwrap();
    assert!(t.per_width_n_per_mm < MIN_TOOTH_LOAD_N_PER_MM, "{t:?}");
    assert!(low.tooth_load_warning().unwrap().contains("below"));
    // A constant stiffness model has no load range.
    let c = paper_l_ring_with(&[
        ("operating.power_kw", "100.0"),
        ("mesh.time_varying", "\"constant\""),
    ]);
    assert!(c.tooth_load_warning().is_none());
}
