//! The plant integration scheme, an engine setting of every scenario (spec motor-control Decision
//! "Plant integration (v1.2)", vehicle Decision 11): `[integrator] scheme = "reference" | "fast"`.
//!
//! * `reference` is the v1.1 scheme: N_sub = `control.n_sub` RK4 sub-steps per control period,
//!   every RK4 stage rotates the held stationary-frame voltage with its own sin/cos of p·θ_m, and in
//!   Test 2 the whole coupled motor + vehicle state is advanced on the sub-step h. Its digests are
//!   pinned in `tests/digests.rs`.
//! * `fast` (the default) takes one sin/cos of θ_e per control period (the one the controller's
//!   sample needs anyway) and rotates every RK4 stage's voltage by **angle addition** with the
//!   small angle φ = p·(θ_m − θ_m,k) travelled since the period start ([`pmsm::small_sin_cos`],
//!   Taylor polynomials, plain IEEE arithmetic). In Test 2 it is multirate: the wheel, tyre and body
//!   state moves on its own RK4 step H = `vehicle_periods`·T_s ≤ 1e-4 s with the motors' electrical
//!   states sub-stepped inside (see `test2::multirate`). Its f64 eˣ (the DTNC's logsig) and atan (the
//!   tyre model's slip angles and Magic Formula) are the project's own kernels
//!   ([`IntegratorConfig::kernels`], `fastlibm::own`: ≤ 1 ulp of the correctly rounded value, not
//!   libm's bits). `docs/PERFORMANCE.md` holds its accuracy
//!   study against `reference`; `tests/integrator.rs` pins it.

use crate::error::{Result, config_err};
use numerics::Kernels;
use serde::{Deserialize, Serialize};

/// Which plant integrator a scenario runs (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// One sin/cos per period, rotations by angle addition; Test 2 multirate. Default.
    #[default]
    Fast,
    /// The v1.1 scheme (every stage its own sin/cos, Test 2 fully coupled on h).
    Reference,
}

impl Scheme {
    /// Name as written in TOML.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fast => "fast",
            Self::Reference => "reference",
        }
    }
}

/// The Runge–Kutta method of the machines' sub-steps in the `fast` scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The classic fourth-order method (four stages), the default.
    #[default]
    Rk4,
    /// Butcher's sixth-order method (seven stages, `numerics::rk6_step`): one sub-step per
    /// period is more accurate than four of RK4 at under half the right-hand sides. Test 1 and
    /// the open loop: the periods of a held switch state and the PWM periods (one step per
    /// piece between switching instants); refused with the non-ideal inverter and the DC link,
    /// whose plants are RK4's.
    Rk6,
}

impl Method {
    /// The integrator itself.
    pub fn rk(self) -> numerics::RkMethod {
        match self {
            Self::Rk4 => numerics::RkMethod::Rk4,
            Self::Rk6 => numerics::RkMethod::Rk6,
        }
    }

    /// Name as written in TOML.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk4 => "rk4",
            Self::Rk6 => "rk6",
        }
    }
}

/// Largest vehicle step H of the multirate scheme [s] (vehicle Decision 11).
pub const MAX_VEHICLE_STEP_S: f64 = 1e-4;

/// `[integrator]` of every scenario (Test 1, Test 2, open loop).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// `fast` (default) or `reference` (module docs).
    pub scheme: Scheme,
    /// `fast` scheme: sub-steps of the machines per control period, each one step of `method`
    /// (RK4 by default). Default 4 in Test 1 and in
    /// the open loop (h = 5 µs at 20 µs, as `reference`: the angle-addition plant stays within
    /// 1e-8 A of a converged solution up to Ω = 400 rad/s, where 3 sub-steps reach 1.02e-8 A),
    /// 2 in Test 2 (h = 10 µs: open-loop current error 6.7e-10 A on the reference CSV case,
    /// ≤ 9.3e-9 A on our cases up to Ω = 200 rad/s, 2.9 times Test 2-HS's motor speed of 68 rad/s;
    /// 1 sub-step reaches 1.6e-8 A at 68 rad/s); `docs/PERFORMANCE.md`. The `reference` scheme
    /// takes `control.n_sub` (4).
    pub n_sub: u32,
    /// `fast` scheme: the method of those sub-steps, `"rk4"` (default) or `"rk6"` ([`Method`];
    /// Test 1 and the open loop only). Ignored by `reference`, which is RK4.
    pub method: Method,
    /// Test 2, `fast` scheme: the vehicle step H in whole control periods, H = n·T_s ≤ 1e-4 s
    /// (vehicle Decision 11). Default 5 (H = 100 µs at T_s = 20 µs). Ignored by `reference` and by
    /// the single-motor scenarios.
    pub vehicle_periods: u32,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self { scheme: Scheme::Fast, n_sub: 4, method: Method::Rk4, vehicle_periods: 5 }
    }
}

impl IntegratorConfig {
    /// The `reference` scheme.
    pub fn reference() -> Self {
        Self { scheme: Scheme::Reference, ..Self::default() }
    }

    /// Test 2's default: the `fast` scheme with two machine sub-steps per period.
    pub fn test2_default() -> Self {
        Self { n_sub: 2, ..Self::default() }
    }

    /// Machine sub-steps per control period in force: `n_sub` (`fast`, each of `method`) or
    /// `control_n_sub` (`reference`, RK4).
    pub fn substeps(&self, control_n_sub: u32) -> u32 {
        match self.scheme {
            Scheme::Fast => self.n_sub,
            Scheme::Reference => control_n_sub,
        }
    }

    /// The machines' Runge–Kutta method in force: `method` (`fast`) or RK4 (`reference`).
    pub fn method_in_force(&self) -> Method {
        match self.scheme {
            Scheme::Fast => self.method,
            Scheme::Reference => Method::Rk4,
        }
    }

    /// The f64 kernels of eˣ and atan in force: the own kernels (≤ 1 ulp, other bits
    /// than libm) in `fast`, libm's bits in `reference` (`numerics::gateway::own`).
    pub fn kernels(&self) -> Kernels {
        match self.scheme {
            Scheme::Fast => Kernels::Own,
            Scheme::Reference => Kernels::Libm,
        }
    }

    /// Validates the fields alone (single-motor scenarios), naming the field.
    pub fn validate_fields(&self) -> Result<()> {
        if self.vehicle_periods == 0 {
            return Err(config_err("integrator.vehicle_periods", "must be >= 1"));
        }
        if !(1..=1000).contains(&self.n_sub) {
            return Err(config_err("integrator.n_sub", format!("must be in 1..=1000 (got {})", self.n_sub)));
        }
        Ok(())
    }

    /// Validates for Test 2 with the control period `ts` [s] (H ≤ 1e-4 s), naming the field.
    pub fn validate(&self, ts: f64) -> Result<()> {
        self.validate_fields()?;
        if self.method_in_force() != Method::Rk4 {
            return Err(config_err(
                "integrator.method",
                format!(
                    "`{}` is for Test 1 and the open loop; Test 2's multirate step integrates the machines' \
                     torque with RK4's weights (use \"rk4\")",
                    self.method.name()
                ),
            ));
        }
        let h = self.vehicle_periods as f64 * ts;
        if self.scheme == Scheme::Fast && h > MAX_VEHICLE_STEP_S * (1.0 + 1e-12) {
            return Err(config_err(
                "integrator.vehicle_periods",
                format!(
                    "the vehicle step vehicle_periods x control_period_s = {h:e} s must be <= 1e-4 s \
                     (vehicle Decision 11)"
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_fast_with_a_100_us_vehicle_step_and_reference_parses() {
        let c = IntegratorConfig::default();
        assert_eq!(c.scheme, Scheme::Fast);
        assert!(c.validate(20e-6).is_ok());
        let r: IntegratorConfig = toml::from_str("scheme = \"reference\"").unwrap();
        assert_eq!(r, IntegratorConfig::reference());
        assert!(toml::from_str::<IntegratorConfig>("scheme = \"euler\"").is_err());
        assert!(toml::from_str::<IntegratorConfig>("h_s = 2e-6").is_err());
        assert_eq!(c.substeps(3), 4);
        assert_eq!(IntegratorConfig::test2_default().substeps(4), 2);
        assert_eq!(IntegratorConfig::reference().substeps(4), 4);
        assert!(IntegratorConfig { n_sub: 0, ..c }.validate_fields().is_err());
        let r6: IntegratorConfig = toml::from_str("method = \"rk6\"\nn_sub = 1").unwrap();
        assert_eq!((r6.method, r6.method_in_force()), (Method::Rk6, Method::Rk6));
        assert_eq!(IntegratorConfig { scheme: Scheme::Reference, ..r6 }.method_in_force(), Method::Rk4);
        assert!(toml::from_str::<IntegratorConfig>("method = \"rk5\"").is_err());
    }

    #[test]
    fn rk6_is_refused_with_the_non_ideal_inverter_and_the_dc_link_in_test1() {
        let sim = |toml: &str| {
            crate::config::load_test1(toml, &[]).and_then(crate::test1::Test1Sim::new).map(|_| ())
        };
        let rk6 = "[integrator]\nmethod = \"rk6\"\nn_sub = 1\n";
        assert!(sim(rk6).is_ok());
        for extra in ["[inverter]\ndead_time_s = 1e-6\n", "[inverter.dc_link]\ncapacitance_f = 1e-3\n"] {
            let e = sim(&format!("{rk6}{extra}")).unwrap_err().to_string();
            assert!(e.contains("integrator.method") && e.contains("rk4"), "{extra}: {e}");
            assert!(sim(extra).is_ok(), "{extra} with RK4");
        }
    }

    #[test]
    fn rk6_is_refused_in_test2_naming_the_field() {
        let c = IntegratorConfig { method: Method::Rk6, ..IntegratorConfig::test2_default() };
        let e = c.validate(20e-6).unwrap_err().to_string();
        assert!(e.contains("integrator.method") && e.contains("rk4"), "{e}");
        assert!(c.validate_fields().is_ok(), "single-motor scenarios take it");
    }

    #[test]
    fn vehicle_step_above_1e_4_s_is_refused_in_the_fast_scheme_only() {
        let c = IntegratorConfig { vehicle_periods: 6, ..Default::default() };
        let e = c.validate(20e-6).unwrap_err().to_string();
        assert!(e.contains("integrator.vehicle_periods"), "{e}");
        assert!(IntegratorConfig { scheme: Scheme::Reference, ..c }.validate(20e-6).is_ok());
        assert!(IntegratorConfig { vehicle_periods: 0, ..c }.validate(20e-6).is_err());
    }
}
