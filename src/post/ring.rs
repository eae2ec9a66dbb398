//! The report of `gearsweep ring`: a system's ring body section (from `[ring.structure]`) and
//! the ring modes its `ring.source` gives, in the columns of the `ring-modes.v1` table.
//!
//! Owns: [`RingReport`] (Serialize for JSON, `Display` for text, [`RingReport::modes_csv`] for a
//! table that `ring.modes_file` reads back unchanged).

use std::fmt;

use serde::Serialize;

use crate::model::ring::{self, COLUMNS, RingMode};
use crate::model::ring_fe::section::Clamp;
use crate::model::ring_structure::RingStructure;
use crate::model::system::System;
use crate::source::SpecError;

/// One block of the section, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlockRow {
    /// `rim`, `teeth layer`, `web` or `flange`.
    pub segment: String,
    /// Inner radius, mm.
    pub r_in_mm: f64,
    /// Outer radius, mm.
    pub r_out_mm: f64,
    /// Lower axial bound, mm.
    pub z_min_mm: f64,
    /// Upper axial bound, mm.
    pub z_max_mm: f64,
}

/// One clamped face of the section, mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "face", rename_all = "kebab-case")]
pub enum ClampRow {
    /// The plane face z = `z_mm`, r in [`r_min_mm`, `r_max_mm`] (equal: one circle).
    Axial {
        /// Axial position, mm.
        z_mm: f64,
        /// Radial extent, mm.
        r_min_mm: f64,
        /// Radial extent, mm.
        r_max_mm: f64,
    },
    /// The cylinder r = `r_mm`, z in [`z_min_mm`, `z_max_mm`].
    Radial {
        /// Radius, mm.
        r_mm: f64,
        /// Axial extent, mm.
        z_min_mm: f64,
        /// Axial extent, mm.
        z_max_mm: f64,
    },
}

/// A point of the section, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointMm {
    /// Radius, mm.
    pub r_mm: f64,
    /// Axial position, mm.
    pub z_mm: f64,
}

/// The ring body's r–z section in mm (frame in `model::ring_structure`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionReport {
    /// The blocks, rim first.
    pub blocks: Vec<BlockRow>,
    /// The clamped faces.
    pub clamps: Vec<ClampRow>,
    /// Where the mesh-circle displacements are read.
    pub mesh_point: PointMm,
    /// Where the rim probe reads.
    pub rim_probe: PointMm,
}

/// The ring body's material (the gear material).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MaterialReport {
    /// Young's modulus, Pa.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
}

/// One ring mode in the columns of `ring-modes.v1` (units in the names).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeRow {
    /// Label.
    pub label: String,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// Modal mass of the shape with the mesh-circle amplitudes below, kg.
    pub modal_mass_kg: f64,
    /// Circumferential order m.
    pub order: u32,
    /// `cos` or `sin`.
    pub orientation: &'static str,
    /// R, radial amplitude at the mesh circle.
    pub radial: f64,
    /// T, tangential amplitude at the mesh circle.
    pub tangential: f64,
    /// Mode type (`ring-modes.v1` names).
    #[serde(rename = "type")]
    pub kind: &'static str,
}

impl From<&RingMode> for ModeRow {
    fn from(m: &RingMode) -> Self {
        Self {
            label: m.label.clone(),
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            modal_mass_kg: m.modal_mass,
            order: m.order,
            orientation: m.orientation.as_str(),
            radial: m.radial,
            tangential: m.tangential,
            kind: m.kind.as_str(),
        }
    }
}

/// `gearsweep ring SYSTEM`: the section and the modes of a system's ring.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RingReport {
    /// System name.
    pub system: String,
    /// The section of `[ring.structure]` (`None` without one).
    pub section: Option<SectionReport>,
    /// The material of the body.
    pub material: MaterialReport,
    /// Where the modes come from (`ring.source` and file), `None` without modes.
    pub source: Option<String>,
    /// The modes `ring.source` gives, as the coupled model takes them.
    pub modes: Vec<ModeRow>,
    /// The operating pitch radius r_b / cos α_r (mm) that an m = 0 torsion mode's T refers to
    /// (docs/RING.md §7.3).
    pub pitch_radius_mm: f64,
    /// The radius of the mesh circle a CalculiX import reads R and T on (mm; `None` for another
    /// source): its torsion modes' T is carried from there to the pitch radius.
    pub mesh_circle_radius_mm: Option<f64>,
}

/// The section report of a validated structure.
fn section_report(s: &RingStructure) -> SectionReport {
    let mm = |x: f64| x * 1e3;
    let point = |p: crate::model::ring_structure::SectionPoint| PointMm {
        r_mm: mm(p.r_m),
        z_mm: mm(p.z_m),
    };
    SectionReport {
        blocks: s
            .segments
            .iter()
            .map(|g| BlockRow {
                segment: g.name.to_string(),
                r_in_mm: mm(g.block.r_in_m),
                r_out_mm: mm(g.block.r_out_m),
                z_min_mm: mm(g.block.z_min_m),
                z_max_mm: mm(g.block.z_max_m),
            })
            .collect(),
        clamps: s
            .section
            .clamps
            .iter()
            .map(|c| match *c {
                Clamp::AxialFace {
                    z_m,
                    r_min_m,
                    r_max_m,
                } => ClampRow::Axial {
                    z_mm: mm(z_m),
                    r_min_mm: mm(r_min_m),
                    r_max_mm: mm(r_max_m),
                },
                Clamp::RadialFace {
                    r_m,
                    z_min_m,
                    z_max_m,
                } => ClampRow::Radial {
                    r_mm: mm(r_m),
                    z_min_mm: mm(z_min_m),
                    z_max_mm: mm(z_max_m),
                },
            })
            .collect(),
        mesh_point: point(s.mesh_point),
        rim_probe: point(s.rim_probe),
    }
}

impl RingReport {
    /// The report of `sys`; `read` reads the files the system names (a CalculiX `.frd`, a
    /// modal table), as for [`System::from_raw`].
    pub fn of(
        sys: &System,
        read: &dyn Fn(&str) -> Result<String, String>,
    ) -> Result<Self, SpecError> {
        let input = sys.ring_input();
        let model = ring::load_modes(&input, read)?;
        let m = sys.material();
        let calculix = sys.ring().source == crate::model::raw::RingSource::Calculix;
        Ok(Self {
            system: sys.name().to_string(),
            section: sys.ring_body().structure.as_ref().map(section_report),
            material: MaterialReport {
                youngs_modulus_pa: m.youngs_modulus,
                poisson_ratio: m.poisson_ratio,
                density_kg_m3: m.density,
            },
            source: model.as_ref().map(|r| r.source.clone()),
            modes: model
                .map(|r| r.modes.iter().map(ModeRow::from).collect())
                .unwrap_or_default(),
            pitch_radius_mm: 1e3 * input.pitch_radius_m,
            mesh_circle_radius_mm: sys
                .ring_body()
                .calculix
                .as_ref()
                .filter(|_| calculix)
                .map(|c| 1e3 * c.mesh_circle_radius_m),
        })
    }

    /// The modes as a `ring-modes.v1` CSV (header of [`COLUMNS`], one line per mode, numbers in
    /// the shortest form that reads back to the same value, so `ring.modes_file` can take it).
    pub fn modes_csv(&self) -> String {
        let names: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
        let mut out = format!(
            "# ring modes of {} ({})\n{}\n",
            self.system,
            self.source.as_deref().unwrap_or("none"),
            names.join(",")
        );
        for r in &self.modes {
            out.push_str(&format!(
                "{},{:e},{:e},{:e},{},{},{:e},{:e},{}\n",
                r.label,
                r.frequency_hz,
                r.damping_ratio,
                r.modal_mass_kg,
                r.order,
                r.orientation,
                r.radial,
                r.tangential,
                r.kind
            ));
        }
        out
    }
}

impl fmt::Display for RingReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "ring of {}", self.system)?;
        match &self.section {
            None => writeln!(f, "section: none ([ring.structure] not given)")?,
            Some(s) => {
                writeln!(
                    f,
                    "section (mm; z along the axis from the rim's plain face):"
                )?;
                writeln!(
                    f,
                    "  {:<12} {:>9} {:>9} {:>9} {:>9}",
                    "segment", "r_in", "r_out", "z_min", "z_max"
                )?;
                for b in &s.blocks {
                    writeln!(
                        f,
                        "  {:<12} {:>9.3} {:>9.3} {:>9.3} {:>9.3}",
                        b.segment, b.r_in_mm, b.r_out_mm, b.z_min_mm, b.z_max_mm
                    )?;
                }
                for c in &s.clamps {
                    match c {
                        ClampRow::Axial {
                            z_mm,
                            r_min_mm,
                            r_max_mm,
                        } => writeln!(
                            f,
                            "  clamp: axial face z = {z_mm:.3}, r = {r_min_mm:.3}..{r_max_mm:.3}"
                        )?,
                        ClampRow::Radial {
                            r_mm,
                            z_min_mm,
                            z_max_mm,
                        } => writeln!(
                            f,
                            "  clamp: cylinder r = {r_mm:.3}, z = {z_min_mm:.3}..{z_max_mm:.3}"
                        )?,
                    }
                }
                let (p, q) = (s.mesh_point, s.rim_probe);
                writeln!(
                    f,
                    "  mesh point r = {:.3}, z = {:.3}; rim probe r = {:.3}, z = {:.3}",
                    p.r_mm, p.z_mm, q.r_mm, q.z_mm
                )?;
            }
        }
        let Some(src) = &self.source else {
            return writeln!(f, "modes: none (ring.source gives no modes)");
        };
        writeln!(f, "modes ({src}):")?;
        writeln!(
            f,
            "  {:<16} {:>10} {:>3} {:>4} {:>12} {:>9} {:>9}  type",
            "label", "f (Hz)", "m", "twin", "M (kg)", "R", "T"
        )?;
        for r in &self.modes {
            writeln!(
                f,
                "  {:<16} {:>10.2} {:>3} {:>4} {:>12.4e} {:>9.4} {:>9.4}  {}",
                r.label,
                r.frequency_hz,
                r.order,
                r.orientation,
                r.modal_mass_kg,
                r.radial,
                r.tangential,
                r.kind
            )?;
        }
        Ok(())
    }
}
