//! One DTC drive controller: estimator → (speed loop) → MTPA → switching selector
//! (spec motor-control §3.7 order of operations).

use crate::field_weakening::{FieldWeakening, FwReference};
use crate::flux_estimator::{FluxEstimate, FluxEstimator, FluxEstimatorKind};
use crate::hysteresis::{FluxComparator, TorqueComparator};
use crate::mtpa::{FluxRefTable, Mtpa};
use crate::sector::sector;
use crate::speed_controller::{SlidingModeController, SmcOutput, SmcParams};
use crate::switching_table::{self, ZeroVectorMode};
use pmsm::frames::AlphaBeta;
use pmsm::inverter::SwitchState;
use pmsm::math::Real;
use pmsm::{MotorModel, MotorParams};

/// Chooses the next switch state from the torque and flux errors and the flux angle.
/// Implemented by the hysteresis + table of spec §3.3–3.5 and by the neural selector (§7).
pub trait SwitchSelector<T: Real> {
    /// S(k) from e_T = T* − T̂ [N·m], e_ψ = ψ* − |ψ̂| [Wb], θ_s [rad] and the previous state.
    fn select(&mut self, e_t: T, e_psi: T, theta_s: T, prev: SwitchState) -> SwitchState;
}

/// Conventional DTC selector: flux and torque hysteresis, sector, Takahashi table.
#[derive(Clone, Copy, Debug)]
pub struct HysteresisTable<T> {
    /// Flux comparator.
    pub flux: FluxComparator<T>,
    /// Torque comparator.
    pub torque: TorqueComparator<T>,
    /// Zero-vector mode.
    pub zero: ZeroVectorMode,
}

impl<T: Real> HysteresisTable<T> {
    /// New selector with half-bands h_ψ [Wb] and h_T [N·m].
    pub fn new(flux_band: T, torque_band: T, zero: ZeroVectorMode) -> Self {
        Self { flux: FluxComparator::new(flux_band), torque: TorqueComparator::new(torque_band), zero }
    }
}

impl<T: Real> SwitchSelector<T> for HysteresisTable<T> {
    #[inline]
    fn select(&mut self, e_t: T, e_psi: T, theta_s: T, prev: SwitchState) -> SwitchState {
        let c_psi = self.flux.update(e_psi);
        let c_t = self.torque.update(e_t);
        switching_table::select(c_psi, c_t, sector(theta_s), prev, self.zero)
    }
}

/// Everything the drive controller needs besides the selector.
#[derive(Clone, Copy, Debug)]
pub struct DriveSettings<T> {
    /// Controller's machine model.
    pub model: MotorModel<T>,
    /// Current limit for T_max [A].
    pub i_max: T,
    /// Control period T_s [s].
    pub ts: f64,
    /// Speed loop runs every `speed_divider` control periods (N_ω).
    pub speed_divider: u32,
    /// Flux estimator variant.
    pub flux_estimator: FluxEstimatorKind,
    /// Speed controller tuning.
    pub smc: SmcParams,
    /// Optional voltage cap ψ* ≤ k_v V_dc/(√3 |ω̂_e|) with k_v = 0.95 (spec §4.2); V_dc [V] if on.
    pub flux_cap_v_dc: Option<T>,
    /// Initial electrical angle θ_e0 [rad] (known).
    pub theta_elec0: T,
    /// A tabulated MTPA flux reference ψ*(T*) (a saturated machine's flux map) in place of the
    /// closed form of `model`; its T_max then limits the speed loop. `None` by default.
    pub flux_ref_table: Option<FluxRefTable<T>>,
    /// Field weakening above base speed ([`crate::field_weakening`]); `None` (default): MTPA only.
    pub field_weakening: Option<FieldWeakeningSettings<T>>,
}

/// Whether this build carries the reference stages beyond the paper's MTPA (feature
/// `extended-references`, on with `std`): without it, [`DriveSettings::field_weakening`] and
/// [`DriveSettings::flux_ref_table`] are not evaluated and their code is not linked (the
/// firmware's case: its drives never set them, and the PIL host refuses configs that would).
pub const EXTENDED_REFERENCES: bool = cfg!(feature = "extended-references");

/// Settings of the field-weakening stage ([`crate::field_weakening`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldWeakeningSettings<T> {
    /// Voltage margin k ∈ (0, 1] of ψ_max = k V_dc/(√3 |ω̂_e|).
    pub voltage_margin: T,
    /// DC-link voltage V_dc [V] until [`DriveController::set_dc_link_voltage`] reports a measurement.
    pub v_dc: T,
    /// Include the R̂_s drop in the voltage limit (false: neglected, the spec's convention).
    pub stator_resistance: bool,
}

impl<T: Real> DriveSettings<T> {
    /// The settings of a drive that believes `motor` (spec motor-control §3, §4, §6): controller
    /// model R̂_s, L̂_d, L̂_q, Φ̂_f, p and the current limit I_max [A] from `motor` (each rounded to
    /// `T`), control period T_s = `ts` [s], speed loop every `speed_divider` periods (N_ω), the
    /// estimator variant and the SMC tuning; no voltage cap on ψ*, no field weakening and
    /// θ_e0 = 0. Set [`Self::flux_cap_v_dc`], [`Self::field_weakening`] and [`Self::theta_elec0`]
    /// afterwards where they differ.
    pub fn from_motor(
        motor: &MotorParams,
        ts: f64,
        speed_divider: u32,
        flux_estimator: FluxEstimatorKind,
        smc: SmcParams,
    ) -> Self {
        Self {
            model: MotorModel::from_motor(motor),
            i_max: T::from_f64(motor.i_max_a),
            ts,
            speed_divider,
            flux_estimator,
            smc,
            flux_cap_v_dc: None,
            theta_elec0: T::ZERO,
            flux_ref_table: None,
            field_weakening: None,
        }
    }
}

/// Inputs sampled at control instant k.
#[derive(Clone, Copy, Debug, Default)]
pub struct DriveInputs<T> {
    /// Measured stator current i_αβ(k) [A].
    pub i_ab: AlphaBeta<T>,
    /// Voltage applied over [k−1, k] [V] (from the switch state and V_dc).
    pub v_prev: AlphaBeta<T>,
    /// Rotor angle for the `Hybrid` estimator [rad] (encoder or observer).
    pub theta_elec: T,
    /// Speed for the speed loop [rad/s] (encoder or observer).
    pub speed_mech: T,
    /// Speed reference Ω* [rad/s].
    pub speed_ref: T,
    /// Ω̇* [rad/s²].
    pub accel_ref: T,
    /// Electrical speed for the optional flux cap [rad/s].
    pub speed_elec: T,
}

/// What the controller decided, with its internals for logging.
#[derive(Clone, Copy, Debug, Default)]
pub struct DriveOutput<T> {
    /// S(k).
    pub switch: SwitchState,
    /// T* [N·m].
    pub torque_ref: T,
    /// ψ* [Wb].
    pub flux_ref: T,
    /// Estimator output.
    pub estimate: FluxEstimate<T>,
    /// Last speed-loop output.
    pub smc: SmcOutput<T>,
    /// The field-weakening stage's limits and request, when it is on.
    pub fw: Option<FwReference<T>>,
}

/// DTC drive controller generic over scalar and selector.
#[derive(Clone, Copy, Debug)]
pub struct DriveController<T, S> {
    estimator: FluxEstimator<T>,
    mtpa: Mtpa<T>,
    smc: SlidingModeController<T>,
    selector: S,
    speed_divider: u32,
    tick: u64,
    last_smc: SmcOutput<T>,
    flux_cap: Option<T>,
    prev: SwitchState,
    /// MTPA result cache: T* only changes on speed-loop ticks, so ψ* is solved once per tick.
    mtpa_cache: (T, T),
    /// The tabulated ψ*(T*) used in place of `mtpa`'s closed form, if given.
    flux_table: Option<FluxRefTable<T>>,
    /// Field-weakening stage and the DC-link voltage it uses [V].
    fw: Option<FieldWeakening<T>>,
    v_dc: T,
    /// The selector is skipped (external control replaces it): S(k) repeats the last choice.
    selector_off: bool,
}

impl<T: Real, S: SwitchSelector<T>> DriveController<T, S> {
    /// Builds the controller; cannot fail (settings are validated by the config layer).
    pub fn new(settings: &DriveSettings<T>, selector: S) -> Self {
        let mtpa = Mtpa::new(settings.model, settings.i_max);
        let flux_table = if EXTENDED_REFERENCES { settings.flux_ref_table } else { None };
        let t_max = flux_table.map_or(mtpa.t_max(), |t| t.t_max());
        let flux_ref0 = flux_table.map_or_else(|| mtpa.flux_ref(T::ZERO), |t| t.flux_ref(T::ZERO));
        let ts = T::from_f64(settings.ts);
        let t_omega = settings.ts * settings.speed_divider as f64;
        Self {
            estimator: FluxEstimator::new(settings.flux_estimator, settings.model, ts, settings.theta_elec0),
            smc: SlidingModeController::new(&settings.smc, t_omega, t_max),
            selector,
            speed_divider: settings.speed_divider.max(1),
            tick: 0,
            last_smc: SmcOutput::default(),
            flux_cap: settings.flux_cap_v_dc.map(|v| T::from_f64(0.95 / 1.732_050_807_568_877_2) * v),
            prev: SwitchState::V0,
            mtpa_cache: (T::ZERO, flux_ref0),
            fw: settings.field_weakening.filter(|_| EXTENDED_REFERENCES).map(|f| {
                let fw = FieldWeakening::new(&mtpa, settings.i_max, f.voltage_margin);
                if f.stator_resistance { fw.with_stator_resistance() } else { fw }
            }),
            v_dc: settings.field_weakening.map_or(T::ZERO, |f| f.v_dc),
            mtpa,
            flux_table,
            selector_off: false,
        }
    }

    /// The field-weakening stage, if on.
    pub fn field_weakening(&self) -> Option<&FieldWeakening<T>> {
        self.fw.as_ref()
    }

    /// The measured DC-link voltage V_dc [V] for the field-weakening stage's voltage limit, from
    /// the next [`Self::update`] on (no effect without field weakening).
    pub fn set_dc_link_voltage(&mut self, v_dc: T) {
        self.v_dc = v_dc;
    }

    /// The closed-form MTPA solver of the controller's model (T_max etc.; with a
    /// [`Self::flux_ref_table`] that table gives ψ* and T_max instead).
    pub fn mtpa(&self) -> &Mtpa<T> {
        &self.mtpa
    }

    /// The tabulated ψ*(T*) in use, if any ([`DriveSettings::flux_ref_table`]).
    pub fn flux_ref_table(&self) -> Option<&FluxRefTable<T>> {
        self.flux_table.as_ref()
    }

    /// ψ*(T*) [Wb] for the torque reference `t_ref` [N·m]: the table if given, else the MTPA
    /// closed form (spec §4.2).
    #[inline]
    pub fn flux_ref(&self, t_ref: T) -> T {
        let table = if EXTENDED_REFERENCES { &self.flux_table } else { &None };
        match table {
            Some(t) => t.flux_ref(t_ref),
            None => self.mtpa.flux_ref(t_ref),
        }
    }

    /// The selector (e.g. to read comparator states).
    pub fn selector(&self) -> &S {
        &self.selector
    }

    /// Mutable selector.
    pub fn selector_mut(&mut self) -> &mut S {
        &mut self.selector
    }

    /// Replaces the last selected state (the selector's `prev`) by `s`, when a decision other
    /// than the selector's was applied (external control); the table's zero-vector choice then
    /// minimises leg toggles from `s`.
    pub fn set_last_choice(&mut self, s: SwitchState) {
        self.prev = s;
    }

    /// Runs the selector at every update (`true`, the default) or skips it (`false`: for external
    /// control that replaces the switching decision; estimator, speed loop and MTPA still run and
    /// S(k) repeats the last choice, i.e. the last external action given to
    /// [`Self::set_last_choice`]).
    pub fn set_selector_enabled(&mut self, on: bool) {
        self.selector_off = !on;
    }

    /// Whether the selector runs (see [`Self::set_selector_enabled`]).
    pub fn selector_enabled(&self) -> bool {
        !self.selector_off
    }

    /// Flux estimator.
    pub fn estimator(&self) -> &FluxEstimator<T> {
        &self.estimator
    }

    /// Flying start of the speed loop (spec §6.2, vehicle §6.3): [`SlidingModeController::preset`]
    /// to filtered speed `speed_mech` [rad/s] and torque reference `torque_ref` [N·m]; returns the
    /// resulting T* [N·m]. Call before the first [`Self::update`]; estimator and selector are not
    /// touched.
    pub fn preset_speed_loop(&mut self, speed_mech: T, torque_ref: T) -> T {
        self.last_smc = self.smc.preset(speed_mech, torque_ref);
        self.last_smc.torque_ref
    }

    /// Steps 2, 4, 5, 6 of spec §3.7 (the observer, step 3, is run by the caller and its angle and
    /// speed are passed in `inp`). Returns S(k).
    #[inline]
    pub fn update(&mut self, inp: &DriveInputs<T>) -> DriveOutput<T> {
        let est = self.estimator.update(inp.i_ab, inp.v_prev, inp.theta_elec);
        self.update_with_estimate(inp, est)
    }

    /// As [`Self::update`] but with an externally computed flux/torque estimate (used when one
    /// estimator per machine is kept and the master changes, spec §2.3).
    #[inline]
    pub fn update_with_estimate(&mut self, inp: &DriveInputs<T>, est: FluxEstimate<T>) -> DriveOutput<T> {
        if self.tick.is_multiple_of(self.speed_divider as u64) {
            self.last_smc = self.smc.update(inp.speed_ref, inp.accel_ref, inp.speed_mech);
        }
        self.tick += 1;
        let stage = if EXTENDED_REFERENCES { self.fw } else { None };
        let (t_ref, psi_ref, fw) = match stage {
            None => {
                let t_ref = self.last_smc.torque_ref;
                let mut psi_ref = self.mtpa_flux(t_ref);
                if let Some(k) = self.flux_cap {
                    let w = inp.speed_elec.abs();
                    if w > T::ZERO {
                        psi_ref = psi_ref.min(k / w);
                    }
                }
                (t_ref, psi_ref, None)
            }
            Some(fw) => {
                // T* clamped to T_lim(ψ_max), ψ* = min(ψ_MTPA(T*), ψ_max); the speed loop's
                // anti-windup takes the same limit from its next update on.
                let (t_ref, psi_ref, d) =
                    fw.references(self.last_smc.torque_ref, self.v_dc, inp.speed_elec, |t| self.mtpa_flux(t));
                self.smc.set_torque_limit(d.torque_limit);
                (t_ref, psi_ref, Some(d))
            }
        };
        let s = if self.selector_off {
            self.prev
        } else {
            self.selector.select(t_ref - est.torque, psi_ref - est.magnitude, est.angle, self.prev)
        };
        self.prev = s;
        DriveOutput { switch: s, torque_ref: t_ref, flux_ref: psi_ref, estimate: est, smc: self.last_smc, fw }
    }

    /// ψ_MTPA(T*) [Wb] through the one-entry cache.
    #[inline]
    fn mtpa_flux(&mut self, t_ref: T) -> T {
        if t_ref != self.mtpa_cache.0 {
            self.mtpa_cache = (t_ref, self.flux_ref(t_ref));
        }
        self.mtpa_cache.1
    }
}
