//! Test 1: one motor on the bench, closed speed loop (spec motor-control §8.1).
//!
//! One control step follows spec §3.7: sample i(k) → estimator with v(k−1) → speed loop every
//! N_ω → MTPA → selector → S(k) held over [k, k+1] while the plant takes N_sub RK4 sub-steps
//! (or RK6 ones, `integrator.method`).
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
use pmsm::fluxmap::FluxMap;
use pmsm::nonideal::{NonIdealInverter, PlantEnergy, Schedule};
use pmsm::{AlphaBeta, Dq, Machine, MachineState, Magnetics, PwmDuties, SwitchState, rk4_step};
use std::sync::Arc;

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
    /// The controller's reconstruction of v(k−1) [V]: `v_prev` plus the dead-time compensation
    /// (`control.dead_time_compensation_s`; equal to `v_prev` while it is 0).
    v_prev_ctrl: AlphaBeta<f64>,
    speed_override: Option<f64>,
    load_override: Option<f64>,
    trace: Trace,
    pre: WindowAcc,
    post: WindowAcc,
    speed: SpeedTracker,
    obs_pre: ObserverAcc,
    obs_post: ObserverAcc,
    obs_max_after_50ms: f64,
    /// Accumulate the scenario metrics (windows, speed tracker, observer errors; default true).
    metrics_on: bool,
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
    /// The plant's flux map (`[motor] model = "flux_map"`), `None` for constant inductances.
    flux_map: Option<Arc<FluxMap>>,
    /// A warning from loading the flux map (reciprocity), if any.
    flux_map_warning: Option<String>,
    /// Field-weakening metrics (`[control] field_weakening`), `None` with it off.
    fw: Option<crate::field_weakening::FwTracker>,
    /// The DC link of `[inverter.dc_link]` (joint state, metrics), `None` for the stiff V_dc.
    dc: Option<crate::dc_link::DcLinkRun>,
}

/// What the first half of a control step ([`Test1Sim::control`]) hands to the second (the
/// controller's decision and internals at t_k stay in [`Test1Sim::last_decision`], not copied).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pending {
    pub(crate) k: u64,
    pub(crate) t: f64,
    /// The plant sampled at t_k.
    pub(crate) o: pmsm::MachineOutputs,
    pub(crate) speed_ref: f64,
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
        let machine = Machine::new(cfg.motor.params, cfg.mechanics)?;
        let (flux_map, flux_map_warning) = match cfg.motor.load_flux_map()? {
            Some((m, w)) => (Some(Arc::new(m)), w),
            None => (None, None),
        };
        let c = &cfg.control;
        let ms = c.model_scale;
        let model_params = cfg.motor.scaled(ms.rs, ms.ld, ms.lq, ms.flux_pm);
        let theta_e0 = cfg.motor.p() * cfg.scenario.theta_mech0_rad;
        // With a flux map the controller's ψ*(T*) is the map's MTPA up to its I_max.
        let flux_ref_table = match &flux_map {
            Some(map) if cfg.motor.flux_map_mtpa => {
                Some(mtpa_table(map, cfg.motor.p(), model_params.i_max_a)?)
            }
            _ => None,
        };
        let settings = DriveSettings {
            flux_cap_v_dc: c.flux_cap.then_some(cfg.inverter.v_dc_v),
            field_weakening: c.field_weakening.then_some(dtc::FieldWeakeningSettings {
                voltage_margin: c.fw_voltage_margin,
                v_dc: cfg.inverter.v_dc_v,
                stator_resistance: c.fw_stator_resistance,
            }),
            theta_elec0: pmsm::math::wrap_2pi(theta_e0),
            flux_ref_table,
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
        let mut selector = selector;
        selector.set_kernels(cfg.integrator.kernels());
        let ts = c.control_period_s;
        let h = ts / cfg.integrator.substeps(c.n_sub) as f64;
        let s = &cfg.scenario;
        let ramp_end = ramp_end_time(&s.profile, s.speed_ref_rad_s);
        let mras = Mras::new(cfg.observer.params(&model_params, ts, pmsm::math::wrap_2pi(theta_e0)))?;
        let ctrl = DriveController::new(&settings, selector);
        let fw = ctrl
            .field_weakening()
            .map(|f| crate::field_weakening::FwTracker::new(f, cfg.inverter.v_dc_v, &model_params, ts));
        let x0 = match &flux_map {
            Some(map) => machine.with_magnetics(&**map).initial_state(0.0, s.theta_mech0_rad),
            None => machine.initial_state(0.0, s.theta_mech0_rad),
        };
        Ok(Self {
            x: x0,
            dc: cfg.inverter.dc_link.map(|p| crate::dc_link::DcLinkRun::new(p, x0)),
            machine,
            ctrl,
            fw,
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
            v_prev_ctrl: AlphaBeta::ZERO,
            speed_override: None,
            load_override: None,
            trace: Trace::new(SIGNALS.to_vec(), cfg.output.decimation),
            pre: WindowAcc::new(s.window_pre_s[0], s.window_pre_s[1]),
            post: WindowAcc::new(s.window_post_s[0], s.window_post_s[1]),
            speed: SpeedTracker::new(s.speed_ref_rad_s, ticks(s.load_step_s, ts) as f64 * ts, ramp_end, h),
            obs_pre: ObserverAcc::default(),
            obs_post: ObserverAcc::default(),
            obs_max_after_50ms: 0.0,
            metrics_on: true,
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
            flux_map,
            flux_map_warning,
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
    /// The machine (R_s, p, shaft; its inductances are the plant's only without a flux map, see
    /// [`Self::flux_map`] and [`Self::current_dq`]).
    pub fn machine(&self) -> &Machine {
        &self.machine
    }
    /// The plant's flux map (`[motor] model = "flux_map"`), if any.
    pub fn flux_map(&self) -> Option<&FluxMap> {
        self.flux_map.as_deref()
    }
    /// The controller's tabulated ψ*(T*) (the flux map's MTPA), if in use (f64 controller).
    pub fn flux_ref_table(&self) -> Option<&dtc::FluxRefTable<f64>> {
        self.ctrl.flux_ref_table()
    }
    /// The warning from loading the flux map (a reciprocity mismatch), if any.
    pub fn flux_map_warning(&self) -> Option<&str> {
        self.flux_map_warning.as_deref()
    }
    /// The plant's current i(ψ) [A] at the flux `psi` [Wb] (the flux map's inverse with one).
    pub fn current_dq(&self, psi: Dq<f64>) -> Dq<f64> {
        match &self.flux_map {
            Some(map) => map.current(psi),
            None => self.machine.current_dq(psi),
        }
    }
    /// The plant's current and torque T_e [N·m] at the flux `psi` [Wb].
    fn current_and_torque(&self, psi: Dq<f64>) -> (Dq<f64>, f64) {
        let i = self.current_dq(psi);
        (i, self.machine.torque_at(psi, i))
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

    /// Stops accumulating the scenario metrics (the windows, the speed tracker, the observer
    /// errors, the field-weakening and DC-link windows): [`Self::metrics`] then reports empty
    /// accumulators. For external control loops that judge a run by their own reward (the
    /// gymnasium environments' default); the simulation itself is unchanged, bit for bit.
    pub fn set_metrics_off(&mut self) {
        self.metrics_on = false;
    }

    /// Whether the scenario metrics are accumulated (see [`Self::set_metrics_off`]).
    pub fn metrics_enabled(&self) -> bool {
        self.metrics_on
    }

    /// Runs the built-in switching selector (`true`, the default) or skips it (`false`: for
    /// external control that replaces every switching decision; the MRAS, flux estimator, speed
    /// loop and MTPA still run, and the reported built-in decision is the last applied state).
    /// Has no effect on an f32 controller link (`[precision]`), whose step is one unit.
    pub fn set_builtin_selector(&mut self, on: bool) {
        self.ctrl.set_selector_enabled(on);
    }

    /// Advances one control period.
    pub fn step(&mut self) -> Result<()> {
        let p = self.control()?;
        self.actuate(&p, None)
    }

    /// First half of a control step (spec §3.7 steps 1–6): samples i(k), runs the observer and
    /// the controller, and returns what the second half needs. The plant is not touched.
    pub(crate) fn control(&mut self) -> Result<Pending> {
        let k = self.k;
        let t = k as f64 * self.ts;
        let (o, sc) = match &self.flux_map {
            Some(map) => self.machine.with_magnetics(&**map).outputs_and_angle(&self.x),
            None => self.machine.outputs_and_angle(&self.x),
        };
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
        let v_dc_meas = self.v_dc_now();
        if self.dc.is_some() {
            self.ctrl.set_dc_link_voltage(v_dc_meas);
        }
        let (est_speed, est_theta, out) = match self.link.as_mut() {
            None => {
                // 3. MRAS update with v(k−1) (order with the estimator is immaterial: neither uses
                // the other).
                let est = self.mras.update(i_meas, self.v_prev_ctrl);
                let (theta, speed) = match self.cfg.control.speed_source {
                    SpeedSource::Encoder => (o.theta_elec, o.speed_mech),
                    SpeedSource::Mras => (est.theta_elec, est.speed_mech),
                };
                let inp = DriveInputs {
                    i_ab: i_meas,
                    v_prev: self.v_prev_ctrl,
                    theta_elec: theta,
                    speed_mech: speed,
                    speed_ref,
                    accel_ref,
                    speed_elec: self.machine.motor.p() * speed,
                };
                (est.speed_mech, est.theta_elec, self.ctrl.update(&inp))
            }
            Some(link) => {
                let v_dc = v_dc_meas;
                let enc = (o.theta_elec, o.speed_mech);
                let s = crate::precision::sample(i_meas, v_dc, (speed_ref, accel_ref), enc, self.s_prev);
                let d = link.step(&s)?;
                (d.speed_est as f64, d.theta_est as f64, crate::precision::drive_output(&d))
            }
        };
        if self.metrics_on {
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
            if let (Some(tr), Some(d)) = (self.fw.as_mut(), out.fw.as_ref()) {
                tr.push(d, out.flux_ref, &o, self.pre.contains(t), self.post.contains(t));
            }
        }
        self.last_out = out;
        Ok(Pending { k, t, o, speed_ref, est_speed, est_theta, i_meas, sc })
    }

    /// Second half of a control step: applies the controller's decision, or `action` in its
    /// place ([`crate::external`]), records the trace row and integrates the plant over [k, k+1].
    /// `p` must come from the latest [`Self::control`] (whose decision is `last_out`).
    pub(crate) fn actuate(&mut self, p: &Pending, action: Option<crate::external::Action>) -> Result<()> {
        debug_assert_eq!(p.k, self.k, "a pending half-step of another period");
        let Pending { k, t, o, speed_ref, est_speed, est_theta, sc, i_meas } = *p;
        let chosen = crate::external::chosen_switch(action, self.last_out.switch);
        // The controller's memory of S(k) follows what is applied in place of its decision: the
        // f32 controller's own (host f32), or the f64 one's; duty cycles need the f64 controller
        // (the f32 one rebuilds v(k) from a switch state).
        match (action, self.link.as_mut()) {
            (None, _) => {}
            (Some(_), None) => self.ctrl.set_last_choice(chosen),
            (Some(crate::external::Action::Switch(s)), Some(link)) => link.override_switch(s)?,
            (Some(crate::external::Action::Duties(_)), Some(link)) => {
                return Err(crate::error::config_err(
                    "control.precision",
                    format!(
                        "the `{}` controller takes switch-state actions only, not duty cycles",
                        link.name()
                    ),
                ));
            }
        }
        let s_now = if self.cfg.control.delay_one_sample {
            core::mem::replace(&mut self.s_pending, chosen)
        } else {
            chosen
        };
        // The measured DC-link voltage at t_k (the stiff V_dc without `[inverter.dc_link]`).
        let v_dc = self.v_dc_now();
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
        // The trace row (skipped when nothing records it: an environment's default).
        if self.trace.is_recording() {
            let out = &self.last_out;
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
        }
        // Leg changes at this control instant count in the window that contains it; a PWM leg with
        // 0 < d < 1 changes twice per period.
        if self.metrics_on {
            let changes = match duties {
                Some(d) => d.leg_changes() as u64,
                None => self.s_prev.leg_changes(s_now) as u64,
            };
            for w in [&mut self.pre, &mut self.post] {
                if w.contains(t) {
                    w.leg_changes += changes;
                }
            }
        }
        // The controller's v(k) for the next update: the commanded voltage, plus the expected
        // dead-time error with the compensation on.
        let t_c = self.cfg.control.dead_time_compensation_s;
        let v_ctrl = if t_c > 0.0 {
            let dv = dead_time_error(t_c, self.ts, v_dc, self.s_prev, s_now, duties, i_meas.to_abc());
            AlphaBeta { alpha: v.alpha + dv.alpha, beta: v.beta + dv.beta }
        } else {
            v
        };
        // Plant: N_sub sub-steps (RK4, or RK6 in `fast`) with the voltage held (ZOH), load sampled
        // per sub-step.
        let plan = Period { k, s_now, v, duties, sc, load, v_dc };
        match self.flux_map.clone() {
            Some(map) => {
                let m = self.machine.with_magnetics(&*map);
                self.integrate(&m, plan)
            }
            None => {
                let m = self.machine;
                self.integrate(&m, plan)
            }
        }
        self.v_prev_ctrl = v_ctrl;
        self.end_step(s_now, v)
    }

    /// The plant over [k, k+1] with the magnetic model of `m` (the machine's own or its flux map).
    fn integrate<M: Magnetics>(&mut self, m: &Machine<M>, p: Period) {
        let Period { k, s_now, v, duties, sc, load, v_dc } = p;
        let n_sub = self.cfg.integrator.substeps(self.cfg.control.n_sub) as u64;
        let method = self.cfg.integrator.method_in_force().rk();
        if let Some(params) = self.dc.as_ref().map(|d| d.params) {
            // DC link: machine and capacitor as one RK4 state, every stage with its own sin/cos
            // (either scheme); the trace keeps the voltage S·v_dc(t_k) the controller knows.
            // (Configuration refuses a DC link together with a flux map, so `m` is linear here.)
            let m = self.machine;
            for j in 0..n_sub {
                if let Some(dc) = self.dc.as_mut() {
                    let tau0 = j as f64 * self.h;
                    dc.state = crate::dc_link::substep(
                        &m, &params, &dc.state, s_now, duties, tau0, self.h, self.ts, load,
                    );
                    self.x = dc.state.x;
                }
                self.after_substep(k * n_sub + j + 1);
            }
            return;
        }
        if let Some(inv) = self.nonideal {
            // Dead time / drops: sub-steps cut at the commanded edges and dead-interval ends, every
            // RK4 stage with its own sin/cos (either scheme), the trace keeps the commanded voltage.
            let plan = match duties {
                Some(d) => Schedule::pwm(self.gate_end, d, self.dead_carry, self.ts, inv.dead_time),
                None => Schedule::held(self.s_prev, s_now, self.dead_carry, self.ts, inv.dead_time),
            };
            let mut e = PlantEnergy { x: self.x, ..self.nonideal_energy };
            for j in 0..n_sub {
                e = pmsm::nonideal::substep(m, &inv, &e, &plan, j as f64 * self.h, self.h, load);
                self.x = e.x;
                self.after_substep(k * n_sub + j + 1);
            }
            self.nonideal_energy = e;
            self.gate_end = plan.end_levels();
            self.dead_carry = plan.carry_out();
            return;
        }
        if duties.is_none() && self.cfg.integrator.scheme == Scheme::Fast {
            // `fast`: the sample's sin/cos of θ_e,k, every stage rotated by angle addition.
            let v0 = m.period_voltage(v, sc);
            let theta0 = self.x.theta_mech;
            let mut local = MachineState { theta_mech: 0.0, ..self.x };
            for j in 0..n_sub {
                local = m.substep_rotating_with(&local, v0, load, self.h, method);
                self.x = MachineState { theta_mech: theta0 + local.theta_mech, ..local };
                self.after_substep(k * n_sub + j + 1);
            }
            return;
        }
        for j in 0..n_sub {
            let n = k * n_sub + j;
            let t0 = n as f64 * self.h;
            match duties {
                None => self.x = rk4_step(&self.x, t0, self.h, |_, s| m.derivative(s, v, load)),
                Some(d) => {
                    self.x =
                        pwm_substep(m, &self.x, d, v_dc, j as f64 * self.h, self.h, self.ts, load, method)
                }
            }
            self.after_substep(n + 1);
        }
    }

    /// Closes a control period: the applied state and voltage become the previous ones.
    fn end_step(&mut self, s_now: SwitchState, v: AlphaBeta<f64>) -> Result<()> {
        self.s_prev = s_now;
        self.v_prev = v;
        self.k += 1;
        self.check_divergence()
    }

    /// The DC-link voltage now [V]: the capacitor's with `[inverter.dc_link]`, else `v_dc_v`.
    #[inline]
    fn v_dc_now(&self) -> f64 {
        self.dc.as_ref().map_or(self.cfg.inverter.v_dc_v, |d| d.state.link.v_dc)
    }

    /// The DC-link run of `[inverter.dc_link]` (joint state, energies), `None` for the stiff V_dc.
    pub fn dc_link(&self) -> Option<&crate::dc_link::DcLinkRun> {
        self.dc.as_ref()
    }

    /// After plant sub-step `n` (counted from t = 0): the metrics on the sub-step grid at t = n·h
    /// (nothing with the metrics off).
    #[inline(always)]
    fn after_substep(&mut self, n: u64) {
        if self.metrics_on {
            self.on_substep(n as f64 * self.h);
        }
    }

    #[inline]
    fn on_substep(&mut self, t: f64) {
        let speed = self.x.speed_mech;
        self.speed.push(t, speed);
        if let Some(dc) = self.dc.as_mut() {
            if self.pre.contains(t) {
                dc.pre.push(t, &dc.state.link);
            }
            if self.post.contains(t) {
                dc.post.push(t, &dc.state.link);
            }
        }
        if !(self.pre.contains(t) || self.post.contains(t)) {
            return;
        }
        let (w_ref, _) = self.speed_ref_at(t);
        let psi = self.x.psi;
        let (i, torque) = self.current_and_torque(psi);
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
        let i = self.current_dq(x.psi);
        let bad = if !(x.psi.d.is_finite() && x.psi.q.is_finite() && x.speed_mech.is_finite()) {
            Some("non-finite plant state".to_string())
        } else if let Some(map) = self.flux_map.as_ref().filter(|m| !m.contains(i)) {
            let (d, q) = (map.i_d_axis(), map.i_q_axis());
            Some(format!(
                "stator current (i_d, i_q) = ({:.1}, {:.1}) A left the flux map (i_d in [{}, {}] A, i_q in \
                 [{}, {}] A)",
                i.d,
                i.q,
                d[0],
                d[d.len() - 1],
                q[0],
                q[q.len() - 1]
            ))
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
            field_weakening: self.fw.as_ref().map(|f| f.summary()),
            dc_link: self.dc.as_ref().map(|d| d.summary(&self.machine)),
        }
    }

    /// Consumes the simulation, returning metrics and trace.
    pub fn finish(self) -> (Test1Metrics, Trace) {
        let m = self.metrics();
        (m, self.trace)
    }
}

/// One plant sub-step [τ₀, τ₀ + h] of a period with centre-aligned PWM legs: RK4 over each
/// constant-switch-state segment of [`PwmDuties::segments`] (spec motor-control §7.4(3)), or RK6
/// with `method` = [`pmsm::RkMethod::Rk6`].
#[allow(clippy::too_many_arguments)]
fn pwm_substep<M: Magnetics>(
    m: &Machine<M>,
    x: &MachineState,
    d: PwmDuties,
    v_dc: f64,
    tau0: f64,
    h: f64,
    ts: f64,
    load: f64,
    method: pmsm::RkMethod,
) -> MachineState {
    let mut x = *x;
    for seg in d.segments(ts, tau0, h) {
        let v = seg.state.voltage(v_dc);
        x = method.step(&x, seg.start, seg.len, |_, s| m.derivative(s, v, load));
    }
    x
}

/// What [`Test1Sim::integrate`] needs of a control period.
#[derive(Clone, Copy)]
struct Period {
    k: u64,
    s_now: SwitchState,
    v: AlphaBeta<f64>,
    duties: Option<PwmDuties>,
    sc: (f64, f64),
    load: f64,
    v_dc: f64,
}

/// The controller's ψ*(T*) table from the flux map's MTPA at [`dtc::mtpa::FLUX_REF_POINTS`]
/// current magnitudes up to `i_max` [A] (`pole_pairs` p).
fn mtpa_table(map: &FluxMap, pole_pairs: f64, i_max: f64) -> Result<dtc::FluxRefTable<f64>> {
    let pts: Vec<(f64, f64)> = map
        .mtpa_curve(pole_pairs, i_max, dtc::mtpa::FLUX_REF_POINTS)
        .iter()
        .map(|p| (p.torque_nm, p.flux_wb))
        .collect();
    dtc::FluxRefTable::from_points(&pts).map_err(|e| {
        crate::error::config_err(
            "motor.flux_map_csv",
            format!("the map's MTPA torque does not rise with the current up to motor.i_max_a ({e:?})"),
        )
    })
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
    run_for_outputs(cfg, net, None)
}

/// As [`run_with_network`]; with `stream_prefix` (an MCAP schema prefix) the trace encodes its
/// output files while the run goes on (`Trace::stream_outputs`).
pub fn run_for_outputs(
    cfg: Test1Config,
    net: Option<nn::AnyMlp<f64>>,
    stream_prefix: Option<&str>,
) -> Result<(Test1Metrics, Trace)> {
    let mut sim = Test1Sim::with_network(cfg, net)?;
    if let Some(prefix) = stream_prefix {
        let rows = sim.steps_total();
        sim.trace.stream_outputs(prefix, rows);
    }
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

/// The period-average stator-voltage error [V] that a dead time `t_c` [s] adds to the commanded
/// voltage over one control period `ts` [s] (docs/INVERTER.md, the controller's compensation
/// model of `control.dead_time_compensation_s`). Each switch turns on `t_c` after its gate edge, so
/// the pole sits on the rail the leg current's diode chooses: a rising edge with i_x > 0 loses
/// V_dc·t_c, a falling edge with i_x < 0 gains it, the other two edges lose nothing; one on–off
/// cycle averages ΔV̄_x = −t_c f_leg V_dc sign(i_x). Held states: the edges between `s_from` and
/// `s_to` at the period start. PWM `duties`: a leg with 0 < d < 1 makes one cycle per period,
/// ΔV̄_x = −(t_c/T_s) V_dc sign(i_x). `i_abc` [A] is the measured leg current at the period start
/// (positive into the machine); the pole errors enter through the amplitude-invariant Clarke
/// transform, which drops their common mode.
pub(crate) fn dead_time_error(
    t_c: f64,
    ts: f64,
    v_dc: f64,
    s_from: SwitchState,
    s_to: SwitchState,
    duties: Option<PwmDuties>,
    i_abc: pmsm::Abc<f64>,
) -> AlphaBeta<f64> {
    let e = v_dc * t_c / ts;
    let i = [i_abc.a, i_abc.b, i_abc.c];
    let from = [s_from.a(), s_from.b(), s_from.c()];
    let to = [s_to.a(), s_to.b(), s_to.c()];
    let mut dv = [0.0; 3];
    for x in 0..3 {
        dv[x] = match duties {
            Some(d) if d.0[x] > 0.0 && d.0[x] < 1.0 => {
                if i[x] > 0.0 {
                    -e
                } else if i[x] < 0.0 {
                    e
                } else {
                    0.0
                }
            }
            Some(_) => 0.0,
            None if !from[x] && to[x] && i[x] > 0.0 => -e,
            None if from[x] && !to[x] && i[x] < 0.0 => e,
            None => 0.0,
        };
    }
    pmsm::Abc { a: dv[0], b: dv[1], c: dv[2] }.to_alpha_beta()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pmsm::{MechParams, MotorParams};

    #[test]
    fn dead_time_error_averages_the_closed_form() {
        // ΔV̄_x = −t_d f_leg V_dc sign(i_x) on the pole, ΔV̄_α = (2/3) ΔV̄_a for leg a alone.
        let (tc, ts, vdc) = (2e-6, 20e-6, 400.0);
        let i_pos = pmsm::Abc { a: 12.0, b: -6.0, c: -6.0 };
        let i_neg = pmsm::Abc { a: -12.0, b: 6.0, c: 6.0 };
        let (lo, hi) = (SwitchState::V0, SwitchState::V1);
        for (i, sign) in [(i_pos, 1.0), (i_neg, -1.0)] {
            // Leg a toggled every period: one on–off cycle per two periods, f_leg = 1/(2 T_s).
            let rise = dead_time_error(tc, ts, vdc, lo, hi, None, i);
            let fall = dead_time_error(tc, ts, vdc, hi, lo, None, i);
            let mean_alpha = 0.5 * (rise.alpha + fall.alpha);
            let want = -tc / (2.0 * ts) * vdc * sign * 2.0 / 3.0;
            assert!((mean_alpha - want).abs() < 1e-12, "{mean_alpha} vs {want}");
            assert!(rise.beta.abs() < 1e-12 && fall.beta.abs() < 1e-12);
            // No edge, no error.
            assert_eq!(dead_time_error(tc, ts, vdc, hi, hi, None, i), AlphaBeta::ZERO);
            // PWM, 0 < d < 1: one cycle per period, f_leg = 1/T_s; d = 0 and 1 make no cycle.
            let pwm = dead_time_error(tc, ts, vdc, lo, lo, Some(PwmDuties([0.37, 0.0, 1.0])), i);
            let want = -tc / ts * vdc * sign * 2.0 / 3.0;
            assert!((pwm.alpha - want).abs() < 1e-12, "{pwm:?}");
        }
        // A zero current chooses no diode.
        let z = pmsm::Abc { a: 0.0, b: 0.0, c: 0.0 };
        assert_eq!(dead_time_error(tc, ts, vdc, SwitchState::V0, SwitchState::V7, None, z), AlphaBeta::ZERO);
    }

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
            x = pwm_substep(&m, &x, d, vdc, j as f64 * h, h, ts, 3.0, pmsm::RkMethod::Rk4);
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
            x = pwm_substep(
                &m,
                &x,
                PwmDuties([1.0, 1.0, 0.0]),
                vdc,
                j as f64 * h,
                h,
                ts,
                3.0,
                pmsm::RkMethod::Rk4,
            );
            z = step(z, SwitchState::V2, h);
        }
        assert_eq!(x, z);
    }
}
