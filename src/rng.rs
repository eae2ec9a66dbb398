//! SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014), the one pseudorandom generator of the crate.
//!
//! Owns: the output function [`splitmix64`] (used statelessly by `sweep::rng` for
//! counter-based sampling) and the sequential generator [`SplitMix64`] (deterministic start
//! vectors of the ring FE eigensolver, the perturbed starts of `post::coexist`, test and
//! bench inputs). A base module like `source`: every layer may use it, it uses nothing of
//! the crate.

/// The golden-ratio increment of the SplitMix64 state, ⌊2⁶⁴/φ⌋ (odd).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// One SplitMix64 output step applied to `x`: the output of a generator whose state was `x`
/// before the step (the state is advanced by [`GAMMA`], then mixed).
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(GAMMA);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The sequential SplitMix64 generator: the state advances by [`GAMMA`] per draw and each
/// draw is [`splitmix64`] of the state before it.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first draw is `splitmix64(state)`.
    pub fn new(state: u64) -> Self {
        Self { state }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let r = splitmix64(self.state);
        self.state = self.state.wrapping_add(GAMMA);
        r
    }

    /// A uniform deviate in [0, 1): the top 53 bits over 2⁵³.
    pub fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform deviate in [−1, 1): the top 53 bits over 2⁵², minus 1.
    pub fn next_signed(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // SplitMix64 seeded with 0: first outputs of the reference implementation.
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(GAMMA), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn deviates_are_the_top_53_bits() {
        let (mut a, mut b, mut c) = (SplitMix64::new(7), SplitMix64::new(7), SplitMix64::new(7));
        for _ in 0..1000 {
            let bits = (a.next_u64() >> 11) as f64;
            let u = b.next_unit();
            let s = c.next_signed();
            assert_eq!(u, bits / 9_007_199_254_740_992.0);
            assert_eq!(s, bits / 4_503_599_627_370_496.0 - 1.0);
            assert!((0.0..1.0).contains(&u) && (-1.0..1.0).contains(&s));
        }
    }
}
