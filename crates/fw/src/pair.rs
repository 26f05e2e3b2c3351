//! The master–slave pair drive of one shared inverter (spec motor-control §2.3, §3.7) in f32,
//! as Test 2 runs it on each of its two inverters ([`dtc::link::PairUnit`]): built by a
//! [`PairInit`] frame, stepped by [`PairSample`] frames.

use crate::TS;
use dtc::ZeroVectorMode;
use dtc::link::{PairDecision, PairInit, PairSample, PairUnit};
use dtc::pair::{MasterRule, PairSettings};
use dtc::{DriveSettings, FluxEstimatorKind};
use observer::MrasParams;
use pmsm::{MotorParams, Real};

/// Minimum dwell between master changes in control steps: 1 ms / T_s.
const DWELL_STEPS: u64 = 50;

/// One inverter's pair drive.
pub struct Pair {
    unit: PairUnit<f32>,
}

impl Pair {
    /// Test 2's pair drive (Table 1 machines, h_ψ = 2 mWb, h_T = 0.5 N·m, minimum-switching zero
    /// vectors, pure estimator, speed loop every 5th period, an MRAS per machine, master by load
    /// angle with h_ms = 1°, τ_ms = 50 ms and a 1 ms dwell, V_dc = 400 V) with what `init` carries:
    /// speed source, the mechanical speed observer (J, ω_o) if on, initial master, ω̂_e(0), flying-start
    /// preset and SMC tuning. Every f64 value is
    /// rounded to f32 as the host's `control.precision = "f32"` rounds it. `None` only if a value
    /// fails validation.
    pub fn new(init: &PairInit) -> Option<Self> {
        let motor = MotorParams::default();
        let mut mras = MrasParams::<f64>::for_motor(&motor);
        mras.ts_s = TS;
        mras.speed_elec0 = init.speed_elec0;
        let t = f32::from_f64;
        let set = PairSettings::<f32> {
            drive: DriveSettings::from_motor(&motor, TS, 5, FluxEstimatorKind::Pure, init.smc),
            flux_band_wb: t(0.002),
            torque_band_nm: t(0.5),
            zero_vector: ZeroVectorMode::MinSwitching,
            mras: mras.cast::<f32>(),
            speed_source: init.speed_source,
            speed_observer: init.speed_observer_params(motor.p(), TS),
            rule: MasterRule::LoadAngle,
            angle_hysteresis_rad: t(1f64.to_radians()),
            speed_hysteresis_rad_s: t(0.05),
            torque_hysteresis_nm: t(1.0),
            selection_filter_tau_s: t(0.05),
            dwell_steps: DWELL_STEPS,
            initial_master: usize::from(init.initial_master),
            v_dc_v: t(400.0),
            delay_one_sample: false,
        };
        Some(Self { unit: PairUnit::new(set, init).ok()? })
    }

    /// One control step of the pair (spec §3.7 with §2.3).
    #[inline(never)]
    pub fn step(&mut self, s: &PairSample) -> PairDecision {
        self.unit.decide(s)
    }
}
