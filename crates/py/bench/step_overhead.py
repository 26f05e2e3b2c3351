"""Python overhead of `Simulation.step()`: 50 000 single-step calls against one `step(50000)`.

    python crates/py/bench/step_overhead.py [--steps 50000] [--repeat 5]

Prints the best of `--repeat` timings per step for: one batched call, one call per step,
`step(0)` calls (argument parsing, borrow, panic guard — everything but the engine), and a loop
that only calls a no-op Python method (the interpreter's own floor). The overhead of the binding
is (per-call time − batched time per step), or directly the `step(0)` time.
"""

import argparse
import time

import evtraction_rs as ev


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50_000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    n = a.steps

    def batched():
        ev.Simulation().step(n)

    def one_by_one():
        s = ev.Simulation()
        step = s.step
        for _ in range(n):
            step()

    def one_by_one_n1():
        s = ev.Simulation()
        step = s.step
        for _ in range(n):
            step(1)

    def zero_steps():
        s = ev.Simulation()
        step = s.step
        for _ in range(n):
            step(0)

    class Noop:
        def step(self):
            pass

    def python_floor():
        step = Noop().step
        for _ in range(n):
            step()

    tb = best(batched, a.repeat) / n
    t1 = best(one_by_one, a.repeat) / n
    t1n = best(one_by_one_n1, a.repeat) / n
    t0 = best(zero_steps, a.repeat) / n
    tf = best(python_floor, a.repeat) / n
    print(f"steps per run             {n}")
    print(f"step({n}) per step      {tb * 1e9:8.1f} ns   (engine only, GIL released)")
    print(f"step() per call           {t1 * 1e9:8.1f} ns")
    print(f"step(1) per call          {t1n * 1e9:8.1f} ns")
    print(f"binding overhead per call {(t1 - tb) * 1e9:8.1f} ns   (step() - batched)")
    print(f"step(0) per call          {t0 * 1e9:8.1f} ns   (the whole binding path, no engine work)")
    print(f"pure-Python no-op call    {tf * 1e9:8.1f} ns   (interpreter floor, for scale)")
    print(f"one-by-one / batched      {t1 / tb:8.2f} x")


if __name__ == "__main__":
    main()
