//! Figures of one chosen run: the rim radial displacement time history with its envelope and its
//! spectrum with f_mesh ± m f_carrier marked (the paper's Figs. 8–10), and the dynamic mesh
//! force of every branch over one carrier revolution (Figs. 4–5).
//!
//! Owns: [`choose_run`], [`RunSignals`] (the run's time series from `timeseries/` or from a
//! re-simulation of the run from the frozen sweep, and its spectra), [`figures`].

use crate::post::record::OutputOptions;
use crate::sweep::plan::Plan;
use crate::sweep::tables::TableKind;

use super::ReportError;
use super::data::{ChannelRow, Dataset, RunRow};
use super::plot::{Figure, GREY, Mark, Panel, Pt, Series, Style};
use super::predict::Predictions;

/// Pick the run: `wanted` (a run id or a unique prefix of one), else the flexible-ring ok run
/// with the largest `rim_fluct_p2p_m`, else the ok run with the largest `rms_rel_acc_ring_mean_m_s2`.
pub fn choose_run<'a>(
    ds: &'a Dataset,
    wanted: Option<&str>,
) -> Result<Option<&'a RunRow>, ReportError> {
    if let Some(w) = wanted {
        let hits: Vec<&RunRow> = ds.runs.iter().filter(|r| r.run_id.starts_with(w)).collect();
        return match hits.as_slice() {
            [one] => Ok(Some(one)),
            [] => Err(ReportError::BadRun(format!(
                "--run {w}: no run of {} has this id (or id prefix)",
                ds.root.display()
            ))),
            many => Err(ReportError::BadRun(format!(
                "--run {w}: the prefix matches {} runs of {}; give more characters",
                many.len(),
                ds.root.display()
            ))),
        };
    }
    let best = |col: &str, flex: bool| {
        ds.runs
            .iter()
            .filter(|r| r.ok && (!flex || ds.ring_model(r) == "modal"))
            .filter_map(|r| r.f64(col).filter(|v| v.is_finite()).map(|v| (r, v)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|x| x.0)
    };
    Ok(best("rim_fluct_p2p_m", true).or_else(|| best("rms_rel_acc_ring_mean_m_s2", false)))
}

/// The chosen run's signals.
#[derive(Debug, Clone)]
pub struct RunSignals {
    /// Time series rows.
    pub series: Vec<ChannelRow>,
    /// Source prefix of the series for the CSV: `timeseries` or `resim`.
    pub series_src: &'static str,
    /// Spectra rows (from the dataset).
    pub spectra: Vec<ChannelRow>,
    /// How the series were obtained, for the page.
    pub note: String,
}

/// Time series of `run` from `timeseries/`, else by re-simulating it: the plan resolves the
/// run's grid index into its system, whose run id must equal the dataset's.
pub fn signals(ds: &Dataset, run: &RunRow, plan: Option<&Plan>) -> Result<RunSignals, String> {
    let spectra = ds
        .channels(TableKind::Spectra, run)
        .map_err(|e| e.to_string())?;
    let stored = ds
        .channels(TableKind::Timeseries, run)
        .map_err(|e| e.to_string())?;
    if !stored.is_empty() {
        return Ok(RunSignals {
            series: stored,
            series_src: "timeseries",
            spectra,
            note: "time series read from the dataset's timeseries/ table".into(),
        });
    }
    let plan = plan.ok_or(
        "the dataset has no time series for this run and the frozen sweep could not be re-planned",
    )?;
    let g = u64::try_from(run.grid_index).map_err(|_| "negative grid index")?;
    if g >= plan.total() {
        return Err(format!("grid index {g} is outside the re-planned sweep"));
    }
    let resolved = plan.resolve(g);
    if resolved.run_id != run.run_id {
        return Err(format!(
            "grid index {g} re-plans to run id {} but the dataset holds {}",
            resolved.run_id, run.run_id
        ));
    }
    let sys = resolved.system?;
    let t0 = std::time::Instant::now();
    let out = crate::post::run::simulate(
        &sys,
        &OutputOptions {
            timeseries: true,
            timeseries_decimation: 1,
        },
        &crate::solve::run::Caches::new(),
    )
    .map_err(|e| format!("re-simulation failed: {e}"))?;
    let conv = |c: crate::post::record::Channel| ChannelRow {
        channel: c.name,
        planet: c.planet,
        unit: c.unit.to_string(),
        x: c.x,
        x_orders: c.x_orders,
        values: c.values,
    };
    let spectra = if spectra.is_empty() {
        out.spectra.into_iter().map(conv).collect()
    } else {
        spectra
    };
    Ok(RunSignals {
        series: out.timeseries.into_iter().map(conv).collect(),
        series_src: "resim",
        spectra,
        note: format!(
            "the dataset has no time series for this run: re-simulated it from the frozen sweep \
             (grid index {g}, run id checked equal) in {:.1} s",
            t0.elapsed().as_secs_f64()
        ),
    })
}

/// Indices kept when drawing `n` samples with at most `max` points: the minimum and maximum of
/// each bucket, in time order (min–max decimation keeps the envelope a plot shows).
pub fn minmax_indices(values: &[f64], max: usize) -> Vec<usize> {
    let n = values.len();
    if n <= max {
        return (0..n).collect();
    }
    let bucket = (2 * n).div_ceil(max.max(2));
    let mut out = Vec::with_capacity(max + 2);
    let mut a = 0;
    while a < n {
        let b = (a + bucket).min(n);
        let (mut lo, mut hi) = (a, a);
        for i in a..b {
            if values[i] < values[lo] {
                lo = i;
            }
            if values[i] > values[hi] {
                hi = i;
            }
        }
        let (p, q) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(p);
        if q != p {
            out.push(q);
        }
        a = b;
    }
    out
}

/// Upper and lower envelope: the sample of largest and of smallest value in each mesh cycle
/// (windows of 1/f_mesh from the first sample; a partial last window is dropped).
pub fn envelope(t: &[f64], v: &[f64], f_mesh: f64) -> (Vec<usize>, Vec<usize>) {
    let (mut up, mut down) = (Vec::new(), Vec::new());
    if t.len() < 2 || f_mesh.is_nan() || f_mesh <= 0.0 {
        return (up, down);
    }
    let period = 1.0 / f_mesh;
    let dt = t[1] - t[0];
    // Sample i belongs to cycle ⌊(t_i − t_0)/T⌋; cycles not fully covered are dropped.
    let full = ((t[t.len() - 1] - t[0] + dt) / period + 1e-9).floor() as i64;
    let cycle = |i: usize| ((t[i] - t[0]) / period + 1e-9).floor() as i64;
    let mut start = 0;
    while start < t.len() {
        let k = cycle(start);
        let mut end = start;
        while end < t.len() && cycle(end) == k {
            end += 1;
        }
        if k < full {
            let w = start..end;
            up.push(
                w.clone()
                    .max_by(|&a, &b| v[a].total_cmp(&v[b]))
                    .expect("non-empty"),
            );
            down.push(w.min_by(|&a, &b| v[a].total_cmp(&v[b])).expect("non-empty"));
        }
        start = end;
    }
    (up, down)
}

fn find<'a>(rows: &'a [ChannelRow], name: &str, planet: i64) -> Option<&'a ChannelRow> {
    rows.iter()
        .find(|c| c.channel == name && c.planet == planet)
}

/// Micrometres per metre: the rim displacement is drawn in µm.
const UM: f64 = 1e6;

fn series_pts(run_id: &str, src: &str, c: &ChannelRow, idx: &[usize], scale: f64) -> Vec<Pt> {
    let (xl, yl) = if src == "spectra" {
        ("frequency_hz", "amplitude")
    } else {
        ("time_s", "value")
    };
    let ys = if scale == 1.0 {
        String::new()
    } else {
        format!("*{scale:?}")
    };
    idx.iter()
        .map(|&i| {
            Pt::new(
                run_id,
                format!("{src}:{}:{}:{xl}[{i}]", c.channel, c.planet),
                c.x[i],
                format!("{src}:{}:{}:{yl}[{i}]{ys}", c.channel, c.planet),
                c.values[i] * scale,
            )
        })
        .collect()
}

/// What the figures of one run share: its id, the heading of its panels and its frequencies.
struct RunHead<'a> {
    id: &'a String,
    head: String,
    f_mesh: f64,
    f_c: f64,
    planets: i64,
}

/// The run's figures and notes on what could not be drawn.
pub fn figures(
    run: &RunRow,
    sig: &RunSignals,
    pred: Option<&Predictions>,
    notes: &mut Vec<String>,
) -> Vec<Figure> {
    let id = &run.run_id;
    let short = &id[..id.len().min(12)];
    let speed = run.f64("operating__sun_speed_rpm").unwrap_or(f64::NAN);
    let n = run.f64("planets__count").unwrap_or(f64::NAN) as i64;
    let h = RunHead {
        id,
        head: format!("run {short} (N = {n}, {speed} rpm)"),
        f_mesh: run.f64("f_mesh_hz").unwrap_or(f64::NAN),
        f_c: run.f64("f_carrier_hz").unwrap_or(f64::NAN),
        planets: n,
    };
    let mut figs = Vec::new();
    match (
        find(&sig.series, "rim_disp", -1),
        find(&sig.spectra, "rim_disp", -1),
    ) {
        (Some(ts), Some(sp)) => figs.push(rim_figure(&h, sig.series_src, ts, sp, pred)),
        _ => notes.push(format!(
            "{}: no rim displacement (a rigid-ring run has none; choose a flexible run with --run)",
            h.head
        )),
    }
    let panels = mesh_force_panels(&h, sig);
    if panels.is_empty() {
        notes.push(format!("{}: no mesh-force time series", h.head));
    } else {
        figs.push(Figure {
            name: "run-mesh-forces".into(),
            title: format!(
                "{}: dynamic mesh force of every branch, one carrier revolution and a zoom (cf. paper Figs. 4–5)",
                h.head
            ),
            panels,
            cols: 2,
            panel_size: (700, 260),
        });
    }
    figs
}

/// Ring orders m marked around f_mesh: those the selection rule lets l = 1 drive among the
/// modal set's orders (docs/RING.md §2); without the model, m = N.
fn marked_orders(pred: Option<&Predictions>, planets: i64) -> Vec<u32> {
    match pred {
        Some(p) => {
            let mut ms: Vec<u32> = p.free_modes.iter().map(|m| m.order).collect();
            ms.sort_unstable();
            ms.dedup();
            ms.into_iter()
                .filter(|&m| m >= 1)
                .filter(|&m| p.set.ring_selection(m, 1, 1).0 || p.set.ring_selection(m, 1, -1).0)
                .collect()
        }
        None => vec![u32::try_from(planets).unwrap_or(0)],
    }
}

/// Marks at f_mesh (first) and f_mesh ± m f_carrier for each of `orders`.
fn spectrum_marks(h: &RunHead<'_>, orders: &[u32]) -> Vec<Mark> {
    let mut mk = vec![Mark {
        run_id: h.id.clone(),
        x: h.f_mesh,
        src: "runs:f_mesh_hz".into(),
        label: "f_mesh_hz".into(),
        class: "f_mesh_hz".into(),
        color: 0,
        dashed: true,
    }];
    for &m in orders {
        for s in [1.0, -1.0] {
            mk.push(Mark {
                run_id: h.id.clone(),
                x: h.f_mesh + s * f64::from(m) * h.f_c,
                src: format!(
                    "model:f_mesh{}{m}f_carrier",
                    if s > 0.0 { "+" } else { "-" }
                ),
                label: format!("{}{m}f_c", if s > 0.0 { "+" } else { "−" }),
                class: "f_mesh ± m f_carrier (orders the selection rule excites)".into(),
                color: 3,
                dashed: false,
            });
        }
    }
    mk
}

/// Rim displacement: time history with its envelope, full spectrum, and the spectrum around
/// f_mesh with f_mesh ± m f_carrier marked.
fn rim_figure(
    h: &RunHead<'_>,
    src: &str,
    ts: &ChannelRow,
    sp: &ChannelRow,
    pred: Option<&Predictions>,
) -> Figure {
    let (id, f_mesh, f_c) = (h.id, h.f_mesh, h.f_c);
    let hist = rim_history_panel(h, src, ts);
    let orders = marked_orders(pred, h.planets);
    let max_m = orders.iter().copied().max().unwrap_or(0);
    let mk = spectrum_marks(h, &orders);
    let all: Vec<usize> = (0..sp.values.len()).collect();
    let span = (f64::from(max_m) + 3.0) * f_c;
    let near: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&i| (sp.x[i] - f_mesh).abs() <= span)
        .collect();
    let full = Panel {
        title: format!("{}: spectrum of the rim displacement", h.head),
        x_label: "frequency f (Hz)".into(),
        y_label: "amplitude (µm)".into(),
        series: vec![Series::new(
            "one-sided amplitude spectrum",
            0,
            Style::Thin,
            series_pts(id, "spectra", sp, &all, UM),
        )],
        marks: vec![mk[0].clone()],
        y_from_zero: true,
        ..Panel::default()
    };
    let zoom = Panel {
        title: format!("around f_mesh = {f_mesh:.1} Hz (f_carrier = {f_c:.3} Hz)"),
        x_label: "frequency f (Hz)".into(),
        y_label: "amplitude (µm)".into(),
        series: vec![Series::new(
            "one-sided amplitude spectrum",
            0,
            Style::LinePoints,
            series_pts(id, "spectra", sp, &near, UM),
        )],
        marks: mk
            .into_iter()
            .filter(|m| (m.x - f_mesh).abs() <= span)
            .collect(),
        x_range: Some((f_mesh - span, f_mesh + span)),
        y_from_zero: true,
        ..Panel::default()
    };
    Figure {
        name: "run-rim".into(),
        title: "Rim radial displacement: time history and spectrum (cf. paper Figs. 8–10)".into(),
        panels: vec![hist, full, zoom],
        cols: 1,
        panel_size: (1200, 400),
    }
}

/// The rim radial displacement (µm) at the probe over time, with its envelope (largest and
/// smallest sample of each mesh cycle).
fn rim_history_panel(h: &RunHead<'_>, src: &str, ts: &ChannelRow) -> Panel {
    let (id, f_mesh) = (h.id, h.f_mesh);
    let idx = minmax_indices(&ts.values, 8000);
    let (up, down) = envelope(&ts.x, &ts.values, f_mesh);
    Panel {
        title: format!("{}: rim radial displacement at the probe", h.head),
        x_label: "time t (s)".into(),
        y_label: "rim radial displacement (µm)".into(),
        series: vec![
            Series::new(
                "rim displacement",
                0,
                Style::Thin,
                series_pts(id, src, ts, &idx, UM),
            ),
            Series::new(
                "envelope (max / min per mesh cycle)",
                3,
                Style::Line,
                series_pts(id, src, ts, &up, UM),
            ),
            Series {
                legend: false,
                ..Series::new(
                    "envelope min",
                    3,
                    Style::Line,
                    series_pts(id, src, ts, &down, UM),
                )
            },
        ],
        ..Panel::default()
    }
}

/// The series of a carrier-revolution panel: the samples and their envelope (largest and
/// smallest sample of each mesh cycle), which shows the modulation that the dense band hides.
fn rev_series(planet: i64, color: usize, all: &[Pt], up: &[Pt], down: &[Pt]) -> Vec<Series> {
    // No legend: the panel's title names the planet, the section's text the envelope (a
    // legend box would have no free corner over the dense band).
    let quiet = |label: String, color: usize, style: Style, pts: &[Pt]| Series {
        legend: false,
        ..Series::new(label, color, style, pts.to_vec())
    };
    vec![
        // Thin: a thick polyline through a dense zig-zag draws miter spikes.
        quiet(format!("planet {planet}"), color, Style::Thin, all),
        quiet("envelope max".into(), GREY, Style::Line, up),
        quiet("envelope min".into(), GREY, Style::Line, down),
    ]
}

/// Mesh cycles shown in the zoom beside each carrier-revolution view.
pub const ZOOM_MESH_CYCLES: f64 = 3.0;

/// Mesh forces: per mesh and planet a row of two panels, the first carrier revolution of the
/// steady window (min–max decimated) and a zoom of its first [`ZOOM_MESH_CYCLES`] mesh cycles
/// with every sample marked. One planet per panel, so no planet's curve covers another's; the
/// panels of one mesh share their y range, so the planets compare at a glance.
fn mesh_force_panels(h: &RunHead<'_>, sig: &RunSignals) -> Vec<Panel> {
    let mut panels = Vec::new();
    for (ch, what) in [("force_sun", "sun–planet"), ("force_ring", "ring–planet")] {
        let mut rows: Vec<&ChannelRow> = sig.series.iter().filter(|c| c.channel == ch).collect();
        rows.sort_by_key(|c| c.planet);
        let mut mesh_panels = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in rows {
            let Some(&t0) = c.x.first() else { continue };
            let window = |span: f64| -> Vec<usize> {
                (0..c.x.len()).filter(|&i| c.x[i] - t0 <= span).collect()
            };
            let rev = window(1.0 / h.f_c);
            let vals: Vec<f64> = rev.iter().map(|&i| c.values[i]).collect();
            for v in &vals {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
            let keep: Vec<usize> = minmax_indices(&vals, 4000)
                .into_iter()
                .map(|k| rev[k])
                .collect();
            let zoom = window(ZOOM_MESH_CYCLES / h.f_mesh);
            let rev_t: Vec<f64> = rev.iter().map(|&i| c.x[i]).collect();
            let (up, down) = envelope(&rev_t, &vals, h.f_mesh);
            let (up, down): (Vec<usize>, Vec<usize>) = (
                up.iter().map(|&k| rev[k]).collect(),
                down.iter().map(|&k| rev[k]).collect(),
            );
            let planet = c.planet + 1;
            let color = c.planet as usize;
            let pts = |idx: &[usize]| series_pts(h.id, sig.series_src, c, idx, 1.0);
            mesh_panels.push(Panel {
                title: format!(
                    "planet {planet}, {what} mesh: one carrier revolution ({:.4} s)",
                    1.0 / h.f_c
                ),
                x_label: "time t (s)".into(),
                y_label: format!("dynamic {what} force (N)"),
                series: rev_series(planet, color, &pts(&keep), &pts(&up), &pts(&down)),
                ..Panel::default()
            });
            mesh_panels.push(Panel {
                title: format!(
                    "planet {planet}, {what} mesh: first {ZOOM_MESH_CYCLES} mesh cycles"
                ),
                x_label: "time t (s)".into(),
                y_label: format!("dynamic {what} force (N)"),
                series: vec![Series {
                    legend: false,
                    ..Series::new(
                        format!("planet {planet}, zoom"),
                        color,
                        Style::LinePoints,
                        pts(&zoom),
                    )
                }],
                ..Panel::default()
            });
        }
        let pad = 0.04 * (hi - lo).max(f64::MIN_POSITIVE);
        for p in &mut mesh_panels {
            p.y_range = Some((lo - pad, hi + pad));
        }
        panels.extend(mesh_panels);
    }
    panels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minmax_keeps_extremes() {
        let v: Vec<f64> = (0..1000).map(|i| ((i as f64) * 0.1).sin()).collect();
        let idx = minmax_indices(&v, 100);
        assert!(idx.len() <= 102 && idx.len() >= 50);
        assert!(idx.windows(2).all(|w| w[0] < w[1]));
        let max = v.iter().copied().fold(f64::MIN, f64::max);
        assert!(idx.iter().any(|&i| v[i] == max));
        assert_eq!(minmax_indices(&v[..10], 100), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn envelope_per_mesh_cycle() {
        // 10 samples per cycle, 5 cycles of a ramp-modulated sine.
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&x| (1.0 + x) * (2.0 * std::f64::consts::PI * x).sin())
            .collect();
        let (up, down) = envelope(&t, &v, 1.0);
        assert_eq!(up.len(), 5);
        assert_eq!(down.len(), 5);
        for k in 0..5 {
            assert!(up[k] / 10 == k && down[k] / 10 == k);
            assert!(v[up[k]] > 0.0 && v[down[k]] < 0.0);
        }
    }
}
