//! Test 2 configuration and its validation (spec vehicle §6.2, §6.3; motor-control §2.3).

use crate::config::{ControlConfig, ControllerKind, ObserverConfig, SpeedSource, finite, positive};
use crate::error::{Result, config_err};
use dtc::SmcParams;
use dtc::pair::MasterRule;
use pmsm::{InverterParams, MotorParams};
use serde::{Deserialize, Serialize};
use vehicle::{EdMode, Params, Scenario};

/// Test 2 variant (spec vehicle Decision 2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// `test2.paper` (§6.2): from rest to 2.0 m/s, peak 0.05 rad, kinematic ED.
    #[default]
    Paper,
    /// `test2.hs` (§6.3): flying start at 20 m/s, peak 0.02 rad, steady-state-yaw ED.
    Hs,
}

impl Variant {
    /// Name as in the presets.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Hs => "hs",
        }
    }
}

/// Which machine of each pair is master at t = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialMaster {
    /// M1 (A) and M3 (B), the more loaded front motors at the launch (vehicle Decision 3). Default.
    #[default]
    Front,
    /// M2 (A) and M4 (B).
    Rear,
}

/// `[scenario]` of Test 2 (spec vehicle §6.2, §6.3; motor-control §2.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Test2Scenario {
    /// `paper` (default) or `hs`.
    pub variant: Variant,
    /// Duration [s]. Default 24 (Decision 1).
    pub t_end_s: f64,
    /// Overrides the variant's peak |δ| [rad] (0.05 paper, 0.02 hs) if set.
    pub peak_steer_rad: Option<f64>,
    /// Overrides the variant's speed command v* [m/s] (2.0 paper, 20 hs) if set.
    pub speed_ref_mps: Option<f64>,
    /// Overrides the variant's ED mode (`kinematic` paper, `steady_state_yaw` hs) if set.
    pub ed_mode: Option<EdMode>,
    /// Master-selection signal (motor-control §2.3). Default `load_angle`.
    pub master_selection: MasterRule,
    /// Load-angle hysteresis h_ms [deg electrical]. Default 1.
    pub master_hysteresis_deg: f64,
    /// Time constant τ_ms of the low-pass on the master-selection signal [s]
    /// ([`dtc::pair::SelectionFilter`]; 0 = none). Default 0.05.
    pub master_filter_tau_s: f64,
    /// Minimum dwell between master changes [s]. Default 1e-3.
    pub master_dwell_s: f64,
    /// Hysteresis of the `lower_speed` rule [rad/s]. Default 0.05.
    pub master_speed_hysteresis_rad_s: f64,
    /// Hysteresis of the `larger_load_torque` rule [N·m]. Default 1.
    pub master_torque_hysteresis_nm: f64,
    /// Master at t = 0. Default `front`.
    pub initial_master: InitialMaster,
    /// Flying start: preset the speed loops to the steady torques of vehicle §4
    /// (`resistance::steady_wheel_torques`). Default true (no effect when starting from rest).
    pub preset_speed_loop: bool,
    /// Straight-running metric window [t0, t1) [s]. Default [5, 6].
    pub straight_window_s: [f64; 2],
    /// Turn metric windows (right turn, left turn) [s]. Default [[8, 11], [15.5, 18.5]].
    pub turn_windows_s: [[f64; 2]; 2],
}

impl Default for Test2Scenario {
    fn default() -> Self {
        Self {
            variant: Variant::Paper,
            t_end_s: 24.0,
            peak_steer_rad: None,
            speed_ref_mps: None,
            ed_mode: None,
            master_selection: MasterRule::LoadAngle,
            master_hysteresis_deg: 1.0,
            master_filter_tau_s: 0.05,
            master_dwell_s: 1e-3,
            master_speed_hysteresis_rad_s: 0.05,
            master_torque_hysteresis_nm: 1.0,
            initial_master: InitialMaster::Front,
            preset_speed_loop: true,
            straight_window_s: [5.0, 6.0],
            turn_windows_s: [[8.0, 11.0], [15.5, 18.5]],
        }
    }
}

impl Test2Scenario {
    /// The vehicle scenario: the variant's preset with the overrides applied.
    pub fn vehicle_scenario(&self) -> Scenario {
        let mut s = match self.variant {
            Variant::Paper => Scenario::paper(),
            Variant::Hs => Scenario::hs(),
        };
        if let Some(v) = self.peak_steer_rad {
            s.peak_steer_rad = v;
        }
        if let Some(v) = self.speed_ref_mps {
            s.speed_ref_mps = v;
            if self.variant == Variant::Hs {
                s.initial_speed_mps = v;
            }
        }
        if let Some(m) = self.ed_mode {
            s.ed_mode = m;
        }
        s.duration_s = self.t_end_s;
        s
    }
}

/// Where the sensorless speed loop takes its speed from (`speed_observer.kind`).
///
/// Test 2 default: [`Self::Mechanical`]. Why (measured in Test 2-HS, straight window 5–6 s, with
/// the MRAS speed fed straight into the loop through the 30 ms filter, σ(T*) = 10.1 N·m against
/// 0.08 N·m with the encoder):
/// * the MRAS speed error ω̂ − Ω is ≈ 0.5 rad/s RMS, mostly at 1–25 kHz (the k_p ε path, §5.2),
///   and the loop's proportional gain J_loop(c + k + ε/φ) ≈ 6.1·10³ N·m per rad/s turns even that
///   filtered (the filter leaves 33/ω of it, and the 10 kHz speed loop aliases the rest down) into
///   N·m: T* had 7 N·m RMS above 1 kHz;
/// * in 4–200 Hz the error is a deterministic function of T* (coherence 0.97–1.0): ≈ 1.6·10⁻⁵ s·dT*/dt,
///   a torque-proportional bias of the MRAS angle of ≈ 5·10⁻⁵ rad electrical per N·m, the same with
///   K_p = 0.2 or 0.02 and with the encoder in the loop. Differentiated, it closes a second loop
///   T* → ω̂ → T* of gain ≈ P·1.6·10⁻⁵/τ_ω ≈ 3 over a broad band; it is what raises the MRAS noise
///   from 0.09 rad/s (encoder in the loop) to 0.48 rad/s at 3–10 kHz.
///
/// Any speed taken from the MRAS angle alone (its own speed, a longer angle difference, a PLL on
/// it) carries that bias's derivative; lowering K_p only removes part of the kHz noise (σ(T*) =
/// 4.5, 2.9, 1.6 N·m at K_p = 0.1, 0.05, 0.02). The mechanical observer takes the high frequencies
/// from the model J_loop Ω̇ = T̂_e − T̂_L instead, and the MRAS angle only below ω_o = 10 rad/s, so
/// neither the kHz noise nor the torque-correlated error reaches the loop; with that the loop needs
/// no long filter (τ_ω = 2 ms, the loop on the J_loop model has ≈ 60° phase margin), which a
/// model-driven speed requires: with τ_ω = 30 ms a loop closed on 1/(J_loop s) has no phase margin
/// left at its ≈ 12 Hz crossover. Measured (24 s runs, `fast`): σ(T*) = 0.07 N·m in Test 2-HS and
/// 0.08 N·m in Test 2, the straight split within 0.03 N·m of the encoder's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedObserverKind {
    /// The MRAS speed Ω̂ itself (spec motor-control §5), through `control.smc.filter_tau_s`.
    Mras,
    /// A mechanical observer per machine ([`observer::MechObserver`]): J_loop Ω̂̇ = T̂_e − T̂_L,
    /// driven by the flux estimator's torque T̂_e and corrected by the MRAS angle, through
    /// `speed_observer.loop_filter_tau_s`. Default.
    #[default]
    Mechanical,
}

/// `[speed_observer]` of Test 2: the speed the **sensorless** speed loops use (no effect with
/// `control.speed_source = "encoder"`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedObserverConfig {
    /// `mechanical` (default) or `mras`.
    pub kind: SpeedObserverKind,
    /// Observer bandwidth ω_o [rad/s] (triple pole). Default 10: well below the loop's crossover
    /// (≈ 180 rad/s with τ_ω = 2 ms on J_loop), so the MRAS angle's kHz noise and torque-correlated
    /// error stay out of the loop, and fast against the load changes it must follow (turn-in over
    /// 1.5 s; a load step is absorbed by T̂_L within ≈ 0.5 s). Measured σ(T*) in Test 2-HS: 0.063,
    /// 0.067, 0.073 N·m at ω_o = 5, 10, 20 rad/s; in Test 2 0.08 (10) and 0.17 N·m (20).
    pub bandwidth_rad_s: f64,
    /// Observer model inertia J [kg·m²], motor shaft; `None` (default) = `control.smc.inertia_kgm2`
    /// (J_loop, vehicle Decision 10).
    pub inertia_kgm2: Option<f64>,
    /// The speed loop's filter τ_ω [s] when it takes the observer's speed (replaces
    /// `control.smc.filter_tau_s` then). Default 2e-3 (the motor spec's §6.2 value).
    pub loop_filter_tau_s: f64,
}

impl Default for SpeedObserverConfig {
    fn default() -> Self {
        Self {
            kind: SpeedObserverKind::Mechanical,
            bandwidth_rad_s: 10.0,
            inertia_kgm2: None,
            loop_filter_tau_s: 2e-3,
        }
    }
}

impl SpeedObserverConfig {
    /// Validates the fields, naming the offending one (ω_o T_s ≤ 0.1 is checked when the observer
    /// is built).
    pub fn validate(&self) -> Result<()> {
        positive("speed_observer.bandwidth_rad_s", self.bandwidth_rad_s)?;
        if let Some(j) = self.inertia_kgm2 {
            positive("speed_observer.inertia_kgm2", j)?;
        }
        positive("speed_observer.loop_filter_tau_s", self.loop_filter_tau_s)?;
        Ok(())
    }
}

/// `[output]` of Test 2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Test2Output {
    /// Keep every N-th control step in `trace.csv`/`trace.mcap` (the digest covers every step).
    /// Default 50 (1 ms at 20 µs, vehicle §6.4).
    pub decimation: u64,
}

impl Default for Test2Output {
    fn default() -> Self {
        Self { decimation: 50 }
    }
}

/// Complete Test 2 configuration; every section is optional in TOML.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Test2Config {
    /// The four (identical) motors (Table 1, `table1_reproduce`).
    pub motor: MotorParams,
    /// Both DC links (400 V).
    pub inverter: InverterParams,
    /// DTC, SMC and integration settings. Test 2 defaults: speed source `mras` (sensorless); the
    /// SMC's inertia model is the inertia the speed loop actually drives, [`speed_loop_inertia_kgm2`]
    /// (35.06 kg·m²: the wheel's J_i = 1.304 plus its quarter of the vehicle mass through the tyre),
    /// and its friction f_v referred to the motor shaft; c, k, ε, φ keep the spec §6.2 values (the
    /// gains scale with J); the speed filter is τ_ω = [`TEST2_SPEED_FILTER_TAU_S`] = 30 ms (not 2 ms,
    /// see there; the default sensorless loop uses `speed_observer.loop_filter_tau_s`). Set
    /// `control.smc.inertia_kgm2` yourself if you change `[vehicle]`.
    pub control: ControlConfig,
    /// MRAS observers (one per machine).
    pub observer: ObserverConfig,
    /// The sensorless speed loops' speed: the MRAS's or a mechanical observer's.
    pub speed_observer: SpeedObserverConfig,
    /// Vehicle parameters (vehicle §0.3, gear ratio, motor inertia and friction).
    pub vehicle: Params,
    /// Scenario.
    pub scenario: Test2Scenario,
    /// Output decimation.
    pub output: Test2Output,
    /// Plant integration scheme (`fast` default: multirate vehicle step; `reference` = v1.1,
    /// the whole coupled state on h; [`crate::integrator`]).
    pub integrator: crate::integrator::IntegratorConfig,
}

impl Default for Test2Config {
    fn default() -> Self {
        let p = Params::paper();
        let g2 = p.gear_ratio * p.gear_ratio;
        let control = ControlConfig {
            controller: ControllerKind::Dtc,
            speed_source: SpeedSource::Mras,
            smc: SmcParams {
                inertia_kgm2: speed_loop_inertia_kgm2(&p),
                friction_nms: p.wheel_friction_nms() / g2,
                filter_tau_s: TEST2_SPEED_FILTER_TAU_S,
                ..SmcParams::default()
            },
            ..ControlConfig::default()
        };
        Self {
            motor: MotorParams::default(),
            inverter: InverterParams::default(),
            control,
            observer: ObserverConfig::default(),
            speed_observer: SpeedObserverConfig::default(),
            vehicle: p,
            scenario: Test2Scenario::default(),
            output: Test2Output::default(),
            integrator: crate::integrator::IntegratorConfig::test2_default(),
        }
    }
}

/// Test 2 default of the speed loop's filter time constant τ_ω [s] (`control.smc.filter_tau_s`,
/// motor-control §6.2; Test 1 keeps 2 ms) for the encoder's speed, and for the MRAS speed with
/// `speed_observer.kind = "mras"` (the default sensorless loop takes the mechanical observer's
/// speed through `speed_observer.loop_filter_tau_s` = 2 ms instead, see [`SpeedObserverKind`]).
///
/// With J_loop = 35.06 kg·m² ([`speed_loop_inertia_kgm2`], vehicle Decision 10) the loop's
/// proportional gain is J_loop(c + k + ε/φ) ≈ 6.1·10³ N·m per rad/s. Two reasons for 30 ms:
/// * **The raw MRAS speed** (vehicle §6.5 #4, #14): it carries the k_p ε path of its PI (§5.2),
///   ≈ 0.5 rad/s RMS at the sample rate; through a 2 ms filter that gain turns it into a T* that
///   bangs between ±T_max (σ(T*) ≈ 61 N·m at 2 m/s), which raises the DTC current ripple, hence the
///   MRAS noise, and biases the split (12.00/11.48 N·m against 11.39/11.38 with the encoder). At
///   30 ms σ(T*) ≈ 11 N·m and the split is within 0.3 N·m of the encoder's.
/// * **Road speed** (Decision 10, the delay margin of the 20 m/s wheel mode): at 20 m/s the tyre
///   couples the wheel (J_i = 1.304) to its quarter car (M R_w²/4 = 33.75 kg·m²) through the slip
///   damping b = C_κ R_w²/v ≈ 310 N·m·s/rad (C_κ = B C D, b/J_i ≈ 240 s⁻¹), so above that rate the
///   loop tuned for 35 kg·m² drives J_i alone. The loop L(jω) = (P + I/jω)·e^{−jωT_ω/2}/(1 + jωτ_ω)
///   · (J_c jω + b)/(jω(J_i J_c jω + b(J_i + J_c))) with P = J(c + k + ε/φ), I = J c(k + ε/φ)
///   (the SMC inside its boundary layer) crosses over at 1.48·10³ rad/s with 22° phase margin and a
///   delay margin PM/ω_c = 0.26 ms (13 control periods of 20 µs) at τ_ω = 2 ms; at τ_ω = 30 ms at
///   359 rad/s, 32°, **1.54 ms = 77 control periods** (15 speed-loop periods of 100 µs). At 2 m/s
///   (b/J_i ≈ 2.4·10³ s⁻¹, wheel and car move together) it is 91 rad/s, 41°, 7.8 ms; the slip zero
///   b/J_c ≈ 92 rad/s supplies that margin (closed on 1/(J_loop s) alone the loop would have none).
///   Measured: σ(T*) in the Test 2-HS straight ≤ 0.1 N·m with the encoder
///   (`straight.torque_ref_std_nm`).
pub const TEST2_SPEED_FILTER_TAU_S: f64 = 0.03;

/// Inertia seen by one motor's speed loop [kg·m²], referred to the motor shaft (motor-control §6.2
/// "gains scale with J", vehicle §2.1, §2.4): J_i + M R_w²/4, divided by G².
///
/// The tyre's slip mode (λ ≈ 2.8·10³ s⁻¹ at 2 m/s, vehicle §2.4) is far faster than the speed loop
/// (poles at c = 50 and k = 100 s⁻¹), so through the tyre each wheel carries its quarter of the body
/// mass: 1.304 + 1562·0.294²/4 = 35.06 kg·m². With J_i = 1.304 alone the loop that really drives
/// 35 kg·m² has K_i/J_eff = 186 s⁻² and ζ ≈ 0.2 (a slow, poorly damped speed loop).
pub fn speed_loop_inertia_kgm2(p: &Params) -> f64 {
    let rw = p.wheel_radius_m;
    (p.wheel_spin_inertia_kgm2() + 0.25 * p.mass_kg * rw * rw) / (p.gear_ratio * p.gear_ratio)
}

/// Reads a Test 2 config: the TOML `text` and the dotted `overrides` are layered **over the Test 2
/// defaults** field by field (a `[control]` table that names one field keeps the other Test 2
/// defaults, e.g. `speed_source = "mras"`), `[motor] preset = …` first. Unknown fields are errors.
pub fn load_config(text: &str, overrides: &[(String, toml::Value)]) -> Result<Test2Config> {
    crate::config::load_toml(text, overrides)
}

impl Test2Config {
    /// The preset of a variant (`test2.paper`, `test2.hs`).
    pub fn preset(variant: Variant) -> Self {
        let mut c = Self::default();
        c.scenario.variant = variant;
        c
    }

    /// Validates every section, naming the offending field.
    pub fn validate(&self) -> Result<()> {
        self.motor.validate()?;
        self.inverter.validate()?;
        if !self.inverter.is_ideal() {
            let i = &self.inverter;
            let field = [
                ("inverter.dead_time_s", i.dead_time_s),
                ("inverter.switch_v0_v", i.switch_v0_v),
                ("inverter.switch_r_on_ohm", i.switch_r_on_ohm),
                ("inverter.diode_vf_v", i.diode_vf_v),
            ]
            .into_iter()
            .find(|f| f.1 != 0.0)
            .map_or("inverter", |f| f.0);
            return Err(config_err(
                field,
                "inverter non-idealities are modelled in Test 1 only; must be 0 in Test 2",
            ));
        }
        self.control.validate()?;
        if self.control.field_weakening {
            return Err(config_err(
                "control.field_weakening",
                "field weakening is modelled in Test 1 only; must be false in Test 2",
            ));
        }
        self.integrator.validate(self.control.control_period_s)?;
        if self.control.controller != ControllerKind::Dtc {
            return Err(config_err("control.controller", "Test 2 supports only `dtc`"));
        }
        self.vehicle.validate()?;
        self.observer.validate()?;
        self.speed_observer.validate()?;
        let s = &self.scenario;
        positive("scenario.t_end_s", s.t_end_s)?;
        if s.t_end_s > 1000.0 {
            return Err(config_err("scenario.t_end_s", "must be <= 1000 s"));
        }
        if let Some(v) = s.peak_steer_rad {
            finite("scenario.peak_steer_rad", v)?;
            if v.abs() > 0.5 {
                return Err(config_err(
                    "scenario.peak_steer_rad",
                    format!("must be in [-0.5, 0.5] rad (got {v})"),
                ));
            }
        }
        if let Some(v) = s.speed_ref_mps {
            finite("scenario.speed_ref_mps", v)?;
            if !(0.0..=60.0).contains(&v) {
                return Err(config_err(
                    "scenario.speed_ref_mps",
                    format!("must be in [0, 60] m/s (got {v})"),
                ));
            }
        }
        if !(s.master_hysteresis_deg.is_finite() && s.master_hysteresis_deg >= 0.0) {
            return Err(config_err("scenario.master_hysteresis_deg", "must be finite and >= 0 [deg]"));
        }
        if !(s.master_filter_tau_s.is_finite() && (0.0..=10.0).contains(&s.master_filter_tau_s)) {
            return Err(config_err("scenario.master_filter_tau_s", "must be in [0, 10] s"));
        }
        if !(s.master_dwell_s.is_finite() && s.master_dwell_s >= 0.0) {
            return Err(config_err("scenario.master_dwell_s", "must be finite and >= 0 [s]"));
        }
        if !(s.master_speed_hysteresis_rad_s.is_finite() && s.master_speed_hysteresis_rad_s >= 0.0) {
            return Err(config_err(
                "scenario.master_speed_hysteresis_rad_s",
                "must be finite and >= 0 [rad/s]",
            ));
        }
        if !(s.master_torque_hysteresis_nm.is_finite() && s.master_torque_hysteresis_nm >= 0.0) {
            return Err(config_err("scenario.master_torque_hysteresis_nm", "must be finite and >= 0 [N*m]"));
        }
        for (name, w) in [
            ("scenario.straight_window_s", s.straight_window_s),
            ("scenario.turn_windows_s", s.turn_windows_s[0]),
            ("scenario.turn_windows_s", s.turn_windows_s[1]),
        ] {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] >= 0.0 && w[1] > w[0]) {
                return Err(config_err(name, format!("must satisfy 0 <= t0 < t1 (got {w:?})")));
            }
        }
        let ts = self.control.control_period_s;
        let step_ns = (ts * 1e9).round();
        if (step_ns * 1e-9 - ts).abs() > 1e-15 * ts.max(1.0) || step_ns < 1.0 {
            return Err(config_err("control.control_period_s", "must be a whole number of nanoseconds"));
        }
        if self.output.decimation == 0 {
            return Err(config_err("output.decimation", "must be >= 1"));
        }
        Ok(())
    }
}
