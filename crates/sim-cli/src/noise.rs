//! Seeded measurement noise: splitmix64 + Box–Muller (deterministic on every platform).

use pmsm::Real;

/// A seeded Gaussian source.
#[derive(Clone, Copy, Debug)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    /// New source from a seed.
    pub fn new(seed: u64) -> Self {
        Self { state: seed, spare: None }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / 9_007_199_254_740_992.0)
    }

    /// A standard normal sample (Box–Muller, both values used).
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = Real::sqrt(-2.0 * libm::log(u1));
        let (s, c) = Real::sin_cos(core::f64::consts::TAU * u2);
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_and_reproducibility() {
        let mut g = Gaussian::new(7);
        let n = 200_000;
        let (mut m, mut v) = (0.0, 0.0);
        let xs: Vec<f64> = (0..n).map(|_| g.sample()).collect();
        xs.iter().for_each(|x| m += x / n as f64);
        xs.iter().for_each(|x| v += (x - m) * (x - m) / n as f64);
        assert!(m.abs() < 0.01 && (v - 1.0).abs() < 0.01, "{m} {v}");
        let mut h = Gaussian::new(7);
        assert_eq!(h.sample().to_bits(), xs[0].to_bits());
    }
}
