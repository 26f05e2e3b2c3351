//! # evtraction-fw — the drive controller as Cortex-M4F firmware
//!
//! The paper's controller in `f32` ([`dtc::link::DriveUnit`]: Clarke transform, MRAS observer
//! §5, flux/torque estimator, sliding-mode speed loop every 5th step, MTPA, and the DTNC
//! 3-10-10-3 network or the hysteresis table as selector, spec motor-control §3.7 order), as it
//! runs in the PWM/ADC interrupt of a `thumbv7em-none-eabihf` microcontroller. The image boots on
//! QEMU's `mps2-an386` (Cortex-M4 with FPU) and serves the processor-in-the-loop protocol of
//! [`dtc::link`] on CMSDK UART0:
//! * `Init` (selector, speed source) → the controller is (re)built in static memory → `Ready`;
//! * `Sample` (phase currents, V_dc, Ω*, Ω̇*, encoder θ_e and Ω, applied S(k−1)) → one
//!   [`Drive::step`] timed with SysTick → `Decision` (S(k) and the estimates);
//! * `PairInit` (inverter index, speed source, initial master, ω̂_e(0), flying-start preset, SMC
//!   tuning) → that inverter's master–slave pair drive ([`pair::Pair`], spec §2.3, Test 2) is
//!   (re)built in static memory → `Ready`;
//! * `PairSample` (both machines' phase currents and encoder values, Ω*, Ω̇*) → one
//!   [`pair::Pair::step`] timed with SysTick → `PairDecision`;
//! * a stats request → `Stats` (steps, ticks, peak stack by painting, tick calibration).
//!
//! The pair drives are feature `pair` (default on; `--no-default-features` builds the single
//! drive alone, so `scripts/fw-size.sh` can report what the pair adds).
//!
//! The network is the committed `models/dtnc-raw.json`, embedded as f32 constants by `build.rs`
//! with the host's cast. No heap, no runtime crate: [`rt`] has the vector table and the reset
//! handler, linked by rust-lld with `link.x`.
#![no_std]
#![no_main]
#![warn(missing_docs)]

mod board;
#[cfg(feature = "pair")]
mod pair;
mod rt;

use core::cell::UnsafeCell;
use core::mem::MaybeUninit;

use dtc::dtnc::{NeuralSelector, Selector};
use dtc::link::{self, Decision, DriveUnit, Init, Ready, Sample, Stats};
use dtc::{DriveSettings, FluxEstimatorKind, HysteresisTable, SmcParams, ZeroVectorMode};
use nn::{Dense, InputScaling, Mlp};
use observer::MrasParams;
use pmsm::{MotorParams, Real};

/// The committed DTNC network as f32 constants (generated).
#[allow(missing_docs, dead_code)]
mod weights {
    include!(concat!(env!("OUT_DIR"), "/dtnc_raw_weights.rs"));
}

/// Control period T_s [s] (spec §3.6).
pub const TS: f64 = 20e-6;
/// Speed loop every N_ω = 5 control periods (spec §6).
const SPEED_DIVIDER: u32 = 5;
/// Hysteresis half-bands h_ψ [Wb], h_T [N·m] of the table selector (spec §3.3 defaults).
const FLUX_BAND_WB: f64 = 0.002;
const TORQUE_BAND_NM: f64 = 0.5;

/// The controller state of the drive.
pub struct Drive {
    unit: DriveUnit<f32>,
}

impl Drive {
    /// The paper's configuration (Table 1 motor, spec defaults) in f32 with the selector and
    /// speed source of `init`; `None` only if a constant failed validation.
    fn new(init: &Init) -> Option<Self> {
        let motor = MotorParams::default();
        let settings = DriveSettings::<f32>::from_motor(
            &motor,
            TS,
            SPEED_DIVIDER,
            FluxEstimatorKind::Pure,
            SmcParams::default(),
        );
        let selector = if init.neural {
            let net = Mlp::<f32, 3>::new(
                Dense { weights: weights::W1, biases: weights::B1 },
                Dense { weights: weights::W2, biases: weights::B2 },
                Dense { weights: weights::W3, biases: weights::B3 },
                InputScaling { h_torque_nm: weights::H_TORQUE_NM, h_flux_wb: weights::H_FLUX_WB },
            )
            .ok()?;
            Selector::Neural(NeuralSelector::new(net.into()))
        } else {
            Selector::Table(HysteresisTable::new(
                f32::from_f64(FLUX_BAND_WB),
                f32::from_f64(TORQUE_BAND_NM),
                ZeroVectorMode::MinSwitching,
            ))
        };
        let mut mras = MrasParams::<f64>::for_motor(&motor);
        mras.ts_s = TS;
        let unit = DriveUnit::new(&settings, mras.cast::<f32>(), selector, init.speed_source).ok()?;
        Some(Self { unit })
    }

    /// One full control step (spec §3.7).
    #[inline(never)]
    fn step(&mut self, s: &Sample) -> Decision {
        self.unit.step(s)
    }
}

/// Statically allocated storage (counted in `.bss`).
struct Slot<T>(UnsafeCell<MaybeUninit<T>>);
// SAFETY: only `main` (a single thread of execution) touches the slots.
unsafe impl<T> Sync for Slot<T> {}
static DRIVE: Slot<Drive> = Slot(UnsafeCell::new(MaybeUninit::uninit()));
/// The pair drives of inverters A and B (Test 2).
#[cfg(feature = "pair")]
static PAIRS: [Slot<pair::Pair>; 2] = [const { Slot(UnsafeCell::new(MaybeUninit::uninit())) }; 2];

/// Receive buffer of one frame payload.
type Payload = [u8; link::MAX_TO_TARGET_LEN];

/// Reads one host → target frame: skips to the sync byte, then kind and payload. Returns the
/// kind and the payload length.
fn read_frame(buf: &mut Payload) -> (u8, usize) {
    loop {
        if board::read_byte() != link::SYNC_TO_TARGET {
            continue;
        }
        let kind = board::read_byte();
        let Some(n) = link::to_target_len(kind) else { continue };
        for b in buf.iter_mut().take(n) {
            *b = board::read_byte();
        }
        return (kind, n);
    }
}

/// Adds one step of `dt` ticks to the counters.
fn count(stats: &mut Stats, dt: u32) {
    stats.steps += 1;
    stats.ticks_total += u64::from(dt);
    stats.ticks_min = stats.ticks_min.min(dt);
    stats.ticks_max = stats.ticks_max.max(dt);
}

/// After reset: peripherals, tick calibration, stack painting, then one frame at a time forever.
fn main() -> ! {
    board::init();
    let calib_ticks = board::calibrate(link::CALIB_LOOPS);
    let mut drive: Option<&mut Drive> = None;
    #[cfg(feature = "pair")]
    let mut pairs: [Option<&mut pair::Pair>; 2] = [None, None];
    let mut stats = Stats { ticks_min: u32::MAX, calib_ticks, ..Stats::default() };
    let mut buf: Payload = [0u8; link::MAX_TO_TARGET_LEN];
    let top = rt::paint_stack();
    loop {
        let (kind, n) = read_frame(&mut buf);
        let payload = &buf[..n];
        match kind {
            link::KIND_INIT => {
                let Some(init) = Init::decode(payload) else { continue };
                let Some(d) = Drive::new(&init) else { rt::halt() };
                // SAFETY: the previous controller (if any) is no longer referenced.
                drive = Some(unsafe { (*DRIVE.0.get()).write(d) });
                stats = Stats { ticks_min: u32::MAX, calib_ticks, ..Stats::default() };
                board::write(&Ready { version: link::VERSION }.encode());
            }
            link::KIND_SAMPLE => {
                let (Some(d), Some(s)) = (drive.as_deref_mut(), Sample::decode(payload)) else { continue };
                let t0 = board::ticks();
                let out = d.step(&s);
                count(&mut stats, board::elapsed(t0, board::ticks()));
                board::write(&out.encode());
            }
            #[cfg(feature = "pair")]
            link::KIND_PAIR_INIT => {
                let Some(init) = link::PairInit::decode(payload) else { continue };
                let side = usize::from(init.side);
                let Some(slot) = PAIRS.get(side) else { continue };
                let Some(p) = pair::Pair::new(&init) else { rt::halt() };
                // SAFETY: the previous drive of this inverter (if any) is no longer referenced.
                pairs[side] = Some(unsafe { (*slot.0.get()).write(p) });
                stats = Stats { ticks_min: u32::MAX, calib_ticks, ..Stats::default() };
                board::write(&Ready { version: link::VERSION }.encode());
            }
            #[cfg(feature = "pair")]
            link::KIND_PAIR_SAMPLE => {
                let Some(s) = link::PairSample::decode(payload) else { continue };
                let Some(Some(p)) = pairs.get_mut(usize::from(s.side)) else { continue };
                let t0 = board::ticks();
                let out = p.step(&s);
                count(&mut stats, board::elapsed(t0, board::ticks()));
                board::write(&out.encode());
            }
            link::KIND_STATS => {
                stats.stack_peak_bytes = rt::stack_peak(top);
                board::write(&stats.encode());
            }
            _ => {}
        }
    }
}
