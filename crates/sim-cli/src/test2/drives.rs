//! Test 2's two master–slave drives (motor-control §2.3) in the controller precision of the config:
//! the f64 [`PairDrive`]s of the engine, or an f32 controller behind a [`PairLink`] — on the host
//! (`control.precision = "f32"`, [`HostPairF32`]) or on the processor-in-the-loop target
//! ([`crate::pil`]). Both f32 controllers run [`dtc::link::PairUnit`]`<f32>`, the firmware's code:
//! per control period the host samples each inverter's two machines into a [`PairSample`]
//! (phase currents i_a, i_b, encoder θ_e and Ω, Ω*, Ω̇*, each rounded to f32 once) and applies the
//! decided switch state over [k, k+1]; the plant and the vehicle stay f64. The host f32 link hands
//! back the whole step output (estimates included, for the external-control observation); the
//! target's [`dtc::link::PairDecision`] carries what the trace and the metrics log.

use super::config::{InitialMaster, SpeedObserverKind, Test2Config};
use crate::config::{Precision, SpeedSource};
use crate::error::{Result, config_err};
use dtc::DriveSettings;
use dtc::link::{PairInit, PairSample, PairUnit};
use dtc::pair::{PairDrive, PairInputs, PairOutput, PairSettings, PairSpeedSource};
use pmsm::{AlphaBeta, Real, SwitchState};

/// Index of the front motor of inverter `side` (0 = A, 1 = B) in wheel order.
#[inline]
const fn front_of(side: usize) -> usize {
    2 * side
}

/// The settings of inverter `side`'s drive in `T` (each f64 config value rounded to `T` once; at
/// `T = f64` exactly the engine's) and the [`PairInit`] they were made from (its flying-start
/// preset included).
pub fn pair_settings<T: Real>(cfg: &Test2Config, side: usize) -> (PairSettings<T>, PairInit) {
    let init = pair_init(cfg, side);
    let c = &cfg.control;
    let s = &cfg.scenario;
    let ts = c.control_period_s;
    let ms = c.model_scale;
    let model = cfg.motor.scaled(ms.rs, ms.ld, ms.lq, ms.flux_pm);
    let mut mras = cfg.observer.params(&model, ts, 0.0);
    mras.speed_elec0 = init.speed_elec0;
    let t = T::from_f64;
    let set = PairSettings {
        drive: DriveSettings {
            flux_cap_v_dc: c.flux_cap.then_some(t(cfg.inverter.v_dc_v)),
            ..DriveSettings::from_motor(&model, ts, c.speed_divider, c.flux_estimator, init.smc)
        },
        flux_band_wb: t(c.flux_band_wb),
        torque_band_nm: t(c.torque_band_nm),
        zero_vector: c.zero_vector,
        mras: mras.cast(),
        speed_source: init.speed_source,
        speed_observer: init.speed_observer_params(model.p(), ts),
        rule: s.master_selection,
        angle_hysteresis_rad: t(s.master_hysteresis_deg.to_radians()),
        speed_hysteresis_rad_s: t(s.master_speed_hysteresis_rad_s),
        torque_hysteresis_nm: t(s.master_torque_hysteresis_nm),
        selection_filter_tau_s: t(s.master_filter_tau_s),
        dwell_steps: (s.master_dwell_s / ts).round() as u64,
        initial_master: usize::from(init.initial_master),
        v_dc_v: t(cfg.inverter.v_dc_v),
        delay_one_sample: c.delay_one_sample,
    };
    (set, init)
}

/// What Test 2 derives for inverter `side` from its scenario and vehicle (the [`PairInit`] frame
/// of the processor-in-the-loop target): speed source, initial master, the MRAS's ω̂_e(0) = p·Ω(0)
/// from the front wheel's initial speed, the flying-start preset (the steady wheel torque of
/// vehicle §4 on the initial master, motor shaft, and each machine's steady torque for the speed
/// observers' load estimates), the SMC tuning, and the mechanical speed observer when sensorless
/// with `speed_observer.kind = "mechanical"` (the speed loop then keeps only its short filter
/// `speed_observer.loop_filter_tau_s`: the observer does the filtering).
pub fn pair_init(cfg: &Test2Config, side: usize) -> PairInit {
    let p = &cfg.vehicle;
    let sc = cfg.scenario.vehicle_scenario();
    let c = &cfg.control;
    let ms = c.model_scale;
    let model = cfg.motor.scaled(ms.rs, ms.ld, ms.lq, ms.flux_pm);
    let v0 = sc.initial_state(p);
    let w0 = p.motor_speed_mech(v0.wheel_speed[front_of(side)]);
    let initial_master = match cfg.scenario.initial_master {
        InitialMaster::Front => 0,
        InitialMaster::Rear => 1,
    };
    let flying = sc.initial_speed_mps != 0.0 && cfg.scenario.preset_speed_loop;
    let t = vehicle::resistance::steady_wheel_torques(p, sc.initial_speed_mps);
    let g = p.gear_ratio;
    let preset = flying.then(|| (w0, t[2 * side + initial_master as usize] / g));
    let preset_loads = if flying { [t[2 * side] / g, t[2 * side + 1] / g] } else { [0.0; 2] };
    let so = &cfg.speed_observer;
    let observer_on = c.speed_source == SpeedSource::Mras && so.kind == SpeedObserverKind::Mechanical;
    let mut smc = c.smc;
    if observer_on {
        smc.filter_tau_s = so.loop_filter_tau_s;
    }
    PairInit {
        side: side as u8,
        speed_source: match c.speed_source {
            SpeedSource::Mras => PairSpeedSource::Mras,
            SpeedSource::Encoder => PairSpeedSource::Encoder,
        },
        initial_master,
        speed_elec0: model.p() * w0,
        preset,
        smc,
        speed_observer: observer_on
            .then(|| (so.inertia_kgm2.unwrap_or(c.smc.inertia_kgm2), so.bandwidth_rad_s)),
        preset_loads,
    }
}

/// What the drives measure of both inverters' DC links at a control instant t_k.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcSample {
    /// v_dc(t_k) of inverters A and B [V].
    pub now: [f64; 2],
    /// `measurement = "period_mean"`: the mean v_dc over [t_{k−1}, t_k] [V] (`None` at k = 0
    /// and with `"sample"`).
    pub mean_prev: Option<[f64; 2]>,
}

/// Test 2's two f32 pair controllers, one [`PairSample`] per inverter and control period.
pub trait PairLink: Send + Sync {
    /// One control step of both inverters (A, B).
    fn step(&mut self, s: &[PairSample; 2]) -> Result<[PairOutput<f64>; 2]>;
    /// Replaces inverter `side`'s last decision by `s` (external control); returns the state
    /// applied over [k, k+1] ([`PairDrive::override_switch`]).
    fn override_switch(&mut self, side: usize, s: SwitchState, applied: SwitchState) -> Result<SwitchState> {
        let _ = (side, s, applied);
        Err(config_err(
            "control.precision",
            format!("the `{}` controller takes no external actions", self.name()),
        ))
    }
    /// The measured DC-link voltages of inverters A and B [V] for the next step, and with
    /// `measurement = "period_mean"` their means over the period just ended
    /// (`[inverter.dc_link]`). A link whose frames carry no v_dc refuses it with a typed error
    /// naming `inverter.dc_link`.
    fn set_dc_link_voltage(&mut self, v: DcSample) -> Result<()> {
        let _ = v;
        Err(config_err(
            "inverter.dc_link",
            format!("the `{}` controller's sample frame carries no DC-link voltage", self.name()),
        ))
    }
    /// Short name for reports (`"host-f32"`, `"qemu"`).
    fn name(&self) -> &'static str;
    /// An exact copy of the controller state (snapshots); `None` if it cannot be copied.
    fn boxed_clone(&self) -> Option<Box<dyn PairLink>> {
        None
    }
}

/// A copy of a link that could not be copied: every step fails with a typed error naming it.
struct Detached(&'static str);

impl PairLink for Detached {
    fn step(&mut self, _: &[PairSample; 2]) -> Result<[PairOutput<f64>; 2]> {
        Err(config_err(
            "control.precision",
            format!("a snapshot of a run with the `{}` controller cannot be stepped", self.0),
        ))
    }
    fn name(&self) -> &'static str {
        self.0
    }
}

impl Clone for Box<dyn PairLink> {
    fn clone(&self) -> Self {
        self.boxed_clone().unwrap_or_else(|| Box::new(Detached(self.name())))
    }
}

/// The two f32 pair controllers on the host.
#[derive(Clone)]
pub struct HostPairF32 {
    units: [PairUnit<f32>; 2],
}

impl HostPairF32 {
    /// Both inverters' units of a config ([`pair_settings`] in f32).
    pub fn new(cfg: &Test2Config) -> Result<Self> {
        let unit = |side: usize| {
            let (set, init) = pair_settings::<f32>(cfg, side);
            PairUnit::new(set, &init)
        };
        Ok(Self { units: [unit(0)?, unit(1)?] })
    }
}

impl PairLink for HostPairF32 {
    fn step(&mut self, s: &[PairSample; 2]) -> Result<[PairOutput<f64>; 2]> {
        Ok([widen(&self.units[0].step(&s[0])), widen(&self.units[1].step(&s[1]))])
    }
    fn override_switch(&mut self, side: usize, s: SwitchState, applied: SwitchState) -> Result<SwitchState> {
        Ok(self.units[side].override_switch(s, applied))
    }
    fn set_dc_link_voltage(&mut self, v: DcSample) -> Result<()> {
        for (side, u) in self.units.iter_mut().enumerate() {
            match v.mean_prev {
                None => u.set_dc_link_voltage(v.now[side] as f32),
                Some(m) => u.set_dc_link_voltage_mean(m[side] as f32, v.now[side] as f32),
            }
        }
        Ok(())
    }
    fn name(&self) -> &'static str {
        "host-f32"
    }
    fn boxed_clone(&self) -> Option<Box<dyn PairLink>> {
        Some(Box::new(self.clone()))
    }
}

/// Every field of an f32 step output in f64 (exact).
fn widen(o: &PairOutput<f32>) -> PairOutput<f64> {
    let f = |x: f32| x as f64;
    let e = |e: &dtc::FluxEstimate<f32>| dtc::FluxEstimate {
        psi: AlphaBeta { alpha: f(e.psi.alpha), beta: f(e.psi.beta) },
        magnitude: f(e.magnitude),
        angle: f(e.angle),
        torque: f(e.torque),
    };
    PairOutput {
        switch: o.switch,
        master: o.master,
        torque_ref: f(o.torque_ref),
        flux_ref: f(o.flux_ref),
        estimate: [e(&o.estimate[0]), e(&o.estimate[1])],
        speed_mech: o.speed_mech.map(f),
        theta_elec: o.theta_elec.map(f),
        speed_filtered: o.speed_filtered.map(f),
        master_signal: f(o.master_signal),
        master_changed: o.master_changed,
    }
}

/// The sample of inverter `side` at control instant k from the f64 inputs of its drive: phase
/// currents i_a, i_b [A] of both machines, encoder θ_e [rad] and Ω [rad/s], Ω* [rad/s], Ω̇*
/// [rad/s²], each rounded to f32.
pub fn pair_sample(side: usize, inp: &PairInputs<f64>) -> PairSample {
    let abc = inp.i_ab.map(AlphaBeta::to_abc);
    PairSample {
        side: side as u8,
        i_a: abc.map(|x| x.a as f32),
        i_b: abc.map(|x| x.b as f32),
        theta_enc: inp.theta_elec.map(|x| x as f32),
        speed_enc: inp.speed_mech.map(|x| x as f32),
        speed_ref: inp.speed_ref as f32,
        accel_ref: inp.accel_ref as f32,
    }
}

/// The two drives of a Test 2 run.
#[derive(Clone)]
pub(super) enum Drives {
    /// The engine's f64 controllers.
    F64(Box<[PairDrive<f64>; 2]>),
    /// f32 controllers behind a link, with what the host keeps of their decisions: the master
    /// and the master changes of each inverter, and the state applied over [k, k+1].
    Link { link: Box<dyn PairLink>, master: [usize; 2], switches: [u32; 2], applied: [SwitchState; 2] },
}

impl Drives {
    /// The drives of `cfg` in its `control.precision`.
    pub(super) fn new(cfg: &Test2Config) -> Result<Self> {
        match cfg.control.precision {
            Precision::F64 => {
                fn drive(cfg: &Test2Config, side: usize) -> Result<PairDrive<f64>> {
                    let (set, init) = pair_settings::<f64>(cfg, side);
                    let mut d = PairDrive::new(set)?;
                    if let Some((w, t)) = init.preset {
                        d.preset_speed_loop(w, t);
                        d.preset_load_torques(init.preset_loads);
                    }
                    Ok(d)
                }
                Ok(Self::F64(Box::new([drive(cfg, 0)?, drive(cfg, 1)?])))
            }
            Precision::F32 => Ok(Self::with_link(cfg, Box::new(HostPairF32::new(cfg)?))),
        }
    }

    /// The drives of `cfg` taken from `link`.
    pub(super) fn with_link(cfg: &Test2Config, link: Box<dyn PairLink>) -> Self {
        let m = match cfg.scenario.initial_master {
            InitialMaster::Front => 0,
            InitialMaster::Rear => 1,
        };
        Self::Link { link, master: [m; 2], switches: [0; 2], applied: [SwitchState::V0; 2] }
    }

    /// One control step of both drives.
    pub(super) fn update(&mut self, inp: &[PairInputs<f64>; 2]) -> Result<[PairOutput<f64>; 2]> {
        match self {
            Self::F64(d) => Ok([d[0].update(&inp[0]), d[1].update(&inp[1])]),
            Self::Link { link, master, switches, applied } => {
                let outs = link.step(&[pair_sample(0, &inp[0]), pair_sample(1, &inp[1])])?;
                for side in 0..2 {
                    master[side] = outs[side].master;
                    switches[side] += outs[side].master_changed as u32;
                    applied[side] = outs[side].switch;
                }
                Ok(outs)
            }
        }
    }

    /// Replaces inverter `side`'s decision by `s` ([`PairDrive::override_switch`]).
    pub(super) fn override_switch(
        &mut self,
        side: usize,
        s: SwitchState,
        decided: SwitchState,
    ) -> Result<SwitchState> {
        match self {
            Self::F64(d) => Ok(d[side].override_switch(s, decided)),
            Self::Link { link, applied, .. } => {
                applied[side] = link.override_switch(side, s, decided)?;
                Ok(applied[side])
            }
        }
    }

    /// Replaces inverter `side`'s decision by a PWM period of average voltage `v` [V] (external
    /// duty cycles, [`PairDrive::override_voltage`]). The f32 controllers behind a link take
    /// switch states only: a typed error names `control.precision`.
    pub(super) fn override_voltage(&mut self, side: usize, v: AlphaBeta<f64>) -> Result<()> {
        match self {
            Self::F64(d) => {
                d[side].override_voltage(v);
                Ok(())
            }
            Self::Link { link, .. } => Err(config_err(
                "control.precision",
                format!("the `{}` controller takes switch-state actions only, not duty cycles", link.name()),
            )),
        }
    }

    /// Runs the f64 drives' switching selectors or skips them ([`PairDrive::set_selector_enabled`]).
    /// The f32 controllers behind a link always decide (their decision is then overridden).
    pub(super) fn set_selector_enabled(&mut self, on: bool) {
        if let Self::F64(d) = self {
            for d in d.iter_mut() {
                d.set_selector_enabled(on);
            }
        }
    }

    /// The measured DC-link voltages of inverters A and B for the next update
    /// ([`PairDrive::set_dc_link_voltage`] / [`PairDrive::set_dc_link_voltage_mean`],
    /// [`PairLink::set_dc_link_voltage`]).
    pub(super) fn set_dc_link_voltage(&mut self, v: DcSample) -> Result<()> {
        match self {
            Self::F64(d) => {
                for (side, d) in d.iter_mut().enumerate() {
                    match v.mean_prev {
                        None => d.set_dc_link_voltage(v.now[side]),
                        Some(m) => d.set_dc_link_voltage_mean(m[side], v.now[side]),
                    }
                }
                Ok(())
            }
            Self::Link { link, .. } => link.set_dc_link_voltage(v),
        }
    }

    /// The voltage inverter `side` applies over [k, k+1] [V], from V_dc = `v_dc` [V].
    pub(super) fn voltage(&self, side: usize, v_dc: f64) -> AlphaBeta<f64> {
        match self {
            Self::F64(d) => d[side].voltage(),
            Self::Link { applied, .. } => applied[side].voltage(v_dc),
        }
    }

    /// Master of inverter `side` (0 or 1).
    pub(super) fn master(&self, side: usize) -> usize {
        match self {
            Self::F64(d) => d[side].master(),
            Self::Link { master, .. } => master[side],
        }
    }

    /// Master changes of inverter `side` so far.
    pub(super) fn master_switches(&self, side: usize) -> u32 {
        match self {
            Self::F64(d) => d[side].master_switches(),
            Self::Link { switches, .. } => switches[side],
        }
    }

    /// The f64 drive of inverter `side` (`None` with an f32 controller).
    pub(super) fn f64_drive(&self, side: usize) -> Option<&PairDrive<f64>> {
        match self {
            Self::F64(d) => d.get(side),
            Self::Link { .. } => None,
        }
    }
}
