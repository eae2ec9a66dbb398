//! Mesh excitation: errors along the lines of action, mesh-cycle errors, meshing impact, and the
//! damping and solver settings that go with a run.
//!
//! Owns: the validated forms of `[errors]`, `[damping]`, `[solver]` and the contact part of
//! `[mesh]`, and the projection of each error on each line of action:
//!
//! * an eccentricity E of a body whose centre offset rotates at angular speed ω_b relative to
//!   the carrier frame adds g·d(t) to the mesh deflection, d(t) = E (cos θ, sin θ),
//!   θ = ω_b t + φ; with Lin & Parker's gradient (−sin ψ, cos ψ) this is E sin(θ − ψ)
//!   (ψ = ψ_sn or ψ_rn);
//! * a planet eccentricity in the planet's (ζ, η) frame adds E(−sin α_s cos θ − cos α_s sin θ)
//!   to the sun mesh and E(sin α_r cos θ − cos α_r sin θ) to the ring mesh, θ = −ω_p t + φ;
//! * a pin position error (radial e_ζ, tangential e_η) and a carrier eccentricity are constant
//!   offsets of the planet bearing springs in the carrier frame;
//! * mesh-cycle errors are Fourier series in the mesh-cycle fraction τ.

use std::f64::consts::PI;

use crate::model::check;
use crate::model::raw::{
    RawDamping, RawEccentricity, RawErrors, RawMesh, RawMeshError, RawRing, RawSolver,
    RingModelKind, RingSource, Scheme,
};
use crate::source::{SourceMap, SpecError};

/// An eccentricity: amplitude (m) and phase at t = 0 (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Eccentricity {
    /// Amplitude (m).
    pub amplitude: f64,
    /// Phase (rad).
    pub phase: f64,
}

/// A mesh-cycle error e(τ) = Σ_h A_h sin(2π h τ + φ_h).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshError {
    /// Amplitudes A_h (m), h = 1, 2, …
    pub amplitude: Vec<f64>,
    /// Phases φ_h (rad).
    pub phase: Vec<f64>,
}

impl MeshError {
    /// e(τ) and de/dτ.
    pub fn eval(&self, tau: f64) -> (f64, f64) {
        let mut e = 0.0;
        let mut de = 0.0;
        for (h, (&a, &p)) in self.amplitude.iter().zip(&self.phase).enumerate() {
            let w = 2.0 * PI * (h + 1) as f64;
            let (s, c) = (w * tau + p).sin_cos();
            e += a * s;
            de += a * w * c;
        }
        (e, de)
    }

    /// Whether every amplitude is zero.
    pub fn is_zero(&self) -> bool {
        self.amplitude.iter().all(|&a| a == 0.0)
    }
}

/// All errors of a system, validated (SI units).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Errors {
    /// Sun eccentricity.
    pub sun: Eccentricity,
    /// Ring eccentricity.
    pub ring: Eccentricity,
    /// Carrier eccentricity.
    pub carrier: Eccentricity,
    /// Per-planet eccentricity.
    pub planets: Vec<Eccentricity>,
    /// Per-planet tangential pin error (m).
    pub pin_tangential: Vec<f64>,
    /// Per-planet radial pin error (m).
    pub pin_radial: Vec<f64>,
    /// Sun–planet mesh-cycle error.
    pub sun_mesh: MeshError,
    /// Ring–planet mesh-cycle error.
    pub ring_mesh: MeshError,
}

/// Damping ratios.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    /// Mesh damping ratio ζ_m.
    pub mesh_ratio: f64,
    /// Support damping ratio ζ_b.
    pub bearing_ratio: f64,
}

/// Contact settings of the meshes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Backlash (m); `None`: single-sided contact only.
    pub backlash: Option<f64>,
    /// Meshing impact on.
    pub meshing_impact: bool,
    /// Harmonics of the impact Fourier series.
    pub impact_harmonics: usize,
    /// PEM transition ramp as a mesh-cycle fraction.
    pub smoothing: f64,
}

/// Time integration settings (defaults documented on [`RawSolver`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Scheme.
    pub scheme: Scheme,
    /// Steps per mesh cycle.
    pub steps_per_mesh_cycle: usize,
    /// Minimum steps per period of the highest natural frequency.
    pub steps_per_mode_period: usize,
    /// Carrier revolutions in the steady window.
    pub steady_revolutions: usize,
    /// Decay factor defining the end of the transient.
    pub transient_decay: f64,
    /// Gyroscopic and centripetal terms on.
    pub gyroscopic: bool,
}

fn ecc(map: &SourceMap, key: &str, e: Option<&RawEccentricity>) -> Result<Eccentricity, SpecError> {
    let Some(e) = e else {
        return Ok(Eccentricity::default());
    };
    let a = e.eccentricity_um.unwrap_or(0.0);
    if !a.is_finite() || a < 0.0 {
        return Err(map.error(
            format!("{key}.eccentricity_um"),
            format!("must be a finite number ≥ 0 (got {a})"),
        ));
    }
    let p = e.phase_deg.unwrap_or(0.0);
    if !p.is_finite() {
        return Err(map.error(format!("{key}.phase_deg"), "must be finite"));
    }
    Ok(Eccentricity {
        amplitude: a * 1e-6,
        phase: p.to_radians(),
    })
}

fn mesh_error(
    map: &SourceMap,
    key: &str,
    e: Option<&RawMeshError>,
) -> Result<MeshError, SpecError> {
    let Some(e) = e else {
        return Ok(MeshError::default());
    };
    let a = e.amplitude_um.clone().unwrap_or_default();
    let p = e.phase_deg.clone().unwrap_or_else(|| vec![0.0; a.len()]);
    if p.len() != a.len() {
        return Err(map.error(
            format!("{key}.phase_deg"),
            format!("has {} entries but amplitude_um has {}", p.len(), a.len()),
        ));
    }
    for (i, v) in a.iter().enumerate() {
        if !v.is_finite() || *v < 0.0 {
            return Err(map.error(
                format!("{key}.amplitude_um[{i}]"),
                format!("must be a finite number ≥ 0 (got {v})"),
            ));
        }
    }
    for (i, v) in p.iter().enumerate() {
        if !v.is_finite() {
            return Err(map.error(format!("{key}.phase_deg[{i}]"), "must be finite"));
        }
    }
    Ok(MeshError {
        amplitude: a.iter().map(|v| v * 1e-6).collect(),
        phase: p.iter().map(|v| v.to_radians()).collect(),
    })
}

fn per_planet(
    map: &SourceMap,
    key: &str,
    v: Option<&Vec<f64>>,
    n: usize,
) -> Result<Vec<f64>, SpecError> {
    match v {
        None => Ok(vec![0.0; n]),
        Some(v) => {
            if v.len() != n {
                return Err(map.error(
                    key,
                    format!(
                        "needs one value per planet: {} given, planets.count = {n}",
                        v.len()
                    ),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(map.error(format!("{key}[{i}]"), "must be finite"));
                }
            }
            Ok(v.iter().map(|x| x * 1e-6).collect())
        }
    }
}

/// Validate `[errors]` for `n` planets.
pub fn errors(map: &SourceMap, raw: Option<&RawErrors>, n: usize) -> Result<Errors, SpecError> {
    let Some(r) = raw else {
        return Ok(Errors {
            planets: vec![Eccentricity::default(); n],
            pin_tangential: vec![0.0; n],
            pin_radial: vec![0.0; n],
            ..Errors::default()
        });
    };
    let planets = match &r.planets {
        Some(list) => {
            if list.len() != n {
                return Err(map.error(
                    "errors.planets",
                    format!(
                        "needs one entry per planet: {} given, planets.count = {n}",
                        list.len()
                    ),
                ));
            }
            list.iter()
                .enumerate()
                .map(|(i, e)| ecc(map, &format!("errors.planets[{i}]"), Some(e)))
                .collect::<Result<Vec<_>, _>>()?
        }
        None => vec![ecc(map, "errors.planet", r.planet.as_ref())?; n],
    };
    Ok(Errors {
        sun: ecc(map, "errors.sun", r.sun.as_ref())?,
        ring: ecc(map, "errors.ring", r.ring.as_ref())?,
        carrier: ecc(map, "errors.carrier", r.carrier.as_ref())?,
        planets,
        pin_tangential: per_planet(
            map,
            "errors.pin_tangential_um",
            r.pin_tangential_um.as_ref(),
            n,
        )?,
        pin_radial: per_planet(map, "errors.pin_radial_um", r.pin_radial_um.as_ref(), n)?,
        sun_mesh: mesh_error(map, "errors.sun_mesh", r.sun_mesh.as_ref())?,
        ring_mesh: mesh_error(map, "errors.ring_mesh", r.ring_mesh.as_ref())?,
    })
}

fn ratio(map: &SourceMap, key: &str, v: Option<f64>, d: f64) -> Result<f64, SpecError> {
    let v = v.unwrap_or(d);
    if !v.is_finite() || !(0.0..1.0).contains(&v) {
        return Err(map.error(key, format!("must lie in [0, 1) (got {v})")));
    }
    Ok(v)
}

/// Default mesh damping ratio (Kahraman 1994, planetary dynamics: 0.01–0.1).
pub const DEFAULT_MESH_DAMPING: f64 = 0.05;
/// Default support damping ratio.
pub const DEFAULT_BEARING_DAMPING: f64 = 0.02;

/// Validate `[damping]`.
pub fn damping(map: &SourceMap, raw: Option<&RawDamping>) -> Result<Damping, SpecError> {
    let d = raw.cloned().unwrap_or_default();
    Ok(Damping {
        mesh_ratio: ratio(
            map,
            "damping.mesh_ratio",
            d.mesh_ratio,
            DEFAULT_MESH_DAMPING,
        )?,
        bearing_ratio: ratio(
            map,
            "damping.bearing_ratio",
            d.bearing_ratio,
            DEFAULT_BEARING_DAMPING,
        )?,
    })
}

/// Default PEM transition ramp (mesh-cycle fraction); see `docs/SOLVER.md` for its effect.
pub const DEFAULT_CONTACT_SMOOTHING: f64 = 0.05;

/// Validate the contact part of `[mesh]`.
pub fn contact(map: &SourceMap, raw: Option<&RawMesh>) -> Result<Contact, SpecError> {
    let backlash = raw.and_then(|m| m.backlash_um);
    if let Some(b) = backlash.filter(|b| !b.is_finite() || *b < 0.0) {
        return Err(map.error("mesh.backlash_um", format!("must be ≥ 0 (got {b})")));
    }
    let h = raw.and_then(|m| m.impact_harmonics).unwrap_or(10);
    if !(1..=64).contains(&h) {
        return Err(map.error(
            "mesh.impact_harmonics",
            format!("must be in 1..=64 (got {h})"),
        ));
    }
    let w = raw
        .and_then(|m| m.contact_smoothing)
        .unwrap_or(DEFAULT_CONTACT_SMOOTHING);
    if !w.is_finite() || !(0.0..=0.25).contains(&w) {
        return Err(map.error(
            "mesh.contact_smoothing",
            format!("must lie in [0, 0.25] (got {w})"),
        ));
    }
    Ok(Contact {
        smoothing: w,
        backlash: backlash.map(|b| b * 1e-6),
        meshing_impact: raw.and_then(|m| m.meshing_impact).unwrap_or(false),
        impact_harmonics: h as usize,
    })
}

/// Validate `[solver]`.
pub fn solver(map: &SourceMap, raw: Option<&RawSolver>) -> Result<SolverSettings, SpecError> {
    let s = raw.cloned().unwrap_or_default();
    let int = |key: &str, v: Option<i64>, d: i64, min: i64, max: i64| -> Result<usize, SpecError> {
        let v = v.unwrap_or(d);
        if !(min..=max).contains(&v) {
            return Err(map.error(
                format!("solver.{key}"),
                format!("must be an integer in {min}..={max} (got {v})"),
            ));
        }
        Ok(v as usize)
    };
    let decay = s.transient_decay.unwrap_or(1e-3);
    if !decay.is_finite() || decay <= 0.0 || decay >= 1.0 {
        return Err(map.error(
            "solver.transient_decay",
            format!("must lie in (0, 1) (got {decay})"),
        ));
    }
    Ok(SolverSettings {
        scheme: s.scheme.unwrap_or(Scheme::Rk4),
        steps_per_mesh_cycle: int("steps_per_mesh_cycle", s.steps_per_mesh_cycle, 64, 8, 4096)?,
        steps_per_mode_period: int("steps_per_mode_period", s.steps_per_mode_period, 8, 2, 1024)?,
        steady_revolutions: int("steady_revolutions", s.steady_revolutions, 1, 1, 1000)?,
        transient_decay: decay,
        gyroscopic: s.gyroscopic.unwrap_or(true),
    })
}

/// Validated `[ring]` settings (the modes themselves are loaded by `model::ring`).
#[derive(Debug, Clone, PartialEq)]
pub struct RingSettings {
    /// Rigid or modal.
    pub model: RingModelKind,
    /// Table or analytic.
    pub source: RingSource,
    /// Modal table path as written (relative to the system file).
    pub modes_file: Option<String>,
    /// Analytic ring: highest order.
    pub max_order: usize,
    /// Analytic ring: foundation stiffness (N/m³).
    pub foundation: f64,
    /// Default modal damping ratio.
    pub damping_ratio: f64,
    /// Probe angle (rad, fixed frame).
    pub measure_angle: f64,
    /// Modal stiffness factor.
    pub stiffness_scale: f64,
    /// `source = "structure"`: highest frequency of a coupled FE mode (Hz); `None`: all.
    pub max_frequency_hz: Option<f64>,
}

/// Default ring modal damping ratio.
pub const DEFAULT_RING_DAMPING: f64 = 0.02;

/// Validate `[ring]`.
pub fn ring(map: &SourceMap, raw: Option<&RawRing>) -> Result<RingSettings, SpecError> {
    let r = raw.cloned().unwrap_or_default();
    let model = r.model.unwrap_or(RingModelKind::Rigid);
    let source = r.source.unwrap_or(RingSource::Table);
    if model == RingModelKind::Modal && source == RingSource::Table && r.modes_file.is_none() {
        return Err(map.error(
            "ring.modes_file",
            "ring.model = \"modal\" with source = \"table\" needs modes_file (a CSV of \
             schemas/ring-modes.v1.json), or source = \"analytic\"",
        ));
    }
    let max_order = r.max_order.unwrap_or(8);
    if !(2..=32).contains(&max_order) {
        return Err(map.error(
            "ring.max_order",
            format!("must be in 2..=32 (got {max_order})"),
        ));
    }
    let foundation = r.foundation_n_per_m3.unwrap_or(0.0);
    if !foundation.is_finite() || foundation < 0.0 {
        return Err(map.error(
            "ring.foundation_n_per_m3",
            format!("must be ≥ 0 (got {foundation})"),
        ));
    }
    let angle = r.measure_angle_deg.unwrap_or(0.0);
    if !angle.is_finite() {
        return Err(map.error("ring.measure_angle_deg", "must be finite"));
    }
    let scale = r.stiffness_scale.unwrap_or(1.0);
    if !scale.is_finite() || scale <= 0.0 {
        return Err(map.error("ring.stiffness_scale", format!("must be > 0 (got {scale})")));
    }
    Ok(RingSettings {
        model,
        source,
        modes_file: r.modes_file,
        max_order: max_order as usize,
        foundation,
        damping_ratio: ratio(
            map,
            "ring.damping_ratio",
            r.damping_ratio,
            DEFAULT_RING_DAMPING,
        )?,
        measure_angle: angle.to_radians(),
        stiffness_scale: scale,
        max_frequency_hz: check::opt_pos(map, "ring.max_frequency_hz", r.max_frequency_hz)?,
    })
}
