//! The ring structure fitted to a published modal table: least squares on the structure's
//! dimensions so that the built-in FE modes match the paper's Table 2 (`docs/RING.md`, "The
//! paper's ring, reconstructed").
//!
//! **Targets.** Each Table 2 mode belongs to a group (a doublet's two twins, or a single
//! mode); a group has a harmonic m and a rank r (its place among the groups of that m in
//! ascending frequency). The nodal-diameter groups have m = their nodal diameters; the others
//! take the harmonics of the shipped classification (docs/RING.md §1.3, assumptions, not the
//! paper's words): nodal circle up and down swing and the unclassified mode m = 0, coupling
//! type 1 m = 1, coupling type 2 m = 2 ([`harmonic_of_kind`]).
//!
//! **Model side.** Per harmonic, the elastic FE modes in ascending frequency, each doublet once
//! (at m = 0 the radial–axial and the torsional set together); the group (m, r) is the r-th of
//! them. The residual of a Table 2 mode is (f_FE − f_paper)/f_paper, so both twins of a
//! doublet are matched by the one axisymmetric frequency.
//!
//! **Least squares.** Levenberg–Marquardt (Marquardt 1963, J. Soc. Ind. Appl. Math. 11:431)
//! on the logarithms of the chosen dimensions (they stay positive; steps are relative), the
//! Jacobian by forward differences of [`FD_STEP`] (a relative step wide enough to step over
//! the small jumps of the mesh's element counts), damping scaled by diag(JᵀJ). A step to a
//! geometry the structure rules refuse is rejected like a step that does not lower the cost.
//!
//! **Pattern.** The first 20 FE modes (a doublet counted twice) in ascending frequency as
//! (m, r): the same sequence as Table 2's means the same order of families and the same
//! doublet/single pattern.

use std::fmt;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::model::gearset::GearSet;
use crate::model::material::Material;
use crate::model::raw::{RawRingStructure, RawSystem};
use crate::model::reference::Table2Mode;
use crate::model::ring::fe_inputs;
use crate::model::ring_fe::{self, Family, FeModes, FeOptions, ModeClass, RingFeCache};
use crate::model::ring_structure::RingStructure;
use crate::source::{SourceMap, SpecError};

/// Relative forward-difference step of the Jacobian (on the logarithm of a dimension).
pub const FD_STEP: f64 = 0.02;

/// The keys of `[ring.structure]` a fit may vary (each must be written in the system file).
pub const FIT_KEYS: [&str; 11] = [
    "rim_thickness_mm",
    "rim_width_mm",
    "rim_inner_diameter_mm",
    "teeth_layer_mm",
    "web.thickness_mm",
    "web.length_mm",
    "web.inset_mm",
    "flange.thickness_mm",
    "flange.length_mm",
    "flange.position_mm",
    "clamp.circle_diameter_mm",
];

/// The harmonic a Table 2 mode of type `kind` is matched with (module docs): the nodal
/// diameters of a nodal-diameter mode, else the shipped classification's assumption.
pub fn harmonic_of_kind(kind: &str, nodal_diameters: Option<u32>) -> Option<u32> {
    match kind {
        "nodal-diameter" => nodal_diameters,
        "nodal-circle-up" | "nodal-circle-down" | "unclassified" => Some(0),
        "coupling-1" => Some(1),
        "coupling-2" => Some(2),
        _ => None,
    }
}

/// One Table 2 mode as a fit target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Target {
    /// Table 2 order (1-based).
    pub order: u32,
    /// The paper's name of the mode.
    pub mode: String,
    /// Published frequency, Hz.
    pub frequency_hz: f64,
    /// Matched harmonic m.
    pub harmonic: u32,
    /// Rank among the groups of that harmonic (0 = lowest).
    pub rank: usize,
}

/// Why a fit could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The system (or its structure) is invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The modal analysis of the starting structure failed.
    #[error("ring FE: {0}")]
    Fe(#[from] ring_fe::RingFeError),
    /// A Table 2 mode type has no harmonic.
    #[error("table 2 order {0}: unknown mode type `{1}`")]
    Kind(u32, String),
}

/// The targets of Table 2 `modes` (module docs): harmonic per type, twins grouped (consecutive
/// modes of one name), rank per harmonic.
pub fn targets(modes: &[Table2Mode]) -> Result<Vec<Target>, FitError> {
    let mut out: Vec<Target> = Vec::new();
    let mut groups_per_m: Vec<usize> = Vec::new();
    for t in modes {
        let m = harmonic_of_kind(&t.kind, t.nodal_diameters)
            .ok_or_else(|| FitError::Kind(t.order, t.kind.clone()))?;
        let twin_of_last = out
            .last()
            .filter(|l| l.mode == t.mode && l.harmonic == m && m > 0);
        let rank = match twin_of_last {
            Some(l) => l.rank,
            None => {
                if groups_per_m.len() <= m as usize {
                    groups_per_m.resize(m as usize + 1, 0);
                }
                groups_per_m[m as usize] += 1;
                groups_per_m[m as usize] - 1
            }
        };
        out.push(Target {
            order: t.order,
            mode: t.mode.clone(),
            frequency_hz: t.frequency_hz,
            harmonic: m,
            rank,
        });
    }
    Ok(out)
}

/// Per harmonic m, the elastic modes of `fe` ascending, each doublet once (frequency, class).
pub fn per_harmonic(fe: &FeModes) -> Vec<Vec<(f64, ModeClass)>> {
    let mut out: Vec<Vec<(f64, ModeClass)>> = Vec::new();
    for f in &fe.modes {
        if f.class == ModeClass::RigidBody || f.family == Family::Antisymmetric {
            continue;
        }
        let m = f.harmonic as usize;
        if out.len() <= m {
            out.resize(m + 1, Vec::new());
        }
        out[m].push((f.freq_hz, f.class));
    }
    for v in &mut out {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The first `n` modes of `fe` in ascending frequency as (m, r), a doublet counted twice.
pub fn pattern(fe: &FeModes, n: usize) -> Vec<(u32, usize)> {
    let h = per_harmonic(fe);
    let mut all: Vec<(f64, u32, usize)> = Vec::new();
    for (m, v) in h.iter().enumerate() {
        for (r, &(f, _)) in v.iter().enumerate() {
            let twins = if m == 0 { 1 } else { 2 };
            all.extend(std::iter::repeat_n((f, m as u32, r), twins));
        }
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    all.into_iter().take(n).map(|(_, m, r)| (m, r)).collect()
}

/// One Table 2 mode against the structure's FE mode of its group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    /// The target.
    pub target: Target,
    /// The FE frequency of its group, Hz (`None`: the harmonic has too few modes).
    pub fe_hz: Option<f64>,
    /// The FE mode's class.
    pub fe_class: Option<ModeClass>,
    /// (f_FE − f_paper)/f_paper.
    pub deviation: Option<f64>,
}

/// The structure's modes against the targets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// One row per target.
    pub residuals: Vec<Residual>,
    /// RMS of the relative deviations over every target (a missing mode counts as 100 %).
    pub rms: f64,
    /// Largest |deviation|.
    pub max_abs: f64,
    /// The targets' (m, r) in Table 2 order.
    pub pattern_paper: Vec<(u32, usize)>,
    /// The FE's first modes as (m, r), as many as targets.
    pub pattern_fe: Vec<(u32, usize)>,
}

impl Comparison {
    /// Whether the FE's first modes have the targets' families in the same order, doublets and
    /// singles alike.
    pub fn pattern_matches(&self) -> bool {
        self.pattern_paper == self.pattern_fe
    }
}

/// Compare the FE modes `fe` with `targets`.
pub fn compare(fe: &FeModes, targets: &[Target]) -> Comparison {
    let h = per_harmonic(fe);
    let residuals: Vec<Residual> = targets
        .iter()
        .map(|t| {
            let hit = h.get(t.harmonic as usize).and_then(|v| v.get(t.rank));
            Residual {
                target: t.clone(),
                fe_hz: hit.map(|x| x.0),
                fe_class: hit.map(|x| x.1),
                deviation: hit.map(|x| (x.0 - t.frequency_hz) / t.frequency_hz),
            }
        })
        .collect();
    let devs: Vec<f64> = residuals
        .iter()
        .map(|r| r.deviation.unwrap_or(1.0))
        .collect();
    let n = devs.len().max(1) as f64;
    Comparison {
        rms: (devs.iter().map(|d| d * d).sum::<f64>() / n).sqrt(),
        max_abs: devs.iter().fold(0.0, |a, d| a.max(d.abs())),
        pattern_paper: targets.iter().map(|t| (t.harmonic, t.rank)).collect(),
        pattern_fe: pattern(fe, targets.len()),
        residuals,
    }
}

/// The `[ring.structure]` value of `key` (one of [`FIT_KEYS`]), mutable; `None` when the key is
/// not written in the system file.
fn slot<'a>(s: &'a mut RawRingStructure, key: &str) -> Option<&'a mut f64> {
    match key {
        "rim_thickness_mm" => Some(&mut s.rim_thickness_mm),
        "rim_width_mm" => s.rim_width_mm.as_mut(),
        "rim_inner_diameter_mm" => s.rim_inner_diameter_mm.as_mut(),
        "teeth_layer_mm" => s.teeth_layer_mm.as_mut(),
        "web.thickness_mm" => s.web.as_mut().map(|w| &mut w.thickness_mm),
        "web.length_mm" => s.web.as_mut().map(|w| &mut w.length_mm),
        "web.inset_mm" => s.web.as_mut().and_then(|w| w.inset_mm.as_mut()),
        "flange.thickness_mm" => s.flange.as_mut().map(|f| &mut f.thickness_mm),
        "flange.length_mm" => s.flange.as_mut().map(|f| &mut f.length_mm),
        "flange.position_mm" => s.flange.as_mut().and_then(|f| f.position_mm.as_mut()),
        "clamp.circle_diameter_mm" => s.clamp.as_mut().and_then(|c| c.circle_diameter_mm.as_mut()),
        _ => None,
    }
}

/// Those of `keys` that the `[ring.structure]` of `raw` writes (the keys a fit can start from).
pub fn written_keys(raw: &RawSystem, keys: &[&str]) -> Vec<String> {
    let Some(mut s) = raw.ring.as_ref().and_then(|r| r.structure.clone()) else {
        return Vec::new();
    };
    keys.iter()
        .filter(|k| slot(&mut s, k).is_some())
        .map(|k| k.to_string())
        .collect()
}

/// What one evaluation of a structure needs.
struct Problem<'a> {
    map: &'a SourceMap,
    base: RawRingStructure,
    gears: Option<GearSet>,
    material: Material,
    keys: Vec<String>,
    targets: Vec<Target>,
    opts: FeOptions,
    cache: &'a RingFeCache,
}

impl Problem<'_> {
    /// The structure with the dimensions exp(x) (mm), or `None` when it breaks a rule.
    fn structure(&self, x: &[f64]) -> Option<RingStructure> {
        let mut s = self.base.clone();
        for (k, xi) in self.keys.iter().zip(x) {
            *slot(&mut s, k)? = xi.exp();
        }
        RingStructure::from_raw(self.map, &s, self.gears.as_ref()).ok()
    }

    /// The FE modes of the structure at x.
    fn modes(&self, x: &[f64]) -> Option<std::sync::Arc<FeModes>> {
        let st = self.structure(x)?;
        let (elastic, probes) = fe_inputs(&st, &self.material);
        self.cache
            .modes(&st.section, &elastic, &self.opts, &probes)
            .ok()
    }

    /// The residual vector at x (missing modes 100 %), or `None` for a refused geometry.
    fn residual(&self, x: &[f64]) -> Option<DVector<f64>> {
        let fe = self.modes(x)?;
        let c = compare(&fe, &self.targets);
        Some(DVector::from_iterator(
            c.residuals.len(),
            c.residuals.iter().map(|r| r.deviation.unwrap_or(1.0)),
        ))
    }
}

/// The fitted dimension of one key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FittedKey {
    /// Key under `[ring.structure]`.
    pub key: String,
    /// Starting value, mm.
    pub start_mm: f64,
    /// Fitted value, mm.
    pub fitted_mm: f64,
}

/// The result of [`fit`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// System name.
    pub system: String,
    /// The fitted keys.
    pub keys: Vec<FittedKey>,
    /// The starting structure against the targets.
    pub start: Comparison,
    /// The fitted structure against the targets (on the default FE refinement).
    pub fitted: Comparison,
    /// Levenberg–Marquardt iterations made.
    pub iterations: usize,
    /// Modal analyses made.
    pub analyses: usize,
}

/// Options of [`fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Most Levenberg–Marquardt iterations.
    pub max_iterations: usize,
    /// Stop when a step lowers the RMS deviation by less than this (relative).
    pub tolerance: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            max_iterations: 40,
            tolerance: 1e-5,
        }
    }
}

/// Forward-difference Jacobian of the residual at x (r0 = residual there); `None` when a
/// perturbed geometry is refused (then the step is taken backwards).
fn jacobian(p: &Problem, x: &[f64], r0: &DVector<f64>) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(r0.len(), x.len());
    for k in 0..x.len() {
        for h in [FD_STEP, -FD_STEP] {
            let mut xp = x.to_vec();
            xp[k] += h;
            if let Some(rp) = p.residual(&xp) {
                j.set_column(k, &((rp - r0) / h));
                break;
            }
        }
    }
    j
}

/// One damped Gauss–Newton step δ of (JᵀJ + λ diag JᵀJ) δ = −Jᵀ r.
fn lm_step(j: &DMatrix<f64>, r: &DVector<f64>, lambda: f64) -> Option<DVector<f64>> {
    let jtj = j.transpose() * j;
    let mut a = jtj.clone();
    for i in 0..a.nrows() {
        a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
    }
    a.lu().solve(&(-(j.transpose() * r)))
}

/// Fit the keys `keys` of the `[ring.structure]` of `raw` (each written in the file, > 0) so
/// that the structure's FE modes match Table 2 `table2` (module docs). The fit runs on the
/// default refinement, harmonics 0..=`harmonic_max` of the targets + 1; the report compares the
/// start and the fitted structure on the default refinement.
pub fn fit(
    raw: &RawSystem,
    map: &SourceMap,
    keys: &[String],
    table2: &[Table2Mode],
    opts: &FitOptions,
) -> Result<FitReport, FitError> {
    let (material, gears) = crate::model::system::material_and_gears(raw, map)?;
    let base = raw
        .ring
        .as_ref()
        .and_then(|r| r.structure.clone())
        .ok_or_else(|| map.error("ring.structure", "the fit needs a [ring.structure] table"))?;
    let mut x0 = Vec::new();
    for k in keys {
        let v = slot(&mut base.clone(), k).map(|v| *v);
        match v {
            Some(v) if v > 0.0 && FIT_KEYS.contains(&k.as_str()) => x0.push(v.ln()),
            _ => {
                return Err(map
                    .error(
                        format!("ring.structure.{k}"),
                        format!(
                            "a fitted key must be written in the system file with a starting \
                             value > 0 (keys: {})",
                            FIT_KEYS.join(", ")
                        ),
                    )
                    .into());
            }
        }
    }
    let targets = targets(table2)?;
    let top = targets.iter().map(|t| t.harmonic).max().unwrap_or(0);
    let cache = RingFeCache::new();
    let fit_opts = FeOptions {
        harmonic_max: top + 1,
        modes_per_harmonic: 4,
        ..FeOptions::default()
    };
    let p = Problem {
        map,
        base,
        gears,
        material,
        keys: keys.to_vec(),
        targets,
        opts: fit_opts,
        cache: &cache,
    };
    let (x, iterations) = minimise(&p, x0.clone(), opts)?;
    let full = Problem {
        opts: FeOptions::default(),
        ..p
    };
    let compare_at = |x: &[f64]| -> Result<Comparison, FitError> {
        let st = full
            .structure(x)
            .ok_or_else(|| map.error("ring.structure", "the structure breaks a rule"))?;
        let (elastic, probes) = fe_inputs(&st, &full.material);
        let fe = cache.modes(&st.section, &elastic, &full.opts, &probes)?;
        Ok(compare(&fe, &full.targets))
    };
    Ok(FitReport {
        system: raw.name.clone().unwrap_or_default(),
        keys: keys
            .iter()
            .zip(x0.iter().zip(&x))
            .map(|(k, (a, b))| FittedKey {
                key: k.clone(),
                start_mm: a.exp(),
                fitted_mm: b.exp(),
            })
            .collect(),
        start: compare_at(&x0)?,
        fitted: compare_at(&x)?,
        iterations,
        analyses: cache.analyses(),
    })
}

/// Levenberg–Marquardt from x0: the minimiser and the iterations made.
fn minimise(p: &Problem, x0: Vec<f64>, opts: &FitOptions) -> Result<(Vec<f64>, usize), FitError> {
    let mut x = x0;
    let mut r = p.residual(&x).ok_or_else(|| {
        p.map
            .error("ring.structure", "the starting structure breaks a rule")
    })?;
    let mut cost = r.norm_squared();
    let mut lambda = 1e-2;
    let mut it = 0;
    while it < opts.max_iterations {
        it += 1;
        let j = jacobian(p, &x, &r);
        let mut improved = false;
        for _ in 0..8 {
            let Some(d) = lm_step(&j, &r, lambda) else {
                lambda *= 4.0;
                continue;
            };
            let xn: Vec<f64> = x.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
            match p.residual(&xn) {
                Some(rn) if rn.norm_squared() < cost => {
                    let gain = 1.0 - (rn.norm_squared() / cost).sqrt();
                    (x, r, cost) = (xn, rn.clone(), rn.norm_squared());
                    lambda = (lambda / 3.0).max(1e-7);
                    improved = gain > opts.tolerance;
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !improved {
            break;
        }
    }
    Ok((x, it))
}

impl fmt::Display for FitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "ring structure of {} fitted to Table 2", self.system)?;
        writeln!(f, "  {:<24} {:>10} {:>10}", "key", "start mm", "fitted mm")?;
        for k in &self.keys {
            writeln!(
                f,
                "  {:<24} {:>10.3} {:>10.3}",
                k.key, k.start_mm, k.fitted_mm
            )?;
        }
        writeln!(
            f,
            "{:>5} {:<24} {:>3} {:>4} {:>10} {:>10} {:>8}  class",
            "order", "mode", "m", "rank", "paper Hz", "FE Hz", "dev %"
        )?;
        for r in &self.fitted.residuals {
            let t = &r.target;
            let fe = r.fe_hz.map_or("-".to_string(), |v| format!("{v:.2}"));
            let dev = r
                .deviation
                .map_or("-".to_string(), |v| format!("{:+.2}", 100.0 * v));
            let class = r.fe_class.map_or("-".to_string(), |c| format!("{c:?}"));
            writeln!(
                f,
                "{:>5} {:<24} {:>3} {:>4} {:>10.2} {:>10} {:>8}  {class}",
                t.order, t.mode, t.harmonic, t.rank, t.frequency_hz, fe, dev
            )?;
        }
        let pat = |p: &[(u32, usize)]| {
            p.iter()
                .map(|(m, r)| format!("{m}.{r}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        writeln!(
            f,
            "RMS deviation {:.3} % (start {:.3} %), max {:.3} %",
            100.0 * self.fitted.rms,
            100.0 * self.start.rms,
            100.0 * self.fitted.max_abs
        )?;
        writeln!(
            f,
            "pattern paper  (m.rank): {}",
            pat(&self.fitted.pattern_paper)
        )?;
        writeln!(
            f,
            "pattern fitted (m.rank): {}",
            pat(&self.fitted.pattern_fe)
        )?;
        write!(
            f,
            "pattern {}; {} iterations, {} modal analyses",
            if self.fitted.pattern_matches() {
                "matches"
            } else {
                "differs"
            },
            self.iterations,
            self.analyses
        )
    }
}
