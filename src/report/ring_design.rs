//! The ring design study (the paper's closing question: how do the L-ring's dimensions move its
//! resonances?): for a sweep with a `ring.structure.*` axis, per design value the speeds of the
//! peaks of the rim fluctuation `rim_fluct_p2p_m` against sun speed, the predicted speeds
//! f_mesh = f_mode (l = 1, paper convention) of each structure's own FE modes, and the largest
//! rim fluctuation, one row of panels per planet count (and per value of every other varied
//! axis but speed and ring model).
//!
//! Owns: [`study`] (the numbers, from the Fig. 12 panel groups, so the predictions are the
//! ones [`super::fig12::panels`] computed: no extra modal analysis), [`figure`] and
//! [`section`]. docs/REPORT.md has the figure's description, docs/RING.md §7.7 a study.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::post::resonance::ResonanceKind;

use super::fig12::PanelGroup;
use super::peaks;
use super::plot::{Figure, GREY, Panel, Pt, Series, Style};
use super::{Section, html_escape};

/// Key prefix of the design axes: the ring body's dimensions.
pub const DESIGN_PREFIX: &str = "ring.structure.";

/// Peaks drawn per design: the most prominent, at most this many.
pub const PEAKS_PER_DESIGN: usize = 6;

/// Smallest prominence of a drawn peak as a share of the design's largest rim fluctuation:
/// 10 % (smaller bumps are the background of the moving-load lines, not a resonance).
pub const MIN_PEAK_SHARE: f64 = 0.10;

/// Palette colours of the predicted families by order m: every colour but the red of the
/// largest fluctuation (3) and the grey of the peaks.
const FAMILY_COLORS: [usize; 8] = [0, 1, 2, 4, 5, 6, 8, 9];

const SPEED_COL: &str = "operating__sun_speed_rpm";
const RIM_COL: &str = "rim_fluct_p2p_m";

/// One simulated point of a design: run id, sun speed (rpm), `rim_fluct_p2p_m` (m).
#[derive(Debug, Clone, PartialEq)]
pub struct RimPoint {
    /// Run id.
    pub run_id: String,
    /// Sun speed, rpm.
    pub sun_speed_rpm: f64,
    /// Peak-to-peak rim fluctuation, m.
    pub rim_fluct_m: f64,
}

/// A predicted resonance speed of one design: l·f_mesh = f_mode, l = 1 (paper convention), the
/// structure's own free-ring FE mode.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedSpeed {
    /// Family label: `mND` and a prime per rank within the harmonic (`1ND'`: the second m = 1
    /// frequency).
    pub family: String,
    /// Ring order m.
    pub order: u32,
    /// Rank among the distinct frequencies of order m (0: the lowest).
    pub rank: usize,
    /// Mode label of the row (`3ND-a-fe1`).
    pub mode: String,
    /// Mode frequency, Hz.
    pub frequency_hz: f64,
    /// Sun speed at resonance, rpm.
    pub sun_speed_rpm: f64,
    /// Whether the selection rule lets the first mesh harmonic drive it.
    pub excitable: bool,
}

/// One design value of one row: its peaks, its largest rim fluctuation, its predictions.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPoint {
    /// Value of the design axis (its unit: the key's suffix).
    pub value: f64,
    /// The drawn peaks of `rim_fluct_p2p_m` against speed, ascending in speed.
    pub peaks: Vec<RimPoint>,
    /// The run with the largest `rim_fluct_p2p_m`.
    pub largest: RimPoint,
    /// Predicted speeds inside the design's swept speeds (empty without predictions).
    pub predicted: Vec<PredictedSpeed>,
    /// Swept sun speeds, lowest and highest, rpm.
    pub speed_range_rpm: (f64, f64),
}

/// One row of the study: a planet count and the values of the other axes.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRow {
    /// Title (`N = 3 planets`, plus the other axes' values).
    pub title: String,
    /// Planet count.
    pub planets: i64,
    /// Designs, ascending in value.
    pub designs: Vec<DesignPoint>,
}

/// The design study of a dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignStudy {
    /// Key path of the design axis drawn as abscissa (`ring.structure.web.thickness_mm`).
    pub axis_key: String,
    /// Rows.
    pub rows: Vec<DesignRow>,
}

/// The design study of the panel groups, or why the dataset is not a design sweep.
pub fn study(groups: &[PanelGroup]) -> Result<DesignStudy, String> {
    let modal: Vec<&PanelGroup> = groups
        .iter()
        .filter(|g| g.by_ring.contains_key("modal"))
        .collect();
    let axis_key = design_axis(&modal).ok_or_else(|| {
        format!(
            "not a ring design sweep: no `{DESIGN_PREFIX}*` axis takes two or more values over \
             flexible-ring (ring.model = \"modal\") runs (see sweeps/ring-design.toml)"
        )
    })?;
    let mut rows: BTreeMap<String, DesignRow> = BTreeMap::new();
    for g in modal {
        let Some(value) = set_value(g, &axis_key) else {
            continue;
        };
        let Some(point) = design_point(g, value) else {
            continue;
        };
        let others: Vec<String> = g
            .sets
            .iter()
            .filter(|(k, _)| *k != axis_key && k != "planets.count")
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let mut title = format!("N = {} planets", g.planets);
        for o in &others {
            let _ = write!(title, ", {o}");
        }
        let key = format!("{:04}|{}", g.planets, others.join("|"));
        rows.entry(key)
            .or_insert_with(|| DesignRow {
                title,
                planets: g.planets,
                designs: Vec::new(),
            })
            .designs
            .push(point);
    }
    let mut rows: Vec<DesignRow> = rows
        .into_values()
        .filter(|r| r.designs.len() >= 2)
        .collect();
    if rows.is_empty() {
        return Err(format!(
            "not a ring design sweep: no planet count has two or more values of `{axis_key}` \
             with flexible-ring runs at three or more sun speeds"
        ));
    }
    for r in &mut rows {
        r.designs.sort_by(|a, b| a.value.total_cmp(&b.value));
    }
    Ok(DesignStudy { axis_key, rows })
}

/// The value of `key` among a group's axis values, as a number.
fn set_value(g: &PanelGroup, key: &str) -> Option<f64> {
    g.sets
        .iter()
        .find(|(k, _)| k == key)
        .and_then(|(_, v)| match v {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        })
}

/// The first `ring.structure.*` axis (in axis order) with two or more values over `groups`.
fn design_axis(groups: &[&PanelGroup]) -> Option<String> {
    let first = groups.first()?;
    first
        .sets
        .iter()
        .map(|(k, _)| k)
        .filter(|k| k.starts_with(DESIGN_PREFIX))
        .find(|k| {
            let mut vals: Vec<f64> = groups.iter().filter_map(|g| set_value(g, k)).collect();
            vals.sort_by(f64::total_cmp);
            vals.dedup();
            vals.len() >= 2
        })
        .cloned()
}

/// The design point of one group's flexible-ring runs (None: fewer than three speeds).
fn design_point(g: &PanelGroup, value: f64) -> Option<DesignPoint> {
    let pts: Vec<RimPoint> = g
        .by_ring
        .get("modal")?
        .iter()
        .filter_map(|r| {
            Some(RimPoint {
                run_id: r.run_id.clone(),
                sun_speed_rpm: r.f64(SPEED_COL)?,
                rim_fluct_m: r.f64(RIM_COL)?,
            })
        })
        .filter(|p| p.sun_speed_rpm.is_finite() && p.rim_fluct_m.is_finite())
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let x: Vec<f64> = pts.iter().map(|p| p.sun_speed_rpm).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.rim_fluct_m).collect();
    let largest = pts
        .iter()
        .max_by(|a, b| a.rim_fluct_m.total_cmp(&b.rim_fluct_m))?
        .clone();
    let mut pk = peaks::find_peaks(&x, &y, peaks::DEFAULT_MIN_REL_PROMINENCE);
    pk.retain(|p| p.prominence >= MIN_PEAK_SHARE * largest.rim_fluct_m);
    pk.sort_by(|a, b| b.prominence.total_cmp(&a.prominence));
    pk.truncate(PEAKS_PER_DESIGN);
    pk.sort_by_key(|p| p.index);
    let range = (x[0], x[x.len() - 1]);
    Some(DesignPoint {
        value,
        peaks: pk.iter().map(|p| pts[p.index].clone()).collect(),
        largest,
        predicted: predicted_speeds(g, range),
        speed_range_rpm: range,
    })
}

/// The group's ring-mode resonances (paper convention, l = 1) inside `range`, twins once, each
/// with its family (order and rank within the order).
fn predicted_speeds(g: &PanelGroup, range: (f64, f64)) -> Vec<PredictedSpeed> {
    let Some(p) = &g.predictions else {
        return Vec::new();
    };
    let mut by_order: BTreeMap<u32, Vec<PredictedSpeed>> = BTreeMap::new();
    let mut rows: Vec<_> = p
        .paper
        .iter()
        .filter(|r| r.harmonic == 1 && matches!(r.kind, ResonanceKind::Ring(_)))
        .collect();
    rows.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    for r in rows {
        let Some(m) = r.order else { continue };
        let fam = by_order.entry(m).or_default();
        // A twin (the cos/sin pair of one axisymmetric frequency, or split by < 0.1 %) once.
        if fam
            .last()
            .is_some_and(|q| (r.frequency_hz - q.frequency_hz).abs() <= 1e-3 * q.frequency_hz)
        {
            continue;
        }
        let rank = fam.len();
        fam.push(PredictedSpeed {
            family: format!("{m}ND{}", "'".repeat(rank)),
            order: m,
            rank,
            mode: r.mode.clone(),
            frequency_hz: r.frequency_hz,
            sun_speed_rpm: r.sun_speed_rpm,
            excitable: r.excitable,
        });
    }
    let mut out: Vec<PredictedSpeed> = by_order
        .into_values()
        .flatten()
        .filter(|q| q.sun_speed_rpm >= range.0 && q.sun_speed_rpm <= range.1)
        .collect();
    out.sort_by(|a, b| a.sun_speed_rpm.total_cmp(&b.sun_speed_rpm));
    out
}

/// The source of an axis value (`runs:ring__structure__web__thickness_mm`).
fn axis_src(key: &str) -> String {
    format!("runs:{}", crate::sweep::plan::column_name(key))
}

/// The predicted speeds of a row as one series per family (order m, rank), joined over the
/// designs: solid with a marker per design when excitable, dashed when not, a point when the
/// family lies inside the speeds at one design only.
fn family_series(row: &DesignRow, xs: &str) -> Vec<Series> {
    let mut series = Vec::new();
    let mut families: BTreeMap<(u32, usize), Vec<(Pt, bool)>> = BTreeMap::new();
    for d in &row.designs {
        for q in &d.predicted {
            let src = format!("model:paper:{}:l1", q.mode);
            families
                .entry((q.order, q.rank))
                .or_default()
                .push((Pt::new("", xs, d.value, src, q.sun_speed_rpm), q.excitable));
        }
    }
    for ((m, rank), pts) in families {
        let excitable = pts.iter().all(|p| p.1);
        let family = format!("{m}ND{}", "'".repeat(rank));
        let what = if excitable { "" } else { " (not excitable)" };
        // A family inside the speeds at one design only is a point, not a line.
        let style = match (excitable, pts.len()) {
            (_, 1) => Style::Points,
            (true, _) => Style::LinePoints,
            (false, _) => Style::Dashed,
        };
        series.push(Series {
            legend: false,
            tag: Some(family.clone()),
            ..Series::new(
                format!("predicted f_mesh = f_mode: {family}{what}"),
                FAMILY_COLORS[m as usize % FAMILY_COLORS.len()],
                style,
                pts.into_iter().map(|p| p.0).collect(),
            )
        })
    }
    series
}

/// One point per design at its largest rim fluctuation's run: x the design value, y = `y(d)`
/// from the source `y_src`.
fn largest_points(
    row: &DesignRow,
    xs: &str,
    y_src: &str,
    y: impl Fn(&DesignPoint) -> f64,
) -> Vec<Pt> {
    row.designs
        .iter()
        .map(|d| Pt::new(&d.largest.run_id, xs, d.value, y_src, y(d)))
        .collect()
}

/// The left panel of a row: the peak speeds (points), the speed of the largest fluctuation and
/// the predicted speeds per family (lines, solid when excitable, dashed when not).
fn speeds_panel(row: &DesignRow, key: &str) -> Panel {
    let xs = axis_src(key);
    let peak_pts = row
        .designs
        .iter()
        .flat_map(|d| {
            d.peaks.iter().map(|p| {
                Pt::new(
                    &p.run_id,
                    &xs,
                    d.value,
                    format!("runs:{SPEED_COL}"),
                    p.sun_speed_rpm,
                )
            })
        })
        .collect();
    let top_pts = largest_points(row, &xs, &format!("runs:{SPEED_COL}"), |d| {
        d.largest.sun_speed_rpm
    });
    let mut series = vec![
        Series::new(
            "simulated peaks of the rim fluctuation",
            GREY,
            Style::Points,
            peak_pts,
        ),
        Series::new("largest rim fluctuation", 3, Style::Points, top_pts),
    ];
    series.extend(family_series(row, &xs));
    let lo = row
        .designs
        .iter()
        .map(|d| d.speed_range_rpm.0)
        .fold(f64::INFINITY, f64::min);
    let hi = row
        .designs
        .iter()
        .map(|d| d.speed_range_rpm.1)
        .fold(0.0, f64::max);
    Panel {
        title: format!("{}: resonance speeds", row.title),
        x_label: format!("design: {key}"),
        y_label: "sun speed n_sun (rpm)".into(),
        series,
        y_range: Some((lo, hi + 0.08 * (hi - lo))),
        ..Panel::default()
    }
}

/// The right panel of a row: the largest rim fluctuation (mm) against the design.
fn fluct_panel(row: &DesignRow, key: &str) -> Panel {
    let xs = axis_src(key);
    let pts = largest_points(row, &xs, &format!("runs:{RIM_COL}*1000"), |d| {
        d.largest.rim_fluct_m * 1000.0
    });
    Panel {
        title: format!("{}: peak rim fluctuation", row.title),
        x_label: format!("design: {key}"),
        y_label: "largest rim fluctuation, peak-to-peak (mm)".into(),
        series: vec![Series::new(
            "largest rim_fluct_p2p_m over the swept speeds",
            3,
            Style::LinePoints,
            pts,
        )],
        y_from_zero: true,
        ..Panel::default()
    }
}

/// The design-study figure: per row the resonance speeds (left) and the peak rim fluctuation
/// (right) against the design value.
pub fn figure(s: &DesignStudy) -> Figure {
    let mut panels = Vec::new();
    for row in &s.rows {
        panels.push(speeds_panel(row, &s.axis_key));
        panels.push(fluct_panel(row, &s.axis_key));
    }
    Figure {
        name: "ring-design".into(),
        title: format!(
            "Ring design study: resonance speeds and peak rim fluctuation against {}",
            s.axis_key
        ),
        panels,
        cols: 2,
        panel_size: (640, 400),
    }
}

/// The study's numbers as an HTML table: per row and design the largest rim fluctuation, the
/// peaks and the predicted speeds.
fn table_html(s: &DesignStudy) -> String {
    let mut h = format!(
        "<table><tr><th>row</th><th>{}</th><th>largest rim fluctuation (mm at rpm)</th>\
         <th>peaks (rpm: mm)</th><th>predicted f_mesh = f_mode (family: Hz, rpm; * not \
         excitable)</th></tr>\n",
        html_escape(&s.axis_key)
    );
    for row in &s.rows {
        for d in &row.designs {
            let peaks: Vec<String> = d
                .peaks
                .iter()
                .map(|p| format!("{:.0}: {:.4}", p.sun_speed_rpm, p.rim_fluct_m * 1e3))
                .collect();
            let pred: Vec<String> = d
                .predicted
                .iter()
                .map(|q| {
                    format!(
                        "{}: {:.1} Hz, {:.1}{}",
                        q.family,
                        q.frequency_hz,
                        q.sun_speed_rpm,
                        if q.excitable { "" } else { "*" }
                    )
                })
                .collect();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{:.4} at {:.0}</td><td>{}</td><td>{}</td></tr>",
                html_escape(&row.title),
                d.value,
                d.largest.rim_fluct_m * 1e3,
                d.largest.sun_speed_rpm,
                peaks.join(", "),
                html_escape(&pred.join(", "))
            );
        }
    }
    h.push_str("</table>\n");
    h
}

/// (f) The ring design study: the figure and its table, or a note when the dataset is not a
/// design sweep.
pub(super) fn section(groups: &[PanelGroup], figures: &mut Vec<Figure>) -> Section {
    let mut sd = Section::new(
        "Ring design study: resonance speeds and peak rim fluctuation against the ring's design",
        "For a sweep over a ring.structure.* dimension (sweeps/ring-design.toml), flexible ring: \
         per planet count, against the design value, the sun speeds of the peaks of \
         rim_fluct_p2p_m against speed (grey: the most prominent, at most six, each at least \
         10 % of the design's largest fluctuation; red: the speed of the largest), the \
         predicted resonance speeds f_mesh = f_mode (l = 1, paper convention) of each \
         structure's own FE modes inside the swept speeds (one line per family mND, a prime \
         per higher frequency of the same order; solid: the selection rule lets the first mesh \
         harmonic drive it, dashed: not), and the largest rim fluctuation over the swept speeds \
         (right).",
    );
    match study(groups) {
        Ok(s) => {
            sd.html = table_html(&s);
            sd.emit(vec![figure(&s)], figures);
        }
        Err(why) => sd.notes.push(format!("skipped: {why}")),
    }
    sd
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::data::{Cell, RunRow};

    fn run(id: &str, rpm: f64, rim_m: f64) -> RunRow {
        let mut cells = BTreeMap::new();
        cells.insert(SPEED_COL.to_string(), Cell::F64(rpm));
        cells.insert(RIM_COL.to_string(), Cell::F64(rim_m));
        RunRow {
            run_id: id.into(),
            grid_index: 0,
            ok: true,
            cells,
            part: String::new(),
        }
    }

    fn group(n: i64, web_mm: f64, curve: &[(f64, f64)]) -> PanelGroup {
        let runs = curve
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| run(&format!("w{web_mm}-{i}"), x, y))
            .collect();
        PanelGroup {
            title: format!("N = {n}"),
            planets: n,
            sets: vec![
                (
                    "ring.structure.web.thickness_mm".into(),
                    toml::Value::Float(web_mm),
                ),
                ("planets.count".into(), toml::Value::Integer(n)),
            ],
            by_ring: BTreeMap::from([("modal".to_string(), runs)]),
            predictions: None,
        }
    }

    #[test]
    fn peaks_and_largest_per_design_and_planet_count() {
        // Two designs, one planet count: the second's resonance moved up by 200 rpm.
        let a = [
            (600.0, 1e-5),
            (800.0, 5e-5),
            (1000.0, 1e-5),
            (1200.0, 2e-5),
            (1400.0, 1e-5),
        ];
        let b = [
            (600.0, 1e-5),
            (800.0, 1e-5),
            (1000.0, 4e-5),
            (1200.0, 1e-5),
            (1400.0, 3e-5),
        ];
        let s = study(&[group(3, 2.0, &b), group(3, 1.0, &a)]).unwrap();
        assert_eq!(s.axis_key, "ring.structure.web.thickness_mm");
        assert_eq!(s.rows.len(), 1);
        let d = &s.rows[0].designs;
        assert_eq!((d[0].value, d[1].value), (1.0, 2.0), "ascending in design");
        let speeds = |p: &DesignPoint| p.peaks.iter().map(|q| q.sun_speed_rpm).collect::<Vec<_>>();
        assert_eq!(speeds(&d[0]), vec![800.0, 1200.0]);
        // The end point 1400 rpm is no interior maximum: only 1000 rpm is a peak.
        assert_eq!(speeds(&d[1]), vec![1000.0]);
        assert_eq!(d[0].largest.sun_speed_rpm, 800.0);
        assert_eq!(d[1].largest.rim_fluct_m, 4e-5);
        let f = figure(&s);
        assert_eq!(f.panels.len(), 2, "one row: speeds and fluctuation");
        let fl: Vec<f64> = f.panels[1].series[0].points.iter().map(|p| p.y).collect();
        assert_eq!(fl, vec![5e-5 * 1e3, 4e-5 * 1e3], "mm");
    }

    #[test]
    fn a_sweep_without_a_structure_axis_is_no_design_sweep() {
        let a = [(600.0, 1e-5), (800.0, 5e-5), (1000.0, 1e-5)];
        let mut g = group(3, 1.0, &a);
        g.sets.retain(|(k, _)| k == "planets.count");
        let no_axis = "axis takes two or more values";
        let e = study(&[g.clone(), group(4, 1.0, &a)]).unwrap_err();
        assert!(e.contains(no_axis), "{e}");
        // One design value only: no design axis either.
        let e = study(&[group(3, 1.0, &a), group(4, 1.0, &a)]).unwrap_err();
        assert!(e.contains(no_axis), "{e}");
        // Two values over the sweep, but one per planet count: no design row.
        let e = study(&[group(3, 1.0, &a), group(4, 2.0, &a)]).unwrap_err();
        assert!(e.contains("no planet count has two or more values"), "{e}");
    }
}
