"""Validation on the SHIPPED bags (bags/README.md): compare's acceptance, and the
"add the effect and watch the error fall" story.

* ``mgt-twin compare bags/hot_start_heat --json``: compare's JSON keys; the baseline twin is
  outside the band on compressor outlet pressure and temperature in at least one failing
  window, inside it on shaft speed;
* ``bags/hot_start_clean`` (no effect): every signal ``within_uncertainty`` -- the noise floor;
* the same heat bag compared with ``--effect turbine_compressor_heat``: back inside the band;
* ``bags/speed_steps`` (no effect, starts at a steady state): inside the band;
* the shipped bags are what the current model records (else: re-record, bags/README.md).
"""
import json
import math

import numpy as np
import pytest
from conftest import ROOT, run_cli

from mgt_twin.effects import TurbineToCompressorHeat, parse_effects
from mgt_twin.io.bag import read_bag
from mgt_twin.io.synthetic_bench import simulate_bench
from mgt_twin.model.scenario import load_scenario
from mgt_twin.validation import compare

BAGS = ROOT / "bags"
HEAT, CLEAN, STEPS = BAGS / "hot_start_heat", BAGS / "hot_start_clean", BAGS / "speed_steps"
ISSUE_KEYS = {"mean_rel_error_pct", "max_rel_error_pct", "uncertainty_pct", "within_uncertainty",
              "failing_windows", "samples_used", "samples_masked"}
EXTRA_KEYS = {"bias", "bias_pct", "nrmse", "failing_time_s", "unit"}
OUTPUTS = {"compressor_outlet_temperature", "compressor_outlet_pressure", "recuperator_cold_outlet_temperature",
           "recuperator_cold_outlet_pressure", "turbine_inlet_temperature", "turbine_inlet_pressure",
           "turbine_outlet_temperature", "turbine_outlet_pressure", "recuperator_hot_outlet_temperature",
           "recuperator_hot_outlet_pressure", "shaft_speed", "air_mass_flow", "electrical_power"}


@pytest.fixture(scope="module")
def heat_cli():
    """The acceptance command, run as a user runs it."""
    proc = run_cli("compare", str(HEAT), "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def heat_rec(cfg):
    return read_bag(HEAT, cfg)


@pytest.fixture(scope="module")
def heat_fx(cfg, heat_rec):
    return compare(heat_rec, cfg, parse_effects(["turbine_compressor_heat"]))


@pytest.fixture(scope="module")
def clean(cfg):
    return compare(CLEAN, cfg)


def test_json_format(heat_cli):
    assert set(heat_cli) == {"signals", "overall"}
    assert set(heat_cli["signals"]) == OUTPUTS          # boundary (inlet T/p) and input (fuel) are not scored
    for name, v in heat_cli["signals"].items():
        assert ISSUE_KEYS | EXTRA_KEYS <= set(v), name
        assert v["samples_used"] == 4001 and v["samples_masked"] == 0
        assert isinstance(v["within_uncertainty"], bool)
        for a, b in v["failing_windows"]:
            assert b - a >= 2.0 - 1e-9
    ov = heat_cli["overall"]
    assert {"bag", "samples", "duration_s", "all_within_uncertainty", "worst_signal", "initial_state",
            "samples_masked", "effects"} <= set(ov)
    assert ov["samples"] == 4001 and ov["effects"] == []
    assert ov["initial_state"]["kind"] == "hot"


def test_shipped_heat_bag_fails_on_compressor_outlet(heat_cli):
    s = heat_cli["signals"]
    for name in ("compressor_outlet_pressure", "compressor_outlet_temperature"):
        assert not s[name]["within_uncertainty"], name
        assert len(s[name]["failing_windows"]) >= 1, name
    p2, t2 = s["compressor_outlet_pressure"], s["compressor_outlet_temperature"]
    # the paper's "> 2 %"; the band is 0.2 % of the transducer's 4 bar full scale (instruments:
    # in the config), 0.39 % of reading averaged over the hot start, so the error is > 5 bands
    assert p2["mean_rel_error_pct"] > 2.0 > 5 * p2["uncertainty_pct"]
    assert p2["bias"] > 0 and t2["bias"] < 0       # bench p2 low AND T2 high: heat into the compressor
    assert s["shaft_speed"]["within_uncertainty"] and s["shaft_speed"]["failing_windows"] == []


LIGHT_OFF_S = 60.0     # s: the hot start's light-off transient (fuel and speed ramps begin)


def test_shipped_clean_bag_within_uncertainty(clean, cfg):
    bad = {k: (v["mean_rel_error_pct"], v["uncertainty_pct"]) for k, v in clean["signals"].items()
           if not v["within_uncertainty"]}
    assert not bad
    assert clean["overall"]["all_within_uncertainty"]
    # the noise floor: at every sample the bag's pressure noise has sigma = sigma_per_accuracy x the
    # declared band (Table 2: 0.2 % of the transducer's full scale), the twin none, so the mean
    # |error| of a twin without model error is E|N(0, sigma)| = sigma sqrt(2/pi), i.e. sqrt(2/pi) x
    # sigma_per_accuracy x the mean band in % of reading; the smoothed inputs and the initial-state
    # fit may add a little, never take any away
    p2 = clean["signals"]["compressor_outlet_pressure"]
    floor = math.sqrt(2 / math.pi) * cfg["sensors.sigma_per_accuracy"] * p2["uncertainty_pct"]
    assert 0.95 * floor < p2["mean_rel_error_pct"] < 1.3 * floor
    # the wall temperature the bag's truth plant started from is the scenario's (config/scenarios)
    wall = load_scenario("hot_start").initial["recuperator_wall_k"]
    assert abs(clean["overall"]["initial_state"]["recuperator_wall_k"] - wall) < 1.5
    for name, v in clean["signals"].items():
        if name != "electrical_power":        # power: short windows at its zero crossing (light-off)
            wins = v["failing_windows"]
            if name == "turbine_outlet_temperature":
                # Known limit: the TOT band is Table 2's class-1
                # tolerance of the reading in degC (0.4 %, floor 1.5 K), narrower than 0.4 % of
                # the reading in K, and the twin's light-off transient (initial state estimated
                # from the bag's first 3 s) leaves short windows in the first ~45 s.  After the
                # light-off there must be none.
                wins = [w for w in wins if w[1] > LIGHT_OFF_S]
            assert wins == [], name


def test_effect_brings_the_heat_bag_back_inside(heat_cli, heat_fx):
    base, fx = heat_cli["signals"], heat_fx["signals"]
    assert heat_fx["overall"]["effects"] == ["turbine_compressor_heat:conductance_w_k=2.5"]
    for name in ("compressor_outlet_pressure", "compressor_outlet_temperature"):
        assert fx[name]["within_uncertainty"], name
        assert fx[name]["failing_windows"] == [], name
        assert fx[name]["mean_rel_error_pct"] < 0.2 * base[name]["mean_rel_error_pct"]
    assert heat_fx["overall"]["all_within_uncertainty"]


def test_shipped_speed_steps_within_uncertainty(cfg):
    res = compare(STEPS, cfg)
    assert res["overall"]["initial_state"]["kind"] == "steady"
    assert res["overall"]["samples"] == 7801
    assert res["overall"]["all_within_uncertainty"], {k: v["mean_rel_error_pct"] for k, v in res["signals"].items()}


def test_shipped_heat_bag_is_what_the_model_records(cfg, heat_rec):
    """A model change makes the shipped bags stale: re-record them (bags/README.md) and update the numbers."""
    meta = heat_rec.metadata
    assert meta["seed"] == 1 and meta["effects"] == ["turbine_compressor_heat:conductance_w_k=2.5"]
    _, _, measured = simulate_bench("hot_start", cfg, [TurbineToCompressorHeat()], seed=1)
    for name in ("compressor_outlet_pressure", "compressor_outlet_temperature", "shaft_speed", "electrical_power"):
        got = heat_rec.signals[name]
        assert np.allclose(got, measured[name], rtol=1e-9, atol=1e-6), (
            f"{name}: bags/hot_start_heat is stale against the current model -- re-record it (bags/README.md)")


def test_closed_loop_on_speed_steps(cfg):
    """--closed-loop: the twin's own TOT controller makes the fuel flow; it is scored too."""
    res = compare(STEPS, cfg, closed_loop=True)
    s = res["signals"]
    assert "fuel_mass_flow" in s and res["overall"]["fuel"].startswith("closed loop")
    assert abs(s["fuel_mass_flow"]["bias_pct"]) < 0.5          # same fuel on average as the bench's controller
    assert res["overall"]["all_within_uncertainty"], {k: v["mean_rel_error_pct"] for k, v in s.items()}
