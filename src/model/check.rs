//! Value rules shared by the validating constructors of the model.
//!
//! Owns: the positive / non-negative number checks that name the offending key through the
//! [`SourceMap`] (so the message carries the file and line of that key), and the plausibility
//! rules ([`plausibility`]): values a valid system may hold that lie far outside what the
//! model was built for, reported as warnings (stderr and the `warnings` column), never as
//! errors.

use crate::source::{SourceMap, SpecError};

/// `v` if it is finite and > 0, else an error naming `key`.
pub fn pos(map: &SourceMap, key: &str, v: f64) -> Result<f64, SpecError> {
    if !v.is_finite() || v <= 0.0 {
        return Err(map.error(key, format!("must be a finite number > 0 (got {v})")));
    }
    Ok(v)
}

/// `v` if it is finite and ≥ 0, else an error naming `key`.
pub fn nonneg(map: &SourceMap, key: &str, v: f64) -> Result<f64, SpecError> {
    if !v.is_finite() || v < 0.0 {
        return Err(map.error(key, format!("must be a finite number ≥ 0 (got {v})")));
    }
    Ok(v)
}

/// [`pos`] of an optional value (`None` passes).
pub fn opt_pos(map: &SourceMap, key: &str, v: Option<f64>) -> Result<Option<f64>, SpecError> {
    v.map(|v| pos(map, key, v)).transpose()
}

/// [`nonneg`] of an optional value, `d` when absent.
pub fn opt_nonneg(map: &SourceMap, key: &str, v: Option<f64>, d: f64) -> Result<f64, SpecError> {
    nonneg(map, key, v.unwrap_or(d))
}

/// The values of a valid system that the plausibility rules of [`plausibility`] look at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Suspects {
    /// Sun speed (rpm).
    pub sun_speed_rpm: f64,
    /// Mesh damping ratio ζ_m.
    pub mesh_damping_ratio: f64,
    /// Support damping ratio ζ_b.
    pub bearing_damping_ratio: f64,
    /// Backlash (m), when the contact law has one.
    pub backlash_m: Option<f64>,
    /// Normal module m_n (m), with gear geometry.
    pub module_m: Option<f64>,
    /// `solver.transient_decay`.
    pub transient_decay: f64,
    /// Nominal mesh force on the line of action per face width (N/mm), when the ISO 6336-1
    /// method B stiffness is the mesh model.
    pub iso_tooth_load_n_per_mm: Option<f64>,
}

/// Sun speed above which a run is flagged (rpm): at the pitch radii of planetary sets
/// (50 to 500 mm) it is a pitch-line speed of 150 to 1500 m/s, beyond any gear's rating.
pub const SUSPECT_SPEED_RPM: f64 = 30_000.0;
/// Sun speed below which a run is flagged (rpm): the steady window of whole carrier
/// revolutions then spans hours of simulated time.
pub const SUSPECT_LOW_SPEED_RPM: f64 = 1.0;
/// Damping ratio above which a run is flagged: planetary gear models use 0.01 to 0.1
/// (Kahraman, "Planetary gear train dynamics", ASME Journal of Mechanical Design, 1994);
/// above 0.5 every resonance is flattened.
pub const SUSPECT_DAMPING_RATIO: f64 = 0.5;
/// Backlash above which a run is flagged, in normal modules: working backlash is a few
/// hundredths of a module; beyond half a module the flanks separate for long stretches.
pub const SUSPECT_BACKLASH_MODULES: f64 = 0.5;
/// `transient_decay` below which a run is flagged: ln(1/f) beyond ln(10⁹) = 20.7, three
/// times the transient of the default 10⁻³, buys nothing in double precision but time.
pub const SUSPECT_TRANSIENT_DECAY: f64 = 1e-9;
/// Specific tooth load below which the ISO stiffness is flagged (N/mm): ISO 6336-1 method B
/// is stated for F_t/b ≥ 100 N/mm, and its load correction (factor (F_t/b)/100 below) is not
/// applied, so below 50 N/mm the stiffness is more than twice too high.
pub const SUSPECT_ISO_LOAD_N_PER_MM: f64 = 50.0;

/// The plausibility warnings of a valid system: values the rules accept that are far outside
/// what the model was built and checked for (each names the key, the value, the bound and
/// why). Empty for the shipped systems.
pub fn plausibility(s: &Suspects) -> Vec<String> {
    let mut w = Vec::new();
    let rpm = s.sun_speed_rpm;
    if rpm > SUSPECT_SPEED_RPM {
        w.push(format!(
            "operating.sun_speed_rpm = {rpm} is above {SUSPECT_SPEED_RPM} rpm (pitch-line speeds beyond any gear's rating)"
        ));
    } else if rpm > 0.0 && rpm < SUSPECT_LOW_SPEED_RPM {
        w.push(format!(
            "operating.sun_speed_rpm = {rpm} is below {SUSPECT_LOW_SPEED_RPM} rpm (the steady window of whole revolutions is very long)"
        ));
    }
    for (key, z) in [
        ("damping.mesh_ratio", s.mesh_damping_ratio),
        ("damping.bearing_ratio", s.bearing_damping_ratio),
    ] {
        if z == 0.0 {
            w.push(format!(
                "{key} = 0: an undamped model has no steady state at a resonance and its transient never decays"
            ));
        } else if z > SUSPECT_DAMPING_RATIO {
            w.push(format!(
                "{key} = {z} is above {SUSPECT_DAMPING_RATIO} (planetary gear models use 0.01 to 0.1)"
            ));
        }
    }
    if let (Some(b), Some(m)) = (s.backlash_m, s.module_m)
        && b > SUSPECT_BACKLASH_MODULES * m
    {
        w.push(format!(
            "mesh.backlash_um = {} is above {SUSPECT_BACKLASH_MODULES} normal modules ({} µm): the flanks separate for long stretches",
            b * 1e6,
            SUSPECT_BACKLASH_MODULES * m * 1e6
        ));
    }
    let f = s.transient_decay;
    if f < SUSPECT_TRANSIENT_DECAY {
        w.push(format!(
            "solver.transient_decay = {f:e} is below {SUSPECT_TRANSIENT_DECAY:e}: the transient lasts {:.0} times that of the default 1e-3 for no gain in double precision",
            (1.0 / f).ln() / 1e3f64.ln()
        ));
    }
    if let Some(q) = s.iso_tooth_load_n_per_mm
        && q < SUSPECT_ISO_LOAD_N_PER_MM
    {
        w.push(format!(
            "the tooth load is {q:.1} N/mm, below {SUSPECT_ISO_LOAD_N_PER_MM} N/mm: the ISO 6336-1 method B stiffness (stated for ≥ 100 N/mm, no load correction applied) is more than twice too high"
        ));
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain() -> Suspects {
        Suspects {
            sun_speed_rpm: 1128.0,
            mesh_damping_ratio: 0.05,
            bearing_damping_ratio: 0.02,
            backlash_m: Some(0.1e-3),
            module_m: Some(3.8e-3),
            transient_decay: 1e-3,
            iso_tooth_load_n_per_mm: Some(300.0),
        }
    }

    #[test]
    fn each_rule_fires_alone_and_names_its_key() {
        assert!(plausibility(&plain()).is_empty());
        let cases: [(Suspects, &str); 7] = [
            (
                Suspects {
                    sun_speed_rpm: 1e7,
                    ..plain()
                },
                "operating.sun_speed_rpm",
            ),
            (
                Suspects {
                    sun_speed_rpm: 0.01,
                    ..plain()
                },
                "operating.sun_speed_rpm",
            ),
            (
                Suspects {
                    mesh_damping_ratio: 0.0,
                    ..plain()
                },
                "damping.mesh_ratio",
            ),
            (
                Suspects {
                    bearing_damping_ratio: 0.9,
                    ..plain()
                },
                "damping.bearing_ratio",
            ),
            (
                Suspects {
                    backlash_m: Some(5e-3),
                    ..plain()
                },
                "mesh.backlash_um",
            ),
            (
                Suspects {
                    transient_decay: 1e-300,
                    ..plain()
                },
                "solver.transient_decay",
            ),
            (
                Suspects {
                    iso_tooth_load_n_per_mm: Some(3.0),
                    ..plain()
                },
                "tooth load",
            ),
        ];
        for (s, key) in cases {
            let w = plausibility(&s);
            assert_eq!(w.len(), 1, "{w:?}");
            assert!(w[0].contains(key), "{w:?}");
        }
    }
}
