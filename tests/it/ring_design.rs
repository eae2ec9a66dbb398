//! `gearsweep report` on a ring design sweep (docs/REPORT.md, `ring-design`): a cut-down real
//! sweep of two web thicknesses of the fitted paper ring, the figure's points checked against
//! the Parquet runs table read back with the parquet crate and its predicted speeds against
//! `gearsweep resonances --json` on a system file with that web; and a sweep without a
//! structure axis, which gets a note and no figure.

use std::collections::HashMap;
use std::path::Path;

use arrow::array::{Array, Float64Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::common::*;

/// Coarse solver settings (as in tests/it/report.rs): the test exercises the figure, not the
/// solver's accuracy.
const CHEAP: &str = "\"solver.transient_decay\" = 0.5\n\"solver.steps_per_mesh_cycle\" = 8\n\"solver.steps_per_mode_period\" = 3\n";

/// The runs table read back with the parquet crate: per run id the float columns asked for.
fn runs_table(data: &Path, cols: &[&str]) -> HashMap<String, Vec<f64>> {
    let mut out = HashMap::new();
    for e in std::fs::read_dir(data.join("runs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "parquet") {
            continue;
        }
        let f = std::fs::File::open(&p).unwrap();
        for b in ParquetRecordBatchReaderBuilder::try_new(f)
            .unwrap()
            .build()
            .unwrap()
        {
            let b = b.unwrap();
            let ids = b.column_by_name("run_id").unwrap();
            let ids = ids.as_any().downcast_ref::<StringArray>().unwrap();
            let vals: Vec<&dyn Array> = cols
                .iter()
                .map(|c| {
                    b.column_by_name(c)
                        .unwrap_or_else(|| panic!("column {c}"))
                        .as_ref()
                })
                .collect();
            let value = |a: &dyn Array, i: usize| match a.as_any().downcast_ref::<Float64Array>() {
                Some(f) => f.value(i),
                None => a.as_any().downcast_ref::<Int64Array>().unwrap().value(i) as f64,
            };
            for i in 0..b.num_rows() {
                let row = vals.iter().map(|a| value(*a, i)).collect();
                out.insert(ids.value(i).to_string(), row);
            }
        }
    }
    out
}

/// One CSV row of a figure: panel, series, run id, x source, x, y source, y.
struct Row {
    panel: usize,
    series: String,
    run_id: String,
    y_src: String,
    x: f64,
    y: f64,
}

fn read_csv(p: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(p).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Row {
                panel: f[0].parse().unwrap(),
                series: f[1].into(),
                run_id: f[2].into(),
                x: f[4].parse().unwrap(),
                y_src: f[5].into(),
                y: f[6].parse().unwrap_or(f64::NAN),
            }
        })
        .collect()
}

/// The predicted 3ND speed (paper convention, l = 1) of the fitted ring with web `t_mm` thick,
/// from `gearsweep resonances --json` on a system file written with that web.
fn resonance_3nd_rpm(dir: &Path, t_mm: f64) -> f64 {
    let text = std::fs::read_to_string(system("paper-l-ring-fitted.toml")).unwrap();
    let from = "thickness_mm = 1.432";
    assert!(text.contains(from), "`{from}` not in the fitted system");
    let sys = write(
        dir,
        &format!("web-{t_mm}.toml"),
        &text.replacen(from, &format!("thickness_mm = {t_mm:?}"), 1),
    );
    let v = run_json(&["resonances", s(&sys), "--json"]);
    v["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["mode"].as_str().unwrap().starts_with("3ND"))
        .unwrap()["sun_speed_rpm"]
        .as_f64()
        .unwrap()
}

/// Two web thicknesses × 7 speeds, N = 3, flexible ring: the figure has one row (speeds and
/// fluctuation), every simulated point is the dataset's value of that run (exact: the CSV
/// prints values that parse back to the same f64), the largest fluctuation per design is the
/// dataset's maximum, the 3ND line is `gearsweep resonances`' speed of that structure (to
/// 1e-9: the same FE analysis), and it moves up with the thicker web (docs/RING.md §7.7: the
/// web is the low orders' spring).
#[test]
fn design_sweep_report_draws_resonance_speeds_and_peak_rim_fluctuation() {
    let t = tempfile::tempdir().unwrap();
    let data = run_sweep_of(
        t.path(),
        "design",
        &system("paper-l-ring-fitted.toml"),
        &format!(
            "[set]\n\"ring.model\" = \"modal\"\n\"planets.enforce_assembly\" = false\n{CHEAP}\
             [axes]\n\"ring.structure.web.thickness_mm\" = [1.0, 2.0]\n\
             \"operating.sun_speed_rpm\" = {{ from = 700, to = 1300, step = 100 }}\n"
        ),
    );
    let rep = t.path().join("design-report");
    let o = run(&["report", s(&data), "-o", s(&rep)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for ext in ["svg", "png", "csv"] {
        assert!(
            rep.join(format!("ring-design.{ext}")).is_file(),
            "ring-design.{ext}"
        );
    }
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(html.contains("ring-design.svg") && html.contains("Ring design study"));

    let col = "ring__structure__web__thickness_mm";
    let runs = runs_table(&data, &[col, "operating__sun_speed_rpm", "rim_fluct_p2p_m"]);
    assert_eq!(runs.len(), 14);
    let rows = read_csv(&rep.join("ring-design.csv"));
    assert!(rows.iter().all(|r| r.panel < 2), "one row of two panels");
    let mut simulated = 0;
    for r in rows.iter().filter(|r| !r.run_id.is_empty()) {
        let v = &runs[&r.run_id];
        assert_eq!(r.x, v[0], "design value of {}", r.run_id);
        let want = if r.panel == 0 { v[1] } else { v[2] * 1000.0 };
        assert_eq!(r.y, want, "{} {}", r.series, r.run_id);
        simulated += 1;
    }
    assert!(
        simulated >= 4,
        "largest per design in both panels: {simulated}"
    );
    for w in [1.0, 2.0] {
        let max = runs
            .values()
            .filter(|v| v[0] == w)
            .map(|v| v[2])
            .fold(0.0, f64::max);
        let drawn = rows.iter().find(|r| r.panel == 1 && r.x == w).unwrap();
        assert_eq!(drawn.y, max * 1000.0, "largest rim fluctuation, web {w} mm");
    }
    let line: Vec<&Row> = rows
        .iter()
        .filter(|r| r.series == "predicted f_mesh = f_mode: 3ND")
        .collect();
    assert_eq!(line.len(), 2, "3ND inside 700–1300 rpm for both webs");
    for r in &line {
        assert!(r.y_src.starts_with("model:paper:3ND"), "{}", r.y_src);
        let want = resonance_3nd_rpm(t.path(), r.x);
        assert!(rel(r.y, want) < 1e-9, "web {}: {} against {want}", r.x, r.y);
    }
    assert!(line[1].y > line[0].y * 1.1, "the thicker web raises 3ND");
}

/// A speed sweep with no `ring.structure.*` axis: the report says why there is no design
/// figure and writes none.
#[test]
fn a_sweep_without_a_design_axis_gets_a_note() {
    let t = tempfile::tempdir().unwrap();
    let data = run_sweep_of(
        t.path(),
        "speeds",
        &system("paper-l-ring.toml"),
        &format!("[set]\n{CHEAP}[axes]\n\"operating.sun_speed_rpm\" = [3000, 3400, 3800]\n"),
    );
    let rep = t.path().join("speeds-report");
    let o = run(&["report", s(&data), "-o", s(&rep)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("skipped: not a ring design sweep"), "{err}");
    assert!(!rep.join("ring-design.svg").exists());
}
