//! The operating point and the kinematics and loads it gives.
//!
//! Owns: [`Operating`] and its validation from `[operating]` (speed, the rated load as power or
//! sun torque, and the load law [`LoadLaw`] that carries it to the speed of a run), and
//! [`Kinematics`], the frequencies and torques of a 2K-H set with the ring fixed, from the tooth
//! counts; [`ToothLoad`], the nominal tooth load of a run against the range the mesh-stiffness
//! models are built for. SI units (Hz, rad/s, N·m, W, N); speeds in rpm where the name says so.

use std::f64::consts::PI;

use crate::model::check;
use crate::model::gearset::GearSet;
use crate::model::material::Material;
pub use crate::model::raw::LoadLaw;
use crate::model::raw::RawOperating;
use crate::source::{SourceMap, SpecError};

/// Operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operating {
    /// Sun speed (rpm).
    pub sun_speed_rpm: f64,
    /// Sun (input) torque T_s applied at this speed (N·m), from the rated load by `load`.
    pub sun_torque: f64,
    /// The load law that gave `sun_torque`.
    pub load: LoadLaw,
}

/// ω (rad/s) of a speed in rpm.
fn rad_per_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}

/// The rated speed (rpm, > 0), required by `why`.
fn rated_speed(map: &SourceMap, op: &RawOperating, why: &str) -> Result<f64, SpecError> {
    let key = "operating.rated_speed_rpm";
    match op.rated_speed_rpm {
        None => Err(map.error(key, why)),
        Some(v) => check::pos(map, key, v),
    }
}

impl Operating {
    /// Validate `[operating]`: a speed ≥ 0, exactly one of power and torque as the rated load,
    /// and the load law (default `"torque"`): T_s = the rated torque (a rated power P at the
    /// rated speed n_rated gives P/ω_rated), or, with `"power"`, T_s = P/ω_s (a rated torque
    /// gives P = T ω_rated).
    pub fn from_raw(map: &SourceMap, op: &RawOperating) -> Result<Self, SpecError> {
        let speed = check::nonneg(map, "operating.sun_speed_rpm", op.sun_speed_rpm)?;
        let load = op.load.unwrap_or(LoadLaw::Torque);
        check::opt_pos(map, "operating.rated_speed_rpm", op.rated_speed_rpm)?;
        let sun_torque = match (op.power_kw, op.sun_torque_nm, load) {
            (Some(_), Some(_), _) => {
                return Err(map.error(
                    "operating.power_kw",
                    "give either power_kw or sun_torque_nm, not both",
                ));
            }
            (None, None, _) => {
                return Err(map.error("operating", "give the load as power_kw or sun_torque_nm"));
            }
            (None, Some(t), LoadLaw::Torque) => check::nonneg(map, "operating.sun_torque_nm", t)?,
            (Some(p), None, LoadLaw::Torque) => {
                let p = check::nonneg(map, "operating.power_kw", p)?;
                let n = rated_speed(
                    map,
                    op,
                    "is required with power_kw and load = \"torque\" (the speed the power is \
                     rated at, so that T_s = P/ω_rated); or give sun_torque_nm, or load = \"power\"",
                )?;
                p * 1e3 / rad_per_s(n)
            }
            (p, t, LoadLaw::Power) => {
                let power = match (p, t) {
                    (Some(p), _) => check::nonneg(map, "operating.power_kw", p)? * 1e3,
                    (_, t) => {
                        let t = check::nonneg(map, "operating.sun_torque_nm", t.unwrap_or(0.0))?;
                        let n = rated_speed(
                            map,
                            op,
                            "is required with sun_torque_nm and load = \"power\" (the speed \
                             the torque is rated at, so that P = T ω_rated)",
                        )?;
                        t * rad_per_s(n)
                    }
                };
                if power > 0.0 && speed == 0.0 {
                    return Err(map.error(
                        "operating.load",
                        "load = \"power\" needs a sun speed > 0 (T_s = P/ω_s); use load = \"torque\"",
                    ));
                }
                if power == 0.0 {
                    0.0
                } else {
                    power / rad_per_s(speed)
                }
            }
        };
        Ok(Self {
            sun_speed_rpm: speed,
            sun_torque,
            load,
        })
    }
}

/// Kinematics and loads with the ring fixed (2K-H), derived from tooth counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Sun rotation frequency f_s (Hz).
    pub f_sun: f64,
    /// Carrier rotation frequency f_c = f_s z_s/(z_s + z_r) (Hz).
    pub f_carrier: f64,
    /// Mesh frequency f_mesh = z_r f_c (Hz).
    pub f_mesh: f64,
    /// Planet spin frequency relative to the carrier f_mesh/z_p (Hz).
    pub f_planet_rel: f64,
    /// Sun rotation frequency relative to the carrier f_mesh/z_s (Hz).
    pub f_sun_rel: f64,
    /// Carrier angular speed Ω_c (rad/s).
    pub omega_carrier: f64,
    /// Gear ratio i = n_s/n_c = 1 + z_r/z_s.
    pub ratio: f64,
    /// Sun torque T_s (N·m).
    pub sun_torque: f64,
    /// Carrier (output) torque T_c = T_s (1 + z_r/z_s) (N·m).
    pub carrier_torque: f64,
    /// Ring reaction torque T_r = T_s z_r/z_s (N·m).
    pub ring_torque: f64,
    /// Power P = T_s ω_s (W).
    pub power: f64,
    /// Nominal (static, equal-sharing) mesh force per planet T_s/(N r_b,s) (N).
    pub static_mesh_force: f64,
}

impl Kinematics {
    /// Kinematics of the gear set `g` with `planets` planets at the operating point `op`.
    pub fn of(g: &GearSet, op: &Operating, planets: usize) -> Self {
        let zs = f64::from(g.sun.teeth);
        let zr = f64::from(g.ring.teeth);
        let zp = f64::from(g.planet.teeth);
        let f_sun = op.sun_speed_rpm / 60.0;
        let f_carrier = f_sun * zs / (zs + zr);
        let f_mesh = zr * f_carrier;
        let ts = op.sun_torque;
        Self {
            f_sun,
            f_carrier,
            f_mesh,
            f_planet_rel: f_mesh / zp,
            f_sun_rel: f_mesh / zs,
            omega_carrier: 2.0 * PI * f_carrier,
            ratio: 1.0 + zr / zs,
            sun_torque: ts,
            carrier_torque: ts * (1.0 + zr / zs),
            ring_torque: ts * zr / zs,
            power: ts * 2.0 * PI * f_sun,
            static_mesh_force: ts / (planets as f64 * g.sun.base),
        }
    }
}

/// Smallest nominal tooth load F_t/b (N/mm) of the ISO 6336-1 method B stiffness: below
/// 100 N/mm the standard reduces c' in proportion to the load (ISO 6336-1:2019, clause 9.3),
/// which [`crate::model::stiffness`] does not apply; the potential energy method shares the
/// full-face-contact assumption behind that limit.
pub const MIN_TOOTH_LOAD_N_PER_MM: f64 = 100.0;

/// Largest nominal contact stress σ_H0 (Pa) of a linear-elastic tooth: the static permissible
/// contact stress σ_Hlim Z_NT of case-hardened steel, σ_Hlim = 1500 MPa (ISO 6336-5, quality
/// MQ) with the static life factor Z_NT = 1.6 (ISO 6336-2, N_L ≤ 10⁵). Above it the flanks
/// yield and no linear mesh-stiffness model (ISO, PEM, a linear LTCA table) applies.
pub const MAX_CONTACT_STRESS_PA: f64 = 2400e6;

/// The nominal tooth load of a run's sun–planet mesh and whether the mesh-stiffness models
/// built from tooth geometry (ISO 6336-1 method B, PEM) apply at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothLoad {
    /// Nominal tangential load per face width F_t/b at the sun's reference circle,
    /// F_t = T_s/(N r_s) (N/mm).
    pub per_width_n_per_mm: f64,
    /// Nominal contact stress at the pitch point, ISO 6336-2 σ_H0 = Z_H Z_E √(F_t (u+1)/(d_1 b u))
    /// with Z_ε = 1 (an upper estimate) (Pa).
    pub contact_stress: f64,
}

impl ToothLoad {
    /// The tooth load of the sun–planet mesh of `g` (material `mat`) under `kin`.
    pub fn of(g: &GearSet, mat: &Material, kin: &Kinematics, planets: usize) -> Self {
        let ft = kin.sun_torque / (planets as f64 * g.sun.pitch);
        let per_width = ft / g.face_width;
        let d1 = 2.0 * g.sun.pitch;
        let u = f64::from(g.planet.teeth) / f64::from(g.sun.teeth);
        let aw = g.sun_planet.working_pressure_angle;
        let z_h = (2.0 * aw.cos() / (g.pressure_angle.cos().powi(2) * aw.sin())).sqrt();
        let z_e = (mat.youngs_modulus / (2.0 * PI * (1.0 - mat.poisson_ratio.powi(2)))).sqrt();
        Self {
            per_width_n_per_mm: per_width * 1e-3,
            contact_stress: z_h * z_e * (per_width / d1 * (u + 1.0) / u).sqrt(),
        }
    }

    /// Whether the load lies in the range of the linear mesh-stiffness models:
    /// [`MIN_TOOTH_LOAD_N_PER_MM`] ≤ F_t/b and σ_H0 ≤ [`MAX_CONTACT_STRESS_PA`].
    pub fn in_range(&self) -> bool {
        self.per_width_n_per_mm >= MIN_TOOTH_LOAD_N_PER_MM
            && self.contact_stress <= MAX_CONTACT_STRESS_PA
    }

    /// Why the load is out of range, in words (`None` in range).
    pub fn warning(&self) -> Option<String> {
        if self.per_width_n_per_mm < MIN_TOOTH_LOAD_N_PER_MM {
            return Some(format!(
                "tooth load F_t/b = {:.1} N/mm is below the {MIN_TOOTH_LOAD_N_PER_MM} N/mm the \
                 mesh-stiffness models are built for (ISO 6336-1 clause 9.3): the stiffness is \
                 overestimated",
                self.per_width_n_per_mm
            ));
        }
        if self.contact_stress > MAX_CONTACT_STRESS_PA {
            return Some(format!(
                "nominal contact stress σ_H0 = {:.0} MPa (F_t/b = {:.0} N/mm) exceeds the static \
                 limit {:.0} MPa of case-hardened steel: the flanks yield and the linear \
                 mesh-stiffness models do not apply",
                self.contact_stress * 1e-6,
                self.per_width_n_per_mm,
                MAX_CONTACT_STRESS_PA * 1e-6
            ));
        }
        None
    }
}
