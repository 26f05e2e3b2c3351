//! Two IPMSMs in parallel on one three-leg inverter: master–slave DTC (spec motor-control §2.3).
//!
//! Both machines see the same v_αβ (§2.1); the inverter current is the sum of their currents. One
//! [`DriveController`] closes the flux, torque and speed loops on the **master**; the slave runs open
//! loop, its torque set by its own load angle against the common stator flux. A [`FluxEstimator`]
//! and an MRAS [`Mras`] are kept **per machine** (§2.3: the two flux estimates differ by
//! R_s∫(i_1 − i_2) dt), so a change of master is bumpless: the controller simply receives the new
//! master's estimate and speed, and its speed-loop integrators are kept.
//!
//! Master selection (§2.3, Decision "Master–slave" of the motor spec), with a hysteresis and a
//! minimum dwell between changes:
//! * [`MasterRule::LoadAngle`] (default): Δθ = wrap(θ̂_e,1 − θ̂_e,2) from each machine's angle; in
//!   motoring (T* ≥ 0) the machine whose rotor lags most (larger load angle) is master: Δθ < −h ⇒ 1,
//!   Δθ > +h ⇒ 2; in braking the sign is flipped;
//! * [`MasterRule::LowerSpeed`]: the lower estimated speed is master in motoring (higher in braking);
//! * [`MasterRule::LargerLoadTorque`]: the larger estimated load torque
//!   T̂_L,i = T̂_e,i − J Ω̂̇_i − f Ω̂_i is master in motoring (smaller in braking).

use dtc::{
    ControllerModel, DriveController, DriveInputs, DriveSettings, FluxEstimate, FluxEstimator,
    FluxEstimatorKind, HysteresisTable, SmcParams, ZeroVectorMode,
};
use observer::{Mras, MrasParams};
use pmsm::math::{Real, wrap_pi};
use pmsm::{AlphaBeta, SwitchState};
use serde::{Deserialize, Serialize};

/// Which signal chooses the master (spec motor-control §2.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MasterRule {
    /// Larger load angle in the direction of the torque (default, §2.3 decision).
    #[default]
    LoadAngle,
    /// Lower estimated speed in motoring (the paper family's signal; transients only).
    LowerSpeed,
    /// Larger estimated load torque T̂_L = T̂_e − J Ω̂̇ − f Ω̂ in motoring.
    LargerLoadTorque,
}

/// Where the loops take speed and angle from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PairSpeedSource {
    /// Each machine's MRAS (sensorless, default).
    #[default]
    Mras,
    /// True angles and speeds (ideal encoders).
    Encoder,
}

/// Settings of one master–slave drive (spec motor-control §2.3).
#[derive(Clone, Copy, Debug)]
pub struct MmsiSettings {
    /// The DTC settings shared by both machines (model, period, speed loop, estimator).
    pub drive: DriveSettings<f64>,
    /// Flux half-band h_ψ [Wb].
    pub flux_band_wb: f64,
    /// Torque half-band h_T [N·m].
    pub torque_band_nm: f64,
    /// Zero-vector mode.
    pub zero_vector: ZeroVectorMode,
    /// MRAS settings per machine (θ̂_e(0) and ω̂_e(0) included).
    pub mras: MrasParams<f64>,
    /// Speed/angle source.
    pub speed_source: PairSpeedSource,
    /// Master-selection rule.
    pub rule: MasterRule,
    /// Load-angle hysteresis h_ms [rad electrical]. Spec default 1° = 0.017453 rad.
    pub angle_hysteresis_rad: f64,
    /// Speed hysteresis for [`MasterRule::LowerSpeed`] [rad/s].
    pub speed_hysteresis_rad_s: f64,
    /// Load-torque hysteresis for [`MasterRule::LargerLoadTorque`] [N·m].
    pub torque_hysteresis_nm: f64,
    /// Minimum dwell between master changes, in control steps (1 ms = 50 steps at 20 µs).
    pub dwell_steps: u64,
    /// Master at k = 0 (0 or 1).
    pub initial_master: usize,
    /// DC-link voltage V_dc [V].
    pub v_dc_v: f64,
    /// Apply S(k) over [k+1, k+2] (spec §3.7 `delay_one_sample`).
    pub delay_one_sample: bool,
}

/// Inputs of one control step, sampled at instant k.
#[derive(Clone, Copy, Debug, Default)]
pub struct MmsiInputs {
    /// Measured current of each machine i_αβ(k) [A].
    pub i_ab: [AlphaBeta<f64>; 2],
    /// True electrical angle θ_e of each machine [rad] (encoder mode only).
    pub theta_elec: [f64; 2],
    /// True mechanical speed of each machine [rad/s] (encoder mode only).
    pub speed_mech: [f64; 2],
    /// Motor speed reference Ω* [rad/s].
    pub speed_ref: f64,
    /// Ω̇* [rad/s²].
    pub accel_ref: f64,
}

/// What the drive decided at step k, with its internals for logging.
#[derive(Clone, Copy, Debug, Default)]
pub struct MmsiOutput {
    /// Switch state applied over [k, k+1].
    pub switch: SwitchState,
    /// Master index (0 or 1) used at step k.
    pub master: usize,
    /// T* [N·m].
    pub torque_ref: f64,
    /// ψ* [Wb].
    pub flux_ref: f64,
    /// Per-machine flux/torque estimate.
    pub estimate: [FluxEstimate<f64>; 2],
    /// Per-machine speed used by the loops [rad/s].
    pub speed_mech: [f64; 2],
    /// Per-machine angle used by the loops [rad].
    pub theta_elec: [f64; 2],
    /// Per-machine speed through the MRAS's 2 ms low-pass (the true speed with encoders) [rad/s];
    /// used by the speed-based master rules.
    pub speed_filtered: [f64; 2],
    /// True if the master changed at this step.
    pub master_changed: bool,
}

/// One inverter, two machines, one DTC on the master (spec motor-control §2.3).
#[derive(Clone, Debug)]
pub struct MmsiDrive {
    set: MmsiSettings,
    ctrl: DriveController<f64, HysteresisTable<f64>>,
    flux: [FluxEstimator<f64>; 2],
    mras: [Mras<f64>; 2],
    master: usize,
    last_change: Option<u64>,
    switches: u32,
    k: u64,
    v_prev: AlphaBeta<f64>,
    pending: SwitchState,
    last_torque_ref: f64,
    prev_speed: [f64; 2],
}

impl MmsiDrive {
    /// Builds the drive (MRAS parameters are validated here).
    pub fn new(set: MmsiSettings) -> Result<Self, pmsm::ParamError> {
        let sel = HysteresisTable::new(set.flux_band_wb, set.torque_band_nm, set.zero_vector);
        let fe = FluxEstimator::new(
            set.drive.flux_estimator,
            set.drive.model,
            set.drive.ts,
            set.drive.theta_elec0,
        );
        let mras = Mras::new(set.mras)?;
        let w0 = set.mras.speed_elec0 / set.drive.model.pole_pairs;
        Ok(Self {
            ctrl: DriveController::new(&set.drive, sel),
            flux: [fe, fe],
            mras: [mras, mras],
            master: set.initial_master.min(1),
            last_change: None,
            switches: 0,
            k: 0,
            v_prev: AlphaBeta::ZERO,
            pending: SwitchState::V0,
            last_torque_ref: 0.0,
            prev_speed: [w0, w0],
            set,
        })
    }

    /// Flying start (spec vehicle §6.3): brings the speed loop to the steady state "filtered speed
    /// = `speed_mech`, T* = `torque_ref`" before k = 0.
    ///
    /// The `dtc` crate exposes no setter for the speed-loop state, so this runs the controller on a
    /// short synthetic pre-history (no plant): one sample that puts the 2 ms speed filter exactly
    /// on `speed_mech`, then small constant speed errors e (inside the boundary layer and below the
    /// anti-windup limit) whose integral gives I₁, I₂ with K_i I₁ + J ε I₂ + f Ω = T* (spec §6.2),
    /// then zero error. The selector sees zero torque and flux errors; the observers and the flux
    /// estimators are not touched. Exact up to rounding (checked by the caller's first T*).
    pub fn preset_speed_loop(&mut self, speed_mech: f64, torque_ref: f64, smc: &SmcParams) {
        let d = &self.set.drive;
        let n_w = d.speed_divider.max(1) as u64;
        let t_w = d.ts * n_w as f64;
        let alpha = t_w / smc.filter_tau_s;
        let (j, c, kk) = (smc.inertia_kgm2, smc.c_per_s, smc.k_per_s);
        let (eps, phi) = (smc.epsilon_rad_s3, smc.phi_rad_s2);
        let t_max = self.ctrl.mtpa().t_max();
        let est0 = self.flux[0].psi();
        let mut tref = 0.0;
        let mut call = |ctrl: &mut DriveController<f64, HysteresisTable<f64>>, meas: f64, wref: f64| {
            for _ in 0..n_w {
                let est =
                    FluxEstimate { psi: est0, magnitude: est0.norm(), angle: est0.angle(), torque: tref };
                let inp = DriveInputs {
                    speed_mech: meas,
                    speed_ref: wref,
                    speed_elec: d.model.pole_pairs * speed_mech,
                    ..DriveInputs::default()
                };
                tref = ctrl.update_with_estimate(&inp, est).torque_ref;
            }
        };
        // 1. Filter onto Ω: Ω_f = Ω_f,0 + α(meas − Ω_f,0) with Ω_f,0 = 0. The acceleration sample
        //    drives s far negative, so I₂ gains −T_ω (sat = −1).
        call(&mut self.ctrl, speed_mech / alpha, speed_mech);
        // 2. Integrate a constant error e over N speed ticks: I₁ += T_ω e, I₂ += T_ω c e/φ.
        let need = torque_ref - smc.friction_nms * speed_mech + j * eps * t_w;
        let total = need / (j * c * t_w * (kk + eps / phi));
        let e_max = (phi / c).min(0.5 * (t_max - torque_ref.abs()).max(1e-3) / (j * (c + kk)));
        let n = (total.abs() / e_max).ceil().max(1.0) as u64;
        let e = total / n as f64;
        for _ in 0..n {
            call(&mut self.ctrl, speed_mech, speed_mech + e);
        }
        // 3. Zero error: T* = K_i I₁ + J ε I₂ + f Ω.
        call(&mut self.ctrl, speed_mech, speed_mech);
        call(&mut self.ctrl, speed_mech, speed_mech);
        self.last_torque_ref = tref;
    }

    /// The last T* [N·m].
    pub fn torque_ref(&self) -> f64 {
        self.last_torque_ref
    }

    /// Current master (0 or 1).
    pub fn master(&self) -> usize {
        self.master
    }

    /// Number of master changes so far.
    pub fn master_switches(&self) -> u32 {
        self.switches
    }

    /// The voltage applied over the current interval [V].
    pub fn voltage(&self) -> AlphaBeta<f64> {
        self.v_prev
    }

    fn select_master(&mut self, out: &MmsiOutput) -> bool {
        if let Some(k0) = self.last_change
            && self.k < k0 + self.set.dwell_steps
        {
            return false;
        }
        let motoring = self.last_torque_ref >= 0.0;
        let sgn = if motoring { 1.0 } else { -1.0 };
        // `want`: +1 ⇒ machine 0 should be master, −1 ⇒ machine 1, 0 ⇒ keep.
        let want = match self.set.rule {
            MasterRule::LoadAngle => {
                // Δθ < 0: rotor 0 lags rotor 1 (larger load angle in motoring).
                let d = sgn * wrap_pi(out.theta_elec[0] - out.theta_elec[1]);
                let h = self.set.angle_hysteresis_rad;
                if d < -h {
                    1
                } else if d > h {
                    -1
                } else {
                    0
                }
            }
            MasterRule::LowerSpeed => {
                let d = sgn * (out.speed_filtered[0] - out.speed_filtered[1]);
                let h = self.set.speed_hysteresis_rad_s;
                if d < -h {
                    1
                } else if d > h {
                    -1
                } else {
                    0
                }
            }
            MasterRule::LargerLoadTorque => {
                let s = &self.set.drive;
                let ts = s.ts;
                let (j, f) = (s.smc.inertia_kgm2, s.smc.friction_nms);
                let tl = |i: usize, me: &Self| {
                    let acc = (out.speed_filtered[i] - me.prev_speed[i]) / ts;
                    out.estimate[i].torque - j * acc - f * out.speed_filtered[i]
                };
                let d = sgn * (tl(0, self) - tl(1, self));
                let h = self.set.torque_hysteresis_nm;
                if d > h {
                    1
                } else if d < -h {
                    -1
                } else {
                    0
                }
            }
        };
        let new = match want {
            1 => 0,
            -1 => 1,
            _ => self.master,
        };
        if new != self.master {
            self.master = new;
            self.last_change = Some(self.k);
            self.switches += 1;
            true
        } else {
            false
        }
    }

    /// One control step (spec motor-control §3.7 with §2.3): (1) currents sampled at k (given);
    /// (3) each MRAS with v(k−1); (2) each flux estimator with v(k−1); master selection; speed loop,
    /// MTPA and selector on the master; S(k) applied over [k, k+1] (or [k+1, k+2] with the delay).
    pub fn update(&mut self, inp: &MmsiInputs) -> MmsiOutput {
        let v_prev = self.v_prev;
        let mut out = MmsiOutput { master: self.master, ..MmsiOutput::default() };
        for i in 0..2 {
            let est = self.mras[i].update(inp.i_ab[i], v_prev);
            let (theta, speed, filtered) = match self.set.speed_source {
                PairSpeedSource::Mras => (est.theta_elec, est.speed_mech, est.speed_mech_filtered),
                PairSpeedSource::Encoder => (inp.theta_elec[i], inp.speed_mech[i], inp.speed_mech[i]),
            };
            out.theta_elec[i] = theta;
            out.speed_mech[i] = speed;
            out.speed_filtered[i] = filtered;
            out.estimate[i] = self.flux[i].update(inp.i_ab[i], v_prev, theta);
        }
        out.master_changed = self.select_master(&out);
        let m = self.master;
        out.master = m;
        let p = self.set.drive.model.pole_pairs;
        let dinp = DriveInputs {
            i_ab: inp.i_ab[m],
            v_prev,
            theta_elec: out.theta_elec[m],
            speed_mech: out.speed_mech[m],
            speed_ref: inp.speed_ref,
            accel_ref: inp.accel_ref,
            speed_elec: p * out.speed_mech[m],
        };
        let d = self.ctrl.update_with_estimate(&dinp, out.estimate[m]);
        out.torque_ref = d.torque_ref;
        out.flux_ref = d.flux_ref;
        let s = if self.set.delay_one_sample {
            core::mem::replace(&mut self.pending, d.switch)
        } else {
            d.switch
        };
        out.switch = s;
        self.v_prev = s.voltage(self.set.v_dc_v);
        self.last_torque_ref = d.torque_ref;
        self.prev_speed = out.speed_filtered;
        self.k += 1;
        out
    }
}

/// Helper: DTC settings for the shared machine model (spec motor-control §3, §6).
pub fn drive_settings(
    model: &pmsm::MotorParams,
    ts: f64,
    speed_divider: u32,
    flux_estimator: FluxEstimatorKind,
    smc: SmcParams,
    flux_cap_v_dc: Option<f64>,
) -> DriveSettings<f64> {
    DriveSettings {
        model: ControllerModel::from_motor(model),
        i_max: model.i_max_a,
        ts,
        speed_divider,
        flux_estimator,
        smc,
        flux_cap_v_dc,
        theta_elec0: 0.0,
    }
}

/// Load angle δ of machine flux ψ_dq [Wb]: the angle of the stator flux from the machine's own
/// d axis, atan2(ψ_q, ψ_d) [rad] (spec motor-control §2.3).
#[inline]
pub fn load_angle(psi: pmsm::Dq<f64>) -> f64 {
    Real::atan2(psi.q, psi.d)
}
