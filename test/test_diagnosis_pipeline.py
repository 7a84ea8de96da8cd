"""A diagnosis that is honest on data the twin did not make.

The bags here are recorded (in memory) from the benchmark's truth engine -- the shipped
config with changed UA, bearing and turbine losses (``benchmark.TRUTH_CHANGES``), not the
twin -- with instrument noise, on the 60-90 s scenarios of the separating-test library.
The candidate sets are kept small so the tests stay short on a loaded 2-core machine; the
full library runs in ``mgt-twin bench-diagnosis``.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from mgt_twin.diagnosis import benchmark, diagnose
from mgt_twin.diagnosis.benchmark import near_engine, record
from mgt_twin.diagnosis.objective import Evaluation
from mgt_twin.diagnosis.scoring import metrics
from mgt_twin.diagnosis.verdict import at_noise, decide
from mgt_twin.effects import parse_effect
from mgt_twin.effects.base import Effect
from mgt_twin.model.layout import P


@pytest.fixture(scope="module")
def truth(cfg):
    return near_engine(cfg)


def _sig(within: bool, err: float = 0.1) -> dict:
    return {"mean_rel_error_pct": err, "uncertainty_pct": 1.0, "within_uncertainty": within}


def test_explained_needs_every_signal_within_band():
    """J below the noise floor is not enough when a signal is still outside its band."""
    good = Evaluation(None, 0.3, 3, 3, {"a": _sig(True), "b": _sig(True), "c": _sig(True)})
    one_out = Evaluation(None, 0.3, 2, 3, {"a": _sig(True), "b": _sig(True), "c": _sig(False, 1.5)})
    assert at_noise(good, 0.4)
    assert not at_noise(one_out, 0.4)
    assert not at_noise(Evaluation(None, 0.49, 3, 3, good.signals), 0.4)    # above 1.2 x floor
    v, _ = decide(one_out, one_out, [{"spec": "x:a=1", "kind": "plant"}], [], 0.4)
    assert v == "partial"
    v, _ = decide(good, None, [], [], 0.4)
    assert v == "none"
    base = Evaluation(None, 2.0, 0, 3, {"a": _sig(False, 2), "b": _sig(False, 2), "c": _sig(False, 2)})
    assert decide(base, None, [], [], 0.4)[0] == "outside_library"
    assert decide(base, good, [{"spec": "x:a=1", "kind": "plant"}],
                  [{"terms": [{"spec": "y:b=2"}]}], 0.4)[0] == "ambiguous"


def test_fuel_flowmeter_three_percent_low_is_an_instrument_fault(cfg, truth):
    rec, _ = record(truth, "diag_speed_step", [parse_effect("fuel_mass_flow.scale:factor=0.97")], seed=3)
    res = diagnose(rec, cfg, ["fuel_mass_flow.scale", "recuperator_fouling", "combustor_inefficiency",
                                      "turbine_outlet_temperature.bias", "bearing_windage_loss"], separate=False)
    assert res["verdict"] == "instrument", res["message"]
    term = res["chosen"]["terms"][0]
    assert term["channel"] == "fuel_mass_flow" and term["form"] == "scale"
    assert term["parameters"]["factor"] == pytest.approx(0.97, abs=0.005)


class _CombustorPressureLoss(Effect):
    """Test-local, NOT registered: the combustor pressure loss doubled (P.FX_DP_CC, a
    channel no library effect uses)."""

    name = "test_combustor_dp"
    defaults = {"scale": 2.5}
    bounds = {"scale": (0.5, 5.0)}
    neutral = {"scale": 1.0}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_DP_CC] *= self.params["scale"]


def test_unregistered_effect_is_never_explained(cfg, truth):
    rec, _ = record(truth, "diag_speed_step", [_CombustorPressureLoss(scale=4.0)], seed=5)
    res = diagnose(rec, cfg, ["recuperator_fouling", "recuperator_heat_loss", "bearing_windage_loss",
                                      "turbine_compressor_heat", "combustor_inefficiency"], separate=False)
    assert res["baseline"]["signals_within"] < res["baseline"]["signals_scored"]     # it is visible
    assert res["verdict"] in ("outside_library", "ambiguous"), res["message"]
    assert res["verdict"] != "explained"
    if res["verdict"] == "outside_library":
        assert "bands" in res["signature"]["paragraph"]


def test_two_effects_are_recovered_in_one_call(cfg, truth):
    fx = [parse_effect("recuperator_fouling:ua_scale=0.8"), parse_effect("bearing_windage_loss:scale=2.2")]
    rec, _ = record(truth, "diag_speed_step", fx, seed=7)
    res = diagnose(rec, cfg, ["recuperator_fouling", "bearing_windage_loss", "recuperator_heat_loss",
                                      "combustor_inefficiency", "turbine_compressor_heat"], separate=False)
    assert res["chosen"] is not None
    assert set(res["chosen"]["effects"]) == {"recuperator_fouling", "bearing_windage_loss"}, res["message"]
    vals = {t["effect"]: t["parameters"] for t in res["chosen"]["terms"]}
    assert vals["recuperator_fouling"]["ua_scale"] == pytest.approx(0.8, abs=0.03)
    assert vals["bearing_windage_loss"]["scale"] == pytest.approx(2.2, rel=0.15)


def test_benchmark_draw_and_metrics():
    cases = benchmark.make_cases(200, seed=1)
    kinds = [c["kind"] for c in cases]
    assert 0.12 < kinds.count("none") / 200 < 0.28 and 0.04 < kinds.count("two") / 200 < 0.16
    assert 0.04 < kinds.count("instrument") / 200 < 0.16
    rows = [{"kind": "none", "verdict": "none", "truth": [], "top1": None, "top1_correct": False,
             "top3_correct": False, "wrong_confident": False, "magnitude_error": None, "seconds": 1.0, "strong": False},
            {"kind": "none", "verdict": "partial", "truth": [], "top1": "x", "top1_correct": False,
             "top3_correct": False, "wrong_confident": False, "magnitude_error": None, "seconds": 1.0, "strong": False},
            {"kind": "single", "verdict": "explained", "truth": ["a:k=1"], "top1": "a", "top1_correct": True,
             "top3_correct": True, "wrong_confident": False, "magnitude_error": 0.1, "seconds": 3.0, "strong": True}]
    m = metrics(rows)
    assert m["false_alarm_rate"] == 0.5 and m["detection_rate"] == 1.0 and m["top1_strong_single"] == 1.0
    assert m["median_magnitude_error"] == 0.1 and m["confusion"]["none"] == {"none": 1, "x": 1}
    json.dumps(m)


def test_an_alias_on_its_own_run_is_ambiguous_and_a_speed_step_isolates_it(cfg, truth):
    """A bearing loss on a steady hold is exactly a P_el bias (the IRB holds N, the fuel and TOT
    are fixed: the extra loss only lowers P_el): the run cannot tell them apart, so the verdict
    is ``ambiguous`` with both in the isolation class, never a confident ``instrument``.  On a
    speed step the loss follows N^2 and the bias does not: the same effect is isolated."""
    fx = [parse_effect("bearing_windage_loss:scale=2.2")]
    names = ["bearing_windage_loss", "electrical_power.bias", "recuperator_fouling"]
    rec, _ = record(truth, "diag_steady_hold", fx, seed=11)
    res = diagnose(rec, cfg, names, separate=False)
    assert res["verdict"] == "ambiguous", res["message"]
    group = [set(c) for c in res["isolation_class"]]
    assert {"bearing_windage_loss"} in group and {"electrical_power.bias"} in group, res["isolation_class"]
    assert {"recuperator_fouling"} not in group
    d2 = {tuple(a["effects"]): a["prediction_difference_D2"] for a in res["alternatives"]}
    assert all(v is not None and v < 2.0 for v in d2.values()), d2
    rec, _ = record(truth, "diag_speed_step", fx, seed=11)
    res = diagnose(rec, cfg, names, separate=False)
    assert res["verdict"] == "explained", res["message"]
    assert res["chosen"]["effects"] == ["bearing_windage_loss"] and res["alternatives"] == []
    assert res["chosen"]["terms"][0]["parameters"]["scale"] == pytest.approx(2.2 * 1.03, rel=0.1)
    bias = next(r for r in res["ranking"] if r["effects"] == ["electrical_power.bias"])
    assert bias["prediction_difference_D2"] > 2.0


def test_a_lag_nobody_can_see_is_an_alias_on_a_steady_hold(cfg, truth):
    """On a steady hold a heat soak's lag is invisible: ``intake_heat_soak`` (G, tau) predicts
    what ``turbine_compressor_heat`` (G) does.  Its second parameter costs it more than 2 of
    BIC, so only the prediction distance of the run (D^2 < 2) names it: without that test this
    bag was ``explained`` by the one-parameter heat path."""
    rec, _ = record(truth, "diag_steady_hold", [parse_effect("turbine_compressor_heat:conductance_w_k=6")], seed=11)
    res = diagnose(rec, cfg, ["turbine_compressor_heat", "intake_heat_soak", "recuperator_fouling"],
                           separate=False)
    assert res["verdict"] == "ambiguous", res["message"]
    assert res["isolation_class"] == [["turbine_compressor_heat"], ["intake_heat_soak"]]    # best first
    alt = res["alternatives"][0]
    assert alt["BIC"] - res["chosen"]["BIC"] > 2.0 and alt["prediction_difference_D2"] < 2.0
