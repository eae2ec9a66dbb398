use std::f64::consts::PI;

use crate::model::raw::RawRing;
use crate::model::raw::{RingModelKind, RingSource};
use crate::model::ring::*;
use crate::model::samples;
use crate::model::system::System;
use crate::source::SpecError;

/// The analytic ring of a system's rim.
fn analytic(sys: &System, max_order: usize, foundation: f64) -> Vec<RingMode> {
    let rim = RimSection::of(sys.gears().as_ref().unwrap()).unwrap();
    analytic_thin_ring(&rim, sys.material(), max_order, foundation, 0.02)
}

const HEADER: &str =
    "label,frequency_hz,damping_ratio,modal_mass_kg,order,orientation,radial,tangential,type";

fn table(row: &str) -> String {
    format!("# comment\n{HEADER}\n3ND-a,645.37,0.02,9.5,3,cos,1,-0.3333,nodal-diameter\n{row}\n")
}

fn fails(text: &str) -> SpecError {
    parse_ring_modes("m.csv", text, 0.02).expect_err("must fail")
}

/// The shipped modal table saved by a spreadsheet program (UTF-8 byte order mark, CRLF line
/// ends, every field quoted) reads as the table itself.
#[test]
fn a_spreadsheet_saved_table_reads_as_the_plain_one() {
    let plain = include_str!("../../../sweeps/systems/paper-l-ring-modes.csv");
    let quoted: String = plain
        .lines()
        .map(|l| {
            if l.trim_start().starts_with('#') || l.trim().is_empty() {
                l.to_string()
            } else {
                l.split(',')
                    .map(|f| format!("\"{f}\""))
                    .collect::<Vec<_>>()
                    .join(",")
            }
        })
        .map(|l| l + "\r\n")
        .collect();
    let excel = format!("\u{feff}{quoted}");
    let a = parse_ring_modes("m.csv", plain, 0.02).unwrap();
    let b = parse_ring_modes("m.csv", &excel, 0.02).unwrap();
    assert!(!a.is_empty());
    assert_eq!(a, b);
    // A quoted label may hold the separator.
    let t = table("\"NC, up\",2069,,17.1,0,cos,1,0,nodal-circle-up");
    assert_eq!(
        parse_ring_modes("m.csv", &t, 0.02).unwrap()[1].label,
        "NC, up"
    );
}

#[test]
fn parses_a_table_with_default_damping() {
    let t = table("NC,2069,,17.1,0,cos,1,0,nodal-circle-up");
    let m = parse_ring_modes("m.csv", &t, 0.03).unwrap();
    assert_eq!(m.len(), 2);
    assert_eq!(m[0].order, 3);
    assert_eq!(m[0].damping_ratio, 0.02);
    assert_eq!(m[1].damping_ratio, 0.03);
    assert_eq!(m[1].kind, RingModeType::NodalCircleUp);
    // Columns in any order, damping column absent.
    let t = "type,label,order,orientation,frequency_hz,modal_mass_kg,radial,tangential\n\
             coupling-2,C2,2,sin,2567.8,10.7,1,-0.5\n";
    let m = parse_ring_modes("m.csv", t, 0.05).unwrap();
    assert_eq!(m[0].orientation, Orientation::Sin);
    assert_eq!(m[0].damping_ratio, 0.05);
    assert_eq!(m[0].kind, RingModeType::Coupling2);
}

#[test]
fn errors_name_file_line_and_column() {
    let e = fails("label,frequency_hz,order\n");
    assert_eq!((e.file.as_str(), e.line), ("m.csv", Some(1)));
    assert_eq!(e.key, "modal_mass_kg", "{e}");
    let cases = [
        ("x,-5,0.02,9.5,3,cos,1,-0.3,nodal-diameter", "frequency_hz"),
        ("x,0,0.02,9.5,3,cos,1,-0.3,nodal-diameter", "frequency_hz"),
        ("x,abc,0.02,9.5,3,cos,1,-0.3,nodal-diameter", "frequency_hz"),
        ("x,700,0.02,0,3,cos,1,-0.3,nodal-diameter", "modal_mass_kg"),
        ("x,700,0.02,9.5,2.5,cos,1,-0.3,nodal-diameter", "order"),
        ("x,700,0.02,9.5,-1,cos,1,-0.3,nodal-diameter", "order"),
        ("x,700,0.02,9.5,3,tan,1,-0.3,nodal-diameter", "orientation"),
        ("x,700,0.02,9.5,3,cos,1,-0.3,wobble", "type"),
        ("x,700,1.0,9.5,3,cos,1,-0.3,nodal-diameter", "damping_ratio"),
        (
            "x,700,-0.1,9.5,3,cos,1,-0.3,nodal-diameter",
            "damping_ratio",
        ),
        ("x,700,0.02,9.5,3,cos,,-0.3,nodal-diameter", "radial"),
    ];
    for (row, key) in cases {
        let e = fails(&table(row));
        assert_eq!(e.line, Some(4), "{row}: {e}");
        assert_eq!(e.key, key, "{row}: {e}");
        assert_eq!(e.file, "m.csv");
    }
    assert!(
        fails(&table("x,700,0.02,9.5,2.5,cos,1,-0.3,nodal-diameter"))
            .rule
            .contains("non-negative integer")
    );
    assert_eq!(fails(&format!("{HEADER},extra\n")).key, "extra");
    assert!(fails(&format!("{HEADER}\n")).rule.contains("no modes"));
}

/// The parser's column list equals `schemas/ring-modes.v1.json`.
#[test]
fn columns_match_schema() {
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("../../../schemas/ring-modes.v1.json")).unwrap();
    assert_eq!(schema["version"], 1);
    assert_eq!(schema["comment_prefix"], "#");
    let cols = schema["columns"].as_array().unwrap();
    assert_eq!(cols.len(), COLUMNS.len());
    for (s, c) in cols.iter().zip(COLUMNS.iter()) {
        assert_eq!(s["name"], c.name);
        assert_eq!(s["type"], c.kind);
        assert_eq!(s["unit"], c.unit);
        assert_eq!(s["required"], c.required);
        assert!(s["meaning"].as_str().is_some_and(|m| !m.is_empty()));
    }
    let types: Vec<&str> = schema["columns"][8]["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let ours: Vec<&str> = RingModeType::ALL.iter().map(|t| t.as_str()).collect();
    assert_eq!(types, ours);
}

/// With no foundation the analytic ring reproduces
/// ω_m² = EI m²(m²−1)²/(ρ A R⁴ (m²+1)) for m = 2..6 to 1e-9 relative.
#[test]
fn analytic_free_ring_matches_inextensional_formula() {
    let sys = samples::paper_l_ring(3);
    let modes = analytic(&sys, 6, 0.0);
    let g = sys.gears().as_ref().unwrap();
    let (e, rho) = (sys.material().youngs_modulus, sys.material().density);
    let (b, h) = (g.face_width, g.ring.blank - g.ring.root);
    let r = 0.5 * (g.ring.blank + g.ring.root);
    let (a, i) = (b * h, b * h.powi(3) / 12.0);
    for m in 2..=6u32 {
        let mf = f64::from(m);
        let w2 =
            e * i * mf * mf * (mf * mf - 1.0).powi(2) / (rho * a * r.powi(4) * (mf * mf + 1.0));
        let want = w2.sqrt() / (2.0 * PI);
        let got: Vec<&RingMode> = modes.iter().filter(|x| x.order == m).collect();
        assert_eq!(got.len(), 2, "m = {m}: a cos/sin pair");
        assert_ne!(got[0].orientation, got[1].orientation);
        for x in got {
            let rel = ((x.frequency_hz - want) / want).abs();
            assert!(rel < 1e-9, "m = {m}: {} vs {want} Hz", x.frequency_hz);
            assert!((x.tangential + 1.0 / mf).abs() < 1e-15);
        }
    }
    let breathing = modes.iter().find(|x| x.order == 0).unwrap();
    let want = (e / (rho * r * r)).sqrt() / (2.0 * PI);
    assert!(((breathing.frequency_hz - want) / want).abs() < 1e-12);
    assert!(
        modes
            .windows(2)
            .all(|w| w[0].frequency_hz <= w[1].frequency_hz)
    );
}

#[test]
fn foundation_stiffens_every_mode() {
    let sys = samples::paper_l_ring(3);
    let free = analytic(&sys, 4, 0.0);
    let held = analytic(&sys, 4, 1e10);
    let rim = RimSection::of(sys.gears().as_ref().unwrap()).unwrap();
    let kf = 1e10 * rim.width;
    let (rho, a) = (sys.material().density, rim.area());
    for m in [0u32, 2, 3, 4] {
        let f0 = free.iter().find(|x| x.order == m).unwrap().frequency_hz;
        let f1 = held.iter().find(|x| x.order == m).unwrap().frequency_hz;
        let mf = f64::from(m).max(0.0);
        // Added ω² = k_f m²/(ρA(m²+1)) (m ≥ 2) or k_f/(ρA) (m = 0).
        let add = if m == 0 {
            kf / (rho * a)
        } else {
            kf * mf * mf / (rho * a * (mf * mf + 1.0))
        };
        let w0 = 2.0 * PI * f0;
        let w1 = 2.0 * PI * f1;
        assert!(((w1 * w1 - w0 * w0) / add - 1.0).abs() < 1e-9, "m = {m}");
    }
}

/// The shipped paper CSV: the paper's Table 2 frequencies (`model::reference`) and
/// thin-ring masses re-derived from the paper system's rim (M = ρ A R_m π (1 + 1/m²),
/// 2π ρ A R_m for m = 0).
#[test]
fn paper_table_matches_table_2_and_rim_masses() {
    let table2: Vec<f64> = crate::model::reference::published()
        .paper
        .table2
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .collect();
    let orders = [3, 3, 4, 4, 2, 2, 5, 5, 1, 1, 6, 6, 0, 7, 7, 1, 1, 0, 0, 2];
    let model = samples::paper_modes();
    assert_eq!(model.modes.len(), 20);
    let sys = samples::paper_l_ring(3);
    let rim = RimSection::of(sys.gears().as_ref().unwrap()).unwrap();
    assert!((rim.thickness - 0.012375).abs() < 1e-9, "{rim:?}");
    for (k, mode) in model.modes.iter().enumerate() {
        assert_eq!(mode.frequency_hz, table2[k], "order {}", k + 1);
        assert_eq!(mode.order, orders[k], "order {}", k + 1);
        let want = rim.modal_mass(sys.material().density, mode.order);
        assert!(
            ((mode.modal_mass - want) / want).abs() < 1e-6,
            "{}: {} vs {want}",
            mode.label,
            mode.modal_mass
        );
        let t = if mode.order == 0 {
            0.0
        } else {
            -1.0 / f64::from(mode.order)
        };
        assert!((mode.tangential - t).abs() < 1e-9, "{}", mode.label);
        assert_eq!(mode.radial, 1.0);
    }
    assert_eq!(model.modes[12].kind, RingModeType::NodalCircleUp);
    assert_eq!(model.modes[17].kind, RingModeType::NodalCircleDown);
    assert_eq!(model.modes[15].kind, RingModeType::Coupling1);
    assert_eq!(model.modes[18].kind, RingModeType::Unclassified);
    assert_eq!(model.modes[19].kind, RingModeType::Coupling2);
    assert!((model.mesh_radius - 0.3078).abs() < 1e-9);
}

#[test]
fn shape_convention() {
    let mut m = samples::paper_modes().modes[0].clone();
    let (w, v) = m.shape_at(0.0);
    assert_eq!((w, v), (1.0, 0.0));
    m.orientation = Orientation::Sin;
    let th = 0.3;
    let (w, v) = m.shape_at(th);
    assert!((w - (3.0 * th).sin()).abs() < 1e-12);
    assert!((v - m.tangential * -(3.0 * th).cos()).abs() < 1e-12);
}

#[test]
fn load_follows_the_ring_settings() {
    let csv = samples::PAPER_L_RING_MODES_CSV.to_string();
    let read = |p: &str| -> Result<String, String> {
        if p == "paper-l-ring-modes.csv" {
            Ok(csv.clone())
        } else {
            Err(format!("no file {p}"))
        }
    };
    let with = |edit: &dyn Fn(&mut RawRing)| {
        System::from_toml_str_with("paper.toml", samples::PAPER_L_RING_TOML, &read, |raw| {
            edit(raw.ring.as_mut().unwrap())
        })
    };
    let rigid = samples::paper_l_ring(3);
    assert_eq!(rigid.ring_model(), &None);
    assert_eq!(load(&rigid.ring_input(), &read).unwrap(), None);
    let named = load_modes(&rigid.ring_input(), &read).unwrap().unwrap();
    assert_eq!(named.modes.len(), 20);
    let modal = with(&|r| {
        r.model = Some(RingModelKind::Modal);
        r.stiffness_scale = Some(4.0);
    })
    .unwrap();
    let m = modal.ring_model().as_ref().unwrap();
    assert!((m.modes[0].frequency_hz - 2.0 * 645.37).abs() < 1e-9);
    assert_eq!(load(&modal.ring_input(), &read).unwrap().as_ref(), Some(m));
    let analytic = with(&|r| {
        r.model = Some(RingModelKind::Modal);
        r.source = Some(RingSource::Analytic);
        r.max_order = Some(5);
    })
    .unwrap();
    assert_eq!(
        analytic.ring_model().as_ref().unwrap().modes.len(),
        1 + 2 * 4
    );
    // A modal ring whose table cannot be read is refused at construction.
    let e = with(&|r| {
        r.model = Some(RingModelKind::Modal);
        r.modes_file = Some("nope.csv".into());
    })
    .unwrap_err();
    assert_eq!(e.file, "nope.csv");
    // A rigid ring naming an unreadable table is valid (the table is not read).
    let rigid_missing = with(&|r| r.modes_file = Some("nope.csv".into())).unwrap();
    assert_eq!(rigid_missing.ring_model(), &None);
}

/// A mode on the mesh circle with the given harmonic coefficients (unit generalised mass).
fn circle_mode(
    number: usize,
    freq_hz: f64,
    m: u32,
    coefficients: [(f64, f64); 3],
) -> crate::model::frd::CircleMode {
    let e = coefficients.map(|(c, s)| c * c + s * s);
    let sum: f64 = e.iter().sum();
    crate::model::frd::CircleMode {
        number,
        freq_hz,
        harmonic: m,
        coefficients,
        energy_split: e.map(|x| x / sum),
        modal_mass_kg: 1.0,
        max_disp_m: 0.05,
    }
}

#[test]
fn imported_twins_turned_by_any_angle_become_cos_and_sin_shapes() {
    // The cos shape (R, T, Z) = (a, −a/3, 0.2a) of m = 3 and its sin twin, mixed by γ as a 3-D
    // mesh returns them.
    let (a, t, z) = (0.02, -0.02 / 3.0, 0.004);
    let cos_shape = [(a, 0.0), (0.0, t), (z, 0.0)];
    let sin_shape = [(0.0, a), (-t, 0.0), (0.0, z)];
    let mix = |p: f64, q: f64| -> [(f64, f64); 3] {
        [0, 1, 2].map(|j| {
            (
                p * cos_shape[j].0 + q * sin_shape[j].0,
                p * cos_shape[j].1 + q * sin_shape[j].1,
            )
        })
    };
    let g: f64 = 0.7;
    let circle = [
        circle_mode(1, 1e-3, 1, mix(1.0, 0.0)),
        circle_mode(2, 645.37, 3, mix(g.cos(), g.sin())),
        circle_mode(3, 645.38, 3, mix(-g.sin(), g.cos())),
        circle_mode(4, 900.0, 0, [(0.0, 0.0), (0.01, 0.0), (0.0, 0.0)]),
    ];
    let modes = modes_from_circle(&circle, 0.02, 1.0);
    // The free-body mode (1e-3 Hz) is left out.
    assert_eq!(modes.len(), 3);
    let (c, s) = (&modes[0], &modes[1]);
    assert_eq!(
        (c.order, c.orientation, c.frequency_hz),
        (3, Orientation::Cos, 645.37)
    );
    assert_eq!(
        (s.order, s.orientation, s.frequency_hz),
        (3, Orientation::Sin, 645.38)
    );
    // Exact twins: R = 1, T = −1/3, M = 1/a² to round-off.
    for m in [c, s] {
        assert!((m.radial - 1.0).abs() < 1e-12, "{m:?}");
        assert!((m.tangential + 1.0 / 3.0).abs() < 1e-12, "{m:?}");
        assert!(
            (m.modal_mass / (1.0 / (a * a)) - 1.0).abs() < 1e-12,
            "{m:?}"
        );
        assert_eq!(m.kind, RingModeType::NodalDiameter);
    }
    // Torsion: no radial motion, so the tangential amplitude is scaled to 1.
    let tor = &modes[2];
    assert_eq!((tor.order, tor.kind), (0, RingModeType::Unclassified));
    assert!(tor.radial.abs() < 1e-12 && (tor.tangential - 1.0).abs() < 1e-12);
    assert!((tor.modal_mass - 1e4).abs() < 1e-6);
    // With a lever (R_pitch / R of the circle) the torsion mode's T/√M is λ u_θ: M = 1/(λ u_θ)²;
    // every other mode unchanged.
    let lever = 0.97;
    let levered = modes_from_circle(&circle, 0.02, lever);
    let t2 = &levered[2];
    assert!(
        (t2.modal_mass - 1e4 / (lever * lever)).abs() < 1e-6,
        "{t2:?}"
    );
    assert!((t2.tangential - 1.0).abs() < 1e-12, "{t2:?}");
    assert_eq!(levered[..2], modes[..2]);
}

/// The shipped Table-2 set made axisymmetric (`RingModel::with_exact_twins`): its 8 twin
/// pairs at their mean frequency (3ND 645.37 and 645.62 Hz → 645.495 Hz), its lone coupling
/// mode (C2, m = 2) given a sin twin, the m = 0 modes as they are; every m ≥ 1 mode then has
/// a partner of the other orientation with equal data, and a set already in exact twins is
/// returned as `None`.
#[test]
fn table_two_made_axisymmetric_has_exact_twins() {
    let text = include_str!("../../../sweeps/systems/paper-l-ring-modes.csv");
    let modes = parse_ring_modes("t.csv", text, 0.02).unwrap();
    let set = RingModel {
        modes,
        mesh_radius: 0.3,
        source: "table".into(),
    };
    let twin = set.with_exact_twins().expect("Table 2's twins are split");
    assert_eq!(twin.modes.len(), set.modes.len() + 1);
    let f = |label: &str| {
        twin.modes
            .iter()
            .find(|m| m.label == label)
            .unwrap()
            .frequency_hz
    };
    assert_eq!(f("3ND-a"), 0.5 * (645.37 + 645.62));
    assert_eq!(f("3ND-b"), f("3ND-a"));
    assert_eq!(f("C2-twin"), 2567.8);
    assert_eq!(f("NC-up"), 2069.0);
    for m in twin.modes.iter().filter(|m| m.order > 0) {
        let partners = twin
            .modes
            .iter()
            .filter(|t| {
                t.order == m.order
                    && t.orientation != m.orientation
                    && (
                        t.frequency_hz,
                        t.modal_mass,
                        t.radial,
                        t.tangential,
                        t.damping_ratio,
                    ) == (
                        m.frequency_hz,
                        m.modal_mass,
                        m.radial,
                        m.tangential,
                        m.damping_ratio,
                    )
            })
            .count();
        assert_eq!(partners, 1, "{}", m.label);
    }
    assert!(twin.with_exact_twins().is_none());
}
