//! The ≤ 1 ulp tests of the own kernels against the double-double reference (`crate::dd`): every
//! kernel on ≥ 10⁷ inputs drawn over the ranges the simulator uses (and wider), plus the edge cases.
//! A result passes if it is the correctly rounded value or one of its two neighbours; each test also
//! pins the measured maximum error (in ulps of the correctly rounded value) below the figure quoted
//! in `docs/PERFORMANCE.md`, so a change that makes a kernel less accurate fails here.
//!
//! Run at opt-level 3 (`[profile.dev.package.fastlibm]` in the workspace manifest); the three
//! sweeps together take a few seconds.

extern crate std;
use super::*;
use crate::dd::{Reference, ulp_error};
use crate::testing::{Rng, SPECIAL_F64};
use std::vec::Vec;

/// Largest error seen and where, plus the number of checked inputs.
struct Worst {
    name: &'static str,
    err: f64,
    at: f64,
    n: u64,
}

impl Worst {
    fn new(name: &'static str) -> Self {
        Self { name, err: 0.0, at: 0.0, n: 0 }
    }
    fn check(&mut self, x: f64, got: f64, want: crate::dd::Dd) {
        let (err, steps) = ulp_error(got, want);
        assert!(
            steps <= 1,
            "{}({x:e} = {:#018x}) = {got:e}: {steps} steps from the correctly rounded {:e} ({err} ulp)",
            self.name,
            x.to_bits(),
            want.round()
        );
        if err > self.err {
            self.err = err;
            self.at = x;
        }
        self.n += 1;
    }
    fn report(&self, bound: f64) {
        std::eprintln!(
            "{}: {} inputs, max error {:.4} ulp at x = {:e}",
            self.name,
            self.n,
            self.err,
            self.at
        );
        assert!(self.err < bound, "{}: max error {} ulp, documented < {bound}", self.name, self.err);
    }
}

fn neighbours(x: f64, k: i64) -> impl Iterator<Item = f64> {
    (-k..=k).map(move |d| f64::from_bits((x.to_bits() as i64 + d) as u64))
}

// ------------------------------------------------------------------------------------- exp

fn exp_inputs(n: usize) -> Vec<f64> {
    let mut rng = Rng(0xe4_0001);
    let mut v: Vec<f64> = (0..n)
        .map(|i| match i % 10 {
            // The DTNC's pre-activations (|n| of a few tens at most).
            0..=3 => 50.0 * (2.0 * rng.unit() - 1.0),
            4..=6 => EXP_RANGE * (2.0 * rng.unit() - 1.0),
            _ => rng.sign() * libm::exp2(-60.0 + 69.4 * rng.unit()),
        })
        .collect();
    // Edge cases: ±0, tiny and subnormal, every rounding boundary of k ((j + ½)·ln 2) ± 4 ulp,
    // the range bound.
    for s in [0.0, f64::from_bits(1), f64::MIN_POSITIVE, 1e-300, 2.0f64.powi(-28), 2.0f64.powi(-54)] {
        v.extend([s, -s]);
    }
    for j in -1021..=1021 {
        let b = (j as f64 + 0.5) * core::f64::consts::LN_2;
        if libm::fabs(b) < EXP_RANGE {
            v.extend(neighbours(b, 4));
        }
    }
    v.extend(neighbours(EXP_RANGE, 4).map(|x| -x));
    v.extend(neighbours(f64::from_bits(EXP_RANGE.to_bits() - 5), 4));
    v
}

#[test]
fn exp_is_within_one_ulp_on_10m_inputs() {
    let r = Reference::new();
    let mut worst = Worst::new("exp");
    let xs = exp_inputs(10_000_000);
    for ch in xs.chunks(10) {
        // The lane version (the DTNC's ten neurons) and the scalar one must agree bit for bit.
        let mut a = [0.0; 10];
        a[..ch.len()].copy_from_slice(ch);
        let lanes = exp_lanes(a);
        for (i, &x) in ch.iter().enumerate() {
            let y = exp(x);
            assert_eq!(y.to_bits(), lanes[i].to_bits(), "exp lanes vs scalar at {x:e}");
            if libm::fabs(x) < EXP_RANGE {
                let (e, k) = r.exp_scaled(x);
                worst.check(x, libm::scalbn(y, -k), e);
            }
        }
    }
    worst.report(0.7);
    assert!(worst.n >= 10_000_000, "{}", worst.n);
}

#[test]
fn exp_outside_its_range_is_libm() {
    let mut v: Vec<f64> = SPECIAL_F64.iter().flat_map(|&s| [s, -s]).collect();
    v.extend([708.0, 709.0, 709.78, 710.0, -708.5, -745.0, -745.2, -800.0, 1e10]);
    for x in v {
        if x.is_nan() || libm::fabs(x) >= EXP_RANGE {
            assert_eq!(exp(x).to_bits(), libm::exp(x).to_bits(), "{x:e}");
            assert_eq!(exp_lanes([x, 0.5, -1.0])[0].to_bits(), libm::exp(x).to_bits());
        }
    }
    assert_eq!(exp(0.0), 1.0);
    assert_eq!(exp(-0.0), 1.0);
    // e¹ lies 0.33 ulp below one double and 0.35 ulp above the other: either is within 1 ulp.
    assert!(exp(1.0).to_bits().abs_diff(core::f64::consts::E.to_bits()) <= 1);
}

// --------------------------------------------------------------------------------- sin/cos

fn trig_inputs(n: usize) -> Vec<f64> {
    let mut rng = Rng(0x51_0002);
    let mut v: Vec<f64> = (0..n)
        .map(|i| match i % 10 {
            // Wrapped angles and the reduced Magic-Formula arguments.
            0..=3 => 8.0 * (2.0 * rng.unit() - 1.0),
            // Unwrapped electrical angles of long runs.
            4..=6 => 2e4 * (2.0 * rng.unit() - 1.0),
            _ => rng.sign() * libm::exp2(-35.0 + 55.0 * rng.unit()),
        })
        .collect();
    // Edge cases: the double nearest to each multiple n·π/2 up to 2¹⁷ (the worst cancellation in
    // the reduction) and its neighbours; ±0, tiny, subnormal; the range ends.
    for k in 1..=(1 << 17) {
        let x = (k as f64 * core::f64::consts::FRAC_PI_2) + k as f64 * 6.123_233_995_736_766e-17;
        for y in neighbours(x, 1) {
            v.extend([y, -y]);
        }
    }
    for s in [0.0, f64::from_bits(1), f64::MIN_POSITIVE, 1e-300, 1e-9] {
        v.extend([s, -s]);
    }
    v.extend(neighbours(TRIG_TINY, 4));
    v.extend(neighbours(f64::from_bits(TRIG_RANGE.to_bits() - 5), 4));
    v
}

#[test]
fn sin_cos_are_within_one_ulp_on_10m_inputs() {
    let r = Reference::new();
    let (mut ws, mut wc) = (Worst::new("sin"), Worst::new("cos"));
    for x in trig_inputs(9_400_000) {
        let (s, c) = sin_cos(x);
        if libm::fabs(x) < 1e-200 {
            // sin x = x and cos x = 1 far below an ulp (the dd reference underflows there).
            assert_eq!((s.to_bits(), c), (x.to_bits(), 1.0), "{x:e}");
            continue;
        }
        let (rs, rc) = r.sin_cos(x);
        ws.check(x, s, rs);
        wc.check(x, c, rc);
    }
    ws.report(0.8);
    wc.report(0.8);
    assert!(ws.n >= 10_000_000);
}

#[test]
fn sin_cos_outside_their_range_are_libm() {
    let mut v: Vec<f64> = SPECIAL_F64.iter().flat_map(|&s| [s, -s]).collect();
    v.extend([TRIG_RANGE, 2e6, -1e7, 1e300]);
    for x in v {
        if x.is_nan() || libm::fabs(x) >= TRIG_RANGE {
            let (s, c) = sin_cos(x);
            let (ls, lc) = libm::sincos(x);
            assert_eq!((s.to_bits(), c.to_bits()), (ls.to_bits(), lc.to_bits()), "{x:e}");
        }
    }
    assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
}

// ------------------------------------------------------------------------------------ atan

fn atan_inputs(n: usize) -> Vec<f64> {
    let mut rng = Rng(0xa7_0003);
    let mut v: Vec<f64> = (0..n)
        .map(|i| match i % 10 {
            // Slip ratios and slip angles, Magic-Formula arguments.
            0..=2 => 0.5 * (2.0 * rng.unit() - 1.0),
            3..=5 => 4.0 * (2.0 * rng.unit() - 1.0),
            6..=8 => rng.sign() * libm::exp2(-40.0 + 110.0 * rng.unit()),
            _ => {
                let x = f64::from_bits(rng.next());
                if x.is_finite() { x } else { 1.0 }
            }
        })
        .collect();
    for th in [0.4375, 0.6875, 1.1875, 2.4375, 1.0, 2.0f64.powi(-27), 2.0f64.powi(66)] {
        for y in neighbours(th, 16) {
            v.extend([y, -y]);
        }
    }
    for s in [0.0, f64::from_bits(1), f64::MIN_POSITIVE, f64::MAX, 1e300] {
        v.extend([s, -s]);
    }
    v
}

#[test]
fn atan_is_within_one_ulp_on_10m_inputs() {
    let r = Reference::new();
    let mut worst = Worst::new("atan");
    let xs = atan_inputs(10_300_000);
    for ch in xs.chunks(4) {
        let mut a = [0.0; 4];
        a[..ch.len()].copy_from_slice(ch);
        let lanes = atan_lanes(a);
        for (i, &x) in ch.iter().enumerate() {
            let y = atan(x);
            assert_eq!(y.to_bits(), lanes[i].to_bits(), "atan lanes vs scalar at {x:e}");
            if libm::fabs(x) < 1e-150 {
                assert_eq!(y.to_bits(), x.to_bits(), "{x:e}");
                continue;
            }
            worst.check(x, y, r.atan(x));
        }
    }
    worst.report(0.85);
    // (|x| < 1e-150, a quarter of the arbitrary bit patterns, are checked to be x itself above.)
    assert!(worst.n >= 10_000_000, "{}", worst.n);
}

#[test]
fn atan_special_values() {
    let pio2 = core::f64::consts::FRAC_PI_2;
    assert_eq!(atan(f64::INFINITY), pio2);
    assert_eq!(atan(f64::NEG_INFINITY), -pio2);
    assert_eq!(atan(-0.0).to_bits(), (-0.0f64).to_bits());
    assert!(atan(f64::NAN).is_nan());
    assert_eq!(atan(1.0), core::f64::consts::FRAC_PI_4);
}
