"""Runs a sweep file on a Dask cluster: ``python -m evtraction_rs.distributed SWEEP.toml --out DIR``.

SWEEP.toml is the file of ``sim-cli sweep`` (``scenario``, ``[base]``, ``[grid]``) with an
optional ``[samples]`` table of seeded Monte-Carlo draws; both tools give the same rows and
digests. ``--scheduler tcp://HOST:8786`` uses a running cluster (``dask scheduler`` +
``dask worker`` on each machine, every worker with the evtraction_rs wheel installed);
``--local N`` starts a LocalCluster of N single-threaded worker processes; neither runs on the
Rust thread pool of this process. Writes DIR/sweep.parquet (resumable: run the same command
again after an interruption and only the missing cases run) and DIR/sweep.csv.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from contextlib import contextmanager
from typing import Any, Iterator, List, Optional

from ._sweep import run_sweep_text


def add_cluster_arguments(ap: argparse.ArgumentParser) -> None:
    """Adds the mutually exclusive ``--scheduler ADDRESS`` / ``--local N`` options."""
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://HOST:8786")
    where.add_argument(
        "--local", metavar="N", type=int, help="start a LocalCluster of N worker processes (one thread each)"
    )


@contextmanager
def cluster_client(scheduler: Optional[str], local: Optional[int]) -> Iterator[Any]:
    """The Dask client for ``--scheduler``/``--local``, or ``None`` (the Rust pool) for neither.

    ``local`` starts a LocalCluster of single-threaded worker processes (the engine is
    single-threaded per case, so one thread per process gives one case per core) with its
    dashboard on a free port. Client and cluster are closed on leaving, also on error.
    """
    if not scheduler and not local:
        yield None
        return
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    if local < 1:
        raise ValueError("--local needs at least 1 worker")
    with LocalCluster(n_workers=local, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            yield client


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m evtraction_rs.distributed",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    ap.add_argument("sweep", metavar="SWEEP.toml", help="sweep file (scenario, [base], [grid], [samples])")
    add_cluster_arguments(ap)
    ap.add_argument("--out", metavar="DIR", default="out/sweep", help="output directory (default out/sweep)")
    ap.add_argument("--chunk", type=int, default=None, help="cases per task (default: ~4 tasks per worker, ≤ 64)")
    ap.add_argument(
        "--threads", type=int, default=0, help="Rust pool threads without --scheduler/--local (0 = all cores)"
    )
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    with open(a.sweep, encoding="utf-8") as f:
        text = f.read()
    os.makedirs(a.out, exist_ok=True)
    parquet = os.path.join(a.out, "sweep.parquet")
    if a.local is not None and a.local < 1:
        ap.error("--local needs at least 1 worker")
    with cluster_client(a.scheduler, a.local) as client:
        if client is not None:
            print(f"distributed: {client}", file=sys.stderr)
        t0 = time.perf_counter()
        df = run_sweep_text(
            text,
            executor=client,
            chunk=a.chunk,
            out=parquet,
            progress=False if a.no_progress else None,
            threads=a.threads,
        )
        wall = time.perf_counter() - t0
    csv = os.path.join(a.out, "sweep.csv")
    df.to_csv(csv, index=False)
    failed = int(df["error"].notna().sum())
    print(f"sweep: {len(df)} cases, {failed} failed, {wall:.1f} s; {parquet}, {csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
