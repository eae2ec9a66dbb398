//! The flexible ring gear as a set of modes (modal synthesis; `docs/RING.md`).
//!
//! Owns: [`RingMode`] and [`RingModel`], the `ring-modes.v1` CSV format (columns in
//! [`COLUMNS`], documented by `schemas/ring-modes.v1.json` and `docs/RING.md`) and its parser,
//! the analytic thin ring on an elastic foundation ([`analytic_thin_ring`]) and [`load`], which
//! turns a system's `[ring]` settings ([`RingInput`]) into a modal set. No file I/O: the caller
//! passes a closure that reads a file by the path written in `ring.modes_file`.
//!
//! **Shape convention.** θ is the fixed-frame angle. A mode of circumferential order m ≥ 1 and
//! orientation θ_o (0 for [`Orientation::Cos`], π/(2m) for [`Orientation::Sin`]) has, at the
//! mesh radius and per unit modal coordinate q,
//!
//! - radial displacement w(θ) = R cos(m(θ − θ_o)) (positive outwards),
//! - tangential displacement v(θ) = T sin(m(θ − θ_o)) (positive in +θ),
//!
//! and for m = 0 the uniform w = R, v = T. For an inextensible thin ring T = −R/m
//! (v' = −w). The modal mass is the generalised mass of that shape (kinetic energy
//! ½ M q̇²), i.e. normalised to unit radial amplitude R = 1 at the mesh radius (a structure's
//! mode to the larger of |R| and |T| = 1, [`scaled_mode`]). A structure's m = 0 torsion mode
//! (R = 0) gives T at the operating pitch radius instead, the twist of the mesh surface carried
//! there by a rigid tooth ([`torsion_pitch_tangential`]): T = 1 and M the generalised mass at
//! unit tangential amplitude at the pitch point.

use std::f64::consts::PI;
use std::sync::Arc;

use crate::model::excitation::RingSettings;
use crate::model::frd::{self, CalculixSettings, CircleMode};
use crate::model::gearset::GearSet;
use crate::model::lumped_params::LumpedParams;
use crate::model::material::Material;
use crate::model::raw::{RawRing, RingModelKind, RingSource};
use crate::model::ring_fe::{self, Family, FeModes, ModeClass, RingFeCache, SupportStiffness};
use crate::model::ring_structure::RingStructure;
use crate::source::{SourceMap, SpecError};

/// Type of a ring mode (the paper's Table 3 classification).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RingModeType {
    /// m nodal diameters (travelling-wave capable pair).
    NodalDiameter,
    /// Axisymmetric nodal-circle mode, "up swing".
    NodalCircleUp,
    /// Axisymmetric nodal-circle mode, "down swing".
    NodalCircleDown,
    /// Coupled nodal diameter + nodal circle, type 1.
    Coupling1,
    /// Coupled nodal diameter + nodal circle, type 2.
    Coupling2,
    /// Not classified.
    Unclassified,
}

impl RingModeType {
    /// Every type, in declaration order.
    pub const ALL: [Self; 6] = [
        Self::NodalDiameter,
        Self::NodalCircleUp,
        Self::NodalCircleDown,
        Self::Coupling1,
        Self::Coupling2,
        Self::Unclassified,
    ];

    /// Stable kebab-case name (the `type` column of `ring-modes.v1`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NodalDiameter => "nodal-diameter",
            Self::NodalCircleUp => "nodal-circle-up",
            Self::NodalCircleDown => "nodal-circle-down",
            Self::Coupling1 => "coupling-1",
            Self::Coupling2 => "coupling-2",
            Self::Unclassified => "unclassified",
        }
    }

    /// Parse a stable name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.as_str() == s)
    }
}

/// Orientation of a mode of order m ≥ 1: the cos or sin twin (θ_o = 0 or π/(2m)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Orientation {
    /// w = R cos(mθ).
    Cos,
    /// w = R cos(m(θ − π/(2m))) = R sin(mθ).
    Sin,
}

impl Orientation {
    /// Stable name (`cos` or `sin`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Cos => "cos",
            Self::Sin => "sin",
        }
    }
}

/// One elastic mode of the ring (shape convention in the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RingMode {
    /// Label, e.g. `3ND-a`.
    pub label: String,
    /// Free-ring natural frequency (Hz, > 0).
    pub frequency_hz: f64,
    /// Modal damping ratio (0 ≤ ζ < 1).
    pub damping_ratio: f64,
    /// Modal mass (kg) of the shape with unit radial amplitude at the mesh radius (unit
    /// tangential amplitude at the pitch point for a structure's m = 0 torsion mode; module
    /// docs).
    pub modal_mass: f64,
    /// Circumferential order m (nodal diameters); 0 for nodal-circle and breathing modes.
    pub order: u32,
    /// Which twin.
    pub orientation: Orientation,
    /// R: radial amplitude at the mesh radius per unit modal coordinate (normally 1).
    pub radial: f64,
    /// T: tangential amplitude at the mesh radius per unit modal coordinate.
    pub tangential: f64,
    /// Mode type.
    pub kind: RingModeType,
}

impl RingMode {
    /// Angular offset θ_o of the shape (rad).
    pub fn theta_o(&self) -> f64 {
        match (self.orientation, self.order) {
            (_, 0) | (Orientation::Cos, _) => 0.0,
            (Orientation::Sin, m) => PI / (2.0 * f64::from(m)),
        }
    }

    /// (radial w, tangential v) at the fixed-frame angle `theta` per unit modal coordinate.
    pub fn shape_at(&self, theta: f64) -> (f64, f64) {
        if self.order == 0 {
            return (self.radial, self.tangential);
        }
        let a = f64::from(self.order) * (theta - self.theta_o());
        (self.radial * a.cos(), self.tangential * a.sin())
    }

    /// Modal stiffness M ω² (N/m).
    pub fn modal_stiffness(&self) -> f64 {
        let w = 2.0 * PI * self.frequency_hz;
        self.modal_mass * w * w
    }
}

/// A ring's modal set.
#[derive(Debug, Clone, PartialEq)]
pub struct RingModel {
    /// Modes (the order of the source; the analytic set ascends in frequency).
    pub modes: Vec<RingMode>,
    /// Radius at which the shapes are given (m): the ring pitch radius.
    pub mesh_radius: f64,
    /// Where the modes came from, in words (`table paper-l-ring-modes.csv`, `analytic thin ring`).
    pub source: String,
}

impl RingModel {
    /// This ring made axisymmetric, for an analysis whose equations must repeat every mesh
    /// cycle (the harmonic balance, `solve::balance`): every mode of order m ≥ 1 paired with
    /// the nearest-frequency mode of its order and the other orientation, the pair given their
    /// mean frequency, damping ratio, modal mass and shape amplitudes, and a mode left without
    /// such a partner given a twin of its own (the other orientation, label `…-twin`). An
    /// axisymmetric body has its m ≥ 1 modes in exact twins; a set whose twins are split (the
    /// paper's Table 2: 0.02–0.2 %, an FE model's round-off or a slightly non-axisymmetric
    /// ring) or cut off (Table 2's coupling type 2, whose twin lies beyond its 20 modes) is that
    /// body within the split. `None` when the modes already are in exact twins.
    pub fn with_exact_twins(&self) -> Option<RingModel> {
        let mut modes = self.modes.clone();
        let mut used = vec![false; modes.len()];
        let mut twins = Vec::new();
        let mut changed = false;
        for i in 0..modes.len() {
            if used[i] || modes[i].order == 0 {
                continue;
            }
            used[i] = true;
            let (order, orient, f) = (modes[i].order, modes[i].orientation, modes[i].frequency_hz);
            let partner = (0..modes.len())
                .filter(|&j| !used[j] && modes[j].order == order && modes[j].orientation != orient)
                .min_by(|&a, &b| {
                    let d = |k: usize| (modes[k].frequency_hz - f).abs();
                    d(a).total_cmp(&d(b))
                });
            let Some(j) = partner else {
                let mut t = modes[i].clone();
                t.orientation = match orient {
                    Orientation::Cos => Orientation::Sin,
                    Orientation::Sin => Orientation::Cos,
                };
                t.label = format!("{}-twin", t.label);
                twins.push(t);
                changed = true;
                continue;
            };
            used[j] = true;
            // Frequency, damping ratio, modal mass, R, T: the data twins share.
            let data = |m: &RingMode| {
                [
                    m.frequency_hz,
                    m.damping_ratio,
                    m.modal_mass,
                    m.radial,
                    m.tangential,
                ]
            };
            let (a, b) = (data(&modes[i]), data(&modes[j]));
            let pair: [f64; 5] = std::array::from_fn(|n| 0.5 * (a[n] + b[n]));
            for k in [i, j] {
                let m = &mut modes[k];
                changed |= data(m) != pair;
                [
                    m.frequency_hz,
                    m.damping_ratio,
                    m.modal_mass,
                    m.radial,
                    m.tangential,
                ] = pair;
            }
        }
        modes.extend(twins);
        changed.then(|| RingModel {
            modes,
            mesh_radius: self.mesh_radius,
            source: format!("{}, made axisymmetric (exact twins)", self.source),
        })
    }
}

/// One column of the ring-modes format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// `number`, `integer` or `string`.
    pub kind: &'static str,
    /// Unit (`1` dimensionless, `-` for text).
    pub unit: &'static str,
    /// Whether the column must be present.
    pub required: bool,
}

const fn col(name: &'static str, kind: &'static str, unit: &'static str, req: bool) -> Column {
    Column {
        name,
        kind,
        unit,
        required: req,
    }
}

/// The columns of `ring-modes.v1`, in the order of `schemas/ring-modes.v1.json`.
pub const COLUMNS: [Column; 9] = [
    col("label", "string", "-", true),
    col("frequency_hz", "number", "Hz", true),
    col("damping_ratio", "number", "1", false),
    col("modal_mass_kg", "number", "kg", true),
    col("order", "integer", "1", true),
    col("orientation", "string", "-", true),
    col("radial", "number", "1", true),
    col("tangential", "number", "1", true),
    col("type", "string", "-", true),
];

use crate::model::csv::{Row, err};

/// Parse a `ring-modes.v1` CSV text; `file` labels the messages, `default_damping` fills an
/// empty or absent `damping_ratio`.
///
/// Format: CSV (`model::csv::records`: quoted fields, a UTF-8 byte order mark); lines starting
/// with `#` (after leading blanks) and blank lines are ignored; the first other line is the
/// header (column names, any order); each further line is one mode. Every
/// error names the file, the 1-based line and the column (as `key`).
pub fn parse_ring_modes(
    file: &str,
    text: &str,
    default_damping: f64,
) -> Result<Vec<RingMode>, SpecError> {
    let mut lines = crate::model::csv::records(file, text)?.into_iter();
    let header = lines.next().ok_or_else(|| {
        err(
            file,
            None,
            "",
            "no header line (expected the columns of schemas/ring-modes.v1.json)",
        )
    })?;
    let header_line = header.line;
    let cols: Vec<(&str, bool)> = COLUMNS.iter().map(|c| (c.name, c.required)).collect();
    let index = crate::model::csv::header_index(file, header_line, &header.fields, &cols)?;
    let names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    let mut modes = Vec::new();
    for rec in lines {
        let row = Row {
            file,
            line: rec.line,
            fields: &rec.fields,
            index: &index,
            names: &names,
        };
        modes.push(mode_of(&row, default_damping)?);
    }
    if modes.is_empty() {
        return Err(err(
            file,
            Some(header_line),
            "",
            "the table has a header but no modes",
        ));
    }
    Ok(modes)
}

/// The mode of the data line `row` of a `ring-modes.v1` table (`default_damping` where
/// `damping_ratio` is empty or absent).
fn mode_of(row: &Row, default_damping: f64) -> Result<RingMode, SpecError> {
    let label = row.text(0)?.to_string();
    let frequency_hz = row.number(1)?;
    if frequency_hz <= 0.0 {
        return Err(row.err(1, format!("must be > 0 (got {frequency_hz})")));
    }
    let damping_ratio = if row.field(2).is_empty() {
        default_damping
    } else {
        row.number(2)?
    };
    if !(0.0..1.0).contains(&damping_ratio) {
        return Err(row.err(2, format!("must be in [0, 1) (got {damping_ratio})")));
    }
    let modal_mass = row.number(3)?;
    if modal_mass <= 0.0 {
        return Err(row.err(3, format!("must be > 0 kg (got {modal_mass})")));
    }
    let order_text = row.text(4)?;
    let order: u32 = order_text.parse().map_err(|_| {
        row.err(
            4,
            format!("must be a non-negative integer (got `{order_text}`)"),
        )
    })?;
    let orientation = match row.text(5)? {
        "cos" => Orientation::Cos,
        "sin" => Orientation::Sin,
        other => {
            return Err(row.err(5, format!("must be `cos` or `sin` (got `{other}`)")));
        }
    };
    let radial = row.number(6)?;
    let tangential = row.number(7)?;
    let type_text = row.text(8)?;
    let kind = RingModeType::from_name(type_text).ok_or_else(|| {
        let known: Vec<&str> = RingModeType::ALL.iter().map(|t| t.as_str()).collect();
        row.err(
            8,
            format!(
                "unknown mode type `{type_text}` (known: {})",
                known.join(", ")
            ),
        )
    })?;
    Ok(RingMode {
        label,
        frequency_hz,
        damping_ratio,
        modal_mass,
        order,
        orientation,
        radial,
        tangential,
        kind,
    })
}

/// Rim section of the thin-ring idealisation, from the gear geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimSection {
    /// Face width b (m).
    pub width: f64,
    /// Rim thickness h = outer radius − ring root radius (m).
    pub thickness: f64,
    /// Mean radius R = (outer + root)/2 (m).
    pub mean_radius: f64,
}

impl RimSection {
    /// The rim of the gear set's ring, or `None` with h ≤ 0.
    pub fn of(g: &GearSet) -> Option<Self> {
        let thickness = g.ring.blank - g.ring.root;
        (thickness > 0.0 && g.face_width > 0.0).then_some(Self {
            width: g.face_width,
            thickness,
            mean_radius: 0.5 * (g.ring.blank + g.ring.root),
        })
    }

    /// Cross-section area A = b h (m²).
    pub fn area(&self) -> f64 {
        self.width * self.thickness
    }

    /// Second moment of area for in-plane bending I = b h³/12 (m⁴).
    pub fn second_moment(&self) -> f64 {
        self.width * self.thickness.powi(3) / 12.0
    }

    /// Thin-ring modal mass for unit radial amplitude (kg): kinetic energy of
    /// w = cos mθ, v = −sin(mθ)/m gives M = ρ A R π (1 + 1/m²) for m ≥ 1, and of w = 1,
    /// v = 0 gives M = 2π ρ A R for m = 0.
    pub fn modal_mass(&self, density: f64, m: u32) -> f64 {
        let base = density * self.area() * self.mean_radius * PI;
        if m == 0 {
            2.0 * base
        } else {
            let m = f64::from(m);
            base * (1.0 + 1.0 / (m * m))
        }
    }
}

/// Inextensional flexural ω_m² (rad²/s²) of a thin ring on a radial elastic foundation
/// (k_f per unit circumference, N/m²):
///
/// ω_m² = [EI m²(m² − 1)²/R⁴ + k_f m²] / (ρA (m² + 1))
///
/// (Rayleigh quotient of w = cos mθ, v = −sin(mθ)/m with bending energy
/// ½ ∫ EI (w'' + w)²/R⁴ R dθ, foundation energy ½ ∫ k_f w² R dθ and kinetic energy
/// ½ ∫ ρA (ẇ² + v̇²) R dθ; the free-ring limit is Soedel, *Vibrations of Shells and Plates*,
/// 3rd ed., §5.4 (inextensional ring), and the foundation term as in Wu & Parker 2008,
/// J. Sound Vib. 317, for rings on elastic foundations.)
pub fn flexural_omega_sq(e: f64, i: f64, rho: f64, a: f64, r: f64, kf: f64, m: u32) -> f64 {
    let m2 = f64::from(m).powi(2);
    (e * i * m2 * (m2 - 1.0).powi(2) / r.powi(4) + kf * m2) / (rho * a * (m2 + 1.0))
}

/// Breathing (m = 0, extensional) ω_0² = E/(ρR²) + k_f/(ρA) (Soedel §5.3).
pub fn breathing_omega_sq(e: f64, rho: f64, a: f64, r: f64, kf: f64) -> f64 {
    e / (rho * r * r) + kf / (rho * a)
}

/// The analytic thin ring of the rim `rim` (b, h = outer − root radius, mean radius R,
/// A = b h, I = b h³/12) of material `material` (E, ρ) on a radial foundation of `foundation`
/// N/m³ (times b: N/m² per unit circumference): the breathing mode m = 0 and, for
/// m = 2..=`max_order`, a cos/sin pair of inextensional flexural modes (R = 1, T = −1/m),
/// ascending in frequency, every mode with damping ratio `damping`.
///
/// The shapes are the rim's: the mesh radius is taken to move with the rim's neutral line
/// (thin-ring assumption, tooth layer rigid).
pub fn analytic_thin_ring(
    rim: &RimSection,
    material: &Material,
    max_order: usize,
    foundation: f64,
    damping: f64,
) -> Vec<RingMode> {
    let e = material.youngs_modulus;
    let rho = material.density;
    let (a, i, r) = (rim.area(), rim.second_moment(), rim.mean_radius);
    let kf = foundation * rim.width;
    let hz = |w2: f64| w2.sqrt() / (2.0 * PI);
    let mut modes = vec![RingMode {
        label: "breathing".to_string(),
        frequency_hz: hz(breathing_omega_sq(e, rho, a, r, kf)),
        damping_ratio: damping,
        modal_mass: rim.modal_mass(rho, 0),
        order: 0,
        orientation: Orientation::Cos,
        radial: 1.0,
        tangential: 0.0,
        kind: RingModeType::NodalCircleUp,
    }];
    for m in 2..=max_order as u32 {
        let f = hz(flexural_omega_sq(e, i, rho, a, r, kf, m));
        for (orientation, twin) in [(Orientation::Cos, "a"), (Orientation::Sin, "b")] {
            modes.push(RingMode {
                label: format!("{m}ND-{twin}"),
                frequency_hz: f,
                damping_ratio: damping,
                modal_mass: rim.modal_mass(rho, m),
                order: m,
                orientation,
                radial: 1.0,
                tangential: -1.0 / f64::from(m),
                kind: RingModeType::NodalDiameter,
            });
        }
    }
    modes.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
    modes
}

/// The ring body's geometry as the system file gives it, validated with the system:
/// `[ring.structure]` and `[ring.calculix]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RingBody {
    /// The validated `[ring.structure]`, when given.
    pub structure: Option<RingStructure>,
    /// How a CalculiX `.frd` is read (`ring.source = "calculix"` only).
    pub calculix: Option<CalculixSettings>,
    /// The structure's modes by the built-in FE ([`RingBody::with_fe`]: computed for
    /// `ring.source = "structure"`, whichever `ring.model`).
    pub fe_modes: Option<Arc<FeModes>>,
    /// The structure's static support stiffness at the mesh circle ([`RingBody::with_fe`],
    /// whenever a structure is given): the default supports of the rigid ring.
    pub support: Option<SupportStiffness>,
    /// The default supports of the modal ring's body when the structure's modes are coupled
    /// (`ring.source = "structure"`; for `ring.model = "rigid"` only where the split exists,
    /// for the resonance map's coupled analysis, [`crate::model::system::System::with_ring_modes`]):
    /// [`Self::support`] with the quasi-static radial compliance of the coupled m = 1 modes
    /// ([`ring_fe::statics::modal_radial_compliance`]) and the torsional compliance of the
    /// coupled m = 0 torsion modes ([`ring_fe::statics::modal_torsional_compliance`]) taken
    /// out, so the structure's m = 1 and m = 0 torsional static compliances at the mesh are
    /// each counted once (docs/RING.md, "The rigid limit").
    pub modal_support: Option<SupportStiffness>,
}

impl RingBody {
    /// Validate `[ring.structure]` and, for `ring.source = "calculix"`, `[ring.calculix]`,
    /// against the gear set, naming the key of every broken rule.
    pub fn from_raw(
        map: &SourceMap,
        raw: Option<&RawRing>,
        gears: Option<&GearSet>,
    ) -> Result<Self, SpecError> {
        let Some(r) = raw else {
            return Ok(Self::default());
        };
        let structure = r
            .structure
            .as_ref()
            .map(|s| RingStructure::from_raw(map, s, gears))
            .transpose()?;
        if r.source == Some(RingSource::Structure) && structure.is_none() {
            return Err(map.error(
                "ring.source",
                "source = \"structure\" needs a [ring.structure] table",
            ));
        }
        let calculix = if r.source == Some(RingSource::Calculix) {
            if r.modes_file.is_none() {
                return Err(map.error(
                    "ring.modes_file",
                    "source = \"calculix\" needs modes_file (the CalculiX .frd)",
                ));
            }
            let s = CalculixSettings::from_raw(map, r.calculix.as_ref(), gears, structure.as_ref());
            Some(s?)
        } else {
            None
        };
        Ok(Self {
            structure,
            calculix,
            fe_modes: None,
            support: None,
            modal_support: None,
        })
    }

    /// This body with the FE results a system needs, taken from (or computed into) `cache`:
    /// the structure's static support stiffness whenever a structure is given, and its modes
    /// when `settings` take the modes from it (`source = "structure"`: the modal ring couples
    /// them, the rigid ring takes their quasi-static compliance at the meshes into its
    /// supports, [`pattern_compliance`]). A failed analysis is an error at the
    /// `ring.structure` key of `map`.
    pub fn with_fe(
        mut self,
        map: &SourceMap,
        settings: &RingSettings,
        material: &Material,
        cache: &RingFeCache,
    ) -> Result<Self, SpecError> {
        let Some(st) = &self.structure else {
            return Ok(self);
        };
        let (elastic, probes) = fe_inputs(st, material);
        let opts = ring_fe::FeOptions::default();
        let err = |e: ring_fe::RingFeError| map.error("ring.structure", e.to_string());
        let surface = mesh_surface(st);
        let support = cache
            .support_stiffness(&st.section, &elastic, &opts, &surface)
            .map_err(err)?;
        self.support = Some(*support);
        if settings.source == RingSource::Structure {
            let fe = cache
                .modes(&st.section, &elastic, &opts, &probes)
                .map_err(err)?;
            let top = settings.max_frequency_hz.unwrap_or(f64::INFINITY);
            let coupled: Vec<&ring_fe::FeMode> =
                fe.modes.iter().filter(|f| f.freq_hz <= top).collect();
            let held = modal_support(map, st, &elastic, &surface, &support, &coupled);
            // The rigid ring needs no split; its modes coupled in for the resonance map's
            // coupled analysis use it where it exists.
            self.modal_support = match settings.model {
                RingModelKind::Modal => Some(held?),
                RingModelKind::Rigid => held.ok(),
            };
            self.fe_modes = Some(fe);
        }
        Ok(self)
    }
}

/// The static support `support` of the structure `st` less the compliances the `coupled` FE
/// modes hold: the m = 1 modes' radial one, the m = 0 torsion modes' torsional one on the same
/// surface as the static solution ([`RingBody::modal_support`]). Modes that hold as much as the
/// static solution or more are an error at `ring.structure`.
fn modal_support(
    map: &SourceMap,
    st: &RingStructure,
    elastic: &ring_fe::Elastic,
    surface: &ring_fe::statics::Surface,
    support: &SupportStiffness,
    coupled: &[&ring_fe::FeMode],
) -> Result<SupportStiffness, SpecError> {
    let err = |e: ring_fe::RingFeError| map.error("ring.structure", e.to_string());
    let c = ring_fe::statics::modal_radial_compliance(coupled.iter().copied());
    let held = support.less_radial_compliance(c).ok_or_else(|| {
        map.error(
            "ring.structure",
            format!(
                "the coupled m = 1 modes' quasi-static radial compliance at the mesh \
                 circle ({c:.4e} m/N) is not below the structure's static compliance \
                 ({:.4e} m/N)",
                1.0 / support.radial_n_per_m
            ),
        )
    })?;
    let opts = ring_fe::FeOptions::default();
    let ct = ring_fe::statics::modal_torsional_compliance(
        &st.section,
        elastic,
        &opts,
        surface,
        coupled.iter().copied(),
    )
    .map_err(err)?;
    held.less_torsional_compliance(ct).ok_or_else(|| {
        map.error(
            "ring.structure",
            format!(
                "the coupled m = 0 torsion modes' quasi-static torsional compliance at the \
                 mesh surface ({ct:.4e} rad/(N·m)) is not below the structure's static \
                 compliance ({:.4e} rad/(N·m))",
                1.0 / support.torsional_n_m_per_rad
            ),
        )
    })
}

/// The surface of `st` where the meshes act: the cylinder of the mesh point's radius R (the
/// body's inner surface, the root circle) over the rim's width.
pub fn mesh_surface(st: &RingStructure) -> ring_fe::statics::Surface {
    ring_fe::statics::Surface {
        r_m: st.mesh_point.r_m,
        z_min_m: 0.0,
        z_max_m: st.rim_width_m,
    }
}

/// The quasi-static compliance of ring modes at the ring meshes in the rigid ring's three
/// patterns: the rotation u (every ring mesh deflected alike) and the translations x, y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternCompliance {
    /// Along the rotation pattern, on the lumped ring's u = r_b θ, m/N.
    pub rotation_m_per_n: f64,
    /// Along the translation patterns (the mean of x and y), m/N.
    pub translation_m_per_n: f64,
}

/// The compliance that `modes` (per unit modal coordinate, stiffness M ω²) add at ring meshes
/// whose planets sit at `angles` (rad, fixed frame, t = 0) with operating pressure angle
/// `alpha_r`, in each pattern p of the rigid ring's mesh gradient (Lin & Parker 1999 eq. 2:
/// 1 for u, −sin(ψ_n + α_r) for x, cos(ψ_n + α_r) for y): the work-equivalent
/// pᵀ C p / (pᵀ p)² of the modes' compliance at the meshes C_ij = Σ_k G_ki G_kj / (M_k ω_k²),
/// G_kn = −sin α_r w_k(ψ_n) + cos α_r v_k(ψ_n) as the coupled model has it. A rigid ring
/// whose support has compliance c in pattern p answers a mesh load F p with the same work.
///
/// With N equally spaced planets the sums pick the harmonics the N meshes alias onto the
/// rigid ring (docs/RING.md §7.3, "What N meshes see"): m ≡ 0 (mod N) onto u, each twin pair
/// adding ((sin α_r R)² + (cos α_r T)²) / (M ω²) (an m = 0 mode (−sin α_r R + cos α_r T)² /
/// (M ω²)), and m ≡ ±1 (mod N) onto x and y, each pair adding the same expression; the
/// other harmonics add nothing.
pub fn pattern_compliance<'a>(
    modes: impl IntoIterator<Item = &'a RingMode>,
    angles: &[f64],
    alpha_r: f64,
) -> PatternCompliance {
    let (sa, ca) = alpha_r.sin_cos();
    let hx: Vec<f64> = angles.iter().map(|&p| -(p + alpha_r).sin()).collect();
    let hy: Vec<f64> = angles.iter().map(|&p| (p + alpha_r).cos()).collect();
    let ones = vec![1.0; angles.len()];
    let along = |p: &[f64], g: &[f64]| -> f64 {
        let pp: f64 = p.iter().map(|v| v * v).sum();
        let pg: f64 = p.iter().zip(g).map(|(a, b)| a * b).sum();
        // One planet on the line x or y cannot load that translation: no compliance in it.
        if pp < 1e-12 { 0.0 } else { pg * pg / (pp * pp) }
    };
    let mut out = PatternCompliance {
        rotation_m_per_n: 0.0,
        translation_m_per_n: 0.0,
    };
    for m in modes {
        let g: Vec<f64> = angles
            .iter()
            .map(|&p| {
                let (w, v) = m.shape_at(p);
                -sa * w + ca * v
            })
            .collect();
        let k = m.modal_stiffness();
        out.rotation_m_per_n += along(&ones, &g) / k;
        out.translation_m_per_n += 0.5 * (along(&hx, &g) + along(&hy, &g)) / k;
    }
    out
}

/// The FE material of `material` and the probes of `st` (mesh point, rim probe).
pub fn fe_inputs(
    st: &RingStructure,
    material: &Material,
) -> (ring_fe::Elastic, [ring_fe::Point; 2]) {
    let elastic = ring_fe::Elastic {
        youngs_pa: material.youngs_modulus,
        poisson: material.poisson_ratio,
        density_kg_m3: material.density,
    };
    let probes = [st.mesh_point, st.rim_probe].map(|p| ring_fe::Point {
        r_m: p.r_m,
        z_m: p.z_m,
    });
    (elastic, probes)
}

/// Modes below this frequency (Hz) of an imported FE result are free-body motions (zero
/// eigenvalues up to round-off) and are left out: the ring's rigid-body DOF carry them.
pub const RIGID_BODY_HZ: f64 = 1.0;

/// Relative frequency gap within which two modes of one harmonic m ≥ 1 are a doublet's twins
/// (an axisymmetric model's twins agree to round-off; a coarse 3-D mesh splits them by far less
/// than 1 %).
pub const TWIN_GAP: f64 = 0.01;

/// (cos part, sin part) of a circle mode of harmonic m ≥ 1 as the (R, T, Z) of the `cos` and
/// the `sin` shape of the module's convention: u_r = C_r cos + S_r sin, u_θ = C_θ cos + S_θ
/// sin gives cos part (C_r, S_θ, C_z) and sin part (S_r, −C_θ, S_z).
fn twin_parts(c: &CircleMode) -> ([f64; 3], [f64; 3]) {
    let [(cr, sr), (ct, st), (cz, sz)] = c.coefficients;
    ([cr, st, cz], [sr, -ct, sz])
}

/// The (c₁, c₂) unit combination of a twin pair whose sin part is smallest (the smaller
/// eigenvector of the 2×2 Gram matrix of the sin parts).
fn cos_combination(b1: [f64; 3], b2: [f64; 3]) -> (f64, f64) {
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let (g11, g12, g22) = (dot(b1, b1), dot(b1, b2), dot(b2, b2));
    // Eigenvector of the smaller eigenvalue of [[g11, g12], [g12, g22]].
    let half = 0.5 * (g11 - g22);
    let lam = 0.5 * (g11 + g22) - (half * half + g12 * g12).sqrt();
    let (x, y) = if g12.abs() > 1e-300 {
        (g12, lam - g11)
    } else if g11 <= g22 {
        (1.0, 0.0)
    } else {
        (0.0, 1.0)
    };
    let n = x.hypot(y);
    (x / n, y / n)
}

/// `c₁ x + c₂ y`.
fn combine(c: (f64, f64), x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|j| c.0 * x[j] + c.1 * y[j])
}

/// A mode shape at the mesh circle: order, twin, (R, T, Z) in m per unit modal coordinate of
/// generalised mass `unit_mass_kg`, and the shape's largest displacement anywhere (m).
struct CircleShape {
    /// Order m.
    m: u32,
    /// Twin.
    o: Orientation,
    /// (R, T, Z) at the mesh circle, m.
    rtz: [f64; 3],
    /// Generalised mass of the shape as given, kg.
    unit_mass_kg: f64,
    /// Largest displacement of the shape anywhere, m.
    max_disp_m: f64,
}

/// The ring mode of `shape`, scaled so that the larger of R and T is +1 (by the shape's largest
/// displacement instead when it hardly moves the mesh circle in-plane: below 10⁻⁶ of it), with
/// modal mass = unit mass / scale².
fn scaled_mode(
    label: String,
    freq_hz: f64,
    shape: &CircleShape,
    kind: RingModeType,
    damping: f64,
) -> RingMode {
    let [r, t, _] = shape.rtz;
    let mut s = if r.abs() >= t.abs() { r } else { t };
    if s.abs() < 1e-6 * shape.max_disp_m {
        s = shape.max_disp_m.max(f64::MIN_POSITIVE);
    }
    RingMode {
        label,
        frequency_hz: freq_hz,
        damping_ratio: damping,
        modal_mass: shape.unit_mass_kg / (s * s),
        order: shape.m,
        orientation: shape.o,
        radial: r / s,
        tangential: t / s,
        kind,
    }
}

/// `-a` / `-b` for the cos / sin twin of m ≥ 1, nothing for m = 0.
fn twin_tag(m: u32, o: Orientation) -> &'static str {
    match (m, o) {
        (0, _) => "",
        (_, Orientation::Cos) => "-a",
        (_, Orientation::Sin) => "-b",
    }
}

/// One imported mode of order `m` and orientation `o` with mesh-circle (R, T, Z) `rtz`,
/// scaled as [`scaled_mode`] says; its type from the circle's energy split.
fn imported(c: &CircleMode, m: u32, o: Orientation, rtz: [f64; 3], damping: f64) -> RingMode {
    let kind = match m {
        0 if c.energy_split[1] > 0.5 => RingModeType::Unclassified,
        0 => RingModeType::NodalCircleUp,
        _ if c.energy_split[2] > 0.5 => RingModeType::Coupling1,
        _ => RingModeType::NodalDiameter,
    };
    let shape = CircleShape {
        m,
        o,
        rtz,
        unit_mass_kg: c.modal_mass_kg,
        max_disp_m: c.max_disp_m,
    };
    let label = format!("{m}ND{}-ccx{}", twin_tag(m, o), c.number);
    scaled_mode(label, c.freq_hz, &shape, kind, damping)
}

/// Ring modes from CalculiX modes seen on the mesh circle: free-body modes (below
/// [`RIGID_BODY_HZ`]) left out; an m = 0 mode as it is, but for a torsion mode (u_θ holding
/// more than half the circle's energy) whose tangential amplitude is carried to the operating
/// pitch point by a rigid tooth, T × `torsion_lever` (R_pitch / R of the mesh circle: the
/// built-in route's lever, [`torsion_pitch_tangential`]); consecutive modes of one m ≥ 1
/// within [`TWIN_GAP`] a twin pair, recombined into the `cos` and `sin` shapes of the
/// module's convention (the lower frequency to `cos`); a lone m ≥ 1 mode taken as the `cos` or
/// `sin` shape that holds more of it. Every shape is scaled as [`imported`] says.
pub fn modes_from_circle(circle: &[CircleMode], damping: f64, torsion_lever: f64) -> Vec<RingMode> {
    let elastic: Vec<&CircleMode> = circle
        .iter()
        .filter(|c| c.freq_hz >= RIGID_BODY_HZ)
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < elastic.len() {
        let c = elastic[k];
        let m = c.harmonic;
        let (a1, b1) = twin_parts(c);
        if m == 0 {
            let [(cr, _), (ct, _), (cz, _)] = c.coefficients;
            let lever = if c.energy_split[1] > 0.5 {
                torsion_lever
            } else {
                1.0
            };
            out.push(imported(
                c,
                0,
                Orientation::Cos,
                [cr, lever * ct, cz],
                damping,
            ));
            k += 1;
            continue;
        }
        let twin = elastic
            .get(k + 1)
            .filter(|d| d.harmonic == m && (d.freq_hz - c.freq_hz).abs() <= TWIN_GAP * c.freq_hz);
        if let Some(d) = twin {
            let (a2, b2) = twin_parts(d);
            let cc = cos_combination(b1, b2);
            let cs = (-cc.1, cc.0);
            out.push(imported(
                c,
                m,
                Orientation::Cos,
                combine(cc, a1, a2),
                damping,
            ));
            out.push(imported(
                d,
                m,
                Orientation::Sin,
                combine(cs, b1, b2),
                damping,
            ));
            k += 2;
            continue;
        }
        let norm = |x: [f64; 3]| x.iter().map(|v| v * v).sum::<f64>();
        if norm(a1) >= norm(b1) {
            out.push(imported(c, m, Orientation::Cos, a1, damping));
        } else {
            out.push(imported(c, m, Orientation::Sin, b1, damping));
        }
        k += 1;
    }
    out
}

/// What the ring model of a system is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingInput<'a> {
    /// The validated `[ring]` settings.
    pub settings: &'a RingSettings,
    /// The validated ring body geometry (`[ring.structure]`, `[ring.calculix]`).
    pub body: &'a RingBody,
    /// The rim of the ring gear (`None` without gear geometry or with a rim of zero
    /// thickness): what the analytic ring needs.
    pub rim: Option<RimSection>,
    /// The gear material (E, ρ of the analytic ring).
    pub material: &'a Material,
    /// Radius at which the shapes are given (m): the ring pitch radius, the lumped ring
    /// radius for a lumped-only system.
    pub mesh_radius: f64,
    /// The ring's operating pitch radius R_pitch = r_b / cos α_r (m; r_b the lumped ring's
    /// base radius, α_r the ring–planet operating pressure angle of the lumped model): the
    /// radius of the point where the line of action crosses the pitch circle, to which the
    /// m = 0 torsion modes' twist is carried ([`torsion_pitch_tangential`]).
    pub pitch_radius_m: f64,
    /// The system's name, labelling messages that belong to no file.
    pub system_name: &'a str,
}

impl<'a> RingInput<'a> {
    /// The ring input of a system with `[ring]` settings `settings`, ring body `body`, gear
    /// set `gears`, material `material`, lumped parameters `lumped` (the ring's base radius
    /// and operating pressure angle) and name `name`.
    pub fn new(
        settings: &'a RingSettings,
        body: &'a RingBody,
        gears: Option<&GearSet>,
        material: &'a Material,
        lumped: &LumpedParams,
        name: &'a str,
    ) -> Self {
        let r_b = lumped.ring.radius;
        Self {
            settings,
            body,
            rim: gears.and_then(RimSection::of),
            material,
            mesh_radius: gears.map_or(r_b, |g| g.ring.pitch),
            pitch_radius_m: r_b / lumped.alpha_r.cos(),
            system_name: name,
        }
    }
}

fn scaled(mut modes: Vec<RingMode>, scale: f64) -> Vec<RingMode> {
    let f = scale.sqrt();
    for m in &mut modes {
        m.frequency_hz *= f;
    }
    modes
}

/// The modal set a system names, whatever `ring.model` says: the table when
/// `ring.modes_file` is given (read through `read_file`, the path as written), else the
/// analytic set when `ring.source = "analytic"`, else `None`. `stiffness_scale` is applied
/// (frequencies × √scale, modal masses unchanged).
pub fn load_modes(
    input: &RingInput,
    read_file: &dyn Fn(&str) -> Result<String, String>,
) -> Result<Option<RingModel>, SpecError> {
    let s = input.settings;
    let (modes, source) = match (s.source, s.modes_file.as_deref()) {
        (RingSource::Table, Some(path)) => {
            let text = read_named(path, read_file)?;
            (
                parse_ring_modes(path, &text, s.damping_ratio)?,
                format!("table {path}"),
            )
        }
        (RingSource::Table | RingSource::Calculix, None) => return Ok(None),
        (RingSource::Calculix, Some(path)) => {
            let text = read_named(path, read_file)?;
            (
                calculix_modes(input, path, &text)?,
                format!("calculix {path}"),
            )
        }
        (RingSource::Structure, _) => (structure_modes(input)?, "ring structure FE".into()),
        (RingSource::Analytic, _) => {
            let rim = input.rim.ok_or_else(|| SpecError {
                file: format!("system `{}`", input.system_name),
                line: None,
                key: "ring.source".to_string(),
                rule: "the analytic ring needs the gear geometry ([gears]) with a rim \
                       thicker than zero (gears.ring.outer_diameter_mm > root diameter)"
                    .to_string(),
            })?;
            let modes = analytic_thin_ring(
                &rim,
                input.material,
                s.max_order,
                s.foundation,
                s.damping_ratio,
            );
            (modes, "analytic thin ring".to_string())
        }
    };
    Ok(Some(RingModel {
        modes: scaled(modes, s.stiffness_scale),
        mesh_radius: input.mesh_radius,
        source,
    }))
}

/// The text of the file `path` names, through `read_file`; an error names the file.
fn read_named(
    path: &str,
    read_file: &dyn Fn(&str) -> Result<String, String>,
) -> Result<String, SpecError> {
    read_file(path).map_err(|e| SpecError {
        file: path.to_string(),
        line: None,
        key: String::new(),
        rule: format!("cannot read the ring modes file: {e}"),
    })
}

/// The ring modes of the CalculiX result `text` (file `path`) as `[ring.calculix]` says to
/// read it ([`modes_from_circle`]).
pub fn calculix_modes(
    input: &RingInput,
    path: &str,
    text: &str,
) -> Result<Vec<RingMode>, SpecError> {
    let settings = input.body.calculix.as_ref().ok_or_else(|| SpecError {
        file: format!("system `{}`", input.system_name),
        line: None,
        key: "ring.source".to_string(),
        rule: "source = \"calculix\" was not validated with its [ring.calculix] settings".into(),
    })?;
    let res = frd::parse_frd(path, text)?;
    let circle = frd::circle_modes(path, &res, settings)?;
    let lever = input.pitch_radius_m / settings.mesh_circle_radius_m;
    let modes = modes_from_circle(&circle, input.settings.damping_ratio, lever);
    if modes.is_empty() {
        return Err(SpecError {
            file: path.to_string(),
            line: None,
            key: String::new(),
            rule: format!(
                "no elastic mode (every mode below {RIGID_BODY_HZ} Hz or above \
                 ring.calculix.max_frequency_hz)"
            ),
        });
    }
    Ok(modes)
}

/// The ring model a run uses: `None` for `ring.model = "rigid"`, otherwise the modal set of
/// [`load_modes`] (table or analytic, `stiffness_scale` applied, mesh radius = ring pitch
/// radius).
pub fn load(
    input: &RingInput,
    read_file: &dyn Fn(&str) -> Result<String, String>,
) -> Result<Option<RingModel>, SpecError> {
    if input.settings.model == RingModelKind::Rigid {
        return Ok(None);
    }
    match load_modes(input, read_file)? {
        Some(m) => Ok(Some(m)),
        None => Err(SpecError {
            file: format!("system `{}`", input.system_name),
            line: None,
            key: "ring.modes_file".to_string(),
            rule: "ring.model = \"modal\" needs modes_file or source = \"analytic\"".to_string(),
        }),
    }
}

/// The ring modes of `[ring.structure]` by the built-in finite elements
/// ([`ring_fe::analyse`] with its default options, probes at the structure's mesh point and
/// rim probe; the body's cached analysis when [`RingBody::with_fe`] made one): rigid-body
/// motions left out, the m = 0 torsion modes' tangential amplitude carried to the pitch point
/// ([`torsion_pitch_tangential`]), each mode scaled as [`scaled_mode`] says (the same rule as
/// the CalculiX import, so the two routes compare), ascending in frequency.
fn structure_modes(input: &RingInput) -> Result<Vec<RingMode>, SpecError> {
    let err = |rule: String| SpecError {
        file: format!("system `{}`", input.system_name),
        line: None,
        key: "ring.structure".to_string(),
        rule,
    };
    let st = input
        .body
        .structure
        .as_ref()
        .ok_or_else(|| err("source = \"structure\" needs a [ring.structure] table".into()))?;
    let (elastic, probes) = fe_inputs(st, input.material);
    let opts = ring_fe::FeOptions::default();
    let fe = match &input.body.fe_modes {
        Some(fe) => Arc::clone(fe),
        None => {
            let fe = ring_fe::analyse(&st.section, &elastic, &opts, &probes);
            Arc::new(fe.map_err(|e| err(e.to_string()))?)
        }
    };
    let pitch_t = torsion_pitch_tangential(st, &elastic, &opts, &fe, input.pitch_radius_m)
        .map_err(|e| err(e.to_string()))?;
    let mut modes = modes_of_fe(&fe, &pitch_t, input.settings.damping_ratio);
    if let Some(top) = input.settings.max_frequency_hz {
        modes.retain(|m| m.frequency_hz <= top);
    }
    Ok(modes)
}

/// The tangential amplitude T_k = V̄_k R_pitch / R (m/√kg, unit modal mass) that each m = 0
/// torsion mode of `fe` carries to the operating pitch circle of radius
/// `pitch_radius_m` = r_b / cos α_r ([`RingInput::pitch_radius_m`]), by mode of `fe` (`None`
/// for the other modes). V̄_k is the surface average over the mesh surface of
/// radius R ([`mesh_surface`], [`ring_fe::statics::torsion_surface_tangential`]), the average
/// the static support and its modal reduction use: under the mode the body twists by
/// θ_k = V̄_k / R, and a rigid tooth on the twisting body carries its pitch point by R_pitch θ_k
/// along the circle. Along the line of action that is cos α_r T_k = R_pitch cos α_r θ_k =
/// r_b θ_k, the lumped ring's rotation coordinate u = r_b θ: the mode's quasi-static
/// compliance on u, (cos α_r T_k)² / ω_k², is r_b² V̄_k² / (ω_k² R²), the part
/// [`RingBody::modal_support`] took out of r_b² / k_θ, so support plus modes is the static
/// torsional compliance on u exactly.
pub fn torsion_pitch_tangential(
    st: &RingStructure,
    elastic: &ring_fe::Elastic,
    opts: &ring_fe::FeOptions,
    fe: &FeModes,
    pitch_radius_m: f64,
) -> Result<Vec<Option<f64>>, ring_fe::RingFeError> {
    let surface = mesh_surface(st);
    let v_bar = ring_fe::statics::torsion_surface_tangential(
        &st.section,
        elastic,
        opts,
        &surface,
        &fe.modes,
    )?;
    let lever = pitch_radius_m / surface.r_m;
    Ok(v_bar.into_iter().map(|v| v.map(|v| v * lever)).collect())
}

/// The ring modes of the FE result `fe` (rigid-body motions left out, scaled as
/// [`scaled_mode`] says, damping ratio `damping`), ascending in frequency. A mode whose entry
/// of `pitch_tangential` (by mode of `fe`) is `Some(T)` enters with tangential amplitude T
/// (unit modal mass) instead of its value at the mesh point: the m = 0 torsion modes with T at
/// the pitch point ([`torsion_pitch_tangential`]), so, with R = 0 and T scaled to 1, their
/// modal mass is 1/T² (kg at unit tangential amplitude at the pitch point). Every other mode
/// keeps (R, T) at the mesh point (probe 0).
pub fn modes_of_fe(fe: &FeModes, pitch_tangential: &[Option<f64>], damping: f64) -> Vec<RingMode> {
    let mut out = Vec::new();
    for (k, f) in fe.modes.iter().enumerate() {
        if f.class == ModeClass::RigidBody {
            continue;
        }
        let o = match f.family {
            Family::Antisymmetric => Orientation::Sin,
            _ => Orientation::Cos,
        };
        let kind = match f.class {
            ModeClass::NodalDiameter => RingModeType::NodalDiameter,
            ModeClass::NodalCircle | ModeClass::Breathing => RingModeType::NodalCircleUp,
            ModeClass::Coupling => RingModeType::Coupling1,
            _ => RingModeType::Unclassified,
        };
        let max_disp_m = f
            .shape
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
            .fold(0.0, f64::max);
        let mut rtz = f.at_probes[0];
        if let Some(&Some(t)) = pitch_tangential.get(k) {
            rtz[1] = t;
        }
        let shape = CircleShape {
            m: f.harmonic,
            o,
            rtz,
            unit_mass_kg: 1.0,
            max_disp_m,
        };
        let label = format!("{}ND{}-fe{}", f.harmonic, twin_tag(f.harmonic, o), k + 1);
        out.push(scaled_mode(label, f.freq_hz, &shape, kind, damping));
    }
    out.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
    out
}
