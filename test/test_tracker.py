"""The streaming health tracker's estimator (mgt_twin.diagnosis.tracker) on readings whose
truth is known by construction: noise at the instruments' Table 2 sigma, plus an instrument
fault or not.  The end-to-end case (a bank of engines on a shipped bag) is test_shadow's."""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.diagnosis.tracker import HealthTracker, library
from mgt_twin.model.contract import load_contract

LEVELS = {"compressor_outlet_temperature": 450.0, "compressor_outlet_pressure": 3.0e5,
          "recuperator_cold_outlet_temperature": 800.0, "recuperator_cold_outlet_pressure": 2.95e5,
          "turbine_inlet_temperature": 1150.0, "turbine_inlet_pressure": 2.9e5,
          "turbine_outlet_temperature": 920.0, "turbine_outlet_pressure": 1.05e5,
          "recuperator_hot_outlet_temperature": 560.0, "recuperator_hot_outlet_pressure": 1.02e5,
          "shaft_speed": 10_000.0, "air_mass_flow": 0.15, "electrical_power": 9000.0}


def _run(cfg, fault=None, seconds=300.0, seed=0):
    """Feed the tracker ``seconds`` of 10 Hz readings: the twin at constant levels, the bench
    the same plus noise (and ``fault(name, twin) -> reading``), in chunks of 2 s."""
    con = load_contract()
    cands, bank = library(cfg)
    tr = HealthTracker(cfg, cands, settle_s=60.0)
    rng = np.random.default_rng(seed)
    sigma = cfg["sensors.sigma_per_accuracy"]
    named = None
    for a in range(0, int(seconds * 10), 20):
        t = np.arange(a, a + 20) / 10.0
        twin = {n: np.full(20, v) for n, v in LEVELS.items()}
        meas = {}
        for n, y in twin.items():
            truth = fault(n, y) if fault else y
            meas[n] = truth + rng.standard_normal(20) * sigma * con.signals[n].accuracy(cfg, truth)
        out = tr.update(t, meas, twin, {n: np.repeat(y[None], len(bank), axis=0) for n, y in twin.items()})
        named = named or out
    return tr, named


def test_noise_alone_names_nothing(cfg):
    tr, named = _run(cfg)
    assert named is None
    assert tr.estimates()[0]["explained"] < 0.5


@pytest.mark.parametrize("factor", [0.97, 0.985])
def test_a_power_meter_gain_is_named_with_its_strength(cfg, factor):
    tr, named = _run(cfg, lambda n, y: y * factor if n == "electrical_power" else y)
    assert named is not None and named["name"] == "electrical_power.scale" and named["t_s"] <= 62.0, named
    best = tr.estimates()[0]
    assert best["name"] == "electrical_power.scale"
    assert abs(best["value"] - factor) < 3.0 * best["sd"] and abs(best["value"] - factor) < 0.15 * (1 - factor)


def test_a_thermocouple_bias_is_named_not_a_scale(cfg):
    tr, named = _run(cfg, lambda n, y: y + 6.0 if n == "turbine_outlet_temperature" else y)
    assert named is not None and named["name"] == "turbine_outlet_temperature.bias", named
    best = tr.estimates()[0]
    assert abs(best["value"] - 6.0) < 3.0 * best["sd"] + 0.05 * 6.0, best
