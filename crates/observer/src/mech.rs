//! Mechanical speed observer: a Luenberger observer of the shaft's angle, speed and load torque,
//! driven by the estimated electromagnetic torque and corrected by an estimated angle (e.g. the
//! MRAS angle θ̂_e of spec motor-control §5.3). Generic over the scalar; no heap.
//!
//! Model (motor shaft; J lumps everything the torque accelerates, e.g. J_loop of vehicle
//! Decision 10; T_L lumps load, friction and tyre force):
//!
//! ```text
//!   θ̇_e = p Ω,   J Ω̇ = T_e − T_L,   Ṫ_L = 0
//! ```
//!
//! Observer, with e = wrap(θ_e,meas − θ̂_e)/p the angle error [rad mechanical] and T̂_e the estimated
//! torque [N·m] (the flux estimator's, spec §4), advanced by forward Euler at the period T_s:
//!
//! ```text
//!   θ̂_e ← wrap(θ̂_e + T_s p (Ω̂ + l₁ e))
//!   Ω̂   ← Ω̂ + T_s ((T̂_e − T̂_L)/J + l₂ e)
//!   T̂_L ← T̂_L − T_s J l₃ e
//! ```
//!
//! The error dynamics (for T̂_e = T_e and the right J) are s³ + l₁s² + l₂s + l₃; the gains put a
//! triple pole at −ω_o: l₁ = 3ω_o, l₂ = 3ω_o², l₃ = ω_o³. From the measured angle to Ω̂ the
//! observer is the measured speed through F(s) = (l₁s² + l₂s + l₃)/(s + ω_o)³, a low-pass that falls
//! as 3ω_o/s above ω_o; what F removes the model puts back from the torque, without the lag of a
//! filter: Ω̂ = F·Ω_meas + (1 − F)·(T̂_e − T̂_L)/(J s). With exact T̂_e and J, Ω̂ is the true speed at
//! every frequency, and the angle's noise reaches Ω̂ only within ≈ ω_o.

use numerics::validate::positive;
use pmsm::math::{wrap_2pi, wrap_pi};
use pmsm::{ParamError, Real};

/// Settings of a [`MechObserver`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MechObserverParams<T> {
    /// Model inertia J [kg·m²] (motor shaft).
    pub inertia_kgm2: T,
    /// Observer bandwidth ω_o [rad/s]: the triple pole of the error dynamics.
    pub bandwidth_rad_s: T,
    /// Pole pairs p (electrical angle = p × mechanical).
    pub pole_pairs: T,
    /// Update period T_s [s].
    pub ts_s: T,
}

impl<T: Real> MechObserverParams<T> {
    /// Validates the settings: all finite and > 0, and ω_o T_s ≤ 0.1 (the forward-Euler
    /// discretisation stays within 1 % of the continuous poles); errors name
    /// `speed_observer.*`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("speed_observer.inertia_kgm2", "", self.inertia_kgm2)?;
        positive("speed_observer.bandwidth_rad_s", "", self.bandwidth_rad_s)?;
        positive("speed_observer.pole_pairs", "", self.pole_pairs)?;
        positive("speed_observer.ts_s", "", self.ts_s)?;
        if self.bandwidth_rad_s * self.ts_s > T::from_f64(0.1) {
            return Err(ParamError::new(
                "speed_observer.bandwidth_rad_s",
                "",
                self.bandwidth_rad_s.to_f64(),
                "must satisfy bandwidth_rad_s * control period <= 0.1",
            ));
        }
        Ok(())
    }
}

/// What one [`MechObserver::update`] returns.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MechEstimate<T> {
    /// Estimated mechanical speed Ω̂ [rad/s] at the sample instant (before this update's step).
    pub speed_mech: T,
    /// Estimated load torque T̂_L [N·m].
    pub load_torque: T,
    /// The observer's electrical angle θ̂_e ∈ [0, 2π) [rad] at the sample instant.
    pub theta_elec: T,
    /// Angle error e = wrap(θ_e,meas − θ̂_e)/p [rad mechanical].
    pub angle_error: T,
}

/// Luenberger observer of angle, speed and load torque (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MechObserver<T: Real> {
    params: MechObserverParams<T>,
    l1: T,
    l2: T,
    /// J l₃ [N·m per rad].
    jl3: T,
    inv_j: T,
    inv_p: T,
    theta: T,
    speed: T,
    load: T,
}

impl<T: Real> MechObserver<T> {
    /// Validates `params` and builds the observer at angle `theta_elec0` [rad], speed
    /// `speed_mech0` [rad/s] and load torque `load_torque0` [N·m].
    pub fn new(
        params: MechObserverParams<T>,
        theta_elec0: T,
        speed_mech0: T,
        load_torque0: T,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        let w = params.bandwidth_rad_s;
        let three = T::from_f64(3.0);
        Ok(Self {
            l1: three * w,
            l2: three * w * w,
            jl3: params.inertia_kgm2 * w * w * w,
            inv_j: T::ONE / params.inertia_kgm2,
            inv_p: T::ONE / params.pole_pairs,
            theta: wrap_2pi(theta_elec0),
            speed: speed_mech0,
            load: load_torque0,
            params,
        })
    }

    /// Sets the load-torque estimate T̂_L [N·m] (flying start: the steady torque).
    pub fn set_load_torque(&mut self, load_torque: T) {
        self.load = load_torque;
    }

    /// The settings.
    pub fn params(&self) -> &MechObserverParams<T> {
        &self.params
    }

    /// One step at sample instant k: `theta_elec_meas` is the measured (estimated) electrical angle
    /// θ_e,k [rad] (any range), `torque_est` the electromagnetic torque T̂_e,k [N·m] applied over
    /// [k, k+1]. Returns the estimate of instant k and advances the state to k+1. A non-finite
    /// input leaves the correction (or the torque) out of this step; a step that would make the
    /// state non-finite is not taken.
    #[inline]
    pub fn update(&mut self, theta_elec_meas: T, torque_est: T) -> MechEstimate<T> {
        let ts = self.params.ts_s;
        let e = if theta_elec_meas.is_finite() {
            wrap_pi(theta_elec_meas - self.theta) * self.inv_p
        } else {
            T::ZERO
        };
        let te = if torque_est.is_finite() { torque_est } else { self.load };
        let out = MechEstimate {
            speed_mech: self.speed,
            load_torque: self.load,
            theta_elec: self.theta,
            angle_error: e,
        };
        let p = self.params.pole_pairs;
        let theta = wrap_2pi(self.theta + ts * p * (self.speed + self.l1 * e));
        let speed = self.speed + ts * ((te - self.load) * self.inv_j + self.l2 * e);
        let load = self.load - ts * self.jl3 * e;
        // A state that would overflow (absurd settings or inputs) is held, never made NaN.
        if theta.is_finite() && speed.is_finite() && load.is_finite() {
            (self.theta, self.speed, self.load) = (theta, speed, load);
        }
        out
    }

    /// Ω̂ [rad/s] for the next instant.
    pub fn speed_mech(&self) -> T {
        self.speed
    }

    /// T̂_L [N·m].
    pub fn load_torque(&self) -> T {
        self.load
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn params(w: f64) -> MechObserverParams<f64> {
        MechObserverParams { inertia_kgm2: 35.06, bandwidth_rad_s: w, pole_pairs: 3.0, ts_s: 20e-6 }
    }

    /// A shaft J Ω̇ = T_e − T_L with T_e = 20 N·m and an unknown T_L = 12 N·m: from a wrong start
    /// (speed 60 instead of 68 rad/s, no load estimate, angle off by 0.3 rad) the observer
    /// converges on the true speed and load within a few 1/ω_o, through the wrap of θ_e. In f32
    /// the angle's rounding (ulp(2π) ≈ 5·10⁻⁷ against steps of 4·10⁻³ rad) leaves a bias of a few
    /// 10⁻³ relative.
    #[test]
    fn converges_to_the_true_speed_and_load_through_the_wrap() {
        let (j, te, tl, ts) = (35.06, 20.0, 12.0, 20e-6);
        let mut obs = MechObserver::new(params(20.0), 0.3, 60.0, 0.0).unwrap();
        let p32 =
            MechObserverParams { inertia_kgm2: 35.06, bandwidth_rad_s: 20.0, pole_pairs: 3.0, ts_s: 20e-6 };
        let mut obs32 = MechObserver::<f32>::new(p32, 0.3, 60.0, 0.0).unwrap();
        let (mut th, mut w) = (0.0f64, 68.0f64);
        let (mut last, mut last32) = (MechEstimate::default(), MechEstimate::default());
        for _ in 0..50_000 {
            last = obs.update(wrap_2pi(3.0 * th), te);
            last32 = obs32.update(wrap_2pi(3.0 * th) as f32, te as f32);
            th += ts * w;
            w += ts * (te - tl) / j;
        }
        let w_true = w - ts * (te - tl) / j;
        assert!((last.speed_mech - w_true).abs() < 1e-3, "{last:?} {w_true}");
        assert!((last.load_torque - tl).abs() < 0.05, "{last:?}");
        assert!(last.angle_error.abs() < 1e-5, "{last:?}");
        assert!((last32.speed_mech as f64 - w_true).abs() < 0.5, "{last32:?}");
        assert!((last32.load_torque as f64 - tl).abs() < 2.0, "{last32:?}");
    }

    /// The measured angle carries a 1 kHz disturbance of 1 mrad: the measured speed then swings
    /// by p⁻¹·2π·1000·1e-3 ≈ 2.1 rad/s, the observer's speed (ω_o = 5 rad/s) by < 0.01 rad/s, while
    /// a torque step is followed at once (the model's part).
    #[test]
    fn passes_the_torque_and_not_the_angle_noise() {
        let (j, ts) = (35.06, 20e-6);
        let mut obs = MechObserver::new(params(5.0), 0.0, 10.0, 0.0).unwrap();
        let (mut th, mut w) = (0.0f64, 10.0f64);
        let mut dev: f64 = 0.0;
        for k in 0..100_000 {
            let t = k as f64 * ts;
            let te = if t >= 1.0 { 35.06 } else { 0.0 };
            let noise = 1e-3 * pmsm::Real::sin(2.0 * PI * 1000.0 * t);
            let est = obs.update(3.0 * th + noise, te);
            if t > 0.5 {
                dev = dev.max((est.speed_mech - w).abs());
            }
            th += ts * w;
            w += ts * te / j;
        }
        // After 1 s of 1 rad/s² the speed is 11 rad/s and the observer is on it.
        assert!((w - 11.0).abs() < 1e-3);
        assert!(dev < 0.01, "{dev}");
    }

    /// Inputs that would overflow the state (J = 10⁻³⁰⁰ kg·m², T̂_e = 10³⁰⁰ N·m) or are not finite
    /// leave it finite.
    #[test]
    fn the_state_stays_finite() {
        let p = MechObserverParams { inertia_kgm2: 1e-300, ..params(5.0) };
        let mut obs = MechObserver::new(p, 0.0, 1.0, 0.0).unwrap();
        for x in [1e300, f64::NAN, f64::INFINITY, -1e300] {
            let e = obs.update(x, x);
            assert!(
                e.speed_mech.is_finite() && e.load_torque.is_finite() && e.theta_elec.is_finite(),
                "{e:?}"
            );
        }
        assert!(obs.speed_mech().is_finite() && obs.load_torque().is_finite());
    }

    #[test]
    fn rejects_bad_settings_naming_the_field() {
        let bad = |f: &dyn Fn(&mut MechObserverParams<f64>)| {
            let mut p = params(5.0);
            f(&mut p);
            MechObserver::new(p, 0.0, 0.0, 0.0).unwrap_err().field
        };
        assert_eq!(bad(&|p| p.inertia_kgm2 = 0.0), "speed_observer.inertia_kgm2");
        assert_eq!(bad(&|p| p.bandwidth_rad_s = f64::NAN), "speed_observer.bandwidth_rad_s");
        assert_eq!(bad(&|p| p.bandwidth_rad_s = 1e4), "speed_observer.bandwidth_rad_s");
    }
}
