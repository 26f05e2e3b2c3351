"""Shared plumbing of the docs figure scripts (scripts/*_figure.py): matplotlib on its headless
Agg backend (`plt`, imported only after the backend is set), the `sim-cli` binary named on the
command line, a run's trace.csv, and the figure's file in docs/img."""

import subprocess
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (for the scripts: after the backend)
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def sim_cli(argv):
    """The sim-cli binary: the first command-line argument, else target/release/sim-cli."""
    return argv[0] if argv else str(ROOT / "target" / "release" / "sim-cli")


def run_trace(args, out):
    """Runs the sim-cli command line `args` (its --out is the folder `out`, a Path), its stdout
    discarded, and returns out/trace.csv as a record array of the header's columns."""
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    return np.genfromtxt(out / "trace.csv", delimiter=",", names=True)


def save(fig, name, dpi):
    """Lays `fig` out tight and writes it to docs/img/`name` at `dpi`; returns that path."""
    fig.tight_layout()
    out = ROOT / "docs" / "img" / name
    fig.savefig(out, dpi=dpi)
    return out
