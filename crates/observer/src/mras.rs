//! The MRAS observer itself (spec motor-control §5.1–§5.3).

use crate::params::{Discretisation, MrasLaw, MrasParams, VoltageTiming};
use pmsm::math::wrap_2pi;
use pmsm::{AlphaBeta, Dq, ParamError, Real};
use serde::Serialize;

/// What one [`Mras::update`] returns, all for the sample instant k of the currents passed in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MrasEstimate<T> {
    /// Estimated electrical speed ω̂_e,k \[rad/s\] (PI output of spec §5.2, after saturation).
    pub speed_elec: T,
    /// Estimated mechanical speed Ω̂_k = ω̂_e,k / p \[rad/s\].
    pub speed_mech: T,
    /// Ω̂ after the first-order low-pass of `speed_filter_tau_s` (2 ms by default) \[rad/s\].
    /// Informational: the speed controller may run its own filter (spec §5.4, §6.3).
    pub speed_mech_filtered: T,
    /// Estimated electrical angle θ̂_e,k ∈ [0, 2π) \[rad\] of the sample instant k: the angle the
    /// currents were rotated with, and the one the controller should use at step k (spec §5.3).
    pub theta_elec: T,
    /// Adaptation signal ε of the selected law \[A²\] (spec §5.2).
    pub epsilon: T,
    /// Measured currents rotated with θ̂_e,k, unprimed \[A\].
    pub i_dq: Dq<T>,
    /// Model error e = i' − î' at instant k \[A\] (spec §5.1).
    pub current_error: Dq<T>,
    /// True when ω̂_e sat at ±p·`speed_mech_max` this step (integrator held).
    pub saturated: bool,
    /// True when a non-finite input was rejected: the state was held and θ̂ advanced with the
    /// last speed.
    pub input_rejected: bool,
}

/// Coefficients precomputed from the observer model at construction.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coeffs<T> {
    /// R/L_d \[1/s\].
    a: T,
    /// R/L_q \[1/s\].
    b: T,
    /// L_q/L_d.
    r: T,
    /// L_d/L_q.
    inv_r: T,
    /// 1/L_d, 1/L_q \[1/H\].
    inv_ld: T,
    inv_lq: T,
    /// Φ_f/L_d \[A\]: the primed-current offset.
    flux_over_ld: T,
    /// R_s Φ_f/L_d \[V\]: the primed-voltage offset.
    rs_flux_over_ld: T,
    /// Law weights: ε = w_d e_d î'_q − w_q e_q î'_d.
    w_d: T,
    w_q: T,
    /// e^{m T_s}, m = −(a + b)/2 (exact ZOH only).
    exp_m_ts: T,
    /// (a − b)/2 \[1/s\] (exact ZOH only).
    h: T,
    /// T_s/2 \[s\].
    half_ts: T,
    /// Series coefficients of the exact ZOH (exact ZOH only).
    series: Series<T>,
    /// 1/p.
    inv_p: T,
    /// Low-pass coefficient 1 − e^{−T_s/τ} (1 when τ = 0).
    lpf_alpha: T,
    /// p·Ω_max \[rad/s\].
    speed_elec_max: T,
}

/// IPMSM MRAS speed and angle observer (spec motor-control §5), generic over the scalar
/// (f64 in the simulator, f32 on a Cortex-M4F). No heap; [`Mras::update`] cannot fail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mras<T: Real = f64> {
    params: MrasParams<T>,
    k: Coeffs<T>,
    /// Adjustable-model state î' = (î'_d, î'_q) at the last processed instant \[A\], primed.
    i_model: Dq<T>,
    /// ∫ε dt \[A²·s\].
    integral: T,
    /// ω̂_e of the last update \[rad/s\]; held over the next control interval.
    speed_elec: T,
    /// θ̂_e of the next sample instant \[rad\], in [0, 2π).
    theta_next: T,
    /// (sin, cos) of `theta_next`, propagated by rotation and re-synchronised with libm.
    trig_next: (T, T),
    /// (sin, cos) of the mid-interval angle θ̂_e,k+1 − ω̂_e,k T_s/2 for the next update.
    trig_mid: (T, T),
    /// Updates since `trig_next` was last computed by libm.
    since_sync: u32,
    /// Filtered Ω̂ \[rad/s\].
    speed_mech_filtered: T,
    /// Number of samples rejected for non-finite inputs.
    rejected: u32,
}

impl<T: Real> Mras<T> {
    /// Validates `params` and builds the observer in the initial state of spec §5.3:
    /// ω̂_e(0) = `speed_elec0` (0 by default), integrator 0, θ̂_e(0) = `theta_elec0` (wrapped),
    /// î'(0) = (Φ_f/L_d, 0) (zero current).
    pub fn new(params: MrasParams<T>) -> Result<Self, ParamError> {
        params.validate()?;
        let m = &params.model;
        let a = m.rs_ohm / m.ld_h;
        let b = m.rs_ohm / m.lq_h;
        let r = m.lq_h / m.ld_h;
        let (w_d, w_q) = match params.law {
            MrasLaw::Weighted => (T::ONE, T::ONE),
            MrasLaw::Paper28 => (m.ld_h / m.lq_h, m.lq_h / m.ld_h),
            MrasLaw::Identity => (m.lq_h / m.ld_h, m.ld_h / m.lq_h),
        };
        let tau = params.speed_filter_tau_s;
        let lpf_alpha = if tau > T::ZERO { T::ONE - (-(params.ts_s / tau)).exp() } else { T::ONE };
        let k = Coeffs {
            a,
            b,
            r,
            inv_r: m.ld_h / m.lq_h,
            inv_ld: T::ONE / m.ld_h,
            inv_lq: T::ONE / m.lq_h,
            flux_over_ld: m.flux_pm_wb / m.ld_h,
            rs_flux_over_ld: m.rs_ohm * m.flux_pm_wb / m.ld_h,
            w_d,
            w_q,
            exp_m_ts: (-(T::HALF * (a + b) * params.ts_s)).exp(),
            h: T::HALF * (a - b),
            half_ts: T::HALF * params.ts_s,
            series: Series::new(),
            inv_p: T::ONE / m.pole_pairs,
            lpf_alpha,
            speed_elec_max: m.pole_pairs * params.speed_mech_max,
        };
        let mut s = Self {
            params,
            k,
            i_model: Dq::new(T::ZERO, T::ZERO),
            integral: T::ZERO,
            speed_elec: T::ZERO,
            theta_next: T::ZERO,
            trig_next: (T::ZERO, T::ONE),
            trig_mid: (T::ZERO, T::ONE),
            since_sync: 0,
            speed_mech_filtered: T::ZERO,
            rejected: 0,
        };
        s.reset();
        Ok(s)
    }

    /// Returns to the initial state of spec §5.3 (see [`Mras::new`]).
    pub fn reset(&mut self) {
        self.i_model = Dq::new(self.k.flux_over_ld, T::ZERO);
        self.integral = T::ZERO;
        self.speed_elec = self.params.speed_elec0;
        self.set_theta_next(wrap_2pi(self.params.theta_elec0), self.params.speed_elec0);
        self.speed_mech_filtered = self.params.speed_elec0 * self.k.inv_p;
        self.rejected = 0;
    }

    /// Flying start: sets the adjustable-model state to the measured current `i_ab` \[A\] rotated
    /// with the present θ̂_e, instead of the zero current of spec §5.3. Call it once, just before
    /// the first [`Mras::update`], with the current sampled at that instant, when the machine
    /// already carries current (e.g. a hand-over from a sensored start); it removes the initial
    /// model-error spike (K_p ε of several hundred rad/s). Ignored if `i_ab` is not finite.
    pub fn init_model_current(&mut self, i_ab: AlphaBeta<T>) {
        if i_ab.alpha.is_finite() && i_ab.beta.is_finite() {
            let (s, c) = self.trig_next;
            let i = i_ab.to_dq(s, c);
            self.i_model = Dq::new(i.d + self.k.flux_over_ld, i.q);
        }
    }

    /// One observer step at sample instant k (spec §3.7 step 3, §5):
    /// * `i_ab`: measured stator current i_αβ(k) \[A\];
    /// * `v_ab_prev`: inverter voltage v_αβ applied (held) over \[k−1, k\] \[V\]; zero at k = 0.
    ///
    /// Order: (1) rotate `v_ab_prev` into the estimated frame with θ̂_e,k − ω̂_e,k−1 T_s/2 (or θ̂_e,k,
    /// see [`VoltageTiming`]); (2) advance the adjustable model from k−1 to k with ω̂_e,k−1;
    /// (3) rotate `i_ab` with θ̂_e,k, prime it; (4) ε from e = i' − î'; (5) PI → ω̂_e,k (saturated,
    /// anti-windup); (6) θ̂_e,k+1 = wrap(θ̂_e,k + T_s ω̂_e,k). Non-finite inputs are rejected
    /// (state held, angle advanced with the held speed).
    ///
    /// One libm sin/cos every [`TRIG_RESYNC`] updates: in between, sin/cos of θ̂_e,k and of the
    /// mid-interval angle are propagated by rotation through the half step T_s ω̂_e/2 (a
    /// bit-reproducible polynomial; drift < 10⁻¹³ in f64).
    #[inline]
    pub fn update(&mut self, i_ab: AlphaBeta<T>, v_ab_prev: AlphaBeta<T>) -> MrasEstimate<T> {
        // By reference: a copy of the coefficients was a memcpy per update.
        let k = &self.k;
        let ts = self.params.ts_s;
        let theta = self.theta_next;
        let w_prev = self.speed_elec;
        if !(i_ab.alpha.is_finite()
            && i_ab.beta.is_finite()
            && v_ab_prev.alpha.is_finite()
            && v_ab_prev.beta.is_finite())
        {
            self.rejected = self.rejected.saturating_add(1);
            self.set_theta_next(wrap_2pi(theta + ts * w_prev), w_prev);
            return MrasEstimate {
                speed_elec: w_prev,
                speed_mech: w_prev * self.k.inv_p,
                speed_mech_filtered: self.speed_mech_filtered,
                theta_elec: theta,
                input_rejected: true,
                ..MrasEstimate::default()
            };
        }
        let (s, c) = self.trig_next;

        // (1) Voltage into the estimated frame, primed.
        let v = match self.params.voltage_timing {
            VoltageTiming::MidInterval => {
                // sin/cos(θ̂_e,k − ω̂_e,k−1 T_s/2), prepared by the previous update.
                let (sm, cm) = self.trig_mid;
                v_ab_prev.to_dq(sm, cm)
            }
            VoltageTiming::SampleInstant => v_ab_prev.to_dq(s, c),
        };
        let vp = Dq::new(v.d + k.rs_flux_over_ld, v.q);

        // (2) Adjustable model, k−1 → k, with the speed held over the interval.
        let im = self.i_model;
        let im = match self.params.discretisation {
            Discretisation::ForwardEuler => {
                let dd = -k.a * im.d + w_prev * k.r * im.q + vp.d * k.inv_ld;
                let dq = -k.b * im.q - w_prev * k.inv_r * im.d + vp.q * k.inv_lq;
                Dq::new(im.d + ts * dd, im.q + ts * dq)
            }
            Discretisation::ExactZoh => zoh_step(k, ts, w_prev, im, vp),
        };
        self.i_model = im;

        // (3) Reference model: measured currents in the estimated frame, primed.
        let i_dq = i_ab.to_dq(s, c);
        let ip = Dq::new(i_dq.d + k.flux_over_ld, i_dq.q);

        // (4) Error and adaptation signal (spec §5.2).
        let e = Dq::new(ip.d - im.d, ip.q - im.q);
        let eps = k.w_d * e.d * im.q - k.w_q * e.q * im.d;

        // (5) PI with saturation and conditional integration.
        let p = &self.params;
        let integral = self.integral + ts * eps;
        let raw = p.kp * eps + p.ki * integral + p.speed_elec0;
        let (speed, saturated) = if raw > k.speed_elec_max {
            (k.speed_elec_max, true)
        } else if raw < -k.speed_elec_max {
            (-k.speed_elec_max, true)
        } else {
            (raw, false)
        };
        // Integrate unless that pushes further into the limit (NaN-safe: a NaN ε never lands here,
        // inputs are finite and the model is stable).
        if !saturated || (raw > T::ZERO) != (eps > T::ZERO) {
            self.integral = integral;
        }
        self.speed_elec = speed;

        // (6) Angle for the next sample; informational filter.
        self.advance_angle(theta, (s, c), speed);
        let speed_mech = speed * self.k.inv_p;
        self.speed_mech_filtered += self.k.lpf_alpha * (speed_mech - self.speed_mech_filtered);

        MrasEstimate {
            speed_elec: speed,
            speed_mech,
            speed_mech_filtered: self.speed_mech_filtered,
            theta_elec: theta,
            epsilon: eps,
            i_dq,
            current_error: e,
            saturated,
            input_rejected: false,
        }
    }

    /// Sets θ̂_e,k+1 and its (sin, cos) from libm, and the mid-interval (sin, cos) of
    /// θ̂_e,k+1 − `speed_elec` T_s/2 from them.
    #[inline]
    fn set_theta_next(&mut self, theta: T, speed_elec: T) {
        let (s, c) = theta.sin_cos();
        let (sh, ch) = small_sin_cos(speed_elec * self.k.half_ts);
        self.theta_next = theta;
        self.trig_next = (s, c);
        self.trig_mid = (s * ch - c * sh, c * ch + s * sh);
        self.since_sync = 0;
    }

    /// θ̂_e,k+1 = wrap(θ̂_e,k + T_s ω̂_e,k) (spec §5.3). The (sin, cos) of the mid-interval angle
    /// θ̂_e,k + T_s ω̂_e,k/2 and of θ̂_e,k+1 follow from those of θ̂_e,k by two rotations through the
    /// half step (small-angle polynomial); libm recomputes them every [`TRIG_RESYNC`] updates,
    /// which bounds their drift from sin/cos θ̂ to ~10⁻¹³ (f64).
    #[inline]
    fn advance_angle(&mut self, theta: T, (s, c): (T, T), speed_elec: T) {
        let next = wrap_step(theta + self.params.ts_s * speed_elec);
        if self.since_sync + 1 >= TRIG_RESYNC {
            self.set_theta_next(next, speed_elec);
        } else {
            let (sh, ch) = small_sin_cos(speed_elec * self.k.half_ts);
            let (sm, cm) = (s * ch + c * sh, c * ch - s * sh);
            self.theta_next = next;
            self.trig_mid = (sm, cm);
            self.trig_next = (sm * ch + cm * sh, cm * ch - sm * sh);
            self.since_sync += 1;
        }
    }

    /// The validated parameters.
    #[inline]
    pub fn params(&self) -> &MrasParams<T> {
        &self.params
    }

    /// ω̂_e of the last update \[rad/s\] (ω̂_e(0) before the first).
    #[inline]
    pub fn speed_elec(&self) -> T {
        self.speed_elec
    }

    /// Ω̂ = ω̂_e/p of the last update \[rad/s\].
    #[inline]
    pub fn speed_mech(&self) -> T {
        self.speed_elec * self.k.inv_p
    }

    /// Low-pass filtered Ω̂ \[rad/s\].
    #[inline]
    pub fn speed_mech_filtered(&self) -> T {
        self.speed_mech_filtered
    }

    /// θ̂_e predicted for the **next** sample instant, θ̂_e,k+1 ∈ [0, 2π) \[rad\] (θ̂_e(0) before the
    /// first update). The angle of the last processed instant is in [`MrasEstimate::theta_elec`].
    #[inline]
    pub fn theta_elec_next(&self) -> T {
        self.theta_next
    }

    /// Adjustable-model current î_dq at the last processed instant, unprimed \[A\].
    #[inline]
    pub fn model_current(&self) -> Dq<T> {
        Dq::new(self.i_model.d - self.k.flux_over_ld, self.i_model.q)
    }

    /// PI integrator state ∫ε dt \[A²·s\].
    #[inline]
    pub fn integral(&self) -> T {
        self.integral
    }

    /// Number of samples rejected since construction or [`Mras::reset`] (saturates at u32::MAX).
    #[inline]
    pub fn rejected_samples(&self) -> u32 {
        self.rejected
    }
}

/// Period of the libm re-synchronisation of (sin θ̂, cos θ̂) \[updates\].
pub const TRIG_RESYNC: u32 = 256;

/// [`wrap_2pi`] with a fast path for the common case of an angle already in [0, 2π) (one step of
/// |T_s ω̂_e| ≤ 0.2 rad from a wrapped angle leaves it there except once per revolution).
#[inline]
fn wrap_step<T: Real>(x: T) -> T {
    if x >= T::ZERO && x < T::TAU { x } else { wrap_2pi(x) }
}

/// (sin φ, cos φ) for the small mid-interval angle φ = ω̂_e T_s/2: a Taylor polynomial for
/// |φ| ≤ 0.1 (truncation < 3·10⁻¹⁷ relative), libm otherwise. Deterministic on every target.
#[inline]
fn small_sin_cos<T: Real>(phi: T) -> (T, T) {
    if phi.abs() <= T::from_f64(0.1) {
        let z = -(phi * phi);
        // Σ zⁿ/(2n)! and Σ zⁿ/(2n+1)!, n = 0..=4.
        let c = T::ONE
            + z * (T::from_f64(1.0 / 2.0)
                + z * (T::from_f64(1.0 / 24.0)
                    + z * (T::from_f64(1.0 / 720.0) + z * T::from_f64(1.0 / 40_320.0))));
        let sx = T::ONE
            + z * (T::from_f64(1.0 / 6.0)
                + z * (T::from_f64(1.0 / 120.0)
                    + z * (T::from_f64(1.0 / 5_040.0) + z * T::from_f64(1.0 / 362_880.0))));
        (phi * sx, c)
    } else {
        phi.sin_cos()
    }
}

/// 1/(2n)!, n = 0..=9.
const INV_EVEN: [f64; 10] = [
    1.0,
    1.0 / 2.0,
    1.0 / 24.0,
    1.0 / 720.0,
    1.0 / 40_320.0,
    1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    1.0 / 6_402_373_705_728_000.0,
];
/// 1/(2n+1)!, n = 0..=9.
const INV_ODD: [f64; 10] = [
    1.0,
    1.0 / 6.0,
    1.0 / 120.0,
    1.0 / 5_040.0,
    1.0 / 362_880.0,
    1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
    1.0 / 121_645_100_408_832_000.0,
];
/// The power-series coefficients of [`cosh_sinhc`] in the scalar type, converted once when the
/// observer is built (so the f32 step converts no f64 constant at run time).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Series<T> {
    even: [T; 10],
    odd: [T; 10],
}

impl<T: Real> Series<T> {
    fn new() -> Self {
        Self { even: INV_EVEN.map(T::from_f64), odd: INV_ODD.map(T::from_f64) }
    }
}

/// (C, S) = (cosh √z, sinh √z / √z), continued analytically to z < 0 (cos, sin/x).
/// Power series for |z| ≤ 1 (truncation < 10⁻¹⁸), closed forms otherwise.
fn cosh_sinhc<T: Real>(z: T, series: &Series<T>) -> (T, T) {
    if z.abs() <= T::ONE {
        let mut c = T::ZERO;
        let mut s = T::ZERO;
        for n in (0..10).rev() {
            c = c * z + series.even[n];
            s = s * z + series.odd[n];
        }
        (c, s)
    } else if z > T::ZERO {
        let x = z.sqrt();
        let ex = x.exp();
        let inv = T::ONE / ex;
        (T::HALF * (ex + inv), T::HALF * (ex - inv) / x)
    } else {
        let x = (-z).sqrt();
        let (sn, cs) = x.sin_cos();
        (cs, sn / x)
    }
}

/// Exact ZOH step of d/dt î' = A(ω) î' + B v' over T_s (spec §5.3 "allowed upgrade").
/// A = m I + M with m = −(a+b)/2, M = [\[−h, ωr\], \[−ω/r, h\]], M² = (h² − ω²) I, so
/// e^{AT} = e^{mT} (C I + T S M) with (C, S) = [`cosh_sinhc`]((h² − ω²) T²), and
/// Γ = A⁻¹ (e^{AT} − I) B, det A = ab + ω² > 0.
#[inline]
fn zoh_step<T: Real>(k: &Coeffs<T>, ts: T, w: T, im: Dq<T>, vp: Dq<T>) -> Dq<T> {
    let (c, sx) = cosh_sinhc((k.h * k.h - w * w) * ts * ts, &k.series);
    let es = k.exp_m_ts * ts * sx;
    let ec = k.exp_m_ts * c;
    let wr = w * k.r;
    let w_r = w * k.inv_r;
    let f11 = ec - es * k.h;
    let f12 = es * wr;
    let f21 = -(es * w_r);
    let f22 = ec + es * k.h;
    let inv_det = T::ONE / (k.a * k.b + w * w);
    // A⁻¹ = inv_det · [[−b, −ωr], [ω/r, −a]]; N = Φ − I.
    let n11 = f11 - T::ONE;
    let n22 = f22 - T::ONE;
    let g11 = (-k.b * n11 - wr * f21) * inv_det * k.inv_ld;
    let g12 = (-k.b * f12 - wr * n22) * inv_det * k.inv_lq;
    let g21 = (w_r * n11 - k.a * f21) * inv_det * k.inv_ld;
    let g22 = (w_r * f12 - k.a * n22) * inv_det * k.inv_lq;
    Dq::new(
        f11 * im.d + f12 * im.q + g11 * vp.d + g12 * vp.q,
        f21 * im.d + f22 * im.q + g21 * vp.d + g22 * vp.q,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use pmsm::MotorModel;

    fn exact() -> MrasParams<f64> {
        MrasParams::default()
    }

    #[test]
    fn initial_state_is_spec_5_3() {
        let p = MrasParams { theta_elec0: -0.5, ..exact() };
        let m = Mras::new(p).unwrap();
        assert_eq!(m.speed_elec(), 0.0);
        assert_eq!(m.integral(), 0.0);
        assert!((m.theta_elec_next() - (core::f64::consts::TAU - 0.5)).abs() < 1e-15);
        assert_eq!(m.model_current(), Dq::new(0.0, 0.0));
        assert_eq!(m.rejected_samples(), 0);
    }

    #[test]
    fn zero_current_zero_voltage_at_standstill_is_an_equilibrium() {
        for disc in [Discretisation::ForwardEuler, Discretisation::ExactZoh] {
            let mut m = Mras::new(MrasParams { discretisation: disc, ..exact() }).unwrap();
            for _ in 0..1000 {
                let e = m.update(AlphaBeta::ZERO, AlphaBeta::ZERO);
                assert!(e.epsilon.abs() < 1e-9 && e.speed_elec.abs() < 1e-9, "{disc:?} {e:?}");
            }
            assert!(m.model_current().norm() < 1e-9);
        }
    }

    #[test]
    fn laws_weight_the_error_products_as_spec_5_2() {
        // One step from the initial state with a q-current error only: ε = −w_q e_q î'_d.
        let model = MotorModel::<f64>::default();
        let ratio = model.lq_h / model.ld_h;
        let step = |law| {
            let mut m = Mras::new(MrasParams { law, ..exact() }).unwrap();
            m.update(AlphaBeta::new(0.0, 1.0), AlphaBeta::ZERO).epsilon
        };
        let w = step(MrasLaw::Weighted);
        let flux_over_ld = model.flux_pm_wb / model.ld_h;
        assert!((w + flux_over_ld).abs() < 1e-9, "{w}");
        assert!((step(MrasLaw::Paper28) - w * ratio).abs() < 1e-9);
        assert!((step(MrasLaw::Identity) - w / ratio).abs() < 1e-9);
    }

    #[test]
    fn zoh_matches_fine_euler_and_series_matches_closed_form() {
        // Exact step vs. 10 000 tiny Euler steps of the same ODE.
        let p = MrasParams { discretisation: Discretisation::ExactZoh, ..exact() };
        let m = Mras::new(p).unwrap();
        let (w, im, vp) = (1200.0, Dq::new(250.0, 40.0), Dq::new(-50.0, 190.0));
        let exact_step = zoh_step(&m.k, 20e-6, w, im, vp);
        let n = 10_000;
        let h = 20e-6 / n as f64;
        let mut x = im;
        let k = &m.k;
        for _ in 0..n {
            // Midpoint (RK2) to make the reference accurate to ~1e-12.
            let f = |x: Dq<f64>| {
                Dq::new(
                    -k.a * x.d + w * k.r * x.q + vp.d * k.inv_ld,
                    -k.b * x.q - w * x.d / k.r + vp.q * k.inv_lq,
                )
            };
            let d1 = f(x);
            let d2 = f(Dq::new(x.d + 0.5 * h * d1.d, x.q + 0.5 * h * d1.q));
            x = Dq::new(x.d + h * d2.d, x.q + h * d2.q);
        }
        assert!(
            (x.d - exact_step.d).abs() < 1e-9 && (x.q - exact_step.q).abs() < 1e-9,
            "{x:?} {exact_step:?}"
        );
        for z in [-1.0, -0.3, 0.5, 1.0, 1.5, -2.0] {
            let (c, s) = cosh_sinhc(z, &Series::new());
            let (c2, s2) = if z > 0.0 {
                let x: f64 = Real::sqrt(z);
                (0.5 * (Real::exp(x) + Real::exp(-x)), 0.5 * (Real::exp(x) - Real::exp(-x)) / x)
            } else {
                let x: f64 = Real::sqrt(-z);
                (Real::cos(x), Real::sin(x) / x)
            };
            assert!((c - c2).abs() < 1e-15 && (s - s2).abs() < 1e-15, "{z}");
        }
        // Tiny z: the series is 1 + z/2 and 1 + z/6 to rounding.
        let (c, s) = cosh_sinhc(1e-9, &Series::new());
        assert!((c - (1.0 + 0.5e-9)).abs() < 1e-16 && (s - (1.0 + 1e-9 / 6.0)).abs() < 1e-16);
        for phi in [-0.1, -0.03, 0.0, 1e-9, 0.07, 0.1, 0.2] {
            let (s, c) = small_sin_cos(phi);
            assert!((s - Real::sin(phi)).abs() < 1e-17 && (c - Real::cos(phi)).abs() < 2e-16, "{phi}");
        }
    }

    #[test]
    fn propagated_trig_stays_on_the_angle() {
        // 1 s at ±1200 rad/s electrical and at a crawl: (sin, cos) used for the rotations stay
        // within 1e-13 of libm's sin/cos of θ̂ and on the unit circle.
        for w0 in [1200.0, -1200.0, 0.3] {
            let mut m = Mras::new(MrasParams { kp: 0.0, ki: 0.0, speed_elec0: w0, ..exact() }).unwrap();
            let mut worst: f64 = 0.0;
            for _ in 0..50_000 {
                m.update(AlphaBeta::ZERO, AlphaBeta::ZERO);
                let (s, c) = m.trig_next;
                let (s2, c2) = Real::sin_cos(m.theta_elec_next());
                worst = worst.max((s - s2).abs()).max((c - c2).abs());
            }
            let (sm, cm) = m.trig_mid;
            let (sm2, cm2) = Real::sin_cos(m.theta_elec_next() - 0.5 * 20e-6 * w0);
            worst = worst.max((sm - sm2).abs()).max((cm - cm2).abs());
            assert!(worst < 1e-13, "{w0}: {worst}");
            let (s, c) = m.trig_next;
            assert!((s * s + c * c - 1.0).abs() < 1e-13);
        }
    }

    #[test]
    fn non_finite_inputs_are_rejected_and_state_is_held() {
        let mut m = Mras::new(MrasParams { speed_elec0: 100.0, ..exact() }).unwrap();
        let before = m;
        let e = m.update(AlphaBeta::new(f64::NAN, 0.0), AlphaBeta::ZERO);
        assert!(e.input_rejected && e.speed_elec == 100.0 && e.theta_elec == 0.0);
        assert_eq!(m.rejected_samples(), 1);
        assert_eq!(m.model_current(), before.model_current());
        assert!((m.theta_elec_next() - 100.0 * 20e-6).abs() < 1e-15);
        let e = m.update(AlphaBeta::ZERO, AlphaBeta::new(0.0, f64::INFINITY));
        assert!(e.input_rejected && m.rejected_samples() == 2);
        m.reset();
        assert_eq!(m.rejected_samples(), 0);
    }

    #[test]
    fn speed_saturates_without_integrator_windup() {
        let mut m = Mras::new(MrasParams { speed_mech_max: 100.0, ..exact() }).unwrap();
        // A huge q-current error: K_p ε alone is far beyond the limit from the first step, with
        // ε < 0 throughout (θ̂ turns by only 0.6 rad in 2 ms), so the integrator must stay at 0.
        for _ in 0..100 {
            let e = m.update(AlphaBeta::new(0.0, 500.0), AlphaBeta::ZERO);
            assert!(e.saturated && e.speed_elec == -300.0 && e.epsilon < 0.0, "{e:?}");
        }
        assert_eq!(m.integral(), 0.0);
    }

    #[test]
    fn filter_is_first_order_with_tau() {
        // Force ω̂ constant through ω̂(0) with zero gains: the filter starts at ω̂(0)/p.
        let mut m = Mras::new(MrasParams { kp: 0.0, ki: 0.0, speed_elec0: 300.0, ..exact() }).unwrap();
        assert!((m.speed_mech_filtered() - 100.0).abs() < 1e-12);
        let e = m.update(AlphaBeta::ZERO, AlphaBeta::ZERO);
        assert!((e.speed_mech - 100.0).abs() < 1e-12 && (e.speed_mech_filtered - 100.0).abs() < 1e-12);
        // τ = 0 passes through.
        let m0 = Mras::new(MrasParams { speed_filter_tau_s: 0.0, ..exact() }).unwrap();
        assert_eq!(m0.k.lpf_alpha, 1.0);
        let alpha = m.k.lpf_alpha;
        assert!((alpha - (1.0 - Real::exp(-0.01))).abs() < 1e-15);
    }
}
