"""The gymnasium environments, snapshots and pickling, the vectorised environment, and the
examples in examples/gym on short horizons."""

import importlib.util
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import evtraction_rs as ev
import evtraction_rs.envs as envs
from conftest import REPO, SHORT

IDS = ["evtraction/IPMSM-DTC-v0", "evtraction/IPMSM-Duty-v0", "evtraction/EV-SharedInverter-v0"]
# Every action type: the three ids, and the vehicle with per-inverter duty cycles.
VARIANTS = [(i, {}) for i in IDS] + [("evtraction/EV-SharedInverter-v0", {"action_type": "duty"})]
VARIANT_IDS = ["dtc", "duty", "ev", "ev-duty"]


def example(name):
    spec = importlib.util.spec_from_file_location(name, REPO / "examples" / "gym" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("env_id,kw", VARIANTS, ids=VARIANT_IDS)
def test_check_env_passes_and_render_gives_an_rgb_array(env_id, kw):
    env = gym.make(env_id, render_mode="rgb_array", **kw)
    check_env(env.unwrapped)
    env.reset(seed=1)
    for _ in range(20):
        env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0


@pytest.mark.parametrize("env_id,kw", VARIANTS, ids=VARIANT_IDS)
def test_reset_with_a_seed_is_deterministic_and_the_seed_matters(env_id, kw):
    env = gym.make(env_id, ref_hold_steps=10, **kw)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(5)
        out = [obs]
        for _ in range(40):
            o, r, *_ = env.step(env.action_space.sample())
            out.append(np.append(o, r))
        return np.concatenate(out)

    a = episode(3)
    assert np.array_equal(a, episode(3))
    assert not np.array_equal(a, episode(4))


def test_termination_on_over_current_and_truncation_at_the_episode_length():
    env = gym.make("evtraction/IPMSM-DTC-v0", current_limit_a=5.0)
    env.reset(seed=0)
    ends = [env.step(1)[2] for _ in range(200)]
    assert any(ends)
    env = gym.make("evtraction/IPMSM-DTC-v0", episode_steps=7)
    env.reset(seed=0)
    assert [env.step(0)[3] for _ in range(7)] == [False] * 6 + [True]


def test_invalid_actions_and_settings_are_config_errors():
    env = gym.make("evtraction/IPMSM-DTC-v0")
    env.reset(seed=0)
    with pytest.raises(ev.ConfigError):
        env.unwrapped.step(8)
    duty = envs.IPMSMDutyEnv()
    duty.reset(seed=0)
    with pytest.raises(ev.ConfigError):
        duty.step([0.5, 1.5, 0.0])
    with pytest.raises(ev.ConfigError):
        envs.IPMSMDTCEnv(w_torque=-1.0)
    with pytest.raises(ev.ConfigError):
        envs.IPMSMDTCEnv(no_such_setting=1)


@pytest.mark.parametrize("env_id,kw", VARIANTS, ids=VARIANT_IDS)
def test_env_snapshot_restore_is_exact_and_envs_pickle(env_id, kw):
    env = gym.make(env_id, trace=True, **kw).unwrapped
    env.reset(seed=2)
    env.action_space.seed(0)
    acts = [env.action_space.sample() for _ in range(60)]
    for a in acts[:30]:
        env.step(a)
    snap = env.snapshot()
    blob = pickle.dumps(env)
    for a in acts[30:]:
        env.step(a)
    want = (env.raw_array(), env.digest)
    env.restore(snap)
    for a in acts[30:]:
        env.step(a)
    assert np.array_equal(env.raw_array(), want[0]) and env.digest == want[1]
    clone = pickle.loads(blob)
    for a in acts[30:]:
        clone.step(a)
    assert np.array_equal(clone.raw_array(), want[0]) and clone.digest == want[1]
    with pytest.raises(TypeError):
        ev.Simulation().restore(snap)


def test_simulation_and_vehicle_simulation_snapshot_restore_and_pickle():
    sim = ev.Simulation(SHORT)
    sim.step(300)
    sim.set_load_torque(3.0)
    snap = sim.snapshot()
    blob = pickle.dumps(sim)
    sim.step(700)
    want = sim.digest
    sim.restore(snap)
    sim.step(700)
    assert sim.digest == want
    back = pickle.loads(blob)
    assert back.step_index == 300
    back.step(700)
    assert back.digest == want and np.array_equal(back.state(), sim.state())
    veh = ev.VehicleSimulation(scenario={"t_end_s": 0.05})
    veh.step(100)
    veh.set_steering(0.01)
    s2 = veh.snapshot()
    b2 = pickle.dumps(veh)
    veh.step(100)
    d2 = veh.digest
    veh.restore(s2)
    veh.step(100)
    assert veh.digest == d2
    v2 = pickle.loads(b2)
    v2.step(100)
    assert v2.digest == d2


@pytest.mark.parametrize("env_id,kw", VARIANTS, ids=VARIANT_IDS)
def test_vector_env_matches_single_envs_for_any_thread_count_and_autoresets(env_id, kw):
    n, steps = 4, 30
    rng = np.random.default_rng(0)
    single = gym.make(env_id, episode_steps=12, **kw).action_space
    single.seed(1)
    acts = [np.stack([single.sample() for _ in range(n)]) for _ in range(steps)]
    outs = []
    for threads in (1, 2, 0):
        v = envs.VectorEnv(env_id, num_envs=n, threads=threads, episode_steps=12, **kw)
        obs, _ = v.reset(seed=7)
        assert v.observation_space.contains(obs)
        rows = [obs]
        for a in acts:
            o, r, term, trunc, _ = v.step(a)
            rows.append(np.column_stack([o, r, term, trunc]))
        outs.append(np.concatenate([x.reshape(-1) for x in rows]))
    assert np.array_equal(outs[0], outs[1]) and np.array_equal(outs[0], outs[2])
    # Environment i of the vector is the single environment reset with seed 7 + i.
    e = gym.make(env_id, episode_steps=12, **kw).unwrapped
    o0, _ = e.reset(seed=7 + 2)
    v = envs.VectorEnv(env_id, num_envs=n, episode_steps=12, **kw)
    obs, _ = v.reset(seed=7)
    assert np.array_equal(obs[2], o0)
    for k in range(12):
        o, r, term, trunc, _ = v.step(acts[k])
        oe, re, te, tre, _ = e.step(acts[k][2])
        assert np.array_equal(o[2], oe) and r[2] == re
    assert trunc.all()
    o, r, term, trunc, _ = v.step(acts[12])  # next-step autoreset
    assert (r == 0).all() and not term.any() and not trunc.any()
    assert rng is not None


def test_vehicle_duty_actions_at_the_rails_equal_switch_states_and_bad_duties_are_errors():
    sw = envs.EVSharedInverterEnv(trace=True, random_reference=False)
    du = envs.EVSharedInverterEnv(trace=True, random_reference=False, action_type="duty")
    assert du.action_space.shape == (2, 3)
    sw.reset(seed=0)
    du.reset(seed=0)
    legs = lambda c: [(c >> 2) & 1, (c >> 1) & 1, c & 1]  # noqa: E731
    for k in range(50):
        a = [k % 8, (3 * k + 1) % 8]
        o1, r1, *_ = sw.step(a)
        o2, r2, *_ = du.step(np.array([legs(a[0]), legs(a[1])], dtype=np.float32))
        assert np.array_equal(o1, o2) and r1 == r2
    assert sw.digest == du.digest
    # Interior duties are integrated as PWM: a different trajectory from the rails.
    du.step(np.full((2, 3), 0.5, dtype=np.float32))
    sw.step([0, 0])
    assert not np.array_equal(du.raw_array(), sw.raw_array())
    with pytest.raises(ev.ConfigError):
        du.step(np.array([[0.5, 1.5, 0.0], [0.0, 0.0, 0.0]], dtype=np.float32))
    with pytest.raises(ValueError):
        envs.EVSharedInverterEnv(action_type="pwm")


@pytest.mark.parametrize("env_id,kw", VARIANTS, ids=VARIANT_IDS)
def test_builtin_selector_off_gives_the_same_episode(env_id, kw):
    def run(on):
        e = gym.make(env_id, builtin_selector=on, **kw).unwrapped
        e.action_space.seed(3)
        out = [e.reset(seed=5)[0]]
        for _ in range(60):
            o, r, *_ = e.step(e.action_space.sample())
            out.append(np.append(o, r))
        return np.concatenate(out)

    assert np.array_equal(run(True), run(False))


@pytest.mark.parametrize("env_id", IDS[:2])
def test_test1_environments_take_one_rk6_step_per_period_by_default(env_id):
    def run(**kw):
        e = gym.make(env_id, **kw).unwrapped
        e.action_space.seed(7)
        out = [e.reset(seed=2)[0]]
        for _ in range(80):
            out.append(e.step(e.action_space.sample())[0])
        return np.concatenate(out), e.raw()

    (default, raw), (rk6, raw6) = run(), run(integrator={"method": "rk6", "n_sub": 1})
    _, raw4 = run(integrator={"method": "rk4", "n_sub": 4})
    assert np.array_equal(default, rk6) and raw == raw6
    # The two plant steps differ in the last digits (float32 observations may not show it) and
    # agree closely over the same actions (open loop: the agent acts).
    d = [abs(raw[n] - raw4[n]) for n in ("i_d_a", "i_q_a")]
    assert 0 < max(d) < 1e-6, d
    # RK6 is refused with a non-ideal inverter, naming the field; RK4 takes it.
    with pytest.raises(ev.ConfigError, match="integrator.method"):
        gym.make(env_id, inverter={"dead_time_s": 1e-6})
    gym.make(env_id, inverter={"dead_time_s": 1e-6}, integrator={"method": "rk4", "n_sub": 4})


@pytest.mark.parametrize("env_id,kw", VARIANTS, ids=VARIANT_IDS)
def test_metrics_are_off_by_default_and_change_nothing_when_on(env_id, kw):
    def run(metrics):
        e = gym.make(env_id, metrics=metrics, trace=True, **kw).unwrapped
        e.action_space.seed(3)
        out = [e.reset(seed=5)[0]]
        for _ in range(60):
            o, r, *_ = e.step(e.action_space.sample())
            out.append(np.append(o, r))
        return np.concatenate(out), e

    (a, on), (b, off) = run(True), run(False)
    assert np.array_equal(a, b) and on.digest == off.digest != ""
    assert isinstance(on.metrics(), dict)
    with pytest.raises(ev.ConfigError, match="metrics=True"):
        off.metrics()
    with pytest.raises(ev.ConfigError, match="metrics=True"):
        gym.make(env_id, **kw).unwrapped.metrics()


def test_example_random_policy_runs():
    out = example("random_policy").main(["--steps", "300"])
    assert [r["id"] for r in out] == IDS


def test_example_python_dtc_reproduces_the_rust_dtc_bit_for_bit():
    r = example("python_dtc").run(t_end=0.1)
    assert r["python"]["digest"] == r["rust"]["digest"] != ""
    assert r["python"]["metrics"]["windows"] == r["rust"]["metrics"]["windows"]


def test_example_fcs_mpc_runs_and_tracks_torque():
    mod = example("fcs_mpc")
    r = mod.compare(0.02, [0.0, 0.1])
    assert set(r["all"]) == {0.0, 0.1}
    w = r["all"][0.0]["post"]
    assert 0 < w["switching_frequency_hz"] and np.isfinite(w["torque_ripple_std_pct"])
    # A switching penalty lowers the switching frequency.
    assert r["all"][0.1]["post"]["switching_frequency_hz"] < w["switching_frequency_hz"]
    assert "| post.torque_ripple_std_pct |" in mod.table(r)
