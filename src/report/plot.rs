//! Figures as data, drawn with plotters to SVG, the SVG rendered to PNG by resvg
//! ([`super::render`]), and the CSV of exactly the points drawn.
//!
//! Owns: [`Figure`] / [`Panel`] / [`Series`] / [`Mark`], [`write_figure`], [`panel_layout`]
//! (the legend's box and the y range, from [`super::layout`]: the legend never covers data).
//! Text is measured with the DejaVu Sans font embedded in the binary (`src/report/font/`,
//! licence beside it) through plotters' `ab_glyph` backend and rendered with the same font by
//! resvg, so no system font and no network resource is needed; SVG text names the generic
//! family `sans-serif`.
//!
//! CSV columns (`FIGURE.csv`, one row per drawn point or mark):
//! `panel,series,run_id,x_source,x,y_source,y`. `x` and `y` are the drawn values; a source names
//! where each comes from: `runs:COLUMN` (the run's value), `runs:COLUMN*SCALE` (times SCALE),
//! `spectra:CHANNEL:PLANET:LIST[i]` / `timeseries:CHANNEL:PLANET:LIST[i]` (element i of a list
//! column of that run's channel row), `resim:…` (the same from a re-simulation of the run),
//! `ecdf` (rank/count of the series), `paper:…` (a published value, the paper's table), `model:…`
//! (computed from the frozen sweep's system, e.g. a resonance speed). Marks (vertical lines)
//! have an empty `y`.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontTransform;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::ReportError;
use super::layout::{Mapping, Obstacles, Rect, mark_label_boxes, place_legend};

/// The embedded font (DejaVu Sans, Bitstream Vera licence: `src/report/font/DejaVu-LICENSE.txt`).
pub(super) static FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font (checked by the unit test below).
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One drawn point with its provenance.
#[derive(Debug, Clone, PartialEq)]
pub struct Pt {
    /// Run the point comes from (empty for model or paper values).
    pub run_id: String,
    /// Source of `x`.
    pub x_src: String,
    /// Drawn abscissa.
    pub x: f64,
    /// Source of `y`.
    pub y_src: String,
    /// Drawn ordinate.
    pub y: f64,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid line, width 2.
    Line,
    /// Thin solid line.
    Thin,
    /// Dashed line.
    Dashed,
    /// Circles.
    Points,
    /// Open rings (radius 6 px) around points: marks runs of a kind on a curve drawn by
    /// another series.
    Rings,
    /// Line (width 2) with a circle at every sample.
    LinePoints,
    /// Staircase (empirical distribution).
    Step,
    /// Filled bars from 0 at category positions, grouped beside the panel's other bar series.
    Bars,
}

/// One series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Name (the CSV's `series` column; the legend entry when `legend`).
    pub label: String,
    /// Show in the legend.
    pub legend: bool,
    /// Text drawn at the last point (e.g. the mode of a horizontal line).
    pub tag: Option<String>,
    /// Colour index into the palette.
    pub color: usize,
    /// Style.
    pub style: Style,
    /// Points.
    pub points: Vec<Pt>,
}

/// A vertical marker (predicted resonance, excitation frequency).
#[derive(Debug, Clone)]
pub struct Mark {
    /// Run whose value `x` is (empty for model values).
    pub run_id: String,
    /// Abscissa.
    pub x: f64,
    /// Source of `x` (`model:…`).
    pub src: String,
    /// Text beside the line.
    pub label: String,
    /// Class (legend entry; one per distinct class).
    pub class: String,
    /// Colour index.
    pub color: usize,
    /// Dashed line.
    pub dashed: bool,
}

/// One panel (a chart).
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Series.
    pub series: Vec<Series>,
    /// Vertical markers.
    pub marks: Vec<Mark>,
    /// Fixed x range (else from the data).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (else from the data; from 0 if `y_from_zero`).
    pub y_range: Option<(f64, f64)>,
    /// Start the y axis at zero.
    pub y_from_zero: bool,
    /// Category names for x = 0, 1, … (categorical x axis).
    pub categories: Vec<String>,
}

/// A figure: panels in a grid.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem (`fig12-external`).
    pub name: String,
    /// Title.
    pub title: String,
    /// Panels, row-major.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub cols: usize,
    /// Size of one panel (px).
    pub panel_size: (u32, u32),
}

/// tab10 palette (matplotlib's default cycle): distinct at 100 % zoom and for most colour
/// vision deficiencies.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

impl Series {
    /// A series with a legend entry.
    pub fn new(label: impl Into<String>, color: usize, style: Style, points: Vec<Pt>) -> Self {
        Self {
            label: label.into(),
            legend: true,
            tag: None,
            color,
            style,
            points,
        }
    }
}

impl Pt {
    /// A point from the run `run_id`.
    pub fn new(
        run_id: &str,
        x_src: impl Into<String>,
        x: f64,
        y_src: impl Into<String>,
        y: f64,
    ) -> Self {
        Self {
            run_id: run_id.to_string(),
            x_src: x_src.into(),
            x,
            y_src: y_src.into(),
            y,
        }
    }
}

/// Palette colour `i`.
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Grey for "not excitable" marks.
pub const GREY: usize = 7;

fn csv_field(s: &str) -> String {
    s.replace([',', '\n', '"'], ";")
}

/// The CSV text of a figure (module doc).
pub fn csv(fig: &Figure) -> String {
    let mut s = String::from("panel,series,run_id,x_source,x,y_source,y\n");
    for (pi, p) in fig.panels.iter().enumerate() {
        for se in &p.series {
            for pt in &se.points {
                let _ = writeln!(
                    s,
                    "{pi},{},{},{},{:?},{},{:?}",
                    csv_field(&se.label),
                    pt.run_id,
                    csv_field(&pt.x_src),
                    pt.x,
                    csv_field(&pt.y_src),
                    pt.y
                );
            }
        }
        for m in &p.marks {
            let _ = writeln!(
                s,
                "{pi},mark {} {},{},{},{:?},,",
                csv_field(&m.class),
                csv_field(&m.label),
                m.run_id,
                csv_field(&m.src),
                m.x
            );
        }
    }
    s
}

/// Write `DIR/NAME.svg`, `DIR/NAME.png` (the SVG rendered by resvg, [`super::render`]) and
/// `DIR/NAME.csv`.
pub fn write_figure(dir: &Path, fig: &Figure) -> Result<(), ReportError> {
    let svg_path = dir.join(format!("{}.svg", fig.name));
    let png_path = dir.join(format!("{}.png", fig.name));
    let plot_err = |p: &Path, msg: String| ReportError::Plot {
        path: p.display().to_string(),
        msg,
    };
    let (svg, _) = draw_svg(fig).map_err(|m| plot_err(&svg_path, m))?;
    let png = super::render::svg_to_png(&svg).map_err(|m| plot_err(&png_path, m))?;
    let write = |p: &Path, bytes: &[u8]| {
        std::fs::write(p, bytes).map_err(|e| ReportError::Write {
            path: p.display().to_string(),
            msg: e.to_string(),
        })
    };
    write(&svg_path, svg.as_bytes())?;
    write(&png_path, &png)?;
    write(&dir.join(format!("{}.csv", fig.name)), csv(fig).as_bytes())
}

/// Pixel size of a figure: panels in a grid plus 40 px for the title.
pub fn figure_size(fig: &Figure) -> (u32, u32) {
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1) as u32;
    (
        fig.panel_size.0 * fig.cols.max(1) as u32,
        fig.panel_size.1 * rows + 40,
    )
}

/// How one panel was laid out when drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLayout {
    /// Plotting area (px).
    pub dims: (f64, f64),
    /// x and y range drawn (data).
    pub x: (f64, f64),
    /// y range drawn (data; raised above the data when the legend needed room).
    pub y: (f64, f64),
    /// The legend's box (px of the plotting area), if the panel has one.
    pub legend: Option<Rect>,
}

impl PanelLayout {
    /// The mapping from data to pixels of the plotting area.
    pub fn mapping(&self) -> Mapping {
        Mapping {
            x: self.x,
            y: self.y,
            w: self.dims.0,
            h: self.dims.1,
        }
    }
}

/// The SVG text of a figure and the layout of each panel as drawn.
pub fn draw_svg(fig: &Figure) -> Result<(String, Vec<PanelLayout>), String> {
    register_font();
    let mut s = String::new();
    let layouts = draw(
        SVGBackend::with_string(&mut s, figure_size(fig)).into_drawing_area(),
        fig,
    )?;
    Ok((s, layouts))
}

fn e<E: std::fmt::Debug>(x: E) -> String {
    format!("{x:?}")
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<Vec<PanelLayout>, String> {
    root.fill(&WHITE).map_err(e)?;
    let body = root.titled(&fig.title, ("sans-serif", 22)).map_err(e)?;
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1);
    let areas = body.split_evenly((rows, fig.cols.max(1)));
    let mut out = Vec::new();
    for (p, area) in fig.panels.iter().zip(areas.iter()) {
        out.push(draw_panel(area, p)?);
    }
    root.present().map_err(e)?;
    Ok(out)
}

/// Data range of a panel's points (and marks for x), padded by 4 %.
fn ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts = p.series.iter().flat_map(|s| &s.points);
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for q in pts.clone() {
        if q.x.is_finite() && q.y.is_finite() {
            x0 = x0.min(q.x);
            x1 = x1.max(q.x);
            y0 = y0.min(q.y);
            y1 = y1.max(q.y);
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if p.y_from_zero {
        y0 = y0.min(0.0);
    }
    let pad = |a: f64, b: f64| {
        let d = if b > a { b - a } else { a.abs().max(1.0) };
        (a - 0.04 * d, b + 0.04 * d)
    };
    let xr = p.x_range.unwrap_or_else(|| {
        if p.categories.is_empty() {
            pad(x0, x1)
        } else {
            (-0.5, p.categories.len() as f64 - 0.5)
        }
    });
    let mut yr = p.y_range.unwrap_or_else(|| pad(y0, y1));
    if p.y_from_zero && p.y_range.is_none() {
        yr.0 = 0.0;
    }
    (xr, yr)
}

/// The chart type of a panel: f64 axes.
type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// Margin around a panel's chart and the sizes of its label areas (px).
const MARGIN: u32 = 10;
const X_LABEL_AREA: u32 = 44;
const Y_LABEL_AREA: u32 = 78;

/// Font sizes (px): panel title, legend, mark labels and tags.
const TITLE_FONT: u32 = 16;
const LEGEND_FONT: u32 = 12;
const LABEL_FONT: u32 = 11;

/// Size of the plotting area of a panel whose area below its title is `body` (w, h) px, as
/// plotters' ChartBuilder lays it out (margins, then the label areas left and below).
pub fn plot_dims(body: (u32, u32)) -> (f64, f64) {
    (
        f64::from(body.0.saturating_sub(2 * MARGIN + Y_LABEL_AREA)),
        f64::from(body.1.saturating_sub(2 * MARGIN + X_LABEL_AREA)),
    )
}

/// Text size (px) in the embedded font.
fn text_size(text: &str, size: u32) -> (f64, f64) {
    register_font();
    let (w, h) = ("sans-serif", size)
        .into_font()
        .box_size(text)
        .unwrap_or((6 * text.chars().count() as u32, size));
    (f64::from(w), f64::from(h))
}

/// How a legend entry's swatch is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Swatch {
    Line(u32, bool),
    Marker,
    Ring,
    LineMarker,
    Bar,
    Vertical(bool),
}

/// The legend entries of a panel: labelled series, then one per mark class.
fn legend_entries(p: &Panel) -> Vec<(String, usize, Swatch)> {
    let mut out = Vec::new();
    for s in p.series.iter().filter(|s| s.legend && !s.label.is_empty()) {
        let sw = match s.style {
            Style::Line | Style::Step => Swatch::Line(2, false),
            Style::Thin => Swatch::Line(1, false),
            Style::Dashed => Swatch::Line(1, true),
            Style::Points => Swatch::Marker,
            Style::Rings => Swatch::Ring,
            Style::LinePoints => Swatch::LineMarker,
            Style::Bars => Swatch::Bar,
        };
        out.push((s.label.clone(), s.color, sw));
    }
    let mut seen: Vec<&str> = Vec::new();
    for m in &p.marks {
        if !seen.contains(&m.class.as_str()) {
            seen.push(&m.class);
            out.push((m.class.clone(), m.color, Swatch::Vertical(m.dashed)));
        }
    }
    out
}

/// Legend geometry: padding, swatch width, row height (px).
const LEGEND_PAD: f64 = 6.0;
const SWATCH_W: f64 = 24.0;
const ROW_H: f64 = 17.0;

fn legend_size(entries: &[(String, usize, Swatch)]) -> (f64, f64) {
    let tw = entries
        .iter()
        .map(|(l, _, _)| text_size(l, LEGEND_FONT).0)
        .fold(0.0, f64::max);
    (
        2.0 * LEGEND_PAD + SWATCH_W + 6.0 + tw,
        2.0 * LEGEND_PAD + ROW_H * entries.len() as f64,
    )
}

/// Bar geometry of series `k` of `n` bar series at category x: (left, right) in data units.
fn bar_span(x: f64, k: usize, n: usize) -> (f64, f64) {
    let w = 0.8 / n.max(1) as f64;
    let c = x + (k as f64 - (n as f64 - 1.0) / 2.0) * w;
    (c - 0.45 * w, c + 0.45 * w)
}

fn finite_xy(s: &Series) -> Vec<(f64, f64)> {
    s.points
        .iter()
        .filter(|q| q.x.is_finite() && q.y.is_finite())
        .map(|q| (q.x, q.y))
        .collect()
}

/// The staircase of an empirical distribution through `xy` (from 0 before the first sample).
fn step_path(xy: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut st = Vec::with_capacity(2 * xy.len());
    let mut prev = 0.0;
    for &(x, y) in xy {
        st.push((x, prev));
        st.push((x, y));
        prev = y;
    }
    st
}

/// What a panel draws, as obstacles for the legend (data coordinates).
pub fn obstacles(p: &Panel) -> Obstacles {
    let nbars = p.series.iter().filter(|s| s.style == Style::Bars).count();
    let mut o = Obstacles::default();
    let mut k = 0;
    for s in &p.series {
        let xy = finite_xy(s);
        match s.style {
            Style::Bars => {
                for &(x, y) in &xy {
                    let (a, b) = bar_span(x, k, nbars);
                    o.areas.push(((a, 0.0), (b, y)));
                }
                k += 1;
            }
            Style::Points | Style::Rings => o.lines.extend(xy.iter().map(|&q| vec![q])),
            Style::LinePoints => {
                o.lines.extend(xy.iter().map(|&q| vec![q]));
                o.lines.push(xy);
            }
            Style::Step => o.lines.push(step_path(&xy)),
            _ => o.lines.push(xy),
        }
    }
    o
}

/// Boxes (px) of the panel's text labels: the marks' (rotated along their lines) and the
/// series' tags, with the marks drawn (sorted by x, inside the x range) and where each label's
/// anchor is.
fn label_boxes<'a>(p: &'a Panel, m: &Mapping) -> (Vec<(&'a Mark, Rect)>, Vec<Rect>) {
    let mut marks: Vec<&Mark> = p
        .marks
        .iter()
        .filter(|k| k.x >= m.x.0 && k.x <= m.x.1)
        .collect();
    marks.sort_by(|a, b| a.x.total_cmp(&b.x));
    let xs: Vec<f64> = marks.iter().map(|k| m.px((k.x, m.y.1)).0).collect();
    let sizes: Vec<(f64, f64)> = marks
        .iter()
        .map(|k| text_size(&k.label, LABEL_FONT))
        .collect();
    let boxes = mark_label_boxes(&xs, &sizes);
    let mut tags = Vec::new();
    for s in &p.series {
        if let (Some(t), Some(&last)) = (&s.tag, finite_xy(s).last()) {
            tags.push(tag_box(s, t, m.px(last)));
        }
    }
    (marks.into_iter().zip(boxes).collect(), tags)
}

/// The box of a series' tag: centred above a single point (a labelled peak), else ending
/// above the last point (a line's name at its right end).
fn tag_box(s: &Series, tag: &str, (px, py): (f64, f64)) -> Rect {
    let (tw, th) = text_size(tag, LABEL_FONT);
    if s.points.len() == 1 {
        Rect::at(px - tw / 2.0, py - 6.0 - th, tw, th)
    } else {
        Rect::at(px - tw - 2.0, py - 3.0 - th, tw, th)
    }
}

/// The legend box (px of the plotting area) and the y range of a panel drawn with a plotting
/// area of `dims` px: [`place_legend`] over the panel's data and labels.
pub fn panel_layout(p: &Panel, dims: (f64, f64)) -> (Option<Rect>, (f64, f64), (f64, f64)) {
    let (xr, yr) = ranges(p);
    let m = Mapping {
        x: xr,
        y: yr,
        w: dims.0,
        h: dims.1,
    };
    let entries = legend_entries(p);
    if entries.is_empty() {
        return (None, xr, yr);
    }
    let (marks, tags) = label_boxes(p, &m);
    let mut labels: Vec<Rect> = marks.iter().map(|(_, r)| *r).collect();
    labels.extend(tags);
    let place = place_legend(m, legend_size(&entries), &obstacles(p), &labels);
    (Some(place.rect), xr, place.y)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> Result<PanelLayout, String> {
    let body = area
        .titled(&p.title, ("sans-serif", TITLE_FONT))
        .map_err(e)?;
    let dims = plot_dims(body.dim_in_pixel());
    let (legend, (x0, x1), (y0, y1)) = panel_layout(p, dims);
    let mut chart = ChartBuilder::on(&body)
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    draw_mesh(&mut chart, p)?;
    let nbars = p.series.iter().filter(|s| s.style == Style::Bars).count();
    let mut k = 0;
    for s in &p.series {
        draw_series(&mut chart, s, (k, nbars))?;
        k += usize::from(s.style == Style::Bars);
    }
    let m = Mapping {
        x: (x0, x1),
        y: (y0, y1),
        w: dims.0,
        h: dims.1,
    };
    let (marks, _) = label_boxes(p, &m);
    draw_marks(&mut chart, &marks, (y0, y1))?;
    for s in &p.series {
        draw_tag(&mut chart, s, &m)?;
    }
    let (w, h) = chart.plotting_area().dim_in_pixel();
    if (f64::from(w), f64::from(h)) != dims {
        return Err(format!(
            "panel `{}`: plotting area {w}×{h} px, laid out for {}×{} px",
            p.title, dims.0, dims.1
        ));
    }
    if let Some(r) = legend {
        draw_legend(
            &chart.plotting_area().strip_coord_spec(),
            &legend_entries(p),
            r,
        )?;
    }
    Ok(PanelLayout {
        dims,
        x: (x0, x1),
        y: (y0, y1),
        legend,
    })
}

/// Axes, grid and tick labels (category names when the panel has categories).
fn draw_mesh<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, p: &Panel) -> Result<(), String> {
    let cats = p.categories.clone();
    let cat_fmt = move |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
            cats[i as usize].clone()
        } else {
            String::new()
        }
    };
    let num_fmt = |v: &f64| {
        let a = v.abs();
        if a != 0.0 && !(1e-3..1e5).contains(&a) {
            format!("{v:.2e}")
        } else {
            let s = format!("{v:.4}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .y_label_formatter(&num_fmt);
    if p.categories.is_empty() {
        mesh.x_label_formatter(&num_fmt);
    } else {
        mesh.x_labels(p.categories.len() * 2 + 1)
            .x_label_formatter(&cat_fmt)
            .disable_x_mesh();
    }
    mesh.draw().map_err(e)
}

/// Draw one series; bars are series `bar.0` of `bar.1` bar series of the panel.
fn draw_series<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series,
    bar: (usize, usize),
) -> Result<(), String> {
    let c = color(s.color);
    let xy = finite_xy(s);
    let dots = |chart: &mut Chart<'_, DB>| {
        chart
            .draw_series(xy.iter().map(|&q| Circle::new(q, 3, c.filled())))
            .map(|_| ())
            .map_err(e)
    };
    match s.style {
        Style::Line => {
            chart
                .draw_series(LineSeries::new(xy.clone(), c.stroke_width(2)))
                .map_err(e)?;
        }
        Style::Thin => {
            chart
                .draw_series(LineSeries::new(xy.clone(), c.stroke_width(1)))
                .map_err(e)?;
        }
        Style::Dashed => {
            chart
                .draw_series(DashedLineSeries::new(xy.clone(), 6, 4, c.stroke_width(1)))
                .map_err(e)?;
        }
        Style::Points => dots(chart)?,
        Style::Rings => {
            chart
                .draw_series(xy.iter().map(|&q| Circle::new(q, 6, c.stroke_width(2))))
                .map_err(e)?;
        }
        Style::LinePoints => {
            chart
                .draw_series(LineSeries::new(xy.clone(), c.stroke_width(2)))
                .map_err(e)?;
            dots(chart)?;
        }
        Style::Step => {
            chart
                .draw_series(LineSeries::new(step_path(&xy), c.stroke_width(2)))
                .map_err(e)?;
        }
        Style::Bars => {
            chart
                .draw_series(xy.iter().map(|&(x, y)| {
                    let (a, b) = bar_span(x, bar.0, bar.1);
                    Rectangle::new([(a, 0.0), (b, y)], c.filled())
                }))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// A series' tag (module doc of [`tag_box`]).
fn draw_tag<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    s: &Series,
    m: &Mapping,
) -> Result<(), String> {
    let (Some(t), Some(&last)) = (&s.tag, finite_xy(s).last()) else {
        return Ok(());
    };
    let r = tag_box(s, t, m.px(last));
    let pa = chart.plotting_area().strip_coord_spec();
    let font = ("sans-serif", LABEL_FONT)
        .into_font()
        .color(&color(s.color));
    pa.draw(&Text::new(t.clone(), (r.x0 as i32, r.y0 as i32), font))
        .map_err(e)
}

/// Draw the marks (vertical lines) with their labels in the boxes laid out for them.
fn draw_marks<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    marks: &[(&Mark, Rect)],
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    for (m, _) in marks {
        let style = color(m.color).mix(0.8).stroke_width(1);
        let line = vec![(m.x, y0), (m.x, y1)];
        if m.dashed {
            chart
                .draw_series(DashedLineSeries::new(line, 4, 4, style))
                .map_err(e)?;
        } else {
            chart.draw_series(LineSeries::new(line, style)).map_err(e)?;
        }
    }
    let pa = chart.plotting_area().strip_coord_spec();
    for (m, r) in marks {
        // Rotated 90° clockwise about its anchor, the text's top-left corner is the box's
        // top-right one.
        let font = ("sans-serif", LABEL_FONT)
            .into_font()
            .transform(FontTransform::Rotate90)
            .color(&color(m.color));
        pa.draw(&Text::new(
            m.label.clone(),
            (r.x1 as i32, r.y0 as i32),
            font,
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// The legend in box `r` (px of the plotting area `pa`).
fn draw_legend<DB: DrawingBackend>(
    pa: &DrawingArea<DB, Shift>,
    entries: &[(String, usize, Swatch)],
    r: Rect,
) -> Result<(), String> {
    let (x0, y0) = (r.x0.round() as i32, r.y0.round() as i32);
    let (x1, y1) = (r.x1.round() as i32, r.y1.round() as i32);
    pa.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(e)?;
    pa.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        RGBColor(150, 150, 150),
    ))
    .map_err(e)?;
    for (i, (label, ci, sw)) in entries.iter().enumerate() {
        let c = color(*ci);
        let yc = y0 + (LEGEND_PAD + ROW_H * (i as f64 + 0.5)) as i32;
        let (sx0, sx1) = (x0 + LEGEND_PAD as i32, x0 + (LEGEND_PAD + SWATCH_W) as i32);
        let h = vec![(sx0, yc), (sx1, yc)];
        match *sw {
            Swatch::Line(w, false) => pa.draw(&PathElement::new(h, c.stroke_width(w))),
            Swatch::Line(w, true) => pa.draw(&DashedPathElement::new(h, 6, 4, c.stroke_width(w))),
            Swatch::Marker => pa.draw(&Circle::new(((sx0 + sx1) / 2, yc), 3, c.filled())),
            Swatch::Ring => pa.draw(&Circle::new(((sx0 + sx1) / 2, yc), 6, c.stroke_width(2))),
            Swatch::LineMarker => pa
                .draw(&PathElement::new(h, c.stroke_width(2)))
                .and_then(|_| pa.draw(&Circle::new(((sx0 + sx1) / 2, yc), 3, c.filled()))),
            Swatch::Bar => pa.draw(&Rectangle::new(
                [(sx0 + 4, yc - 5), (sx1 - 4, yc + 5)],
                c.filled(),
            )),
            Swatch::Vertical(dashed) => {
                let xm = (sx0 + sx1) / 2;
                let v = vec![(xm, yc - 7), (xm, yc + 7)];
                if dashed {
                    pa.draw(&DashedPathElement::new(v, 3, 3, c.stroke_width(2)))
                } else {
                    pa.draw(&PathElement::new(v, c.stroke_width(2)))
                }
            }
        }
        .map_err(e)?;
        let font = TextStyle::from(("sans-serif", LEGEND_FONT).into_font())
            .pos(Pos::new(HPos::Left, VPos::Center));
        pa.draw(&Text::new(label.clone(), (sx1 + 6, yc), font))
            .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_font_parses() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT).is_ok());
    }

    fn line(label: &str, color: usize, xy: &[(f64, f64)]) -> Series {
        let pts = xy
            .iter()
            .map(|&(x, y)| Pt::new("r", "runs:x", x, "runs:y", y))
            .collect();
        Series::new(label, color, Style::Line, pts)
    }

    /// A Fig. 12-like panel whose curve is highest from 6000 to 7000 rpm (where plotters'
    /// upper-right legend used to sit): drawn, the legend box covers no point or segment.
    #[test]
    fn drawn_legend_avoids_the_curve() {
        let xy: Vec<(f64, f64)> = (5..=70)
            .map(|i| {
                let x = f64::from(i) * 100.0;
                (
                    x,
                    if x >= 6000.0 {
                        8000.0
                    } else {
                        2000.0 + x / 3.0
                    },
                )
            })
            .collect();
        let fig = Figure {
            name: "t".into(),
            title: "t".into(),
            cols: 1,
            panel_size: (1200, 430),
            panels: vec![Panel {
                series: vec![line("flexible ring (modal)", 3, &xy)],
                y_from_zero: true,
                ..Panel::default()
            }],
        };
        let (svg, lay) = draw_svg(&fig).unwrap();
        assert!(svg.contains("flexible ring (modal)"));
        let r = lay[0].legend.expect("a legend");
        assert!(!obstacles(&fig.panels[0]).hit(&lay[0].mapping(), &r, 0.0));
        let right_top = lay[0].mapping().px((6500.0, 8000.0));
        assert!(r.x1 < right_top.0, "{r:?} is left of the high part");
    }

    /// Grouped bars of one category do not overlap and stay inside the category's slot.
    #[test]
    fn grouped_bars_side_by_side() {
        for n in 1..=4 {
            let spans: Vec<(f64, f64)> = (0..n).map(|k| bar_span(2.0, k, n)).collect();
            assert!(spans.windows(2).all(|w| w[0].1 < w[1].0), "{n}: {spans:?}");
            assert!(spans[0].0 > 1.5 && spans[n - 1].1 < 2.5, "{n}: {spans:?}");
        }
    }

    #[test]
    fn csv_lists_every_point_and_mark() {
        let fig = Figure {
            name: "t".into(),
            title: "t".into(),
            cols: 1,
            panel_size: (400, 300),
            panels: vec![Panel {
                series: vec![Series {
                    label: "a, b".into(),
                    legend: true,
                    tag: None,
                    color: 0,
                    style: Style::Line,
                    points: vec![Pt {
                        run_id: "r".into(),
                        x_src: "runs:operating__sun_speed_rpm".into(),
                        x: 0.1,
                        y_src: "runs:rim_disp_rms_m*1000".into(),
                        y: 1e-7,
                    }],
                }],
                marks: vec![Mark {
                    run_id: String::new(),
                    x: 1045.5,
                    src: "model:x".into(),
                    label: "3ND".into(),
                    class: "paper".into(),
                    color: 1,
                    dashed: true,
                }],
                ..Panel::default()
            }],
        };
        let s = csv(&fig);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(
            lines[1],
            "0,a; b,r,runs:operating__sun_speed_rpm,0.1,runs:rim_disp_rms_m*1000,1e-7"
        );
        assert_eq!(lines[2], "0,mark paper 3ND,,model:x,1045.5,,");
        // Values round-trip exactly.
        assert_eq!("1e-7".parse::<f64>().unwrap(), 1e-7);
    }
}
