//! The scalar abstraction [`Real`] of the controller and plant crates: `f64` in the simulator,
//! `f32` on a Cortex-M4F (CONVENTIONS 3: the scalar type is never a Cargo feature).
//!
//! All math goes through pure software so that a run gives the same bits on any machine and on
//! the microcontroller (spec motor-control, "Decisions": bit-exact everywhere). The `f64` impl
//! calls [`crate::gateway`], the one f64 gateway (libm, or `fastlibm` where it returns libm's bits
//! exactly, only faster). In **f32**, sin/cos use [`trig32`]: libm's `sinf`/`cosf` work in double
//! precision internally, which would put soft-float double routines into the Cortex-M4F controller
//! step, so [`trig32`] is a single-precision kernel made of f32 IEEE operations only (the same
//! bits on every machine too; ≤ 2.4·10⁻⁷ absolute error over a turn). `clippy.toml` forbids the
//! inherent `f64`/`f32` methods everywhere else.
//!
//! [`Real`] is a small trait of our own rather than `nalgebra::RealField` because method syntax on
//! a `RealField` value resolves to the inherent std methods when `std` is on, which would silently
//! leave libm (measured in STACK.md); here there is no inherent method to collide with.

pub mod trig32;

use crate::gateway;
use crate::gateway::Kernels;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// π in f64.
pub const PI: f64 = core::f64::consts::PI;
/// 2π in f64.
pub const TAU: f64 = core::f64::consts::TAU;

/// Scalar type of the controllers and plant: `f32` or `f64`, all math through libm (module doc).
pub trait Real:
    Copy
    + PartialOrd
    + core::fmt::Debug
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 1/2.
    const HALF: Self;
    /// π.
    const PI: Self;
    /// 2π.
    const TAU: Self;
    /// Converts an f64 constant (parameters, gains) to this scalar (rounding to nearest).
    fn from_f64(x: f64) -> Self;
    /// Widens to f64 (exact for both types).
    fn to_f64(self) -> f64;
    /// sin x.
    fn sin(self) -> Self;
    /// cos x.
    fn cos(self) -> Self;
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    /// √x.
    fn sqrt(self) -> Self;
    /// atan2(self, x): the angle of the vector (x, self) in (−π, π].
    fn atan2(self, x: Self) -> Self;
    /// eˣ.
    fn exp(self) -> Self;
    /// eˣ lane by lane: every lane has exactly the bits of [`Real::exp`] of that lane, but the
    /// lanes are evaluated together (vectorised for f64 and f32 by `fastlibm`).
    #[inline]
    fn exp_lanes<const N: usize>(x: [Self; N]) -> [Self; N] {
        x.map(Self::exp)
    }
    /// [`Real::exp_lanes`] with the chosen f64 kernels ([`Kernels`]); f32 ignores the choice.
    #[inline]
    fn exp_lanes_with<const N: usize>(x: [Self; N], kernels: Kernels) -> [Self; N] {
        let _ = kernels;
        Self::exp_lanes(x)
    }
    /// ⌊x⌋.
    fn floor(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// True if the value is neither NaN nor infinite.
    fn is_finite(self) -> bool;
    /// The larger of two values (NaN-propagation is not relied upon).
    #[inline]
    fn max(self, other: Self) -> Self {
        if self > other { self } else { other }
    }
    /// The smaller of two values.
    #[inline]
    fn min(self, other: Self) -> Self {
        if self < other { self } else { other }
    }
    /// Clamps into [lo, hi].
    #[inline]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        if self < lo {
            lo
        } else if self > hi {
            hi
        } else {
            self
        }
    }
    /// sign(x) with sign(0) = 0.
    #[inline]
    fn signum0(self) -> Self {
        if self > Self::ZERO {
            Self::ONE
        } else if self < Self::ZERO {
            -Self::ONE
        } else {
            Self::ZERO
        }
    }
    /// √(x² + y²), evaluated as a plain square root (bit-reproducible, no hypot scaling needed for
    /// the magnitudes in this project).
    #[inline]
    fn hypot2(self, y: Self) -> Self {
        (self * self + y * y).sqrt()
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const PI: Self = core::f64::consts::PI;
    const TAU: Self = core::f64::consts::TAU;
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn sin(self) -> Self {
        gateway::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        gateway::cos(self)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        gateway::sin_cos(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        gateway::sqrt(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        gateway::atan2(self, x)
    }
    #[inline]
    fn exp(self) -> Self {
        gateway::exp(self)
    }
    #[inline]
    fn exp_lanes<const N: usize>(x: [Self; N]) -> [Self; N] {
        gateway::exp_lanes(x)
    }
    #[inline]
    fn exp_lanes_with<const N: usize>(x: [Self; N], kernels: Kernels) -> [Self; N] {
        gateway::exp_lanes_with(x, kernels)
    }

    #[inline]
    fn floor(self) -> Self {
        gateway::floor(self)
    }
    #[inline]
    fn abs(self) -> Self {
        gateway::abs(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const PI: Self = core::f32::consts::PI;
    const TAU: Self = core::f32::consts::TAU;
    #[inline]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn sin(self) -> Self {
        trig32::sin_cos(self).0
    }
    #[inline]
    fn cos(self) -> Self {
        trig32::sin_cos(self).1
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        trig32::sin_cos(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        libm::atan2f(self, x)
    }
    #[inline]
    fn exp(self) -> Self {
        libm::expf(self)
    }
    #[inline]
    fn exp_lanes<const N: usize>(x: [Self; N]) -> [Self; N] {
        fastlibm::exp::expf_lanes(x)
    }
    #[inline]
    fn floor(self) -> Self {
        libm::floorf(self)
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

/// Wraps an angle into [0, 2π) (spec motor-control §0, `rem_euclid`).
#[inline]
pub fn wrap_2pi<T: Real>(x: T) -> T {
    let r = x - T::TAU * (x / T::TAU).floor();
    // Round-off can give exactly 2π for tiny negative x.
    if r >= T::TAU { r - T::TAU } else { r }
}

/// Wraps an angle difference into (−π, π] (spec motor-control §0).
#[inline]
pub fn wrap_pi<T: Real>(x: T) -> T {
    let r = wrap_2pi(x);
    if r > T::PI { r - T::TAU } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_ranges() {
        for k in -50..50 {
            let x = k as f64 * 0.37;
            let w = wrap_2pi(x);
            assert!((0.0..TAU).contains(&w), "{x} -> {w}");
            let d = wrap_pi(x);
            assert!(d > -PI && d <= PI, "{x} -> {d}");
            assert!((libm::sin(d) - libm::sin(x)).abs() < 1e-12);
        }
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert!(wrap_2pi(-1e-18_f64) < TAU);
    }

    #[test]
    fn f32_and_f64_agree_to_single_precision() {
        for k in 0..100 {
            let x = -5.0 + k as f64 * 0.1;
            assert!((Real::sin(x as f32) as f64 - Real::sin(x)).abs() < 1e-6);
            assert!((Real::atan2(x as f32, 0.3f32) as f64 - Real::atan2(x, 0.3)).abs() < 1e-6);
        }
    }
}
