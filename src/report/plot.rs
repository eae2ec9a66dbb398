//! Figures as data, drawn with plotters to SVG and PNG, and the CSV of exactly the points drawn.
//!
//! Owns: [`Figure`] / [`Panel`] / [`Series`] / [`Mark`], [`write_figure`]. Text uses the
//! DejaVu Sans font embedded in the binary (`src/report/font/`, licence beside it) through
//! plotters' `ab_glyph` backend, so no system font and no network resource is needed; SVG text
//! names the generic family `sans-serif`.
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
use plotters::prelude::*;
use plotters::style::FontTransform;

use super::ReportError;

/// The embedded font (DejaVu Sans, Bitstream Vera licence: `src/report/font/DejaVu-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");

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
    /// Line with circles.
    LinePoints,
    /// Staircase (empirical distribution).
    Step,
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

/// Write `DIR/NAME.svg`, `DIR/NAME.png` and `DIR/NAME.csv`.
pub fn write_figure(dir: &Path, fig: &Figure) -> Result<(), ReportError> {
    register_font();
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1) as u32;
    let size = (
        fig.panel_size.0 * fig.cols.max(1) as u32,
        fig.panel_size.1 * rows + 40,
    );
    let svg = dir.join(format!("{}.svg", fig.name));
    let png = dir.join(format!("{}.png", fig.name));
    let plot_err = |p: &Path, msg: String| ReportError::Plot {
        path: p.display().to_string(),
        msg,
    };
    draw(SVGBackend::new(&svg, size).into_drawing_area(), fig).map_err(|m| plot_err(&svg, m))?;
    draw(BitMapBackend::new(&png, size).into_drawing_area(), fig).map_err(|m| plot_err(&png, m))?;
    let c = dir.join(format!("{}.csv", fig.name));
    std::fs::write(&c, csv(fig)).map_err(|e| ReportError::Write {
        path: c.display().to_string(),
        msg: e.to_string(),
    })
}

fn e<E: std::fmt::Debug>(x: E) -> String {
    format!("{x:?}")
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(e)?;
    let body = root.titled(&fig.title, ("sans-serif", 22)).map_err(e)?;
    let rows = fig.panels.len().div_ceil(fig.cols.max(1)).max(1);
    let areas = body.split_evenly((rows, fig.cols.max(1)));
    for (p, area) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(area, p, fig.panel_size)?;
    }
    root.present().map_err(e)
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

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    size: (u32, u32),
) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = ranges(p);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    draw_mesh(&mut chart, p)?;
    let mut any_label = false;
    for s in &p.series {
        any_label |= draw_series(&mut chart, s)?;
    }
    any_label |= draw_marks(&mut chart, p, size, ((x0, x1), (y0, y1)))?;
    if any_label {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    Ok(())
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
            .x_label_formatter(&cat_fmt);
    }
    mesh.draw().map_err(e)
}

/// Draw one series (and its end tag); whether it has a legend entry.
fn draw_series<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, s: &Series) -> Result<bool, String> {
    let c = color(s.color);
    let xy: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter(|q| q.x.is_finite() && q.y.is_finite())
        .map(|q| (q.x, q.y))
        .collect();
    let legend_style = match s.style {
        Style::Thin | Style::Dashed => c.stroke_width(1),
        _ => c.stroke_width(2),
    };
    let anno = match s.style {
        Style::Line => chart
            .draw_series(LineSeries::new(xy.clone(), c.stroke_width(2)))
            .map_err(e)?,
        Style::Thin => chart
            .draw_series(LineSeries::new(xy.clone(), c.stroke_width(1)))
            .map_err(e)?,
        Style::Dashed => chart
            .draw_series(DashedLineSeries::new(xy.clone(), 6, 4, c.stroke_width(1)))
            .map_err(e)?,
        Style::Points => chart
            .draw_series(xy.iter().map(|&q| Circle::new(q, 3, c.filled())))
            .map_err(e)?,
        Style::LinePoints => {
            chart
                .draw_series(LineSeries::new(xy.clone(), c.stroke_width(1)))
                .map_err(e)?;
            chart
                .draw_series(xy.iter().map(|&q| Circle::new(q, 3, c.filled())))
                .map_err(e)?
        }
        Style::Step => {
            let mut st = Vec::with_capacity(2 * xy.len());
            let mut prev = 0.0;
            for &(x, y) in &xy {
                st.push((x, prev));
                st.push((x, y));
                prev = y;
            }
            chart
                .draw_series(LineSeries::new(st, c.stroke_width(2)))
                .map_err(e)?
        }
    };
    let labelled = s.legend && !s.label.is_empty();
    if labelled {
        anno.label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], legend_style));
    }
    if let (Some(t), Some(&last)) = (&s.tag, xy.last()) {
        chart
            .draw_series(std::iter::once(Text::new(
                t.clone(),
                last,
                ("sans-serif", 11).into_font().color(&c),
            )))
            .map_err(e)?;
    }
    Ok(labelled)
}

/// Draw the marks within the x range; whether any has a legend entry.
fn draw_marks<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: &Panel,
    size: (u32, u32),
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> Result<bool, String> {
    // Marks: vertical lines, labels rotated along them, staggered so that close labels do not
    // overlap (levels of 60 px below the top; a label needs 15 px of width).
    let plot_w = f64::from(size.0.saturating_sub(100)).max(100.0);
    let plot_h = f64::from(size.1.saturating_sub(90)).max(100.0);
    let mut marks: Vec<&Mark> = p.marks.iter().filter(|m| m.x >= x0 && m.x <= x1).collect();
    marks.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut any_label = false;
    let mut level_last: Vec<f64> = Vec::new();
    let mut seen_class: Vec<&str> = Vec::new();
    for m in marks {
        let c = color(m.color);
        let style = c.mix(0.8).stroke_width(1);
        let line = vec![(m.x, y0), (m.x, y1)];
        let anno = if m.dashed {
            chart
                .draw_series(DashedLineSeries::new(line, 4, 4, style))
                .map_err(e)?
        } else {
            chart.draw_series(LineSeries::new(line, style)).map_err(e)?
        };
        if !seen_class.contains(&m.class.as_str()) {
            seen_class.push(&m.class);
            any_label = true;
            anno.label(m.class.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y - 6), (x, y + 6)], c.stroke_width(2))
            });
        }
        let px = (m.x - x0) / (x1 - x0) * plot_w;
        let level = match level_last.iter().position(|&l| px - l >= 15.0) {
            Some(i) => i,
            None => {
                level_last.push(f64::NEG_INFINITY);
                level_last.len() - 1
            }
        };
        level_last[level] = px;
        let y_at = y1 - (y1 - y0) * (4.0 + 62.0 * (level % 4) as f64) / plot_h;
        let font = ("sans-serif", 11)
            .into_font()
            .transform(FontTransform::Rotate90)
            .color(&c);
        chart
            .draw_series(std::iter::once(Text::new(
                m.label.clone(),
                (m.x, y_at),
                font,
            )))
            .map_err(e)?;
    }
    Ok(any_label)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_font_parses() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT).is_ok());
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
