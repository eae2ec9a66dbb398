//! The Campbell diagram (docs/REPORT.md, docs/RING.md §2): ring and system mode frequencies against sun speed
//! with the excitation lines l·f_mesh and (l z_r ± m) f_carrier; their crossings with the mode
//! lines are the resonances of `src/post/resonance.rs`.
//!
//! The mode branches are the carrier-frame modes of the simulation's equations at mean mesh
//! stiffness (`post::modes::CarrierCampbell`, docs/RING.md §4): in the carrier frame the
//! planetary set with its ring under the moving contacts is time invariant, so its frequencies
//! depend on speed only through the gyroscopic and rotating-frame terms, and a mesh harmonic
//! l·f_mesh resonates where it crosses a branch (dots). Without that analysis (it failed; the
//! notes say why) the figure falls back to the Ω_c = 0 lines: coupled ring modes and lumped
//! system modes, horizontal. Reference lines either way: the free-ring modes (the paper's
//! convention, f_mesh = f_free) and, ring fixed, f_mesh = z_r f_c with
//! f_c = (n/60) z_s/(z_s + z_r) and the moving-load orders (l z_r ± m) f_c (`post::resonance`).

use crate::post::modes::CarrierCampbell;
use crate::post::resonance_map::dedupe_twins;

use super::fig12::PanelGroup;
use super::plot::{Figure, GREY, Panel, Pt, Series, Style};
use super::predict::{self, Predictions};

/// Mesh harmonics drawn as l·f_mesh lines.
pub const HARMONICS: u32 = 2;

fn hline(
    label: &str,
    tag: String,
    f: f64,
    x1: f64,
    color: usize,
    style: Style,
    src: String,
    legend: bool,
) -> Series {
    Series {
        legend,
        tag: Some(tag),
        ..Series::new(
            label,
            color,
            style,
            vec![
                Pt::new("", "model:axis", 0.0, src.clone(), f),
                Pt::new("", "model:axis", x1, src, f),
            ],
        )
    }
}

/// Points of the line f = k f_c(n) from n = 0 up to `x1` or to where it leaves `y1`.
fn ray(p: &Predictions, k: f64, x1: f64, y1: f64, src: &str) -> Vec<Pt> {
    let slope = p.f_carrier(1.0) * k; // Hz per rpm
    let x_end = if slope * x1 > y1 { y1 / slope } else { x1 };
    vec![
        Pt::new("", "model:axis", 0.0, src.to_string(), 0.0),
        Pt::new("", "model:axis", x_end, src.to_string(), slope * x_end),
    ]
}

/// One panel per group with predictions (planet count and other axes), with the group's
/// carrier-frame Campbell data when it has them (`carriers[i]` for `groups[i]`). `x_end` is the
/// panels' upper sun speed (rpm), the one the carrier data were computed to.
pub fn figure(
    groups: &[PanelGroup],
    carriers: &[Option<CarrierCampbell>],
    x_end: f64,
) -> Option<Figure> {
    let mut panels = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    for (i, g) in groups.iter().enumerate() {
        let Some(p) = &g.predictions else { continue };
        if seen.contains(&g.title) {
            continue;
        }
        seen.push(g.title.clone());
        let c = carriers.get(i).and_then(Option::as_ref);
        panels.push(panel(&g.title, p, c, x_end));
    }
    if panels.is_empty() {
        return None;
    }
    Some(Figure {
        name: "campbell".into(),
        title: "Campbell diagram: mode frequencies and excitation orders against sun speed".into(),
        panels,
        cols: 1,
        panel_size: (1200, 640),
    })
}

/// The Campbell panel of one group up to sun speed `x1` (rpm): carrier-frame branches and their
/// crossings when `carrier` is given, else the Ω_c = 0 lines and the moving-load dots.
fn panel(title: &str, p: &Predictions, carrier: Option<&CarrierCampbell>, x1: f64) -> Panel {
    let f_top = p
        .free_modes
        .iter()
        .chain(&p.coupled_modes)
        .map(|m| m.frequency_hz)
        .fold(0.0, f64::max)
        * 1.15;
    let mut series = mode_lines(p, x1, f_top, carrier.is_none());
    series.extend(excitation_lines(p, x1, f_top));
    match carrier {
        Some(c) => series.extend(carrier_series(c, f_top)),
        None => series.push(moving_load_dots(p, x1)),
    }
    Panel {
        title: format!("{title}: Campbell diagram"),
        x_label: "sun speed n_sun (rpm)".into(),
        y_label: "frequency (Hz)".into(),
        series,
        x_range: Some((0.0, x1 * 1.08)),
        y_range: Some((0.0, f_top)),
        ..Panel::default()
    }
}

/// The moving-load resonances (excitable, l = 1) as dots at their coupled Ω_c = 0 frequency.
fn moving_load_dots(p: &Predictions, x1: f64) -> Series {
    let res: Vec<Pt> = dedupe_twins(&p.moving_load)
        .iter()
        .filter(|r| r.excitable && r.sun_speed_rpm <= x1)
        .map(|r| {
            Pt::new(
                "",
                format!("model:moving-load:{}:l{}:s{}", r.mode, r.harmonic, r.sign),
                r.sun_speed_rpm,
                format!("model:ring-coupled:{}", r.mode),
                r.frequency_hz,
            )
        })
        .collect();
    Series::new("moving-load resonance, excitable", 3, Style::Points, res)
}

/// The carrier-frame branches below `f_top` (the k-th lowest mode at each speed: branches veer,
/// they are not tracked through crossings) and the crossings l·f_mesh = f, l = 1..=[`HARMONICS`].
fn carrier_series(c: &CarrierCampbell, f_top: f64) -> Vec<Series> {
    let branches = c.speeds.iter().map(|s| s.modes.len()).min().unwrap_or(0);
    let mut series = Vec::new();
    for k in 0..branches {
        let pts: Vec<Pt> = c
            .speeds
            .iter()
            .map(|s| {
                Pt::new(
                    "",
                    "model:axis",
                    s.sun_speed_rpm,
                    format!("model:carrier-frame:branch-{}", k + 1),
                    s.modes[k].frequency_hz,
                )
            })
            .collect();
        if pts.iter().all(|q| q.y > f_top) {
            break;
        }
        series.push(Series {
            legend: k == 0,
            ..Series::new(
                "coupled modes, carrier frame (by rank)",
                9,
                Style::Line,
                pts,
            )
        });
    }
    let dots: Vec<Pt> = c
        .crossings(HARMONICS)
        .iter()
        .filter(|x| x.frequency_hz <= f_top)
        .map(|x| {
            Pt::new(
                "",
                format!("model:carrier-frame:l{}:branch-{}", x.harmonic, x.branch),
                x.sun_speed_rpm,
                format!("model:carrier-frame:branch-{}", x.branch),
                x.frequency_hz,
            )
        })
        .collect();
    series.push(Series::new(
        "carrier-frame resonance l·f_mesh = f",
        3,
        Style::Points,
        dots,
    ));
    series
}

/// Horizontal lines: free-ring modes (twins collapsed) and, with `at_rest` (no carrier-frame
/// branches to draw), the coupled ring modes and the system modes below `f_top` at Ω_c = 0.
fn mode_lines(p: &Predictions, x1: f64, f_top: f64, at_rest: bool) -> Vec<Series> {
    let mut series = Vec::new();
    for (i, m) in dedupe_modes(&p.free_modes).iter().enumerate() {
        series.push(hline(
            "ring modes, free ring (paper convention)",
            predict::short_label(&m.label),
            m.frequency_hz,
            x1,
            0,
            Style::Thin,
            format!("model:ring-free:{}", m.label),
            i == 0,
        ));
    }
    if !at_rest {
        return series;
    }
    for (i, m) in dedupe_modes(&p.coupled_modes).iter().enumerate() {
        series.push(Series {
            tag: None,
            ..hline(
                "ring modes, coupled (moving-load convention)",
                String::new(),
                m.frequency_hz,
                x1,
                9,
                Style::Dashed,
                format!("model:ring-coupled:{}", m.label),
                i == 0,
            )
        });
    }
    let mut first = true;
    for (i, s) in p.system_modes.iter().enumerate() {
        if s.frequency_hz < crate::post::resonance::RIGID_BODY_HZ || s.frequency_hz > f_top {
            continue;
        }
        series.push(hline(
            "system modes (lumped, rigid ring)",
            format!("sys-{}", i + 1),
            s.frequency_hz,
            x1,
            GREY,
            Style::Dashed,
            format!(
                "model:system:sys-{}:{}",
                i + 1,
                predict::class_name(s.class)
            ),
            std::mem::replace(&mut first, false),
        ));
    }
    series
}

/// Rays from the origin: l·f_mesh for l = 1..=[`HARMONICS`], and (z_r ± m) f_carrier (l = 1)
/// for the orders of the modal set, red where the selection rule lets them drive m.
fn excitation_lines(p: &Predictions, x1: f64, f_top: f64) -> Vec<Series> {
    let zr = f64::from(p.set.ring_teeth);
    let mut series = Vec::new();
    for l in 1..=HARMONICS {
        let k = f64::from(l) * zr;
        series.push(Series {
            legend: l == 1,
            tag: Some(format!("{l}·f_mesh")),
            ..Series::new(
                "l·f_mesh",
                5,
                Style::Line,
                ray(p, k, x1, f_top, &format!("model:excitation:{l}f_mesh")),
            )
        });
    }
    let mut orders: Vec<u32> = p
        .free_modes
        .iter()
        .map(|m| m.order)
        .filter(|&m| m > 0)
        .collect();
    orders.sort_unstable();
    orders.dedup();
    let (mut first_ok, mut first_no) = (true, true);
    for &m in &orders {
        for s in [1, -1] {
            let ok = p.set.ring_selection(m, 1, s).0;
            let k = zr + f64::from(s) * f64::from(m);
            let first = if ok { &mut first_ok } else { &mut first_no };
            let src = format!(
                "model:excitation:(z_r{}{m})f_carrier",
                if s > 0 { "+" } else { "-" }
            );
            series.push(Series {
                legend: std::mem::replace(first, false),
                ..Series::new(
                    if ok {
                        "(z_r ± m) f_carrier, excitable"
                    } else {
                        "(z_r ± m) f_carrier, not excitable"
                    },
                    if ok { 3 } else { GREY },
                    Style::Thin,
                    ray(p, k, x1, f_top, &src),
                )
            });
        }
    }
    series
}

/// One mode per (type, order): the lower twin.
fn dedupe_modes(modes: &[crate::model::ring::RingMode]) -> Vec<crate::model::ring::RingMode> {
    let mut out: Vec<crate::model::ring::RingMode> = Vec::new();
    for m in modes {
        if !out.iter().any(|o| o.kind == m.kind && o.order == m.order) {
            out.push(m.clone());
        }
    }
    out
}
