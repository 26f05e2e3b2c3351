"""Figures: Fig. 11 from a run and from the MCAP read back (PNG, PDF, SVG); Test 2 figures."""

import numpy as np
from matplotlib.figure import Figure
import pytest

import evtraction_rs as ev
from evtraction_rs import figures

PNG = b"\x89PNG\r\n\x1a\n"
FIG11 = [
    "fig11a_speed.png",
    "fig11b_torque.png",
    "fig11c_flux.png",
    "fig11d_flux_circle.png",
    "fig11e_currents_alphabeta.png",
    "fig11f_phase_currents.png",
    "fig11_test1.png",
]


def _assert_pngs(directory, names):
    for n in names:
        p = directory / n
        assert p.is_file(), p
        data = p.read_bytes()
        assert data[:8] == PNG and len(data) > 10_000, p


def _set_args(short):
    args = []
    for k, v in short["scenario"].items():
        args += ["--set", f"scenario.{k}={v}"]
    return args


def test_mcap_read_back_is_complete(tmp_path, short):
    r = ev.run("test1", **short)
    r.to_mcap(tmp_path / "trace.mcap")
    data = figures.read_mcap(tmp_path / "trace.mcap")
    counts = data.pop("__channels__")
    assert set(counts) == set(r.topics.values())
    assert all(n == len(r) for n in counts.values())
    assert set(data) == set(r.trace)
    for name, a in r.trace.items():
        np.testing.assert_array_equal(data[name], a, err_msg=name)


def test_fig11_from_run_and_from_mcap(tmp_path, short):
    out = tmp_path / "run"
    assert figures.main(["test1", "--out", str(out), "--write-trace", *_set_args(short)]) == 0
    _assert_pngs(out, FIG11)
    assert (out / "trace.mcap").is_file()
    again = tmp_path / "mcap"
    assert figures.main(["test1", "--from-mcap", str(out / "trace.mcap"), "--out", str(again)]) == 0
    _assert_pngs(again, FIG11)


def test_plot_test1_with_explicit_zoom(tmp_path, short):
    r = ev.run("test1", output={"decimation": 1}, **short)
    paths = figures.plot_test1(r.trace, tmp_path, zoom=(0.06, 0.08))
    assert [p.name for p in paths] == FIG11


def test_test2_figures_or_clear_error(tmp_path, capsys):
    if "test2" in ev.SCENARIOS:
        assert figures.main(["test2", "--out", str(tmp_path), "--set", "scenario.t_end_s=0.5"]) == 0
        _assert_pngs(tmp_path, ["fig12_test2.png", "fig13_test2.png", "fig14_test2.png"])
    else:
        assert figures.main(["test2", "--out", str(tmp_path)]) == 2
        assert "test2 is not available yet" in capsys.readouterr().err


def test_test2_unavailable_message(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(ev, "SCENARIOS", tuple(s for s in ev.SCENARIOS if s != "test2"))
    assert figures.main(["test2", "--out", str(tmp_path)]) == 2
    assert "test2 is not available yet" in capsys.readouterr().err


def test_test2_panels_skip_missing_columns(tmp_path):
    t = np.linspace(0.0, 1.0, 101)
    data = {"t_s": t, "steer_rad": 0.05 * t, "vx_m_s": 2.0 * t, "motor/1.torque_nm": t, "motor/3.torque_nm": -t}
    paths = figures.plot_test2(data, tmp_path)
    assert [p.name for p in paths] == ["fig12_test2.png", "fig14_test2.png"]
    _assert_pngs(tmp_path, ["fig12_test2.png", "fig14_test2.png"])


def test_unknown_set_syntax_is_rejected():
    with pytest.raises(SystemExit):
        figures.main(["test1", "--set", "no_equals_sign"])


def test_test2_mcap_read_back_names_instanced_columns(tmp_path):
    if "test2" not in ev.SCENARIOS:
        pytest.skip("engine build without test2")
    r = ev.run("test2", scenario={"t_end_s": 0.01})
    p = tmp_path / "trace.mcap"
    r.to_mcap(p)
    data = figures.read_mcap(p)
    counts = data.pop("__channels__")
    assert set(counts) == {"/vehicle", "/motor/1", "/motor/2", "/motor/3", "/motor/4", "/inverter/a", "/inverter/b"}
    assert set(data) == set(r.trace)
    assert {"motor/1.i_alpha_a", "motor/4.psi_beta_wb", "inverter/a.master", "yaw_rate_rad_s"} <= set(data)
    for name, a in r.trace.items():
        np.testing.assert_array_equal(data[name], a, err_msg=name)


def test_vector_figures_for_papers(tmp_path, short):
    r = ev.run("test1", **short)
    for fmt, magic in [("pdf", b"%PDF-"), ("svg", b"<?xml")]:
        figs = figures.plot_test1(r.trace, tmp_path / fmt, fmt=fmt)
        assert [p.name for p in figs] == [n.replace(".png", f".{fmt}") for n in FIG11]
        for path, fig in figs.items():
            assert path.read_bytes()[:5] == magic, path
            assert isinstance(fig, Figure) and fig.axes
    again = figures.plot_test1(r.trace, tmp_path / "again", fmt="svg")
    assert all(p.read_bytes() == (tmp_path / "svg" / p.name).read_bytes() for p in again), "not reproducible"


def test_cli_format_and_dpi(tmp_path):
    r = ev.run("test2", scenario={"t_end_s": 0.02})
    r.to_mcap(tmp_path / "trace.mcap")
    out = tmp_path / "pdf"
    assert figures.main(["test2", "--from-mcap", str(tmp_path / "trace.mcap"), "--out", str(out),
                         "--format", "pdf", "--dpi", "50"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["fig12_test2.pdf", "fig13_test2.pdf", "fig14_test2.pdf"]
    t = np.linspace(0.0, 1.0, 101)
    data = {"t_s": t, "steer_rad": 0.05 * t}
    lo = figures.plot_test2(data, tmp_path / "lo", dpi=40)
    hi = figures.plot_test2(data, tmp_path / "hi", dpi=120)
    assert next(iter(hi)).stat().st_size > next(iter(lo)).stat().st_size


def test_figures_without_files_and_bad_format(tmp_path):
    t = np.linspace(0.0, 1.0, 101)
    data = {"t_s": t, **{f"motor/{i}.torque_nm": t * i for i in range(1, 5)}}
    figs = figures.plot_test2(data)
    assert [p.name for p in figs] == ["fig14_test2.png"] and not list(tmp_path.iterdir())
    fig = figs[next(iter(figs))]
    assert [a.get_title() for a in fig.axes if a.get_visible()] == [
        "(a) motor torques — right (inverter a)",
        "(a) motor torques — left (inverter b)",
    ]
    with pytest.raises(ValueError, match="fmt"):
        figures.plot_test2(data, tmp_path, fmt="jpg")
