//! Per-mode results of the ring FE: family, class, energy split, normalised shapes.
//!
//! **Normalisation.** Every shape has unit 3-D modal mass, ∫ ρ u·u dV = 1 kg·m² / m² (the
//! circumferential factor c_m included), so a modal coordinate q gives the physical
//! displacement u = q φ. [`FeMode::at_probes`] holds (U, V, W) = (u_r, u_θ, u_z) amplitudes of
//! that shape; the symmetric set is u_r = U cos mθ, u_θ = V sin mθ, u_z = W cos mθ, and its
//! antisymmetric twin the same shape turned by π/(2m): u_r = U sin mθ, u_θ = −V cos mθ,
//! u_z = W sin mθ. At m = 0 the radial–axial set has u_r = U, u_z = W and the torsional set
//! u_θ = V. The sign makes the largest of |U|, |V|, |W| at probe 0 positive.
//!
//! **Mass at the mesh circle.** M_mesh = 1 / U(probe 0)², the generalised mass of the shape
//! scaled to unit radial amplitude at the mesh circle (the convention of `model::ring`'s
//! `RingMode`), or `None` when |U| there is below [`RADIAL_NEGLIGIBLE`] of the mode's largest
//! nodal amplitude (torsion, a pure axial mode): such a mode does not move the meshes radially.
//!
//! **Class** from the kinetic-energy split (e_r, e_θ, e_z), see [`ModeClass`].

use super::assemble::{self, Set};
use super::element::{self, NODES};
use super::mesh::Mesh;
use super::{Elastic, FeOptions, Point, RingFeError, eigen};
use std::f64::consts::PI;

/// |U| at the mesh circle relative to the largest nodal amplitude below which a mode is
/// taken as not radial there.
pub const RADIAL_NEGLIGIBLE: f64 = 1e-6;

/// Which circumferential set a mode belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// m ≥ 1: u_r, u_z ∝ cos mθ, u_θ ∝ sin mθ.
    Symmetric,
    /// m ≥ 1: the symmetric shape turned by π/(2m) (u_r, u_z ∝ sin mθ, u_θ ∝ −cos mθ).
    Antisymmetric,
    /// m = 0: u_r, u_z only (breathing, axial umbrella, nodal circles).
    RadialAxial,
    /// m = 0: u_θ only (torsion about the axis).
    Torsional,
}

/// Class of a mode by shape, from its kinetic-energy split (e_r, e_θ, e_z).
///
/// Rule: a rigid-body motion (the lowest [`rigid_count`] eigenpairs of a free body's set) is
/// [`RigidBody`](Self::RigidBody); at m = 0 the torsional set is
/// [`Torsion`](Self::Torsion) and the radial–axial set [`NodalCircle`](Self::NodalCircle) when
/// e_z ≥ ½, else [`Breathing`](Self::Breathing); at m ≥ 1 a mode is
/// [`NodalDiameter`](Self::NodalDiameter) (in-plane) when e_z < ½, else
/// [`Coupling`](Self::Coupling) (axial motion with m nodal diameters; m = 1 is the tilt).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeClass {
    /// In-plane flexure with m nodal diameters.
    NodalDiameter,
    /// Axisymmetric axial ("umbrella") motion with nodal circles.
    NodalCircle,
    /// Axial-dominated motion with m ≥ 1 nodal diameters (tilt at m = 1).
    Coupling,
    /// Axisymmetric twist about the axis.
    Torsion,
    /// Axisymmetric radial motion.
    Breathing,
    /// A rigid-body motion of a free body (ω ≈ 0).
    RigidBody,
}

/// Twin of a mode as `model::ring` orients it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Orientation {
    /// w = cos mθ (the symmetric set; also every m = 0 mode).
    Cos,
    /// w = cos m(θ − π/(2m)) = sin mθ (the antisymmetric set).
    Sin,
}

/// What a mode gives `model::ring`'s `RingMode` (shape normalised to unit radial amplitude at
/// the mesh circle).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RingModeFields {
    /// Circumferential order m.
    pub order: u32,
    /// Which twin.
    pub orientation: Orientation,
    /// Radial amplitude at the mesh circle (1).
    pub radial: f64,
    /// Tangential amplitude T = V/U at the mesh circle.
    pub tangential: f64,
    /// Axial amplitude W/U at the mesh circle.
    pub axial: f64,
    /// Modal mass of that shape, kg.
    pub modal_mass_kg: f64,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
}

/// One mode of the ring body.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeMode {
    /// Natural frequency, Hz (0 for a rigid-body motion).
    pub freq_hz: f64,
    /// Circumferential harmonic m.
    pub harmonic: u32,
    /// Set of the mode.
    pub family: Family,
    /// Class by shape.
    pub class: ModeClass,
    /// Kinetic-energy fractions of u_r, u_θ, u_z (sum 1).
    pub energy_split: [f64; 3],
    /// Mass normalised at the mesh circle (probe 0), kg; `None` when u_r is negligible there
    /// or no probe was given.
    pub modal_mass_kg: Option<f64>,
    /// (U, V, W) = (u_r, u_θ, u_z) amplitudes of the unit-modal-mass shape at each probe, m/√kg.
    pub at_probes: Vec<[f64; 3]>,
    /// (U, V, W) of the unit-modal-mass shape at each mesh node, m/√kg.
    pub shape: Vec<[f64; 3]>,
}

impl FeMode {
    /// The fields of a `model::ring::RingMode` (order, twin, R = 1, T, mass, frequency), or
    /// `None` when the mode has no radial amplitude at the mesh circle or is a rigid motion.
    pub fn ring_mode_fields(&self) -> Option<RingModeFields> {
        let mass = self.modal_mass_kg?;
        if self.class == ModeClass::RigidBody {
            return None;
        }
        let [u, v, w] = self.at_probes[0];
        Some(RingModeFields {
            order: self.harmonic,
            orientation: match self.family {
                Family::Antisymmetric => Orientation::Sin,
                _ => Orientation::Cos,
            },
            radial: 1.0,
            tangential: v / u,
            axial: w / u,
            modal_mass_kg: mass,
            frequency_hz: self.freq_hz,
        })
    }
}

/// The modes of a section and the size of its model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeModes {
    /// Every mode kept, ascending in frequency (ties: harmonic, then family).
    pub modes: Vec<FeMode>,
    /// Equations of the largest eigenproblem (free DOF of a harmonic m ≥ 1).
    pub dof: usize,
    /// Elements of the mesh.
    pub elements: usize,
    /// Node coordinates (r, z) of the mesh, m (the order of [`FeMode::shape`]).
    pub nodes: Vec<(f64, f64)>,
}

/// Rigid-body motions per set of harmonic `m`: none once anything is clamped (a clamped
/// circle fixes every rigid motion); for a free body 1 per set at m = 0 (axial translation,
/// spin), 2 at m = 1 (translation, tilt) and none above. The lowest that many eigenpairs of
/// the set are these motions (λ = 0 up to round-off).
pub fn rigid_count(mesh: &Mesh, m: u32) -> usize {
    match (mesh.clamped.is_empty(), m) {
        (true, 0) => 1,
        (true, 1) => 2,
        _ => 0,
    }
}

/// Element and natural coordinates holding `p`, if any.
fn locate(mesh: &Mesh, p: &Point) -> Option<(usize, f64, f64)> {
    let tol = 1e-9;
    mesh.elements.iter().enumerate().find_map(|(i, (e, _))| {
        let (xi, eta) = element::natural(e, p.r_m, p.z_m);
        (xi.abs() <= 1.0 + tol && eta.abs() <= 1.0 + tol).then_some((i, xi, eta))
    })
}

/// Solve every harmonic and family of `mesh`.
pub fn solve_all(
    mesh: &Mesh,
    mat: &Elastic,
    opts: &FeOptions,
    probes: &[Point],
) -> Result<FeModes, RingFeError> {
    let mut located = Vec::with_capacity(probes.len());
    for (index, p) in probes.iter().enumerate() {
        let at = locate(mesh, p).ok_or(RingFeError::ProbeOutside {
            index,
            r_m: p.r_m,
            z_m: p.z_m,
        })?;
        located.push(at);
    }
    let d = element::elasticity(mat.youngs_pa, mat.poisson);
    let forms = assemble::forms(mesh, &d, mat.density_kg_m3);
    let mut modes = Vec::new();
    let mut dof = 0;
    for m in 0..=opts.harmonic_max {
        let sets: &[Set] = if m == 0 {
            &[Set::RadialAxial, Set::Torsional]
        } else {
            &[Set::Full]
        };
        for &set in sets {
            let (map, n) = assemble::dof_map(mesh, set);
            dof = dof.max(n);
            if n == 0 {
                continue;
            }
            let (k, mm) = assemble::assemble(mesh, &forms, m, &map, n);
            let rigid = rigid_count(mesh, m);
            let (lambdas, vecs) = eigen::lowest(&k, &mm, opts.modes_per_harmonic, rigid > 0)
                .map_err(|source| RingFeError::Eigen {
                    harmonic: m,
                    source,
                })?;
            for (rank, (lam, v)) in lambdas.into_iter().zip(vecs).enumerate() {
                let ctx = Ctx {
                    mesh,
                    forms: &forms,
                    m,
                    set,
                    located: &located,
                };
                let mode = ctx.mode(lam, &v, &map, rank < rigid);
                if set == Set::Full {
                    let mut twin = mode.clone();
                    twin.family = Family::Antisymmetric;
                    modes.push(mode);
                    modes.push(twin);
                } else {
                    modes.push(mode);
                }
            }
        }
    }
    modes.sort_by(|a, b| {
        a.freq_hz
            .total_cmp(&b.freq_hz)
            .then(a.harmonic.cmp(&b.harmonic))
    });
    Ok(FeModes {
        modes,
        dof,
        elements: mesh.elements.len(),
        nodes: mesh.nodes.clone(),
    })
}

/// What one eigenproblem's modes share.
struct Ctx<'a> {
    mesh: &'a Mesh,
    /// Element forms of `mesh` (their mass matrices give the energy split).
    forms: &'a [element::Forms],
    m: u32,
    set: Set,
    located: &'a [(usize, f64, f64)],
}

impl Ctx<'_> {
    /// The mode of eigenpair (λ, φ) on the equations of `map`.
    fn mode(&self, lambda: f64, phi: &[f64], map: &[Option<usize>], rigid: bool) -> FeMode {
        let mut shape: Vec<[f64; 3]> = (0..self.mesh.nodes.len())
            .map(|node| {
                // Equation order (U, W, V) → reported order (U, V, W).
                let g = |c: usize| map[3 * node + c].map_or(0.0, |i| phi[i]);
                [g(0), g(2), g(1)]
            })
            .collect();
        let energy = self.energy(&shape);
        let total: f64 = energy.iter().sum();
        let scale = if total > 0.0 { 1.0 / total.sqrt() } else { 1.0 };
        let mut at_probes: Vec<[f64; 3]> = self
            .located
            .iter()
            .map(|&(e, xi, eta)| self.interpolate(&shape, e, xi, eta))
            .collect();
        let sign = sign_of(at_probes.first().copied(), &shape) * scale;
        shape.iter_mut().flatten().for_each(|x| *x *= sign);
        at_probes.iter_mut().flatten().for_each(|x| *x *= sign);
        let peak = shape.iter().flatten().fold(0.0_f64, |a, x| a.max(x.abs()));
        let modal_mass_kg = at_probes
            .first()
            .filter(|p| p[0].abs() > RADIAL_NEGLIGIBLE * peak)
            .map(|p| 1.0 / (p[0] * p[0]));
        let energy_split = if total > 0.0 {
            energy.map(|e| e / total)
        } else {
            energy
        };
        let family = match self.set {
            Set::Full => Family::Symmetric,
            Set::RadialAxial => Family::RadialAxial,
            Set::Torsional => Family::Torsional,
        };
        FeMode {
            freq_hz: if rigid {
                0.0
            } else {
                lambda.max(0.0).sqrt() / (2.0 * PI)
            },
            harmonic: self.m,
            family,
            class: classify(self.m, family, energy_split, rigid),
            energy_split,
            modal_mass_kg,
            at_probes,
            shape,
        }
    }

    /// Kinetic-energy integrals c_m ∫ ρ u_c² r dr dz of the components (U, V, W).
    fn energy(&self, shape: &[[f64; 3]]) -> [f64; 3] {
        let mut e = [0.0; 3];
        let c = assemble::c_m(self.m);
        for ((_, nodes), f) in self.mesh.elements.iter().zip(self.forms) {
            let me = &f.mass;
            for (comp, ec) in e.iter_mut().enumerate() {
                let u = nalgebra::SVector::<f64, NODES>::from_fn(|i, _| shape[nodes[i]][comp]);
                *ec += c * (u.transpose() * me * u)[(0, 0)];
            }
        }
        e
    }

    /// (U, V, W) of `shape` at natural coordinates (ξ, η) of element `e`.
    fn interpolate(&self, shape: &[[f64; 3]], e: usize, xi: f64, eta: f64) -> [f64; 3] {
        let (rect, nodes) = &self.mesh.elements[e];
        let n = element::shape(rect, xi, eta);
        let mut out = [0.0; 3];
        for (l, &node) in nodes.iter().enumerate() {
            for c in 0..3 {
                out[c] += n[l][0] * shape[node][c];
            }
        }
        out
    }
}

/// +1 or −1 so that the largest component at probe 0 (or, without probes, the largest nodal
/// component) is positive.
fn sign_of(probe: Option<[f64; 3]>, shape: &[[f64; 3]]) -> f64 {
    let pick = |v: &[f64]| {
        v.iter()
            .copied()
            .fold(0.0_f64, |a, x| if x.abs() > a.abs() { x } else { a })
    };
    let lead = match probe {
        Some(p) if pick(&p) != 0.0 => pick(&p),
        _ => pick(&shape.iter().flatten().copied().collect::<Vec<_>>()),
    };
    if lead < 0.0 { -1.0 } else { 1.0 }
}

/// The class rule of [`ModeClass`].
pub fn classify(m: u32, family: Family, split: [f64; 3], rigid: bool) -> ModeClass {
    if rigid {
        return ModeClass::RigidBody;
    }
    let axial = split[2] >= 0.5;
    match (m, family) {
        (0, Family::Torsional) => ModeClass::Torsion,
        (0, _) if axial => ModeClass::NodalCircle,
        (0, _) => ModeClass::Breathing,
        (_, _) if axial => ModeClass::Coupling,
        _ => ModeClass::NodalDiameter,
    }
}
