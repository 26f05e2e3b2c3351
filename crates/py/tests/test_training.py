"""DTNC training from Python: the engine's data set, its LM trainer, and injected weights."""

import json

import numpy as np
import pytest

import evtraction_rs as ev
from conftest import REPO


def test_dataset_shapes_and_labels():
    x, y = ev.dtnc_dataset(max_per_cell=30)
    assert x.dtype == np.float64 and y.dtype == np.float64
    assert x.ndim == 2 and x.shape[1] == 3 and y.shape == x.shape
    assert 100 < x.shape[0] <= 36 * 30
    assert set(np.unique(y)) <= {0.0, 1.0}
    assert np.all(np.abs(x[:, 2]) <= np.pi + 1e-12)  # θ_s in (−π, π]


def test_train_tiny_network_and_drive_test1(short):
    x, y = ev.dtnc_dataset(max_per_cell=30)
    w, report = ev.train_dtnc(x, y, encoding="sincos", epochs=3)
    doc = json.loads(w)
    assert doc["topology"]["inputs"] == 4
    assert report["epochs"] == 3 and len(report["train_mse"]) == 4  # epoch 0 = initial weights
    w2, _ = ev.train_dtnc(x, y, encoding="sincos", epochs=3)
    assert w2 == w  # bit-reproducible
    r = ev.run("test1", dtnc_weights=w, control={"speed_source": "encoder"}, **short)
    assert r.digest != ev.run("test1", control={"speed_source": "encoder"}, **short).digest


def test_injected_layers_reproduce_the_committed_network(short):
    doc = json.loads((REPO / "models" / "dtnc-raw.json").read_text())
    layers = [(np.array(l["weights"]), np.array(l["biases"])) for l in doc["layers"]]
    w = ev.load_dtnc_weights(layers, torque_band_nm=doc["input"]["h_torque_nm"], flux_band_wb=doc["input"]["h_flux_wb"])
    assert json.loads(w)["content_hash"]["hex"] == doc["content_hash"]["hex"]
    a = ev.run("test1", dtnc_weights=w, **short)
    b = ev.run("test1", **short)  # default: the committed raw network
    assert a.digest == b.digest
    sim = ev.Simulation(dtnc_weights=w, **short)
    sim.run_to_end()
    assert sim.digest == b.digest


def test_bad_weights_and_data_raise_config_error():
    with pytest.raises(ev.ConfigError):
        ev.load_dtnc_weights([(np.zeros((10, 3)), np.zeros(10))])
    with pytest.raises(ev.ConfigError):
        ev.load_dtnc_weights([(np.zeros((10, 5)), np.zeros(10)), (np.zeros((10, 10)), np.zeros(10)), (np.zeros((3, 10)), np.zeros(3))])
    with pytest.raises(ev.ConfigError):
        ev.train_dtnc(np.zeros((10, 2)), np.zeros((10, 3)))
    with pytest.raises(ev.ConfigError):
        ev.train_dtnc(np.zeros((10, 3)), np.full((10, 3), 0.5))
    with pytest.raises(ev.ConfigError):
        ev.train_dtnc(np.zeros((10, 3)), np.zeros((10, 3)), encoding="polar")
    with pytest.raises(ev.ConfigError):
        ev.run("test2", dtnc_weights="{}")
