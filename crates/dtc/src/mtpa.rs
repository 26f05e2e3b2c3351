//! Maximum-torque-per-ampere flux reference (spec motor-control §4).
//!
//! All forms are the numerically stable rewrites of spec §4.5 (no cancellation in f32).

use pmsm::MotorModel;
use pmsm::frames::Dq;
use pmsm::math::Real;

/// MTPA solver for one machine model.
#[derive(Clone, Copy, Debug)]
pub struct Mtpa<T> {
    model: MotorModel<T>,
    /// ΔL = L_q − L_d [H].
    dl: T,
    /// b = Φ_f/(2ΔL) [A] (∞ for ΔL ≤ 0: the locus degenerates to i_d = 0).
    b: T,
    salient: bool,
    /// (3/2) p.
    k: T,
    /// Torque limit T_max [N·m].
    t_max: T,
}

impl<T: Real> Mtpa<T> {
    /// Builds the solver; T_max is the MTPA torque at `i_max` [A] (spec §4.3, §6.2).
    pub fn new(model: MotorModel<T>, i_max: T) -> Self {
        let dl = model.lq_h - model.ld_h;
        let salient = dl > T::ZERO;
        let b = if salient { model.flux_pm_wb / (T::from_f64(2.0) * dl) } else { T::ZERO };
        let mut s = Self { model, dl, b, salient, k: T::from_f64(1.5) * model.pole_pairs, t_max: T::ZERO };
        s.t_max = s.torque(s.currents_from_magnitude(i_max));
        s
    }

    /// T_max = T_e(MTPA at I_max) [N·m].
    pub fn t_max(&self) -> T {
        self.t_max
    }

    /// The machine model used.
    pub fn model(&self) -> &MotorModel<T> {
        &self.model
    }

    /// i_d on the locus for a given i_q: i_d = −i_q²/(b + √(b² + i_q²)) [A] (spec §4.1, §4.5).
    #[inline]
    pub fn id_from_iq(&self, iq: T) -> T {
        if !self.salient {
            return T::ZERO;
        }
        -(iq * iq) / (self.b + (self.b * self.b + iq * iq).sqrt())
    }

    /// MTPA currents for a current magnitude |I_s| (corrected Eq. 17/19, stable form):
    /// i_d = −(|I_s|²/2)/(a + √(a² + |I_s|²/2)), a = Φ_f/(4ΔL); i_q = √(|I_s|² − i_d²) ≥ 0.
    pub fn currents_from_magnitude(&self, i_s: T) -> Dq<T> {
        let i2 = i_s * i_s;
        let id = if self.salient {
            let a = self.b * T::HALF;
            -(i2 * T::HALF) / (a + (a * a + i2 * T::HALF).sqrt())
        } else {
            T::ZERO
        };
        Dq::new(id, (i2 - id * id).max(T::ZERO).sqrt())
    }

    /// T_e = (3/2) p i_q (Φ_f − ΔL i_d) [N·m] (Eq. 2).
    #[inline]
    pub fn torque(&self, i: Dq<T>) -> T {
        self.k * i.q * (self.model.flux_pm_wb - self.dl * i.d)
    }

    /// Stator flux magnitude ψ = √((Φ_f + L_d i_d)² + (L_q i_q)²) [Wb] (Eq. 9).
    #[inline]
    pub fn flux(&self, i: Dq<T>) -> T {
        (self.model.flux_pm_wb + self.model.ld_h * i.d).hypot2(self.model.lq_h * i.q)
    }

    /// T* → MTPA currents (spec §4.2): |T*| clamped to T_max, Newton on |i_q| with a fixed
    /// 8 iterations from i_q⁰ = |T*|/((3/2) p Φ_f), sign(T*) applied to i_q at the end.
    #[inline]
    pub fn currents(&self, t_ref: T) -> Dq<T> {
        let t = t_ref.abs().min(self.t_max);
        let phi = self.model.flux_pm_wb;
        let mut iq = t / (self.k * phi);
        if self.salient {
            for _ in 0..8 {
                let root = (self.b * self.b + iq * iq).sqrt();
                let id = -(iq * iq) / (self.b + root);
                let f = self.k * iq * (phi - self.dl * id) - t;
                let df = self.k * ((phi - self.dl * id) + self.dl * iq * iq / root);
                iq -= f / df;
            }
        }
        let id = self.id_from_iq(iq);
        Dq::new(id, if t_ref < T::ZERO { -iq } else { iq })
    }

    /// ψ* for a torque reference [Wb] (spec §4.2).
    #[inline]
    pub fn flux_ref(&self, t_ref: T) -> T {
        self.flux(self.currents(t_ref))
    }
}

/// Base speed along MTPA, mechanical (Eq. 21, R_s neglected): Ω_b = V_sn/(p ψ(MTPA at I_max)) [rad/s].
pub fn base_speed_mech(m: &pmsm::MotorParams) -> f64 {
    let s = Mtpa::<f64>::new(MotorModel::from_motor(m), m.i_max_a);
    let i = s.currents_from_magnitude(m.i_max_a);
    m.v_sn_v / (m.p() * s.flux(i))
}

/// End of MTPA, mechanical (Eq. 24): Ω_end = V_sn/(p Φ_f) [rad/s].
pub fn end_of_mtpa_speed_mech(m: &pmsm::MotorParams) -> f64 {
    m.v_sn_v / (m.p() * m.flux_pm_wb)
}

/// Corrected Eq. (22)–(23): the MTPA point on the voltage ellipse at mechanical speed Ω [rad/s],
/// valid for Ω_b ≤ Ω ≤ Ω_end. Returns (i_dt, i_qt) [A].
pub fn voltage_limited_point(m: &pmsm::MotorParams, speed_mech: f64) -> Dq<f64> {
    let (ld, lq, phi) = (m.ld_h, m.lq_h, m.flux_pm_wb);
    let dl = lq - ld;
    let s = lq * lq + ld * ld;
    let a = phi * (lq * lq - 2.0 * lq * ld + 2.0 * ld * ld) / (2.0 * dl * s);
    let v = m.v_sn_v / (m.p() * speed_mech);
    let rhs = (v * v - phi * phi) / s;
    let id = a - Real::sqrt(a * a + rhs);
    let iq = Real::sqrt((id * id - phi * id / dl).max(0.0));
    Dq::new(id, iq)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solver<T: Real>() -> Mtpa<T> {
        Mtpa::new(MotorModel::from_motor(&pmsm::MotorParams::table1_reproduce()), T::from_f64(94.0))
    }

    #[test]
    fn round_trip_and_locus() {
        let s = solver::<f64>();
        for k in 0..=65 {
            let t = k as f64;
            let i = s.currents(t);
            assert!((s.torque(i) - t).abs() <= 1e-9 * t.max(1.0), "T={t}");
            // Locus ΔL(i_d² − i_q²) = Φ_f i_d.
            let dl = 0.51e-3;
            assert!((dl * (i.d * i.d - i.q * i.q) - 0.148 * i.d).abs() < 1e-12);
        }
        // Clamping at T_max, sign symmetry.
        assert!((s.torque(s.currents(100.0)) - s.t_max()).abs() < 1e-9);
        let (a, b) = (s.currents(20.0), s.currents(-20.0));
        assert_eq!(a.d, b.d);
        assert_eq!(a.q, -b.q);
    }
}
