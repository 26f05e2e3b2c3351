//! The one place where transcendental functions are evaluated in f64.
//!
//! Every `sin`, `cos`, `atan`, `tanh`, `sqrt`, `exp`, `pow` of the project goes through the
//! pure-Rust `libm` crate, so a run gives the same bits on any machine and on the microcontroller
//! (spec motor-control "Decisions" and spec vehicle Decision 5: bit-exact everywhere). The f64
//! implementation of [`crate::Real`] calls these functions too; `clippy.toml` forbids the inherent
//! `f64` methods everywhere else. Angles are in rad.
//!
//! [`sin`], [`sin_cos`], [`sin4`] and [`atan4`] use `fastlibm`, which performs libm's own
//! operations in line (and, for the four-wheel versions, lane-wise) and so returns libm's bits
//! exactly, only faster; [`exp_lanes`] likewise for any number of lanes.

use crate::Real;

/// Which f64 kernels evaluate eˣ and atan (spec motor-control Decision "Deterministic
/// everywhere", v1.2): libm's bits, or the project's own kernels of [`own`] (≤ 1 ulp of the
/// correctly rounded value, other bits, faster). sin/cos stay on `fastlibm`'s inlined libm in both
/// schemes: the own sin/cos kernel measured slower (`docs/PERFORMANCE.md`). The `reference` integration scheme uses
/// [`Kernels::Libm`]; the `fast` scheme [`Kernels::Own`]. f32 arithmetic ignores the choice
/// (the controller's f32 bits stay pinned).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernels {
    /// libm's bits (via `fastlibm`): the default.
    #[default]
    Libm,
    /// [`own`]: within 1 ulp of the correctly rounded value.
    Own,
}

/// The project's own f64 kernels (`fastlibm::own`): plain IEEE arithmetic in a fixed order, the
/// same bits on every machine, within 1 ulp of the correctly rounded value on the tested ranges
/// (≥ 10⁷ inputs each against a double-double reference), **not** libm's bits. Used through
/// [`Kernels::Own`] by the `fast` scheme only.
pub mod own {
    /// eˣ (own kernel; libm for |x| ≥ 708 and NaN).
    #[inline]
    pub fn exp(x: f64) -> f64 {
        fastlibm::own::exp(x)
    }
    /// eˣ of every lane (own kernel).
    #[inline]
    pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
        fastlibm::own::exp_lanes(x)
    }
    /// atan x in (−π/2, π/2) rad (own kernel, every input).
    #[inline]
    pub fn atan(x: f64) -> f64 {
        fastlibm::own::atan(x)
    }
    /// atan of four values at once (own kernel, lane i = [`atan`]`(x[i])`).
    #[inline]
    pub fn atan4(x: [f64; 4]) -> [f64; 4] {
        fastlibm::own::atan_lanes(x)
    }
}

/// [`exp_lanes`] or [`own::exp_lanes`].
#[inline]
pub fn exp_lanes_with<const N: usize>(x: [f64; N], k: Kernels) -> [f64; N] {
    match k {
        Kernels::Libm => exp_lanes(x),
        Kernels::Own => own::exp_lanes(x),
    }
}

/// [`atan4`] or [`own::atan4`].
#[inline]
pub fn atan4_with(x: [f64; 4], k: Kernels) -> [f64; 4] {
    match k {
        Kernels::Libm => atan4(x),
        Kernels::Own => own::atan4(x),
    }
}

/// sin x (x in rad) (= `libm::sin` bit for bit, via `fastlibm`; spec vehicle Decision 5).
#[inline]
pub fn sin(x: f64) -> f64 {
    fastlibm::trig::sin(x)
}

/// sin of four values at once, lane i = [`sin`]`(x[i])` bit for bit (`fastlibm` lanes).
#[inline]
pub fn sin4(x: [f64; 4]) -> [f64; 4] {
    fastlibm::trig::sin_lanes(x)
}

/// cos x (x in rad) (libm; spec vehicle Decision 5).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x) (x in rad) (= `libm::sincos` bit for bit, via `fastlibm`; spec vehicle
/// Decision 5).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    fastlibm::trig::sin_cos(x)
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

/// atan of four values at once, lane i = [`atan`]`(x[i])` bit for bit (`fastlibm` lanes).
#[inline]
pub fn atan4(x: [f64; 4]) -> [f64; 4] {
    fastlibm::atan::atan_lanes(x)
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

/// tanh of four values at once, lane i = [`tanh`]`(x[i])` bit for bit.
///
/// libm's tanh returns sgn x·(1 − 0/|x|) = ±1 exactly for |x| > 20 (high word of |x| above
/// `0x40340000`), without calling expm1; when all four lanes are there (the rolling-resistance
/// smoothing tanh(R_wΩ/v_s) of a moving wheel, v_s = 0.05 m/s) this gives ±1 directly, otherwise
/// it calls libm for each lane.
#[inline]
pub fn tanh4(x: [f64; 4]) -> [f64; 4] {
    // |x| ≥ the first double with high word 0x40340001; false for NaN.
    const SATURATED: f64 = f64::from_bits(0x4034_0001_0000_0000);
    if x.iter().all(|&v| abs(v) >= SATURATED) {
        x.map(|v| if v < 0.0 { -1.0 } else { 1.0 })
    } else {
        x.map(libm::tanh)
    }
}

/// √x (libm, IEEE-exact; spec vehicle Decision 5).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

/// eˣ (libm; spec vehicle Decision 5).
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// eˣ of every lane, lane i = [`exp`]`(x[i])` bit for bit (`fastlibm` lanes).
#[inline]
pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    fastlibm::exp::exp_lanes(x)
}

/// xʸ (libm `pow`; used by the Nguyen–Widrow initialisation of spec motor-control §7.1).
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// ⌊x⌋. Floor is exact in IEEE-754 arithmetic, so every correct implementation gives libm's
/// bits; this one is inlined (libm's is a call of about 16 instructions, several per control
/// period in the angle wrappings and sector searches): truncation to an integer, one step down
/// for negative non-integers, and the sign of x kept, for −0. Tested bit for bit against libm.
#[inline]
pub fn floor(x: f64) -> f64 {
    // Every double of magnitude ≥ 2⁵² is an integer already; NaN and ±∞ are returned as well.
    if x.abs() >= 4_503_599_627_370_496.0 || x.is_nan() {
        return x;
    }
    let t = (x as i64) as f64;
    let f = if t > x { t - 1.0 } else { t };
    f.copysign(x)
}

/// |x| (libm; spec vehicle Decision 5).
#[inline]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}

/// The larger of two values, a plain comparison (the documented max() of spec vehicle §2.3, §7;
/// [`Real::max`]).
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    Real::max(a, b)
}

/// sign(x) with sign(0) = 0 (Burckhardt sgn κ, spec vehicle §3.1; [`Real::signum0`]).
#[inline]
pub fn signum0(x: f64) -> f64 {
    Real::signum0(x)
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
        assert_eq!(pow(8.0, 1.0 / 3.0), 2.0);
        assert_eq!(floor(-0.5), -1.0);
    }

    /// The inlined floor gives libm's bits: edge cases and 2·10⁶ pseudo-random doubles, half of
    /// them arbitrary bit patterns, half in ±2⁶⁰ on a log scale (where the fractions are).
    #[test]
    fn floor_is_libm_floor_bit_for_bit() {
        let two52 = 4_503_599_627_370_496.0_f64;
        let edges = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            0.999_999_999_999_999_9,
            -0.999_999_999_999_999_9,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            two52,
            -two52,
            two52 - 0.5,
            -(two52 - 0.5),
            two52 + 1.0,
            -(two52 + 1.0),
            9.3e18,
            -9.3e18,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let same = |x: f64| assert_eq!(floor(x).to_bits(), libm::floor(x).to_bits(), "floor({x:e})");
        edges.into_iter().for_each(same);
        let mut z = 0x9E37_79B9_7F4A_7C15_u64;
        for i in 0..2_000_000u64 {
            z = z.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let r = z ^ (z >> 29);
            same(if i % 2 == 0 {
                f64::from_bits(r)
            } else {
                let m = (r >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0);
                let e = ((r & 0x7f) as f64 - 64.0) * (60.0 / 64.0);
                let sign = if r & 0x80 == 0 { 1.0 } else { -1.0 };
                sign * m * libm::exp2(e)
            });
        }
    }

    /// The fastlibm-backed functions give libm's bits (fastlibm's own tests cover millions of
    /// inputs; this checks the wiring).
    #[test]
    fn fast_paths_are_libm_bits() {
        let xs = [0.0, -0.0, 1e-9, 0.3, -0.44, 0.9, -1.7, 2.9, -6.0, 123.4, -4567.8, 3e7, f64::NAN];
        for &x in &xs {
            assert_eq!(sin(x).to_bits(), libm::sin(x).to_bits());
            let (s, c) = sin_cos(x);
            let (ls, lc) = libm::sincos(x);
            assert_eq!((s.to_bits(), c.to_bits()), (ls.to_bits(), lc.to_bits()));
        }
        let near20 = f64::from_bits(0x4034_0001_0000_0000);
        let tanh_in = [
            [21.0, -400.0, 1e300, f64::INFINITY],
            [near20, -near20, 21.0, -1e10],
            [near20, -near20, f64::from_bits(near20.to_bits() - 1), 30.0],
            [-f64::INFINITY, 25.0, f64::NAN, -22.0],
            [0.3, -0.7, 5.0, 20.0],
        ];
        for a in tanh_in {
            let t = tanh4(a);
            for i in 0..4 {
                assert_eq!(t[i].to_bits(), libm::tanh(a[i]).to_bits(), "{}", a[i]);
            }
        }
        for w in xs.windows(4) {
            let a = [w[0], w[1], w[2], w[3]];
            let (at, sn) = (atan4(a), sin4(a));
            for i in 0..4 {
                assert_eq!(at[i].to_bits(), libm::atan(a[i]).to_bits());
                assert_eq!(sn[i].to_bits(), libm::sin(a[i]).to_bits());
            }
        }
    }
}
