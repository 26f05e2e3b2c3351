"""evtraction_rs — deterministic simulation of IPMSM EV traction drives (DTC/MTPA, SMC).

Python face of the Rust engine ``evtraction``: the physics, control, metrics and writers all run
in Rust; this package only converts configs in and results out.

Quick start (these examples run as doctests; a 0.1 s run here, the paper's run is 1 s)::

    >>> import evtraction_rs as ev
    >>> r = ev.run("test1", scenario={"t_end_s": 0.1}, control={"torque_band_nm": 0.3})
    >>> sorted(r.metrics["windows"])              # metrics.json as a dict
    ['post', 'pre']
    >>> r.trace["speed_mech_rad_s"].dtype, r.units["speed_mech_rad_s"]
    (dtype('float64'), 'rad/s')
    >>> len(r.digest)                             # sha256 of the full-resolution trace
    64
    >>> "t_end_s = 0.1" in r.config               # the effective config, as TOML
    True
    >>> r.to_mcap("trace.mcap")                   # also to_csv, to_json, save(dir)

    >>> sim = ev.Simulation(scenario={"t_end_s": 0.1})
    >>> sim.step(1000)                            # 1000 control periods, in Rust, without the GIL
    >>> psi_d, psi_q, speed_mech, theta_mech = sim.state()
    >>> round(sim.time, 6)
    0.02

Config convention (``run``, ``config``, ``Simulation``): ``config`` is None, a dict whose nested
dicts are TOML sections, or a path to a TOML file; keyword overrides are applied over it —
``section=dict`` merges field by field, ``a__b__c=value`` (or ``**{"a.b.c": value}``) sets one
dotted field, and ``None`` removes a field so that it takes its default. ``config(...)`` prints the
effective TOML with every default.

Errors derive from ``EvtractionError``: ``ConfigError`` and ``UnknownScenarioError`` are also
``ValueError``; ``DivergenceError`` and ``InternalError`` are ``RuntimeError``; ``OutputError``
is ``OSError``.

DTNC training: ``X, y = dtnc_dataset()`` (the engine's data set), ``w, report = train_dtnc(X, y)``
(the engine's Levenberg–Marquardt) or ``w = load_dtnc_weights([(W1, b1), (W2, b2), (W3, b3)])``
(weights trained elsewhere, PyTorch layout); then ``run("test1", dtnc_weights=w)``.

Sweeps and Monte Carlo: ``sweep("test1", grid={...}, samples={...}, executor=client)`` returns a
pandas DataFrame with the columns of ``sim-cli sweep``'s sweep.csv, on the Rust thread pool, a
``dask.distributed.Client``, a ``concurrent.futures.Executor`` or Ray; ``out="x.parquet"`` makes
it resumable. ``python -m evtraction_rs.distributed SWEEP.toml --local 2 --out DIR`` runs a sweep
file on a cluster (docs/MONTE_CARLO.md).

Your own controller in the loop: ``snapshot()``/``restore()`` on ``Simulation`` and
``VehicleSimulation`` (exact; both also pickle), and gymnasium environments in
``evtraction_rs.envs`` (``import evtraction_rs.envs`` registers ``evtraction/IPMSM-DTC-v0``,
``evtraction/IPMSM-Duty-v0``, ``evtraction/EV-SharedInverter-v0``; docs/GYM.md).

Figures of the paper: ``python -m evtraction_rs.figures test1 --out DIR [--format pdf]``, or
``evtraction_rs.figures.plot_test1(r.trace, DIR)`` (returns the matplotlib Figures).
"""

from ._native import (
    SCENARIOS,
    ConfigError,
    DivergenceError,
    EvtractionError,
    InternalError,
    OutputError,
    Result,
    Simulation,
    Snapshot,
    UnknownScenarioError,
    VehicleSimulation,
    __version__,
    config,
    dtnc_dataset,
    load_dtnc_weights,
    run,
    scenarios,
    train_dtnc,
)
from ._sweep import sweep

__all__ = [
    "SCENARIOS",
    "ConfigError",
    "DivergenceError",
    "EvtractionError",
    "InternalError",
    "OutputError",
    "Result",
    "Simulation",
    "Snapshot",
    "UnknownScenarioError",
    "VehicleSimulation",
    "__version__",
    "config",
    "dtnc_dataset",
    "load_dtnc_weights",
    "run",
    "scenarios",
    "sweep",
    "train_dtnc",
]
