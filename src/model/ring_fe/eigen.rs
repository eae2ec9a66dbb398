//! The lowest eigenpairs of K φ = λ M φ for band-stored symmetric K ≥ 0 and M > 0.
//!
//! Subspace iteration with Rayleigh–Ritz (Bathe & Wilson, *Numerical Methods in Finite Element
//! Analysis*, 1976): p = max(2k, k + 8) vectors are iterated with (K + sM)⁻¹ M (band Cholesky,
//! O(n b²) once), M-orthonormalised and projected; the p × p projected problem is solved by
//! faer's self-adjoint eigen-solver. The shift s = 10⁻⁶ max_i K_ii / M_ii makes K + sM
//! positive definite for a free body (rigid motions have λ = 0) while keeping its condition
//! number near 10⁶ of the element-level ratio. Iteration stops when each of the k wanted
//! eigenvalues changes by less than [`RTOL`] of the largest wanted one in one step. Problems of at most
//! [`DENSE_MAX`] equations are solved densely (Cholesky of M, self-adjoint eigen of L⁻¹KL⁻ᵀ).

use faer::{Mat, Par, Side};

use super::assemble::Band;

/// Change of each wanted (shifted) eigenvalue between two iterations, relative to the largest
/// wanted one, that counts as converged: 10⁻¹⁰ is above the round-off of the Rayleigh quotient
/// (≈ 10⁻¹⁶ of the element-level ratio, 10⁻¹² of a ring's frequencies); the eigenvectors then
/// hold about 5 digits.
pub const RTOL: f64 = 1e-10;
/// Iterations before [`EigenError::NoConvergence`].
pub const MAX_ITER: usize = 500;
/// Order up to which the dense solver is used.
pub const DENSE_MAX: usize = 120;

/// Failures of the eigen-solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EigenError {
    /// K + sM or M is not positive definite (a zero density or a degenerate element).
    #[error("the shifted stiffness or the mass matrix is not positive definite")]
    NotPositiveDefinite,
    /// The subspace iteration or the dense solver did not converge.
    #[error("the eigen-solver did not converge")]
    NoConvergence,
}

/// In-place band Cholesky A = L Lᵀ (L in the lower band).
pub fn cholesky(a: &mut Band) -> Result<(), EigenError> {
    let bw = a.bw;
    for i in 0..a.n {
        let j0 = i.saturating_sub(bw);
        for j in j0..=i {
            let k0 = j0.max(j.saturating_sub(bw));
            let mut s = a.data[a.at(i, j)];
            for k in k0..j {
                s -= a.data[a.at(i, k)] * a.data[a.at(j, k)];
            }
            let at = a.at(i, j);
            if j == i {
                if s <= 0.0 || !s.is_finite() {
                    return Err(EigenError::NotPositiveDefinite);
                }
                a.data[at] = s.sqrt();
            } else {
                a.data[at] = s / a.data[a.at(j, j)];
            }
        }
    }
    Ok(())
}

/// Solve L Lᵀ x = b in place for the factor of [`cholesky`].
pub fn solve(l: &Band, x: &mut [f64]) {
    let bw = l.bw;
    for i in 0..l.n {
        let j0 = i.saturating_sub(bw);
        let mut s = x[i];
        for j in j0..i {
            s -= l.data[l.at(i, j)] * x[j];
        }
        x[i] = s / l.data[l.at(i, i)];
    }
    for i in (0..l.n).rev() {
        x[i] /= l.data[l.at(i, i)];
        let xi = x[i];
        for j in i.saturating_sub(bw)..i {
            x[j] -= l.data[l.at(i, j)] * xi;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Deterministic start vectors in [−1, 1] (SplitMix64).
fn start_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

/// M-orthonormalise the columns of `x` (modified Gram–Schmidt, twice); a column that is
/// (numerically) dependent on the previous ones is replaced by a fresh start vector.
fn m_orthonormalise(m: &Band, x: &mut [Vec<f64>], seed: &mut u64) {
    let n = m.n;
    let mut mx: Vec<Vec<f64>> = Vec::with_capacity(x.len());
    let mut tmp = vec![0.0; n];
    for j in 0..x.len() {
        for attempt in 0..4 {
            m.mul(&x[j], &mut tmp);
            let norm0 = dot(&x[j], &tmp).max(0.0).sqrt();
            for _ in 0..2 {
                for (i, mxi) in mx.iter().enumerate() {
                    let c = dot(mxi, &x[j]);
                    let (xi, xj) = (x[i].clone(), &mut x[j]);
                    xj.iter_mut().zip(&xi).for_each(|(a, b)| *a -= c * b);
                }
            }
            m.mul(&x[j], &mut tmp);
            let norm = dot(&x[j], &tmp).max(0.0).sqrt();
            if norm > 1e-10 * norm0 && norm > 0.0 || attempt == 3 {
                let inv = if norm > 0.0 { 1.0 / norm } else { 0.0 };
                x[j].iter_mut().for_each(|v| *v *= inv);
                tmp.iter_mut().for_each(|v| *v *= inv);
                break;
            }
            *seed += 1;
            x[j] = start_vector(n, *seed);
        }
        mx.push(tmp.clone());
    }
}

/// The `count` lowest eigenpairs (λ ascending, φ with φᵀ M φ = 1).
pub fn lowest(k: &Band, m: &Band, count: usize) -> Result<(Vec<f64>, Vec<Vec<f64>>), EigenError> {
    let n = k.n;
    let count = count.min(n);
    if n <= DENSE_MAX {
        let (l, v) = dense(k, m)?;
        return Ok((l[..count].to_vec(), v[..count].to_vec()));
    }
    let p = (2 * count).max(count + 8).min(n);
    let ratio = (0..n)
        .map(|i| k.get(i, i) / m.get(i, i))
        .fold(0.0_f64, f64::max);
    let shift = 1e-6 * ratio;
    let mut a = k.clone();
    a.data
        .iter_mut()
        .zip(&m.data)
        .for_each(|(x, y)| *x += shift * y);
    let shifted = a.clone();
    cholesky(&mut a)?;
    let mut seed = 1u64;
    let mut x: Vec<Vec<f64>> = (0..p as u64).map(|s| start_vector(n, s + 1000)).collect();
    let mut prev = vec![f64::INFINITY; p];
    let mut y = vec![0.0; n];
    for _ in 0..MAX_ITER {
        for col in x.iter_mut() {
            m.mul(col, &mut y);
            solve(&a, &mut y);
            col.copy_from_slice(&y);
        }
        m_orthonormalise(m, &mut x, &mut seed);
        let ax: Vec<Vec<f64>> = x
            .iter()
            .map(|c| {
                let mut v = vec![0.0; n];
                shifted.mul(c, &mut v);
                v
            })
            .collect();
        let kr = Mat::<f64>::from_fn(p, p, |i, j| 0.5 * (dot(&x[i], &ax[j]) + dot(&x[j], &ax[i])));
        let evd = kr
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| EigenError::NoConvergence)?;
        let q = evd.U();
        let mu: Vec<f64> = (0..p).map(|i| evd.S()[i]).collect();
        x = (0..p)
            .map(|c| {
                let mut v = vec![0.0; n];
                for (r, xr) in x.iter().enumerate() {
                    let w = q[(r, c)];
                    v.iter_mut().zip(xr).for_each(|(a, b)| *a += w * b);
                }
                v
            })
            .collect();
        let top = mu[count - 1].abs();
        let done = (0..count).all(|i| (mu[i] - prev[i]).abs() <= RTOL * top);
        prev = mu;
        if done {
            let lambdas = prev[..count].iter().map(|u| u - shift).collect();
            x.truncate(count);
            return Ok((lambdas, x));
        }
    }
    Err(EigenError::NoConvergence)
}

/// Every eigenpair by the dense route (Cholesky of M, self-adjoint eigen of L⁻¹ K L⁻ᵀ).
pub fn dense(k: &Band, m: &Band) -> Result<(Vec<f64>, Vec<Vec<f64>>), EigenError> {
    let n = k.n;
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m.get(i, j));
    let kk = Mat::<f64>::from_fn(n, n, |i, j| k.get(i, j));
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

    /// Subspace iteration agrees with the dense solver on a free–free chain with a
    /// four-fold zero eigenvalue (four decoupled chains): eigenvalues to 1e-9 relative of the
    /// largest wanted one (the convergence test is 1e-10 per step), and all four zero
    /// eigenvalues found.
    #[test]
    fn subspace_iteration_matches_dense() {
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
        let (ls, vs) = lowest(&k, &m, 10).unwrap();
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
