#!/usr/bin/env python3
"""A walk-through of evtraction from Python: from "run Test 1" to "train a DTNC and compare it".

Run it as a script (each step prints what it finds), or render it to markdown with its figures::

    python examples/walkthrough.py                       # the paper's horizons, prints as it goes
    python examples/walkthrough.py --render docs/WALKTHROUGH.md
    python examples/walkthrough.py --quick --render out/walkthrough/WALKTHROUGH.md   # CI: short

``--quick`` shortens Test 1 to 0.3 s and the training to a small data set and 3 epochs (CI);
the rendered page in ``docs/`` uses the full horizons. Needs the ``evtraction_rs`` package and
matplotlib (``crates/py/requirements-test.txt``).
"""

import argparse
import contextlib
import inspect
import io
import sys
import textwrap
import time
from pathlib import Path

import evtraction_rs as ev
from evtraction_rs import figures


class Settings:
    """Horizons of the walk-through: the paper's, or short ones for CI (``--quick``)."""

    def __init__(self, quick: bool, out: Path):
        self.out = out
        self.test1 = {} if not quick else {"scenario": {"t_end_s": 0.3, "load_step_s": 0.2}}
        self.max_per_cell = 30 if quick else 500
        self.epochs = 3 if quick else 60


def step_run_test1(s, ns):
    """## 1. Run Test 1

    The paper's configuration (DTNC switching, MRAS observer closing the speed loop, SMC speed
    controller): one Table-1 motor ramped to 400 rad/s with a 15 → 20 N·m load step. The metrics
    are those of `metrics.json`; the digest is the sha256 of the full-resolution trace."""
    r = ev.run("test1", output={"decimation": 1}, **s.test1)
    post = r.metrics["windows"]["post"]
    print(f"digest {r.digest[:16]}…, {r.rows_total} control periods")
    print(f"post-step window: speed {post['speed_mean_rad_s']:.2f} rad/s, "
          f"torque ripple σ {post['torque_ripple_std_pct']:.2f} %, "
          f"switching {post['switching_frequency_hz']:.0f} Hz")
    ns["paper"] = r


def step_figure(s, ns):
    """## 2. The figure of the paper (Fig. 11)

    `plot_test1` returns the matplotlib Figures (and writes them when given a directory); here
    the overview is saved on its own."""
    figs = figures.plot_test1(ns["paper"].trace, subtitle="DTNC + MRAS")
    overview = {p.stem: f for p, f in figs.items()}["fig11_test1"]
    ns["images"].append(figures.save_small(overview, s.out / "walkthrough-fig11.png"))
    print(f"{len(figs)} figures:", ", ".join(p.stem for p in figs))


def step_reproduce(s, ns):
    """## 3. Every run records itself

    `Result.config` is the full effective config (TOML); running it again gives the same digest.
    `save(dir)` writes it as `config.toml` next to `metrics.json`, `trace.csv` and `trace.mcap`
    (whose Metadata record holds the config, the engine version, the git commit and the digest)."""
    import tomllib

    r = ns["paper"]
    again = ev.run("test1", tomllib.loads(r.config))
    print("same digest from its own config:", again.digest == r.digest)
    print("metadata keys:", sorted(r.metadata))


def step_compare_dtc(s, ns):
    """## 4. Conventional DTC on the same run

    Only `control.controller` changes: hysteresis comparators and the switching table instead of
    the network."""
    dtc = ev.run("test1", control={"controller": "dtc"}, **s.test1)
    ns["dtc"] = dtc
    for name, r in [("DTNC (committed)", ns["paper"]), ("DTC", dtc)]:
        w = r.metrics["windows"]["post"]
        print(f"{name:<17} ripple σ {w['torque_ripple_std_pct']:6.2f} %   "
              f"switching {w['switching_frequency_hz']:7.0f} Hz")


def step_train(s, ns):
    """## 5. Train a DTNC

    The data set of spec §7.2 comes from conventional-DTC runs of the engine, balanced per
    (sector, c_ψ, c_T) cell; the network is trained by the engine's Levenberg–Marquardt
    (deterministic: the same data and seed give the same bytes)."""
    t0 = time.perf_counter()
    x, y = ev.dtnc_dataset(max_per_cell=s.max_per_cell)
    w, report = ev.train_dtnc(x, y, epochs=s.epochs)
    print(f"{x.shape[0]} samples, {report['epochs']} epochs ({report['stop']}), "
          f"validation state accuracy {report['validation_state_accuracy']:.3f} "
          f"in {time.perf_counter() - t0:.1f} s")
    ns["weights"] = w


def step_compare_trained(s, ns):
    """## 6. Drive Test 1 with it and compare

    The trained network replaces the committed one (`dtnc_weights=`); the speed loop, observer
    and plant are unchanged. Its torque (below) shows what a short training leaves: spikes during
    the ramp that the committed network, trained to the trainlm stop on 2000 samples per cell,
    does not have (Fig. 11b above)."""
    mine = ev.run("test1", dtnc_weights=ns["weights"], output={"decimation": 1}, **s.test1)
    rows = [("DTNC (committed)", ns["paper"]), ("DTC", ns["dtc"]), ("DTNC (trained here)", mine)]
    print("| controller | speed error [rad/s] | torque ripple σ [%] | switching [Hz] |")
    print("|---|---|---|---|")
    for name, r in rows:
        w = r.metrics["windows"]["post"]
        print(f"| {name} | {w['speed_error_mean_rad_s']:.3f} | {w['torque_ripple_std_pct']:.2f} | "
              f"{w['switching_frequency_hz']:.0f} |")
    figs = {p.stem: f for p, f in figures.plot_test1(mine.trace, subtitle="DTNC trained here").items()}
    ns["images"].append(figures.save_small(figs["fig11b_torque"], s.out / "walkthrough-trained-torque.png"))


STEPS = [step_run_test1, step_figure, step_reproduce, step_compare_dtc, step_train, step_compare_trained]


def _body(fn) -> str:
    """The source of a step without its signature and docstring."""
    lines = inspect.getsource(fn).splitlines()
    doc_end = next(i for i, l in enumerate(lines) if i > 1 and l.strip().endswith('"""'))
    return textwrap.dedent("\n".join(lines[doc_end + 1:])).strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short horizons and training (CI)")
    ap.add_argument("--render", type=Path, metavar="FILE.md", help="write the walk-through as markdown")
    ap.add_argument("--out", type=Path, default=None, help="figure directory (default: img/ next to --render, else out/)")
    args = ap.parse_args(argv)
    out = args.out or (args.render.parent / "img" if args.render else Path("out"))
    s = Settings(args.quick, out)
    ns = {"images": []}
    md = [textwrap.dedent(__doc__.split("\n\n")[0]).replace("A walk-through", "# A walk-through", 1), ""]
    md.append("Rendered by `python examples/walkthrough.py --render docs/WALKTHROUGH.md`"
              + (" (`--quick`)" if args.quick else "") + "; every code cell below is the script's own.\n")
    for fn in STEPS:
        shown = len(ns["images"])
        buf = io.StringIO()
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(buf):
            fn(s, ns)
        text = buf.getvalue()
        sys.stdout.write(text)
        print(f"  [{fn.__name__}: {time.perf_counter() - t0:.1f} s]", file=sys.stderr)
        md += [inspect.cleandoc(fn.__doc__), "", "```python", _body(fn), "```", ""]
        if text.strip():
            md += (["", text.strip(), ""] if text.lstrip().startswith("|") else ["```text", text.strip(), "```", ""])
        for img in ns["images"][shown:]:
            rel = img.relative_to(args.render.parent) if args.render else img
            md += [f"![{img.stem}]({rel.as_posix()})", ""]
    if args.render:
        args.render.parent.mkdir(parents=True, exist_ok=True)
        args.render.write_text("\n".join(md), encoding="utf-8")
        print(f"wrote {args.render}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
