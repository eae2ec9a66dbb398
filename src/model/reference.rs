//! Published reference values: the one copy of every number the tests and
//! `gearsweep validate` (docs/VALIDATION.md) compare the engine against.
//!
//! Owns the typed view of `tests/data/reference/published.toml`, which is embedded in the
//! binary ([`PUBLISHED_TOML`]), so this module does no I/O. Every table carries a `source`: a
//! key of docs/REFERENCES.md ("[Lin & Parker 1999] Table 2") and the table or figure; values
//! that are derived from a source rather than printed in it say so in their source. Units are
//! in the field names (SI unless a name says otherwise).
//!
//! The file is parsed once on first use ([`published`]); the unit tests of this module parse
//! it, so a malformed file fails `cargo test`, and check the transcription for internal
//! consistency (Table 4 against Tables 2 and 5, the ISO inputs against
//! `model::stiffness::tr_6336_30_example_1`, the shipped ring-mode table against Table 2).

use std::sync::OnceLock;

use serde::Deserialize;

/// Text of `tests/data/reference/published.toml`.
pub const PUBLISHED_TOML: &str = include_str!("../../tests/data/reference/published.toml");

/// A reference file that does not parse into [`Published`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// TOML syntax, a missing or unknown key, or a wrong type.
    #[error("published reference values: {0}")]
    Parse(#[from] toml::de::Error),
}

/// Every published reference value.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Published {
    /// The L-shaped flexible ring gear paper (`[paper]` in docs/REFERENCES.md).
    pub paper: Paper,
    /// Lumped planetary free vibration, [Lin & Parker 1999].
    pub lin_parker_1999: LinParker,
    /// ISO 6336-1 method B mesh stiffness, [ISO/TR 6336-30:2017] example 1.
    pub iso_tr_6336_30_example_1: IsoExample,
    /// Potential-energy-method regression pair of `[ROSS]`.
    pub pem_ross_pair: RossPair,
    /// Selection rules for the paper's set, derived from [Parker 2000] and [Parker & Lin 2004].
    pub selection: Selection,
    /// Modal solutions of axisymmetric bodies for the ring finite elements.
    pub ring_fe: Vec<RingFeValue>,
}

/// One reference number of the ring finite elements.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingFeValue {
    /// The body (`annular-plate-clamped-free`, `clamped-cylinder`, `thick-ring-3d`).
    pub case: String,
    /// The quantity, unit suffix included (`fundamental_n2_hz`, `lambda2_b0.3_n1`).
    pub quantity: String,
    /// The value.
    pub value: f64,
    /// Source (and `derived` for a computed value).
    pub source: String,
}

impl Published {
    /// The ring-FE reference value `quantity` of `case`, if present.
    pub fn ring_fe_value(&self, case: &str, quantity: &str) -> Option<f64> {
        self.ring_fe
            .iter()
            .find(|v| v.case == case && v.quantity == quantity)
            .map(|v| v.value)
    }
}

/// Parse a reference file.
pub fn parse(text: &str) -> Result<Published, ReferenceError> {
    Ok(toml::from_str(text)?)
}

/// The embedded reference values, parsed on first use.
///
/// # Panics
///
/// If the embedded file does not parse; the unit tests of this module parse it, so a
/// malformed file cannot pass `cargo test`.
pub fn published() -> &'static Published {
    static CELL: OnceLock<Published> = OnceLock::new();
    CELL.get_or_init(|| parse(PUBLISHED_TOML).expect("embedded published.toml parses"))
}

/// The paper's tables and figures used for verification.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paper {
    /// Table 1: the gear set.
    pub table1: Table1,
    /// Geometry derived from Table 1 (involute relations).
    pub geometry: Vec<GeometryValue>,
    /// Table 2: ring natural frequencies.
    pub table2: Table2,
    /// Table 4: nodal-diameter resonance speeds (paper convention).
    pub table4: Table4,
    /// Table 5: rim fluctuation amplitudes at the resonance speeds.
    pub table5: Table5,
    /// Fig. 8: the moving-load beat.
    pub fig8: Fig8,
}

/// Per-gear values of Table 1 (mm).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerGearMm {
    /// Sun (mm).
    pub sun: f64,
    /// Planet (mm).
    pub planet: f64,
    /// Ring (mm).
    pub ring: f64,
}

/// The paper's Table 1: spur 2K-H set, ring fixed, sun input.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table1 {
    /// Source.
    pub source: String,
    /// Sun teeth z_s.
    pub sun_teeth: u32,
    /// Planet teeth z_p.
    pub planet_teeth: u32,
    /// Ring teeth z_r.
    pub ring_teeth: u32,
    /// Normal module (mm).
    pub normal_module_mm: f64,
    /// Normal pressure angle (degrees).
    pub normal_pressure_angle_deg: f64,
    /// Face width (mm).
    pub face_width_mm: f64,
    /// Addenda (mm).
    pub addendum_mm: PerGearMm,
    /// Dedenda (mm).
    pub dedendum_mm: PerGearMm,
    /// Young's modulus (GPa).
    pub youngs_modulus_gpa: f64,
    /// Density (g/cm³).
    pub density_g_per_cm3: f64,
    /// Sun input speed (rpm).
    pub sun_speed_rpm: f64,
    /// Input power (kW).
    pub power_kw: f64,
}

/// One value with its tolerance (absolute, in the value's unit) and source.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryValue {
    /// Name of the quantity, unit suffix included (`base_radius_sun_mm`).
    pub quantity: String,
    /// The value.
    pub value: f64,
    /// Absolute tolerance.
    pub tolerance: f64,
    /// Source (and formula for a derived value).
    pub source: String,
}

/// One mode of the paper's Table 2.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table2Mode {
    /// Order 1..=20 (ascending frequency).
    pub order: u32,
    /// Natural frequency (Hz).
    pub frequency_hz: f64,
    /// The paper's name of the mode type ("3ND", "nodal circle up swing", …).
    pub mode: String,
    /// Type name as in the ring-mode CSV (`nodal-diameter`, `nodal-circle-up`, …).
    pub kind: String,
    /// Nodal diameters of a nodal-diameter mode.
    pub nodal_diameters: Option<u32>,
}

/// The paper's Table 2.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table2 {
    /// Source.
    pub source: String,
    /// The 20 modes, by order.
    pub modes: Vec<Table2Mode>,
}

impl Table2 {
    /// The lowest-frequency mode of the paper's type `mode` (the lower twin of a pair).
    pub fn lowest(&self, mode: &str) -> Option<&Table2Mode> {
        self.modes.iter().find(|m| m.mode == mode)
    }
}

/// One resonance of the paper's Table 4.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table4Row {
    /// Mode type ("3ND").
    pub mode: String,
    /// Sun speed at resonance (rpm).
    pub speed_rpm: f64,
    /// Resonance frequency (Hz).
    pub frequency_hz: f64,
}

/// The paper's Table 4.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table4 {
    /// Source.
    pub source: String,
    /// Tolerance on a resonance speed (rpm).
    pub speed_tolerance_rpm: f64,
    /// The seven nodal-diameter resonances, in the paper's column order.
    pub resonances: Vec<Table4Row>,
}

/// One row of the paper's Table 5.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table5Row {
    /// Mode type ("1ND", "nodal circle up swing", …).
    pub mode: String,
    /// Resonance speed (rpm).
    pub speed_rpm: f64,
    /// Amplitudes for the planet counts of [`Table5::planets`] (printed as mm; relative).
    pub amplitude_mm: [f64; 3],
}

/// The paper's Table 5.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table5 {
    /// Source.
    pub source: String,
    /// Planet counts of the amplitude columns.
    pub planets: [usize; 3],
    /// Rows in the paper's order.
    pub rows: Vec<Table5Row>,
}

/// The paper's Fig. 8.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig8 {
    /// Source.
    pub source: String,
    /// Sun speed (rpm): the 5ND speed of Table 4.
    pub sun_speed_rpm: f64,
    /// Planet count.
    pub planets: usize,
    /// Envelope period as the paper gives it ("about 16"), in mesh cycles.
    pub envelope_period_mesh_cycles: f64,
    /// Nodes per carrier revolution.
    pub nodes_per_carrier_revolution: u32,
    /// Tolerance on the envelope period (mesh cycles).
    pub period_tolerance_mesh_cycles: f64,
}

/// A resonance speed of the paper with the ring mode it belongs to: the rows of Table 4,
/// then the rows of Table 5 that Table 4 lacks (nodal circles, couplings).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperResonance {
    /// The paper's mode type.
    pub mode: String,
    /// Type name as in the ring-mode CSV.
    pub kind: String,
    /// Nodal diameters of a nodal-diameter mode.
    pub nodal_diameters: Option<u32>,
    /// Table 2 frequency of the lower twin (Hz).
    pub frequency_hz: f64,
    /// The paper's resonance speed (rpm).
    pub speed_rpm: f64,
}

impl Paper {
    /// A derived geometric quantity by name.
    pub fn geometry(&self, quantity: &str) -> Option<&GeometryValue> {
        self.geometry.iter().find(|g| g.quantity == quantity)
    }

    /// Every resonance speed the paper prints: Table 4 (seven nodal-diameter modes), then the
    /// nodal-circle and coupling rows of Table 5's speed column; each with the Table 2
    /// frequency of its mode (the lower twin).
    pub fn resonances(&self) -> Vec<PaperResonance> {
        let table4 = self
            .table4
            .resonances
            .iter()
            .map(|r| (&r.mode, r.speed_rpm));
        let extra = self
            .table5
            .rows
            .iter()
            .filter(|r| !self.table4.resonances.iter().any(|t| t.mode == r.mode))
            .map(|r| (&r.mode, r.speed_rpm));
        table4
            .chain(extra)
            .filter_map(|(mode, speed_rpm)| {
                self.table2.lowest(mode).map(|m| PaperResonance {
                    mode: mode.clone(),
                    kind: m.kind.clone(),
                    nodal_diameters: m.nodal_diameters,
                    frequency_hz: m.frequency_hz,
                    speed_rpm,
                })
            })
            .collect()
    }

    /// The resonance speed (rpm) of the m-nodal-diameter mode in Table 4.
    pub fn nd_speed_rpm(&self, nodal_diameters: u32) -> Option<f64> {
        self.resonances()
            .into_iter()
            .find(|r| r.nodal_diameters == Some(nodal_diameters))
            .map(|r| r.speed_rpm)
    }
}

/// Natural frequencies of one planet count of [Lin & Parker 1999] (Hz).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinParkerRow {
    /// Planet count N.
    pub planets: usize,
    /// Rotational modes (multiplicity 1), the rigid-body zero included (Hz).
    pub rotational_hz: Vec<f64>,
    /// Translational modes (multiplicity 2) (Hz).
    pub translational_hz: Vec<f64>,
    /// Planet modes (multiplicity N − 3; none for N = 3) (Hz).
    pub planet_hz: Vec<f64>,
}

/// The [Lin & Parker 1999] example.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinParker {
    /// Source.
    pub source: String,
    /// Relative tolerance on a non-zero frequency.
    pub tolerance_rel: f64,
    /// One row per planet count.
    pub natural_frequencies: Vec<LinParkerRow>,
}

/// Inputs of [ISO/TR 6336-30:2017] example 1.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoInputs {
    /// Normal module (mm).
    pub normal_module_mm: f64,
    /// Normal pressure angle (degrees).
    pub normal_pressure_angle_deg: f64,
    /// Tooth counts (pinion, wheel).
    pub teeth: [u32; 2],
    /// Profile shifts (pinion, wheel).
    pub profile_shift: [f64; 2],
    /// Face width (mm).
    pub face_width_mm: f64,
    /// Helix angle (degrees).
    pub helix_angle_deg: f64,
    /// Working centre distance (mm).
    pub centre_distance_mm: f64,
    /// Basic-rack dedendum h_fP/m_n.
    pub rack_dedendum: f64,
    /// Basic-rack factor C_B.
    pub c_b: f64,
    /// Gear blank factor C_R.
    pub c_r: f64,
    /// Theoretical correction factor C_M.
    pub c_m: f64,
}

/// Results of [ISO/TR 6336-30:2017] example 1, stiffnesses in N/(mm·µm).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoResults {
    /// Virtual number of teeth of the pinion z_n1.
    pub zn1: f64,
    /// Virtual number of teeth of the wheel z_n2.
    pub zn2: f64,
    /// Theoretical single stiffness c'_th (N/(mm·µm)).
    pub c_th: f64,
    /// Single stiffness c' (N/(mm·µm)).
    pub c_single: f64,
    /// Mesh stiffness c_γα (N/(mm·µm)).
    pub c_gamma_alpha: f64,
}

/// [ISO/TR 6336-30:2017] example 1.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoExample {
    /// Source.
    pub source: String,
    /// Relative tolerance on every result.
    pub tolerance_rel: f64,
    /// Inputs.
    pub inputs: IsoInputs,
    /// Published results.
    pub results: IsoResults,
}

/// The `[ROSS]` potential-energy-method regression pair (external spur pair, equal gears).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RossPair {
    /// Source.
    pub source: String,
    /// Module (m).
    pub module_m: f64,
    /// Teeth of each gear.
    pub teeth: u32,
    /// Face width (m).
    pub face_width_m: f64,
    /// Bore diameter (m).
    pub bore_diameter_m: f64,
    /// Pressure angle (degrees).
    pub pressure_angle_deg: f64,
    /// Young's modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Addendum / module.
    pub addendum_coefficient: f64,
    /// Dedendum / module.
    pub dedendum_coefficient: f64,
    /// Transverse contact ratio.
    pub contact_ratio: f64,
    /// Absolute tolerance on the contact ratio.
    pub contact_ratio_tolerance: f64,
    /// Hertzian contact stiffness (N/m).
    pub hertz_stiffness_n_per_m: f64,
    /// Relative tolerance on the Hertzian stiffness.
    pub hertz_tolerance_rel: f64,
    /// Mean mesh stiffness over a mesh cycle (N/m).
    pub mesh_stiffness_mean_n_per_m: f64,
    /// Minimum mesh stiffness (N/m).
    pub mesh_stiffness_min_n_per_m: f64,
    /// Maximum mesh stiffness (N/m).
    pub mesh_stiffness_max_n_per_m: f64,
    /// Relative tolerance on mean, minimum and maximum.
    pub mesh_stiffness_tolerance_rel: f64,
}

/// Ring orders excited for one planet count.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingOrders {
    /// Planet count N.
    pub planets: usize,
    /// Orders excited by the harmonics l = 1, 2, 3 with tooth-count phasing.
    pub tooth_count: [Vec<u32>; 3],
    /// Orders excited with in-phase planets (every harmonic).
    pub in_phase: Vec<u32>,
}

/// The 3ND resonance split by moving mesh points.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingLoadSplit {
    /// Source and formula.
    pub source: String,
    /// Nodal diameters m.
    pub nodal_diameters: u32,
    /// Free-ring frequency (Hz).
    pub frequency_hz: f64,
    /// Speed through the carrier order z_r + m (rpm).
    pub speed_plus_rpm: f64,
    /// Speed through the carrier order z_r − m (rpm).
    pub speed_minus_rpm: f64,
    /// Tolerance (rpm).
    pub tolerance_rpm: f64,
}

/// Selection rules for the paper's set.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Source.
    pub source: String,
    /// Sun teeth.
    pub sun_teeth: u32,
    /// Ring teeth.
    pub ring_teeth: u32,
    /// Highest ring order the tables list.
    pub max_order: u32,
    /// Excited ring orders per planet count.
    pub ring_orders: Vec<RingOrders>,
    /// The 3ND split.
    pub moving_load_3nd: MovingLoadSplit,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ring, samples, stiffness};

    const REFERENCES_MD: &str = include_str!("../../docs/REFERENCES.md");

    #[test]
    fn embedded_file_parses() {
        parse(PUBLISHED_TOML).unwrap();
        let p = published();
        assert_eq!(p.paper.table2.modes.len(), 20);
        assert_eq!(p.paper.table4.resonances.len(), 7);
        assert_eq!(p.paper.table5.rows.len(), 9);
        assert_eq!(p.lin_parker_1999.natural_frequencies.len(), 3);
    }

    #[test]
    fn unknown_keys_are_errors() {
        let text = PUBLISHED_TOML.replace("[paper.fig8]", "[paper.fig8]\nextra = 1");
        assert!(matches!(parse(&text), Err(ReferenceError::Parse(_))));
    }

    /// Every source names at least one key of docs/REFERENCES.md, and each key it names is
    /// defined there.
    #[test]
    fn every_source_cites_docs_references() {
        let p = published();
        let mut sources: Vec<&str> = vec![
            &p.paper.table1.source,
            &p.paper.table2.source,
            &p.paper.table4.source,
            &p.paper.table5.source,
            &p.paper.fig8.source,
            &p.lin_parker_1999.source,
            &p.iso_tr_6336_30_example_1.source,
            &p.pem_ross_pair.source,
            &p.selection.source,
            &p.selection.moving_load_3nd.source,
        ];
        sources.extend(p.paper.geometry.iter().map(|g| g.source.as_str()));
        for s in sources {
            let keys: Vec<&str> = s
                .split('[')
                .skip(1)
                .filter_map(|t| t.split(']').next())
                .collect();
            assert!(!keys.is_empty(), "no reference key in `{s}`");
            for k in keys {
                assert!(
                    REFERENCES_MD.contains(&format!("**[{k}]**")),
                    "[{k}] is not defined in docs/REFERENCES.md"
                );
            }
        }
    }

    /// Table 4's frequencies are Table 2's lower twins; Table 5's speeds of the nodal-diameter
    /// rows are Table 4's; the combined list has the 7 + 4 rows in the paper's order.
    #[test]
    fn tables_2_4_5_agree() {
        let p = &published().paper;
        for r in &p.table4.resonances {
            let m = p.table2.lowest(&r.mode).unwrap();
            assert_eq!(m.frequency_hz, r.frequency_hz, "{}", r.mode);
            assert_eq!(m.kind, "nodal-diameter");
            assert_eq!(format!("{}ND", m.nodal_diameters.unwrap()), r.mode);
        }
        for r in &p.table5.rows {
            if let Some(t4) = p.table4.resonances.iter().find(|t| t.mode == r.mode) {
                assert_eq!(t4.speed_rpm, r.speed_rpm, "{}", r.mode);
            }
        }
        let all = p.resonances();
        assert_eq!(all.len(), 11);
        assert_eq!(all[0].mode, "3ND");
        assert_eq!(all[7].kind, "nodal-circle-up");
        assert_eq!(all[10].mode, "coupling type 2");
        assert_eq!(p.nd_speed_rpm(5), Some(p.fig8.sun_speed_rpm));
        let orders: Vec<u32> = p.table2.modes.iter().map(|m| m.order).collect();
        assert_eq!(orders, (1..=20).collect::<Vec<_>>());
    }

    /// The shipped ring-mode table (`sweeps/systems/paper-l-ring-modes.csv`) carries the
    /// frequencies, types and nodal-diameter orders of Table 2.
    #[test]
    fn shipped_ring_modes_are_table_2() {
        let modes = ring::parse_ring_modes(
            "paper-l-ring-modes.csv",
            samples::PAPER_L_RING_MODES_CSV,
            0.02,
        )
        .unwrap();
        let t2 = &published().paper.table2.modes;
        assert_eq!(modes.len(), t2.len());
        for (m, t) in modes.iter().zip(t2) {
            assert_eq!(m.frequency_hz, t.frequency_hz, "order {}", t.order);
            assert_eq!(m.kind.as_str(), t.kind, "order {}", t.order);
            if let Some(nd) = t.nodal_diameters {
                assert_eq!(m.order, nd, "order {}", t.order);
            }
        }
    }

    /// The method-B inputs of `model::stiffness` are the example's.
    #[test]
    fn iso_inputs_are_the_examples() {
        let i = &published().iso_tr_6336_30_example_1.inputs;
        let s = stiffness::tr_6336_30_example_1();
        assert_eq!((s.z1, s.z2), (i.teeth[0], Some(i.teeth[1])));
        assert_eq!((s.x1, s.x2), (i.profile_shift[0], i.profile_shift[1]));
        assert_eq!(s.alpha_n, i.normal_pressure_angle_deg.to_radians());
        assert_eq!(s.beta, i.helix_angle_deg.to_radians());
        assert_eq!(
            (s.rack_dedendum, s.cm, s.cr),
            (i.rack_dedendum, i.c_m, i.c_r)
        );
    }

    /// The shipped paper system (`sweeps/systems/paper-l-ring.toml`) is Table 1's set.
    #[test]
    fn shipped_paper_system_is_table_1() {
        let t = &published().paper.table1;
        let sys: toml::Table = toml::from_str(samples::PAPER_L_RING_TOML).unwrap();
        let get = |path: &str| {
            let mut v = &sys[path.split('.').next().unwrap()];
            for k in path.split('.').skip(1) {
                v = &v[k];
            }
            v.as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .unwrap_or_else(|| panic!("{path}: {v}"))
        };
        let want = [
            ("gears.sun.teeth", f64::from(t.sun_teeth)),
            ("gears.planet.teeth", f64::from(t.planet_teeth)),
            ("gears.ring.teeth", f64::from(t.ring_teeth)),
            ("gears.module_mm", t.normal_module_mm),
            ("gears.pressure_angle_deg", t.normal_pressure_angle_deg),
            ("gears.face_width_mm", t.face_width_mm),
            ("gears.sun.addendum_mm", t.addendum_mm.sun),
            ("gears.planet.addendum_mm", t.addendum_mm.planet),
            ("gears.ring.addendum_mm", t.addendum_mm.ring),
            ("gears.sun.dedendum_mm", t.dedendum_mm.sun),
            ("gears.planet.dedendum_mm", t.dedendum_mm.planet),
            ("gears.ring.dedendum_mm", t.dedendum_mm.ring),
            ("material.youngs_modulus_gpa", t.youngs_modulus_gpa),
            ("material.density_kg_m3", 1e3 * t.density_g_per_cm3),
            ("operating.sun_speed_rpm", t.sun_speed_rpm),
            ("operating.power_kw", t.power_kw),
        ];
        for (path, v) in want {
            assert_eq!(get(path), v, "{path}");
        }
    }

    /// Lin & Parker: six rotational and six translational frequencies per N, three planet
    /// frequencies for N ≥ 4 (none for N = 3).
    #[test]
    fn lin_parker_table_shape() {
        for r in &published().lin_parker_1999.natural_frequencies {
            assert_eq!(r.rotational_hz.len(), 6);
            assert_eq!(r.translational_hz.len(), 6);
            assert_eq!(r.planet_hz.len(), if r.planets > 3 { 3 } else { 0 });
        }
    }
}
