//! Test 1: one motor on the bench, closed speed loop (spec motor-control §8.1).
//!
//! One control step follows spec §3.7: sample i(k) → estimator with v(k−1) → speed loop every
//! N_ω → MTPA → selector → S(k) held over [k, k+1] while the plant takes N_sub RK4 sub-steps.
//! Metrics are taken on the sub-step grid (§8.2); the trace is sampled at control instants.

use crate::config::{ControllerKind, Precision, SpeedSource, Test1Config};
use crate::error::{EngineError, Result};
use crate::integrator::Scheme;
use crate::metrics::{ObserverAcc, SpeedTracker, WindowAcc};
use crate::noise::Gaussian;
use crate::precision::{ControlLink, HostF32};
use crate::trace::{Signal, Trace, TraceRow};
use dtc::dtnc::{NeuralSelector, Selector};
use dtc::{DriveController, DriveInputs, DriveOutput, DriveSettings, HysteresisTable};
use observer::Mras;
use pmsm::nonideal::{NonIdealInverter, PlantEnergy, Schedule};
use pmsm::{AlphaBeta, Machine, MachineState, PwmDuties, SwitchState, rk4_step};

crate::trace_row! {
    /// One Test 1 trace row (sampled at control instants, before the step's integration).
    pub struct Test1Row {
        t_s: "s" on "/motor",
        speed_mech_rad_s: "rad/s" on "/motor",
        speed_ref_rad_s: "rad/s" on "/control",
        speed_filtered_rad_s: "rad/s" on "/control",
        torque_nm: "N*m" on "/motor",
        torque_ref_nm: "N*m" on "/control",
        torque_est_nm: "N*m" on "/control",
        load_torque_nm: "N*m" on "/motor",
        flux_wb: "Wb" on "/motor",
        flux_ref_wb: "Wb" on "/control",
        flux_est_wb: "Wb" on "/control",
        psi_alpha_wb: "Wb" on "/motor",
        psi_beta_wb: "Wb" on "/motor",
        psi_alpha_est_wb: "Wb" on "/control",
        psi_beta_est_wb: "Wb" on "/control",
        i_alpha_a: "A" on "/motor",
        i_beta_a: "A" on "/motor",
        i_a_a: "A" on "/motor",
        i_b_a: "A" on "/motor",
        i_c_a: "A" on "/motor",
        i_d_a: "A" on "/motor",
        i_q_a: "A" on "/motor",
        theta_elec_rad: "rad" on "/motor",
        speed_est_rad_s: "rad/s" on "/observer",
        theta_elec_est_rad: "rad" on "/observer",
        s_a: "1" on "/inverter",
        s_b: "1" on "/inverter",
        s_c: "1" on "/inverter",
        v_alpha_v: "V" on "/inverter",
        v_beta_v: "V" on "/inverter",
        i_dc_a: "A" on "/inverter",
    }
}

/// Signals of the Test 1 trace, in the column order of [`Test1Row`].
pub const SIGNALS: &[Signal] = &Test1Row::SIGNALS;

pub use crate::metrics::{ObserverSummary, Test1Metrics, Windows};

/// A Test-1 simulation that can be stepped (Python `Simulation`) or run to the end.
///
/// `Clone` is the exact snapshot of the whole state (plant, controller, observer, noise source,
/// metric accumulators, trace and its running digest), see [`crate::external`].
#[derive(Clone)]
pub struct Test1Sim {
    cfg: Test1Config,
    machine: Machine,
    x: MachineState,
    ctrl: DriveController<f64, Selector<f64>>,
    last_out: DriveOutput<f64>,
    mras: Mras<f64>,
    noise: Gaussian,
    k: u64,
    n_end: u64,
    k_load_step: u64,
    ts: f64,
    h: f64,
    s_prev: SwitchState,
    s_pending: SwitchState,
    v_prev: AlphaBeta<f64>,
    speed_override: Option<f64>,
    load_override: Option<f64>,
    trace: Trace,
    pre: WindowAcc,
    post: WindowAcc,
    speed: SpeedTracker,
    obs_pre: ObserverAcc,
    obs_post: ObserverAcc,
    obs_max_after_50ms: f64,
    i_limit: f64,
    /// The f32 controller (host or target) in place of `mras` + `ctrl`, if any.
    link: Option<Box<dyn ControlLink>>,
    /// The non-ideal inverter (`[inverter]` dead time / drops), `None` for the ideal one.
    nonideal: Option<NonIdealInverter>,
    /// Its energy accumulators since t = 0, the leg levels at the last period end and the dead
    /// intervals carried into the next period [s].
    nonideal_energy: PlantEnergy,
    gate_end: SwitchState,
    dead_carry: [f64; 3],
}

/// What the first half of a control step ([`Test1Sim::control`]) hands to the second.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pending {
    pub(crate) k: u64,
    pub(crate) t: f64,
    /// The plant sampled at t_k.
    pub(crate) o: pmsm::MachineOutputs,
    pub(crate) speed_ref: f64,
    /// The controller's decision and internals at t_k.
    pub(crate) out: DriveOutput<f64>,
    pub(crate) est_speed: f64,
    pub(crate) est_theta: f64,
    /// The measured current i_αβ(k) [A] (noise included).
    pub(crate) i_meas: AlphaBeta<f64>,
    /// (sin, cos) of the sampled θ_e,k (the `fast` scheme rotates the period's voltage by it).
    pub(crate) sc: (f64, f64),
}

/// Rounds a time to a whole number of periods.
fn ticks(t: f64, period: f64) -> u64 {
    let n = t / period;
    if n <= 0.0 { 0 } else { (n + 0.5) as u64 }
}

impl Test1Sim {
    /// Validates the config and builds the simulation at t = 0 (networks: the committed ones).
    pub fn new(cfg: Test1Config) -> Result<Self> {
        Self::with_network(cfg, None)
    }

    /// As [`Self::new`], with the weights for `dtnc`/`ann_pwm` given (e.g. from `--model FILE` or
    /// trained elsewhere); `None` takes the committed model named by `control.dtnc_model`.
    pub fn with_network(cfg: Test1Config, net: Option<nn::AnyMlp<f64>>) -> Result<Self> {
        cfg.validate()?;
        let link: Option<Box<dyn ControlLink>> = match cfg.control.precision {
            Precision::F64 => None,
            Precision::F32 => Some(Box::new(HostF32::new(&cfg, net)?)),
        };
        Self::with_link(cfg, net, link)
    }

    /// As [`Self::with_network`] with the controller decisions taken from `link` (an f32
    /// controller on the host or on a target, [`crate::precision`]) when it is `Some`; the f64
    /// controller is still built (and left idle) then.
    pub fn with_link(
        cfg: Test1Config,
        net: Option<nn::AnyMlp<f64>>,
        link: Option<Box<dyn ControlLink>>,
    ) -> Result<Self> {
        cfg.validate()?;
        let machine = Machine::new(cfg.motor, cfg.mechanics)?;
        let c = &cfg.control;
        let ms = c.model_scale;
        let model_params = cfg.motor.scaled(ms.rs, ms.ld, ms.lq, ms.flux_pm);
        let theta_e0 = cfg.motor.p() * cfg.scenario.theta_mech0_rad;
        let settings = DriveSettings {
            flux_cap_v_dc: c.flux_cap.then_some(cfg.inverter.v_dc_v),
            theta_elec0: pmsm::math::wrap_2pi(theta_e0),
            ..DriveSettings::from_motor(
                &model_params,
                c.control_period_s,
                c.speed_divider,
                c.flux_estimator,
                c.smc,
            )
        };
        let selector = match c.controller {
            ControllerKind::Dtc => {
                Selector::Table(HysteresisTable::new(c.flux_band_wb, c.torque_band_nm, c.zero_vector))
            }
            ControllerKind::Dtnc | ControllerKind::AnnPwm => {
                let net = match net {
                    Some(n) => n,
                    None => crate::models::committed(c.dtnc_model)?,
                };
                Selector::Neural(NeuralSelector::new(net))
            }
        };
        let ts = c.control_period_s;
        let h = ts / cfg.integrator.substeps(c.n_sub) as f64;
        let s = &cfg.scenario;
        let ramp_end = ramp_end_time(&s.profile, s.speed_ref_rad_s);
        let mras = Mras::new(cfg.observer.params(&model_params, ts, pmsm::math::wrap_2pi(theta_e0)))?;
        Ok(Self {
            x: machine.initial_state(0.0, s.theta_mech0_rad),
            machine,
            ctrl: DriveController::new(&settings, selector),
            last_out: DriveOutput::default(),
            mras,
            noise: Gaussian::new(cfg.sensors.seed),
            k: 0,
            n_end: ticks(s.t_end_s, ts),
            k_load_step: ticks(s.load_step_s, ts),
            ts,
            h,
            s_prev: SwitchState::V0,
            s_pending: SwitchState::V0,
            v_prev: AlphaBeta::ZERO,
            speed_override: None,
            load_override: None,
            trace: Trace::new(SIGNALS.to_vec(), cfg.output.decimation),
            pre: WindowAcc::new(s.window_pre_s[0], s.window_pre_s[1]),
            post: WindowAcc::new(s.window_post_s[0], s.window_post_s[1]),
            speed: SpeedTracker::new(s.speed_ref_rad_s, ticks(s.load_step_s, ts) as f64 * ts, ramp_end, h),
            obs_pre: ObserverAcc::default(),
            obs_post: ObserverAcc::default(),
            obs_max_after_50ms: 0.0,
            i_limit: 20.0 * cfg.motor.i_max_a,
            link,
            nonideal: if cfg.inverter.is_ideal() {
                None
            } else {
                Some(NonIdealInverter::new(&cfg.inverter)?)
            },
            nonideal_energy: PlantEnergy::default(),
            gate_end: SwitchState::V0,
            dead_carry: [0.0; 3],
            cfg,
        })
    }

    /// The config in force.
    pub fn config(&self) -> &Test1Config {
        &self.cfg
    }
    /// Control steps taken.
    pub fn step_index(&self) -> u64 {
        self.k
    }
    /// Steps of the full scenario.
    pub fn steps_total(&self) -> u64 {
        self.n_end
    }
    /// Simulated time [s].
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.ts
    }
    /// Plant state.
    pub fn plant_state(&self) -> &MachineState {
        &self.x
    }
    /// The machine model.
    pub fn machine(&self) -> &Machine {
        &self.machine
    }
    /// Overrides the speed target Ω* [rad/s] from now on (None: back to the scenario profile).
    pub fn set_speed_ref(&mut self, w: Option<f64>) {
        self.speed_override = w;
    }
    /// Overrides the load torque [N·m] from now on (None: back to the scenario timeline).
    pub fn set_load_torque(&mut self, t: Option<f64>) {
        self.load_override = t;
    }
    /// The controller's last decision (errors, references, estimate) — the DTNC data set logs it.
    pub fn last_decision(&self) -> &DriveOutput<f64> {
        &self.last_out
    }
    /// Comparator states (c_ψ, c_T) of the conventional table, if in use (f64 controller only).
    pub fn comparator_states(&self) -> Option<(u8, i8)> {
        self.link.is_none().then(|| self.ctrl.selector().comparator_states()).flatten()
    }

    /// Energy accumulators of the non-ideal inverter since t = 0 (DC link, inverter loss, copper,
    /// air gap) [J], `None` with the ideal inverter (module `pmsm::nonideal`).
    pub fn inverter_energy(&self) -> Option<&PlantEnergy> {
        self.nonideal.is_some().then_some(&self.nonideal_energy)
    }

    /// The trace so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// The switch state S(k−1) and voltage v(k−1) [V] applied over the last period.
    pub fn applied(&self) -> (SwitchState, AlphaBeta<f64>) {
        (self.s_prev, self.v_prev)
    }

    /// Load torque [N·m] at control step `k` (scenario timeline or override).
    pub fn load_at(&self, k: u64) -> f64 {
        if let Some(t) = self.load_override {
            return t;
        }
        let s = &self.cfg.scenario;
        if k >= self.k_load_step { s.load_final_nm } else { s.load_initial_nm }
    }

    fn speed_ref_at(&self, t: f64) -> (f64, f64) {
        match self.speed_override {
            Some(w) => (w, 0.0),
            None => self.cfg.scenario.profile.at(t, self.cfg.scenario.speed_ref_rad_s),
        }
    }

    /// Stops recording the trace (rows are neither kept nor hashed; the digest reads `""`). For
    /// external control loops that only need the state; call before the first step.
    pub fn set_trace_off(&mut self) {
        self.trace = Trace::disabled(SIGNALS.to_vec());
    }

    /// Advances one control period.
    pub fn step(&mut self) -> Result<()> {
        let p = self.control()?;
        self.actuate(p, None)
    }

    /// First half of a control step (spec §3.7 steps 1–6): samples i(k), runs the observer and
    /// the controller, and returns what the second half needs. The plant is not touched.
    pub(crate) fn control(&mut self) -> Result<Pending> {
        let k = self.k;
        let t = k as f64 * self.ts;
        let (o, sc) = self.machine.outputs_and_angle(&self.x);
        let (speed_ref, accel_ref) = self.speed_ref_at(t);
        // 1. Sample i(k), with the optional seeded sensor noise on phases a and b (i_c = −i_a − i_b).
        let sigma = self.cfg.sensors.current_noise_std_a;
        let i_meas = if sigma > 0.0 {
            let abc = o.i_ab.to_abc();
            let (na, nb) = (sigma * self.noise.sample(), sigma * self.noise.sample());
            let (a, b) = (abc.a + na, abc.b + nb);
            pmsm::Abc { a, b, c: -a - b }.to_alpha_beta()
        } else {
            o.i_ab
        };
        let (est_speed, est_theta, out) = match self.link.as_mut() {
            None => {
                // 3. MRAS update with v(k−1) (order with the estimator is immaterial: neither uses
                // the other).
                let est = self.mras.update(i_meas, self.v_prev);
                let (theta, speed) = match self.cfg.control.speed_source {
                    SpeedSource::Encoder => (o.theta_elec, o.speed_mech),
                    SpeedSource::Mras => (est.theta_elec, est.speed_mech),
                };
                let inp = DriveInputs {
                    i_ab: i_meas,
                    v_prev: self.v_prev,
                    theta_elec: theta,
                    speed_mech: speed,
                    speed_ref,
                    accel_ref,
                    speed_elec: self.machine.motor.p() * speed,
                };
                (est.speed_mech, est.theta_elec, self.ctrl.update(&inp))
            }
            Some(link) => {
                let v_dc = self.cfg.inverter.v_dc_v;
                let enc = (o.theta_elec, o.speed_mech);
                let s = crate::precision::sample(i_meas, v_dc, (speed_ref, accel_ref), enc, self.s_prev);
                let d = link.step(&s)?;
                (d.speed_est as f64, d.theta_est as f64, crate::precision::drive_output(&d))
            }
        };
        let e_speed = est_speed - o.speed_mech;
        let e_theta = pmsm::math::wrap_pi(est_theta - o.theta_elec);
        if self.pre.contains(t) {
            self.obs_pre.push(e_speed, e_theta);
        }
        if self.post.contains(t) {
            self.obs_post.push(e_speed, e_theta);
        }
        if t >= 0.05 {
            self.obs_max_after_50ms = self.obs_max_after_50ms.max(e_speed.abs());
        }
        self.last_out = out;
        Ok(Pending { k, t, o, speed_ref, out, est_speed, est_theta, i_meas, sc })
    }

    /// Second half of a control step: applies the controller's decision, or `action` in its
    /// place ([`crate::external`]), records the trace row and integrates the plant over [k, k+1].
    pub(crate) fn actuate(&mut self, p: Pending, action: Option<crate::external::Action>) -> Result<()> {
        let Pending { k, t, o, speed_ref, out, est_speed, est_theta, sc, .. } = p;
        let chosen = crate::external::chosen_switch(action, out.switch);
        let s_now = if self.cfg.control.delay_one_sample {
            core::mem::replace(&mut self.s_pending, chosen)
        } else {
            chosen
        };
        if action.is_some() {
            self.ctrl.set_last_choice(chosen);
        }
        let v_dc = self.cfg.inverter.v_dc_v;
        let duties = match self.cfg.control.controller {
            ControllerKind::AnnPwm => self.ctrl.selector().duties().map(PwmDuties),
            _ => None,
        };
        let duties = crate::external::chosen_duties(action, duties);
        // Voltage over the period: the switch state's, or the period average of the PWM legs.
        let v = match duties {
            Some(d) => d.average_voltage(v_dc),
            None => s_now.voltage(v_dc),
        };
        let load = self.load_at(k);
        let i_abc = o.i_ab.to_abc();
        let row = Test1Row {
            t_s: t,
            speed_mech_rad_s: o.speed_mech,
            speed_ref_rad_s: speed_ref,
            speed_filtered_rad_s: out.smc.speed_filtered,
            torque_nm: o.torque,
            torque_ref_nm: out.torque_ref,
            torque_est_nm: out.estimate.torque,
            load_torque_nm: load,
            flux_wb: o.psi_ab.norm(),
            flux_ref_wb: out.flux_ref,
            flux_est_wb: out.estimate.magnitude,
            psi_alpha_wb: o.psi_ab.alpha,
            psi_beta_wb: o.psi_ab.beta,
            psi_alpha_est_wb: out.estimate.psi.alpha,
            psi_beta_est_wb: out.estimate.psi.beta,
            i_alpha_a: o.i_ab.alpha,
            i_beta_a: o.i_ab.beta,
            i_a_a: i_abc.a,
            i_b_a: i_abc.b,
            i_c_a: i_abc.c,
            i_d_a: o.i_dq.d,
            i_q_a: o.i_dq.q,
            theta_elec_rad: o.theta_elec,
            speed_est_rad_s: est_speed,
            theta_elec_est_rad: est_theta,
            s_a: duties.map_or(s_now.a() as u8 as f64, |d| d.0[0]),
            s_b: duties.map_or(s_now.b() as u8 as f64, |d| d.0[1]),
            s_c: duties.map_or(s_now.c() as u8 as f64, |d| d.0[2]),
            v_alpha_v: v.alpha,
            v_beta_v: v.beta,
            i_dc_a: duties.map_or(s_now.dc_current(i_abc), |d| d.average_dc_current(i_abc)),
        };
        let mut cols = [0.0; Test1Row::LEN];
        row.write(&mut cols);
        self.trace.record(k * (self.ts * 1e9 + 0.5) as u64, &cols);
        // Leg changes at this control instant count in the window that contains it; a PWM leg with
        // 0 < d < 1 changes twice per period.
        let changes = match duties {
            Some(d) => d.leg_changes() as u64,
            None => self.s_prev.leg_changes(s_now) as u64,
        };
        for w in [&mut self.pre, &mut self.post] {
            if w.contains(t) {
                w.leg_changes += changes;
            }
        }
        // Plant: N_sub RK4 sub-steps with the voltage held (ZOH), load sampled per sub-step.
        let n_sub = self.cfg.integrator.substeps(self.cfg.control.n_sub) as u64;
        let m = self.machine;
        if let Some(inv) = self.nonideal {
            // Dead time / drops: sub-steps cut at the commanded edges and dead-interval ends, every
            // RK4 stage with its own sin/cos (either scheme), the trace keeps the commanded voltage.
            let plan = match duties {
                Some(d) => Schedule::pwm(self.gate_end, d, self.dead_carry, self.ts, inv.dead_time),
                None => Schedule::held(self.s_prev, s_now, self.dead_carry, self.ts, inv.dead_time),
            };
            let mut e = PlantEnergy { x: self.x, ..self.nonideal_energy };
            for j in 0..n_sub {
                e = pmsm::nonideal::substep(&m, &inv, &e, &plan, j as f64 * self.h, self.h, load);
                self.x = e.x;
                self.on_substep((k * n_sub + j + 1) as f64 * self.h);
            }
            self.nonideal_energy = e;
            self.gate_end = plan.end_levels();
            self.dead_carry = plan.carry_out();
            return self.end_step(s_now, v);
        }
        if duties.is_none() && self.cfg.integrator.scheme == Scheme::Fast {
            // `fast`: the sample's sin/cos of θ_e,k, every stage rotated by angle addition.
            let v0 = m.period_voltage(v, sc);
            let theta0 = self.x.theta_mech;
            let mut local = MachineState { theta_mech: 0.0, ..self.x };
            for j in 0..n_sub {
                local = m.substep_rotating(&local, v0, load, self.h);
                self.x = MachineState { theta_mech: theta0 + local.theta_mech, ..local };
                self.on_substep((k * n_sub + j + 1) as f64 * self.h);
            }
            return self.end_step(s_now, v);
        }
        for j in 0..n_sub {
            let n = k * n_sub + j;
            let t0 = n as f64 * self.h;
            match duties {
                None => self.x = rk4_step(&self.x, t0, self.h, |_, s| m.derivative(s, v, load)),
                Some(d) => {
                    self.x = pwm_substep(&m, &self.x, d, v_dc, j as f64 * self.h, self.h, self.ts, load)
                }
            }
            let t1 = (n + 1) as f64 * self.h;
            self.on_substep(t1);
        }
        self.end_step(s_now, v)
    }

    /// Closes a control period: the applied state and voltage become the previous ones.
    fn end_step(&mut self, s_now: SwitchState, v: AlphaBeta<f64>) -> Result<()> {
        self.s_prev = s_now;
        self.v_prev = v;
        self.k += 1;
        self.check_divergence()
    }

    #[inline]
    fn on_substep(&mut self, t: f64) {
        let speed = self.x.speed_mech;
        self.speed.push(t, speed);
        if !(self.pre.contains(t) || self.post.contains(t)) {
            return;
        }
        let (w_ref, _) = self.speed_ref_at(t);
        let psi = self.x.psi;
        let i = self.machine.current_dq(psi);
        let torque = self.machine.torque(psi);
        for w in [&mut self.pre, &mut self.post] {
            if w.contains(t) {
                w.speed.push(speed);
                w.speed_err.push(w_ref - speed);
                w.torque.push(torque);
                w.flux.push(psi.norm());
                w.current_sq.push(i.d * i.d + i.q * i.q);
            }
        }
    }

    fn check_divergence(&self) -> Result<()> {
        let x = &self.x;
        let i = self.machine.current_dq(x.psi);
        let bad = if !(x.psi.d.is_finite() && x.psi.q.is_finite() && x.speed_mech.is_finite()) {
            Some("non-finite plant state".to_string())
        } else if i.norm() > self.i_limit {
            Some(format!("stator current {:.1} A exceeds 20 x i_max_a", i.norm()))
        } else if x.speed_mech.abs() > 100.0 * self.cfg.scenario.speed_ref_rad_s.abs().max(10.0) {
            Some(format!("speed {:.1} rad/s runaway", x.speed_mech))
        } else {
            None
        };
        match bad {
            None => Ok(()),
            Some(detail) => Err(EngineError::Diverged { t_s: self.time_s(), step: self.k, detail }),
        }
    }

    /// Metrics of the run so far.
    pub fn metrics(&self) -> Test1Metrics {
        Test1Metrics {
            scenario: "test1",
            controller: self.cfg.control.controller,
            speed_source: self.cfg.control.speed_source,
            control_period_s: self.ts,
            t_end_s: self.cfg.scenario.t_end_s,
            trace_sha256: self.trace.digest(),
            speed: self.speed.summary(),
            windows: Windows { pre: self.pre.summary(), post: self.post.summary() },
            observer: ObserverSummary {
                pre: self.obs_pre.summary(),
                post: self.obs_post.summary(),
                speed_error_max_after_50ms_rad_s: self.obs_max_after_50ms,
            },
        }
    }

    /// Consumes the simulation, returning metrics and trace.
    pub fn finish(self) -> (Test1Metrics, Trace) {
        let m = self.metrics();
        (m, self.trace)
    }
}

/// One plant sub-step [τ₀, τ₀ + h] of a period with centre-aligned PWM legs: RK4 over each
/// constant-switch-state segment of [`PwmDuties::segments`] (spec motor-control §7.4(3)).
#[allow(clippy::too_many_arguments)]
fn pwm_substep(
    m: &Machine,
    x: &MachineState,
    d: PwmDuties,
    v_dc: f64,
    tau0: f64,
    h: f64,
    ts: f64,
    load: f64,
) -> MachineState {
    let mut x = *x;
    for seg in d.segments(ts, tau0, h) {
        let v = seg.state.voltage(v_dc);
        x = rk4_step(&x, seg.start, seg.len, |_, s| m.derivative(s, v, load));
    }
    x
}

/// Time at which the reference profile reaches its target [s].
pub fn ramp_end_time(p: &dtc::SpeedProfile, target: f64) -> f64 {
    let w = target.abs();
    match *p {
        dtc::SpeedProfile::Step => 0.0,
        dtc::SpeedProfile::Ramp { accel_rad_s2 } => w / accel_rad_s2,
        dtc::SpeedProfile::SCurve { accel_rad_s2, jerk_rad_s3 } => {
            let a_p = accel_rad_s2.min(pmsm::Real::sqrt(w * jerk_rad_s3));
            let tj = a_p / jerk_rad_s3;
            2.0 * tj + (w / a_p - tj).max(0.0)
        }
    }
}

/// Runs Test 1 to the end.
pub fn run(cfg: Test1Config) -> Result<(Test1Metrics, Trace)> {
    run_with_network(cfg, None)
}

/// Runs Test 1 to the end with given DTNC weights.
pub fn run_with_network(cfg: Test1Config, net: Option<nn::AnyMlp<f64>>) -> Result<(Test1Metrics, Trace)> {
    let mut sim = Test1Sim::with_network(cfg, net)?;
    crate::stepper::Stepper::run_to_end(&mut sim)?;
    Ok(sim.finish())
}

impl crate::stepper::Stepper for Test1Sim {
    const SCENARIO: &'static str = "test1";
    type Metrics = Test1Metrics;
    fn step(&mut self) -> Result<()> {
        Test1Sim::step(self)
    }
    fn step_index(&self) -> u64 {
        Test1Sim::step_index(self)
    }
    fn steps_total(&self) -> u64 {
        Test1Sim::steps_total(self)
    }
    fn time_s(&self) -> f64 {
        Test1Sim::time_s(self)
    }
    fn trace(&self) -> &Trace {
        Test1Sim::trace(self)
    }
    fn metrics_so_far(&self) -> Self::Metrics {
        self.metrics()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pmsm::{MechParams, MotorParams};

    #[test]
    fn pwm_substeps_split_exactly_at_the_switching_instants() {
        let m = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
        let x0 = m.initial_state(300.0, 0.2);
        let (ts, h, vdc) = (20e-6, 5e-6, 400.0);
        let step = |x: MachineState, s: SwitchState, dt: f64| {
            rk4_step(&x, 0.0, dt, |_, y| m.derivative(y, s.voltage(vdc), 3.0))
        };
        // d_a = 0.3: leg a high on [0.35 T_s, 0.65 T_s) = [7 µs, 13 µs): cuts inside sub-steps 1 and 2.
        let d = PwmDuties([0.3, 0.0, 0.0]);
        let mut x = x0;
        for j in 0..4 {
            x = pwm_substep(&m, &x, d, vdc, j as f64 * h, h, ts, 3.0);
        }
        let mut y = step(x0, SwitchState::V0, h);
        y = step(y, SwitchState::V0, 2e-6);
        y = step(y, SwitchState::V1, 3e-6);
        y = step(y, SwitchState::V1, 3e-6);
        y = step(y, SwitchState::V0, 2e-6);
        y = step(y, SwitchState::V0, h);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        assert!(
            close(x.psi.d, y.psi.d) && close(x.psi.q, y.psi.q) && close(x.speed_mech, y.speed_mech),
            "{x:?} {y:?}"
        );
        // Full duty on one leg is the plain active vector.
        let mut x = x0;
        let mut z = x0;
        for j in 0..4 {
            x = pwm_substep(&m, &x, PwmDuties([1.0, 1.0, 0.0]), vdc, j as f64 * h, h, ts, 3.0);
            z = step(z, SwitchState::V2, h);
        }
        assert_eq!(x, z);
    }
}
