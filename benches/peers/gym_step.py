"""evtraction side of the gymnasium peer comparison (run by gym_vs_gem.sh).

Times, in one process: (1) one ``evtraction/IPMSM-DTC-v0`` environment made with
``gymnasium.make`` (wrappers included: OrderEnforcing, PassiveEnvChecker) stepping the fixed
switching sequence of gem_step.py, with the built-in selector on and off; (2)
``evtraction_rs.envs.VectorEnv`` with 64 environments, one and two threads, selector on and off,
with the split of the wall time into the native stepping loop (GIL released) and the rest
(Python, argument conversion, array allocation); the environments' default plant step is one
RK6 step per period (open-loop error 6.9e-13 A against GEM's 8.4e-12 A on the reference case,
PERFORMANCE.md), and the same vector with Test 1's four RK4 sub-steps (4.2e-11 A) is timed
beside it; (3) ``snapshot()`` + ``restore()`` of that environment from Python
(trace off). Each ``VectorEnv`` figure is the median of ``--repeats`` timed runs, each on a fresh
vector (the machine is shared: one run can land on a busy moment); the runs are listed too.
Prints one JSON line per measurement.
"""

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import evtraction_rs
import evtraction_rs.envs  # noqa: F401

ACTIVE = [0b100, 0b110, 0b010, 0b011, 0b001, 0b101]


def action(k: int) -> int:
    return ACTIVE[(k // 40) % 6] if k % 4 == 0 else 0


def kwargs(steps, selector=True):
    return dict(episode_steps=steps + 1, current_limit_a=1e9, speed_limit_rad_s=1e9, random_reference=False,
                builtin_selector=selector)


def single(steps: int, selector: bool = True) -> dict:
    env = gym.make("evtraction/IPMSM-DTC-v0", **kwargs(steps, selector))
    env.reset(seed=0)
    acts = [action(k) for k in range(steps)]
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    dt = time.perf_counter() - t0
    level = "gymnasium.make env.step" + ("" if selector else ", builtin_selector=False")
    return {"engine": "evtraction_rs " + evtraction_rs.__version__, "level": level,
            "steps": steps, "seconds": round(dt, 6), "steps_per_s": round(steps / dt, 1)}


def vector_once(steps: int, n: int, threads: int, selector: bool, extra: dict) -> tuple[float, float]:
    v = evtraction_rs.envs.VectorEnv("evtraction/IPMSM-DTC-v0", num_envs=n, threads=threads,
                                     **kwargs(steps, selector), **extra)
    v.reset(seed=0)
    acts = [np.full(n, action(k), dtype=np.int64) for k in range(steps)]
    t0 = time.perf_counter()
    for a in acts:
        v.step(a)
    return time.perf_counter() - t0, v._core.native_seconds


def vector(steps: int, n: int, threads: int, selector: bool = True, rk4x4: bool = False,
           repeats: int = 3) -> dict:
    extra = {"integrator": {"method": "rk4", "n_sub": 4}} if rk4x4 else {}
    runs = sorted(vector_once(steps, n, threads, selector, extra) for _ in range(max(1, repeats)))
    dt, native = runs[len(runs) // 2]
    level = f"VectorEnv {n} envs, {threads} thread(s)" + ("" if selector else ", builtin_selector=False")
    if rk4x4:
        level += ", integrator rk4 x 4 (Test 1's)"
    return {"engine": "evtraction_rs " + evtraction_rs.__version__, "level": level,
            "steps": steps * n, "seconds": round(dt, 6), "steps_per_s": round(steps * n / dt, 1),
            "native_s": round(native, 6), "per_call_us": round(dt / steps * 1e6, 2),
            "per_call_outside_native_us": round((dt - native) / steps * 1e6, 2),
            "runs_steps_per_s": [round(steps * n / r[0], 1) for r in runs]}


def snapshot(reps: int) -> dict:
    env = evtraction_rs.envs.IPMSMDTCEnv()
    env.reset(seed=0)
    for k in range(500):
        env.step(k % 8)
    c = env._core
    t0 = time.perf_counter()
    for _ in range(reps):
        c.restore(c.snapshot())
    dt = time.perf_counter() - t0
    return {"engine": "evtraction_rs " + evtraction_rs.__version__, "level": "snapshot()+restore() from Python, trace off",
            "reps": reps, "us_per_pair": round(dt / reps * 1e6, 3)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--vec-steps", type=int, default=2_000)
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per VectorEnv figure (median)")
    a = ap.parse_args()
    # Warm-up, untimed: on this virtual machine the first ~0.5 s of stepping after start-up runs
    # 30-50 % slower (measured, every figure below otherwise includes it unevenly).
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 1.5:
        vector_once(500, 64, 2, True, {})
    print(json.dumps(single(a.steps)), flush=True)
    print(json.dumps(single(a.steps, selector=False)), flush=True)
    for th in (1, 2):
        for sel in (True, False):
            print(json.dumps(vector(a.vec_steps, 64, th, sel, repeats=a.repeats)), flush=True)
    # Test 1's plant integrator (four RK4 sub-steps, 5 µs) instead of the environments' RK6 x 1.
    for th in (1, 2):
        print(json.dumps(vector(a.vec_steps, 64, th, True, rk4x4=True, repeats=a.repeats)), flush=True)
    print(json.dumps(snapshot(50_000)), flush=True)


if __name__ == "__main__":
    main()
