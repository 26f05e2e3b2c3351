#!/usr/bin/env python3
"""Writes the Foxglove layouts docs/foxglove/test1.json (Fig. 11) and test2.json (Figs 12-14).

Each figure panel of the paper is a Foxglove Plot panel over the MCAP message paths
(``/motor.speed_mech_rad_s``); a figure with several panels is a grid of Plot panels, and Test 2's
three figures are the tabs of one Tab panel. ``--check`` exits non-zero if the committed files
differ from what this script writes (pytest runs it).

Usage: scripts/foxglove_layouts.py [--check]
"""

import json
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "foxglove"


def plot(pid, title, paths, x=None):
    """A Plot panel: y paths against time, or against the message path ``x``."""
    cfg = {
        "title": title,
        "paths": [{"value": p, "enabled": True, "timestampMethod": "receiveTime", "label": p} for p in paths],
        "showXAxisLabels": True,
        "showYAxisLabels": True,
        "showLegend": True,
        "legendDisplay": "floating",
        "isSynced": True,
        "xAxisVal": "timestamp",
    }
    if x is not None:
        cfg["xAxisVal"] = "custom"
        cfg["xAxisPath"] = {"value": x, "enabled": True}
    return f"Plot!{pid}", cfg


def grid(ids):
    """A react-mosaic tree: rows of two panels, stacked in a column with equal heights."""
    rows = [ids[i] if i + 1 == len(ids) else
            {"direction": "row", "first": ids[i], "second": ids[i + 1], "splitPercentage": 50}
            for i in range(0, len(ids), 2)]

    def stack(items):
        if len(items) == 1:
            return items[0]
        half = len(items) // 2
        return {"direction": "column", "first": stack(items[:half]), "second": stack(items[half:]),
                "splitPercentage": round(100 * half / len(items), 1)}

    return stack(rows)


def layout(config_by_id, root):
    return {
        "configById": config_by_id,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": root,
    }


def test1():
    m, c, o = "/motor.", "/control.", "/observer."
    panels = [
        plot("fig11a", "Fig. 11a speed [rad/s]", [m + "speed_mech_rad_s", o + "speed_est_rad_s", c + "speed_ref_rad_s"]),
        plot("fig11b", "Fig. 11b torque [N·m]", [m + "torque_nm", c + "torque_ref_nm", m + "load_torque_nm"]),
        plot("fig11c", "Fig. 11c stator flux [Wb]", [m + "flux_wb", c + "flux_est_wb", c + "flux_ref_wb"]),
        plot("fig11d", "Fig. 11d αβ flux ψ_sβ vs ψ_sα [Wb]", [m + "psi_beta_wb"], x=m + "psi_alpha_wb"),
        plot("fig11e", "Fig. 11e αβ currents [A]", [m + "i_alpha_a", m + "i_beta_a"]),
        plot("fig11f", "Fig. 11f phase currents [A]", [m + "i_a_a", m + "i_b_a", m + "i_c_a"]),
    ]
    return layout(dict(panels), grid([p for p, _ in panels]))


def test2():
    v = "/vehicle."
    sides = [("right M1/M2", (1, 2)), ("left M3/M4", (3, 4))]

    def per_side(fig, title, field):
        return [
            plot(f"{fig}{'rl'[k]}", f"{title} — {side}", [f"/motor/{i}.{field}" for i in motors])
            for k, (side, motors) in enumerate(sides)
        ]

    figs = {
        "Fig. 12": [
            plot("fig12a", "12a steering δ [rad]", [v + "steer_rad"]),
            plot("fig12b", "12b trajectory Y vs X [m]", [v + "y_m"], x=v + "x_m"),
            plot("fig12c", "12c v_x [m/s]", [v + "vx_m_s"]),
            plot("fig12d", "12d v_y [m/s]", [v + "vy_m_s"]),
            plot("fig12e", "12e yaw rate [rad/s]", [v + "yaw_rate_rad_s"]),
        ],
        "Fig. 13": [
            plot("fig13a", "13a a_x [m/s²]", [v + "ax_m_s2"]),
            plot("fig13b", "13b a_y [m/s²]", [v + "ay_m_s2"]),
            *per_side("fig13c", "13c F_x [N]", "fx_n"),
            *per_side("fig13d", "13d F_y [N]", "fy_n"),
            *per_side("fig13e", "13e F_z [N]", "fz_n"),
            *per_side("fig13f", "13f motor speed [rad/s]", "speed_mech_rad_s"),
        ],
        "Fig. 14": [
            *per_side("fig14a", "14a T_em [N·m]", "torque_nm"),
            *per_side("fig14b", "14b T_L [N·m]", "load_torque_nm"),
            *per_side("fig14c", "14c i_sα [A]", "i_alpha_a"),
            *per_side("fig14d", "14d i_sβ [A]", "i_beta_a"),
            *per_side("fig14e", "14e ψ_sα [Wb]", "psi_alpha_wb"),
            *per_side("fig14f", "14f ψ_sβ [Wb]", "psi_beta_wb"),
        ],
    }
    config = {}
    tabs = []
    for title, panels in figs.items():
        config.update(panels)
        tabs.append({"title": title, "layout": grid([p for p, _ in panels])})
    config["Tab!figs"] = {"activeTabIdx": 0, "tabs": tabs}
    return layout(config, "Tab!figs")


def texts():
    return {name: json.dumps(f(), indent=2, ensure_ascii=False) + "\n" for name, f in [("test1.json", test1), ("test2.json", test2)]}


def main(argv):
    stale = []
    for name, text in texts().items():
        path = OUT / name
        if "--check" in argv:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(str(path))
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    if stale:
        print("stale (run scripts/foxglove_layouts.py): " + ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
