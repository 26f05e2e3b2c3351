"""`Simulation`: step-wise Test 1 reproduces `run()` bit for bit; state, overrides, errors."""

import math

import numpy as np
import pytest

import evtraction_rs as ev

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None


def test_one_by_one_equals_run_and_batch():
    want = ev.run("test1").digest
    a = ev.Simulation()
    assert a.steps_total == 50_000
    for _ in range(a.steps_total):
        a.step()
    assert a.digest == want
    b = ev.Simulation()
    b.step(50_000)
    assert b.digest == want
    c = ev.Simulation()
    for n in (1, 7, 63, 64, 999, 10_000):
        c.step(n)
    c.run_to_end()
    assert c.step_index == 50_000 and c.digest == want
    c.run_to_end()  # already at the end: nothing happens
    assert c.digest == want


def test_result_snapshot_matches_run(short):
    r = ev.run("test1", **short)
    s = ev.Simulation(**short)
    s.run_to_end()
    snap = s.result()
    assert snap.digest == r.digest == s.digest
    assert snap.metrics == r.metrics == s.metrics()
    for k, v in r.trace.items():
        np.testing.assert_array_equal(snap.trace[k], v)
        np.testing.assert_array_equal(s.trace()[k], v)
    assert s.units == r.units


def test_state_time_and_trace_growth():
    s = ev.Simulation(scenario={"t_end_s": 0.3, "load_step_s": 0.25, "window_pre_s": [0.2, 0.25],
                                "window_post_s": [0.27, 0.3]})
    x = s.state()
    assert x.dtype == np.float64 and x.shape == (4,)
    # t = 0: zero current, so ψ_d = Φ_f = 0.148 Wb, ψ_q = 0, at rest, θ_m = 0.
    assert x[0] == pytest.approx(0.148) and x[1] == 0.0 and x[2] == 0.0 and x[3] == 0.0
    assert s.time == 0.0 and s.control_period == pytest.approx(20e-6)
    s.step(12_345)
    assert s.step_index == 12_345
    assert s.time == pytest.approx(12_345 * 20e-6)
    assert len(s.trace()["t_s"]) == math.ceil(12_345 / 10)
    s.step(15_000 - 12_345)
    psi_d, psi_q, speed_mech, theta_mech = s.state()
    assert speed_mech == pytest.approx(400.0, abs=5.0)  # past the 0.2 s ramp
    assert theta_mech > 0.0 and math.hypot(psi_d, psi_q) == pytest.approx(0.15, abs=0.02)
    assert "Simulation" in repr(s)


def test_speed_and_load_overrides():
    base = ev.Simulation()
    base.step(5_000)
    s = ev.Simulation()
    s.set_speed_ref(100.0)
    s.step(5_000)  # 0.1 s with a step reference of 100 rad/s
    assert s.state()[2] == pytest.approx(100.0, abs=3.0)
    assert s.trace()["speed_ref_rad_s"][-1] == 100.0
    s.set_speed_ref(None)  # back to the ramp profile
    s.step(1)
    assert s.trace()["speed_ref_rad_s"][-1] == pytest.approx(base.trace()["speed_ref_rad_s"][-1], rel=0.01)
    s.set_load_torque(0.0)
    s.step(10)
    assert s.trace()["load_torque_nm"][-1] == 0.0
    s.set_load_torque(None)
    s.step(10)
    assert s.trace()["load_torque_nm"][-1] == 15.0
    assert s.digest != base.digest
    with pytest.raises(ev.ConfigError):
        s.set_speed_ref(float("nan"))
    with pytest.raises(ev.ConfigError):
        s.set_load_torque(float("inf"))


def test_zero_steps_and_config(short):
    s = ev.Simulation({"control": {"torque_band_nm": 0.3}}, **short)
    d = s.digest
    s.step(0)
    assert s.digest == d and s.step_index == 0
    if tomllib is not None:
        c = tomllib.loads(s.config)
        assert c["control"]["torque_band_nm"] == 0.3 and c["scenario"]["t_end_s"] == 0.1
    assert s.steps_total == 5_000


def test_divergence_while_stepping():
    s = ev.Simulation(scenario__load_initial_nm=5000.0)
    with pytest.raises(ev.DivergenceError) as e:
        s.run_to_end()
    assert 0 < e.value.step <= s.steps_total and e.value.t_s > 0.0
    assert e.value.step == s.step_index
    assert isinstance(e.value, RuntimeError)
