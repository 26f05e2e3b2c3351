"""Monte-Carlo robustness of Test 1: ``python -m evtraction_rs.montecarlo --draws 1000 --out DIR``.

The robustness suite of ``sim-cli robustness`` as a Monte Carlo: each draw scales the
controller's model (R̂_s, L̂_d, L̂_q, Φ̂_f — what the DTC estimator, MTPA and MRAS believe)
uniformly within ±10 % and sets the current-sensor noise σ uniformly in 0–2 A, for every
{encoder, mras} × {pure, hybrid (ω_c = 300 rad/s)} on the conventional DTC (the suite's default
controller). *Held* is the suite's criterion: no divergence and the mean speed within 1 % of the
target in both metric windows. Every combination sees the same draws (common random numbers).

Writes DIR/sweep.parquet (resumable), DIR/sweep.csv, DIR/summary.json, DIR/summary.md (held
fraction with a 95 % Wilson interval, metric percentiles) and DIR/montecarlo.png (the
distributions). ``--local N`` / ``--scheduler ADDRESS`` run it on Dask, else on the Rust pool.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any, Dict, List, Optional

from ._sweep import held, run_sweep_text, wilson
from .distributed import add_cluster_arguments, cluster_client

SOURCES = ("encoder", "mras")
ESTIMATORS = ("pure", "hybrid")
#: Metrics summarised by percentiles (held and lost cases that finished).
METRICS = {
    "windows.pre.speed_mean_rad_s": "speed pre [rad/s]",
    "windows.pre.torque_ripple_std_pct": "torque ripple σ pre [%]",
    "windows.pre.flux_mean_wb": "flux pre [Wb]",
    "observer.pre.speed_error_rms_rad_s": "observer speed RMS pre [rad/s]",
    "observer.pre.angle_error_max_rad": "observer angle max pre [rad]",
}
PERCENTILES = (5, 50, 95)
FIELDS = ("rs", "ld", "lq", "flux_pm")


def sweep_text(draws: int, seed: int = 1, quick: bool = False, controller: str = "dtc") -> str:
    """The sweep file of the Monte Carlo (also written to DIR/montecarlo.toml)."""
    base = f'[base.control]\ncontroller = "{controller}"\n'
    if quick:
        # A 0.1 s Test 1 with the load step and both windows inside it (CI; not at speed yet).
        base += (
            "[base.scenario]\nt_end_s = 0.1\nload_step_s = 0.07\n"
            "window_pre_s = [0.05, 0.06]\nwindow_post_s = [0.08, 0.1]\n"
        )
    fields = "".join(
        f'"control.model_scale.{f}" = {{ dist = "uniform", low = 0.9, high = 1.1 }}\n' for f in FIELDS
    )
    return (
        'scenario = "test1"\n'
        + base
        + "[grid]\n"
        + '"control.speed_source" = ["encoder", "mras"]\n'
        + '"control.flux_estimator" = [{ kind = "pure" }, { kind = "hybrid", corner_rad_s = 300.0 }]\n'
        + f"[samples]\nn = {draws}\nseed = {seed}\n[samples.fields]\n"
        + fields
        + '"sensors.current_noise_std_a" = { dist = "uniform", low = 0.0, high = 2.0 }\n'
    )


def _estimator(v: str) -> str:
    return json.loads(v)["kind"] if isinstance(v, str) and v.startswith("{") else str(v)


def summary(df, target_rad_s: float = 400.0) -> Dict[str, Any]:
    """Held fraction (95 % Wilson interval) and metric percentiles per combination."""
    import numpy as np

    df = df.assign(
        estimator=df["control.flux_estimator"].map(_estimator), held=held(df, target_rad_s)
    )
    out: Dict[str, Any] = {"draws": int(len(df) // 4), "cases": int(len(df)), "combinations": []}
    for s in SOURCES:
        for e in ESTIMATORS:
            g = df[(df["control.speed_source"] == s) & (df["estimator"] == e)]
            k, n = int(g["held"].sum()), int(len(g))
            lo, hi = wilson(k, n)
            def pcts(rows) -> Dict[str, Dict[str, float]]:
                d: Dict[str, Dict[str, float]] = {}
                for m in METRICS:
                    x = rows[m].astype(float).dropna().to_numpy()
                    d[m] = {f"p{p}": (float(np.percentile(x, p)) if len(x) else float("nan")) for p in PERCENTILES}
                return d

            out["combinations"].append(
                {
                    "speed_source": s,
                    "flux_estimator": e,
                    "held": k,
                    "n": n,
                    "fraction": k / n if n else float("nan"),
                    "wilson95": [lo, hi],
                    "diverged": int(g["error"].notna().sum()),
                    "percentiles_held": pcts(g[g["held"]]),
                    "percentiles_finished": pcts(g[g["error"].isna()]),
                }
            )
    return out


def markdown(s: Dict[str, Any]) -> str:
    """The summary as markdown tables."""
    lines = [
        f"{s['draws']} draws × 4 combinations = {s['cases']} cases.",
        "",
        "| speed source | flux estimator | held | fraction | 95 % Wilson interval | diverged |",
        "|---|---|---|---|---|---|",
    ]
    for c in s["combinations"]:
        lo, hi = c["wilson95"]
        lines.append(
            f"| {c['speed_source']} | {c['flux_estimator']} | {c['held']}/{c['n']} | {c['fraction']:.3f} "
            f"| [{lo:.3f}, {hi:.3f}] | {c['diverged']} |"
        )
    lines += ["", "Percentiles p5 / p50 / p95 over the held cases:", ""]
    lines.append("| speed source | flux estimator | " + " | ".join(METRICS.values()) + " |")
    lines.append("|---|---|" + "---|" * len(METRICS))
    for c in s["combinations"]:
        cells = []
        for m in METRICS:
            p = c["percentiles_held"][m]
            cells.append(" / ".join(f"{p[f'p{q}']:.4g}" for q in PERCENTILES))
        lines.append(f"| {c['speed_source']} | {c['flux_estimator']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(df, path: str, target_rad_s: float = 400.0):
    """The distributions: held fraction against R̂_s/R_s, and the CDFs of three metrics."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    df = df.assign(estimator=df["control.flux_estimator"].map(_estimator), held=held(df, target_rad_s))
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    bins = np.linspace(0.9, 1.1, 11)
    mid = 0.5 * (bins[1:] + bins[:-1])
    for s in SOURCES:
        for e in ESTIMATORS:
            g = df[(df["control.speed_source"] == s) & (df["estimator"] == e)]
            label = f"{s} / {e}"
            idx = np.digitize(g["control.model_scale.rs"].to_numpy(), bins) - 1
            h = g["held"].to_numpy()
            frac = [h[idx == i].mean() if (idx == i).any() else np.nan for i in range(len(mid))]
            ax[0, 0].plot(mid, frac, marker="o", label=label)
            for a, m in ((ax[0, 1], "windows.pre.torque_ripple_std_pct"),
                         (ax[1, 0], "observer.pre.speed_error_rms_rad_s")):
                x = np.sort(g.loc[g["held"], m].astype(float).dropna().to_numpy())
                if len(x):
                    a.step(x, np.arange(1, len(x) + 1) / len(x), where="post", label=label)
            err = np.sort((g["windows.pre.speed_mean_rad_s"].astype(float) - target_rad_s).abs().dropna().to_numpy())
            if len(err):
                ax[1, 1].step(np.maximum(err, 1e-4), np.arange(1, len(err) + 1) / len(err), where="post", label=label)
    ax[0, 0].set(xlabel="R̂_s / R_s (bins of 0.02)", ylabel="held fraction", title="held against the R_s error", ylim=(-0.05, 1.05))
    ax[0, 1].set(xlabel="torque ripple σ, pre window [%]", ylabel="CDF (held cases)", title="torque ripple")
    ax[1, 0].set(xlabel="observer speed error RMS, pre window [rad/s]", ylabel="CDF (held cases)", title="MRAS observer error")
    ax[1, 1].set(xscale="log", xlabel="|mean speed − target|, pre window [rad/s]", ylabel="CDF (finished cases)",
                 title="speed error (1 % = 4 rad/s)")
    ax[1, 1].axvline(0.01 * target_rad_s, color="k", lw=0.8, ls="--")
    for a in ax.flat:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=8)
    n = len(df) // 4
    fig.suptitle(f"Test 1 Monte Carlo: {n} draws of R̂_s, L̂_d, L̂_q, Φ̂_f (±10 %) and noise σ (0–2 A)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m evtraction_rs.montecarlo", description=__doc__.split("\n\n")[1])
    ap.add_argument("--draws", type=int, default=1000, help="draws per combination (default 1000)")
    ap.add_argument("--seed", type=int, default=1, help="seed of every draw (default 1)")
    ap.add_argument("--controller", default="dtc", choices=["dtc", "dtnc"], help="switching controller (default dtc)")
    ap.add_argument("--quick", action="store_true", help="a 0.1 s Test 1 (checks the pipeline, not the drive)")
    add_cluster_arguments(ap)
    ap.add_argument("--threads", type=int, default=0, help="Rust pool threads without Dask (0 = all cores)")
    ap.add_argument("--chunk", type=int, default=None, help="cases per task")
    ap.add_argument("--out", default="out/montecarlo", help="output directory (default out/montecarlo)")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    text = sweep_text(a.draws, a.seed, a.quick, a.controller)
    with open(os.path.join(a.out, "montecarlo.toml"), "w", encoding="utf-8") as f:
        f.write(text)
    if a.local is not None and a.local < 1:
        ap.error("--local needs at least 1 worker")
    with cluster_client(a.scheduler, a.local) as client:
        t0 = time.perf_counter()
        df = run_sweep_text(text, executor=client, chunk=a.chunk, out=os.path.join(a.out, "sweep.parquet"),
                            threads=a.threads)
        wall = time.perf_counter() - t0
    df.to_csv(os.path.join(a.out, "sweep.csv"), index=False)
    s = summary(df)
    s["wall_s"] = wall
    s["quick"] = a.quick
    with open(os.path.join(a.out, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(s, f, indent=2)
    md = markdown(s)
    with open(os.path.join(a.out, "summary.md"), "w", encoding="utf-8") as f:
        f.write(md)
    figure(df, os.path.join(a.out, "montecarlo.png"))
    print(md)
    print(f"montecarlo: {len(df)} cases in {wall:.1f} s; {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
