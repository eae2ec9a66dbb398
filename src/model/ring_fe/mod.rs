//! The ring gear body as an axisymmetric elastic solid: its r–z cross-section
//! ([`section::Section`], rectangular blocks and clamped faces) and, from it, the ring's modes
//! by finite elements with circumferential Fourier harmonics (`docs/RING.md`, "The ring body
//! by finite elements").
//!
//! Leaf of the model layer: imports no other model module, so both the system file's ring
//! structure and an FE code's exported geometry can be turned into a [`section::Section`].
//!
//! Front door: [`analyse`]. The section is meshed with 9-node quadrilaterals ([`mesh`],
//! [`element`]); per harmonic m = 0..=`harmonic_max` the stiffness and mass are assembled in
//! band form ([`assemble`]) and the lowest eigenpairs found ([`eigen`]); [`modes`] turns them
//! into [`FeMode`]s: frequency, family, class, kinetic-energy split, unit-modal-mass shape at
//! the probes and the mass normalised at the mesh circle.

pub mod assemble;
pub mod cache;
pub mod eigen;
pub mod element;
pub mod mesh;
pub mod modes;
pub mod section;
pub mod statics;

pub use cache::RingFeCache;
pub use modes::{Family, FeMode, FeModes, ModeClass, Orientation, RingModeFields};
pub use statics::SupportStiffness;

use section::Section;

/// Isotropic linear-elastic material of the ring body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// Young's modulus, Pa (> 0).
    pub youngs_pa: f64,
    /// Poisson's ratio (in (−1, 0.5)).
    pub poisson: f64,
    /// Density, kg/m³ (> 0).
    pub density_kg_m3: f64,
}

/// Refinement and extent of the modal analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeOptions {
    /// Highest circumferential harmonic m (all of 0..=m are solved).
    pub harmonic_max: u32,
    /// Target element edge length, m (> 0): each grid interval of the section is cut into
    /// ⌈length / size⌉ elements, at least `min_divisions`.
    pub element_size_m: f64,
    /// Fewest elements across any grid interval (≥ 1; 2 puts two quadratic elements through
    /// every block's thickness).
    pub min_divisions: usize,
    /// Lowest modes kept per harmonic and family (for m = 0: per radial–axial and torsional
    /// set; for m ≥ 1 each is reported as the symmetric and the antisymmetric twin).
    pub modes_per_harmonic: usize,
}

impl Default for FeOptions {
    /// Harmonics 0..=10, 5 mm elements with at least 2 per interval, 6 modes per harmonic
    /// and family: frequencies of an L-ring of 20–30 mm rim within 0.5 % of a mesh refined
    /// four times (convergence table in `docs/RING.md`).
    fn default() -> Self {
        Self {
            harmonic_max: 10,
            element_size_m: 0.005,
            min_divisions: 2,
            modes_per_harmonic: 6,
        }
    }
}

/// A point of the section where mode shapes are read (the mesh circle, a rim probe), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Radius, m.
    pub r_m: f64,
    /// Axial position, m.
    pub z_m: f64,
}

/// Most elements a mesh may have (a guard against a tiny element size; about 2 s of solve).
pub const MAX_ELEMENTS: usize = 20_000;

/// Why the modal analysis of a section failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RingFeError {
    /// The section has no block.
    #[error("the ring section has no block")]
    NoBlocks,
    /// A block has a non-finite bound, r_in ≤ 0, r_out ≤ r_in or z_max ≤ z_min.
    #[error(
        "ring section block {index}: bounds must be finite with 0 < r_in < r_out and z_min < z_max"
    )]
    DegenerateBlock {
        /// Index into `Section::blocks`.
        index: usize,
    },
    /// Two blocks overlap in an area.
    #[error("ring section blocks {first} and {second} overlap")]
    Overlap {
        /// Index of the first block.
        first: usize,
        /// Index of the second block.
        second: usize,
    },
    /// A clamp lies on no node of the mesh (not on the section's boundary or a block edge).
    #[error("ring section clamp {index} touches no part of the section")]
    ClampOffSection {
        /// Index into `Section::clamps`.
        index: usize,
    },
    /// The material is not physical.
    #[error("ring material: need E > 0, -1 < nu < 0.5 and density > 0 (finite)")]
    Material,
    /// The options are out of range.
    #[error("ring FE options: {0}")]
    Options(&'static str),
    /// The mesh would exceed [`MAX_ELEMENTS`].
    #[error("ring FE mesh of {elements} elements exceeds the limit of {MAX_ELEMENTS}")]
    TooManyElements {
        /// Elements the options ask for.
        elements: usize,
    },
    /// A probe point lies outside the section.
    #[error("ring FE probe {index} at r = {r_m} m, z = {z_m} m lies outside the section")]
    ProbeOutside {
        /// Index into the probes.
        index: usize,
        /// Radius, m.
        r_m: f64,
        /// Axial position, m.
        z_m: f64,
    },
    /// A static solution was asked of a body without a clamp (a free body has no static
    /// support stiffness).
    #[error("the ring section has no clamp: a free body has no static support stiffness")]
    Free,
    /// The eigen-solution failed at harmonic `harmonic`.
    #[error("ring FE harmonic {harmonic}: {source}")]
    Eigen {
        /// The harmonic m.
        harmonic: u32,
        /// What failed.
        source: eigen::EigenError,
    },
}

/// Check the section, material and options before meshing.
fn validate(section: &Section, mat: &Elastic, opts: &FeOptions) -> Result<(), RingFeError> {
    if section.blocks.is_empty() {
        return Err(RingFeError::NoBlocks);
    }
    for (index, b) in section.blocks.iter().enumerate() {
        let finite = [b.r_in_m, b.r_out_m, b.z_min_m, b.z_max_m]
            .iter()
            .all(|x| x.is_finite());
        if !finite || b.r_in_m <= 0.0 || b.r_out_m <= b.r_in_m || b.z_max_m <= b.z_min_m {
            return Err(RingFeError::DegenerateBlock { index });
        }
    }
    for (i, a) in section.blocks.iter().enumerate() {
        for (j, b) in section.blocks.iter().enumerate().skip(i + 1) {
            let dr = a.r_out_m.min(b.r_out_m) - a.r_in_m.max(b.r_in_m);
            let dz = a.z_max_m.min(b.z_max_m) - a.z_min_m.max(b.z_min_m);
            let scale = (a.r_out_m - a.r_in_m).min(b.r_out_m - b.r_in_m);
            let zscale = (a.z_max_m - a.z_min_m).min(b.z_max_m - b.z_min_m);
            if dr > 1e-9 * scale && dz > 1e-9 * zscale {
                return Err(RingFeError::Overlap {
                    first: i,
                    second: j,
                });
            }
        }
    }
    let ok = mat.youngs_pa.is_finite()
        && mat.youngs_pa > 0.0
        && mat.poisson > -1.0
        && mat.poisson < 0.5
        && mat.density_kg_m3.is_finite()
        && mat.density_kg_m3 > 0.0;
    if !ok {
        return Err(RingFeError::Material);
    }
    if !(opts.element_size_m.is_finite() && opts.element_size_m > 0.0) {
        return Err(RingFeError::Options(
            "element_size_m must be finite and > 0",
        ));
    }
    if opts.min_divisions == 0 || opts.modes_per_harmonic == 0 {
        return Err(RingFeError::Options(
            "min_divisions and modes_per_harmonic must be >= 1",
        ));
    }
    Ok(())
}

/// Upper bound of the element count of the mesh `opts` asks for (grid cells of the bounding
/// box), computed before any allocation.
fn element_bound(section: &Section, opts: &FeOptions) -> usize {
    let (mut r0, mut r1, mut z0, mut z1) =
        (f64::INFINITY, 0.0_f64, f64::INFINITY, f64::NEG_INFINITY);
    for b in &section.blocks {
        (r0, r1) = (r0.min(b.r_in_m), r1.max(b.r_out_m));
        (z0, z1) = (z0.min(b.z_min_m), z1.max(b.z_max_m));
    }
    let breaks = 2 * (section.blocks.len() + section.clamps.len());
    let cells = |len: f64| {
        (len / opts.element_size_m).min(1e9) as usize + breaks * opts.min_divisions.min(1 << 20)
    };
    cells(r1 - r0).saturating_mul(cells(z1 - z0))
}

/// The mesh of `section` after the input checks: valid settings, at most [`MAX_ELEMENTS`]
/// elements, every clamp on the section.
pub(crate) fn checked_mesh(
    section: &Section,
    mat: &Elastic,
    opts: &FeOptions,
) -> Result<mesh::Mesh, RingFeError> {
    validate(section, mat, opts)?;
    let bound = element_bound(section, opts);
    if bound > MAX_ELEMENTS {
        return Err(RingFeError::TooManyElements { elements: bound });
    }
    let mesh = mesh::build(section, opts.element_size_m, opts.min_divisions);
    if let Some(index) = mesh.empty_clamp {
        return Err(RingFeError::ClampOffSection { index });
    }
    Ok(mesh)
}

/// Modal analysis of the axisymmetric body `section` of material `mat`: the lowest
/// `opts.modes_per_harmonic` modes of every harmonic and family, ascending in frequency, with
/// shapes read at `probes` (probe 0 is the mesh circle for [`FeMode::modal_mass_kg`]).
pub fn analyse(
    section: &Section,
    mat: &Elastic,
    opts: &FeOptions,
    probes: &[Point],
) -> Result<FeModes, RingFeError> {
    let mesh = checked_mesh(section, mat, opts)?;
    modes::solve_all(&mesh, mat, opts, probes)
}

#[cfg(test)]
mod tests;
