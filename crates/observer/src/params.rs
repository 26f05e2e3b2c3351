//! Observer configuration: gains and strategy enums, on the controllers' [`MotorModel`]
//! (spec motor-control §5.2–§5.4).

use numerics::validate::{finite, in_range, non_negative, positive};
use pmsm::{MotorModel, MotorParams, ParamError, Real};
use serde::{Deserialize, Serialize};

/// Validates the observer's machine model: all finite and > 0 (checked in `T`, so an f32 build
/// computes no f64); errors name `observer.model.*`.
fn validate_model<T: Real>(m: &MotorModel<T>) -> Result<(), ParamError> {
    positive("observer.model.rs_ohm", "", m.rs_ohm)?;
    positive("observer.model.ld_h", "", m.ld_h)?;
    positive("observer.model.lq_h", "", m.lq_h)?;
    positive("observer.model.flux_pm_wb", "", m.flux_pm_wb)?;
    positive("observer.model.pole_pairs", "", m.pole_pairs)?;
    Ok(())
}

/// Adaptation law of the speed estimate (spec motor-control §5.2, erratum E11). The three differ in
/// the weights of the two error products; what differs is the hyperstability guarantee, not the
/// behaviour observed with exact parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MrasLaw {
    /// ε = e_d î'_q − e_q î'_d (P = diag(L_d², L_q²)): SPR at every speed. Default.
    #[default]
    Weighted,
    /// The paper's Eq. 28: ε = (L_d/L_q) e_d î'_q − (L_q/L_d) e_q î'_d
    /// (P = diag(L_d²/L_q², L_q²/L_d²)); loses SPR at high speed.
    Paper28,
    /// The textbook P = I variant: ε = (L_q/L_d) e_d î'_q − (L_d/L_q) e_q î'_d; SPR only for
    /// ω_e < 836 rad/s electrical (279 rad/s mechanical) with Table 1.
    Identity,
}

/// Discretisation of the adjustable model (spec motor-control §5.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Discretisation {
    /// î'⁺ = î' + T_s (A(ω̂_e) î' + B v'). Default; adequate since ω_e T_s ≤ 0.03.
    #[default]
    ForwardEuler,
    /// Exact zero-order-hold discretisation of A(ω̂_e) for a voltage held constant in the
    /// estimated rotor frame: î'⁺ = e^{A T_s} î' + A⁻¹(e^{A T_s} − I) B v'.
    ExactZoh,
}

/// Angle used to rotate the held voltage into the estimated rotor frame (spec motor-control §5.3,
/// "timing detail").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VoltageTiming {
    /// The voltage held over \[k−1, k\] is rotated with the mid-interval angle θ̂_e,k − ω̂_e T_s/2.
    /// Default; steady-state angle bias < 4·10⁻⁴ rad at 400 rad/s.
    #[default]
    MidInterval,
    /// Rotated with θ̂_e,k, the angle of the sample instant. Kept only to demonstrate the constant
    /// angle bias ≈ ω_e T_s/2 it causes (0.012 rad at 400 rad/s mechanical).
    SampleInstant,
}

/// Complete observer configuration (spec motor-control §5.3–§5.4). `MrasParams::<f64>::default()`
/// is the spec's default; [`MrasParams::cast`] gives the f32 instance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default, bound(deserialize = "T: Real + Deserialize<'de>"))]
pub struct MrasParams<T = f64> {
    /// The controller's machine model (spec §5.1). Default: Table 1 (`table1_reproduce`).
    pub model: MotorModel<T>,
    /// Proportional gain K_p \[rad/s per A²\]. Default 0.2 (spec §5.4).
    pub kp: T,
    /// Integral gain K_i \[rad/s² per A²\]. Default 200 (spec §5.4).
    pub ki: T,
    /// Adaptation law. Default [`MrasLaw::Weighted`].
    pub law: MrasLaw,
    /// Adjustable-model discretisation. Default [`Discretisation::ForwardEuler`].
    pub discretisation: Discretisation,
    /// Voltage rotation angle. Default [`VoltageTiming::MidInterval`].
    pub voltage_timing: VoltageTiming,
    /// Control (observer) period T_s \[s\]. Default 20e-6 (spec §3.6).
    pub ts_s: T,
    /// Initial electrical angle θ̂_e(0) \[rad\] (known or detected initial position). Default 0.
    pub theta_elec0: T,
    /// Initial electrical speed ω̂_e(0) \[rad/s\], the constant term of the PI law. Default 0.
    pub speed_elec0: T,
    /// Time constant τ of the informational low-pass filter on Ω̂ \[s\]; 0 disables it.
    /// Default 2e-3 (spec §5.4).
    pub speed_filter_tau_s: T,
    /// Saturation of |Ω̂| \[rad/s\] (mechanical); the PI integrator stops winding up there.
    /// With forward Euler it must keep the adjustable model stable,
    /// (p Ω_max)² < (R̂_s/L̂_d + R̂_s/L̂_q)/T_s − R̂_s²/(L̂_d L̂_q). Default 1000.
    pub speed_mech_max: T,
}

impl<T: Real> Default for MrasParams<T> {
    fn default() -> Self {
        Self {
            model: MotorModel::default(),
            kp: T::from_f64(0.2),
            ki: T::from_f64(200.0),
            law: MrasLaw::default(),
            discretisation: Discretisation::default(),
            voltage_timing: VoltageTiming::default(),
            ts_s: T::from_f64(20e-6),
            theta_elec0: T::ZERO,
            speed_elec0: T::ZERO,
            speed_filter_tau_s: T::from_f64(2e-3),
            speed_mech_max: T::from_f64(1000.0),
        }
    }
}

impl<T: Real> MrasParams<T> {
    /// Default parameters with the observer model taken from `motor`.
    pub fn for_motor(motor: &MotorParams) -> Self {
        Self { model: MotorModel::from_motor(motor), ..Self::default() }
    }

    /// Converts to another scalar type (through f64).
    pub fn cast<U: Real>(&self) -> MrasParams<U> {
        let c = |x: T| U::from_f64(x.to_f64());
        MrasParams {
            model: self.model.cast(),
            kp: c(self.kp),
            ki: c(self.ki),
            law: self.law,
            discretisation: self.discretisation,
            voltage_timing: self.voltage_timing,
            ts_s: c(self.ts_s),
            theta_elec0: c(self.theta_elec0),
            speed_elec0: c(self.speed_elec0),
            speed_filter_tau_s: c(self.speed_filter_tau_s),
            speed_mech_max: c(self.speed_mech_max),
        }
    }

    /// Validates every field; the error names the first offending one. The checks run in `T`.
    pub fn validate(&self) -> Result<(), ParamError> {
        validate_model(&self.model)?;
        non_negative("observer.kp", "", self.kp)?;
        non_negative("observer.ki", "", self.ki)?;
        let ts = positive("observer.ts_s", "", self.ts_s)?;
        finite("observer.theta_elec0", "", self.theta_elec0)?;
        non_negative("observer.speed_filter_tau_s", "", self.speed_filter_tau_s)?;
        let w_max = positive("observer.speed_mech_max", "", self.speed_mech_max)?;
        let p = self.model.pole_pairs;
        in_range(
            "observer.speed_elec0",
            "",
            self.speed_elec0,
            -w_max * p,
            w_max * p,
            "must be finite with |ω̂_e(0)| <= p·speed_mech_max",
        )?;
        if self.discretisation == Discretisation::ForwardEuler {
            in_range(
                "observer.speed_mech_max",
                "",
                w_max,
                T::ZERO,
                euler_speed_elec_bound(&self.model, ts) / p,
                "must keep the forward-Euler adjustable model stable: \
                 (p·speed_mech_max)² < (R_s/L_d + R_s/L_q)/ts_s − R_s²/(L_d·L_q)",
            )?;
        }
        Ok(())
    }
}

/// Largest |ω_e| \[rad/s\] for which the forward-Euler adjustable model is stable, i.e. the
/// eigenvalues of I + T_s A(ω_e) lie inside the unit circle: 1 + T_s tr A + T_s² det A < 1 with
/// tr A = −(R/L_d + R/L_q) and det A = R²/(L_d L_q) + ω_e² (spec motor-control §5.3). 0 if none.
pub fn euler_speed_elec_bound<T: Real>(model: &MotorModel<T>, ts_s: T) -> T {
    let a = model.rs_ohm / model.ld_h;
    let b = model.rs_ohm / model.lq_h;
    let w2 = (a + b) / ts_s - a * b;
    if w2 > T::ZERO { w2.sqrt() } else { T::ZERO }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_match_the_spec() {
        let p = MrasParams::<f64>::default();
        p.validate().unwrap();
        assert_eq!((p.kp, p.ki, p.ts_s), (0.2, 200.0, 20e-6));
        assert_eq!(p.law, MrasLaw::Weighted);
        assert_eq!(p.model.flux_pm_wb, 0.148);
        p.cast::<f32>().validate().unwrap();
        // Table 1 at 20 µs: Euler stays stable up to ≈ 7 900 rad/s electrical.
        let b = euler_speed_elec_bound(&p.model, 20e-6);
        assert!((7800.0..8000.0).contains(&b), "{b}");
    }

    #[test]
    fn bad_values_name_the_field() {
        let field = |f: &dyn Fn(&mut MrasParams<f64>)| {
            let mut p = MrasParams::<f64>::default();
            f(&mut p);
            p.validate().unwrap_err().field
        };
        assert_eq!(field(&|p| p.model.ld_h = 0.0), "observer.model.ld_h");
        assert_eq!(field(&|p| p.model.flux_pm_wb = f64::NAN), "observer.model.flux_pm_wb");
        assert_eq!(field(&|p| p.kp = -1.0), "observer.kp");
        assert_eq!(field(&|p| p.ki = f64::INFINITY), "observer.ki");
        assert_eq!(field(&|p| p.ts_s = 0.0), "observer.ts_s");
        assert_eq!(field(&|p| p.theta_elec0 = f64::NAN), "observer.theta_elec0");
        assert_eq!(field(&|p| p.speed_filter_tau_s = -1e-3), "observer.speed_filter_tau_s");
        assert_eq!(field(&|p| p.speed_elec0 = 4000.0), "observer.speed_elec0");
        // 3000 rad/s mechanical = 9000 electrical: forward Euler would diverge.
        assert_eq!(field(&|p| p.speed_mech_max = 3000.0), "observer.speed_mech_max");
        let p = MrasParams::<f64> {
            speed_mech_max: 3000.0,
            discretisation: Discretisation::ExactZoh,
            ..Default::default()
        };
        p.validate().unwrap();
    }

    #[test]
    fn serde_round_trip_and_partial_config() {
        let p = MrasParams::<f64> { law: MrasLaw::Paper28, kp: 0.1, ..Default::default() };
        let s = serde_json::to_string(&p).unwrap();
        assert!(s.contains("\"paper28\""), "{s}");
        let q: MrasParams<f64> = serde_json::from_str(&s).unwrap();
        assert_eq!(p, q);
        let r: MrasParams<f64> = serde_json::from_str(r#"{"law":"identity","ki":100.0}"#).unwrap();
        assert_eq!((r.law, r.ki, r.kp), (MrasLaw::Identity, 100.0, 0.2));
        assert!(serde_json::from_str::<MrasParams<f64>>(r#"{"kpp":1.0}"#).is_err());
    }
}
