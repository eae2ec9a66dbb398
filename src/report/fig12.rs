//! The paper's Fig. 12 from a dataset: RMS relative vibration acceleration along the lines of
//! action versus sun speed, external (sun–planet) and internal (ring–planet) meshes, rigid and
//! flexible ring, one panel per planet count (and per value of any other varied axis), with
//! the predicted resonance speeds of both conventions marked; and Table 5 beside ours. A
//! continuation dataset draws each branch (`direction` column: up, down) as its own curve
//! ([`branches`]); chaotic and quasi-periodic runs (`orbit` column) are ringed.
//!
//! Owns: [`speed_curves`] (the curves with their peaks and the verdict on every predicted
//! resonance: reusable for docs/VALIDATION.md), [`figures`], [`table5`].

use std::collections::BTreeMap;

use crate::model::ring::RingModeType;
use crate::post::resonance::{Resonance, ResonanceKind};
use crate::post::resonance_forces::{ForcedMap, ForcedRow};
use crate::post::resonance_map::dedupe_twins;
use crate::sweep::plan::Plan;

use super::data::{Dataset, RunRow};
use super::peaks::{self, Peak, Verdict};
use super::plot::{Figure, Mark, Panel, Pt, Series, Style};
use super::predict::{self, Predictions};

/// Columns never used to split panels: the x axis and the series key.
const SPEED_COL: &str = "operating__sun_speed_rpm";
const RING_COL: &str = "ring__model";

/// The runs of one ring model split by continuation branch (the `direction` column): the
/// unchained runs (`None`), then the up-branch, then the down-branch, each ascending in speed
/// as given. A dataset without chains yields one branch, `None`, holding every run.
pub fn branches(runs: &[RunRow]) -> Vec<(Option<String>, Vec<RunRow>)> {
    let mut out: Vec<(Option<String>, Vec<RunRow>)> = Vec::new();
    for r in runs {
        let dir = match r.cells.get("direction") {
            Some(super::data::Cell::Str(d)) => Some(d.clone()),
            _ => None,
        };
        match out.iter_mut().find(|(d, _)| *d == dir) {
            Some((_, v)) => v.push(r.clone()),
            None => out.push((dir, vec![r.clone()])),
        }
    }
    let rank = |d: &Option<String>| match d.as_deref() {
        None => 0,
        Some("up") => 1,
        Some("down") => 2,
        Some(_) => 3,
    };
    out.sort_by_key(|(d, _)| rank(d));
    out
}

/// Text naming a branch after the ring model (`, up-branch`; empty for unchained runs).
pub fn branch_suffix(direction: Option<&str>) -> String {
    match direction {
        None => String::new(),
        Some(d) => format!(", {d}-branch"),
    }
}

/// A group of runs that differ only in sun speed and ring model: one panel.
#[derive(Debug, Clone)]
pub struct PanelGroup {
    /// Title (`N = 3 planets`, plus other axis values).
    pub title: String,
    /// Planet count.
    pub planets: i64,
    /// Axis values that define the panel (key path, value), to build its system.
    pub sets: Vec<(String, toml::Value)>,
    /// Runs per ring model (`rigid`, `modal`), each ascending in speed.
    pub by_ring: BTreeMap<String, Vec<RunRow>>,
    /// The model's predictions for the panel's system (None: not available, see notes).
    pub predictions: Option<Predictions>,
}

/// Group the dataset's ok runs into panels (module doc). Predictions are computed when `plan`
/// is given; failures go to `notes`.
pub fn panels(ds: &Dataset, plan: Option<&Plan>, notes: &mut Vec<String>) -> Vec<PanelGroup> {
    let keys: Vec<String> = ds
        .axis_columns()
        .into_iter()
        .filter(|c| c != SPEED_COL && c != RING_COL)
        .collect();
    let mut groups: BTreeMap<String, PanelGroup> = BTreeMap::new();
    for r in ds.runs.iter().filter(|r| r.ok) {
        let planets = r.f64("planets__count").unwrap_or(f64::NAN) as i64;
        let mut title = format!("N = {planets} planets");
        let mut sets = Vec::new();
        let mut sort_key = format!("{planets:04}");
        for k in &keys {
            let cell = r.cells.get(k).cloned().unwrap_or(super::data::Cell::Null);
            if k != "planets__count" {
                title.push_str(&format!(", {k} = {}", cell.label()));
            }
            sort_key.push_str(&format!("|{}", cell.label()));
            if let (Some(key), Some(v)) = (ds.axis_key(k), cell.to_toml()) {
                sets.push((key.to_string(), v));
            }
        }
        let g = groups.entry(sort_key).or_insert_with(|| PanelGroup {
            title,
            planets,
            sets,
            by_ring: BTreeMap::new(),
            predictions: None,
        });
        g.by_ring
            .entry(ds.ring_model(r))
            .or_default()
            .push(r.clone());
    }
    let mut out: Vec<PanelGroup> = groups.into_values().collect();
    for g in &mut out {
        for v in g.by_ring.values_mut() {
            v.sort_by(|a, b| {
                a.f64("operating__sun_speed_rpm")
                    .unwrap_or(f64::NAN)
                    .total_cmp(&b.f64("operating__sun_speed_rpm").unwrap_or(f64::NAN))
            });
        }
        if let Some(plan) = plan {
            match predict::system_with(plan, &g.sets).and_then(|s| predict::predict(&s, plan)) {
                Ok(mut p) => {
                    for model in g.by_ring.keys() {
                        match predict::forced_map(plan, &g.sets, model) {
                            Ok(m) => p.forced.push((model.clone(), m)),
                            Err(e) => notes.push(format!(
                                "{}, {model} ring: no modal-force resonance map ({e})",
                                g.title
                            )),
                        }
                    }
                    g.predictions = Some(p);
                }
                Err(e) => notes.push(format!("{}: no predicted resonances ({e})", g.title)),
            }
        }
    }
    out
}

/// One speed curve and what it shows at the predicted resonances.
#[derive(Debug, Clone)]
pub struct CurveAnalysis {
    /// Panel title.
    pub panel: String,
    /// Planet count.
    pub planets: i64,
    /// Ring model (`rigid` / `modal`).
    pub ring_model: String,
    /// Continuation branch (`up` / `down`; `None` for unchained runs).
    pub direction: Option<String>,
    /// Mesh: `external` (sun–planet) or `internal` (ring–planet).
    pub mesh: &'static str,
    /// Runs column of the ordinate (`rms_rel_acc_sun_mean_m_s2`, `rms_rel_acc_ring_mean_m_s2`).
    pub column: &'static str,
    /// Run ids, sun speeds (rpm) and values (m/s²), ascending in speed.
    pub run_ids: Vec<String>,
    /// Sun speeds (rpm).
    pub x: Vec<f64>,
    /// Values (m/s²).
    pub y: Vec<f64>,
    /// Peaks ([`peaks::find_peaks`] with the default prominence).
    pub peaks: Vec<Peak>,
    /// Verdicts: a flexible curve against the `moving-load` ring-mode resonances, a rigid curve
    /// against the system-mode resonances (l = 1, twins collapsed), within 3 %.
    pub verdicts: Vec<Verdict>,
}

/// The two meshes: (name, runs column, axis label).
pub const MESHES: [(&str, &str, &str); 2] = [
    (
        "external",
        "rms_rel_acc_sun_mean_m_s2",
        "external (sun–planet) mesh",
    ),
    (
        "internal",
        "rms_rel_acc_ring_mean_m_s2",
        "internal (ring–planet) mesh",
    ),
];

/// Every speed curve of the dataset with ≥ 3 speeds (module doc), one per continuation
/// branch of a chained dataset.
pub fn speed_curves(groups: &[PanelGroup]) -> Vec<CurveAnalysis> {
    let mut out = Vec::new();
    for g in groups {
        for (model, all) in &g.by_ring {
            for ((mesh, col, _), (direction, runs)) in MESHES
                .into_iter()
                .flat_map(|m| branches(all).into_iter().map(move |b| (m, b)))
            {
                let pts: Vec<(&RunRow, f64, f64)> = runs
                    .iter()
                    .filter_map(|r| Some((r, r.f64("operating__sun_speed_rpm")?, r.f64(col)?)))
                    .filter(|(_, x, y)| x.is_finite() && y.is_finite())
                    .collect();
                let mut speeds: Vec<f64> = pts.iter().map(|p| p.1).collect();
                speeds.dedup();
                if speeds.len() < 3 {
                    continue;
                }
                let x: Vec<f64> = pts.iter().map(|p| p.1).collect();
                let y: Vec<f64> = pts.iter().map(|p| p.2).collect();
                let pk = peaks::find_peaks(&x, &y, peaks::DEFAULT_MIN_REL_PROMINENCE);
                let predicted: Vec<Resonance> = match &g.predictions {
                    Some(p) if model == "modal" => dedupe_twins(&p.moving_load),
                    Some(p) => dedupe_twins(&p.system),
                    None => Vec::new(),
                };
                let verdicts = peaks::classify(&x, &pk, &predicted, peaks::DEFAULT_TOLERANCE);
                out.push(CurveAnalysis {
                    panel: g.title.clone(),
                    planets: g.planets,
                    ring_model: model.clone(),
                    direction: direction.clone(),
                    mesh,
                    column: col,
                    run_ids: pts.iter().map(|p| p.0.run_id.clone()).collect(),
                    x,
                    y,
                    peaks: pk,
                    verdicts,
                });
            }
        }
    }
    out
}

fn ring_label(model: &str) -> String {
    match model {
        "modal" => "flexible ring (modal)".into(),
        "rigid" => "rigid ring".into(),
        other => format!("ring {other}"),
    }
}

/// Resonances marked per curve: the rows of the curve's modal-force map inside its speed range
/// with the largest predicted responses, at least [`MARKED_MIN_SHARE`] of the map's largest
/// (the rest are in the table below the figure).
pub const MARKED_PER_CURVE: usize = 6;

/// Smallest predicted response, as a share of the map's largest, of a marked resonance: 2 %
/// (the map's "significant" is 10 %; a curve's speed range may hold none of those while its
/// peaks come from resonances of a few per cent).
pub const MARKED_MIN_SHARE: f64 = 0.02;

/// A curve with at most this many speeds is drawn with a marker at every sample (the grid is
/// coarse: a line alone would suggest values between the samples).
pub const MARKERS_UP_TO: usize = 100;

/// One resonance of a curve's modal-force map and the peak it produced.
#[derive(Debug, Clone)]
pub struct ForcedMatch {
    /// The map's row (l = 1).
    pub row: ForcedRow,
    /// Marked in the figure: among the [`MARKED_PER_CURVE`] largest predicted responses of the
    /// curve's speed range, at least [`MARKED_MIN_SHARE`] of the map's largest.
    pub marked: bool,
    /// The nearest peak within 3 % and the relative difference (peak − predicted)/predicted.
    pub peak: Option<(Peak, f64)>,
    /// The peak's label (`F1`… on a flexible-ring curve, `f1`… on a rigid one, ascending in
    /// speed) when this resonance names it: the marked resonance with the largest response
    /// that matched the peak.
    pub label: Option<String>,
}

/// The rows of `map` inside the speed range of the curve (x ascending, y) with what the curve
/// shows at each ([`ForcedMatch`]); `prefix` names the matched peaks.
pub fn forced_matches(map: &ForcedMap, x: &[f64], y: &[f64], prefix: &str) -> Vec<ForcedMatch> {
    let (Some(&lo), Some(&hi)) = (x.first(), x.last()) else {
        return Vec::new();
    };
    let rows: Vec<&ForcedRow> = map
        .resonances
        .iter()
        .filter(|r| r.sun_speed_rpm >= lo && r.sun_speed_rpm <= hi)
        .collect();
    let mut ranked: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].response_share >= MARKED_MIN_SHARE)
        .collect();
    ranked.sort_by(|&a, &b| rows[b].response_m.total_cmp(&rows[a].response_m));
    ranked.truncate(MARKED_PER_CURVE);
    let pk = peaks::find_peaks(x, y, peaks::DEFAULT_MIN_REL_PROMINENCE);
    let nearest = |rpm: f64| {
        pk.iter()
            .map(|p| (*p, (p.x - rpm) / rpm))
            .filter(|(_, d)| d.abs() <= peaks::DEFAULT_TOLERANCE)
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    };
    let mut out: Vec<ForcedMatch> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| ForcedMatch {
            row: (*r).clone(),
            marked: ranked.contains(&i),
            peak: nearest(r.sun_speed_rpm),
            label: None,
        })
        .collect();
    // Each matched peak is named once, by the marked resonance of largest response.
    let mut named: Vec<(usize, usize)> = Vec::new(); // (peak index, row)
    for &i in &ranked {
        if let Some((p, _)) = out[i].peak
            && !named.iter().any(|(k, _)| *k == p.index)
        {
            named.push((p.index, i));
        }
    }
    named.sort_unstable();
    for (n, (_, i)) in named.iter().enumerate() {
        out[*i].label = Some(format!("{prefix}{}", n + 1));
    }
    out
}

/// One Fig. 12 curve with its modal-force resonances.
#[derive(Debug, Clone)]
pub struct ForcedCurve {
    /// Panel title.
    pub panel: String,
    /// Ring model (`rigid` / `modal`).
    pub ring_model: String,
    /// Continuation branch (`up` / `down`; `None` for unchained runs).
    pub direction: Option<String>,
    /// The first curve of its ring model in the panel (draws the resonance marks, which a
    /// down-branch would repeat).
    pub first_of_model: bool,
    /// Mesh: `external` or `internal`.
    pub mesh: &'static str,
    /// The drawn points (runs column values), ascending in speed.
    pub points: Vec<Pt>,
    /// The points of the runs whose steady state is not periodic: (orbit kind, points).
    pub aperiodic: Vec<(String, Vec<Pt>)>,
    /// The map's resonances inside the curve's speed range (empty without predictions).
    pub matches: Vec<ForcedMatch>,
}

/// Points of the curve `col` against sun speed of `runs` (ascending in speed, finite).
fn curve_points(runs: &[RunRow], col: &str) -> Vec<Pt> {
    runs.iter()
        .filter_map(|r| {
            let x = r.f64(SPEED_COL)?;
            let y = r.f64(col)?;
            (x.is_finite() && y.is_finite()).then(|| {
                Pt::new(
                    &r.run_id,
                    format!("runs:{SPEED_COL}"),
                    x,
                    format!("runs:{col}"),
                    y,
                )
            })
        })
        .collect()
}

/// Orbit kinds marked on the Fig. 12 curves (the `orbit` column; periodic and unresolved
/// runs are not marked).
pub const MARKED_ORBITS: [&str; 2] = ["chaotic", "quasi-periodic"];

/// Per [`MARKED_ORBITS`] kind, the points of `col` of the runs of that orbit kind.
fn aperiodic_points(runs: &[RunRow], col: &str) -> Vec<(String, Vec<Pt>)> {
    MARKED_ORBITS
        .iter()
        .filter_map(|kind| {
            let of_kind: Vec<RunRow> = runs
                .iter()
                .filter(|r| matches!(r.cells.get("orbit"), Some(super::data::Cell::Str(o)) if o == kind))
                .cloned()
                .collect();
            let pts = curve_points(&of_kind, col);
            (!pts.is_empty()).then(|| (kind.to_string(), pts))
        })
        .collect()
}

/// Every Fig. 12 curve of `mesh` (≥ 3 points) of one panel group with its modal-force matches,
/// one per continuation branch of a chained dataset.
pub fn forced_curves(g: &PanelGroup, mesh: &'static str, col: &str) -> Vec<ForcedCurve> {
    let mut out = Vec::new();
    for (model, all) in &g.by_ring {
        for (k, (direction, runs)) in branches(all).into_iter().enumerate() {
            let points = curve_points(&runs, col);
            if points.len() < 3 {
                continue;
            }
            let x: Vec<f64> = points.iter().map(|q| q.x).collect();
            let y: Vec<f64> = points.iter().map(|q| q.y).collect();
            let prefix = if model == "rigid" { "f" } else { "F" };
            let matches = g
                .predictions
                .as_ref()
                .and_then(|p| p.forced.iter().find(|(m, _)| m == model))
                .map(|(_, map)| forced_matches(map, &x, &y, prefix))
                .unwrap_or_default();
            out.push(ForcedCurve {
                panel: g.title.clone(),
                ring_model: model.clone(),
                direction,
                first_of_model: k == 0,
                mesh,
                aperiodic: aperiodic_points(&runs, col),
                points,
                matches,
            });
        }
    }
    out
}

/// Short label of a map row: mode number, `×k` for a degenerate group.
pub fn row_label(r: &ForcedRow) -> String {
    if r.multiplicity > 1 {
        format!("#{}×{}", r.mode, r.multiplicity)
    } else {
        format!("#{}", r.mode)
    }
}

/// Colour and dash of a ring model's curve and marks; a down-branch in a colour of its own
/// (flexible orange beside red, rigid cyan beside blue).
fn ring_style(model: &str, direction: Option<&str>, i: usize) -> (usize, bool) {
    let down = direction == Some("down");
    match (model, down) {
        ("modal", false) => (3, false),
        ("modal", true) => (1, false),
        ("rigid", false) => (0, true),
        ("rigid", true) => (9, true),
        _ => (4 + i, true),
    }
}

/// Legend text of a curve: the ring model and, for a chained dataset, the branch.
fn curve_label(model: &str, direction: Option<&str>) -> String {
    match direction {
        Some("up") => format!("{}, up-branch (speed rising)", ring_label(model)),
        Some("down") => format!("{}, down-branch (speed falling)", ring_label(model)),
        Some(d) => format!("{}, {d}-branch", ring_label(model)),
        None => ring_label(model),
    }
}

/// Colour of the rings around the runs of an orbit kind ([`MARKED_ORBITS`]).
fn orbit_color(kind: &str) -> usize {
    if kind == "chaotic" { 4 } else { 7 }
}

/// The series, marks and peak labels of one curve.
fn curve_drawing(c: &ForcedCurve, i: usize) -> (Vec<Series>, Vec<Mark>) {
    let dir = c.direction.as_deref();
    let (color, dashed) = ring_style(&c.ring_model, dir, i);
    let style = if c.points.len() <= MARKERS_UP_TO {
        Style::LinePoints
    } else {
        Style::Line
    };
    let mut series = vec![Series::new(
        curve_label(&c.ring_model, dir),
        color,
        style,
        c.points.clone(),
    )];
    for (kind, pts) in &c.aperiodic {
        series.push(Series::new(
            format!("{kind} run (runs column orbit)"),
            orbit_color(kind),
            Style::Rings,
            pts.clone(),
        ));
    }
    let mut marks = Vec::new();
    let mut first_peak = true;
    let ring = curve_label(&c.ring_model, dir);
    for m in c.matches.iter().filter(|m| m.marked) {
        let r = &m.row;
        if c.first_of_model {
            marks.push(Mark {
                run_id: String::new(),
                x: r.sun_speed_rpm,
                src: format!(
                    "model:modal-force:{}:{}:l{}",
                    c.ring_model, r.mode, r.harmonic
                ),
                label: match &m.label {
                    Some(l) => format!("{l} {}", row_label(r)),
                    None => row_label(r),
                },
                class: format!(
                    "{}: resonance, largest predicted responses",
                    ring_label(&c.ring_model)
                ),
                color,
                dashed,
            });
        }
        if let (Some(l), Some((p, _))) = (&m.label, m.peak) {
            series.push(Series {
                legend: std::mem::replace(&mut first_peak, false),
                tag: Some(l.clone()),
                ..Series::new(
                    format!("{ring}: peak matched within 3 %"),
                    color,
                    Style::Points,
                    vec![c.points[p.index].clone()],
                )
            });
        }
    }
    (series, marks)
}

/// Fig. 12 (a) external and (b) internal mesh: one figure per mesh, one panel per group.
pub fn figures(groups: &[PanelGroup]) -> Vec<Figure> {
    let mut figs = Vec::new();
    for (mesh, col, what) in MESHES {
        let mut panels = Vec::new();
        for g in groups {
            let (mut series, mut marks) = (Vec::new(), Vec::new());
            for (i, c) in forced_curves(g, mesh, col).iter().enumerate() {
                let (s, m) = curve_drawing(c, i);
                series.extend(s);
                marks.extend(m);
            }
            // One legend entry per label (the orbit rings recur on every curve).
            let mut seen: Vec<String> = Vec::new();
            for s in series.iter_mut().filter(|s| s.legend) {
                if seen.contains(&s.label) {
                    s.legend = false;
                } else {
                    seen.push(s.label.clone());
                }
            }
            if series.is_empty() {
                continue;
            }
            panels.push(Panel {
                title: g.title.clone(),
                x_label: "sun speed n_sun (rpm)".into(),
                y_label: format!("RMS relative acceleration, {what} (m/s²)"),
                series,
                marks,
                y_from_zero: true,
                ..Panel::default()
            });
        }
        if panels.is_empty() {
            continue;
        }
        figs.push(Figure {
            name: format!("fig12-{mesh}"),
            title: format!(
                "RMS relative vibration acceleration along the line of action, {what} (cf. paper Fig. 12{})",
                if mesh == "external" { "a" } else { "b" }
            ),
            panels,
            cols: 1,
            panel_size: (1200, 430),
        });
    }
    figs
}

/// One row of the paper's Table 5: fluctuation amplitude of the rim radial displacement at
/// each resonance speed, 3 / 4 / 5 planets. The paper's values are relative (printed as mm).
#[derive(Debug, Clone)]
pub struct Table5Row {
    /// Row label as drawn (the paper's type, nodal circles and couplings abbreviated).
    pub label: String,
    /// Mode type.
    pub kind: RingModeType,
    /// Nodal-diameter order (None: match by type alone).
    pub order: Option<u32>,
    /// The paper's resonance speed (rpm).
    pub paper_rpm: f64,
    /// The paper's amplitudes for N = 3, 4, 5.
    pub paper: [f64; 3],
}

/// The paper's Table 5 (`model::reference`, `tests/data/reference/published.toml`), each row
/// with its mode type from the Table 2 classification.
pub static TABLE5: std::sync::LazyLock<Vec<Table5Row>> = std::sync::LazyLock::new(|| {
    let paper = &crate::model::reference::published().paper;
    paper
        .table5
        .rows
        .iter()
        .map(|r| {
            let m = paper
                .table2
                .lowest(&r.mode)
                .expect("every Table 5 type is classified in Table 2");
            Table5Row {
                label: match r.mode.as_str() {
                    "nodal circle up swing" => "NC up",
                    "nodal circle down swing" => "NC down",
                    "coupling type 1" => "coupling 1",
                    "coupling type 2" => "coupling 2",
                    other => other,
                }
                .to_string(),
                kind: RingModeType::from_name(&m.kind).expect("a ring-mode type name"),
                order: m.nodal_diameters,
                paper_rpm: r.speed_rpm,
                paper: r.amplitude_mm,
            }
        })
        .collect()
});

/// Our value of one Table 5 cell.
#[derive(Debug, Clone)]
pub struct Table5Cell {
    /// Planet count.
    pub planets: i64,
    /// Row.
    pub row: usize,
    /// Resonance speed used (rpm): ours (paper convention) or the paper's when the model is
    /// unavailable.
    pub target_rpm: f64,
    /// Where `target_rpm` comes from (`model:paper:3ND-a:l1` or `paper:table5`).
    pub target_src: String,
    /// The run nearest the target speed within 3 %: run id, its speed, rim_fluct_p2p_m (m).
    pub run: Option<(String, f64, f64)>,
}

/// Table 5 cells from the flexible runs of each panel group.
pub fn table5(groups: &[PanelGroup]) -> Vec<(String, Vec<Table5Cell>)> {
    let mut out = Vec::new();
    for g in groups {
        let Some(runs) = g.by_ring.get("modal") else {
            continue;
        };
        let mut cells = Vec::new();
        for (i, row) in TABLE5.iter().enumerate() {
            let ours = g.predictions.as_ref().and_then(|p| {
                dedupe_twins(&p.paper).into_iter().find(|r| {
                    r.kind == ResonanceKind::Ring(row.kind)
                        && row.order.is_none_or(|m| r.order == Some(m))
                })
            });
            let (target_rpm, target_src) = match &ours {
                Some(r) => (
                    r.sun_speed_rpm,
                    format!("model:paper:{}:l{}", r.mode, r.harmonic),
                ),
                None => (row.paper_rpm, "paper:table5".into()),
            };
            let run = runs
                .iter()
                .filter_map(|r| {
                    let s = r.f64("operating__sun_speed_rpm")?;
                    let v = r.f64("rim_fluct_p2p_m")?;
                    (((s - target_rpm) / target_rpm).abs() <= peaks::DEFAULT_TOLERANCE)
                        .then(|| (r.run_id.clone(), s, v))
                })
                .min_by(|a, b| {
                    (a.1 - target_rpm)
                        .abs()
                        .total_cmp(&(b.1 - target_rpm).abs())
                });
            cells.push(Table5Cell {
                planets: g.planets,
                row: i,
                target_rpm,
                target_src,
                run,
            });
        }
        if cells.iter().any(|c| c.run.is_some()) {
            out.push((g.title.clone(), cells));
        }
    }
    out
}

/// The Table 5 figure: the paper's values (left) and ours (right), grouped bars per resonance,
/// one bar series per planet count (the resonances are categories: no line joins them).
pub fn table5_figure(t: &[(String, Vec<Table5Cell>)]) -> Option<Figure> {
    if t.is_empty() {
        return None;
    }
    let cats: Vec<String> = TABLE5.iter().map(|r| r.label.to_string()).collect();
    let mut paper_series = Vec::new();
    let mut our_series = Vec::new();
    let mut shown: Vec<i64> = Vec::new();
    for (k, (title, cells)) in t.iter().enumerate() {
        let n = cells[0].planets;
        if (3..=5).contains(&n) && !shown.contains(&n) {
            shown.push(n);
            let pts = TABLE5
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    Pt::new(
                        "",
                        format!("category:{}", r.label),
                        i as f64,
                        format!("paper:table5:{}:N{n}", r.label),
                        r.paper[(n - 3) as usize],
                    )
                })
                .collect();
            paper_series.push(Series::new(format!("N = {n} (paper)"), k, Style::Bars, pts));
        }
        let pts: Vec<Pt> = cells
            .iter()
            .filter_map(|c| {
                let (id, _, v) = c.run.as_ref()?;
                Some(Pt::new(
                    id,
                    format!("category:{}", TABLE5[c.row].label),
                    c.row as f64,
                    "runs:rim_fluct_p2p_m*1000",
                    v * 1000.0,
                ))
            })
            .collect();
        our_series.push(Series::new(title.clone(), k, Style::Bars, pts));
    }
    Some(Figure {
        name: "table5-rim-fluctuation".into(),
        title: "Rim fluctuation amplitude at the resonance speeds (paper Table 5 / Fig. 11)".into(),
        panels: vec![
            Panel {
                title: "paper, Table 5 (relative; printed as mm)".into(),
                x_label: "resonance".into(),
                y_label: "fluctuation amplitude (paper's unit)".into(),
                series: paper_series,
                y_from_zero: true,
                categories: cats.clone(),
                ..Panel::default()
            },
            Panel {
                title: "gearsweep: rim_fluct_p2p_m of the run nearest each speed (within 3 %)"
                    .into(),
                x_label: "resonance".into(),
                y_label: "rim fluctuation, peak-to-peak (mm)".into(),
                series: our_series,
                y_from_zero: true,
                categories: cats,
                ..Panel::default()
            },
        ],
        cols: 2,
        panel_size: (700, 460),
    })
}
