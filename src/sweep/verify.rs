//! Predicted resonances checked against the simulation (`gearsweep resonances SYSTEM --verify`,
//! the resonance table of docs/VALIDATION.md).
//!
//! Owns: [`verify`], [`Verification`] and its rows. The predicted speed of a row is its
//! carrier-frame speed ([`ForcedRow::carrier_speed_rpm`]). The predictions are the significant rows of
//! the modal-force map ([`ForcedMap`], docs/RING.md §2) inside a speed range (response ≥
//! [`SIGNIFICANT_SHARE`] of the largest inside the range); around each the
//! simulation is run on a geometric speed grid (relative step `step`, half-width `span`) by the
//! sweep engine ([`Plan`] with a sun-speed axis, every run through [`runner::run_one`], the same
//! isolation and metric contract as `gearsweep run`), at the system's own load law (the callers
//! pass `operating.load = "torque"` for the fixed-torque check). Two checks:
//!
//! 1. every significant prediction has a simulated peak (a local maximum of the rim fluctuation
//!    or of a mean RMS relative acceleration) within `tolerance` of its speed, or within two
//!    speed steps if that is wider;
//! 2. every simulated peak of those curves reaching [`PEAK_SHARE`] of the curve's maximum over
//!    the scanned speeds is matched, with the same tolerance, by a row of the map whose
//!    response is at least [`MATCH_SHARE`] of the largest.
//!
//! A peak's speed is the vertex of the parabola through the highest sample and its two
//! neighbours (sub-step resolution on a smooth resonance curve).
//!
//! **Nonlinear regime.** Where the meshes lose contact the peak leaves the linear map's speed.
//! Where the equations repeat every mesh cycle (a rigid ring, or a flexible ring whose modes
//! come in exact twins, in the carrier frame) the scan also runs the harmonic balance of the
//! full mesh law ([`crate::solve::balance`]) on the same speeds ([`balance_scan`]); where its
//! orbits lose contact in a prediction's window, the speed checked is the balance's peak
//! nearest the map's speed (the map's speed if the balance has no peak there), and the second
//! check matches against that speed too.

use std::fmt;
use std::fmt::Write as _;
use std::path::PathBuf;

use rayon::prelude::*;
use serde::Serialize;

use crate::model::lumped::MeshKind;
use crate::model::system::System;
use crate::post::orbit::OrbitKind;
use crate::post::peaks::{CURVE_NAMES, local_maxima, vertex};
use crate::post::record::{METRIC_COLUMNS, Value};
pub use crate::post::resonance_forces::predicted_rpm;
use crate::post::resonance_forces::{ForcedMap, ForcedRow, SIGNIFICANT_SHARE, fill_linear_peaks};
use crate::solve::balance;
use crate::solve::dynamics::SolveError;
use crate::solve::run::Caches;
use crate::source::SpecError;
use crate::sweep::plan::{Plan, ReadFile};
use crate::sweep::runner;

/// A simulated peak must reach this share of its curve's maximum to need a prediction.
pub const PEAK_SHARE: f64 = 0.2;

/// A map row matches a simulated peak only if its predicted response is at least this share of
/// the largest (rows below it are listed by the map but drive nothing visible).
pub const MATCH_SHARE: f64 = 0.01;

pub use crate::post::peaks::MIN_PROMINENCE;

/// The curves searched for peaks: (metric column, short name). The rim fluctuation exists for
/// a flexible ring only.
pub const CURVES: [(&str, &str); 3] = [
    ("rim_fluct_p2p_m", CURVE_NAMES[0]),
    ("rms_rel_acc_sun_mean_m_s2", CURVE_NAMES[1]),
    ("rms_rel_acc_ring_mean_m_s2", CURVE_NAMES[2]),
];

/// The contact-loss columns: a run whose meshes lose contact is in the nonlinear regime, where
/// a linear prediction need not hold (its peak bends with the mean stiffness lost).
pub const CONTACT_COLUMNS: [&str; 2] = ["contact_loss_sun", "contact_loss_ring"];

/// The orbit classes of a run that no periodic prediction describes.
pub const NONPERIODIC: [OrbitKind; 2] = [OrbitKind::QuasiPeriodic, OrbitKind::Chaotic];

/// Errors of a verification.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// The predictions could not be computed.
    #[error("resonance map: {0}")]
    Map(#[from] SolveError),
    /// The scan's sweep did not validate.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A scan run failed.
    #[error("simulation at {speed_rpm} rpm: {message}")]
    Run {
        /// Sun speed (rpm).
        speed_rpm: f64,
        /// The run's error.
        message: String,
    },
    /// The thread pool could not be built.
    #[error("cannot build the thread pool: {0}")]
    Pool(String),
    /// Nothing to verify.
    #[error("bad verification settings: {0}")]
    Settings(String),
}

/// How to scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Lowest predicted sun speed considered (rpm).
    pub from_rpm: f64,
    /// Highest predicted sun speed considered (rpm).
    pub to_rpm: f64,
    /// Half-width of the scan around each prediction, relative (0.15 = ±15 %); clipped to the
    /// range.
    pub span: f64,
    /// Relative speed step of the geometric grid (0.005 = 0.5 %).
    pub step: f64,
    /// Relative speed tolerance between a prediction and a peak (0.01).
    pub tolerance: f64,
    /// Highest mesh harmonic of the map.
    pub harmonics: u32,
    /// Worker threads.
    pub threads: usize,
}

/// The system file the scan's sweep names, and how to read it.
#[allow(missing_debug_implementations)]
pub struct ScanSource<'a> {
    /// Path of the system file relative to `dir`, as the generated sweep's `system` key.
    pub system: String,
    /// Folder of the system file.
    pub dir: PathBuf,
    /// Reads the system file and the files it names.
    pub read: &'a ReadFile<'a>,
    /// Key-path overrides (key, TOML value) of the `[set]` table, applied to every run.
    pub sets: Vec<(String, String)>,
}

/// One simulated peak.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimPeak {
    /// Curve (`rim`, `acc-sun`, `acc-ring`).
    pub curve: &'static str,
    /// Interpolated peak speed (rpm).
    pub sun_speed_rpm: f64,
    /// Highest sample of the peak (metric unit: m or m/s²).
    pub value: f64,
    /// `value` as a share of the curve's maximum over the scanned speeds.
    pub share: f64,
}

/// A significant prediction and the simulated peak nearest to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictionCheck {
    /// The prediction (a significant row of the map).
    pub prediction: ForcedRow,
    /// Nearest simulated peak of any curve in its scan window, if any.
    pub peak: Option<SimPeak>,
    /// Relative difference (peak − predicted)/predicted.
    pub difference: Option<f64>,
    /// Allowed |difference|: max(tolerance, 2 steps).
    pub allowed: f64,
    /// Whether the peak lies within `allowed`.
    pub found: bool,
    /// Largest contact-loss fraction of the scanned runs inside the prediction's window (0..=1:
    /// 0 means every mesh kept contact at every speed there, so the linear map applies).
    pub contact_loss_max: f64,
    /// The harmonic balance's peak nearest the map's speed in the window ([`balance_scan`];
    /// mesh-periodic equations only), if the balance has one.
    pub balance_peak: Option<SimPeak>,
    /// Largest contact-loss share of the balance's orbits in the window (NaN without a
    /// balance: equations that are not mesh-periodic).
    pub balance_contact_loss: f64,
    /// Speeds of the window at which the balance found no periodic orbit.
    pub balance_failed: usize,
    /// Runs of the window whose orbit the simulation classifies as not periodic
    /// (quasi-periodic or chaotic): there no periodic prediction, linear or balanced, describes
    /// the response.
    pub nonperiodic_runs: usize,
    /// Runs in the window.
    pub window_runs: usize,
    /// The speed checked (rpm): the balance's peak where its orbits lose contact in the
    /// window (the nonlinear regime, where the peak leaves the linear map's speed); else the
    /// peak of the map's linear response of all modes together where the row is no peak of its
    /// own there ([`ForcedRow::distinct`] false: it merges with a neighbour's resonance or sits
    /// on a background) and that response keeps the meshes closed (opening < 1, so it is the
    /// response to trust); else the map's carrier-frame speed.
    pub checked_rpm: f64,
    /// Which of those `checked_rpm` is.
    pub checked_at: CheckedAt,
}

/// The source of [`PredictionCheck::checked_rpm`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CheckedAt {
    /// The map's carrier-frame speed of the row.
    Map,
    /// The row's [`ForcedRow::linear_peak`].
    LinearPeak,
    /// The harmonic balance's peak.
    Balance,
}

impl CheckedAt {
    /// The name in the text table and the validation document.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Map => "map",
            Self::LinearPeak => "linear peak",
            Self::Balance => "balance",
        }
    }
}

/// A simulated peak above [`PEAK_SHARE`] and the prediction nearest to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakCheck {
    /// The peak.
    pub peak: SimPeak,
    /// Speed of the nearest prediction of a map row with response ≥ [`MATCH_SHARE`] (rpm; a
    /// significant row's [`PredictionCheck::checked_rpm`] or its balance peak, another row's
    /// predicted speed).
    pub nearest_rpm: Option<f64>,
    /// Mode number of that row.
    pub nearest_mode: Option<usize>,
    /// Its mesh harmonic.
    pub nearest_harmonic: Option<u32>,
    /// Its response share.
    pub nearest_share: Option<f64>,
    /// Which of that row's predictions `nearest_rpm` is: its checked speed
    /// ([`PredictionCheck::checked_at`], the map's speed for a row not checked) or the
    /// balance's peak of its window ([`PredictionCheck::balance_peak`]).
    pub nearest_at: Option<CheckedAt>,
    /// Whether it lies within the tolerance.
    pub matched: bool,
}

/// The result of a verification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// System name.
    pub system: String,
    /// Planet count.
    pub planets: usize,
    /// `rigid` or `modal`.
    pub ring: &'static str,
    /// Scan settings: range (rpm), span, step, tolerance.
    pub from_rpm: f64,
    /// Upper end of the range (rpm).
    pub to_rpm: f64,
    /// Half-width of each window (relative).
    pub span: f64,
    /// Relative speed step.
    pub step: f64,
    /// Relative tolerance.
    pub tolerance: f64,
    /// Simulated runs.
    pub runs: usize,
    /// Speeds simulated (rpm), ascending.
    pub speeds_rpm: Vec<f64>,
    /// Each curve's values at `speeds_rpm` (curve name, values; NaN where the metric is null).
    pub curves: Vec<(&'static str, Vec<f64>)>,
    /// Largest contact-loss fraction over the sun and ring meshes at each of `speeds_rpm`
    /// ([`CONTACT_COLUMNS`]; NaN where null).
    pub contact_loss: Vec<f64>,
    /// The simulated orbit's class at each of `speeds_rpm` (the `orbit` column: `periodic`,
    /// `quasi-periodic`, `chaotic`, …; empty where null).
    pub orbits: Vec<String>,
    /// Significant predictions and their peaks.
    pub predictions: Vec<PredictionCheck>,
    /// Simulated peaks above [`PEAK_SHARE`] and their predictions.
    pub peaks: Vec<PeakCheck>,
}

impl Verification {
    /// Significant predictions found in the simulation.
    pub fn found(&self) -> usize {
        self.predictions.iter().filter(|p| p.found).count()
    }

    /// Simulated peaks matched by a prediction.
    pub fn matched(&self) -> usize {
        self.peaks.iter().filter(|p| p.matched).count()
    }

    /// Whether every prediction was found and every peak matched.
    pub fn passed(&self) -> bool {
        self.found() == self.predictions.len() && self.matched() == self.peaks.len()
    }
}

/// Check the modal-force map of `sys` against the simulation of `src` (the same system; `sys`
/// gives the predictions, `src` the runs).
pub fn verify(
    sys: &System,
    src: &ScanSource<'_>,
    s: &Settings,
    caches: &Caches,
) -> Result<Verification, VerifyError> {
    check_settings(s)?;
    let map = ForcedMap::new(sys, s.harmonics, caches)?;
    let mut in_range = rows_in_range(&map, s);
    fill_linear_peaks(sys, s.harmonics, caches, &mut in_range)?;
    let significant: Vec<ForcedRow> = in_range.iter().filter(|r| r.significant).cloned().collect();
    let speeds = grid(&significant, s);
    let plan = if speeds.is_empty() {
        None
    } else {
        Some(scan_plan(src, &speeds)?)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(s.threads.max(1))
        .build()
        .map_err(|e| VerifyError::Pool(e.to_string()))?;
    let (curves, contact_loss, orbits) = simulate(plan.as_ref(), &speeds, &pool)?;
    let allowed = s.tolerance.max(2.0 * s.step);
    let segments = segments(&speeds, s.step);
    let all_peaks = peaks(&speeds, &curves, &segments);
    let balance = plan
        .as_ref()
        .and_then(|plan| balance_scan(plan, &segments, &pool));
    let scan = Scan {
        speeds: &speeds,
        contact_loss: &contact_loss,
        orbits: &orbits,
        peaks: &all_peaks,
        balance: balance.as_ref(),
        balance_peaks: balance
            .as_ref()
            .map(|b| peaks(&speeds, &b.curves, &segments))
            .unwrap_or_default(),
    };
    let predictions: Vec<PredictionCheck> = significant
        .into_iter()
        .map(|p| scan.check(p, s, allowed))
        .collect();
    let candidates = candidates(&in_range, &predictions);
    let peaks = all_peaks
        .iter()
        .filter(|p| p.share >= PEAK_SHARE)
        .map(|p| peak_check(p.clone(), &candidates, allowed))
        .collect();
    Ok(Verification {
        system: map.system.clone(),
        planets: map.planets,
        ring: map.ring,
        from_rpm: s.from_rpm,
        to_rpm: s.to_rpm,
        span: s.span,
        step: s.step,
        tolerance: s.tolerance,
        runs: speeds.len(),
        speeds_rpm: speeds,
        curves,
        contact_loss,
        orbits,
        predictions,
        peaks,
    })
}

/// The map's rows whose predicted speed lies in the range, with their response shares and
/// significance relative to the largest response inside the range.
fn rows_in_range(map: &ForcedMap, s: &Settings) -> Vec<ForcedRow> {
    let in_range: Vec<&ForcedRow> = map
        .resonances
        .iter()
        .filter(|r| (s.from_rpm..=s.to_rpm).contains(&predicted_rpm(r)))
        .collect();
    let rmax = in_range.iter().map(|r| r.response_m).fold(0.0, f64::max);
    in_range
        .into_iter()
        .map(|r| {
            let mut r = r.clone();
            r.response_share = if rmax > 0.0 { r.response_m / rmax } else { 0.0 };
            r.significant = r.response_share >= SIGNIFICANT_SHARE;
            if !r.significant {
                // The linear peak is a significant row's (ForcedRow::linear_peak).
                (r.linear_peak, r.distinct) = (None, None);
            }
            r
        })
        .collect()
}

/// A prediction a simulated peak may be matched by: a map row, its response share, the speed
/// (rpm) and which of the row's predictions that speed is.
type Candidate<'a> = (&'a ForcedRow, f64, f64, CheckedAt);

/// The predictions a simulated peak may be matched by, of the rows with response ≥
/// [`MATCH_SHARE`]: a checked row's [`PredictionCheck::checked_rpm`] and, where the balance
/// has one in its window and it is not that speed, its [`PredictionCheck::balance_peak`] (the
/// balance's periodic orbit carries the mesh stiffness cycle, which the linear map's mean
/// stiffness leaves out: a parametric peak is the balance's alone); another row's predicted
/// speed.
fn candidates<'a>(
    in_range: &'a [ForcedRow],
    predictions: &[PredictionCheck],
) -> Vec<Candidate<'a>> {
    let mut out = Vec::new();
    for r in in_range.iter().filter(|r| r.response_share >= MATCH_SHARE) {
        let check = predictions
            .iter()
            .find(|c| c.prediction.mode == r.mode && c.prediction.harmonic == r.harmonic);
        let Some(c) = check else {
            out.push((r, r.response_share, predicted_rpm(r), CheckedAt::Map));
            continue;
        };
        out.push((r, r.response_share, c.checked_rpm, c.checked_at));
        if let Some(b) = c.balance_peak.as_ref()
            && c.checked_at != CheckedAt::Balance
        {
            out.push((r, r.response_share, b.sun_speed_rpm, CheckedAt::Balance));
        }
    }
    out
}

/// What the scan gives per speed, for checking the predictions.
struct Scan<'a> {
    speeds: &'a [f64],
    contact_loss: &'a [f64],
    orbits: &'a [String],
    peaks: &'a [SimPeak],
    balance: Option<&'a Balanced>,
    balance_peaks: Vec<SimPeak>,
}

impl Scan<'_> {
    /// Whether `rpm` lies in the window ±span of `n`.
    fn inside(rpm: f64, n: f64, span: f64) -> bool {
        (rpm - n).abs() <= span * n
    }

    /// The check of prediction `p`: its window's contact loss, orbit classes and balance, and
    /// the simulated peak nearest the speed checked.
    fn check(&self, p: ForcedRow, s: &Settings, allowed: f64) -> PredictionCheck {
        let n = predicted_rpm(&p);
        let loss = window_max(self.speeds, self.contact_loss, n, s.span);
        let bal = self.balance.map(|b| BalanceWindow {
            peak: nearest(&self.balance_peaks, n, s.span),
            contact_loss: window_max(self.speeds, &b.contact_loss, n, s.span),
            failed: self
                .speeds
                .iter()
                .zip(&b.contact_loss)
                .filter(|(v, c)| Self::inside(**v, n, s.span) && c.is_nan())
                .count(),
        });
        let window: Vec<&String> = self
            .speeds
            .iter()
            .zip(self.orbits)
            .filter(|(v, _)| Self::inside(**v, n, s.span))
            .map(|(_, o)| o)
            .collect();
        let mut c = prediction_check(p, self.peaks, s, allowed, loss, bal);
        c.nonperiodic_runs = window
            .iter()
            .filter(|o| NONPERIODIC.iter().any(|k| k.as_str() == o.as_str()))
            .count();
        c.window_runs = window.len();
        c
    }
}

fn check_settings(s: &Settings) -> Result<(), VerifyError> {
    let bad = |m: String| Err(VerifyError::Settings(m));
    if !(s.from_rpm > 0.0 && s.to_rpm > s.from_rpm && s.to_rpm.is_finite()) {
        return bad(format!(
            "speed range {}..{} rpm: needs 0 < from < to",
            s.from_rpm, s.to_rpm
        ));
    }
    if !(s.span > 0.0 && s.span < 1.0) {
        return bad(format!("span {}: must lie in (0, 1)", s.span));
    }
    if !(s.step > 0.0 && s.step <= s.span) {
        return bad(format!("step {}: must lie in (0, span]", s.step));
    }
    if !(s.tolerance > 0.0 && s.tolerance < 1.0) {
        return bad(format!("tolerance {}: must lie in (0, 1)", s.tolerance));
    }
    Ok(())
}

/// The speeds of the scan: the points from_rpm·(1 + step)^k inside some prediction's window
/// [n(1 − span), n(1 + span)] ∩ [from, to], rounded to 0.01 rpm, ascending and distinct.
fn grid(predictions: &[ForcedRow], s: &Settings) -> Vec<f64> {
    let ratio = 1.0 + s.step;
    let count = ((s.to_rpm / s.from_rpm).ln() / ratio.ln()).floor() as i64;
    let mut out: Vec<f64> = (0..=count)
        .map(|k| s.from_rpm * ratio.powi(k as i32))
        .filter(|&v| {
            predictions.iter().any(|p| {
                let n = predicted_rpm(p);
                v >= n * (1.0 - s.span) && v <= n * (1.0 + s.span)
            })
        })
        .map(|v| (v * 100.0).round() / 100.0)
        .collect();
    out.dedup();
    out
}

/// Index ranges of `speeds` that are consecutive grid points (ratio ≤ 1 + 1.5 step): the
/// separate windows, where peaks are looked for.
fn segments(speeds: &[f64], step: f64) -> Vec<std::ops::Range<usize>> {
    let mut out: Vec<std::ops::Range<usize>> = Vec::new();
    for i in 0..speeds.len() {
        match out.last_mut() {
            Some(r) if speeds[i] <= speeds[i - 1] * (1.0 + 1.5 * step) => r.end = i + 1,
            _ => out.push(i..i + 1),
        }
    }
    out
}

/// Run the system of `src` at every speed of `speeds` through the sweep engine and read the
/// [`CURVES`] metrics (NaN where null).
/// Largest finite value of `y` at the speeds within ±`span` of `rpm` (0 if none).
fn window_max(speeds: &[f64], y: &[f64], rpm: f64, span: f64) -> f64 {
    speeds
        .iter()
        .zip(y)
        .filter(|(v, c)| (*v - rpm).abs() <= span * rpm && c.is_finite())
        .map(|(_, c)| *c)
        .fold(0.0, f64::max)
}

/// The curves of [`CURVES`] and the contact loss (largest of [`CONTACT_COLUMNS`]) at `speeds`.
type Scanned = (Vec<(&'static str, Vec<f64>)>, Vec<f64>, Vec<String>);

fn simulate(
    plan: Option<&Plan>,
    speeds: &[f64],
    pool: &rayon::ThreadPool,
) -> Result<Scanned, VerifyError> {
    let Some(plan) = plan else {
        return Ok((
            CURVES.iter().map(|&(_, n)| (n, Vec::new())).collect(),
            Vec::new(),
            Vec::new(),
        ));
    };
    let caches = Caches::new();
    let f = &crate::post::run::simulate;
    let records: Vec<_> = pool.install(|| {
        (0..plan.total())
            .into_par_iter()
            .map(|i| runner::run_one(plan, i, 0, f, &caches))
            .collect()
    });
    let column = |c: &str| METRIC_COLUMNS.iter().position(|m| m.name == c);
    let cols: Vec<Option<usize>> = CURVES.iter().map(|(c, _)| column(c)).collect();
    let contact_cols: Vec<Option<usize>> = CONTACT_COLUMNS.iter().map(|c| column(c)).collect();
    let mut out: Vec<(&'static str, Vec<f64>)> =
        CURVES.iter().map(|&(_, n)| (n, Vec::new())).collect();
    let mut contact = Vec::with_capacity(speeds.len());
    let mut orbits = Vec::with_capacity(speeds.len());
    let orbit_col = column("orbit");
    for (rec, &v) in records.iter().zip(speeds) {
        let o = rec.outcome.as_ref().map_err(|m| VerifyError::Run {
            speed_rpm: v,
            message: m.clone(),
        })?;
        let value = |c: Option<usize>| match c.map(|i| &o.metrics[i]) {
            Some(Value::F64(x)) => *x,
            _ => f64::NAN,
        };
        for (&c, curve) in cols.iter().zip(out.iter_mut()) {
            curve.1.push(value(c));
        }
        orbits.push(match orbit_col.map(|i| &o.metrics[i]) {
            Some(Value::Str(x)) => x.clone(),
            _ => String::new(),
        });
        contact.push(
            contact_cols
                .iter()
                .map(|&c| value(c))
                .fold(f64::NAN, f64::max),
        );
    }
    Ok((out, contact, orbits))
}

/// The sweep of the scan: the system, its overrides and the speeds as the one axis.
fn scan_plan(src: &ScanSource<'_>, speeds: &[f64]) -> Result<Plan, SpecError> {
    let mut text = String::new();
    let _ = writeln!(text, "name = \"resonance-verify\"");
    let _ = writeln!(text, "system = {}", toml_string(&src.system));
    let _ = writeln!(text, "[set]");
    for (k, v) in &src.sets {
        let _ = writeln!(text, "{} = {v}", toml_string(k));
    }
    let _ = writeln!(text, "[axes]");
    let list: Vec<String> = speeds.iter().map(|v| format!("{v:.2}")).collect();
    let _ = writeln!(text, "\"operating.sun_speed_rpm\" = [{}]", list.join(", "));
    Plan::from_text("resonance-verify.toml", &text, &src.dir, true, src.read)
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Interior local maxima of every curve inside each segment, prominence ≥ [`MIN_PROMINENCE`]
/// of the height, with their share of the curve's maximum.
fn peaks(
    speeds: &[f64],
    curves: &[(&'static str, Vec<f64>)],
    segments: &[std::ops::Range<usize>],
) -> Vec<SimPeak> {
    let mut out = Vec::new();
    for (name, y) in curves {
        let ymax = y
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        if ymax <= 0.0 {
            continue;
        }
        for r in segments {
            for i in local_maxima(&y[r.clone()]) {
                let i = r.start + i;
                out.push(SimPeak {
                    curve: name,
                    sun_speed_rpm: vertex(&speeds[i - 1..=i + 1], &y[i - 1..=i + 1]),
                    value: y[i],
                    share: y[i] / ymax,
                });
            }
        }
    }
    out
}

/// What the harmonic balance says in a prediction's window.
struct BalanceWindow {
    peak: Option<SimPeak>,
    contact_loss: f64,
    failed: usize,
}

/// The peak of `peaks` nearest to `rpm` within ±`span` of it.
fn nearest(peaks: &[SimPeak], rpm: f64, span: f64) -> Option<SimPeak> {
    peaks
        .iter()
        .filter(|k| (k.sun_speed_rpm - rpm).abs() <= span * rpm)
        .min_by(|a, b| {
            (a.sun_speed_rpm - rpm)
                .abs()
                .total_cmp(&(b.sun_speed_rpm - rpm).abs())
        })
        .cloned()
}

fn prediction_check(
    p: ForcedRow,
    peaks: &[SimPeak],
    s: &Settings,
    allowed: f64,
    contact_loss_max: f64,
    balance: Option<BalanceWindow>,
) -> PredictionCheck {
    let map_rpm = predicted_rpm(&p);
    let (balance_peak, balance_contact_loss, balance_failed) = match balance {
        Some(b) => (b.peak, b.contact_loss, b.failed),
        None => (None, f64::NAN, 0),
    };
    let (n, checked_at) = match (&balance_peak, p.distinct, p.linear_peak) {
        (Some(k), _, _) if balance_contact_loss > 0.0 => (k.sun_speed_rpm, CheckedAt::Balance),
        (_, Some(false), Some(lin)) if !p.contact_loss_predicted() => {
            (lin.sun_speed_rpm, CheckedAt::LinearPeak)
        }
        _ => (map_rpm, CheckedAt::Map),
    };
    let peak = nearest(peaks, n, s.span);
    let difference = peak.as_ref().map(|k| (k.sun_speed_rpm - n) / n);
    PredictionCheck {
        prediction: p,
        found: difference.is_some_and(|d| d.abs() <= allowed),
        peak,
        difference,
        allowed,
        contact_loss_max,
        balance_peak,
        balance_contact_loss,
        balance_failed,
        nonperiodic_runs: 0,
        window_runs: 0,
        checked_rpm: n,
        checked_at,
    }
}

/// The harmonic balance along the scan ([`crate::solve::balance`]): per speed the mean RMS
/// relative accelerations of the sun and ring meshes of the periodic orbit (curves named as
/// [`CURVES`]) and its largest contact-loss share (NaN where no orbit was found).
struct Balanced {
    curves: Vec<(&'static str, Vec<f64>)>,
    contact_loss: Vec<f64>,
}

/// Settings of the scan's balance: 8 harmonics on 256 samples (the contact-loss orbits of
/// the paper set's rigid ring, 12 % and 34 % of the cycle open, are within 0.2 % of the
/// integration at 12 harmonics, docs/VALIDATION.md §14), residual 1e-7 of the load (a
/// piecewise-linear Newton can stall near 1e-5 where a sample switches contact), 30
/// iterations.
const SCAN_BALANCE: balance::BalanceSettings = balance::BalanceSettings {
    harmonics: 8,
    samples: 256,
    tolerance: 1e-7,
    max_iterations: 30,
};

/// [`Balanced`] over the speeds of `plan`, each window (segment) in order of speed, every
/// orbit started from the previous speed's (continuation; the first from the static
/// equilibrium, and again after a speed without an orbit), the windows in parallel. `None`
/// where the equations are not mesh-periodic ([`balance::BalanceError::NotMeshPeriodic`]: a
/// flexible ring whose modes are not in exact twins).
fn balance_scan(
    plan: &Plan,
    segments: &[std::ops::Range<usize>],
    pool: &rayon::ThreadPool,
) -> Option<Balanced> {
    let caches = Caches::new();
    let nan = (f64::NAN, f64::NAN, f64::NAN);
    let rows: Vec<Vec<Option<(f64, f64, f64)>>> = pool.install(|| {
        segments
            .par_iter()
            .map(|r| {
                let mut guess: Option<Vec<f64>> = None;
                r.clone()
                    .map(|i| {
                        let Some(d) = plan
                            .resolve(i as u64)
                            .system
                            .ok()
                            .map(axisymmetric)
                            .and_then(|sys| crate::solve::run::equations(&sys, &caches).ok())
                        else {
                            guess = None;
                            return Some(nan);
                        };
                        match balance::periodic_orbit(&d, &SCAN_BALANCE, guess.as_deref()) {
                            Ok(o) => {
                                let v = orbit_values(&o, &d);
                                guess = Some(o.coefficients);
                                Some(v)
                            }
                            Err(balance::BalanceError::NotMeshPeriodic(_)) => None,
                            Err(_) => {
                                guess = None;
                                Some(nan)
                            }
                        }
                    })
                    .collect()
            })
            .collect()
    });
    let flat: Vec<(f64, f64, f64)> = rows.into_iter().flatten().collect::<Option<_>>()?;
    Some(Balanced {
        curves: vec![
            ("acc-sun", flat.iter().map(|v| v.0).collect()),
            ("acc-ring", flat.iter().map(|v| v.1).collect()),
        ],
        contact_loss: flat.iter().map(|v| v.2).collect(),
    })
}

/// `sys` with its ring modes in exact twins where they are not
/// ([`crate::model::ring::RingModel::with_exact_twins`]): the balance needs equations that
/// repeat every mesh cycle, which a flexible ring has in the carrier frame only when it is
/// axisymmetric.
fn axisymmetric(sys: System) -> System {
    match sys.ring_model().as_ref().and_then(|m| m.with_exact_twins()) {
        Some(m) => sys.with_ring_modes(m),
        None => sys,
    }
}

/// Mean RMS relative acceleration of the sun and of the ring meshes (m/s²) and the larger
/// contact-loss share of an orbit.
fn orbit_values(o: &balance::Orbit, d: &crate::solve::dynamics::Dynamics) -> (f64, f64, f64) {
    let mean = |kind: MeshKind| {
        let v: Vec<f64> = d
            .meshes()
            .iter()
            .zip(&o.rms_rel_acc_m_s2)
            .filter(|(m, _)| m.kind == kind)
            .map(|(_, a)| *a)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    (
        mean(MeshKind::SunPlanet),
        mean(MeshKind::RingPlanet),
        o.contact_loss_sun.max(o.contact_loss_ring),
    )
}

fn peak_check(p: SimPeak, candidates: &[Candidate], allowed: f64) -> PeakCheck {
    let n = p.sun_speed_rpm;
    let best = candidates
        .iter()
        .min_by(|a, b| (a.2 - n).abs().total_cmp(&(b.2 - n).abs()));
    PeakCheck {
        matched: best.is_some_and(|c| (c.2 - n).abs() <= allowed * c.2),
        nearest_rpm: best.map(|c| c.2),
        nearest_mode: best.map(|c| c.0.mode),
        nearest_harmonic: best.map(|c| c.0.harmonic),
        nearest_share: best.map(|c| c.1),
        nearest_at: best.map(|c| c.3),
        peak: p,
    }
}

/// The text form: a heading, the predictions with their peaks, the peaks with their
/// predictions, and the tally.
impl fmt::Display for Verification {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} planets, {} ring; significant modal-force predictions in {}..{} rpm checked \
             against {} simulated speeds (±{:.1} % windows, {:.2} % steps); tolerance {:.1} % or \
             2 steps; linear = the peak of the map's linear response of all modes nearest the \
             prediction (* none within 1 %: the row merges into that peak, the speed checked \
             unless the balance's is)",
            self.system,
            self.planets,
            self.ring,
            self.from_rpm,
            self.to_rpm,
            self.runs,
            100.0 * self.span,
            100.0 * self.step,
            100.0 * self.tolerance
        )?;
        writeln!(
            f,
            "{:>10}  {:>10}  {:>10}  {:>2}  {:>4}  {:<14}  {:>7}  {:>10}  {:<8}  {:>8}  {:>5}  {:>7}  {:>7}  found",
            "pred rpm",
            "linear",
            "balance",
            "l",
            "mode",
            "class",
            "resp",
            "peak rpm",
            "curve",
            "diff",
            "open",
            "contact",
            "nonper"
        )?;
        for p in &self.predictions {
            let r = &p.prediction;
            let (peak, curve) = p.peak.as_ref().map_or(("–".into(), "–"), |k| {
                (format!("{:.2}", k.sun_speed_rpm), k.curve)
            });
            let diff = p
                .difference
                .map_or("–".into(), |d| format!("{:+.2}%", 100.0 * d));
            let bal = match (&p.balance_peak, p.balance_contact_loss.is_nan()) {
                (_, true) => "–".to_string(),
                (Some(k), false) => format!("{:.2}", k.sun_speed_rpm),
                (None, false) => "none".to_string(),
            };
            let lin = match (r.linear_peak, r.distinct) {
                (Some(k), Some(true)) => format!("{:.2}", k.sun_speed_rpm),
                (Some(k), _) => format!("{:.2}*", k.sun_speed_rpm),
                (None, _) => "none".to_string(),
            };
            writeln!(
                f,
                "{:>10.2}  {:>10}  {:>10}  {:>2}  {:>4}  {:<14}  {:>6.1}%  {:>10}  {:<8}  {:>8}  {:>5.2}  {:>6.1}%  {:>7}  {}",
                predicted_rpm(r),
                lin,
                bal,
                r.harmonic,
                r.mode,
                r.class.as_str(),
                100.0 * r.response_share,
                peak,
                curve,
                diff,
                r.opening,
                100.0 * p.contact_loss_max,
                format!("{}/{}", p.nonperiodic_runs, p.window_runs),
                if p.found { "yes" } else { "NO" }
            )?;
        }
        self.fmt_peaks(f)
    }
}

impl Verification {
    /// The text form's second part: the peaks with their nearest prediction, and the tally.
    fn fmt_peaks(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "simulated peaks ≥ {:.0} % of their curve's maximum:",
            100.0 * PEAK_SHARE
        )?;
        for k in &self.peaks {
            let near = k.nearest_rpm.map_or("none".into(), |v| {
                let at = k.nearest_at.map_or("", |a| a.as_str());
                format!("{v:.2} rpm (mode {}, {at})", k.nearest_mode.unwrap_or(0))
            });
            writeln!(
                f,
                "  {:<8} {:>10.2} rpm  {:>5.1}%  nearest prediction {}  {}",
                k.peak.curve,
                k.peak.sun_speed_rpm,
                100.0 * k.peak.share,
                near,
                if k.matched { "matched" } else { "NOT MATCHED" }
            )?;
        }
        writeln!(
            f,
            "{}/{} predictions found, {}/{} peaks matched",
            self.found(),
            self.predictions.len(),
            self.matched(),
            self.peaks.len()
        )
    }
}
