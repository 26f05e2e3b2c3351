//! sin and cos in single precision with single-precision arithmetic only.
//!
//! libm's `sinf`/`cosf`/`sincosf` evaluate their kernels in double precision, which on a Cortex-M4F
//! (single-precision FPU only) links the soft-float double routines into the controller step. The
//! `f32` implementation of [`crate::Real`] uses this module instead: every operation is an
//! f32 IEEE-754 operation, so the result is the same bits on every machine (the reason the project
//! routes its transcendental functions through one pure-software place), and nothing wider than
//! f32 is ever computed.
//!
//! Method, for |x| ≤ [`REDUCTION_LIMIT`]:
//! 1. octant: j = ⌊|x|·4/π⌋, rounded up to even, y = j as f32, so that r = |x| − y·π/4 ∈ [−π/4, π/4];
//! 2. r by a three-part Cody–Waite subtraction, π/4 = P1 + P2 + P3 with P1 and P2 short enough that
//!    y·P1 and y·P2 are exact for y < 2¹³ (P1 = 0.78515625, P2 = 2.418756484985351562·10⁻⁴,
//!    P3 = 3.774894977445941·10⁻⁸);
//! 3. minimax polynomials on [−π/4, π/4] in z = r²:
//!    sin r ≈ r + r z (s₁ + z (s₂ + z s₃)), cos r ≈ 1 − z/2 + z² (c₁ + z (c₂ + z c₃)),
//!    with s = (−1.666_665_5·10⁻¹, 8.332_161·10⁻³, −1.951_529_6·10⁻⁴) and
//!    c = (4.166_664_6·10⁻², −1.388_731_6·10⁻³, 2.443_315_7·10⁻⁵) (Cephes single-precision sets);
//! 4. the octant selects (±sin r, ±cos r) for sin x and cos x; sin is odd in x, cos even.
//!
//! Error against the exactly rounded value: ≤ 2.4·10⁻⁷ absolute for |x| ≤ 2π and ≤ 4·10⁻⁷ up to
//! the limit (tested against libm's double-precision sin/cos on the host). Beyond the limit the
//! argument is first reduced by 2π in f32 arithmetic, which is deterministic but loses accuracy —
//! as any f32 angle that large already has (its ulp is ≥ 10⁻³ rad); the controllers keep their
//! angles wrapped to one turn.

/// Largest |x| [rad] reduced by the three-part Cody–Waite scheme (y·P1, y·P2 exact for y < 2¹³).
pub const REDUCTION_LIMIT: f32 = 8192.0;

const FOUR_OVER_PI: f32 = 1.273_239_5;
const P1: f32 = 0.785_156_25;
const P2: f32 = 2.418_756_5e-4;
const P3: f32 = 3.774_895e-8;
const S1: f32 = -1.666_665_5e-1;
const S2: f32 = 8.332_161e-3;
const S3: f32 = -1.951_529_6e-4;
const C1: f32 = 4.166_664_6e-2;
const C2: f32 = -1.388_731_6e-3;
const C3: f32 = 2.443_315_7e-5;
const TAU: f32 = core::f32::consts::TAU;

/// (sin x, cos x) in f32 arithmetic (module docs); NaN for a non-finite x.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    let mut x = x;
    // Each pass shrinks |x| by a factor ≥ 2¹⁶ (the rounding of x/2π), so at most three run.
    while x.abs() > REDUCTION_LIMIT {
        x -= TAU * floor_f32(x / TAU);
    }
    let (neg, a) = if x < 0.0 { (true, -x) } else { (false, x) };
    let mut j = (a * FOUR_OVER_PI) as u32;
    j += j & 1;
    let y = j as f32;
    let r = ((a - y * P1) - y * P2) - y * P3;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * S3));
    let c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * C3));
    // j/2 mod 4 is the quadrant of a: a = (j/2)·π/2 + r.
    let (sa, ca) = match (j >> 1) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (if neg { -sa } else { sa }, ca)
}

/// ⌊x⌋ in f32 (every f32 of magnitude ≥ 2²³ is an integer already).
#[inline]
fn floor_f32(x: f32) -> f32 {
    if x.abs() >= 8_388_608.0 {
        return x;
    }
    let t = (x as i32) as f32;
    if t > x { t - 1.0 } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(x: f32, tol: f64) {
        let (s, c) = sin_cos(x);
        let (es, ec) = libm::sincos(f64::from(x));
        assert!((f64::from(s) - es).abs() <= tol, "sin({x}) = {s}, libm {es}");
        assert!((f64::from(c) - ec).abs() <= tol, "cos({x}) = {c}, libm {ec}");
    }

    /// Against double-precision libm on a dense grid and at the octant boundaries.
    #[test]
    fn accurate_over_one_turn_and_up_to_the_limit() {
        let n = 400_000;
        for k in -n..=n {
            check(k as f32 * (core::f32::consts::TAU / n as f32), 2.4e-7);
        }
        for k in -20_000..=20_000 {
            check(k as f32 * (REDUCTION_LIMIT / 20_000.0), 4e-7);
        }
        for q in 1..=40 {
            let b = q as f32 * core::f32::consts::FRAC_PI_4;
            for u in [-3i32, -1, 0, 1, 3] {
                let x = f32::from_bits(b.to_bits().wrapping_add_signed(u));
                check(x, 2.4e-7);
                check(-x, 2.4e-7);
            }
        }
    }

    #[test]
    fn symmetric_exact_at_zero_and_nan_outside_the_reals() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [0.3f32, 1.7, 2.9, 5.5, 100.25] {
            let (s, c) = sin_cos(x);
            assert_eq!(sin_cos(-x), (-s, c));
        }
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        for x in [1.0e6f32, -3.0e9, 1.0e20, f32::MAX, f32::MIN] {
            let (s, c) = sin_cos(x);
            assert!(s.abs() <= 1.0 && c.abs() <= 1.0, "{x}: {s} {c}");
        }
    }
}
