//! Sliding-mode speed controller with exponential reaching law, implementation form
//! (spec motor-control §6.1–§6.2).
//!
//! T*_unsat = J(c + k) x₁ + J k c I₁ + J Ω̇* + f Ω_f + J ε I₂,  İ₁ = x₁,  İ₂ = sat(s/φ),
//! s = c x₁ + x₂, x₁ = Ω* − Ω_f, x₂ = Ω̇* − Ω̇_f; T* = clamp(T*_unsat, ±T_max).
//! Ω_f is the measured speed through a first-order low-pass (τ, default 2 ms) sampled every T_ω.

use pmsm::math::Real;
use serde::{Deserialize, Serialize};

/// SMC tuning (spec §6.2 defaults for J = 0.02 kg·m²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmcParams {
    /// Sliding-surface slope c [1/s]. Default 50.
    pub c_per_s: f64,
    /// Exponential reaching gain k [1/s]. Default 100.
    pub k_per_s: f64,
    /// Switching gain ε [rad/s³]. Default 500.
    pub epsilon_rad_s3: f64,
    /// Boundary layer φ [rad/s²]. Default 20.
    pub phi_rad_s2: f64,
    /// Speed-filter time constant τ [s]. Default 2e-3.
    pub filter_tau_s: f64,
    /// Controller model of the inertia J [kg·m²]. Default 0.02.
    pub inertia_kgm2: f64,
    /// Controller model of the viscous friction f [N·m·s/rad]. Default 0.005.
    pub friction_nms: f64,
}

impl Default for SmcParams {
    fn default() -> Self {
        Self {
            c_per_s: 50.0,
            k_per_s: 100.0,
            epsilon_rad_s3: 500.0,
            phi_rad_s2: 20.0,
            filter_tau_s: 2e-3,
            inertia_kgm2: 0.02,
            friction_nms: 0.005,
        }
    }
}

impl SmcParams {
    /// Validates signs and ranges, naming the field.
    pub fn validate(&self) -> Result<(), pmsm::ParamError> {
        use numerics::validate::{non_negative, positive};
        positive("smc.c_per_s", "", self.c_per_s)?;
        positive("smc.k_per_s", "", self.k_per_s)?;
        non_negative("smc.epsilon_rad_s3", "", self.epsilon_rad_s3)?;
        positive("smc.phi_rad_s2", "", self.phi_rad_s2)?;
        positive("smc.filter_tau_s", "", self.filter_tau_s)?;
        positive("smc.inertia_kgm2", "", self.inertia_kgm2)?;
        non_negative("smc.friction_nms", "", self.friction_nms)?;
        Ok(())
    }
}

/// One SMC output sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SmcOutput<T> {
    /// Clamped torque reference T* [N·m].
    pub torque_ref: T,
    /// Sliding variable s [rad/s²].
    pub s: T,
    /// Filtered speed Ω_f [rad/s].
    pub speed_filtered: T,
    /// Filtered acceleration Ω̇_f [rad/s²].
    pub accel_filtered: T,
}

/// The controller state.
#[derive(Clone, Copy, Debug)]
pub struct SlidingModeController<T> {
    kp: T,
    ki: T,
    j: T,
    f: T,
    c: T,
    /// k [1/s], ε [rad/s³] and φ [rad/s²], kept for [`Self::preset`].
    k: T,
    eps: T,
    phi: T,
    j_eps: T,
    inv_phi: T,
    t_omega: T,
    alpha: T,
    t_max: T,
    speed_f: T,
    i1: T,
    i2: T,
}

impl<T: Real> SlidingModeController<T> {
    /// New controller running every `t_omega` seconds with torque limit `t_max` [N·m].
    /// Filter and integrators start at zero.
    pub fn new(p: &SmcParams, t_omega: f64, t_max: T) -> Self {
        let j = T::from_f64(p.inertia_kgm2);
        let (c, k) = (T::from_f64(p.c_per_s), T::from_f64(p.k_per_s));
        let (eps, phi) = (T::from_f64(p.epsilon_rad_s3), T::from_f64(p.phi_rad_s2));
        Self {
            kp: j * (c + k),
            ki: j * k * c,
            j,
            f: T::from_f64(p.friction_nms),
            c,
            k,
            eps,
            phi,
            j_eps: j * eps,
            inv_phi: T::ONE / phi,
            t_omega: T::from_f64(t_omega),
            alpha: T::from_f64(t_omega / p.filter_tau_s),
            t_max,
            speed_f: T::ZERO,
            i1: T::ZERO,
            i2: T::ZERO,
        }
    }

    /// Replaces the torque limit T_max [N·m] of the clamp and the anti-windup rule from the next
    /// [`Self::update`] on (the field-weakening limit T_lim(ψ_max), [`crate::field_weakening`]).
    #[inline]
    pub fn set_torque_limit(&mut self, t_max: T) {
        self.t_max = t_max;
    }

    #[inline]
    fn unsat(&self, x1: T, speed_f: T, accel_ref: T, i1: T, i2: T) -> T {
        self.kp * x1 + self.ki * i1 + self.j * accel_ref + self.f * speed_f + self.j_eps * i2
    }

    /// One speed-loop update with reference Ω* and Ω̇* [rad/s, rad/s²] and measured Ω [rad/s].
    /// Anti-windup (spec §6.2): the integrators advance only if the result is within ±T_max or
    /// the step reduces |T*_unsat|.
    #[inline]
    pub fn update(&mut self, speed_ref: T, accel_ref: T, speed_meas: T) -> SmcOutput<T> {
        let old = self.speed_f;
        self.speed_f = old + self.alpha * (speed_meas - old);
        let accel = (self.speed_f - old) / self.t_omega;
        let x1 = speed_ref - self.speed_f;
        let x2 = accel_ref - accel;
        let s = self.c * x1 + x2;
        let sat = (s * self.inv_phi).clamp(-T::ONE, T::ONE);
        let held = self.unsat(x1, self.speed_f, accel_ref, self.i1, self.i2);
        let (i1n, i2n) = (self.i1 + self.t_omega * x1, self.i2 + self.t_omega * sat);
        let cand = self.unsat(x1, self.speed_f, accel_ref, i1n, i2n);
        let t_unsat = if cand.abs() <= self.t_max || cand.abs() < held.abs() {
            self.i1 = i1n;
            self.i2 = i2n;
            cand
        } else {
            held
        };
        SmcOutput {
            torque_ref: t_unsat.clamp(-self.t_max, self.t_max),
            s,
            speed_filtered: self.speed_f,
            accel_filtered: accel,
        }
    }

    /// Flying start (spec motor-control §6.2, vehicle §6.3): puts the loop, from any state, into
    /// the steady state "Ω_f = Ω = `speed_mech` [rad/s], T* = `torque` [N·m] at zero error", i.e.
    /// K_i I₁ + J ε I₂ + f Ω = T* with K_i = J k c. Returns the last output (its `torque_ref` is
    /// the T* the next zero-error update gives, up to rounding).
    ///
    /// The state is the one the loop's own [`Self::update`] reaches from zero on a fixed synthetic
    /// input sequence (no plant), so I₁ and I₂ obey the anti-windup rule and, for a given scalar
    /// type, the result is exactly reproducible:
    /// 1. one sample Ω_meas = Ω/α with Ω* = Ω, α = T_ω/τ, which puts the filter on
    ///    Ω_f = α·Ω/α ≈ Ω; its acceleration sample drives s far from zero against the sign of Ω,
    ///    so I₂ = I₂,₀ = −sign(Ω) T_ω;
    /// 2. N samples with the constant error e = E/N (Ω* = Ω + e), which add T_ω e to I₁ and
    ///    T_ω c e/φ to I₂ (inside the boundary layer), where
    ///    E = (T − f Ω − J ε I₂,₀)/(J c T_ω (k + ε/φ)) is the total error they must integrate and
    ///    N = max(1, ⌈|E|/e_max⌉) with e_max = min(φ/c, ½ max(T_max − |T|, 10⁻³)/(J (c + k))), so
    ///    that s stays inside ±φ and T* stays below T_max on the way;
    /// 3. two samples with zero error.
    pub fn preset(&mut self, speed_mech: T, torque: T) -> SmcOutput<T> {
        (self.speed_f, self.i1, self.i2) = (T::ZERO, T::ZERO, T::ZERO);
        self.update(speed_mech, T::ZERO, speed_mech / self.alpha);
        let need = torque - self.f * speed_mech - self.j_eps * self.i2;
        let total = need / (self.j * self.c * self.t_omega * (self.k + self.eps / self.phi));
        let margin = (self.t_max - torque.abs()).max(T::from_f64(1e-3));
        let e_max = (self.phi / self.c).min(T::HALF * margin / self.kp);
        // ⌈x⌉ = −⌊−x⌋ (exact).
        let n = (-(-(total.abs() / e_max)).floor()).max(T::ONE).to_f64() as u64;
        let e = total / T::from_f64(n as f64);
        for _ in 0..n {
            self.update(speed_mech + e, T::ZERO, speed_mech);
        }
        self.update(speed_mech, T::ZERO, speed_mech);
        self.update(speed_mech, T::ZERO, speed_mech)
    }
}

/// Speed-reference profile (spec §6.3).
#[derive(Clone, Copy, Debug, PartialEq)]
// Internally tagged serde needs `alloc`: the config form exists with `std` only.
#[cfg_attr(feature = "std", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "std", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum SpeedProfile {
    /// Constant-acceleration ramp to the target (default, 2000 rad/s²); Ω̈* corner impulses dropped.
    Ramp {
        /// Ramp acceleration [rad/s²].
        accel_rad_s2: f64,
    },
    /// Jerk-limited S-curve with the given jerk [rad/s³] and peak acceleration [rad/s²].
    SCurve {
        /// Peak acceleration [rad/s²].
        accel_rad_s2: f64,
        /// Jerk [rad/s³].
        jerk_rad_s3: f64,
    },
    /// Step to the target at t = 0 (for saturation and anti-windup tests).
    Step,
}

impl Default for SpeedProfile {
    fn default() -> Self {
        Self::Ramp { accel_rad_s2: 2000.0 }
    }
}

impl SpeedProfile {
    /// Validates the profile's numbers.
    pub fn validate(&self) -> Result<(), pmsm::ParamError> {
        use numerics::validate::positive;
        match *self {
            Self::Ramp { accel_rad_s2 } => {
                positive("scenario.profile.accel_rad_s2", "", accel_rad_s2).map(|_| ())
            }
            Self::SCurve { accel_rad_s2, jerk_rad_s3 } => {
                positive("scenario.profile.accel_rad_s2", "", accel_rad_s2)?;
                positive("scenario.profile.jerk_rad_s3", "", jerk_rad_s3).map(|_| ())
            }
            Self::Step => Ok(()),
        }
    }

    /// (Ω*, Ω̇*) at time t [s] for target Ω_target [rad/s] (any sign).
    pub fn at(&self, t: f64, target: f64) -> (f64, f64) {
        let sgn = if target < 0.0 { -1.0 } else { 1.0 };
        let w = target * sgn;
        let (v, a) = match *self {
            Self::Step => (w, 0.0),
            Self::Ramp { accel_rad_s2: a } => {
                let t_end = w / a;
                if t < t_end { (a * t, a) } else { (w, 0.0) }
            }
            Self::SCurve { accel_rad_s2: a_max, jerk_rad_s3: j } => {
                // Symmetric S-curve: jerk phase tj = a/j; if the target is reached before a_max,
                // the profile is a pure jerk-up/jerk-down with peak a_p = √(w j).
                let a_p = a_max.min(Real::sqrt(w * j));
                let tj = a_p / j;
                let tc = (w / a_p - tj).max(0.0); // constant-acceleration duration
                if t < tj {
                    (0.5 * j * t * t, j * t)
                } else if t < tj + tc {
                    let tau = t - tj;
                    (0.5 * j * tj * tj + a_p * tau, a_p)
                } else if t < 2.0 * tj + tc {
                    let tau = 2.0 * tj + tc - t;
                    (w - 0.5 * j * tau * tau, j * tau)
                } else {
                    (w, 0.0)
                }
            }
        };
        (v * sgn, a * sgn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_loop_poles_at_c_and_k() {
        // Pure PI with ε = 0 on J Ω̇ = T − T_L (no filter effect at steady state): a load step is
        // rejected with zero steady error.
        let p = SmcParams { epsilon_rad_s3: 0.0, friction_nms: 0.0, ..SmcParams::default() };
        let mut c = SlidingModeController::<f64>::new(&p, 100e-6, 65.0);
        let (mut w, dt) = (100.0, 100e-6);
        for _ in 0..20000 {
            let t = c.update(100.0, 0.0, w).torque_ref;
            w += dt * (t - 5.0) / 0.02;
        }
        assert!((w - 100.0).abs() < 1e-6, "{w}");
    }

    #[test]
    fn anti_windup_keeps_integrators_bounded() {
        let p = SmcParams::default();
        let mut c = SlidingModeController::<f64>::new(&p, 100e-6, 10.0);
        for _ in 0..10000 {
            assert_eq!(c.update(400.0, 0.0, 0.0).torque_ref, 10.0);
        }
        // Integrators did not grow while saturated beyond what keeps |T| ≈ T_max.
        assert!(c.unsat(400.0 - c.speed_f, c.speed_f, 0.0, c.i1, c.i2) < 1300.0);
    }

    #[test]
    fn preset_gives_the_steady_state_torque() {
        let p = SmcParams::default();
        for (w, t) in [(120.0, 12.5), (-80.0, -3.0), (0.0, 0.0), (300.0, 64.0)] {
            let mut c = SlidingModeController::<f64>::new(&p, 100e-6, 65.55);
            c.update(5.0, 0.0, 1.0); // any prior state
            let out = c.preset(w, t);
            assert!((out.speed_filtered - w).abs() < 1e-9 && (out.torque_ref - t).abs() < 1e-6, "{out:?}");
            // Zero error keeps T*: the integrators hold the torque.
            let next = c.update(w, 0.0, w);
            assert!((next.torque_ref - t).abs() < 1e-6, "{next:?}");
        }
    }

    #[test]
    fn profiles() {
        let r = SpeedProfile::default();
        assert_eq!(r.at(0.1, 400.0), (200.0, 2000.0));
        assert_eq!(r.at(0.3, 400.0), (400.0, 0.0));
        let s = SpeedProfile::SCurve { accel_rad_s2: 2000.0, jerk_rad_s3: 2e5 };
        let (v_end, a_end) = s.at(1.0, 400.0);
        assert_eq!((v_end, a_end), (400.0, 0.0));
        // Continuous at phase boundaries.
        let tj = 0.01;
        let (v1, _) = s.at(tj - 1e-12, 400.0);
        let (v2, _) = s.at(tj + 1e-12, 400.0);
        assert!((v1 - v2).abs() < 1e-6);
        assert_eq!(SpeedProfile::Step.at(0.0, -5.0), (-5.0, 0.0));
    }
}
