"""Test 2 stepped from Python, with one's own steering and speed commands."""

import numpy as np
import pytest

import evtraction_rs as ev

# 0.6 s of the high-speed variant (flying start at 20 m/s); metric windows inside the run.
SHORT2 = {"scenario": {"variant": "hs", "t_end_s": 0.6, "straight_window_s": [0.1, 0.2], "turn_windows_s": [[0.3, 0.4], [0.5, 0.6]]}}


def test_stepping_reproduces_run():
    r = ev.run("test2", **SHORT2)
    sim = ev.VehicleSimulation(**SHORT2)
    assert sim.steps_total == 30_000
    sim.step(10_000)
    sim.step(20_000)
    assert sim.digest == r.digest
    s = sim.state()
    assert s.shape == (10,) and s.dtype == np.float64
    assert abs(s[0] - 20.0) < 0.5  # v_x stays near 20 m/s
    assert sim.units["vx_m_s"] == "m/s"


def test_own_steering_turns_the_car_left():
    sim = ev.VehicleSimulation(**SHORT2)
    sim.step(5_000)  # 0.1 s straight
    sim.set_steering(0.01)
    sim.step(20_000)  # 0.4 s of a left steer
    vx, vy, r = sim.state()[:3]
    assert r > 0.02  # yaw rate builds up to the left (ISO: positive)
    sim.set_steering(None)
    sim.set_speed_ref(19.0)
    sim.step(1)
    tr = sim.trace()
    assert tr["steer_rad"].max() == pytest.approx(0.01)


def test_bad_commands_raise_config_error():
    sim = ev.VehicleSimulation(**SHORT2)
    with pytest.raises(ev.ConfigError):
        sim.set_steering(float("nan"))
    with pytest.raises(ev.ConfigError):
        sim.set_steering(1.0)
    with pytest.raises(ev.ConfigError):
        sim.set_speed_ref(-1.0)
    with pytest.raises(ev.ConfigError):
        ev.VehicleSimulation(vehicle={"mass_kg": -5.0})
