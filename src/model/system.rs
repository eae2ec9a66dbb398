//! The validated system: one planetary gear set with its operating point, derived geometry,
//! kinematics, loads, lumped parameters, mesh stiffness model and ring model.
//!
//! Owns: [`System`] and [`System::from_raw`], the one constructor that checks a [`RawSystem`]
//! (each rule in the module that owns the part: [`crate::model::material`],
//! [`crate::model::gearset`], [`crate::model::planets`], [`crate::model::operating`],
//! [`crate::model::lumped_params`], [`crate::model::excitation`],
//! [`crate::model::mesh_stiffness`], [`crate::model::ring`]) and loads the files the system
//! names (mesh-cycle tables, ring modal table) through a caller-supplied reader, so a `System`
//! is complete and valid by construction. SI units inside (m, rad, kg, N, s).

use crate::model::check;
use crate::model::excitation::{self, Contact, Damping, Errors, RingSettings, SolverSettings};
use crate::model::geometry;
use crate::model::lumped::{LumpedModel, MeshKind};
use crate::model::material::Material;
use crate::model::mesh_stiffness::MeshStiffness;
use crate::model::operating::{Operating, ToothLoad};
use crate::model::planets::Planets;
use crate::model::raw::{MeshVariation, RawSystem};
use crate::model::ring::{self, RingBody, RingInput, RingModel};
use crate::model::ring_fe::RingFeCache;
use crate::model::stiffness;
use crate::source::{SourceMap, SpecError, parse_toml};

pub use crate::model::gearset::GearSet;
pub use crate::model::lumped_params::{Body, LumpedParams};
pub use crate::model::operating::Kinematics;

/// A validated planetary system.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// Name.
    name: String,
    /// The raw input it was built from (kept for canonical hashing and `--set`).
    raw: RawSystem,
    /// Geometry, when tooth data were given.
    gears: Option<GearSet>,
    /// Material.
    material: Material,
    /// Operating point.
    operating: Operating,
    /// Planets.
    planets: Planets,
    /// Lumped parameters (derived, then overridden).
    lumped: LumpedParams,
    /// Errors along the lines of action.
    errors: Errors,
    /// Damping ratios.
    damping: Damping,
    /// Contact settings (backlash, meshing impact).
    contact: Contact,
    /// Time-varying mesh stiffness model, with the tables it needs.
    mesh_stiffness: MeshStiffness,
    /// Time integration settings.
    solver: SolverSettings,
    /// Ring flexibility settings.
    ring: RingSettings,
    /// The ring body's geometry (`[ring.structure]`, `[ring.calculix]`).
    ring_body: RingBody,
    /// Ring modes: present exactly when `ring.model = "modal"`.
    ring_model: Option<RingModel>,
    /// Non-fatal findings (e.g. forced non-assemblable spacing).
    warnings: Vec<String>,
}

impl System {
    /// This system with the ring modes `modes` coupled in (the resonance map's coupled analysis
    /// of a ring model that `ring.model` may not select). A rigid ring on a structure whose
    /// modes come from it rests on the structure's compliance as its meshes see it, modes
    /// included; coupled in, the modes would count it twice, so the ring's supports a user did
    /// not set become the modal ring's body supports (`RingBody::modal_support`, where the
    /// structure has that split). Everything else unchanged.
    pub fn with_ring_modes(mut self, modes: RingModel) -> Self {
        if self.ring_model.is_none() && self.ring_body.modal_support.is_some() {
            let scale = self.ring.stiffness_scale;
            let angles = self.planets.angles.clone();
            structure_supports(
                &self.raw,
                &self.ring_body,
                scale,
                None,
                &angles,
                &mut self.lumped,
            );
        }
        self.ring_model = Some(modes);
        self
    }

    /// The gear set, to edit in tests of the checks that read it.
    #[cfg(test)]
    pub(crate) fn gears_mut(&mut self) -> &mut Option<GearSet> {
        &mut self.gears
    }
}

/// Read access to the validated parts: the fields are private, and a `System` is only built by
/// [`System::from_raw`] (and the `from_toml_str*` parsers over it), so what it holds was checked
/// there.
impl System {
    /// Name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The raw input it was built from (kept for canonical hashing and `--set`).
    pub fn raw(&self) -> &RawSystem {
        &self.raw
    }

    /// Geometry, when tooth data were given.
    pub fn gears(&self) -> &Option<GearSet> {
        &self.gears
    }

    /// Material.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// Operating point.
    pub fn operating(&self) -> &Operating {
        &self.operating
    }

    /// Planets.
    pub fn planets(&self) -> &Planets {
        &self.planets
    }

    /// Lumped parameters (derived, then overridden).
    pub fn lumped(&self) -> &LumpedParams {
        &self.lumped
    }

    /// Errors along the lines of action.
    pub fn errors(&self) -> &Errors {
        &self.errors
    }

    /// Damping ratios.
    pub fn damping(&self) -> &Damping {
        &self.damping
    }

    /// Contact settings (backlash, meshing impact).
    pub fn contact(&self) -> &Contact {
        &self.contact
    }

    /// Time-varying mesh stiffness model, with the tables it needs.
    pub fn mesh_stiffness(&self) -> &MeshStiffness {
        &self.mesh_stiffness
    }

    /// Time integration settings.
    pub fn solver(&self) -> &SolverSettings {
        &self.solver
    }

    /// Ring flexibility settings.
    pub fn ring(&self) -> &RingSettings {
        &self.ring
    }

    /// The ring body's geometry (`[ring.structure]`, `[ring.calculix]`).
    pub fn ring_body(&self) -> &RingBody {
        &self.ring_body
    }

    /// Ring modes: present exactly when `ring.model = "modal"`.
    pub fn ring_model(&self) -> &Option<RingModel> {
        &self.ring_model
    }

    /// Non-fatal findings (e.g. forced non-assemblable spacing).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// What the plausibility rules ([`check::plausibility`]) look at in a validated system.
fn suspects(
    operating: &Operating,
    damping: &Damping,
    contact: &Contact,
    solver: &SolverSettings,
    gears: Option<&GearSet>,
    mesh: &MeshStiffness,
    planets: usize,
) -> check::Suspects {
    let iso_load = match (gears, mesh) {
        (Some(g), MeshStiffness::Iso { .. }) => {
            Some(Kinematics::of(g, operating, planets).static_mesh_force / (g.face_width * 1e3))
        }
        _ => None,
    };
    check::Suspects {
        sun_speed_rpm: operating.sun_speed_rpm,
        mesh_damping_ratio: damping.mesh_ratio,
        bearing_damping_ratio: damping.bearing_ratio,
        backlash_m: contact.backlash,
        module_m: gears.map(|g| g.module),
        transient_decay: solver.transient_decay,
        iso_tooth_load_n_per_mm: iso_load,
    }
}

impl System {
    /// Parse and validate a system file's text. `file` labels error messages; `read` maps a
    /// path named in the file to its text.
    pub fn from_toml_str(
        file: &str,
        text: &str,
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Self, SpecError> {
        Self::from_toml_str_with(file, text, read, |_| {})
    }

    /// Parse, apply `edit` to the raw system (command-line overrides such as `--planets`), then
    /// validate. Errors still point at the lines of `text`.
    pub fn from_toml_str_with(
        file: &str,
        text: &str,
        read: &dyn Fn(&str) -> Result<String, String>,
        edit: impl FnOnce(&mut RawSystem),
    ) -> Result<Self, SpecError> {
        let (mut raw, map) = parse_toml::<RawSystem>(file, text)?;
        edit(&mut raw);
        Self::from_raw(raw, &map, read)
    }

    /// Parse, set dotted key paths (`--set key.path=value`, sweep axes), then validate. Errors
    /// name the key; the line is that of the key (or its table) in `text`.
    pub fn from_toml_str_with_sets(
        file: &str,
        text: &str,
        sets: &[(String, String)],
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Self, SpecError> {
        // Syntax and the line map from the text as written.
        let (_, map) = parse_toml::<toml::Table>(file, text)?;
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| map.error("", e.to_string()))?;
        for (k, v) in sets {
            crate::source::set_key_path(&mut table, k, v)
                .map_err(|rule| map.error(k.clone(), format!("--set: {rule}")))?;
        }
        let raw: RawSystem = crate::source::from_table(table, &map)?;
        Self::from_raw(raw, &map, read)
    }

    /// Validate a raw system into a `System`, naming the key of every error, and load the
    /// files it names through `read`, which maps a path as written in the system file to its
    /// text (the caller decides what it is relative to; the model does no I/O itself). A file
    /// that cannot be read is an error naming that file and the key that names it.
    pub fn from_raw(
        raw: RawSystem,
        map: &SourceMap,
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Self, SpecError> {
        Self::from_raw_cached(raw, map, read, &RingFeCache::new())
    }

    /// [`System::from_raw`] with the ring body's finite-element results (modes of
    /// `ring.source = "structure"`, static support stiffness) taken from, or computed into,
    /// `cache`: a sweep passes one cache to all its runs, so each distinct ring structure is
    /// analysed once.
    pub fn from_raw_cached(
        raw: RawSystem,
        map: &SourceMap,
        read: &dyn Fn(&str) -> Result<String, String>,
        cache: &RingFeCache,
    ) -> Result<Self, SpecError> {
        let mut warnings = Vec::new();
        let material = Material::from_raw(map, raw.material.as_ref())?;
        // The planet count first: its rule is reported before any gear rule.
        let count = Planets::count_from_raw(map, raw.planets.count)?;
        let (gears, planets) = gears_and_planets(map, &raw, count, &mut warnings)?;
        let operating = Operating::from_raw(map, &raw.operating)?;
        let mut lumped = LumpedParams::from_raw(map, &raw, gears.as_ref(), &material)?;
        let errors = excitation::errors(map, raw.errors.as_ref(), count)?;
        let damping = excitation::damping(map, raw.damping.as_ref())?;
        let contact = excitation::contact(map, raw.mesh.as_ref())?;
        let solver = excitation::solver(map, raw.solver.as_ref())?;
        let ring = excitation::ring(map, raw.ring.as_ref())?;
        let mesh_stiffness =
            MeshStiffness::from_raw(map, raw.mesh.as_ref(), gears.as_ref(), &lumped, read)?;
        ignored_mesh_keys(map, &raw, mesh_stiffness.variation())?;
        warnings.extend(gears.as_ref().and_then(centre_distance_warning));
        let name = system_name(&raw, map);
        let ring_body = RingBody::from_raw(map, raw.ring.as_ref(), gears.as_ref())?
            .with_fe(map, &ring, &material, cache)?;
        let ring_input =
            RingInput::new(&ring, &ring_body, gears.as_ref(), &material, &lumped, &name);
        let ring_model = ring::load(&ring_input, read)?;
        let rigid_modes = rigid_structure_modes(&ring, &ring_input, read)?;
        structure_supports(
            &raw,
            &ring_body,
            ring.stiffness_scale,
            rigid_modes.as_deref(),
            &planets.angles,
            &mut lumped,
        );
        warnings.extend(check::plausibility(&suspects(
            &operating,
            &damping,
            &contact,
            &solver,
            gears.as_ref(),
            &mesh_stiffness,
            count,
        )));
        let mut sys = Self {
            name,
            raw,
            gears,
            material,
            operating,
            planets,
            lumped,
            errors,
            damping,
            contact,
            mesh_stiffness,
            solver,
            ring,
            ring_body,
            ring_model,
            warnings,
        };
        if let Some(w) = sys.tooth_load_warning() {
            sys.warnings.push(w);
        }
        Ok(sys)
    }

    /// The nominal tooth load of the sun–planet mesh (`None` without tooth geometry).
    pub fn tooth_load(&self) -> Option<ToothLoad> {
        let g = self.gears.as_ref()?;
        let k = self.kinematics()?;
        Some(ToothLoad::of(g, &self.material, &k, self.planets.count))
    }

    /// Why the tooth load lies outside the range of the system's mesh-stiffness model
    /// ([`ToothLoad::warning`]; a `constant` model has no range, a `table` model only the
    /// contact-stress limit), `None` inside it.
    pub fn tooth_load_warning(&self) -> Option<String> {
        let t = self.tooth_load()?;
        match self.mesh_variation() {
            MeshVariation::Constant => None,
            MeshVariation::Iso | MeshVariation::Pem => t.warning(),
            MeshVariation::Table => t
                .warning()
                .filter(|_| t.contact_stress > crate::model::operating::MAX_CONTACT_STRESS_PA),
        }
    }

    /// The `mesh.time_varying` setting of the mesh stiffness model.
    pub fn mesh_variation(&self) -> MeshVariation {
        self.mesh_stiffness.variation()
    }

    /// What the system's ring model is built from (for [`ring::load_modes`], which also gives
    /// the modal set of a rigid-ring system that names one).
    pub fn ring_input(&self) -> RingInput<'_> {
        RingInput::new(
            &self.ring,
            &self.ring_body,
            self.gears.as_ref(),
            &self.material,
            &self.lumped,
            &self.name,
        )
    }

    /// Kinematics and loads (needs tooth counts; `None` for purely lumped systems).
    pub fn kinematics(&self) -> Option<Kinematics> {
        let g = self.gears.as_ref()?;
        Some(Kinematics::of(g, &self.operating, self.planets.count))
    }
}

/// The material and the gear set of `raw` (no gear set without `[gears]`), validated.
pub(crate) fn material_and_gears(
    raw: &RawSystem,
    map: &SourceMap,
) -> Result<(Material, Option<GearSet>), SpecError> {
    let material = Material::from_raw(map, raw.material.as_ref())?;
    let gears = raw
        .gears
        .as_ref()
        .map(|g| GearSet::from_raw(map, g, raw.mesh.as_ref()))
        .transpose()?;
    Ok((material, gears))
}

/// The content key of the modal analysis of the ring structure that `raw` couples into its
/// runs (`ring.source = "structure"`, `ring.model = "modal"`; the key of
/// [`RingFeCache::modes`]), `None` when it couples none. Validates only what the key needs
/// (material, gears, `[ring]`, `[ring.structure]`), so a plan can count the distinct
/// structures of a sweep without analysing them.
pub fn ring_analysis_key(
    raw: &RawSystem,
    map: &SourceMap,
) -> Result<Option<crate::model::ring_fe::cache::Key>, SpecError> {
    let settings = excitation::ring(map, raw.ring.as_ref())?;
    if settings.source != crate::model::raw::RingSource::Structure {
        return Ok(None);
    }
    let (material, gears) = material_and_gears(raw, map)?;
    let body = RingBody::from_raw(map, raw.ring.as_ref(), gears.as_ref())?;
    let Some(st) = &body.structure else {
        return Ok(None);
    };
    let (elastic, probes) = ring::fe_inputs(st, &material);
    let opts = crate::model::ring_fe::FeOptions::default();
    Ok(Some(crate::model::ring_fe::cache::key(
        &st.section,
        &elastic,
        &opts,
        &probes,
    )))
}

/// The ring's supports a user did not set, from the ring structure's static stiffness at the
/// mesh circle when a structure is given: `supports.ring_bearing_n_per_m` = the radial
/// stiffness of the m = 1 solution, `supports.ring_torsional_n_per_m` = the torsional
/// stiffness of the m = 0 solution on the lumped ring's u = r θ, both times
/// `ring.stiffness_scale` (which stands for the ring body's E: it scales the modal stiffnesses
/// the same way; docs/RING.md, "The rigid limit"). When the structure's modes are coupled the
/// radial support is the static one less the coupled m = 1 modes' quasi-static compliance and
/// the torsional support the static one less the coupled m = 0 torsion modes' compliance
/// (`RingBody::modal_support`: 1/k_θ,modal = 1/k_θ − Σ V̄_k²/(ω_k² R²) in rad/(N·m), then
/// k_θ,modal / r² on u = r θ), so each compliance is counted once. The rigid ring on a
/// structure whose modes come from it (`rigid_modes`: `ring.source = "structure"`) adds to
/// the static supports what the N meshes at `angles` see of the other modes
/// ([`ring::pattern_compliance`] in the rigid ring's patterns): on the rotation every mode but
/// the m = 0 torsion modes (whose compliance k_θ holds), on the translations every mode but
/// the m = 1 ones (whose compliance k_r holds) (docs/RING.md §7.3, "What N meshes see"). Keys
/// set in `[supports]` are kept.
fn structure_supports(
    raw: &RawSystem,
    body: &RingBody,
    scale: f64,
    rigid_modes: Option<&[ring::RingMode]>,
    angles: &[f64],
    lumped: &mut LumpedParams,
) {
    let held = if rigid_modes.is_some() {
        body.support.as_ref()
    } else {
        body.modal_support.as_ref().or(body.support.as_ref())
    };
    let Some(k) = held else {
        return;
    };
    let mut radial = scale * k.radial_n_per_m;
    let mut torsional = scale * k.torsional_on_radius(lumped.ring.radius);
    if let Some(modes) = rigid_modes {
        let torsion = |m: &&ring::RingMode| m.order == 0 && m.radial == 0.0;
        let alpha = lumped.alpha_r;
        let rot = modes.iter().filter(|m| !torsion(m));
        let c_rot = ring::pattern_compliance(rot, angles, alpha).rotation_m_per_n;
        let tr = modes.iter().filter(|m| m.order != 1);
        let c_tr = ring::pattern_compliance(tr, angles, alpha).translation_m_per_n;
        radial = 1.0 / (1.0 / radial + c_tr);
        torsional = 1.0 / (1.0 / torsional + c_rot);
    }
    let s = raw.supports.as_ref();
    if s.and_then(|s| s.ring_bearing_n_per_m).is_none() {
        lumped.k_ring = radial;
    }
    if s.and_then(|s| s.ring_torsional_n_per_m).is_none() {
        lumped.ku_ring = torsional;
    }
}

/// The structure's modes as the modal ring would couple them (`stiffness_scale` applied), for
/// a rigid ring whose modes come from its structure (`ring.source = "structure"`,
/// `ring.model = "rigid"`); `None` otherwise.
fn rigid_structure_modes(
    ring: &RingSettings,
    input: &RingInput,
    read: &dyn Fn(&str) -> Result<String, String>,
) -> Result<Option<Vec<ring::RingMode>>, SpecError> {
    use crate::model::raw::{RingModelKind, RingSource};
    if ring.source != RingSource::Structure || ring.model != RingModelKind::Rigid {
        return Ok(None);
    }
    if input.body.structure.is_none() {
        return Ok(None);
    }
    Ok(ring::load_modes(input, read)?.map(|m| m.modes))
}

/// The tooth geometry (if any) and the planets, in the order their rules are reported, with
/// each gear set's adjacent-planet tip clearance (m) filled in from the planet angles.
fn gears_and_planets(
    map: &SourceMap,
    raw: &RawSystem,
    count: usize,
    warnings: &mut Vec<String>,
) -> Result<(Option<GearSet>, Planets), SpecError> {
    let gears = raw
        .gears
        .as_ref()
        .map(|g| GearSet::from_raw(map, g, raw.mesh.as_ref()))
        .transpose()?;
    let planets = Planets::from_raw(map, &raw.planets, count, gears.as_ref(), warnings)?;
    let gears = gears.map(|mut g| {
        g.adjacent_planet_clearance =
            geometry::adjacent_planet_clearance(&planets.angles, g.carrier_radius, g.planet.tip);
        g
    });
    Ok((gears, planets))
}

/// The warning when the two working centre distances differ by more than 0.02 m_n.
fn centre_distance_warning(g: &GearSet) -> Option<String> {
    let mm = g.carrier_radius_mismatch / g.module;
    (mm > 0.02).then(|| {
        format!(
            "the sun–planet and ring–planet working centre distances differ by {:.3} mm \
             ({mm:.3} m_n)",
            g.carrier_radius_mismatch * 1e3
        )
    })
}

/// The system's name: `name` if given, else the system file's stem, else "system".
fn system_name(raw: &RawSystem, map: &SourceMap) -> String {
    raw.name.clone().unwrap_or_else(|| {
        std::path::Path::new(map.file())
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "system".into())
    })
}

/// A `[lumped]` mesh stiffness is used only by `mesh.time_varying = "constant"`; under any
/// other model it would be ignored by the simulation and the modal analyses alike, so it is
/// refused, naming the key.
fn ignored_mesh_keys(map: &SourceMap, raw: &RawSystem, v: MeshVariation) -> Result<(), SpecError> {
    if v == MeshVariation::Constant {
        return Ok(());
    }
    let Some(l) = raw.lumped.as_ref() else {
        return Ok(());
    };
    let keys = [
        ("sun_mesh_stiffness_n_per_m", l.sun_mesh_stiffness_n_per_m),
        ("ring_mesh_stiffness_n_per_m", l.ring_mesh_stiffness_n_per_m),
    ];
    for (key, value) in keys {
        if value.is_some() {
            let name = serde_json::to_value(v)
                .ok()
                .and_then(|j| j.as_str().map(str::to_string))
                .unwrap_or_default();
            return Err(map.error(
                format!("lumped.{key}"),
                format!(
                    "is ignored by mesh.time_varying = \"{name}\" (that model sets the mesh \
                     stiffness of the simulation and of every modal analysis); remove it, or set \
                     mesh.time_varying = \"constant\" to use it"
                ),
            ));
        }
    }
    Ok(())
}

impl LumpedModel {
    /// Assemble the Lin & Parker (1999) model of `system` (its lumped parameters and planet
    /// angles; [`LumpedModel::from_params`]).
    pub fn new(system: &System) -> Self {
        Self::from_params(&system.lumped, &system.planets.angles)
    }
}

/// ISO 6336-1 method B mean mesh stiffness c_γα · b (N/m) of one of a system's meshes, as
/// derived by the gear set (`GearSet::iso_sun_planet` / `iso_ring_planet`); `None` for a
/// purely lumped system without tooth geometry.
pub fn iso_mean_for_system(system: &System, kind: MeshKind) -> Option<f64> {
    let g = system.gears.as_ref()?;
    let iso = match kind {
        MeshKind::SunPlanet => &g.iso_sun_planet,
        MeshKind::RingPlanet => &g.iso_ring_planet,
    };
    Some(stiffness::per_width_to_n_per_m(
        iso.c_gamma_alpha,
        g.face_width,
    ))
}
