//! Active-flux angle cross-check (spec motor-control §5.5).

use pmsm::math::wrap_2pi;
use pmsm::{AlphaBeta, Real};

/// Active-flux angle θ̂_af = atan2(ψ̂_β − L_q i_β, ψ̂_α − L_q i_α), wrapped to [0, 2π) \[rad\]
/// (spec motor-control §5.5). The active flux ψ_s − L_q i_s = ((L_d − L_q) i_d + Φ_f, 0) lies on
/// the d axis of an IPMSM, so θ̂_af is an independent estimate of θ_e for debugging the MRAS,
/// valid while (L_d − L_q) i_d + Φ_f > 0.
///
/// * `psi_ab`: estimated stator flux ψ̂_αβ \[Wb\] (e.g. the DTC flux estimator, spec §3.1);
/// * `i_ab`: measured stator current i_αβ \[A\];
/// * `lq_h`: L_q of the controller's model \[H\].
#[inline]
pub fn active_flux_angle<T: Real>(psi_ab: AlphaBeta<T>, i_ab: AlphaBeta<T>, lq_h: T) -> T {
    wrap_2pi((psi_ab.beta - lq_h * i_ab.beta).atan2(psi_ab.alpha - lq_h * i_ab.alpha))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pmsm::math::wrap_pi;
    use pmsm::{Dq, MechParams, MotorParams};

    #[test]
    fn active_flux_lies_on_the_d_axis() {
        let m = pmsm::Machine::new(MotorParams::default(), MechParams::default()).unwrap();
        for (k, i) in [Dq::new(0.0, 0.0), Dq::new(-30.0, 60.0), Dq::new(-80.0, -40.0), Dq::new(20.0, 10.0)]
            .into_iter()
            .enumerate()
        {
            let theta_mech = 0.4 + 0.9 * k as f64;
            let x = pmsm::MachineState { psi: m.flux_dq(i), speed_mech: 0.0, theta_mech };
            let o = m.outputs(&x);
            let th = active_flux_angle(o.psi_ab, o.i_ab, m.motor.lq_h);
            assert!((0.0..core::f64::consts::TAU).contains(&th));
            assert!(wrap_pi(th - o.theta_elec).abs() < 1e-12, "{i:?}: {th} vs {}", o.theta_elec);
        }
    }
}
