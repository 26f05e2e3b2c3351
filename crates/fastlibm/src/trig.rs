//! sin x and (sin x, cos x), bit-identical to `libm::sin` / `libm::sincos`, inlined for the
//! arguments the simulator uses (|x| < 2²⁰·π/2 ≈ 1.6·10⁶ rad).
//!
//! # Which libm code is matched
//!
//! libm 0.2.16 has no architecture-specific sin, sincos or argument reduction, so on x86_64 and
//! on thumbv7em-none-eabihf `libm::sin` and `libm::sincos` run the generic FreeBSD-derived
//! routines: reduce x to x = n·π/2 + (y₀ + y₁), |y₀ + y₁| ≲ π/4, evaluate the sin and cos kernels
//! on (y₀, y₁) and permute/negate by n mod 4. This module redoes that arithmetic in line.
//!
//! # The algorithm
//!
//! The thresholds below are on the high 32 bits `h` of |x|, i.e. exact binary boundaries.
//!
//! 1. **No reduction**, h ≤ `0x3fe921fb` (|x| ≲ π/4): y₀ = x, and the sine kernel is used in its
//!    one-argument form. Below 2⁻²⁷·√2 (`0x3e46a09e`) sincos gives (x, 1); below 2⁻²⁶
//!    (`0x3e500000`) sin gives x.
//! 2. **Small multiples**, h ≤ `0x401c463b` (|x| ≲ 9π/4), except four narrow bands around π/2,
//!    π, 3π/2 and 2π (h = `0x3ff921fb`, `0x400921fb`, `0x4012d97c`, `0x401921fb`, which go to 3):
//!    n = ±k with k = 1, 2, 3, 4 up to h ≤ `0x4002d97c`, `0x400f6a7a`, `0x4015fdbc`,
//!    `0x401c463b`, sign of x.
//! 3. **Medium**, h < `0x413921fb` (|x| < 2²⁰·π/2): n = rint(x·2/π), computed as
//!    (x·(2/π) + 1.5·2⁵²) − 1.5·2⁵².
//!
//! With π/2 split three times into P₁ + P₁ₜ, P₂ + P₂ₜ, P₃ + P₃ₜ (P₁, P₂, P₃ with trailing zero
//! bits, so that n·Pᵢ is exact, and P₁ + P₂ + P₃ + P₃ₜ ≈ π/2 to ~150 bits), cases 2 and 3 both
//! start with
//! r = x − n·P₁, w = n·P₁ₜ, y₀ = r − w (the products n·P₁, n·P₁ₜ are the ones libm writes as
//! constants `k * PIO2_1` etc. in case 2: the same IEEE product). Case 3 then refines when the
//! cancellation was large: if e(x) − e(y₀) > 16 (biased exponents), with t = r:
//! r = t − n·P₂, w = n·P₂ₜ − ((t − r) − n·P₂), y₀ = r − w; and if then e(x) − e(y₀) > 49 once more
//! with P₃, P₃ₜ. Finally y₁ = (r − y₀) − w.
//!
//! Kernels, z = y₀², w = z²:
//! * sin: r = S₂ + z(S₃ + z·S₄) + z·w(S₅ + z·S₆), v = z·y₀; one-argument form y₀ + v(S₁ + z·r),
//!   two-argument form y₀ − ((z(½y₁ − v·r) − y₁) − v·S₁);
//! * cos: r = z(C₁ + z(C₂ + z·C₃)) + w²(C₄ + z(C₅ + z·C₆)), q = 1 − ½z,
//!   cos = q + (((1 − q) − ½z) + (z·r − y₀y₁)).
//!
//! With s, c the kernels, n mod 4 = 0, 1, 2, 3 gives (sin, cos) = (s, c), (c, −s), (−s, −c),
//! (−c, s).
//!
//! Every step is a plain IEEE-754 operation in libm's order (no fused multiply-add; Rust never
//! contracts), so the bits are libm's.
//!
//! # Evaluation strategies
//!
//! * [`sin`], [`sin_cos`]: scalar, with libm's branch structure (case 2 decided by nested
//!   comparisons on h, so its n is known from the input bits; the refinements of case 3 as rare
//!   branches), but without the calls and tuple returns of libm's separate reduction routine.
//! * [`sin_lanes`], [`sin_cos_lanes`]: if every lane is in case 1 (the usual case for the
//!   Magic-Formula sin at small slip), only the unreduced kernels, in line and vectorised.
//!   Otherwise an out-of-line, branch-free lane loop computes every case and selects per lane with
//!   bit masks (n as a double: 0, ±k or the rounded value; the second refinement computed for all
//!   lanes and selected; the quadrant from the low bits of n + 1.5·2⁵²), which LLVM vectorises with
//!   plain SSE2.
//!
//! # What is handed to libm
//!
//! |x| ≥ 2²⁰·π/2 (h ≥ `0x413921fb`, the multi-word Payne–Hanek reduction), ±∞ and NaN. In the
//! lane-wise versions, also any batch in which some lane needs the third reduction round (|y₀|
//! within 2⁻⁴⁹·|x| of a multiple of π/2, essentially only the doubles nearest to n·π/2) is handed
//! to libm lane by lane.

/// 2/π.
pub(crate) const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
/// 1.5·2⁵²: adding and subtracting it rounds to an integer (round to nearest, ties to even).
const TO_INT: f64 = 1.5 / f64::EPSILON;
/// First 33 bits of π/2.
pub(crate) const P1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
/// π/2 − P1.
const P1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
/// Next 33 bits of π/2.
pub(crate) const P2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
/// π/2 − P1 − P2.
const P2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);
/// Next 33 bits of π/2.
pub(crate) const P3: f64 = f64::from_bits(0x3ba3_198a_2e00_0000);
/// π/2 − P1 − P2 − P3.
pub(crate) const P3T: f64 = f64::from_bits(0x397b_839a_2520_49c1);

/// Sine kernel coefficients.
pub(crate) const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
pub(crate) const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
pub(crate) const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
pub(crate) const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
pub(crate) const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
pub(crate) const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);
/// Cosine kernel coefficients.
pub(crate) const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
pub(crate) const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
pub(crate) const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
pub(crate) const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
pub(crate) const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
pub(crate) const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

/// High word of |x| at and below which no reduction is done (|x| ≲ π/4).
const H_PIO4: u32 = 0x3fe9_21fb;
/// High word below which sincos returns (x, 1).
const H_SINCOS_TINY: u32 = 0x3e46_a09e;
/// High word below which sin returns x.
const H_SIN_TINY: u32 = 0x3e50_0000;
/// Upper ends (inclusive) of k = 1, 2, 3 of the small-multiple reduction; 4 up to [`H_SMALL_END`].
const H_K1: u32 = 0x4002_d97c;
const H_K2: u32 = 0x400f_6a7a;
const H_K3: u32 = 0x4015_fdbc;
/// Upper end (inclusive) of the small-multiple reduction (|x| ≲ 9π/4).
const H_SMALL_END: u32 = 0x401c_463b;
/// The bands near π/2, π, 3π/2, 2π that use the medium reduction although |x| ≲ 9π/4.
const H_NEAR_PIO2: u32 = 0x3ff9_21fb;
const H_NEAR_PI: u32 = 0x4009_21fb;
const H_NEAR_3PIO2: u32 = 0x4012_d97c;
const H_NEAR_2PI: u32 = 0x4019_21fb;
/// High word from which (and for ∞/NaN) libm is called (|x| ≳ 2²⁰·π/2).
const H_MEDIUM_END: u32 = 0x4139_21fb;

const SIGN: u64 = 1 << 63;
const EXP_MASK: u64 = 0x7ff << 52;

/// High 32 bits of |x|.
#[inline(always)]
fn high_abs(x: f64) -> u32 {
    (x.to_bits() >> 32) as u32 & 0x7fff_ffff
}

/// Biased exponent of x.
#[inline(always)]
fn biased_exp(x: f64) -> i32 {
    ((x.to_bits() >> 52) & 0x7ff) as i32
}

/// Sine kernel, one-argument form (y₁ = 0, no reduction done): y + v(S₁ + z·r).
#[inline(always)]
fn k_sin0(y: f64) -> f64 {
    let z = y * y;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y;
    y + v * (S1 + z * r)
}

/// Sine kernel, two-argument form: y₀ − ((z(½y₁ − v·r) − y₁) − v·S₁).
#[inline(always)]
fn k_sin1(y0: f64, y1: f64) -> f64 {
    let z = y0 * y0;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    y0 - ((z * (0.5 * y1 - v * r) - y1) - v * S1)
}

/// Cosine kernel: q + (((1 − q) − ½z) + (z·r − y₀y₁)), q = 1 − ½z.
#[inline(always)]
fn k_cos(y0: f64, y1: f64) -> f64 {
    let z = y0 * y0;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let q = 1.0 - hz;
    q + (((1.0 - q) - hz) + (z * r - y0 * y1))
}

/// x = n·π/2 + y₀ + y₁ for π/4 ≲ |x| < 2²⁰·π/2 (`ix` = high word of |x| in (`H_PIO4`,
/// `H_MEDIUM_END`)); returns (n, y₀, y₁). Cases 2 and 3 of the module documentation.
///
/// Case 2 is decided by the same nested comparisons on `ix` as libm's (each branch knows its k and
/// checks only its own near-multiple band), so a branch on n resolves from the input bits alone.
#[inline(always)]
fn reduce(x: f64, ix: u32) -> (i32, f64, f64) {
    if ix > H_SMALL_END {
        return reduce_medium(x, ix);
    }
    let k = if ix <= H_K2 {
        // The low 20 bits 0x921fb: the bands around π/2 (0x3ff921fb) and π (0x400921fb).
        if ix & 0xf_ffff == H_NEAR_PIO2 & 0xf_ffff {
            return reduce_medium(x, ix);
        }
        if ix <= H_K1 { 1 } else { 2 }
    } else if ix <= H_K3 {
        if ix == H_NEAR_3PIO2 {
            return reduce_medium(x, ix);
        }
        3
    } else {
        if ix == H_NEAR_2PI {
            return reduce_medium(x, ix);
        }
        4
    };
    let neg = ((x.to_bits() >> 63) as i32).wrapping_neg();
    let n = (k ^ neg) - neg;
    let f_n = n as f64;
    let r = x - f_n * P1;
    let w = f_n * P1T;
    let y0 = r - w;
    (n, y0, (r - y0) - w)
}

/// Case 3 of the module documentation (medium reduction with its refinements) for |x| < 2²⁰·π/2;
/// returns (n, y₀, y₁). n is the low word of x·(2/π) + 1.5·2⁵² (= libm's `f_n as i32`).
#[inline(always)]
fn reduce_medium(x: f64, ix: u32) -> (i32, f64, f64) {
    let tmp = x * INV_PIO2 + TO_INT;
    let n = tmp.to_bits() as i32;
    let f_n = tmp - TO_INT;
    let mut r = x - f_n * P1;
    let mut w = f_n * P1T;
    let mut y0 = r - w;
    let ex = (ix >> 20) as i32;
    if ex - biased_exp(y0) > 16 {
        let t = r;
        w = f_n * P2;
        r = t - w;
        w = f_n * P2T - ((t - r) - w);
        y0 = r - w;
        if ex - biased_exp(y0) > 49 {
            (r, w, y0) = third_round(r, f_n);
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// The third refinement of the medium reduction from r of the second one: returns the new
/// (r, w, y₀). Needed only within ~2⁻⁴⁹·|x| of a multiple of π/2, so kept out of line.
#[cold]
#[inline(never)]
fn third_round(t: f64, f_n: f64) -> (f64, f64, f64) {
    let w = f_n * P3;
    let r = t - w;
    let w = f_n * P3T - ((t - r) - w);
    (r, w, r - w)
}

/// (sin x, cos x) from the kernels s, c and the quadrant n, without branches: swap if n is odd,
/// negate sin if n mod 4 ∈ {2, 3}, cos if n mod 4 ∈ {1, 2} (sign-bit flips = IEEE negation).
#[inline(always)]
fn permute(n: u64, s: f64, c: f64) -> (f64, f64) {
    let swap = 0u64.wrapping_sub(n & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin_b = ((cb & swap) | (sb & !swap)) ^ ((n & 2) << 62);
    let cos_b = ((sb & swap) | (cb & !swap)) ^ ((n.wrapping_add(1) & 2) << 62);
    (f64::from_bits(sin_b), f64::from_bits(cos_b))
}

/// (sin x, cos x) (x in rad), bit-identical to `libm::sincos(x)` for every input.
///
/// For |x| < 2²⁰·π/2 ≈ 1.6·10⁶ the reduction x = n·π/2 + y₀ + y₁ and the kernels run in line
/// ([module documentation](self)); larger |x|, ±∞ and NaN call `libm::sincos`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ix = high_abs(x);
    if ix <= H_PIO4 {
        if ix < H_SINCOS_TINY {
            return (x, 1.0);
        }
        return (k_sin0(x), k_cos(x, 0.0));
    }
    if ix >= H_MEDIUM_END {
        return sin_cos_libm(x);
    }
    let (n, y0, y1) = reduce(x, ix);
    permute(n as u64, k_sin1(y0, y1), k_cos(y0, y1))
}

/// sin x (x in rad), bit-identical to `libm::sin(x)` for every input.
///
/// For |x| < 2²⁰·π/2 ≈ 1.6·10⁶ the reduction x = n·π/2 + y₀ + y₁ and the one kernel needed run in
/// line ([module documentation](self)); larger |x|, ±∞ and NaN call `libm::sin`.
#[inline]
pub fn sin(x: f64) -> f64 {
    let ix = high_abs(x);
    if ix <= H_PIO4 {
        if ix < H_SIN_TINY {
            return x;
        }
        return k_sin0(x);
    }
    if ix >= H_MEDIUM_END {
        return sin_libm(x);
    }
    let (n, y0, y1) = reduce(x, ix);
    match n & 3 {
        0 => k_sin1(y0, y1),
        1 => k_cos(y0, y1),
        2 => -k_sin1(y0, y1),
        _ => -k_cos(y0, y1),
    }
}

/// `libm::sincos` for the large, infinite and NaN arguments, out of line and marked cold (so that
/// an inlined [`sin_cos`] keeps its caller's values in registers on the hot path).
#[cold]
#[inline(never)]
fn sin_cos_libm(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// `libm::sin` for the large, infinite and NaN arguments, out of line and marked cold.
#[cold]
#[inline(never)]
fn sin_libm(x: f64) -> f64 {
    libm::sin(x)
}

/// The f64 whose high 32 bits are `hi` and low 32 bits zero: for t ≥ 0 (not NaN), "high word of t
/// < hi" is exactly "t < hw(hi)" and "high word of t ≤ hi" is "t < hw(hi + 1)".
const fn hw(hi: u32) -> f64 {
    f64::from_bits((hi as u64) << 32)
}

/// One lane of the branch-free evaluation: (s, c) = libm's (sin x, cos x) when `ok` comes back
/// true (|x| in the medium range or below, no third reduction round needed). `tiny_sin`: the
/// tiny-argument threshold is sin's (return x) instead of sincos's (return (x, 1)).
#[inline(always)]
fn sin_cos_lane(x: f64, tiny_sin: bool) -> (f64, f64, bool) {
    let bits = x.to_bits();
    let t = f64::from_bits(bits & !SIGN);
    // Case masks (all ones / zero), so that there are no branches for the SLP vectoriser.
    let no_reduction = mask(t < hw(H_PIO4 + 1));
    let near = |h: u32| mask(t >= hw(h)) & mask(t < hw(h + 1));
    let near_any = near(H_NEAR_PIO2) | near(H_NEAR_PI) | near(H_NEAR_3PIO2) | near(H_NEAR_2PI);
    let small = !no_reduction & mask(t < hw(H_SMALL_END + 1)) & !near_any;
    let medium = !no_reduction & !small;
    // n as a double: 0, ±k (k = 1 + the number of k-thresholds below t, exact), or rint(x·2/π).
    let one = |m: u64| f64::from_bits(m & 1.0f64.to_bits());
    let k = 1.0 + one(mask(t >= hw(H_K1 + 1))) + one(mask(t >= hw(H_K2 + 1))) + one(mask(t >= hw(H_K3 + 1)));
    let f_round = (x * INV_PIO2 + TO_INT) - TO_INT;
    let f_small = f64::from_bits(k.to_bits() | (bits & SIGN));
    let f_n = f64::from_bits((small & f_small.to_bits()) | (medium & f_round.to_bits()));
    // First round (for f_n = 0: r = x, w = 0, y₀ = x, y₁ = 0).
    let r1 = x - f_n * P1;
    let w1 = f_n * P1T;
    let y01 = r1 - w1;
    // Exponent gaps e(x) − e(y₀) > 16 and > 49 as comparisons of |y₀| with 2^(e(x) − 16 − 1023)
    // and 2^(e(x) − 49 − 1023) (e(x) ≥ 1022 here; the values are unused elsewhere).
    let ex_bits = bits & EXP_MASK;
    let gap16 = f64::from_bits(ex_bits.wrapping_sub(16 << 52));
    let gap49 = f64::from_bits(ex_bits.wrapping_sub(49 << 52));
    let second = medium & mask(f64::from_bits(y01.to_bits() & !SIGN) < gap16);
    // Second round, selected per lane.
    let w2a = f_n * P2;
    let r2 = r1 - w2a;
    let w2 = f_n * P2T - ((r1 - r2) - w2a);
    let y02 = r2 - w2;
    let third = second & mask(f64::from_bits(y02.to_bits() & !SIGN) < gap49);
    let (r, w, y0) = (blend(second, r2, r1), blend(second, w2, w1), blend(second, y02, y01));
    let y1 = (r - y0) - w;
    // Kernels (both sine forms; the one-argument form where nothing was reduced).
    let z = y0 * y0;
    let zw = z * (z * z);
    let rs = S2 + z * (S3 + z * S4) + zw * (S5 + z * S6);
    let v = z * y0;
    let s0 = y0 + v * (S1 + z * rs);
    let s1 = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);
    let ww = (z * z) * (z * z);
    let rc = z * (C1 + z * (C2 + z * C3)) + ww * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let q = 1.0 - hz;
    let c = q + (((1.0 - q) - hz) + (z * rc - y0 * y1));
    let s = blend(no_reduction, s0, s1);
    // Quadrant: the low bits of f_n + 1.5·2⁵² are n mod 4 (two's complement).
    let (so, co) = permute((f_n + TO_INT).to_bits(), s, c);
    let tiny = mask(t < if tiny_sin { hw(H_SIN_TINY) } else { hw(H_SINCOS_TINY) });
    (blend(tiny, x, so), blend(tiny, 1.0, co), t < hw(H_MEDIUM_END) && third == 0)
}

/// True when every lane has |x| ≲ π/4 (high word ≤ `H_PIO4`: no reduction) and is not below
/// `tiny` (NaN gives false).
#[inline(always)]
fn all_unreduced<const N: usize>(x: &[f64; N], tiny: f64) -> bool {
    let mut all = true;
    for &xi in x {
        let t = f64::from_bits(xi.to_bits() & !SIGN);
        all &= (tiny..hw(H_PIO4 + 1)).contains(&t);
    }
    all
}

/// All ones if `c`, else zero.
#[inline(always)]
fn mask(c: bool) -> u64 {
    0u64.wrapping_sub(c as u64)
}

/// `a` where `m` is all ones, else `b`.
#[inline(always)]
fn blend(m: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((m & a.to_bits()) | (!m & b.to_bits()))
}

/// (sin x[i], cos x[i]) of every lane, bit-identical to `libm::sincos(x[i])` for every input.
///
/// When every lane has 2⁻²⁷·√2 ≤ |x| ≲ π/4 only the two unreduced kernels are evaluated, in line.
/// Any other batch goes to an out-of-line function that runs the reduction and both kernels of
/// the [module documentation](self) branch-free lane by lane (every case computed, the right one
/// selected; LLVM vectorises it with SSE2); there, lanes with |x| ≥ 2²⁰·π/2, ±∞, NaN, or in a
/// batch with a lane that needs the third reduction round, are computed by `libm::sincos`.
#[inline(always)]
pub fn sin_cos_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    if all_unreduced(&x, hw(H_SINCOS_TINY)) {
        let mut s = [0.0; N];
        let mut c = [0.0; N];
        for i in 0..N {
            s[i] = k_sin0(x[i]);
            c[i] = k_cos(x[i], 0.0);
        }
        return (s, c);
    }
    sin_cos_lanes_general(x)
}

/// [`sin_cos_lanes`] for batches with a lane outside 2⁻²⁷·√2 ≤ |x| ≲ π/4.
#[inline(never)]
fn sin_cos_lanes_general<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    let mut all_ok = true;
    for i in 0..N {
        let (si, ci, ok) = sin_cos_lane(x[i], false);
        s[i] = si;
        c[i] = ci;
        all_ok &= ok;
    }
    if !all_ok {
        sin_cos_fallback(&x, &mut s, &mut c);
    }
    (s, c)
}

/// sin x[i] of every lane, bit-identical to `libm::sin(x[i])` for every input; see
/// [`sin_cos_lanes`] (same evaluation, sin's tiny-argument threshold 2⁻²⁶; when every lane has
/// 2⁻²⁶ ≤ |x| ≲ π/4 only the unreduced sine kernel is evaluated, in line).
#[inline(always)]
pub fn sin_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    if all_unreduced(&x, hw(H_SIN_TINY)) {
        let mut s = [0.0; N];
        for i in 0..N {
            s[i] = k_sin0(x[i]);
        }
        return s;
    }
    sin_lanes_general(x)
}

/// [`sin_lanes`] for batches with a lane outside 2⁻²⁶ ≤ |x| ≲ π/4.
#[inline(never)]
fn sin_lanes_general<const N: usize>(x: [f64; N]) -> [f64; N] {
    let mut s = [0.0; N];
    let mut all_ok = true;
    for i in 0..N {
        let (si, _, ok) = sin_cos_lane(x[i], true);
        s[i] = si;
        all_ok &= ok;
    }
    if !all_ok {
        sin_fallback(&x, &mut s);
    }
    s
}

#[cold]
#[inline(never)]
fn sin_cos_fallback(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    for i in 0..x.len() {
        (s[i], c[i]) = libm::sincos(x[i]);
    }
}

#[cold]
#[inline(never)]
fn sin_fallback(x: &[f64], s: &mut [f64]) {
    for i in 0..x.len() {
        s[i] = libm::sin(x[i]);
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use core::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    use std::vec::Vec;

    use crate::testing::Rng;

    /// `x` moved by `k` ulp (through zero into the negative numbers is not needed here).
    fn ulps(x: f64, k: i64) -> f64 {
        f64::from_bits((x.to_bits() as i64 + k) as u64)
    }

    fn same(what: &str, x: f64, got: f64, want: f64) {
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "{what}({x:e} = {:#018x}): got {got:e}, libm {want:e}",
            x.to_bits()
        );
    }

    /// Checks the scalar `sin_cos`, `sin` and, if `lanes`, `sin_cos_lanes`/`sin_lanes` in chunks of
    /// 4 (and, if `all_widths`, 1, 2, 3, 8) against libm.
    fn check(xs: &[f64], lanes: bool, all_widths: bool) {
        fn chunks<const N: usize>(xs: &[f64]) {
            for ch in xs.chunks_exact(N) {
                let mut a = [0.0; N];
                a.copy_from_slice(ch);
                let (s, c) = sin_cos_lanes(a);
                let s_only = sin_lanes(a);
                for i in 0..N {
                    let (ws, wc) = libm::sincos(a[i]);
                    same("sin_cos_lanes.0", a[i], s[i], ws);
                    same("sin_cos_lanes.1", a[i], c[i], wc);
                    same("sin_lanes", a[i], s_only[i], libm::sin(a[i]));
                }
            }
        }
        for &x in xs {
            let (s, c) = sin_cos(x);
            let (ws, wc) = libm::sincos(x);
            same("sin_cos.0", x, s, ws);
            same("sin_cos.1", x, c, wc);
            same("sin", x, sin(x), libm::sin(x));
        }
        if lanes {
            crate::testing::wheel_widths!(chunks, xs, all_widths);
        }
    }

    /// ±0, subnormals, extremes, ±∞, NaNs, every high-word threshold ± 16 ulp, and the doubles
    /// around k·π/4 (k ≤ 64) ± 64 ulp (the hard cancellations, including the third round).
    fn edge_cases() -> Vec<f64> {
        let mut v = Vec::new();
        let special = crate::testing::SPECIAL_F64.into_iter().chain([
            1.0,
            1e300,
            1e7,
            3.141592025756836,
            3.141592033207416,
            3.141592144966125,
            3.141592979431152,
            3054214.5490637687,
        ]);
        for s in special {
            v.push(s);
            v.push(-s);
        }
        let thresholds = [
            H_PIO4,
            H_SINCOS_TINY,
            H_SIN_TINY,
            H_K1,
            H_K2,
            H_K3,
            H_SMALL_END,
            H_NEAR_PIO2,
            H_NEAR_PI,
            H_NEAR_3PIO2,
            H_NEAR_2PI,
            H_MEDIUM_END,
            0x0010_0000,
        ];
        for h in thresholds {
            for base in [hw(h), hw(h + 1)] {
                for k in -16..=16 {
                    v.push(ulps(base, k));
                    v.push(-ulps(base, k));
                }
            }
        }
        for k in 1..=64 {
            for base in [k as f64 * FRAC_PI_4, k as f64 * FRAC_PI_2] {
                for d in -64..=64 {
                    v.push(ulps(base, d));
                    v.push(-ulps(base, d));
                }
            }
        }
        v
    }

    #[test]
    fn edge_cases_bit_exact() {
        let v = edge_cases();
        check(&v, true, true);
        for &x in &v {
            for pos in 0..4 {
                let mut a = [0.3, -2.0, 1000.0, -1.0e5];
                a[pos] = x;
                let (s, c) = sin_cos_lanes(a);
                let s_only = sin_lanes(a);
                for i in 0..4 {
                    let (ws, wc) = libm::sincos(a[i]);
                    same("sin_cos_lanes.0", a[i], s[i], ws);
                    same("sin_cos_lanes.1", a[i], c[i], wc);
                    same("sin_lanes", a[i], s_only[i], libm::sin(a[i]));
                }
            }
        }
    }

    /// `n` inputs cycling through: uniform in ±[0, 4) (no reduction and the small multiples),
    /// uniform in ±[0, 10⁴) (motor electrical angles), uniform in ±[0, 2²¹) (beyond the medium
    /// range), log-uniform magnitudes 2⁻³⁰…2²², arbitrary bit patterns (all exponents,
    /// subnormals, ∞, NaN), the doubles within ±64 ulp of k·π/2 for random k < 2²⁰, and
    /// k·π/2 + δ at every relative distance 2⁻⁴…2⁻⁶⁰.
    fn random(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = Rng(seed);
        (0..n)
            .map(|i| {
                let s = rng.sign();
                match i % 7 {
                    0 => s * 4.0 * rng.unit(),
                    1 => s * 1e4 * rng.unit(),
                    2 => s * 2_097_152.0 * rng.unit(),
                    3 => s * libm::exp2(-30.0 + 52.0 * rng.unit()),
                    4 => f64::from_bits(rng.next()),
                    5 => {
                        let k = (rng.next() >> 44) as f64;
                        let d = (rng.next() % 129) as i64 - 64;
                        s * ulps(k * FRAC_PI_2, d)
                    }
                    _ => {
                        // k·π/2 + δ with |δ| = 2^(e(k·π/2) − j), j in [4, 60): every exponent gap
                        // e(x) − e(y₀) of the reduction, around both refinement thresholds.
                        let k = libm::floor(libm::exp2(20.0 * rng.unit()));
                        let base = k * FRAC_PI_2;
                        let j = 4.0 + (rng.next() % 56) as f64;
                        let e = libm::floor(libm::log2(base));
                        s * (base + rng.sign() * libm::exp2(e - j) * (1.0 + rng.unit()))
                    }
                }
            })
            .collect()
    }

    /// The lane-wise test |y₀| < 2^(e(x) − g − 1023) is exactly libm's e(x) − e(y₀) > g.
    #[test]
    fn exponent_gap_as_comparison() {
        let mut rng = Rng(0x9a9);
        for ex in 1000u64..1100 {
            for g in [16u64, 49] {
                let bound = f64::from_bits((ex << 52).wrapping_sub(g << 52));
                for _ in 0..2000 {
                    let ey = ex.saturating_sub(g + 4) + rng.next() % 8;
                    let y = f64::from_bits((ey << 52) | (rng.next() >> 12)) * rng.sign();
                    for y in [y, 0.0, f64::from_bits(rng.next() >> 12)] {
                        let libm_way = ex as i32 - biased_exp(y) > g as i32;
                        assert_eq!(f64::from_bits(y.to_bits() & !SIGN) < bound, libm_way, "{ex} {g} {y:e}");
                    }
                }
            }
        }
    }

    /// `n` inputs with |x| ≲ π/4 or just above (batches of 4 usually take the unreduced-only
    /// path of the lane versions): uniform, log-uniform down to 2⁻⁴⁰ (through both tiny
    /// thresholds), and the doubles next to the tiny thresholds and π/4; random signs.
    fn random_unreduced(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = Rng(seed);
        (0..n)
            .map(|i| {
                let s = rng.sign();
                s * match i % 4 {
                    0 | 1 => FRAC_PI_4 * rng.unit(),
                    2 => libm::exp2(-40.0 + 39.65 * rng.unit()),
                    _ => {
                        let h = [H_SINCOS_TINY, H_SIN_TINY, H_PIO4 + 1][(rng.next() % 3) as usize];
                        ulps(hw(h), (rng.next() % 64) as i64 - 48)
                    }
                }
            })
            .collect()
    }

    #[test]
    fn random_1m_all_widths() {
        check(&random(0x5eed_0001, 1_000_000), true, true);
        check(&random_unreduced(0x5eed_0003, 1_000_000), true, true);
    }

    #[test]
    fn random_10m() {
        check(&random(0x5eed_0002, 7_000_000), true, false);
        check(&random_unreduced(0x5eed_0004, 3_000_000), true, false);
    }

    /// Larger run (`cargo test --release -p fastlibm -- --ignored`).
    #[test]
    #[ignore]
    fn random_200m() {
        for s in 0..20 {
            check(&random(0x1234_5678 + s, 8_000_000), true, s == 0);
            check(&random_unreduced(0x4321_5678 + s, 2_000_000), true, s == 0);
        }
    }
}
