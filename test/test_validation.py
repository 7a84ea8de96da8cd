"""Validation: a clean bag is inside the bands; a bag with the heat effect is not."""
import json

import pytest

from mgt_twin.benchdata import bench_record
from mgt_twin.config import load_config
from mgt_twin.effects import TurbineToCompressorHeat
from mgt_twin.validation import compare


@pytest.fixture(scope="module")
def cfg():
    return load_config()


@pytest.fixture(scope="module")
def clean(tmp_path_factory, cfg):
    bag = bench_record("hot_start", tmp_path_factory.mktemp("v") / "clean", seed=11, cfg=cfg)
    return compare(bag, cfg)


@pytest.fixture(scope="module")
def heated(tmp_path_factory, cfg):
    bag = bench_record("hot_start", tmp_path_factory.mktemp("v") / "heat", effects=[TurbineToCompressorHeat()],
                       seed=12, cfg=cfg)
    return compare(bag, cfg)


KEYS = {"mean_rel_error_pct", "max_rel_error_pct", "bias", "nrmse", "uncertainty_pct", "within_uncertainty",
        "failing_windows", "samples_used", "samples_masked"}


def test_format(clean):
    json.dumps(clean)
    assert set(clean) == {"signals", "overall"}
    assert "compressor_inlet_temperature" not in clean["signals"]      # boundary, not scored
    for v in clean["signals"].values():
        assert KEYS <= set(v)
        assert v["samples_used"] == 4001 and v["samples_masked"] == 0


def test_clean_bag_within_uncertainty(clean):
    bad = {k: (v["mean_rel_error_pct"], v["uncertainty_pct"]) for k, v in clean["signals"].items()
           if not v["within_uncertainty"]}
    assert not bad
    assert clean["overall"]["all_within_uncertainty"]
    assert clean["overall"]["initial_state"]["kind"] == "hot"
    assert abs(clean["overall"]["initial_state"]["recuperator_wall_k"] - 700.0) < 2.0
    assert clean["signals"]["compressor_outlet_pressure"]["failing_windows"] == []


def test_heat_effect_detected(heated):
    s = heated["signals"]
    for name in ("compressor_outlet_pressure", "compressor_outlet_temperature"):
        assert not s[name]["within_uncertainty"], name
        assert len(s[name]["failing_windows"]) >= 1
        a, b = s[name]["failing_windows"][0]
        assert b - a >= 2.0
    assert s["compressor_outlet_pressure"]["mean_rel_error_pct"] > 2.0
    assert s["compressor_outlet_pressure"]["bias"] > 0          # the adiabatic twin over-predicts p2
    assert s["shaft_speed"]["within_uncertainty"] and s["shaft_speed"]["failing_windows"] == []


def test_twin_with_the_effect_matches_again(tmp_path, cfg):
    bag = bench_record("hot_start", tmp_path / "heat", effects=[TurbineToCompressorHeat()], seed=13, cfg=cfg)
    res = compare(bag, cfg, effects=[TurbineToCompressorHeat()])
    assert res["signals"]["compressor_outlet_pressure"]["within_uncertainty"]
    assert res["signals"]["compressor_outlet_temperature"]["within_uncertainty"]


def test_steady_start_bag_within_uncertainty(tmp_path, cfg):
    bag = bench_record("speed_steps", tmp_path / "ss", seed=5, cfg=cfg)
    res = compare(bag, cfg)
    assert res["overall"]["initial_state"]["kind"] == "steady"
    assert res["overall"]["all_within_uncertainty"], {k: v["mean_rel_error_pct"] for k, v in res["signals"].items()}
