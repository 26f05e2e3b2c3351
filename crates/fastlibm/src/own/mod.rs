//! The project's own f64 kernels for eˣ, (sin x, cos x) and atan x: **not libm's bits**, but
//! within 1 ulp of the correctly rounded value (spec motor-control Decision "Deterministic
//! everywhere", v1.2). [`exp`]/[`exp_lanes`] (no division) and [`atan_lanes`] are faster than
//! their libm-bit counterparts and are used by the `fast` integration scheme only; the `reference`
//! scheme keeps libm's bits (the rest of this crate). [`sin_cos`] is tested to the same standard but
//! measured slower than `fastlibm::trig::sin_cos` (its branch-free three-stage reduction is a
//! longer dependency chain than libm's small-multiple path for the wrapped angles the simulator
//! passes), so no scheme uses it; nor the scalar [`atan`], slower than libm's branchy one on
//! the arguments used (the 4-lane [`atan_lanes`] is the faster form). `docs/PERFORMANCE.md` has the
//! figures.
//!
//! Every kernel is plain IEEE-754 binary64 arithmetic in a fixed order — no fused multiply-add
//! (Rust never contracts), no fast-math, no run-time CPU dispatch — and branch-free inside its
//! covered range, so it gives the same bits on every machine and LLVM vectorises the lane
//! versions with baseline SSE2. Inputs outside the covered range (rare or impossible in the
//! simulator) are handed to libm, which is also within 1 ulp.
//!
//! The ulp tests (`own/tests.rs`) compare against a double-double evaluation (`dd.rs`, ~106 bits)
//! on ≥ 10⁷ inputs per kernel over the ranges the simulator uses plus the edge cases, and require
//! every result to be the correctly rounded value or one of its two neighbours; the measured
//! maximum errors are listed with each function and in `docs/PERFORMANCE.md`.

#[cfg(test)]
mod tests;

// ---------------------------------------------------------------------------------------------
// Shared bit helpers.

const SIGN: u64 = 1 << 63;

/// All ones if `c`, else zero.
#[inline(always)]
fn mask(c: bool) -> u64 {
    0u64.wrapping_sub(c as u64)
}

/// `if c { a } else { b }` with bit masks (both sides computed, vectorisable).
#[inline(always)]
fn select(c: bool, a: f64, b: f64) -> f64 {
    let m = mask(c);
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

#[inline(always)]
fn abs(x: f64) -> f64 {
    f64::from_bits(x.to_bits() & !SIGN)
}

/// 1.5·2⁵²: (v + M) − M rounds |v| < 2⁵¹ to the nearest integer (ties to even).
const ROUND_MAGIC: f64 = f64::from_bits(0x4338_0000_0000_0000);

// ---------------------------------------------------------------------------------------------
// eˣ

/// ln 2, high part (32 significant bits: k·LN2_HI is exact for |k| < 2²¹).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
/// ln 2 − [`LN2_HI`].
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1/ln 2.
const INV_LN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
/// 2⁵² + 1023: adding it to an integer k puts k + 1023 in the low bits.
const EXP_MAGIC: f64 = f64::from_bits(0x4330_0000_0000_03ff);
/// Taylor coefficients 1/n! for n = 2, …, 13 (n! is exact in f64, the quotient correctly rounded
/// at compile time).
const EXP_C: [f64; 12] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
];
/// |x| below this is computed by the kernel (then |k| ≤ 1021 and the result is a normal number);
/// from it on, and for NaN, libm.
pub const EXP_RANGE: f64 = 708.0;

/// One lane of eˣ, for |x| < [`EXP_RANGE`] (a meaningless value otherwise).
///
/// k = rint(x/ln 2); r = (x − k·L_hi) − k·L_lo with its rounding error r_c (exact, Fast2Sum;
/// x − k·L_hi is exact by Sterbenz); e^r = 1 + r + r²·q(r) with q the Taylor polynomial of degree
/// 11 (terms to r¹³/13!, truncation < 2⁻⁵⁷ on |r| ≤ ln 2/2) by Estrin's scheme; the rounding error
/// r_c enters as e^(r + r_c) ≈ e^r + r_c·(1 + r); 1 + r is kept as the exact pair h + l, so the
/// result is h + (l + (r_c·h + r²q)) with one final rounding. No division. eˣ = that · 2ᵏ (one exact scaling).
#[inline(always)]
fn exp_lane(x: f64) -> f64 {
    let k = (x * INV_LN2 + ROUND_MAGIC) - ROUND_MAGIC;
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let rc = (hi - r) - lo;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let c = &EXP_C;
    let q01 = (c[0] + c[1] * r) + (c[2] + c[3] * r) * r2;
    let q23 = (c[4] + c[5] * r) + (c[6] + c[7] * r) * r2;
    let q45 = (c[8] + c[9] * r) + (c[10] + c[11] * r) * r2;
    let q = (q01 + q23 * r4) + q45 * r8;
    // 1 + r as an exact pair (Fast2Sum, |r| < 1), so the one rounding that matters is the last.
    let h = 1.0 + r;
    let l = (1.0 - h) + r;
    let y = h + (l + (rc * h + r2 * q));
    // 2ᵏ: the low 12 bits of k + 2⁵² + 1023 are k + 1023, shifted into the exponent field.
    let two_k = f64::from_bits((k + EXP_MAGIC).to_bits() << 52);
    y * two_k
}

/// eˣ (own kernel, ≤ 1 ulp; measured max error in the module's tests: see `docs/PERFORMANCE.md`).
/// |x| ≥ 708, ±∞ and NaN go to `libm::exp`.
#[inline]
pub fn exp(x: f64) -> f64 {
    if abs(x) < EXP_RANGE { exp_lane(x) } else { libm::exp(x) }
}

/// eˣ of every lane (lane i = [`exp`]`(x[i])`), vectorised in blocks of two lanes.
#[inline]
pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    crate::lanes::blocks::<f64, N, 2>(x, 0.0, |v| abs(v) < EXP_RANGE, exp_lane, libm::exp)
}

// ---------------------------------------------------------------------------------------------
// sin, cos

// 2/π, π/2 = P1 + P2 + P3 + P3T (P1, P2, P3 of 33 significant bits, so n·Pᵢ is exact for
// |n| < 2²⁰) and fdlibm's minimax sine and cosine kernels on [−π/4, π/4]: the constants of the
// libm-bit kernel, shared.
use crate::trig::{C1, C2, C3, C4, C5, C6, INV_PIO2, P1, P2, P3, P3T, S1, S2, S3, S4, S5, S6};
/// |x| below this is computed by the kernel (n < 2²⁰); from it on, and for ∞/NaN, libm.
pub const TRIG_RANGE: f64 = 1_048_576.0;
/// Below this |x| (2⁻²⁷), (sin x, cos x) = (x, 1) correctly rounded.
const TRIG_TINY: f64 = f64::from_bits(0x3e40_0000_0000_0000);

/// TwoSum: (s, e) with s = RN(a + b) and a + b = s + e exactly.
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// One lane of (sin x, cos x) for |x| < [`TRIG_RANGE`].
///
/// Reduction without branches: n = rint(x·2/π); a = x − n·P1 (exact: n·P1 is exact and
/// Sterbenz applies); b = a − n·P2 and c = b − n·P3 with their rounding errors by TwoSum;
/// y = c + ((e_b + e_c) − n·P3T) as the pair (y₀, y₁). This keeps ~100 bits of the remainder
/// even where x is the double nearest a multiple of π/2. Then fdlibm's two-argument sine and
/// cosine kernels on (y₀, y₁), and the quadrant n mod 4. Below 2⁻²⁷: (x, 1).
#[inline(always)]
fn sin_cos_lane(x: f64) -> (f64, f64) {
    let nr = x * INV_PIO2 + ROUND_MAGIC;
    let n = nr - ROUND_MAGIC;
    let q = nr.to_bits(); // low bits: n mod 2^k (two's complement for n < 0)
    let a = x - n * P1;
    let (b, eb) = two_sum(a, -(n * P2));
    let (c, ec) = two_sum(b, -(n * P3));
    let tail = (eb + ec) - n * P3T;
    let y0 = c + tail;
    let y1 = (c - y0) + tail;
    let z = y0 * y0;
    let w = z * z;
    // sine kernel: y0 − ((z(½y1 − v·r) − y1) − v·S1), v = z·y0.
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    let s = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);
    // cosine kernel: q + (((1 − q) − ½z) + (z·r − y0·y1)), q = 1 − ½z.
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let qc = 1.0 - hz;
    let co = qc + (((1.0 - qc) - hz) + (z * rc - y0 * y1));
    // The quadrant: a jump table or conditional moves (the same values either way); in the
    // simulator the angle advances slowly, so it is well predicted.
    let (sv, cv) = match q & 3 {
        0 => (s, co),
        1 => (co, -s),
        2 => (-s, -co),
        _ => (-co, s),
    };
    if abs(x) < TRIG_TINY { (x, 1.0) } else { (sv, cv) }
}

/// (sin x, cos x), x in rad (own kernel, ≤ 1 ulp each). |x| ≥ 2²⁰, ±∞ and NaN go to
/// `libm::sincos`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if abs(x) < TRIG_RANGE { sin_cos_lane(x) } else { libm::sincos(x) }
}

// ---------------------------------------------------------------------------------------------
// atan

// atan(1/2), atan(1), atan(3/2), π/2 as high + low parts, and fdlibm's odd polynomial for atan on
// |u| ≤ 7/16 (atan u ≈ u − u·Σ aᵢ z^(i+1), z = u²): the constants of the libm-bit kernel, shared.
use crate::atan::{A as AT, THETA_HI, THETA_LO};

/// 2⁶⁶.
const ATAN_BIG: f64 = f64::from_bits(0x4410_0000_0000_0000);

/// One lane of atan x, for **every** input (±0, subnormals, ±∞ and NaN included; no libm).
///
/// t = |x| picks (by masks) u = t, (2t − 1)/(2 + t), (t − 1)/(t + 1), (t − 3/2)/(1 + 3/2·t) or
/// −1/t at 7/16, 11/16, 19/16, 39/16 (one division, |u| ≤ 7/16) and θ = 0, atan ½, π/4,
/// atan 3/2, π/2; atan t = θ_hi − ((u·P(u²) − θ_lo) − u) with the polynomial in Estrin form; the
/// sign of x is put back. Tiny and subnormal t give u = t and t − t·P = t; t ≥ 2⁶⁶ (∞ included)
/// is evaluated at 2⁶⁶ and gives π/2; NaN propagates.
#[inline(always)]
fn atan_lane(x: f64) -> f64 {
    let bits = x.to_bits();
    // |x| ≥ 2⁶⁶ (∞ included) computes atan 2⁶⁶, which rounds to π/2 like atan x itself (the two
    // differ by less than 2⁻⁶⁶); this keeps 0·∞ out of the reduction. NaN stays NaN.
    let t = abs(x);
    let t = select(t > ATAN_BIG, ATAN_BIG, t);
    let m0 = mask(t >= 0.4375);
    let m1 = mask(t >= 0.6875);
    let m2 = mask(t >= 1.1875);
    let m3 = mask(t >= 2.4375);
    let one = |m: u64, v: f64| f64::from_bits(m & v.to_bits());
    // u = (a·t − b)/(b·t + a): (a, b) = (1, 0), (2, 1), (1, 1), (1, 3/2), (0, 1); all exact.
    let a = 1.0 + one(m0, 1.0) - one(m1, 1.0) - one(m3, 1.0);
    let b = one(m0, 1.0) + one(m2, 0.5) - one(m3, 0.5);
    let (e0, e1, e2) = (m0 & !m1, m1 & !m2, m2 & !m3);
    let pick = |tab: &[f64; 4]| {
        f64::from_bits(
            (e0 & tab[0].to_bits())
                | (e1 & tab[1].to_bits())
                | (e2 & tab[2].to_bits())
                | (m3 & tab[3].to_bits()),
        )
    };
    let (hi, lo) = (pick(&THETA_HI), pick(&THETA_LO));
    let u = (a * t - b) / (b * t + a);
    let z = u * u;
    let w = z * z;
    let w2 = w * w;
    // Σ aᵢ z^(i+1) = z·(even part in w) + w·(odd part in w), each by Estrin in w.
    let s1 = z * ((AT[0] + AT[2] * w) + (AT[4] + AT[6] * w) * w2 + (AT[8] + AT[10] * w) * (w2 * w2));
    let s2 = w * ((AT[1] + AT[3] * w) + (AT[5] + AT[7] * w) * w2 + AT[9] * (w2 * w2));
    let r = hi - ((u * (s1 + s2) - lo) - u);
    f64::from_bits(r.to_bits() | (bits & SIGN))
}

/// atan x in (−π/2, π/2) rad (own kernel, ≤ 1 ulp), for every input.
#[inline]
pub fn atan(x: f64) -> f64 {
    atan_lane(x)
}

/// atan of every lane (lane i = [`atan`]`(x[i])`), branch-free and vectorised.
#[inline]
pub fn atan_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    crate::lanes::blocks::<f64, N, 2>(x, 0.0, |_| true, atan_lane, atan_lane)
}
