//! `gearsweep report`: figures (SVG, PNG and the CSV of the points drawn) and an `index.html`
//! drawn from a dataset (docs/REPORT.md).
//!
//! Owns: [`generate`] and [`ReportError`]; the figures live in [`fig12`] (Fig. 12, Table 5),
//! [`runfig`] (one run: Figs. 4–5, 8–10), [`campbell`], and here (tolerance distributions);
//! [`peaks`] is the reusable peak finder and resonance classification; [`predict`] re-plans the
//! frozen sweep and computes the model's predictions; [`data`] reads the Parquet tables;
//! [`plot`] draws; [`validation`] computes every verification check of docs/VALIDATION.md.
//!
//! Layer: uses `model`, `solve`, `post` and `sweep` (the store's scan and part reader, the plan
//! to re-simulate a run); nothing below uses it.

pub mod bifurcation;
pub mod campbell;
pub mod data;
pub mod fig12;
pub mod layout;
pub mod peaks;
pub mod plot;
pub mod predict;
pub mod render;
pub mod ring_design;
pub mod runfig;
pub mod validation;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use data::Dataset;
use plot::{Figure, Panel, Pt, Series, Style};

/// Errors of the report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The folder is not a gearsweep dataset (bad input).
    #[error("{path} is not a gearsweep dataset: {why}")]
    NotADataset {
        /// Folder.
        path: String,
        /// Why.
        why: String,
    },
    /// `--run` names no run, or several (bad input).
    #[error("{0}")]
    BadRun(String),
    /// A Parquet part could not be read.
    #[error("{path}: {msg}")]
    Read {
        /// File.
        path: String,
        /// Message.
        msg: String,
    },
    /// Drawing a figure failed.
    #[error("{path}: drawing failed: {msg}")]
    Plot {
        /// File.
        path: String,
        /// Message.
        msg: String,
    },
    /// Writing an output file failed.
    #[error("{path}: {msg}")]
    Write {
        /// File.
        path: String,
        /// Message.
        msg: String,
    },
}

impl ReportError {
    /// Whether the error is the user's input (exit status 2) rather than the engine's (1).
    pub fn is_input(&self) -> bool {
        matches!(self, Self::NotADataset { .. } | Self::BadRun(_))
    }
}

/// Options of [`generate`].
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Output folder (default `DIR/report`).
    pub out: Option<PathBuf>,
    /// Run for the single-run figures (id or unique prefix).
    pub run: Option<String>,
    /// Folder the frozen sweep's `system` path is relative to (default: the folder of the sweep
    /// file the dataset was created from, as its frozen copy records).
    pub sweep_dir: Option<PathBuf>,
}

/// What [`generate`] wrote.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Output folder.
    pub out: PathBuf,
    /// Figure names written (each as .svg, .png, .csv).
    pub figures: Vec<String>,
    /// Notes (figures skipped and why, how the run's series were obtained).
    pub notes: Vec<String>,
    /// The run of the single-run figures.
    pub run_id: Option<String>,
}

/// One section of the page.
struct Section {
    title: String,
    text: String,
    figures: Vec<String>,
    html: String,
    notes: Vec<String>,
}

impl Section {
    fn new(title: &str, text: &str) -> Self {
        Self {
            title: title.into(),
            text: text.into(),
            figures: Vec::new(),
            html: String::new(),
            notes: Vec::new(),
        }
    }
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Section {
    /// Add `figs` to the section (by name) and to the figures to write.
    fn emit(&mut self, figs: Vec<Figure>, figures: &mut Vec<Figure>) {
        for f in figs {
            self.figures.push(f.name.clone());
            figures.push(f);
        }
    }
}

/// Write the report of the dataset in `dir`.
pub fn generate(dir: &Path, opts: &Options) -> Result<Summary, ReportError> {
    let ds = Dataset::open(dir)?;
    let chosen = runfig::choose_run(&ds, opts.run.as_deref())?;
    let out = opts.out.clone().unwrap_or_else(|| dir.join("report"));
    std::fs::create_dir_all(&out).map_err(|e| ReportError::Write {
        path: out.display().to_string(),
        msg: e.to_string(),
    })?;
    let mut all_notes = Vec::new();
    let plan = match predict::locate_plan(&ds, opts.sweep_dir.as_deref()) {
        Ok(p) => Some(p),
        Err(e) => {
            all_notes.push(format!(
                "no model predictions (resonance marks, Campbell diagram, re-simulation): {e}"
            ));
            None
        }
    };
    let mut figures: Vec<Figure> = Vec::new();
    let mut grp_notes = Vec::new();
    let groups = fig12::panels(&ds, plan.as_ref(), &mut grp_notes);
    let mut sections = vec![
        fig12_section(&groups, grp_notes, &mut figures),
        bifurcation_section(&groups, &mut figures),
        table5_section(&groups, &mut figures),
    ];
    let (sr, run_id) = run_section(&ds, chosen, &groups, plan.as_ref(), &mut figures);
    sections.push(sr);
    sections.push(campbell_section(&ds, &groups, plan.as_ref(), &mut figures));
    sections.push(tolerance_section(&ds, &mut figures));
    sections.push(ring_design::section(&groups, &mut figures));

    let mut written = Vec::new();
    for f in &figures {
        plot::write_figure(&out, f)?;
        written.push(f.name.clone());
    }
    let page = index_html(&ds, &sections, &all_notes);
    let ip = out.join("index.html");
    std::fs::write(&ip, page).map_err(|e| ReportError::Write {
        path: ip.display().to_string(),
        msg: e.to_string(),
    })?;
    for s in &sections {
        all_notes.extend(s.notes.iter().map(|n| format!("{}: {n}", s.title)));
    }
    Ok(Summary {
        out,
        figures: written,
        notes: all_notes,
        run_id,
    })
}

/// (a) Fig. 12: the speed curves per panel group and the verdict tables.
fn fig12_section(
    groups: &[fig12::PanelGroup],
    notes: Vec<String>,
    figures: &mut Vec<Figure>,
) -> Section {
    let mut s12 = Section::new(
        "RMS relative acceleration versus sun speed (paper Fig. 12)",
        "RMS of the relative vibration acceleration along the line of action (mean over the \
         planets, columns rms_rel_acc_sun_mean_m_s2 and rms_rel_acc_ring_mean_m_s2), rigid and flexible \
         ring, one panel per planet count; a marker at every sample when the speed grid is \
         coarse. Vertical lines: of each curve's modal-force resonance map (l·f_mesh = f_mode, \
         l = 1, the modes of the simulation's own equations at mean mesh stiffness; `gearsweep \
         resonances --convention modal-force`), the resonances with the largest predicted \
         responses, at most six per curve and each at least 2 % of the map's largest (flexible ring red, rigid ring blue dashed; \
         label #mode). A peak within 3 % of a marked resonance is labelled F1, F2, … on the \
         flexible-ring curve and f1, f2, … on the rigid-ring one, ascending in speed, as in the \
         paper. Every other resonance in the speed range is in the first table below, the \
         paper and moving-load conventions in the second (docs/RING.md §2).",
    );
    s12.notes = notes;
    let f12 = fig12::figures(groups);
    if f12.is_empty() {
        s12.notes.push(
            "skipped: no planet count has ok runs at three or more sun speeds (a speed sweep is \
             needed; e.g. sweeps/quick.toml, sweeps/paper-fig12.toml)"
                .into(),
        );
    } else if !groups.iter().any(|g| g.by_ring.contains_key("modal")) {
        s12.notes
            .push("the dataset has no flexible-ring runs: rigid curves only".into());
    }
    s12.emit(f12, figures);
    let curves = fig12::speed_curves(groups);
    s12.html = forced_tables(groups);
    s12.html.push_str(&verdict_tables(&curves));
    s12
}

/// Poincaré samples of the mesh force against speed along one continuation line.
fn bifurcation_section(groups: &[fig12::PanelGroup], figures: &mut Vec<Figure>) -> Section {
    let mut s = Section::new(
        "Poincaré samples of the mesh force against sun speed (one continuation line)",
        "Planet 1's mesh force once per mesh cycle over the last 32 mesh cycles of each run's          steady window (runs columns poincare_force_sun_n, poincare_force_ring_n) against sun          speed, the up-branch (speed rising) and the down-branch (speed falling) of one line          of the sweep in a colour each: one point per speed is a mesh-periodic response, k          points a period-k one, a vertical spread a quasi-periodic or chaotic one; where the          branches differ, two steady states coexist (docs/REPORT.md).",
    );
    match bifurcation::choose_line(groups) {
        Ok(line) => s.emit(bifurcation::figure(&line).into_iter().collect(), figures),
        Err(why) => s.notes.push(format!("skipped: {why}")),
    }
    s
}

/// (b) Table 5 beside the paper's.
fn table5_section(groups: &[fig12::PanelGroup], figures: &mut Vec<Figure>) -> Section {
    let mut s5 = Section::new(
        "Rim fluctuation at the resonance speeds beside the paper's Table 5",
        "rim_fluct_p2p_m (peak-to-peak rim radial displacement at the probe after removing the \
         quasi-static planet-pass part) of the flexible-ring run nearest each resonance speed \
         (paper convention, our map; within 3 %), beside the paper's Table 5 (its values are \
         relative; docs/VALIDATION.md §5). Compare patterns, not magnitudes (docs/RING.md §5).",
    );
    let t5 = fig12::table5(groups);
    match fig12::table5_figure(&t5) {
        Some(f) => {
            s5.html = table5_html(&t5);
            s5.emit(vec![f], figures);
        }
        None => s5.notes.push(
            "skipped: no flexible-ring run lies within 3 % of a Table 5 resonance speed (run \
             sweeps/paper-table5.toml)"
                .into(),
        ),
    }
    s5
}

/// (c) One run's figures; also the id of the run drawn.
fn run_section(
    ds: &Dataset,
    chosen: Option<&data::RunRow>,
    groups: &[fig12::PanelGroup],
    plan: Option<&crate::sweep::plan::Plan>,
    figures: &mut Vec<Figure>,
) -> (Section, Option<String>) {
    let mut sr = Section::new(
        "One run: rim displacement and mesh forces (paper Figs. 4–5, 8–10)",
        "The run chosen with --run, else the flexible-ring run with the largest rim_fluct_p2p_m \
         (else the run with the largest rms_rel_acc_ring_mean_m_s2). Envelope: largest and smallest \
         sample of each mesh cycle (grey in the mesh-force panels). Spectrum marks: f_mesh and \
         f_mesh ± m f_carrier for the ring orders m that the selection rule lets the first mesh \
         harmonic drive. Mesh forces: one row per mesh and planet, the first carrier revolution \
         of the steady window beside a zoom of its first three mesh cycles (every sample \
         marked), the rows of one mesh on one y range.",
    );
    let Some(run) = chosen else {
        sr.notes.push("skipped: the dataset has no ok run".into());
        return (sr, None);
    };
    let g = groups
        .iter()
        .find(|g| g.by_ring.values().flatten().any(|r| r.run_id == run.run_id));
    let pred = g.and_then(|g| g.predictions.as_ref());
    sr.text.push_str(&format!(
        " This report: run {} (grid index {}).",
        run.run_id, run.grid_index
    ));
    match runfig::signals(ds, run, plan) {
        Ok(sig) => {
            sr.notes.push(sig.note.clone());
            let figs = runfig::figures(run, &sig, pred, &mut sr.notes);
            sr.emit(figs, figures);
        }
        Err(e) => sr.notes.push(format!("skipped: {e}")),
    }
    (sr, Some(run.run_id.clone()))
}

/// (d) The Campbell diagram of up to six panel groups.
fn campbell_section(
    ds: &Dataset,
    groups: &[fig12::PanelGroup],
    plan: Option<&crate::sweep::plan::Plan>,
    figures: &mut Vec<Figure>,
) -> Section {
    let mut sc = Section::new(
        "Campbell diagram",
        "Mode branches of the planetary set in the carrier frame at mean mesh stiffness (the \
         flexible ring's when the panel has flexible-ring runs, else the rigid ring's), against \
         sun speed: they move with speed through the gyroscopic and rotating-frame terms, and \
         a mesh harmonic l·f_mesh (l = 1, 2) resonates where it crosses one (dots). Reference \
         lines: the free-ring modes (solid; the paper's convention f_mesh = f_free) and the \
         moving-load orders (z_r ± m) f_carrier (red where the selection rule lets them drive \
         order m). Where the carrier-frame analysis is not available the panel shows the \
         Ω_c = 0 modes instead (coupled ring modes dashed, lumped system modes grey dashed, \
         moving-load resonances as dots).",
    );
    let x_max = ds
        .runs
        .iter()
        .filter_map(|r| r.f64("operating__sun_speed_rpm"))
        .fold(0.0, f64::max)
        * 1.05;
    let mut cgroups: Vec<fig12::PanelGroup> = Vec::new();
    for g in groups {
        if !cgroups.iter().any(|c| c.title == g.title) && cgroups.len() < 6 {
            cgroups.push(g.clone());
        }
    }
    // The panels' speed range, which the carrier-frame branches must cover.
    let x_end = x_max.max(1000.0);
    let carriers = carrier_data(&cgroups, plan, x_end, &mut sc.notes);
    match campbell::figure(&cgroups, &carriers, x_end) {
        Some(f) => sc.emit(vec![f], figures),
        None => sc
            .notes
            .push("skipped: no model predictions for this dataset (see the notes above)".into()),
    }
    sc
}

/// The carrier-frame Campbell data of each group up to `top_rpm` (None where there is no plan
/// or the analysis failed; the failure goes to `notes`).
fn carrier_data(
    groups: &[fig12::PanelGroup],
    plan: Option<&crate::sweep::plan::Plan>,
    top_rpm: f64,
    notes: &mut Vec<String>,
) -> Vec<Option<crate::post::modes::CarrierCampbell>> {
    groups
        .iter()
        .map(|g| {
            let plan = plan?;
            g.predictions.as_ref()?;
            let ring = if g.by_ring.contains_key("modal") {
                "modal"
            } else {
                "rigid"
            };
            predict::carrier_campbell(plan, &g.sets, ring, top_rpm)
                .map_err(|e| {
                    notes.push(format!(
                        "{}: no carrier-frame modes ({ring} ring): {e}; Ω_c = 0 lines drawn",
                        g.title
                    ))
                })
                .ok()
        })
        .collect()
}

/// (e) Tolerance distributions of a random sweep.
fn tolerance_section(ds: &Dataset, figures: &mut Vec<Figure>) -> Section {
    let mut st = Section::new(
        "Tolerance study: dynamic load factor and load sharing",
        "Empirical cumulative distributions over the sampled runs of the dynamic load factor \
         (max dynamic / static mesh force) and of the largest load-sharing coefficient over the \
         planets, per planet count and ring model.",
    );
    if ds.is_random() {
        match tolerance_figure(ds) {
            Some(f) => st.emit(vec![f], figures),
            None => st.notes.push("skipped: no ok runs".into()),
        }
    } else {
        st.notes.push(
            "skipped: not a tolerance sweep (no [random] table in the frozen sweep; see \
             sweeps/tolerance.toml)"
                .into(),
        );
    }
    st
}

/// The tolerance metrics: runs column, what it is, x-axis label.
const TOLERANCE_METRICS: [(&str, &str, &str); 4] = [
    (
        "dynamic_factor_sun",
        "dynamic factor, sun mesh",
        "max dynamic / static sun–planet mesh force (1)",
    ),
    (
        "dynamic_factor_ring",
        "dynamic factor, ring mesh",
        "max dynamic / static ring–planet mesh force (1)",
    ),
    (
        "load_sharing_sun_max",
        "load sharing, sun mesh",
        "largest coefficient N max F_n / max ΣF (1)",
    ),
    (
        "load_sharing_ring_max",
        "load sharing, ring mesh",
        "largest coefficient N max F_n / max ΣF (1)",
    ),
];

/// The ECDF panel of one metric of one group: its own x axis, so the spread fills the panel;
/// the title gives the range and the spread relative to the median.
fn ecdf_panel(runs: &[&data::RunRow], col: &str, what: &str, x_label: &str, group: &str) -> Panel {
    let mut v: Vec<(&str, f64)> = runs
        .iter()
        .filter_map(|r| {
            r.f64(col)
                .filter(|x| x.is_finite())
                .map(|x| (r.run_id.as_str(), x))
        })
        .collect();
    v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(b.0)));
    let count = v.len() as f64;
    let pts: Vec<Pt> = v
        .iter()
        .enumerate()
        .map(|(i, (id, x))| {
            Pt::new(
                id,
                format!("runs:{col}"),
                *x,
                "ecdf",
                (i + 1) as f64 / count,
            )
        })
        .collect();
    let spread = match (v.first(), v.last()) {
        (Some(a), Some(b)) => {
            let med = v[v.len() / 2].1;
            format!(
                ": {:.4}–{:.4} (spread {:.2} %)",
                a.1,
                b.1,
                100.0 * (b.1 - a.1) / med.abs().max(f64::MIN_POSITIVE)
            )
        }
        _ => String::new(),
    };
    Panel {
        title: format!("{group}, {what}{spread}"),
        x_label: x_label.into(),
        y_label: "cumulative fraction of runs (1)".into(),
        series: vec![Series {
            legend: false,
            ..Series::new(format!("{what}, {group}"), 0, Style::Step, pts)
        }],
        y_range: Some((0.0, 1.05)),
        ..Panel::default()
    }
}

/// The tolerance figure: per planet count and ring model (a row) the ECDF of each metric (a
/// column), each panel on its own x axis.
fn tolerance_figure(ds: &Dataset) -> Option<Figure> {
    let mut groups: BTreeMap<(i64, String), Vec<&data::RunRow>> = BTreeMap::new();
    for r in ds.runs.iter().filter(|r| r.ok) {
        let n = r.f64("planets__count").unwrap_or(f64::NAN) as i64;
        groups.entry((n, ds.ring_model(r))).or_default().push(r);
    }
    if groups.is_empty() {
        return None;
    }
    let mut panels = Vec::new();
    for ((n, model), runs) in &groups {
        let group = format!("N = {n}, {model}");
        for (col, what, x_label) in TOLERANCE_METRICS {
            panels.push(ecdf_panel(runs, col, what, x_label, &group));
        }
    }
    Some(Figure {
        name: "tolerance".into(),
        title: "Tolerance study: distributions over the sampled errors (one panel per planet count, ring model and metric)".into(),
        panels,
        cols: 2,
        panel_size: (640, 330),
    })
}

/// Per Fig. 12 curve: every modal-force resonance in its speed range, whether it is marked,
/// the peak it matched and that peak's label.
fn forced_tables(groups: &[fig12::PanelGroup]) -> String {
    let mut h = String::new();
    for g in groups {
        for (mesh, col, _) in fig12::MESHES {
            for c in fig12::forced_curves(g, mesh, col) {
                if c.matches.is_empty() {
                    continue;
                }
                let _ = write!(
                    h,
                    "<h3>{}, {} ring{}, {mesh} mesh: modal-force resonances (l = 1) in the swept \
                     speeds</h3>\n<table><tr><th>peak</th><th>mode</th><th>class</th>\
                     <th>f (Hz)</th><th>ring orders</th><th>predicted (rpm)</th>\
                     <th>response share</th><th>significant</th><th>marked</th>\
                     <th>peak (rpm)</th><th>difference</th></tr>\n",
                    html_escape(&c.panel),
                    html_escape(&c.ring_model),
                    fig12::branch_suffix(c.direction.as_deref()),
                );
                for m in &c.matches {
                    h.push_str(&forced_row(m));
                }
                h.push_str("</table>\n");
            }
        }
    }
    h
}

fn forced_row(m: &fig12::ForcedMatch) -> String {
    let r = &m.row;
    let orders: Vec<String> = r
        .ring_orders
        .iter()
        .map(|o| format!("m={} {:.0} %", o.order, 100.0 * o.share))
        .collect();
    let (peak, diff) = match m.peak {
        Some((p, d)) => (format!("{}", p.x), format!("{:+.2} %", 100.0 * d)),
        None => (String::new(), String::new()),
    };
    let yes = |b: bool| if b { "yes" } else { "no" };
    format!(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{:.1}</td>\
         <td>{:.3}</td><td>{}</td><td>{}</td><td>{peak}</td><td>{diff}</td></tr>\n",
        m.label.as_deref().unwrap_or(""),
        html_escape(&fig12::row_label(r)),
        r.class.as_str(),
        r.frequency_hz,
        orders.join(", "),
        r.sun_speed_rpm,
        r.response_share,
        yes(r.significant),
        yes(m.marked),
    )
}

fn verdict_tables(curves: &[fig12::CurveAnalysis]) -> String {
    let mut h = String::new();
    for c in curves.iter().filter(|c| !c.verdicts.is_empty()) {
        let what = if c.ring_model == "modal" {
            "moving-load ring-mode resonances (l = 1)"
        } else {
            "system-mode resonances (l = 1)"
        };
        let _ = write!(
            h,
            "<h3>{}, {} ring{}, {} mesh: peaks near the {what}</h3>\n<table><tr><th>mode</th>\
             <th>sign</th><th>predicted (rpm)</th><th>excitable</th><th>peak (rpm)</th>\
             <th>difference</th><th>why no peak</th></tr>\n",
            html_escape(&c.panel),
            html_escape(&c.ring_model),
            fig12::branch_suffix(c.direction.as_deref()),
            c.mesh
        );
        for v in &c.verdicts {
            let r = &v.resonance;
            let (peak, diff, why) = match &v.outcome {
                Ok((p, d)) => (
                    format!("{}", p.x),
                    format!("{:+.2} %", d * 100.0),
                    String::new(),
                ),
                Err(e) => (String::new(), String::new(), e.describe()),
            };
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td><td>{peak}</td><td>{diff}</td><td>{}</td></tr>",
                html_escape(&r.mode),
                r.sign,
                r.sun_speed_rpm,
                if r.excitable { "yes" } else { "no" },
                html_escape(&why)
            );
        }
        h.push_str("</table>\n");
    }
    h
}

fn table5_html(t: &[(String, Vec<fig12::Table5Cell>)]) -> String {
    let mut h = String::from("<table><tr><th>resonance</th>");
    for (title, cells) in t {
        let n = cells[0].planets;
        let _ = write!(
            h,
            "<th>paper N = {n}</th><th>ours: {} (mm)</th><th>run speed (rpm)</th>",
            html_escape(title)
        );
    }
    h.push_str("</tr>\n");
    for (i, row) in fig12::TABLE5.iter().enumerate() {
        let _ = write!(
            h,
            "<tr><td>{} ({:.2} rpm)</td>",
            row.label, t[0].1[i].target_rpm
        );
        for (_, cells) in t {
            let n = cells[0].planets;
            let paper = if (3..=5).contains(&n) {
                format!("{}", row.paper[(n - 3) as usize])
            } else {
                "–".into()
            };
            let (ours, sp) = match &cells[i].run {
                Some((_, s, v)) => (format!("{:.4}", v * 1000.0), format!("{s}")),
                None => ("–".into(), "–".into()),
            };
            let _ = write!(h, "<td>{paper}</td><td>{ours}</td><td>{sp}</td>");
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    h
}

fn index_html(ds: &Dataset, sections: &[Section], notes: &[String]) -> String {
    let m = &ds.manifest;
    let ok = ds.runs.iter().filter(|r| r.ok).count();
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>gearsweep report: {name}</title>\n<style>body{{font-family:sans-serif;\
         max-width:1260px;margin:1em auto;padding:0 1em;line-height:1.4}}img{{max-width:100%;\
         border:1px solid #ccc}}table{{border-collapse:collapse;margin:.5em 0}}td,th{{border:1px \
         solid #bbb;padding:2px 6px;font-size:90%}}.note{{color:#8a4b00}}</style></head><body>\n\
         <h1>gearsweep report: {name}</h1>\n<p>Dataset <code>{root}</code>: sweep \
         <code>{name}</code>, spec hash <code>{hash}</code>, {done} of {total} runs committed, \
         {ok} ok. Engine {eng}, model version {model}. Every figure has an SVG, a PNG and a CSV \
         of exactly the points drawn (columns and sources: docs/REPORT.md).</p>\n",
        name = html_escape(&m.name),
        root = html_escape(&ds.root.display().to_string()),
        hash = m.spec_hash,
        done = ds.runs.len(),
        total = m.total,
        eng = html_escape(&m.engine_version),
        model = html_escape(&m.model_version),
    );
    if !notes.is_empty() {
        h.push_str("<ul>");
        for n in notes {
            let _ = write!(h, "<li class=\"note\">{}</li>", html_escape(n));
        }
        h.push_str("</ul>\n");
    }
    for s in sections {
        let _ = write!(
            h,
            "<h2>{}</h2>\n<p>{}</p>\n",
            html_escape(&s.title),
            html_escape(&s.text)
        );
        if !s.notes.is_empty() {
            h.push_str("<ul>");
            for n in &s.notes {
                let _ = write!(h, "<li class=\"note\">{}</li>", html_escape(n));
            }
            h.push_str("</ul>\n");
        }
        for f in &s.figures {
            let _ = writeln!(
                h,
                "<figure><a href=\"{f}.svg\"><img src=\"{f}.svg\" alt=\"{f}\"></a>\
                 <figcaption><a href=\"{f}.svg\">{f}.svg</a> · <a href=\"{f}.png\">{f}.png</a> · \
                 <a href=\"{f}.csv\">{f}.csv</a></figcaption></figure>"
            );
        }
        h.push_str(&s.html);
    }
    h.push_str("</body></html>\n");
    h
}
