//! A bifurcation-style figure of one continuation line: the Poincaré samples of the mesh force
//! (runs columns `poincare_force_sun_n`, `poincare_force_ring_n`: planet 1's mesh force once
//! per mesh cycle, the last samples of the steady window, `post::orbit::poincare_force`)
//! against sun speed, the up-branch and the down-branch each in a colour. A period-1 run is one
//! point per speed, a period-k run k points, a quasi-periodic or chaotic run a vertical spread;
//! where the two branches differ the line has coexisting steady states (hysteresis).
//!
//! Owns: [`choose_line`] (the line drawn), [`figure`].

use super::data::{Cell, RunRow};
use super::fig12::{PanelGroup, branches};
use super::plot::{Figure, Panel, Pt, Series, Style};

const SPEED_COL: &str = "operating__sun_speed_rpm";

/// The Poincaré columns drawn, one panel each: (runs column, mesh name).
pub const COLUMNS: [(&str, &str); 2] = [
    ("poincare_force_sun_n", "sun–planet mesh"),
    ("poincare_force_ring_n", "ring–planet mesh"),
];

/// One continuation line of the dataset: a panel group's runs of one ring model, split by
/// branch (`up`, `down`).
#[derive(Debug, Clone)]
pub struct ChainLine {
    /// The panel group's title (`N = 3 planets`, …).
    pub panel: String,
    /// Ring model (`rigid` / `modal`).
    pub ring_model: String,
    /// The chained runs per branch, ascending in speed.
    pub branches: Vec<(String, Vec<RunRow>)>,
}

/// The Poincaré samples of `col` of a run (empty when null or absent).
fn samples<'a>(r: &'a RunRow, col: &str) -> &'a [f64] {
    match r.cells.get(col) {
        Some(Cell::List(v)) => v,
        _ => &[],
    }
}

/// The line to draw: of every (panel group, ring model) whose chained runs hold Poincaré
/// samples, the one with the most such runs, both branches before one (the first in panel and
/// ring-model order on a tie). `Err` says why there is none.
pub fn choose_line(groups: &[PanelGroup]) -> Result<ChainLine, String> {
    let mut best: Option<(usize, usize, ChainLine)> = None;
    let mut chained = false;
    for g in groups {
        for (model, runs) in &g.by_ring {
            let mut line = ChainLine {
                panel: g.title.clone(),
                ring_model: model.clone(),
                branches: Vec::new(),
            };
            for (dir, rs) in branches(runs) {
                let Some(dir) = dir else { continue };
                chained = true;
                let with: Vec<RunRow> = rs
                    .into_iter()
                    .filter(|r| COLUMNS.iter().any(|(c, _)| !samples(r, c).is_empty()))
                    .collect();
                if !with.is_empty() {
                    line.branches.push((dir, with));
                }
            }
            let runs: usize = line.branches.iter().map(|b| b.1.len()).sum();
            let score = (line.branches.len(), runs);
            if runs > 0 && best.as_ref().is_none_or(|b| score > (b.0, b.1)) {
                best = Some((score.0, score.1, line));
            }
        }
    }
    match best {
        Some((_, _, line)) => Ok(line),
        None if !chained => Err(
            "the dataset has no continuation chains (a sweep with [continuation], e.g. \
             sweeps/paper-fig12-branches.toml)"
                .into(),
        ),
        None => Err(
            "the chained runs have no Poincaré samples (columns poincare_force_sun_n, \
             poincare_force_ring_n: a dataset written before they existed)"
                .into(),
        ),
    }
}

/// Colour of a branch: up blue, down orange.
fn branch_color(direction: &str) -> usize {
    if direction == "down" { 1 } else { 0 }
}

/// The points of `col` of the runs `rs`: every Poincaré sample at the run's speed.
fn points(rs: &[RunRow], col: &str) -> Vec<Pt> {
    let mut out = Vec::new();
    for r in rs {
        let Some(x) = r.f64(SPEED_COL).filter(|x| x.is_finite()) else {
            continue;
        };
        for (k, &y) in samples(r, col).iter().enumerate() {
            if y.is_finite() {
                out.push(Pt::new(
                    &r.run_id,
                    format!("runs:{SPEED_COL}"),
                    x,
                    format!("runs:{col}[{k}]"),
                    y,
                ));
            }
        }
    }
    out
}

/// The bifurcation figure of `line`: one panel per [`COLUMNS`] entry with samples.
pub fn figure(line: &ChainLine) -> Option<Figure> {
    let ring = match line.ring_model.as_str() {
        "modal" => "flexible ring (modal)".to_string(),
        "rigid" => "rigid ring".to_string(),
        other => format!("ring {other}"),
    };
    let panels: Vec<Panel> = COLUMNS
        .iter()
        .filter_map(|(col, mesh)| {
            let series: Vec<Series> = line
                .branches
                .iter()
                .map(|(dir, rs)| {
                    let label = match dir.as_str() {
                        "up" => "up-branch (speed rising)".to_string(),
                        "down" => "down-branch (speed falling)".to_string(),
                        d => format!("{d}-branch"),
                    };
                    Series::new(label, branch_color(dir), Style::Points, points(rs, col))
                })
                .filter(|s| !s.points.is_empty())
                .collect();
            (!series.is_empty()).then(|| Panel {
                title: format!("{}, {ring}: {mesh}", line.panel),
                x_label: "sun speed n_sun (rpm)".into(),
                y_label: format!("mesh force once per mesh cycle, {mesh} of planet 1 (N)"),
                series,
                ..Panel::default()
            })
        })
        .collect();
    (!panels.is_empty()).then(|| Figure {
        name: "bifurcation".into(),
        title: format!(
            "Poincaré samples of the mesh force against sun speed, up- and down-branch ({}, {ring})",
            line.panel
        ),
        panels,
        cols: 1,
        panel_size: (1200, 430),
    })
}
