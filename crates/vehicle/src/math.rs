//! The one place where this crate evaluates transcendental functions.
//!
//! Every `sin`, `cos`, `atan`, `tanh`, `sqrt`, `exp` of the vehicle model goes through the pure-Rust
//! `libm` crate, so a run gives the same bits on any machine (spec vehicle, Decision 5).
//! `clippy.toml` forbids the inherent `f64` methods everywhere else. All functions take and return
//! plain `f64` (the vehicle model is a simulator-side crate, f64 only).

/// sin x (x in rad) (libm; spec vehicle Decision 5).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x (x in rad) (libm; spec vehicle Decision 5).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x) (x in rad) (libm; spec vehicle Decision 5).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// tan x (x in rad) (libm; spec vehicle Decision 5).
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// atan x, in (−π/2, π/2) rad (libm; spec vehicle Decision 5).
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// atan2(y, x): the angle of the vector (x, y), in (−π, π] rad (libm; spec vehicle Decision 5).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// tanh x (libm; spec vehicle Decision 5).
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// √x (libm; spec vehicle Decision 5).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// eˣ (libm; spec vehicle Decision 5).
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// |x| (libm; spec vehicle Decision 5).
#[inline]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}

/// The larger of two values, a plain comparison (the documented max() of spec vehicle §2.3, §7).
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// sign(x) with sign(0) = 0 (Burckhardt sgn κ, spec vehicle §3.1).
#[inline]
pub fn signum0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gateway_matches_identities() {
        for k in -20..20 {
            let x = k as f64 * 0.173;
            let (s, c) = sin_cos(x);
            assert_eq!(s, sin(x));
            assert_eq!(c, cos(x));
            assert!((s * s + c * c - 1.0).abs() < 1e-15);
            assert!((atan(tan(x * 0.25)) - x * 0.25).abs() < 1e-14);
            assert!((tanh(x) - (exp(2.0 * x) - 1.0) / (exp(2.0 * x) + 1.0)).abs() < 1e-14);
        }
        assert_eq!(signum0(0.0), 0.0);
        assert_eq!(max(1.0, -2.0), 1.0);
        assert_eq!(sqrt(4.0), 2.0);
        assert_eq!(atan2(1.0, 0.0), core::f64::consts::FRAC_PI_2);
    }
}
