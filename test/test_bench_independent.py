"""``bench-diagnosis --truth independent`` (mgt_twin.diagnosis.independent_truth): cases on the
independent truth engine (mgt_truth), calibrated on a healthy history of other schedules and
diagnosed against the healthy baseline, with no same-schedule reference.

Kept lean: the draw, the mapping of every truth fault to the twin effect and parameter it is
scored in, the scoring of alias groups, and two short cases end to end.  The benchmark's
figures themselves come from ``mgt-twin bench-diagnosis --truth independent --cases 80``.
"""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.diagnosis import independent_truth as it
from mgt_twin.diagnosis import scoring as bm
from mgt_twin.effects import REGISTRY, fault_class


def test_cases_are_drawn_from_the_seed_with_every_kind():
    a, b = it.make_cases(80, 3), it.make_cases(80, 3)
    assert a == b and a != it.make_cases(80, 4)
    kinds = {c["kind"] for c in a}
    assert kinds == {"none", "single", "two", "instrument"}
    for c in a:
        assert c["scenario"] == it.TEST_SCHEDULE and c["ambient_c"] in it.TEST_AMBIENT_C
        assert c["ambient_c"] not in {amb for _, amb in it.TRAIN}      # an ambient no training run had
        assert c["scenario"] not in {s for s, _ in it.TRAIN}           # a schedule no training run had
        assert len(c["faults"]) == {"none": 0, "single": 1, "two": 2, "instrument": 1}[c["kind"]]


@pytest.mark.parametrize("name", sorted(it.PLANT_DRAWS))
def test_every_truth_fault_is_scored_in_a_parameter_of_its_twin_effect(name):
    """The truth fault names a twin effect, and the strength is stated in one of that effect's
    parameters: otherwise the magnitude error would compare unlike quantities."""
    import mgt_truth
    key, (lo, hi) = it.PLANT_DRAWS[name]
    fault = mgt_truth.parse_faults([f"{name}:{key}={0.5 * (lo + hi):.4g}"])[0]
    aux = {"m_leak": np.full(3, 2e-3), "P_fric": np.full(3, 30.0), "P_wind": np.full(3, 10.0)}
    run = type("R", (), {"aux": aux})()
    healthy = type("R", (), {"aux": {k: v / 1.5 for k, v in aux.items()}})()
    twin, param, value = it.twin_equivalent(fault, run, healthy)
    assert twin in REGISTRY, twin
    assert param in REGISTRY[twin].defaults, (twin, param, sorted(REGISTRY[twin].defaults))
    assert np.isfinite(value) and value != bm._neutral(twin, param)


@pytest.mark.parametrize("name, key, _", it.INSTRUMENT_DRAWS)
def test_instrument_draws_are_twin_instrument_faults(name, key, _):
    cls = fault_class(name)
    assert key in cls.defaults


def _res(chosen: list[str], verdict="explained", aliases=(), isolation=()):
    terms = [{"effect": n, "kind": "plant", "parameters": {}} for n in chosen]
    return {"verdict": verdict, "chosen": {"terms": terms, "effects": chosen, "J": 0.4} if chosen else None,
            "aliases": [{"terms": [{"effect": n} for n in a]} for a in aliases],
            "isolation_class": [list(c) for c in isolation],
            "ranking": [{"terms": terms}] if chosen else [], "baseline": {"J": 0.9}, "wall_time_s": 1.0}


def test_group_hit_and_strict_top1_are_scored_apart():
    case = {"case": 0, "kind": "single", "scenario": "load_holds"}
    truth = [("combustor_inefficiency", "eta_scale", 0.96)]
    exact = bm.score_truth(case, _res(["combustor_inefficiency"]), truth)
    assert exact["top1_correct"] and exact["top1_group_correct"]
    alias = bm.score_truth(case, _res(["fuel_flow_meter_scale"], aliases=[["combustor_inefficiency"]]), truth)
    assert not alias["top1_correct"] and alias["top1_group_correct"] and not alias["wrong_confident"]
    wrong = bm.score_truth(case, _res(["compressor_fouling"]), truth)
    assert not wrong["top1_correct"] and not wrong["top1_group_correct"] and wrong["wrong_confident"]
    none = bm.score_truth(case, _res([], verdict="none"), truth)
    assert not none["top1_group_correct"] and not none["instrument_named"]


@pytest.fixture(scope="module")
def trained(cfg):
    """Engine 1's healthy history (``it.TRAIN``: hot start and speed steps at 15 degC, the
    part-load survey at 0 and 35 degC; 150 s runs), calibrated on and its baseline learned;
    the runs to diagnose at 30 degC."""
    truths = it._Truths(150.0)
    return truths, it.train(truths, 1, 11, cfg)


def test_held_out_schedule_is_judged_against_the_baseline(trained, cfg):
    """Load holds at 30 degC, a schedule and an ambient the history never had (between the
    part-load survey's 0 and 35 degC): the learned baseline explains most of the calibrated
    twin's miss (J falls by more than half) and the healthy run is within band on at least
    12 of 13 signals; the envelope it was judged in is reported."""
    truths, tr = trained
    out = it.held_out_schedule(1, cfg, seed=11, duration_s=150.0, ambient_c=30.0, truths=truths)
    bare, with_bl = out["calibrated"], out["calibrated_with_baseline"]
    assert with_bl["J"] < 0.5 * bare["J"], out
    assert with_bl["signals_within"] >= 12 and with_bl["signals_within"] > bare["signals_within"], out
    assert bare["envelope"] is None and 0.0 <= with_bl["envelope"]["outside_fraction"] < 1.0, out


def test_a_fault_shows_beyond_the_baseline(trained, cfg):
    """The same schedule with a 20 % loss of recuperator film coefficient: the run departs
    further from the baseline than the healthy one does, and each row carries what the
    benchmark reports (truth in twin terms, signature, envelope, timings)."""
    truths, tr = trained
    base = {"engine": 1, "ambient_c": 30.0, "scenario": it.TEST_SCHEDULE, "noise_seed": 11}
    none, _ = it.run_case(dict(base, case=0, kind="none", faults=[]), truths, cfg, tr)
    fouled, _ = it.run_case(dict(base, case=1, kind="single", faults=["recuperator_fouling:htc_scale=0.8"]),
                            truths, cfg, tr)
    assert fouled["truth"] == ["recuperator_fouling:ua_scale=0.8"]
    assert none["signature_J"] == 0.0 and fouled["signature_J"] > 2.0 * fouled["noise_floor_J"]
    assert fouled["J_base"] > none["J_base"] + 0.1, (none, fouled)
    for row in (none, fouled):
        assert 0.0 <= row["healthy_baseline"]["outside_fraction"] < 1.0 and row["calibrate_seconds"] > 0
    m = bm.metrics([dict(none, strong=False), dict(fouled, strong=True)])
    assert set(m) >= {"false_alarm_rate", "top1_strong_single", "top1_group_strong_single"}
