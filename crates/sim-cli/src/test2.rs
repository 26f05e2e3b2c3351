//! Test 2: the vehicle with four in-wheel IPMSMs on two shared inverters, electric differential
//! (spec vehicle §6.2 `test2.paper`, §6.3 `test2.hs`, §7; motor-control §2.3, §3, §5, §6).
//!
//! Topology (spec vehicle §0.2): inverter A feeds M1 (front right, wheel 0) and M2 (rear right,
//! wheel 1), inverter B feeds M3 (front left, wheel 2) and M4 (rear left, wheel 3). Each inverter is
//! a master–slave DTC drive ([`dtc::pair`]); the ED (vehicle §5.2) gives one speed reference per
//! side.
//!
//! Coupling (vehicle §2.1, §7, Decisions 6–8): the coupled state is the four machines' electrical
//! states (ψ_d, ψ_q, θ_m) plus the vehicle [`State`] (whose wheel speed Ω_i is the **only**
//! mechanical speed), plus per machine the electrical input energy ∫(3/2)v·i dt and the copper loss
//! ∫(3/2)R_s|i|² dt. One control step T_s = 20 µs holds the switch states, the steering angle and the
//! references; N_sub = 4 classical RK4 sub-steps advance the whole coupled state, and every force
//! and torque is evaluated inside every RK4 stage from that stage's state: motor speed G·Ω_i,
//! θ_e = p θ_m with one sin/cos per machine per stage, T_em,i from the stage's flux, wheel torque
//! G·T_em,i into [`vehicle::rhs`], dθ_m/dt = G·Ω_i.
//!
//! Energy balance (vehicle §6.5 #10 extended to the electrical side): DC-link energy
//! E_dc = Σ∫(3/2)v·i_i dt (= ∫V_dc i_dc dt, motor spec §2.1) = E_cu + ΔW_mag + E_drive with
//! W_mag = (3/2)(½L_d i_d² + ½L_q i_q²) per machine, and E_drive = ΔE_kin + E_diss (vehicle).

use crate::config::{ControlConfig, ControllerKind, ObserverConfig, SpeedSource, finite, positive};
use crate::error::{EngineError, Result, config_err};
use crate::metrics::Stats;
use crate::trace::{Signal, Trace, sig};
use dtc::pair::{self, MasterRule, PairDrive, PairInputs, PairOutput, PairSettings, PairSpeedSource};
use dtc::{DriveSettings, SmcParams};
use pmsm::math::{Real, wrap_2pi};
use pmsm::{AlphaBeta, Dq, InverterParams, Machine, MechParams, MotorParams, OdeState};
use serde::{Deserialize, Serialize};
pub use vehicle;
use vehicle::scenario::NS_PER_S;
use vehicle::{Diagnostics, EdMode, Params, RhsContext, Scenario, State};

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
    /// gains scale with J). Set `control.smc.inertia_kgm2` yourself if you change `[vehicle]`.
    pub control: ControlConfig,
    /// MRAS observers (one per machine).
    pub observer: ObserverConfig,
    /// Vehicle parameters (vehicle §0.3, gear ratio, motor inertia and friction).
    pub vehicle: Params,
    /// Scenario.
    pub scenario: Test2Scenario,
    /// Output decimation.
    pub output: Test2Output,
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
                ..SmcParams::default()
            },
            ..ControlConfig::default()
        };
        Self {
            motor: MotorParams::default(),
            inverter: InverterParams::default(),
            control,
            observer: ObserverConfig::default(),
            vehicle: p,
            scenario: Test2Scenario::default(),
            output: Test2Output::default(),
        }
    }
}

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
        self.control.validate()?;
        if self.control.controller != ControllerKind::Dtc {
            return Err(config_err("control.controller", "Test 2 supports only `dtc`"));
        }
        self.vehicle
            .validate()
            .map_err(|e| config_err(e.field, format!("{} [{}] (got {})", e.expected, e.unit, e.value)))?;
        let o = &self.observer;
        if !(o.kp.is_finite() && o.kp >= 0.0) {
            return Err(config_err("observer.kp", "must be finite and >= 0"));
        }
        if !(o.ki.is_finite() && o.ki >= 0.0) {
            return Err(config_err("observer.ki", "must be finite and >= 0"));
        }
        positive("observer.speed_mech_max", o.speed_mech_max)?;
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

/// Signals of the Test 2 trace, sampled at control instants (before the step's integration; the
/// forces are those of the first RK4 stage, i.e. at the sampled state with the step's inputs).
/// `speed{i}`, `speed_ref{i}`, `speed_est{i}` are motor-shaft speeds G·Ω_i (= Ω_i at G = 1).
pub const SIGNALS: &[Signal] = &[
    sig("t_s", "s", "/vehicle"),
    sig("steer_rad", "rad", "/vehicle"),
    sig("x_m", "m", "/vehicle"),
    sig("y_m", "m", "/vehicle"),
    sig("psi_rad", "rad", "/vehicle"),
    sig("vx_mps", "m/s", "/vehicle"),
    sig("vy_mps", "m/s", "/vehicle"),
    sig("yaw_rate_radps", "rad/s", "/vehicle"),
    sig("ax_mps2", "m/s^2", "/vehicle"),
    sig("ay_mps2", "m/s^2", "/vehicle"),
    sig("fx1_n", "N", "/motor/1"),
    sig("fy1_n", "N", "/motor/1"),
    sig("fz1_n", "N", "/motor/1"),
    sig("slip1", "1", "/motor/1"),
    sig("friction_use1", "1", "/motor/1"),
    sig("speed1_rad_s", "rad/s", "/motor/1"),
    sig("speed_ref1_rad_s", "rad/s", "/motor/1"),
    sig("torque1_nm", "N*m", "/motor/1"),
    sig("load_torque1_nm", "N*m", "/motor/1"),
    sig("i_a1_a", "A", "/motor/1"),
    sig("i_b1_a", "A", "/motor/1"),
    sig("i_c1_a", "A", "/motor/1"),
    sig("flux1_wb", "Wb", "/motor/1"),
    sig("load_angle1_rad", "rad", "/motor/1"),
    sig("speed_est1_rad_s", "rad/s", "/motor/1"),
    sig("fx2_n", "N", "/motor/2"),
    sig("fy2_n", "N", "/motor/2"),
    sig("fz2_n", "N", "/motor/2"),
    sig("slip2", "1", "/motor/2"),
    sig("friction_use2", "1", "/motor/2"),
    sig("speed2_rad_s", "rad/s", "/motor/2"),
    sig("speed_ref2_rad_s", "rad/s", "/motor/2"),
    sig("torque2_nm", "N*m", "/motor/2"),
    sig("load_torque2_nm", "N*m", "/motor/2"),
    sig("i_a2_a", "A", "/motor/2"),
    sig("i_b2_a", "A", "/motor/2"),
    sig("i_c2_a", "A", "/motor/2"),
    sig("flux2_wb", "Wb", "/motor/2"),
    sig("load_angle2_rad", "rad", "/motor/2"),
    sig("speed_est2_rad_s", "rad/s", "/motor/2"),
    sig("fx3_n", "N", "/motor/3"),
    sig("fy3_n", "N", "/motor/3"),
    sig("fz3_n", "N", "/motor/3"),
    sig("slip3", "1", "/motor/3"),
    sig("friction_use3", "1", "/motor/3"),
    sig("speed3_rad_s", "rad/s", "/motor/3"),
    sig("speed_ref3_rad_s", "rad/s", "/motor/3"),
    sig("torque3_nm", "N*m", "/motor/3"),
    sig("load_torque3_nm", "N*m", "/motor/3"),
    sig("i_a3_a", "A", "/motor/3"),
    sig("i_b3_a", "A", "/motor/3"),
    sig("i_c3_a", "A", "/motor/3"),
    sig("flux3_wb", "Wb", "/motor/3"),
    sig("load_angle3_rad", "rad", "/motor/3"),
    sig("speed_est3_rad_s", "rad/s", "/motor/3"),
    sig("fx4_n", "N", "/motor/4"),
    sig("fy4_n", "N", "/motor/4"),
    sig("fz4_n", "N", "/motor/4"),
    sig("slip4", "1", "/motor/4"),
    sig("friction_use4", "1", "/motor/4"),
    sig("speed4_rad_s", "rad/s", "/motor/4"),
    sig("speed_ref4_rad_s", "rad/s", "/motor/4"),
    sig("torque4_nm", "N*m", "/motor/4"),
    sig("load_torque4_nm", "N*m", "/motor/4"),
    sig("i_a4_a", "A", "/motor/4"),
    sig("i_b4_a", "A", "/motor/4"),
    sig("i_c4_a", "A", "/motor/4"),
    sig("flux4_wb", "Wb", "/motor/4"),
    sig("load_angle4_rad", "rad", "/motor/4"),
    sig("speed_est4_rad_s", "rad/s", "/motor/4"),
    sig("master_a", "1", "/inverter/a"),
    sig("torque_ref_a_nm", "N*m", "/inverter/a"),
    sig("flux_ref_a_wb", "Wb", "/inverter/a"),
    sig("s_a_a", "1", "/inverter/a"),
    sig("s_a_b", "1", "/inverter/a"),
    sig("s_a_c", "1", "/inverter/a"),
    sig("i_dc_a_a", "A", "/inverter/a"),
    sig("master_b", "1", "/inverter/b"),
    sig("torque_ref_b_nm", "N*m", "/inverter/b"),
    sig("flux_ref_b_wb", "Wb", "/inverter/b"),
    sig("s_b_a", "1", "/inverter/b"),
    sig("s_b_b", "1", "/inverter/b"),
    sig("s_b_c", "1", "/inverter/b"),
    sig("i_dc_b_a", "A", "/inverter/b"),
];

/// Number of trace columns.
const N_COLS: usize = 84;

/// Electrical state of one machine in the coupled ODE (motor-control §1.1, §1.4): the rotor-frame
/// stator flux, the rotor angle and two energy accumulators. The mechanical speed is **not** here:
/// it is G·Ω_i of the vehicle state (vehicle §2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorElectrical {
    /// Stator flux ψ_dq [Wb].
    pub psi: Dq<f64>,
    /// Mechanical rotor angle θ_m [rad] (unwrapped).
    pub theta_mech: f64,
    /// ∫(3/2)(v_d i_d + v_q i_q) dt: electrical energy from the DC link [J].
    pub elec_energy_j: f64,
    /// ∫(3/2)R_s(i_d² + i_q²) dt: copper loss [J].
    pub copper_energy_j: f64,
}

impl MotorElectrical {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            psi: Dq::new(self.psi.d + k * d.psi.d, self.psi.q + k * d.psi.q),
            theta_mech: self.theta_mech + k * d.theta_mech,
            elec_energy_j: self.elec_energy_j + k * d.elec_energy_j,
            copper_energy_j: self.copper_energy_j + k * d.copper_energy_j,
        }
    }
}

/// The whole coupled state of vehicle §7: four machines plus the vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoupledState {
    /// Machines in wheel order (M1..M4 = code 0..3).
    pub motors: [MotorElectrical; 4],
    /// Vehicle body, wheels and energy accumulators.
    pub vehicle: State,
}

impl OdeState for CoupledState {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            motors: core::array::from_fn(|i| self.motors[i].axpy(k, &d.motors[i])),
            vehicle: self.vehicle.axpy(k, &d.vehicle),
        }
    }
}

/// Magnetic energy stored in one machine, W = (3/2)(½L_d i_d² + ½L_q i_q²) [J] (motor-control §1.1,
/// amplitude-invariant frame: power (3/2)v·i).
#[inline]
pub fn magnetic_energy_j(m: &Machine, psi: Dq<f64>) -> f64 {
    let i = m.current_dq(psi);
    0.75 * (m.motor.ld_h * i.d * i.d + m.motor.lq_h * i.q * i.q)
}

/// The coupled right-hand side (vehicle §7, motor-control §1.1, §2.3): both inverters' voltages
/// `v_side` (A, B) held, wheel angles `delta_wheel` held. Returns the derivative, the vehicle
/// diagnostics of this stage and the air-gap torques T_em,i [N·m].
#[inline]
pub fn coupled_rhs(
    m: &Machine,
    p: &Params,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
    delta_wheel: &[f64; 4],
) -> (CoupledState, Diagnostics, [f64; 4]) {
    coupled_rhs_with(m, &RhsContext::new(p, delta_wheel), x, v_side)
}

/// [`coupled_rhs`] with the vehicle constants and held wheel angles of `ctx` (one
/// [`RhsContext`] per control period, vehicle §7). Bit-identical to [`coupled_rhs`].
#[inline]
pub fn coupled_rhs_with(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
) -> (CoupledState, Diagnostics, [f64; 4]) {
    let (dm, te, wheel_torque) = motors_rhs(m, ctx.params(), x, v_side);
    let (dv, diag) = vehicle::rhs_with(ctx, &x.vehicle, &wheel_torque);
    (CoupledState { motors: dm, vehicle: dv }, diag, te)
}

/// The derivative of [`coupled_rhs_with`] alone (RK4 stages whose diagnostics are not logged).
#[inline]
fn coupled_derivative(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
) -> CoupledState {
    let (dm, _, wheel_torque) = motors_rhs(m, ctx.params(), x, v_side);
    CoupledState { motors: dm, vehicle: vehicle::derivative_with(ctx, &x.vehicle, &wheel_torque) }
}

/// Machine part of the coupled right-hand side: the four electrical derivatives, the air-gap
/// torques T_em,i and the wheel drive torques G·T_em,i [N·m].
#[inline(always)]
fn motors_rhs(
    m: &Machine,
    p: &Params,
    x: &CoupledState,
    v_side: &[AlphaBeta<f64>; 2],
) -> ([MotorElectrical; 4], [f64; 4], [f64; 4]) {
    let pp = m.motor.p();
    let rs = m.motor.rs_ohm;
    let mut dm = [MotorElectrical::default(); 4];
    let mut te = [0.0; 4];
    // The four sin/cos first, in a row (independent of each other and of what follows).
    let sc: [(f64, f64); 4] = core::array::from_fn(|i| Real::sin_cos(pp * x.motors[i].theta_mech));
    for i in 0..4 {
        let xm = &x.motors[i];
        let speed_mech = p.motor_speed_mech(x.vehicle.wheel_speed[i]);
        let (s, c) = sc[i];
        let v = v_side[i / 2].to_dq(s, c);
        let cur = m.current_dq(xm.psi);
        te[i] = m.torque(xm.psi);
        dm[i] = MotorElectrical {
            psi: m.flux_derivative(xm.psi, v, pp * speed_mech),
            theta_mech: speed_mech,
            elec_energy_j: 1.5 * (v.d * cur.d + v.q * cur.q),
            copper_energy_j: 1.5 * rs * (cur.d * cur.d + cur.q * cur.q),
        };
    }
    let wheel_torque = [
        p.wheel_torque_from_motor(te[0]),
        p.wheel_torque_from_motor(te[1]),
        p.wheel_torque_from_motor(te[2]),
        p.wheel_torque_from_motor(te[3]),
    ];
    (dm, te, wheel_torque)
}

/// One classical RK4 step of the coupled state (motor-control §1.4, vehicle §7) from the first
/// stage's derivative `k1` (evaluated by the caller, with or without diagnostics).
#[inline]
fn rk4_coupled(
    m: &Machine,
    ctx: &RhsContext,
    x: &CoupledState,
    k1: &CoupledState,
    h: f64,
    v_side: &[AlphaBeta<f64>; 2],
) -> CoupledState {
    let k2 = coupled_derivative(m, ctx, &x.axpy(0.5 * h, k1), v_side);
    let k3 = coupled_derivative(m, ctx, &x.axpy(0.5 * h, &k2), v_side);
    let k4 = coupled_derivative(m, ctx, &x.axpy(h, &k3), v_side);
    let (h6, h3) = (h / 6.0, h / 3.0);
    x.axpy(h6, k1).axpy(h3, &k2).axpy(h3, &k3).axpy(h6, &k4)
}

/// Metrics of the straight-running window (vehicle §6.5 #4).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StraightMetrics {
    /// Window start [s].
    pub t0_s: f64,
    /// Window end [s].
    pub t1_s: f64,
    /// mean v_x [m/s].
    pub speed_mean_mps: f64,
    /// mean(v* − v_x) [m/s].
    pub speed_error_mean_mps: f64,
    /// mean T_em per motor M1..M4 [N·m] (spec: fronts ≈ 12.8, rears ≈ 9.9 at 2 m/s).
    pub torque_mean_nm: [f64; 4],
    /// max |v_y| [m/s] (mirror symmetry: < 1e-12).
    pub vy_abs_max_mps: f64,
    /// max |r| [rad/s] (mirror symmetry: < 1e-12).
    pub yaw_rate_abs_max_radps: f64,
}

/// Metrics of one steering hold (vehicle §6.5 #5–#8, #13).
#[derive(Clone, Debug, Serialize)]
pub struct TurnMetrics {
    /// `"right"` (δ < 0) or `"left"`.
    pub direction: &'static str,
    /// Window start [s].
    pub t0_s: f64,
    /// Window end [s].
    pub t1_s: f64,
    /// mean bicycle steering angle δ [rad].
    pub steer_mean_rad: f64,
    /// mean v_x [m/s].
    pub speed_mean_mps: f64,
    /// mean r [rad/s].
    pub yaw_rate_mean_radps: f64,
    /// Linear bicycle steady state v δ/(L + K_us v²) at the mean v_x and δ [rad/s] (vehicle §6.5 #6).
    pub yaw_rate_linear_radps: f64,
    /// mean a_y [m/s²].
    pub lateral_accel_mean_mps2: f64,
    /// mean v_x·r [m/s²] (a_y = v_x r to 1 % in the hold).
    pub vx_times_yaw_rate_mean_mps2: f64,
    /// mean v_y [m/s].
    pub vy_mean_mps: f64,
    /// mean(outer wheel speeds)/mean(inner wheel speeds) [-] (1.0301 at 0.05 rad).
    pub outer_inner_speed_ratio: f64,
    /// The ED's commanded Ω*_outer/Ω*_inner [-].
    pub outer_inner_speed_ratio_command: f64,
    /// mean per-wheel normal-load gain of the outer wheels, ((F_z,out,f − F_z,in,f) + (F_z,out,r −
    /// F_z,in,r))/4 [N] (M h a_y/(2 t_w): ≈ 20.5 N in Test 2, 455 N in Test 2-HS).
    pub outer_load_gain_n: f64,
    /// mean T_em per motor M1..M4 [N·m].
    pub torque_mean_nm: [f64; 4],
    /// mean F_x per wheel [N] (scrub, §6.5 #13).
    pub fx_mean_n: [f64; 4],
    /// Front axle ΣF_y and rear axle ΣF_y, means [N] (§6.5 #8).
    pub axle_fy_mean_n: [f64; 2],
    /// Fraction of the window with the front motor as master, per inverter (A, B) [-].
    pub front_master_fraction: [f64; 2],
    /// max |T_em| of any motor in the window [N·m].
    pub torque_abs_max_nm: f64,
}

/// Per-inverter metrics (motor-control §2.3).
#[derive(Clone, Debug, Serialize)]
pub struct InverterMetrics {
    /// `"right"` (A: M1, M2) or `"left"` (B: M3, M4).
    pub side: &'static str,
    /// Master changes over the run.
    pub master_switches: u32,
    /// Master at the end (motor index 1..4).
    pub master_final: usize,
    /// max |Ω_front − Ω_rear| over the run, motor shaft [rad/s].
    pub slave_speed_diff_max_rad_s: f64,
    /// max |Ω_front − Ω_rear| after t = 1 s [rad/s].
    pub slave_speed_diff_max_after_1s_rad_s: f64,
    /// Standard deviation of Ω_front − Ω_rear in each whole second [0,1), [1,2), … [rad/s]: the
    /// slave's swing oscillation; growth from one second to the next would show an unstable mode.
    pub slave_speed_diff_std_per_second_rad_s: Vec<f64>,
    /// DC-link energy ∫V_dc i_dc dt [J].
    pub dc_energy_j: f64,
}

/// Launch and static checks (vehicle §6.5 #1–#3).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LaunchMetrics {
    /// F_z per wheel at t = 0 [N] (4311.7 front, 3349.9 rear).
    pub static_fz_n: [f64; 4],
    /// mean a_x over [0.5, 2.0) s [m/s²] (paper: 0.404 ± 0.01).
    pub ax_mean_mps2: f64,
    /// mean F_z per wheel over [0.5, 2.0) s [N] (paper: fronts 4249, rears 3412 ± 5).
    pub fz_mean_n: [f64; 4],
    /// mean T_em per motor over [0.5, 2.0) s [N·m] (master 65.55, slave ≈ 53).
    pub torque_mean_nm: [f64; 4],
    /// v_x at t = 2 s [m/s] (paper ≈ 0.81).
    pub vx_at_2s_mps: f64,
    /// First time v_x ≥ 0.99 v* [s] (paper 4.9 ± 0.3); 0 if never or at t = 0.
    pub t_99pct_s: f64,
    /// Fraction of [0.5, 2.0) s with the front motor master, per inverter [-].
    pub front_master_fraction: [f64; 2],
}

/// Energy bookkeeping (vehicle §6.5 #10 with the electrical side) [J].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct EnergyMetrics {
    /// DC-link energy of both inverters [J].
    pub dc_j: f64,
    /// Copper losses [J].
    pub copper_j: f64,
    /// Change of the machines' magnetic energy [J].
    pub magnetic_delta_j: f64,
    /// Air-gap mechanical energy into the wheels ∫ΣG T_em Ω dt [J].
    pub drive_j: f64,
    /// Change of kinetic energy (body, yaw, wheel spin) [J].
    pub kinetic_delta_j: f64,
    /// Tyre slip + drag + rolling + friction + grade [J].
    pub dissipated_j: f64,
    /// dc − copper − Δmagnetic − Δkinetic − dissipated [J].
    pub residual_j: f64,
}

/// Test 2 metrics (`metrics.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Test2Metrics {
    /// `"test2"`.
    pub scenario: &'static str,
    /// `"paper"` or `"hs"`.
    pub variant: &'static str,
    /// Speed source of the loops.
    pub speed_source: SpeedSource,
    /// Master-selection rule.
    pub master_selection: MasterRule,
    /// T_s [s].
    pub control_period_s: f64,
    /// Duration [s].
    pub t_end_s: f64,
    /// Control steps run.
    pub steps: u64,
    /// sha256 of the full-resolution trace.
    pub trace_sha256: String,
    /// Straight window.
    pub straight: StraightMetrics,
    /// Right turn, then left turn.
    pub turns: [TurnMetrics; 2],
    /// Launch and static checks.
    pub launch: LaunchMetrics,
    /// max ρ_i over every control step [-] (must stay < 1).
    pub friction_utilisation_max: f64,
    /// max |κ_i| after t = 1 s [-] (reference 0.0025).
    pub slip_abs_max_after_1s: f64,
    /// max |ΣF_z − M g cos θ|/(M g cos θ) over every control step [-].
    pub sum_fz_rel_error_max: f64,
    /// |residual| / DC energy [-].
    pub energy_balance_residual_rel: f64,
    /// Energy terms.
    pub energy: EnergyMetrics,
    /// Inverter A (right), inverter B (left).
    pub inverters: [InverterMetrics; 2],
}

/// Accumulators of a turn window.
#[derive(Clone, Copy, Debug, Default)]
struct TurnAcc {
    t0: f64,
    t1: f64,
    delta: Stats,
    vx: Stats,
    r: Stats,
    ay: Stats,
    vxr: Stats,
    vy: Stats,
    speed: [Stats; 4],
    fz: [Stats; 4],
    torque: [Stats; 4],
    fx: [Stats; 4],
    fy_axle: [Stats; 2],
    ref_ratio: Stats,
    front_master: [u64; 2],
    torque_abs_max: f64,
}

impl TurnAcc {
    fn new(w: [f64; 2]) -> Self {
        Self { t0: w[0], t1: w[1], ..Self::default() }
    }
    fn contains(&self, t: f64) -> bool {
        t >= self.t0 && t < self.t1
    }
    fn summary(&self, p: &Params) -> TurnMetrics {
        let delta = self.delta.mean();
        let right = delta < 0.0;
        let (outer, inner) = if right { ([2, 3], [0, 1]) } else { ([0, 1], [2, 3]) };
        let mean2 = |a: &[Stats; 4], ix: [usize; 2]| 0.5 * (a[ix[0]].mean() + a[ix[1]].mean());
        let v = self.vx.mean();
        let n = self.delta.count().max(1) as f64;
        TurnMetrics {
            direction: if right { "right" } else { "left" },
            t0_s: self.t0,
            t1_s: self.t1,
            steer_mean_rad: delta,
            speed_mean_mps: v,
            yaw_rate_mean_radps: self.r.mean(),
            yaw_rate_linear_radps: v * delta / (p.wheelbase_m() + p.understeer_gradient() * v * v),
            lateral_accel_mean_mps2: self.ay.mean(),
            vx_times_yaw_rate_mean_mps2: self.vxr.mean(),
            vy_mean_mps: self.vy.mean(),
            outer_inner_speed_ratio: mean2(&self.speed, outer) / mean2(&self.speed, inner),
            outer_inner_speed_ratio_command: self.ref_ratio.mean(),
            outer_load_gain_n: 0.5 * (mean2(&self.fz, outer) - mean2(&self.fz, inner)),
            torque_mean_nm: core::array::from_fn(|i| self.torque[i].mean()),
            fx_mean_n: core::array::from_fn(|i| self.fx[i].mean()),
            axle_fy_mean_n: [self.fy_axle[0].mean(), self.fy_axle[1].mean()],
            front_master_fraction: [self.front_master[0] as f64 / n, self.front_master[1] as f64 / n],
            torque_abs_max_nm: self.torque_abs_max,
        }
    }
}

/// A Test 2 simulation that can be stepped or run to the end.
pub struct Test2Sim {
    cfg: Test2Config,
    p: Params,
    sc: Scenario,
    machine: Machine,
    ctx: RhsContext,
    x: CoupledState,
    start: CoupledState,
    drives: [PairDrive<f64>; 2],
    k: u64,
    n_end: u64,
    ts: f64,
    h: f64,
    step_ns: u64,
    n_sub: u32,
    trace: Trace,
    /// Steering override δ [rad] (Python experiments); `None` = the scenario timeline.
    steer_override: Option<f64>,
    /// Vehicle speed-reference override v* [m/s]; `None` = the scenario timeline.
    speed_override: Option<f64>,
    i_limit: f64,
    // metrics
    straight_vx: Stats,
    straight_err: Stats,
    straight_torque: [Stats; 4],
    straight_vy_max: f64,
    straight_r_max: f64,
    straight_w: [f64; 2],
    turns: [TurnAcc; 2],
    static_fz: [f64; 4],
    launch_ax: Stats,
    launch_fz: [Stats; 4],
    launch_torque: [Stats; 4],
    launch_front_master: [u64; 2],
    vx_at_2s: f64,
    t_99: Option<f64>,
    rho_max: f64,
    slip_max_after_1s: f64,
    sum_fz_err_max: f64,
    diff_max: [f64; 2],
    diff_max_after_1s: [f64; 2],
    diff_per_second: [Vec<Stats>; 2],
}

/// Index of the front motor of inverter `side` (0 = A, 1 = B) in wheel order.
#[inline]
const fn front_of(side: usize) -> usize {
    2 * side
}

impl Test2Sim {
    /// Validates the config and builds the simulation at t = 0.
    pub fn new(cfg: Test2Config) -> Result<Self> {
        cfg.validate()?;
        let p = cfg.vehicle;
        let sc = cfg.scenario.vehicle_scenario();
        let g = p.gear_ratio;
        let machine = Machine::new(
            cfg.motor,
            MechParams {
                inertia_kgm2: p.wheel_spin_inertia_kgm2() / (g * g),
                friction_nms: p.motor_friction_nms,
            },
        )?;
        let c = &cfg.control;
        let ts = c.control_period_s;
        let step_ns = (ts * 1e9).round() as u64;
        let ms = c.model_scale;
        let model = cfg.motor.scaled(ms.rs, ms.ld, ms.lq, ms.flux_pm);
        let v0 = sc.initial_state(&p);
        let x = CoupledState {
            motors: [MotorElectrical {
                psi: Dq::new(cfg.motor.flux_pm_wb, 0.0),
                ..MotorElectrical::default()
            }; 4],
            vehicle: v0,
        };
        let mut mras = cfg.observer.params(&model, ts, 0.0);
        let s = &cfg.scenario;
        let drive = DriveSettings {
            flux_cap_v_dc: c.flux_cap.then_some(cfg.inverter.v_dc_v),
            ..DriveSettings::from_motor(&model, ts, c.speed_divider, c.flux_estimator, c.smc)
        };
        let mut drives = Vec::with_capacity(2);
        for side in 0..2 {
            let w0 = p.motor_speed_mech(v0.wheel_speed[front_of(side)]);
            mras.speed_elec0 = model.p() * w0;
            let set = PairSettings {
                drive,
                flux_band_wb: c.flux_band_wb,
                torque_band_nm: c.torque_band_nm,
                zero_vector: c.zero_vector,
                mras,
                speed_source: match c.speed_source {
                    SpeedSource::Mras => PairSpeedSource::Mras,
                    SpeedSource::Encoder => PairSpeedSource::Encoder,
                },
                rule: s.master_selection,
                angle_hysteresis_rad: s.master_hysteresis_deg.to_radians(),
                speed_hysteresis_rad_s: s.master_speed_hysteresis_rad_s,
                torque_hysteresis_nm: s.master_torque_hysteresis_nm,
                dwell_steps: (s.master_dwell_s / ts).round() as u64,
                initial_master: match s.initial_master {
                    InitialMaster::Front => 0,
                    InitialMaster::Rear => 1,
                },
                v_dc_v: cfg.inverter.v_dc_v,
                delay_one_sample: c.delay_one_sample,
            };
            let mut d = PairDrive::new(set)?;
            if sc.initial_speed_mps != 0.0 && s.preset_speed_loop {
                let t = vehicle::resistance::steady_wheel_torques(&p, sc.initial_speed_mps);
                let wheel = 2 * side + set.initial_master;
                d.preset_speed_loop(w0, t[wheel] / g);
            }
            drives.push(d);
        }
        let drives: [PairDrive<f64>; 2] =
            drives.try_into().map_err(|_| config_err("control", "two drives"))?;
        let n_end = sc.steps(step_ns);
        let n_sec = (cfg.scenario.t_end_s.ceil() as usize).max(1);
        Ok(Self {
            p,
            sc,
            machine,
            ctx: RhsContext::new(&p, &[0.0; 4]),
            x,
            start: x,
            drives,
            k: 0,
            n_end,
            ts,
            h: ts / c.n_sub as f64,
            step_ns,
            n_sub: c.n_sub,
            trace: Trace::new(SIGNALS.to_vec(), cfg.output.decimation),
            steer_override: None,
            speed_override: None,
            i_limit: 20.0 * cfg.motor.i_max_a,
            straight_vx: Stats::default(),
            straight_err: Stats::default(),
            straight_torque: [Stats::default(); 4],
            straight_vy_max: 0.0,
            straight_r_max: 0.0,
            straight_w: s.straight_window_s,
            turns: [TurnAcc::new(s.turn_windows_s[0]), TurnAcc::new(s.turn_windows_s[1])],
            static_fz: [0.0; 4],
            launch_ax: Stats::default(),
            launch_fz: [Stats::default(); 4],
            launch_torque: [Stats::default(); 4],
            launch_front_master: [0; 2],
            vx_at_2s: 0.0,
            t_99: None,
            rho_max: 0.0,
            slip_max_after_1s: 0.0,
            sum_fz_err_max: 0.0,
            diff_max: [0.0; 2],
            diff_max_after_1s: [0.0; 2],
            diff_per_second: [vec![Stats::default(); n_sec], vec![Stats::default(); n_sec]],
            cfg,
        })
    }

    /// The config in force.
    pub fn config(&self) -> &Test2Config {
        &self.cfg
    }
    /// Control steps taken.
    pub fn step_index(&self) -> u64 {
        self.k
    }
    /// Steps of the full scenario.
    pub fn steps_total(&self) -> u64 {
        self.n_end
    }
    /// Simulated time [s].
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.ts
    }
    /// The coupled state.
    pub fn state(&self) -> &CoupledState {
        &self.x
    }
    /// The master–slave drive of inverter `side` (0 = A, right: M1, M2; 1 = B, left: M3, M4).
    pub fn drive(&self, side: usize) -> Option<&PairDrive<f64>> {
        self.drives.get(side)
    }

    /// Overrides the steering angle δ [rad] from the next step on (`None`: back to the timeline).
    pub fn set_steering(&mut self, delta_rad: Option<f64>) {
        self.steer_override = delta_rad;
    }

    /// Overrides the vehicle speed reference v* [m/s] from the next step on (`None`: back to the
    /// timeline).
    pub fn set_speed_ref(&mut self, v_mps: Option<f64>) {
        self.speed_override = v_mps;
    }
    /// The trace so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }
    /// The two drives (A, B).
    pub fn drives(&self) -> &[PairDrive<f64>; 2] {
        &self.drives
    }

    /// Advances one control period (vehicle §7: sample → controllers → hold → N_sub RK4 sub-steps).
    pub fn step(&mut self) -> Result<()> {
        let k = self.k;
        let t = k as f64 * self.ts;
        let (p, m) = (&self.p, &self.machine);
        let g = p.gear_ratio;
        let pp = m.motor.p();
        // 1. Timeline and ED from the integer tick (vehicle §5.2, §6.2).
        let delta = self.steer_override.unwrap_or_else(|| self.sc.steering(k, self.step_ns));
        let v_ref = self.speed_override.unwrap_or_else(|| self.sc.speed_ref(k, self.step_ns));
        let refs = vehicle::side_refs(p, v_ref, delta, self.sc.ed_mode);
        let motor_ref = [g * refs.right, g * refs.left];
        // 2. Sample the machines at t_k.
        let mut i_ab = [AlphaBeta::ZERO; 4];
        let mut theta_e = [0.0; 4];
        let mut speed = [0.0; 4];
        for i in 0..4 {
            let xm = &self.x.motors[i];
            theta_e[i] = wrap_2pi(pp * xm.theta_mech);
            let (s, c) = Real::sin_cos(theta_e[i]);
            i_ab[i] = m.current_dq(xm.psi).to_alpha_beta(s, c);
            speed[i] = p.motor_speed_mech(self.x.vehicle.wheel_speed[i]);
        }
        // 3. Both master–slave drives (motor-control §2.3, §3.7).
        let mut outs = [PairOutput::default(); 2];
        for side in 0..2 {
            let (a, b) = (2 * side, 2 * side + 1);
            let inp = PairInputs {
                i_ab: [i_ab[a], i_ab[b]],
                theta_elec: [theta_e[a], theta_e[b]],
                speed_mech: [speed[a], speed[b]],
                speed_ref: motor_ref[side],
                accel_ref: 0.0,
            };
            outs[side] = self.drives[side].update(&inp);
        }
        let v_side = [self.drives[0].voltage(), self.drives[1].voltage()];
        self.ctx.set_steering(&vehicle::steering::wheel_angles_for(p, delta));
        // 4. N_sub RK4 sub-steps of the whole coupled state, inputs held (Decision 6); the first
        //    stage's diagnostics and torques are those of the sampled state.
        let start = self.x;
        let ctx = &self.ctx;
        let (k1, diag, te) = coupled_rhs_with(m, ctx, &start, &v_side);
        let mut x = rk4_coupled(m, ctx, &start, &k1, self.h, &v_side);
        for _ in 1..self.n_sub {
            let k1 = coupled_derivative(m, ctx, &x, &v_side);
            x = rk4_coupled(m, ctx, &x, &k1, self.h, &v_side);
        }
        self.x = x;
        self.record(k, t, &start, &diag, &te, delta, &motor_ref, &outs, &i_ab);
        self.k += 1;
        self.check_divergence()
    }

    // Parallel per-wheel and per-side arrays are indexed together, in the fixed order 1→4.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    fn record(
        &mut self,
        k: u64,
        t: f64,
        x: &CoupledState,
        dg: &Diagnostics,
        te: &[f64; 4],
        delta: f64,
        motor_ref: &[f64; 2],
        outs: &[PairOutput<f64>; 2],
        i_ab: &[AlphaBeta<f64>; 4],
    ) {
        let p = &self.p;
        let v = &x.vehicle;
        let speed: [f64; 4] = core::array::from_fn(|i| p.motor_speed_mech(v.wheel_speed[i]));
        let mut row = [0.0; N_COLS];
        row[..10].copy_from_slice(&[t, delta, v.x, v.y, v.psi, v.vx, v.vy, v.r, dg.ax_mps2, dg.ay_mps2]);
        for i in 0..4 {
            let side = i / 2;
            let abc = i_ab[i].to_abc();
            let psi = x.motors[i].psi;
            let o = 10 + 15 * i;
            row[o..o + 15].copy_from_slice(&[
                dg.fx_n[i],
                dg.fy_n[i],
                dg.fz_n[i],
                dg.slip_ratio[i],
                dg.friction_use[i],
                speed[i],
                motor_ref[side],
                te[i],
                dg.load_torque_nm[i] / p.gear_ratio,
                abc.a,
                abc.b,
                abc.c,
                psi.norm(),
                pair::load_angle(psi),
                outs[side].speed_mech[i % 2],
            ]);
        }
        for side in 0..2 {
            let o = &outs[side];
            let s = o.switch;
            let i_sum = (i_ab[2 * side] + i_ab[2 * side + 1]).to_abc();
            let base = 70 + 7 * side;
            row[base..base + 7].copy_from_slice(&[
                (2 * side + o.master + 1) as f64,
                o.torque_ref,
                o.flux_ref,
                s.a() as u8 as f64,
                s.b() as u8 as f64,
                s.c() as u8 as f64,
                s.dc_current(i_sum),
            ]);
        }
        self.trace.record(k * self.step_ns, &row);

        // Metrics at control instants.
        let mg = p.mass_kg * p.gravity_mps2 * Real::cos(p.grade_rad);
        let sum_fz = (dg.fz_n[0] + dg.fz_n[2]) + (dg.fz_n[1] + dg.fz_n[3]);
        self.sum_fz_err_max = self.sum_fz_err_max.max((sum_fz - mg).abs() / mg);
        for i in 0..4 {
            self.rho_max = self.rho_max.max(dg.friction_use[i]);
            if t >= 1.0 {
                self.slip_max_after_1s = self.slip_max_after_1s.max(dg.slip_ratio[i].abs());
            }
        }
        if k == 0 {
            self.static_fz = dg.fz_n;
        }
        if (0.5..2.0).contains(&t) {
            self.launch_ax.push(dg.ax_mps2);
            for i in 0..4 {
                self.launch_fz[i].push(dg.fz_n[i]);
                self.launch_torque[i].push(te[i]);
            }
            for side in 0..2 {
                self.launch_front_master[side] += (outs[side].master == 0) as u64;
            }
        }
        if k * self.step_ns == 2 * NS_PER_S {
            self.vx_at_2s = v.vx;
        }
        if self.t_99.is_none() && k > 0 && v.vx >= 0.99 * self.sc.speed_ref_mps {
            self.t_99 = Some(t);
        }
        let [w0, w1] = self.straight_w;
        if t >= w0 && t < w1 {
            self.straight_vx.push(v.vx);
            self.straight_err.push(self.sc.speed_ref_mps - v.vx);
            for i in 0..4 {
                self.straight_torque[i].push(te[i]);
            }
            self.straight_vy_max = self.straight_vy_max.max(v.vy.abs());
            self.straight_r_max = self.straight_r_max.max(v.r.abs());
        }
        for tw in &mut self.turns {
            if tw.contains(t) {
                tw.delta.push(delta);
                tw.vx.push(v.vx);
                tw.r.push(v.r);
                tw.ay.push(dg.ay_mps2);
                tw.vxr.push(v.vx * v.r);
                tw.vy.push(v.vy);
                for i in 0..4 {
                    tw.speed[i].push(speed[i]);
                    tw.fz[i].push(dg.fz_n[i]);
                    tw.torque[i].push(te[i]);
                    tw.fx[i].push(dg.fx_n[i]);
                    tw.torque_abs_max = tw.torque_abs_max.max(te[i].abs());
                }
                tw.fy_axle[0].push(dg.fy_n[0] + dg.fy_n[2]);
                tw.fy_axle[1].push(dg.fy_n[1] + dg.fy_n[3]);
                let (outer, inner) =
                    if delta < 0.0 { (motor_ref[1], motor_ref[0]) } else { (motor_ref[0], motor_ref[1]) };
                tw.ref_ratio.push(outer / inner);
                for side in 0..2 {
                    tw.front_master[side] += (outs[side].master == 0) as u64;
                }
            }
        }
        let sec = (k * self.step_ns / NS_PER_S) as usize;
        for side in 0..2 {
            let d = speed[2 * side] - speed[2 * side + 1];
            self.diff_max[side] = self.diff_max[side].max(d.abs());
            if t >= 1.0 {
                self.diff_max_after_1s[side] = self.diff_max_after_1s[side].max(d.abs());
            }
            if let Some(s) = self.diff_per_second[side].get_mut(sec) {
                s.push(d);
            }
        }
    }

    fn check_divergence(&self) -> Result<()> {
        let v = &self.x.vehicle;
        let mut bad = None;
        if !(v.vx.is_finite() && v.vy.is_finite() && v.r.is_finite()) {
            bad = Some("non-finite vehicle state".to_string());
        }
        for (i, xm) in self.x.motors.iter().enumerate() {
            let cur = self.machine.current_dq(xm.psi);
            if !(cur.d.is_finite() && cur.q.is_finite() && v.wheel_speed[i].is_finite()) {
                bad = Some(format!("non-finite state of motor M{}", i + 1));
            } else if cur.norm() > self.i_limit {
                bad = Some(format!("stator current of M{} {:.1} A exceeds 20 x i_max_a", i + 1, cur.norm()));
            } else if v.wheel_speed[i].abs() > 2000.0 {
                bad = Some(format!("wheel {} speed {:.1} rad/s runaway", i + 1, v.wheel_speed[i]));
            }
        }
        match bad {
            None => Ok(()),
            Some(detail) => Err(EngineError::Diverged { t_s: self.time_s(), step: self.k, detail }),
        }
    }

    /// Energy terms between t = 0 and now.
    pub fn energy(&self) -> EnergyMetrics {
        let (x, x0, m, p) = (&self.x, &self.start, &self.machine, &self.p);
        let sum4 = |f: &dyn Fn(&MotorElectrical) -> f64, s: &CoupledState| {
            (f(&s.motors[0]) + f(&s.motors[2])) + (f(&s.motors[1]) + f(&s.motors[3]))
        };
        let dc = sum4(&|e| e.elec_energy_j, x) - sum4(&|e| e.elec_energy_j, x0);
        let cu = sum4(&|e| e.copper_energy_j, x) - sum4(&|e| e.copper_energy_j, x0);
        let wm = sum4(&|e| magnetic_energy_j(m, e.psi), x) - sum4(&|e| magnetic_energy_j(m, e.psi), x0);
        let drive = x.vehicle.energy.drive_j - x0.vehicle.energy.drive_j;
        let dk = x.vehicle.kinetic_energy_j(p) - x0.vehicle.kinetic_energy_j(p);
        let diss = x.vehicle.energy.dissipated_j() - x0.vehicle.energy.dissipated_j();
        EnergyMetrics {
            dc_j: dc,
            copper_j: cu,
            magnetic_delta_j: wm,
            drive_j: drive,
            kinetic_delta_j: dk,
            dissipated_j: diss,
            residual_j: dc - cu - wm - dk - diss,
        }
    }

    /// Metrics of the run so far.
    pub fn metrics(&self) -> Test2Metrics {
        let e = self.energy();
        let n_l = self.launch_ax.count().max(1) as f64;
        let inverter = |side: usize| {
            let d = &self.drives[side];
            let a = 2 * side;
            let b = 2 * side + 1;
            let dc = |s: &CoupledState| s.motors[a].elec_energy_j + s.motors[b].elec_energy_j;
            InverterMetrics {
                side: if side == 0 { "right" } else { "left" },
                master_switches: d.master_switches(),
                master_final: 2 * side + d.master() + 1,
                slave_speed_diff_max_rad_s: self.diff_max[side],
                slave_speed_diff_max_after_1s_rad_s: self.diff_max_after_1s[side],
                slave_speed_diff_std_per_second_rad_s: self.diff_per_second[side]
                    .iter()
                    .filter(|s| s.count() > 0)
                    .map(|s| s.std())
                    .collect(),
                dc_energy_j: dc(&self.x) - dc(&self.start),
            }
        };
        Test2Metrics {
            scenario: "test2",
            variant: self.cfg.scenario.variant.name(),
            speed_source: self.cfg.control.speed_source,
            master_selection: self.cfg.scenario.master_selection,
            control_period_s: self.ts,
            t_end_s: self.cfg.scenario.t_end_s,
            steps: self.k,
            trace_sha256: self.trace.digest(),
            straight: StraightMetrics {
                t0_s: self.straight_w[0],
                t1_s: self.straight_w[1],
                speed_mean_mps: self.straight_vx.mean(),
                speed_error_mean_mps: self.straight_err.mean(),
                torque_mean_nm: core::array::from_fn(|i| self.straight_torque[i].mean()),
                vy_abs_max_mps: self.straight_vy_max,
                yaw_rate_abs_max_radps: self.straight_r_max,
            },
            turns: [self.turns[0].summary(&self.p), self.turns[1].summary(&self.p)],
            launch: LaunchMetrics {
                static_fz_n: self.static_fz,
                ax_mean_mps2: self.launch_ax.mean(),
                fz_mean_n: core::array::from_fn(|i| self.launch_fz[i].mean()),
                torque_mean_nm: core::array::from_fn(|i| self.launch_torque[i].mean()),
                vx_at_2s_mps: self.vx_at_2s,
                t_99pct_s: self.t_99.unwrap_or(0.0),
                front_master_fraction: [
                    self.launch_front_master[0] as f64 / n_l,
                    self.launch_front_master[1] as f64 / n_l,
                ],
            },
            friction_utilisation_max: self.rho_max,
            slip_abs_max_after_1s: self.slip_max_after_1s,
            sum_fz_rel_error_max: self.sum_fz_err_max,
            energy_balance_residual_rel: if e.dc_j != 0.0 { (e.residual_j / e.dc_j).abs() } else { 0.0 },
            energy: e,
            inverters: [inverter(0), inverter(1)],
        }
    }

    /// Consumes the simulation, returning metrics and trace.
    pub fn finish(self) -> (Test2Metrics, Trace) {
        let m = self.metrics();
        (m, self.trace)
    }
}

/// Runs Test 2 to the end.
pub fn run(cfg: Test2Config) -> Result<(Test2Metrics, Trace)> {
    let mut sim = Test2Sim::new(cfg)?;
    crate::stepper::Stepper::run_to_end(&mut sim)?;
    Ok(sim.finish())
}

impl crate::stepper::Stepper for Test2Sim {
    const SCENARIO: &'static str = "test2";
    fn step(&mut self) -> Result<()> {
        Test2Sim::step(self)
    }
    fn step_index(&self) -> u64 {
        Test2Sim::step_index(self)
    }
    fn steps_total(&self) -> u64 {
        Test2Sim::steps_total(self)
    }
    fn time_s(&self) -> f64 {
        Test2Sim::time_s(self)
    }
    fn trace(&self) -> &Trace {
        Test2Sim::trace(self)
    }
    fn metrics_json(&self) -> serde_json::Value {
        serde_json::to_value(self.metrics()).expect("metrics serialise")
    }
}
