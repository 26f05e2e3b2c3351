//! Reference frames and the amplitude-invariant Clarke/Park transforms (spec motor-control §0).
//!
//! With these transforms a space vector's magnitude equals the phase **peak** value and power is
//! P = (3/2)(v_α i_α + v_β i_β).

use crate::math::Real;
use serde::{Deserialize, Serialize};

/// Three phase quantities (a, b, c).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Abc<T> {
    /// Phase a.
    pub a: T,
    /// Phase b.
    pub b: T,
    /// Phase c.
    pub c: T,
}

/// A stationary-frame space vector (α on phase a's axis, β leading by 90°).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AlphaBeta<T> {
    /// α component.
    pub alpha: T,
    /// β component.
    pub beta: T,
}

/// A rotor-frame space vector (d on the magnet north axis, q leading d by 90° electrical).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Dq<T> {
    /// d component.
    pub d: T,
    /// q component.
    pub q: T,
}

impl<T: Real> AlphaBeta<T> {
    /// Constructs a vector.
    #[inline]
    pub const fn new(alpha: T, beta: T) -> Self {
        Self { alpha, beta }
    }
    /// The zero vector.
    pub const ZERO: Self = Self { alpha: T::ZERO, beta: T::ZERO };
    /// Magnitude √(α² + β²).
    #[inline]
    pub fn norm(self) -> T {
        self.alpha.hypot2(self.beta)
    }
    /// Angle atan2(β, α) in (−π, π].
    #[inline]
    pub fn angle(self) -> T {
        self.beta.atan2(self.alpha)
    }
    /// Cross product α₁β₂ − β₁α₂ (the torque kernel of spec §3.2).
    #[inline]
    pub fn cross(self, other: Self) -> T {
        self.alpha * other.beta - self.beta * other.alpha
    }
    /// Dot product.
    #[inline]
    pub fn dot(self, other: Self) -> T {
        self.alpha * other.alpha + self.beta * other.beta
    }
    /// Park transform with precomputed (sin θ_e, cos θ_e): x_d = x_α cos + x_β sin, x_q = −x_α sin + x_β cos.
    #[inline]
    pub fn to_dq(self, sin: T, cos: T) -> Dq<T> {
        Dq { d: self.alpha * cos + self.beta * sin, q: -self.alpha * sin + self.beta * cos }
    }
    /// Inverse Clarke: x_a = x_α, x_b = −x_α/2 + (√3/2)x_β, x_c = −x_α/2 − (√3/2)x_β.
    #[inline]
    pub fn to_abc(self) -> Abc<T> {
        let h = T::from_f64(0.866_025_403_784_438_6);
        let a = self.alpha;
        Abc { a, b: -T::HALF * a + h * self.beta, c: -T::HALF * a - h * self.beta }
    }
}

impl<T: Real> core::ops::Add for AlphaBeta<T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self { alpha: self.alpha + o.alpha, beta: self.beta + o.beta }
    }
}

impl<T: Real> core::ops::Sub for AlphaBeta<T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self { alpha: self.alpha - o.alpha, beta: self.beta - o.beta }
    }
}

impl<T: Real> core::ops::Mul<T> for AlphaBeta<T> {
    type Output = Self;
    #[inline]
    fn mul(self, k: T) -> Self {
        Self { alpha: self.alpha * k, beta: self.beta * k }
    }
}

impl<T: Real> Dq<T> {
    /// Constructs a vector.
    #[inline]
    pub const fn new(d: T, q: T) -> Self {
        Self { d, q }
    }
    /// Magnitude √(d² + q²).
    #[inline]
    pub fn norm(self) -> T {
        self.d.hypot2(self.q)
    }
    /// Inverse Park with precomputed (sin θ_e, cos θ_e): x_α = x_d cos − x_q sin, x_β = x_d sin + x_q cos.
    #[inline]
    pub fn to_alpha_beta(self, sin: T, cos: T) -> AlphaBeta<T> {
        AlphaBeta { alpha: self.d * cos - self.q * sin, beta: self.d * sin + self.q * cos }
    }
}

impl<T: Real> Abc<T> {
    /// Amplitude-invariant Clarke: x_α = (2/3)(x_a − x_b/2 − x_c/2), x_β = (x_b − x_c)/√3.
    #[inline]
    pub fn to_alpha_beta(self) -> AlphaBeta<T> {
        let two_thirds = T::from_f64(2.0 / 3.0);
        let inv_sqrt3 = T::from_f64(0.577_350_269_189_625_8);
        AlphaBeta {
            alpha: two_thirds * (self.a - T::HALF * self.b - T::HALF * self.c),
            beta: (self.b - self.c) * inv_sqrt3,
        }
    }
}

/// Park transform of an αβ vector by angle θ_e (one sin/cos).
#[inline]
pub fn park<T: Real>(x: AlphaBeta<T>, theta_elec: T) -> Dq<T> {
    let (s, c) = theta_elec.sin_cos();
    x.to_dq(s, c)
}

/// Inverse Park of a dq vector by angle θ_e (one sin/cos).
#[inline]
pub fn inv_park<T: Real>(x: Dq<T>, theta_elec: T) -> AlphaBeta<T> {
    let (s, c) = theta_elec.sin_cos();
    x.to_alpha_beta(s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clarke_round_trip_and_peak_amplitude() {
        // A balanced set of peak 10: |αβ| = 10 (amplitude invariance).
        for k in 0..12 {
            let th = k as f64 * 0.5;
            let abc = Abc {
                a: 10.0 * Real::cos(th),
                b: 10.0 * Real::cos(th - 2.0943951023931953),
                c: 10.0 * Real::cos(th + 2.0943951023931953),
            };
            let ab = abc.to_alpha_beta();
            assert!((ab.norm() - 10.0).abs() < 1e-12);
            let back = ab.to_abc();
            assert!((back.a - abc.a).abs() < 1e-12 && (back.b - abc.b).abs() < 1e-12);
            assert!((back.a + back.b + back.c).abs() < 1e-12);
        }
    }

    #[test]
    fn park_round_trip() {
        let x = AlphaBeta::new(3.0, -4.0);
        for k in 0..10 {
            let th = k as f64 * 0.7;
            let dq = park(x, th);
            let y = inv_park(dq, th);
            assert!((x.alpha - y.alpha).abs() < 1e-12 && (x.beta - y.beta).abs() < 1e-12);
            assert!((dq.norm() - 5.0).abs() < 1e-12);
        }
        // d axis aligned with θ: a vector at angle θ has q = 0.
        let dq = park(AlphaBeta::new(Real::cos(0.3), Real::sin(0.3)), 0.3);
        assert!((dq.d - 1.0).abs() < 1e-15 && dq.q.abs() < 1e-15);
    }
}
