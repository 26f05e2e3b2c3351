//! Controllers outside the f64 engine: the host f32 controller (`control.precision = "f32"`) and
//! the interface the processor-in-the-loop target ([`crate::pil`]) shares with it.
//!
//! Both run [`dtc::link::DriveUnit`]`<f32>`, the code the firmware runs: per control period the
//! host samples the f64 plant into a [`Sample`] (phase currents i_a, i_b, V_dc, Ω*, Ω̇*, encoder
//! θ_e and Ω, the applied S(k−1), each rounded to f32 once) and applies the [`Decision`]'s switch
//! state S(k) over [k, k+1] (spec motor-control §3.7).

use crate::config::{ControllerKind, SpeedSource, Test1Config};
use crate::error::Result;
use dtc::dtnc::{NeuralSelector, Selector};
use dtc::link::{Decision, DriveUnit, Init, Sample, UnitSpeedSource};
use dtc::{DriveSettings, HysteresisTable};
use pmsm::Real;

/// A controller that takes one [`Sample`] per control period and returns its [`Decision`].
pub trait ControlLink: Send + Sync {
    /// One control step.
    fn step(&mut self, s: &Sample) -> Result<Decision>;
    /// Replaces the last decision by `s`, the state applied over [k, k+1] in its place (external
    /// control, [`DriveUnit::override_switch`]). A controller that cannot take it (a target,
    /// whose link protocol carries no override) refuses with a typed error naming
    /// `control.precision`, as Test 2's [`crate::test2::PairLink`] does.
    fn override_switch(&mut self, s: pmsm::SwitchState) -> Result<()> {
        let _ = s;
        Err(crate::error::config_err(
            "control.precision",
            format!("the `{}` controller takes no external actions", self.name()),
        ))
    }
    /// Short name for reports (`"host-f32"`, `"qemu"`).
    fn name(&self) -> &'static str;
    /// An exact copy of the controller state (for snapshots, [`crate::external`]); `None` if
    /// the controller cannot be copied (a target on the other end of a link).
    fn boxed_clone(&self) -> Option<Box<dyn ControlLink>> {
        None
    }
}

/// A copy of a link that [`ControlLink::boxed_clone`] could not copy: every step fails with a
/// typed error naming it (a snapshot of a processor-in-the-loop run cannot go on).
struct Detached(&'static str);

impl ControlLink for Detached {
    fn step(&mut self, _: &Sample) -> Result<Decision> {
        Err(crate::error::config_err(
            "control.precision",
            format!("a snapshot of a run with the `{}` controller cannot be stepped", self.0),
        ))
    }
    fn name(&self) -> &'static str {
        self.0
    }
}

impl Clone for Box<dyn ControlLink> {
    fn clone(&self) -> Self {
        self.boxed_clone().unwrap_or_else(|| Box::new(Detached(self.name())))
    }
}

/// The [`Init`] frame of a config (selector and speed source).
pub fn init_of(cfg: &Test1Config) -> Init {
    Init {
        neural: cfg.control.controller != ControllerKind::Dtc,
        speed_source: match cfg.control.speed_source {
            SpeedSource::Encoder => UnitSpeedSource::Encoder,
            SpeedSource::Mras => UnitSpeedSource::Mras,
        },
    }
}

/// The f32 drive unit of a Test 1 config: the settings of [`crate::test1::Test1Sim`] built in f32
/// (model = `[motor]` × `[control.model_scale]`, each parameter rounded to f32), the observer
/// parameters cast to f32, and the selector: the table with h_ψ, h_T rounded to f32, or `net`
/// (f64; `None`: the committed network of `control.dtnc_model`) cast to f32 as `crates/fw/build.rs` casts the weights.
pub fn unit_f32(cfg: &Test1Config, net: Option<nn::AnyMlp<f64>>) -> Result<DriveUnit<f32>> {
    let c = &cfg.control;
    let ms = c.model_scale;
    let model = cfg.motor.scaled(ms.rs, ms.ld, ms.lq, ms.flux_pm);
    let theta_e0 = pmsm::math::wrap_2pi(cfg.motor.p() * cfg.scenario.theta_mech0_rad);
    let settings = DriveSettings::<f32> {
        flux_cap_v_dc: c.flux_cap.then_some(f32::from_f64(cfg.inverter.v_dc_v)),
        theta_elec0: f32::from_f64(theta_e0),
        ..DriveSettings::from_motor(&model, c.control_period_s, c.speed_divider, c.flux_estimator, c.smc)
    };
    let selector = match c.controller {
        ControllerKind::Dtc => Selector::Table(HysteresisTable::new(
            f32::from_f64(c.flux_band_wb),
            f32::from_f64(c.torque_band_nm),
            c.zero_vector,
        )),
        ControllerKind::Dtnc | ControllerKind::AnnPwm => {
            let net = match net {
                Some(n) => n,
                None => crate::models::committed(c.dtnc_model)?,
            };
            Selector::Neural(NeuralSelector::new(net.cast::<f32>()))
        }
    };
    let mras = cfg.observer.params(&model, c.control_period_s, theta_e0).cast::<f32>();
    Ok(DriveUnit::new(&settings, mras, selector, init_of(cfg).speed_source)?)
}

/// The host f32 controller.
#[derive(Clone)]
pub struct HostF32 {
    unit: DriveUnit<f32>,
}

impl HostF32 {
    /// See [`unit_f32`].
    pub fn new(cfg: &Test1Config, net: Option<nn::AnyMlp<f64>>) -> Result<Self> {
        Ok(Self { unit: unit_f32(cfg, net)? })
    }
}

impl ControlLink for HostF32 {
    fn step(&mut self, s: &Sample) -> Result<Decision> {
        Ok(self.unit.step(s))
    }
    fn override_switch(&mut self, s: pmsm::SwitchState) -> Result<()> {
        self.unit.override_switch(s);
        Ok(())
    }
    fn name(&self) -> &'static str {
        "host-f32"
    }
    fn boxed_clone(&self) -> Option<Box<dyn ControlLink>> {
        Some(Box::new(self.clone()))
    }
}

/// The sample of control instant k: measured i_αβ [A] (as phase currents), V_dc [V],
/// (Ω* [rad/s], Ω̇* [rad/s²]), encoder (θ_e [rad], Ω [rad/s]) and the state applied over
/// [k−1, k], each rounded to f32.
pub fn sample(
    i_meas: pmsm::AlphaBeta<f64>,
    v_dc: f64,
    reference: (f64, f64),
    encoder: (f64, f64),
    applied: pmsm::SwitchState,
) -> Sample {
    let abc = i_meas.to_abc();
    Sample {
        i_a: abc.a as f32,
        i_b: abc.b as f32,
        v_dc: v_dc as f32,
        speed_ref: reference.0 as f32,
        accel_ref: reference.1 as f32,
        theta_enc: encoder.0 as f32,
        speed_enc: encoder.1 as f32,
        applied: applied.0,
    }
}

/// The f64 [`dtc::DriveOutput`] of a decision (what the trace and the data set log; the
/// estimator angle and the SMC internals other than Ω_f are not carried and stay 0).
pub fn drive_output(d: &Decision) -> dtc::DriveOutput<f64> {
    let f = |x: f32| x as f64;
    let mut out = dtc::DriveOutput::<f64> {
        switch: pmsm::SwitchState(d.switch & 0b111),
        torque_ref: f(d.torque_ref),
        flux_ref: f(d.flux_ref),
        ..Default::default()
    };
    out.estimate.torque = f(d.torque_est);
    out.estimate.magnitude = f(d.flux_est);
    out.estimate.psi = pmsm::AlphaBeta { alpha: f(d.psi_alpha), beta: f(d.psi_beta) };
    out.smc.speed_filtered = f(d.speed_filtered);
    out.smc.torque_ref = f(d.torque_ref);
    out
}
