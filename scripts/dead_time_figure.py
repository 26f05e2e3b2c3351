#!/usr/bin/env python3
"""Writes docs/img/inverter-dead-time.png: phase current i_a of Test 1 at low speed for several
inverter dead times, and for the largest with the controller's dead-time compensation
(docs/INVERTER.md).

Runs the `sim-cli` binary (default target/release/sim-cli) for each case with conventional
DTC, encoder speed, Ω* = 40 rad/s, a constant 5 N·m load, 0.3 s, and plots the last 0.1 s of
i_a from each trace.csv. Needs numpy and matplotlib. Usage: scripts/dead_time_figure.py [SIM_CLI]
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from _plotting import plt, run_trace, save, sim_cli

# (t_d, compensation t̂_d) [s]
CASES_S = [(0.0, 0.0), (0.5e-6, 0.0), (2e-6, 0.0), (2e-6, 2e-6)]
T0 = 0.2  # plotted window [T0, 0.3) s: about two electrical periods at 40 rad/s (p = 3)


def run(sim, td, tc, out):
    args = [sim, "test1", "--controller", "dtc", "--speed-source", "encoder", "--out", str(out)]
    for kv in [f"inverter.dead_time_s={td}", f"control.dead_time_compensation_s={tc}",
               "scenario.speed_ref_rad_s=40", "scenario.t_end_s=0.3",
               "scenario.load_step_s=0.15", "scenario.load_initial_nm=5", "scenario.load_final_nm=5"]:
        args += ["--set", kv]
    d = run_trace(args, out)
    return d["t_s"], d["i_a_a"], d["speed_mech_rad_s"]


def main(argv):
    sim = sim_cli(argv)
    fig, ax = plt.subplots(figsize=(9, 3.8))
    with tempfile.TemporaryDirectory() as tmp:
        for td, tc in CASES_S:
            t, ia, w_m = run(sim, td, tc, Path(tmp) / f"td{td}-tc{tc}")
            w = t >= T0
            rms = np.sqrt(np.mean(ia[w] ** 2))
            ax.plot((t[w] - T0) * 1e3, ia[w], lw=0.7,
                    label=f"t_d = {td * 1e6:g} µs" + (f", compensated t̂_d = {tc * 1e6:g} µs" if tc else "")
                    + f": I_rms {rms:.1f} A, mean Ω {np.mean(w_m[w]):.1f} rad/s")
    ax.set_xlabel(f"t − {T0} s [ms]")
    ax.set_ylabel("i_a [A]")
    ax.set_title("Test 1, DTC, encoder, Ω* = 40 rad/s, 5 N·m: dead time distorts the phase current")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    print(save(fig, "inverter-dead-time.png", dpi=70))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
