//! Counter-based random numbers for seeded sampling.
//!
//! Owns: the crate's SplitMix64 output function ([`crate::rng`]) used as a stateless mixing
//! function, so the draw of sample `s` of key `k` is
//! a pure function of (seed, k, s, draw) and any run index can be generated alone, in any
//! order, on any shard. Normal deviates by Box–Muller, truncated by rejection.

pub use crate::rng::splitmix64;

/// Mix two words into one (order-sensitive).
pub fn mix(a: u64, b: u64) -> u64 {
    splitmix64(a ^ splitmix64(b))
}

/// A uniform deviate in [0, 1) with 53 random bits.
pub fn uniform01(stream: u64, sample: u64, draw: u64) -> f64 {
    (mix(mix(stream, sample), draw) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The stream of one key under one seed (stable under adding or removing other keys).
pub fn stream(seed: u64, key: &str) -> u64 {
    let h = blake3::hash(key.as_bytes());
    let mut b = [0u8; 8];
    b.copy_from_slice(&h.as_bytes()[..8]);
    mix(seed, u64::from_le_bytes(b))
}

/// A standard normal deviate for (stream, sample, attempt) by Box–Muller.
pub fn std_normal(stream: u64, sample: u64, attempt: u64) -> f64 {
    let u1 = 1.0 - uniform01(stream, sample, 2 * attempt); // (0, 1]
    let u2 = uniform01(stream, sample, 2 * attempt + 1);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A normal deviate N(mean, std²) truncated to [mean − tol, mean + tol] by rejection
/// (after 10 000 rejections the mean is returned; with tol ≥ 0.01 std that has probability
/// < 1e-40).
pub fn truncated_normal(stream: u64, sample: u64, mean: f64, std: f64, tol: f64) -> f64 {
    for attempt in 0..10_000 {
        let x = mean + std * std_normal(stream, sample, attempt);
        if (x - mean).abs() <= tol {
            return x;
        }
    }
    mean
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_truncation() {
        let st = stream(7, "a.b");
        let n = 20_000;
        let xs: Vec<f64> = (0..n)
            .map(|s| truncated_normal(st, s, 10.0, 2.0, 3.0))
            .collect();
        assert!(xs.iter().all(|x| (x - 10.0).abs() <= 3.0));
        let mean = xs.iter().sum::<f64>() / n as f64;
        assert!((mean - 10.0).abs() < 0.05, "{mean}");
        let u: Vec<f64> = (0..n).map(|s| uniform01(st, s, 0)).collect();
        let m = u.iter().sum::<f64>() / n as f64;
        assert!((m - 0.5).abs() < 0.01, "{m}");
        assert_ne!(stream(7, "a.b"), stream(7, "a.c"));
        assert_eq!(uniform01(st, 5, 0), uniform01(st, 5, 0));
    }
}
