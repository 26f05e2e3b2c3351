//! Scenario configuration: plain serde structs with documented defaults, read from TOML.
//!
//! Any field left out keeps its default; `[motor] preset = "table1_stated"` starts the motor
//! section from a named preset. Field names are the spec symbols with a unit suffix.

use crate::error::{EngineError, Result, config_err};
use dtc::{FluxEstimatorKind, SmcParams, SpeedProfile, ZeroVectorMode};
use pmsm::{InverterParams, MechParams, MotorParams};
use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// Which switching controller drives the inverter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Conventional DTC: hysteresis comparators + switching table (spec §3).
    Dtc,
    /// DTNC: an MLP replaces comparators and table, outputs thresholded at 0.5 (spec §7.1).
    /// Default: the paper's configuration is DTNC (raw angle) + MRAS + SMC.
    #[default]
    Dtnc,
    /// The MLP's three outputs clamped to [0, 1] as per-leg duty cycles of a centre-aligned PWM
    /// inside the control period (spec §7.4(3)).
    AnnPwm,
}

/// Which committed network drives `dtnc`/`ann_pwm` when no weights file is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DtncModel {
    /// `models/dtnc-raw.json`: inputs (e_T, e_ψ, θ_s), 3-10-10-3 (the paper's network). Default.
    #[default]
    Raw,
    /// `models/dtnc-sincos.json`: inputs (e_T, e_ψ, sin θ_s, cos θ_s), 4-10-10-3.
    SinCos,
}

/// Where the speed loop (and the `Hybrid` estimator) gets speed and angle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpeedSource {
    /// Ideal encoder: true speed and angle.
    Encoder,
    /// Sensorless: the MRAS observer's estimated speed and angle (spec §5). Default (the paper's
    /// Test 1 is sensorless).
    #[default]
    Mras,
}

/// Scalar type the controllers compute in (the plant always integrates in f64).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// f64 (default).
    #[default]
    F64,
    /// f32, the scalar of the Cortex-M4F firmware: the same generic controller code
    /// ([`dtc::link::DriveUnit`]) with its inputs rounded to f32 at the sampling instant and the
    /// DTNC weights cast as `crates/fw/build.rs` does. Test 1 with `dtc` or `dtnc`
    /// ([`dtc::link::DriveUnit`]) and Test 2 (its two master–slave drives,
    /// [`dtc::link::PairUnit`]); the plant and the vehicle stay f64.
    F32,
}

/// The plant's magnetic model (`[motor] model`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MagneticModel {
    /// Constant L_d, L_q, Φ_f (spec §1.1). Default.
    #[default]
    Linear,
    /// Saturation from the flux map `flux_map_csv` (`docs/SATURATION.md`, [`pmsm::fluxmap`]):
    /// the plant inverts the map and the controller's ψ*(T*) comes from the map's MTPA.
    FluxMap,
}

/// `[motor]`: the Table 1 parameters ([`MotorParams`], its fields directly in the section) and the
/// magnetic model. Reads through to the parameters (`cfg.motor.ld_h`). With `model = "flux_map"`
/// the plant's flux linkage comes from the map; R_s, p, I_max and V_sn from the parameters, and
/// the controller's estimator and observer keep the parameters' L_d, L_q, Φ_f.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorConfig {
    /// Table 1 parameters (`table1_reproduce` by default).
    pub params: MotorParams,
    /// `linear` (default) or `flux_map`.
    pub model: MagneticModel,
    /// Path of the flux-map CSV (`model = "flux_map"`), relative to the working directory, e.g.
    /// `models/flux-maps/table1-saturated.csv`. Default none.
    pub flux_map_csv: Option<String>,
    /// With a flux map: the controller's ψ*(T*) from the map's MTPA (true, default) or from the
    /// closed-form MTPA of the linear parameters (false: a controller that ignores saturation).
    pub flux_map_mtpa: bool,
}

impl Default for MotorConfig {
    /// Table 1 (`table1_reproduce`), linear.
    fn default() -> Self {
        Self::linear(MotorParams::default())
    }
}

impl MotorConfig {
    /// The linear machine with parameters `params`.
    pub fn linear(params: MotorParams) -> Self {
        Self { params, model: MagneticModel::Linear, flux_map_csv: None, flux_map_mtpa: true }
    }

    /// Validates the parameters and the model fields, naming the field.
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        match (self.model, &self.flux_map_csv) {
            (MagneticModel::FluxMap, None) => {
                Err(config_err("motor.flux_map_csv", "is required with model = \"flux_map\""))
            }
            (MagneticModel::FluxMap, Some(p)) if p.trim().is_empty() => {
                Err(config_err("motor.flux_map_csv", "must be a file path"))
            }
            (MagneticModel::Linear, Some(_)) => {
                Err(config_err("motor.flux_map_csv", "is only used with model = \"flux_map\""))
            }
            (MagneticModel::Linear, None) if !self.flux_map_mtpa => {
                Err(config_err("motor.flux_map_mtpa", "is only used with model = \"flux_map\""))
            }
            _ => Ok(()),
        }
    }

    /// Reads and validates the flux map (`model = "flux_map"`; `None` for the linear model). A
    /// reciprocity mismatch above [`pmsm::fluxmap::RECIPROCITY_WARN`] is returned as a warning.
    pub fn load_flux_map(&self) -> Result<Option<(pmsm::fluxmap::FluxMap, Option<String>)>> {
        let (MagneticModel::FluxMap, Some(path)) = (self.model, &self.flux_map_csv) else {
            return Ok(None);
        };
        let text = std::fs::read_to_string(path)
            .map_err(|e| config_err("motor.flux_map_csv", format!("cannot read `{path}`: {e}")))?;
        let map = pmsm::fluxmap::FluxMap::from_csv_str(&text)
            .map_err(|e| config_err("motor.flux_map_csv", format!("`{path}`: {e}")))?;
        let r = map.reciprocity();
        let warning = (r.relative > pmsm::fluxmap::RECIPROCITY_WARN)
            .then(|| format!("motor.flux_map_csv `{path}`: the map is not quite reciprocal: {r}"));
        Ok(Some((map, warning)))
    }
}

impl core::ops::Deref for MotorConfig {
    type Target = MotorParams;
    fn deref(&self) -> &MotorParams {
        &self.params
    }
}

impl core::ops::DerefMut for MotorConfig {
    fn deref_mut(&mut self) -> &mut MotorParams {
        &mut self.params
    }
}

impl Serialize for MotorConfig {
    /// The parameters' fields, then `model`, `flux_map_csv` and `flux_map_mtpa` where they differ
    /// from the defaults (so a linear config prints as before).
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::Error;
        let mut t = toml::Table::try_from(self.params).map_err(S::Error::custom)?;
        if self.model != MagneticModel::Linear {
            t.insert("model".into(), toml::Value::try_from(self.model).map_err(S::Error::custom)?);
        }
        if let Some(p) = &self.flux_map_csv {
            t.insert("flux_map_csv".into(), toml::Value::String(p.clone()));
        }
        if !self.flux_map_mtpa {
            t.insert("flux_map_mtpa".into(), toml::Value::Boolean(false));
        }
        t.serialize(s)
    }
}

impl<'de> Deserialize<'de> for MotorConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error;
        let mut t = toml::Table::deserialize(d)?;
        let model = match t.remove("model") {
            None => MagneticModel::Linear,
            Some(v) => MagneticModel::deserialize(v)
                .map_err(|e| D::Error::custom(format!("motor.model: {e} (linear, flux_map)")))?,
        };
        let flux_map_csv = match t.remove("flux_map_csv") {
            None => None,
            Some(toml::Value::String(p)) => Some(p),
            Some(_) => return Err(D::Error::custom("motor.flux_map_csv: must be a string")),
        };
        let flux_map_mtpa = match t.remove("flux_map_mtpa") {
            None => true,
            Some(toml::Value::Boolean(b)) => b,
            Some(_) => return Err(D::Error::custom("motor.flux_map_mtpa: must be a boolean")),
        };
        let params = MotorParams::deserialize(toml::Value::Table(t))
            .map_err(|e| D::Error::custom(format!("{e} (or `model`, `flux_map_csv`, `flux_map_mtpa`)")))?;
        Ok(Self { params, model, flux_map_csv, flux_map_mtpa })
    }
}

/// MRAS observer settings (spec §5.2–§5.4); its machine model is the controller's model
/// (`[motor]` × `[control.model_scale]`) and its period the control period.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverConfig {
    /// K_p [rad/s per A²]. Default 0.2.
    pub kp: f64,
    /// K_i [rad/s² per A²]. Default 200.
    pub ki: f64,
    /// Adaptation law: `weighted` (default), `paper28`, `identity`.
    pub law: observer::MrasLaw,
    /// Adjustable-model discretisation: `forward_euler` (default) or `exact_zoh`.
    pub discretisation: observer::Discretisation,
    /// Voltage rotation: `mid_interval` (default) or `sample_instant`.
    pub voltage_timing: observer::VoltageTiming,
    /// Saturation of |Ω̂| [rad/s]. Default 1000.
    pub speed_mech_max: f64,
}

impl Default for ObserverConfig {
    fn default() -> Self {
        let d = observer::MrasParams::<f64>::default();
        Self {
            kp: d.kp,
            ki: d.ki,
            law: d.law,
            discretisation: d.discretisation,
            voltage_timing: d.voltage_timing,
            speed_mech_max: d.speed_mech_max,
        }
    }
}

impl ObserverConfig {
    /// Validates the gains and the speed bound (the rest is checked by the observer itself when
    /// it is built), naming the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.kp.is_finite() && self.kp >= 0.0) {
            return Err(config_err("observer.kp", "must be finite and >= 0"));
        }
        if !(self.ki.is_finite() && self.ki >= 0.0) {
            return Err(config_err("observer.ki", "must be finite and >= 0"));
        }
        positive("observer.speed_mech_max", self.speed_mech_max)
    }

    /// The observer parameters for a controller model, period and initial angle.
    pub fn params(&self, model: &MotorParams, ts: f64, theta_elec0: f64) -> observer::MrasParams<f64> {
        observer::MrasParams {
            model: pmsm::MotorModel::from_motor(model),
            kp: self.kp,
            ki: self.ki,
            law: self.law,
            discretisation: self.discretisation,
            voltage_timing: self.voltage_timing,
            ts_s: ts,
            theta_elec0,
            speed_elec0: 0.0,
            speed_filter_tau_s: 2e-3,
            speed_mech_max: self.speed_mech_max,
        }
    }
}

/// Current-sensor model: seeded Gaussian noise on each measured phase current.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// σ of the noise added to each of i_a, i_b (i_c = −i_a − i_b) [A]. Default 0 (ideal).
    pub current_noise_std_a: f64,
    /// PRNG seed (splitmix64). Default 1.
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self { current_noise_std_a: 0.0, seed: 1 }
    }
}

/// Multipliers applied to the motor parameters to form the controller's model (1 = exact).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelScale {
    /// R̂_s / R_s. Default 1.
    pub rs: f64,
    /// L̂_d / L_d. Default 1.
    pub ld: f64,
    /// L̂_q / L_q. Default 1.
    pub lq: f64,
    /// Φ̂_f / Φ_f. Default 1.
    pub flux_pm: f64,
}

impl Default for ModelScale {
    fn default() -> Self {
        Self { rs: 1.0, ld: 1.0, lq: 1.0, flux_pm: 1.0 }
    }
}

/// Drive control settings (spec §3.3, §3.6, §6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// Switching controller: `dtc`, `dtnc` (default) or `ann_pwm`.
    pub controller: ControllerKind,
    /// Speed/angle source: `encoder` or `mras` (default).
    pub speed_source: SpeedSource,
    /// Committed network for `dtnc`/`ann_pwm` (a `--model FILE` replaces it). Default `raw`.
    pub dtnc_model: DtncModel,
    /// Control period T_s [s], 0 < T_s ≤ 1e-3. Default 20e-6.
    pub control_period_s: f64,
    /// RK4 sub-steps per control period N_sub of the `reference` integrator (`[integrator]`; the
    /// `fast` scheme takes `integrator.n_sub`). Default 4.
    pub n_sub: u32,
    /// Speed loop every N_ω control periods. Default 5.
    pub speed_divider: u32,
    /// Flux half-band h_ψ [Wb]. Default 0.002.
    pub flux_band_wb: f64,
    /// Torque half-band h_T [N·m]. Default 0.5.
    pub torque_band_nm: f64,
    /// Zero-vector mode. Default `min_switching`.
    pub zero_vector: ZeroVectorMode,
    /// Flux estimator. Default `{ kind = "pure" }`.
    pub flux_estimator: FluxEstimatorKind,
    /// Apply S(k) over [k+1, k+2] instead of [k, k+1] (spec §3.7). Default false.
    pub delay_one_sample: bool,
    /// Voltage cap on ψ* (spec §4.2). Default false.
    pub flux_cap: bool,
    /// Field weakening above base speed (`dtc::field_weakening`, docs/FIELD_WEAKENING.md):
    /// ψ* = min(ψ_MTPA(T*), ψ_max) with ψ_max = k V_dc/(√3 |ω̂_e|), and T* limited to what the
    /// current limit and MTPV allow at ψ_max. Test 1 with the f64 controller; replaces
    /// `flux_cap`. Default false (left out of a printed config while false).
    #[serde(skip_serializing_if = "is_false")]
    pub field_weakening: bool,
    /// Voltage margin k of the field-weakening flux limit, 0 < k ≤ 1. Default 0.95 (the k_v of
    /// spec §4.2; left out of a printed config while 0.95).
    #[serde(skip_serializing_if = "is_default_margin")]
    pub fw_voltage_margin: f64,
    /// Include the R̂_s drop in the field-weakening voltage limit,
    /// ω̂_e ψ + R̂_s |T*|/((3/2) p ψ) ≤ k V_dc/√3 (false: neglected, the spec's convention of
    /// Eq. 21). Default false (left out of a printed config while false).
    #[serde(skip_serializing_if = "is_false")]
    pub fw_stator_resistance: bool,
    /// Dead-time compensation t̂_d [s] of the controller's applied-voltage reconstruction (the
    /// voltage v(k−1) that the flux estimator and the MRAS integrate, docs/INVERTER.md): each leg
    /// edge adds the pole-voltage error of a dead interval t̂_d whose diode the leg current's sign
    /// chooses, averaging ΔV̄ = −t̂_d f_leg V_dc sign(i) per leg. Test 1 with the f64 controller;
    /// 0 ≤ t̂_d < T_s/2. Default 0 = off (left out of a printed config while 0).
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub dead_time_compensation_s: f64,
    /// Sliding-mode speed controller.
    pub smc: SmcParams,
    /// Controller-model errors (robustness studies).
    pub model_scale: ModelScale,
    /// Controller scalar: `f64` (default) or `f32` (see [`Precision`]).
    pub precision: Precision,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            controller: ControllerKind::Dtnc,
            speed_source: SpeedSource::Mras,
            dtnc_model: DtncModel::Raw,
            control_period_s: 20e-6,
            n_sub: 4,
            speed_divider: 5,
            flux_band_wb: 0.002,
            torque_band_nm: 0.5,
            zero_vector: ZeroVectorMode::MinSwitching,
            flux_estimator: FluxEstimatorKind::Pure,
            delay_one_sample: false,
            flux_cap: false,
            field_weakening: false,
            fw_voltage_margin: DEFAULT_FW_VOLTAGE_MARGIN,
            fw_stator_resistance: false,
            dead_time_compensation_s: 0.0,
            smc: SmcParams::default(),
            model_scale: ModelScale::default(),
            precision: Precision::F64,
        }
    }
}

/// Default voltage margin k of `control.fw_voltage_margin` (spec §4.2's k_v).
pub const DEFAULT_FW_VOLTAGE_MARGIN: f64 = 0.95;

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_default_margin(k: &f64) -> bool {
    k.to_bits() == DEFAULT_FW_VOLTAGE_MARGIN.to_bits()
}

/// Test 1 scenario (spec §8.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Test1Scenario {
    /// Duration [s]. Default 1.0.
    pub t_end_s: f64,
    /// Speed target Ω* (mechanical) [rad/s]. Default 400.
    pub speed_ref_rad_s: f64,
    /// Reference profile. Default ramp at 2000 rad/s².
    pub profile: SpeedProfile,
    /// Load torque before the step [N·m]. Default 15.
    pub load_initial_nm: f64,
    /// Load torque after the step [N·m]. Default 20.
    pub load_final_nm: f64,
    /// Load step time [s], rounded to the control grid. Default 0.4.
    pub load_step_s: f64,
    /// Pre-step metric window [t0, t1) [s]. Default [0.30, 0.40); when a config read by
    /// [`load_test1`] leaves it out, [`Test1Scenario::default_windows`] derives it from
    /// `load_step_s` and `t_end_s`.
    pub window_pre_s: [f64; 2],
    /// Post-step metric window [t0, t1) [s]. Default [0.80, 1.00); derived like `window_pre_s`
    /// when left out.
    pub window_post_s: [f64; 2],
    /// Initial mechanical angle θ_m0 [rad] (known to the controller). Default 0.
    pub theta_mech0_rad: f64,
}

impl Default for Test1Scenario {
    fn default() -> Self {
        Self {
            t_end_s: 1.0,
            speed_ref_rad_s: 400.0,
            profile: SpeedProfile::default(),
            load_initial_nm: 15.0,
            load_final_nm: 20.0,
            load_step_s: 0.4,
            window_pre_s: [0.30, 0.40],
            window_post_s: [0.80, 1.00],
            theta_mech0_rad: 0.0,
        }
    }
}

/// A time rounded to the microsecond [s]: the nearest `f64` to a decimal with six places, i.e.
/// the value a TOML literal such as `0.3` reads as.
fn to_micros(t_s: f64) -> f64 {
    libm::round(t_s * 1e6) / 1e6
}

impl Test1Scenario {
    /// The metric windows that follow the timeline, `(pre, post)` [s]: with the load step t_L
    /// inside the run, pre = [0.75 t_L, t_L) and post = [t_L + 2/3 (t_end − t_L), t_end) (the
    /// last quarter before the step, the last third after it); with no step inside the run,
    /// pre = [0.3 t_end, 0.4 t_end) and post = [0.8 t_end, t_end). Derived window starts are
    /// rounded to the microsecond, so the defaults (t_L = 0.4 s, t_end = 1 s) give exactly
    /// [0.30, 0.40) and [0.80, 1.00).
    pub fn default_windows(&self) -> ([f64; 2], [f64; 2]) {
        let (tl, te) = (self.load_step_s, self.t_end_s);
        if tl > 0.0 && tl < te {
            ([to_micros(0.75 * tl), tl], [to_micros(tl + (te - tl) * (2.0 / 3.0)), te])
        } else {
            ([to_micros(0.3 * te), to_micros(0.4 * te)], [to_micros(0.8 * te), te])
        }
    }
}

/// Output settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Keep every N-th control-period sample in `trace.csv`/`trace.mcap`/Python (the digest always
    /// covers every sample). Default 10 (200 µs at 20 µs).
    pub decimation: u64,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self { decimation: 10 }
    }
}

/// Complete Test 1 configuration. Every section is optional in TOML.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Test1Config {
    /// Motor (Table 1, `table1_reproduce`, linear; [`MotorConfig`]).
    pub motor: MotorConfig,
    /// Shaft (J = 0.02 kg·m², f = 0.005 N·m·s/rad).
    pub mechanics: MechParams,
    /// DC link (400 V).
    pub inverter: InverterParams,
    /// Control.
    pub control: ControlConfig,
    /// Scenario timeline.
    pub scenario: Test1Scenario,
    /// MRAS observer (runs in every mode; closes the loop with `speed_source = "mras"`).
    pub observer: ObserverConfig,
    /// Current sensors.
    pub sensors: SensorConfig,
    /// Output decimation.
    pub output: OutputConfig,
    /// Plant integration scheme (`fast` default, `reference` = v1.1; [`crate::integrator`]).
    pub integrator: crate::integrator::IntegratorConfig,
}

/// Checks a value is finite and > 0.
pub(crate) fn positive(field: &str, v: f64) -> Result<()> {
    numerics::positive("", "", v)
        .map(|_| ())
        .map_err(|e| config_err(field, format!("{} (got {v})", e.expected)))
}

/// Checks a value is finite.
pub(crate) fn finite(field: &str, v: f64) -> Result<()> {
    numerics::finite("", "", v)
        .map(|_| ())
        .map_err(|_| config_err(field, format!("must be finite (got {v})")))
}

impl ControlConfig {
    /// Validates ranges, naming the field.
    pub fn validate(&self) -> Result<()> {
        let ts = self.control_period_s;
        positive("control.control_period_s", ts)?;
        if ts > 1e-3 {
            return Err(config_err("control.control_period_s", format!("must be <= 1e-3 s (got {ts})")));
        }
        if !(1..=1000).contains(&self.n_sub) {
            return Err(config_err("control.n_sub", format!("must be in 1..=1000 (got {})", self.n_sub)));
        }
        if !(1..=10_000).contains(&self.speed_divider) {
            return Err(config_err("control.speed_divider", "must be in 1..=10000"));
        }
        positive("control.flux_band_wb", self.flux_band_wb)?;
        positive("control.torque_band_nm", self.torque_band_nm)?;
        if let FluxEstimatorKind::Hybrid { corner_rad_s } = self.flux_estimator {
            positive("control.flux_estimator.corner_rad_s", corner_rad_s)?;
        }
        self.smc.validate()?;
        let m = &self.model_scale;
        positive("control.model_scale.rs", m.rs)?;
        positive("control.model_scale.ld", m.ld)?;
        positive("control.model_scale.lq", m.lq)?;
        positive("control.model_scale.flux_pm", m.flux_pm)?;
        let k = self.fw_voltage_margin;
        if !(k.is_finite() && k > 0.0 && k <= 1.0) {
            return Err(config_err("control.fw_voltage_margin", format!("must be in (0, 1] (got {k})")));
        }
        if self.field_weakening && self.flux_cap {
            return Err(config_err(
                "control.field_weakening",
                "replaces control.flux_cap (its flux limit is the same cap); set only one",
            ));
        }
        if self.field_weakening && self.precision == Precision::F32 {
            return Err(config_err(
                "control.field_weakening",
                "runs in the f64 controller only (not with control.precision = \"f32\")",
            ));
        }
        let tc = self.dead_time_compensation_s;
        if !(tc.is_finite() && tc >= 0.0 && tc < 0.5 * self.control_period_s) {
            return Err(config_err(
                "control.dead_time_compensation_s",
                format!("must be in [0, T_s/2) = [0, {} s) (got {tc})", 0.5 * self.control_period_s),
            ));
        }
        if tc > 0.0 && self.precision == Precision::F32 {
            return Err(config_err(
                "control.dead_time_compensation_s",
                "runs in the f64 controller only (not with control.precision = \"f32\")",
            ));
        }
        if self.precision == Precision::F32 && self.controller == ControllerKind::AnnPwm {
            return Err(config_err(
                "control.precision",
                "f32 supports the `dtc` and `dtnc` controllers only",
            ));
        }
        Ok(())
    }
}

impl Test1Config {
    /// Validates every section.
    pub fn validate(&self) -> Result<()> {
        self.motor.validate()?;
        self.mechanics.validate()?;
        self.inverter.validate()?;
        self.control.validate()?;
        if self.motor.model == MagneticModel::FluxMap && self.control.precision == Precision::F32 {
            return Err(config_err(
                "motor.model",
                "flux_map runs with the f64 controller only (control.precision = \"f64\")",
            ));
        }
        if self.motor.model == MagneticModel::FluxMap && self.inverter.dc_link.is_some() {
            return Err(config_err(
                "inverter.dc_link",
                "is not combined with model = \"flux_map\" yet (the DC-link plant is the linear machine's)",
            ));
        }
        if self.motor.model == MagneticModel::FluxMap && self.control.field_weakening {
            return Err(config_err(
                "control.field_weakening",
                "is not combined with model = \"flux_map\" yet (its limits use the linear model's MTPA)",
            ));
        }
        self.integrator.validate_fields()?;
        if self.inverter.dc_link.is_some_and(|d| d.measurement == pmsm::DcMeasurement::PeriodMean) {
            return Err(config_err(
                "inverter.dc_link.measurement",
                "Test 1's controller samples v_dc at the control instant only: must be \"sample\"",
            ));
        }
        if self.inverter.dc_link.is_some() && !self.inverter.is_ideal() {
            return Err(config_err(
                "inverter.dc_link",
                "is not combined with the dead time and device drops yet; set those to 0",
            ));
        }
        if self.integrator.method_in_force() == crate::integrator::Method::Rk6
            && (self.inverter.dc_link.is_some() || !self.inverter.is_ideal())
        {
            return Err(config_err(
                "integrator.method",
                "\"rk6\" runs with the ideal inverter only (the DC link, the dead time and the device \
                 drops integrate with RK4): use method = \"rk4\" (with n_sub = 4, Test 1's default)",
            ));
        }
        if self.inverter.dead_time_s >= 0.5 * self.control.control_period_s {
            return Err(config_err(
                "inverter.dead_time_s",
                format!("must be below half the control period ({} s)", 0.5 * self.control.control_period_s),
            ));
        }
        let s = &self.scenario;
        positive("scenario.t_end_s", s.t_end_s)?;
        if s.t_end_s > 1000.0 {
            return Err(config_err("scenario.t_end_s", "must be <= 1000 s"));
        }
        finite("scenario.speed_ref_rad_s", s.speed_ref_rad_s)?;
        if s.speed_ref_rad_s == 0.0 {
            return Err(config_err("scenario.speed_ref_rad_s", "must be non-zero"));
        }
        s.profile.validate()?;
        finite("scenario.load_initial_nm", s.load_initial_nm)?;
        finite("scenario.load_final_nm", s.load_final_nm)?;
        finite("scenario.load_step_s", s.load_step_s)?;
        finite("scenario.theta_mech0_rad", s.theta_mech0_rad)?;
        for (name, w) in
            [("scenario.window_pre_s", s.window_pre_s), ("scenario.window_post_s", s.window_post_s)]
        {
            finite(name, w[0])?;
            finite(name, w[1])?;
            if !(w[0] >= 0.0 && w[1] > w[0] && w[1] <= s.t_end_s + 1e-12) {
                return Err(config_err(name, format!("must satisfy 0 <= t0 < t1 <= t_end_s (got {w:?})")));
            }
        }
        self.observer.validate()?;
        let n = self.sensors.current_noise_std_a;
        if !(n.is_finite() && n >= 0.0) {
            return Err(config_err(
                "sensors.current_noise_std_a",
                format!("must be finite and >= 0 (got {n})"),
            ));
        }
        if self.output.decimation == 0 {
            return Err(config_err("output.decimation", "must be >= 1"));
        }
        Ok(())
    }
}

/// Reads a config: the TOML `text` and then the dotted `overrides` are layered over `C::default()`
/// **field by field** (a section that names one field keeps every other default of `C`, which
/// matters where `C`'s defaults differ from a section type's own, as in Test 2), with
/// `[motor] preset = …` replacing the default motor first. Unknown fields are errors.
pub fn load_toml<C: Serialize + DeserializeOwned + Default>(
    text: &str,
    overrides: &[(String, toml::Value)],
) -> Result<C> {
    load_user(user_table(text, overrides)?)
}

/// Reads a Test 1 config as [`load_toml`] does; a metric window the text and the overrides leave
/// out follows the timeline ([`Test1Scenario::default_windows`]), so a shortened run
/// (`scenario.t_end_s = 0.5`) gets windows inside it. The effective config lists the windows
/// it used, so running it again gives the same result.
pub fn load_test1(text: &str, overrides: &[(String, toml::Value)]) -> Result<Test1Config> {
    load_test1_over(&Test1Config::default(), text, overrides)
}

/// [`load_test1`] layered over `base` instead of `Test1Config::default()` (the `test1-fw`
/// scenario's defaults, `crate::field_weakening::test1_fw_defaults`); `base`'s windows are
/// replaced by the timeline's unless the text or the overrides give them.
pub fn load_test1_over(
    base: &Test1Config,
    text: &str,
    overrides: &[(String, toml::Value)],
) -> Result<Test1Config> {
    let user = user_table(text, overrides)?;
    let given =
        |key: &str| user.get("scenario").and_then(toml::Value::as_table).is_some_and(|s| s.contains_key(key));
    let (pre_given, post_given) = (given("window_pre_s"), given("window_post_s"));
    let mut c: Test1Config = load_user_over(base, user)?;
    let (pre, post) = c.scenario.default_windows();
    if !pre_given {
        c.scenario.window_pre_s = pre;
    }
    if !post_given {
        c.scenario.window_post_s = post;
    }
    Ok(c)
}

/// The user's table: the TOML `text` with the dotted `overrides` set in it.
fn user_table(text: &str, overrides: &[(String, toml::Value)]) -> Result<toml::Table> {
    let mut user: toml::Table =
        text.parse().map_err(|e: toml::de::Error| EngineError::parse(e.to_string()))?;
    for (k, v) in overrides {
        set_dotted(&mut user, k, v.clone())?;
    }
    Ok(user)
}

/// Layers the user's table over `C::default()` (see [`load_toml`]).
fn load_user<C: Serialize + DeserializeOwned + Default>(user: toml::Table) -> Result<C> {
    load_user_over(&C::default(), user)
}

/// Layers the user's table over `base` (see [`load_toml`]).
fn load_user_over<C: Serialize + DeserializeOwned>(base: &C, mut user: toml::Table) -> Result<C> {
    let toml::Value::Table(mut base) = toml::Value::try_from(base).expect("configs serialise") else {
        unreachable!("a config struct serialises to a table")
    };
    if let Some(toml::Value::Table(motor)) = user.get_mut("motor")
        && let Some(p) = motor.remove("preset")
    {
        let name = p.as_str().ok_or_else(|| config_err("motor.preset", "must be a string"))?;
        let preset = MotorParams::preset(name).ok_or_else(|| {
            config_err("motor.preset", format!("unknown preset `{name}` (table1_reproduce, table1_stated)"))
        })?;
        base.insert("motor".into(), toml::Value::try_from(preset).expect("serialisable"));
    }
    merge(&mut base, user);
    base.try_into().map_err(|e: toml::de::Error| EngineError::parse(e.to_string()))
}

/// Deep merge of `over` into `base`: tables recursively, any other value replaces. A table that
/// names a different `kind` (a tagged variant such as `flux_estimator` or `profile`) replaces the
/// default variant whole, so none of the old variant's fields are left behind.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o))
                if o.get("kind").is_none() || o.get("kind") == b.get("kind") =>
            {
                merge(b, o)
            }
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Sets `a.b.c = v` in a TOML table, creating intermediate tables.
pub fn set_dotted(table: &mut toml::Table, key: &str, v: toml::Value) -> Result<()> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().filter(|s| !s.is_empty()).ok_or_else(|| config_err(key, "empty key"))?;
    let mut cur = table;
    for p in parts {
        let entry = cur.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(config_err(key, format!("`{p}` is not a section"))),
        };
    }
    cur.insert(last.to_string(), v);
    Ok(())
}

/// Parses `KEY=VALUE` (VALUE in TOML syntax; bare words become strings).
pub fn parse_override(s: &str) -> Result<(String, toml::Value)> {
    let (k, v) = s.split_once('=').ok_or_else(|| config_err(s, "override must be KEY=VALUE"))?;
    let v = v.trim();
    let value = match format!("v = {v}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("key v"),
        Err(_) => toml::Value::String(v.to_string()),
    };
    Ok((k.trim().to_string(), value))
}

/// Serialises a config to TOML (for `--print-config`).
pub fn to_toml<C: Serialize>(c: &C) -> String {
    toml::to_string(c).expect("configs serialise")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let c = Test1Config::default();
        let s = to_toml(&c);
        let back: Test1Config = load_toml(&s, &[]).unwrap();
        assert_eq!(back, c);
        c.validate().unwrap();
    }

    #[test]
    fn preset_and_overrides() {
        let c: Test1Config = load_toml("[motor]\npreset = \"table1_stated\"\nrs_ohm = 0.5\n", &[]).unwrap();
        assert_eq!(c.motor.i_max_a, 100.0);
        assert_eq!(c.motor.rs_ohm, 0.5);
        let o = parse_override("control.torque_band_nm=0.25").unwrap();
        let c: Test1Config = load_toml("", &[o]).unwrap();
        assert_eq!(c.control.torque_band_nm, 0.25);
        let o = parse_override("control.zero_vector=classic").unwrap();
        let c: Test1Config = load_toml("", &[o]).unwrap();
        assert_eq!(c.control.zero_vector, ZeroVectorMode::Classic);
    }

    #[test]
    fn sections_layer_over_defaults_and_variants_replace() {
        let c: Test1Config = load_toml("[scenario.profile]\nkind = \"step\"\n", &[]).unwrap();
        assert_eq!(c.scenario.profile, SpeedProfile::Step);
        let c: Test1Config =
            load_toml("[control.flux_estimator]\nkind = \"hybrid\"\ncorner_rad_s = 300.0\n", &[]).unwrap();
        assert_eq!(c.control.flux_estimator, FluxEstimatorKind::Hybrid { corner_rad_s: 300.0 });
        let c: Test1Config = load_toml("[scenario.profile]\naccel_rad_s2 = 1000.0\n", &[]).unwrap();
        assert_eq!(c.scenario.profile, SpeedProfile::Ramp { accel_rad_s2: 1000.0 });
        assert_eq!(c.scenario.t_end_s, 1.0);
    }

    #[test]
    fn default_windows_follow_the_timeline_and_keep_the_paper_values() {
        let c = load_test1("", &[]).unwrap();
        assert_eq!(c, Test1Config::default());
        let c = load_test1("[scenario]\nt_end_s = 0.5\n", &[]).unwrap();
        assert_eq!(c.scenario.window_pre_s, [0.3, 0.4]);
        assert_eq!(c.scenario.window_post_s, [0.466667, 0.5]);
        c.validate().unwrap();
        let c = load_test1("[scenario]\nt_end_s = 0.2\n", &[]).unwrap();
        assert_eq!((c.scenario.window_pre_s, c.scenario.window_post_s), ([0.06, 0.08], [0.16, 0.2]));
        c.validate().unwrap();
        let o = parse_override("scenario.window_post_s=[0.45,0.5]").unwrap();
        let c = load_test1("[scenario]\nt_end_s = 0.5\n", &[o]).unwrap();
        assert_eq!(c.scenario.window_post_s, [0.45, 0.5]);
        let again = load_test1(&to_toml(&c), &[]).unwrap();
        assert_eq!(again, c);
    }

    #[test]
    fn errors_name_the_field() {
        let e = load_toml::<Test1Config>("[motor]\nbogus = 1\n", &[]).unwrap_err().to_string();
        assert!(e.contains("bogus"), "{e}");
        let c: Test1Config = load_toml("[motor]\nld_h = -1.0\n", &[]).unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("motor.ld_h"));
        let c: Test1Config = load_toml("[motor]\nrs_ohm = nan\n", &[]).unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("motor.rs_ohm"));
        let c: Test1Config = load_toml("[control]\ncontrol_period_s = 2e-3\n", &[]).unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("control.control_period_s"));
        // An integer 0 is accepted for an f64 field and then rejected by validation.
        let c: Test1Config = load_toml("[inverter]\nv_dc_v = 0\n", &[]).unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("inverter.v_dc_v"));
    }
}
