//! Field weakening above base speed: the voltage limit, maximum torque per volt (MTPV) and the
//! DTC's flux and torque references when the voltage limit binds (beyond the paper: spec
//! motor-control §4.2 gives only the bare flux cap, §4.3 the base speed; `[control]
//! field_weakening`, off by default).
//!
//! **Voltage limit** (spec §2.1–§2.2, §4.3). The largest rotating voltage the inverter sustains
//! is the inscribed circle of the hexagon, V_lim = V_dc/√3 [V] (= V_sn = 230 V of Table 1 at
//! V_dc = 400 V, spec §2.2). As in the spec's Eq. (21)–(24), R_s is neglected: in steady state
//! v_dq = j ω_e ψ_dq, so |v| = |ω_e| |ψ_s| and the limit is the voltage ellipse
//!
//! (Φ_f + L_d i_d)² + (L_q i_q)² ≤ ψ_max²,   ψ_max(ω_e, V_dc) = k V_dc/(√3 |ω_e|)  [Wb],
//!
//! with a margin k ∈ (0, 1] (default 0.95, the k_v of the spec's §4.2 flux cap) left for the
//! R_s i drop (≈ 0.45 Ω × 94 A = 42 V at I_max, partly in phase with ω_e ψ) and for the torque
//! loop's dynamic voltage. The DTC can go beyond the circle up to the hexagon (2V_dc/3 at its
//! vertices) by running its active vectors continuously; the margin keeps it out of that
//! quasi-six-step regime in steady state.
//!
//! **With the stator resistance** (option, beyond the spec's convention). In steady state
//! v = R_s i + j ω_e ψ_s; the component of i along j ψ_s is T_e/((3/2) p |ψ_s|) (Eq. 2:
//! ψ_d i_q − ψ_q i_d = |ψ_s| i_⊥), so |v| = ω_e|ψ| + R_s T_e/((3/2) p |ψ|) up to the drop's other
//! component R_s (ψ_s·i)/|ψ_s|, which adds in quadrature (for Table 1 at I_max and 700 rad/s:
//! 36 V in quadrature, +3.1 V = 1.3 % on |v|, left to the hexagon's reserve). The limit
//! |ω_e| ψ + R_s |T|/((3/2) p ψ) ≤ k V_lim gives, for the torque T [N·m], the larger root
//!
//! ψ_max(ω_e, V_dc, T) = (k V_lim + √(k²V_lim² − 4|ω_e| R_s |T|/((3/2)p)))/(2|ω_e|)  [Wb],
//!
//! and T_lim is the largest T with T ≤ T_lim(ψ_max(ω_e, V_dc, T)) (below), found by 48 fixed
//! bisection steps (T_lim(ψ_max(T)) − T falls with T). At R_s·I_max = 42 V, 18 % of V_lim, this is
//! what the Table 1 machine needs to give its current-limited torque without overmodulation.
//!
//! **Flux reference.** ψ* = min(ψ_MTPA(T*), ψ_max(ω̂_e, V_dc)): below base speed the MTPA flux
//! of spec §4.2, above it the voltage limit. ω̂_e is the controller's speed (encoder or observer),
//! V_dc the controller's DC-link voltage (its measurement).
//!
//! **Torque limit at a flux ψ.** On the flux circle |ψ_s| = ψ with load angle δ (the angle of
//! ψ_s from the d axis), ψ_d = ψ cos δ, ψ_q = ψ sin δ, i_d = (ψ_d − Φ_f)/L_d, i_q = ψ_q/L_q and
//! (spec §2.3, from Eq. 2)
//!
//! T(ψ, δ) = (3/2) p (ψ/(L_d L_q)) [Φ_f L_q sin δ − ψ (ΔL/2) sin 2δ],  ΔL = L_q − L_d.
//!
//! * *MTPV* (the most torque a flux ψ gives, whatever the current): ∂T/∂δ = 0 ⇔
//!   Φ_f L_q cos δ − ψ ΔL cos 2δ = 0 ⇔ 2ψΔL cos²δ − Φ_f L_q cos δ − ψΔL = 0, whose root with
//!   δ ∈ (90°, 180°) for ΔL > 0 (the maximum) is, times ψ,
//!
//!   ψ_d,MTPV = (Φ_f L_q − √(Φ_f² L_q² + 8 ψ² ΔL²))/(4ΔL) = −2ψ²ΔL/(Φ_f L_q + √(Φ_f² L_q² + 8ψ²ΔL²)),
//!
//!   (the second form without cancellation, exact for ΔL = 0: δ = 90°), i.e. on the voltage
//!   ellipse of ψ = ψ_max: i_d,MTPV = (ψ_d,MTPV − Φ_f)/L_d = −Φ_f/L_d − (√(Φ_f²L_q² + 8ψ²ΔL²) −
//!   Φ_f L_q)/(4ΔL L_d), the classic MTPV locus (Morimoto et al., IEEE TIA 26(5), 1990), and
//!   ψ_q = √(ψ² − ψ_d²), T_MTPV(ψ) = T(ψ, δ_MTPV). Since ψ_d,MTPV ≤ 0, i_d,MTPV ≤ −Φ_f/L_d: a
//!   machine reaches MTPV within its current limit only if Φ_f/L_d < I_max. The Table 1 machine
//!   has Φ_f/L_d = 274 A > I_max = 94 A: its current limit binds first at every speed and its
//!   speed range is finite, Ω_max = k V_lim/(p (Φ_f − L_d I_max)) = 752 rad/s at k = 0.95,
//!   V_dc = 400 V (zero torque there).
//! * *Current limit*: on the flux circle |i|² grows with δ (d|i|²/dδ ∝ Φ_f/L_d² − ψ_d (1/L_d² −
//!   1/L_q²) > 0 for ψ_d < Φ_f/(1 − L_d²/L_q²), which holds below the corner flux), so the
//!   current circle i_d² + i_q² = I_max² cuts it at one δ_I: substituting i_q² = I_max² − i_d²
//!   into (Φ_f + L_d i_d)² + L_q² i_q² = ψ² gives (L_q² − L_d²) i_d² − 2Φ_f L_d i_d − C = 0 with
//!   C = Φ_f² + L_q² I_max² − ψ², whose negative root is
//!   i_d,I = −C/(Φ_f L_d + √(Φ_f² L_d² + (L_q² − L_d²) C)), i_q,I = √(I_max² − i_d,I²).
//! * T_lim(ψ) = T_max (the MTPA torque at I_max, spec §4.3) for ψ ≥ ψ_c = ψ_MTPA(I_max) (the MTPA
//!   corner point lies inside the ellipse: below base speed); otherwise T(ψ, min(δ_I, δ_MTPV)),
//!   0 when the flux circle lies wholly outside the current circle (ψ < Φ_f − L_d I_max).
//!
//! The speed loop's T* is clamped to ±T_lim(ψ_max) and the speed loop's anti-windup uses the same
//! limit ([`crate::SlidingModeController::set_torque_limit`]).
//!
//! **Base speed.** The corner flux meets the voltage limit at Ω_b = k V_lim/(p ψ_c) [rad/s]
//! (mechanical); with k = 1 and V_lim = V_sn it is the spec's Eq. (21), 466.81 rad/s for Table 1
//! at 94 A ([`crate::mtpa::base_speed_mech`]).

use crate::mtpa::Mtpa;
use pmsm::MotorModel;
use pmsm::frames::Dq;
use pmsm::math::Real;

/// 1/√3.
const INV_SQRT3: f64 = 0.577_350_269_189_625_8;

/// Which limit sets the torque limit at a flux ψ.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LimitKind {
    /// ψ ≥ ψ_c: the MTPA corner point (T_max) is inside the voltage limit (below base speed).
    #[default]
    Corner,
    /// The current circle |i| = I_max on the flux circle (δ_I < δ_MTPV).
    Current,
    /// Maximum torque per volt: the current limit is not reached at the MTPV load angle.
    Mtpv,
    /// The flux circle lies outside the current circle (ψ < Φ_f − L_d I_max): no torque.
    Infeasible,
}

/// The operating point that gives the most torque at a flux ψ within the current limit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LimitPoint<T> {
    /// Currents i_dq [A] (i_q ≥ 0; for the corner, the MTPA point at I_max).
    pub current: Dq<T>,
    /// Torque [N·m] (≥ 0; the limit for both signs of T*).
    pub torque: T,
    /// What binds.
    pub kind: LimitKind,
}

/// What the field-weakening stage decided at one control instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FwReference<T> {
    /// The speed loop's torque request before the limit [N·m].
    pub torque_request: T,
    /// T_lim(ψ_max) [N·m] (T_max below base speed).
    pub torque_limit: T,
    /// ψ_max(ω̂_e, V_dc) [Wb]; `None` at ω̂_e = 0 (no voltage limit).
    pub flux_limit: Option<T>,
    /// ψ_MTPA of the limited T* [Wb].
    pub flux_mtpa: T,
    /// The binding limit of the torque.
    pub kind: LimitKind,
}

impl<T: Real> FwReference<T> {
    /// True when the voltage limit lowers the flux reference below MTPA.
    pub fn flux_weakened(&self) -> bool {
        self.flux_limit.is_some_and(|l| l < self.flux_mtpa)
    }
    /// True when the torque request was clamped below its magnitude.
    pub fn torque_limited(&self) -> bool {
        self.torque_request.abs() > self.torque_limit
    }
}

/// Field-weakening solver for one machine model, current limit and voltage margin.
#[derive(Clone, Copy, Debug)]
pub struct FieldWeakening<T> {
    model: MotorModel<T>,
    /// I_max [A].
    i_max: T,
    /// Voltage margin k [–].
    margin: T,
    /// R̂_s [Ω] in the voltage limit (0: neglected, the spec's convention).
    rs: T,
    /// (3/2) p.
    k: T,
    /// ΔL = L_q − L_d [H].
    dl: T,
    /// T_max [N·m] and the corner flux ψ_c = ψ_MTPA(I_max) [Wb].
    t_max: T,
    psi_corner: T,
}

impl<T: Real> FieldWeakening<T> {
    /// From the controller's MTPA solver (its model and T_max), the current limit I_max [A] and
    /// the voltage margin k ∈ (0, 1] (validated by the config layer); R_s neglected in the
    /// voltage limit (spec §4.3).
    pub fn new(mtpa: &Mtpa<T>, i_max: T, margin: T) -> Self {
        let model = *mtpa.model();
        let corner = mtpa.currents_from_magnitude(i_max);
        Self {
            model,
            i_max,
            margin,
            rs: T::ZERO,
            k: T::from_f64(1.5) * model.pole_pairs,
            dl: model.lq_h - model.ld_h,
            t_max: mtpa.t_max(),
            psi_corner: mtpa.flux(corner),
        }
    }

    /// The same with the model's R̂_s drop in the voltage limit (module docs).
    pub fn with_stator_resistance(self) -> Self {
        Self { rs: self.model.rs_ohm, ..self }
    }

    /// The voltage margin k.
    pub fn margin(&self) -> T {
        self.margin
    }

    /// True when R̂_s is in the voltage limit.
    pub fn includes_stator_resistance(&self) -> bool {
        self.rs > T::ZERO
    }

    /// ψ_c = ψ_MTPA(I_max) [Wb], the flux of the corner point.
    pub fn corner_flux(&self) -> T {
        self.psi_corner
    }

    /// V_lim = V_dc/√3 [V], the hexagon's inscribed circle (spec §2.1).
    #[inline]
    pub fn voltage_limit(v_dc: T) -> T {
        v_dc * T::from_f64(INV_SQRT3)
    }

    /// ψ_max = k V_dc/(√3 |ω_e|) [Wb] for DC-link voltage `v_dc` [V] and electrical speed
    /// `speed_elec` [rad/s] (R_s neglected); `None` at standstill.
    #[inline]
    pub fn flux_limit(&self, v_dc: T, speed_elec: T) -> Option<T> {
        let w = speed_elec.abs();
        (w > T::ZERO).then(|| self.margin * Self::voltage_limit(v_dc) / w)
    }

    /// ψ_max(ω_e, V_dc, T) with the R̂_s drop (module docs) for |ω_e| = `w` > 0 [rad/s], the
    /// voltage k V_lim = `kv` [V] and the torque `t` [N·m]; `None` when no flux carries `t` within
    /// the voltage (negative discriminant).
    #[inline]
    fn flux_limit_rs(&self, kv: T, w: T, t: T) -> Option<T> {
        let c = self.rs * t.abs() / self.k;
        let disc = kv * kv - T::from_f64(4.0) * w * c;
        (disc >= T::ZERO).then(|| (kv + disc.sqrt()) / (T::from_f64(2.0) * w))
    }

    /// T_lim with the R̂_s drop: the largest T ∈ [0, T_max] with a flux ψ_max(T) whose
    /// current-limited torque is at least T (48 bisection steps), and that flux.
    fn torque_limit_rs(&self, kv: T, w: T) -> (T, T, LimitKind) {
        let ok = |t: T| self.flux_limit_rs(kv, w, t).map(|psi| (psi, self.limit_point(psi)));
        if let Some((psi, p)) = ok(self.t_max)
            && p.torque >= self.t_max
        {
            return (self.t_max, psi, p.kind);
        }
        let (mut lo, mut hi) = (T::ZERO, self.t_max);
        for _ in 0..48 {
            let mid = T::HALF * (lo + hi);
            match ok(mid) {
                Some((_, p)) if p.torque >= mid => lo = mid,
                _ => hi = mid,
            }
        }
        match ok(lo) {
            Some((psi, p)) if p.kind != LimitKind::Infeasible => (lo, psi, p.kind),
            Some((psi, _)) => (T::ZERO, psi, LimitKind::Infeasible),
            None => (T::ZERO, kv / (T::from_f64(2.0) * w), LimitKind::Infeasible),
        }
    }

    /// Base speed Ω_b = k V_dc/(√3 p ψ_c) [rad/s] (mechanical) at DC-link voltage `v_dc` [V];
    /// with the R̂_s drop, where the corner point (T_max at ψ_c) meets the limit:
    /// Ω_b = (k V_lim − R̂_s T_max/((3/2) p ψ_c))/(p ψ_c).
    pub fn base_speed_mech(&self, v_dc: T) -> T {
        let drop = self.rs * self.t_max / (self.k * self.psi_corner);
        (self.margin * Self::voltage_limit(v_dc) - drop) / (self.model.pole_pairs * self.psi_corner)
    }

    /// T = (3/2) p i_q (Φ_f − ΔL i_d) [N·m] (Eq. 2).
    #[inline]
    pub fn torque(&self, i: Dq<T>) -> T {
        self.k * i.q * (self.model.flux_pm_wb - self.dl * i.d)
    }

    /// Currents on the flux circle |ψ_s| = `psi` [Wb] at load angle δ = `delta` [rad] (module docs).
    pub fn current_at(&self, psi: T, delta: T) -> Dq<T> {
        let (s, c) = delta.sin_cos();
        Dq::new((psi * c - self.model.flux_pm_wb) / self.model.ld_h, psi * s / self.model.lq_h)
    }

    /// The MTPV point at flux `psi` [Wb] (module docs, closed form): currents with i_q ≥ 0.
    pub fn mtpv(&self, psi: T) -> Dq<T> {
        let m = &self.model;
        let a = m.flux_pm_wb * m.lq_h;
        let b = T::from_f64(8.0) * psi * psi * self.dl * self.dl;
        let psi_d = -(T::from_f64(2.0) * psi * psi * self.dl) / (a + (a * a + b).sqrt());
        let psi_q = (psi * psi - psi_d * psi_d).max(T::ZERO).sqrt();
        Dq::new((psi_d - m.flux_pm_wb) / m.ld_h, psi_q / m.lq_h)
    }

    /// Where the current circle |i| = I_max cuts the flux circle |ψ_s| = `psi` [Wb] with i_q ≥ 0
    /// (module docs); `None` if the flux circle lies outside the current circle.
    pub fn current_limited(&self, psi: T) -> Option<Dq<T>> {
        let m = &self.model;
        let (ld, lq, phi) = (m.ld_h, m.lq_h, m.flux_pm_wb);
        if phi - ld * self.i_max > psi {
            return None;
        }
        let i2 = self.i_max * self.i_max;
        let c = phi * phi + lq * lq * i2 - psi * psi;
        let a = lq * lq - ld * ld;
        let b = phi * ld;
        let id = -c / (b + (b * b + a * c).max(T::ZERO).sqrt());
        let id = id.max(-self.i_max);
        Some(Dq::new(id, (i2 - id * id).max(T::ZERO).sqrt()))
    }

    /// The most torque at flux `psi` [Wb] within the current limit (module docs).
    pub fn limit_point(&self, psi: T) -> LimitPoint<T> {
        if psi >= self.psi_corner {
            return LimitPoint {
                current: Dq::new(T::ZERO, T::ZERO),
                torque: self.t_max,
                kind: LimitKind::Corner,
            };
        }
        let v = self.mtpv(psi);
        if v.d * v.d + v.q * v.q <= self.i_max * self.i_max {
            return LimitPoint { current: v, torque: self.torque(v).min(self.t_max), kind: LimitKind::Mtpv };
        }
        match self.current_limited(psi) {
            Some(i) => {
                LimitPoint { current: i, torque: self.torque(i).min(self.t_max), kind: LimitKind::Current }
            }
            None => LimitPoint {
                current: Dq::new(T::ZERO, T::ZERO),
                torque: T::ZERO,
                kind: LimitKind::Infeasible,
            },
        }
    }

    /// T_lim(ψ) [N·m] (module docs).
    #[inline]
    pub fn torque_limit(&self, psi: T) -> T {
        self.limit_point(psi).torque
    }

    /// The flux and torque references at one control instant (module docs): the speed loop's
    /// request `t_req` [N·m] clamped to ±T_lim(ψ_max), ψ* = min(`flux_mtpa`(T*), ψ_max), for the
    /// controller's DC-link voltage `v_dc` [V] and electrical speed `speed_elec` [rad/s].
    /// Returns (T*, ψ*, what was decided).
    #[inline]
    pub fn references(
        &self,
        t_req: T,
        v_dc: T,
        speed_elec: T,
        flux_mtpa: impl FnOnce(T) -> T,
    ) -> (T, T, FwReference<T>) {
        let w = speed_elec.abs();
        let (t_lim, kind, lim, t) = if w > T::ZERO && self.rs > T::ZERO {
            let kv = self.margin * Self::voltage_limit(v_dc);
            let (t_lim, _, kind) = self.torque_limit_rs(kv, w);
            let t = t_req.clamp(-t_lim, t_lim);
            let lim = self.flux_limit_rs(kv, w, t).unwrap_or(kv / (T::from_f64(2.0) * w));
            (t_lim, kind, Some(lim), t)
        } else {
            let lim = self.flux_limit(v_dc, speed_elec);
            let (t_lim, kind) = match lim {
                Some(psi_max) => {
                    let p = self.limit_point(psi_max);
                    (p.torque, p.kind)
                }
                None => (self.t_max, LimitKind::Corner),
            };
            (t_lim, kind, lim, t_req.clamp(-t_lim, t_lim))
        };
        let psi_mtpa = flux_mtpa(t);
        let psi = match lim {
            Some(l) => psi_mtpa.min(l),
            None => psi_mtpa,
        };
        let d = FwReference {
            torque_request: t_req,
            torque_limit: t_lim,
            flux_limit: lim,
            flux_mtpa: psi_mtpa,
            kind,
        };
        (t, psi, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pmsm::MotorParams;

    fn solver(i_max: f64, k: f64) -> (Mtpa<f64>, FieldWeakening<f64>) {
        let mut m = MotorParams::table1_reproduce();
        m.i_max_a = i_max;
        let mtpa = Mtpa::new(MotorModel::from_motor(&m), i_max);
        (mtpa, FieldWeakening::new(&mtpa, i_max, k))
    }

    /// T(ψ, δ) of spec §2.3.
    fn torque_load_angle(psi: f64, delta: f64) -> f64 {
        let (ld, lq, phi) = (0.54e-3, 1.05e-3, 0.148);
        let (s, c) = Real::sin_cos(delta);
        1.5 * 3.0 * psi / (ld * lq) * (phi * lq * s - psi * 0.5 * (lq - ld) * 2.0 * s * c)
    }

    /// max_δ T(ψ, δ) by a grid and golden-section search (independent of the closed form).
    fn brute_max(psi: f64) -> (f64, f64) {
        let n = 20_000;
        let (mut best, mut at) = (f64::MIN, 0.0);
        for j in 1..n {
            let d = core::f64::consts::PI * j as f64 / n as f64;
            let t = torque_load_angle(psi, d);
            if t > best {
                (best, at) = (t, d);
            }
        }
        let h = core::f64::consts::PI / n as f64;
        let (mut a, mut b) = (at - h, at + h);
        let g = 0.618_033_988_749_894_8;
        for _ in 0..200 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if torque_load_angle(psi, x1) < torque_load_angle(psi, x2) { a = x1 } else { b = x2 }
        }
        let d = 0.5 * (a + b);
        (torque_load_angle(psi, d), d)
    }

    #[test]
    fn mtpv_torque_matches_its_closed_form_and_the_load_angle_maximum() {
        // I_max = 400 A > Φ_f/L_d = 274 A, so MTPV binds at low flux.
        let (_, fw) = solver(400.0, 1.0);
        for psi in [0.02, 0.05, 0.08, 0.1, 0.12] {
            let v = fw.mtpv(psi);
            // On the flux circle.
            let got_psi = (0.148 + 0.54e-3 * v.d).hypot2(1.05e-3 * v.q);
            assert!((got_psi - psi).abs() < 1e-15, "{psi}: {got_psi}");
            let (t_max, d_max) = brute_max(psi);
            let t = fw.torque(v);
            assert!((t - t_max).abs() < 1e-9 * t_max, "ψ = {psi}: closed form {t} vs max {t_max}");
            let delta = Real::atan2(1.05e-3 * v.q, 0.148 + 0.54e-3 * v.d);
            assert!((delta - d_max).abs() < 1e-6, "δ {delta} vs {d_max}");
            assert!(delta > core::f64::consts::FRAC_PI_2);
            // The classic MTPV locus in currents on the ellipse ψ (module docs).
            let (ld, lq, phi, dl) = (0.54e-3, 1.05e-3, 0.148, 0.51e-3);
            let id = -phi / ld
                - (Real::sqrt(phi * phi * lq * lq + 8.0 * psi * psi * dl * dl) - phi * lq) / (4.0 * dl * ld);
            assert!((v.d - id).abs() < 1e-9, "{} vs {id}", v.d);
            if v.d * v.d + v.q * v.q <= 400.0 * 400.0 {
                let p = fw.limit_point(psi);
                assert_eq!(p.kind, LimitKind::Mtpv, "ψ = {psi}");
                assert_eq!(p.torque, t);
            }
        }
        // ψ = 0.02: |i| ≈ 240 A < 400 A → MTPV binds.
        assert_eq!(fw.limit_point(0.02).kind, LimitKind::Mtpv);
    }

    #[test]
    fn table1_current_limit_binds_before_mtpv() {
        let (mtpa, fw) = solver(94.0, 0.95);
        let psi_c = fw.corner_flux();
        assert!((psi_c - 0.164_234).abs() < 2e-6, "{psi_c}");
        assert_eq!(fw.limit_point(psi_c).torque, mtpa.t_max());
        let mut last = mtpa.t_max();
        for j in 1..200 {
            let psi = psi_c - j as f64 * (psi_c - 0.0972) / 200.0;
            let p = fw.limit_point(psi);
            if p.kind == LimitKind::Infeasible {
                assert!(psi < 0.148 - 0.54e-3 * 94.0);
                continue;
            }
            assert_eq!(p.kind, LimitKind::Current, "ψ = {psi}");
            let i = p.current;
            assert!((i.d.hypot2(i.q) - 94.0).abs() < 1e-9);
            assert!(((0.148 + 0.54e-3 * i.d).hypot2(1.05e-3 * i.q) - psi).abs() < 1e-12);
            // The best point at this flux within |i| ≤ I_max: brute force over δ.
            let mut best: f64 = 0.0;
            for n in 1..20_000 {
                let d = core::f64::consts::PI * n as f64 / 20_000.0;
                let c = fw.current_at(psi, d);
                if c.d.hypot2(c.q) <= 94.0 {
                    best = best.max(fw.torque(c));
                }
            }
            assert!(
                p.torque >= best && p.torque - best < 2e-3 * best.max(1.0),
                "ψ {psi}: {} vs {best}",
                p.torque
            );
            assert!(p.torque <= last + 1e-12);
            last = p.torque;
        }
        // Continuity at the corner.
        let below = fw.limit_point(psi_c * (1.0 - 1e-9));
        assert!((below.torque - mtpa.t_max()).abs() < 1e-4, "{below:?}");
    }

    #[test]
    fn base_speed_is_the_spec_value() {
        // k = 1 and V_lim = V_sn = 230 V: Eq. (21), 466.81 rad/s (spec §4.4).
        let (_, fw) = solver(94.0, 1.0);
        let wb = fw.base_speed_mech(230.0 * Real::sqrt(3.0f64));
        assert!((wb - 466.81).abs() < 5e-3, "{wb}");
        let spec = crate::mtpa::base_speed_mech(&MotorParams::table1_reproduce());
        assert!((wb - spec).abs() < 1e-9 * spec, "{wb} vs {spec}");
        // At the base speed the flux limit is the corner flux and the whole T_max is available;
        // just above, the limit drops below T_max.
        let psi = fw.flux_limit(230.0 * Real::sqrt(3.0f64), 3.0 * wb).unwrap();
        assert!((psi - fw.corner_flux()).abs() < 1e-12);
        let psi_above = fw.flux_limit(230.0 * Real::sqrt(3.0f64), 3.0 * wb * 1.01).unwrap();
        assert!(fw.torque_limit(psi_above) < fw.torque_limit(psi));
        assert!(fw.flux_limit(400.0, 0.0).is_none());
    }

    #[test]
    fn with_the_stator_resistance_the_voltage_closes_on_the_limit() {
        let (mtpa, fw) = solver(94.0, 1.0);
        let fw = fw.with_stator_resistance();
        let (v_dc, w) = (400.0, 2100.0);
        let (t, psi, d) = fw.references(60.0, v_dc, w, |t| mtpa.flux_ref(t));
        assert!(d.torque_limited() && d.kind == LimitKind::Current, "{d:?}");
        // An independent bisection of the same model gave 18.7946 N·m at 700 rad/s, k = 1.
        assert!((t - 18.7946).abs() < 1e-3, "{t}");
        // The limit point: |i| = I_max on the flux circle ψ*, and the steady voltage
        // |R_s i + j ω_e ψ| = V_dc/√3 up to the neglected in-phase term (3.1 V here).
        let p = fw.limit_point(psi);
        assert!((p.torque - t).abs() < 1e-6 * t, "{p:?}");
        let i = p.current;
        let (pd, pq) = (0.148 + 0.54e-3 * i.d, 1.05e-3 * i.q);
        let v = (0.45 * i.d - w * pq).hypot2(0.45 * i.q + w * pd);
        let v_lim = v_dc / Real::sqrt(3.0f64);
        assert!(v > v_lim - 1e-9 && v - v_lim < 0.015 * v_lim, "|v| {v} vs {v_lim}");
        // Base speed with the drop: below the R_s-free one by R_s T_max/((3/2) p ψ_c)/(p ψ_c).
        let (_, plain) = solver(94.0, 1.0);
        let drop = 0.45 * mtpa.t_max() / (4.5 * fw.corner_flux()) / (3.0 * fw.corner_flux());
        assert!((plain.base_speed_mech(v_dc) - fw.base_speed_mech(v_dc) - drop).abs() < 1e-9);
        // Zero torque: no drop, the R_s-free flux limit.
        let (_, psi0, _) = fw.references(0.0, v_dc, w, |t| mtpa.flux_ref(t));
        assert!((psi0 - plain.flux_limit(v_dc, w).unwrap()).abs() < 1e-15);
    }

    #[test]
    fn references_follow_mtpa_below_base_and_the_limit_above() {
        let (mtpa, fw) = solver(94.0, 0.95);
        let v_dc = 400.0;
        // 400 rad/s: below base (445 rad/s at k = 0.95): references unchanged, bit for bit.
        let (t, psi, d) = fw.references(20.0, v_dc, 1200.0, |t| mtpa.flux_ref(t));
        assert_eq!((t, psi), (20.0, mtpa.flux_ref(20.0)));
        assert!(!d.flux_weakened() && !d.torque_limited());
        // 700 rad/s: ψ* = ψ_max, T* clamped to the current-limited torque.
        let (t, psi, d) = fw.references(60.0, v_dc, 2100.0, |t| mtpa.flux_ref(t));
        let psi_max = 0.95 * 400.0 / Real::sqrt(3.0f64) / 2100.0;
        assert!((psi - psi_max).abs() < 1e-15);
        assert!(d.flux_weakened() && d.torque_limited() && d.kind == LimitKind::Current);
        assert!((t - 25.64).abs() < 0.01, "{t}");
        let (tn, _, _) = fw.references(-60.0, v_dc, -2100.0, |t| mtpa.flux_ref(t));
        assert_eq!(tn, -t);
        // Beyond Ω_max = 752 rad/s nothing is feasible: T_lim = 0.
        let (t, _, d) = fw.references(10.0, v_dc, 3.0 * 760.0, |t| mtpa.flux_ref(t));
        assert_eq!((t, d.kind), (0.0, LimitKind::Infeasible));
        // f32 agrees.
        let m32 = Mtpa::<f32>::new(MotorModel::from_motor(&MotorParams::table1_reproduce()), 94.0);
        let f32s = FieldWeakening::new(&m32, 94.0f32, 0.95);
        let (t32, _, _) = f32s.references(60.0, 400.0, 2100.0, |t| m32.flux_ref(t));
        assert!((t32 as f64 - 25.6407).abs() < 1e-3, "{t32}");
    }
}
