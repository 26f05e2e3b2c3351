//! Classic fixed-step fourth-order Runge–Kutta (spec motor-control §1.4, spec vehicle §7).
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

#[cfg(test)]
mod tests {
    use super::*;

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
