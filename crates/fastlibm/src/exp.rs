//! eˣ over a fixed-size array of lanes, bit-identical to `libm::exp` / `libm::expf`.
//!
//! # Which libm code is matched
//!
//! libm 0.2.16 picks an architecture-specific `exp`/`expf` only on 32-bit x86 without SSE
//! (`x86_no_sse`, an x87 routine). On x86_64 and on thumbv7em-none-eabihf — the two targets of
//! this project — it runs its generic FreeBSD-derived code, and that is what this module redoes.
//!
//! # The algorithm (f64; f32 is the same with its own constants, see [`expf_lanes`])
//!
//! With `a = |x|` and ln 2 split as `L_hi + L_lo` (`L_hi` has trailing zero bits so `k·L_hi` is
//! exact for the `k` that occur):
//!
//! 1. k = 0 if a < 0.5·ln 2 (threshold `0x3fd62e43_00000000`); k = ±1 (sign of x) if
//!    a < 1.5·ln 2 (threshold `0x3ff0a2b2_00000000`); otherwise
//!    k = trunc(x·(1/ln 2) ± 0.5) (toward zero, the ± taking the sign of x). The lanes compute
//!    this as k = ±⌊a·(1/ln 2) + 0.5⌋ for a ≥ 0.5·ln 2 and 0 below, which is the same integer
//!    (see `exp_lane`).
//! 2. hi = x − k·L_hi, lo = k·L_lo, r = hi − lo (for k = 0 these are exactly hi = x, lo = +0, r = x).
//! 3. z = r², c = r − z·(P1 + z·(P2 + z·(P3 + z·(P4 + z·P5)))).
//! 4. y = 1 + ((r·c / (2 − c) − lo) + hi).
//! 5. eˣ = y · 2ᵏ, one multiplication by the exactly representable power of two (for k = 0 the
//!    factor is 1 and the product is y itself).
//!
//! For a ≤ 2⁻²⁸ (including ±0 and subnormals) libm returns `1 + x` instead.
//!
//! Steps 2–5 are plain IEEE-754 operations (no fused multiply-add; Rust never contracts), done in
//! the same order, so they give the same bits; step 1 yields the same integer k (checked against
//! libm's own derivation of k in the tests). The lane code is branch-free — the choice of k is a
//! bit-mask select, ⌊·⌋ and 2ᵏ are formed with float "magic number" additions instead of integer
//! conversions — so LLVM vectorises it with plain SSE2 (2 f64 or 4 f32 lanes per instruction).
//!
//! # What is handed to libm
//!
//! The f64 vector path covers 2⁻²⁸ < a < 708.39… (`0x3e300000_ffffffff` < |x| <
//! `0x4086232b_00000000`). Above, and for ±∞ and NaN, libm takes its special-case path (overflow,
//! underflow, |k| beyond what a single multiplication by 2ᵏ covers); below, it returns `1 + x`
//! (handing these to libm rather than selecting `1 + x` in the vector loop measured ~10 % faster
//! for the DTNC, whose pre-activations are never that small). The vector loop computes a
//! meaningless value for such lanes (float and bit operations cannot fault or invoke undefined
//! behaviour) and, if there is any, they are then overwritten, lane by lane, with `libm::exp`.
//! Within the covered range |k| ≤ 1022, so 2ᵏ is a normal number and y·2ᵏ is the single rounding
//! libm's `scalbn` performs too (also when the result is subnormal).
//!
//! The f32 path ([`expf_lanes`]) keeps the `1 + x` of tiny arguments as a select in the vector
//! loop (no measurable difference there) and hands only |x| ≥ 87.3365, ±∞ and NaN to libm.

/// ln 2, high part (its low 21 significand bits are zero).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
/// ln 2 − [`LN2_HI`].
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1/ln 2.
const INV_LN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
/// Coefficients of the degree-5 polynomial in r² of step 3.
const P1: f64 = f64::from_bits(0x3fc5_5555_5555_553e);
const P2: f64 = f64::from_bits(0xbf66_c16c_16be_bd93);
const P3: f64 = f64::from_bits(0x3f11_566a_af25_de2c);
const P4: f64 = f64::from_bits(0xbebb_bd41_c5d2_6bf1);
const P5: f64 = f64::from_bits(0x3e66_3769_72be_a4d0);

/// |x| below this (≈ 708.396) can be computed here; from it on (and NaN) libm's special cases apply.
const FAST_BOUND: f64 = f64::from_bits(0x4086_232b_0000_0000);
/// From this |x| on (just above 0.5·ln 2), k ≠ 0.
const K_NONZERO_FROM: f64 = f64::from_bits(0x3fd6_2e43_0000_0000);
/// From this |x| on (just above 2⁻²⁸) libm uses the polynomial; below it returns 1 + x, and so
/// do the lanes here, by handing such lanes to libm.
const POLY_FROM: f64 = f64::from_bits(0x3e30_0001_0000_0000);

/// 1.5·2⁵²: adding and subtracting it rounds an f64 of magnitude < 2⁵¹ to an integer.
const ROUND_MAGIC: f64 = f64::from_bits(0x4338_0000_0000_0000);
/// 2⁵² + 1023: adding it to an integer k puts k + 1023 (the biased exponent of 2ᵏ) in the low bits.
const EXP_MAGIC: f64 = f64::from_bits(0x4330_0000_0000_03ff);
/// The f64 sign bit.
const SIGN64: u64 = 1 << 63;

/// `if c { a } else { b }` as bit masks, so LLVM keeps both sides computed and vectorises.
#[inline(always)]
fn select64(c: bool, a: f64, b: f64) -> f64 {
    let m = 0u64.wrapping_sub(c as u64);
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// Whether the lane formula reproduces libm for `x`: 2⁻²⁸ < |x| < 708.39 (false for NaN).
#[inline(always)]
// A non-short-circuit `&` of two comparisons, so that the lane loop stays branch-free.
#[allow(clippy::manual_range_contains)]
fn in_fast_range64(x: f64) -> bool {
    let a = f64::from_bits(x.to_bits() & !SIGN64);
    (a < FAST_BOUND) & (a >= POLY_FROM)
}

/// ⌊u⌋ for 0 ≤ u < 2⁵¹: round to nearest with the 1.5·2⁵² trick, then step down if that went up.
#[inline(always)]
fn floor_small64(u: f64) -> f64 {
    let n = (u + ROUND_MAGIC) - ROUND_MAGIC;
    n - select64(n > u, 1.0, 0.0)
}

/// The reduction multiple k of `x` (as an f64 integer) for |x| < [`FAST_BOUND`].
///
/// k is computed on |x| and given the sign of x afterwards: IEEE rounding is symmetric, so
/// trunc(x/ln 2 ± 0.5) = ±⌊|x|·(1/ln 2) + 0.5⌋ exactly. Between the two k thresholds that floor is
/// 1 (|x|·(1/ln 2) + 0.5 lies in [1, 2) there, by a margin of millions of ulps), so one formula
/// serves both k = ±1 and the rounded k; below the lower threshold k = 0 is selected.
#[inline(always)]
fn k_of64(x: f64) -> f64 {
    let a = f64::from_bits(x.to_bits() & !SIGN64);
    let sign = x.to_bits() & SIGN64;
    let k_abs = floor_small64(INV_LN2 * a + 0.5);
    select64(a >= K_NONZERO_FROM, f64::from_bits(k_abs.to_bits() | sign), 0.0)
}

/// One lane of the formula: libm's result if `x` satisfies [`in_fast_range64`] (then |k| ≤ 1022),
/// a meaningless value otherwise.
#[inline(always)]
fn exp_lane(x: f64) -> f64 {
    let k = k_of64(x);
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let z = r * r;
    let c = r - z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5))));
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    // 2ᵏ: the low 12 bits of (k + 2⁵² + 1023) are k + 1023, shifted into the exponent field.
    let two_k = f64::from_bits((k + EXP_MAGIC).to_bits() << 52);
    y * two_k
}

/// eˣ for every lane: `exp_lanes(x)[i]` has exactly the bits of `libm::exp(x[i])`, for every input
/// including ±0, subnormals, ±∞, NaN and overflowing or underflowing arguments.
///
/// Lanes with 2⁻²⁸ < |x| < 708.39 use the vectorisable formula of the
/// [module documentation](self): x = k·ln 2 + r, eˣ = 2ᵏ·(1 + r + r·c(r)/(2 − c(r))); the rest
/// are passed to `libm::exp`.
#[inline]
pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    crate::lanes::blocks::<f64, N, W64>(x, 1.0, in_fast_range64, exp_lane, libm::exp)
}

/// Lanes per block of the f64 loop: one SSE2 register. A whole number of blocks keeps LLVM from
/// splitting off a scalar tail.
const W64: usize = 2;

/// ln 2 in f32, high part (its low 9 significand bits are zero).
const LN2_HI_F: f32 = f32::from_bits(0x3f31_7200);
/// ln 2 − [`LN2_HI_F`] in f32.
const LN2_LO_F: f32 = f32::from_bits(0x35bf_be8e);
/// 1/ln 2 in f32.
const INV_LN2_F: f32 = f32::from_bits(0x3fb8_aa3b);
/// Coefficients of the degree-2 polynomial in r² of `expf`.
const P1_F: f32 = f32::from_bits(0x3e2a_aa8f);
const P2_F: f32 = f32::from_bits(0xbb35_5215);

/// |x| below this (≈ 87.3365) is computed here; everything else (and NaN) goes to libm.
const FAST_BOUND_F: f32 = f32::from_bits(0x42ae_ac50);
/// From this |x| on (just above 0.5·ln 2), k ≠ 0.
const K_NONZERO_FROM_F: f32 = f32::from_bits(0x3eb1_7219);
/// From this |x| on (just above 1.5·ln 2), k is obtained by rounding x/ln 2.
const K_ROUND_FROM_F: f32 = f32::from_bits(0x3f85_1593);
/// From this |x| on (just above 2⁻¹⁴), the polynomial is used; below it eˣ = 1 + x.
const POLY_FROM_F: f32 = f32::from_bits(0x3900_0001);
/// 1.5·2²³: adding and subtracting it rounds an f32 of magnitude < 2²² to an integer.
const ROUND_MAGIC_F: f32 = f32::from_bits(0x4b40_0000);
/// 2²³ + 127: adding it to an integer k puts k + 127 (the biased exponent of 2ᵏ) in the low bits.
const EXP_MAGIC_F: f32 = f32::from_bits(0x4b00_007f);
/// The f32 sign bit.
const SIGN32: u32 = 1 << 31;

/// `if c { a } else { b }` as bit masks (see [`select64`]).
#[inline(always)]
fn select32(c: bool, a: f32, b: f32) -> f32 {
    let m = 0u32.wrapping_sub(c as u32);
    f32::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// Whether the f32 lane formula reproduces libm for `x` (false for NaN).
#[inline(always)]
fn in_fast_range32(x: f32) -> bool {
    f32::from_bits(x.to_bits() & !SIGN32) < FAST_BOUND_F
}

/// ⌊u⌋ for 0 ≤ u < 2²² (see [`floor_small64`]).
#[inline(always)]
fn floor_small32(u: f32) -> f32 {
    let n = (u + ROUND_MAGIC_F) - ROUND_MAGIC_F;
    n - select32(n > u, 1.0, 0.0)
}

/// The reduction multiple k of `x` for |x| < [`FAST_BOUND_F`], as in [`k_of64`] except that in
/// f32 ⌊a·(1/ln 2) + 0.5⌋ reaches 2 just below libm's rounding threshold, so the band where libm
/// takes k = ±1 is selected explicitly.
#[inline(always)]
fn k_of32(x: f32) -> f32 {
    let a = f32::from_bits(x.to_bits() & !SIGN32);
    let sign = x.to_bits() & SIGN32;
    let k_abs = select32(a >= K_ROUND_FROM_F, floor_small32(INV_LN2_F * a + 0.5), 1.0);
    select32(a >= K_NONZERO_FROM_F, f32::from_bits(k_abs.to_bits() | sign), 0.0)
}

/// One f32 lane: libm's result if `x` satisfies [`in_fast_range32`] (then |k| ≤ 126), a
/// meaningless value otherwise.
#[inline(always)]
fn expf_lane(x: f32) -> f32 {
    let a = f32::from_bits(x.to_bits() & !SIGN32);
    let k = k_of32(x);
    let hi = x - k * LN2_HI_F;
    let lo = k * LN2_LO_F;
    let r = hi - lo;
    let z = r * r;
    let c = r - z * (P1_F + z * P2_F);
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    // 2ᵏ: the low 9 bits of (k + 2²³ + 127) are k + 127 (< 256), shifted into the exponent field.
    let two_k = f32::from_bits((k + EXP_MAGIC_F).to_bits() << 23);
    select32(a >= POLY_FROM_F, y * two_k, 1.0 + x)
}

/// eˣ in f32 for every lane: `expf_lanes(x)[i]` has exactly the bits of `libm::expf(x[i])`, for
/// every input including ±0, subnormals, ±∞, NaN and overflowing or underflowing arguments.
///
/// Same scheme as [`exp_lanes`] with f32 constants: x = k·ln 2 + r with r = hi − lo,
/// c = r − r²·(P1 + r²·P2), y = 1 + ((r·c/(2 − c) − lo) + hi), eˣ = y·2ᵏ (k = 0 below
/// 0.5·ln 2, ±1 below 1.5·ln 2, trunc(x/ln 2 ± 0.5) above); `1 + x` for |x| ≤ 2⁻¹⁴. Lanes with
/// |x| ≥ 87.3365, ±∞ or NaN are passed to `libm::expf`.
#[inline]
pub fn expf_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
    crate::lanes::blocks::<f32, N, W32>(x, 1.0, in_fast_range32, expf_lane, libm::expf)
}

/// Lanes per block of the f32 loop: one SSE2 register.
const W32: usize = 4;

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::{vec, vec::Vec};

    /// libm's f64 threshold from which k is obtained by rounding (≈ 1.5·ln 2); below it and from
    /// [`K_NONZERO_FROM`] on, libm takes k = ±1.
    const K_ROUND_FROM: f64 = f64::from_bits(0x3ff0_a2b2_0000_0000);

    /// In f64 the single k formula gives libm's k = ±1 on the whole band where libm does not
    /// round: ⌊a·(1/ln 2) + 0.5⌋ = 1 at both ends of the band and it is monotonic in a. In f32 it
    /// does not (hence the explicit band in `expf_lane`).
    #[test]
    fn k_is_one_between_the_thresholds() {
        let lo = K_NONZERO_FROM;
        let hi = f64::from_bits(K_ROUND_FROM.to_bits() - 1);
        assert_eq!(floor_small64(INV_LN2 * lo + 0.5), 1.0);
        assert_eq!(floor_small64(INV_LN2 * hi + 0.5), 1.0);
        let lo = K_NONZERO_FROM_F;
        let hi = f32::from_bits(K_ROUND_FROM_F.to_bits() - 1);
        assert_eq!(floor_small32(INV_LN2_F * lo + 0.5), 1.0);
        assert_eq!(floor_small32(INV_LN2_F * hi + 0.5), 2.0);
    }

    /// k exactly as libm 0.2.16 derives it (high word of |x| against its thresholds, then a
    /// truncating conversion), for |x| < 708.39 and not tiny.
    fn libm_k64(x: f64) -> i32 {
        let hx = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
        let neg = x.to_bits() >> 63 == 1;
        if hx > 0x3fd6_2e42 {
            if hx >= 0x3ff0_a2b2 {
                (INV_LN2 * x + if neg { -0.5 } else { 0.5 }) as i32
            } else if neg {
                -1
            } else {
                1
            }
        } else {
            0
        }
    }

    fn libm_k32(x: f32) -> i32 {
        let hx = x.to_bits() & 0x7fff_ffff;
        let neg = x.to_bits() >> 31 == 1;
        if hx > 0x3eb1_7218 {
            if hx > 0x3f85_1592 {
                (INV_LN2_F * x + if neg { -0.5 } else { 0.5 }) as i32
            } else if neg {
                -1
            } else {
                1
            }
        } else {
            0
        }
    }

    /// Equal results could hide a different reduction; check k itself against libm's derivation.
    fn check_k64(xs: &[f64]) {
        for &x in xs.iter().filter(|x| in_fast_range64(**x)) {
            assert_eq!(k_of64(x), libm_k64(x) as f64, "k of {x:e} = {:#018x}", x.to_bits());
        }
    }

    fn check_k32(xs: &[f32]) {
        for &x in xs.iter().filter(|x| in_fast_range32(**x)) {
            assert_eq!(k_of32(x), libm_k32(x) as f32, "k of {x:e} = {:#010x}", x.to_bits());
        }
    }

    use crate::testing::Rng;

    /// `fn $name(xs, all_widths)`: checks every lane of `$lanes` against `$scalar` bit for bit over
    /// `xs` in chunks of 10 lanes (the DTNC width) and, if `all_widths`, also of 1, 2, 3, 4, 8 and
    /// 16 lanes, so that fast and fallback lanes get mixed.
    macro_rules! lane_checker {
        ($name:ident, $t:ty, $lanes:ident, $scalar:path) => {
            fn $name(xs: &[$t], all_widths: bool) {
                fn chunks<const N: usize>(xs: &[$t]) {
                    for w in xs.chunks_exact(N) {
                        let mut a = [0.0; N];
                        a.copy_from_slice(w);
                        for (g, x) in $lanes(a).iter().zip(&a) {
                            let want = $scalar(*x);
                            assert_eq!(
                                g.to_bits(),
                                want.to_bits(),
                                "{}({x:e} = {:#x}): got {g:e}, libm {want:e}",
                                stringify!($scalar),
                                x.to_bits()
                            );
                        }
                    }
                }
                chunks::<10>(xs);
                if all_widths {
                    chunks::<1>(xs);
                    chunks::<2>(xs);
                    chunks::<3>(xs);
                    chunks::<4>(xs);
                    chunks::<8>(xs);
                    chunks::<16>(xs);
                }
            }
        };
    }
    lane_checker!(check64, f64, exp_lanes, libm::exp);
    lane_checker!(check32, f32, expf_lanes, libm::expf);

    /// Specials, every threshold of the algorithm ± a few ulps, every k boundary, both signs.
    #[test]
    fn edge_cases_f64() {
        let mut xs = vec![
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            f64::from_bits(0xfff8_dead_beef_0001),
            f64::MAX,
            f64::MIN,
            // libm's overflow and underflow thresholds.
            f64::from_bits(0x4086_2e42_fefa_39ef),
            f64::from_bits(0xc087_4910_d52d_3051),
            f64::from_bits(0xc086_232b_dd7a_bcd2),
            f64::from_bits(0x4086_232b_dd7a_bcd2),
            1.0,
            -1.0,
            core::f64::consts::LN_2,
            -core::f64::consts::LN_2,
        ];
        // Every threshold (as a high word) and its neighbourhood, both signs.
        let his: [u64; 7] =
            [0x4086_232b, 0x4086_2e42, 0x4087_4910, 0x3ff0_a2b2, 0x3fd6_2e42, 0x3e30_0000, 0x3fe6_2e42];
        for hi in his {
            let base = hi << 32;
            for d in -64i64..=64 {
                for low in [0u64, 0xffff_ffff] {
                    let b = (base | low).wrapping_add_signed(d);
                    xs.push(f64::from_bits(b));
                    xs.push(-f64::from_bits(b));
                }
            }
        }
        // Every k boundary: x near (k + 1/2)·ln 2, where the rounding of k flips.
        for k in -1080i32..=1080 {
            let m = (k as f64 + 0.5) * core::f64::consts::LN_2;
            for d in -8i64..=8 {
                xs.push(f64::from_bits(m.to_bits().wrapping_add_signed(d)));
            }
            let m = k as f64 * core::f64::consts::LN_2;
            for d in -2i64..=2 {
                xs.push(f64::from_bits(m.to_bits().wrapping_add_signed(d)));
            }
        }
        check_k64(&xs);
        check64(&xs, true);
    }

    /// Uniform in [−750, 750], log-uniform magnitudes 2⁻¹⁰⁸⁰…2¹⁰ with both signs, and raw random bit
    /// patterns (all exponents, NaN payloads), `n` of each kind.
    fn random64(seed: u64, n: usize) -> Vec<f64> {
        let mut g = Rng(seed);
        let mut xs = Vec::with_capacity(3 * n);
        for _ in 0..n {
            xs.push(-750.0 + 1500.0 * g.unit());
            let mag = libm::exp2(-1080.0 + 1090.0 * g.unit());
            xs.push(if g.next() & 1 == 0 { mag } else { -mag });
            xs.push(f64::from_bits(g.next()));
        }
        xs
    }

    fn random32(seed: u64, n: usize) -> Vec<f32> {
        let mut g = Rng(seed);
        let mut xs = Vec::with_capacity(3 * n);
        for _ in 0..n {
            xs.push((-110.0 + 220.0 * g.unit()) as f32);
            let mag = libm::exp2(-155.0 + 162.0 * g.unit()) as f32;
            xs.push(if g.next() & 1 == 0 { mag } else { -mag });
            xs.push(f32::from_bits(g.next() as u32));
        }
        xs
    }

    /// ≥ 1 million random f64 inputs.
    #[test]
    fn random_f64_1m() {
        let xs = random64(0x9e37_79b9_7f4a_7c15, 350_000);
        check_k64(&xs);
        check64(&xs, false);
    }

    /// ≥ 10 million random f64 inputs.
    #[test]
    fn random_f64_10m() {
        check64(&random64(0xd1b5_4a32_d192_ed03, 3_400_000), false);
    }

    #[test]
    fn edge_cases_f32() {
        let mut xs = vec![
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::from_bits(0xffc0_beef),
            f32::MAX,
            f32::MIN,
            f32::from_bits(0x42b1_7218),
            f32::from_bits(0xc2cf_f1b5),
            f32::from_bits(0xc2ae_ac50),
            f32::from_bits(0x42ae_ac50),
            1.0,
            -1.0,
        ];
        let thresholds: [u32; 7] =
            [0x42ae_ac50, 0x42b1_7218, 0x42cf_f1b5, 0x3f85_1592, 0x3eb1_7218, 0x3900_0000, 0x3f31_7218];
        for t in thresholds {
            for d in -256i32..=256 {
                let b = t.wrapping_add_signed(d);
                xs.push(f32::from_bits(b));
                xs.push(-f32::from_bits(b));
            }
        }
        for k in -160i32..=160 {
            let m = (k as f32 + 0.5) * core::f32::consts::LN_2;
            for d in -16i32..=16 {
                xs.push(f32::from_bits(m.to_bits().wrapping_add_signed(d)));
            }
        }
        check_k32(&xs);
        check32(&xs, true);
    }

    /// ≥ 1 million random f32 inputs.
    #[test]
    fn random_f32_1m() {
        let xs = random32(0x2545_f491_4f6c_dd1d, 350_000);
        check_k32(&xs);
        check32(&xs, false);
    }

    /// ≥ 10 million random f32 inputs.
    #[test]
    fn random_f32_10m() {
        check32(&random32(0x94d0_49bb_1331_11eb, 3_400_000), false);
    }

    /// Every one of the 2³² f32 bit patterns, 10 lanes at a time. Slow without optimisation:
    /// `cargo test -p fastlibm --release -- --ignored`.
    #[test]
    #[ignore]
    fn exhaustive_f32() {
        let mut a = [0.0f32; 10];
        let mut n = 0usize;
        for b in 0..=u32::MAX {
            a[n] = f32::from_bits(b);
            n += 1;
            if n == a.len() || b == u32::MAX {
                let got = expf_lanes(a);
                for (g, x) in got.iter().zip(&a).take(n) {
                    assert_eq!(g.to_bits(), libm::expf(*x).to_bits(), "expf({x:e} = {:#010x})", x.to_bits());
                }
                n = 0;
            }
        }
    }
}
