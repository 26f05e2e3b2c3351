//! External control: per control period an action from outside in place of the built-in
//! switching decision, an observation of what the controller reads, and exact snapshots.
//!
//! The seam is the controller → switch state → plant boundary of spec motor-control §3.7: a
//! control step is split into its first half ([`Test1Sim`]'s `control`: sample i(k), MRAS,
//! estimator, speed loop, MTPA, selector) and its second half (`actuate`: S(k) or the PWM legs
//! held over [k, k+1], trace row, N_sub plant sub-steps). Between the two the caller reads the
//! [`Test1Obs`] and hands an [`Action`]: a switch state S_abc ∈ 0..=7 or three centre-aligned PWM
//! duty cycles (the exact segment integration of the `ann-pwm` mode, motor-control §7.4(3)). The
//! built-in speed loop, MTPA, estimator and MRAS keep running either way, so an agent may replace
//! only the switching layer (the DTNC's job) and read T*, ψ* from the observation, or ignore them
//! and do everything itself; `set_builtin_selector(false)` then skips the built-in switching
//! selector altogether. Without an action (`None`) the built-in decision is applied: stepping
//! that way is bit-identical to [`Test1Sim::step`] (same digest). Test 2 ([`ExternalTest2`]) takes
//! one [`Action2`] per period: a switch state or three duty cycles per inverter.
//!
//! **Snapshots.** [`Test1Sim`] and [`Test2Sim`] derive `Clone` over their whole state (plant,
//! controllers, observers, noise source, metric accumulators, the trace and its running sha256), so
//! a clone is an exact snapshot and a field added later is covered without further code. After a
//! restore the same actions give the same trace digest. [`EventLog`] records every input since
//! construction (O(1) to clone) so a snapshot can also be serialised exactly as "config + inputs"
//! and rebuilt by replay ([`ExternalTest1::replay`]).

/// Episodes (reference, reward, termination) behind the gymnasium environments.
pub mod env;
mod log;

pub use log::{Event, EventLog};

use crate::error::{Result, config_err};
use crate::test1::{Pending, Test1Sim};
use crate::test2::Pending2;
use crate::test2::Test2Sim;
use pmsm::PwmDuties;
pub use pmsm::SwitchState;

/// What the outside applies over one control period [k, k+1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// A switch state S_abc (bit 2 = leg a, bit 1 = leg b, bit 0 = leg c; 0 = V0, 7 = V7).
    Switch(SwitchState),
    /// Per-leg duty cycles d_a, d_b, d_c ∈ [0, 1] of centre-aligned PWM over the period.
    Duties([f64; 3]),
}

impl Action {
    /// A switch-state action from its code 0..=7 (typed error otherwise).
    pub fn switch(code: u8) -> Result<Self> {
        if code > 7 {
            return Err(config_err("action", format!("switch state must be 0..=7 (got {code})")));
        }
        Ok(Self::Switch(SwitchState(code)))
    }

    /// A duty-cycle action; each duty must be finite and in [0, 1] (typed error otherwise).
    pub fn duties(d: [f64; 3]) -> Result<Self> {
        if d.iter().any(|x| !(x.is_finite() && (0.0..=1.0).contains(x))) {
            return Err(config_err("action", format!("duty cycles must be in [0, 1] (got {d:?})")));
        }
        Ok(Self::Duties(d))
    }
}

/// What the outside applies to Test 2's two inverters (A: M1 + M2, B: M3 + M4) over one control
/// period [k, k+1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action2 {
    /// One switch state S_abc per inverter.
    Switch([SwitchState; 2]),
    /// Per-leg duty cycles [d_a, d_b, d_c] ∈ [0, 1] per inverter, centre-aligned PWM over the
    /// period, integrated exactly over its switching instants (as [`Action::Duties`]).
    Duties([[f64; 3]; 2]),
}

impl Action2 {
    /// A switch-state action from two codes 0..=7 (typed error otherwise).
    pub fn switch(codes: [u8; 2]) -> Result<Self> {
        if codes.iter().any(|c| *c > 7) {
            return Err(config_err("action", format!("switch states must be 0..=7 (got {codes:?})")));
        }
        Ok(Self::Switch([SwitchState(codes[0]), SwitchState(codes[1])]))
    }

    /// A duty-cycle action; every duty must be finite and in [0, 1] (typed error otherwise).
    pub fn duties(d: [[f64; 3]; 2]) -> Result<Self> {
        if d.iter().flatten().any(|x| !(x.is_finite() && (0.0..=1.0).contains(x))) {
            return Err(config_err("action", format!("duty cycles must be in [0, 1] (got {d:?})")));
        }
        Ok(Self::Duties(d))
    }
}

impl From<[SwitchState; 2]> for Action2 {
    fn from(s: [SwitchState; 2]) -> Self {
        Self::Switch(s)
    }
}

/// The switch state the second half of a step applies: the action's, else the built-in one.
#[inline]
pub(crate) fn chosen_switch(action: Option<Action>, builtin: SwitchState) -> SwitchState {
    match action {
        Some(Action::Switch(s)) => s,
        _ => builtin,
    }
}

/// The PWM legs of the period: the action's duties, else the built-in ones (`ann-pwm` only).
#[inline]
pub(crate) fn chosen_duties(action: Option<Action>, builtin: Option<PwmDuties>) -> Option<PwmDuties> {
    match action {
        Some(Action::Duties(d)) => Some(PwmDuties(d)),
        Some(Action::Switch(_)) => None,
        None => builtin,
    }
}

crate::trace_row! {
    /// What the outside sees at control instant t_k, before it acts: the plant's true values, the
    /// measured current, the built-in controller's references, estimates and decision, and the
    /// MRAS estimates.
    pub struct Test1Obs on "/observation" {
        /// Time t_k.
        t_s: "s",
        /// True mechanical speed Ω.
        speed_mech_rad_s: "rad/s",
        /// Speed reference Ω*.
        speed_ref_rad_s: "rad/s",
        /// The speed loop's filtered speed Ω_f.
        speed_filtered_rad_s: "rad/s",
        /// MRAS speed estimate Ω̂.
        speed_est_rad_s: "rad/s",
        /// True electrical angle θ_e ∈ [0, 2π).
        theta_elec_rad: "rad",
        /// MRAS angle estimate θ̂_e.
        theta_elec_est_rad: "rad",
        /// Measured i_α (sensor noise included).
        i_alpha_a: "A",
        /// Measured i_β.
        i_beta_a: "A",
        /// True i_d.
        i_d_a: "A",
        /// True i_q.
        i_q_a: "A",
        /// True ψ_α.
        psi_alpha_wb: "Wb",
        /// True ψ_β.
        psi_beta_wb: "Wb",
        /// True |ψ_s|.
        flux_wb: "Wb",
        /// True air-gap torque T_e.
        torque_nm: "N*m",
        /// Estimated ψ̂_α (the controller's estimator).
        psi_alpha_est_wb: "Wb",
        /// Estimated ψ̂_β.
        psi_beta_est_wb: "Wb",
        /// Estimated |ψ̂_s|.
        flux_est_wb: "Wb",
        /// Estimated flux angle θ_s = atan2(ψ̂_β, ψ̂_α).
        flux_angle_est_rad: "rad",
        /// Sector 1..=6 of θ_s (spec §3.4), as the table reads it.
        sector: "1",
        /// Estimated torque T̂_e.
        torque_est_nm: "N*m",
        /// Torque reference T* (speed loop).
        torque_ref_nm: "N*m",
        /// Flux reference ψ* (MTPA, optional voltage cap).
        flux_ref_wb: "Wb",
        /// Load torque T_L over [k, k+1].
        load_torque_nm: "N*m",
        /// The built-in selector's decision S(k) (0..=7).
        builtin_switch: "1",
        /// The switch state applied over [k−1, k] (0..=7).
        applied_switch: "1",
        /// v_α applied over [k−1, k].
        v_alpha_prev_v: "V",
        /// v_β applied over [k−1, k].
        v_beta_prev_v: "V",
    }
}

/// Number of [`Test1Obs`] fields.
pub const TEST1_OBS_LEN: usize = <Test1Obs as crate::trace::TraceRow>::LEN;

impl Test1Obs {
    fn of(sim: &Test1Sim, p: &Pending) -> Self {
        let o = &p.o;
        let out = sim.last_decision();
        let e = &out.estimate;
        let (s_prev, v_prev) = sim.applied();
        Self {
            t_s: p.t,
            speed_mech_rad_s: o.speed_mech,
            speed_ref_rad_s: p.speed_ref,
            speed_filtered_rad_s: out.smc.speed_filtered,
            speed_est_rad_s: p.est_speed,
            theta_elec_rad: o.theta_elec,
            theta_elec_est_rad: p.est_theta,
            i_alpha_a: p.i_meas.alpha,
            i_beta_a: p.i_meas.beta,
            i_d_a: o.i_dq.d,
            i_q_a: o.i_dq.q,
            psi_alpha_wb: o.psi_ab.alpha,
            psi_beta_wb: o.psi_ab.beta,
            flux_wb: o.psi_ab.norm(),
            torque_nm: o.torque,
            psi_alpha_est_wb: e.psi.alpha,
            psi_beta_est_wb: e.psi.beta,
            flux_est_wb: e.magnitude,
            flux_angle_est_rad: e.angle,
            sector: dtc::sector::sector(e.angle) as f64,
            torque_est_nm: e.torque,
            torque_ref_nm: out.torque_ref,
            flux_ref_wb: out.flux_ref,
            load_torque_nm: sim.load_at(p.k),
            builtin_switch: out.switch.0 as f64,
            applied_switch: s_prev.0 as f64,
            v_alpha_prev_v: v_prev.alpha,
            v_beta_prev_v: v_prev.beta,
        }
    }

    /// The fields in declaration order (the order of [`Test1Obs::SIGNALS`]).
    pub fn to_array(&self) -> [f64; TEST1_OBS_LEN] {
        let mut a = [0.0; TEST1_OBS_LEN];
        crate::trace::TraceRow::write(self, &mut a);
        a
    }
}

/// Test 1 under external control: observe at t_k, act over [k, k+1]. `Clone` is the snapshot.
#[derive(Clone)]
pub struct ExternalTest1 {
    sim: Test1Sim,
    pending: Option<Pending>,
    obs: Test1Obs,
    /// (sin θ_e, cos θ_e) of `obs.theta_elec_rad`, the plant's own from the sample.
    obs_sin_cos: (f64, f64),
    log: EventLog,
    /// The pending first half-step is in the log (logged only when an input follows it before
    /// the action; otherwise the action implies it).
    observe_logged: bool,
}

impl ExternalTest1 {
    /// Wraps a simulation (at any step; its inputs so far are not in [`Self::log`]).
    pub fn new(sim: Test1Sim) -> Self {
        Self {
            sim,
            pending: None,
            obs: Test1Obs::default(),
            obs_sin_cos: (0.0, 1.0),
            log: EventLog::default(),
            observe_logged: false,
        }
    }

    /// The simulation (read only: every input goes through this wrapper so that the log is
    /// complete).
    pub fn sim(&self) -> &Test1Sim {
        &self.sim
    }

    /// The inputs since [`Self::new`].
    pub fn log(&self) -> &EventLog {
        &self.log
    }

    /// (sin θ_e, cos θ_e) of the last observation's `theta_elec_rad`: the values the plant
    /// sampled it with (the same function of the same angle, computed once).
    pub fn obs_sin_cos(&self) -> (f64, f64) {
        self.obs_sin_cos
    }

    /// True when the scenario's last step was taken.
    pub fn done(&self) -> bool {
        self.pending.is_none() && self.sim.step_index() >= self.sim.steps_total()
    }

    /// The observation at t_k (runs the first half of step k once; later calls return it again).
    pub fn observe(&mut self) -> Result<&Test1Obs> {
        if self.pending.is_none() {
            let p = self.sim.control()?;
            self.obs = Test1Obs::of(&self.sim, &p);
            self.obs_sin_cos = p.sc;
            self.pending = Some(p);
        }
        Ok(&self.obs)
    }

    /// Applies `action` (`None`: the built-in decision) over [k, k+1] and integrates the plant.
    pub fn act(&mut self, action: Option<Action>) -> Result<()> {
        self.observe()?;
        self.log.push(Event::Act(action));
        self.observe_logged = false;
        // The pending half-step is lent, not moved out of its Option (moving it cost a memcpy).
        let r = self.sim.actuate(self.pending.as_ref().expect("observed above"), action);
        self.pending = None;
        r
    }

    /// Logs the pending first half-step before an input that follows it.
    fn log_observe(&mut self) {
        if self.pending.is_some() && !self.observe_logged {
            self.log.push(Event::Observe);
            self.observe_logged = true;
        }
    }

    /// [`Self::act`] then [`Self::observe`] of the next instant.
    pub fn step(&mut self, action: Option<Action>) -> Result<&Test1Obs> {
        self.act(action)?;
        self.observe()
    }

    /// Overrides Ω* [rad/s] from the next first half-step on (see [`Test1Sim::set_speed_ref`]).
    pub fn set_speed_ref(&mut self, w: Option<f64>) {
        self.log_observe();
        self.log.push(Event::SpeedRef(w));
        self.sim.set_speed_ref(w);
    }

    /// Overrides the load torque [N·m] (see [`Test1Sim::set_load_torque`]).
    pub fn set_load_torque(&mut self, t: Option<f64>) {
        self.log_observe();
        self.log.push(Event::Load(t));
        self.sim.set_load_torque(t);
    }

    /// Switches the trace off (see [`Test1Sim::set_trace_off`]).
    pub fn set_trace_off(&mut self) {
        self.log_observe();
        self.log.push(Event::TraceOff);
        self.sim.set_trace_off();
    }

    /// Consumes the wrapper, returning the simulation (a pending first half-step, if any, stays
    /// done: use only between whole steps).
    pub fn into_sim(self) -> Test1Sim {
        self.sim
    }

    /// Rebuilds the state reached by `events` from a fresh simulation `sim` (bit-exact: the
    /// engine is deterministic).
    pub fn replay(sim: Test1Sim, events: &[Event]) -> Result<Self> {
        let mut x = Self::new(sim);
        for e in events {
            match *e {
                Event::Observe => {
                    x.observe()?;
                }
                Event::Act(a) => x.act(a)?,
                Event::Act2(_) | Event::Steering(_) => {
                    return Err(config_err("snapshot", "a Test 2 input in a Test 1 log"));
                }
                Event::SpeedRef(w) => x.set_speed_ref(w),
                Event::Load(t) => x.set_load_torque(t),
                Event::TraceOff => x.set_trace_off(),
                Event::Step => {
                    if x.pending.is_some() {
                        return Err(config_err("snapshot", "a whole step inside a split one"));
                    }
                    x.log.push(Event::Step);
                    x.sim.step()?;
                }
            }
        }
        Ok(x)
    }
}

/// Test 2's observation at t_k (per motor in wheel order M1..M4, per inverter A, B).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Test2Obs {
    /// Time t_k [s].
    pub t_s: f64,
    /// Vehicle longitudinal speed v_x [m/s].
    pub vx_m_s: f64,
    /// Vehicle speed reference v* [m/s].
    pub v_ref_m_s: f64,
    /// Steering angle δ [rad].
    pub steering_rad: f64,
    /// True motor-shaft speeds [rad/s].
    pub speed_mech_rad_s: [f64; 4],
    /// Sampled stator currents i_α, i_β [A].
    pub i_alpha_a: [f64; 4],
    /// See `i_alpha_a`.
    pub i_beta_a: [f64; 4],
    /// True stator flux magnitudes |ψ_s| [Wb].
    pub flux_wb: [f64; 4],
    /// True air-gap torques [N·m].
    pub torque_nm: [f64; 4],
    /// Motor-shaft speed reference per inverter [rad/s].
    pub speed_ref_rad_s: [f64; 2],
    /// Master of each inverter (0: front, 1: rear machine of the pair).
    pub master: [f64; 2],
    /// T* per inverter [N·m].
    pub torque_ref_nm: [f64; 2],
    /// ψ* per inverter [Wb].
    pub flux_ref_wb: [f64; 2],
    /// The master's estimated torque T̂ [N·m].
    pub torque_est_nm: [f64; 2],
    /// The master's estimated |ψ̂| [Wb].
    pub flux_est_wb: [f64; 2],
    /// Sector 1..=6 of the master's estimated flux angle.
    pub sector: [f64; 2],
    /// The built-in decision of each inverter (0..=7).
    pub builtin_switch: [f64; 2],
}

/// Names of [`Test2Obs::to_vec`]'s entries, in order.
pub const TEST2_OBS_NAMES: [&str; 40] = [
    "t_s",
    "vx_m_s",
    "v_ref_m_s",
    "steering_rad",
    "speed_mech_rad_s.1",
    "speed_mech_rad_s.2",
    "speed_mech_rad_s.3",
    "speed_mech_rad_s.4",
    "i_alpha_a.1",
    "i_alpha_a.2",
    "i_alpha_a.3",
    "i_alpha_a.4",
    "i_beta_a.1",
    "i_beta_a.2",
    "i_beta_a.3",
    "i_beta_a.4",
    "flux_wb.1",
    "flux_wb.2",
    "flux_wb.3",
    "flux_wb.4",
    "torque_nm.1",
    "torque_nm.2",
    "torque_nm.3",
    "torque_nm.4",
    "speed_ref_rad_s.a",
    "speed_ref_rad_s.b",
    "master.a",
    "master.b",
    "torque_ref_nm.a",
    "torque_ref_nm.b",
    "flux_ref_wb.a",
    "flux_ref_wb.b",
    "torque_est_nm.a",
    "torque_est_nm.b",
    "flux_est_wb.a",
    "flux_est_wb.b",
    "sector.a",
    "sector.b",
    "builtin_switch.a",
    "builtin_switch.b",
];

impl Test2Obs {
    fn of(sim: &Test2Sim, p: &Pending2) -> Self {
        let x = sim.state();
        let m = sim.machine();
        let mut o = Self {
            t_s: p.t,
            vx_m_s: x.vehicle.vx,
            v_ref_m_s: p.v_ref,
            steering_rad: p.delta,
            speed_ref_rad_s: p.motor_ref,
            ..Self::default()
        };
        for i in 0..4 {
            o.speed_mech_rad_s[i] = sim.params().motor_speed_mech(x.vehicle.wheel_speed[i]);
            o.i_alpha_a[i] = p.i_ab[i].alpha;
            o.i_beta_a[i] = p.i_ab[i].beta;
            o.flux_wb[i] = p.psi_ab[i].norm();
            o.torque_nm[i] = m.torque(x.motors[i].psi);
        }
        for s in 0..2 {
            let out = &p.outs[s];
            let e = &out.estimate[out.master];
            o.master[s] = out.master as f64;
            o.torque_ref_nm[s] = out.torque_ref;
            o.flux_ref_wb[s] = out.flux_ref;
            o.torque_est_nm[s] = e.torque;
            o.flux_est_wb[s] = e.magnitude;
            o.sector[s] = dtc::sector::sector(e.angle) as f64;
            o.builtin_switch[s] = out.switch.0 as f64;
        }
        o
    }

    /// The entries in the order of [`TEST2_OBS_NAMES`].
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = vec![self.t_s, self.vx_m_s, self.v_ref_m_s, self.steering_rad];
        for a in [&self.speed_mech_rad_s, &self.i_alpha_a, &self.i_beta_a, &self.flux_wb, &self.torque_nm] {
            v.extend_from_slice(a);
        }
        for a in [
            &self.speed_ref_rad_s,
            &self.master,
            &self.torque_ref_nm,
            &self.flux_ref_wb,
            &self.torque_est_nm,
            &self.flux_est_wb,
            &self.sector,
            &self.builtin_switch,
        ] {
            v.extend_from_slice(a);
        }
        v
    }
}

/// Test 2 under external control: one switch state per inverter. `Clone` is the snapshot.
#[derive(Clone)]
pub struct ExternalTest2 {
    sim: Test2Sim,
    pending: Option<Pending2>,
    obs: Test2Obs,
    log: EventLog,
    /// As in [`ExternalTest1`].
    observe_logged: bool,
}

impl ExternalTest2 {
    /// Wraps a simulation.
    pub fn new(sim: Test2Sim) -> Self {
        Self { sim, pending: None, obs: Test2Obs::default(), log: EventLog::default(), observe_logged: false }
    }
    /// The simulation.
    pub fn sim(&self) -> &Test2Sim {
        &self.sim
    }
    /// The inputs since [`Self::new`].
    pub fn log(&self) -> &EventLog {
        &self.log
    }
    /// True when the scenario's last step was taken.
    pub fn done(&self) -> bool {
        self.pending.is_none() && self.sim.step_index() >= self.sim.steps_total()
    }
    /// The observation at t_k.
    pub fn observe(&mut self) -> Result<&Test2Obs> {
        if self.pending.is_none() {
            let p = self.sim.control()?;
            self.obs = Test2Obs::of(&self.sim, &p);
            self.pending = Some(p);
        }
        Ok(&self.obs)
    }
    /// Applies one action to the two inverters (A, B) (`None`: the built-in decisions).
    pub fn act(&mut self, actions: Option<Action2>) -> Result<()> {
        self.observe()?;
        let p = self.pending.take().expect("observed above");
        self.log.push(Event::Act2(actions));
        self.observe_logged = false;
        self.sim.actuate(p, actions)
    }
    fn log_observe(&mut self) {
        if self.pending.is_some() && !self.observe_logged {
            self.log.push(Event::Observe);
            self.observe_logged = true;
        }
    }
    /// [`Self::act`] then [`Self::observe`].
    pub fn step(&mut self, actions: Option<Action2>) -> Result<&Test2Obs> {
        self.act(actions)?;
        self.observe()
    }
    /// Overrides v* [m/s] (see [`Test2Sim::set_speed_ref`]).
    pub fn set_speed_ref(&mut self, v: Option<f64>) {
        self.log_observe();
        self.log.push(Event::SpeedRef(v));
        self.sim.set_speed_ref(v);
    }
    /// Overrides δ [rad] (see [`Test2Sim::set_steering`]).
    pub fn set_steering(&mut self, d: Option<f64>) {
        self.log_observe();
        self.log.push(Event::Steering(d));
        self.sim.set_steering(d);
    }
    /// Switches the trace off.
    pub fn set_trace_off(&mut self) {
        self.log_observe();
        self.log.push(Event::TraceOff);
        self.sim.set_trace_off();
    }
    /// Consumes the wrapper, returning the simulation.
    pub fn into_sim(self) -> Test2Sim {
        self.sim
    }
    /// Rebuilds the state reached by `events` from a fresh `sim`.
    pub fn replay(sim: Test2Sim, events: &[Event]) -> Result<Self> {
        let mut x = Self::new(sim);
        for e in events {
            match *e {
                Event::Observe => {
                    x.observe()?;
                }
                Event::Act2(a) => x.act(a)?,
                Event::Act(_) | Event::Load(_) => {
                    return Err(config_err("snapshot", "a Test 1 input in a Test 2 log"));
                }
                Event::SpeedRef(v) => x.set_speed_ref(v),
                Event::Steering(d) => x.set_steering(d),
                Event::TraceOff => x.set_trace_off(),
                Event::Step => {
                    if x.pending.is_some() {
                        return Err(config_err("snapshot", "a whole step inside a split one"));
                    }
                    x.log.push(Event::Step);
                    x.sim.step()?;
                }
            }
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests;
