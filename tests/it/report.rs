//! `gearsweep report` end to end: a small real sweep (cheap solver settings), the report on it,
//! the files it links, and every figure's CSV checked point by point against the Parquet
//! dataset read back with the parquet crate (and the resonance marks against
//! `gearsweep resonances --json`).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use arrow::array::{Array, Float64Array, Int64Array, ListArray, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::common::*;

/// Coarse solver settings (as in tests/it/sweep.rs): the tests exercise the report, not accuracy.
const CHEAP: &str = "\"solver.transient_decay\" = 0.5\n\"solver.steps_per_mesh_cycle\" = 8\n\"solver.steps_per_mode_period\" = 3\n";

/// Write a sweep on the paper set and run it into `dir/name`; returns the dataset folder.
fn run_sweep(dir: &Path, name: &str, body: &str) -> PathBuf {
    run_sweep_of(dir, name, &system("paper-l-ring.toml"), body)
}

fn report(data: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["report", s(data), "-o", s(out)];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(
        o.status.success(),
        "report failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn batches(dir: &Path, table: &str) -> Vec<RecordBatch> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir.join(table)) else {
        return out;
    };
    for e in rd {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "parquet") {
            let f = std::fs::File::open(&p).unwrap();
            let r = ParquetRecordBatchReaderBuilder::try_new(f)
                .unwrap()
                .build()
                .unwrap();
            out.extend(r.map(|b| b.unwrap()));
        }
    }
    out
}

fn strs<'a>(b: &'a RecordBatch, c: &str) -> &'a StringArray {
    b.column_by_name(c)
        .unwrap()
        .as_any()
        .downcast_ref::<StringArray>()
        .unwrap()
}

fn list_at(b: &RecordBatch, c: &str, i: usize) -> Vec<f64> {
    let l = b
        .column_by_name(c)
        .unwrap()
        .as_any()
        .downcast_ref::<ListArray>()
        .unwrap();
    l.value(i)
        .as_any()
        .downcast_ref::<Float64Array>()
        .unwrap()
        .values()
        .to_vec()
}

/// The dataset as the test reads it: runs scalars and channel lists.
struct Data {
    /// (run_id, column) → value of a float64 / int64 runs column (nulls left out).
    runs: HashMap<(String, String), f64>,
    /// (table, run_id, channel, planet, list column) → list.
    lists: HashMap<(String, String, String, i64, String), Vec<f64>>,
    /// (run_id, column) → value of a list<float64> runs column (nulls left out).
    runs_lists: HashMap<(String, String), Vec<f64>>,
    /// (run_id, column) → value of a string runs column (nulls left out).
    runs_text: HashMap<(String, String), String>,
}

fn read_data(dir: &Path) -> Data {
    let mut runs = HashMap::new();
    let (mut runs_lists, mut runs_text) = (HashMap::new(), HashMap::new());
    for b in batches(dir, "runs") {
        let ids = strs(&b, "run_id");
        for (f, c) in b.schema().fields().iter().zip(b.columns()) {
            for i in 0..b.num_rows() {
                if c.is_null(i) {
                    continue;
                }
                let key = (ids.value(i).to_string(), f.name().clone());
                let v = if let Some(a) = c.as_any().downcast_ref::<Float64Array>() {
                    a.value(i)
                } else if let Some(a) = c.as_any().downcast_ref::<Int64Array>() {
                    a.value(i) as f64
                } else if let Some(a) = c.as_any().downcast_ref::<StringArray>() {
                    runs_text.insert(key, a.value(i).to_string());
                    continue;
                } else if c.as_any().downcast_ref::<ListArray>().is_some() {
                    runs_lists.insert(key, list_at(&b, f.name(), i));
                    continue;
                } else {
                    continue;
                };
                runs.insert(key, v);
            }
        }
    }
    let mut lists = HashMap::new();
    for (table, cols) in [
        ("spectra", ["frequency_hz", "order", "amplitude"]),
        ("timeseries", ["time_s", "revolutions", "value"]),
    ] {
        for b in batches(dir, table) {
            let ids = strs(&b, "run_id");
            let ch = strs(&b, "channel");
            let pl = b
                .column_by_name("planet")
                .unwrap()
                .as_any()
                .downcast_ref::<Int64Array>()
                .unwrap();
            for i in 0..b.num_rows() {
                for c in cols {
                    lists.insert(
                        (
                            table.to_string(),
                            ids.value(i).to_string(),
                            ch.value(i).to_string(),
                            pl.value(i),
                            c.to_string(),
                        ),
                        list_at(&b, c, i),
                    );
                }
            }
        }
    }
    Data {
        runs,
        lists,
        runs_lists,
        runs_text,
    }
}

/// The dataset value a CSV source names (`None` for sources that are not dataset values).
/// `resim_as` is the table a `resim:` source is checked against (empty: not checked).
fn resolve(d: &Data, run_id: &str, src: &str, resim_as: &str) -> Option<f64> {
    let (base, scale) = match src.split_once('*') {
        Some((b, f)) => (b, f.parse::<f64>().expect("scale")),
        None => (src, 1.0),
    };
    let parts: Vec<&str> = base.split(':').collect();
    let v = match parts.as_slice() {
        ["runs", elem] if elem.ends_with(']') => {
            let (col, idx) = elem.trim_end_matches(']').split_once('[').unwrap();
            d.runs_lists
                .get(&(run_id.to_string(), col.to_string()))
                .unwrap_or_else(|| panic!("{run_id}: no runs list {col}"))
                [idx.parse::<usize>().unwrap()]
        }
        ["runs", col] => *d
            .runs
            .get(&(run_id.to_string(), col.to_string()))
            .unwrap_or_else(|| panic!("{run_id}: no runs value {col}")),
        ["resim", ..] if resim_as.is_empty() => return None,
        [
            table @ ("spectra" | "timeseries" | "resim"),
            ch,
            planet,
            elem,
        ] => {
            let table = if *table == "resim" { resim_as } else { table };
            let (list, idx) = elem.trim_end_matches(']').split_once('[').unwrap();
            let l = d
                .lists
                .get(&(
                    table.to_string(),
                    run_id.to_string(),
                    ch.to_string(),
                    planet.parse().unwrap(),
                    list.to_string(),
                ))
                .unwrap_or_else(|| panic!("{run_id}: no {table} row {ch}/{planet}/{list}"));
            l[idx.parse::<usize>().unwrap()]
        }
        _ => return None,
    };
    Some(if scale == 1.0 { v } else { v * scale })
}

/// One CSV row.
struct Row {
    panel: String,
    series: String,
    run_id: String,
    x_src: String,
    x: f64,
    y_src: String,
    y: Option<f64>,
}

fn read_csv(p: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("panel,series,run_id,x_source,x,y_source,y"),
        "{}",
        p.display()
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 7, "{}: {l}", p.display());
            Row {
                panel: f[0].into(),
                series: f[1].into(),
                run_id: f[2].into(),
                x_src: f[3].into(),
                x: f[4].parse().unwrap(),
                y_src: f[5].into(),
                y: (!f[6].is_empty()).then(|| f[6].parse().unwrap()),
            }
        })
        .collect()
}

/// Check every dataset-sourced value of every CSV in `rep`; ECDF ordinates by rank. Returns the
/// number of values checked per CSV file stem.
fn check_csvs(rep: &Path, d: &Data, resim_as: &str) -> HashMap<String, usize> {
    let mut checked = HashMap::new();
    for e in std::fs::read_dir(rep).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "csv") {
            continue;
        }
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        let rows = read_csv(&p);
        let mut n = 0;
        let mut ecdf: HashMap<(String, String), Vec<(f64, f64)>> = HashMap::new();
        for r in &rows {
            if let Some(v) = resolve(d, &r.run_id, &r.x_src, resim_as) {
                assert_eq!(r.x, v, "{stem}: x of {} {}", r.run_id, r.x_src);
                n += 1;
            }
            if let Some(y) = r.y {
                if let Some(v) = resolve(d, &r.run_id, &r.y_src, resim_as) {
                    assert_eq!(y, v, "{stem}: y of {} {}", r.run_id, r.y_src);
                    n += 1;
                }
                if r.y_src == "ecdf" {
                    ecdf.entry((r.panel.clone(), r.series.clone()))
                        .or_default()
                        .push((r.x, y));
                }
            }
        }
        for ((_, series), pts) in ecdf {
            let c = pts.len() as f64;
            for (i, (x, y)) in pts.iter().enumerate() {
                assert_eq!(*y, (i + 1) as f64 / c, "{stem} {series}: ECDF rank");
                assert!(i == 0 || pts[i - 1].0 <= *x, "{stem} {series}: sorted");
            }
        }
        checked.insert(stem, n);
    }
    checked
}

/// Every `href`/`src` of the page resolves to a non-empty file beside it.
fn check_links(rep: &Path) -> Vec<String> {
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    let mut links = Vec::new();
    for attr in ["href=\"", "src=\""] {
        let mut rest = html.as_str();
        while let Some(i) = rest.find(attr) {
            rest = &rest[i + attr.len()..];
            let end = rest.find('"').unwrap();
            links.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    assert!(!links.is_empty(), "index.html links nothing");
    for l in &links {
        assert!(!l.contains("://"), "network link {l}");
        let p = rep.join(l);
        let len = std::fs::metadata(&p)
            .unwrap_or_else(|_| panic!("index.html links {l}, which does not exist"))
            .len();
        assert!(len > 0, "{l} is empty");
    }
    links
}

/// The SVG and the PNG of a figure: the PNG is the SVG rendered (same pixel size, decodes as
/// PNG) and shows something.
fn check_images(rep: &Path, name: &str) {
    let svg = std::fs::read_to_string(rep.join(format!("{name}.svg"))).unwrap();
    assert!(svg.contains("<svg") && svg.len() > 2000, "{name}.svg");
    assert!(!svg.contains("http://") || svg.contains("http://www.w3.org/2000/svg"));
    let attr = |a: &str| -> u32 {
        let i = svg.find(&format!("{a}=\"")).unwrap() + a.len() + 2;
        svg[i..i + svg[i..].find('"').unwrap()].parse().unwrap()
    };
    let png = std::fs::read(rep.join(format!("{name}.png"))).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
    assert!(png.len() > 5000, "{name}.png is {} bytes", png.len());
    let be = |i: usize| u32::from_be_bytes(png[i..i + 4].try_into().unwrap());
    assert_eq!(
        (be(16), be(20)),
        (attr("width"), attr("height")),
        "{name}.png is not the SVG's size"
    );
}

/// The modal-force map of the report test's system (the paper set with the sweep's cheap
/// solver settings and `ring.model = RING`), as `gearsweep resonances --convention
/// modal-force --ring RING` computes it: its rows (l = 1).
fn forced_rows(ring: &str) -> Vec<gearsweep::post::resonance_forces::ForcedRow> {
    let ring = format!("\"{ring}\"");
    let sys = paper_system(&[
        ("ring.model", &ring),
        ("solver.transient_decay", "0.5"),
        ("solver.steps_per_mesh_cycle", "8"),
        ("solver.steps_per_mode_period", "3"),
    ]);
    gearsweep::post::resonance_forces::ForcedMap::new(
        &sys,
        1,
        &gearsweep::solve::run::Caches::new(),
    )
    .unwrap()
    .resonances
}

/// The Fig. 12 marks are, per curve, exactly the modal-force resonances inside the swept speeds
/// with the largest predicted responses (at most 6, each ≥ 2 % of the map's largest), at the
/// map's speeds; a peak
/// label F… / f… sits on a curve point within 3 % of one of them.
fn check_forced_marks(rep: &Path, speeds: std::ops::RangeInclusive<f64>) {
    for f in ["fig12-external", "fig12-internal"] {
        let rows = read_csv(&rep.join(format!("{f}.csv")));
        for ring in ["rigid", "modal"] {
            let map = forced_rows(ring);
            let mut want: Vec<&gearsweep::post::resonance_forces::ForcedRow> = map
                .iter()
                .filter(|r| r.response_share >= 0.02 && speeds.contains(&r.sun_speed_rpm))
                .collect();
            want.sort_by(|a, b| b.response_m.total_cmp(&a.response_m));
            want.truncate(6);
            let prefix = format!("model:modal-force:{ring}:");
            let got: Vec<&Row> = rows
                .iter()
                .filter(|r| r.x_src.starts_with(&prefix))
                .collect();
            assert_eq!(got.len(), want.len(), "{f} {ring}: marks");
            for w in &want {
                let src = format!("{prefix}{}:l{}", w.mode, w.harmonic);
                let g = got
                    .iter()
                    .find(|r| r.x_src == src)
                    .unwrap_or_else(|| panic!("{f}: no mark {src}"));
                // Same code and inputs; the eigen-solution agrees to round-off.
                assert!(
                    rel(g.x, w.sun_speed_rpm) < 1e-12,
                    "{src}: {} vs {}",
                    g.x,
                    w.sun_speed_rpm
                );
            }
        }
        for p in rows.iter().filter(|r| r.series.contains("peak matched")) {
            let ring = if p.series.starts_with("rigid") {
                "rigid"
            } else {
                "modal"
            };
            let near = rows.iter().any(|m| {
                m.x_src.starts_with(&format!("model:modal-force:{ring}:")) && rel(p.x, m.x) <= 0.03
            });
            assert!(near, "{f}: peak at {} rpm matches no mark", p.x);
        }
    }
}

/// The mesh-force figure: one planet per panel (no planet's curve covers another's), every
/// planet of both meshes there, in pairs (carrier revolution, zoom of a few mesh cycles) of the
/// same planet, the zoom inside the revolution's time span.
fn check_mesh_force_panels(rep: &Path, planets: i64) {
    let rows = read_csv(&rep.join("run-mesh-forces.csv"));
    let mut by_panel: std::collections::BTreeMap<usize, Vec<&Row>> = Default::default();
    for r in &rows {
        by_panel
            .entry(r.panel.parse().unwrap())
            .or_default()
            .push(r);
    }
    assert_eq!(
        by_panel.len() as i64,
        4 * planets,
        "2 meshes × N planets × 2 views"
    );
    let who = |rs: &[&Row]| -> (String, i64) {
        let mut set: Vec<(String, i64)> = rs
            .iter()
            .map(|r| {
                let p: Vec<&str> = r.y_src.split(':').collect();
                (p[1].to_string(), p[2].parse().unwrap())
            })
            .collect();
        set.sort();
        set.dedup();
        assert_eq!(
            set.len(),
            1,
            "a panel shows one planet of one mesh: {set:?}"
        );
        set.remove(0)
    };
    let mut seen = Vec::new();
    for pair in by_panel.values().collect::<Vec<_>>().chunks(2) {
        let (rev, zoom) = (pair[0], pair[1]);
        assert_eq!(
            who(rev),
            who(zoom),
            "the zoom beside a revolution is the same planet"
        );
        let t0 = rev.iter().map(|r| r.x).fold(f64::MAX, f64::min);
        let t_end = rev.iter().map(|r| r.x).fold(f64::MIN, f64::max);
        let z_end = zoom.iter().map(|r| r.x).fold(f64::MIN, f64::max);
        // 3 mesh cycles of a revolution of z_r = 162 mesh cycles: 2 % of it.
        assert!(
            z_end - t0 < 0.2 * (t_end - t0),
            "the zoom is a few mesh cycles"
        );
        assert!(zoom.len() >= 6, "the zoom shows its samples");
        seen.push(who(rev));
    }
    for ch in ["force_ring", "force_sun"] {
        for p in 0..planets {
            assert!(
                seen.contains(&(ch.to_string(), p)),
                "{ch} planet {p} missing"
            );
        }
    }
}

/// The legend of every panel of every figure of the report of `data` covers no data point and
/// no line between two (the layout each panel was drawn with, on the dataset's real curves).
fn check_legends(data: &Path) {
    use gearsweep::report::{data::Dataset, fig12, plot, predict};
    let ds = Dataset::open(data).unwrap();
    let plan = predict::locate_plan(&ds, None).ok();
    let groups = fig12::panels(&ds, plan.as_ref(), &mut Vec::new());
    let mut figs = fig12::figures(&groups);
    figs.extend(fig12::table5_figure(&fig12::table5(&groups)));
    assert!(!figs.is_empty());
    let mut legends = 0;
    for f in &figs {
        let (_, layouts) = plot::draw_svg(f).unwrap();
        for (p, l) in f.panels.iter().zip(&layouts) {
            let Some(rect) = l.legend else { continue };
            legends += 1;
            assert!(
                !plot::obstacles(p).hit(&l.mapping(), &rect, 0.0),
                "{} / {}: the legend covers data",
                f.name,
                p.title
            );
        }
    }
    assert!(legends >= 2, "{legends} legends checked");
}

/// Speed sweep with time series: Fig. 12 panels, the run figures and the Campbell diagram; all
/// links resolve, all CSV points equal the dataset's, all resonance marks equal the map's.
#[test]
fn report_on_a_small_speed_sweep() {
    let t = tempfile::tempdir().unwrap();
    let data = run_sweep(
        t.path(),
        "rep",
        &format!(
            "[axes]\n\"ring.model\" = [\"rigid\", \"modal\"]\n\"operating.sun_speed_rpm\" = [3000, 3400, 3800]\n\
             [output]\ntimeseries = true\nbatch_size = 2\n[set]\n{CHEAP}"
        ),
    );
    let rep = t.path().join("rep-report");
    report(&data, &rep, &[]);
    let links = check_links(&rep);
    for name in [
        "fig12-external",
        "fig12-internal",
        "run-rim",
        "run-mesh-forces",
        "campbell",
    ] {
        check_images(&rep, name);
        for ext in ["svg", "png", "csv"] {
            assert!(
                links.contains(&format!("{name}.{ext}")),
                "index.html does not link {name}.{ext}"
            );
        }
    }
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(html.contains("read from the dataset's timeseries/ table"));
    assert!(html.contains("not a tolerance sweep"), "tolerance note");
    let d = read_data(&data);
    let checked = check_csvs(&rep, &d, "timeseries");
    // Fig. 12: 2 ring models × 3 speeds, x and y each, and each labelled peak's point again.
    for f in ["fig12-external", "fig12-internal"] {
        let rows = read_csv(&rep.join(format!("{f}.csv")));
        let extra = rows
            .iter()
            .filter(|r| r.series.contains("peak matched") || r.series.contains("runs column orbit"))
            .count();
        assert_eq!(checked[f], 12 + 2 * extra, "{f}");
        assert!(
            !rows.iter().any(|r| r.series.contains("branch")),
            "{f}: a dataset without chains draws no branches"
        );
    }
    assert!(
        html.contains("skipped: the dataset has no continuation chains"),
        "bifurcation note"
    );
    assert!(!links.iter().any(|l| l.starts_with("bifurcation")));
    assert!(checked["run-rim"] > 100, "{checked:?}");
    assert!(checked["run-mesh-forces"] > 100, "{checked:?}");
    check_forced_marks(&rep, 3000.0..=3800.0);
    check_mesh_force_panels(&rep, 3);
    check_legends(&data);
    let rim = read_csv(&rep.join("run-rim.csv"));
    let chosen = &rim.iter().find(|r| !r.run_id.is_empty()).unwrap().run_id;
    let f_mesh = d.runs[&(chosen.clone(), "f_mesh_hz".to_string())];
    assert!(
        rim.iter()
            .any(|r| r.x_src == "runs:f_mesh_hz" && r.x == f_mesh)
    );
    // The default run is the flexible run with the largest rim fluctuation.
    let best = d
        .runs
        .iter()
        .filter(|((_, c), _)| c == "rim_fluct_p2p_m")
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    assert_eq!(&best.0.0, chosen);
}

/// The run's value of a string runs column.
fn text(d: &Data, id: &str, col: &str) -> Option<String> {
    d.runs_text.get(&(id.to_string(), col.to_string())).cloned()
}

/// Fig. 12 of a chained sweep of rigid and flexible ring at 5 speeds: per ring model an
/// up-branch and a down-branch curve of 5 points each, of runs of that direction; every run of
/// a marked orbit kind ringed (once per mesh figure), no other run.
fn check_branch_curves(rep: &Path, d: &Data) {
    for f in ["fig12-external", "fig12-internal"] {
        let rows = read_csv(&rep.join(format!("{f}.csv")));
        for ring in ["rigid ring", "flexible ring (modal)"] {
            for (dir, what) in [("up", "speed rising"), ("down", "speed falling")] {
                let label = format!("{ring}; {dir}-branch ({what})");
                let pts: Vec<&Row> = rows.iter().filter(|r| r.series == label).collect();
                assert_eq!(pts.len(), 5, "{f}: {label}: one point per speed");
                for r in pts {
                    assert_eq!(text(d, &r.run_id, "direction").as_deref(), Some(dir));
                }
            }
        }
        for kind in ["chaotic", "quasi-periodic"] {
            let series = format!("{kind} run (runs column orbit)");
            let mut ringed: Vec<&str> = rows
                .iter()
                .filter(|r| r.series == series)
                .map(|r| r.run_id.as_str())
                .collect();
            ringed.sort_unstable();
            let mut want: Vec<&str> = d
                .runs_text
                .iter()
                .filter(|((_, c), v)| c == "orbit" && v.as_str() == kind)
                .map(|((id, _), _)| id.as_str())
                .collect();
            want.sort_unstable();
            // The sweep of the test gives 17 quasi-periodic and 2 chaotic runs (cheap settings,
            // 4200–5000 rpm), so neither comparison is between two empty lists.
            assert!(
                !want.is_empty(),
                "{f}: no {kind} run to ring: the check would be empty"
            );
            assert_eq!(ringed, want, "{f}: {kind} runs");
        }
    }
}

/// The bifurcation figure: one line (the flexible ring first on a tie), both branches, every
/// Poincaré sample of its 10 runs (x and y checked against the dataset by `check_csvs`:
/// `checked`), each point in the series of its run's direction.
fn check_bifurcation(rep: &Path, d: &Data, checked: usize) {
    let rows = read_csv(&rep.join("bifurcation.csv"));
    let mut runs: Vec<&str> = rows.iter().map(|r| r.run_id.as_str()).collect();
    runs.sort_unstable();
    runs.dedup();
    assert_eq!(runs.len(), 10, "2 branches × 5 speeds");
    let mut samples = 0;
    for id in &runs {
        assert_eq!(text(d, id, "ring__model").as_deref(), Some("modal"));
        for col in ["poincare_force_sun_n", "poincare_force_ring_n"] {
            let n = d.runs_lists[&(id.to_string(), col.to_string())].len();
            assert_eq!(
                n, 32,
                "{id} {col}: the last 32 mesh cycles of the steady window"
            );
            samples += n;
        }
    }
    assert_eq!(checked, 2 * samples, "x and y of every sample");
    for r in &rows {
        let dir = text(d, &r.run_id, "direction").unwrap();
        assert!(
            r.series.starts_with(&format!("{dir}-branch")),
            "{}",
            r.series
        );
    }
}

/// A chained speed sweep (both directions, rigid and flexible): the Fig. 12 panels draw the
/// up- and down-branch as their own curves named in the legend, ring the chaotic and
/// quasi-periodic runs, and the bifurcation figure draws every Poincaré sample of one line,
/// each branch a series; every CSV value equals the dataset's.
#[test]
fn report_draws_branches_and_the_bifurcation_figure() {
    let t = tempfile::tempdir().unwrap();
    let data = run_sweep(
        t.path(),
        "br",
        &format!(
            "[axes]\n\"ring.model\" = [\"rigid\", \"modal\"]\n\"operating.sun_speed_rpm\" = {{ from = 4200, to = 5000, step = 200 }}\n\
             [continuation]\naxis = \"operating.sun_speed_rpm\"\ndirection = \"both\"\n[set]\n{CHEAP}"
        ),
    );
    let rep = t.path().join("br-report");
    report(&data, &rep, &[]);
    let links = check_links(&rep);
    for name in ["fig12-external", "fig12-internal", "bifurcation"] {
        check_images(&rep, name);
        assert!(
            links.contains(&format!("{name}.csv")),
            "{name}.csv not linked"
        );
    }
    let d = read_data(&data);
    let checked = check_csvs(&rep, &d, "");
    check_branch_curves(&rep, &d);
    check_legends(&data);
    check_bifurcation(&rep, &d, checked["bifurcation"]);
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(html.contains("bifurcation.svg"));
}

/// Without time series in the dataset the report re-simulates the chosen run from the frozen
/// sweep, says so, and draws exactly what the engine records for that run (checked against
/// the same sweep run with time series: the run id and the solver do not depend on it).
#[test]
fn report_resimulates_a_run_without_time_series() {
    let t = tempfile::tempdir().unwrap();
    let body = |ts: bool| {
        format!(
            "[axes]\n\"ring.model\" = [\"modal\"]\n\"operating.sun_speed_rpm\" = [3000, 3400, 3800]\n\
             [output]\ntimeseries = {ts}\nbatch_size = 2\n[set]\n{CHEAP}"
        )
    };
    let without = run_sweep(t.path(), "nots", &body(false));
    let with = run_sweep(t.path(), "ts", &body(true));
    assert!(with.join("timeseries").read_dir().unwrap().next().is_some());
    let rep = t.path().join("nots-report");
    report(&without, &rep, &[]);
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(
        html.contains("re-simulated it from the frozen sweep"),
        "{html}"
    );
    check_links(&rep);
    let checked = check_csvs(&rep, &read_data(&with), "timeseries");
    assert!(
        checked["run-rim"] > 100 && checked["run-mesh-forces"] > 100,
        "{checked:?}"
    );
    // A named run by id prefix.
    let id = read_csv(&rep.join("fig12-internal.csv"))[0].run_id.clone();
    let rep2 = t.path().join("named");
    report(&without, &rep2, &["--run", &id[..10]]);
    let rim = read_csv(&rep2.join("run-rim.csv"));
    assert!(
        rim.iter()
            .filter(|r| !r.run_id.is_empty())
            .all(|r| r.run_id == id)
    );
}

/// Every file under `dir` (relative path → bytes).
fn tree(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// A dataset is self-contained: moved to another path after its sweep file, system file and
/// modal table are gone, and reported from another working directory, it gives the same
/// report, every figure (the re-simulated run figures and the resonance marks need the frozen
/// system and its modal table). The system lives in a sibling folder (`../sys/`), so the
/// frozen layout has to reproduce a `..` path.
#[test]
fn a_dataset_moved_elsewhere_reports_the_same() {
    let t = tempfile::tempdir().unwrap();
    let (sweeps, sys) = (t.path().join("sweeps"), t.path().join("sys"));
    std::fs::create_dir_all(&sweeps).unwrap();
    std::fs::create_dir_all(&sys).unwrap();
    std::fs::copy(system("paper-l-ring.toml"), sys.join("ring.toml")).unwrap();
    std::fs::copy(
        system("paper-l-ring-modes.csv"),
        sys.join("paper-l-ring-modes.csv"),
    )
    .unwrap();
    let sweep = write(
        &sweeps,
        "move.toml",
        &format!(
            "name = \"move\"\nsystem = \"../sys/ring.toml\"\n[axes]\n\"ring.model\" = [\"rigid\", \"modal\"]\n\
             \"operating.sun_speed_rpm\" = [3000, 3400, 3800]\n[output]\nbatch_size = 2\n[set]\n{CHEAP}"
        ),
    );
    let data = t.path().join("ds");
    let o = bin()
        .current_dir(&sweeps)
        .args(["run", "move.toml", "-o", s(&data), "-j", "2", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(data.join("inputs/frozen.json").is_file());
    let here = t.path().join("rep-here");
    report(&data, &here, &[]);
    // Move the dataset, remove every input, report from elsewhere.
    let moved = t.path().join("elsewhere").join("ds");
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    std::fs::rename(&data, &moved).unwrap();
    std::fs::remove_dir_all(&sys).unwrap();
    std::fs::remove_file(&sweep).unwrap();
    let there = t.path().join("rep-there");
    let o = bin()
        .current_dir(t.path().join("elsewhere"))
        .args(["report", "ds", "-o", s(&there)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (tree(&here), tree(&there));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the moved dataset's report has other files"
    );
    for name in ["run-rim", "run-mesh-forces", "campbell", "fig12-internal"] {
        assert!(a.contains_key(&format!("{name}.csv")), "{name}.csv missing");
    }
    // The Campbell diagram's branches are the carrier-frame modes, sampled over speed: in every
    // panel branch 1 has a point at each of the CAMPBELL_SPEEDS speeds (the line's points, not
    // the crossing dots, whose x source is not the axis), and the gyroscopic and rotating-frame
    // terms move its frequency with speed.
    let campbell = String::from_utf8_lossy(&a["campbell.csv"]).to_string();
    let mut branch1: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for l in campbell.lines() {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() == 7 && f[3] == "model:axis" && f[5] == "model:carrier-frame:branch-1" {
            branch1
                .entry(f[0].into())
                .or_default()
                .push(f[6].parse().unwrap());
        }
    }
    assert!(
        !branch1.is_empty(),
        "no carrier-frame branch 1 in campbell.csv"
    );
    for (panel, y) in &branch1 {
        assert_eq!(
            y.len(),
            gearsweep::report::predict::CAMPBELL_SPEEDS,
            "panel {panel}"
        );
        let (lo, hi) = y
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(
            hi > lo,
            "panel {panel}: branch 1 does not move with speed: {y:?}"
        );
    }
    assert!(
        campbell.contains("model:carrier-frame:l1:branch-"),
        "no carrier-frame crossing in campbell.csv"
    );
    for (k, v) in &a {
        if k.ends_with(".csv") || k.ends_with(".svg") {
            assert!(&b[k] == v, "{k} differs after the move");
        }
    }
    let html = String::from_utf8_lossy(&b["index.html"]).to_string();
    assert!(!html.contains("could not be re-planned"), "{html}");
    assert!(
        html.contains("re-simulated it from the frozen sweep"),
        "{html}"
    );
}

/// A tolerance sweep gets the distribution figure; its ECDF points are the dataset's values.
#[test]
fn report_on_a_tolerance_sweep() {
    let t = tempfile::tempdir().unwrap();
    let data = run_sweep(
        t.path(),
        "tol",
        &format!(
            "[random]\nseed = 7\nsamples = 5\n[random.axes]\n\
             \"errors.sun.eccentricity_um\" = {{ distribution = \"uniform\", low = 0.0, high = 20.0 }}\n\
             [output]\nbatch_size = 5\n[set]\n\"operating.sun_speed_rpm\" = 3000.0\n{CHEAP}"
        ),
    );
    let rep = t.path().join("tol-report");
    report(&data, &rep, &[]);
    check_links(&rep);
    check_images(&rep, "tolerance");
    let checked = check_csvs(&rep, &read_data(&data), "");
    // 4 metrics × 5 runs.
    assert_eq!(checked["tolerance"], 20);
    // One panel per metric (one group: N = 3, the system's ring), one series each: every
    // distribution on its own x axis.
    let rows = read_csv(&rep.join("tolerance.csv"));
    let mut panels: Vec<(&str, &str, &str)> = rows
        .iter()
        .map(|r| (r.panel.as_str(), r.series.as_str(), r.x_src.as_str()))
        .collect();
    panels.sort();
    panels.dedup();
    assert_eq!(panels.len(), 4, "{panels:?}");
    let ps: std::collections::BTreeSet<&str> = panels.iter().map(|p| p.0).collect();
    assert_eq!(ps.len(), 4, "one metric per panel: {panels:?}");
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(
        html.contains("three or more sun speeds"),
        "Fig. 12 skipped with a note"
    );
}

/// Bad input: a folder that is not a dataset, a missing folder, an unknown run: exit 2 with the
/// path or the id named.
#[test]
fn report_rejects_bad_input() {
    let t = tempfile::tempdir().unwrap();
    let empty = t.path().join("not-a-dataset");
    std::fs::create_dir(&empty).unwrap();
    std::fs::write(empty.join("notes.txt"), "hello").unwrap();
    for dir in [empty.clone(), t.path().join("missing")] {
        let o = run(&["report", s(&dir)]);
        assert_eq!(o.status.code(), Some(2), "{}", dir.display());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(s(&dir)) && err.contains("not a gearsweep dataset"),
            "{err}"
        );
    }
    assert!(!empty.join("report").exists(), "nothing written");
    let data = run_sweep(
        t.path(),
        "one",
        &format!("[axes]\n\"operating.sun_speed_rpm\" = [3000]\n[set]\n{CHEAP}"),
    );
    let o = run(&["report", s(&data), "--run", "zzzz"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--run zzzz"));
}
