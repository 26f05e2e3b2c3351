"""A run records itself: ``Result.config`` reproduces the digest, ``save`` writes ``config.toml``,
and the MCAP (LZ4 chunks, chunk index, summary) carries the ``evtraction`` Metadata record, read
back with the official ``mcap`` reader."""

import json

import pytest
from mcap.reader import make_reader

import evtraction_rs as ev

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11


@pytest.mark.parametrize("scenario,t_end", [("test1", 0.1), ("test2", 0.01)])
def test_config_reproduces_the_digest_and_the_mcap_records_it(tmp_path, scenario, t_end):
    r = ev.run(scenario, scenario={"t_end_s": t_end})
    assert f"t_end_s = {t_end}" in r.config
    assert ev.run(scenario, tomllib.loads(r.config)).digest == r.digest
    r.save(tmp_path)
    assert (tmp_path / "config.toml").read_text() == r.config
    assert ev.run(scenario, tmp_path / "config.toml").digest == r.digest

    with open(tmp_path / "trace.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {"lz4"}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        n = sum(1 for _ in reader.iter_messages())
    assert n == len(r) * len(set(r.topics.values()))
    m = meta["evtraction"]
    assert m == r.metadata
    assert m["scenario"] == scenario and m["config"] == r.config and m["trace_sha256"] == r.digest
    assert m["engine_version"] == ev.__version__
    assert m["git_commit"] == "unknown" or len(m["git_commit"]) == 40
    for schema in summary.schemas.values():
        s = json.loads(schema.data)
        assert sorted(s["required"]) == sorted(s["properties"])


def test_stepped_results_carry_their_config(short):
    sim = ev.Simulation(**short)
    sim.step(100)
    assert sim.result().config == sim.config
    car = ev.VehicleSimulation(scenario={"t_end_s": 0.01})
    car.step(10)
    res = car.result()
    assert res.config == car.config and "[scenario]" in res.config
    assert ev.run("test2", tomllib.loads(car.config)).digest == ev.run("test2", scenario={"t_end_s": 0.01}).digest


def _layout_paths(node):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "value" and isinstance(v, str):
                yield v
            else:
                yield from _layout_paths(v)
    elif isinstance(node, list):
        for v in node:
            yield from _layout_paths(v)


@pytest.mark.parametrize("scenario,t_end", [("test1", 0.01), ("test2", 0.005)])
def test_foxglove_layouts_are_current_and_name_real_fields(scenario, t_end):
    import subprocess
    import sys

    from conftest import REPO

    subprocess.run([sys.executable, str(REPO / "scripts" / "foxglove_layouts.py"), "--check"], check=True)
    layout = json.loads((REPO / "docs" / "foxglove" / f"{scenario}.json").read_text(encoding="utf-8"))
    r = ev.run(scenario, scenario={"t_end_s": t_end})
    fields = {f"{topic}.{name.split('.')[-1]}" for name, topic in r.topics.items()}
    paths = set(_layout_paths(layout["configById"]))
    assert paths and paths <= fields, sorted(paths - fields)
    leaves = []

    def walk(node):
        if isinstance(node, str):
            leaves.append(node)
        elif isinstance(node, dict):
            for key in ("first", "second", "layout"):
                if key in node:
                    walk(node[key])
            for tab in node.get("tabs", []):
                walk(tab)

    walk(layout["layout"])
    for tab in layout["configById"].get("Tab!figs", {}).get("tabs", []):
        walk(tab)
    assert leaves and set(leaves) <= set(layout["configById"])
