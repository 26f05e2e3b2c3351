//! The `fast` (multirate) integration of Test 2 (vehicle Decision 11, motor-control Decision
//! "Plant integration (v1.2)"; [`crate::integrator`]).
//!
//! The wheel, tyre and body state ([`vehicle::State`]) moves on its own classical RK4 step
//! H = M·T_s (M = `integrator.vehicle_periods`, H ≤ 1e-4 s, inside the tyre-slip stability limit of
//! vehicle §2.4). Inside one vehicle step ("window" [t₀, t₀ + H]):
//! * at t₀ the vehicle right-hand side is evaluated once with the machines' present air-gap torques
//!   (this is also the stage whose diagnostics the trace logs for the window); it gives each
//!   wheel's acceleration α_i;
//! * the machines see the wheel speed extrapolated linearly, Ω̃_i(t) = Ω_i(t₀) + α_i (t − t₀) (the
//!   controllers sample it at every control instant, the rotor angle integrates G·Ω̃_i); each
//!   control period takes N_sub RK4 sub-steps of the four electrical states with one sin/cos per
//!   machine per period (rotations by angle addition, [`pmsm::rotate_back`]); the sub-steps also
//!   integrate ∫T_em,i dt with the same RK4 weights;
//! * at the window end the vehicle takes one RK4 step of H with the wheel torques held at their
//!   window means G·∫T_em,i dt / H, and the steering held at its t₀ value.
//!
//! Energy: the electrical accumulators (∫(3/2)v·i dt, ∫(3/2)R_s|i|² dt) are integrated on the
//! sub-steps as in `reference`; the vehicle's (drive, slip, drag, rolling, friction, grade) on H with
//! the mean torque, so E_drive = ∫ΣG T̄_i Ω_i dt. Machine and vehicle exchange ∫T_em G Ω̃ dt and
//! ∫G T̄ Ω dt, which differ by the correlation of the torque ripple with the speed inside a window;
//! the balance residual stays below 10⁻⁶ of E_dc (measured in `tests/integrator.rs`).
//!
//! With `[inverter.dc_link]` the two machines of an inverter and its link take the sub-steps as
//! one state ([`motors_period_linked`]); the vehicle side is unchanged.

use super::coupled::MotorElectrical;
use crate::dc_link::LinkState;
use pmsm::{AlphaBeta, DcLinkParams, Dq, Machine, OdeState, PwmDuties, SwitchState};
use vehicle::{Diagnostics, Params, RhsContext, State};

/// One machine's electrical state over one control period of the multirate scheme, local to the
/// period start: flux, angle travelled δθ_m [rad], energies [J] and ∫T_em dt [N·m·s] since then.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Local {
    psi: Dq<f64>,
    dtheta: f64,
    elec: f64,
    copper: f64,
    torque_int: f64,
}

impl OdeState for Local {
    #[inline(always)]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            psi: Dq::new(self.psi.d + k * d.psi.d, self.psi.q + k * d.psi.q),
            dtheta: self.dtheta + k * d.dtheta,
            elec: self.elec + k * d.elec,
            copper: self.copper + k * d.copper,
            torque_int: self.torque_int + k * d.torque_int,
        }
    }
}

/// The four machines' [`Local`] states side by side (lane i = machine i) for
/// [`motors_period`]: one RK4 stage of all four is one pass of independent arithmetic, which
/// the processor overlaps, where four machines stepped one after the other are four long
/// dependency chains in turn. Every lane does the operations of [`Local`] in the same order
/// (the derivative is [`local_derivative`] itself), so each machine's bits are those of its own
/// step. (`[Local; 4]`, also an ODE state, gives the same bits but ≈ 10 % more instructions on
/// the simulation thread: the field-by-field lanes are what LLVM vectorises.)
#[derive(Clone, Copy, Default)]
struct Local4 {
    psi_d: [f64; 4],
    psi_q: [f64; 4],
    dtheta: [f64; 4],
    elec: [f64; 4],
    copper: [f64; 4],
    torque_int: [f64; 4],
}

impl Local4 {
    /// Machine `i`'s state.
    #[inline(always)]
    fn get(&self, i: usize) -> Local {
        Local {
            psi: Dq::new(self.psi_d[i], self.psi_q[i]),
            dtheta: self.dtheta[i],
            elec: self.elec[i],
            copper: self.copper[i],
            torque_int: self.torque_int[i],
        }
    }

    /// Sets machine `i`'s state.
    #[inline(always)]
    fn set(&mut self, i: usize, l: &Local) {
        (self.psi_d[i], self.psi_q[i]) = (l.psi.d, l.psi.q);
        (self.dtheta[i], self.elec[i], self.copper[i], self.torque_int[i]) =
            (l.dtheta, l.elec, l.copper, l.torque_int);
    }
}

impl OdeState for Local4 {
    #[inline(always)]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        let lane = |x: &[f64; 4], y: &[f64; 4]| -> [f64; 4] { core::array::from_fn(|i| x[i] + k * y[i]) };
        Self {
            psi_d: lane(&self.psi_d, &d.psi_d),
            psi_q: lane(&self.psi_q, &d.psi_q),
            dtheta: lane(&self.dtheta, &d.dtheta),
            elec: lane(&self.elec, &d.elec),
            copper: lane(&self.copper, &d.copper),
            torque_int: lane(&self.torque_int, &d.torque_int),
        }
    }
}

/// The multirate window in progress: plain data (cloned with the simulation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Window {
    /// Vehicle state at t₀.
    pub start: State,
    /// Wheel accelerations α_i at t₀ [rad/s²].
    pub accel: [f64; 4],
    /// Vehicle diagnostics at t₀ (logged for every period of the window).
    pub diag: Diagnostics,
    /// Control periods of the window already taken.
    pub periods: u32,
    /// ∫T_em,i dt since t₀ [N·m·s].
    pub torque_int: [f64; 4],
}

impl Window {
    /// Opens a window at the vehicle state `v` with the machines' present air-gap torques `te` and
    /// the steering held in `ctx`.
    pub fn open(p: &Params, ctx: &RhsContext, v: &State, te: &[f64; 4]) -> Self {
        let wheel_torque: [f64; 4] = core::array::from_fn(|i| p.wheel_torque_from_motor(te[i]));
        let (dv, diag) = vehicle::rhs_with(ctx, v, &wheel_torque);
        Self { start: *v, accel: dv.wheel_speed, diag, periods: 0, torque_int: [0.0; 4] }
    }

    /// The extrapolated wheel speeds Ω̃_i at `tau` [s] after t₀.
    #[inline]
    pub fn wheel_speed(&self, tau: f64) -> [f64; 4] {
        core::array::from_fn(|i| self.start.wheel_speed[i] + self.accel[i] * tau)
    }

    /// The vehicle state the period's sample shows: the window-start body and tyre state with the
    /// extrapolated wheel speeds at `tau` [s].
    #[inline]
    pub fn sample_state(&self, tau: f64) -> State {
        State { wheel_speed: self.wheel_speed(tau), ..self.start }
    }

    /// Closes the window after its `periods` control periods of `ts` [s]: one vehicle RK4 step of
    /// H = periods·T_s with the mean wheel torques, steering held in `ctx`.
    pub fn close(&self, p: &Params, ctx: &RhsContext, ts: f64) -> State {
        let h = self.periods as f64 * ts;
        let wheel_torque: [f64; 4] =
            core::array::from_fn(|i| p.wheel_torque_from_motor(self.torque_int[i] / h));
        let f = |s: &State| vehicle::derivative_with(ctx, s, &wheel_torque);
        vehicle::integrate::rk4_step_with(&self.start, h, f)
    }
}

/// Advances the four machines over one control period of `n_sub` sub-steps of `h` [s] inside a
/// window: `sc` the (sin, cos) of each θ_e,k sampled at the period start, `v_side` the two inverter
/// voltages held, `tau0` the period start after t₀ [s]. Adds ∫T_em dt to `w.torque_int`.
#[allow(clippy::too_many_arguments)]
pub(super) fn motors_period(
    m: &Machine,
    p: &Params,
    motors: &mut [MotorElectrical; 4],
    w: &mut Window,
    sc: &[(f64, f64); 4],
    v_side: &[AlphaBeta<f64>; 2],
    tau0: f64,
    n_sub: u32,
    h: f64,
) {
    let v0: [Dq<f64>; 4] = core::array::from_fn(|i| m.period_voltage(v_side[i / 2], sc[i]));
    let mut l = Local4::default();
    for (i, x) in motors.iter().enumerate() {
        l.set(i, &Local { psi: x.psi, ..Local::default() });
    }
    let pp = m.motor.p();
    for j in 0..n_sub {
        let f = |t: f64, s: &Local4| local_derivative4(m, p, w, tau0 + t, s, &v0, pp);
        l = pmsm::rk4_step(&l, j as f64 * h, h, f);
    }
    for (i, x) in motors.iter_mut().enumerate() {
        close_machine(x, w, i, &l.get(i));
    }
    w.periods += 1;
}

/// [`local_derivative`] of the four machines at once (lane i = machine i at `tau` [s] after the
/// window start, its rotor-frame voltage `v0[i]` of the sample angle rotated back by p·δθ_m,i),
/// each lane the scalar one itself.
#[inline(always)]
fn local_derivative4(
    m: &Machine,
    p: &Params,
    w: &Window,
    tau: f64,
    s: &Local4,
    v0: &[Dq<f64>; 4],
    pp: f64,
) -> Local4 {
    let phi: [f64; 4] = core::array::from_fn(|i| pp * s.dtheta[i]);
    let v = pmsm::rotate_back_lanes(v0, &phi);
    let mut d = Local4::default();
    for (i, v) in v.into_iter().enumerate() {
        d.set(i, &local_derivative(m, p, w, i, tau, &s.get(i), v).0);
    }
    d
}

/// As [`motors_period`] under centre-aligned PWM: `pwm` = (the duty cycles of inverters A and B,
/// T_s [s], V_dc [V]). Each machine's sub-steps are cut at its inverter's switching instants and
/// every constant-state segment is one RK4 step (motor-control §7.4(3)): the machines of the
/// window are integrated separately, so only their own inverter's edges cut them.
#[allow(clippy::too_many_arguments)]
pub(super) fn motors_period_pwm(
    m: &Machine,
    p: &Params,
    motors: &mut [MotorElectrical; 4],
    w: &mut Window,
    sc: &[(f64, f64); 4],
    pwm: (&[PwmDuties; 2], f64, f64),
    tau0: f64,
    n_sub: u32,
    h: f64,
) {
    let (d, ts, v_dc) = pwm;
    for i in 0..4 {
        let mut l = Local { psi: motors[i].psi, ..Local::default() };
        for j in 0..n_sub {
            let t0 = j as f64 * h;
            let mut segs = d[i / 2].segments(ts, t0, h).peekable();
            while let Some(seg) = segs.next() {
                let v0 = m.period_voltage(seg.state.voltage(v_dc), sc[i]);
                // An uncut sub-step is one step of h itself (not (τ₀ + h) − τ₀, which can round).
                let (t, len) =
                    if seg.start == t0 && segs.peek().is_none() { (t0, h) } else { (seg.start, seg.len) };
                l = machine_step(m, p, w, i, v0, tau0, &l, t, len);
            }
        }
        close_machine(&mut motors[i], w, i, &l);
    }
    w.periods += 1;
}

/// One RK4 step of machine `i` over [t, t + h] [s since the period start] with the rotor-frame
/// voltage `v0` of the sample angle held (rotated back by the angle travelled).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn machine_step(
    m: &Machine,
    p: &Params,
    w: &Window,
    i: usize,
    v0: Dq<f64>,
    tau0: f64,
    l: &Local,
    t: f64,
    h: f64,
) -> Local {
    let pp = m.motor.p();
    let f =
        |t: f64, s: &Local| local_derivative(m, p, w, i, tau0 + t, s, pmsm::rotate_back(v0, pp * s.dtheta)).0;
    pmsm::rk4_step(l, t, h, f)
}

/// d/dt of machine `i`'s period state `s` at `tau` [s] after the window start with the
/// rotor-frame stage voltage `v` [V], and the stage current i_dq [A].
#[inline(always)]
fn local_derivative(
    m: &Machine,
    p: &Params,
    w: &Window,
    i: usize,
    tau: f64,
    s: &Local,
    v: Dq<f64>,
) -> (Local, Dq<f64>) {
    let pp = m.motor.p();
    let speed_mech = p.motor_speed_mech(w.start.wheel_speed[i] + w.accel[i] * tau);
    let cur = m.current_dq(s.psi);
    let d = Local {
        psi: m.flux_derivative(s.psi, v, pp * speed_mech),
        dtheta: speed_mech,
        elec: m.dc_link_power_w(v, cur),
        copper: m.copper_loss_w(cur),
        torque_int: m.torque(s.psi),
    };
    (d, cur)
}

/// One inverter's two machines and its DC link over one period of the multirate scheme
/// (`[inverter.dc_link]`): integrated together, since the link voltage feeds both.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct SideLocal {
    m: [Local; 2],
    link: LinkState,
}

impl OdeState for SideLocal {
    #[inline(always)]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self { m: [self.m[0].axpy(k, &d.m[0]), self.m[1].axpy(k, &d.m[1])], link: self.link.axpy(k, &d.link) }
    }
}

/// How the legs of both inverters move over a control period.
#[derive(Clone, Copy, Debug)]
pub(super) enum Legs<'a> {
    /// Each inverter's switch state held (A, B).
    Held([SwitchState; 2]),
    /// Centre-aligned PWM: the duty cycles of A and B, T_s [s].
    Pwm(&'a [PwmDuties; 2], f64),
}

/// As [`motors_period`] / [`motors_period_pwm`] with both inverters' DC links: per inverter its
/// two machines and its link `links[side]` take the RK4 sub-steps as one state; under PWM the
/// sub-steps of each side are cut at its own inverter's switching instants. In every
/// stage the rotor-frame voltage is v_dq = v_dc·u_dq with u_dq = S·(1 V) rotated into the stage's
/// rotor frame (the sample's sin/cos, then angle addition), and the inverter current is
/// i_dc = Σ_j (3/2) u_dq·i_dq,j, the rotor-frame form of Σ_x S_x (i_x,1 + i_x,2).
#[allow(clippy::too_many_arguments)]
pub(super) fn motors_period_linked(
    m: &Machine,
    p: &Params,
    dc: &DcLinkParams,
    motors: &mut [MotorElectrical; 4],
    links: &mut [LinkState; 2],
    w: &mut Window,
    sc: &[(f64, f64); 4],
    legs: Legs,
    tau0: f64,
    n_sub: u32,
    h: f64,
) {
    for side in 0..2 {
        let ix = [2 * side, 2 * side + 1];
        let mut l =
            SideLocal { m: ix.map(|i| Local { psi: motors[i].psi, ..Local::default() }), link: links[side] };
        for j in 0..n_sub {
            let t0 = j as f64 * h;
            match legs {
                Legs::Held(sw) => l = side_step(m, p, dc, w, ix, sc, sw[side], tau0, &l, t0, h),
                Legs::Pwm(d, ts) => {
                    let mut segs = d[side].segments(ts, t0, h).peekable();
                    while let Some(seg) = segs.next() {
                        // An uncut sub-step is one step of h itself, as in `motors_period_pwm`.
                        let (t, len) = if seg.start == t0 && segs.peek().is_none() {
                            (t0, h)
                        } else {
                            (seg.start, seg.len)
                        };
                        l = side_step(m, p, dc, w, ix, sc, seg.state, tau0, &l, t, len);
                    }
                }
            }
        }
        for (k, &i) in ix.iter().enumerate() {
            close_machine(&mut motors[i], w, i, &l.m[k]);
        }
        links[side] = l.link;
    }
    w.periods += 1;
}

/// One RK4 step over [t, t + h] [s since the period start] of one inverter's machines `ix` and
/// link with the legs at `sw` (see [`motors_period_linked`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn side_step(
    m: &Machine,
    p: &Params,
    dc: &DcLinkParams,
    w: &Window,
    ix: [usize; 2],
    sc: &[(f64, f64); 4],
    sw: SwitchState,
    tau0: f64,
    l: &SideLocal,
    t: f64,
    h: f64,
) -> SideLocal {
    let pp = m.motor.p();
    let unit = sw.voltage(1.0);
    let u0 = ix.map(|i| m.period_voltage(unit, sc[i]));
    let f = |t: f64, s: &SideLocal| {
        let v_dc = s.link.v_dc;
        let mut i_dc = 0.0;
        let d = core::array::from_fn(|k| {
            let u = pmsm::rotate_back(u0[k], pp * s.m[k].dtheta);
            let v = Dq::new(v_dc * u.d, v_dc * u.q);
            let (d, cur) = local_derivative(m, p, w, ix[k], tau0 + t, &s.m[k], v);
            i_dc += 1.5 * (u.d * cur.d + u.q * cur.q);
            d
        });
        SideLocal { m: d, link: s.link.derivative(dc, i_dc) }
    };
    pmsm::rk4_step(l, t, h, f)
}

/// Writes machine `i`'s period (local increments `l`) back to its state and the window.
#[inline(always)]
fn close_machine(x: &mut MotorElectrical, w: &mut Window, i: usize, l: &Local) {
    x.psi = l.psi;
    x.theta_mech += l.dtheta;
    x.elec_energy_j += l.elec;
    x.copper_energy_j += l.copper;
    w.torque_int[i] += l.torque_int;
}
