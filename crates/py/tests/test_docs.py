"""Docs that run: every ```python block of README.md and every docstring example of the package.

The README blocks run as written, in a scratch directory, except that the long calls get short
horizons: ``run`` without a ``scenario`` section runs 0.2 s (the metric windows follow the
timeline), ``dtnc_dataset`` keeps at most 30 samples per cell and ``train_dtnc`` stops after
3 epochs. The quickstart's ``Simulation(scenario={"t_end_s": 0.5})`` runs unchanged.
"""

import doctest
import re

import pytest

import evtraction_rs as ev
from conftest import REPO

FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def readme_blocks():
    return FENCE.findall((REPO / "README.md").read_text(encoding="utf-8"))


@pytest.fixture
def short_horizons(monkeypatch, tmp_path):
    """Shortens the long engine calls (see the module docstring) and runs in ``tmp_path``."""
    run, dataset, train = ev.run, ev.dtnc_dataset, ev.train_dtnc

    def short_run(scenario, config=None, **kw):
        if config is None and "scenario" not in kw and scenario in ("test1", "test2"):
            kw["scenario"] = {"t_end_s": 0.2}
        return run(scenario, config, **kw)

    monkeypatch.setattr(ev, "run", short_run)
    monkeypatch.setattr(ev, "dtnc_dataset", lambda config=None, **kw: dataset(config, **{**kw, "max_per_cell": 30}))
    monkeypatch.setattr(ev, "train_dtnc", lambda x, y, **kw: train(x, y, **{**kw, "epochs": min(kw.get("epochs", 3), 3)}))
    monkeypatch.chdir(tmp_path)


def test_readme_has_python_examples():
    assert len(readme_blocks()) >= 2


@pytest.mark.parametrize("index", range(len(readme_blocks())))
def test_readme_python_block_runs(index, short_horizons):
    code = readme_blocks()[index]
    exec(compile(code, f"README.md python block {index + 1}", "exec"), {"__name__": "readme"})


def test_the_quickstart_simulation_runs_half_a_second():
    sim = ev.Simulation(scenario={"t_end_s": 0.5})
    sim.run_to_end()
    m = sim.metrics()
    assert m["windows"]["post"]["t1_s"] == 0.5 and m["windows"]["post"]["t0_s"] > 0.4
    assert m["windows"]["pre"]["t0_s"] == 0.3 and m["windows"]["pre"]["t1_s"] == 0.4


@pytest.mark.parametrize("module", ["evtraction_rs", "evtraction_rs.figures", "evtraction_rs.envs"])
def test_docstring_examples(module, tmp_path, monkeypatch):
    import importlib

    monkeypatch.chdir(tmp_path)
    mod = importlib.import_module(module)
    failed, attempted = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert attempted > 0 and failed == 0


@pytest.mark.parametrize("scenario,t_end", [("test1", 0.01), ("test2", 0.005)])
def test_readme_documents_every_topic_and_field(scenario, t_end):
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    rows = [line for line in readme.splitlines() if line.startswith("| `/")]
    r = ev.run(scenario, scenario={"t_end_s": t_end})
    for name, topic in r.topics.items():
        field = name.split(".")[-1]
        base = topic.rsplit("/", 1)[0] if topic.count("/") > 1 else None
        first_cells = [(x.split(" | ")[0], x) for x in rows]
        row = [x for cell, x in first_cells if f"`{topic}`" in cell or (base and f"`{base}/" in cell)]
        assert row and (field == "t_s" or any(f"`{field}`" in x for x in row)), (topic, field)
