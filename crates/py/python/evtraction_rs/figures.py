"""The paper's result figures (matplotlib): Fig. 11 for Test 1, Figs 12-14 for Test 2.

Command line::

    python -m evtraction_rs.figures test1 [--out DIR] [--format png|pdf|svg] [--dpi N]
                                          [--config FILE.toml] [--set KEY=VALUE ...] [--write-trace]
    python -m evtraction_rs.figures test1 --from-mcap out/test1/trace.mcap [--out DIR]
    python -m evtraction_rs.figures test2 [--out DIR] [--format pdf]   # Figs 12-14

``test1`` reproduces Fig. 11 (Test 1, spec motor-control §8.1): (a) speed with its reference and
the observer's estimate, (b) electromagnetic torque (true, reference on top, load), (c) stator
flux magnitude (true, estimate, MTPA reference), (d) the αβ flux circle, (e) αβ currents and
(f) phase currents — full run and a zoom window around the load step (0.38-0.42 s by default) —
plus an overview ``fig11_test1``. It runs the scenario at decimation 1 (every 20 µs control
sample) unless ``--set output.decimation=N`` says otherwise.

``test2`` reproduces Figs 12-14 (Test 2, spec vehicle §6.4): steering, trajectory, velocities and
yaw rate; accelerations, tyre forces, normal loads and motor speeds; motor and load torques, αβ
currents and fluxes. Quantities of the four motors are drawn per side (right: M1 front, M2 rear on
inverter a; left: M3 front, M4 rear on inverter b), one panel per side, each motor as its bin
mean over a translucent min–max band, so no motor hides another.

``--from-mcap FILE`` plots from a ``trace.mcap`` written by ``sim-cli`` or ``Result.to_mcap``
instead of running: the file is read back with the PyPI ``mcap`` package (one JSON message per
channel and row, each carrying ``t_s``), which proves that the log holds everything the figure
needs. ``--format`` picks PNG (default), PDF or SVG (vector, for papers); ``--dpi`` the raster
resolution (default 120).

Library use: ``read_mcap(path)`` → dict of numpy arrays; ``plot_test1(data, out_dir)`` and
``plot_test2(data, out_dir)`` take a dict of arrays (``Result.trace`` or ``read_mcap``'s output),
write the figures when ``out_dir`` is given and return a dict path → ``matplotlib.figure.Figure``
(not registered with pyplot, so nothing needs closing; a notebook shows them inline).

>>> import numpy as np
>>> t = np.linspace(0.0, 1.0, 11)
>>> figs = plot_test2({"t_s": t, "steer_rad": 0.05 * t, "motor/1.torque_nm": t})
>>> sorted(p.name for p in figs)
['fig12_test2.png', 'fig14_test2.png']
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import matplotlib
import numpy as np
from matplotlib.figure import Figure

Data = Mapping[str, np.ndarray]
#: What ``plot_test1``/``plot_test2`` return: the file path (or bare file name) → the figure.
Figures = Dict[Path, Figure]

#: Default zoom window for the Test 1 current plots [s] (around the 0.4 s load step).
ZOOM_WINDOW_S = (0.38, 0.42)
#: Span of the Fig. 11d flux circle, the end of the run [s].
CIRCLE_S = 0.01
#: Output formats of ``--format`` and ``fmt=``.
FORMATS = ("png", "pdf", "svg")
DEFAULT_DPI = 120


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


Spec = Tuple[str, str, dict]


def _lines(ax, data: Data, t: np.ndarray, specs: Sequence[Spec], mask=None) -> bool:
    drawn = False
    for name, label, style in specs:
        if name in data:
            y = np.asarray(data[name])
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


class _Writer:
    """Collects figures, writing each as ``out_dir/<stem>.<fmt>`` when ``out_dir`` is given."""

    def __init__(self, out_dir: "str | Path | None", fmt: str, dpi: int):
        if fmt not in FORMATS:
            raise ValueError(f"fmt must be one of {FORMATS}, got {fmt!r}")
        self.out = None if out_dir is None else Path(out_dir)
        if self.out is not None:
            self.out.mkdir(parents=True, exist_ok=True)
        self.fmt, self.dpi = fmt, dpi
        self.figures: Figures = {}

    def add(self, stem: str, fig: Figure) -> None:
        # Tight layout below the suptitle (0.45 in kept for it), so no panel title runs into it.
        top = 1.0 - 0.45 / fig.get_figheight() if fig.get_suptitle() else 1.0
        fig.tight_layout(rect=(0.0, 0.0, 1.0, top))
        name = f"{stem}.{self.fmt}"
        path = Path(name) if self.out is None else self.out / name
        if self.out is not None:
            # Fixed metadata and SVG ids: the same trace gives the same file bytes.
            meta = {"png": {"Software": None}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}
            with matplotlib.rc_context({"svg.hashsalt": "evtraction"}):
                fig.savefig(path, dpi=self.dpi, format=self.fmt, metadata=meta[self.fmt])
        self.figures[path] = fig


def _figure(size: Tuple[float, float]) -> Figure:
    """A figure (laid out by ``_Writer.add``)."""
    return Figure(figsize=size)


#: Bins of a min–max envelope (see ``_envelope``).
ENVELOPE_BINS = 600


def _envelope(ax, data: Data, t: np.ndarray, specs: Sequence[Spec]) -> None:
    """Each signal as its bin mean (line) over a light min–max band, in ``ENVELOPE_BINS`` bins.

    Two nearly equal, noisy signals (the two motors of a side) stay distinguishable: the bands
    overlap translucently and the mean lines keep their own colour and dash. Short signals are
    drawn as they are."""
    for name, label, style in specs:
        if name not in data:
            continue
        y = np.asarray(data[name])
        k = len(y) // ENVELOPE_BINS
        if k < 2:
            ax.plot(t, y, label=label, **style)
            continue
        n = k * ENVELOPE_BINS
        yb = y[:n].reshape(ENVELOPE_BINS, k)
        tb = t[:n].reshape(ENVELOPE_BINS, k).mean(axis=1)
        ax.fill_between(tb, yb.min(axis=1), yb.max(axis=1), color=style.get("color"), alpha=0.18, lw=0)
        ax.plot(tb, yb.mean(axis=1), label=f"{label} (mean, band min–max)", **style)


def save_small(fig: Figure, path: "str | Path", dpi: int = 60, colors: int = 64) -> Path:
    """Writes ``fig`` as a small PNG (``dpi``, a palette of ``colors``) for docs; returns the path."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    buf.seek(0)
    Image.open(buf).convert("RGB").quantize(colors=colors).save(path, optimize=True)
    return path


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
# Draw order: the ripple bands first and light, the references last and on top (zorder), so a
# reference is never hidden under a 20 µs torque or flux band; estimate and true value have
# different colours and line styles.
_T1_SPEED = [
    ("speed_mech_rad_s", "speed Ω", dict(color="C0", lw=1.6, zorder=2)),
    ("speed_est_rad_s", "observer estimate Ω̂", dict(color="C3", lw=0.9, ls="--", zorder=3)),
    ("speed_ref_rad_s", "reference Ω*", dict(color="k", ls=":", lw=1.2, zorder=4)),
]
_T1_TORQUE = [
    ("torque_nm", "T_em (true)", dict(color="C0", lw=0.5, alpha=0.45, zorder=1)),
    ("torque_ref_nm", "T* (reference)", dict(color="C3", lw=1.1, zorder=3)),
    ("load_torque_nm", "T_L (load)", dict(color="k", ls="--", lw=1.3, zorder=4)),
]
_T1_FLUX = [  # true and estimate as envelopes (bin mean over a min–max band), then the reference
    ("flux_wb", "|ψ_s| (true)", dict(color="C0", lw=1.4, zorder=2)),
    ("flux_est_wb", "|ψ̂_s| (estimate)", dict(color="C3", lw=0.9, ls="--", zorder=3)),
    ("flux_ref_wb", "ψ* (MTPA reference)", dict(color="k", lw=1.3, zorder=4)),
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
    out_dir: "str | Path | None" = None,
    zoom: Optional[Tuple[float, float]] = None,
    subtitle: Optional[str] = None,
    *,
    fmt: str = "png",
    dpi: int = DEFAULT_DPI,
) -> Figures:
    """The panels of Fig. 11 and an overview; returns file path → Figure (written if ``out_dir``).

    ``data`` maps the Test 1 signal names (``t_s``, ``speed_mech_rad_s``, ``torque_nm``, ...) to
    equal-length arrays. ``zoom`` is the current-plot window [s] (default: around the load step);
    ``subtitle`` is appended to the overview's title (e.g. the controller and speed source);
    ``fmt`` is ``png``, ``pdf`` or ``svg``; ``dpi`` the raster resolution.
    """
    w = _Writer(out_dir, fmt, dpi)
    t = np.asarray(data["t_s"])
    z0, z1 = zoom if zoom is not None else _zoom_window(data)
    zmask = (t >= z0) & (t <= z1)
    tl = "time t [s]"

    def speed(ax):
        _lines(ax, data, t, _T1_SPEED)
        _finish(ax, tl, "mechanical speed [rad/s]", "(a) speed")

    def torque(ax):
        _lines(ax, data, t, _T1_TORQUE)
        _finish(ax, tl, "torque [N·m]", "(b) electromagnetic torque")

    def flux(ax):
        _envelope(ax, data, t, _T1_FLUX[:2])
        _lines(ax, data, t, _T1_FLUX[2:])
        if "flux_wb" in data:
            f = np.asarray(data["flux_wb"])
            steady = f[t >= min(0.05, 0.5 * t[-1])]
            if steady.size:
                lo, hi = np.percentile(steady, [0.5, 99.5])
                pad = max(0.25 * (hi - lo), 0.002)
                ax.set_ylim(min(lo - pad, 0.9 * float(np.median(steady))), hi + pad)
        _finish(ax, tl, "stator flux magnitude [Wb]", "(c) stator flux")

    # The flux circle over the last CIRCLE_S of the run: a few electrical revolutions, so the true
    # locus and the estimate stay two distinct lines instead of one ring of ripple.
    last = t >= t[-1] - CIRCLE_S

    def circle(ax):
        for a, b, label, style in [
            ("psi_alpha_wb", "psi_beta_wb", "true ψ_s", dict(lw=1.6, color="C0", alpha=0.6, zorder=1)),
            ("psi_alpha_est_wb", "psi_beta_est_wb", "estimate ψ̂_s", dict(lw=0.9, color="C3", ls="--", zorder=2)),
        ]:
            if _has(data, a, b):
                ax.plot(np.asarray(data[a])[last], np.asarray(data[b])[last], label=label, **style)
        ax.set_aspect("equal", adjustable="datalim")
        _finish(ax, "ψ_sα [Wb]", "ψ_sβ [Wb]", f"(d) αβ stator flux — last {1e3 * CIRCLE_S:.0f} ms")

    def iab(ax, mask=None, title="(e) αβ stator currents"):
        _lines(ax, data, t, _T1_IAB, mask)
        _finish(ax, tl, "current [A]", title)

    def iabc(ax, mask=None, title="(f) phase currents"):
        _lines(ax, data, t, _T1_IABC, mask)
        _finish(ax, tl, "current [A]", title)

    zoom_title = f" — zoom {z0:.2f}-{z1:.2f} s"
    for stem, draw, size in [
        ("fig11a_speed", speed, (7, 4)),
        ("fig11b_torque", torque, (7, 4)),
        ("fig11c_flux", flux, (7, 4)),
        ("fig11d_flux_circle", circle, (5.5, 5.5)),
    ]:
        fig = _figure(size)
        draw(fig.subplots())
        w.add(stem, fig)

    for stem, draw, title in [
        ("fig11e_currents_alphabeta", iab, "(e) αβ stator currents"),
        ("fig11f_phase_currents", iabc, "(f) phase currents"),
    ]:
        fig = _figure((8, 6.5))
        a_full, a_zoom = fig.subplots(2, 1)
        draw(a_full, None, title)
        a_full.axvspan(z0, z1, color="0.85", zorder=0)
        draw(a_zoom, zmask, title + zoom_title)
        w.add(stem, fig)

    fig = _figure((13, 11))
    axes = fig.subplots(3, 2)
    speed(axes[0, 0])
    torque(axes[0, 1])
    flux(axes[1, 0])
    circle(axes[1, 1])
    iab(axes[2, 0], zmask, "(e) αβ stator currents" + zoom_title)
    iabc(axes[2, 1], zmask, "(f) phase currents" + zoom_title)
    fig.suptitle("Fig. 11 — Test 1" + (f" ({subtitle})" if subtitle else ""))
    w.add("fig11_test1", fig)
    return w.figures


# --------------------------------------------------------------------------------------------
# Test 2 — Figs 12-14
# --------------------------------------------------------------------------------------------
#: The two sides of the vehicle: (panel suffix, [(motor, label, style)]). Front solid, rear dashed.
_SIDES = [
    ("right (inverter a)", [(1, "M1 front right", dict(color="C0", lw=1.0)),
                            (2, "M2 rear right", dict(color="C3", lw=1.0, ls="--"))]),
    ("left (inverter b)", [(3, "M3 front left", dict(color="C2", lw=1.0)),
                           (4, "M4 rear left", dict(color="C1", lw=1.0, ls="--"))]),
]


def _side(field: str, motors) -> List[Spec]:
    return [(f"motor/{i}.{field}", label, style) for i, label, style in motors]


def _one(col: str, label: str) -> List[Spec]:
    return [(col, label, dict(color="C0"))]


# A panel: (title, y label, specs, x column or None for time, drawn as envelopes). A per-motor
# quantity gives one panel per side, in one row, the two motors of the side as envelopes.
Panel = Tuple[str, str, List[Spec], Optional[str], bool]


def _per_side(title: str, ylabel: str, field: str) -> List[Panel]:
    return [(f"{title} — {side}", ylabel, _side(field, motors), None, True) for side, motors in _SIDES]


_T2_FIGS: Dict[str, Tuple[str, List[Panel]]] = {
    "fig12_test2": ("Fig. 12 — Test 2: steering, trajectory, velocities, yaw rate", [
        ("(a) steering angle", "δ [rad]", _one("steer_rad", "δ"), None, False),
        ("(b) trajectory", "Y [m]", _one("y_m", "path"), "x_m", False),
        ("(c) longitudinal velocity", "v_x [m/s]", _one("vx_m_s", "v_x"), None, False),
        ("(d) lateral velocity", "v_y [m/s]", _one("vy_m_s", "v_y"), None, False),
        ("(e) yaw rate", "r [rad/s]", _one("yaw_rate_rad_s", "r"), None, False),
    ]),
    "fig13_test2": ("Fig. 13 — Test 2: accelerations, tyre forces, motor speeds", [
        ("(a) longitudinal acceleration", "a_x [m/s²]", _one("ax_m_s2", "a_x"), None, False),
        ("(b) lateral acceleration", "a_y [m/s²]", _one("ay_m_s2", "a_y"), None, False),
        *_per_side("(c) traction forces", "F_x [N]", "fx_n"),
        *_per_side("(d) lateral forces", "F_y [N]", "fy_n"),
        *_per_side("(e) normal forces", "F_z [N]", "fz_n"),
        *_per_side("(f) motor speeds", "Ω [rad/s]", "speed_mech_rad_s"),
    ]),
    "fig14_test2": ("Fig. 14 — Test 2: motor torques, load torques, αβ currents, αβ fluxes", [
        *_per_side("(a) motor torques", "T_em [N·m]", "torque_nm"),
        *_per_side("(b) load torques", "T_L [N·m]", "load_torque_nm"),
        *_per_side("(c) α-axis currents", "i_sα [A]", "i_alpha_a"),
        *_per_side("(d) β-axis currents", "i_sβ [A]", "i_beta_a"),
        *_per_side("(e) α-axis fluxes", "ψ_sα [Wb]", "psi_alpha_wb"),
        *_per_side("(f) β-axis fluxes", "ψ_sβ [Wb]", "psi_beta_wb"),
    ]),
}


def plot_test2(
    data: Data,
    out_dir: "str | Path | None" = None,
    *,
    fmt: str = "png",
    dpi: int = DEFAULT_DPI,
) -> Figures:
    """Figs 12-14, one figure each with a panel per quantity (per side for the motors, as envelopes).

    A panel whose columns are all missing from ``data`` is left out; a figure with no panel is not
    made. Written into ``out_dir`` when given (``fmt`` ``png``/``pdf``/``svg``, ``dpi``); returns
    file path → Figure.
    """
    w = _Writer(out_dir, fmt, dpi)
    t = np.asarray(data["t_s"])
    for stem, (suptitle, panels) in _T2_FIGS.items():
        present = [p for p in panels if any(c in data for c, _, _ in p[2]) and (p[3] is None or p[3] in data)]
        if not present:
            continue
        nrows = (len(present) + 1) // 2
        fig = _figure((13, 3.3 * nrows))
        axes = fig.subplots(nrows, 2, squeeze=False)
        for ax, (title, ylabel, specs, xcol, envelope) in zip(axes.flat, present):
            if xcol is None:
                (_envelope if envelope else _lines)(ax, data, t, specs)
                _finish(ax, "time t [s]", ylabel, title, legend=len(specs) > 1)
            else:
                _lines(ax, data, np.asarray(data[xcol]), specs)
                ax.set_aspect("equal", adjustable="datalim")
                _finish(ax, "X [m]", ylabel, title, legend=False)
        for ax in list(axes.flat)[len(present):]:
            ax.set_visible(False)
        fig.suptitle(suptitle)
        w.add(stem, fig)
    return w.figures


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
        description="Reproduce the paper's result figures (Test 1: Fig. 11; Test 2: Figs 12-14).",
    )
    ap.add_argument("scenario", choices=["test1", "test2"], help="which test's figures")
    ap.add_argument("--out", type=Path, default=None, help="output directory (default out/figures/SCENARIO)")
    ap.add_argument("--from-mcap", type=Path, default=None, metavar="FILE",
                    help="plot from a trace.mcap instead of running the scenario")
    ap.add_argument("--config", type=Path, default=None, metavar="FILE.toml", help="scenario config file")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config field, e.g. --set control.torque_band_nm=0.25 (repeatable)")
    ap.add_argument("--format", choices=FORMATS, default="png", dest="fmt",
                    help="file format: png (default), pdf or svg (vector)")
    ap.add_argument("--dpi", type=int, default=DEFAULT_DPI, help=f"raster resolution (default {DEFAULT_DPI})")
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
        paths = plot_test1(data, args.out, subtitle=subtitle, fmt=args.fmt, dpi=args.dpi)
    else:
        paths = plot_test2(data, args.out, fmt=args.fmt, dpi=args.dpi)
    for p in paths:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
