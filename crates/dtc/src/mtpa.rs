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

/// Points of a [`FluxRefTable`].
pub const FLUX_REF_POINTS: usize = 33;

/// A tabulated MTPA flux reference ψ*(|T*|) for a saturated machine: the MTPA of its flux map
/// (`pmsm::fluxmap::FluxMap::mtpa_curve`) at [`FLUX_REF_POINTS`] current magnitudes from 0 to
/// I_max, interpolated in T by monotone cubic Hermite segments (Fritsch–Carlson slopes), |T*|
/// clamped to the table's T_max = T(I_max). Braking uses the motoring curve (a map symmetric in
/// i_q). Used in place of the closed-form [`Mtpa::flux_ref`] when the controller is given one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluxRefTable<T> {
    torque: [T; FLUX_REF_POINTS],
    flux: [T; FLUX_REF_POINTS],
    slope: [T; FLUX_REF_POINTS],
}

/// A [`FluxRefTable`] was given points it cannot use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluxRefTableError {
    /// Not exactly [`FLUX_REF_POINTS`] points.
    Count,
    /// Torque not strictly increasing from 0, or a value not finite / flux not positive.
    NotIncreasing,
}

impl<T: Real> FluxRefTable<T> {
    /// From (T_k [N·m], ψ_k [Wb]) pairs with T_0 = 0 and T strictly increasing (slopes computed in
    /// f64, then everything rounded to `T`).
    pub fn from_points(points: &[(f64, f64)]) -> Result<Self, FluxRefTableError> {
        if points.len() != FLUX_REF_POINTS {
            return Err(FluxRefTableError::Count);
        }
        let ok = points[0].0 == 0.0
            && points.iter().all(|p| p.0.is_finite() && p.1.is_finite() && p.1 > 0.0)
            && points.windows(2).all(|w| w[1].0 > w[0].0);
        if !ok {
            return Err(FluxRefTableError::NotIncreasing);
        }
        let n = FLUX_REF_POINTS;
        let delta: [f64; FLUX_REF_POINTS] = core::array::from_fn(|k| {
            if k + 1 < n { (points[k + 1].1 - points[k].1) / (points[k + 1].0 - points[k].0) } else { 0.0 }
        });
        let slope: [f64; FLUX_REF_POINTS] = core::array::from_fn(|k| {
            if k == 0 {
                delta[0]
            } else if k == n - 1 {
                delta[n - 2]
            } else if delta[k - 1] * delta[k] <= 0.0 {
                0.0
            } else {
                // Fritsch–Carlson: weighted harmonic mean of the neighbouring secants.
                let (h0, h1) = (points[k].0 - points[k - 1].0, points[k + 1].0 - points[k].0);
                let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
                (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k])
            }
        });
        Ok(Self {
            torque: core::array::from_fn(|k| T::from_f64(points[k].0)),
            flux: core::array::from_fn(|k| T::from_f64(points[k].1)),
            slope: core::array::from_fn(|k| T::from_f64(slope[k])),
        })
    }

    /// Converts to another scalar type (through f64).
    pub fn cast<U: Real>(&self) -> FluxRefTable<U> {
        FluxRefTable {
            torque: self.torque.map(|x| U::from_f64(x.to_f64())),
            flux: self.flux.map(|x| U::from_f64(x.to_f64())),
            slope: self.slope.map(|x| U::from_f64(x.to_f64())),
        }
    }

    /// T_max = T(I_max) [N·m].
    pub fn t_max(&self) -> T {
        self.torque[FLUX_REF_POINTS - 1]
    }

    /// ψ*(T*) [Wb]: |T*| clamped to T_max, the segment found by bisection (a fixed 5 halvings of
    /// the 32 segments) and the cubic Hermite segment evaluated.
    #[inline]
    pub fn flux_ref(&self, t_ref: T) -> T {
        let t = t_ref.abs().min(self.t_max());
        let (mut lo, mut hi) = (0usize, FLUX_REF_POINTS - 1);
        for _ in 0..5 {
            let mid = (lo + hi) / 2;
            if t >= self.torque[mid] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let h = self.torque[hi] - self.torque[lo];
        let s = (t - self.torque[lo]) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let two = T::from_f64(2.0);
        let three = T::from_f64(3.0);
        let h00 = two * s3 - three * s2 + T::ONE;
        let h10 = s3 - two * s2 + s;
        let h01 = three * s2 - two * s3;
        let h11 = s3 - s2;
        h00 * self.flux[lo] + h10 * h * self.slope[lo] + h01 * self.flux[hi] + h11 * h * self.slope[hi]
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

    #[test]
    fn a_table_of_the_closed_form_reproduces_it() {
        let s = solver::<f64>();
        let pts: [(f64, f64); FLUX_REF_POINTS] = core::array::from_fn(|k| {
            let i = s.currents_from_magnitude(94.0 * k as f64 / (FLUX_REF_POINTS - 1) as f64);
            (s.torque(i), s.flux(i))
        });
        let tab = FluxRefTable::<f64>::from_points(&pts).unwrap();
        assert!((tab.t_max() - s.t_max()).abs() < 1e-9);
        let mut worst: f64 = 0.0;
        for k in 0..=700 {
            let t = 0.1 * k as f64 - 2.0;
            worst = worst.max((tab.flux_ref(t) - s.flux_ref(t)).abs());
        }
        // 3.1 µWb worst (near T = 0, where ψ* is flat), far inside the flux hysteresis band.
        assert!(worst < 5e-6, "{worst} Wb");
        assert_eq!(tab.flux_ref(-20.0), tab.flux_ref(20.0));
        let f32tab = tab.cast::<f32>();
        assert!((f32tab.flux_ref(40.0) as f64 - s.flux_ref(40.0)).abs() < 1e-5);
        let mut bad = pts;
        bad[3].0 = bad[2].0;
        assert_eq!(FluxRefTable::<f64>::from_points(&bad), Err(FluxRefTableError::NotIncreasing));
        assert_eq!(FluxRefTable::<f64>::from_points(&pts[1..]), Err(FluxRefTableError::Count));
    }
}
