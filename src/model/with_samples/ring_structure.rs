//! `[ring.structure]` on the paper's gear set: the section it builds and every rule's error
//! (file, line, key).

use crate::model::ring_fe::section::{Block, Clamp};
use crate::model::ring_structure::RingStructure;
use crate::model::samples::{PAPER_L_RING_TOML, embedded};
use crate::model::system::System;
use crate::source::SpecError;

/// The paper's ring root radius, m: pitch 162 × 3.8 / 2 = 307.8 mm plus the dedendum 4.825 mm.
const ROOT_M: f64 = 0.312_625;

/// An L-ring: 20 mm rim, 10 mm web 60 mm long, 40 mm flange 15 mm thick, clamped on the flange.
const L_RING: &str = "
[ring.structure]
rim_thickness_mm = 20.0

[ring.structure.web]
thickness_mm = 10.0
length_mm = 60.0

[ring.structure.flange]
thickness_mm = 15.0
length_mm = 40.0

[ring.structure.clamp]
face = \"flange\"
";

/// The paper system with `structure` appended (after its `[ring]` table).
fn text(structure: &str) -> String {
    format!("{PAPER_L_RING_TOML}{structure}")
}

fn build(structure: &str) -> Result<RingStructure, SpecError> {
    let sys = System::from_toml_str("sys.toml", &text(structure), &embedded)?;
    Ok(sys.ring_body().structure.clone().expect("a structure"))
}

/// The error of `structure`, checked to name `key` at the line of `at` in the file.
fn fails(structure: &str, key: &str, at: &str) -> SpecError {
    let t = text(structure);
    let e = build(structure).expect_err("must fail");
    let line = t.lines().position(|l| l.contains(at)).map(|i| i + 1);
    assert_eq!(e.key, key, "{e}");
    assert_eq!(e.file, "sys.toml", "{e}");
    assert_eq!(e.line, line, "{e}");
    e
}

/// Equal within 1e-12 m (the mm → m conversion of the keys' round values).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

fn same_block(a: &Block, b: [f64; 4]) -> bool {
    close(a.r_in_m, b[0])
        && close(a.r_out_m, b[1])
        && close(a.z_min_m, b[2])
        && close(a.z_max_m, b[3])
}

#[test]
fn an_l_ring_becomes_three_blocks_in_metres() {
    let s = build(L_RING).unwrap();
    let names: Vec<&str> = s.segments.iter().map(|g| g.name).collect();
    assert_eq!(names, ["rim", "web", "flange"]);
    let r1 = ROOT_M + 0.020;
    let b = &s.section.blocks;
    assert!(same_block(&b[0], [ROOT_M, r1, 0.0, 0.088]), "{:?}", b[0]);
    assert!(
        same_block(&b[1], [r1 - 0.010, r1, 0.088, 0.148]),
        "{:?}",
        b[1]
    );
    assert!(
        same_block(&b[2], [r1, r1 + 0.040, 0.133, 0.148]),
        "{:?}",
        b[2]
    );
    match s.section.clamps[..] {
        [
            Clamp::AxialFace {
                z_m,
                r_min_m,
                r_max_m,
            },
        ] => {
            assert!(close(z_m, 0.148) && close(r_min_m, r1) && close(r_max_m, r1 + 0.040));
        }
        ref c => panic!("{c:?}"),
    }
    assert!(close(s.mesh_point.r_m, ROOT_M) && close(s.mesh_point.z_m, 0.044));
    assert!(close(s.rim_probe.r_m, r1) && close(s.rim_probe.z_m, 0.044));
}

#[test]
fn teeth_layer_web_inset_flange_position_and_bolt_circle() {
    let s = build(
        "
[ring.structure]
rim_thickness_mm = 20.0
rim_width_mm = 80.0
teeth_layer_mm = 4.0
[ring.structure.web]
thickness_mm = 8.0
length_mm = 50.0
inset_mm = 2.0
[ring.structure.flange]
thickness_mm = 10.0
length_mm = 30.0
position_mm = 5.0
[ring.structure.clamp]
face = \"flange\"
circle_diameter_mm = 710.0
",
    )
    .unwrap();
    let names: Vec<&str> = s.segments.iter().map(|g| g.name).collect();
    assert_eq!(names, ["rim", "teeth layer", "web", "flange", "flange"]);
    let r1 = ROOT_M + 0.020;
    let b = &s.section.blocks;
    assert!(
        same_block(&b[1], [ROOT_M - 0.004, ROOT_M, 0.0, 0.080]),
        "{:?}",
        b[1]
    );
    assert!(
        same_block(&b[2], [r1 - 0.010, r1 - 0.002, 0.080, 0.130]),
        "{:?}",
        b[2]
    );
    // The flange stands on the web's outer surface, its far face 5 mm short of the web's end,
    // split at the bolt circle r = 355 mm.
    assert!(
        same_block(&b[3], [r1 - 0.002, 0.355, 0.115, 0.125]),
        "{:?}",
        b[3]
    );
    assert!(
        same_block(&b[4], [0.355, r1 + 0.028, 0.115, 0.125]),
        "{:?}",
        b[4]
    );
    assert!(
        clamped(&s, true, [0.125, 0.355, 0.355]),
        "{:?}",
        s.section.clamps
    );
    assert!(close(s.mesh_point.r_m, ROOT_M - 0.004) && close(s.mesh_point.z_m, 0.040));
}

/// The clamp's numbers: (z, r_min, r_max) of an axial face, (r, z_min, z_max) of a cylinder.
fn clamp_numbers(c: &Clamp) -> (bool, [f64; 3]) {
    match *c {
        Clamp::AxialFace {
            z_m,
            r_min_m,
            r_max_m,
        } => (true, [z_m, r_min_m, r_max_m]),
        Clamp::RadialFace {
            r_m,
            z_min_m,
            z_max_m,
        } => (false, [r_m, z_min_m, z_max_m]),
    }
}

fn clamped(s: &RingStructure, axial: bool, want: [f64; 3]) -> bool {
    let [c] = &s.section.clamps[..] else {
        return false;
    };
    let (a, v) = clamp_numbers(c);
    a == axial && (0..3).all(|j| close(v[j], want[j]))
}

#[test]
fn rim_only_clamps_on_its_outer_cylinder_or_side_face() {
    let s = build("[ring.structure]\nrim_thickness_mm = 25.0\nclamp = { face = \"rim-outer\" }\n")
        .unwrap();
    assert!(
        clamped(&s, false, [ROOT_M + 0.025, 0.0, 0.088]),
        "{:?}",
        s.section.clamps
    );
    let s = build("[ring.structure]\nrim_thickness_mm = 25.0\nclamp = { face = \"rim-side\" }\n")
        .unwrap();
    assert!(
        clamped(&s, true, [0.0, ROOT_M, ROOT_M + 0.025]),
        "{:?}",
        s.section.clamps
    );
}

#[test]
fn bad_lengths_name_their_key_and_line() {
    let e = fails(
        &L_RING.replace("rim_thickness_mm = 20.0", "rim_thickness_mm = 0.0"),
        "ring.structure.rim_thickness_mm",
        "rim_thickness_mm = 0.0",
    );
    assert!(e.rule.contains("> 0"), "{e}");
    fails(
        &L_RING.replace("thickness_mm = 10.0", "thickness_mm = -3.0"),
        "ring.structure.web.thickness_mm",
        "thickness_mm = -3.0",
    );
    fails(
        &L_RING.replace("length_mm = 40.0", "length_mm = 0.0"),
        "ring.structure.flange.length_mm",
        "length_mm = 0.0",
    );
    fails(
        &L_RING.replace(
            "[ring.structure.web]",
            "[ring.structure.web]\ninset_mm = -1.0",
        ),
        "ring.structure.web.inset_mm",
        "inset_mm = -1.0",
    );
}

#[test]
fn a_rim_below_the_root_circle_or_too_deep_a_teeth_layer_is_refused() {
    let e = fails(
        &L_RING.replace(
            "rim_thickness_mm = 20.0",
            "rim_thickness_mm = 20.0\nrim_inner_diameter_mm = 620.0",
        ),
        "ring.structure.rim_inner_diameter_mm",
        "rim_inner_diameter_mm = 620.0",
    );
    assert!(e.rule.contains("root diameter 625.250"), "{e}");
    // Tooth depth: addendum 3.35 + dedendum 4.825 = 8.175 mm.
    let e = fails(
        &L_RING.replace(
            "rim_thickness_mm = 20.0",
            "rim_thickness_mm = 20.0\nteeth_layer_mm = 8.5",
        ),
        "ring.structure.teeth_layer_mm",
        "teeth_layer_mm = 8.5",
    );
    assert!(e.rule.contains("tip circle"), "{e}");
    assert!(
        build(&L_RING.replace(
            "rim_thickness_mm = 20.0",
            "rim_thickness_mm = 20.0\nteeth_layer_mm = 8.175"
        ))
        .is_ok()
    );
}

#[test]
fn detached_and_overlapping_legs_are_refused() {
    // A web moved in past the rim's inner surface shares no edge with the rim.
    let e = fails(
        &L_RING.replace("length_mm = 60.0", "length_mm = 60.0\ninset_mm = 30.0"),
        "ring.structure.web.inset_mm",
        "inset_mm = 30.0",
    );
    assert!(e.rule.contains("detached"), "{e}");
    // A flange on an inset web reaching back beside the rim cuts into it.
    let e = fails(
        &L_RING
            .replace("length_mm = 60.0", "length_mm = 20.0\ninset_mm = 5.0")
            .replace("length_mm = 40.0", "length_mm = 40.0\nposition_mm = 10.0"),
        "ring.structure.flange.position_mm",
        "position_mm = 10.0",
    );
    assert!(e.rule.contains("overlaps the rim"), "{e}");
    // A flange on the rim placed beyond the rim's plain face hangs free.
    let e = fails(
        "[ring.structure]\nrim_thickness_mm = 20.0\n[ring.structure.flange]\nthickness_mm = 10.0\n\
         length_mm = 30.0\nposition_mm = 95.0\n[ring.structure.clamp]\nface = \"flange\"\n",
        "ring.structure.flange.position_mm",
        "position_mm = 95.0",
    );
    assert!(e.rule.contains("detached"), "{e}");
}

#[test]
fn the_clamp_must_exist_and_sit_on_a_face_that_exists() {
    let e = fails(
        &L_RING.replace("[ring.structure.clamp]\nface = \"flange\"\n", ""),
        "ring.structure.clamp",
        "[ring.structure]",
    );
    assert!(e.rule.contains("needs a clamp"), "{e}");
    fails(
        "[ring.structure]\nrim_thickness_mm = 20.0\n[ring.structure.clamp]\nface = \"web-end\"\n",
        "ring.structure.clamp.face",
        "face = \"web-end\"",
    );
    let e = fails(
        &L_RING.replace(
            "face = \"flange\"",
            "face = \"flange\"\ncircle_diameter_mm = 800.0",
        ),
        "ring.structure.clamp.circle_diameter_mm",
        "circle_diameter_mm = 800.0",
    );
    assert!(e.rule.contains("must lie on the clamped face"), "{e}");
}

#[test]
fn source_structure_needs_the_table() {
    let t = text("").replace(
        "model = \"rigid\"",
        "model = \"rigid\"\nsource = \"structure\"",
    );
    let e = System::from_toml_str("sys.toml", &t, &embedded).expect_err("must fail");
    assert_eq!(e.key, "ring.source", "{e}");
    assert!(e.line.is_some(), "{e}");
}
