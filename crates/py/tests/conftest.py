"""Shared fixtures: shortened Test 1 configs and the sim-cli binary built from the same sources."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]

# Test 1 shortened to 0.1 s with the load step and both metric windows moved inside
# (the same shortening as crates/sim-cli/tests/cli.rs).
SHORT = {
    "scenario": {
        "t_end_s": 0.1,
        "load_step_s": 0.07,
        "window_pre_s": [0.05, 0.06],
        "window_post_s": [0.08, 0.1],
    }
}
SHORT_CLI = [
    "scenario.t_end_s=0.1",
    "scenario.load_step_s=0.07",
    "scenario.window_pre_s=[0.05,0.06]",
    "scenario.window_post_s=[0.08,0.1]",
]


@pytest.fixture
def short():
    """Overrides (as keyword arguments) for a 0.1 s Test 1 (5000 control steps)."""
    return {k: dict(v) for k, v in SHORT.items()}


@pytest.fixture(scope="session")
def sim_cli():
    """Path of the `sim-cli` binary, built by cargo from the workspace sources.

    The dev profile is used on purpose: `cargo test --workspace` has already built it (so this is
    a no-op in scripts/test.sh), and its digest must equal the release wheel's anyway — the engine
    is bit-exact across optimisation levels. EVTRACTION_SIM_CLI may name a binary instead; the
    tests that need it are skipped if cargo is unavailable.
    """
    given = os.environ.get("EVTRACTION_SIM_CLI")
    if given:
        return Path(given)
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("cargo is not on PATH: cannot build sim-cli")
    subprocess.run(
        [cargo, "build", "--quiet", "-p", "sim-cli", "--bin", "sim-cli"],
        cwd=REPO,
        check=True,
    )
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    if not target.is_absolute():
        target = REPO / target
    exe = target / "debug" / ("sim-cli.exe" if os.name == "nt" else "sim-cli")
    assert exe.is_file(), exe
    return exe
