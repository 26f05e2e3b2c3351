"""Hardening from Python: step() stops at the end, Result pickles and deep-copies, weights by path."""

import copy
import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import evtraction_rs as ev
from conftest import REPO


def test_step_clamps_at_steps_total():
    sim = ev.Simulation(scenario={"t_end_s": 0.002})
    total = sim.steps_total
    assert total == 100
    sim.step(30)
    assert sim.step_index == 30
    sim.step(10**9)  # clamped: the run never grows past its end
    assert sim.step_index == total
    sim.step()
    sim.step(10**18)
    assert sim.step_index == total and sim.time == pytest.approx(0.002)
    assert sim.digest == ev.run("test1", scenario={"t_end_s": 0.002}).digest
    car = ev.VehicleSimulation(scenario={"t_end_s": 0.001})
    car.step(10**12)
    assert car.step_index == car.steps_total


@pytest.mark.parametrize("scenario,kw", [
    ("test1", {"scenario": {"t_end_s": 0.01}}),
    ("test2", {"scenario": {"t_end_s": 0.01}}),
    ("open-loop", {"t_end_s": 1e-3, "dt_s": 1e-4}),
])
def test_result_pickles_and_deep_copies_bit_for_bit(scenario, kw, tmp_path):
    r = ev.run(scenario, **kw)
    for back in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r), copy.copy(r)):
        assert back is not r
        assert (back.scenario, back.digest, back.config, back.rows_total, len(back)) == (
            r.scenario, r.digest, r.config, r.rows_total, len(r))
        assert back.metrics == r.metrics and back.units == r.units and back.metadata == r.metadata
        assert np.array_equal(back.log_time_ns, r.log_time_ns)
        a, b = r.trace, back.trace
        assert list(a) == list(b)
        for k in a:
            assert np.array_equal(a[k].view(np.uint64), b[k].view(np.uint64)), k
    # What a worker sends back can be saved like the original.
    pickle.loads(pickle.dumps(r, protocol=pickle.HIGHEST_PROTOCOL)).save(tmp_path / "w")
    assert json.loads((tmp_path / "w" / "run.json").read_text())["digest"] == r.digest


def test_a_stepped_snapshot_pickles_too():
    sim = ev.Simulation(scenario={"t_end_s": 0.004})
    sim.step(50)
    r = sim.result()
    back = pickle.loads(pickle.dumps(r))
    assert back.digest == r.digest and back.rows_total == r.rows_total == 50


def test_a_damaged_pickle_is_refused_not_a_crash():
    r = ev.run("test1", scenario={"t_end_s": 0.002})
    fn, (state,) = r.__reduce__()
    for bad in (state[:-8], state[:20], b"", state[:8] + b"{}" + state[10:]):
        with pytest.raises(ev.EvtractionError, match="cannot unpickle"):
            fn(bad)


def test_dtnc_weights_accepts_a_path(tmp_path):
    short = {"scenario": {"t_end_s": 0.01}}
    path = REPO / "models" / "dtnc-raw.json"
    by_text = ev.run("test1", dtnc_weights=path.read_text(), **short)
    assert ev.run("test1", dtnc_weights=path, **short).digest == by_text.digest
    assert ev.run("test1", dtnc_weights=str(path), **short).digest == by_text.digest
    sim = ev.Simulation(dtnc_weights=path, **short)
    sim.run_to_end()
    assert sim.digest == by_text.digest
    with pytest.raises(ev.OutputError, match=r"cannot read weights document .*nope\.json: not found"):
        ev.run("test1", dtnc_weights=tmp_path / "nope.json", **short)
    with pytest.raises(ev.ConfigError):
        ev.run("test1", dtnc_weights=12, **short)


def test_save_into_an_unwritable_place_names_it(tmp_path):
    r = ev.run("test1", scenario={"t_end_s": 0.002})
    (tmp_path / "afile").write_text("")
    with pytest.raises(ev.OutputError, match="cannot create output directory .*afile"):
        r.save(tmp_path / "afile" / "out")
    r.save(tmp_path / "ok")
    names = sorted(p.name for p in (tmp_path / "ok").iterdir())
    assert names == ["config.toml", "metrics.json", "run.json", "trace.csv", "trace.mcap"]


def test_a_missing_config_names_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"cannot read config .*missing\.toml: not found") as e:
        ev.run("test1", tmp_path / "missing.toml")
    assert e.value.filename == str(tmp_path / "missing.toml")


def test_an_absurd_run_is_refused_before_it_starts_from_python_too():
    # 1 s at a 1 ns control period: 10^9 steps, over the default cap of 5·10^7.
    with pytest.raises(ev.ConfigError, match="limit on steps"):
        ev.run("test1", control={"control_period_s": 1e-9})
    with pytest.raises(ev.ConfigError, match="limit on steps"):
        ev.Simulation(control={"control_period_s": 1e-9})
    # A `limits` section sets the caps: the default 1 s Test 1 (50 000 steps) is refused at 10.
    with pytest.raises(ev.ConfigError, match="max_steps"):
        ev.Simulation(limits={"max_steps": 10})
    with pytest.raises(ev.ConfigError, match="limit on steps"):
        ev.VehicleSimulation(limits={"max_steps": 10})
    # A section that raises the caps is accepted and leaves the run itself unchanged.
    a = ev.run("test1", scenario={"t_end_s": 0.02, "window_pre_s": [0.005, 0.01], "window_post_s": [0.012, 0.02], "load_step_s": 0.011})
    b = ev.run("test1", scenario={"t_end_s": 0.02, "window_pre_s": [0.005, 0.01], "window_post_s": [0.012, 0.02], "load_step_s": 0.011}, limits={"max_steps": 10**8})
    assert a.digest == b.digest
