#!/usr/bin/env python3
"""One-step FCS-MPC of torque and flux in Python with snapshot/restore, against the DTC.

    python examples/gym/fcs_mpc.py [--t-end 0.2] [--lambdas 0,0.02,0.05,0.1]

At every control instant the controller takes a ``snapshot()`` of the environment, tries each
of the 8 switch states for one period (``step(s)`` then ``restore``), and applies the one with
the lowest cost

    J(s) = ((T* − T)/T_n)² + ((ψ* − |ψ|)/ψ_n)² + λ · (legs switched)/3,

where T and |ψ| are the torque and flux one period later as the plant itself predicts them (the
simulator is the prediction model: a perfect-model, one-step horizon MPC; T*, ψ* come from the
built-in speed loop and MTPA, T_n = 1.5 p Φ_f I_max, ψ_n = Φ_f). λ trades tracking for switching;
the run sweeps λ and reports the one whose switching frequency is nearest the DTC's, so that the
comparison is at (about) equal switching frequency. The DTC is the built-in one (the Python
re-implementation of ``python_dtc.py`` gives the same bits). Metrics are the engine's window
metrics of Test 1 (spec motor-control §8.2).
"""

import argparse

import gymnasium as gym

import evtraction_rs.envs  # noqa: F401

KEYS = ("torque_ripple_std_pct", "flux_ripple_std_pct", "switching_frequency_hz", "phase_current_rms_a",
        "speed_error_mean_rad_s")


def config(t_end: float) -> dict:
    """Test 1 with the DTC's references on the encoder; shortened (load step and windows moved
    inside) unless ``t_end`` is the scenario's 1 s."""
    cfg = {"control": {"controller": "dtc", "speed_source": "encoder"}}
    if t_end != 1.0:
        cfg["scenario"] = {
            "t_end_s": t_end,
            "load_step_s": 0.7 * t_end,
            "window_pre_s": [0.5 * t_end, 0.6 * t_end],
            "window_post_s": [0.8 * t_end, t_end],
        }
    return cfg


def make(t_end: float):
    steps = round(t_end / 20e-6)
    return gym.make(
        "evtraction/IPMSM-DTC-v0",
        config=config(t_end),
        random_reference=False,
        metrics=True,
        episode_steps=steps,
    ).unwrapped, steps


def run_dtc(t_end: float) -> dict:
    env, steps = make(t_end)
    env.reset(seed=0)
    i_b = env.raw_names.index("builtin_switch")
    for _ in range(steps):
        env.step(int(env.raw_array()[i_b]))
    return env.metrics()["windows"]


def run_mpc(t_end: float, lam: float) -> dict:
    env, steps = make(t_end)
    env.reset(seed=0)
    names = env.raw_names
    i_t, i_f, i_tr, i_fr = (names.index(n) for n in ("torque_nm", "flux_wb", "torque_ref_nm", "flux_ref_wb"))
    t_n, psi_n = env.limits["torque_nm"], env.limits["flux_wb"]
    prev = 0
    for _ in range(steps):
        o = env.raw_array()
        t_ref, psi_ref = o[i_tr], o[i_fr]
        snap = env.snapshot()
        best, best_j = 0, float("inf")
        for s in range(8):
            env.step(s)
            p = env.raw_array()
            env.restore(snap)
            j = ((t_ref - p[i_t]) / t_n) ** 2 + ((psi_ref - p[i_f]) / psi_n) ** 2
            j += lam * bin(prev ^ s).count("1") / 3.0
            if j < best_j:
                best, best_j = s, j
        env.step(best)
        prev = best
    return env.metrics()["windows"]


def compare(t_end: float, lambdas) -> dict:
    dtc = run_dtc(t_end)
    f_dtc = dtc["post"]["switching_frequency_hz"]
    runs = {lam: run_mpc(t_end, lam) for lam in lambdas}
    lam = min(runs, key=lambda x: abs(runs[x]["post"]["switching_frequency_hz"] - f_dtc))
    return {"dtc": dtc, "mpc": runs[lam], "lambda": lam, "all": runs}


def table(r: dict) -> str:
    lines = [f"| window metric | DTC | FCS-MPC (λ = {r['lambda']}) |", "|---|---|---|"]
    for w in ("pre", "post"):
        for k in KEYS:
            lines.append(f"| {w}.{k} | {r['dtc'][w][k]:.4g} | {r['mpc'][w][k]:.4g} |")
    return "\n".join(lines)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--lambdas", default="0,0.002,0.004,0.006,0.008,0.01")
    a = ap.parse_args(argv)
    r = compare(a.t_end, [float(x) for x in a.lambdas.split(",")])
    for lam, w in r["all"].items():
        print(f"λ = {lam:<6} f_sw (post) = {w['post']['switching_frequency_hz']:.0f} Hz")
    print(table(r))
    return r


if __name__ == "__main__":
    main()
