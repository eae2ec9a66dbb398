//! The r–z cross-section of an axisymmetric ring body, in SI units (metres).
//!
//! A section is a union of axis-aligned rectangular [`Block`]s (the toothed rim, an axial web, a
//! radial flange, …) in the half-plane r > 0, and the [`Clamp`]ed faces where the body is bolted.
//! r is the radius from the gear axis, z the axial coordinate. Blocks that touch share their
//! common edge; a mesh of the section puts nodes on every block's corners, so blocks meet
//! node-to-node. A clamp fixes u_r = u_θ = u_z = 0 for every circumferential harmonic.

/// One rectangular block of the cross-section: r in [`r_in_m`, `r_out_m`], z in
/// [`z_min_m`, `z_max_m`], metres.
///
/// [`r_in_m`]: Block::r_in_m
/// [`r_out_m`]: Block::r_out_m
/// [`z_min_m`]: Block::z_min_m
/// [`z_max_m`]: Block::z_max_m
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Inner radius, m (> 0).
    pub r_in_m: f64,
    /// Outer radius, m (> `r_in_m`).
    pub r_out_m: f64,
    /// Lower axial bound, m.
    pub z_min_m: f64,
    /// Upper axial bound, m (> `z_min_m`).
    pub z_max_m: f64,
}

/// A clamped part of the section's boundary: every node on it is fixed in all three directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Clamp {
    /// The plane face z = `z_m` for r in [`r_min_m`, `r_max_m`] (e.g. a flange bolted to a
    /// housing face).
    AxialFace {
        /// Axial position of the face, m.
        z_m: f64,
        /// Radial extent of the clamped part, m.
        r_min_m: f64,
        /// Radial extent of the clamped part, m.
        r_max_m: f64,
    },
    /// The cylindrical face r = `r_m` for z in [`z_min_m`, `z_max_m`] (e.g. a web's end seated
    /// in a bore).
    RadialFace {
        /// Radius of the face, m.
        r_m: f64,
        /// Axial extent of the clamped part, m.
        z_min_m: f64,
        /// Axial extent of the clamped part, m.
        z_max_m: f64,
    },
}

/// The cross-section of an axisymmetric ring body: its blocks and its clamps (none = free body).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// The rectangular blocks; they may touch along edges but must not overlap.
    pub blocks: Vec<Block>,
    /// The clamped faces; each must lie on the boundary of the union of the blocks.
    pub clamps: Vec<Clamp>,
}
