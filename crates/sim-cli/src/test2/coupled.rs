//! The coupled motor + vehicle ODE of Test 2 and its RK4 step (spec vehicle §2.1, §7, Decisions
//! 6–8; motor-control §1.1, §1.4, §2.3), and the same state with both inverters' DC links
//! ([`LinkedCoupled`], `[inverter.dc_link]`): each inverter's voltage S·v_dc from its link's stage
//! voltage, its current i_dc = Σ_x S_x (i_x,1 + i_x,2) charging the link.

use crate::dc_link::LinkState;
use pmsm::math::Real;
use pmsm::{AlphaBeta, DcLinkParams, Dq, Machine, OdeState, SwitchState};
use vehicle::{Diagnostics, Params, RhsContext, State};

/// Electrical state of one machine in the coupled ODE (motor-control §1.1, §1.4): the rotor-frame
/// stator flux, the rotor angle and two energy accumulators. The mechanical speed is **not** here:
/// it is G·Ω_i of the vehicle state (vehicle §2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorElectrical {
    /// Stator flux ψ_dq [Wb].
    pub psi: Dq<f64>,
    /// Mechanical rotor angle θ_m [rad] (unwrapped).
    pub theta_mech: f64,
    /// ∫(3/2)(v_d i_d + v_q i_q) dt: electrical energy from the DC link [J].
    pub elec_energy_j: f64,
    /// ∫(3/2)R_s(i_d² + i_q²) dt: copper loss [J].
    pub copper_energy_j: f64,
}

impl MotorElectrical {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            psi: Dq::new(self.psi.d + k * d.psi.d, self.psi.q + k * d.psi.q),
            theta_mech: self.theta_mech + k * d.theta_mech,
            elec_energy_j: self.elec_energy_j + k * d.elec_energy_j,
            copper_energy_j: self.copper_energy_j + k * d.copper_energy_j,
        }
    }
}

/// The whole coupled state of vehicle §7: four machines plus the vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledState {
    /// Machines in wheel order (M1..M4 = code 0..3).
    pub motors: [MotorElectrical; 4],
    /// Vehicle body, wheels and energy accumulators.
    pub vehicle: State,
}

impl OdeState for CoupledState {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            motors: core::array::from_fn(|i| self.motors[i].axpy(k, &d.motors[i])),
            vehicle: self.vehicle.axpy(k, &d.vehicle),
        }
    }
}

/// The coupled right-hand side (vehicle §7, motor-control §1.1, §2.3): both inverters' voltages
/// `v_side` (A, B) held, wheel angles `delta_wheel` held. Returns the derivative, the vehicle
/// diagnostics of this stage and the air-gap torques T_em,i [N·m].
#[inline]
pub fn coupled_rhs(
    m: &Machine,
    p: &Params,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
    delta_wheel: &[f64; 4],
) -> (CoupledState, Diagnostics, [f64; 4]) {
    coupled_rhs_with(m, &RhsContext::new(p, delta_wheel), x, v_side)
}

/// [`coupled_rhs`] with the vehicle constants and held wheel angles of `ctx` (one
/// [`RhsContext`] per control period, vehicle §7). Bit-identical to [`coupled_rhs`].
#[inline]
pub fn coupled_rhs_with(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
) -> (CoupledState, Diagnostics, [f64; 4]) {
    let (dm, te, wheel_torque) = motors_rhs(m, ctx.params(), x, v_side);
    let (dv, diag) = vehicle::rhs_with(ctx, &x.vehicle, &wheel_torque);
    (CoupledState { motors: dm, vehicle: dv }, diag, te)
}

/// The derivative of [`coupled_rhs_with`] alone (RK4 stages whose diagnostics are not logged).
#[inline]
pub(super) fn coupled_derivative(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
) -> CoupledState {
    let (dm, _, wheel_torque) = motors_rhs(m, ctx.params(), x, v_side);
    CoupledState { motors: dm, vehicle: vehicle::derivative_with(ctx, &x.vehicle, &wheel_torque) }
}

/// Machine part of the coupled right-hand side: the four electrical derivatives, the air-gap
/// torques T_em,i and the wheel drive torques G·T_em,i [N·m].
#[inline(always)]
fn motors_rhs(
    m: &Machine,
    p: &Params,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
) -> ([MotorElectrical; 4], [f64; 4], [f64; 4]) {
    motors_rhs_tap(m, p, x, v_side, |_, _, _| {})
}

/// [`motors_rhs`] that also hands `tap` each machine's index, stage current i_dq [A] and
/// (sin θ_e, cos θ_e) of the stage (the DC links' i_dc; the default path passes a no-op).
#[inline(always)]
fn motors_rhs_tap(
    m: &Machine,
    p: &Params,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
    mut tap: impl FnMut(usize, Dq<f64>, (f64, f64)),
) -> ([MotorElectrical; 4], [f64; 4], [f64; 4]) {
    let pp = m.motor.p();
    let mut dm = [MotorElectrical::default(); 4];
    let mut te = [0.0; 4];
    // The four sin/cos first, in a row (independent of each other and of what follows).
    let sc: [(f64, f64); 4] = core::array::from_fn(|i| Real::sin_cos(pp * x.motors[i].theta_mech));
    for i in 0..4 {
        let xm = &x.motors[i];
        let speed_mech = p.motor_speed_mech(x.vehicle.wheel_speed[i]);
        let (s, c) = sc[i];
        let v = v_side[i / 2].to_dq(s, c);
        let cur = m.current_dq(xm.psi);
        tap(i, cur, (s, c));
        te[i] = m.torque(xm.psi);
        dm[i] = MotorElectrical {
            psi: m.flux_derivative(xm.psi, v, pp * speed_mech),
            theta_mech: speed_mech,
            elec_energy_j: m.dc_link_power_w(v, cur),
            copper_energy_j: m.copper_loss_w(cur),
        };
    }
    let wheel_torque = [
        p.wheel_torque_from_motor(te[0]),
        p.wheel_torque_from_motor(te[1]),
        p.wheel_torque_from_motor(te[2]),
        p.wheel_torque_from_motor(te[3]),
    ];
    (dm, te, wheel_torque)
}

/// One classical RK4 step of the coupled state (motor-control §1.4, vehicle §7) from the first
/// stage's derivative `k1` (evaluated by the caller, with or without diagnostics): the project's
/// one RK4, [`numerics::rk4_step_from_k1`], over the derivative-only right-hand side (the system
/// is autonomous within a step: voltages and wheel angles are held).
#[inline]
pub(super) fn rk4_coupled(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    k1: &CoupledState,
    h: f64,
    v_side: &[AlphaBeta<f64>; 2],
) -> CoupledState {
    pmsm::rk4_step_from_k1(x, 0.0, h, k1, |_, s| coupled_derivative(m, ctx, s, v_side))
}

/// The coupled state with both inverters' DC links (`[inverter.dc_link]`, `reference` scheme):
/// v_dc of inverters A and B and their integrals ([`LinkState`]) beside the machines and the
/// vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LinkedCoupled {
    /// Machines and vehicle.
    pub x: CoupledState,
    /// Links of inverters A and B.
    pub link: [LinkState; 2],
}

impl OdeState for LinkedCoupled {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            x: self.x.axpy(k, &d.x),
            link: [self.link[0].axpy(k, &d.link[0]), self.link[1].axpy(k, &d.link[1])],
        }
    }
}

/// Machine and link parts of the linked right-hand side with the legs of inverters A and B at
/// `sw`: each inverter's voltage S·v_dc from its own link's stage voltage, its input current
/// i_dc = Σ_x S_x (i_x,1 + i_x,2) over its two machines (spec motor-control §2.1, the stage's own
/// θ_e rotating the currents), C dv_dc/dt = (E_b − v_dc)/R_b − i_dc.
#[inline(always)]
fn linked_parts(
    m: &Machine,
    ctx: &RhsContext,
    dc: &DcLinkParams,
    s: &LinkedCoupled,
    sw: [SwitchState; 2],
) -> ([MotorElectrical; 4], [f64; 4], [f64; 4], [LinkState; 2]) {
    let v_side = [sw[0].voltage(s.link[0].v_dc), sw[1].voltage(s.link[1].v_dc)];
    let mut i_dc = [0.0; 2];
    let (dm, te, wheel_torque) = motors_rhs_tap(m, ctx.params(), &s.x, &v_side, |i, cur, (sn, cs)| {
        i_dc[i / 2] += sw[i / 2].dc_current(cur.to_alpha_beta(sn, cs).to_abc());
    });
    let dl = [s.link[0].derivative(dc, i_dc[0]), s.link[1].derivative(dc, i_dc[1])];
    (dm, te, wheel_torque, dl)
}

/// The linked right-hand side ([`linked_parts`] and the vehicle) with the vehicle diagnostics of
/// the stage and the air-gap torques T_em,i [N·m].
#[inline]
pub(super) fn linked_rhs_with(
    m: &Machine,
    ctx: &RhsContext,
    dc: &DcLinkParams,
    s: &LinkedCoupled,
    sw: [SwitchState; 2],
) -> (LinkedCoupled, Diagnostics, [f64; 4]) {
    let (dm, te, wheel_torque, link) = linked_parts(m, ctx, dc, s, sw);
    let (dv, diag) = vehicle::rhs_with(ctx, &s.x.vehicle, &wheel_torque);
    (LinkedCoupled { x: CoupledState { motors: dm, vehicle: dv }, link }, diag, te)
}

/// The derivative of [`linked_rhs_with`] alone.
#[inline]
pub(super) fn linked_derivative(
    m: &Machine,
    ctx: &RhsContext,
    dc: &DcLinkParams,
    s: &LinkedCoupled,
    sw: [SwitchState; 2],
) -> LinkedCoupled {
    let (dm, _, wheel_torque, link) = linked_parts(m, ctx, dc, s, sw);
    let vehicle = vehicle::derivative_with(ctx, &s.x.vehicle, &wheel_torque);
    LinkedCoupled { x: CoupledState { motors: dm, vehicle }, link }
}

/// One classical RK4 step of the linked state from its first stage's derivative `k1`, the legs
/// held at `sw` (as [`rk4_coupled`]).
#[inline]
pub(super) fn rk4_linked(
    m: &Machine,
    ctx: &RhsContext,
    dc: &DcLinkParams,
    s: &LinkedCoupled,
    k1: &LinkedCoupled,
    h: f64,
    sw: [SwitchState; 2],
) -> LinkedCoupled {
    pmsm::rk4_step_from_k1(s, 0.0, h, k1, |_, y| linked_derivative(m, ctx, dc, y, sw))
}
