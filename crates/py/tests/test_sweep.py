"""evtraction_rs.sweep: the same rows as `sim-cli sweep` whatever runs them (Rust pool, thread and
process pools, a Dask LocalCluster of worker processes), a worker killed mid-sweep, diverging
cases as rows, resuming from the output Parquet, and the distributed command line."""

import concurrent.futures as cf
import csv
import json
import math
import multiprocessing
import os
import signal
import subprocess
import sys

import pytest

import evtraction_rs as ev
from evtraction_rs import _sweep

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
distributed = pytest.importorskip("distributed")

from conftest import SHORT  # noqa: E402

# dtc/dtnc × two loads × a load that diverges within 0.01 s: 6 cases, 2 of them errors.
GRID = {
    "control.controller": ["dtc", "dtnc"],
    "scenario.load_initial_nm": [15.0, 1.0e5, 12.0],
}
SAMPLES = {
    "n": 3,
    "seed": 11,
    "fields": {
        "control.model_scale.rs": {"dist": "uniform", "low": 0.9, "high": 1.1},
        "motor.lq_h": {"dist": "tolerance", "rel": 0.1},
        "sensors.current_noise_std_a": {"dist": "normal", "mean": 1.0, "std": 0.2},
    },
}
SWEEP_TOML = """
scenario = "test1"
[base.scenario]
t_end_s = 0.1
load_step_s = 0.07
window_pre_s = [0.05, 0.06]
window_post_s = [0.08, 0.1]
[grid]
"control.controller" = ["dtc", "dtnc"]
"scenario.load_initial_nm" = [15.0, 1.0e5, 12.0]
"""
SAMPLES_TOML = """
[samples]
n = 3
seed = 11
[samples.fields]
"control.model_scale.rs" = { dist = "uniform", low = 0.9, high = 1.1 }
"motor.lq_h" = { dist = "tolerance", rel = 0.1 }
"sensors.current_noise_std_a" = { dist = "normal", mean = 1.0, std = 0.2 }
"""


def _cli_sweep(sim_cli, tmp_path, text, name):
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    out = tmp_path / name
    subprocess.run([str(sim_cli), "sweep", "--config", str(f), "--out", str(out), "--threads", "2", "--keep-going"], check=True,
                   capture_output=True)
    with open(out / "sweep.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _cell(s):
    """A sweep.csv cell as a Python value (JSON where it parses, else the text)."""
    if s == "":
        return None
    try:
        return json.loads(s)
    except ValueError:
        return s


def _assert_same_as_csv(df, rows):
    assert list(df.columns) == list(rows[0].keys()), "the columns of sweep.csv"
    assert len(df) == len(rows)
    for r, (_, d) in zip(rows, df.iterrows()):
        for k, s in r.items():
            want, got = _cell(s), d[k]
            if want is None:
                assert got is None or (isinstance(got, float) and math.isnan(got)), (k, got)
            elif k == "error":
                assert isinstance(got, str) and got, (k, got)
            elif isinstance(want, bool):
                assert bool(got) == want, (k, got)
            elif isinstance(want, (int, float)):
                assert float(got) == float(want), (k, got, want)  # bit-exact: shortest round-trip text
            else:
                assert str(got) == str(want), (k, got, want)


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of two single-threaded worker processes, shared by the equality tests."""
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = distributed.Client(lc)
    yield client
    client.close()
    lc.close()


@pytest.fixture(scope="module")
def reference():
    """The grid on the Rust pool of this process."""
    return ev.sweep("test1", grid=GRID, base=SHORT, progress=False)


def test_grid_matches_sim_cli_sweep(sim_cli, tmp_path, reference):
    rows = _cli_sweep(sim_cli, tmp_path, SWEEP_TOML, "grid")
    _assert_same_as_csv(reference, rows)
    # Diverging cases are rows with their error, the others have a digest and metrics.
    bad = reference[reference["error"].notna()]
    assert list(bad["scenario.load_initial_nm"]) == [1.0e5, 1.0e5]
    assert bad["error"].str.contains("diverged").all() and bad["trace_sha256"].isna().all()
    assert reference.loc[reference["error"].isna(), "trace_sha256"].str.len().eq(64).all()
    assert reference["trace_sha256"].nunique() == 4


def test_samples_match_sim_cli_sweep(sim_cli, tmp_path, cluster):
    rows = _cli_sweep(sim_cli, tmp_path, SWEEP_TOML + SAMPLES_TOML, "samples")
    df = ev.sweep("test1", grid=GRID, samples=SAMPLES, base=SHORT, executor=cluster, chunk=4, progress=False)
    assert len(df) == 6 * 3
    _assert_same_as_csv(df, rows)
    # Every grid case sees the same three draws.
    assert df["control.model_scale.rs"].nunique() == 3
    assert df["motor.lq_h"].tolist()[:3] == df["motor.lq_h"].tolist()[3:6]


def _digests(df):
    return list(zip(df["case"], df["trace_sha256"].fillna(""), df["error"].fillna("")))


@pytest.mark.parametrize("chunk", [1, 5])
def test_dask_local_cluster_two_worker_processes(cluster, reference, chunk):
    df = ev.sweep("test1", grid=GRID, base=SHORT, executor=cluster, chunk=chunk, progress=False)
    assert _digests(df) == _digests(reference)
    pd.testing.assert_frame_equal(df, reference)
    assert len(cluster.scheduler_info()["workers"]) == 2


def test_thread_and_process_pools_and_rust_pool_chunking(reference):
    with cf.ThreadPoolExecutor(2) as ex:
        a = ev.sweep("test1", grid=GRID, base=SHORT, executor=ex, chunk=4, progress=False)
    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        b = ev.sweep("test1", grid=GRID, base=SHORT, executor=ex, chunk=1, progress=False)
    c = ev.sweep("test1", grid=GRID, base=SHORT, chunk=1, threads=1, progress=False)
    for df in (a, b, c):
        pd.testing.assert_frame_equal(df, reference)


def test_ray_when_installed(reference):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True)
    try:
        df = ev.sweep("test1", grid=GRID, base=SHORT, executor="ray", chunk=2, progress=False)
    finally:
        ray.shutdown()
    pd.testing.assert_frame_equal(df, reference)


def test_worker_killed_mid_sweep_loses_and_duplicates_nothing():
    # 20 half-second Test 1 cases in tasks of two: each task takes about a tenth of a second.
    grid = {"control.controller": ["dtc", "dtnc"], "scenario.load_final_nm": [16.0 + i for i in range(10)]}
    base = {"scenario": {"t_end_s": 0.5, "load_step_s": 0.3, "window_pre_s": [0.2, 0.3],
                         "window_post_s": [0.4, 0.5]}}
    want = ev.sweep("test1", grid=grid, base=base, progress=False)
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = distributed.Client(lc)
    try:
        pids = client.run(os.getpid)
        killed = []

        def kill_one(done, total):
            if killed:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append((busy[0], done))

        df = ev.sweep("test1", grid=grid, base=base, executor=client, chunk=2, progress=kill_one)
        assert killed and killed[0][1] < 20, "a worker was killed while it had cases to run"
        with pytest.raises(ProcessLookupError):
            os.kill(pids[killed[0][0]], 0)
        assert df["case"].tolist() == list(range(20))  # none lost, none twice
        pd.testing.assert_frame_equal(df, want)
    finally:
        client.close()
        lc.close()


class _Interrupt(Exception):
    pass


class _Counting(cf.ThreadPoolExecutor):
    """A thread pool that counts the cases submitted to it."""

    def __init__(self):
        super().__init__(2)
        self.cases = 0

    def submit(self, fn, *args, **kwargs):
        self.cases += len(args[1])
        return super().submit(fn, *args, **kwargs)


def test_interrupted_sweep_resumes_from_its_parquet(tmp_path, reference):
    out = tmp_path / "sweep.parquet"

    def stop(done, total):
        if done >= 4:
            raise _Interrupt

    with pytest.raises(_Interrupt):
        ev.sweep("test1", grid=GRID, base=SHORT, chunk=2, threads=1, out=out, progress=stop, checkpoint_s=0.0)
    part = pd.read_parquet(out)
    assert part["case"].tolist() == [0, 1, 2, 3]
    with _Counting() as ex:
        df = ev.sweep("test1", grid=GRID, base=SHORT, executor=ex, chunk=1, out=out, progress=False)
    assert ex.cases == 2, "only the cases not in the Parquet ran"
    pd.testing.assert_frame_equal(df, reference)
    back = pd.read_parquet(out)
    assert _digests(back) == _digests(reference)
    # A finished sweep runs nothing again; another sweep's file is refused.
    with _Counting() as ex:
        again = ev.sweep("test1", grid=GRID, base=SHORT, executor=ex, out=out, progress=False)
    assert ex.cases == 0 and _digests(again) == _digests(reference)
    with pytest.raises(ValueError, match="another sweep"):
        ev.sweep("test1", grid={"control.controller": ["dtc"]}, base=SHORT, out=out, progress=False)


def test_bad_sweeps_raise_config_errors():
    with pytest.raises(ev.ConfigError, match="samples.n"):
        ev.sweep("test1", samples={"n": 0, "fields": {"motor.ld_h": {"dist": "tolerance", "rel": 0.1}}})
    with pytest.raises(ev.ConfigError, match="samples.fields.motor.nope"):
        ev.sweep("test1", samples={"n": 2, "fields": {"motor.nope": {"dist": "tolerance", "rel": 0.1}}})
    with pytest.raises(ev.ConfigError, match="grid"):
        ev.sweep("test1", grid={"control.controller": "dtc"})
    with pytest.raises(TypeError, match="executor"):
        ev.sweep("test1", grid={"scenario.t_end_s": [0.01]}, executor=object(), progress=False)


def test_wilson_interval():
    lo, hi = _sweep.wilson(950, 1000)
    assert lo < 0.95 < hi and 0.93 < lo and hi < 0.965
    assert _sweep.wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12) and _sweep.wilson(10, 10)[1] == pytest.approx(1.0)


def test_distributed_command_line(tmp_path, reference):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP_TOML)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "evtraction_rs.distributed", str(f), "--local", "1", "--out",
                        str(out), "--no-progress"], capture_output=True, text=True, check=True)
    assert "6 cases, 2 failed" in r.stdout
    df = pd.read_parquet(out / "sweep.parquet")
    assert _digests(df) == _digests(reference)
    assert (out / "sweep.csv").is_file()


def test_monte_carlo_report_pipeline(tmp_path):
    from evtraction_rs import montecarlo

    text = montecarlo.sweep_text(draws=2, seed=3, quick=True)
    df = _sweep.run_sweep_text(text, progress=False)
    assert len(df) == 8 and df["error"].isna().all()
    draws = df[[f"control.model_scale.{f}" for f in montecarlo.FIELDS] + ["sensors.current_noise_std_a"]]
    assert draws.iloc[:2].values.tolist() == draws.iloc[6:].values.tolist()  # same draws per combination
    assert ((draws.iloc[:, :4] >= 0.9) & (draws.iloc[:, :4] <= 1.1)).all().all()
    s = montecarlo.summary(df)
    assert [(c["speed_source"], c["flux_estimator"]) for c in s["combinations"]] == [
        ("encoder", "pure"), ("encoder", "hybrid"), ("mras", "pure"), ("mras", "hybrid")]
    for c in s["combinations"]:
        lo, hi = c["wilson95"]
        assert c["n"] == 2 and lo <= c["fraction"] <= hi
        p = c["percentiles_finished"]["windows.pre.torque_ripple_std_pct"]
        assert p["p5"] <= p["p50"] <= p["p95"]
    assert "| encoder | pure |" in montecarlo.markdown(s)
    png = montecarlo.figure(df, str(tmp_path / "mc.png"))
    assert os.path.getsize(png) > 10_000
