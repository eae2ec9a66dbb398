//! Structured mesh of a [`Section`]: 9-node quadrilaterals on the tensor grid of every block's
//! and clamp's breakpoints.
//!
//! The r breakpoints are all blocks' r_in, r_out and the clamps' radial bounds (likewise z);
//! each grid interval of length L is cut into max(`min_divisions`, ⌈L / h⌉) equal elements
//! (h the target element size; a length within 10⁻⁹ h of k h gives k). An element exists where its centre lies in a block, so blocks
//! that touch share nodes along the common edge. Nodes are numbered along the grid direction
//! with more node lines first, which keeps the half-bandwidth of the assembled matrices at
//! about 3 × (node lines across the other direction).

use super::element::{NODES, Rect};
use super::section::{Block, Clamp, Section};

/// Relative tolerance (of the section's extent) under which two breakpoints are one.
const MERGE_RTOL: f64 = 1e-9;

/// A mesh of 9-node quadrilaterals.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Node coordinates (r, z), m.
    pub nodes: Vec<(f64, f64)>,
    /// Per element: its rectangle and its 9 node indices (local order a + 3 b, see
    /// `element`).
    pub elements: Vec<(Rect, [usize; NODES])>,
    /// Nodes on a clamped face (sorted, unique).
    pub clamped: Vec<usize>,
    /// Index of the first clamp that holds no node, if any.
    pub empty_clamp: Option<usize>,
}

/// Sorted breakpoints, merged within `tol`.
fn breakpoints(mut v: Vec<f64>, tol: f64) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::with_capacity(v.len());
    for x in v {
        if out.last().is_none_or(|&l| x - l > tol) {
            out.push(x);
        }
    }
    out
}

/// Node lines of one direction: breakpoints subdivided, with the mid-side lines.
fn node_lines(bps: &[f64], size_m: f64, min_div: usize) -> Vec<f64> {
    let mut lines = vec![bps[0]];
    for w in bps.windows(2) {
        let len = w[1] - w[0];
        // 1e-9 keeps an interval of exactly k sizes at k elements despite round-off.
        let n = ((len / size_m - 1e-9).ceil() as usize).max(min_div).max(1);
        for k in 1..=2 * n {
            lines.push(w[0] + len * (k as f64) / (2 * n) as f64);
        }
    }
    lines
}

fn inside(b: &Block, r: f64, z: f64) -> bool {
    r > b.r_in_m && r < b.r_out_m && z > b.z_min_m && z < b.z_max_m
}

/// Mesh `section` with target element size `size_m` and at least `min_div` elements per grid
/// interval. The caller has validated the blocks (positive extents, r_in > 0) and bounded the
/// element count.
pub fn build(section: &Section, size_m: f64, min_div: usize) -> Mesh {
    let (mut rs, mut zs) = (Vec::new(), Vec::new());
    for b in &section.blocks {
        rs.extend([b.r_in_m, b.r_out_m]);
        zs.extend([b.z_min_m, b.z_max_m]);
    }
    let extent = rs.iter().chain(&zs).fold(0.0_f64, |a, x| a.max(x.abs()));
    let tol = MERGE_RTOL * extent.max(f64::MIN_POSITIVE);
    for c in &section.clamps {
        match *c {
            Clamp::AxialFace {
                r_min_m, r_max_m, ..
            } => rs.extend([r_min_m, r_max_m]),
            Clamp::RadialFace {
                z_min_m, z_max_m, ..
            } => zs.extend([z_min_m, z_max_m]),
        }
    }
    let (mut rmin, mut rmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut zmin, mut zmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for b in &section.blocks {
        (rmin, rmax) = (rmin.min(b.r_in_m), rmax.max(b.r_out_m));
        (zmin, zmax) = (zmin.min(b.z_min_m), zmax.max(b.z_max_m));
    }
    // Clamp bounds outside the body add no node line.
    rs.retain(|&r| r >= rmin && r <= rmax);
    zs.retain(|&z| z >= zmin && z <= zmax);
    let lr = node_lines(&breakpoints(rs, tol), size_m, min_div);
    let lz = node_lines(&breakpoints(zs, tol), size_m, min_div);
    let (nr, nz) = (lr.len(), lz.len());
    // Grid index of node (i along r, j along z) → order of numbering.
    let grid = |i: usize, j: usize| if nr >= nz { i * nz + j } else { j * nr + i };
    let mut cells = Vec::new();
    let mut used = vec![false; nr * nz];
    for ei in 0..(nr - 1) / 2 {
        for ej in 0..(nz - 1) / 2 {
            let (rc, zc) = (lr[2 * ei + 1], lz[2 * ej + 1]);
            if !section.blocks.iter().any(|b| inside(b, rc, zc)) {
                continue;
            }
            let mut g = [0; NODES];
            for (l, gl) in g.iter_mut().enumerate() {
                *gl = grid(2 * ei + l % 3, 2 * ej + l / 3);
                used[*gl] = true;
            }
            let rect = Rect {
                r0: lr[2 * ei],
                r1: lr[2 * ei + 2],
                z0: lz[2 * ej],
                z1: lz[2 * ej + 2],
            };
            cells.push((rect, g));
        }
    }
    let mut index = vec![usize::MAX; nr * nz];
    let mut coords = vec![(0.0, 0.0); nr * nz];
    for i in 0..nr {
        for j in 0..nz {
            coords[grid(i, j)] = (lr[i], lz[j]);
        }
    }
    let mut nodes = Vec::new();
    for g in 0..nr * nz {
        if used[g] {
            index[g] = nodes.len();
            nodes.push(coords[g]);
        }
    }
    let elements = cells
        .into_iter()
        .map(|(rect, g)| (rect, g.map(|x| index[x])))
        .collect();
    let (clamped, empty_clamp) = clamp_nodes(section, &nodes, tol);
    Mesh {
        nodes,
        elements,
        clamped,
        empty_clamp,
    }
}

/// Nodes on the clamped faces, and the first clamp that holds none.
fn clamp_nodes(section: &Section, nodes: &[(f64, f64)], tol: f64) -> (Vec<usize>, Option<usize>) {
    let mut out = Vec::new();
    let mut empty = None;
    for (ci, c) in section.clamps.iter().enumerate() {
        let on = |&(r, z): &(f64, f64)| match *c {
            Clamp::AxialFace {
                z_m,
                r_min_m,
                r_max_m,
            } => (z - z_m).abs() <= tol && r >= r_min_m - tol && r <= r_max_m + tol,
            Clamp::RadialFace {
                r_m,
                z_min_m,
                z_max_m,
            } => (r - r_m).abs() <= tol && z >= z_min_m - tol && z <= z_max_m + tol,
        };
        let before = out.len();
        out.extend((0..nodes.len()).filter(|&i| on(&nodes[i])));
        if out.len() == before && empty.is_none() {
            empty = Some(ci);
        }
    }
    out.sort_unstable();
    out.dedup();
    (out, empty)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(r_in_m: f64, r_out_m: f64, z_min_m: f64, z_max_m: f64) -> Block {
        Block {
            r_in_m,
            r_out_m,
            z_min_m,
            z_max_m,
        }
    }

    /// An L of a rim and a web that meet along part of the rim's inner face: the web's nodes
    /// on that edge are the rim's (no duplicate coordinates), the element count is the grid's
    /// active cells, and the clamp at the web's end holds its 2·2+1 nodes.
    #[test]
    fn an_l_section_shares_nodes_and_finds_its_clamp() {
        let s = Section {
            blocks: vec![block(0.29, 0.31, 0.0, 0.08), block(0.27, 0.29, 0.06, 0.08)],
            clamps: vec![Clamp::RadialFace {
                r_m: 0.27,
                z_min_m: 0.06,
                z_max_m: 0.08,
            }],
        };
        let mesh = build(&s, 0.01, 2);
        // r intervals [0.27, 0.29], [0.29, 0.31]: 2 each; z [0, 0.06]: 6, [0.06, 0.08]: 2.
        assert_eq!(mesh.elements.len(), 2 * 8 + 2 * 2);
        let mut c = mesh.nodes.clone();
        c.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        c.dedup();
        assert_eq!(c.len(), mesh.nodes.len());
        // Nodes: rim 5 r-lines × 17 z-lines, web 4 r-lines (without the shared one) × 5.
        assert_eq!(mesh.nodes.len(), 5 * 17 + 4 * 5);
        assert_eq!(mesh.clamped.len(), 5);
        assert_eq!(mesh.empty_clamp, None);
    }
}
