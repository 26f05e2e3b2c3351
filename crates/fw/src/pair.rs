//! The master–slave pair step on one inverter (spec §2.3), linked for the size report only: it
//! runs when its mailbox [`FW_PAIR_INPUTS`] gets a new sample (written by a debugger).

use crate::TS;
use dtc::ZeroVectorMode;
use dtc::pair::{MasterRule, PairDrive, PairInputs, PairSettings, PairSpeedSource};
use dtc::{DriveSettings, FluxEstimatorKind, SmcParams};
use observer::MrasParams;
use pmsm::{Abc, AlphaBeta, MotorParams};

/// Sampled inputs of one control period of the shared-inverter pair (spec §2.3).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct PairMailboxIn {
    /// Phase currents i_a, i_b of machine 1 and 2 [A] (i_c = −i_a − i_b).
    pub i_a: [f32; 2],
    /// See `i_a`.
    pub i_b: [f32; 2],
    /// Speed reference Ω* [rad/s].
    pub speed_ref: f32,
    /// Ω̇* [rad/s²].
    pub accel_ref: f32,
    /// Incremented by the ADC-complete interrupt: a new sample is ready when it changes.
    pub sequence: u32,
}

/// What one pair step hands to the PWM timer and to the telemetry.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct PairMailboxOut {
    /// Switch state S_a S_b S_c (bits 2, 1, 0) of the shared inverter.
    pub switch: u32,
    /// Master index (0 or 1).
    pub master: u32,
    /// Estimated mechanical speed Ω̂ of each machine [rad/s] (MRAS).
    pub speed_mech: [f32; 2],
    /// Torque reference T* [N·m].
    pub torque_ref: f32,
    /// Flux reference ψ* [Wb] (MTPA).
    pub flux_ref: f32,
    /// Sequence number of the sample these outputs belong to.
    pub sequence: u32,
}

/// Pair input mailbox (volatile loads only).
#[unsafe(no_mangle)]
pub static mut FW_PAIR_INPUTS: PairMailboxIn =
    PairMailboxIn { i_a: [0.0; 2], i_b: [0.0; 2], speed_ref: 0.0, accel_ref: 0.0, sequence: 0 };

/// Pair output mailbox (volatile stores only).
#[unsafe(no_mangle)]
pub static mut FW_PAIR_OUTPUTS: PairMailboxOut = PairMailboxOut {
    switch: 0,
    master: 0,
    speed_mech: [0.0; 2],
    torque_ref: 0.0,
    flux_ref: 0.0,
    sequence: 0,
};

/// The master–slave pair on one inverter (spec §2.3) in f32: Table 1 machines, the spec's
/// defaults (h_ψ = 2 mWb, h_T = 0.5 N·m, minimum-switching zero vectors, MRAS per machine, master by
/// load angle with h_ms = 1°, 1 ms dwell), V_dc = 400 V.
pub struct Pair {
    drive: PairDrive<f32>,
}

impl Pair {
    /// `None` only if a constant failed validation, which the host tests rule out.
    pub fn new() -> Option<Self> {
        let motor = MotorParams::default();
        let mut mras = MrasParams::<f64>::for_motor(&motor);
        mras.ts_s = TS;
        let set = PairSettings::<f32> {
            drive: DriveSettings::from_motor(&motor, TS, 5, FluxEstimatorKind::Pure, SmcParams::default()),
            flux_band_wb: 0.002,
            torque_band_nm: 0.5,
            zero_vector: ZeroVectorMode::MinSwitching,
            mras: mras.cast::<f32>(),
            speed_source: PairSpeedSource::Mras,
            rule: MasterRule::LoadAngle,
            angle_hysteresis_rad: 1f32.to_radians(),
            speed_hysteresis_rad_s: 0.05,
            torque_hysteresis_nm: 1.0,
            selection_filter_tau_s: 0.05,
            dwell_steps: 50,
            initial_master: 0,
            v_dc_v: 400.0,
            delay_one_sample: false,
        };
        Some(Self { drive: PairDrive::new(set).ok()? })
    }

    /// One control step of the pair (spec §3.7 with §2.3).
    #[inline(never)]
    pub fn step(&mut self, inp: &PairMailboxIn) -> PairMailboxOut {
        let i_ab: [AlphaBeta<f32>; 2] = core::array::from_fn(|m| {
            Abc { a: inp.i_a[m], b: inp.i_b[m], c: -inp.i_a[m] - inp.i_b[m] }.to_alpha_beta()
        });
        let out = self.drive.update(&PairInputs {
            i_ab,
            speed_ref: inp.speed_ref,
            accel_ref: inp.accel_ref,
            ..PairInputs::default()
        });
        PairMailboxOut {
            switch: u32::from(out.switch.0),
            master: out.master as u32,
            speed_mech: out.speed_mech,
            torque_ref: out.torque_ref,
            flux_ref: out.flux_ref,
            sequence: inp.sequence,
        }
    }
}
