"""Sweep throughput in cases/s: the Rust thread pool (1 and N threads) against a Dask LocalCluster
(1 and N single-threaded worker processes) on the same grid, with the digests checked equal.

    python crates/py/bench/sweep_throughput.py [--cases 48] [--t-end 0.5] [--workers 2] [--chunk 4]

Cluster start-up is timed apart from the sweep; each figure is the best of --repeat runs.
"""

import argparse
import time


def main() -> None:
    import distributed

    import evtraction_rs as ev

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=48, help="grid size (load_final_nm values × 2 controllers)")
    ap.add_argument("--t-end", type=float, default=0.5, help="Test 1 horizon [s] (windows placed inside)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    t = a.t_end
    base = {"scenario": {"t_end_s": t, "load_step_s": 0.6 * t, "window_pre_s": [0.4 * t, 0.6 * t],
                         "window_post_s": [0.8 * t, t]}}
    half = a.cases // 2
    grid = {"control.controller": ["dtc", "dtnc"], "scenario.load_final_nm": [15.0 + 0.1 * i for i in range(half)]}
    n = 2 * half

    def best(run):
        walls, df = [], None
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            df = run()
            walls.append(time.perf_counter() - t0)
        return min(walls), df

    rows, ref = [], None
    for threads in sorted({1, a.workers}):
        w, df = best(lambda: ev.sweep("test1", grid=grid, base=base, threads=threads, chunk=a.chunk, progress=False))
        ref = df if ref is None else ref
        assert df["trace_sha256"].tolist() == ref["trace_sha256"].tolist()
        rows.append((f"Rust pool, {threads} thread(s)", "–", w))
    for workers in sorted({1, a.workers}):
        t0 = time.perf_counter()
        lc = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = distributed.Client(lc)
        start = time.perf_counter() - t0
        try:
            w, df = best(lambda: ev.sweep("test1", grid=grid, base=base, executor=client, chunk=a.chunk,
                                          progress=False))
        finally:
            client.close()
            lc.close()
        assert df["trace_sha256"].tolist() == ref["trace_sha256"].tolist()
        rows.append((f"Dask LocalCluster, {workers} worker process(es)", f"{start:.1f} s", w))
    print(f"{n} cases of a {t} s Test 1 (best of {a.repeat}); digests equal across all rows\n")
    print("| runner | cluster start | sweep wall [s] | cases/s |\n|---|---|---|---|")
    for name, start, w in rows:
        print(f"| {name} | {start} | {w:.2f} | {n / w:.1f} |")


if __name__ == "__main__":
    main()
