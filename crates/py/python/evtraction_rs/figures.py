"""The paper's result figures as PNGs (matplotlib, Agg backend).

Command line::

    python -m evtraction_rs.figures test1 [--out DIR] [--config FILE.toml] [--set KEY=VALUE ...]
    python -m evtraction_rs.figures test1 --from-mcap out/test1/trace.mcap [--out DIR]
    python -m evtraction_rs.figures test2 [--out DIR]          # Figs 12-14

``test1`` reproduces Fig. 11 (Test 1, spec motor-control §8.1): (a) speed with its reference,
(b) electromagnetic torque (true, reference, load), (c) stator flux magnitude (true, estimate,
reference), (d) the αβ flux circle, (e) αβ currents, (f) phase currents — full run and a zoom
window around the load step (0.38-0.42 s by default). It runs the scenario at decimation 1 (every
20 µs control sample) unless ``--set output.decimation=N`` says otherwise.

``--from-mcap FILE`` plots from a ``trace.mcap`` written by ``sim-cli`` or ``Result.to_mcap``
instead of running: the file is read back with the PyPI ``mcap`` package (one JSON message per
channel and row, each carrying ``t_s``), which proves that the log holds everything the figure
needs.

Library use: ``read_mcap(path)`` → dict of numpy arrays; ``plot_test1(data, out_dir)`` and
``plot_test2(data, out_dir)`` take a dict of arrays (``Result.trace`` or ``read_mcap``'s output)
and return the written paths.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

Data = Mapping[str, np.ndarray]

#: Default zoom window for the Test 1 current plots [s] (around the 0.4 s load step).
ZOOM_WINDOW_S = (0.38, 0.42)
_DPI = 120


# --------------------------------------------------------------------------------------------
# Reading a trace back from MCAP
# --------------------------------------------------------------------------------------------
def read_mcap(path: "str | Path") -> Dict[str, np.ndarray]:
    """Reads a ``trace.mcap`` (JSON messages per channel, each with ``t_s``) into column arrays.

    Every channel must hold the same number of messages (one per kept trace row); the columns of
    all channels are merged, ``t_s`` once. A message property is named by its field; the column
    name is the field on a single-instance topic (``/vehicle``, ``/motor`` of Test 1) and
    ``"<topic without the leading slash>.<field>"`` on an instanced topic ``/<name>/<instance>``
    (``motor/1.fz_n``), as in the engine's trace. Also returns, under the key ``"__channels__"``, a
    dict topic → message count (not an array; pop it before treating the result as data).
    """
    from mcap.reader import make_reader

    rows: Dict[str, List[Dict[str, float]]] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = [c.topic for c in summary.channels.values()] if summary is not None else []
        for topic in topics:
            rows[topic] = []
        for _schema, channel, message in reader.iter_messages(log_time_order=True):
            rows.setdefault(channel.topic, []).append(json.loads(message.data))
    counts = {t: len(r) for t, r in rows.items()}
    if len(set(counts.values())) > 1:
        raise ValueError(f"{path}: channels hold different numbers of rows: {counts}")
    out: Dict[str, Any] = {}
    for topic, msgs in rows.items():
        if not msgs:
            continue
        instanced = topic.count("/") > 1
        for field in msgs[0]:
            col = np.fromiter((m[field] for m in msgs), dtype=np.float64, count=len(msgs))
            name = f"{topic[1:]}.{field}" if instanced and field != "t_s" else field
            if name in out and name == "t_s":
                if not np.array_equal(out[name], col):
                    raise ValueError(f"{path}: t_s of {topic} differs from the other channels")
                continue
            out[name] = col
    out["__channels__"] = counts
    return out


# --------------------------------------------------------------------------------------------
# Plot helpers
# --------------------------------------------------------------------------------------------
def _has(data: Data, *names: str) -> bool:
    return all(n in data for n in names)


def _lines(ax, data: Data, t: np.ndarray, specs: Sequence[Tuple[str, str, dict]], mask=None) -> bool:
    drawn = False
    for name, label, style in specs:
        if name in data:
            y = data[name]
            ax.plot(t if mask is None else t[mask], y if mask is None else y[mask], label=label, **style)
            drawn = True
    return drawn


def _finish(ax, xlabel: str, ylabel: str, title: str, legend: bool = True) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small", framealpha=0.9)


def _save(fig, path: Path, written: List[Path]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    written.append(path)


def _zoom_window(data: Data) -> Tuple[float, float]:
    """0.38-0.42 s when the trace covers it; else ±0.02 s around the load step (or the end)."""
    t = data["t_s"]
    if t[0] <= ZOOM_WINDOW_S[0] and t[-1] >= ZOOM_WINDOW_S[1]:
        return ZOOM_WINDOW_S
    centre = t[-1] * 0.5
    if "load_torque_nm" in data:
        steps = np.flatnonzero(np.diff(data["load_torque_nm"]) != 0.0)
        if steps.size:
            centre = float(t[steps[0] + 1])
    half = min(0.02, 0.5 * (t[-1] - t[0]))
    lo = max(float(t[0]), centre - half)
    return lo, min(float(t[-1]), lo + 2 * half)


# --------------------------------------------------------------------------------------------
# Test 1 — Fig. 11
# --------------------------------------------------------------------------------------------
_T1_SPEED = [
    ("speed_est_rad_s", "observer estimate Ω̂", dict(color="C1", lw=0.8)),
    ("speed_mech_rad_s", "speed Ω", dict(color="C0", lw=1.2)),
    ("speed_ref_rad_s", "reference Ω*", dict(color="k", ls="--", lw=1.0)),
]
_T1_TORQUE = [
    ("torque_nm", "T_em (true)", dict(color="C0", lw=0.6)),
    ("torque_ref_nm", "T* (reference)", dict(color="C3", lw=0.8, alpha=0.8)),
    ("load_torque_nm", "T_L (load)", dict(color="k", ls="--", lw=1.2)),
]
_T1_FLUX = [  # the estimate first, under the true flux (they nearly coincide)
    ("flux_est_wb", "|ψ̂_s| (estimate)", dict(color="C1", lw=0.6)),
    ("flux_wb", "|ψ_s| (true)", dict(color="C0", lw=0.5, alpha=0.7)),
    ("flux_ref_wb", "ψ* (MTPA reference)", dict(color="k", ls="--", lw=1.2)),
]
_T1_IAB = [
    ("i_alpha_a", "i_sα", dict(color="C0", lw=0.7)),
    ("i_beta_a", "i_sβ", dict(color="C1", lw=0.7)),
]
_T1_IABC = [
    ("i_a_a", "i_a", dict(color="C0", lw=0.7)),
    ("i_b_a", "i_b", dict(color="C1", lw=0.7)),
    ("i_c_a", "i_c", dict(color="C2", lw=0.7)),
]


def plot_test1(
    data: Data,
    out_dir: "str | Path",
    zoom: Optional[Tuple[float, float]] = None,
    subtitle: Optional[str] = None,
) -> List[Path]:
    """Writes the panels of Fig. 11 (and an overview) as PNGs into ``out_dir``; returns the paths.

    ``data`` maps the Test 1 signal names (``t_s``, ``speed_mech_rad_s``, ``torque_nm``, ...) to
    equal-length arrays. ``zoom`` is the current-plot window [s] (default: around the load step);
    ``subtitle`` is appended to the overview's title (e.g. the controller and speed source).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(data["t_s"])
    z0, z1 = zoom if zoom is not None else _zoom_window(data)
    zmask = (t >= z0) & (t <= z1)
    written: List[Path] = []
    tl = "time t [s]"

    def speed(ax):
        _lines(ax, data, t, _T1_SPEED)
        _finish(ax, tl, "mechanical speed [rad/s]", "(a) speed")

    def torque(ax):
        _lines(ax, data, t, _T1_TORQUE)
        _finish(ax, tl, "torque [N·m]", "(b) electromagnetic torque")

    def flux(ax):
        _lines(ax, data, t, _T1_FLUX)
        if "flux_wb" in data:
            f = np.asarray(data["flux_wb"])
            steady = f[t >= min(0.05, 0.5 * t[-1])]
            if steady.size:
                lo, hi = np.percentile(steady, [0.5, 99.5])
                pad = max(0.25 * (hi - lo), 0.002)
                ax.set_ylim(min(lo - pad, 0.9 * float(np.median(steady))), hi + pad)
        _finish(ax, tl, "stator flux magnitude [Wb]", "(c) stator flux")

    def circle(ax):
        if _has(data, "psi_alpha_est_wb", "psi_beta_est_wb"):
            ax.plot(data["psi_alpha_est_wb"], data["psi_beta_est_wb"], lw=0.4, color="C1", label="estimate ψ̂_s")
        if _has(data, "psi_alpha_wb", "psi_beta_wb"):
            ax.plot(data["psi_alpha_wb"], data["psi_beta_wb"], lw=0.3, color="C0", alpha=0.7, label="true ψ_s")
        ax.set_aspect("equal", adjustable="datalim")
        _finish(ax, "ψ_sα [Wb]", "ψ_sβ [Wb]", "(d) αβ stator flux")

    def iab(ax, mask=None, title="(e) αβ stator currents"):
        _lines(ax, data, t, _T1_IAB, mask)
        _finish(ax, tl, "current [A]", title)

    def iabc(ax, mask=None, title="(f) phase currents"):
        _lines(ax, data, t, _T1_IABC, mask)
        _finish(ax, tl, "current [A]", title)

    zoom_title = f" — zoom {z0:.2f}-{z1:.2f} s"
    for name, draw, size in [
        ("fig11a_speed.png", speed, (7, 4)),
        ("fig11b_torque.png", torque, (7, 4)),
        ("fig11c_flux.png", flux, (7, 4)),
        ("fig11d_flux_circle.png", circle, (5.5, 5.5)),
    ]:
        fig, ax = plt.subplots(figsize=size)
        draw(ax)
        _save(fig, out / name, written)

    for name, draw, title in [
        ("fig11e_currents_alphabeta.png", iab, "(e) αβ stator currents"),
        ("fig11f_phase_currents.png", iabc, "(f) phase currents"),
    ]:
        fig, (a_full, a_zoom) = plt.subplots(2, 1, figsize=(8, 6.5))
        draw(a_full, None, title)
        a_full.axvspan(z0, z1, color="0.85", zorder=0)
        draw(a_zoom, zmask, title + zoom_title)
        _save(fig, out / name, written)

    fig, axes = plt.subplots(3, 2, figsize=(13, 11))
    speed(axes[0, 0])
    torque(axes[0, 1])
    flux(axes[1, 0])
    circle(axes[1, 1])
    iab(axes[2, 0], zmask, "(e) αβ stator currents" + zoom_title)
    iabc(axes[2, 1], zmask, "(f) phase currents" + zoom_title)
    fig.suptitle("Fig. 11 — Test 1" + (f" ({subtitle})" if subtitle else ""))
    _save(fig, out / "fig11_test1.png", written)
    return written


# --------------------------------------------------------------------------------------------
# Test 2 — Figs 12-14
# --------------------------------------------------------------------------------------------
_WHEELS = (1, 2, 3, 4)


def _per_wheel(field: str) -> List[Tuple[str, str, dict]]:
    """The column ``motor/N.<field>`` of each motor M1..M4."""
    return [(f"motor/{i}.{field}", f"M{i}", dict(lw=0.9, color=f"C{i - 1}")) for i in _WHEELS]


# (title, y label, [(column, label, style)], x column or None for time)
_T2_FIGS: Dict[str, List[Tuple[str, str, List[Tuple[str, str, dict]], Optional[str]]]] = {
    "fig12_test2.png": [
        ("(a) steering angle", "δ [rad]", [("steer_rad", "δ", dict(color="C0"))], None),
        ("(b) trajectory", "Y [m]", [("y_m", "path", dict(color="C0"))], "x_m"),
        ("(c) longitudinal velocity", "v_x [m/s]", [("vx_m_s", "v_x", dict(color="C0"))], None),
        ("(d) lateral velocity", "v_y [m/s]", [("vy_m_s", "v_y", dict(color="C0"))], None),
        ("(e) yaw rate", "r [rad/s]", [("yaw_rate_rad_s", "r", dict(color="C0"))], None),
    ],
    "fig13_test2.png": [
        ("(a) longitudinal acceleration", "a_x [m/s²]", [("ax_m_s2", "a_x", dict(color="C0"))], None),
        ("(b) lateral acceleration", "a_y [m/s²]", [("ay_m_s2", "a_y", dict(color="C0"))], None),
        ("(c) traction forces", "F_x [N]", _per_wheel("fx_n"), None),
        ("(d) lateral forces", "F_y [N]", _per_wheel("fy_n"), None),
        ("(e) normal forces", "F_z [N]", _per_wheel("fz_n"), None),
        ("(f) motor speeds", "Ω [rad/s]", _per_wheel("speed_mech_rad_s"), None),
    ],
    "fig14_test2.png": [
        ("(a) motor torques", "T_em [N·m]", _per_wheel("torque_nm"), None),
        ("(b) load torques", "T_L [N·m]", _per_wheel("load_torque_nm"), None),
        ("(c) α-axis currents", "i_sα [A]", _per_wheel("i_alpha_a"), None),
        ("(d) β-axis currents", "i_sβ [A]", _per_wheel("i_beta_a"), None),
        ("(e) α-axis fluxes", "ψ_sα [Wb]", _per_wheel("psi_alpha_wb"), None),
        ("(f) β-axis fluxes", "ψ_sβ [Wb]", _per_wheel("psi_beta_wb"), None),
    ],
}
_T2_TITLES = {
    "fig12_test2.png": "Fig. 12 — Test 2: steering, trajectory, velocities, yaw rate",
    "fig13_test2.png": "Fig. 13 — Test 2: accelerations, tyre forces, motor speeds",
    "fig14_test2.png": "Fig. 14 — Test 2: motor torques, load torques, αβ currents, αβ fluxes",
}


def plot_test2(data: Data, out_dir: "str | Path") -> List[Path]:
    """Writes Figs 12-14 (one PNG each, a panel per quantity) into ``out_dir``.

    A panel whose columns are all missing from ``data`` is left out; a figure with no panel is not
    written. Returns the written paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(data["t_s"])
    written: List[Path] = []
    for fname, panels in _T2_FIGS.items():
        present = [p for p in panels if any(c in data for c, _, _ in p[2]) and (p[3] is None or p[3] in data)]
        if not present:
            continue
        ncols = 2
        nrows = (len(present) + 1) // 2
        fig, axes = plt.subplots(nrows, ncols, figsize=(13, 3.6 * nrows), squeeze=False)
        for ax, (title, ylabel, specs, xcol) in zip(axes.flat, present):
            if xcol is None:
                _lines(ax, data, t, specs)
                _finish(ax, "time t [s]", ylabel, title, legend=len(specs) > 1)
            else:
                _lines(ax, data, np.asarray(data[xcol]), specs)
                ax.set_aspect("equal", adjustable="datalim")
                _finish(ax, "X [m]", ylabel, title, legend=False)
        for ax in list(axes.flat)[len(present):]:
            ax.set_visible(False)
        fig.suptitle(_T2_TITLES[fname])
        _save(fig, out / fname, written)
    return written


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------
def _parse_value(text: str) -> Any:
    """A ``--set`` value in TOML syntax (numbers, booleans, arrays, strings); bare words are strings."""
    try:
        import tomllib  # Python ≥ 3.11

        return tomllib.loads(f"v = {text}")["v"]
    except Exception:  # noqa: BLE001 - fall back to JSON, then to a plain string
        try:
            return json.loads(text)
        except ValueError:
            return text


def _overrides(pairs: Iterable[str]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for p in pairs:
        if "=" not in p:
            raise SystemExit(f"--set expects KEY=VALUE, got {p!r}")
        k, v = p.split("=", 1)
        out[k.strip()] = _parse_value(v.strip())
    return out


def _run(scenario: str, args: argparse.Namespace, defaults: Dict[str, Any]):
    import evtraction_rs as ev

    overrides = dict(defaults)
    overrides.update(_overrides(args.set))
    result = ev.run(scenario, args.config, **overrides)
    if args.write_trace:
        result.save(args.out)
    print(f"{scenario}: {len(result)} rows, trace_sha256 {result.digest}")
    m = result.metrics
    parts = [f"{k.replace('_', ' ')} {m[k]}" for k in ("controller", "speed_source") if k in m]
    return dict(result.trace), ", ".join(parts) or None


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``python -m evtraction_rs.figures``; returns the exit code."""
    ap = argparse.ArgumentParser(
        prog="python -m evtraction_rs.figures",
        description="Reproduce the paper's result figures as PNGs (Test 1: Fig. 11; Test 2: Figs 12-14).",
    )
    ap.add_argument("scenario", choices=["test1", "test2"], help="which test's figures")
    ap.add_argument("--out", type=Path, default=None, help="output directory (default out/figures/SCENARIO)")
    ap.add_argument("--from-mcap", type=Path, default=None, metavar="FILE",
                    help="plot from a trace.mcap instead of running the scenario")
    ap.add_argument("--config", type=Path, default=None, metavar="FILE.toml", help="scenario config file")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config field, e.g. --set control.torque_band_nm=0.25 (repeatable)")
    ap.add_argument("--write-trace", action="store_true",
                    help="also write metrics.json, trace.csv and trace.mcap of the run into --out")
    args = ap.parse_args(argv)
    if args.out is None:
        args.out = Path("out") / "figures" / args.scenario

    subtitle = None
    if args.from_mcap is not None:
        data = read_mcap(args.from_mcap)
        subtitle = f"from {args.from_mcap.name}"
        counts = data.pop("__channels__")
        print(f"read {args.from_mcap}: " + ", ".join(f"{t} {n} rows" for t, n in counts.items()))
    elif args.scenario == "test1":
        data, subtitle = _run("test1", args, {"output.decimation": 1})
    else:
        import evtraction_rs as ev

        if "test2" not in ev.SCENARIOS:
            print("error: test2 is not available yet (this engine build knows only: "
                  + ", ".join(ev.SCENARIOS) + ")", file=sys.stderr)
            return 2
        data, _ = _run("test2", args, {})

    if "t_s" not in data:
        print("error: the trace has no t_s column", file=sys.stderr)
        return 2
    if args.scenario == "test1":
        paths = plot_test1(data, args.out, subtitle=subtitle)
    else:
        paths = plot_test2(data, args.out)
    for p in paths:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
