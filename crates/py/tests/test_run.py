"""`run()` and `Result`: arrays, units, metrics, digests (against the CLI), writers, GIL."""

import json
import subprocess
import threading

import numpy as np
import pytest

import evtraction_rs as ev
from conftest import SHORT_CLI

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None


def test_scenarios_are_the_engines():
    assert "test1" in ev.SCENARIOS and "open-loop" in ev.SCENARIOS
    assert ev.scenarios() == list(ev.SCENARIOS)
    assert isinstance(ev.__version__, str)


def test_trace_arrays_shapes_dtypes_units():
    r = ev.run("test1")
    tr = r.trace
    # 1.0 s at T_s = 20 µs = 50 000 rows in the digest, every 10th kept.
    assert r.rows_total == 50_000
    assert len(r) == 5_000
    assert set(tr) == set(r.units) == set(r.topics)
    for name, a in tr.items():
        assert isinstance(a, np.ndarray), name
        assert a.dtype == np.float64 and a.shape == (5_000,), name
        assert not a.flags.writeable, name
    u = r.units
    assert u["t_s"] == "s"
    assert u["speed_mech_rad_s"] == u["speed_ref_rad_s"] == "rad/s"
    assert u["torque_nm"] == u["load_torque_nm"] == "N*m"
    assert u["flux_wb"] == u["psi_alpha_wb"] == "Wb"
    assert u["i_a_a"] == u["i_alpha_a"] == "A"
    assert {"/motor", "/control", "/inverter"} <= set(r.topics.values())
    t = tr["t_s"]
    assert t[0] == 0.0 and t[1] == pytest.approx(200e-6)
    ns = r.log_time_ns
    assert ns.dtype == np.uint64 and ns.shape == t.shape
    assert np.allclose(ns * 1e-9, t, atol=1e-12)
    # Physics sanity only (the engine's own tests prove it): the speed reaches 400 rad/s.
    assert tr["speed_mech_rad_s"][-1] == pytest.approx(400.0, abs=2.0)
    # A copy of the dict each time, the same read-only arrays.
    tr["speed_mech_rad_s"] = None
    assert isinstance(r.trace["speed_mech_rad_s"], np.ndarray)


def test_metrics_dict():
    r = ev.run("test1")
    m = r.metrics
    assert m["scenario"] == "test1"
    assert m["trace_sha256"] == r.digest and len(r.digest) == 64
    assert {"speed", "windows"} <= set(m)
    assert {"pre", "post"} <= set(m["windows"])
    # Load 20 N·m plus viscous friction f·Ω = 0.005 · 400 = 2 N·m.
    assert m["windows"]["post"]["torque_mean_nm"] == pytest.approx(22.0, abs=1.0)
    assert "Result" in repr(r)


def test_digest_equals_cli(sim_cli, tmp_path, short):
    out = tmp_path / "cli"
    args = [str(sim_cli), "test1", "--out", str(out)]
    for s in SHORT_CLI:
        args += ["--set", s]
    p = subprocess.run(args, capture_output=True, text=True, check=True)
    cli = json.loads((out / "metrics.json").read_text())
    r = ev.run("test1", **short)
    assert r.digest == cli["trace_sha256"]
    assert f"trace_sha256 {r.digest}" in p.stdout
    assert r.metrics == cli
    # The CSV the CLI wrote holds exactly the kept rows Python sees.
    header = (out / "trace.csv").read_text().splitlines()[0].split(",")
    rows = np.loadtxt(out / "trace.csv", delimiter=",", skiprows=1)
    assert header == list(r.trace)
    for i, name in enumerate(header):
        np.testing.assert_array_equal(rows[:, i], r.trace[name], err_msg=name)


def test_full_test1_digest_equals_cli(sim_cli, tmp_path):
    subprocess.run([str(sim_cli), "test1", "--out", str(tmp_path)], capture_output=True, check=True)
    cli = json.loads((tmp_path / "metrics.json").read_text())
    assert ev.run("test1").digest == cli["trace_sha256"]


def test_same_config_twice_same_digest(short):
    a = ev.run("test1", **short)
    b = ev.run("test1", **short)
    assert a.digest == b.digest
    for k in a.trace:
        np.testing.assert_array_equal(a.trace[k], b.trace[k])
    short["scenario"]["load_final_nm"] = 18.0
    c = ev.run("test1", **short)
    assert c.digest != a.digest


def test_config_forms_are_equivalent(tmp_path, short):
    want = ev.config("test1", {"control": {"torque_band_nm": 0.3}, **short})
    assert ev.config("test1", control={"torque_band_nm": 0.3}, **short) == want
    assert ev.config("test1", control__torque_band_nm=0.3, **short) == want
    assert ev.config("test1", **{"control.torque_band_nm": 0.3}, **short) == want
    # TOML file path (str or PathLike), overrides on top of it.
    f = tmp_path / "c.toml"
    f.write_text("[control]\ntorque_band_nm = 0.3\n")
    assert ev.config("test1", f, **short) == want
    assert ev.config("test1", str(f), **short) == want
    assert ev.config("test1", config=f, **short) == want
    # Integers are accepted for float fields; None restores the default.
    assert ev.config("test1", f, control__torque_band_nm=None, **short) == ev.config("test1", **short)
    assert "t_end_s = 1.0" in ev.config("test1", scenario__t_end_s=1)
    # numpy scalars and arrays are values too.
    assert ev.config("test1", scenario__t_end_s=np.float64(0.1), scenario__window_pre_s=np.array([0.05, 0.06]),
                     scenario__window_post_s=[0.08, 0.1], scenario__load_step_s=0.07) == ev.config("test1", **short)
    # Presets expand.
    assert "i_max_a = 100.0" in ev.config("test1", motor={"preset": "table1_stated"})


@pytest.mark.skipif(tomllib is None, reason="tomllib needs Python 3.11")
def test_effective_config_is_complete_toml():
    c = tomllib.loads(ev.config("test1", control={"torque_band_nm": 0.25}))
    assert c["control"]["torque_band_nm"] == 0.25
    assert {"motor", "mechanics", "inverter", "control", "scenario", "output"} <= set(c)
    assert c["output"]["decimation"] == 10


def test_open_loop():
    r = ev.run("open-loop", speed_mech_rad_s=200.0, t_end_s=5e-3, dt_s=5e-5)
    assert list(r.trace) == ["t_s", "id_a", "iq_a", "torque_nm"]
    assert r.units["torque_nm"] == "N*m"
    assert len(r) == r.metrics["rows"] > 0
    assert r.trace["id_a"][0] == 0.0 and r.trace["iq_a"][0] == 0.0


def test_writers(tmp_path, short):
    r = ev.run("test1", **short)
    r.to_csv(tmp_path / "t.csv")
    r.to_json(tmp_path / "m.json")
    r.to_mcap(str(tmp_path / "t.mcap"))
    r.save(tmp_path / "all")
    assert json.loads((tmp_path / "m.json").read_text()) == r.metrics
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0].split(",") == list(r.trace) and len(lines) == len(r) + 1
    assert (tmp_path / "t.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert sorted(p.name for p in (tmp_path / "all").iterdir()) == ["config.toml", "metrics.json", "run.json", "trace.csv", "trace.mcap"]


def test_run_releases_the_gil():
    done = threading.Event()
    box = {}

    def work():
        try:
            box["r"] = ev.run("test1", scenario={"t_end_s": 2.0})
        finally:
            done.set()

    th = threading.Thread(target=work)
    th.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
    th.join()
    assert box["r"].rows_total == 100_000
    # With the GIL held for the whole run this loop could not run while the engine works.
    assert ticks > 1_000
