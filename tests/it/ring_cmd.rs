//! `gearsweep ring`: the section of a real system file, exit 2 with file, line and key on bad
//! geometry, and a `--csv` table that `ring.modes_file` reads back to the same modes.

use crate::common::*;

/// The CI's L-ring system (`tests/data/ci-l-ring.toml`).
fn ci_l_ring() -> String {
    std::fs::read_to_string(root().join("tests/data/ci-l-ring.toml")).unwrap()
}

#[test]
fn prints_the_section_of_the_ci_l_ring() {
    let path = root().join("tests/data/ci-l-ring.toml");
    // Only the section: a rigid ring with the analytic source gives modes without the FE.
    let dir = tempfile::tempdir().unwrap();
    let text = ci_l_ring().replace("source = \"structure\"", "source = \"analytic\"");
    let p = write(dir.path(), "l.toml", &text);
    let v = run_json(&["ring", p.to_str().unwrap(), "--json"]);
    let blocks = v["section"]["blocks"].as_array().unwrap();
    let seg: Vec<&str> = blocks
        .iter()
        .map(|b| b["segment"].as_str().unwrap())
        .collect();
    assert_eq!(seg, ["rim", "web", "flange"], "{}", path.display());
    // Rim from the ring's root circle (307.8 + 4.825 mm), 20 mm thick, 88 mm wide.
    let num = |b: &serde_json::Value, k: &str| b[k].as_f64().unwrap();
    assert!((num(&blocks[0], "r_in_mm") - 312.625).abs() < 1e-9);
    assert!((num(&blocks[0], "r_out_mm") - 332.625).abs() < 1e-9);
    assert!((num(&blocks[2], "z_max_mm") - 148.0).abs() < 1e-9);
    let clamp = &v["section"]["clamps"][0];
    assert_eq!(clamp["face"], "axial");
    assert!((num(clamp, "z_mm") - 148.0).abs() < 1e-9);
    assert!((num(&v["section"]["mesh_point"], "z_mm") - 44.0).abs() < 1e-9);
}

#[test]
fn bad_geometry_exits_2_naming_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = ci_l_ring().replace("length_mm = 60.0", "length_mm = 60.0\ninset_mm = 30.0");
    let line = text.lines().position(|l| l == "inset_mm = 30.0").unwrap() + 1;
    let p = write(dir.path(), "bad.toml", &text);
    let out = run(&["ring", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let want = format!("{}:{line}: key `ring.structure.web.inset_mm`", p.display());
    assert!(err.contains(&want), "{err}");
    assert!(err.contains("detached"), "{err}");
}

#[test]
fn csv_reads_back_as_the_same_modes() {
    let dir = tempfile::tempdir().unwrap();
    let analytic = paper_with("[ring]\n", "[ring]\nsource = \"analytic\"\n");
    let p = write(dir.path(), "a.toml", &analytic);
    let out = run(&["ring", p.to_str().unwrap(), "--csv"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    write(
        dir.path(),
        "modes.csv",
        &String::from_utf8(out.stdout).unwrap(),
    );
    let table = paper_with(
        "modes_file = \"paper-l-ring-modes.csv\"",
        "modes_file = \"modes.csv\"",
    );
    let q = write(dir.path(), "t.toml", &table);
    let a = run_json(&["ring", p.to_str().unwrap(), "--json"]);
    let t = run_json(&["ring", q.to_str().unwrap(), "--json"]);
    assert_eq!(a["source"], "analytic thin ring");
    assert_eq!(t["source"], "table modes.csv");
    assert!(!a["modes"].as_array().unwrap().is_empty());
    assert_eq!(a["modes"], t["modes"]);
}
