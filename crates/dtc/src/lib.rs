//! # dtc — direct torque control of an IPMSM
//!
//! Controller crate of evtraction (spec `motor-control.md` §3, §4, §6), generic over the scalar
//! [`pmsm::Real`] (f64 in the simulator, f32 on a Cortex-M4F):
//! * [`flux_estimator`]: voltage-model flux and torque estimator (`Pure`, `Hybrid`), §3.1–3.2;
//! * [`hysteresis`]: flux (2-level) and torque (3-level) comparators, §3.3;
//! * [`sector`]: sector detection, §3.4;
//! * [`switching_table`]: the Takahashi table with both zero-vector modes, §3.5;
//! * [`mtpa`]: T* → MTPA currents → ψ*, base speed and end-of-MTPA, §4;
//! * [`field_weakening`]: the voltage limit, MTPV and the flux/torque references above base
//!   speed (beyond the paper, off by default);
//! * [`speed_controller`]: the sliding-mode speed loop with anti-windup and the reference profiles, §6;
//! * [`controller`]: the composition in the order of §3.7;
//! * [`link`]: the controller as deployed (MRAS + drive) and the processor-in-the-loop frames;
//! * [`pair`]: two machines on one inverter, master–slave DTC with an MRAS per machine, §2.3.
//!
//! Controllers cannot fail in `update`: they saturate.
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod controller;
pub mod dtnc;
pub mod field_weakening;
pub mod flux_estimator;
pub mod hysteresis;
pub mod link;
pub mod mtpa;
pub mod pair;
pub mod sector;
pub mod speed_controller;
pub mod switching_table;

pub use controller::{
    DriveController, DriveInputs, DriveOutput, DriveSettings, FieldWeakeningSettings, HysteresisTable,
    SwitchSelector,
};
pub use field_weakening::{FieldWeakening, FwReference, LimitKind};
pub use flux_estimator::{FluxEstimate, FluxEstimator, FluxEstimatorKind};
pub use mtpa::{FluxRefTable, Mtpa};
pub use speed_controller::{SlidingModeController, SmcParams, SpeedProfile};
pub use switching_table::ZeroVectorMode;
