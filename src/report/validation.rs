//! `docs/VALIDATION.md`: every verification check computed afresh and tabulated beside the
//! published (or analytic) value, with the difference, the tolerance and the source.
//!
//! Owns the document's content and layout. The numbers come from the library (the same
//! functions the tests assert on: `post::checks`, `post::resonance`, `solve::modal`,
//! `solve::coupled`, `model::stiffness`), the published values from `model::reference`
//! (`tests/data/reference/published.toml`; the source of each in its row, full citations in
//! docs/REFERENCES.md). Output is deterministic (no times, fixed decimals), so
//! `gearsweep validate -o docs/VALIDATION.md` regenerates the file byte for byte; CI checks
//! that.

use std::fmt::Write as _;

use rayon::prelude::*;

use crate::model::lumped::LumpedModel;
use crate::model::raw::Phasing;
use crate::model::reference::{self, PaperResonance};
use crate::model::samples::{self, PAPER_L_RING_TOML};
use crate::model::stiffness;
use crate::model::system::System;
use crate::post::checks;
use crate::post::record::{OutputOptions, RunOutput, Value};
use crate::post::resonance::MapSet;
use crate::post::run::{self, RunError};
use crate::solve::run::{Caches, equations, solve};
use crate::solve::{coupled, modal};
use crate::sweep::verify;

/// Errors while computing the checks (a run or an analysis that fails outright; a check
/// outside its tolerance is a `FAIL` row, not an error).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ValidationError {
    /// A run failed.
    #[error("{what}: {source}")]
    Run {
        /// Which check.
        what: String,
        /// Why.
        source: RunError,
    },
    /// A verification scan failed.
    #[error("{what}: {source}")]
    Verify {
        /// Which check.
        what: String,
        /// Why.
        source: crate::sweep::verify::VerifyError,
    },
    /// A modal analysis failed.
    #[error("{what}: {source}")]
    Modal {
        /// Which check.
        what: String,
        /// Why.
        source: modal::ModalError,
    },
}

/// The rendered document and its tally.
#[derive(Debug, Clone)]
pub struct Document {
    /// Markdown text.
    pub text: String,
    /// Rows checked.
    pub checked: usize,
    /// Rows outside their tolerance.
    pub failed: usize,
}

/// Sun and ring teeth (z_s, z_r) of the paper set (the paper's Table 1).
fn paper_teeth() -> (u32, u32) {
    let t = &reference::published().paper.table1;
    (t.sun_teeth, t.ring_teeth)
}

/// The paper's system with key-path overrides (the shipped file, ring modes embedded).
fn paper(sets: &[(&str, String)]) -> System {
    paper_text(PAPER_L_RING_TOML, sets)
}

fn paper_text(text: &str, sets: &[(&str, String)]) -> System {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| ((*k).to_string(), v.clone()))
        .collect();
    System::from_toml_str_with_sets(
        "sweeps/systems/paper-l-ring.toml",
        text,
        &sets,
        &samples::embedded,
    )
    .expect("shipped system file with validation overrides is valid")
}

fn s(v: &str) -> String {
    format!("\"{v}\"")
}

/// One table row under construction.
struct Table {
    out: String,
    checked: usize,
    failed: usize,
}

impl Table {
    fn new() -> Self {
        Self {
            out: String::new(),
            checked: 0,
            failed: 0,
        }
    }

    fn header(&mut self, cols: &[&str]) {
        let _ = writeln!(self.out, "| {} |", cols.join(" | "));
        let _ = writeln!(
            self.out,
            "|{}|",
            cols.iter().map(|_| "---").collect::<Vec<_>>().join("|")
        );
    }

    /// A row with a measured outcome appended (`yes` / `no` in bold), not counted among the
    /// checks: our prediction against our own simulation, not a published value.
    fn measure(&mut self, cells: &[String], ok: bool, yes: &str, no: &str) {
        let verdict = if ok {
            yes.to_string()
        } else {
            format!("**{no}**")
        };
        let _ = writeln!(self.out, "| {} | {verdict} |", cells.join(" | "));
    }

    /// A row with a pass/fail verdict appended.
    fn check(&mut self, cells: &[String], ok: bool) {
        self.checked += 1;
        if !ok {
            self.failed += 1;
        }
        let _ = writeln!(
            self.out,
            "| {} | {} |",
            cells.join(" | "),
            if ok { "ok" } else { "**FAIL**" }
        );
    }

    /// A row without a verdict (context, or a comparison the paper does not allow).
    fn info(&mut self, cells: &[String]) {
        let _ = writeln!(self.out, "| {} |", cells.join(" | "));
    }

    fn text(&mut self, t: &str) {
        self.out.push_str(t);
    }
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn pct(a: f64, b: f64) -> String {
    format!("{:+.3} %", 100.0 * (a - b) / b)
}

/// Compute every check and render the document.
pub fn render() -> Result<Document, ValidationError> {
    let mut t = Table::new();
    t.text(
        "# Validation\n\n\
         Generated by `gearsweep validate -o docs/VALIDATION.md` (`src/report/validation.rs`); do \
         not edit by hand. Every row is computed afresh from the shipped systems \
         (`sweeps/systems/`) by the same library functions the tests assert on, beside the \
         published value of `tests/data/reference/published.toml` (source in the source \
         column; full citations in docs/REFERENCES.md) or the analytic value. CI regenerates \
         the file and fails if it differs.\n\n",
    );
    geometry(&mut t);
    lin_parker(&mut t)?;
    iso(&mut t);
    table4(&mut t);
    verified(&mut t)?;
    table5(&mut t)?;
    fig8(&mut t)?;
    static_limit(&mut t)?;
    linear(&mut t)?;
    convergence(&mut t)?;
    selection(&mut t)?;
    rigid_equals_modal(&mut t)?;
    fitted_ring(&mut t);
    t.text(
        "## 13. The paper's Fig. 12: peaks against the predicted resonances\n\n\
         Not recomputed here: it needs the 4 146-run dataset of `sweeps/paper-fig12.toml` (about \
         10 minutes on 2 cores). `gearsweep run sweeps/paper-fig12.toml --out DIR` then \
         `gearsweep report DIR` tabulates, for every curve, each predicted resonance of the \
         `moving-load` map (and the system modes for the rigid ring) with the nearest peak \
         within 3 % or why there is none (selection rule, damping, grid); the measured table of \
         2026-12-13 is in docs/REPORT.md. Excitable moving-load resonances found within 3 %: \
         e.g. N = 3 3ND− 1065.7 rpm → peak at 1060 rpm (external mesh), N = 4 2ND+ 1381.0 → \
         1380, N = 5 7ND− 3147.9 → 3140. Against the paper's convention: the external-mesh 3ND \
         peak of N = 3 is at 1060 rpm, 0.5 % from our moving-load 1065.7 and 1.4 % from the \
         paper's 1045.7 rpm; on the internal mesh the two travelling-wave lines (1026.9, 1065.7) \
         merge into one peak at 1050 rpm, which the 10 rpm grid and 2 % modal damping do not \
         resolve.\n\n",
    );
    balance(&mut t)?;
    let _ = writeln!(
        t.out,
        "\n---\n{} checks, {} outside tolerance.",
        t.checked, t.failed
    );
    Ok(Document {
        text: t.out,
        checked: t.checked,
        failed: t.failed,
    })
}

/// The geometry rows: (label, quantity in the reference file, ours, decimals printed).
fn geometry_rows(sys: &System) -> [(&'static str, &'static str, f64, usize); 14] {
    let g = sys.gears().as_ref().expect("paper set has gears");
    let kin = sys.kinematics().expect("paper set has kinematics");
    let deg = |r: f64| r.to_degrees();
    [
        ("x sun", "x_sun", g.sun.profile_shift, 4),
        ("x ring", "x_ring", g.ring.profile_shift, 4),
        (
            "a' sun–planet (mm)",
            "working_centre_distance_sun_planet_mm",
            1e3 * g.sun_planet.working_centre_distance,
            2,
        ),
        (
            "a' ring–planet (mm)",
            "working_centre_distance_ring_planet_mm",
            1e3 * g.ring_planet.working_centre_distance,
            2,
        ),
        (
            "α' sun–planet (°)",
            "working_pressure_angle_sun_planet_deg",
            deg(g.sun_planet.working_pressure_angle),
            2,
        ),
        (
            "α' ring–planet (°)",
            "working_pressure_angle_ring_planet_deg",
            deg(g.ring_planet.working_pressure_angle),
            2,
        ),
        ("r_b sun (mm)", "base_radius_sun_mm", 1e3 * g.sun.base, 3),
        (
            "r_b planet (mm)",
            "base_radius_planet_mm",
            1e3 * g.planet.base,
            3,
        ),
        ("r_b ring (mm)", "base_radius_ring_mm", 1e3 * g.ring.base, 3),
        (
            "ε_α sun–planet",
            "contact_ratio_sun_planet",
            g.sun_planet.contact_ratio,
            3,
        ),
        (
            "ε_α ring–planet",
            "contact_ratio_ring_planet",
            g.ring_planet.contact_ratio,
            3,
        ),
        (
            "f_carrier at 1128 rpm (Hz)",
            "f_carrier_hz",
            kin.f_carrier,
            4,
        ),
        ("f_mesh at 1128 rpm (Hz)", "f_mesh_hz", kin.f_mesh, 2),
        ("T_s = P/ω (N·m)", "sun_torque_nm", kin.sun_torque, 1),
    ]
}

fn geometry(t: &mut Table) {
    let sys = samples::paper_l_ring(3);
    let paper = &reference::published().paper;
    t.text(
        "## 1. Geometry of the paper set\n\n\
         Quantities derived from Table 1 of the paper with the involute relations (formulas \
         beside each value in `tests/data/reference/published.toml`; \
         `gearsweep info sweeps/systems/paper-l-ring.toml`). Tolerance: the published digits.\n\n",
    );
    t.header(&[
        "quantity",
        "published",
        "gearsweep",
        "difference",
        "tolerance",
        "source",
        "status",
    ]);
    for (name, quantity, got, dec) in geometry_rows(&sys) {
        let r = paper
            .geometry(quantity)
            .unwrap_or_else(|| panic!("`{quantity}` is in published.toml"));
        let (want, tol) = (r.value, r.tolerance);
        let d = got - want;
        t.check(
            &[
                name.to_string(),
                format!("{want:.dec$}"),
                format!("{got:.p$}", p = dec + 2),
                format!("{d:+.p$}", p = dec + 2),
                format!("±{tol}"),
                "[paper] Table 1, derived".to_string(),
            ],
            d.abs() <= tol,
        );
    }
    t.text("\n");
}

fn lin_parker(t: &mut Table) -> Result<(), ValidationError> {
    t.text(
        "## 2. Lin & Parker (1999) natural frequencies\n\n\
         The lumped example of [Lin & Parker 1999] (J. Vib. Acoust. 121(3):316–321; \
         `sweeps/systems/lin-parker-1999.toml`, `gearsweep modes … --planets N`). Each published \
         frequency is matched to the nearest computed group of the same class and multiplicity \
         (rotational ×1, translational ×2, planet ×(N − 3)). Tolerance 1e-3 relative (0.05 Hz \
         for the rigid-body zero).\n\n",
    );
    t.header(&[
        "N",
        "class",
        "published (Hz)",
        "gearsweep (Hz)",
        "difference",
        "source",
        "status",
    ]);
    let lp = &reference::published().lin_parker_1999;
    for row in &lp.natural_frequencies {
        let n = row.planets;
        let sys = samples::lin_parker_1999(n);
        let res =
            modal::analyse(&LumpedModel::new(&sys), 0.0).map_err(|e| ValidationError::Modal {
                what: format!("Lin & Parker N = {n}"),
                source: e,
            })?;
        let classes: [(&str, modal::ModeClass, u64, &[f64]); 3] = [
            (
                "rotational",
                modal::ModeClass::Rotational,
                1,
                &row.rotational_hz,
            ),
            (
                "translational",
                modal::ModeClass::Translational,
                2,
                &row.translational_hz,
            ),
            (
                "planet",
                modal::ModeClass::Planet,
                (n as u64).saturating_sub(3),
                &row.planet_hz,
            ),
        ];
        for (name, class, mult, list) in classes {
            if mult == 0 {
                continue;
            }
            for &want in list {
                let got = nearest_group(&res, class, mult, want);
                let ok = if want == 0.0 {
                    got.abs() < 0.05
                } else {
                    rel(got, want) <= lp.tolerance_rel
                };
                t.check(
                    &[
                        n.to_string(),
                        format!("{name} ×{mult}"),
                        format!("{want:.1}"),
                        format!("{got:.2}"),
                        if want == 0.0 {
                            format!("{got:+.2} Hz")
                        } else {
                            pct(got, want)
                        },
                        lp.source.clone(),
                    ],
                    ok,
                );
            }
        }
    }
    t.text("\n");
    Ok(())
}

/// The frequency (Hz) of the group of `res` of class `class` and multiplicity `mult` nearest
/// `want` (NaN if there is none).
fn nearest_group(res: &modal::ModalResult, class: modal::ModeClass, mult: u64, want: f64) -> f64 {
    res.groups
        .iter()
        .filter(|g| g.class == class && g.multiplicity as u64 == mult)
        .map(|g| g.frequency_hz)
        .min_by(|a, b| (a - want).abs().total_cmp(&(b - want).abs()))
        .unwrap_or(f64::NAN)
}

fn iso(t: &mut Table) {
    let r = stiffness::iso6336_method_b(&stiffness::tr_6336_30_example_1());
    let ex = &reference::published().iso_tr_6336_30_example_1;
    let p = &ex.results;
    t.text(
        "## 3. Mesh stiffness: ISO 6336-1 method B, ISO/TR 6336-30:2017 example 1\n\n\
         Inputs of the example (`model::stiffness::tr_6336_30_example_1`; ε_α derived \
         from the example's geometry with standard addenda). Tolerance 5e-4 relative (the \
         published digits).\n\n",
    );
    t.header(&[
        "quantity",
        "published",
        "gearsweep",
        "difference",
        "source",
        "status",
    ]);
    for (name, want, got) in [
        ("z_n1", p.zn1, r.zn1),
        ("z_n2", p.zn2, r.zn2),
        ("c'_th (N/(mm·µm))", p.c_th, r.c_th),
        ("c' (N/(mm·µm))", p.c_single, r.c_single),
        ("c_γα (N/(mm·µm))", p.c_gamma_alpha, r.c_gamma_alpha),
    ] {
        t.check(
            &[
                name.to_string(),
                format!("{want}"),
                format!("{got:.5}"),
                pct(got, want),
                ex.source.clone(),
            ],
            rel(got, want) <= ex.tolerance_rel,
        );
    }
    t.text("\n");
}

fn mapset(n: usize, phasing: Phasing) -> MapSet {
    let (z_s, z_r) = paper_teeth();
    MapSet {
        sun_teeth: z_s,
        ring_teeth: z_r,
        planets: n,
        phasing,
    }
}

/// The source cell of a paper resonance: Table 4 for the nodal-diameter rows, Table 5's speed
/// column for the others; the frequency from Table 2.
fn resonance_source(r: &PaperResonance) -> &'static str {
    if r.nodal_diameters.is_some() {
        "[paper] Tables 2, 4"
    } else {
        "[paper] Tables 2, 5"
    }
}

fn table4(t: &mut Table) {
    let set = mapset(3, Phasing::ToothCount);
    let published = reference::published();
    let tol = published.paper.table4.speed_tolerance_rpm;
    let split = &published.selection.moving_load_3nd;
    t.text(&format!(
        "## 4. Resonance speeds: the paper's Table 4 (and Table 5's speed column)\n\n\
         Paper convention f_mesh = f_mode, n_sun = 60 f_mode (z_s + z_r)/(z_s z_r) \
         (`gearsweep resonances sweeps/systems/paper-l-ring.toml --convention paper`). Tolerance \
         ±{tol} rpm. The last two columns are the moving-load convention, where planet n meets the \
         ring at θ_n = ψ_n + Ω_c t and the mesh harmonic drives order m at (z_r ± m) f_carrier: \
         n_sun = 60 f_mode (z_s + z_r)/(z_s (z_r ± m)), with the free-ring frequency. **Here we \
         disagree with the paper:** its speeds ignore the ±m f_carrier shift of a load that \
         travels round the ring, so an m-ND mode is met by the first mesh harmonic at two speeds \
         either side of the paper's (3ND: {} and {} rpm), and not at the paper's speed itself; \
         which of the two a planet count excites follows the selection rule (§10).\n\n",
        split.speed_plus_rpm, split.speed_minus_rpm
    ));
    t.header(&[
        "mode",
        "Table 2 f (Hz)",
        "paper (rpm)",
        "gearsweep (rpm)",
        "difference (rpm)",
        "moving-load, z_r + m (rpm)",
        "moving-load, z_r − m (rpm)",
        "source",
        "status",
    ]);
    let z_r = set.ring_teeth;
    for r in published.paper.resonances() {
        let (f, want) = (r.frequency_hz, r.speed_rpm);
        let got = set.paper_speed_rpm(f, 1);
        let (plus, minus) = match r.nodal_diameters {
            Some(m) => (
                set.moving_load_speed_rpm(f, i64::from(z_r + m))
                    .map_or("–".into(), |v| format!("{v:.2}")),
                set.moving_load_speed_rpm(f, i64::from(z_r - m))
                    .map_or("–".into(), |v| format!("{v:.2}")),
            ),
            None => ("–".to_string(), "–".to_string()),
        };
        t.check(
            &[
                r.mode.clone(),
                format!("{f:.2}"),
                format!("{want:.2}"),
                format!("{got:.3}"),
                format!("{:+.3}", got - want),
                plus,
                minus,
                resonance_source(&r).to_string(),
            ],
            (got - want).abs() <= tol,
        );
    }
    t.text("\n");
}

/// The scans of §4.1: predictions in this sun-speed range (rpm) …
const VERIFY_RANGE_RPM: (f64, f64) = (300.0, 7000.0);
/// … scanned over ±this share of their speed …
const VERIFY_SPAN: f64 = 0.03;
/// … in geometric steps of this share (the tolerance is max(1 %, 2 steps)), mesh harmonics
/// 1..=this.
const VERIFY_STEP: f64 = 0.005;
const VERIFY_HARMONICS: u32 = 2;

/// §4.1: every significant modal-force prediction of the paper set at fixed torque, N = 3, 4,
/// 5, rigid and flexible ring, against the simulated peaks around it
/// ([`crate::sweep::verify::verify`]).
fn verified(t: &mut Table) -> Result<(), ValidationError> {
    let runs = verification_scans()?;
    verification_intro(t, &runs);
    prediction_rows(t, &runs);
    peak_rows(t, &runs);
    verification_summary(t, &runs);
    Ok(())
}

/// The §4.1 scans: N = 3, 4, 5 on the rigid and the flexible ring at fixed torque.
fn verification_scans() -> Result<Vec<verify::Verification>, ValidationError> {
    use crate::sweep::verify::{ScanSource, Settings};
    let (lo, hi) = VERIFY_RANGE_RPM;
    let settings = Settings {
        from_rpm: lo,
        to_rpm: hi,
        span: VERIFY_SPAN,
        step: VERIFY_STEP,
        tolerance: 0.01,
        harmonics: VERIFY_HARMONICS,
        threads: std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
    };
    let read = |p: &std::path::Path| -> std::io::Result<String> {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if name == "paper-l-ring.toml" {
            return Ok(PAPER_L_RING_TOML.to_string());
        }
        samples::embedded(name).map_err(std::io::Error::other)
    };
    let mut runs = Vec::new();
    for ring in ["rigid", "modal"] {
        for n in [3usize, 4, 5] {
            let sets = vec![
                ("planets.count", n.to_string()),
                ("ring.model", s(ring)),
                ("planets.enforce_assembly", "false".to_string()),
                ("operating.load", s("torque")),
            ];
            let sys = paper(&sets);
            let src = ScanSource {
                system: "paper-l-ring.toml".into(),
                dir: "sweeps/systems".into(),
                read: &read,
                sets: sets
                    .iter()
                    .map(|(k, v)| ((*k).to_string(), v.clone()))
                    .collect(),
            };
            let v = verify::verify(&sys, &src, &settings, &Caches::new()).map_err(|e| {
                ValidationError::Verify {
                    what: format!("verification, N = {n}, {ring} ring"),
                    source: e,
                }
            })?;
            runs.push(v);
        }
    }
    Ok(runs)
}

/// §4.1's heading and method, with the run count.
fn verification_intro(t: &mut Table, runs: &[verify::Verification]) {
    let (lo, hi) = VERIFY_RANGE_RPM;
    let torque = paper(&[]).operating().sun_torque;
    t.text(&format!(
        "### 4.1 Predicted resonances checked against the simulation\n\n\
         `gearsweep resonances sweeps/systems/paper-l-ring.toml --planets N --ring RING --verify \
         --from-rpm {lo} --to-rpm {hi} --span {span}% --step {step}% --harmonics {VERIFY_HARMONICS}` \
         (`sweep::verify`): the modal-force map (docs/RING.md §2) at fixed torque {torque:.0} N·m, equal spacing \
         forced for N = 4 (add `--set planets.enforce_assembly=false`); every prediction whose response is ≥ 10 % of the largest in \
         {lo}–{hi} rpm (mesh harmonics 1 and 2; the predicted speed is where l·f_mesh meets the \
         mode's branch of the carrier-frame analysis, the map's t = 0 speed beside it) is \
         simulated on a geometric speed grid of {step} % steps over ±{span} % of \
         its speed (the sweep engine, one run per speed), and the nearest local maximum of the \
         rim fluctuation (flexible ring) or of the mean RMS relative acceleration of the sun or \
         ring meshes (parabolic vertex through the highest sample) must lie within 1 % of the \
         predicted speed, or 2 steps if wider. Second table: every simulated peak of those \
         curves that reaches 20 % of the curve's maximum over the scanned speeds must lie as \
         close to a prediction of a map row whose response is ≥ 1 % of the largest: a checked \
         row's speed checked (below) or its balance peak, another row's predicted speed (the \
         kind in brackets). Contact loss: the largest \
         share of the steady window in which a sun or ring mesh is out of contact, over the runs \
         of the prediction's window (`contact_loss_sun`, `contact_loss_ring`); where it is not \
         zero the run is in the nonlinear regime, whose peaks bend away from the linear map's \
         speed (docs/SOLVER.md, continuation). Non-periodic runs: the window's runs whose \
         orbit the simulation classifies as quasi-periodic or chaotic (`orbit`, docs/SOLVER.md). \
         Predicted opening: the map's own forecast of \
         that regime, the linear steady response of all modes and both harmonics at the \
         predicted speed, its largest swing below a mesh's static deflection as a share of it \
         (`solve::modal_forces::MeshResponse::opening`; ≥ 1 predicts contact loss). Balance: \
         the harmonic balance of the full nonlinear mesh law on the same speeds \
         (`solve::balance`, 8 mesh harmonics, each speed continued from the one below), the \
         periodic orbit's mean RMS relative accelerations; its peak nearest the map's speed, \
         and the largest share of the cycle its orbits are out of contact. Linear peak: the \
         local maximum nearest the predicted speed of the map's linear response of all modes \
         and both harmonics together (`solve::modal_forces::mesh_response` on a 0.2 % grid over \
         ±4 %: the ring modes' rim-probe displacement and the mean RMS relative accelerations, \
         prominence ≥ 2 % as for a simulated peak; `post::resonance_forces::LinearPeak`); a row \
         whose linear peak is not within 1 % of its speed is no peak of its own (merged, *: \
         with a neighbour whose half-power band overlaps its own, or on another mode's flank). \
         The speed checked against the simulation is the balance's peak where the balance's \
         orbits lose contact in the window (the map's or linear peak's speed with no balance \
         peak there), else the linear peak for a merged row whose predicted opening is below 1 (the \
         linear response is then the one to trust), else the map's. The balance needs \
         equations that repeat every mesh cycle: the rigid ring's, or a flexible ring's in the \
         carrier frame when its modes come in exact twins; the shipped Table-2 set (twins split \
         by 0.02–0.2 %, the m = 2 coupling mode without a twin) is balanced made axisymmetric \
         (each twin pair at its mean frequency, the coupling mode given a twin: \
         `model::ring::RingModel::with_exact_twins`), the simulation keeping the set as it is. \
         Runs: \
         {runs} in all.\n\n",
        span = 100.0 * VERIFY_SPAN,
        step = 100.0 * VERIFY_STEP,
        runs = runs.iter().map(|v| v.runs).sum::<usize>(),
    ));
}

/// The linear-peak cell of a prediction: speed and curve, `*` where the row merges (no linear
/// peak within 1 % of its speed).
fn linear_cell(r: &crate::post::resonance_forces::ForcedRow) -> String {
    match (r.linear_peak, r.distinct) {
        (Some(k), Some(true)) => format!("{:.2} {}", k.sun_speed_rpm, k.curve),
        (Some(k), _) => format!("{:.2} {} *", k.sun_speed_rpm, k.curve),
        (None, _) => "none *".into(),
    }
}

/// §4.1's first table: each significant prediction and the simulated peak near it.
fn prediction_rows(t: &mut Table, runs: &[verify::Verification]) {
    t.header(&[
        "N",
        "ring",
        "predicted (rpm)",
        "t = 0 modes (rpm)",
        "linear peak (rpm)",
        "mode",
        "l",
        "f (Hz)",
        "class",
        "response",
        "balance peak (rpm)",
        "balance contact loss",
        "simulated peak (rpm)",
        "curve",
        "difference",
        "predicted opening",
        "contact loss",
        "non-periodic runs",
        "source",
        "status",
    ]);
    for v in runs {
        for p in &v.predictions {
            let r = &p.prediction;
            let (peak, curve) = p.peak.as_ref().map_or(("none".into(), "–"), |k| {
                (format!("{:.2}", k.sun_speed_rpm), k.curve)
            });
            let (balance, balance_loss) = balance_cells(p);
            t.measure(
                &[
                    v.planets.to_string(),
                    v.ring.to_string(),
                    format!("{:.2}", verify::predicted_rpm(r)),
                    format!("{:.2}", r.sun_speed_rpm),
                    linear_cell(r),
                    r.mode.to_string(),
                    r.harmonic.to_string(),
                    format!("{:.2}", r.frequency_hz),
                    r.class.as_str().to_string(),
                    format!("{:.1} %", 100.0 * r.response_share),
                    balance,
                    balance_loss,
                    peak,
                    curve.to_string(),
                    p.difference
                        .map_or("–".into(), |d| format!("{:+.2} %", 100.0 * d)),
                    format!("{:.2}", r.opening),
                    format!("{:.1} %", 100.0 * p.contact_loss_max),
                    format!("{} of {}", p.nonperiodic_runs, p.window_runs),
                    "simulation".into(),
                ],
                p.found,
                "found",
                "missed",
            );
        }
    }
}

/// A prediction's balance cells: the balance's peak (rpm; `none` without one in the window,
/// `–` for a flexible ring, which has no balance) and its largest contact-loss share, with the
/// count of the window's speeds without a periodic orbit.
fn balance_cells(p: &verify::PredictionCheck) -> (String, String) {
    if p.balance_contact_loss.is_nan() {
        return ("–".into(), "–".into());
    }
    let peak = p
        .balance_peak
        .as_ref()
        .map_or("none".into(), |k| format!("{:.2}", k.sun_speed_rpm));
    let loss = format!("{:.1} %", 100.0 * p.balance_contact_loss);
    let loss = match p.balance_failed {
        0 => loss,
        k => format!("{loss} ({k} without orbit)"),
    };
    (peak, loss)
}

/// §4.1's second table: each simulated peak and the prediction near it.
fn peak_rows(t: &mut Table, runs: &[verify::Verification]) {
    t.text("\n");
    t.header(&[
        "N",
        "ring",
        "curve",
        "simulated peak (rpm)",
        "share of curve maximum",
        "nearest prediction (rpm)",
        "its response",
        "source",
        "status",
    ]);
    for v in runs {
        for k in &v.peaks {
            t.measure(
                &[
                    v.planets.to_string(),
                    v.ring.to_string(),
                    k.peak.curve.to_string(),
                    format!("{:.2}", k.peak.sun_speed_rpm),
                    format!("{:.1} %", 100.0 * k.peak.share),
                    k.nearest_rpm.map_or("none".into(), |x| {
                        let at = k.nearest_at.map_or("", |a| a.as_str());
                        format!("{x:.2} ({at})")
                    }),
                    k.nearest_share
                        .map_or("–".into(), |x| format!("{:.1} %", 100.0 * x)),
                    "simulation".into(),
                ],
                k.matched,
                "matched",
                "unmatched",
            );
        }
    }
}

/// §4.1's counts of found predictions and matched peaks.
fn verification_summary(t: &mut Table, runs: &[verify::Verification]) {
    let count = |f: &dyn Fn(&verify::Verification) -> (usize, usize)| {
        runs.iter()
            .map(f)
            .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    };
    let (found, predicted) = count(&|v| {
        let n = v.predictions.iter().filter(|p| p.found).count();
        (n, v.predictions.len())
    });
    let (matched, peaks) =
        count(&|v| (v.peaks.iter().filter(|k| k.matched).count(), v.peaks.len()));
    let (missed_nonlinear, missed) = count(&|v| {
        let missed = v.predictions.iter().filter(|p| !p.found);
        let nonlinear = missed.clone().filter(|p| p.contact_loss_max > 0.0).count();
        (nonlinear, missed.count())
    });
    let (opened, forecast) = count(&|v| {
        let open = v
            .predictions
            .iter()
            .filter(|p| p.prediction.contact_loss_predicted());
        let lost = open.clone().filter(|p| p.contact_loss_max > 0.0).count();
        (lost, open.count())
    });
    let (linear_found, linear) = count(&|v| {
        let linear = v.predictions.iter().filter(|p| p.contact_loss_max == 0.0);
        (linear.clone().filter(|p| p.found).count(), linear.count())
    });
    let (missed_nonperiodic, _) = count(&|v| {
        let missed = v.predictions.iter().filter(|p| !p.found);
        (missed.filter(|p| p.nonperiodic_runs > 0).count(), 0)
    });
    let checked = |at: verify::CheckedAt| {
        count(&|v| {
            let used = v.predictions.iter().filter(|p| p.checked_at == at);
            (used.clone().filter(|p| p.found).count(), used.count())
        })
    };
    let (balance_found, balance_used) = checked(verify::CheckedAt::Balance);
    let (linear_peak_found, linear_peak_used) = checked(verify::CheckedAt::LinearPeak);
    let (absent, _) = count(&|v| {
        let n = v
            .predictions
            .iter()
            .filter(|p| {
                p.peak.is_none()
                    && p.prediction.distinct == Some(false)
                    && p.prediction.linear_peak.is_none()
            })
            .count();
        (n, 0)
    });
    let (unforecast, lost) = count(&|v| {
        let lost = v.predictions.iter().filter(|p| p.contact_loss_max > 0.0);
        let closed = lost
            .clone()
            .filter(|p| !p.prediction.contact_loss_predicted())
            .count();
        (closed, lost.count())
    });
    t.text(&format!(
        "\nFound: {found} of {predicted} predictions; matched: {matched} of {peaks} simulated \
         peaks. Of the {missed} missed predictions, {missed_nonlinear} have contact loss in \
         their window, {missed_nonperiodic} a quasi-periodic or chaotic orbit at some speed of \
         it (no periodic prediction, linear or balanced, describes those runs); {absent} are \
         rows the map marks as merged with no linear peak within ±4 % (no peak of their own is \
         predicted) where the simulation has none either. The target is every row. These rows measure this code's prediction \
         against its own simulation (no published value), so they are not counted among the \
         checks. In the linear regime (no contact loss in the window) {linear_found} of \
         {linear} predictions are found. The balance's peak is the speed checked for \
         {balance_used} rows, {balance_found} of them found; the linear peak for \
         {linear_peak_used} merged rows, {linear_peak_found} of them found.\n\n\
         Contact loss forecast: of the {forecast} predictions whose opening is ≥ 1, {opened} \
         lose contact in the simulation; of the {lost} that lose contact, {unforecast} have an \
         opening below 1 (the linear response leaves out the stiffness fluctuation acting on the \
         dynamic response and the softening itself, so it under-reads the swing).\n\n"
    ));
}

/// Nodal diameters of a paper mode type ("3ND" → 3; None for nodal circles and couplings),
/// from the Table 2 classification.
fn nodal_diameters(mode: &str) -> Option<u32> {
    reference::published()
        .paper
        .table2
        .lowest(mode)
        .and_then(|m| m.nodal_diameters)
}

fn in_phase_modal(n: usize, rpm: f64) -> Result<(System, RunOutput), ValidationError> {
    let sys = paper(&[
        ("planets.count", n.to_string()),
        ("planets.phasing", s("in-phase")),
        ("planets.enforce_assembly", "false".into()),
        ("operating.sun_speed_rpm", format!("{rpm:?}")),
        ("ring.model", s("modal")),
    ]);
    let out = run::simulate(&sys, &OutputOptions::default(), &Caches::new()).map_err(|e| {
        ValidationError::Run {
            what: format!("Table 5, N = {n}, {rpm} rpm"),
            source: e,
        }
    })?;
    Ok((sys, out))
}

/// One Table 5 cell computed: (row, planets, `rim_fluct_p2p_m` in mm (×1000), RMS of the row's ND pair).
type Table5Run = (usize, usize, f64, f64);

fn table5(t: &mut Table) -> Result<(), ValidationError> {
    let table5 = &reference::published().paper.table5;
    let jobs: Vec<(usize, usize)> = (0..table5.rows.len())
        .flat_map(|i| table5.planets.into_iter().map(move |n| (i, n)))
        .collect();
    let runs: Vec<Table5Run> = jobs
        .par_iter()
        .map(|&(i, n)| {
            let row = &table5.rows[i];
            let (sys, out) = in_phase_modal(n, row.speed_rpm)?;
            let pair =
                nodal_diameters(&row.mode).map_or(f64::NAN, |m| checks::nd_pair_rms(&sys, &out, m));
            Ok((i, n, 1e3 * out.f64("rim_fluct_p2p_m"), pair))
        })
        .collect::<Result<_, ValidationError>>()?;
    t.text(
        "## 5. The paper's Table 5: rim fluctuation at the resonance speeds\n\n\
         In-phase meshing (the paper's assumption), equal spacing forced for N = 4 (as the \
         paper did), the shipped modal set (Table 2 frequencies, thin-ring shapes and masses: \
         docs/RING.md §1.3), rim probe at 0°, at the paper-convention speeds. `rim_fluct_p2p_m` \
         shown in mm (peak-to-peak after removing the quasi-static planet-pass part). Command per \
         cell: `gearsweep simulate sweeps/systems/paper-l-ring.toml --speed-rpm RPM --planets N \
         --set ring.model='\"modal\"' --set planets.phasing='\"in-phase\"' --set \
         planets.enforce_assembly=false --json`.\n\n\
         The paper's values cannot be matched in size (its FE ring and its amplitude definition \
         are not available; our modal masses are thin-rim estimates), so the amplitudes are \
         listed without a verdict.\n\n",
    );
    table5_amplitudes(t, table5, &runs);
    table5_pattern(t, table5, &runs);
    Ok(())
}

fn table5_cell(runs: &[Table5Run], i: usize, n: usize) -> (f64, f64) {
    runs.iter()
        .find(|r| r.0 == i && r.1 == n)
        .map_or((f64::NAN, f64::NAN), |r| (r.2, r.3))
}

fn table5_amplitudes(t: &mut Table, table5: &reference::Table5, runs: &[Table5Run]) {
    t.header(&[
        "type",
        "speed (rpm)",
        "paper N=3",
        "ours N=3",
        "paper N=4",
        "ours N=4",
        "paper N=5",
        "ours N=5",
    ]);
    for (i, row) in table5.rows.iter().enumerate() {
        let mut cells = vec![row.mode.clone(), format!("{:.2}", row.speed_rpm)];
        for (j, n) in table5.planets.into_iter().enumerate() {
            cells.push(format!("{:.4}", row.amplitude_mm[j]));
            cells.push(format!("{:.4}", table5_cell(runs, i, n).0));
        }
        t.info(&cells);
    }
}

/// The Table 5 pattern: which of the 1–5 ND pairs responds most, ours (modal RMS) against
/// the paper's (largest rim amplitude of the ND rows).
fn table5_pattern(t: &mut Table, table5: &reference::Table5, runs: &[Table5Run]) {
    t.text(
        "\n**The pattern** the paper's Table 5 shows (and its §3.5 states): for N planets the \
         N-nodal-diameter pair responds most, of the 1–5 ND pairs each at its own speed. We \
         compare the pairs' modal response (RMS of the twin modal coordinates, m), since the rim \
         probe also sums the nodal-circle and coupling modes that every N loads:\n\n",
    );
    t.header(&[
        "N",
        "1ND",
        "2ND",
        "3ND",
        "4ND",
        "5ND",
        "largest",
        "paper's largest",
        "source",
        "status",
    ]);
    // Row index of the m-ND pair, m = 1..=5.
    let nd_rows: Vec<(u32, usize)> = (1..=5u32)
        .filter_map(|m| {
            table5
                .rows
                .iter()
                .position(|r| nodal_diameters(&r.mode) == Some(m))
                .map(|i| (m, i))
        })
        .collect();
    let largest = |v: &[(u32, f64)]| {
        v.iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0, |p| p.0)
    };
    for (j, n) in table5.planets.into_iter().enumerate() {
        let pairs: Vec<(u32, f64)> = nd_rows
            .iter()
            .map(|&(m, i)| (m, table5_cell(runs, i, n).1))
            .collect();
        let paper: Vec<(u32, f64)> = nd_rows
            .iter()
            .map(|&(m, i)| (m, table5.rows[i].amplitude_mm[j]))
            .collect();
        let (best, paper_best) = (largest(&pairs), largest(&paper));
        let top = pairs.iter().fold(0.0f64, |m, p| m.max(p.1));
        let mut cells = vec![n.to_string()];
        // Pairs the in-phase loading cannot reach respond at round-off (≈ 1e-15 of the loaded
        // pair): printed as 0 so the document does not depend on the last bits.
        cells.extend(pairs.iter().map(|p| {
            if p.1 <= 1e-9 * top {
                "0 (round-off)".to_string()
            } else {
                format!("{:.3e}", p.1)
            }
        }));
        cells.push(format!("{best}ND"));
        cells.push(format!("{paper_best}ND"));
        cells.push(table5.source.clone());
        t.check(&cells, best == paper_best);
    }
    t.text(
        "\nWhere the rim amplitudes differ from the paper's pattern (the N-ND row is not the \
         largest rim fluctuation for N = 4 and 5): with in-phase planets only orders \
         m ≡ 0 (mod N) are loaded at all, at the fixed-frame frequencies (l z_r ± m) f_carrier \
         (§10; docs/RING.md), so at the paper-convention speed the N-ND mode sits between its \
         two moving-load resonances, while other loaded orders (0, N, 2N) respond near their \
         own lines; and the probe sums all modes. The paper's non-zero amplitudes for orders \
         that symmetric in-phase loading cannot excite point to asymmetry in its FE ring or \
         planet layout that a table of ideal cos/sin twins does not have.\n\n",
    );
}

fn fig8(t: &mut Table) -> Result<(), ValidationError> {
    let f8 = &reference::published().paper.fig8;
    let (_, z_r) = paper_teeth();
    let n = f8.planets as u32;
    let (lo, hi, period, bin) = fig8_beat(n, f8.sun_speed_rpm, z_r)?;
    // Moving mesh points: two travelling components at (z_r ± N) f_carrier beat with period
    // z_r/(2N) mesh cycles.
    let period_want = f64::from(z_r) / (2.0 * f64::from(n));
    let tol = f8.period_tolerance_mesh_cycles;
    t.text(&format!(
        "## 6. The paper's Fig. 8: the moving-load beat at {rpm} rpm\n\n\
         N = {n}, in-phase meshing, flexible ring, rim probe at 0° (`post::checks::rim_beat`). \
         Two travelling components at (z_r ± {n}) f_carrier beat with period z_r/(2·{n}) = \
         {period_want:.1} mesh cycles (the paper: \"about {paper:.0} meshing cycles\", {nodes} \
         nodes per carrier revolution). Line tolerance one spectral bin; period ±{tol} mesh \
         cycles.\n\n",
        rpm = f8.sun_speed_rpm,
        paper = f8.envelope_period_mesh_cycles,
        nodes = f8.nodes_per_carrier_revolution,
    ));
    t.header(&[
        "quantity",
        "expected",
        "gearsweep",
        "tolerance",
        "source",
        "status",
    ]);
    let (lo_want, hi_want) = (f64::from(z_r - n), f64::from(z_r + n));
    t.check(
        &[
            "lower of the two largest lines near f_mesh (carrier orders)".into(),
            format!("{lo_want} (z_r − {n})"),
            format!("{lo:.2}"),
            format!("±{bin:.2}"),
            f8.source.clone(),
        ],
        (lo - lo_want).abs() <= bin + 1e-9,
    );
    t.check(
        &[
            "upper of the two largest lines (carrier orders)".into(),
            format!("{hi_want} (z_r + {n})"),
            format!("{hi:.2}"),
            format!("±{bin:.2}"),
            f8.source.clone(),
        ],
        (hi - hi_want).abs() <= bin + 1e-9,
    );
    t.check(
        &[
            "envelope period (mesh cycles)".into(),
            format!("{period_want:.1}"),
            format!("{period:.3}"),
            format!("±{tol}"),
            f8.source.clone(),
        ],
        (period - period_want).abs() <= tol,
    );
    t.text("\n");
    Ok(())
}

/// The rim beat of the paper set with `n` in-phase planets and the flexible ring at `rpm`
/// ([`checks::rim_beat`]): the lower and upper of its two largest lines near f_mesh and the
/// envelope period (carrier orders, mesh cycles) and the spectral bin (carrier orders); NaN
/// lines and period without a beat.
fn fig8_beat(n: u32, rpm: f64, z_r: u32) -> Result<(f64, f64, f64, f64), ValidationError> {
    let sys = paper(&[
        ("planets.count", n.to_string()),
        ("planets.phasing", s("in-phase")),
        ("operating.sun_speed_rpm", format!("{rpm:?}")),
        ("ring.model", s("modal")),
    ]);
    let solved = solve(&sys, &Caches::new()).map_err(|e| ValidationError::Run {
        what: "Fig. 8".into(),
        source: e.into(),
    })?;
    let kin = sys.kinematics().expect("paper set has kinematics");
    let beat = checks::rim_beat(&solved, kin.f_mesh, kin.f_carrier, z_r);
    Ok(beat.map_or((f64::NAN, f64::NAN, f64::NAN, 0.0), |b| {
        (
            b.top_orders[0],
            b.top_orders[1],
            b.envelope_period_mesh_cycles,
            b.bin_orders,
        )
    }))
}

fn static_limit(t: &mut Table) -> Result<(), ValidationError> {
    // The rated torque in place of the power, so that 10 rpm keeps the load (the paper's
    // Table 1: T = P/ω = 25 048 N·m at 1128 rpm).
    let text = PAPER_L_RING_TOML.replace(
        "power_kw = 2958.8           # Table 1 -> T_s = 25 048 N m",
        "sun_torque_nm = 25048.3",
    );
    let sys = paper_text(&text, &[("operating.sun_speed_rpm", "10.0".into())]);
    let out = run::simulate(&sys, &OutputOptions::default(), &Caches::new()).map_err(|e| {
        ValidationError::Run {
            what: "static limit".into(),
            source: e,
        }
    })?;
    let rb = sys.gears().as_ref().map_or(f64::NAN, |g| g.sun.base);
    let f_static = 25048.3 / (3.0 * rb);
    t.text(
        "## 7. Static limit and torque balance\n\n\
         Paper set, N = 3, no errors, 10 rpm, T_s = 25 048.3 N·m: in the static limit the mean \
         mesh force of every planet tends to T_s/(N r_b,s) (statics of equally loaded planets), \
         the dynamic factor to 1, the load-sharing coefficient to 1.\n\n",
    );
    t.header(&[
        "quantity",
        "expected",
        "gearsweep",
        "difference",
        "tolerance",
        "source",
        "status",
    ]);
    for key in ["sun_force_mean_n", "ring_force_mean_n"] {
        if let Some(Value::ListF64(v)) = out.metric(key) {
            for (p, f) in v.iter().enumerate() {
                t.check(
                    &[
                        format!("{key}, planet {}", p + 1),
                        format!("{f_static:.1} N"),
                        format!("{f:.1} N"),
                        pct(*f, f_static),
                        "±0.5 %".into(),
                        "statics".into(),
                    ],
                    rel(*f, f_static) <= 5e-3,
                );
            }
        }
    }
    for key in ["dynamic_factor_sun", "dynamic_factor_ring"] {
        let d = out.f64(key);
        t.check(
            &[
                key.into(),
                "1".into(),
                format!("{d:.5}"),
                format!("{:+.5}", d - 1.0),
                "[−0.005, +0.02)".into(),
                "static limit".into(),
            ],
            (1.0 - 5e-3..1.02).contains(&d),
        );
    }
    for key in ["load_sharing_sun_max", "load_sharing_ring_max"] {
        let d = out.f64(key);
        t.check(
            &[
                key.into(),
                "1".into(),
                format!("{d:.6}"),
                format!("{:+.6}", d - 1.0),
                "±1e-3".into(),
                "static limit".into(),
            ],
            (d - 1.0).abs() <= 1e-3,
        );
    }
    t.text("\n");
    Ok(())
}

fn linear(t: &mut Table) -> Result<(), ValidationError> {
    let base = paper(&[("mesh.time_varying", s("iso"))]);
    let modes =
        modal::analyse(&LumpedModel::new(&base), 0.0).map_err(|e| ValidationError::Modal {
            what: "linear check".into(),
            source: e,
        })?;
    let near_mode = modes
        .groups
        .iter()
        .find(|g| g.class == modal::ModeClass::Rotational && g.frequency_hz > 300.0)
        .map_or(371.2, |g| g.frequency_hz);
    let amp_um = 0.5;
    let freqs = [150.0, near_mode, 600.0, 1000.0, 2000.0];
    let res: Vec<checks::HarmonicCheck> = freqs
        .par_iter()
        .map(|&f_mesh| {
            let (z_s, z_r) = paper_teeth();
            let rpm = 60.0 * f_mesh * f64::from(z_s + z_r) / f64::from(z_s * z_r);
            let sys = paper(&[
                ("mesh.time_varying", s("iso")),
                ("operating.sun_speed_rpm", format!("{rpm:?}")),
                ("errors.sun_mesh.amplitude_um", format!("[{amp_um}]")),
                ("solver.transient_decay", "1e-6".into()),
            ]);
            checks::harmonic_response(&sys, &Caches::new()).map_err(|e| ValidationError::Run {
                what: format!("linear check at {f_mesh} Hz"),
                source: e,
            })
        })
        .collect::<Result<_, _>>()?;
    t.text(
        "## 8. Linear time-invariant case against the frequency-domain solution\n\n\
         Constant (ISO) mesh stiffness, a harmonic transmission error of 0.5 µm at f_mesh on the \
         sun meshes: the steady amplitude of the first sun–planet mesh force from the time \
         integration against (K − ω²M + iωC) X = F (`post::checks::harmonic_response`). The \
         second frequency sits on a rotational mode. Tolerance 0.5 %.\n\n",
    );
    t.header(&[
        "f_mesh (Hz)",
        "frequency domain (N)",
        "time domain (N)",
        "difference",
        "source",
        "status",
    ]);
    for c in res {
        t.check(
            &[
                format!("{:.2}", c.f_mesh),
                format!("{:.4}", c.frequency_domain),
                format!("{:.4}", c.time_domain),
                pct(c.time_domain, c.frequency_domain),
                "frequency domain".into(),
            ],
            rel(c.time_domain, c.frequency_domain) <= 5e-3,
        );
    }
    t.text("\n");
    Ok(())
}

fn convergence(t: &mut Table) -> Result<(), ValidationError> {
    let keys = [
        "rms_rel_acc_sun_mean_m_s2",
        "rms_rel_acc_sun_max_m_s2",
        "rms_rel_acc_ring_mean_m_s2",
        "rms_rel_acc_ring_max_m_s2",
    ];
    let speeds = [500.0, 1128.0, 3000.0, 7000.0];
    let jobs: Vec<(f64, bool)> = speeds
        .iter()
        .flat_map(|&r| [(r, false), (r, true)])
        .collect();
    let outs: Vec<RunOutput> = jobs
        .par_iter()
        .map(|&(rpm, fine)| {
            let mut sets = vec![("operating.sun_speed_rpm", format!("{rpm:?}"))];
            if fine {
                sets.push(("solver.steps_per_mesh_cycle", "128".into()));
                sets.push(("solver.steps_per_mode_period", "16".into()));
            }
            run::simulate(&paper(&sets), &OutputOptions::default(), &Caches::new()).map_err(|e| {
                ValidationError::Run {
                    what: format!("convergence at {rpm} rpm"),
                    source: e,
                }
            })
        })
        .collect::<Result<_, _>>()?;
    t.text(
        "## 9. Step-size convergence\n\n\
         Paper set, N = 3, rigid ring, default accuracy against half the step (steps per mesh \
         cycle 64 → 128, per mode period 8 → 16): every RMS metric of a periodic orbit changes \
         by less than 1 %; of a quasi-periodic or chaotic one under contact loss (7000 rpm) by \
         less than 1.5 %, where the half step is converged to 0.2 % (docs/SOLVER.md).\n\n",
    );
    t.header(&[
        "rpm",
        "orbit",
        "metric",
        "default step (m/s²)",
        "half step (m/s²)",
        "change",
        "source",
        "status",
    ]);
    for (i, rpm) in speeds.iter().enumerate() {
        let (a, b) = (&outs[2 * i], &outs[2 * i + 1]);
        let orbit = match a.metric("orbit") {
            Some(crate::post::record::Value::Str(s)) => s.clone(),
            _ => "-".into(),
        };
        let tol = if orbit == "periodic" { 0.01 } else { 0.015 };
        for k in keys {
            let (x, y) = (a.f64(k), b.f64(k));
            t.check(
                &[
                    format!("{rpm}"),
                    orbit.clone(),
                    k.into(),
                    format!("{x:.2}"),
                    format!("{y:.2}"),
                    pct(x, y),
                    "step halving".into(),
                ],
                rel(x, y) < tol,
            );
        }
    }
    t.text("\n");
    Ok(())
}

/// A round-off-level quantity as a bound, so the document does not depend on its last bits.
fn forbidden(v: f64) -> String {
    if v <= 1e-12 {
        "< 1e-12".to_string()
    } else {
        format!("{v:.1e}")
    }
}

fn selection(t: &mut Table) -> Result<(), ValidationError> {
    t.text(
        "## 10. Selection rules\n\n\
         Relative modal forces of the excitations the rules forbid must vanish to round-off \
         (≤ 1e-9), and the allowed ones must not (> 1e-3). Rigid ring ([Parker 2000]): the \
         l-th mesh harmonic, l = 1..5, on every lumped mode of the Lin & Parker set, allowed \
         class by k = (l z_s) mod N. Elastic ring (the mesh phases of [Parker & Lin 2004] with \
         mesh points moving with the carrier; docs/RING.md): the l-th harmonic, l = 0..3, on \
         every ring mode of the paper set at carrier order l z_r ± m; allowed iff \
         (l z_r ± m) ≡ 0 (mod N) with tooth-count phasing, m ≡ 0 (mod N) in phase \
         (`post::checks`).\n\n",
    );
    t.header(&[
        "case",
        "combinations (forbidden)",
        "largest forbidden",
        "largest allowed",
        "source",
        "status",
    ]);
    for (n, zs, zr) in [(3usize, 48u32, 162u32), (5, 48, 162), (4, 49, 163)] {
        let sys = samples::lin_parker_1999(n);
        let sel = checks::rigid_selection(&sys, zs, zr, 5).map_err(|e| ValidationError::Modal {
            what: format!("rigid selection N = {n}"),
            source: e,
        })?;
        t.check(
            &[
                format!("rigid ring, N = {n}, z_s = {zs}, z_r = {zr}"),
                format!("{} ({})", sel.cases, sel.forbidden_cases),
                forbidden(sel.max_forbidden),
                format!("{:.3}", sel.max_allowed),
                "[Parker 2000]".into(),
            ],
            sel.max_forbidden <= 1e-9 && sel.max_allowed > 1e-3,
        );
    }
    for phasing in ["tooth-count", "in-phase"] {
        for n in [3usize, 4, 5] {
            let sys = paper(&[
                ("planets.count", n.to_string()),
                ("planets.phasing", s(phasing)),
                ("planets.enforce_assembly", "false".into()),
                ("ring.model", s("modal")),
            ]);
            let sel = checks::elastic_selection(&sys, paper_teeth().1, 3, &Caches::new()).map_err(
                |e| ValidationError::Run {
                    what: format!("elastic selection N = {n}"),
                    source: e,
                },
            )?;
            t.check(
                &[
                    format!("elastic ring, {phasing}, N = {n}"),
                    format!("{} ({})", sel.cases, sel.forbidden_cases),
                    forbidden(sel.max_forbidden),
                    format!("{:.3}", sel.max_allowed),
                    "[Parker & Lin 2004]".into(),
                ],
                sel.max_forbidden <= 1e-9 && sel.max_allowed > 1e-3,
            );
        }
    }
    t.text("\n");
    Ok(())
}

/// The tolerance of the fitted ring's RMS deviation over Table 2 (the acceptance of the
/// reconstruction, docs/RING.md §7.2).
const FITTED_RMS_TOLERANCE: f64 = 0.02;

/// (harmonic, rank) pairs as docs/RING.md §7.1 writes them: m with a prime per rank.
fn pattern_text(p: &[(u32, usize)]) -> String {
    p.iter()
        .map(|&(m, r)| format!("{m}{}", "'".repeat(r)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The shipped fitted ring's FE modes (modal ring, fresh cache) against Table 2.
fn fitted_comparison() -> crate::model::ring_fit::Comparison {
    let sys = System::from_toml_str_with_sets(
        "sweeps/systems/paper-l-ring-fitted.toml",
        samples::PAPER_L_RING_FITTED_TOML,
        &[("ring.model".to_string(), s("modal"))],
        &samples::embedded,
    )
    .expect("shipped fitted system is valid");
    let fe = sys
        .ring_body()
        .fe_modes
        .clone()
        .expect("the fitted system has structure modes");
    let paper = &reference::published().paper;
    let targets =
        crate::model::ring_fit::targets(&paper.table2.modes).expect("Table 2 gives the targets");
    crate::model::ring_fit::compare(&fe, &targets)
}

/// §12's per-mode rows.
fn fitted_rows(t: &mut Table, c: &crate::model::ring_fit::Comparison) {
    t.header(&[
        "order",
        "mode",
        "m",
        "rank",
        "paper (Hz)",
        "FE (Hz)",
        "deviation",
        "FE class",
    ]);
    for r in &c.residuals {
        let class = r.fe_class.map_or("–".to_string(), |k| {
            serde_json::to_string(&k)
                .unwrap_or_default()
                .replace('"', "")
        });
        t.info(&[
            r.target.order.to_string(),
            r.target.mode.clone(),
            r.target.harmonic.to_string(),
            r.target.rank.to_string(),
            format!("{:.2}", r.target.frequency_hz),
            r.fe_hz.map_or("–".into(), |f| format!("{f:.2}")),
            r.deviation
                .map_or("–".into(), |d| format!("{:+.2} %", 100.0 * d)),
            class,
        ]);
    }
}

/// §12: the shipped reconstruction of the paper's ring (its `[ring.structure]`, the built-in
/// FE at its default mesh) against Table 2: per mode the deviation, then the RMS and the
/// family/doublet pattern as checks.
fn fitted_ring(t: &mut Table) {
    t.text(
        "## 12. The reconstructed paper ring against Table 2

\
         `gearsweep ring-fit sweeps/systems/paper-l-ring-fitted.toml --max-iterations 0` \
         (`model::ring_fit`, docs/RING.md §7): the built-in FE modes of the shipped ring \
         structure (rim, axial web and radial flange held on one bolt circle; fitted by least \
         squares on its dimensions) against the paper's Table 2, each Table 2 mode matched to \
         the FE mode of its harmonic and rank. Checks: the RMS deviation over the 20 modes \
         within 2 %, and the first 20 FE modes in Table 2's order of families with its doublets \
         and singles.\n\n",
    );
    let c = fitted_comparison();
    fitted_rows(t, &c);
    t.text("\n");
    t.header(&[
        "quantity",
        "paper",
        "gearsweep",
        "tolerance",
        "source",
        "status",
    ]);
    t.check(
        &[
            "RMS deviation over the 20 modes".into(),
            "0".into(),
            format!("{:.2} %", 100.0 * c.rms),
            format!("≤ {:.0} %", 100.0 * FITTED_RMS_TOLERANCE),
            "paper Table 2".into(),
        ],
        c.rms <= FITTED_RMS_TOLERANCE,
    );
    t.check(
        &[
            "order of families, doublets and singles".into(),
            pattern_text(&c.pattern_paper),
            pattern_text(&c.pattern_fe),
            "equal".into(),
            "paper Table 2".into(),
        ],
        c.pattern_matches(),
    );
    t.text("\n");
}

/// §14's cases: (ring, sun speed in rpm); "rigid" is the paper set's rigid ring, the other
/// the fitted ring's modal ring.
const BALANCE_CASES: [(&str, f64); 5] = [
    ("rigid", 1128.0),
    ("rigid", 2780.0),
    ("rigid", 5612.0),
    ("fitted, modal", 1128.0),
    ("fitted, modal", 6000.0),
];

/// §14's comparisons, one per [`BALANCE_CASES`] entry, in parallel.
fn balance_rows() -> Result<Vec<checks::BalanceCheck>, ValidationError> {
    BALANCE_CASES
        .par_iter()
        .map(|&(ring, rpm)| {
            let speed = format!("{rpm:?}");
            let sys = if ring == "rigid" {
                paper(&[
                    ("ring.model", s("rigid")),
                    ("operating.sun_speed_rpm", speed),
                ])
            } else {
                paper_text(
                    samples::PAPER_L_RING_FITTED_TOML,
                    &[
                        ("ring.model", s("modal")),
                        ("operating.sun_speed_rpm", speed),
                    ],
                )
            };
            checks::balance_against_integration(&sys, &Caches::new()).map_err(|e| {
                ValidationError::Run {
                    what: format!("harmonic balance, {ring} ring, {rpm} rpm"),
                    source: e,
                }
            })
        })
        .collect()
}

/// §14: the harmonic balance against the time integration of the same equations: the rigid
/// paper set and the fitted flexible ring (carrier frame), with and without contact loss.
fn balance(t: &mut Table) -> Result<(), ValidationError> {
    t.text(
        "## 14. Harmonic balance against the time integration\n\n\
         The periodic orbit of the full nonlinear mesh law by harmonic balance \
         (`solve::balance`: 12 mesh harmonics, the mesh forces on 512 samples per cycle, Newton \
         from the static equilibrium; docs/SOLVER.md) against the time integration of the same \
         equations at the default step (`post::checks::balance_against_integration`): N = 3, \
         fixed torque; the rigid paper set, and the reconstructed ring \
         (`sweeps/systems/paper-l-ring-fitted.toml`, `ring.model = \"modal\"`) whose built-in FE \
         modes come in exact twins, balanced in the carrier frame against the fixed-frame \
         integration with moving contact points. Mean RMS relative acceleration of each mesh \
         type, the largest difference of a single mesh, and the share of the cycle in which a \
         mesh of the type is out of contact. Tolerance: 0.6 % on every mesh (the integration's \
         step error, §9), 0.03 on the contact-loss shares.\n\n",
    );
    t.header(&[
        "ring",
        "rpm",
        "sun: balance (m/s²)",
        "sun: integration (m/s²)",
        "ring: balance (m/s²)",
        "ring: integration (m/s²)",
        "largest mesh difference",
        "contact loss sun (balance / integration)",
        "contact loss ring (balance / integration)",
        "source",
        "status",
    ]);
    let cases = BALANCE_CASES;
    let rows = balance_rows()?;
    for ((ring, _), c) in cases.iter().zip(rows) {
        let loss = |k: usize| format!("{:.3} / {:.3}", c.balance_loss[k], c.integration_loss[k]);
        let ok = c.worst_mesh <= 6e-3
            && (0..2).all(|k| (c.balance_loss[k] - c.integration_loss[k]).abs() <= 0.03);
        t.check(
            &[
                (*ring).to_string(),
                format!("{:.0}", c.speed_rpm),
                format!("{:.1}", c.balance_rms[0]),
                format!("{:.1}", c.integration_rms[0]),
                format!("{:.1}", c.balance_rms[1]),
                format!("{:.1}", c.integration_rms[1]),
                format!("{:.3} %", 100.0 * c.worst_mesh),
                loss(0),
                loss(1),
                "same equations".into(),
            ],
            ok,
        );
    }
    t.text("\n");
    Ok(())
}

fn rigid_equals_modal(t: &mut Table) -> Result<(), ValidationError> {
    t.text(
        "## 11. Rigid model = flexible model with the ring modes removed\n\n\
         The coupled modal analysis (`solve::coupled`) of the paper set with no ring modes \
         against the lumped (Lin & Parker) analysis at the same carrier speed, constant mesh \
         stiffness: largest relative frequency difference, tolerance 1e-9.\n\n",
    );
    t.header(&[
        "N",
        "modes",
        "largest relative difference",
        "source",
        "status",
    ]);
    for n in [3usize, 5] {
        let sys = paper(&[
            ("planets.count", n.to_string()),
            ("mesh.time_varying", s("constant")),
        ]);
        let what = format!("rigid = modal, N = {n}");
        let d = equations(&sys, &Caches::new()).map_err(|e| ValidationError::Run {
            what: what.clone(),
            source: e.into(),
        })?;
        let c = coupled::analyse(&d).map_err(|e| ValidationError::Modal {
            what: what.clone(),
            source: e,
        })?;
        let omega = sys.kinematics().map_or(0.0, |k| k.omega_carrier);
        let r =
            modal::analyse(&LumpedModel::new(&sys), omega).map_err(|e| ValidationError::Modal {
                what: what.clone(),
                source: e,
            })?;
        let worst = c
            .iter()
            .zip(&r.modes)
            .map(|(x, y)| (x.frequency_hz - y.frequency_hz).abs() / y.frequency_hz.max(1.0))
            .fold(0.0f64, f64::max);
        t.check(
            &[
                n.to_string(),
                format!("{}", c.len()),
                forbidden(worst),
                "model identity".into(),
            ],
            c.len() == r.modes.len() && worst <= 1e-9,
        );
    }
    t.text("\n");
    Ok(())
}
