//! Test 2 metrics (`metrics.json`, spec vehicle §6.5) and their accumulators.

use super::swing::{SWING_DT_S, SWING_T0_S, SwingAcc, torque_ref_line};
use crate::config::SpeedSource;
use crate::metrics::Stats;
use dtc::pair::MasterRule;
use serde::Serialize;
use vehicle::Params;
use vehicle::scenario::NS_PER_S;

/// The swing signal's sampling interval [ns].
const SWING_STEP_NS: u64 = (SWING_DT_S * NS_PER_S as f64) as u64;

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
    /// mean T_em per motor M1..M4 [N·m] (vehicle §6.5 #4, v1.2: front 11.39, rear 11.38 ± 0.1 with
    /// the encoder, ± 0.2 sensorless, side total 22.77 ± 0.5; Test 2-HS front 22.0, rear 19.2 ± 0.3).
    pub torque_mean_nm: [f64; 4],
    /// mean T* per inverter (A, B) [N·m].
    pub torque_ref_mean_nm: [f64; 2],
    /// Standard deviation of T* per inverter (A, B) [N·m]: a limit cycle of the speed loop (vehicle
    /// Decision 10, the lightly damped wheel mode at road speed) would show here; ≤ 1 N·m with the
    /// encoder in Test 2-HS.
    pub torque_ref_std_nm: [f64; 2],
    /// Dominant frequency of T* per inverter [Hz]: the largest line of its spectrum on the
    /// speed-loop grid (100 µs), 1/T_w … 500 Hz, after removing the window's trend
    /// ([`super::swing::dominant_line`]).
    pub torque_ref_peak_hz: [f64; 2],
    /// Share of T*'s (detrended) variance in that line and its two neighbouring bins [-]: ≈ 1 for a
    /// limit cycle, ≪ 1 for a broadband T* (no limit cycle, vehicle Decision 10).
    pub torque_ref_peak_fraction: [f64; 2],
    /// The DTC's sector rate 6 f_e = 6 p G v̄_x/(2π R_w) at the window's mean speed [Hz]: six
    /// sector changes per electrical revolution put a torque ripple, and so a forced line in T*, at
    /// this frequency (≈ 19.5 Hz at 2 m/s) — a line that follows the speed, unlike a loop's limit
    /// cycle.
    pub sector_rate_hz: f64,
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
    /// Dominant frequency of the high-passed 1 ms-sampled Ω_front − Ω_rear after 1 s [Hz]
    /// (Goertzel power spectrum on 0.25 … 50 Hz, [`super::swing`]).
    pub swing_frequency_hz: f64,
    /// RMS of that high-passed difference [rad/s].
    pub swing_rms_rad_s: f64,
    /// Growth rate of the swing [1/s]: least-squares slope of the per-second standard deviations
    /// (seconds ≥ 1) over their mean ([`super::swing`]); ≤ 0, or a few 10⁻² s⁻¹ of scenario-driven
    /// variation, for a pair that stays in step (vehicle §6.5 #15).
    pub swing_growth_rate_per_s: f64,
    /// DC-link energy ∫V_dc i_dc dt [J].
    pub dc_energy_j: f64,
    /// The inverter's DC link, with `[inverter.dc_link]` only (left out otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dc_link: Option<super::dc_link::InverterDcLink>,
}

/// Launch and static checks (vehicle §6.5 #1–#3).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LaunchMetrics {
    /// F_z per wheel at t = 0 [N] (4311.7 front, 3349.9 rear).
    pub static_fz_n: [f64; 4],
    /// mean a_x over [0.5, 2.0) s [m/s²] (vehicle §6.5 #2, v1.2: 0.453 ± 0.004 with the DTC drive).
    /// The launch-window fields are `null` for a run that ends before 2 s.
    pub ax_mean_mps2: Option<f64>,
    /// mean F_z per wheel over [0.5, 2.0) s [N] (§6.5 #3: fronts ≈ 4242, rears ≈ 3420 ± 5).
    pub fz_mean_n: Option<[f64; 4]>,
    /// mean T_em per motor over [0.5, 2.0) s [N·m] (§6.5 #2: both at T_max, the slave within
    /// 0.1 N·m of the master).
    pub torque_mean_nm: Option<[f64; 4]>,
    /// v_x at t = 2 s [m/s] (§6.5 #2: ≈ 0.91).
    pub vx_at_2s_mps: Option<f64>,
    /// First time v_x ≥ 0.99 v* [s] (§6.5 #2: 4.36 ± 0.1); 0 at t = 0 (a flying start), `null`
    /// if never within the run.
    pub t_99pct_s: Option<f64>,
    /// Fraction of [0.5, 2.0) s with the front motor master, per inverter [-].
    pub front_master_fraction: Option<[f64; 2]>,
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
    /// Straight window; `null` when the run ends before the window does (`scenario.t_end_s` <
    /// the window's t1), so a short run reports no numbers it did not measure.
    pub straight: Option<StraightMetrics>,
    /// Right turn, then left turn; each `null` when the run ends before its window does.
    pub turns: [Option<TurnMetrics>; 2],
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
pub(super) struct TurnAcc {
    t0: f64,
    t1: f64,
    t_end: f64,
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
    fn new(w: [f64; 2], t_end: f64) -> Self {
        Self { t0: w[0], t1: w[1], t_end, ..Self::default() }
    }
    fn contains(&self, t: f64) -> bool {
        t >= self.t0 && t < self.t1
    }
    /// The window's metrics, `None` when the run (of `t_end` [s]) ends before the window does.
    pub(super) fn summary(&self, p: &Params) -> Option<TurnMetrics> {
        if !reached(self.t1, self.t_end) {
            return None;
        }
        let delta = self.delta.mean();
        let right = delta < 0.0;
        let (outer, inner) = if right { ([2, 3], [0, 1]) } else { ([0, 1], [2, 3]) };
        let mean2 = |a: &[Stats; 4], ix: [usize; 2]| 0.5 * (a[ix[0]].mean() + a[ix[1]].mean());
        let v = self.vx.mean();
        let n = self.delta.count().max(1) as f64;
        Some(TurnMetrics {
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
        })
    }
}

/// Whether a run of `t_end` [s] covers a window ending at `t1` [s].
pub(super) fn reached(t1: f64, t_end: f64) -> bool {
    t1 <= t_end + 1e-9
}

/// What the metrics see of one control step (at t_k, before its integration).
pub(super) struct StepSample<'a> {
    /// Step index k.
    pub k: u64,
    /// t_k [s].
    pub t: f64,
    /// t_k [ns].
    pub t_ns: u64,
    /// Vehicle state at t_k.
    pub v: &'a vehicle::State,
    /// Vehicle diagnostics of the first RK4 stage.
    pub dg: &'a vehicle::Diagnostics,
    /// Air-gap torques [N·m].
    pub te: &'a [f64; 4],
    /// Motor-shaft speeds G·Ω_i [rad/s].
    pub speed: &'a [f64; 4],
    /// Steering angle δ [rad].
    pub delta: f64,
    /// Motor-shaft speed reference per side (A, B) [rad/s].
    pub motor_ref: &'a [f64; 2],
    /// Master of each pair (0 = front, 1 = rear).
    pub master: [usize; 2],
    /// T* of each pair [N·m].
    pub torque_ref: [f64; 2],
}

/// Metric accumulators over the control steps (vehicle §6.5).
#[derive(Clone, Debug)]
pub(super) struct Test2Acc {
    pub straight_vx: Stats,
    pub straight_err: Stats,
    pub straight_torque: [Stats; 4],
    pub straight_torque_ref: [Stats; 2],
    pub straight_torque_ref_samples: [Vec<f64>; 2],
    /// Their sampling interval [ns]: the speed loop's period N_ω·T_s (T* changes only on it).
    pub torque_ref_step_ns: u64,
    pub straight_vy_max: f64,
    pub straight_r_max: f64,
    pub straight_w: [f64; 2],
    pub turns: [TurnAcc; 2],
    pub t_end: f64,
    pub static_fz: [f64; 4],
    pub launch_ax: Stats,
    pub launch_fz: [Stats; 4],
    pub launch_torque: [Stats; 4],
    pub launch_front_master: [u64; 2],
    pub vx_at_2s: f64,
    pub t_99: Option<f64>,
    pub rho_max: f64,
    pub slip_max_after_1s: f64,
    pub sum_fz_err_max: f64,
    pub diff_max: [f64; 2],
    pub diff_max_after_1s: [f64; 2],
    pub diff_per_second: [Vec<Stats>; 2],
    pub swing: [SwingAcc; 2],
}

impl Test2Acc {
    /// Empty accumulators for the windows of `s` and a run of `n_sec` started seconds; T* is
    /// sampled for its spectrum every `torque_ref_step_ns` [ns] (N_ω·T_s).
    pub fn new(s: &super::Test2Scenario, n_sec: usize, torque_ref_step_ns: u64) -> Self {
        Self {
            straight_vx: Stats::default(),
            straight_err: Stats::default(),
            straight_torque: [Stats::default(); 4],
            straight_torque_ref: [Stats::default(); 2],
            straight_torque_ref_samples: [Vec::new(), Vec::new()],
            torque_ref_step_ns,
            straight_vy_max: 0.0,
            straight_r_max: 0.0,
            straight_w: s.straight_window_s,
            turns: [
                TurnAcc::new(s.turn_windows_s[0], s.t_end_s),
                TurnAcc::new(s.turn_windows_s[1], s.t_end_s),
            ],
            t_end: s.t_end_s,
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
            swing: [SwingAcc::default(), SwingAcc::default()],
        }
    }

    /// Takes one control step into the metrics; `speed_ref_mps` is the scenario's v* [m/s].
    // Parallel per-wheel and per-side arrays are indexed together, in the fixed order 1→4.
    #[allow(clippy::needless_range_loop)]
    pub fn push(&mut self, p: &Params, speed_ref_mps: f64, s: &StepSample) {
        let (k, t, v, dg, te, speed, delta) = (s.k, s.t, s.v, s.dg, s.te, s.speed, s.delta);
        let mg = p.mass_kg * p.gravity_mps2 * pmsm::Real::cos(p.grade_rad);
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
                self.launch_front_master[side] += (s.master[side] == 0) as u64;
            }
        }
        if s.t_ns == 2 * NS_PER_S {
            self.vx_at_2s = v.vx;
        }
        if self.t_99.is_none() && k > 0 && v.vx >= 0.99 * speed_ref_mps {
            self.t_99 = Some(t);
        }
        let [w0, w1] = self.straight_w;
        if t >= w0 && t < w1 {
            self.straight_vx.push(v.vx);
            self.straight_err.push(speed_ref_mps - v.vx);
            for i in 0..4 {
                self.straight_torque[i].push(te[i]);
            }
            for side in 0..2 {
                self.straight_torque_ref[side].push(s.torque_ref[side]);
                if s.t_ns.is_multiple_of(self.torque_ref_step_ns) {
                    self.straight_torque_ref_samples[side].push(s.torque_ref[side]);
                }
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
                let (outer, inner) = if delta < 0.0 {
                    (s.motor_ref[1], s.motor_ref[0])
                } else {
                    (s.motor_ref[0], s.motor_ref[1])
                };
                tw.ref_ratio.push(outer / inner);
                for side in 0..2 {
                    tw.front_master[side] += (s.master[side] == 0) as u64;
                }
            }
        }
        let sec = (s.t_ns / NS_PER_S) as usize;
        for side in 0..2 {
            let d = speed[2 * side] - speed[2 * side + 1];
            self.diff_max[side] = self.diff_max[side].max(d.abs());
            if t >= 1.0 {
                self.diff_max_after_1s[side] = self.diff_max_after_1s[side].max(d.abs());
            }
            if let Some(s) = self.diff_per_second[side].get_mut(sec) {
                s.push(d);
            }
            if t >= SWING_T0_S && s.t_ns.is_multiple_of(SWING_STEP_NS) {
                self.swing[side].push(d);
            }
        }
    }

    /// The straight-window metrics, `None` when the run ends before the window does; `pole_pairs`
    /// p of the motors.
    pub fn straight(&self, p: &Params, pole_pairs: f64) -> Option<StraightMetrics> {
        if !reached(self.straight_w[1], self.t_end) {
            return None;
        }
        let lines: [(f64, f64); 2] = core::array::from_fn(|i| {
            torque_ref_line(&self.straight_torque_ref_samples[i], self.torque_ref_step_ns)
        });
        Some(StraightMetrics {
            t0_s: self.straight_w[0],
            t1_s: self.straight_w[1],
            speed_mean_mps: self.straight_vx.mean(),
            speed_error_mean_mps: self.straight_err.mean(),
            torque_mean_nm: core::array::from_fn(|i| self.straight_torque[i].mean()),
            torque_ref_mean_nm: core::array::from_fn(|i| self.straight_torque_ref[i].mean()),
            torque_ref_std_nm: core::array::from_fn(|i| self.straight_torque_ref[i].std()),
            torque_ref_peak_hz: lines.map(|l| l.0),
            torque_ref_peak_fraction: lines.map(|l| l.1),
            sector_rate_hz: 6.0 * pole_pairs * p.gear_ratio * self.straight_vx.mean()
                / (2.0 * core::f64::consts::PI * p.wheel_radius_m),
            vy_abs_max_mps: self.straight_vy_max,
            yaw_rate_abs_max_radps: self.straight_r_max,
        })
    }

    /// The launch metrics.
    pub fn launch(&self) -> LaunchMetrics {
        let n_l = self.launch_ax.count().max(1) as f64;
        let done = reached(2.0, self.t_end);
        let w = |v| if done { Some(v) } else { None };
        LaunchMetrics {
            static_fz_n: self.static_fz,
            ax_mean_mps2: w(self.launch_ax.mean()),
            fz_mean_n: done.then(|| core::array::from_fn(|i| self.launch_fz[i].mean())),
            torque_mean_nm: done.then(|| core::array::from_fn(|i| self.launch_torque[i].mean())),
            vx_at_2s_mps: w(self.vx_at_2s),
            t_99pct_s: self.t_99,
            front_master_fraction: done.then_some([
                self.launch_front_master[0] as f64 / n_l,
                self.launch_front_master[1] as f64 / n_l,
            ]),
        }
    }
}
