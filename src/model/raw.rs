//! Raw system-file types: the TOML format of one planetary gear set and its operating point,
//! field for field, before any validation.
//!
//! Owns: the serde/JSON-Schema mirror of `sweeps/systems/*.toml` (`schemas/system.v1.json` is
//! generated from these types and a test keeps the two equal). Units are in the field names
//! (`_mm`, `_deg`, `_rpm`, `_kw`, `_n_per_m`, ...). Unknown keys are errors everywhere.
//! [`crate::model::system::System::from_raw`] is the one constructor that validates a
//! [`RawSystem`] into the types the rest of the crate uses.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One planetary gear set (2K-H: sun input, ring fixed, carrier output) and its operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSystem {
    /// Short name of the system, used in reports. Default: the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text: where the data come from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Tooth geometry. Optional: a purely lumped system (e.g. Lin & Parker 1999) omits it and
    /// gives every lumped parameter in `[lumped]` instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gears: Option<RawGears>,
    /// Material of all gears. Default: steel, E = 210 GPa, ν = 0.3, ρ = 7850 kg/m³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<RawMaterial>,
    /// Operating point: sun speed and the transmitted load.
    pub operating: RawOperating,
    /// Planet count, spacing and mesh phasing.
    pub planets: RawPlanets,
    /// Bearing and torsional support stiffnesses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supports: Option<RawSupports>,
    /// Carrier body (the paper gives no carrier data; see the defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier: Option<RawCarrier>,
    /// Mean mesh stiffness model used for the lumped model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<RawMesh>,
    /// Overrides of derived lumped parameters, so a published lumped system can be entered
    /// directly. Every value given here replaces the one derived from `[gears]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lumped: Option<RawLumped>,
    /// Manufacturing and assembly errors along the lines of action.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<RawErrors>,
    /// Damping ratios.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<RawDamping>,
    /// Time integration settings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<RawSolver>,
    /// The ring gear's flexibility (rigid by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring: Option<RawRing>,
}

/// The ring gear body: rigid, or flexible through a set of modes (`docs/RING.md`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRing {
    /// `"rigid"` (default) or `"modal"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<RingModelKind>,
    /// Where the modes come from: `"table"` (default; `modes_file`), `"analytic"` (thin ring
    /// on an elastic foundation from the rim geometry), `"structure"` (built-in finite elements
    /// of `[ring.structure]`) or `"calculix"` (a CalculiX `.frd` named by `modes_file`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<RingSource>,
    /// Modal table (CSV, `schemas/ring-modes.v1.json`), relative to the system file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes_file: Option<String>,
    /// Analytic ring: highest circumferential order m (2..=32). Default 8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_order: Option<i64>,
    /// Analytic ring: radial foundation stiffness per unit circumference and unit face width,
    /// in N/m³ (≥ 0; 0 = free ring). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foundation_n_per_m3: Option<f64>,
    /// Modal damping ratio for modes without their own (0 ≤ ζ < 1). Default 0.02.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Fixed-frame angle of the rim displacement probe in degrees. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measure_angle_deg: Option<f64>,
    /// Multiply every modal stiffness by this factor (> 0; a stiffening study). Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_scale: Option<f64>,
    /// `source = "structure"`: couple only the FE modes at or below this frequency in Hz
    /// (> 0; the paper's set is its first 20 modes, up to 2.6 kHz). Default: every mode the
    /// analysis keeps (6 per harmonic and family, harmonics 0..=10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_frequency_hz: Option<f64>,
    /// The ring body's cross-section (rim, axial web, radial flange, clamp), for
    /// `source = "structure"` (built-in finite elements) and `gearsweep ring`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<RawRingStructure>,
    /// How a CalculiX result file (`source = "calculix"`, `modes_file` = the `.frd`) is read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calculix: Option<RawCalculix>,
}

/// The ring body's r–z cross-section (`docs/RING.md`, "Ring structure"). z runs along the gear
/// axis from the rim's plain side face (z = 0) towards the web; the rim spans
/// z = 0..`rim_width_mm`, the mesh circle sits at the rim's mid-width. Every length is a plain
/// key, so each can be a sweep axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRingStructure {
    /// Radial thickness of the rim in mm (> 0), outward from the rim's inner diameter.
    pub rim_thickness_mm: f64,
    /// Axial width of the rim in mm (> 0). Default: `gears.face_width_mm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_width_mm: Option<f64>,
    /// Inner diameter of the rim in mm, at or above the ring gear's root circle (the rim must
    /// not cut into the teeth). Default: the ring's root diameter (required without `[gears]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_inner_diameter_mm: Option<f64>,
    /// Radial thickness in mm (≥ 0) of a solid layer inward of the rim's inner diameter that
    /// stands for the teeth (their mass and some stiffness), at most the tooth depth
    /// (addendum + dedendum). Default 0: the teeth are ignored (docs/RING.md says why).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teeth_layer_mm: Option<f64>,
    /// The L's axial leg: a cylindrical web on the rim's side face z = `rim_width_mm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub web: Option<RawRingWeb>,
    /// The L's radial leg: a flange outward from the web's (or, without a web, the rim's)
    /// outer surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flange: Option<RawRingFlange>,
    /// Where the body is held (required: a free body is no ring gear mount).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clamp: Option<RawRingClamp>,
}

/// The axial cylindrical web of an L-shaped ring body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRingWeb {
    /// Radial wall thickness in mm (> 0).
    pub thickness_mm: f64,
    /// Axial length in mm (> 0), from the rim's side face z = `rim_width_mm`.
    pub length_mm: f64,
    /// Radial distance in mm (≥ 0) from the rim's outer surface in to the web's outer surface
    /// (0: flush with the rim). The web must stand on the rim's side face. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inset_mm: Option<f64>,
}

/// The radial flange of an L-shaped ring body, outward from the leg it stands on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRingFlange {
    /// Axial thickness in mm (> 0).
    pub thickness_mm: f64,
    /// Radial length in mm (> 0), outward from the outer surface of the web (or rim).
    pub length_mm: f64,
    /// Axial distance in mm (≥ 0) from the far end of the web (or rim) back to the flange's
    /// far face (0: flush with the end). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_mm: Option<f64>,
}

/// The clamp of the ring body: u_r = u_θ = u_z = 0 on a face, or on one circle of a face.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRingClamp {
    /// Which face is held: `"flange"` (the flange's far face, bolted to the housing),
    /// `"web-end"` (the web's end face), `"rim-outer"` (the rim's outer cylinder, seated in a
    /// bore) or `"rim-side"` (the rim's plain side face z = 0).
    pub face: RingClampFace,
    /// Clamp only the circle of this diameter in mm on an axial face (a bolt circle; must lie
    /// on the face). Default: the whole face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub circle_diameter_mm: Option<f64>,
}

/// A face of the ring body a clamp can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum RingClampFace {
    /// The flange's far axial face.
    Flange,
    /// The web's end face.
    WebEnd,
    /// The rim's outer cylindrical face.
    RimOuter,
    /// The rim's plain side face z = 0.
    RimSide,
}

/// Reading a CalculiX modal result (`.frd`, ASCII) as ring modes. The model's gear axis is its
/// z axis through the origin; θ is measured from its +x axis towards +y.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCalculix {
    /// Radius of the mesh circle in the model's length unit converted to mm (> 0): the nodes
    /// whose displacements the coupled model takes. Default: the ring's root radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_circle_radius_mm: Option<f64>,
    /// Axial position of the mesh circle in mm. Default: half the rim width from
    /// `[ring.structure]`, else half of `gears.face_width_mm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_circle_z_mm: Option<f64>,
    /// Nodes within this distance in mm (> 0) of the mesh circle are on it. Default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance_mm: Option<f64>,
    /// Units of the CalculiX model: `"si"` (m, kg, s; default) or `"mm-t-s"` (mm, tonne, s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<CalculixUnits>,
    /// Modes above this frequency in Hz are left out (> 0). Default: none left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_frequency_hz: Option<f64>,
}

/// Unit system of a CalculiX model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CalculixUnits {
    /// m, kg, s, N.
    Si,
    /// mm, tonne, s, N.
    MmTS,
}

/// Ring model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum RingModelKind {
    /// Rigid ring body (Lin & Parker's three DOF only).
    Rigid,
    /// Rigid ring body plus elastic modes (modal synthesis).
    Modal,
}

/// Source of the ring modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum RingSource {
    /// A modal table file (FE export or the shipped paper set).
    Table,
    /// Analytic thin ring on an elastic foundation.
    Analytic,
    /// Built-in finite elements of `[ring.structure]`.
    Structure,
    /// A CalculiX modal result (`modes_file` = the `.frd`), read as in `[ring.calculix]`.
    Calculix,
}

/// Eccentricity (run-out) of one body: amplitude and angular position at t = 0.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawEccentricity {
    /// Eccentricity amplitude in µm (≥ 0). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_um: Option<f64>,
    /// Angle of the eccentricity at t = 0 in degrees, in the body's frame. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<f64>,
}

/// A periodic mesh-cycle error (tooth profile / pitch error or loaded transmission error) as a
/// Fourier series in the mesh-cycle fraction τ: e(τ) = Σ_h A_h sin(2π h τ + φ_h).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMeshError {
    /// Amplitudes A_h in µm of harmonics h = 1, 2, … (≥ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_um: Option<Vec<f64>>,
    /// Phases φ_h in degrees (same length as the amplitudes; default zeros).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<Vec<f64>>,
}

/// Errors along the lines of action. Each rotates with its own body.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawErrors {
    /// Sun eccentricity (rotates with the sun).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun: Option<RawEccentricity>,
    /// Ring eccentricity (fixed in space).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring: Option<RawEccentricity>,
    /// Carrier eccentricity (rotates with the carrier: shifts every planet pin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier: Option<RawEccentricity>,
    /// Planet eccentricity, the same for every planet (rotates with each planet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planet: Option<RawEccentricity>,
    /// Per-planet eccentricities (overrides `planet`; one entry per planet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planets: Option<Vec<RawEccentricity>>,
    /// Tangential planet pin position error of each planet in µm (one per planet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pin_tangential_um: Option<Vec<f64>>,
    /// Radial planet pin position error of each planet in µm (one per planet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pin_radial_um: Option<Vec<f64>>,
    /// Sun–planet tooth profile/pitch error or loaded transmission error per mesh cycle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_mesh: Option<RawMeshError>,
    /// Ring–planet tooth profile/pitch error or loaded transmission error per mesh cycle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring_mesh: Option<RawMeshError>,
}

/// Damping ratios.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDamping {
    /// Mesh damping ratio ζ_m: c = 2 ζ_m √(k_mean m_eq) (0 ≤ ζ < 1). Default 0.05
    /// (Kahraman 1994 uses 0.01–0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_ratio: Option<f64>,
    /// Bearing/support damping ratio ζ_b: c = 2 ζ_b √(k m) per support spring. Default 0.02.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bearing_ratio: Option<f64>,
}

/// Time integration settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSolver {
    /// `"rk4"` (default, explicit) or `"newmark"` (implicit average acceleration with contact
    /// iterations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scheme: Option<Scheme>,
    /// Time steps per mesh cycle (≥ 8). Default 64 (halving the step then changes every RMS
    /// metric by < 1 % from 500 to 7000 rpm; docs/SOLVER.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_per_mesh_cycle: Option<i64>,
    /// Minimum time steps per period of the highest natural frequency (≥ 2). Default 8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_per_mode_period: Option<i64>,
    /// Carrier revolutions recorded in the steady window (integer ≥ 1). Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_revolutions: Option<i64>,
    /// The transient is discarded until the slowest damped mode has decayed by this factor
    /// (0 < f < 1). Default 1e-3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transient_decay: Option<f64>,
    /// Include the gyroscopic and centripetal terms of the rotating carrier frame. Default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscopic: Option<bool>,
}

/// Integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Classical fourth-order Runge–Kutta, fixed step.
    Rk4,
    /// Newmark average acceleration (β = 1/4, γ = 1/2) with contact iterations.
    Newmark,
}

/// Tooth geometry of the three gears (spur, helix angle 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawGears {
    /// Normal module m_n in mm (> 0).
    pub module_mm: f64,
    /// Normal pressure angle α_n of the basic rack in degrees (0 < α_n < 45).
    pub pressure_angle_deg: f64,
    /// Face width b in mm (> 0), common to all meshes.
    pub face_width_mm: f64,
    /// Basic-rack dedendum coefficient h_fP/m_n used by ISO 6336-1 (C_B). Default 1.25.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rack_dedendum_coefficient: Option<f64>,
    /// Which centre distance the carrier uses: `"sun-planet"`, `"ring-planet"`, `"mean"`
    /// (default) of the two no-backlash working centre distances, or a number in mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier_radius: Option<RawCarrierRadius>,
    /// Sun gear (external).
    pub sun: RawGear,
    /// Planet gear (external); all planets are identical.
    pub planet: RawGear,
    /// Ring gear (internal).
    pub ring: RawGear,
}

/// The carrier radius choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum RawCarrierRadius {
    /// A carrier radius (planet-centre circle radius) in mm.
    Millimetres(f64),
    /// One of the derived working centre distances.
    Rule(CarrierRadiusRule),
}

/// Which derived working centre distance becomes the carrier radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CarrierRadiusRule {
    /// The sun–planet working centre distance.
    SunPlanet,
    /// The ring–planet working centre distance.
    RingPlanet,
    /// The mean of the two (default).
    Mean,
}

/// One gear's teeth and blank. Profile shift is taken from `profile_shift`, else derived from
/// the addendum (x = h_a/m − 1 external, x = 1 − h_a/m internal), else 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawGear {
    /// Number of teeth (integer, ≥ 3).
    pub teeth: i64,
    /// Profile shift coefficient x (dimensionless). Default: from the addendum, else 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile_shift: Option<f64>,
    /// Addendum h_a in mm. Default: m(1 + x) external, m(1 − x) internal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub addendum_mm: Option<f64>,
    /// Dedendum h_f in mm. Default: m(1.25 − x) external, m(1.25 + x) internal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dedendum_mm: Option<f64>,
    /// Bore diameter in mm (sun, planet; 0 = solid). Default 0 for the sun, 0.4 × pitch
    /// diameter for a planet (a bearing seat).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bore_diameter_mm: Option<f64>,
    /// Ring only: outer diameter of the rim in mm. Default: root diameter + 3 m_n.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outer_diameter_mm: Option<f64>,
}

/// Gear material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    /// Young's modulus in GPa (> 0). Default 210.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_gpa: Option<f64>,
    /// Poisson's ratio (0 ≤ ν < 0.5). Default 0.3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Density in kg/m³ (> 0). Default 7850.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
}

/// Operating point: the sun speed, the rated load (exactly one of `power_kw` and
/// `sun_torque_nm`) and the load law that carries the rated load to the speed of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawOperating {
    /// Sun (input) speed in rpm (≥ 0).
    pub sun_speed_rpm: f64,
    /// Rated power in kW (≥ 0), transmitted at `rated_speed_rpm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub power_kw: Option<f64>,
    /// Rated sun (input) torque in N·m (≥ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_torque_nm: Option<f64>,
    /// Sun speed in rpm (> 0) at which the rated load is given. Needed to turn a rated power
    /// into the torque of the `"torque"` law, or a rated torque into the power of the
    /// `"power"` law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rated_speed_rpm: Option<f64>,
    /// How the load follows the sun speed: `"torque"` (default; the rated sun torque at every
    /// speed, as on a test rig with a torque-controlled brake) or `"power"` (the rated power at
    /// every speed, T_s = P/ω_s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<LoadLaw>,
}

/// How the load of a run follows its sun speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LoadLaw {
    /// The rated sun torque at every speed.
    Torque,
    /// The rated power at every speed: T_s = P/ω_s.
    Power,
}

/// Planets: how many, where, and how their meshes are phased.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawPlanets {
    /// Number of planets N (1 ≤ N ≤ 32).
    pub count: i64,
    /// `"equal"` (default), `"nearest-assemblable"` or `"explicit"` (then `angles_deg`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<Spacing>,
    /// Explicit planet angles ψ_n in degrees, first planet first, with `spacing = "explicit"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles_deg: Option<Vec<f64>>,
    /// `"tooth-count"` (default; Parker & Lin 2004) or `"in-phase"` (the paper's assumption).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phasing: Option<Phasing>,
    /// Refuse planet angles that cannot be assembled (ψ_n (z_s + z_r)/2π not an integer).
    /// Default true; false lets a study force, e.g., equal spacing of 4 planets as the paper did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub enforce_assembly: Option<bool>,
}

/// Planet spacing rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Spacing {
    /// ψ_n = 2π(n − 1)/N; needs (z_s + z_r)/N integer.
    Equal,
    /// ψ_n = 2π k_n/(z_s + z_r), k_n = round((n − 1)(z_s + z_r)/N): always assemblable.
    NearestAssemblable,
    /// `angles_deg` as given.
    Explicit,
}

/// Mesh phasing rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Phasing {
    /// Phases from tooth counts and planet angles (Parker & Lin 2004).
    ToothCount,
    /// All planets mesh in phase (the paper's modelling assumption).
    InPhase,
}

/// Support stiffnesses. Defaults from Lin & Parker (1999): bearings 1e8 N/m; torsional
/// (on u = rθ) 0 for the sun (floating input), 1e9 N/m for the ring (held), 0 for the carrier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSupports {
    /// Sun bearing stiffness, x and y, N/m (≥ 0). Default 1e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_bearing_n_per_m: Option<f64>,
    /// Ring support stiffness, x and y, N/m (≥ 0). Default 1e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring_bearing_n_per_m: Option<f64>,
    /// Carrier bearing stiffness, x and y, N/m (≥ 0). Default 1e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier_bearing_n_per_m: Option<f64>,
    /// Planet bearing stiffness, radial and tangential, N/m (> 0). Default 1e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planet_bearing_n_per_m: Option<f64>,
    /// Sun torsional stiffness on u_s, N/m (≥ 0). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_torsional_n_per_m: Option<f64>,
    /// Ring torsional stiffness on u_r, N/m (≥ 0). Default 1e9.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring_torsional_n_per_m: Option<f64>,
    /// Carrier torsional stiffness on u_c (output shaft), N/m (≥ 0). Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier_torsional_n_per_m: Option<f64>,
}

/// Carrier body data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawCarrier {
    /// Carrier mass in kg (> 0). Default: two steel cheek plates, each b/2 thick, spanning the
    /// planet-centre circle ± the planet tip radius (an estimate; the paper gives none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Carrier polar moment of inertia in kg·m² (> 0). Default: of the same plates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<f64>,
}

/// Mesh stiffness models and contact settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawMesh {
    /// `"iso6336"` (default): ISO 6336-1 method B mesh stiffness c_γα · b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_stiffness: Option<MeanStiffnessModel>,
    /// Time variation of the mesh stiffness: `"pem"` (potential energy method, default with
    /// gears), `"iso"` (constant ISO c_γα b), `"constant"` (the lumped mean stiffness) or
    /// `"table"` (an LTCA mesh cycle from `sun_table` / `ring_table`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_varying: Option<MeshVariation>,
    /// Sun–planet mesh-cycle table (CSV, `schemas/mesh-table.v1.json`), relative to the system
    /// file; with `time_varying = "table"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_table: Option<String>,
    /// Ring–planet mesh-cycle table (CSV), relative to the system file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring_table: Option<String>,
    /// Ramp the PEM stiffness over this fraction of a mesh cycle at each change of the number of
    /// tooth pairs in contact (periodic moving average; 0 ≤ w ≤ 0.25). Models the load-induced
    /// early entry and late release of a loaded tooth pair. Default 0.05.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_smoothing: Option<f64>,
    /// Backlash in µm (≥ 0). Absent: single-sided contact (a mesh force never pulls). Given:
    /// back-side contact once the deflection falls below −backlash.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backlash_um: Option<f64>,
    /// Meshing impact at mesh-in as a periodic force (Fourier series). Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub meshing_impact: Option<bool>,
    /// Harmonics of the meshing-impact Fourier series (1..=64). Default 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_harmonics: Option<i64>,
    /// ISO 6336-1 theoretical correction factor C_M. Default 0.8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iso_cm: Option<f64>,
    /// ISO 6336-1 gear blank factor C_R. Default 1 (solid blanks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iso_cr: Option<f64>,
}

/// Time variation of the mesh stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum MeshVariation {
    /// Potential energy method (needs `[gears]`).
    Pem,
    /// Constant ISO 6336-1 c_γα b (needs `[gears]`).
    Iso,
    /// Constant lumped mean stiffness (`lumped.*_mesh_stiffness_n_per_m` or ISO).
    Constant,
    /// Tabulated stiffness and loaded transmission error over one mesh cycle (LTCA export).
    Table,
}

/// Which model gives the mean mesh stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum MeanStiffnessModel {
    /// ISO 6336-1:2019 method B, c_γα · b.
    Iso6336,
}

/// Overrides of derived lumped parameters (Lin & Parker 1999 notation).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawLumped {
    /// Sun body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun: Option<RawBody>,
    /// Ring body (rigid-body part).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring: Option<RawBody>,
    /// Carrier body; its radius is the planet-centre circle radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrier: Option<RawBody>,
    /// Each planet.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planet: Option<RawBody>,
    /// Mean sun–planet mesh stiffness k_sp in N/m (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_mesh_stiffness_n_per_m: Option<f64>,
    /// Mean ring–planet mesh stiffness k_rp in N/m (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring_mesh_stiffness_n_per_m: Option<f64>,
    /// Sun–planet operating pressure angle α_s in degrees (0 < α < 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sun_pressure_angle_deg: Option<f64>,
    /// Ring–planet operating pressure angle α_r in degrees (0 < α < 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ring_pressure_angle_deg: Option<f64>,
}

/// A lumped body. Give the inertia as `i_over_r2_kg` (I/r², Lin & Parker's form) or as
/// `inertia_kg_m2`, not both.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    /// Mass in kg (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Polar moment of inertia in kg·m² (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<f64>,
    /// Rotational inertia expressed as I/r² in kg (> 0), r the body radius below.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub i_over_r2_kg: Option<f64>,
    /// Body radius in mm (> 0): base radius of sun, ring, planet; planet-centre circle radius
    /// of the carrier.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_mm: Option<f64>,
}

/// Version of the system-file format; `schemas/system.v{N}.json` holds its schema.
pub const SYSTEM_SCHEMA_VERSION: u32 = 1;

/// The JSON Schema of the system-file format, as stored in `schemas/system.v1.json`.
pub fn system_schema_json() -> String {
    let mut schema =
        serde_json::to_value(schemars::schema_for!(RawSystem)).expect("a JSON Schema serialises");
    if let Some(obj) = schema.as_object_mut() {
        obj.insert(
            "$id".into(),
            serde_json::Value::String(format!(
                "https://gearsweep.invalid/schemas/system.v{SYSTEM_SCHEMA_VERSION}.json"
            )),
        );
    }
    serde_json::to_string_pretty(&schema).expect("a JSON value serialises")
}
