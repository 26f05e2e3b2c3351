//! Episodes for reinforcement learning and MPC over the external-control seam (the logic behind
//! the Python gymnasium environments `evtraction_rs.envs`): a seeded reference generator, the
//! normalised observation vector, the reward, termination and truncation.
//!
//! * **Reference.** Every `ref_hold_steps` control periods a new speed reference is drawn
//!   uniformly from [−`ref_max`, `ref_max`] rad/s (Test 1) or [0, `ref_max`] m/s (Test 2) by a
//!   splitmix64 stream seeded by `reset(seed)`, and fed to the built-in speed loop (which, with
//!   MTPA, makes T* and ψ*). With `random_reference = false` the scenario's own profile is kept.
//! * **Reward** (after each action, from the observation at t_{k+1}; in [−1, 0]):
//!   r = −(w_T |T* − T|/T_n + w_ψ |ψ* − |ψ||/ψ_n + w_Ω |Ω* − Ω|/Ω_lim + w_sw n_sw/3) / Σw,
//!   with T, |ψ| the true torque and flux, T_n = (3/2) p Φ_f I_max [N·m], ψ_n = Φ_f [Wb], n_sw the
//!   leg changes of the applied switch state (Test 1 switch actions). Test 2 averages the torque
//!   and flux terms over both inverters (their masters) and takes v*, v_x for the speed term.
//! * **Termination** when a stator current exceeds `current_limit_a` (default 1.5 I_max of the
//!   motor preset) or a shaft speed exceeds `speed_limit_rad_s` (default 1.2 × the base speed
//!   V_dc/(√3 Φ_f p)). **Truncation** after `episode_steps` actions or at the scenario's end.
//! * **Observation**: [`OBS1_NAMES`] / [`OBS2_NAMES`], each entry divided by its limit and clipped
//!   to [−1, 1]; the limits are those of the termination (currents, speeds), 2 Φ_f (fluxes), 2 T_n
//!   (torques), 60 m/s (vehicle speeds).

use super::{Action, Action2, ExternalTest1, ExternalTest2, Test1Obs, Test2Obs};
use crate::config::Test1Config;
use crate::error::{Result, config_err};
use crate::test1::Test1Sim;
use crate::test2::{Test2Config, Test2Sim};
use pmsm::MotorParams;
use pmsm::math::Real;
use std::sync::Arc;

/// Episode settings (see the module documentation for the definitions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSettings {
    /// Actions per episode before truncation (default 2000 = 40 ms at 20 µs).
    pub episode_steps: u64,
    /// Control periods between two reference draws (default 500 = 10 ms).
    pub ref_hold_steps: u64,
    /// Largest reference magnitude: rad/s (Test 1, default 150) or m/s (Test 2, default 20).
    pub ref_max: f64,
    /// Draw random references (true, default) or keep the scenario's profile.
    pub random_reference: bool,
    /// Reward weight of the torque tracking error (default 1).
    pub w_torque: f64,
    /// Reward weight of the flux tracking error (default 1).
    pub w_flux: f64,
    /// Reward weight of the speed tracking error (default 0).
    pub w_speed: f64,
    /// Reward weight of the leg changes per period (default 0).
    pub w_switching: f64,
    /// Over-current limit [A] (NaN: 1.5 × the preset's I_max).
    pub current_limit_a: f64,
    /// Over-speed limit [rad/s] (NaN: 1.2 × the base speed).
    pub speed_limit_rad_s: f64,
    /// Record the trace (and its digest); off by default (cheaper steps and snapshots).
    pub trace: bool,
    /// Accumulate the scenario metrics of `run("test1")` / `run("test2")` (windows, speed
    /// tracker, observer errors, ...); off by default: an episode is judged by its reward, and
    /// Test 1's windows (0.3–0.4 s, 0.8–1.0 s) lie beyond the default episode anyway. The
    /// simulation is the same bits either way.
    pub metrics: bool,
    /// Evaluate the built-in switching selector at every step (default true). Every action
    /// replaces its decision, so `false` saves its cost (large for the DTNC's network); the speed
    /// loop, MTPA, estimator and MRAS still run, and the raw observation's built-in decision then
    /// repeats the last applied state.
    pub builtin_selector: bool,
}

impl EnvSettings {
    /// The Test 1 defaults.
    pub fn test1() -> Self {
        Self {
            episode_steps: 2000,
            ref_hold_steps: 500,
            ref_max: 150.0,
            random_reference: true,
            w_torque: 1.0,
            w_flux: 1.0,
            w_speed: 0.0,
            w_switching: 0.0,
            current_limit_a: f64::NAN,
            speed_limit_rad_s: f64::NAN,
            trace: false,
            metrics: false,
            builtin_selector: true,
        }
    }
    /// The Test 2 defaults (references in m/s).
    pub fn test2() -> Self {
        Self { ref_max: 20.0, ..Self::test1() }
    }

    fn validate(&self) -> Result<()> {
        let w = [self.w_torque, self.w_flux, self.w_speed, self.w_switching];
        if self.episode_steps == 0 || self.ref_hold_steps == 0 {
            return Err(config_err("env", "episode_steps and ref_hold_steps must be >= 1"));
        }
        if !(self.ref_max.is_finite() && self.ref_max >= 0.0) {
            return Err(config_err("env.ref_max", "must be finite and >= 0"));
        }
        if w.iter().any(|x| !(x.is_finite() && *x >= 0.0)) || w.iter().sum::<f64>() <= 0.0 {
            return Err(config_err("env", "reward weights must be finite, >= 0, not all 0"));
        }
        for (name, x) in
            [("current_limit_a", self.current_limit_a), ("speed_limit_rad_s", self.speed_limit_rad_s)]
        {
            if !(x.is_nan() || (x.is_finite() && x > 0.0)) {
                return Err(config_err(&format!("env.{name}"), "must be > 0 (or NaN for the default)"));
            }
        }
        Ok(())
    }
}

/// The limits and normalisers of one motor preset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Over-current limit [A].
    pub current_a: f64,
    /// Over-speed limit [rad/s].
    pub speed_rad_s: f64,
    /// Torque normaliser T_n = (3/2) p Φ_f I_max [N·m].
    pub torque_nm: f64,
    /// Flux normaliser Φ_f [Wb].
    pub flux_wb: f64,
}

impl Limits {
    fn of(m: &MotorParams, v_dc: f64, s: &EnvSettings) -> Self {
        let p = m.pole_pairs as f64;
        let base = v_dc / (Real::sqrt(3.0) * m.flux_pm_wb * p);
        Self {
            current_a: if s.current_limit_a.is_nan() { 1.5 * m.i_max_a } else { s.current_limit_a },
            speed_rad_s: if s.speed_limit_rad_s.is_nan() { 1.2 * base } else { s.speed_limit_rad_s },
            torque_nm: 1.5 * p * m.flux_pm_wb * m.i_max_a,
            flux_wb: m.flux_pm_wb,
        }
    }
}

/// splitmix64 stream of the reference generator.
#[derive(Clone, Copy, Debug)]
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// What one environment step returns besides the observation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepResult {
    /// Reward (module documentation).
    pub reward: f64,
    /// Over-current or over-speed.
    pub terminated: bool,
    /// Episode length reached (or the scenario's end).
    pub truncated: bool,
}

/// An episodic environment over an externally controlled simulation.
pub trait GymEnv: Clone + Send {
    /// The action type.
    type Act: Copy + Send + Sync;
    /// Length of the normalised observation.
    const OBS_LEN: usize;
    /// Starts a new episode; `seed` seeds the reference generator.
    fn reset(&mut self, seed: u64) -> Result<()>;
    /// Applies one action and advances one control period.
    fn step(&mut self, a: Self::Act) -> Result<StepResult>;
    /// Writes the normalised observation (`OBS_LEN` entries in [−1, 1]).
    fn write_obs(&self, out: &mut [f32]);
}

#[inline]
fn clip(x: f64) -> f32 {
    x.clamp(-1.0, 1.0) as f32
}

/// Names of the Test 1 normalised observation entries, in order.
pub const OBS1_NAMES: [&str; 16] = [
    "i_alpha",
    "i_beta",
    "speed",
    "speed_ref",
    "psi_alpha_est",
    "psi_beta_est",
    "flux_est",
    "flux_ref",
    "torque_est",
    "torque_ref",
    "cos_theta_elec",
    "sin_theta_elec",
    "s_a",
    "s_b",
    "s_c",
    "load_torque",
];

/// Test 1 (Table 1 motor on the bench) as an episodic environment.
#[derive(Clone)]
pub struct Test1Env {
    /// The simulation at t = 0 (trace off), cloned at every reset, with its config and network
    /// (shared: a clone of the environment does not copy them).
    template: Arc<(Test1Sim, Test1Config, Option<nn::AnyMlp<f64>>)>,
    set: EnvSettings,
    lim: Limits,
    x: ExternalTest1,
    rng: Rng,
    steps: u64,
    ref_now: f64,
    seed: Option<u64>,
    /// The duty cycles of the last action if it was a PWM one (the observation's leg entries).
    duties_prev: Option<[f64; 3]>,
}

impl Test1Env {
    /// Builds the environment (`net`: DTNC weights if the config's controller needs them).
    pub fn new(cfg: Test1Config, net: Option<nn::AnyMlp<f64>>, set: EnvSettings) -> Result<Self> {
        set.validate()?;
        let mut t = Test1Sim::with_network(cfg.clone(), net)?;
        t.set_trace_off();
        if !set.metrics {
            t.set_metrics_off();
        }
        t.set_builtin_selector(set.builtin_selector);
        let lim = Limits::of(&cfg.motor, cfg.inverter.v_dc_v, &set);
        let x = ExternalTest1::new(t.clone());
        Ok(Self {
            template: Arc::new((t, cfg, net)),
            set,
            lim,
            x,
            rng: Rng(0),
            steps: 0,
            ref_now: 0.0,
            seed: None,
            duties_prev: None,
        })
    }
    /// The limits in force.
    pub fn limits(&self) -> Limits {
        self.lim
    }
    /// The settings.
    pub fn settings(&self) -> &EnvSettings {
        &self.set
    }
    /// The externally controlled simulation (its log holds every input since the last reset).
    pub fn inner(&self) -> &ExternalTest1 {
        &self.x
    }
    /// The raw observation at the current instant.
    pub fn raw(&self) -> &Test1Obs {
        &self.x.obs
    }
    /// Actions taken in this episode.
    pub fn episode_step(&self) -> u64 {
        self.steps
    }

    /// The seed of the last reset (`None` before the first).
    pub fn episode_seed(&self) -> Option<u64> {
        self.seed
    }

    /// Rebuilds an episode exactly: `reset(seed)` then every action of `log` (an
    /// [`EventLog::encode`] of [`ExternalTest1::log`]) in order. With `seed = None` only checks
    /// that the log is empty of actions (a never-reset environment).
    pub fn restore_episode(&mut self, seed: Option<u64>, log: &[u8]) -> Result<()> {
        let events = super::EventLog::decode(log)?.events();
        let Some(seed) = seed else { return Ok(()) };
        self.reset(seed)?;
        for e in events {
            if let super::Event::Act(Some(a)) = e {
                self.step(a)?;
            }
        }
        Ok(())
    }

    fn draw_reference(&mut self) {
        if self.set.random_reference && self.steps.is_multiple_of(self.set.ref_hold_steps) {
            self.ref_now = self.set.ref_max * (2.0 * self.rng.uniform() - 1.0);
            self.x.set_speed_ref(Some(self.ref_now));
        }
    }

    fn reward(&self, o: &Test1Obs, sw: u32) -> f64 {
        let s = &self.set;
        let l = &self.lim;
        let e = s.w_torque * (o.torque_ref_nm - o.torque_nm).abs() / l.torque_nm
            + s.w_flux * (o.flux_ref_wb - o.flux_wb).abs() / l.flux_wb
            + s.w_speed * (o.speed_ref_rad_s - o.speed_mech_rad_s).abs() / l.speed_rad_s
            + s.w_switching * sw as f64 / 3.0;
        -(e / (s.w_torque + s.w_flux + s.w_speed + s.w_switching)).min(1.0)
    }
}

impl GymEnv for Test1Env {
    type Act = Action;
    const OBS_LEN: usize = OBS1_NAMES.len();

    fn reset(&mut self, seed: u64) -> Result<()> {
        let (t, cfg, net) = &*self.template;
        let mut sim = if self.set.trace { Test1Sim::with_network(cfg.clone(), *net)? } else { t.clone() };
        if !self.set.trace {
            sim.set_trace_off();
        }
        if !self.set.metrics {
            sim.set_metrics_off();
        }
        sim.set_builtin_selector(self.set.builtin_selector);
        self.x = ExternalTest1::new(sim);
        self.seed = Some(seed);
        self.rng = Rng(seed);
        self.steps = 0;
        self.duties_prev = None;
        self.draw_reference();
        self.x.observe()?;
        Ok(())
    }

    fn step(&mut self, a: Action) -> Result<StepResult> {
        let prev = self.x.sim.applied().0;
        self.x.act(Some(a))?;
        let sw = match a {
            Action::Switch(s) => prev.leg_changes(s),
            Action::Duties(_) => 0,
        };
        self.duties_prev = match a {
            Action::Duties(d) => Some(d),
            Action::Switch(_) => None,
        };
        self.steps += 1;
        self.draw_reference();
        let done = self.x.sim.step_index() >= self.x.sim.steps_total();
        if !done {
            self.x.observe()?;
        }
        let o = &self.x.obs;
        let i = Real::sqrt(o.i_d_a * o.i_d_a + o.i_q_a * o.i_q_a);
        Ok(StepResult {
            reward: self.reward(o, sw),
            terminated: i > self.lim.current_a || o.speed_mech_rad_s.abs() > self.lim.speed_rad_s,
            truncated: self.steps >= self.set.episode_steps || done,
        })
    }

    fn write_obs(&self, out: &mut [f32]) {
        let o = &self.x.obs;
        let l = &self.lim;
        let (ps, pt) = (2.0 * l.flux_wb, 2.0 * l.torque_nm);
        let (s, c) = self.x.obs_sin_cos();
        debug_assert_eq!((s, c), Real::sin_cos(o.theta_elec_rad));
        let sw = o.applied_switch as u8;
        // The legs over [k−1, k]: the applied switch state, or the duty cycles of a PWM action.
        let legs = match self.duties_prev {
            Some(d) => d.map(|x| x as f32),
            None => [((sw >> 2) & 1) as f32, ((sw >> 1) & 1) as f32, (sw & 1) as f32],
        };
        let v = [
            clip(o.i_alpha_a / l.current_a),
            clip(o.i_beta_a / l.current_a),
            clip(o.speed_mech_rad_s / l.speed_rad_s),
            clip(o.speed_ref_rad_s / l.speed_rad_s),
            clip(o.psi_alpha_est_wb / ps),
            clip(o.psi_beta_est_wb / ps),
            clip(o.flux_est_wb / ps),
            clip(o.flux_ref_wb / ps),
            clip(o.torque_est_nm / pt),
            clip(o.torque_ref_nm / pt),
            clip(c),
            clip(s),
            legs[0],
            legs[1],
            legs[2],
            clip(o.load_torque_nm / pt),
        ];
        out[..v.len()].copy_from_slice(&v);
    }
}

/// Names of the Test 2 normalised observation entries, in order.
pub const OBS2_NAMES: [&str; 26] = [
    "i_alpha.1",
    "i_alpha.2",
    "i_alpha.3",
    "i_alpha.4",
    "i_beta.1",
    "i_beta.2",
    "i_beta.3",
    "i_beta.4",
    "speed.1",
    "speed.2",
    "speed.3",
    "speed.4",
    "speed_ref.a",
    "speed_ref.b",
    "torque_ref.a",
    "torque_ref.b",
    "torque_est.a",
    "torque_est.b",
    "flux_ref.a",
    "flux_ref.b",
    "flux_est.a",
    "flux_est.b",
    "master.a",
    "master.b",
    "vx",
    "v_ref",
];

/// Vehicle speed normaliser [m/s].
const V_LIM_M_S: f64 = 60.0;

/// Test 2 (the vehicle, two shared inverters) as an episodic environment.
#[derive(Clone)]
pub struct Test2Env {
    /// The simulation at t = 0 (trace off) and its config, shared.
    template: Arc<(Test2Sim, Test2Config)>,
    set: EnvSettings,
    lim: Limits,
    x: ExternalTest2,
    rng: Rng,
    steps: u64,
    seed: Option<u64>,
}

impl Test2Env {
    /// Builds the environment.
    pub fn new(cfg: Test2Config, set: EnvSettings) -> Result<Self> {
        set.validate()?;
        let mut t = Test2Sim::new(cfg)?;
        t.set_trace_off();
        if !set.metrics {
            t.set_metrics_off();
        }
        t.set_builtin_selector(set.builtin_selector);
        let lim = Limits::of(&cfg.motor, cfg.inverter.v_dc_v, &set);
        let x = ExternalTest2::new(t.clone());
        Ok(Self { template: Arc::new((t, cfg)), set, lim, x, rng: Rng(0), steps: 0, seed: None })
    }
    /// The limits in force.
    pub fn limits(&self) -> Limits {
        self.lim
    }
    /// The settings.
    pub fn settings(&self) -> &EnvSettings {
        &self.set
    }
    /// The externally controlled simulation.
    pub fn inner(&self) -> &ExternalTest2 {
        &self.x
    }
    /// The raw observation at the current instant.
    pub fn raw(&self) -> &Test2Obs {
        &self.x.obs
    }
    /// The seed of the last reset.
    pub fn episode_seed(&self) -> Option<u64> {
        self.seed
    }
    /// Actions taken in this episode.
    pub fn episode_step(&self) -> u64 {
        self.steps
    }
    /// As [`Test1Env::restore_episode`].
    pub fn restore_episode(&mut self, seed: Option<u64>, log: &[u8]) -> Result<()> {
        let events = super::EventLog::decode(log)?.events();
        let Some(seed) = seed else { return Ok(()) };
        self.reset(seed)?;
        for e in events {
            if let super::Event::Act2(Some(a)) = e {
                self.step(a)?;
            }
        }
        Ok(())
    }
    fn draw_reference(&mut self) {
        if self.set.random_reference && self.steps.is_multiple_of(self.set.ref_hold_steps) {
            let v = self.set.ref_max * self.rng.uniform();
            self.x.set_speed_ref(Some(v));
        }
    }
    fn reward(&self, o: &Test2Obs) -> f64 {
        let (s, l) = (&self.set, &self.lim);
        let mut e = 0.0;
        for side in 0..2 {
            let m = 2 * side + o.master[side] as usize;
            e += 0.5 * s.w_torque * (o.torque_ref_nm[side] - o.torque_nm[m]).abs() / l.torque_nm;
            e += 0.5 * s.w_flux * (o.flux_ref_wb[side] - o.flux_wb[m]).abs() / l.flux_wb;
        }
        e += s.w_speed * (o.v_ref_m_s - o.vx_m_s).abs() / V_LIM_M_S;
        -(e / (s.w_torque + s.w_flux + s.w_speed + s.w_switching)).min(1.0)
    }
}

impl GymEnv for Test2Env {
    type Act = Action2;
    const OBS_LEN: usize = OBS2_NAMES.len();

    fn reset(&mut self, seed: u64) -> Result<()> {
        let mut sim = if self.set.trace { Test2Sim::new(self.template.1)? } else { self.template.0.clone() };
        if !self.set.trace {
            sim.set_trace_off();
        }
        if !self.set.metrics {
            sim.set_metrics_off();
        }
        sim.set_builtin_selector(self.set.builtin_selector);
        self.x = ExternalTest2::new(sim);
        self.seed = Some(seed);
        self.rng = Rng(seed);
        self.steps = 0;
        self.draw_reference();
        self.x.observe()?;
        Ok(())
    }

    fn step(&mut self, a: Action2) -> Result<StepResult> {
        self.x.act(Some(a))?;
        self.steps += 1;
        self.draw_reference();
        let done = self.x.sim.step_index() >= self.x.sim.steps_total();
        let o = if done { self.x.obs } else { *self.x.observe()? };
        let m = self.x.sim.machine();
        let over_i =
            self.x.sim.state().motors.iter().any(|e| m.current_dq(e.psi).norm() > self.lim.current_a);
        let over_w = o.speed_mech_rad_s.iter().any(|w| w.abs() > self.lim.speed_rad_s);
        Ok(StepResult {
            reward: self.reward(&o),
            terminated: over_i || over_w,
            truncated: self.steps >= self.set.episode_steps || done,
        })
    }

    fn write_obs(&self, out: &mut [f32]) {
        let (o, l) = (&self.x.obs, &self.lim);
        let (ps, pt) = (2.0 * l.flux_wb, 2.0 * l.torque_nm);
        let mut v = [0f32; 26];
        for i in 0..4 {
            v[i] = clip(o.i_alpha_a[i] / l.current_a);
            v[4 + i] = clip(o.i_beta_a[i] / l.current_a);
            v[8 + i] = clip(o.speed_mech_rad_s[i] / l.speed_rad_s);
        }
        for s in 0..2 {
            v[12 + s] = clip(o.speed_ref_rad_s[s] / l.speed_rad_s);
            v[14 + s] = clip(o.torque_ref_nm[s] / pt);
            v[16 + s] = clip(o.torque_est_nm[s] / pt);
            v[18 + s] = clip(o.flux_ref_wb[s] / ps);
            v[20 + s] = clip(o.flux_est_wb[s] / ps);
            v[22 + s] = o.master[s] as f32;
        }
        v[24] = clip(o.vx_m_s / V_LIM_M_S);
        v[25] = clip(o.v_ref_m_s / V_LIM_M_S);
        out[..26].copy_from_slice(&v);
    }
}
