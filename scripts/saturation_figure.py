#!/usr/bin/env python3
"""Writes docs/img/saturation-torque-current.png: torque against current magnitude along MTPA for
the saturated and the linear flux maps of the Table 1 machine, and their MTPA loci in the
(i_d, i_q) plane (docs/SATURATION.md).

Runs `sim-cli flux-map` (default target/release/sim-cli), which reads each map, checks it and prints
its MTPA curve as computed by the engine (pmsm::fluxmap). Needs numpy and matplotlib.
Usage: scripts/saturation_figure.py [SIM_CLI]
"""

import io
import subprocess
import sys

import numpy as np
from _plotting import ROOT, plt, save, sim_cli

I_MAX_A = 94.0  # table1_reproduce current limit
I_PLOT_A = 200.0


def mtpa(sim, name):
    csv = ROOT / "models" / "flux-maps" / name
    out = subprocess.run([sim, "flux-map", "--csv", str(csv), "--i-max", str(I_PLOT_A), "--points", "81"],
                         check=True, capture_output=True, text=True).stdout
    return np.genfromtxt(io.StringIO(out), delimiter=",", names=True)


def main(argv):
    sim = sim_cli(argv)
    lin, sat = mtpa(sim, "table1-linear.csv"), mtpa(sim, "table1-saturated.csv")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.4), gridspec_kw={"width_ratios": [1.6, 1]})
    for d, label, style in [(lin, "linear (Table 1)", "--"), (sat, "saturated map", "-")]:
        ax.plot(d["current_a"], d["torque_nm"], style, label=label)
        bx.plot(d["i_d_a"], d["i_q_a"], style, label=label)
    t_lin = np.interp(I_MAX_A, lin["current_a"], lin["torque_nm"])
    t_sat = np.interp(I_MAX_A, sat["current_a"], sat["torque_nm"])
    ax.axvline(I_MAX_A, color="0.6", lw=0.8)
    ax.annotate(f"I_max = {I_MAX_A:g} A: {t_lin:.2f} vs {t_sat:.2f} N·m", (I_MAX_A, t_sat),
                xytext=(I_MAX_A + 8, t_sat - 25), arrowprops={"arrowstyle": "->", "color": "0.4"})
    ax.set_xlabel("|i| along MTPA [A]")
    ax.set_ylabel("T_e [N·m]")
    ax.set_title("Torque per ampere along MTPA")
    ax.grid(alpha=0.3)
    ax.legend()
    theta = np.linspace(np.pi / 2, np.pi, 100)
    bx.plot(I_MAX_A * np.cos(theta), I_MAX_A * np.sin(theta), color="0.6", lw=0.8, label="|i| = I_max")
    bx.set_xlabel("i_d [A]")
    bx.set_ylabel("i_q [A]")
    bx.set_title("MTPA locus")
    bx.set_aspect("equal")
    bx.set_xlim(-130, 5)
    bx.grid(alpha=0.3)
    bx.legend(loc="upper left", fontsize=8)
    out = save(fig, "saturation-torque-current.png", dpi=120)
    print(f"wrote {out}: T(I_max) linear {t_lin:.3f} N·m, saturated {t_sat:.3f} N·m")


if __name__ == "__main__":
    main(sys.argv[1:])
