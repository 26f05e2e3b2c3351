//! Double-double ("dd") reference evaluations of eˣ, sin, cos and atan for the ulp tests of
//! [`crate::own`]: a value is an unevaluated sum hi + lo of two f64 with |lo| ≤ ½ ulp(hi), so the
//! arithmetic carries about 106 significand bits. Rounding the dd result to f64 gives the
//! correctly rounded value except for inputs whose exact result lies within ~2⁻¹⁰⁰ (relative) of a
//! rounding boundary, which do not occur among the test inputs in practice; the measured error in
//! ulps is taken against hi + lo itself.
//!
//! Error-free transformations without FMA: Knuth's TwoSum and Dekker's TwoProduct (Veltkamp
//! split). The constants (ln 2, π/2 as sums of three or four doubles) were generated with mpmath
//! at 400 bits. Test-only code: it is slow on purpose (series to ~2⁻¹⁰⁶).

/// hi + lo.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Dd {
    pub(crate) hi: f64,
    pub(crate) lo: f64,
}

/// ln 2 = L0 + L1 + L2 (mpmath, 400 bits).
const LN2: [f64; 3] = [
    f64::from_bits(0x3fe6_2e42_fefa_39ef),
    f64::from_bits(0x3c7a_bc9e_3b39_803f),
    f64::from_bits(0x3907_b57a_079a_1934),
];
/// π/2 = P0 + P1 + P2 + P3 (mpmath, 400 bits).
const PIO2: [f64; 4] = [
    f64::from_bits(0x3ff9_21fb_5444_2d18),
    f64::from_bits(0x3c91_a626_3314_5c07),
    f64::from_bits(0xb91f_1976_b7ed_8fbc),
    f64::from_bits(0x35b4_cf98_e804_177d),
];

#[inline]
fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd { hi: s, lo: (a - (s - bb)) + (b - bb) }
}

#[inline]
fn fast_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd { hi: s, lo: b - (s - a) }
}

#[inline]
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2^27 + 1
    let hi = c - (c - a);
    (hi, a - hi)
}

#[inline]
fn two_prod(a: f64, b: f64) -> Dd {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    Dd { hi: p, lo: ((ah * bh - p) + ah * bl + al * bh) + al * bl }
}

impl Dd {
    pub(crate) const fn new(x: f64) -> Self {
        Self { hi: x, lo: 0.0 }
    }
    fn add(self, b: Dd) -> Dd {
        let s = two_sum(self.hi, b.hi);
        let t = two_sum(self.lo, b.lo);
        let u = fast_two_sum(s.hi, s.lo + t.hi);
        fast_two_sum(u.hi, u.lo + t.lo)
    }
    fn neg(self) -> Dd {
        Dd { hi: -self.hi, lo: -self.lo }
    }
    fn sub(self, b: Dd) -> Dd {
        self.add(b.neg())
    }
    fn mul(self, b: Dd) -> Dd {
        let p = two_prod(self.hi, b.hi);
        fast_two_sum(p.hi, p.lo + (self.hi * b.lo + self.lo * b.hi))
    }
    fn mul_f(self, b: f64) -> Dd {
        let p = two_prod(self.hi, b);
        fast_two_sum(p.hi, p.lo + self.lo * b)
    }
    fn div(self, b: Dd) -> Dd {
        let q1 = self.hi / b.hi;
        let r = self.sub(b.mul_f(q1));
        let q2 = r.hi / b.hi;
        let r = r.sub(b.mul_f(q2));
        let q3 = r.hi / b.hi;
        fast_two_sum(q1, q2).add(Dd::new(q3))
    }
    fn sqrt(self) -> Dd {
        let s = libm::sqrt(self.hi);
        // One Newton step in dd: s + (a − s²)/(2s).
        let e = self.sub(two_prod(s, s));
        Dd::new(s).add(Dd::new(e.hi / (2.0 * s)))
    }
    /// The f64 nearest to hi + lo (the correctly rounded result, barring ties at 2⁻¹⁰⁶).
    pub(crate) fn round(self) -> f64 {
        self.hi + self.lo
    }
}

/// 1/n! as dd for n = 0..N.
fn inv_factorials<const N: usize>() -> [Dd; N] {
    let mut out = [Dd::new(1.0); N];
    let mut f = Dd::new(1.0);
    for (n, o) in out.iter_mut().enumerate().skip(1) {
        f = f.mul_f(n as f64); // n! is exact in f64 up to 22!, and in dd well beyond
        *o = Dd::new(1.0).div(f);
    }
    out
}

/// Σ c_i·x^i by Horner in dd.
fn horner(c: &[Dd], x: Dd) -> Dd {
    let mut s = c[c.len() - 1];
    for ci in c[..c.len() - 1].iter().rev() {
        s = s.mul(x).add(*ci);
    }
    s
}

/// Precomputed series coefficients.
pub(crate) struct Reference {
    inv_fact: [Dd; 32],
    /// (−1)ⁿ/(2n+1), n = 0..17 (atan series).
    atan_c: [Dd; 18],
}

impl Reference {
    pub(crate) fn new() -> Self {
        let atan_c = core::array::from_fn(|n| {
            let s = if n % 2 == 0 { 1.0 } else { -1.0 };
            Dd::new(s).div(Dd::new((2 * n + 1) as f64))
        });
        Self { inv_fact: inv_factorials::<32>(), atan_c }
    }

    /// eˣ for |x| ≤ 709 (normal results): x = k·ln 2 + r, e^r = (e^(r/256))^256 with a degree-10
    /// Taylor series for |r/256| ≤ 0.0014 (truncation < 2⁻¹¹⁵), then 2ᵏ.
    pub(crate) fn exp(&self, x: f64) -> Dd {
        let (e, k) = self.exp_scaled(x);
        let s = libm::scalbn(1.0, k);
        Dd { hi: e.hi * s, lo: e.lo * s }
    }

    /// (e^r, k) with eˣ = e^r·2ᵏ, |r| ≤ ln 2/2: the unscaled value keeps all its bits where 2ᵏ·lo
    /// would be subnormal (compare against it after scaling the tested value by 2⁻ᵏ, which is
    /// exact for a normal result).
    pub(crate) fn exp_scaled(&self, x: f64) -> (Dd, i32) {
        let k = libm::round(x / LN2[0]);
        let r = Dd::new(x).sub(two_prod(k, LN2[0])).sub(two_prod(k, LN2[1])).sub(Dd::new(k * LN2[2]));
        let r = r.mul_f(1.0 / 256.0);
        let mut e = horner(&self.inv_fact[..11], r);
        for _ in 0..8 {
            e = e.mul(e);
        }
        (e, k as i32)
    }

    /// x reduced by π/2: (n mod 4, r) with x = n·π/2 + r, |r| ≲ π/4, r in dd with π/2 to 212 bits
    /// (|x| < 2²⁰·π/2, so n·P0 is exactly a dd by TwoProduct).
    fn reduce_pio2(&self, x: f64) -> (i64, Dd) {
        let n = libm::round(x / PIO2[0]);
        let mut r = Dd::new(x);
        for &p in &PIO2[..3] {
            r = r.sub(two_prod(n, p));
        }
        r = r.sub(Dd::new(n * PIO2[3]));
        ((n as i64).rem_euclid(4), r)
    }

    /// (sin r, cos r) for |r| ≲ π/4: Taylor series to r³¹ and r³⁰ (truncation < 2⁻¹¹⁰).
    fn sin_cos_small(&self, r: Dd) -> (Dd, Dd) {
        let z = r.mul(r);
        let sc: [Dd; 16] = core::array::from_fn(|n| {
            let c = self.inv_fact[2 * n + 1];
            if n % 2 == 0 { c } else { c.neg() }
        });
        let cc: [Dd; 16] = core::array::from_fn(|n| {
            let c = self.inv_fact[2 * n];
            if n % 2 == 0 { c } else { c.neg() }
        });
        (horner(&sc, z).mul(r), horner(&cc, z))
    }

    /// (sin x, cos x) for |x| < 2²⁰·π/2.
    pub(crate) fn sin_cos(&self, x: f64) -> (Dd, Dd) {
        let (q, r) = self.reduce_pio2(x);
        let (s, c) = self.sin_cos_small(r);
        match q {
            0 => (s, c),
            1 => (c, s.neg()),
            2 => (s.neg(), c.neg()),
            _ => (c.neg(), s),
        }
    }

    /// atan x for finite x with |x| ≥ 2⁻⁵⁰⁰ (smaller: atan x = x to far below an ulp): for
    /// |x| > 1, π/2 − atan(1/|x|); then three halvings t → t/(1 + √(1 + t²)) to |t| ≤ tan(π/32)
    /// and the series Σ (−1)ⁿ t²ⁿ⁺¹/(2n+1) to n = 17 (truncation < 2⁻¹¹⁰).
    pub(crate) fn atan(&self, x: f64) -> Dd {
        let a = libm::fabs(x);
        if a >= 1.152_921_504_606_847e18 {
            // |x| ≥ 2⁶⁰: atan x = ±(π/2 − 1/|x| + O(|x|⁻³)), far below an ulp of the O term.
            let v = Dd { hi: PIO2[0], lo: PIO2[1] }.sub(Dd::new(1.0 / a));
            return if x < 0.0 { v.neg() } else { v };
        }
        let (mut t, big) = if a > 1.0 { (Dd::new(1.0).div(Dd::new(a)), true) } else { (Dd::new(a), false) };
        for _ in 0..3 {
            let s = Dd::new(1.0).add(t.mul(t)).sqrt();
            t = t.div(Dd::new(1.0).add(s));
        }
        let mut v = horner(&self.atan_c, t.mul(t)).mul(t).mul_f(8.0);
        if big {
            v = Dd { hi: PIO2[0], lo: PIO2[1] }.sub(v);
        }
        if x < 0.0 { v.neg() } else { v }
    }
}

/// The error of `got` against the dd value `r`, in units of the last place of the correctly
/// rounded value (ulp of a normal binade: 2^(e − 52)), and the distance in representable steps
/// between `got` and `r` rounded to f64 (0: correctly rounded; the tests require ≤ 1).
pub(crate) fn ulp_error(got: f64, r: Dd) -> (f64, u64) {
    let cr = r.round();
    let e = ((cr.to_bits() >> 52) & 0x7ff) as i32;
    let ulp = libm::scalbn(1.0, e.max(1) - 1075);
    let err = libm::fabs(Dd::new(got).sub(r).round()) / ulp;
    let steps = if got == cr {
        0
    } else if (got < 0.0) != (cr < 0.0) && got != 0.0 && cr != 0.0 {
        u64::MAX
    } else {
        got.to_bits().abs_diff(cr.to_bits())
    };
    (err, steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference itself against values known to ~10⁻³⁰ (mpmath, 400 bits) and against
    /// identities: it must be far more accurate than an ulp.
    #[test]
    fn reference_is_accurate() {
        let r = Reference::new();
        // e¹ = 2.71828182845904523536028747135266249775724709369995...
        let e = r.exp(1.0);
        assert_eq!(e.hi.to_bits(), 0x4005_bf0a_8b14_5769);
        assert!(libm::fabs(e.lo - 1.445_646_891_729_250_2e-16) < 1e-30, "{e:?}");
        // sin(1) = 0.841470984807896506652502321630298999622563060798371...
        let (s, c) = r.sin_cos(1.0);
        assert_eq!(s.hi.to_bits(), 0x3fea_ed54_8f09_0cee);
        assert!(libm::fabs(s.lo - 1.776_845_092_935_536e-18) < 1e-31, "{s:?}");
        let one = s.mul(s).add(c.mul(c)).sub(Dd::new(1.0));
        assert!(libm::fabs(one.hi) < 1e-30, "{one:?}");
        // atan(1) = π/4; tan(atan x) = x through sin/cos.
        let q = r.atan(1.0).mul_f(4.0).sub(Dd { hi: PIO2[0], lo: PIO2[1] }.mul_f(2.0));
        assert!(libm::fabs(q.hi) < 1e-30, "{q:?}");
        for x in [0.3, -2.5, 17.0, 1e-7, 123456.0] {
            let (s, c) = r.sin_cos_small(r.atan(x));
            let back = s.div(c).sub(Dd::new(x));
            // tan amplifies an error of atan x by 1 + x².
            assert!(libm::fabs(back.hi) < 1e-30 * (1.0 + x * x) * libm::fabs(x).max(1.0), "{x} {back:?}");
            let l = r.exp(x.min(300.0)).mul(r.exp(-x.min(300.0))).sub(Dd::new(1.0));
            assert!(libm::fabs(l.hi) < 1e-29, "{x} {l:?}");
        }
        // A multiple of π/2 reduced with all four parts: sin(2^20·π/2 rounded) is tiny but exact
        // relative to the remainder.
        let x = 1_647_099.0_f64;
        let (s, _) = r.sin_cos(x);
        let (s0, _) = libm::sincos(x);
        assert!(libm::fabs(s.round() - s0) <= 2.0 * f64::EPSILON * libm::fabs(s0).max(1e-300));
    }
}
