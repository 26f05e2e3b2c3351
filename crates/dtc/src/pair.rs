//! Two IPMSMs in parallel on one three-leg inverter: master–slave DTC (spec motor-control §2.3),
//! generic over the scalar `T` (f64 in the simulator, f32 on a Cortex-M4F); no heap.
//!
//! Both machines see the same v_αβ (§2.1); the inverter current is the sum of their currents. One
//! [`DriveController`] closes the flux, torque and speed loops on the **master**; the slave runs open
//! loop, its torque set by its own load angle against the common stator flux. A [`FluxEstimator`]
//! and an MRAS [`Mras`] are kept **per machine** (§2.3: the two flux estimates differ by
//! R_s∫(i_1 − i_2) dt), so a change of master is bumpless: the controller simply receives the new
//! master's estimate and speed, and its speed-loop integrators are kept.
//!
//! Master selection (§2.3, Decision "Master–slave" of the motor spec), on a low-passed signal, with
//! a hysteresis and a minimum dwell between changes:
//! * [`MasterRule::LoadAngle`] (default): Δθ = wrap(θ̂_e,1 − θ̂_e,2) [rad] from each machine's angle,
//!   low-passed to Δθ_f (see [`SelectionFilter`]); in motoring (T*_f ≥ 0, the low-passed T*) the
//!   machine whose rotor lags most (larger load angle) is master: Δθ_f < −h ⇒ 1, Δθ_f > +h ⇒ 2;
//!   in braking the sign is flipped;
//! * [`MasterRule::LowerSpeed`]: the lower estimated speed [rad/s] is master in motoring (higher in
//!   braking);
//! * [`MasterRule::LargerLoadTorque`]: the larger estimated load torque
//!   T̂_L,i = T̂_e,i − J Ω̂̇_i − f Ω̂_i [N·m] is master in motoring (smaller in braking).

use crate::controller::{DriveController, DriveInputs, DriveSettings, HysteresisTable};
use crate::flux_estimator::{FluxEstimate, FluxEstimator};
use crate::switching_table::ZeroVectorMode;
use observer::{MechObserver, MechObserverParams, Mras, MrasParams};
use pmsm::math::{Real, wrap_pi};
use pmsm::{AlphaBeta, Dq, SwitchState};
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
pub struct PairSettings<T> {
    /// The DTC settings shared by both machines (model, period, speed loop, estimator).
    pub drive: DriveSettings<T>,
    /// Flux half-band h_ψ [Wb].
    pub flux_band_wb: T,
    /// Torque half-band h_T [N·m].
    pub torque_band_nm: T,
    /// Zero-vector mode.
    pub zero_vector: ZeroVectorMode,
    /// MRAS settings per machine (θ̂_e(0) and ω̂_e(0) included).
    pub mras: MrasParams<T>,
    /// Speed/angle source.
    pub speed_source: PairSpeedSource,
    /// Sensorless only: a [`MechObserver`] per machine, driven by the machine's estimated torque
    /// T̂_e and corrected by its MRAS angle, gives the speed the loops use instead of the MRAS
    /// speed (see [`PairDrive::update`]); `None` = the MRAS speed itself. θ̂_e(0) and Ω̂(0) are
    /// the MRAS's.
    pub speed_observer: Option<MechObserverParams<T>>,
    /// Master-selection rule.
    pub rule: MasterRule,
    /// Load-angle hysteresis h_ms [rad electrical]. Spec default 1° = 0.017453 rad.
    pub angle_hysteresis_rad: T,
    /// Speed hysteresis for [`MasterRule::LowerSpeed`] [rad/s].
    pub speed_hysteresis_rad_s: T,
    /// Load-torque hysteresis for [`MasterRule::LargerLoadTorque`] [N·m].
    pub torque_hysteresis_nm: T,
    /// Time constant τ_ms [s] of the first-order low-pass on the selection signal
    /// ([`SelectionFilter`]); 0 = no filter. Test 2 default 0.05 s.
    pub selection_filter_tau_s: T,
    /// Minimum dwell between master changes, in control steps (1 ms = 50 steps at 20 µs).
    pub dwell_steps: u64,
    /// Master at k = 0 (0 or 1).
    pub initial_master: usize,
    /// DC-link voltage V_dc [V].
    pub v_dc_v: T,
    /// Apply S(k) over [k+1, k+2] (spec §3.7 `delay_one_sample`).
    pub delay_one_sample: bool,
}

/// Inputs of one control step, sampled at instant k.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairInputs<T> {
    /// Measured current of each machine i_αβ(k) [A].
    pub i_ab: [AlphaBeta<T>; 2],
    /// True electrical angle θ_e of each machine [rad] (encoder mode only).
    pub theta_elec: [T; 2],
    /// True mechanical speed of each machine [rad/s] (encoder mode only).
    pub speed_mech: [T; 2],
    /// Motor speed reference Ω* [rad/s].
    pub speed_ref: T,
    /// Ω̇* [rad/s²].
    pub accel_ref: T,
}

/// What the drive decided at step k, with its internals for logging.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairOutput<T> {
    /// Switch state applied over [k, k+1].
    pub switch: SwitchState,
    /// Master index (0 or 1) used at step k.
    pub master: usize,
    /// T* [N·m].
    pub torque_ref: T,
    /// ψ* [Wb].
    pub flux_ref: T,
    /// Per-machine flux/torque estimate.
    pub estimate: [FluxEstimate<T>; 2],
    /// Per-machine speed used by the loops [rad/s]: the encoder's, the MRAS's or, with
    /// [`PairSettings::speed_observer`], the mechanical observer's.
    pub speed_mech: [T; 2],
    /// Per-machine angle used by the loops [rad].
    pub theta_elec: [T; 2],
    /// Per-machine speed through the MRAS's 2 ms low-pass (the true speed with encoders) [rad/s];
    /// used by the speed-based master rules.
    pub speed_filtered: [T; 2],
    /// The low-passed selection signal the rule compared with its hysteresis at step k, for
    /// machines 0 and 1: Δθ_f = low-pass of wrap(θ_e,0 − θ_e,1) [rad] ([`MasterRule::LoadAngle`]),
    /// of Ω_0 − Ω_1 [rad/s] or of T̂_L,1 − T̂_L,0 [N·m]; positive favours machine 1 in motoring (not
    /// yet flipped for braking).
    pub master_signal: T,
    /// True if the master changed at this step.
    pub master_changed: bool,
}

/// First-order low-pass of the master-selection signals (motor-control §2.3, vehicle §6.5 #14).
///
/// Backward-Euler discretisation of τ ẋ_f = x − x_f with the control period T_s:
///
/// ```text
///   x_f(k) = x_f(k−1) + a·(x(k) − x_f(k−1)),   a = T_s/(τ + T_s)   (a = 1 for τ = 0)
/// ```
///
/// started at x_f(0) = x(0), so a filter changes nothing in a steady state. [`PairDrive`] runs two
/// of them with the same τ_ms (`selection_filter_tau_s`):
/// * on the rule's signal (Δθ [rad] for [`MasterRule::LoadAngle`]), compared with the hysteresis;
/// * on T* [N·m], whose sign s = sign(T*_f) says motoring (+1) or braking (−1) and so flips the
///   rule. This one is what makes the selection calm sensorless: the MRAS angles are good (Δθ̂
///   within ≈ 0.02° of the true Δθ in Test 2), but the sensorless speed loop's T* is noisy and
///   crossed zero every few control steps (it banged between ±T_max with the 2 ms speed filter),
///   so the braking rule picked the other machine at every dwell expiry: ≈ 17 000 changes in
///   24 s. The mean torque, and hence sign(T*_f), is that of a slow mechanical quantity.
///
/// τ_ms = 50 ms: the noise of T* (σ ≈ 11 N·m about an 11 N·m mean at 2 m/s sensorless) and of Δθ
/// is averaged over ≈ 2500 control steps, while a real change of load or of the torque's sign
/// (vehicle time scales of 0.1–1 s) is followed within ≈ 3τ = 0.15 s (the asymmetric-load bench
/// test). With the encoder the signals are smooth and the filter only delays a change by ≈ τ.
/// Δθ is filtered unwrapped: for a synchronous pair it stays far from ±π.
#[derive(Clone, Copy, Debug)]
pub struct SelectionFilter<T> {
    a: T,
    state: Option<T>,
}

impl<T: Real> SelectionFilter<T> {
    /// A filter of time constant `tau_s` [s] at control period `ts_s` [s] (τ ≤ 0: pass-through).
    pub fn new(tau_s: T, ts_s: T) -> Self {
        let a = if tau_s > T::ZERO { ts_s / (tau_s + ts_s) } else { T::ONE };
        Self { a, state: None }
    }

    /// Takes x(k), returns x_f(k).
    #[inline]
    pub fn update(&mut self, x: T) -> T {
        let y = match self.state {
            None => x,
            Some(prev) => prev + self.a * (x - prev),
        };
        self.state = Some(y);
        y
    }
}

/// One inverter, two machines, one DTC on the master (spec motor-control §2.3).
#[derive(Clone, Debug)]
pub struct PairDrive<T: Real> {
    set: PairSettings<T>,
    ctrl: DriveController<T, HysteresisTable<T>>,
    flux: [FluxEstimator<T>; 2],
    mras: [Mras<T>; 2],
    mech: Option<[MechObserver<T>; 2]>,
    /// T_s [s], J [kg·m²] and f [N·m·s/rad] of the speed loop's model in `T`, for
    /// [`MasterRule::LargerLoadTorque`].
    ts: T,
    inertia: T,
    friction: T,
    filter: SelectionFilter<T>,
    torque_filter: SelectionFilter<T>,
    torque_ref_filtered: T,
    master: usize,
    last_change: Option<u64>,
    switches: u32,
    k: u64,
    v_prev: AlphaBeta<T>,
    pending: SwitchState,
    last_torque_ref: T,
    prev_speed: [T; 2],
}

impl<T: Real> PairDrive<T> {
    /// Builds the drive (MRAS parameters are validated here).
    pub fn new(set: PairSettings<T>) -> Result<Self, pmsm::ParamError> {
        let sel = HysteresisTable::new(set.flux_band_wb, set.torque_band_nm, set.zero_vector);
        let d = &set.drive;
        let fe = FluxEstimator::new(d.flux_estimator, d.model, T::from_f64(d.ts), d.theta_elec0);
        let mras = Mras::new(set.mras)?;
        let w0 = set.mras.speed_elec0 / d.model.pole_pairs;
        let mech = match (set.speed_observer, set.speed_source) {
            (Some(p), PairSpeedSource::Mras) => {
                let o = MechObserver::new(p, set.mras.theta_elec0, w0, T::ZERO)?;
                Some([o, o])
            }
            _ => None,
        };
        Ok(Self {
            ctrl: DriveController::new(d, sel),
            flux: [fe, fe],
            mras: [mras, mras],
            mech,
            ts: T::from_f64(d.ts),
            inertia: T::from_f64(d.smc.inertia_kgm2),
            friction: T::from_f64(d.smc.friction_nms),
            filter: SelectionFilter::new(set.selection_filter_tau_s, T::from_f64(d.ts)),
            torque_filter: SelectionFilter::new(set.selection_filter_tau_s, T::from_f64(d.ts)),
            torque_ref_filtered: T::ZERO,
            master: set.initial_master.min(1),
            last_change: None,
            switches: 0,
            k: 0,
            v_prev: AlphaBeta::ZERO,
            pending: SwitchState::V0,
            last_torque_ref: T::ZERO,
            prev_speed: [w0, w0],
            set,
        })
    }

    /// Flying start (spec vehicle §6.3): brings the master's speed loop to the steady state
    /// "filtered speed = `speed_mech` [rad/s], T* = `torque_ref` [N·m]" before k = 0, with
    /// [`DriveController::preset_speed_loop`]. The observers, the flux estimators and the selector
    /// are not touched. Call before the first [`Self::update`].
    pub fn preset_speed_loop(&mut self, speed_mech: T, torque_ref: T) {
        self.last_torque_ref = self.ctrl.preset_speed_loop(speed_mech, torque_ref);
        self.torque_ref_filtered = self.torque_filter.update(self.last_torque_ref);
    }

    /// Flying start of the speed observers ([`PairSettings::speed_observer`]): sets each machine's
    /// load-torque estimate T̂_L [N·m] (its steady torque). No effect without observers. Call
    /// before the first [`Self::update`].
    pub fn preset_load_torques(&mut self, load_nm: [T; 2]) {
        if let Some(m) = &mut self.mech {
            m[0].set_load_torque(load_nm[0]);
            m[1].set_load_torque(load_nm[1]);
        }
    }

    /// The last T* [N·m].
    pub fn torque_ref(&self) -> T {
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

    /// Replaces the decision of the last [`Self::update`] by `s` (external control): without the
    /// one-sample delay `s` is applied over [k, k+1]; with it, `s` waits for [k+1, k+2] and the
    /// state already pending stays applied. Returns the state applied over [k, k+1].
    pub fn override_switch(&mut self, s: SwitchState, applied: SwitchState) -> SwitchState {
        self.ctrl.set_last_choice(s);
        if self.set.delay_one_sample {
            self.pending = s;
            applied
        } else {
            self.v_prev = s.voltage(self.set.v_dc_v);
            s
        }
    }

    /// The measured DC-link voltage V_dc [V] (a DC link with dynamics), from the next
    /// [`Self::update`] on: the voltage that update reconstructs for the estimators,
    /// v(k) = S(k)·V_dc, and the controller's field-weakening limit
    /// ([`DriveController::set_dc_link_voltage`]). Without a call, [`PairSettings::v_dc_v`].
    pub fn set_dc_link_voltage(&mut self, v_dc: T) {
        self.set.v_dc_v = v_dc;
        self.ctrl.set_dc_link_voltage(v_dc);
    }

    /// [`Self::set_dc_link_voltage`] with the mean V̄_dc [V] of the link voltage over the period
    /// just ended (an averaging measurement): the voltage the next update takes as applied over
    /// it becomes v(k−1)·V̄_dc/V_dc(k−1), i.e. S(k−1)·V̄_dc (the reconstruction is linear in V_dc,
    /// duty-cycle overrides included), and `v_dc` [V] is used from then on as above.
    pub fn set_dc_link_voltage_mean(&mut self, mean_prev: T, v_dc: T) {
        let f = mean_prev / self.set.v_dc_v;
        self.v_prev = AlphaBeta { alpha: self.v_prev.alpha * f, beta: self.v_prev.beta * f };
        self.set_dc_link_voltage(v_dc);
    }

    /// Replaces the decision of the last [`Self::update`] by a PWM period whose average voltage is
    /// `v` [V] (external duty cycles): applied over [k, k+1] with or without the one-sample delay
    /// (the state pending under the delay stays pending), and the estimators' v(k) at the next
    /// update.
    pub fn override_voltage(&mut self, v: AlphaBeta<T>) {
        self.v_prev = v;
    }

    /// Runs the master's switching selector at every update (`true`, the default) or skips it
    /// (external control; see [`DriveController::set_selector_enabled`]).
    pub fn set_selector_enabled(&mut self, on: bool) {
        self.ctrl.set_selector_enabled(on);
    }

    /// The voltage applied over the current interval [V].
    pub fn voltage(&self) -> AlphaBeta<T> {
        self.v_prev
    }

    /// The raw selection signal of the rule at step k, positive when machine 0 should **not** be
    /// master in motoring: Δθ = wrap(θ_e,0 − θ_e,1) [rad] (load angle; Δθ > 0: rotor 1 lags),
    /// Ω_0 − Ω_1 [rad/s] (lower speed), T̂_L,1 − T̂_L,0 [N·m] (larger load torque).
    fn raw_signal(&self, out: &PairOutput<T>) -> T {
        match self.set.rule {
            MasterRule::LoadAngle => wrap_pi(out.theta_elec[0] - out.theta_elec[1]),
            MasterRule::LowerSpeed => out.speed_filtered[0] - out.speed_filtered[1],
            MasterRule::LargerLoadTorque => {
                // T̂_L,i = T̂_e,i − J Ω̂̇_i − f Ω̂_i with Ω̂̇_i the backward difference over T_s.
                let (ts, j, f) = (self.ts, self.inertia, self.friction);
                let tl = |i: usize| {
                    let acc = (out.speed_filtered[i] - self.prev_speed[i]) / ts;
                    out.estimate[i].torque - j * acc - f * out.speed_filtered[i]
                };
                tl(1) - tl(0)
            }
        }
    }

    /// Filters the rule's signal ([`SelectionFilter`]) and applies the hysteresis h and the dwell:
    /// with x_f the filtered signal and s = sign(T*) (motoring +1), s·x_f > +h ⇒ machine 1 is
    /// master, s·x_f < −h ⇒ machine 0, otherwise keep. Returns (changed, x_f).
    fn select_master(&mut self, out: &PairOutput<T>) -> (bool, T) {
        let xf = self.filter.update(self.raw_signal(out));
        if let Some(k0) = self.last_change
            && self.k < k0 + self.set.dwell_steps
        {
            return (false, xf);
        }
        let sgn = if self.torque_ref_filtered >= T::ZERO { T::ONE } else { -T::ONE };
        let h = match self.set.rule {
            MasterRule::LoadAngle => self.set.angle_hysteresis_rad,
            MasterRule::LowerSpeed => self.set.speed_hysteresis_rad_s,
            MasterRule::LargerLoadTorque => self.set.torque_hysteresis_nm,
        };
        let d = sgn * xf;
        let new = if d > h {
            1
        } else if d < -h {
            0
        } else {
            self.master
        };
        if new != self.master {
            self.master = new;
            self.last_change = Some(self.k);
            self.switches += 1;
            (true, xf)
        } else {
            (false, xf)
        }
    }

    /// One control step (spec motor-control §3.7 with §2.3): (1) currents sampled at k (given);
    /// (3) each MRAS with v(k−1); (2) each flux estimator with v(k−1); with speed observers, each
    /// machine's speed Ω̂_k from its observer (MRAS angle θ̂_e,k, flux-estimator torque T̂_e,k);
    /// master selection; speed loop, MTPA and selector on the master; S(k) applied over [k, k+1]
    /// (or [k+1, k+2] with the delay).
    pub fn update(&mut self, inp: &PairInputs<T>) -> PairOutput<T> {
        let v_prev = self.v_prev;
        let mut out = PairOutput { master: self.master, ..PairOutput::default() };
        for i in 0..2 {
            let est = self.mras[i].update(inp.i_ab[i], v_prev);
            let (theta, speed, filtered) = match self.set.speed_source {
                PairSpeedSource::Mras => (est.theta_elec, est.speed_mech, est.speed_mech_filtered),
                PairSpeedSource::Encoder => (inp.theta_elec[i], inp.speed_mech[i], inp.speed_mech[i]),
            };
            out.theta_elec[i] = theta;
            out.speed_filtered[i] = filtered;
            out.estimate[i] = self.flux[i].update(inp.i_ab[i], v_prev, theta);
            out.speed_mech[i] = match &mut self.mech {
                Some(m) => m[i].update(theta, out.estimate[i].torque).speed_mech,
                None => speed,
            };
        }
        (out.master_changed, out.master_signal) = self.select_master(&out);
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
        self.torque_ref_filtered = self.torque_filter.update(d.torque_ref);
        self.prev_speed = out.speed_filtered;
        self.k += 1;
        out
    }
}

/// Load angle δ of machine flux ψ_dq [Wb]: the angle of the stator flux from the machine's own
/// d axis, atan2(ψ_q, ψ_d) [rad] (spec motor-control §2.3).
#[inline]
pub fn load_angle<T: Real>(psi: Dq<T>) -> T {
    psi.q.atan2(psi.d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flux_estimator::FluxEstimatorKind;
    use crate::speed_controller::SmcParams;
    use pmsm::MotorParams;

    fn drive<T: Real>(initial_master: usize) -> PairDrive<T> {
        let motor = MotorParams::default();
        let mut mras = MrasParams::<f64>::for_motor(&motor);
        mras.ts_s = 20e-6;
        let set = PairSettings::<T> {
            drive: DriveSettings::from_motor(&motor, 20e-6, 5, FluxEstimatorKind::Pure, SmcParams::default()),
            flux_band_wb: T::from_f64(0.002),
            torque_band_nm: T::from_f64(0.5),
            zero_vector: ZeroVectorMode::MinSwitching,
            mras: mras.cast(),
            speed_source: PairSpeedSource::Encoder,
            speed_observer: None,
            rule: MasterRule::LoadAngle,
            angle_hysteresis_rad: T::from_f64(1f64.to_radians()),
            speed_hysteresis_rad_s: T::from_f64(0.05),
            torque_hysteresis_nm: T::ONE,
            selection_filter_tau_s: T::ZERO,
            dwell_steps: 3,
            initial_master,
            v_dc_v: T::from_f64(400.0),
            delay_one_sample: false,
        };
        PairDrive::new(set).unwrap()
    }

    /// Encoder inputs with machine 0 at θ_e = 0 and machine 1 at `theta1` [rad], speed ref 10 rad/s.
    fn step<T: Real>(d: &mut PairDrive<T>, theta1: f64) -> PairOutput<T> {
        d.update(&PairInputs {
            theta_elec: [T::ZERO, T::from_f64(theta1)],
            speed_ref: T::from_f64(10.0),
            ..PairInputs::default()
        })
    }

    fn load_angle_rule<T: Real>() {
        // Motoring (T* ≥ 0): rotor 1 lagging by 2° > h_ms ⇒ machine 1 becomes master at once.
        let mut d = drive::<T>(0);
        let o = step(&mut d, -2f64.to_radians());
        assert!(o.master_changed && o.master == 1 && d.master_switches() == 1);
        // Inside the band (0.5°): keep. Rotor 0 lagging by 2°: back to 0, but only after the dwell.
        assert_eq!(step(&mut d, -0.5f64.to_radians()).master, 1);
        assert_eq!(step(&mut d, 2f64.to_radians()).master, 1);
        assert_eq!(step(&mut d, 2f64.to_radians()).master, 0);
        assert_eq!(d.master_switches(), 2);
        // The shared inverter applies the master's decision to both machines.
        let o = d.update(&PairInputs::default());
        assert_eq!(d.voltage(), o.switch.voltage(T::from_f64(400.0)));
    }

    /// A measured DC-link voltage replaces `v_dc_v` in the voltage the next update reconstructs.
    #[test]
    fn the_measured_link_voltage_sets_the_reconstructed_voltage() {
        let mut d = drive::<f64>(0);
        let o = step(&mut d, 0.3);
        assert_ne!(o.switch, SwitchState::V0);
        assert_eq!(d.voltage(), o.switch.voltage(400.0));
        d.set_dc_link_voltage(371.5);
        let o = step(&mut d, 0.3);
        assert_ne!(o.switch, SwitchState::V0);
        assert_eq!(d.voltage(), o.switch.voltage(371.5));
        // With the period mean: the last period's voltage rescaled to the mean, then as above.
        d.set_dc_link_voltage_mean(365.0, 380.0);
        let v = o.switch.voltage(371.5);
        let f = 365.0 / 371.5;
        assert_eq!(d.voltage(), AlphaBeta { alpha: v.alpha * f, beta: v.beta * f });
        let o = step(&mut d, 0.3);
        assert_eq!(d.voltage(), o.switch.voltage(380.0));
    }

    #[test]
    fn master_by_load_angle_with_hysteresis_and_dwell_f64_and_f32() {
        load_angle_rule::<f64>();
        load_angle_rule::<f32>();
    }

    /// The selection low-pass starts on its first sample and moves by a = T_s/(τ + T_s) of the
    /// innovation per step; τ = 0 passes the signal through.
    #[test]
    fn selection_filter_starts_on_the_first_sample_and_low_passes() {
        let mut f = SelectionFilter::new(0.05, 20e-6);
        assert_eq!(f.update(2.0), 2.0);
        let a = 20e-6 / (0.05 + 20e-6);
        assert_eq!(f.update(3.0), 2.0 + a * (3.0 - 2.0));
        // After 3τ of a step the output is within e⁻³ of it.
        for _ in 1..7500 {
            f.update(3.0);
        }
        let y = f.update(3.0);
        assert!(3.0 - y < 0.06, "{y}");
        let mut g = SelectionFilter::<f32>::new(0.0, 20e-6);
        assert_eq!((g.update(1.0), g.update(-4.0)), (1.0, -4.0));
    }

    #[test]
    fn flying_start_presets_the_master_loop() {
        let mut d = drive::<f64>(0);
        d.preset_speed_loop(50.0, 12.0);
        assert!((d.torque_ref() - 12.0).abs() < 1e-6, "{}", d.torque_ref());
        let o = d.update(&PairInputs { speed_mech: [50.0; 2], speed_ref: 50.0, ..PairInputs::default() });
        assert!((o.torque_ref - 12.0).abs() < 1e-6, "{}", o.torque_ref);
    }

    #[test]
    fn load_angle_is_the_flux_angle_from_the_d_axis() {
        assert_eq!(load_angle(Dq::new(0.148, 0.0)), 0.0);
        assert!((load_angle(Dq::new(0.1, 0.1)) - core::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }
}
