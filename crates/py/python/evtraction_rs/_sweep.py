"""Sweeps and Monte Carlo over a grid of config overrides and seeded draws, on any executor.

``evtraction_rs.sweep(...)`` is the entry point. A sweep is the text of a sweep file (the format
of ``sim-cli sweep``: ``scenario``, ``[base]``, ``[grid]``, plus ``[samples]``); the cases and
their draws are built in Rust from that text, by a counter-based generator, so a case is the same
whatever runs it. A task is ``(text, case indices)`` and returns plain dicts (no pickled engine
objects): tasks go to the Rust thread pool, a ``dask.distributed.Client``, a
``concurrent.futures.Executor`` or Ray, and the rows are put back in case order.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
import sys
import time
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

from . import _native

#: The columns every sweep table starts with; parameters sit between ``case`` and these two.
FIXED = ("trace_sha256", "error")
#: Parquet schema-metadata key holding the sweep file text (what resuming checks).
META_KEY = b"evtraction.sweep"

Progress = Union[None, bool, Callable[[int, int], Any]]


def _run_chunk(text: str, indices: Sequence[int]) -> List[Dict[str, Any]]:
    """One task: runs the cases ``indices`` of sweep file ``text`` on one thread of the caller.

    A top-level function of an installed module, so Dask, process pools and Ray ship it by
    reference: workers need the ``evtraction_rs`` wheel, nothing else.
    """
    from evtraction_rs import _native as native

    return native._sweep_run(text, list(indices), 1)


def sweep(
    scenario: str,
    grid: Optional[Mapping[str, Sequence[Any]]] = None,
    samples: Optional[Mapping[str, Any]] = None,
    base: Any = None,
    executor: Any = None,
    chunk: Optional[int] = None,
    *,
    out: Union[None, str, "os.PathLike[str]"] = None,
    progress: Progress = None,
    threads: int = 0,
    checkpoint_s: float = 10.0,
):
    """Runs a grid and/or a Monte Carlo of ``scenario`` and returns a pandas DataFrame.

    Args:
        scenario: a scenario name (``"test1"``, ``"test2"``, ``"open-loop"``).
        grid: ``{"dotted.key": [values]}``: every combination is a case (last key fastest), as in
            ``sim-cli sweep``.
        samples: ``{"n": 1000, "seed": 1, "fields": {"dotted.key": dist}}`` with ``dist`` one of
            ``{"dist": "uniform", "low": a, "high": b}``, ``{"dist": "normal", "mean": m,
            "std": s}``, ``{"dist": "tolerance", "rel": 0.1}`` (nominal ×(1 ± rel), the nominal
            from the config unless ``"nominal"`` is given). Each grid case gets the same ``n``
            draws; case ``g*n + s`` is grid case ``g`` with draw ``s``. One seed fixes every
            draw, whatever the executor or ``chunk``.
        base: the base config: None, a dict (nested dicts are sections) or a TOML path.
        executor: None (the Rust thread pool of this process, ``threads`` threads), a
            ``dask.distributed.Client``, a ``concurrent.futures.Executor`` (threads or
            processes), or ``"ray"`` / the ``ray`` module (Ray must be installed and
            initialised).
        chunk: cases per task (default: about four tasks per worker, at most 64 cases).
        out: a Parquet path. Rows are written there as they arrive (every ``checkpoint_s``
            seconds and at the end, also when interrupted); if it already holds rows of the
            same sweep, those cases are not run again (resume). A file of another sweep is an
            error.
        progress: None (a tqdm bar when tqdm is installed and stderr is a terminal), False,
            True (a bar, or a line on stderr without tqdm), or a callable ``f(done, total)``
            called after each task.
        threads: threads of the Rust pool when ``executor`` is None (0 = all cores).
        checkpoint_s: the least time between two writes of ``out``.

    Returns:
        A DataFrame with one row per case and the columns of ``sweep.csv``: ``case``, the
        parameters, ``trace_sha256``, ``error`` (None, or why the case did not finish — a
        diverging case is a row, not an exception), then every metric leaf (``windows.pre.
        speed_mean_rad_s``, ...). ``df.attrs["sweep"]`` holds the sweep file text.

    Raises:
        ConfigError: a malformed grid/samples table, an unknown scenario or field, a bad base.
    """
    text = _native._sweep_file(scenario, base, grid, samples)
    return run_sweep_text(
        text, executor=executor, chunk=chunk, out=out, progress=progress, threads=threads,
        checkpoint_s=checkpoint_s,
    )


def run_sweep_text(
    text: str,
    executor: Any = None,
    chunk: Optional[int] = None,
    *,
    out: Union[None, str, "os.PathLike[str]"] = None,
    progress: Progress = None,
    threads: int = 0,
    checkpoint_s: float = 10.0,
):
    """As :func:`sweep`, for the text of a sweep file (what ``python -m
    evtraction_rs.distributed`` and ``sim-cli sweep`` read)."""
    import pandas as pd

    plan = _native._sweep_plan(text)
    n = plan["n_cases"]
    params = list(plan["parameters"])
    done: Dict[int, Dict[str, Any]] = {}
    previous = None
    if out is not None and os.path.exists(out):
        previous = _read_previous(out, text)
        for c in previous["case"].tolist():
            done[int(c)] = {}
    todo = [i for i in range(n) if i not in done]
    workers = _workers(executor, threads)
    if chunk is None:
        chunk = max(1, min(64, math.ceil(len(todo) / (4 * workers)))) if executor is not None else max(
            1, min(len(todo), max(8 * workers, math.ceil(len(todo) / 10)))
        )
    if chunk < 1:
        raise ValueError(f"chunk must be at least 1, not {chunk}")
    chunks = [todo[k : k + chunk] for k in range(0, len(todo), chunk)]
    rows: Dict[int, Dict[str, Any]] = {}
    bar = _progress(progress, n, len(done))
    last_write = time.monotonic()

    def table():
        new = pd.DataFrame(list(rows.values())) if rows else None
        frames = [f for f in (previous, new) if f is not None and len(f)]
        if not frames:
            df = pd.DataFrame({"case": pd.Series([], dtype="int64")})
        elif len(frames) == 1:
            df = frames[0]
        else:
            df = pd.concat(frames, ignore_index=True)
        df = _order(df, params).sort_values("case", kind="stable").reset_index(drop=True)
        df.attrs["sweep"] = text
        return df

    completed = False
    try:
        for got in _execute(text, executor, chunks, threads):
            for r in got:
                i = int(r["case"])
                if i in rows or i in done:
                    raise RuntimeError(f"case {i} came back twice")
                rows[i] = r
            if bar is not None:
                bar(len(got))
            if out is not None and time.monotonic() - last_write >= checkpoint_s:
                _write(table(), out, text)
                last_write = time.monotonic()
        completed = True
    finally:
        if bar is not None:
            bar(None)
        if out is not None and rows:
            _write(table(), out, text)
    df = table()
    if completed and df["case"].tolist() != list(range(n)):
        missing = sorted(set(range(n)) - set(df["case"].tolist()))
        raise RuntimeError(f"sweep finished with cases missing: {missing[:10]}")
    return df


def _order(df, params: List[str]):
    """Columns in the order of ``sweep.csv``: case, parameters, digest, error, metrics (sorted)."""
    for c in ("case", *params, *FIXED):
        if c not in df.columns:
            df[c] = None
    head = ["case", *params, *FIXED]
    metrics = sorted(c for c in df.columns if c not in head)
    df = df[head + metrics]
    # A metric a case does not report (e.g. `speed.settled`, written only when false) is NaN,
    # whether the row is fresh or read back from Parquet (which gives None for it).
    for c in metrics:
        if df[c].dtype == object:
            df[c] = df[c].where(df[c].notna(), float("nan"))
    return df


def _read_previous(out, text: str):
    import pyarrow.parquet as pq

    t = pq.read_table(out)
    meta = t.schema.metadata or {}
    if meta.get(META_KEY) != text.encode():
        raise ValueError(
            f"{os.fspath(out)} holds the rows of another sweep (or not of a sweep): "
            "remove it or choose another output to start afresh"
        )
    return t.to_pandas()


def _write(df, out, text: str) -> None:
    """Writes ``df`` to Parquet atomically (a temporary file, then a rename)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(t.schema.metadata or {})
    meta[META_KEY] = text.encode()
    t = t.replace_schema_metadata(meta)
    tmp = f"{os.fspath(out)}.partial"
    pq.write_table(t, tmp)
    os.replace(tmp, out)


def _is_dask_client(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "distributed" and hasattr(x, "scheduler_info")


def _is_ray(x: Any) -> bool:
    return x == "ray" if isinstance(x, str) else getattr(x, "__name__", None) == "ray"


def _workers(executor: Any, threads: int) -> int:
    if executor is None:
        return threads or (os.cpu_count() or 1)
    if _is_dask_client(executor):
        w = executor.scheduler_info().get("workers", {})
        return max(1, sum(int(v.get("nthreads", 1)) for v in w.values()))
    if _is_ray(executor):
        import ray

        return max(1, int(ray.cluster_resources().get("CPU", 1)))
    return int(getattr(executor, "_max_workers", 0) or os.cpu_count() or 1)


def _execute(text: str, executor: Any, chunks: List[List[int]], threads: int) -> Iterator[List[Dict[str, Any]]]:
    """Yields the rows of each chunk as it completes (in any order)."""
    if not chunks:
        return
    if executor is None:
        for c in chunks:
            yield _native._sweep_run(text, c, threads)
    elif _is_dask_client(executor):
        from distributed import as_completed

        # pure=False: a fresh key per task, so two sweeps (or chunkings) never share a result.
        futures = [executor.submit(_run_chunk, text, c, pure=False) for c in chunks]
        try:
            for f in as_completed(futures):
                yield f.result()
        finally:
            executor.cancel([f for f in futures if not f.done()])
    elif _is_ray(executor):
        import ray

        remote = ray.remote(_run_chunk)
        pending = [remote.remote(text, c) for c in chunks]
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                yield ray.get(ready[0])
        finally:
            for r in pending:
                ray.cancel(r)
    elif isinstance(executor, cf.Executor):
        futures = [executor.submit(_run_chunk, text, c) for c in chunks]
        try:
            for f in cf.as_completed(futures):
                yield f.result()
        finally:
            for f in futures:
                f.cancel()
    else:
        raise TypeError(
            "executor must be None, a dask.distributed.Client, a concurrent.futures.Executor or "
            f"'ray', not {type(executor).__name__}"
        )


def _progress(progress: Progress, total: int, initial: int) -> Optional[Callable[[Optional[int]], None]]:
    """A function ``update(k)`` (``k`` more cases done; None closes the bar), or None."""
    if progress is False:
        return None
    if callable(progress):
        count = [initial]

        def call(k: Optional[int]) -> None:
            if k is not None:
                count[0] += k
                progress(count[0], total)

        return call
    if progress is None and not sys.stderr.isatty():
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        tqdm = None
    if tqdm is not None:
        bar = tqdm(total=total, initial=initial, unit="case", desc="sweep")

        def upd(k: Optional[int]) -> None:
            if k is None:
                bar.close()
            else:
                bar.update(k)

        return upd
    count = [initial]

    def line(k: Optional[int]) -> None:
        if k is None:
            sys.stderr.write("\n")
        else:
            count[0] += k
            sys.stderr.write(f"\rsweep: {count[0]}/{total} cases")
        sys.stderr.flush()

    return line


def held(df, target_rad_s: float = 400.0, tol: float = 0.01):
    """The robustness criterion of ``sim-cli robustness`` on a Test 1 sweep table: the mean speed
    within ``tol`` (1 %) of the target in both metric windows, and the run finished."""
    ok = df["error"].isna()
    for w in ("pre", "post"):
        ok &= (df[f"windows.{w}.speed_mean_rad_s"] - target_rad_s).abs() <= tol * abs(target_rad_s)
    return ok


def wilson(k: int, n: int, z: float = 1.959963984540054) -> Tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k/n`` (95 % for the default ``z``)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))

