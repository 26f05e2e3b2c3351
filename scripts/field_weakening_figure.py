#!/usr/bin/env python3
"""Writes docs/img/field-weakening-idq.png: the (i_d, i_q) trajectory of the `test1-fw` scenario
with the current circle, voltage ellipses at a few speeds, and the MTPA and MTPV curves
(docs/FIELD_WEAKENING.md).

Runs the `sim-cli` binary (default target/release/sim-cli) `test1-fw` with its defaults (DTC,
encoder, ramp at 1000 rad/s² to 700 rad/s = 1.5 × base, 5 → 10 N·m at 1.0 s, 1.3 s, R_s in
the voltage limit, k = 1, V_dc = 400 V) and plots the trace's true i_d, i_q (every 200 µs, and
their 2 ms means), coloured by speed, in two panels: the whole plane down to the MTPV locus
(which the Table 1 machine never reaches within I_max = 94 A, since Φ_f/L_d = 274 A), and a zoom
on the trajectory. The voltage limits are the steady-state |R_s i + jω_e ψ(i)| = V_dc/√3
(solid) and the R_s-free ellipses ω_e|ψ| = V_dc/√3 (dotted); MTPA and MTPV are the closed forms
of `crates/dtc/src/field_weakening.rs`. Needs numpy and matplotlib.
Usage: scripts/field_weakening_figure.py [SIM_CLI]
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from _plotting import plt, run_trace, save, sim_cli

# Table 1, table1_reproduce (spec motor-control §0, §4.4).
RS, LD, LQ, PHI, P, I_MAX = 0.45, 0.54e-3, 1.05e-3, 0.148, 3, 94.0
DL = LQ - LD
V_DC, K = 400.0, 1.0
V_LIM = V_DC / np.sqrt(3.0)
SPEEDS = [466.81, 550.0, 625.0, 700.0]  # Ω [rad/s] of the drawn voltage ellipses


def psi_max(w_mech):
    return K * V_LIM / (P * w_mech)


def ellipse(psi):
    d = np.linspace(0.0, np.pi, 400)
    return (psi * np.cos(d) - PHI) / LD, psi * np.sin(d) / LQ


def mtpa(iq):
    b = PHI / (2.0 * DL)
    return -iq**2 / (b + np.sqrt(b * b + iq**2))


def mtpv(psi):
    a = PHI * LQ
    psi_d = -2.0 * psi**2 * DL / (a + np.sqrt(a * a + 8.0 * psi**2 * DL**2))
    psi_q = np.sqrt(np.maximum(psi**2 - psi_d**2, 0.0))
    return (psi_d - PHI) / LD, psi_q / LQ


def steady_voltage(id_, iq, w_mech):
    """|v| of the steady state v = R_s i + j ω_e ψ(i) [V]."""
    w = P * w_mech
    vd = RS * id_ - w * LQ * iq
    vq = RS * iq + w * (PHI + LD * id_)
    return np.hypot(vd, vq)


def draw(ax, d, zoom):
    th = np.linspace(0.0, np.pi, 400)
    ax.plot(I_MAX * np.cos(th), I_MAX * np.sin(th), "k-", lw=1.2, label=f"current limit |i| = {I_MAX:g} A")
    gx, gy = np.meshgrid(np.linspace(-330, 30, 721), np.linspace(0, 230, 461))
    for n, w in enumerate(SPEEDS):
        c = f"C{n}"
        ax.contour(gx, gy, steady_voltage(gx, gy, w), levels=[K * V_LIM], colors=[c], linewidths=1.0)
        ax.plot([], [], "-", color=c, lw=1.0, label=f"voltage limit with R_s at Ω = {w:g} rad/s")
        x, y = ellipse(psi_max(w))
        ax.plot(x, y, ":", color=c, lw=0.9)
    iq = np.linspace(0.0, 300.0, 300)
    ax.plot(mtpa(iq), iq, "g-", lw=1.4, label="MTPA")
    psi = np.linspace(1e-4, 0.2, 300)
    x, y = mtpv(psi)
    ax.plot(x, y, "m-", lw=1.4, label="MTPV")
    ax.plot([-PHI / LD], [0.0], "m+", ms=10, label="ellipse centre −Φ_f/L_d")
    ax.plot([], [], "k:", lw=0.9, label="the same without R_s: ω_e|ψ| = V_dc/√3")
    ax.scatter(d["i_d_a"], d["i_q_a"], c=d["speed_mech_rad_s"], s=1.0, cmap="viridis", alpha=0.15, zorder=3)
    n = len(d) // 10 * 10
    mean = lambda k: d[k][:n].reshape(-1, 10).mean(axis=1)  # noqa: E731
    sc = ax.scatter(mean("i_d_a"), mean("i_q_a"), c=mean("speed_mech_rad_s"), s=6, cmap="viridis", zorder=4)
    ax.set_xlabel("i_d [A]")
    ax.set_ylabel("i_q [A]")
    ax.grid(alpha=0.3)
    ax.set_aspect("equal")
    if zoom:
        ax.set_xlim(-110, 15)
        ax.set_ylim(-5, 110)
    else:
        ax.set_xlim(-330, 30)
        ax.set_ylim(-5, 230)
    return sc


def main(argv):
    sim = sim_cli(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "fw"
        d = run_trace([sim, "test1-fw", "--out", str(out)], out)
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 6))
    draw(a, d, zoom=False)
    sc = draw(b, d, zoom=True)
    a.set_title("(i_d, i_q) plane: limits of the Table 1 machine")
    b.set_title("trajectory (zoom): MTPA, then the current and voltage limits")
    a.legend(loc="upper left", fontsize=7)
    fig.colorbar(sc, ax=b, label="Ω [rad/s]")
    fig.suptitle("Field weakening (test1-fw): DTC, ψ* = min(ψ_MTPA, ψ_max), R_s in the voltage limit, k = 1, "
                 "V_dc = 400 V,\nramp to 700 rad/s = 1.5 × base; small dots: 200 µs samples, large: 2 ms means")
    print(save(fig, "field-weakening-idq.png", dpi=80))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
