//! Classic fixed-step fourth-order Runge–Kutta (spec motor-control §1.4).
//!
//! The state is any type that can form `x + k·dx`; the order of floating-point operations is fixed,
//! so the result is bit-reproducible.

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

/// One RK4 step of size `h` from `(t, x)` for `ẋ = f(t, x)`:
/// x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄), accumulated in that fixed order.
#[inline]
pub fn rk4_step<S: OdeState>(x: &S, t: f64, h: f64, mut f: impl FnMut(f64, &S) -> S) -> S {
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &x.axpy(0.5 * h, &k1));
    let k3 = f(t + 0.5 * h, &x.axpy(0.5 * h, &k2));
    let k4 = f(t + h, &x.axpy(h, &k3));
    let h6 = h / 6.0;
    let h3 = h / 3.0;
    x.axpy(h6, &k1).axpy(h3, &k2).axpy(h3, &k3).axpy(h6, &k4)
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
}
