//! Stator-flux and torque estimator (spec motor-control §3.1–§3.2).

use pmsm::MotorModel;
use pmsm::frames::{AlphaBeta, Dq};
use pmsm::math::Real;
#[cfg(feature = "std")]
use serde::{Deserialize, Serialize};

/// Flux estimator variant (spec §3.1).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
// Internally tagged serde needs `alloc`: the config form exists with `std` only.
#[cfg_attr(feature = "std", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "std", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
pub enum FluxEstimatorKind {
    /// Pure voltage model, trapezoidal current term (reproduces the paper with exact parameters).
    #[default]
    Pure,
    /// Voltage model with current-model correction above/below the corner ω_c [rad/s]:
    /// ψ_k = ψ_{k−1} + T_s(v − R̂ i) + T_s ω_c (ψ_cm − ψ_{k−1}).
    Hybrid {
        /// Corner frequency ω_c [rad/s]; spec recommends 300.
        corner_rad_s: f64,
    },
}

/// Output of one estimator update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FluxEstimate<T> {
    /// ψ̂_αβ [Wb].
    pub psi: AlphaBeta<T>,
    /// |ψ̂_s| [Wb] (Eq. 8).
    pub magnitude: T,
    /// θ_s = atan2(ψ̂_β, ψ̂_α) ∈ (−π, π] [rad].
    pub angle: T,
    /// T̂_e = (3/2) p (ψ̂_α i_β − ψ̂_β i_α) [N·m] (spec §3.2).
    pub torque: T,
}

/// Discrete voltage-model flux estimator with the `Hybrid` option.
#[derive(Clone, Copy, Debug)]
pub struct FluxEstimator<T> {
    kind: FluxEstimatorKind,
    model: MotorModel<T>,
    ts: T,
    wc_ts: T,
    torque_k: T,
    psi: AlphaBeta<T>,
    i_prev: AlphaBeta<T>,
}

impl<T: Real> FluxEstimator<T> {
    /// New estimator with ψ̂(0) = Φ̂_f [cos θ_e0, sin θ_e0] and zero current (spec §3.1).
    pub fn new(kind: FluxEstimatorKind, model: MotorModel<T>, ts: T, theta_elec0: T) -> Self {
        let (s, c) = theta_elec0.sin_cos();
        let wc = match kind {
            FluxEstimatorKind::Pure => T::ZERO,
            FluxEstimatorKind::Hybrid { corner_rad_s } => T::from_f64(corner_rad_s),
        };
        Self {
            kind,
            model,
            ts,
            wc_ts: wc * ts,
            torque_k: T::from_f64(1.5) * model.pole_pairs,
            psi: AlphaBeta::new(model.flux_pm_wb * c, model.flux_pm_wb * s),
            i_prev: AlphaBeta::ZERO,
        }
    }

    /// Current estimate ψ̂_αβ [Wb].
    pub fn psi(&self) -> AlphaBeta<T> {
        self.psi
    }

    /// One update at sample k (spec §3.1 discrete form):
    /// ψ_k = ψ_{k−1} + T_s (v_{k−1} − R̂_s (i_k + i_{k−1})/2) [+ hybrid correction],
    /// with `v_prev` the voltage applied over [k−1, k] and `theta_elec` the rotor angle used by the
    /// `Hybrid` current model (encoder or observer; ignored by `Pure`).
    #[inline]
    pub fn update(&mut self, i_ab: AlphaBeta<T>, v_prev: AlphaBeta<T>, theta_elec: T) -> FluxEstimate<T> {
        let m = &self.model;
        let i_mid = (i_ab + self.i_prev) * T::HALF;
        let dv = v_prev - i_mid * m.rs_ohm;
        let mut psi = self.psi + dv * self.ts;
        if let FluxEstimatorKind::Hybrid { .. } = self.kind {
            let (s, c) = theta_elec.sin_cos();
            let i_dq = i_ab.to_dq(s, c);
            let psi_cm = Dq::new(m.ld_h * i_dq.d + m.flux_pm_wb, m.lq_h * i_dq.q).to_alpha_beta(s, c);
            psi = psi + (psi_cm - self.psi) * self.wc_ts;
        }
        self.psi = psi;
        self.i_prev = i_ab;
        FluxEstimate {
            psi,
            magnitude: psi.norm(),
            angle: psi.angle(),
            torque: self.torque_k * psi.cross(i_ab),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_integrator_tracks_rotating_flux_exactly_at_zero_resistance() {
        // v = dψ/dt for ψ = Φ e^{jωt}; with the ZOH average voltage over each period the discrete
        // integrator is exact.
        let m = MotorModel { rs_ohm: 0.0, ld_h: 1e-3, lq_h: 1e-3, flux_pm_wb: 0.15, pole_pairs: 3.0 };
        let ts = 20e-6;
        let w = 1200.0;
        let mut est = FluxEstimator::new(FluxEstimatorKind::Pure, m, ts, 0.0);
        for k in 1..1000 {
            let (t0, t1) = ((k - 1) as f64 * ts, k as f64 * ts);
            let dpsi = AlphaBeta::new(
                0.15 * (Real::cos(w * t1) - Real::cos(w * t0)),
                0.15 * (Real::sin(w * t1) - Real::sin(w * t0)),
            );
            let e = est.update(AlphaBeta::ZERO, dpsi * (1.0 / ts), 0.0);
            assert!((e.magnitude - 0.15).abs() < 1e-12);
            assert!((pmsm::math::wrap_pi(e.angle - w * t1)).abs() < 1e-9);
        }
    }

    #[test]
    fn hybrid_converges_to_current_model_at_standstill() {
        let m = MotorModel { rs_ohm: 0.45, ld_h: 0.54e-3, lq_h: 1.05e-3, flux_pm_wb: 0.148, pole_pairs: 3.0 };
        let mut est = FluxEstimator::new(FluxEstimatorKind::Hybrid { corner_rad_s: 300.0 }, m, 20e-6, 0.0);
        // Start with a wrong flux: no voltage, no current. The current model says (Φ_f, 0).
        est.psi = AlphaBeta::new(0.1, 0.05);
        let mut e = FluxEstimate::default();
        for _ in 0..5000 {
            e = est.update(AlphaBeta::ZERO, AlphaBeta::ZERO, 0.0);
        }
        assert!((e.psi.alpha - 0.148).abs() < 1e-6 && e.psi.beta.abs() < 1e-6);
    }
}
