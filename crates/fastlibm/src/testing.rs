//! What the bit-identity tests of every module share: a deterministic generator and the special
//! f64 inputs every function must get right.

/// xorshift64*: deterministic, no dependency.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// ±1 with equal probability.
    pub(crate) fn sign(&mut self) -> f64 {
        if self.next() & 1 == 0 { 1.0 } else { -1.0 }
    }
}

/// ±0 (with the sign flip the callers add), the smallest normal and subnormals, the largest
/// finite value, ∞, and NaNs with different payloads.
pub(crate) const SPECIAL_F64: [f64; 9] = [
    0.0,
    f64::MIN_POSITIVE,
    f64::from_bits(1),
    f64::from_bits(0x000f_ffff_ffff_ffff),
    f64::MAX,
    f64::INFINITY,
    f64::NAN,
    f64::from_bits(0x7ff0_0000_0000_0001),
    f64::from_bits(0x7ff8_dead_beef_0001),
];

/// Runs the const-generic checker `$chunks::<N>(xs)` at the four-wheel width N = 4 and, when
/// `$all_widths`, also at 1, 2, 3 and 8 lanes (fast and fallback lanes mixed differently).
macro_rules! wheel_widths {
    ($chunks:ident, $xs:expr, $all_widths:expr) => {{
        $chunks::<4>($xs);
        if $all_widths {
            $chunks::<1>($xs);
            $chunks::<2>($xs);
            $chunks::<3>($xs);
            $chunks::<8>($xs);
        }
    }};
}
pub(crate) use wheel_widths;
