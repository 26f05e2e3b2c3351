//! The pinned pseudo-random generator of the weight initialisation (spec motor-control §7.1).
//!
//! SplitMix64 (Steele, Lea, Flood 2014), exactly as in the reference `splitmix64.c`: the state
//! advances by the golden-ratio increment and each output is the mixed state. It is tiny, has no
//! platform dependence and gives the same stream everywhere, which keeps training bit-reproducible.

/// SplitMix64 generator (one `u64` state).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// Seeds the generator; the first output is `mix(seed + 0x9E3779B97F4A7C15)`.
    #[inline]
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Next 64-bit output (one "draw").
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// One draw mapped to [0, 1): the top 53 bits times 2⁻⁵³ (exact in f64).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// One draw mapped to [−1, 1): `2·next_f64() − 1` (exact in f64).
    #[inline]
    pub fn next_symmetric(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_stream_of_seed_zero() {
        // First outputs of the reference splitmix64.c with x = 0.
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn unit_interval() {
        let mut g = SplitMix64::new(42);
        for _ in 0..1000 {
            let u = g.next_f64();
            assert!((0.0..1.0).contains(&u));
            let s = g.next_symmetric();
            assert!((-1.0..1.0).contains(&s));
        }
    }
}
