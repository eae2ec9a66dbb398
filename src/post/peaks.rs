//! Peaks of a sampled curve: interior local maxima with a prominence and the vertex of the
//! parabola through the highest sample, shared by the resonance map's linear response
//! ([`crate::post::resonance_forces`]) and the simulated scans of `sweep::verify`.
//!
//! Owns: [`CURVE_NAMES`], [`MIN_PROMINENCE`], [`local_maxima`], [`vertex`].

/// The short names of the curves searched for resonance peaks, simulated and predicted: the
/// rim fluctuation (flexible ring) and the mean RMS relative acceleration of the sun and of
/// the ring meshes.
pub const CURVE_NAMES: [&str; 3] = ["rim", "acc-sun", "acc-ring"];

/// Smallest prominence of a local maximum, as a share of its height: smaller bumps are the
/// scatter of the steady-state metrics, not resonances.
pub const MIN_PROMINENCE: f64 = 0.02;

/// Indices of the interior local maxima of `y` with prominence ≥ [`MIN_PROMINENCE`] · y_i
/// (topographic prominence: walk each way to a higher sample or the end; the higher of the two
/// minima on the way is the base). Non-finite samples end a walk.
pub fn local_maxima(y: &[f64]) -> Vec<usize> {
    let n = y.len();
    let mut out = Vec::new();
    for i in 1..n.saturating_sub(1) {
        let h = y[i];
        if !(h.is_finite() && h > y[i - 1] && h > y[i + 1]) {
            continue;
        }
        let walk = |it: &mut dyn Iterator<Item = usize>| {
            let mut lo = h;
            for k in it {
                if !y[k].is_finite() || y[k] > h {
                    break;
                }
                lo = lo.min(y[k]);
            }
            lo
        };
        let left = walk(&mut (0..i).rev());
        let right = walk(&mut (i + 1..n));
        if h - left.max(right) >= MIN_PROMINENCE * h {
            out.push(i);
        }
    }
    out
}

/// Abscissa of the vertex of the parabola through three points (the middle one highest); the
/// middle abscissa if the vertex falls outside them.
pub fn vertex(x: &[f64], y: &[f64]) -> f64 {
    let (x0, x1, x2) = (x[0], x[1], x[2]);
    let (y0, y1, y2) = (y[0], y[1], y[2]);
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let v = -b / (2.0 * a);
    if v.is_finite() && v >= x0 && v <= x2 {
        v
    } else {
        x1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parabola's vertex is exact; a bump below the prominence is no peak, one above is.
    #[test]
    fn vertex_and_prominence() {
        let x = [1.0, 2.0, 4.0];
        let y: Vec<f64> = x.iter().map(|v: &f64| 5.0 - (v - 2.5).powi(2)).collect();
        assert!((vertex(&x, &y) - 2.5).abs() < 1e-12);
        let shallow = [1.0, 1.005, 1.0, 2.0];
        assert!(local_maxima(&shallow).is_empty());
        let clear = [1.0, 1.1, 1.0, 2.0];
        assert_eq!(local_maxima(&clear), vec![1]);
    }
}
