//! atan over a fixed-size array of lanes, bit-identical to `libm::atan`.
//!
//! # Which libm code is matched
//!
//! libm 0.2.16 has no architecture-specific `atan` (its `select_implementation!` overrides cover
//! only sqrt, fma, floor/ceil/trunc/rint, fabs and the x87 exp family), so on x86_64 and on
//! thumbv7em-none-eabihf `libm::atan` runs the generic FreeBSD-derived routine. This module redoes
//! that routine's arithmetic lane by lane.
//!
//! # The algorithm
//!
//! With t = |x|, the interval of t (decided on the high 32 bits of t, i.e. on exact binary
//! thresholds) picks a reduction t → u and a base angle θ = θ_hi + θ_lo:
//!
//! | t in            | u                      | θ          |
//! |-----------------|------------------------|------------|
//! | [2⁻²⁷, 7/16)    | t                      | 0          |
//! | [7/16, 11/16)   | (2t − 1)/(2 + t)       | atan(1/2)  |
//! | [11/16, 19/16)  | (t − 1)/(t + 1)        | atan(1)    |
//! | [19/16, 39/16)  | (t − 3/2)/(1 + 3/2·t)  | atan(3/2)  |
//! | [39/16, 2⁶⁶)    | −1/t                   | π/2        |
//!
//! then, with z = u², w = z² and the eleven coefficients a₀…a₁₀ of the odd polynomial,
//! s₁ = z(a₀ + w(a₂ + w(a₄ + w(a₆ + w(a₈ + w·a₁₀))))), s₂ = w(a₁ + w(a₃ + w(a₅ + w(a₇ + w·a₉)))),
//! atan t = θ_hi − ((u(s₁ + s₂) − θ_lo) − u), and atan x carries the sign of x.
//!
//! All five reductions are written as one lane-wise formula u = (a·t − b)/(b·t + a) with per-lane
//! coefficients (a, b); each choice performs exactly the IEEE operations of libm's branch for
//! that interval (for t > 0):
//!
//! * (1, 0): 1·t − 0 = t and 0·t + 1 = 1, so u = t/1 = t;
//! * (2, 1): 2t − 1 and 1·t + 2 = 2 + t;
//! * (1, 1): t − 1 and t + 1;
//! * (1, 3/2): t − 3/2 and 3/2·t + 1 = 1 + 3/2·t;
//! * (0, 1): 0·t − 1 = −1 and 1·t + 0 = t, so u = −1/t.
//!
//! libm evaluates the first interval as x − x(s₁ + s₂) on the signed x; the common formula with
//! θ_hi = θ_lo = 0 gives 0 − ((t(s₁+s₂) − 0) − t), which is the same number: y − 0 = y, and
//! 0 − (p − t) = t − p exactly (IEEE rounding is symmetric, and t − p > 0 here). Negating a
//! positive result for x < 0 equals libm's evaluation on the signed x for the same reason
//! (z, w, s₁, s₂ depend on u² only, and products and differences just change sign).
//!
//! There are no branches inside the lane loop, so LLVM vectorises it with plain SSE2. When every
//! lane is in the first interval (the usual case for the small slips and slip angles of the tyre
//! model), only the polynomial is evaluated, in line, with libm's own expression x − x(s₁ + s₂);
//! other batches run the general lane loop out of line.
//!
//! # What is not computed here
//!
//! * |x| < 2⁻²⁷ (including ±0 and subnormals): libm returns x itself; so does this module
//!   (a select, no libm call).
//! * |x| ≥ 2⁶⁶, ±∞ and NaN: such a lane is computed on a stand-in value in the vector loop and then
//!   overwritten with `libm::atan` of the input.

/// atan(1/2), atan(1), atan(3/2), atan(∞) = π/2, high parts.
pub(crate) const THETA_HI: [f64; 4] = [
    f64::from_bits(0x3fdd_ac67_0561_bb4f),
    f64::from_bits(0x3fe9_21fb_5444_2d18),
    f64::from_bits(0x3fef_730b_d281_f69b),
    f64::from_bits(0x3ff9_21fb_5444_2d18),
];
/// The low parts (θ − θ_hi) of the same four angles.
pub(crate) const THETA_LO: [f64; 4] = [
    f64::from_bits(0x3c7a_2b7f_222f_65e2),
    f64::from_bits(0x3c81_a626_3314_5c07),
    f64::from_bits(0x3c70_0788_7af0_cbbd),
    f64::from_bits(0x3c91_a626_3314_5c07),
];
/// Coefficients a₀…a₁₀ of the polynomial, atan u ≈ u − u·Σ aᵢ z^(i+1), z = u².
pub(crate) const A: [f64; 11] = [
    f64::from_bits(0x3fd5_5555_5555_550d),
    f64::from_bits(0xbfc9_9999_9998_ebc4),
    f64::from_bits(0x3fc2_4924_9200_83ff),
    f64::from_bits(0xbfbc_71c6_fe23_1671),
    f64::from_bits(0x3fb7_45cd_c54c_206e),
    f64::from_bits(0xbfb3_b0f2_af74_9a6d),
    f64::from_bits(0x3fb1_0d66_a0d0_3d51),
    f64::from_bits(0xbfad_de2d_52de_fd9a),
    f64::from_bits(0x3fa9_7b4b_2476_0deb),
    f64::from_bits(0xbfa2_b444_2c6a_6c2f),
    f64::from_bits(0x3f90_ad3a_e322_da11),
];

/// The f64 whose high 32 bits are `hi` and low 32 bits zero: for t ≥ 0 (not NaN), "high word of t
/// < hi" is exactly "t < hw(hi)".
const fn hw(hi: u32) -> f64 {
    f64::from_bits((hi as u64) << 32)
}
/// Below this t (2⁻²⁷) atan x = x.
const TINY: f64 = hw(0x3e40_0000);
/// 7/16: from here on u = (2t − 1)/(2 + t).
const T_HALF: f64 = hw(0x3fdc_0000);
/// 11/16: from here on u = (t − 1)/(t + 1).
const T_ONE: f64 = hw(0x3fe6_0000);
/// 19/16: from here on u = (t − 3/2)/(1 + 3/2·t).
const T_THREE_HALVES: f64 = hw(0x3ff3_0000);
/// 39/16: from here on u = −1/t.
const T_INF: f64 = hw(0x4003_8000);
/// 2⁶⁶: from here on (and for NaN) the lane goes to libm.
const FAST_BOUND: f64 = hw(0x4410_0000);

const SIGN: u64 = 1 << 63;

/// All ones if `c`, else zero.
#[inline(always)]
fn mask(c: bool) -> u64 {
    0u64.wrapping_sub(c as u64)
}

/// `v` where `m` is all ones, +0 where `m` is zero.
#[inline(always)]
fn and(m: u64, v: f64) -> f64 {
    f64::from_bits(m & v.to_bits())
}

/// True when this module computes atan x itself (|x| < 2⁶⁶, not NaN).
#[inline(always)]
fn in_fast_range(x: f64) -> bool {
    f64::from_bits(x.to_bits() & !SIGN) < FAST_BOUND
}

/// One lane of the branch-free evaluation; = `libm::atan(x)` when [`in_fast_range`].
///
/// The interval selection is done with bit masks (no branches, no selects between tuples), so
/// that LLVM's SLP vectoriser packs the lanes into SSE2 registers.
#[inline(always)]
fn atan_lane(x: f64) -> f64 {
    let bits = x.to_bits();
    let t = f64::from_bits(bits & !SIGN);
    // m_k: t is at or above the k-th threshold (nested: m₃ ⇒ m₂ ⇒ m₁ ⇒ m₀).
    let m0 = mask(t >= T_HALF);
    let m1 = mask(t >= T_ONE);
    let m2 = mask(t >= T_THREE_HALVES);
    let m3 = mask(t >= T_INF);
    // u = (a·t − b)/(b·t + a); a and b are sums of the indicators (small integers and halves, so
    // exact): a = 1, 2, 1, 1, 0 and b = 0, 1, 1, 3/2, 1 over the five intervals.
    let a = 1.0 + and(m0, 1.0) - and(m1, 1.0) - and(m3, 1.0);
    let b = and(m0, 1.0) + and(m2, 0.5) - and(m3, 0.5);
    // θ by one-hot masks of the four reduced intervals (0 in the first).
    let (e0, e1, e2) = (m0 & !m1, m1 & !m2, m2 & !m3);
    let hi = f64::from_bits(
        (e0 & THETA_HI[0].to_bits())
            | (e1 & THETA_HI[1].to_bits())
            | (e2 & THETA_HI[2].to_bits())
            | (m3 & THETA_HI[3].to_bits()),
    );
    let lo = f64::from_bits(
        (e0 & THETA_LO[0].to_bits())
            | (e1 & THETA_LO[1].to_bits())
            | (e2 & THETA_LO[2].to_bits())
            | (m3 & THETA_LO[3].to_bits()),
    );
    let u = (a * t - b) / (b * t + a);
    let z = u * u;
    let w = z * z;
    let s1 = z * (A[0] + w * (A[2] + w * (A[4] + w * (A[6] + w * (A[8] + w * A[10])))));
    let s2 = w * (A[1] + w * (A[3] + w * (A[5] + w * (A[7] + w * A[9]))));
    let r = (hi - ((u * (s1 + s2) - lo) - u)).to_bits() | (bits & SIGN);
    // Below 2⁻²⁷ the result is x itself.
    let tiny = mask(t < TINY);
    f64::from_bits((tiny & bits) | (!tiny & r))
}

/// atan x for 2⁻²⁷ ≤ |x| < 7/16 with libm's own expression x − x(s₁ + s₂) (no reduction).
#[inline(always)]
fn atan_poly(x: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let s1 = z * (A[0] + w * (A[2] + w * (A[4] + w * (A[6] + w * (A[8] + w * A[10])))));
    let s2 = w * (A[1] + w * (A[3] + w * (A[5] + w * (A[7] + w * A[9]))));
    x - x * (s1 + s2)
}

/// atan x [rad] of every lane, bit-identical to `libm::atan(x[i])` for every input.
///
/// Lanes with |x| < 2⁶⁶ use the branch-free formula of the [module documentation](self):
/// atan x = sgn x·(θ_hi − ((u(s₁ + s₂) − θ_lo) − u)), u = (a|x| − b)/(b|x| + a); larger lanes, ±∞
/// and NaN are passed to `libm::atan`.
///
/// When every lane has 2⁻²⁷ ≤ |x| < 7/16 (the usual case for small slips and slip angles) only
/// the polynomial x − x(s₁ + s₂) is evaluated, in line (no division, no interval masks); any other
/// batch goes to an out-of-line function.
#[inline(always)]
pub fn atan_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    let mut poly_only = true;
    for &xi in &x {
        let t = f64::from_bits(xi.to_bits() & !SIGN);
        poly_only &= (TINY..T_HALF).contains(&t);
    }
    if poly_only {
        let mut out = [0.0; N];
        for (o, &xi) in out.iter_mut().zip(&x) {
            *o = atan_poly(xi);
        }
        return out;
    }
    atan_lanes_general(x)
}

/// [`atan_lanes`] for batches with a lane outside 2⁻²⁷ ≤ |x| < 7/16.
#[inline(never)]
fn atan_lanes_general<const N: usize>(x: [f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    let mut all_small = true;
    for &xi in &x {
        all_small &= f64::from_bits(xi.to_bits() & !SIGN) < T_HALF;
    }
    if all_small {
        // Only the polynomial, and x itself below 2⁻²⁷.
        for (o, &xi) in out.iter_mut().zip(&x) {
            let tiny = mask(f64::from_bits(xi.to_bits() & !SIGN) < TINY);
            *o = f64::from_bits((tiny & xi.to_bits()) | (!tiny & atan_poly(xi).to_bits()));
        }
        return out;
    }
    let mut all_fast = true;
    for (o, &xi) in out.iter_mut().zip(&x) {
        let fast = in_fast_range(xi);
        all_fast &= fast;
        *o = atan_lane(f64::from_bits(xi.to_bits() & mask(fast)));
    }
    if !all_fast {
        fallback(&x, &mut out);
    }
    out
}

/// Overwrites the lanes outside the fast range with libm's result.
#[cold]
#[inline(never)]
fn fallback(x: &[f64], out: &mut [f64]) {
    for (o, &xi) in out.iter_mut().zip(x) {
        if !in_fast_range(xi) {
            *o = libm::atan(xi);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec::Vec;

    use crate::testing::Rng;

    fn check_one(x: f64, got: f64) {
        let want = libm::atan(x);
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "atan({x:e} = {:#018x}): got {got:e}, libm {want:e}",
            x.to_bits()
        );
    }

    /// Checks `atan_lanes` over `xs` in chunks of 4 lanes (the wheels) and, if `all_widths`, also
    /// of 1, 2, 3, 8 lanes, so that fast and fallback lanes get mixed.
    fn check(xs: &[f64], all_widths: bool) {
        fn chunks<const N: usize>(xs: &[f64]) {
            for ch in xs.chunks_exact(N) {
                let mut a = [0.0; N];
                a.copy_from_slice(ch);
                for (g, x) in atan_lanes(a).iter().zip(&a) {
                    check_one(*x, *g);
                }
            }
        }
        crate::testing::wheel_widths!(chunks, xs, all_widths);
    }

    /// ±0, subnormals, the extremes, ±∞, NaNs, and every threshold of the algorithm ± 16 ulp.
    fn edge_cases() -> Vec<f64> {
        let mut v = Vec::new();
        let special = crate::testing::SPECIAL_F64.into_iter().chain([1.0, 0.5, 1.5, 2.0, 1e300, 1e20]);
        for s in special {
            v.push(s);
            v.push(-s);
        }
        for th in [TINY, T_HALF, T_ONE, T_THREE_HALVES, T_INF, FAST_BOUND, hw(0x0010_0000)] {
            for k in -16i64..=16 {
                let x = f64::from_bits((th.to_bits() as i64 + k) as u64);
                v.push(x);
                v.push(-x);
            }
        }
        v
    }

    #[test]
    fn edge_cases_bit_exact() {
        let v = edge_cases();
        check(&v, true);
        // Also each edge value in every lane position among ordinary values.
        for &x in &v {
            for pos in 0..4 {
                let mut a = [0.3, -0.7, 1.1, -3.0];
                a[pos] = x;
                for (g, x) in atan_lanes(a).iter().zip(&a) {
                    check_one(*x, *g);
                }
            }
        }
    }

    /// `n` inputs: a third uniform in ±[0, 4) (all five reductions), a third log-uniform in
    /// magnitude over 2⁻³⁰…2⁷⁰ (every reduction, tiny and huge), a third arbitrary bit patterns
    /// (all exponents, subnormals, ∞, NaN); random signs.
    fn random(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = Rng(seed);
        (0..n)
            .map(|i| {
                let sign = if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
                match i % 3 {
                    0 => sign * 4.0 * rng.unit(),
                    1 => sign * libm::exp2(-30.0 + 100.0 * rng.unit()),
                    _ => f64::from_bits(rng.next()),
                }
            })
            .collect()
    }

    /// `n` inputs with |x| < 7/16 or just above (every batch of 4 usually takes the polynomial-only
    /// path): uniform, log-uniform down to 2⁻³⁵ (through the 2⁻²⁷ threshold), and the doubles next
    /// to 2⁻²⁷ and 7/16; random signs.
    fn random_small(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = Rng(seed);
        (0..n)
            .map(|i| {
                let sign = if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
                let x = match i % 4 {
                    0 | 1 => 0.4375 * rng.unit(),
                    2 => libm::exp2(-35.0 + 33.8 * rng.unit()),
                    _ => {
                        let th = if rng.next() & 1 == 0 { TINY } else { T_HALF };
                        f64::from_bits((th.to_bits() as i64 + (rng.next() % 64) as i64 - 48) as u64)
                    }
                };
                sign * x
            })
            .collect()
    }

    #[test]
    fn random_1m_all_widths() {
        check(&random(0x5eed_a7a1, 1_000_000), true);
        check(&random_small(0x5eed_a7a2, 1_000_000), true);
    }

    #[test]
    fn random_10m_wheel_width() {
        check(&random(0x0a7a_2222, 6_000_000), false);
        check(&random_small(0x0a7a_3333, 4_000_000), false);
    }

    /// Larger run (`cargo test --release -p fastlibm -- --ignored`).
    #[test]
    #[ignore]
    fn random_100m() {
        for s in 0..10 {
            check(&random(0x1234_5678 + s, 8_000_000), s == 0);
            check(&random_small(0x4321_5678 + s, 2_000_000), s == 0);
        }
    }
}
