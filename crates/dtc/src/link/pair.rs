//! The master–slave pair of one shared inverter as deployed (spec motor-control §2.3, §3.7) and its
//! processor-in-the-loop frames: Test 2's two inverters, each a [`PairUnit`] (one [`PairDrive`]:
//! an MRAS and a flux estimator per machine, the DTC with SMC and MTPA on the master).
//!
//! Frames (little endian, no padding; the header is the sync byte and the kind byte of
//! [`super`]); the first payload byte is the inverter index (0 = A, 1 = B), so one target serves
//! both inverters:
//! * host → target: [`PairInit`] (what Test 2 derives from its vehicle: speed source, initial
//!   master, the MRAS's initial ω̂_e, the flying-start preset and the SMC tuning, as f64 so the
//!   target rounds them to f32 exactly as the host does), [`PairSample`] (one control period);
//! * target → host: [`super::Ready`] after each [`PairInit`], [`PairDecision`] (what the trace
//!   and the metrics log).

use super::{SYNC_TO_HOST, SYNC_TO_TARGET, get, put};
use crate::pair::{PairDrive, PairInputs, PairOutput, PairSettings, PairSpeedSource};
use crate::speed_controller::SmcParams;
use observer::MechObserverParams;
use pmsm::inverter::SwitchState;
use pmsm::math::Real;
use pmsm::{Abc, ParamError};

/// Kind byte of [`PairInit`].
pub const KIND_PAIR_INIT: u8 = 6;
/// Kind byte of [`PairSample`].
pub const KIND_PAIR_SAMPLE: u8 = 7;
/// Kind byte of [`PairDecision`].
pub const KIND_PAIR_DECISION: u8 = 8;

fn put64(buf: &mut [u8], at: &mut usize, x: f64) {
    buf[*at..*at + 8].copy_from_slice(&x.to_le_bytes());
    *at += 8;
}

fn get64(p: &[u8], at: &mut usize) -> Option<f64> {
    let b = p.get(*at..*at + 8)?;
    *at += 8;
    Some(f64::from_le_bytes(b.try_into().ok()?))
}

/// Builds the pair drive of one inverter (host → target, once per inverter, answered by
/// [`super::Ready`]). The fields are those Test 2 derives from its scenario and vehicle; the rest
/// of [`PairSettings`] is the target's fixed configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairInit {
    /// Inverter index (0 = A, 1 = B).
    pub side: u8,
    /// Speed/angle source of both machines.
    pub speed_source: PairSpeedSource,
    /// Master at k = 0 (0 or 1).
    pub initial_master: u8,
    /// Initial MRAS electrical speed ω̂_e(0) of both machines [rad/s].
    pub speed_elec0: f64,
    /// Flying start (spec vehicle §6.3): the master's speed loop preset to (filtered speed Ω
    /// [rad/s], T* [N·m]) before k = 0 ([`PairDrive::preset_speed_loop`]); `None` from rest.
    pub preset: Option<(f64, f64)>,
    /// SMC tuning (Test 2 scales it with the speed-loop inertia of its vehicle; with the speed
    /// observer its filter is the observer's short loop filter).
    pub smc: SmcParams,
    /// Sensorless speed from a mechanical observer per machine ([`PairSettings::speed_observer`]):
    /// (model inertia J [kg·m²], bandwidth ω_o [rad/s]); p and T_s are the drive's. `None`: the
    /// MRAS speed (or the encoder).
    pub speed_observer: Option<(f64, f64)>,
    /// Flying start of the speed observers: each machine's load-torque estimate T̂_L [N·m]
    /// ([`PairDrive::preset_load_torques`]); used with `preset`.
    pub preset_loads: [f64; 2],
}

impl PairInit {
    /// The speed observers' settings in the drive's precision `T` for its machine model of
    /// `pole_pairs` p and control period `ts_s` [s] (`None` without `speed_observer`): what the
    /// host f32 drive and the target both build from this frame.
    pub fn speed_observer_params<T: Real>(
        &self,
        pole_pairs: f64,
        ts_s: f64,
    ) -> Option<MechObserverParams<T>> {
        self.speed_observer.map(|(j, wo)| MechObserverParams {
            inertia_kgm2: T::from_f64(j),
            bandwidth_rad_s: T::from_f64(wo),
            pole_pairs: T::from_f64(pole_pairs),
            ts_s: T::from_f64(ts_s),
        })
    }

    /// Payload length [bytes].
    pub const LEN: usize = 4 + 14 * 8;
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 2 + Self::LEN] {
        let mut b = [0u8; 2 + Self::LEN];
        b[0] = SYNC_TO_TARGET;
        b[1] = KIND_PAIR_INIT;
        b[2] = self.side;
        b[3] = (self.speed_source == PairSpeedSource::Encoder) as u8;
        b[4] = self.initial_master;
        b[5] = self.preset.is_some() as u8 | (self.speed_observer.is_some() as u8) << 1;
        let (w, t) = self.preset.unwrap_or((0.0, 0.0));
        let (j, wo) = self.speed_observer.unwrap_or((0.0, 0.0));
        let s = &self.smc;
        let mut at = 6;
        for x in [
            self.speed_elec0,
            w,
            t,
            s.c_per_s,
            s.k_per_s,
            s.epsilon_rad_s3,
            s.phi_rad_s2,
            s.filter_tau_s,
            s.inertia_kgm2,
            s.friction_nms,
            j,
            wo,
            self.preset_loads[0],
            self.preset_loads[1],
        ] {
            put64(&mut b, &mut at, x);
        }
        b
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let speed_source = match *p.get(1)? {
            0 => PairSpeedSource::Mras,
            1 => PairSpeedSource::Encoder,
            _ => return None,
        };
        let mut at = 4;
        let flags = *p.get(3)?;
        if flags > 3 {
            return None;
        }
        let mut x = [0.0; 14];
        for v in &mut x {
            *v = get64(p, &mut at)?;
        }
        Some(Self {
            side: *p.first()?,
            speed_source,
            initial_master: *p.get(2)?,
            speed_elec0: x[0],
            preset: (flags & 1 != 0).then_some((x[1], x[2])),
            smc: SmcParams {
                c_per_s: x[3],
                k_per_s: x[4],
                epsilon_rad_s3: x[5],
                phi_rad_s2: x[6],
                filter_tau_s: x[7],
                inertia_kgm2: x[8],
                friction_nms: x[9],
            },
            speed_observer: (flags & 2 != 0).then_some((x[10], x[11])),
            preset_loads: [x[12], x[13]],
        })
    }
}

/// What the ADCs, the encoders and the electric differential give one inverter's pair drive one
/// control period (host → target).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairSample {
    /// Inverter index (0 = A, 1 = B).
    pub side: u8,
    /// Phase currents i_a of machines 0 and 1 at instant k [A] (i_c = −i_a − i_b).
    pub i_a: [f32; 2],
    /// Phase currents i_b [A].
    pub i_b: [f32; 2],
    /// Encoder electrical angles θ_e [rad] (used with [`PairSpeedSource::Encoder`]).
    pub theta_enc: [f32; 2],
    /// Encoder mechanical speeds Ω [rad/s] (used with [`PairSpeedSource::Encoder`]).
    pub speed_enc: [f32; 2],
    /// Speed reference Ω* of the side [rad/s].
    pub speed_ref: f32,
    /// Ω̇* [rad/s²].
    pub accel_ref: f32,
}

impl PairSample {
    /// Payload length [bytes].
    pub const LEN: usize = 1 + 10 * 4;
    fn fields(&self) -> [f32; 10] {
        let (a, b, t, w) = (self.i_a, self.i_b, self.theta_enc, self.speed_enc);
        [a[0], a[1], b[0], b[1], t[0], t[1], w[0], w[1], self.speed_ref, self.accel_ref]
    }
    /// Frame bytes.
    pub fn encode(&self) -> [u8; 2 + Self::LEN] {
        let mut b = [0u8; 2 + Self::LEN];
        b[0] = SYNC_TO_TARGET;
        b[1] = KIND_PAIR_SAMPLE;
        b[2] = self.side;
        let mut at = 3;
        for x in self.fields() {
            put(&mut b, &mut at, x);
        }
        b
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let mut at = 1;
        let mut x = [0.0f32; 10];
        for v in &mut x {
            *v = get(p, &mut at)?;
        }
        Some(Self {
            side: *p.first()?,
            i_a: [x[0], x[1]],
            i_b: [x[2], x[3]],
            theta_enc: [x[4], x[5]],
            speed_enc: [x[6], x[7]],
            speed_ref: x[8],
            accel_ref: x[9],
        })
    }
}

/// What one pair step decided, with what the Test 2 trace and metrics log (target → host): the
/// other internals of [`PairOutput`] (estimates, selection signal) stay on the target, so a
/// period's exchange is as short as the trace allows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairDecision {
    /// Inverter index (0 = A, 1 = B).
    pub side: u8,
    /// S(k) applied over [k, k+1] (bits S_a S_b S_c = 2, 1, 0).
    pub switch: u8,
    /// Master index (0 or 1) used at step k.
    pub master: u8,
    /// True if the master changed at this step.
    pub master_changed: bool,
    /// T* [N·m].
    pub torque_ref: f32,
    /// ψ* [Wb].
    pub flux_ref: f32,
    /// Speed each machine's loops used (MRAS Ω̂ or encoder) [rad/s].
    pub speed_mech: [f32; 2],
}

impl PairDecision {
    /// Payload length [bytes].
    pub const LEN: usize = 4 + 4 * 4;

    /// The decision of inverter `side` in a step's output (values rounded to f32).
    pub fn of<T: Real>(side: u8, out: &PairOutput<T>) -> Self {
        let f = |x: T| x.to_f64() as f32;
        Self {
            side,
            switch: out.switch.0,
            master: out.master as u8,
            master_changed: out.master_changed,
            torque_ref: f(out.torque_ref),
            flux_ref: f(out.flux_ref),
            speed_mech: out.speed_mech.map(f),
        }
    }

    /// Frame bytes.
    pub fn encode(&self) -> [u8; 2 + Self::LEN] {
        let mut b = [0u8; 2 + Self::LEN];
        b[0] = SYNC_TO_HOST;
        b[1] = KIND_PAIR_DECISION;
        b[2..6].copy_from_slice(&[self.side, self.switch, self.master, self.master_changed as u8]);
        let mut at = 6;
        for x in [self.torque_ref, self.flux_ref, self.speed_mech[0], self.speed_mech[1]] {
            put(&mut b, &mut at, x);
        }
        b
    }
    /// From a payload.
    pub fn decode(p: &[u8]) -> Option<Self> {
        let mut at = 4;
        let mut x = [0.0f32; 4];
        for v in &mut x {
            *v = get(p, &mut at)?;
        }
        Some(Self {
            side: *p.first()?,
            switch: *p.get(1)?,
            master: *p.get(2)?,
            master_changed: *p.get(3)? != 0,
            torque_ref: x[0],
            flux_ref: x[1],
            speed_mech: [x[2], x[3]],
        })
    }

    /// The decision as the f64 [`PairOutput`] the Test 2 recorder reads (the fields not carried
    /// stay 0).
    pub fn output(&self) -> PairOutput<f64> {
        let f = |x: f32| x as f64;
        PairOutput::<f64> {
            switch: SwitchState(self.switch & 0b111),
            master: usize::from(self.master.min(1)),
            torque_ref: f(self.torque_ref),
            flux_ref: f(self.flux_ref),
            speed_mech: self.speed_mech.map(f),
            master_changed: self.master_changed,
            ..PairOutput::default()
        }
    }
}

/// The pair drive of one inverter as deployed (see the module documentation), generic over the
/// scalar.
#[derive(Clone, Debug)]
pub struct PairUnit<T: Real> {
    side: u8,
    drive: PairDrive<T>,
}

impl<T: Real> PairUnit<T> {
    /// Builds the drive of inverter `init.side` from its settings (in `T`, made from `init`) and
    /// applies `init`'s flying-start preset if any: the speed loop (Ω [rad/s], T* [N·m]) and the
    /// speed observers' load torques [N·m], each rounded to `T`.
    pub fn new(set: PairSettings<T>, init: &PairInit) -> Result<Self, ParamError> {
        let mut drive = PairDrive::new(set)?;
        if let Some((w, t)) = init.preset {
            drive.preset_speed_loop(T::from_f64(w), T::from_f64(t));
            drive.preset_load_torques(init.preset_loads.map(T::from_f64));
        }
        Ok(Self { side: init.side, drive })
    }

    /// The drive.
    pub fn drive(&self) -> &PairDrive<T> {
        &self.drive
    }

    /// Replaces the last decision (external control, [`PairDrive::override_switch`]).
    pub fn override_switch(&mut self, s: SwitchState, applied: SwitchState) -> SwitchState {
        self.drive.override_switch(s, applied)
    }

    /// The measured DC-link voltage [V] for the next steps, rounded to `T` once
    /// ([`PairDrive::set_dc_link_voltage`]; a host-side input, not part of [`PairSample`]).
    pub fn set_dc_link_voltage(&mut self, v_dc: f32) {
        self.drive.set_dc_link_voltage(T::from_f64(v_dc as f64));
    }

    /// As [`Self::set_dc_link_voltage`] with the last period's mean [V]
    /// ([`PairDrive::set_dc_link_voltage_mean`]).
    pub fn set_dc_link_voltage_mean(&mut self, mean_prev: f32, v_dc: f32) {
        let c = |x: f32| T::from_f64(x as f64);
        self.drive.set_dc_link_voltage_mean(c(mean_prev), c(v_dc));
    }

    /// One control step of the pair (spec §3.7 with §2.3): per machine i_αβ = Clarke(i_a, i_b,
    /// −i_a − i_b), then [`PairDrive::update`]. Inputs are rounded to `T` once, here.
    #[inline]
    pub fn step(&mut self, s: &PairSample) -> PairOutput<T> {
        let c = |x: f32| T::from_f64(x as f64);
        let i_ab = core::array::from_fn(|m| {
            let (a, b) = (c(s.i_a[m]), c(s.i_b[m]));
            Abc { a, b, c: -a - b }.to_alpha_beta()
        });
        self.drive.update(&PairInputs {
            i_ab,
            theta_elec: s.theta_enc.map(c),
            speed_mech: s.speed_enc.map(c),
            speed_ref: c(s.speed_ref),
            accel_ref: c(s.accel_ref),
        })
    }

    /// [`Self::step`] as the frame the target sends.
    #[inline]
    pub fn decide(&mut self, s: &PairSample) -> PairDecision {
        let out = self.step(s);
        PairDecision::of(self.side, &out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pair_frames_round_trip() {
        let i = PairInit {
            side: 1,
            speed_source: PairSpeedSource::Encoder,
            initial_master: 1,
            speed_elec0: 204.08163265306123,
            preset: Some((68.02721088435374, 11.38)),
            smc: SmcParams { inertia_kgm2: 35.06, ..SmcParams::default() },
            speed_observer: None,
            preset_loads: [11.38, 11.36],
        };
        let b = i.encode();
        assert_eq!(super::super::to_target_len(b[1]), Some(b.len() - 2));
        assert_eq!(PairInit::decode(&b[2..]), Some(i));
        let rest = PairInit { preset: None, speed_source: PairSpeedSource::Mras, ..i };
        assert_eq!(PairInit::decode(&rest.encode()[2..]), Some(rest));
        let observed = PairInit { speed_observer: Some((35.06, 10.0)), ..i };
        assert_eq!(PairInit::decode(&observed.encode()[2..]), Some(observed));
        let mut bad = observed.encode();
        bad[5] = 4;
        assert_eq!(PairInit::decode(&bad[2..]), None, "unknown flag bits are refused");
        let s = PairSample {
            side: 1,
            i_a: [1.5, -2.0],
            i_b: [0.25, 3.0],
            theta_enc: [6.0, 0.5],
            speed_enc: [7.0, 7.5],
            speed_ref: 6.8,
            accel_ref: -1e-3,
        };
        let b = s.encode();
        assert_eq!(super::super::to_target_len(b[1]), Some(b.len() - 2));
        assert_eq!(PairSample::decode(&b[2..]), Some(s));
        let d = PairDecision {
            side: 1,
            switch: 5,
            master: 1,
            master_changed: true,
            torque_ref: 11.0,
            flux_ref: 0.15,
            speed_mech: [1.0, 2.0],
        };
        let b = d.encode();
        assert_eq!(super::super::to_host_len(b[1]), Some(b.len() - 2));
        assert_eq!(PairDecision::decode(&b[2..]), Some(d));
        let o = d.output();
        assert_eq!((o.switch.0, o.master, o.master_changed, o.speed_mech[1]), (5, 1, true, 2.0));
        assert_eq!(PairSample::decode(&[0; 5]), None);
    }
}
