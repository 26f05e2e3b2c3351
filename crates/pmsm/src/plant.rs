//! The IPMSM plant in stator-flux dq state (spec motor-control §1.1–§1.4).
//!
//! State (ψ_d, ψ_q, Ω, θ_m). Voltages enter in the stationary frame and are rotated with the
//! machine's own true angle θ_e = p θ_m inside every RK4 stage, so several machines can be fed
//! from **one** voltage source (spec §2.3): each integrates its own dq model with its own angle and
//! the inverter current is the sum of their αβ currents.

use crate::OdeState;
use crate::frames::{AlphaBeta, Dq};
use crate::math::{Real, wrap_2pi};
use crate::params::{MechParams, MotorParams};

/// Plant state of one machine.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MachineState {
    /// Stator flux linkage in the rotor frame ψ_dq [Wb].
    pub psi: Dq<f64>,
    /// Mechanical speed Ω [rad/s].
    pub speed_mech: f64,
    /// Mechanical angle θ_m [rad] (unwrapped while integrating; wrap with [`MachineState::theta_elec`]).
    pub theta_mech: f64,
}

impl OdeState for MachineState {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            psi: Dq::new(self.psi.d + k * d.psi.d, self.psi.q + k * d.psi.q),
            speed_mech: self.speed_mech + k * d.speed_mech,
            theta_mech: self.theta_mech + k * d.theta_mech,
        }
    }
}

impl OdeState for Dq<f64> {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Dq::new(self.d + k * d.d, self.q + k * d.q)
    }
}

/// The magnetic model of a machine: the map between stator flux ψ_dq [Wb] and current i_dq [A]
/// in the rotor frame, and the magnetic energy it stores (spec motor-control §1.1 for the linear
/// model; [`crate::fluxmap`] for saturation from flux maps). The map must derive from a co-energy
/// W'(i) (ψ = ∇W', reciprocal), so that W(ψ) below is a state function.
pub trait Magnetics {
    /// Current from flux i(ψ) [A].
    fn current(&self, psi: Dq<f64>) -> Dq<f64>;
    /// Flux from current ψ(i) [Wb].
    fn flux(&self, i: Dq<f64>) -> Dq<f64>;
    /// Magnetic energy W(ψ) = (3/2)(ψ·i − W'(i)) [J] at the flux `psi` (amplitude-invariant frame,
    /// power (3/2) v·i), so that (3/2) i·dψ/dt = dW/dt.
    fn energy_j(&self, psi: Dq<f64>) -> f64;
}

/// The constant-inductance machine of spec §1.1: ψ_d = L_d i_d + Φ_f, ψ_q = L_q i_q.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMagnetics {
    ld_h: f64,
    lq_h: f64,
    flux_pm_wb: f64,
    inv_ld: f64,
    inv_lq: f64,
}

impl LinearMagnetics {
    /// L_d, L_q [H] and Φ_f [Wb] from the motor parameters (not validated here).
    pub fn new(m: &MotorParams) -> Self {
        Self {
            ld_h: m.ld_h,
            lq_h: m.lq_h,
            flux_pm_wb: m.flux_pm_wb,
            inv_ld: 1.0 / m.ld_h,
            inv_lq: 1.0 / m.lq_h,
        }
    }
}

impl Magnetics for LinearMagnetics {
    /// i_d = (ψ_d − Φ_f)/L_d, i_q = ψ_q/L_q [A] (spec §1.1).
    #[inline(always)]
    fn current(&self, psi: Dq<f64>) -> Dq<f64> {
        Dq::new((psi.d - self.flux_pm_wb) * self.inv_ld, psi.q * self.inv_lq)
    }

    /// ψ_d = L_d i_d + Φ_f, ψ_q = L_q i_q [Wb].
    #[inline(always)]
    fn flux(&self, i: Dq<f64>) -> Dq<f64> {
        Dq::new(self.ld_h * i.d + self.flux_pm_wb, self.lq_h * i.q)
    }

    /// W = (3/2)(½L_d i_d² + ½L_q i_q²) [J].
    #[inline]
    fn energy_j(&self, psi: Dq<f64>) -> f64 {
        let i = self.current(psi);
        0.75 * (self.ld_h * i.d * i.d + self.lq_h * i.q * i.q)
    }
}

impl<M: Magnetics> Magnetics for &M {
    #[inline(always)]
    fn current(&self, psi: Dq<f64>) -> Dq<f64> {
        (**self).current(psi)
    }
    #[inline(always)]
    fn flux(&self, i: Dq<f64>) -> Dq<f64> {
        (**self).flux(i)
    }
    #[inline]
    fn energy_j(&self, psi: Dq<f64>) -> f64 {
        (**self).energy_j(psi)
    }
}

/// One IPMSM with its shaft: parameters, the magnetic model `M` (constant inductances by
/// default, a borrowed [`crate::fluxmap::FluxMap`] for saturation) and the reciprocals used in the
/// hot path. R_s, p and the shaft come from `motor` and `mech` in either case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Machine<M = LinearMagnetics> {
    /// Electrical parameters (with a flux map, its L_d, L_q, Φ_f are not used by the plant).
    pub motor: MotorParams,
    /// Shaft parameters.
    pub mech: MechParams,
    mag: M,
    inv_j: f64,
    torque_k: f64,
}

impl Machine {
    /// Builds a constant-inductance machine from validated parameters.
    pub fn new(motor: MotorParams, mech: MechParams) -> Result<Self, crate::ParamError> {
        motor.validate()?;
        mech.validate()?;
        Ok(Self {
            motor,
            mech,
            mag: LinearMagnetics::new(&motor),
            inv_j: 1.0 / mech.inertia_kgm2,
            torque_k: 1.5 * motor.p(),
        })
    }
}

impl<M: Magnetics> Machine<M> {
    /// The same machine (R_s, p, shaft) with the magnetic model `mag` in place of this one's.
    pub fn with_magnetics<N: Magnetics>(&self, mag: N) -> Machine<N> {
        Machine { motor: self.motor, mech: self.mech, mag, inv_j: self.inv_j, torque_k: self.torque_k }
    }

    /// The magnetic model.
    pub fn magnetics(&self) -> &M {
        &self.mag
    }

    /// Initial state of spec §1.4: zero current (ψ = ψ(0): ψ_d = Φ_f, ψ_q = 0 for the linear
    /// model), given speed and angle.
    pub fn initial_state(&self, speed_mech: f64, theta_mech: f64) -> MachineState {
        MachineState { psi: self.mag.flux(Dq::new(0.0, 0.0)), speed_mech, theta_mech }
    }

    /// Currents from flux i(ψ) [A] (linear: i_d = (ψ_d − Φ_f)/L_d, i_q = ψ_q/L_q, spec §1.1).
    #[inline]
    pub fn current_dq(&self, psi: Dq<f64>) -> Dq<f64> {
        self.mag.current(psi)
    }

    /// Flux from currents ψ(i) [Wb] (linear: ψ_d = L_d i_d + Φ_f, ψ_q = L_q i_q).
    #[inline]
    pub fn flux_dq(&self, i: Dq<f64>) -> Dq<f64> {
        self.mag.flux(i)
    }

    /// Electromagnetic torque T_e = (3/2) p (ψ_d i_q − ψ_q i_d) [N·m] (Eq. 2).
    #[inline]
    pub fn torque(&self, psi: Dq<f64>) -> f64 {
        self.torque_at(psi, self.current_dq(psi))
    }

    /// T_e [N·m] at the flux `psi` [Wb] with its current `i` = i(ψ) [A] already known (Eq. 2).
    #[inline(always)]
    pub fn torque_at(&self, psi: Dq<f64>, i: Dq<f64>) -> f64 {
        self.torque_k * (psi.d * i.q - psi.q * i.d)
    }

    /// dψ_dq/dt = v_dq − R_s i_dq + ω_e (ψ_q, −ψ_d) [V] (spec §1.1).
    #[inline]
    pub fn flux_derivative(&self, psi: Dq<f64>, v: Dq<f64>, speed_elec: f64) -> Dq<f64> {
        self.flux_derivative_at(psi, self.current_dq(psi), v, speed_elec)
    }

    /// [`Self::flux_derivative`] with i = i(ψ) [A] already known.
    #[inline(always)]
    fn flux_derivative_at(&self, psi: Dq<f64>, i: Dq<f64>, v: Dq<f64>, speed_elec: f64) -> Dq<f64> {
        let rs = self.motor.rs_ohm;
        Dq::new(v.d - rs * i.d + speed_elec * psi.q, v.q - rs * i.q - speed_elec * psi.d)
    }

    /// dΩ/dt = (T_e − T_L − f Ω)/J [rad/s²] (spec §1.3, Eq. 3).
    #[inline]
    pub fn acceleration(&self, torque: f64, load_torque: f64, speed_mech: f64) -> f64 {
        (torque - load_torque - self.mech.friction_nms * speed_mech) * self.inv_j
    }

    /// Electrical input power p = (3/2)(v_d i_d + v_q i_q) [W] for the applied rotor-frame voltage `v`
    /// [V] and current `i` [A] (amplitude-invariant frame, spec §1.1; for the ideal inverter of §2.1
    /// it is this machine's share of V_dc i_dc).
    #[inline]
    pub fn dc_link_power_w(&self, v: Dq<f64>, i: Dq<f64>) -> f64 {
        1.5 * (v.d * i.d + v.q * i.q)
    }

    /// Copper loss p_cu = (3/2) R_s (i_d² + i_q²) [W] for the rotor-frame current `i` [A] (spec §1.1).
    #[inline]
    pub fn copper_loss_w(&self, i: Dq<f64>) -> f64 {
        1.5 * self.motor.rs_ohm * (i.d * i.d + i.q * i.q)
    }

    /// Magnetic energy stored in the machine W(ψ) [J] at the stator flux `psi` [Wb] (spec §1.1,
    /// amplitude-invariant frame: power (3/2)v·i; linear: W = (3/2)(½L_d i_d² + ½L_q i_q²)). With the
    /// permanent-magnet flux constant, dW/dt = p − p_cu − T_e Ω.
    #[inline]
    pub fn magnetic_energy_j(&self, psi: Dq<f64>) -> f64 {
        self.mag.energy_j(psi)
    }

    /// Full state derivative for stationary-frame voltage `v_ab` and load torque `load_torque` [N·m]
    /// (positive brakes forward rotation). The stage's own θ_m gives θ_e (spec §1.4).
    #[inline]
    pub fn derivative(&self, x: &MachineState, v_ab: AlphaBeta<f64>, load_torque: f64) -> MachineState {
        self.derivative_at_angle(x, v_ab, Real::sin_cos(self.motor.p() * x.theta_mech), load_torque)
    }

    /// [`Self::derivative`] with the stage's (sin θ_e, cos θ_e) = `sc` already known (the caller
    /// computed them from the same θ_e = p θ_m for other quantities of the stage).
    #[inline(always)]
    pub fn derivative_at_angle(
        &self,
        x: &MachineState,
        v_ab: AlphaBeta<f64>,
        sc: (f64, f64),
        load_torque: f64,
    ) -> MachineState {
        self.derivative_dq(x, v_ab.to_dq(sc.0, sc.1), load_torque)
    }

    /// State derivative for the rotor-frame voltage `v_dq` [V] of the stage (spec §1.4, §1.6):
    /// dψ/dt of the flux-state model, dΩ/dt from T_e − T_L − friction, dθ_m/dt = Ω.
    #[inline(always)]
    fn derivative_dq(&self, x: &MachineState, v_dq: Dq<f64>, load_torque: f64) -> MachineState {
        let i = self.current_dq(x.psi);
        let d_psi = self.flux_derivative_at(x.psi, i, v_dq, self.motor.p() * x.speed_mech);
        let te = self.torque_at(x.psi, i);
        MachineState {
            psi: d_psi,
            speed_mech: self.acceleration(te, load_torque, x.speed_mech),
            theta_mech: x.speed_mech,
        }
    }

    /// Outputs of a state: everything a controller or logger samples.
    #[inline]
    pub fn outputs(&self, x: &MachineState) -> MachineOutputs {
        self.outputs_and_angle(x).0
    }

    /// [`Self::outputs`] and the (sin θ_e, cos θ_e) they were rotated with, for the period's
    /// angle-addition plant step ([`Self::substep_rotating`]): one sin/cos per period.
    #[inline]
    pub fn outputs_and_angle(&self, x: &MachineState) -> (MachineOutputs, (f64, f64)) {
        let p = self.motor.p();
        let theta_elec = wrap_2pi(p * x.theta_mech);
        let (s, c) = Real::sin_cos(theta_elec);
        let i_dq = self.current_dq(x.psi);
        let o = MachineOutputs {
            i_dq,
            i_ab: i_dq.to_alpha_beta(s, c),
            psi_ab: x.psi.to_alpha_beta(s, c),
            torque: self.torque_at(x.psi, i_dq),
            theta_elec,
            speed_mech: x.speed_mech,
        };
        (o, (s, c))
    }

    /// Derivative of a state whose `theta_mech` is the angle **travelled since the period start**
    /// δθ_m [rad], the voltage given in the rotor frame of the period start v_dq,k [V] (module docs
    /// of [`Self::substep_rotating`]).
    #[inline(always)]
    fn derivative_rotating(&self, x: &MachineState, v_dq0: Dq<f64>, load_torque: f64) -> MachineState {
        self.derivative_dq(x, rotate_back(v_dq0, self.motor.p() * x.theta_mech), load_torque)
    }

    /// One RK4 sub-step of the `fast` integration scheme (spec motor-control Decision "Plant
    /// integration (v1.2)"): the same model as [`Self::derivative`], but every stage's rotor-frame
    /// voltage is the period-start one v_dq,k = R(−θ_e,k) v_αβ rotated by the small angle
    /// φ = p·δθ_m travelled since the period start, R(−φ) v_dq,k, with (sin φ, cos φ) from
    /// [`small_sin_cos`] (angle addition: sin(θ_k + φ) = sin θ_k cos φ + cos θ_k sin φ). `x.theta_mech`
    /// holds δθ_m (0 at the period start); add it to θ_m,k at the period end. `v_dq0` comes from
    /// [`Self::period_voltage`].
    #[inline]
    pub fn substep_rotating(
        &self,
        x: &MachineState,
        v_dq0: Dq<f64>,
        load_torque: f64,
        h: f64,
    ) -> MachineState {
        self.substep_rotating_with(x, v_dq0, load_torque, h, crate::RkMethod::Rk4)
    }

    /// [`Self::substep_rotating`] with the Runge–Kutta method `method`: RK4, or Butcher's
    /// sixth-order method ([`crate::rk6_step`], seven stages; the `fast` scheme's
    /// `integrator.method = "rk6"`).
    #[inline]
    pub fn substep_rotating_with(
        &self,
        x: &MachineState,
        v_dq0: Dq<f64>,
        load_torque: f64,
        h: f64,
        method: crate::RkMethod,
    ) -> MachineState {
        method.step(x, 0.0, h, |_, s| self.derivative_rotating(s, v_dq0, load_torque))
    }

    /// The held stationary-frame voltage in the rotor frame of the period start, v_dq,k [V], from the
    /// period's (sin θ_e,k, cos θ_e,k) (see [`Self::outputs_and_angle`]).
    #[inline]
    pub fn period_voltage(&self, v_ab: AlphaBeta<f64>, sc: (f64, f64)) -> Dq<f64> {
        v_ab.to_dq(sc.0, sc.1)
    }
}

/// R(−φ) x: the rotor-frame vector `x` of angle θ expressed in the frame of θ + φ [any unit].
#[inline(always)]
pub fn rotate_back(x: Dq<f64>, phi: f64) -> Dq<f64> {
    rotate_by(x, small_sin_cos(phi))
}

/// R(−φ) x from (sin φ, cos φ) = `(s, c)`.
#[inline(always)]
fn rotate_by(x: Dq<f64>, (s, c): (f64, f64)) -> Dq<f64> {
    Dq::new(x.d * c + x.q * s, -x.d * s + x.q * c)
}

/// Largest |φ| [rad] for which [`small_sin_cos`] uses its polynomials (beyond it: the gateway).
pub const SMALL_ANGLE_MAX_RAD: f64 = 0.125;

/// (sin φ, cos φ) of a small angle φ [rad] for rotations by angle addition: Taylor polynomials to
/// φ⁹/9! and φ¹⁰/10! evaluated by Horner in a fixed order (plain IEEE-754 arithmetic, no FMA), for
/// |φ| ≤ [`SMALL_ANGLE_MAX_RAD`], where the first neglected terms are below 2.1·10⁻¹⁸ and
/// 2.4·10⁻¹⁹ (≈ 0.02 ulp of the results); larger |φ| go to the project's sin/cos.
#[inline(always)]
pub fn small_sin_cos(phi: f64) -> (f64, f64) {
    if phi.abs() > SMALL_ANGLE_MAX_RAD {
        return Real::sin_cos(phi);
    }
    small_angle_polynomials(phi)
}

/// The Taylor polynomials of [`small_sin_cos`], for any φ (meaningful for |φ| ≤
/// [`SMALL_ANGLE_MAX_RAD`]).
#[inline(always)]
fn small_angle_polynomials(phi: f64) -> (f64, f64) {
    let z = phi * phi;
    let s = phi * (1.0 - z * (1.0 / 6.0 - z * (1.0 / 120.0 - z * (1.0 / 5040.0 - z * (1.0 / 362_880.0)))));
    let c = 1.0
        - z * (0.5 - z * (1.0 / 24.0 - z * (1.0 / 720.0 - z * (1.0 / 40_320.0 - z * (1.0 / 3_628_800.0)))));
    (s, c)
}

/// [`rotate_back`] of every lane: lane i = `rotate_back(x[i], phi[i])`, bit for bit. The
/// polynomials of [`small_sin_cos`] run on every lane without a branch (so that machines stepped
/// side by side share one pass of independent arithmetic); a lane with |φ| above
/// [`SMALL_ANGLE_MAX_RAD`] is then redone by the scalar function.
#[inline(always)]
pub fn rotate_back_lanes<const N: usize>(x: &[Dq<f64>; N], phi: &[f64; N]) -> [Dq<f64>; N] {
    let mut out = [Dq::new(0.0, 0.0); N];
    let mut any_large = false;
    for i in 0..N {
        any_large |= phi[i].abs() > SMALL_ANGLE_MAX_RAD;
        out[i] = rotate_by(x[i], small_angle_polynomials(phi[i]));
    }
    if any_large {
        for i in 0..N {
            if phi[i].abs() > SMALL_ANGLE_MAX_RAD {
                out[i] = rotate_back(x[i], phi[i]);
            }
        }
    }
    out
}

/// Sampled outputs of one machine.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MachineOutputs {
    /// Rotor-frame current [A].
    pub i_dq: Dq<f64>,
    /// Stationary-frame current [A].
    pub i_ab: AlphaBeta<f64>,
    /// Stationary-frame stator flux [Wb].
    pub psi_ab: AlphaBeta<f64>,
    /// Electromagnetic torque [N·m].
    pub torque: f64,
    /// Electrical angle θ_e ∈ [0, 2π) [rad].
    pub theta_elec: f64,
    /// Mechanical speed [rad/s].
    pub speed_mech: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rk4_step;

    fn m() -> Machine {
        Machine::new(MotorParams::default(), MechParams::default()).unwrap()
    }

    #[test]
    fn torque_forms_agree() {
        let m = m();
        let i = Dq::new(-10.0, 40.0);
        let psi = m.flux_dq(i);
        let p = &m.motor;
        let te2 = 1.5 * p.p() * (p.flux_pm_wb * i.q + (p.ld_h - p.lq_h) * i.d * i.q);
        assert!((m.torque(psi) - te2).abs() < 1e-12);
        // αβ form: (3/2) p (ψ_α i_β − ψ_β i_α).
        let x = MachineState { psi, speed_mech: 0.0, theta_mech: 0.7 };
        let o = m.outputs(&x);
        assert!((1.5 * p.p() * o.psi_ab.cross(o.i_ab) - te2).abs() < 1e-9);
    }

    #[test]
    fn power_balance_of_the_electrical_equations() {
        // dW/dt = p − p_cu − T_e Ω along the flux derivative (constant Φ_f), central difference.
        let m = m();
        let x = MachineState { psi: m.flux_dq(Dq::new(-15.0, 35.0)), speed_mech: 120.0, theta_mech: 0.3 };
        let v = Dq::new(-40.0, 90.0);
        let w_e = m.motor.p() * x.speed_mech;
        let d = m.flux_derivative(x.psi, v, w_e);
        let i = m.current_dq(x.psi);
        let dt = 1e-7;
        let w = |k: f64| m.magnetic_energy_j(Dq::new(x.psi.d + k * dt * d.d, x.psi.q + k * dt * d.q));
        let dw = (w(1.0) - w(-1.0)) / (2.0 * dt);
        let rhs = m.dc_link_power_w(v, i) - m.copper_loss_w(i) - m.torque(x.psi) * x.speed_mech;
        assert!((dw - rhs).abs() < 1e-6 * rhs.abs().max(1.0), "{dw} vs {rhs}");
    }

    #[test]
    fn rotate_back_lanes_is_rotate_back_in_every_lane() {
        // Small angles of both signs, the polynomial limit, just beyond it, and large angles.
        let lim = SMALL_ANGLE_MAX_RAD;
        let next = f64::from_bits(lim.to_bits() + 1);
        let (nan, inf) = (f64::NAN, f64::INFINITY);
        let phis = [
            0.0, -0.0, 1e-9, -3e-3, 0.0241, -0.09, lim, -lim, next, -next, 0.5, -2.9, 7.0, 1e-300, nan, inf,
            -inf, 0.01,
        ];
        for w in phis.windows(4) {
            let phi = [w[0], w[1], w[2], w[3]];
            let x = [Dq::new(1.3, -40.0), Dq::new(-220.0, 7.5), Dq::new(0.0, 1.0), Dq::new(5e-3, 3e2)];
            let lanes = rotate_back_lanes(&x, &phi);
            for i in 0..4 {
                let one = rotate_back(x[i], phi[i]);
                let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
                assert!(same(lanes[i].d, one.d) && same(lanes[i].q, one.q), "φ = {}", phi[i]);
            }
        }
    }

    #[test]
    fn small_sin_cos_is_within_an_ulp_of_libm_and_rotating_substep_matches_reference() {
        let mut worst = 0.0f64;
        for k in -2000..=2000 {
            let phi = k as f64 * (SMALL_ANGLE_MAX_RAD / 2000.0);
            let (s, c) = small_sin_cos(phi);
            let (s0, c0) = Real::sin_cos(phi);
            let ulp = |x: f64| f64::from_bits(x.abs().to_bits() + 1) - x.abs();
            worst = worst.max((s - s0).abs() / ulp(s0).max(f64::MIN_POSITIVE)).max((c - c0).abs() / ulp(c0));
        }
        assert!(worst <= 1.0, "{worst} ulp");
        // Angle addition against the stage's own sin/cos: the same trajectory to rounding.
        let m = m();
        let x0 = MachineState { psi: m.flux_dq(Dq::new(-20.0, 60.0)), speed_mech: 380.0, theta_mech: 1.3 };
        let v = AlphaBeta::new(180.0, -120.0);
        let h = 5e-6;
        let mut a = x0;
        for _ in 0..4 {
            a = rk4_step(&a, 0.0, h, |_, s| m.derivative(s, v, 2.0));
        }
        let (_, sc) = m.outputs_and_angle(&x0);
        // θ_e,k wrapped for the sample; the reference rotates with the unwrapped p·θ_m: same angle.
        let v0 = m.period_voltage(v, sc);
        let mut b = MachineState { theta_mech: 0.0, ..x0 };
        for _ in 0..4 {
            b = m.substep_rotating(&b, v0, 2.0, h);
        }
        let ia = m.current_dq(a.psi);
        let ib = m.current_dq(b.psi);
        assert!((ia.d - ib.d).abs() < 1e-9 && (ia.q - ib.q).abs() < 1e-9, "{ia:?} {ib:?}");
        assert!((a.speed_mech - b.speed_mech).abs() < 1e-12);
        assert!((a.theta_mech - (x0.theta_mech + b.theta_mech)).abs() < 1e-14);
    }

    #[test]
    fn locked_rotor_dc_step_settles_to_ohms_law() {
        // Ω = 0 held (huge J): i_d → v/R with time constant L_d/R.
        let m = Machine::new(MotorParams::default(), MechParams { inertia_kgm2: 1e12, friction_nms: 0.0 })
            .unwrap();
        let mut x = m.initial_state(0.0, 0.0);
        let h = 5e-6;
        for k in 0..8000 {
            x = rk4_step(&x, k as f64 * h, h, |_, s| m.derivative(s, AlphaBeta::new(9.0, 0.0), 0.0));
        }
        let i = m.current_dq(x.psi);
        assert!((i.d - 20.0).abs() < 1e-6, "{i:?}");
    }
}
