//! The lowest eigenpairs of K φ = λ M φ for band-stored symmetric K ≥ 0 and M > 0.
//!
//! Shift-invert block Lanczos with full reorthogonalisation (Grimes, Lewis & Simon, "A shifted
//! block Lanczos algorithm for solving sparse symmetric generalized eigenproblems", SIAM J.
//! Matrix Anal. Appl., 1994): an M-orthonormal basis Q of the block Krylov space of
//! A = (K + sM)⁻¹ M from a block of start vectors is built one vector at a time (band Cholesky
//! of K + sM once in profile storage, O(Σ wᵢ²) for row widths wᵢ; then per vector one band solve, one product with M and classical
//! Gram–Schmidt twice against every earlier vector); after each block the Rayleigh quotient
//! H = Qᵀ M A Q (from the Gram–Schmidt coefficients) is solved by faer's self-adjoint
//! eigen-solver and its largest Ritz values θ give λ = 1/θ − s. A block of b vectors finds
//! eigenvalues of multiplicity up to b: [`BLOCK`] for a free body (a double zero at m = 1),
//! [`BLOCK_CLAMPED`] for a clamped one.
//! K is factored as it is when the body is clamped (s = 0); for a free body at m ≤ 1 (rigid
//! motions, λ = 0) the shift s = 10⁻⁶ max_i K_ii / M_ii makes K + sM positive definite.
//! Iteration stops when each of the k wanted eigenvalues changes by less than [`RTOL`] of the
//! largest wanted one from one block to the next. Problems of at most [`DENSE_MAX`] equations
//! are solved densely (Cholesky of M, self-adjoint eigen of L⁻¹KL⁻ᵀ).

use faer::{Mat, Par, Side};

use super::assemble::Band;
use crate::rng::{self, SplitMix64};

/// Change of each wanted eigenvalue between two blocks, relative to the largest wanted one,
/// that counts as converged, on top of a round-off floor of 100 ε max K_ii/M_ii: 10⁻¹⁰ is
/// above the round-off of the Rayleigh quotient of a ring's modes; the eigenvectors then hold
/// about 5 digits.
pub const RTOL: f64 = 1e-10;
/// Largest Krylov basis before [`EigenError::NoConvergence`] (or the order, if smaller).
pub const MAX_BASIS: usize = 600;
/// Vectors per Lanczos block for a free body (`singular`): the largest multiplicity of an
/// eigenvalue that is found (its rigid motions: 2 at m = 1).
pub const BLOCK: usize = 4;
/// Vectors per Lanczos block for a clamped body: a clamped body's set of one harmonic has no
/// multiplicity by symmetry; 2 still finds an accidental double eigenvalue (two modes crossing
/// as a dimension changes).
pub const BLOCK_CLAMPED: usize = 2;
/// Order up to which the dense solver is used.
pub const DENSE_MAX: usize = 120;

/// Failures of the eigen-solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EigenError {
    /// K + sM or M is not positive definite (a zero density or a degenerate element).
    #[error("the shifted stiffness or the mass matrix is not positive definite")]
    NotPositiveDefinite,
    /// The Lanczos iteration or the dense solver did not converge.
    #[error("the eigen-solver did not converge")]
    NoConvergence,
}

/// In-place profile Cholesky A = L Lᵀ (L in the lower profile of A, which holds its fill).
/// The (first column, offset) of the rows a row reaches are gathered into one buffer,
/// allocated once for the widest row.
pub fn cholesky(a: &mut Band) -> Result<(), EigenError> {
    let widest = (0..a.n).map(|i| i - a.first(i)).max().unwrap_or(0);
    let mut starts: Vec<(usize, usize)> = Vec::with_capacity(widest);
    for i in 0..a.n {
        let fi = a.first(i);
        let (s0, s1) = (a.row_start(i), a.row_start(i) + i - fi + 1);
        starts.clear();
        starts.extend((fi..i).map(|j| (a.first(j), a.row_start(j))));
        let (before, rest) = a.data.split_at_mut(s0);
        let row_i = &mut rest[..s1 - s0];
        // Row j (< i) lies in `before`; (i, k) at k − fi, (j, k) at k − fj.
        for (j, &(fj, sj)) in (fi..i).zip(&starts) {
            let k0 = fi.max(fj);
            let row_j = &before[sj..=sj + j - fj];
            let s = row_i[j - fi] - dot(&row_i[k0 - fi..j - fi], &row_j[k0 - fj..j - fj]);
            row_i[j - fi] = s / row_j[j - fj];
        }
        let (off, diag) = row_i.split_at_mut(i - fi);
        let s = diag[0] - dot(off, off);
        if s <= 0.0 || !s.is_finite() {
            return Err(EigenError::NotPositiveDefinite);
        }
        diag[0] = s.sqrt();
    }
    Ok(())
}

/// Solve L Lᵀ x = b in place for the factor of [`cholesky`].
pub fn solve(l: &Band, x: &mut [f64]) {
    for i in 0..l.n {
        let j0 = l.first(i);
        let (off, diag) = l.row(i).split_at(i - j0);
        let s = x[i] - dot(off, &x[j0..i]);
        x[i] = s / diag[0];
    }
    for i in (0..l.n).rev() {
        let j0 = l.first(i);
        let (off, diag) = l.row(i).split_at(i - j0);
        x[i] /= diag[0];
        let xi = x[i];
        x[j0..i].iter_mut().zip(off).for_each(|(a, b)| *a -= b * xi);
    }
}

/// Dot product in four independent sums (vectorises; the order of the additions is fixed).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Deterministic start vectors in [−1, 1) (SplitMix64 from the state `seed`·γ).
fn start_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut g = SplitMix64::new(seed.wrapping_mul(rng::GAMMA));
    (0..n).map(|_| g.next_signed()).collect()
}

/// An M-orthonormal basis q₀, q₁, … with M qᵢ kept, and the Gram–Schmidt coefficients of
/// every A q_j: `coef[j][i]` = qᵢᵀ M A q_j for the i before the vector A q_j became.
struct Basis<'a> {
    m: &'a Band,
    q: Vec<Vec<f64>>,
    mq: Vec<Vec<f64>>,
    coef: Vec<Vec<f64>>,
    seed: u64,
}

impl<'a> Basis<'a> {
    fn new(m: &'a Band) -> Self {
        Self {
            m,
            q: Vec::new(),
            mq: Vec::new(),
            coef: Vec::new(),
            seed: 1000,
        }
    }

    /// Orthogonalise `w` against the basis (classical Gram–Schmidt, twice) and append it;
    /// returns the coefficients and the norm left. A vector that is (numerically) dependent on
    /// the basis is replaced by fresh start vectors (coefficients then belong to `w`, norm 0);
    /// nothing is appended once the basis spans the space.
    fn push(&mut self, w: Vec<f64>) -> (Vec<f64>, f64) {
        let n = self.m.n;
        let mut coef = vec![0.0; self.q.len()];
        let mut w = w;
        if self.q.len() >= n {
            return (coef, 0.0);
        }
        for attempt in 0..4 {
            let mut mw = vec![0.0; n];
            self.m.mul(&w, &mut mw);
            let norm0 = dot(&w, &mw).max(0.0).sqrt();
            let mut c = vec![0.0; self.q.len()];
            for _ in 0..2 {
                for (i, (qi, mqi)) in self.q.iter().zip(&self.mq).enumerate() {
                    let ci = dot(mqi, &w);
                    c[i] += ci;
                    w.iter_mut().zip(qi).for_each(|(a, b)| *a -= ci * b);
                    mw.iter_mut().zip(mqi).for_each(|(a, b)| *a -= ci * b);
                }
            }
            let norm = dot(&w, &mw).max(0.0).sqrt();
            if attempt == 0 {
                coef = c;
            }
            if norm > 1e-10 * norm0 && norm.is_finite() {
                let inv = 1.0 / norm;
                w.iter_mut().for_each(|v| *v *= inv);
                mw.iter_mut().for_each(|v| *v *= inv);
                self.q.push(w);
                self.mq.push(mw);
                let norm = if attempt == 0 { norm } else { 0.0 };
                return (coef, norm);
            }
            self.seed += 1;
            w = start_vector(n, self.seed);
        }
        (coef, 0.0)
    }

    /// Append the Krylov vector A q_j (A = factor⁻¹ M) and keep its coefficients.
    fn expand(&mut self, factor: &Band, j: usize) {
        let mut w = self.mq[j].clone();
        solve(factor, &mut w);
        let (mut c, norm) = self.push(w);
        c.push(norm);
        self.coef.push(c);
    }

    /// The `count` largest Ritz values θ of the first `d` vectors (descending) and their
    /// coefficient vectors.
    fn ritz(&self, d: usize, count: usize) -> Result<(Vec<f64>, Vec<Vec<f64>>), EigenError> {
        let h = Mat::<f64>::from_fn(d, d, |i, j| {
            let (lo, hi) = if i <= j { (i, j) } else { (j, i) };
            self.coef[hi].get(lo).copied().unwrap_or(0.0)
        });
        let evd = h
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| EigenError::NoConvergence)?;
        let (u, s) = (evd.U(), evd.S());
        let pick: Vec<usize> = (0..count.min(d)).map(|k| d - 1 - k).collect();
        let theta = pick.iter().map(|&c| s[c]).collect();
        let y = pick
            .iter()
            .map(|&c| (0..d).map(|r| u[(r, c)]).collect())
            .collect();
        Ok((theta, y))
    }
}

/// The `count` lowest eigenpairs (λ ascending, φ with φᵀ M φ = 1). `singular`: K may be
/// singular (a free body at m ≤ 1), so iterate with K + sM instead of K.
pub fn lowest(
    k: &Band,
    m: &Band,
    count: usize,
    singular: bool,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), EigenError> {
    let n = k.n;
    let count = count.min(n);
    if n <= DENSE_MAX {
        let (l, v) = dense(k, m)?;
        return Ok((l[..count].to_vec(), v[..count].to_vec()));
    }
    let ratio = (0..n)
        .map(|i| k.get(i, i) / m.get(i, i))
        .fold(0.0_f64, f64::max);
    let shift = if singular { 1e-6 * ratio } else { 0.0 };
    let mut a = k.clone();
    a.data
        .iter_mut()
        .zip(&m.data)
        .for_each(|(x, y)| *x += shift * y);
    cholesky(&mut a)?;
    let block = if singular { BLOCK } else { BLOCK_CLAMPED };
    let mut basis = Basis::new(m);
    for s in 0..block as u64 {
        basis.push(start_vector(n, s + 1));
    }
    // Floor: the round-off of a Rayleigh quotient, about ε max K_ii/M_ii (thin plates have
    // λ far below the element ratio, where 10⁻¹⁰ of λ is below round-off).
    let floor = 100.0 * f64::EPSILON * ratio;
    let limit = MAX_BASIS.min(n);
    let mut prev: Option<Vec<f64>> = None;
    let mut done = 0;
    while done < basis.q.len() {
        let next = (done + block).min(basis.q.len());
        for j in done..next {
            basis.expand(&a, j);
        }
        done = next;
        if done < count {
            continue;
        }
        let (theta, y) = basis.ritz(done, count)?;
        if theta.iter().any(|&t| t <= 0.0 || !t.is_finite()) {
            return Err(EigenError::NoConvergence);
        }
        let lambdas: Vec<f64> = theta.iter().map(|t| 1.0 / t - shift).collect();
        let top = lambdas[count - 1].abs().max(f64::MIN_POSITIVE);
        let converged = prev
            .as_ref()
            .is_some_and(|p| (0..count).all(|i| (lambdas[i] - p[i]).abs() <= RTOL * top + floor));
        // A basis that spans the space gives the exact pairs.
        if converged || done >= n {
            let vecs = y
                .iter()
                .map(|yc| {
                    let mut v = vec![0.0; n];
                    for (w, qr) in yc.iter().zip(&basis.q) {
                        v.iter_mut().zip(qr).for_each(|(a, b)| *a += w * b);
                    }
                    v
                })
                .collect();
            return Ok((lambdas, vecs));
        }
        if done >= limit {
            break;
        }
        prev = Some(lambdas);
    }
    Err(EigenError::NoConvergence)
}

/// Every eigenpair by the dense route (Cholesky of M, self-adjoint eigen of L⁻¹ K L⁻ᵀ).
pub fn dense(k: &Band, m: &Band) -> Result<(Vec<f64>, Vec<Vec<f64>>), EigenError> {
    let n = k.n;
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m.get(i, j));
    let kk = Mat::<f64>::from_fn(n, n, |i, j| k.get(i, j));
    dense_generalized(kk, &mm)
}

/// Every eigenpair of K φ = λ M φ for dense symmetric `kk` and symmetric positive definite
/// `mm` (sequential faer): M = L Lᵀ, A = L⁻¹ K L⁻ᵀ (X = L⁻¹ K, then A = L⁻¹ Xᵀ, symmetrised
/// against round-off), A = U Λ Uᵀ, φ = L⁻ᵀ u. Returns (λ ascending, M-normalised shapes, one
/// per λ); [`EigenError::NotPositiveDefinite`] when M has no Cholesky factor,
/// [`EigenError::NoConvergence`] when the eigen-solver fails. Also the lumped model's
/// solver (`solve::modal::generalized_eigen`).
pub fn dense_generalized(
    kk: Mat<f64>,
    mm: &Mat<f64>,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), EigenError> {
    let n = kk.nrows();
    let llt = mm
        .llt(Side::Lower)
        .map_err(|_| EigenError::NotPositiveDefinite)?;
    let l = llt.L();
    let mut x = kk;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), Par::Seq);
    let a = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| EigenError::NoConvergence)?;
    let mut u = evd.U().to_owned();
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        l.transpose(),
        u.as_mut(),
        Par::Seq,
    );
    let lambdas = (0..n).map(|i| evd.S()[i]).collect();
    let shapes = (0..n)
        .map(|c| (0..n).map(|r| u[(r, c)]).collect())
        .collect();
    Ok((lambdas, shapes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A band matrix from a dense closure.
    fn band(n: usize, bw: usize, f: impl Fn(usize, usize) -> f64) -> Band {
        let mut b = Band::zeros(n, bw);
        for i in 0..n {
            for j in i.saturating_sub(bw)..=i {
                let at = b.at(i, j);
                b.data[at] = f(i, j);
            }
        }
        b
    }

    /// Block Lanczos agrees with the dense solver on a free–free chain with a four-fold zero
    /// eigenvalue (four decoupled chains, the largest multiplicity a block of [`BLOCK`]
    /// finds): eigenvalues to 1e-9 relative of the largest wanted one (the convergence test is
    /// 1e-10 per block), and all four zero eigenvalues found.
    #[test]
    fn block_lanczos_matches_dense() {
        let n = 2 * (DENSE_MAX + 30);
        let half = n / 2;
        // Graph Laplacian of the edges (i, i + 2) that do not cross `half`: four chains
        // (even and odd nodes of each half), so four zero eigenvalues.
        let edge = |a: usize, b: usize| b == a + 2 && b < n && (a < half) == (b < half);
        let degree =
            |i: usize| (usize::from(i >= 2 && edge(i - 2, i)) + usize::from(edge(i, i + 2))) as f64;
        let k = band(n, 2, |i, j| {
            if i == j {
                degree(i)
            } else if edge(j, i) {
                -1.0
            } else {
                0.0
            }
        });
        let m = band(n, 2, |i, j| {
            if i == j {
                1.0 + (i % 7) as f64 * 0.1
            } else {
                0.0
            }
        });
        let (ld, _) = dense(&k, &m).unwrap();
        let (ls, vs) = lowest(&k, &m, 10, true).unwrap();
        for i in 0..10 {
            assert!(
                (ls[i] - ld[i]).abs() < 1e-9 * ld[9],
                "{i}: {} vs {}",
                ls[i],
                ld[i]
            );
        }
        assert_eq!(ld.iter().filter(|l| l.abs() < 1e-12).count(), 4);
        let mut mv = vec![0.0; n];
        m.mul(&vs[3], &mut mv);
        assert!((dot(&vs[3], &mv) - 1.0).abs() < 1e-12);
    }
}
