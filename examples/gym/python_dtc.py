#!/usr/bin/env python3
"""The conventional DTC re-implemented in Python, in the loop through ``Discrete(8)``.

    python examples/gym/python_dtc.py [--t-end 1.0]

The environment ``evtraction/IPMSM-DTC-v0`` runs Test 1's bench with the scenario's own speed
profile and load step (``random_reference=False``) and the trace on; the built-in speed loop
(SMC), MTPA and flux estimator stay on and give T*, ψ*, T̂, |ψ̂| and the sector of θ̂_s in the raw
observation. Python does the rest of spec motor-control §3.3–3.5: the two hysteresis comparators
(h_ψ = 2 mWb, h_T = 0.5 N·m), the switching table and the zero-vector choice with the fewest leg
changes, and hands the switch state back. Because the observation carries exactly what the Rust
table reads, the run is bit-identical to ``sim-cli test1 --controller dtc --speed-source
encoder``: the same trace digest, hence the same metrics.
"""

import argparse

import gymnasium as gym

import evtraction_rs as ev
import evtraction_rs.envs  # noqa: F401

ACTIVE = (0b100, 0b110, 0b010, 0b011, 0b001, 0b101)  # V1..V6 (bit 2 = leg a)


class PythonDTC:
    """Flux/torque hysteresis + Takahashi table (spec motor-control §3.3–3.5)."""

    def __init__(self, flux_band_wb=0.002, torque_band_nm=0.5):
        self.h_psi, self.h_t = flux_band_wb, torque_band_nm
        self.c_psi, self.c_t, self.prev = 1, 0, 0

    def __call__(self, e_t: float, e_psi: float, sector: int) -> int:
        if e_psi > self.h_psi:
            self.c_psi = 1
        elif e_psi < -self.h_psi:
            self.c_psi = 0
        if e_t >= self.h_t:
            self.c_t = 1
        elif e_t <= -self.h_t:
            self.c_t = -1
        elif (self.c_t == 1 and e_t <= 0.0) or (self.c_t == -1 and e_t >= 0.0):
            self.c_t = 0
        k = sector
        if self.c_t == 0:  # zero vector with the fewest leg changes from the previous state
            s = 0 if bin(self.prev).count("1") <= 1 else 7
        elif self.c_psi == 1:
            s = ACTIVE[(k + (1 if self.c_t == 1 else -1) - 1) % 6]
        else:
            s = ACTIVE[(k + (2 if self.c_t == 1 else -2) - 1) % 6]
        self.prev = s
        return s


def config(t_end: float) -> dict:
    cfg = {"control": {"controller": "dtc", "speed_source": "encoder"}}
    if t_end != 1.0:  # shortened: the load step and both metric windows moved inside
        cfg["scenario"] = {
            "t_end_s": t_end,
            "load_step_s": 0.7 * t_end,
            "window_pre_s": [0.5 * t_end, 0.6 * t_end],
            "window_post_s": [0.8 * t_end, t_end],
        }
    return cfg


def run(t_end: float = 1.0) -> dict:
    cfg = config(t_end)
    steps = round(t_end / 20e-6)
    env = gym.make(
        "evtraction/IPMSM-DTC-v0",
        config=cfg,
        random_reference=False,
        trace=True,
        metrics=True,
        episode_steps=steps,
    )
    core = env.unwrapped
    names = core.raw_names
    i_tr, i_te, i_fr, i_fe, i_sec = (
        names.index(n) for n in ("torque_ref_nm", "torque_est_nm", "flux_ref_wb", "flux_est_wb", "sector")
    )
    dtc = PythonDTC()
    env.reset(seed=0)
    for _ in range(steps):
        o = core.raw_array()
        a = dtc(o[i_tr] - o[i_te], o[i_fr] - o[i_fe], int(o[i_sec]))
        _, _, _, truncated, _ = env.step(a)
    assert truncated
    ours = {"digest": core.digest, "metrics": core.metrics()}
    ref = ev.run("test1", config=cfg)  # = sim-cli test1 --controller dtc --speed-source encoder
    return {"python": ours, "rust": {"digest": ref.digest, "metrics": ref.metrics}}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=1.0)
    a = ap.parse_args(argv)
    r = run(a.t_end)
    print(f"digest  Python DTC  {r['python']['digest']}")
    print(f"digest  Rust DTC    {r['rust']['digest']}")
    print(f"{'window metric':<34} {'Python DTC':>14} {'sim-cli DTC':>14}")
    for w in ("pre", "post"):
        for k in ("torque_ripple_std_pct", "flux_ripple_std_pct", "switching_frequency_hz", "phase_current_rms_a"):
            p, q = r["python"]["metrics"]["windows"][w][k], r["rust"]["metrics"]["windows"][w][k]
            print(f"{w + '.' + k:<34} {p:>14.6g} {q:>14.6g}")
    print("identical" if r["python"]["digest"] == r["rust"]["digest"] else "DIFFERENT")
    return r


if __name__ == "__main__":
    main()
