//! The Test 2 simulation: construction, the control step (vehicle §7: sample → controllers →
//! hold → N_sub RK4 sub-steps) and the recorder (trace row and metric accumulators).

use super::config::Test2Config;
use super::coupled::{
    CoupledState, LinkedCoupled, MotorElectrical, coupled_derivative, coupled_rhs_with, linked_derivative,
    linked_rhs_with, rk4_coupled, rk4_linked,
};
use super::dc_link::DcLinks;
use super::drives::{Drives, PairLink};
use super::metrics::{EnergyMetrics, InverterMetrics, StepSample, Test2Acc, Test2Metrics};
use super::multirate::{Legs, Window, motors_period, motors_period_linked, motors_period_pwm};
use super::signals::{N_COLS, SIGNALS, Sample};
use super::swing;
use crate::error::{EngineError, Result};
use crate::integrator::Scheme;
use crate::trace::Trace;
use dtc::pair::{PairDrive, PairInputs, PairOutput};
use pmsm::math::{Real, wrap_2pi};
use pmsm::{AlphaBeta, DcLinkParams, Dq, Machine, MechParams, PwmDuties, SwitchState};
use vehicle::{Params, RhsContext, Scenario};

/// A Test 2 simulation that can be stepped or run to the end.
///
/// `Clone` is the exact snapshot of the whole state (see [`crate::external`]).
#[derive(Clone)]
pub struct Test2Sim {
    cfg: Test2Config,
    p: Params,
    sc: Scenario,
    machine: Machine,
    ctx: RhsContext,
    x: CoupledState,
    start: CoupledState,
    drives: Drives,
    k: u64,
    n_end: u64,
    ts: f64,
    h: f64,
    step_ns: u64,
    n_sub: u32,
    trace: Trace,
    /// Steering override δ [rad] (Python experiments); `None` = the scenario timeline.
    steer_override: Option<f64>,
    /// Vehicle speed-reference override v* [m/s]; `None` = the scenario timeline.
    speed_override: Option<f64>,
    i_limit: f64,
    acc: Test2Acc,
    /// Accumulate the scenario metrics (default true; see [`Test2Sim::set_metrics_off`]).
    metrics_on: bool,
    /// `fast` scheme: the vehicle step in progress ([`super::multirate`]).
    window: Window,
    /// The inverters' DC links of `[inverter.dc_link]`, `None` for the stiff V_dc (boxed: the
    /// default path moves a pointer, not the window accumulators).
    dc: Option<Box<DcLinks>>,
}

/// What the first half of a Test 2 control step ([`Test2Sim::control`]) hands to the second.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pending2 {
    pub(crate) k: u64,
    pub(crate) t: f64,
    /// Steering angle δ [rad] and vehicle speed reference v* [m/s] at t_k.
    pub(crate) delta: f64,
    pub(crate) v_ref: f64,
    /// Motor-shaft speed reference per side [rad/s].
    pub(crate) motor_ref: [f64; 2],
    pub(crate) i_ab: [AlphaBeta<f64>; 4],
    pub(crate) psi_ab: [AlphaBeta<f64>; 4],
    pub(crate) outs: [PairOutput<f64>; 2],
    /// `fast` scheme: whether it runs, the time into the vehicle step [s] and each machine's
    /// (sin, cos) of θ_e,k.
    pub(crate) fast: bool,
    pub(crate) tau0: f64,
    pub(crate) sc: [(f64, f64); 4],
}

impl Test2Sim {
    /// Validates the config and builds the simulation at t = 0 (controllers in the config's
    /// `control.precision`).
    pub fn new(cfg: Test2Config) -> Result<Self> {
        Self::with_link(cfg, None)
    }

    /// As [`Self::new`] with the two drives' decisions taken from `link` (f32 controllers on the
    /// host or on a target, [`super::drives`]) when it is `Some`.
    pub fn with_link(cfg: Test2Config, link: Option<Box<dyn PairLink>>) -> Result<Self> {
        cfg.validate()?;
        let p = cfg.vehicle;
        let sc = cfg.scenario.vehicle_scenario();
        let g = p.gear_ratio;
        let machine = Machine::new(
            cfg.motor,
            MechParams {
                inertia_kgm2: p.wheel_spin_inertia_kgm2() / (g * g),
                friction_nms: p.motor_friction_nms,
            },
        )?;
        let c = &cfg.control;
        let ts = c.control_period_s;
        let step_ns = (ts * 1e9).round() as u64;
        let v0 = sc.initial_state(&p);
        let x = CoupledState {
            motors: [MotorElectrical {
                psi: Dq::new(cfg.motor.flux_pm_wb, 0.0),
                ..MotorElectrical::default()
            }; 4],
            vehicle: v0,
        };
        let s = &cfg.scenario;
        let drives = match link {
            None => Drives::new(&cfg)?,
            Some(link) => Drives::with_link(&cfg, link),
        };
        let n_end = sc.steps(step_ns);
        let n_sec = (cfg.scenario.t_end_s.ceil() as usize).max(1);
        Ok(Self {
            p,
            sc,
            machine,
            ctx: {
                let mut ctx = RhsContext::new(&p, &[0.0; 4]);
                ctx.set_kernels(cfg.integrator.kernels());
                ctx
            },
            x,
            start: x,
            drives,
            k: 0,
            n_end,
            ts,
            h: ts / cfg.integrator.substeps(c.n_sub) as f64,
            step_ns,
            n_sub: cfg.integrator.substeps(c.n_sub),
            trace: Trace::new(SIGNALS.to_vec(), cfg.output.decimation),
            steer_override: None,
            speed_override: None,
            i_limit: 20.0 * cfg.motor.i_max_a,
            acc: Test2Acc::new(s, n_sec, step_ns * u64::from(c.speed_divider)),
            metrics_on: true,
            window: Window::default(),
            dc: cfg
                .inverter
                .dc_link
                .map(|p| Box::new(DcLinks::new(p, &cfg.scenario, ts, cfg.integrator.substeps(c.n_sub)))),
            cfg,
        })
    }

    /// The config in force.
    pub fn config(&self) -> &Test2Config {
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
    /// The machine model (all four motors).
    pub fn machine(&self) -> &Machine {
        &self.machine
    }
    /// The vehicle parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }
    /// The coupled state.
    pub fn state(&self) -> &CoupledState {
        &self.x
    }
    /// The f64 master–slave drive of inverter `side` (0 = A, right: M1, M2; 1 = B, left: M3,
    /// M4); `None` when the controllers run in f32 (`control.precision`).
    pub fn drive(&self, side: usize) -> Option<&PairDrive<f64>> {
        self.drives.f64_drive(side)
    }

    /// Master of inverter `side` (0 or 1 within the pair).
    pub fn master(&self, side: usize) -> usize {
        self.drives.master(side)
    }

    /// Overrides the steering angle δ [rad] from the next step on (`None`: back to the timeline).
    pub fn set_steering(&mut self, delta_rad: Option<f64>) {
        self.steer_override = delta_rad;
    }

    /// Overrides the vehicle speed reference v* [m/s] from the next step on (`None`: back to the
    /// timeline).
    pub fn set_speed_ref(&mut self, v_mps: Option<f64>) {
        self.speed_override = v_mps;
    }
    /// The trace so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }
    /// Stops recording the trace (no row kept or hashed, the digest reads `""`); call before the
    /// first step.
    pub fn set_trace_off(&mut self) {
        self.trace = Trace::disabled(SIGNALS.to_vec());
    }

    /// Stops accumulating the scenario metrics of [`Self::metrics`] (windows, master-switch and
    /// swing statistics, ...; the energy balance is the state's and stays): for external control
    /// loops with their own reward (the gymnasium environments' default). The simulation itself
    /// is unchanged, bit for bit.
    pub fn set_metrics_off(&mut self) {
        self.metrics_on = false;
    }

    /// Whether the scenario metrics are accumulated (see [`Self::set_metrics_off`]).
    pub fn metrics_enabled(&self) -> bool {
        self.metrics_on
    }

    /// Runs both drives' switching selectors (`true`, the default) or skips them (`false`: for
    /// external control that replaces every switching decision; the speed loops, MTPA,
    /// estimators, MRAS and master selection still run, and the reported built-in decision is the
    /// last applied one).
    pub fn set_builtin_selector(&mut self, on: bool) {
        self.drives.set_selector_enabled(on);
    }

    /// Advances one control period (vehicle §7: sample → controllers → hold → N_sub RK4 sub-steps).
    pub fn step(&mut self) -> Result<()> {
        let p = self.control()?;
        self.actuate(p, None)
    }

    /// First half of a control step: timeline, sampling and both drives' decisions at t_k.
    pub(crate) fn control(&mut self) -> Result<Pending2> {
        let k = self.k;
        let t = k as f64 * self.ts;
        let (p, m) = (&self.p, &self.machine);
        let g = p.gear_ratio;
        let pp = m.motor.p();
        // 1. Timeline and ED from the integer tick (vehicle §5.2, §6.2).
        let delta = self.steer_override.unwrap_or_else(|| self.sc.steering(k, self.step_ns));
        let v_ref = self.speed_override.unwrap_or_else(|| self.sc.speed_ref(k, self.step_ns));
        let refs = vehicle::side_refs(p, v_ref, delta, self.sc.ed_mode);
        let motor_ref = [g * refs.right, g * refs.left];
        // `fast` (multirate): a vehicle step opens with the machines' present torques.
        let fast = self.cfg.integrator.scheme == Scheme::Fast;
        if fast && self.window.periods == 0 {
            self.ctx.set_steering(&vehicle::steering::wheel_angles_for(p, delta));
            let te: [f64; 4] = core::array::from_fn(|i| m.torque(self.x.motors[i].psi));
            self.window = Window::open(p, &self.ctx, &self.x.vehicle, &te);
        }
        let tau0 = self.window.periods as f64 * self.ts;
        let wheel_now = if fast { self.window.wheel_speed(tau0) } else { self.x.vehicle.wheel_speed };
        // 2. Sample the machines at t_k.
        let mut i_ab = [AlphaBeta::ZERO; 4];
        let mut psi_ab = [AlphaBeta::ZERO; 4];
        let mut theta_e = [0.0; 4];
        let mut speed = [0.0; 4];
        let mut sc = [(0.0, 0.0); 4];
        for i in 0..4 {
            let xm = &self.x.motors[i];
            theta_e[i] = wrap_2pi(pp * xm.theta_mech);
            let (s, c) = Real::sin_cos(theta_e[i]);
            sc[i] = (s, c);
            i_ab[i] = m.current_dq(xm.psi).to_alpha_beta(s, c);
            psi_ab[i] = xm.psi.to_alpha_beta(s, c);
            speed[i] = p.motor_speed_mech(wheel_now[i]);
        }
        // 3. Both master–slave drives (motor-control §2.3, §3.7).
        let inp = |side: usize| {
            let (a, b) = (2 * side, 2 * side + 1);
            PairInputs {
                i_ab: [i_ab[a], i_ab[b]],
                theta_elec: [theta_e[a], theta_e[b]],
                speed_mech: [speed[a], speed[b]],
                speed_ref: motor_ref[side],
                accel_ref: 0.0,
            }
        };
        if let Some(dc) = &self.dc {
            // The drives sample each inverter's link voltage at t_k.
            self.drives.set_dc_link_voltage(dc.sample(k))?;
        }
        let outs = self.drives.update(&[inp(0), inp(1)])?;
        Ok(Pending2 { k, t, delta, v_ref, motor_ref, i_ab, psi_ab, outs, fast, tau0, sc })
    }

    /// Second half of a control step: the drives' decisions, or `actions` (one switch state or
    /// three PWM duty cycles per inverter, [`crate::external`]) in their place, held over N_sub
    /// RK4 sub-steps (PWM: each sub-step cut at both inverters' switching instants); records.
    pub(crate) fn actuate(
        &mut self,
        pend: Pending2,
        actions: Option<crate::external::Action2>,
    ) -> Result<()> {
        use crate::external::Action2;
        let Pending2 { k, t, delta, motor_ref, i_ab, psi_ab, mut outs, fast, tau0, sc, .. } = pend;
        let v_dc = self.cfg.inverter.v_dc_v;
        // Each inverter's DC-link voltage at t_k: the link's with `[inverter.dc_link]`.
        let v_dc_side = self.dc.as_ref().map_or([v_dc; 2], |d| d.v_dc());
        let duties = match actions {
            Some(Action2::Switch(a)) => {
                for side in 0..2 {
                    outs[side].switch = self.drives.override_switch(side, a[side], outs[side].switch)?;
                }
                None
            }
            Some(Action2::Duties(d)) => {
                let d = [PwmDuties(d[0]), PwmDuties(d[1])];
                for (side, d) in d.iter().enumerate() {
                    self.drives.override_voltage(side, d.average_voltage(v_dc_side[side]))?;
                }
                Some(d)
            }
            None => None,
        };
        let (p, m) = (&self.p, &self.machine);
        let v_side = [self.drives.voltage(0, v_dc_side[0]), self.drives.voltage(1, v_dc_side[1])];
        // With DC links the plant takes the legs and each stage's v_dc instead of `v_side`.
        let legs = [outs[0].switch, outs[1].switch];
        let mut dc = self.dc.take();
        let link_start = dc.as_ref().map(|d| d.link);
        let (start, diag, te) = if fast {
            // 4'. The machines' period inside the vehicle step; the vehicle at the step's end.
            let start = CoupledState { motors: self.x.motors, vehicle: self.window.sample_state(tau0) };
            let te: [f64; 4] = core::array::from_fn(|i| m.torque(start.motors[i].psi));
            let (n, h) = (self.n_sub, self.h);
            let (motors, w) = (&mut self.x.motors, &mut self.window);
            match (dc.as_mut(), &duties) {
                (None, None) => motors_period(m, p, motors, w, &sc, &v_side, tau0, n, h),
                (None, Some(d)) => motors_period_pwm(m, p, motors, w, &sc, (d, self.ts, v_dc), tau0, n, h),
                (Some(dc), _) => {
                    let legs = duties.as_ref().map_or(Legs::Held(legs), |d| Legs::Pwm(d, self.ts));
                    let (n, h) = dc.steps;
                    motors_period_linked(m, p, &dc.params, motors, &mut dc.link, w, &sc, legs, tau0, n, h)
                }
            }
            let diag = self.window.diag;
            if self.window.periods >= self.cfg.integrator.vehicle_periods || k + 1 >= self.n_end {
                self.x.vehicle = self.window.close(p, &self.ctx, self.ts);
                self.window.periods = 0;
            }
            (start, diag, te)
        } else {
            self.ctx.set_steering(&vehicle::steering::wheel_angles_for(p, delta));
            let start = self.x;
            let ctx = &self.ctx;
            match (dc.as_mut(), duties) {
                (Some(dc), duties) => {
                    // 4. With DC links: the coupled state and both links, on the link's steps.
                    let (p, (n, h)) = (&dc.params, dc.steps);
                    let mut y = LinkedCoupled { x: start, link: dc.link };
                    let (diag, te) = match duties {
                        None => {
                            let (k1, diag, te) = linked_rhs_with(m, ctx, p, &y, legs);
                            y = rk4_linked(m, ctx, p, &y, &k1, h, legs);
                            for _ in 1..n {
                                let k1 = linked_derivative(m, ctx, p, &y, legs);
                                y = rk4_linked(m, ctx, p, &y, &k1, h, legs);
                            }
                            (diag, te)
                        }
                        Some(d) => {
                            let mut first = None;
                            for j in 0..n {
                                let tau0 = j as f64 * h;
                                y = pwm_substep2_linked(m, ctx, p, &y, &d, tau0, h, self.ts, &mut first);
                            }
                            first.expect("a sub-step has a segment")
                        }
                    };
                    self.x = y.x;
                    dc.link = y.link;
                    (start, diag, te)
                }
                (None, None) => {
                    // 4. N_sub RK4 sub-steps of the whole coupled state, inputs held (Decision 6);
                    //    the first stage's diagnostics and torques are those of the sampled state.
                    let (k1, diag, te) = coupled_rhs_with(m, ctx, &start, &v_side);
                    let mut x = rk4_coupled(m, ctx, &start, &k1, self.h, &v_side);
                    for _ in 1..self.n_sub {
                        let k1 = coupled_derivative(m, ctx, &x, &v_side);
                        x = rk4_coupled(m, ctx, &x, &k1, self.h, &v_side);
                    }
                    self.x = x;
                    (start, diag, te)
                }
                (None, Some(d)) => {
                    // 4. PWM: every sub-step cut at the switching instants of both inverters, one
                    //    RK4 step per constant-voltage segment (motor-control §7.4(3)); the first
                    //    stage of the first segment is the logged one, as above.
                    let mut first = None;
                    let mut x = start;
                    for j in 0..self.n_sub {
                        let tau0 = j as f64 * self.h;
                        x = pwm_substep2(m, ctx, &x, &d, v_dc, tau0, self.h, self.ts, &mut first);
                    }
                    let (diag, te) = first.expect("a sub-step has a segment");
                    self.x = x;
                    (start, diag, te)
                }
            }
        };
        let sample = Sample {
            t,
            x: &start,
            dg: &diag,
            te: &te,
            delta,
            motor_ref: &motor_ref,
            outs: &outs,
            i_ab: &i_ab,
            psi_ab: &psi_ab,
            duties: duties.as_ref(),
        };
        self.record(k, &sample);
        self.k += 1;
        if let (Some(dc), Some(prev)) = (dc.as_mut(), link_start) {
            dc.push_period(self.k as f64 * self.ts, &prev);
        }
        self.dc = dc;
        self.check_divergence()
    }

    /// Records step `k`: the trace row (every step enters the digest) and the metrics.
    fn record(&mut self, k: u64, sample: &Sample) {
        let p = &self.p;
        let t_ns = k * self.step_ns;
        if self.trace.is_recording() {
            let mut row = [0.0; N_COLS];
            sample.row(p).write(&mut row);
            self.trace.record(t_ns, &row);
        }
        if !self.metrics_on {
            return;
        }
        let v = &sample.x.vehicle;
        let speed: [f64; 4] = core::array::from_fn(|i| p.motor_speed_mech(v.wheel_speed[i]));
        let step = StepSample {
            k,
            t: sample.t,
            t_ns,
            v,
            dg: sample.dg,
            te: sample.te,
            speed: &speed,
            delta: sample.delta,
            motor_ref: sample.motor_ref,
            master: [sample.outs[0].master, sample.outs[1].master],
            torque_ref: [sample.outs[0].torque_ref, sample.outs[1].torque_ref],
        };
        self.acc.push(p, self.sc.speed_ref_mps, &step);
    }

    fn check_divergence(&self) -> Result<()> {
        let v = &self.x.vehicle;
        let mut bad = None;
        if !(v.vx.is_finite() && v.vy.is_finite() && v.r.is_finite()) {
            bad = Some("non-finite vehicle state".to_string());
        }
        if let Some(dc) = &self.dc {
            for (side, v_dc) in dc.v_dc().into_iter().enumerate() {
                if !(v_dc.is_finite() && v_dc > 0.0) {
                    bad = Some(format!("DC-link voltage of inverter {} is {v_dc} V", ["A", "B"][side]));
                }
            }
        }
        for (i, xm) in self.x.motors.iter().enumerate() {
            let cur = self.machine.current_dq(xm.psi);
            if !(cur.d.is_finite() && cur.q.is_finite() && v.wheel_speed[i].is_finite()) {
                bad = Some(format!("non-finite state of motor M{}", i + 1));
            } else if cur.norm() > self.i_limit {
                bad = Some(format!("stator current of M{} {:.1} A exceeds 20 x i_max_a", i + 1, cur.norm()));
            } else if v.wheel_speed[i].abs() > 2000.0 {
                bad = Some(format!("wheel {} speed {:.1} rad/s runaway", i + 1, v.wheel_speed[i]));
            }
        }
        match bad {
            None => Ok(()),
            Some(detail) => Err(EngineError::Diverged { t_s: self.time_s(), step: self.k, detail }),
        }
    }

    /// Energy terms between t = 0 and now.
    pub fn energy(&self) -> EnergyMetrics {
        let (x, x0, m, p) = (&self.x, &self.start, &self.machine, &self.p);
        let sum4 = |f: &dyn Fn(&MotorElectrical) -> f64, s: &CoupledState| {
            (f(&s.motors[0]) + f(&s.motors[2])) + (f(&s.motors[1]) + f(&s.motors[3]))
        };
        let dc = sum4(&|e| e.elec_energy_j, x) - sum4(&|e| e.elec_energy_j, x0);
        let cu = sum4(&|e| e.copper_energy_j, x) - sum4(&|e| e.copper_energy_j, x0);
        let wm = sum4(&|e| m.magnetic_energy_j(e.psi), x) - sum4(&|e| m.magnetic_energy_j(e.psi), x0);
        let drive = x.vehicle.energy.drive_j - x0.vehicle.energy.drive_j;
        let dk = x.vehicle.kinetic_energy_j(p) - x0.vehicle.kinetic_energy_j(p);
        let diss = x.vehicle.energy.dissipated_j() - x0.vehicle.energy.dissipated_j();
        EnergyMetrics {
            dc_j: dc,
            copper_j: cu,
            magnetic_delta_j: wm,
            drive_j: drive,
            kinetic_delta_j: dk,
            dissipated_j: diss,
            residual_j: dc - cu - wm - dk - diss,
        }
    }

    /// Metrics of the run so far.
    pub fn metrics(&self) -> Test2Metrics {
        let e = self.energy();
        let inverter = |side: usize| {
            let sigma: Vec<f64> =
                self.acc.diff_per_second[side].iter().filter(|s| s.count() > 0).map(|s| s.std()).collect();
            let (swing_frequency_hz, swing_rms_rad_s) = self.acc.swing[side].spectrum_peak();
            let a = 2 * side;
            let b = 2 * side + 1;
            let dc = |s: &CoupledState| s.motors[a].elec_energy_j + s.motors[b].elec_energy_j;
            InverterMetrics {
                side: if side == 0 { "right" } else { "left" },
                master_switches: self.drives.master_switches(side),
                master_final: 2 * side + self.drives.master(side) + 1,
                slave_speed_diff_max_rad_s: self.acc.diff_max[side],
                slave_speed_diff_max_after_1s_rad_s: self.acc.diff_max_after_1s[side],
                swing_growth_rate_per_s: swing::growth_rate_per_s(&sigma),
                slave_speed_diff_std_per_second_rad_s: sigma,
                swing_frequency_hz,
                swing_rms_rad_s,
                dc_energy_j: dc(&self.x) - dc(&self.start),
                dc_link: self.dc.as_ref().map(|l| l.summary(side, dc(&self.x) - dc(&self.start))),
            }
        };
        Test2Metrics {
            scenario: "test2",
            variant: self.cfg.scenario.variant.name(),
            speed_source: self.cfg.control.speed_source,
            master_selection: self.cfg.scenario.master_selection,
            control_period_s: self.ts,
            t_end_s: self.cfg.scenario.t_end_s,
            steps: self.k,
            trace_sha256: self.trace.digest(),
            straight: self.acc.straight(&self.p, self.machine.motor.p()),
            turns: [self.acc.turns[0].summary(&self.p), self.acc.turns[1].summary(&self.p)],
            launch: self.acc.launch(),
            friction_utilisation_max: self.acc.rho_max,
            slip_abs_max_after_1s: self.acc.slip_max_after_1s,
            sum_fz_rel_error_max: self.acc.sum_fz_err_max,
            energy_balance_residual_rel: if e.dc_j != 0.0 { (e.residual_j / e.dc_j).abs() } else { 0.0 },
            energy: e,
            inverters: [inverter(0), inverter(1)],
        }
    }

    /// Consumes the simulation, returning metrics and trace.
    pub fn finish(self) -> (Test2Metrics, Trace) {
        let m = self.metrics();
        (m, self.trace)
    }
}

/// The segments of one sub-step [τ₀, τ₀ + h] [s since the period start] under the PWM legs of
/// both inverters: cut at every switching instant of either inside it, `seg(legs, len)` once per
/// segment in time order with the legs of A and B at their state at the segment's midpoint and the
/// segment's length [s] (an uncut sub-step: h itself, not (τ₀ + h) − τ₀, which can round).
fn pwm_segments2(d: &[PwmDuties; 2], tau0: f64, h: f64, ts: f64, mut seg: impl FnMut([SwitchState; 2], f64)) {
    let tau1 = tau0 + h;
    let mut cuts = [tau1; 13];
    let mut n = 0;
    for e in d[0].edges(ts).into_iter().chain(d[1].edges(ts)) {
        if e > tau0 && e < tau1 {
            cuts[n] = e;
            n += 1;
        }
    }
    // Equal values under `total_cmp` have equal bits: the unstable sort is deterministic.
    cuts[..n].sort_unstable_by(|a, b| a.total_cmp(b));
    let mut a = tau0;
    for &b in &cuts[..=n] {
        if b > a {
            let mid = 0.5 * (a + b);
            let len = if n == 0 { h } else { b - a };
            seg([d[0].state_at(mid, ts), d[1].state_at(mid, ts)], len);
        }
        a = b;
    }
}

/// One coupled sub-step [τ₀, τ₀ + h] [s since the period start] under the PWM legs of both
/// inverters: one RK4 step per segment of [`pwm_segments2`] (the integration of `ann-pwm`,
/// motor-control §7.4(3), extended to two inverters). The first stage of the period's first
/// segment (`first` still `None`) is evaluated with its diagnostics and torques, stored in `first`.
#[allow(clippy::too_many_arguments)]
fn pwm_substep2(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    d: &[PwmDuties; 2],
    v_dc: f64,
    tau0: f64,
    h: f64,
    ts: f64,
    first: &mut Option<(vehicle::Diagnostics, [f64; 4])>,
) -> CoupledState {
    let mut x = *x;
    pwm_segments2(d, tau0, h, ts, |legs, len| {
        let v = [legs[0].voltage(v_dc), legs[1].voltage(v_dc)];
        let k1 = if first.is_none() {
            let (k1, diag, te) = coupled_rhs_with(m, ctx, &x, &v);
            *first = Some((diag, te));
            k1
        } else {
            coupled_derivative(m, ctx, &x, &v)
        };
        x = rk4_coupled(m, ctx, &x, &k1, len, &v);
    });
    x
}

/// [`pwm_substep2`] with both inverters' DC links: each segment's legs at the stages' own v_dc.
#[allow(clippy::too_many_arguments)]
fn pwm_substep2_linked(
    m: &Machine,
    ctx: &RhsContext,
    p: &DcLinkParams,
    y: &LinkedCoupled,
    d: &[PwmDuties; 2],
    tau0: f64,
    h: f64,
    ts: f64,
    first: &mut Option<(vehicle::Diagnostics, [f64; 4])>,
) -> LinkedCoupled {
    let mut y = *y;
    pwm_segments2(d, tau0, h, ts, |legs, len| {
        let k1 = if first.is_none() {
            let (k1, diag, te) = linked_rhs_with(m, ctx, p, &y, legs);
            *first = Some((diag, te));
            k1
        } else {
            linked_derivative(m, ctx, p, &y, legs)
        };
        y = rk4_linked(m, ctx, p, &y, &k1, len, legs);
    });
    y
}

/// Runs Test 2 to the end.
pub fn run(cfg: Test2Config) -> Result<(Test2Metrics, Trace)> {
    run_for_outputs(cfg, None)
}

/// As [`run`]; with `stream_prefix` (an MCAP schema prefix) the trace encodes its output
/// files while the run goes on (`Trace::stream_outputs`).
pub fn run_for_outputs(cfg: Test2Config, stream_prefix: Option<&str>) -> Result<(Test2Metrics, Trace)> {
    let mut sim = Test2Sim::new(cfg)?;
    if let Some(prefix) = stream_prefix {
        let rows = sim.steps_total();
        sim.trace.stream_outputs(prefix, rows);
    }
    crate::stepper::Stepper::run_to_end(&mut sim)?;
    Ok(sim.finish())
}

impl crate::stepper::Stepper for Test2Sim {
    const SCENARIO: &'static str = "test2";
    type Metrics = Test2Metrics;
    fn step(&mut self) -> Result<()> {
        Test2Sim::step(self)
    }
    fn step_index(&self) -> u64 {
        Test2Sim::step_index(self)
    }
    fn steps_total(&self) -> u64 {
        Test2Sim::steps_total(self)
    }
    fn time_s(&self) -> f64 {
        Test2Sim::time_s(self)
    }
    fn trace(&self) -> &Trace {
        Test2Sim::trace(self)
    }
    fn metrics_so_far(&self) -> Test2Metrics {
        self.metrics()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PWM sub-step of the coupled scheme is cut at both inverters' edges: inverter A at
    /// d = [0.5, 0.5, 0] (legs a, b high on [T_s/4, 3T_s/4)), B at d = [0.2, 0, 0] (leg a high on
    /// [0.4 T_s, 0.6 T_s)) give the RK4 steps over [0, 0.25, 0.4, 0.6, 0.75, 1] T_s with the legs
    /// held in between.
    #[test]
    fn pwm_substep2_cuts_at_the_switching_instants_of_both_inverters() {
        let sim = Test2Sim::new(super::super::load_config("", &[]).unwrap()).unwrap();
        let (m, ctx, ts, vdc) = (sim.machine, sim.ctx, sim.ts, sim.cfg.inverter.v_dc_v);
        let mut x0 = sim.x;
        for (i, e) in x0.motors.iter_mut().enumerate() {
            e.psi = Dq::new(0.08 + 0.001 * i as f64, 0.02);
            e.theta_mech = 0.3 * i as f64;
        }
        let d = [PwmDuties([0.5, 0.5, 0.0]), PwmDuties([0.2, 0.0, 0.0])];
        let got = pwm_substep2(&m, &ctx, &x0, &d, vdc, 0.0, ts, ts, &mut None);
        let cuts = [0.0, 0.25, 0.4, 0.6, 0.75, 1.0];
        let states = [[0, 0], [0b110, 0], [0b110, 0b100], [0b110, 0], [0, 0]];
        let mut want = x0;
        for j in 0..5 {
            let v = states[j].map(|s| pmsm::SwitchState(s).voltage(vdc));
            let k1 = coupled_derivative(&m, &ctx, &want, &v);
            want = rk4_coupled(&m, &ctx, &want, &k1, cuts[j + 1] * ts - cuts[j] * ts, &v);
        }
        for i in 0..4 {
            let (g, w) = (got.motors[i].psi, want.motors[i].psi);
            // Equal up to the rounding of the segment lengths (b − a against (c_b − c_a) T_s).
            assert!((g.d - w.d).abs() < 1e-13 && (g.q - w.q).abs() < 1e-13, "M{}: {g:?} vs {w:?}", i + 1);
        }
        assert!((got.vehicle.vx - want.vehicle.vx).abs() < 1e-12);
        // Not the period-average voltage held over the period.
        let v = [d[0].average_voltage(vdc), d[1].average_voltage(vdc)];
        let k1 = coupled_derivative(&m, &ctx, &x0, &v);
        let avg = rk4_coupled(&m, &ctx, &x0, &k1, ts, &v);
        assert!((avg.motors[0].psi.q - got.motors[0].psi.q).abs() > 1e-9);
    }
}
