//! The drive controller as deployed on a microcontroller, and the binary frames that carry one
//! control period between the host plant and the controller (processor-in-the-loop, spec
//! motor-control §3.7 order; the same code runs on the host at f32 and in `crates/fw`).
//!
//! [`DriveUnit`] is one sensorless/sensored DTC or DTNC drive: Clarke transform of the sampled
//! phase currents, MRAS observer (§5), estimator → speed loop → MTPA → selector
//! ([`DriveController`], §3, §4, §6, §7), with the voltage over the previous period
//! v(k−1) = S(k−1)·V_dc computed from the switch state the inverter applied and the sampled V_dc.
//!
//! Frames (little endian, no padding): a sync byte, a kind byte, a fixed payload per kind.
//! * host → target: [`Init`] (selector and speed source), [`Sample`] (one control period),
//!   a stats request ([`KIND_STATS`], no payload);
//! * target → host: [`Ready`], [`Decision`], [`Stats`].
//!
//! [`pair`] adds Test 2's master–slave pair drives ([`PairUnit`]) and their frames.

use crate::controller::{DriveController, DriveInputs, DriveSettings};
use crate::dtnc::Selector;
use observer::{Mras, MrasParams};
use pmsm::inverter::SwitchState;
use pmsm::math::Real;
use pmsm::{Abc, ParamError};

pub mod pair;
pub use pair::{
    KIND_PAIR_DECISION, KIND_PAIR_INIT, KIND_PAIR_SAMPLE, PairDecision, PairInit, PairSample, PairUnit,
};

/// First byte of a host → target frame.
pub const SYNC_TO_TARGET: u8 = 0xA5;
/// First byte of a target → host frame.
pub const SYNC_TO_HOST: u8 = 0x5A;
/// Kind byte of [`Init`].
pub const KIND_INIT: u8 = 1;
/// Kind byte of [`Sample`].
pub const KIND_SAMPLE: u8 = 2;
/// Kind byte of a stats request (host → target) and of [`Stats`] (target → host).
pub const KIND_STATS: u8 = 3;
/// Kind byte of [`Ready`].
pub const KIND_READY: u8 = 4;
/// Kind byte of [`Decision`].
pub const KIND_DECISION: u8 = 5;
/// Protocol version carried by [`Ready`] (2: the pair frames of [`pair`]).
pub const VERSION: u32 = 2;

/// Longest host → target payload [bytes] (a receive buffer of this size takes every frame).
pub const MAX_TO_TARGET_LEN: usize = PairInit::LEN;

/// Payload length of a host → target frame of `kind` [bytes] (the two header bytes excluded).
pub const fn to_target_len(kind: u8) -> Option<usize> {
    match kind {
        KIND_INIT => Some(2),
        KIND_SAMPLE => Some(Sample::LEN),
        KIND_STATS => Some(0),
        KIND_PAIR_INIT => Some(PairInit::LEN),
        KIND_PAIR_SAMPLE => Some(PairSample::LEN),
        _ => None,
    }
}

/// Payload length of a target → host frame of `kind` [bytes] (the two header bytes excluded).
pub const fn to_host_len(kind: u8) -> Option<usize> {
    match kind {
        KIND_READY => Some(4),
        KIND_DECISION => Some(Decision::LEN),
        KIND_STATS => Some(STATS_LEN),
        KIND_PAIR_DECISION => Some(PairDecision::LEN),
        _ => None,
    }
}

/// Payload length of [`Stats`].
pub const STATS_LEN: usize = 28;
/// Iterations of the target's calibration loop (`subs` + `bne`: 2 instructions each).
pub const CALIB_LOOPS: u32 = 100_000;

/// Where the speed loop takes Ω and the `Hybrid` estimator θ_e.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitSpeedSource {
    /// The encoder values of the [`Sample`].
    Encoder,
    /// The MRAS estimates (sensorless, the paper's configuration).
    Mras,
}

/// Which switching selector (host → target, once).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Init {
    /// `true`: the DTNC network; `false`: hysteresis comparators and the switching table.
    pub neural: bool,
    /// Speed/angle source.
    pub speed_source: UnitSpeedSource,
}

impl Init {
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 4] {
        [SYNC_TO_TARGET, KIND_INIT, self.neural as u8, (self.speed_source == UnitSpeedSource::Mras) as u8]
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let src = match *p.get(1)? {
            0 => UnitSpeedSource::Encoder,
            1 => UnitSpeedSource::Mras,
            _ => return None,
        };
        Some(Self { neural: *p.first()? != 0, speed_source: src })
    }
}

/// Reply to [`Init`]: the target is configured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ready {
    /// [`VERSION`] of the target.
    pub version: u32,
}

impl Ready {
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 6] {
        let v = self.version.to_le_bytes();
        [SYNC_TO_HOST, KIND_READY, v[0], v[1], v[2], v[3]]
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        Some(Self { version: u32::from_le_bytes(p.get(..4)?.try_into().ok()?) })
    }
}

fn put(buf: &mut [u8], at: &mut usize, x: f32) {
    buf[*at..*at + 4].copy_from_slice(&x.to_le_bytes());
    *at += 4;
}

fn get(p: &[u8], at: &mut usize) -> Option<f32> {
    let b = p.get(*at..*at + 4)?;
    *at += 4;
    Some(f32::from_le_bytes(b.try_into().ok()?))
}

/// What the ADC, the encoder and the reference generator give one control period (host → target).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Phase currents i_a, i_b at instant k [A] (i_c = −i_a − i_b).
    pub i_a: f32,
    /// See `i_a`.
    pub i_b: f32,
    /// DC-link voltage V_dc [V].
    pub v_dc: f32,
    /// Speed reference Ω* [rad/s].
    pub speed_ref: f32,
    /// Ω̇* [rad/s²].
    pub accel_ref: f32,
    /// Encoder electrical angle θ_e [rad] (used with [`UnitSpeedSource::Encoder`]).
    pub theta_enc: f32,
    /// Encoder mechanical speed Ω [rad/s] (used with [`UnitSpeedSource::Encoder`]).
    pub speed_enc: f32,
    /// Switch state S(k−1) the inverter applied over [k−1, k] (bits S_a S_b S_c = 2, 1, 0).
    pub applied: u8,
}

impl Sample {
    /// Payload length [bytes].
    pub const LEN: usize = 7 * 4 + 1;
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 2 + Self::LEN] {
        let mut b = [0u8; 2 + Self::LEN];
        b[0] = SYNC_TO_TARGET;
        b[1] = KIND_SAMPLE;
        let mut at = 2;
        for x in
            [self.i_a, self.i_b, self.v_dc, self.speed_ref, self.accel_ref, self.theta_enc, self.speed_enc]
        {
            put(&mut b, &mut at, x);
        }
        b[at] = self.applied;
        b
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let mut at = 0;
        Some(Self {
            i_a: get(p, &mut at)?,
            i_b: get(p, &mut at)?,
            v_dc: get(p, &mut at)?,
            speed_ref: get(p, &mut at)?,
            accel_ref: get(p, &mut at)?,
            theta_enc: get(p, &mut at)?,
            speed_enc: get(p, &mut at)?,
            applied: *p.get(at)?,
        })
    }
}

/// What one controller step decided, with the estimates the trace logs (target → host).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Decision {
    /// S(k) (bits S_a S_b S_c = 2, 1, 0).
    pub switch: u8,
    /// MRAS Ω̂ [rad/s].
    pub speed_est: f32,
    /// MRAS θ̂_e [rad].
    pub theta_est: f32,
    /// Speed-loop filtered speed Ω_f [rad/s].
    pub speed_filtered: f32,
    /// T* [N·m].
    pub torque_ref: f32,
    /// ψ* [Wb].
    pub flux_ref: f32,
    /// T̂_e [N·m].
    pub torque_est: f32,
    /// |ψ̂_s| [Wb].
    pub flux_est: f32,
    /// ψ̂_α [Wb].
    pub psi_alpha: f32,
    /// ψ̂_β [Wb].
    pub psi_beta: f32,
}

impl Decision {
    /// Payload length [bytes].
    pub const LEN: usize = 1 + 9 * 4;
    fn fields(&self) -> [f32; 9] {
        [
            self.speed_est,
            self.theta_est,
            self.speed_filtered,
            self.torque_ref,
            self.flux_ref,
            self.torque_est,
            self.flux_est,
            self.psi_alpha,
            self.psi_beta,
        ]
    }
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 2 + Self::LEN] {
        let mut b = [0u8; 2 + Self::LEN];
        b[0] = SYNC_TO_HOST;
        b[1] = KIND_DECISION;
        b[2] = self.switch;
        let mut at = 3;
        for x in self.fields() {
            put(&mut b, &mut at, x);
        }
        b
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let mut at = 1;
        Some(Self {
            switch: *p.first()?,
            speed_est: get(p, &mut at)?,
            theta_est: get(p, &mut at)?,
            speed_filtered: get(p, &mut at)?,
            torque_ref: get(p, &mut at)?,
            flux_ref: get(p, &mut at)?,
            torque_est: get(p, &mut at)?,
            flux_est: get(p, &mut at)?,
            psi_alpha: get(p, &mut at)?,
            psi_beta: get(p, &mut at)?,
        })
    }
}

/// Counters measured on the target (target → host, on request).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Controller steps run.
    pub steps: u32,
    /// Sum of the timer ticks spent in the steps.
    pub ticks_total: u64,
    /// Fewest ticks of one step.
    pub ticks_min: u32,
    /// Most ticks of one step.
    pub ticks_max: u32,
    /// Peak stack below the main loop's stack pointer [bytes] (stack painting).
    pub stack_peak_bytes: u32,
    /// Ticks of the calibration loop of 2·[`CALIB_LOOPS`] + 1 instructions.
    pub calib_ticks: u32,
}

impl Stats {
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 2 + STATS_LEN] {
        let mut b = [0u8; 2 + STATS_LEN];
        b[0] = SYNC_TO_HOST;
        b[1] = KIND_STATS;
        b[2..6].copy_from_slice(&self.steps.to_le_bytes());
        b[6..14].copy_from_slice(&self.ticks_total.to_le_bytes());
        b[14..18].copy_from_slice(&self.ticks_min.to_le_bytes());
        b[18..22].copy_from_slice(&self.ticks_max.to_le_bytes());
        b[22..26].copy_from_slice(&self.stack_peak_bytes.to_le_bytes());
        b[26..30].copy_from_slice(&self.calib_ticks.to_le_bytes());
        b
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let u = |a: usize| Some(u32::from_le_bytes(p.get(a..a + 4)?.try_into().ok()?));
        Some(Self {
            steps: u(0)?,
            ticks_total: u64::from_le_bytes(p.get(4..12)?.try_into().ok()?),
            ticks_min: u(12)?,
            ticks_max: u(16)?,
            stack_peak_bytes: u(20)?,
            calib_ticks: u(24)?,
        })
    }
}

/// One drive controller as deployed (see the module documentation), generic over the scalar.
#[derive(Clone, Debug)]
pub struct DriveUnit<T: Real> {
    mras: Mras<T>,
    ctrl: DriveController<T, Selector<T>>,
    source: UnitSpeedSource,
    pole_pairs: T,
}

impl<T: Real> DriveUnit<T> {
    /// Builds the unit from the controller settings, the observer parameters (both already in
    /// `T`), the selector and the speed source.
    pub fn new(
        settings: &DriveSettings<T>,
        mras: MrasParams<T>,
        selector: Selector<T>,
        source: UnitSpeedSource,
    ) -> Result<Self, ParamError> {
        let pole_pairs = settings.model.pole_pairs;
        Ok(Self {
            mras: Mras::new(mras)?,
            ctrl: DriveController::new(settings, selector),
            source,
            pole_pairs,
        })
    }

    /// Replaces the last decision by `s`, the state applied over [k, k+1] in its place (external
    /// control): the selector's memory S(k) then holds `s` (the table's min-switching zero-vector
    /// choice at k+1 minimises leg toggles from it, [`DriveController::set_last_choice`]). The
    /// v(k) of the next step is rebuilt from [`Sample::applied`], which the host sets to `s`.
    pub fn override_switch(&mut self, s: SwitchState) {
        self.ctrl.set_last_choice(s);
    }

    /// One control step (spec §3.7): i_αβ = Clarke(i_a, i_b, −i_a − i_b), v(k−1) = S(k−1)·V_dc,
    /// MRAS update, then the drive controller with Ω and θ_e from the chosen source and
    /// ω_e = p·Ω for the optional flux cap. Inputs are rounded to `T` once, here.
    #[inline]
    pub fn step(&mut self, s: &Sample) -> Decision {
        let c = |x: f32| T::from_f64(x as f64);
        let (a, b) = (c(s.i_a), c(s.i_b));
        let i_ab = Abc { a, b, c: -a - b }.to_alpha_beta();
        let v_prev = SwitchState(s.applied & 0b111).voltage(c(s.v_dc));
        let est = self.mras.update(i_ab, v_prev);
        let (theta, speed) = match self.source {
            UnitSpeedSource::Encoder => (c(s.theta_enc), c(s.speed_enc)),
            UnitSpeedSource::Mras => (est.theta_elec, est.speed_mech),
        };
        let out = self.ctrl.update(&DriveInputs {
            i_ab,
            v_prev,
            theta_elec: theta,
            speed_mech: speed,
            speed_ref: c(s.speed_ref),
            accel_ref: c(s.accel_ref),
            speed_elec: self.pole_pairs * speed,
        });
        let f = |x: T| x.to_f64() as f32;
        Decision {
            switch: out.switch.0,
            speed_est: f(est.speed_mech),
            theta_est: f(est.theta_elec),
            speed_filtered: f(out.smc.speed_filtered),
            torque_ref: f(out.torque_ref),
            flux_ref: f(out.flux_ref),
            torque_est: f(out.estimate.torque),
            flux_est: f(out.estimate.magnitude),
            psi_alpha: f(out.estimate.psi.alpha),
            psi_beta: f(out.estimate.psi.beta),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HysteresisTable;
    use crate::flux_estimator::FluxEstimatorKind;
    use crate::speed_controller::SmcParams;
    use crate::switching_table::ZeroVectorMode;
    use pmsm::MotorParams;

    fn unit() -> DriveUnit<f32> {
        let motor = MotorParams::default();
        let mut mras = MrasParams::<f64>::for_motor(&motor);
        mras.ts_s = 20e-6;
        let set = DriveSettings::from_motor(&motor, 20e-6, 5, FluxEstimatorKind::Pure, SmcParams::default());
        let table = HysteresisTable::new(0.002, 0.5, ZeroVectorMode::MinSwitching);
        DriveUnit::new(&set, mras.cast(), Selector::Table(table), UnitSpeedSource::Encoder).unwrap()
    }

    /// At standstill with Ω* = 0 the torque error is inside its band: the table picks a zero
    /// vector, V0 or V7 whichever toggles fewer legs from the state the unit last holds — the
    /// overriding action, not its own discarded decision.
    #[test]
    fn override_switch_sets_the_zero_vector_memory() {
        let s = |applied: u8| Sample { v_dc: 400.0, applied, ..Sample::default() };
        let zero_after = |action: u8| {
            let mut u = unit();
            let own = u.step(&s(0)).switch;
            u.override_switch(SwitchState(action));
            (own, u.step(&s(action)).switch)
        };
        let (own, after_100) = zero_after(0b100);
        let (_, after_011) = zero_after(0b011);
        // (A no-op override would leave both at the zero vector nearest the unit's own `own`.)
        assert_eq!((after_100, after_011), (0b000, 0b111), "own first decision {own:03b}");
    }

    #[test]
    fn frames_round_trip() {
        let s = Sample {
            i_a: 1.5,
            i_b: -2.25,
            v_dc: 400.0,
            speed_ref: 3.0,
            accel_ref: -1e-3,
            theta_enc: 6.0,
            speed_enc: 7.0,
            applied: 5,
        };
        let b = s.encode();
        assert_eq!((b[0], b[1], to_target_len(b[1])), (SYNC_TO_TARGET, KIND_SAMPLE, Some(b.len() - 2)));
        assert_eq!(Sample::decode(&b[2..]), Some(s));
        let d = Decision { switch: 3, speed_est: 1.0, psi_beta: -0.125, ..Decision::default() };
        let b = d.encode();
        assert_eq!(to_host_len(b[1]), Some(b.len() - 2));
        assert_eq!(Decision::decode(&b[2..]), Some(d));
        let st = Stats {
            steps: 9,
            ticks_total: 1 << 40,
            ticks_min: 2,
            ticks_max: 3,
            stack_peak_bytes: 4,
            calib_ticks: 5,
        };
        let b = st.encode();
        assert_eq!(to_host_len(b[1]), Some(b.len() - 2));
        assert_eq!(Stats::decode(&b[2..]), Some(st));
        let i = Init { neural: true, speed_source: UnitSpeedSource::Encoder };
        assert_eq!(Init::decode(&i.encode()[2..]), Some(i));
        assert_eq!(
            Ready::decode(&Ready { version: VERSION }.encode()[2..]),
            Some(Ready { version: VERSION })
        );
        assert_eq!(Sample::decode(&[0; 3]), None);
    }
}
