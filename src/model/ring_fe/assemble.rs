//! Assembly of the global stiffness and mass matrices of one harmonic into symmetric profile
//! (skyline) storage, with the clamped DOF and the DOF of the other set removed.
//!
//! For m ≥ 1 every node carries (U, W, V). For m = 0 the problem splits exactly: (U, W) give
//! the radial–axial set, V alone the torsional set; each is assembled on its own.

use super::element::{self, NODES};
use super::mesh::Mesh;
use std::f64::consts::PI;

/// Symmetric matrix in lower profile (skyline) storage: row i holds the columns
/// `first[i]..=i` contiguously, (i, j) at `data[start[i] + j − first[i]]`; entries left of
/// `first[i]` are zero. A band matrix is the profile with `first[i] = i − bw`. The Cholesky
/// factor of a profile matrix has the same profile, so it is stored in place.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Order.
    pub n: usize,
    /// First stored column of each row.
    first: Vec<usize>,
    /// Offset of each row's first entry in `data` (n + 1 entries).
    start: Vec<usize>,
    /// Rows of the lower profile.
    pub data: Vec<f64>,
}

impl Band {
    /// Zero matrix of order `n`, half-bandwidth `bw` (every row as wide as the band allows).
    #[cfg(test)]
    pub fn zeros(n: usize, bw: usize) -> Self {
        Self::with_profile((0..n).map(|i| i.saturating_sub(bw)).collect())
    }

    /// Zero matrix whose row i starts at column `first[i]` (≤ i).
    pub fn with_profile(first: Vec<usize>) -> Self {
        let n = first.len();
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        for (i, &f) in first.iter().enumerate() {
            start.push(start[i] + i - f + 1);
        }
        let len = start[n];
        Self {
            n,
            first,
            start,
            data: vec![0.0; len],
        }
    }

    /// Index of (i, j) with `first[i]` ≤ j ≤ i.
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> usize {
        self.start[i] + j - self.first[i]
    }

    /// First stored column of row i.
    #[inline]
    pub fn first(&self, i: usize) -> usize {
        self.first[i]
    }

    /// Row i's stored entries, columns `first(i)..=i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[self.start[i]..self.start[i + 1]]
    }

    /// Offset of row i in `data`.
    #[inline]
    pub fn row_start(&self, i: usize) -> usize {
        self.start[i]
    }

    /// Entry (i, j) of the symmetric matrix (zero outside the profile).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if j < self.first[i] {
            0.0
        } else {
            self.data[self.at(i, j)]
        }
    }

    /// y = A x.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n {
            let j0 = self.first[i];
            let row = self.row(i);
            let (off, diag) = row.split_at(row.len() - 1);
            let xi = x[i];
            let mut acc = diag[0] * xi;
            for ((&a, &xj), yj) in off.iter().zip(&x[j0..i]).zip(&mut y[j0..i]) {
                acc += a * xj;
                *yj += a * xi;
            }
            y[i] += acc;
        }
    }
}

/// Which DOF one eigenproblem carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Set {
    /// (U, W, V) for a harmonic m ≥ 1 (the symmetric set).
    Full,
    /// (U, W) at m = 0.
    RadialAxial,
    /// V at m = 0.
    Torsional,
}

impl Set {
    /// Whether component c (0 = U, 1 = W, 2 = V) is carried.
    pub fn carries(self, c: usize) -> bool {
        match self {
            Self::Full => true,
            Self::RadialAxial => c < 2,
            Self::Torsional => c == 2,
        }
    }
}

/// The circumferential factor c_m = ∫₀^{2π} cos² mθ dθ: 2π for m = 0, π otherwise.
pub fn c_m(m: u32) -> f64 {
    if m == 0 { 2.0 * PI } else { PI }
}

/// Free-DOF numbering: `map[3 node + c]` is the equation of component c of the node.
pub fn dof_map(mesh: &Mesh, set: Set) -> (Vec<Option<usize>>, usize) {
    let mut fixed = vec![false; mesh.nodes.len()];
    for &i in &mesh.clamped {
        fixed[i] = true;
    }
    let mut map = vec![None; 3 * mesh.nodes.len()];
    let mut n = 0;
    for (node, &f) in fixed.iter().enumerate() {
        for c in 0..3 {
            if !f && set.carries(c) {
                map[3 * node + c] = Some(n);
                n += 1;
            }
        }
    }
    (map, n)
}

/// The element [`element::Forms`] of every element of `mesh`, in its order: computed once,
/// they serve the assembly of every harmonic.
pub fn forms(
    mesh: &Mesh,
    d: &nalgebra::SMatrix<f64, 6, 6>,
    density_kg_m3: f64,
) -> Vec<element::Forms> {
    mesh.elements
        .iter()
        .map(|(rect, _)| element::forms(rect, d, density_kg_m3))
        .collect()
}

/// Global K and M of harmonic `m` (with c_m) on the equations of `map` (`n` of them), from the
/// element forms of [`forms`].
pub fn assemble(
    mesh: &Mesh,
    forms: &[element::Forms],
    m: u32,
    map: &[Option<usize>],
    n: usize,
) -> (Band, Band) {
    // The equations of an element's DOF (None: clamped or of the other set), on the stack.
    let eqs = |nodes: &[usize; NODES]| -> [Option<usize>; element::DOF] {
        std::array::from_fn(|l| map[3 * nodes[l / 3] + l % 3])
    };
    // The profile: row i starts at the lowest equation of any element that holds i.
    let mut first: Vec<usize> = (0..n).collect();
    for (_, nodes) in &mesh.elements {
        let e = eqs(nodes);
        if let Some(lo) = e.iter().flatten().min().copied() {
            for &i in e.iter().flatten() {
                first[i] = first[i].min(lo);
            }
        }
    }
    let mut kb = Band::with_profile(first);
    let mut mb = kb.clone();
    let c = c_m(m);
    for ((_, nodes), f) in mesh.elements.iter().zip(forms) {
        let (ke, me) = (f.k(m), &f.mass);
        let e = eqs(nodes);
        for a in 0..element::DOF {
            let Some(i) = e[a] else { continue };
            for b in 0..element::DOF {
                let Some(j) = e[b] else { continue };
                if j > i {
                    continue;
                }
                let at = kb.at(i, j);
                kb.data[at] += c * ke[(a, b)];
                if a % 3 == b % 3 {
                    mb.data[at] += c * me[(a / 3, b / 3)];
                }
            }
        }
    }
    (kb, mb)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band product equals the dense product of the same symmetric matrix.
    #[test]
    fn band_product_is_the_dense_product() {
        let (n, bw) = (7, 2);
        let mut a = Band::zeros(n, bw);
        for i in 0..n {
            for j in i.saturating_sub(bw)..=i {
                let at = a.at(i, j);
                a.data[at] = (1 + i * 3 + j) as f64;
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut y = vec![0.0; n];
        a.mul(&x, &mut y);
        for i in 0..n {
            let dense: f64 = (0..n).map(|j| a.get(i, j) * x[j]).sum();
            assert!((y[i] - dense).abs() < 1e-12);
        }
    }
}
