//! Fixed-step Runge–Kutta: the classic fourth-order method (spec motor-control §1.4, spec vehicle
//! §7) and Butcher's seven-stage sixth-order method ([`rk6_step`], an option of the `fast`
//! integration scheme, spec motor-control Decision "Plant integration (v1.2)").
//!
//! The state is any type that can form `x + k·dx` ([`OdeState`]). The order of floating-point
//! operations is fixed — k₁, k₂, k₃, k₄, then x.axpy(h/6, k₁).axpy(h/3, k₂).axpy(h/3, k₃)
//! .axpy(h/6, k₄) — so the result is bit-reproducible. Time t and the step h are in s.

/// A state vector for [`rk4_step`]: `axpy(k, d)` returns `self + k·d` component-wise.
pub trait OdeState: Copy {
    /// `self + k·d`.
    fn axpy(&self, k: f64, d: &Self) -> Self;
}

impl OdeState for f64 {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        *self + k * *d
    }
}

impl<S: OdeState, const N: usize> OdeState for [S; N] {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        core::array::from_fn(|i| self[i].axpy(k, &d[i]))
    }
}

/// One RK4 step of size `h` [s] from `(t, x)` for `ẋ = f(t, x)`:
/// x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄), accumulated in that fixed order (module doc).
#[inline]
pub fn rk4_step<S: OdeState>(x: &S, t: f64, h: f64, mut f: impl FnMut(f64, &S) -> S) -> S {
    let k1 = f(t, x);
    rk4_step_from_k1(x, t, h, &k1, f)
}

/// [`rk4_step`] with the first stage k₁ = f(t, x) already evaluated by the caller (e.g. together
/// with diagnostics that only the first stage needs); `f` then gives k₂, k₃, k₄. Bit for bit the
/// same as [`rk4_step`] when `k1` is `f(t, x)`.
#[inline]
pub fn rk4_step_from_k1<S: OdeState>(x: &S, t: f64, h: f64, k1: &S, mut f: impl FnMut(f64, &S) -> S) -> S {
    let k2 = f(t + 0.5 * h, &x.axpy(0.5 * h, k1));
    let k3 = f(t + 0.5 * h, &x.axpy(0.5 * h, &k2));
    let k4 = f(t + h, &x.axpy(h, &k3));
    let h6 = h / 6.0;
    let h3 = h / 3.0;
    x.axpy(h6, k1).axpy(h3, &k2).axpy(h3, &k3).axpy(h6, &k4)
}

/// One step of Butcher's seven-stage, sixth-order Runge–Kutta method (J. C. Butcher, "On
/// Runge–Kutta processes of high order", J. Austral. Math. Soc. 4, 1964; rational tableau):
///
/// | c | a |
/// |---|---|
/// | 1/3 | 1/3 |
/// | 2/3 | 0, 2/3 |
/// | 1/3 | 1/12, 1/3, −1/12 |
/// | 1/2 | −1/16, 9/8, −3/16, −3/8 |
/// | 1/2 | 0, 9/8, −3/8, −3/4, 1/2 |
/// | 1 | 9/44, −9/11, 63/44, 18/11, 0, −16/11 |
///
/// b = (11/120, 0, 27/40, 27/40, −4/15, −4/15, 11/120). Stage i is x.axpy(h·a_i1, k₁).axpy(h·a_i2,
/// k₂)… in that order, skipping the zero entries, and the result x.axpy(h·b₁, k₁).axpy(h·b₃, k₃)…
/// likewise: a fixed order, bit-reproducible. Its local error is O(h⁷): halving h divides the
/// global error by ≈ 64 (tested), where RK4's falls by 16, so one step of it replaces several
/// RK4 sub-steps at a smaller error for seven right-hand sides.
#[inline]
pub fn rk6_step<S: OdeState>(x: &S, t: f64, h: f64, mut f: impl FnMut(f64, &S) -> S) -> S {
    let k1 = f(t, x);
    let k2 = f(t + h * (1.0 / 3.0), &x.axpy(h * (1.0 / 3.0), &k1));
    let k3 = f(t + h * (2.0 / 3.0), &x.axpy(h * (2.0 / 3.0), &k2));
    let x4 = x.axpy(h * (1.0 / 12.0), &k1).axpy(h * (1.0 / 3.0), &k2).axpy(h * (-1.0 / 12.0), &k3);
    let k4 = f(t + h * (1.0 / 3.0), &x4);
    let x5 = x
        .axpy(h * (-1.0 / 16.0), &k1)
        .axpy(h * (9.0 / 8.0), &k2)
        .axpy(h * (-3.0 / 16.0), &k3)
        .axpy(h * (-3.0 / 8.0), &k4);
    let k5 = f(t + h * 0.5, &x5);
    let x6 = x
        .axpy(h * (9.0 / 8.0), &k2)
        .axpy(h * (-3.0 / 8.0), &k3)
        .axpy(h * (-3.0 / 4.0), &k4)
        .axpy(h * 0.5, &k5);
    let k6 = f(t + h * 0.5, &x6);
    let x7 = x
        .axpy(h * (9.0 / 44.0), &k1)
        .axpy(h * (-9.0 / 11.0), &k2)
        .axpy(h * (63.0 / 44.0), &k3)
        .axpy(h * (18.0 / 11.0), &k4)
        .axpy(h * (-16.0 / 11.0), &k6);
    let k7 = f(t + h, &x7);
    x.axpy(h * (11.0 / 120.0), &k1)
        .axpy(h * (27.0 / 40.0), &k3)
        .axpy(h * (27.0 / 40.0), &k4)
        .axpy(h * (-4.0 / 15.0), &k5)
        .axpy(h * (-4.0 / 15.0), &k6)
        .axpy(h * (11.0 / 120.0), &k7)
}

/// A fixed-step Runge–Kutta method of this module, chosen at run time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RkMethod {
    /// [`rk4_step`].
    #[default]
    Rk4,
    /// [`rk6_step`].
    Rk6,
}

impl RkMethod {
    /// One step of this method (bit for bit [`rk4_step`] or [`rk6_step`]).
    #[inline]
    pub fn step<S: OdeState>(self, x: &S, t: f64, h: f64, f: impl FnMut(f64, &S) -> S) -> S {
        match self {
            Self::Rk4 => rk4_step(x, t, h, f),
            Self::Rk6 => rk6_step(x, t, h, f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Butcher's tableau is of order 6 on a nonlinear, non-autonomous system (a driven pendulum
    /// with a quadrature): the global error over [0, 2] falls by ≈ 64 per halving of h, against a
    /// reference of 2 560 steps (its truncation error ≈ 1e-19, its rounding ≈ 1e-15: below 0.1 %
    /// of the smallest error compared).
    #[test]
    fn rk6_is_sixth_order_on_a_nonlinear_system() {
        let f = |t: f64, y: &[f64; 3]| [y[1], -libm::sin(y[0]) + 0.3 * libm::cos(t), y[0] * y[1]];
        let solve = |n: u32| {
            let h = 2.0 / f64::from(n);
            let mut y = [0.5, 0.0, 0.0];
            for k in 0..n {
                y = rk6_step(&y, f64::from(k) * h, h, f);
            }
            y
        };
        let reference = solve(2_560);
        let err = |n| solve(n).iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let (e10, e20, e40) = (err(10), err(20), err(40));
        // The same problem in 40-digit arithmetic (mpmath) gives 1.2247e-8, 1.8469e-10, 2.8238e-12.
        assert!((e10 / 1.2247e-8 - 1.0).abs() < 1e-3, "{e10:e}");
        for (ratio, what) in [(e10 / e20, "10 → 20"), (e20 / e40, "20 → 40")] {
            assert!((60.0..70.0).contains(&ratio), "{what}: error ratio {ratio}");
        }
    }

    #[test]
    fn rk6_quadrature_is_exact_to_degree_5_and_not_6() {
        // ẋ = (j + 1) tʲ, x(0) = 0, one step of h = 1: x(1) = 1 exactly for j ≤ 5 (Σ b c^j =
        // 1/(j + 1), order 6); for j = 6 the weights give 7 · 31/216 ≠ 1.
        for j in 0..=5 {
            let x = rk6_step(&0.0, 0.0, 1.0, |t, _| f64::from(j + 1) * libm::pow(t, f64::from(j)));
            assert!((x - 1.0).abs() < 4.0 * f64::EPSILON, "degree {j}: {x}");
        }
        let y = rk6_step(&0.0, 0.0, 1.0, |t, _| 7.0 * libm::pow(t, 6.0));
        assert!((y - 7.0 * 31.0 / 216.0).abs() < 4.0 * f64::EPSILON, "degree 6: {y}");
    }

    #[test]
    fn fourth_order_on_exponential() {
        // ẋ = −x, exact e^{−1}; halving h cuts the error by ≈ 16.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = 1.0;
            for k in 0..n {
                x = rk4_step(&x, k as f64 * h, h, |_, x| -x);
            }
            (x - libm::exp(-1.0)).abs()
        };
        let ratio = err(10) / err(20);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    #[test]
    fn caller_computed_first_stage_gives_the_same_bits() {
        let f = |t: f64, x: &[f64; 2]| [x[1], -x[0] + 0.1 * t];
        let x = [0.3, -1.2];
        let a = rk4_step(&x, 0.7, 1e-3, f);
        let b = rk4_step_from_k1(&x, 0.7, 1e-3, &f(0.7, &x), f);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
    }
}
