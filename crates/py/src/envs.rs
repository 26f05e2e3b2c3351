//! The native cores of the gymnasium environments in `evtraction_rs.envs`: one environment
//! (`EnvCore`) and N environments stepped in one call without the GIL (`VecEnvCore`). The episode
//! logic (reference generator, reward, termination, normalisation) is the engine's
//! `evtraction::external::env`; this file converts actions and observations.

use crate::convert::config_text;
use crate::errors::{config_error, engine_error, guarded};
use crate::pool::Pool;
use crate::snapshot::{Held, Snapshot, wrong_kind};
use evtraction::external::env::{
    EnvSettings, GymEnv, OBS1_NAMES, OBS2_NAMES, StepResult, Test1Env, Test2Env,
};
use evtraction::external::{Action, Action2, SwitchState, TEST2_OBS_NAMES, Test1Obs};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Environments per block of a vector call (the unit a pool thread claims): small enough that a
/// descheduled worker holds up little, large enough that claiming costs nothing.
const BLOCK_ENVS: usize = 4;

/// Rows kept for `render()` (the last window).
const WINDOW: usize = 1000;

/// The environment kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Test 1, Discrete(8).
    Dtc,
    /// Test 1, Box(0, 1, (3,)).
    Duty,
    /// Test 2, MultiDiscrete([8, 8]).
    Ev,
    /// Test 2, Box(0, 1, (2, 3)) duty cycles per inverter.
    EvDuty,
}

/// One environment (its whole state: what a snapshot copies).
#[derive(Clone)]
pub(crate) enum EnvState {
    One { env: Box<Test1Env>, kind: Kind },
    Two { env: Box<Test2Env>, kind: Kind },
}

/// A ring of the last [`WINDOW`] rows of a few signals (for `render`).
#[derive(Clone, Default)]
pub(crate) struct Window {
    rows: Vec<[f64; 7]>,
    next: usize,
}

impl Window {
    fn push(&mut self, r: [f64; 7]) {
        if self.rows.len() < WINDOW {
            self.rows.push(r);
        } else {
            self.rows[self.next] = r;
        }
        self.next = (self.next + 1) % WINDOW;
    }
    fn clear(&mut self) {
        self.rows.clear();
        self.next = 0;
    }
    fn ordered(&self) -> Vec<[f64; 7]> {
        if self.rows.len() < WINDOW {
            self.rows.clone()
        } else {
            let mut v = self.rows[self.next..].to_vec();
            v.extend_from_slice(&self.rows[..self.next]);
            v
        }
    }
}

const WINDOW1: [&str; 7] =
    ["t_s", "speed_mech_rad_s", "speed_ref_rad_s", "torque_nm", "torque_ref_nm", "flux_wb", "flux_ref_wb"];
const WINDOW2: [&str; 7] =
    ["t_s", "vx_m_s", "v_ref_m_s", "torque_nm.a", "torque_ref_nm.a", "torque_nm.b", "torque_ref_nm.b"];

fn row1(o: &Test1Obs) -> [f64; 7] {
    [o.t_s, o.speed_mech_rad_s, o.speed_ref_rad_s, o.torque_nm, o.torque_ref_nm, o.flux_wb, o.flux_ref_wb]
}

/// The action of one environment, converted with the GIL held.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Act {
    One(Action),
    Two(Action2),
}

impl EnvState {
    fn obs_len(&self) -> usize {
        match self {
            Self::One { .. } => Test1Env::OBS_LEN,
            Self::Two { .. } => Test2Env::OBS_LEN,
        }
    }
    fn reset(&mut self, seed: u64) -> evtraction::Result<()> {
        match self {
            Self::One { env, .. } => env.reset(seed),
            Self::Two { env, .. } => env.reset(seed),
        }
    }
    fn step(&mut self, a: Act) -> evtraction::Result<StepResult> {
        match (self, a) {
            (Self::One { env, .. }, Act::One(a)) => env.step(a),
            (Self::Two { env, .. }, Act::Two(a)) => env.step(a),
            _ => Err(evtraction::error::config_err("action", "action of another environment kind")),
        }
    }
    /// The row of the render window at the current instant.
    fn window_row(&self) -> [f64; 7] {
        match self {
            Self::One { env, .. } => row1(env.raw()),
            Self::Two { env, .. } => row2(env),
        }
    }
    fn write_obs(&self, out: &mut [f32]) {
        match self {
            Self::One { env, .. } => env.write_obs(out),
            Self::Two { env, .. } => env.write_obs(out),
        }
    }
    fn kind(&self) -> Kind {
        match self {
            Self::One { kind, .. } | Self::Two { kind, .. } => *kind,
        }
    }
}

fn row2(env: &Test2Env) -> [f64; 7] {
    let o = env.raw();
    let m = |s: usize| 2 * s + o.master[s] as usize;
    [
        o.t_s,
        o.vx_m_s,
        o.v_ref_m_s,
        o.torque_nm[m(0)],
        o.torque_ref_nm[0],
        o.torque_nm[m(1)],
        o.torque_ref_nm[1],
    ]
}

fn kind_of(py: Python<'_>, name: &str) -> PyResult<Kind> {
    match name {
        "dtc" => Ok(Kind::Dtc),
        "duty" => Ok(Kind::Duty),
        "ev" => Ok(Kind::Ev),
        "ev-duty" => Ok(Kind::EvDuty),
        _ => Err(config_error(
            py,
            Some("kind"),
            format!("unknown environment kind `{name}` (dtc, duty, ev, ev-duty)"),
        )),
    }
}

/// Reads the episode settings from a dict (unknown keys are a `ConfigError`).
fn settings(py: Python<'_>, kind: Kind, d: Option<&Bound<'_, PyDict>>) -> PyResult<EnvSettings> {
    let mut s =
        if matches!(kind, Kind::Ev | Kind::EvDuty) { EnvSettings::test2() } else { EnvSettings::test1() };
    let Some(d) = d else { return Ok(s) };
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        let f = || v.extract::<f64>();
        match k.as_str() {
            "episode_steps" => s.episode_steps = v.extract()?,
            "ref_hold_steps" => s.ref_hold_steps = v.extract()?,
            "ref_max" => s.ref_max = f()?,
            "random_reference" => s.random_reference = v.extract()?,
            "w_torque" => s.w_torque = f()?,
            "w_flux" => s.w_flux = f()?,
            "w_speed" => s.w_speed = f()?,
            "w_switching" => s.w_switching = f()?,
            "current_limit_a" => s.current_limit_a = if v.is_none() { f64::NAN } else { f()? },
            "speed_limit_rad_s" => s.speed_limit_rad_s = if v.is_none() { f64::NAN } else { f()? },
            "trace" => s.trace = v.extract()?,
            "metrics" => s.metrics = v.extract()?,
            "builtin_selector" => s.builtin_selector = v.extract()?,
            _ => return Err(config_error(py, Some(&k), format!("unknown environment setting `{k}`"))),
        }
    }
    Ok(s)
}

fn build(
    py: Python<'_>,
    kind: Kind,
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
    set: EnvSettings,
) -> PyResult<EnvState> {
    let text = config_text(py, config, overrides)?;
    let r = catch_unwind(AssertUnwindSafe(|| -> evtraction::Result<EnvState> {
        Ok(match kind {
            Kind::Ev | Kind::EvDuty => {
                let cfg = evtraction::test2::load_config(&text, &[])?;
                EnvState::Two { env: Box::new(Test2Env::new(cfg, set)?), kind }
            }
            _ => {
                let cfg = evtraction::config::load_test1(&text, &[])?;
                EnvState::One { env: Box::new(Test1Env::new(cfg, None, set)?), kind }
            }
        })
    }));
    guarded(py, r)
}

fn action(py: Python<'_>, kind: Kind, a: &Bound<'_, PyAny>) -> PyResult<Act> {
    let bad = |m: String| config_error(py, Some("action"), m);
    let r = match kind {
        Kind::Dtc => {
            let c: i64 = a.extract().map_err(|_| bad(format!("expected an int 0..=7, got {a}")))?;
            Action::switch(u8::try_from(c).unwrap_or(u8::MAX)).map(Act::One)
        }
        Kind::Duty => {
            let d: [f64; 3] = match a.extract::<PyReadonlyArray1<f32>>() {
                Ok(arr) => {
                    let s = arr.as_slice().map_err(|e| bad(e.to_string()))?;
                    if s.len() != 3 {
                        return Err(bad(format!("expected 3 duty cycles, got {}", s.len())));
                    }
                    [s[0] as f64, s[1] as f64, s[2] as f64]
                }
                Err(_) => a.extract().map_err(|_| bad(format!("expected 3 duty cycles, got {a}")))?,
            };
            Action::duties(d).map(Act::One)
        }
        Kind::Ev => {
            let c: [i64; 2] = match a.extract::<PyReadonlyArray1<i64>>() {
                Ok(arr) => {
                    let s = arr.as_slice().map_err(|e| bad(e.to_string()))?;
                    if s.len() != 2 {
                        return Err(bad(format!("expected 2 switch states, got {}", s.len())));
                    }
                    [s[0], s[1]]
                }
                Err(_) => a.extract().map_err(|_| bad(format!("expected 2 switch states, got {a}")))?,
            };
            if c.iter().any(|x| !(0..=7).contains(x)) {
                return Err(bad(format!("switch states must be 0..=7 (got {c:?})")));
            }
            Ok(Act::Two(Action2::Switch([SwitchState(c[0] as u8), SwitchState(c[1] as u8)])))
        }
        Kind::EvDuty => {
            let d: [[f64; 3]; 2] = match a.extract::<numpy::PyReadonlyArray2<f32>>() {
                Ok(arr) => {
                    let x = arr.as_array();
                    if x.shape() != [2, 3] {
                        return Err(bad(format!("expected (2, 3) duty cycles, got {:?}", x.shape())));
                    }
                    core::array::from_fn(|s| core::array::from_fn(|l| x[[s, l]] as f64))
                }
                Err(_) => a.extract().map_err(|_| bad(format!("expected (2, 3) duty cycles, got {a}")))?,
            };
            Action2::duties(d).map(Act::Two)
        }
    };
    r.map_err(|e| engine_error(py, e))
}

/// One environment (the native half of the classes of ``evtraction_rs.envs``).
#[pyclass(module = "evtraction_rs")]
pub(crate) struct EnvCore {
    st: EnvState,
    obs: Vec<f32>,
    /// What `render` plots: a view of what this object did, not part of the state (snapshots
    /// leave it alone).
    window: Window,
}

#[pymethods]
impl EnvCore {
    /// ``EnvCore(kind, config=None, settings=None, **overrides)``; ``kind`` is ``"dtc"``,
    /// ``"duty"`` or ``"ev"``, ``settings`` a dict of episode settings.
    #[new]
    #[pyo3(signature = (kind, config=None, settings=None, **overrides))]
    fn new(
        py: Python<'_>,
        kind: &str,
        config: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let kind = kind_of(py, kind)?;
        let set = self::settings(py, kind, settings)?;
        let st = build(py, kind, config, overrides, set)?;
        Ok(Self { obs: vec![0.0; st.obs_len()], st, window: Window::default() })
    }

    /// Starts an episode; returns the normalised observation (float32).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let r = catch_unwind(AssertUnwindSafe(|| self.st.reset(seed)));
        guarded(py, r)?;
        self.window.clear();
        self.window.push(self.st.window_row());
        self.st.write_obs(&mut self.obs);
        Ok(PyArray1::from_slice(py, &self.obs))
    }

    /// One action → ``(obs, reward, terminated, truncated)``.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool)> {
        let a = self::action(py, self.st.kind(), action)?;
        let r = catch_unwind(AssertUnwindSafe(|| self.st.step(a)));
        let r = guarded(py, r)?;
        self.window.push(self.st.window_row());
        self.st.write_obs(&mut self.obs);
        Ok((PyArray1::from_slice(py, &self.obs), r.reward, r.terminated, r.truncated))
    }

    /// Names of the normalised observation entries.
    #[getter]
    fn obs_names(&self) -> Vec<&'static str> {
        match self.st {
            EnvState::One { .. } => OBS1_NAMES.to_vec(),
            EnvState::Two { .. } => OBS2_NAMES.to_vec(),
        }
    }

    /// The raw (SI) observation at the current instant: name → float. Test 1: what the built-in
    /// controller reads (estimates, references, sector, its own decision) and the true plant values.
    fn raw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.st {
            EnvState::One { env, .. } => {
                for (s, v) in Test1Obs::SIGNALS.iter().zip(env.raw().to_array()) {
                    d.set_item(s.name, v)?;
                }
            }
            EnvState::Two { env, .. } => {
                for (n, v) in TEST2_OBS_NAMES.iter().zip(env.raw().to_vec()) {
                    d.set_item(*n, v)?;
                }
            }
        }
        Ok(d)
    }

    /// The raw observation as a float64 array in the order of ``raw_names``.
    fn raw_array<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match &self.st {
            EnvState::One { env, .. } => PyArray1::from_slice(py, &env.raw().to_array()),
            EnvState::Two { env, .. } => PyArray1::from_vec(py, env.raw().to_vec()),
        }
    }

    /// Names of ``raw_array``'s entries.
    #[getter]
    fn raw_names(&self) -> Vec<&'static str> {
        match self.st {
            EnvState::One { .. } => Test1Obs::SIGNALS.iter().map(|s| s.name).collect(),
            EnvState::Two { .. } => TEST2_OBS_NAMES.to_vec(),
        }
    }

    /// Limits in force: ``current_a``, ``speed_rad_s``, ``torque_nm``, ``flux_wb``.
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = match &self.st {
            EnvState::One { env, .. } => env.limits(),
            EnvState::Two { env, .. } => env.limits(),
        };
        let d = PyDict::new(py);
        d.set_item("current_a", l.current_a)?;
        d.set_item("speed_rad_s", l.speed_rad_s)?;
        d.set_item("torque_nm", l.torque_nm)?;
        d.set_item("flux_wb", l.flux_wb)?;
        Ok(d)
    }

    /// The last window (up to 1000 control periods): name → float64 array.
    fn window<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = self.window.ordered();
        let names = match &self.st {
            EnvState::One { .. } => WINDOW1,
            EnvState::Two { .. } => WINDOW2,
        };
        let d = PyDict::new(py);
        for (j, n) in names.iter().enumerate() {
            d.set_item(*n, PyArray1::from_vec(py, rows.iter().map(|r| r[j]).collect()))?;
        }
        Ok(d)
    }

    /// sha256 of the trace of this episode (``""`` unless built with ``trace=True``).
    #[getter]
    fn digest(&self) -> String {
        match &self.st {
            EnvState::One { env, .. } => env.inner().sim().trace().digest(),
            EnvState::Two { env, .. } => env.inner().sim().trace().digest(),
        }
    }

    /// Metrics of the episode so far (those of ``run("test1")`` / ``run("test2")``); only for an
    /// environment built with ``metrics=True`` (off by default: cheaper steps).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = match &self.st {
            EnvState::One { env, .. } => {
                env.inner().sim().metrics_enabled().then(|| serde_json::to_value(env.inner().sim().metrics()))
            }
            EnvState::Two { env, .. } => {
                env.inner().sim().metrics_enabled().then(|| serde_json::to_value(env.inner().sim().metrics()))
            }
        };
        let Some(v) = v else {
            return Err(config_error(
                py,
                Some("metrics"),
                "this environment does not accumulate the scenario metrics: build it with metrics=True"
                    .into(),
            ));
        };
        crate::convert::json_to_py(py, &v.expect("metrics serialise"))
    }

    /// An exact snapshot (simulation, episode counters, reference generator, window).
    fn snapshot(&self) -> Snapshot {
        Snapshot { held: Held::Env(Box::new(self.st.clone())) }
    }

    /// Returns to ``snap`` (from an environment of the same kind).
    fn restore(&mut self, snap: &Snapshot) -> PyResult<()> {
        match &snap.held {
            Held::Env(s) if s.kind() == self.st.kind() && s.obs_len() == self.st.obs_len() => {
                self.st = (**s).clone();
                self.st.write_obs(&mut self.obs);
                Ok(())
            }
            _ => Err(wrong_kind(snap, "environment of this kind")),
        }
    }

    /// ``(seed, log)`` of the episode: the last reset's seed (``None`` before the first) and its
    /// input log (bytes); ``restore_episode`` rebuilds the state from them (pickling).
    fn episode<'py>(&self, py: Python<'py>) -> (Option<u64>, Bound<'py, PyBytes>) {
        let (seed, log) = match &self.st {
            EnvState::One { env, .. } => (env.episode_seed(), env.inner().log().encode()),
            EnvState::Two { env, .. } => (env.episode_seed(), env.inner().log().encode()),
        };
        (seed, PyBytes::new(py, &log))
    }

    /// Rebuilds the episode of ``episode()`` by replay (bit-exact).
    fn restore_episode(&mut self, py: Python<'_>, seed: Option<u64>, log: Vec<u8>) -> PyResult<()> {
        let st = &mut self.st;
        let r = py.detach(|| {
            catch_unwind(AssertUnwindSafe(|| match st {
                EnvState::One { env, .. } => env.restore_episode(seed, &log),
                EnvState::Two { env, .. } => env.restore_episode(seed, &log),
            }))
        });
        guarded(py, r)?;
        self.window.clear();
        self.st.write_obs(&mut self.obs);
        Ok(())
    }
}

/// One environment of a [`VecEnvCore`] with its autoreset bookkeeping.
#[derive(Clone)]
struct Slot {
    env: EnvState,
    /// The episode ended at the last step: the next step resets instead.
    needs_reset: bool,
    /// The engine seed of the episode in progress (autoresets draw from it).
    seed: u64,
}

impl Slot {
    /// One step of the vector (next-step autoreset), its results written to `obs`, `rew`,
    /// `term`, `trunc`.
    #[inline]
    fn step(
        &mut self,
        a: Act,
        obs: &mut [f32],
        rew: &mut f64,
        term: &mut bool,
        trunc: &mut bool,
    ) -> evtraction::Result<()> {
        let r = if self.needs_reset {
            self.seed = next_seed(self.seed);
            self.env.reset(self.seed)?;
            self.needs_reset = false;
            StepResult::default()
        } else {
            let r = self.env.step(a)?;
            self.needs_reset = r.terminated || r.truncated;
            r
        };
        self.env.write_obs(obs);
        (*rew, *term, *trunc) = (r.reward, r.terminated, r.truncated);
        Ok(())
    }
}

/// N environments of one kind stepped in one call, the GIL released, with gymnasium's
/// next-step autoreset: after an episode ends, that environment's next ``step`` resets it (the
/// action is ignored, reward 0, not terminated, not truncated).
///
/// The observations, rewards and flags are written by the stepping loop straight into numpy
/// arrays allocated before the GIL is released (no intermediate buffers, no per-environment
/// Python objects); with ``threads > 1`` each thread of the core's own [`Pool`] (the calling
/// thread and ``threads − 1`` persistent workers) steps and writes its own fixed block of
/// environments.
#[pyclass(module = "evtraction_rs")]
pub(crate) struct VecEnvCore {
    slots: Vec<Slot>,
    pool: Pool,
    kind: Kind,
    obs_len: usize,
    /// Nanoseconds spent in the Rust stepping loop (without the GIL) since construction.
    native_ns: u64,
}

/// The next autoreset seed of an environment (splitmix64 of the last one).
fn next_seed(s: u64) -> u64 {
    let mut z = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The worker threads for `n` environments: `requested`, or with 0 one per available core
/// once there are at least 16 environments per thread (below that, waking a worker costs more
/// than it saves).
fn thread_count(requested: usize, n: usize) -> usize {
    if requested > 0 {
        return requested;
    }
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    cores.min(n / 16).max(1)
}

/// The four result arrays of a vector step, written in place from Rust.
type StepArrays<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
);

#[pymethods]
impl VecEnvCore {
    /// ``VecEnvCore(kind, num_envs, threads=1, config=None, settings=None, **overrides)``.
    /// ``threads > 1`` splits the environments over that many worker threads (results do not
    /// depend on it: each environment is stepped by one thread, in its own order); ``threads=0``
    /// chooses (one per core once there are at least 16 environments per core).
    #[new]
    #[pyo3(signature = (kind, num_envs, threads=1, config=None, settings=None, **overrides))]
    fn new(
        py: Python<'_>,
        kind: &str,
        num_envs: usize,
        threads: usize,
        config: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(config_error(py, Some("num_envs"), "num_envs must be >= 1".into()));
        }
        let kind = kind_of(py, kind)?;
        let set = self::settings(py, kind, settings)?;
        let one = build(py, kind, config, overrides, set)?;
        Ok(Self {
            obs_len: one.obs_len(),
            slots: vec![Slot { env: one, needs_reset: false, seed: 0 }; num_envs],
            pool: Pool::new(thread_count(threads, num_envs).min(num_envs), num_envs.div_ceil(BLOCK_ENVS)),
            kind,
            native_ns: 0,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Length of one normalised observation.
    #[getter]
    fn obs_len(&self) -> usize {
        self.obs_len
    }

    /// Worker threads in use (1: the calling thread alone).
    #[getter]
    fn threads(&self) -> usize {
        self.pool.threads()
    }

    /// Seconds spent in the native stepping loop (GIL released) since construction: with the
    /// caller's wall time it splits a rollout into its Rust and Python parts.
    #[getter]
    fn native_seconds(&self) -> f64 {
        self.native_ns as f64 * 1e-9
    }

    /// Resets every environment; environment i gets ``seeds[i]``. Returns obs (N, L) float32.
    fn reset<'py>(&mut self, py: Python<'py>, seeds: Vec<u64>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        if seeds.len() != self.slots.len() {
            return Err(config_error(
                py,
                Some("seed"),
                format!("{} seeds for {} envs", seeds.len(), self.slots.len()),
            ));
        }
        let (slots, pool) = (&mut self.slots, &self.pool);
        let r = py.detach(|| {
            catch_unwind(AssertUnwindSafe(|| -> evtraction::Result<()> {
                let c = slots.len().div_ceil(pool.blocks());
                let parts: Vec<(&mut [Slot], &[u64])> = slots.chunks_mut(c).zip(seeds.chunks(c)).collect();
                pool.run_parts(parts, |(es, seeds)| {
                    es.iter_mut().zip(seeds.iter()).try_for_each(|(s, &seed)| {
                        s.env.reset(seed)?;
                        s.seed = seed;
                        s.needs_reset = false;
                        Ok(())
                    })
                })
            }))
        });
        guarded(py, r)?;
        let l = self.obs_len;
        let obs = PyArray2::<f32>::zeros(py, [self.slots.len(), l], false);
        {
            // SAFETY: `obs` was just created here and is not shared with anything yet.
            let o = unsafe { obs.as_slice_mut() }.expect("a new array is contiguous");
            for (s, out) in self.slots.iter().zip(o.chunks_exact_mut(l)) {
                s.env.write_obs(out);
            }
        }
        Ok(obs)
    }

    /// One action per environment → ``(obs (N, L) float32, rewards (N,) float64, terminated (N,),
    /// truncated (N,))``. ``actions``: int (N,) for ``dtc``, float (N, 3) for ``duty``, int (N, 2)
    /// for ``ev``, float (N, 2, 3) for ``ev-duty`` (numpy arrays of these dtypes are read without
    /// conversion).
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<StepArrays<'py>> {
        let n = self.slots.len();
        let l = self.obs_len;
        let acts = self.actions(py, actions)?;
        let obs = PyArray2::<f32>::zeros(py, [n, l], false);
        let rew = PyArray1::<f64>::zeros(py, n, false);
        let term = PyArray1::<bool>::zeros(py, n, false);
        let trunc = PyArray1::<bool>::zeros(py, n, false);
        {
            // SAFETY: the four arrays were just created here; nothing else holds them until they
            // are returned, so these are the only references to their data.
            let (o, r, te, tr) = unsafe {
                (
                    obs.as_slice_mut().expect("contiguous"),
                    rew.as_slice_mut().expect("contiguous"),
                    term.as_slice_mut().expect("contiguous"),
                    trunc.as_slice_mut().expect("contiguous"),
                )
            };
            let (slots, pool) = (&mut self.slots, &self.pool);
            let t0 = std::time::Instant::now();
            let res = py.detach(|| {
                catch_unwind(AssertUnwindSafe(|| -> evtraction::Result<()> {
                    let c = n.div_ceil(pool.blocks());
                    let blocks: Vec<Block<'_>> = slots
                        .chunks_mut(c)
                        .zip(acts.chunks(c))
                        .zip(o.chunks_mut(c * l))
                        .zip(r.chunks_mut(c))
                        .zip(te.chunks_mut(c))
                        .zip(tr.chunks_mut(c))
                        .map(|(((((s, a), o), r), te), tr)| Block { s, a, o, r, te, tr })
                        .collect();
                    pool.run_parts(blocks, |b| b.run(l))
                }))
            });
            self.native_ns += t0.elapsed().as_nanos() as u64;
            guarded(py, res)?;
        }
        Ok((obs, rew, term, trunc))
    }

    /// The raw observation of environment ``i`` (see ``EnvCore.raw``).
    fn raw_array<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        match self.slots.get(i).map(|s| &s.env) {
            Some(EnvState::One { env, .. }) => Ok(PyArray1::from_slice(py, &env.raw().to_array())),
            Some(EnvState::Two { env, .. }) => Ok(PyArray1::from_vec(py, env.raw().to_vec())),
            None => Err(pyo3::exceptions::PyIndexError::new_err(format!("no environment {i}"))),
        }
    }
}

impl VecEnvCore {
    /// The actions as engine actions; numpy arrays of the documented dtypes are read in place.
    fn actions(&self, py: Python<'_>, a: &Bound<'_, PyAny>) -> PyResult<Vec<Act>> {
        let n = self.slots.len();
        let bad = |m: String| config_error(py, Some("action"), m);
        let wrap = |r: evtraction::Result<Action>| r.map(Act::One).map_err(|e| engine_error(py, e));
        let switch = |c: i64| u8::try_from(c).ok().filter(|c| *c <= 7);
        match self.kind {
            Kind::Dtc => {
                let fast = a
                    .cast::<PyArray1<i64>>()
                    .ok()
                    .and_then(|x| x.readonly().as_slice().ok().map(<[i64]>::to_vec));
                let v: Vec<i64> = match fast {
                    Some(v) => v,
                    None => a.extract().map_err(|_| bad("expected N ints 0..=7".into()))?,
                };
                if v.len() != n {
                    return Err(bad(format!("{} actions for {n} envs", v.len())));
                }
                v.iter()
                    .map(|&c| match switch(c) {
                        Some(c) => Ok(Act::One(Action::Switch(SwitchState(c)))),
                        None => wrap(Action::switch(u8::MAX)),
                    })
                    .collect()
            }
            Kind::Duty => {
                let x = duty_array(py, a).map_err(|_| bad(format!("expected ({n}, 3) duties")))?;
                let x = x.as_array();
                if x.shape() != [n, 3] {
                    return Err(bad(format!("expected ({n}, 3) duties, got {:?}", x.shape())));
                }
                (0..n).map(|i| wrap(Action::duties([x[[i, 0]], x[[i, 1]], x[[i, 2]]]))).collect()
            }
            Kind::Ev => {
                let v: Vec<[i64; 2]> = match a.extract::<PyReadonlyArray2<i64>>() {
                    Ok(x) if x.as_array().shape()[1] == 2 => {
                        x.as_array().rows().into_iter().map(|r| [r[0], r[1]]).collect()
                    }
                    _ => a.extract().map_err(|_| bad("expected (N, 2) switch states".into()))?,
                };
                if v.len() != n {
                    return Err(bad(format!("{} actions for {n} envs", v.len())));
                }
                v.iter()
                    .map(|c| match (switch(c[0]), switch(c[1])) {
                        (Some(a), Some(b)) => Ok(Act::Two(Action2::Switch([SwitchState(a), SwitchState(b)]))),
                        _ => Err(bad(format!("switch states must be 0..=7 (got {c:?})"))),
                    })
                    .collect()
            }
            Kind::EvDuty => {
                let x = duty_array(py, a).map_err(|_| bad(format!("expected ({n}, 2, 3) duties")))?;
                let x = x.as_array();
                if x.shape() != [n, 2, 3] {
                    return Err(bad(format!("expected ({n}, 2, 3) duties, got {:?}", x.shape())));
                }
                (0..n)
                    .map(|i| {
                        let d = |s: usize| [x[[i, s, 0]], x[[i, s, 1]], x[[i, s, 2]]];
                        Action2::duties([d(0), d(1)]).map(Act::Two).map_err(|e| engine_error(py, e))
                    })
                    .collect()
            }
        }
    }
}

/// `a` as a float64 numpy array (converted with ``numpy.asarray`` unless it already is one).
fn duty_array<'py>(py: Python<'py>, a: &Bound<'py, PyAny>) -> PyResult<numpy::PyReadonlyArrayDyn<'py, f64>> {
    match a.extract::<numpy::PyReadonlyArrayDyn<f64>>() {
        Ok(x) => Ok(x),
        Err(_) => py.import("numpy")?.call_method1("asarray", (a, "float64"))?.extract(),
    }
}

/// One thread's share of a vector step: its environments, their actions and result rows.
struct Block<'a> {
    s: &'a mut [Slot],
    a: &'a [Act],
    o: &'a mut [f32],
    r: &'a mut [f64],
    te: &'a mut [bool],
    tr: &'a mut [bool],
}

impl Block<'_> {
    /// Steps the block's environments in order (stopping at the first error); `l` is the
    /// observation length.
    fn run(&mut self, l: usize) -> evtraction::Result<()> {
        self.s.iter_mut().enumerate().try_for_each(|(i, s)| {
            s.step(
                self.a[i],
                &mut self.o[i * l..(i + 1) * l],
                &mut self.r[i],
                &mut self.te[i],
                &mut self.tr[i],
            )
        })
    }
}
