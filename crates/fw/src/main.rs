//! # evtraction-fw — the drive controller as Cortex-M4F firmware (size probe)
//!
//! One full control step of the paper's configuration in `f32`, as it would run in the PWM/ADC
//! interrupt of a `thumbv7em-none-eabihf` microcontroller (spec motor-control §3.7 order):
//! 1. Clarke transform of the sampled phase currents;
//! 2. MRAS speed/angle observer ([`observer::Mras`], §5);
//! 3. flux/torque estimator, sliding-mode speed loop (every 5th step), MTPA flux reference and the
//!    DTNC 3-10-10-3 network as switching selector
//!    ([`dtc::DriveController`]`<f32, `[`dtc::dtnc::Selector`]`<f32>>`, §3, §4, §6, §7);
//!    the `Selector` enum keeps the hysteresis-table branch in the image too (about 0.6 KiB);
//! 4. the inverter voltage of the chosen state for the next step's estimators.
//!
//! It also links one step of the master–slave pair on a shared inverter ([`dtc::pair::PairDrive`]
//! `<f32>`, §2.3: two MRAS observers, two flux estimators, master selection by load angle, the
//! master's SMC + MTPA + hysteresis-table DTC), run when its own mailbox [`FW_PAIR_INPUTS`] gets a
//! new sample, so `scripts/fw-size.sh` can report what the pair adds (feature `pair`, default on;
//! `--no-default-features` builds the single drive alone).
//!
//! The network is the committed `models/dtnc-raw.json`, embedded as f32 constants by `build.rs`.
//! No heap, no runtime crate: [`Reset`] is the entry, linked by rust-lld with `link.x`. Inputs are
//! read with volatile loads from [`FW_INPUTS`] / [`FW_PAIR_INPUTS`] and the results written with
//! volatile stores to [`FW_OUTPUTS`] / [`FW_PAIR_OUTPUTS`] (in a real board these would be ADC
//! results and timer compare registers), so the optimiser cannot fold the controllers away.
//! `scripts/fw-size.sh` reports the section sizes and what each step reaches.
#![no_std]
#![no_main]
#![warn(missing_docs)]

use core::cell::UnsafeCell;
use core::mem::MaybeUninit;
use core::ptr::{addr_of, addr_of_mut};

#[cfg(feature = "pair")]
use dtc::ZeroVectorMode;
use dtc::dtnc::{NeuralSelector, Selector};
#[cfg(feature = "pair")]
use dtc::pair::{MasterRule, PairDrive, PairInputs, PairSettings, PairSpeedSource};
use dtc::{DriveController, DriveInputs, DriveSettings, FluxEstimatorKind, SmcParams};
use nn::{Dense, InputScaling, Mlp};
use observer::{Mras, MrasParams};
use pmsm::{Abc, AlphaBeta, MotorParams};

/// The committed DTNC network as f32 constants (generated).
#[allow(missing_docs, dead_code)]
mod weights {
    include!(concat!(env!("OUT_DIR"), "/dtnc_raw_weights.rs"));
}

/// Sampled inputs of one control period, filled by the ADC/DMA (here: by a debugger).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Inputs {
    /// Phase currents i_a, i_b [A] (i_c = −i_a − i_b).
    pub i_a: f32,
    /// See `i_a`.
    pub i_b: f32,
    /// DC-link voltage V_dc [V].
    pub v_dc: f32,
    /// Speed reference Ω* [rad/s].
    pub speed_ref: f32,
    /// Ω̇* [rad/s²].
    pub accel_ref: f32,
    /// Incremented by the ADC-complete interrupt: a new sample is ready when it changes.
    pub sequence: u32,
}

/// What one step hands to the PWM timer and to the telemetry.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Outputs {
    /// Switch state S_a S_b S_c (bits 2, 1, 0).
    pub switch: u32,
    /// Estimated mechanical speed Ω̂ [rad/s] (MRAS).
    pub speed_mech: f32,
    /// Estimated electrical angle θ̂_e [rad] (MRAS).
    pub theta_elec: f32,
    /// Torque reference T* [N·m].
    pub torque_ref: f32,
    /// Flux reference ψ* [Wb] (MTPA).
    pub flux_ref: f32,
    /// Estimated torque T̂_e [N·m].
    pub torque_est: f32,
    /// Sequence number of the sample these outputs belong to.
    pub sequence: u32,
}

/// Input mailbox (volatile loads only).
#[unsafe(no_mangle)]
pub static mut FW_INPUTS: Inputs =
    Inputs { i_a: 0.0, i_b: 0.0, v_dc: 400.0, speed_ref: 0.0, accel_ref: 0.0, sequence: 0 };

/// Output mailbox (volatile stores only).
#[unsafe(no_mangle)]
pub static mut FW_OUTPUTS: Outputs = Outputs {
    switch: 0,
    speed_mech: 0.0,
    theta_elec: 0.0,
    torque_ref: 0.0,
    flux_ref: 0.0,
    torque_est: 0.0,
    sequence: 0,
};

/// Sampled inputs of one control period of the shared-inverter pair (spec §2.3).
#[cfg(feature = "pair")]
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
#[cfg(feature = "pair")]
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
#[cfg(feature = "pair")]
#[unsafe(no_mangle)]
pub static mut FW_PAIR_INPUTS: PairMailboxIn =
    PairMailboxIn { i_a: [0.0; 2], i_b: [0.0; 2], speed_ref: 0.0, accel_ref: 0.0, sequence: 0 };

/// Pair output mailbox (volatile stores only).
#[cfg(feature = "pair")]
#[unsafe(no_mangle)]
pub static mut FW_PAIR_OUTPUTS: PairMailboxOut = PairMailboxOut {
    switch: 0,
    master: 0,
    speed_mech: [0.0; 2],
    torque_ref: 0.0,
    flux_ref: 0.0,
    sequence: 0,
};

/// The complete controller state (observer, drive controller with the network, last voltage).
struct Drive {
    mras: Mras<f32>,
    ctrl: DriveController<f32, Selector<f32>>,
    v_prev: AlphaBeta<f32>,
}

/// Control period T_s [s] (spec §3.6).
const TS: f64 = 20e-6;

impl Drive {
    /// The paper's configuration (Table 1 motor, spec defaults) in f32; `None` only if a constant
    /// failed validation, which the host tests rule out.
    fn new() -> Option<Self> {
        let motor = MotorParams::default();
        let settings =
            DriveSettings::<f32>::from_motor(&motor, TS, 5, FluxEstimatorKind::Pure, SmcParams::default());
        let net = Mlp::<f32, 3>::new(
            Dense { weights: weights::W1, biases: weights::B1 },
            Dense { weights: weights::W2, biases: weights::B2 },
            Dense { weights: weights::W3, biases: weights::B3 },
            InputScaling { h_torque_nm: weights::H_TORQUE_NM, h_flux_wb: weights::H_FLUX_WB },
        )
        .ok()?;
        let selector = Selector::Neural(NeuralSelector::new(net.into()));
        let mut mras_params = MrasParams::<f64>::for_motor(&motor);
        mras_params.ts_s = TS;
        let mras = Mras::new(mras_params.cast::<f32>()).ok()?;
        Some(Self { mras, ctrl: DriveController::new(&settings, selector), v_prev: AlphaBeta::ZERO })
    }

    /// One full control step (spec §3.7).
    #[inline(never)]
    fn step(&mut self, inp: &Inputs) -> Outputs {
        let i_ab = Abc { a: inp.i_a, b: inp.i_b, c: -inp.i_a - inp.i_b }.to_alpha_beta();
        let est = self.mras.update(i_ab, self.v_prev);
        let out = self.ctrl.update(&DriveInputs {
            i_ab,
            v_prev: self.v_prev,
            theta_elec: est.theta_elec,
            speed_mech: est.speed_mech,
            speed_ref: inp.speed_ref,
            accel_ref: inp.accel_ref,
            speed_elec: est.speed_elec,
        });
        self.v_prev = out.switch.voltage(inp.v_dc);
        Outputs {
            switch: u32::from(out.switch.0),
            speed_mech: est.speed_mech,
            theta_elec: est.theta_elec,
            torque_ref: out.torque_ref,
            flux_ref: out.flux_ref,
            torque_est: out.estimate.torque,
            sequence: inp.sequence,
        }
    }
}

/// The master–slave pair on one inverter (spec §2.3) in f32: Table 1 machines, the spec's
/// defaults (h_ψ = 2 mWb, h_T = 0.5 N·m, minimum-switching zero vectors, MRAS per machine, master by
/// load angle with h_ms = 1°, 1 ms dwell), V_dc = 400 V.
#[cfg(feature = "pair")]
struct Pair {
    drive: PairDrive<f32>,
}

#[cfg(feature = "pair")]
impl Pair {
    /// `None` only if a constant failed validation, which the host tests rule out.
    fn new() -> Option<Self> {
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
    fn step(&mut self, inp: &PairMailboxIn) -> PairMailboxOut {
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

/// Statically allocated storage for the controller (counted in `.bss`).
struct Slot<T>(UnsafeCell<MaybeUninit<T>>);
// SAFETY: only `Reset` (a single thread of execution) touches the slot.
unsafe impl<T> Sync for Slot<T> {}
static DRIVE: Slot<Drive> = Slot(UnsafeCell::new(MaybeUninit::uninit()));
#[cfg(feature = "pair")]
static PAIR: Slot<Pair> = Slot(UnsafeCell::new(MaybeUninit::uninit()));

unsafe extern "C" {
    static mut __sbss: u32;
    static mut __ebss: u32;
    static mut __sdata: u32;
    static mut __edata: u32;
    static __sidata: u32;
}

/// Zeroes `.bss` and copies `.data` from flash (what a runtime crate would do before `main`).
///
/// # Safety
/// Must run once, first, before anything reads a static.
unsafe fn init_ram() {
    // SAFETY: the linker script defines word-aligned bounds with start ≤ end.
    unsafe {
        let mut p = addr_of_mut!(__sbss);
        while p < addr_of_mut!(__ebss) {
            p.write_volatile(0);
            p = p.add(1);
        }
        let (mut d, mut s) = (addr_of_mut!(__sdata), addr_of!(__sidata));
        while d < addr_of_mut!(__edata) {
            d.write_volatile(s.read());
            d = d.add(1);
            s = s.add(1);
        }
    }
}

/// Reset handler: initialises RAM and the controllers, then runs one controller step per new
/// sample of each mailbox, forever.
///
/// # Safety
/// Called by the hardware only (vector table).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn Reset() -> ! {
    // SAFETY: first code after reset; single thread of execution.
    unsafe { init_ram() };
    let Some(drive) = Drive::new() else { halt() };
    // SAFETY: each slot is written once here and only used through `drive` / `pair` below.
    let drive = unsafe { (*DRIVE.0.get()).write(drive) };
    #[cfg(feature = "pair")]
    let Some(pair) = Pair::new() else { halt() };
    // SAFETY: as above.
    #[cfg(feature = "pair")]
    let pair = unsafe { (*PAIR.0.get()).write(pair) };
    let mut last = u32::MAX;
    #[cfg(feature = "pair")]
    let mut last_pair = u32::MAX;
    loop {
        // SAFETY: plain-old-data mailboxes, accessed only with volatile operations.
        let inp = unsafe { addr_of!(FW_INPUTS).read_volatile() };
        if inp.sequence != last {
            last = inp.sequence;
            let out = drive.step(&inp);
            // SAFETY: as above.
            unsafe { addr_of_mut!(FW_OUTPUTS).write_volatile(out) };
        }
        #[cfg(feature = "pair")]
        {
            // SAFETY: as above.
            let inp = unsafe { addr_of!(FW_PAIR_INPUTS).read_volatile() };
            if inp.sequence != last_pair {
                last_pair = inp.sequence;
                let out = pair.step(&inp);
                // SAFETY: as above.
                unsafe { addr_of_mut!(FW_PAIR_OUTPUTS).write_volatile(out) };
            }
        }
    }
}

/// Reset vector, placed after the initial stack pointer by `link.x`.
#[unsafe(link_section = ".vector_table.reset")]
#[unsafe(no_mangle)]
pub static RESET_VECTOR: unsafe extern "C" fn() -> ! = Reset;

fn halt() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
