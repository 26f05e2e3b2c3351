"""Every error path raises a typed exception under `EvtractionError`, naming the field."""

import pytest

import evtraction_rs as ev


def test_hierarchy():
    assert issubclass(ev.ConfigError, ev.EvtractionError) and issubclass(ev.ConfigError, ValueError)
    assert issubclass(ev.UnknownScenarioError, ev.EvtractionError) and issubclass(ev.UnknownScenarioError, ValueError)
    assert issubclass(ev.DivergenceError, ev.EvtractionError) and issubclass(ev.DivergenceError, RuntimeError)
    assert issubclass(ev.OutputError, ev.EvtractionError) and issubclass(ev.OutputError, OSError)
    assert issubclass(ev.InternalError, ev.EvtractionError) and issubclass(ev.InternalError, RuntimeError)
    for cls in (ev.EvtractionError, ev.ConfigError, ev.DivergenceError):
        assert cls.__module__ == "evtraction_rs" and cls.__doc__


@pytest.mark.parametrize("entry", [ev.run, ev.config])
@pytest.mark.parametrize(
    "overrides, field, words",
    [
        ({"motor": {"ld_h": -1e-3}}, "motor.ld_h", "> 0"),
        ({"motor__rs_ohm": float("nan")}, "motor.rs_ohm", "NaN"),
        ({"control.control_period_s": 2e-3}, "control.control_period_s", "1e-3"),
        ({"inverter": {"v_dc_v": 0.0}}, "inverter.v_dc_v", "> 0"),
        ({"scenario": {"t_end_s": float("inf")}}, "scenario.t_end_s", "finite"),
        ({"output__decimation": 0}, "output.decimation", ">= 1"),
        ({"motor": {"bogus": 1}}, "motor.bogus", "unknown field"),
        ({"bogus_section": {"x": 1}}, "bogus_section", "unknown field"),
        ({"scenario": {"t_end_s": "long"}}, "scenario.t_end_s", "invalid type"),
        ({"motor": {"preset": "nope"}}, "motor.preset", "unknown preset"),
        ({"control__flux_estimator": {"kind": "hybrid"}}, "control.flux_estimator.corner_rad_s", "missing field"),
    ],
)
def test_config_errors_name_the_field(entry, overrides, field, words):
    with pytest.raises(ev.ConfigError) as e:
        entry("test1", **overrides)
    assert e.value.field == field, str(e.value)
    assert words in str(e.value)
    assert isinstance(e.value, ValueError) and isinstance(e.value, ev.EvtractionError)


def test_simulation_config_errors():
    with pytest.raises(ev.ConfigError) as e:
        ev.Simulation(mechanics={"inertia_kgm2": -1.0})
    assert e.value.field == "mechanics.inertia_kgm2"
    with pytest.raises(ev.ConfigError, match="unknown field"):
        ev.Simulation(control={"torque_band": 0.3})


def test_unknown_scenario():
    for entry in (ev.run, ev.config):
        with pytest.raises(ev.UnknownScenarioError) as e:
            entry("test9")
        assert e.value.scenario == "test9"
        assert "test1" in str(e.value)
        assert isinstance(e.value, ValueError)


def test_divergence():
    with pytest.raises(ev.DivergenceError) as e:
        ev.run("test1", scenario={"load_initial_nm": 5000.0})
    err = e.value
    assert err.t_s > 0.0 and err.step > 0 and err.detail
    assert "diverged" in str(err) and f"{err.t_s:.6f}" in str(err)
    assert isinstance(err, RuntimeError) and isinstance(err, ev.EvtractionError)


def test_bad_values_and_sources(tmp_path):
    with pytest.raises(ev.ConfigError) as e:
        ev.config("test1", control__torque_band_nm=object())
    assert e.value.field == "control.torque_band_nm"
    with pytest.raises(ev.ConfigError):
        ev.config("test1", {"scenario": {"window_pre_s": [0.1, None]}})
    with pytest.raises(ev.ConfigError):
        ev.config("test1", control__=1.0)
    with pytest.raises(ev.ConfigError):
        ev.config("test1", {1: 2})
    with pytest.raises(ev.ConfigError):
        ev.config("test1", scenario__speed_ref_rad_s=2**70)
    with pytest.raises(TypeError):
        ev.config("test1", 42)
    with pytest.raises(FileNotFoundError):
        ev.config("test1", tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[control\n")
    with pytest.raises(ev.ConfigError, match="bad.toml"):
        ev.config("test1", bad)


def test_output_errors(tmp_path, short):
    r = ev.run("test1", **short)
    missing = tmp_path / "no" / "such" / "dir" / "t.csv"
    for write in (r.to_csv, r.to_json, r.to_mcap):
        with pytest.raises(ev.OutputError) as e:
            write(missing)
        assert isinstance(e.value, OSError)
