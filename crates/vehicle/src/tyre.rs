//! Tyre forces (spec vehicle §3.1–§3.3): longitudinal Magic Formula (or Burckhardt), linear
//! lateral force, friction-circle combination.
//!
//! Forces are in the wheel's own frame: F_x along the wheel heading (+ traction), F_y to the
//! wheel's left (spec vehicle §0.1).

use crate::params::Params;
use numerics::gateway as math;
use serde::{Deserialize, Serialize};

/// Longitudinal tyre law (spec vehicle §3.1, Decision 4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LongitudinalTyre {
    /// Pacejka Magic Formula, dry tarmac B = 10, C = 1.9, D = μ, E = 0.97. Default.
    #[default]
    MagicFormula,
    /// Burckhardt dry asphalt μ(κ) = sgn κ (c1(1 − e^(−c2|κ|)) − c3|κ|) (not scaled by μ).
    Burckhardt,
    /// F_x = 0: free rolling, for the §8 constant-speed harness.
    FreeRolling,
}

/// Magic-Formula friction coefficient μ_x(κ) = D sin(C atan(Bκ − E(Bκ − atan Bκ))) [-]
/// (spec vehicle §3.1); odd in κ, slip stiffness B·C·D at κ = 0.
#[inline]
pub fn magic_formula(b: f64, c: f64, d: f64, e: f64, kappa: f64) -> f64 {
    let bk = b * kappa;
    d * math::sin(c * math::atan(bk - e * (bk - math::atan(bk))))
}

/// Burckhardt friction coefficient μ_x(κ) = sgn κ (c1(1 − e^(−c2|κ|)) − c3|κ|) [-]
/// (spec vehicle §3.1).
#[inline]
pub fn burckhardt(c1: f64, c2: f64, c3: f64, kappa: f64) -> f64 {
    let a = math::abs(kappa);
    math::signum0(kappa) * (c1 * (1.0 - math::exp(-c2 * a)) - c3 * a)
}

/// Pure-slip longitudinal force F_x0 = F_z·μ_x(κ) [N] for slip ratio `kappa` [-] and normal load
/// `fz` [N] (spec vehicle §3.1).
#[inline]
pub fn longitudinal_force(p: &Params, kappa: f64, fz: f64) -> f64 {
    match p.longitudinal_tyre {
        LongitudinalTyre::MagicFormula => fz * magic_formula(p.mf_b, p.mf_c, p.friction_coeff, p.mf_e, kappa),
        LongitudinalTyre::Burckhardt => {
            fz * burckhardt(p.burckhardt_c1, p.burckhardt_c2, p.burckhardt_c3, kappa)
        }
        LongitudinalTyre::FreeRolling => 0.0,
    }
}

/// Longitudinal slip stiffness at κ = 0 per unit load, dF_x/dκ / F_z [-] (spec vehicle §2.4:
/// C_κ = B·C·D·F_z for the MF, c1·c2 − c3 for Burckhardt).
pub fn slip_stiffness_per_load(p: &Params) -> f64 {
    match p.longitudinal_tyre {
        LongitudinalTyre::MagicFormula => p.mf_b * p.mf_c * p.friction_coeff,
        LongitudinalTyre::Burckhardt => p.burckhardt_c1 * p.burckhardt_c2 - p.burckhardt_c3,
        LongitudinalTyre::FreeRolling => 0.0,
    }
}

/// Linear lateral force F_y0 = C_α·α [N] for slip angle `alpha` [rad] (spec vehicle §3.2, with
/// α = δ − β so that F_y = +C_α α).
#[inline]
pub fn lateral_force(cornering_stiffness_npr: f64, alpha: f64) -> f64 {
    cornering_stiffness_npr * alpha
}

/// Tyre forces after the friction circle (spec vehicle §3.3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CombinedForce {
    /// Longitudinal force F_x [N].
    pub fx_n: f64,
    /// Lateral force F_y [N].
    pub fy_n: f64,
    /// Friction utilisation ρ = |F_0|/(μ F_z) before saturation [-] (1 when F_z = 0 and F_0 ≠ 0).
    pub friction_use: f64,
}

/// Friction circle (spec vehicle §3.3): ρ = √(F_x0² + F_y0²)/(μ F_z); if ρ > 1 both components are
/// divided by ρ; if F_z ≤ 0 both are 0. Forces in N, `mu` [-].
#[inline]
pub fn friction_circle(mu: f64, fz: f64, fx0: f64, fy0: f64) -> CombinedForce {
    let mag = math::sqrt(fx0 * fx0 + fy0 * fy0);
    if fz <= 0.0 {
        let rho = if mag > 0.0 { 1.0 } else { 0.0 };
        return CombinedForce { fx_n: 0.0, fy_n: 0.0, friction_use: rho };
    }
    let rho = mag / (mu * fz);
    if rho > 1.0 {
        CombinedForce { fx_n: fx0 / rho, fy_n: fy0 / rho, friction_use: rho }
    } else {
        CombinedForce { fx_n: fx0, fy_n: fy0, friction_use: rho }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn magic_formula_is_odd_and_stiffness_is_bcd() {
        let p = Params::paper();
        for k in 1..50 {
            let x = k as f64 * 0.01;
            assert_eq!(magic_formula(10.0, 1.9, 1.0, 0.97, -x), -magic_formula(10.0, 1.9, 1.0, 0.97, x));
        }
        let h = 1e-7;
        let s = (longitudinal_force(&p, h, 1.0) - longitudinal_force(&p, -h, 1.0)) / (2.0 * h);
        assert!((s - 19.0).abs() < 1e-6, "{s}");
        assert_eq!(slip_stiffness_per_load(&p), 19.0);
    }

    #[test]
    fn burckhardt_stiffness() {
        let h = 1e-8;
        let s = (burckhardt(1.2801, 23.99, 0.52, h) - burckhardt(1.2801, 23.99, 0.52, -h)) / (2.0 * h);
        assert!((s - (1.2801 * 23.99 - 0.52)).abs() < 1e-4, "{s}");
        assert_eq!(burckhardt(1.0, 1.0, 1.0, 0.0), 0.0);
    }
}
