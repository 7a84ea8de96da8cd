"""mgt-twin diagnose: the search finds the hidden effect and its strength, and nothing on a clean bag.

The expected answers are not written here: the hidden effect and its true strength are
read from ``bags/README.md`` (the table of how the bags were recorded), and a clean bag
must come out with verdict "none" from the same threshold that accepts the heat bag.
"""
from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, run_cli

from mgt_twin.diagnosis import diagnose, search
from mgt_twin.diagnosis.objective import Evaluation, noise_floor, objective
from mgt_twin.diagnosis.search import Candidate, fit
from mgt_twin.effects import REGISTRY, parse_effect


def hidden_effect(bag: str) -> tuple[str, str, float]:
    """(effect, parameter, true value) of ``bag`` from the recording table of bags/README.md."""
    text = (ROOT / "bags" / "README.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith(f"| `{bag}/`"))
    m = re.search(r"`(\w+):(\w+)=([0-9.]+)`", row)
    assert m, f"no effect spec in the README row of {bag}: {row}"
    return m.group(1), m.group(2), float(m.group(3))


# --- the effects' search declarations ------------------------------------------------------

@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_every_effect_declares_neutral_and_a_search_range_inside_its_bounds(name, cfg):
    from mgt_twin.model.plant import Plant
    cls = REGISTRY[name]
    assert set(cls.neutral) == set(cls.defaults) == set(cls.search)
    for k, (lo, hi) in cls.search.items():
        blo, bhi = cls.bounds.get(k, (-math.inf, math.inf))
        assert blo <= lo < hi <= bhi
        assert lo <= cls.neutral[k] <= hi
    p0 = Plant(cfg, n=1).p
    p = p0.copy()
    cls(**cls.neutral).apply(p)
    assert np.array_equal(p, p0), "the neutral effect must leave the plant's parameters untouched"


# --- the search machinery on synthetic objectives ------------------------------------------

class _FakeEffect:
    name = "fake"
    defaults = {"g": 1.0}
    neutral = {"g": 0.0}

    def __init__(self, g: float) -> None:
        self.params = {"g": g}


def _fake_run(jfun, calls):
    def run(fx):
        x = fx[0].params["g"]
        calls.append(x)
        return Evaluation(None, jfun(x), 0, 1, {})
    return run


@pytest.mark.parametrize("lo, hi, neutral, x_true", [(0.0, 15.0, 0.0, 2.47), (0.85, 1.03, 1.0, 0.9311),
                                                     (0.0, 15.0, 0.0, 14.2)])
def test_fit_finds_a_sharp_minimum_between_grid_points(lo, hi, neutral, x_true):
    cand = Candidate(_FakeEffect, "g", lo, hi, neutral)
    jfun = lambda x: 0.4 + 30.0 * abs(x - x_true) / (hi - lo) + 2.0 * ((x - x_true) / (hi - lo)) ** 2  # noqa: E731
    base = Evaluation(neutral, jfun(neutral), 0, 1, {})
    calls: list[float] = []
    best = fit(cand, _fake_run(jfun, calls), base)
    q = search._quantum(cand)
    assert abs(best.value - x_true) <= q
    assert neutral not in calls                           # the baseline is not run again
    assert len(calls) == len(set(calls)) == len(cand.evals) <= search.GRID_POINTS + search.MAX_REFINE
    assert all(abs(round(c / q) * q - c) < 1e-9 for c in calls)   # values on the printed grid


def _fake_eval(j: float, within: int = 0) -> Evaluation:
    sig = {"a": {"mean_rel_error_pct": j, "uncertainty_pct": 1.0, "within_uncertainty": j <= 1}}
    return Evaluation(1.0, j, within, 1, sig)


@pytest.mark.parametrize("j0, j1, explains", [(6.47, 0.43, True), (6.47, 5.28, False), (0.42, 0.30, False),
                                              (1.2, 0.85, False), (1.6, 0.9, True)])
def test_threshold_needs_a_relative_and_an_absolute_margin(j0, j1, explains, cfg):
    """25 % of the baseline AND more than the noise floor (0.40 for the shipped sensors)."""
    cand = Candidate(REGISTRY["turbine_compressor_heat"], "conductance_w_k", 0.0, 15.0, 0.0)
    e = search._entry(cand, _fake_eval(j1), _fake_eval(j0), noise_floor(cfg))
    assert e["explains"] is explains


def test_objective_is_mean_error_in_band_units():
    res = {"overall": {"bag": "x"}, "signals": {
        "a": {"mean_rel_error_pct": 0.4, "uncertainty_pct": 0.2, "within_uncertainty": False},
        "b": {"mean_rel_error_pct": 1.0, "uncertainty_pct": 4.0, "within_uncertainty": True},
        "c": {"mean_rel_error_pct": None, "uncertainty_pct": None, "within_uncertainty": False}}}
    ev = objective(res)
    assert ev.j == pytest.approx((2.0 + 0.25) / 2) and ev.within == 1 and ev.scored == 2


# --- the shipped bags ----------------------------------------------------------------------

# On the 400 s shipped bags the whole library (16 plant effects, 80 instrument faults) costs
# minutes per run in this one-effect-at-a-time search; these tests fit three candidates, the
# two others that warm the intake or lower its pressure, and every output-channel instrument
# fault (no re-run).  Not here: intake_heat_soak, which at tau_s -> 0 *is*
# turbine_compressor_heat (an ambiguity, which diagnose reports).  Each library
# effect is recovered on its own bag in test/test_effect_library.py.
def _shipped_candidates() -> list[str]:
    from mgt_twin.effects import fault_names
    return (["turbine_compressor_heat", "efficiency_scale", "recuperator_heat_loss", "generator_heat_to_intake",
             "intake_pressure_loss"] + fault_names(("output",)))


@pytest.fixture(scope="module")
def heat(cfg):
    from mgt_twin.io.bag import read_bag
    rec = read_bag(ROOT / "bags" / "hot_start_heat", cfg)
    return rec, diagnose(rec, cfg, _shipped_candidates(), single_round=True)


def test_heat_bag_top_candidate_is_the_hidden_effect(heat):
    _, res = heat
    name, key, true = hidden_effect("hot_start_heat")
    top = res["candidates"][0]
    assert (top["effect"], top["parameter"]) == (name, key)
    assert abs(top["value"] - true) <= 0.3 * true
    assert top["explains"] and res["verdict"] == "explained"
    assert top["signals_within_after"] == res["baseline"]["signals_scored"] or top["J"] < 1.0
    assert res["baseline"]["J"] > 1.0 and top["J"] < res["baseline"]["J"]
    # another intake-side effect may explain a share (lower compressor pressure), but none
    # explains it all, and no single faulty instrument does
    others = [c for c in res["candidates"] if c["explains"] and c["effect"] != name]
    assert all(c["J"] > 1.0 and c["kind"] == "plant" for c in others), [(c["effect"], c["J"]) for c in others]
    assert res["suggestion"] == top["spec"] and top["spec"] in res["next_command"]
    assert {c["effect"] for c in res["candidates"]} == set(_shipped_candidates())
    fell = top["top_signals"]
    assert len(fell) == 3 and all(s["mean_rel_error_pct_after"] < s["mean_rel_error_pct_before"] for s in fell)
    assert "compressor_outlet_pressure" in {s["signal"] for s in fell}
    assert res["evaluations"] == 1 + sum(c["evaluations"] for c in res["candidates"])
    json.dumps(res)


def test_heat_bag_suggested_command_gives_the_reported_improvement(heat, cfg):
    """What the user runs next (compare with the suggested spec) scores what diagnose said."""
    from mgt_twin.validation.compare import compare
    rec, res = heat
    top = res["candidates"][0]
    again = objective(compare(rec, cfg, [parse_effect(res["suggestion"])]))
    assert again.j == pytest.approx(top["J"], abs=1e-3)
    assert again.within == top["signals_within_after"]


def test_clean_bag_no_candidate_explains_it(tmp_path):
    """The candidate set of the shipped-bag tests through the CLI, with --out and the progress bar on."""
    out = tmp_path / "clean.json"
    env = dict(os.environ, MGT_TWIN_PROGRESS="1")
    r = subprocess.run([sys.executable, "-m", "mgt_twin.cli.main", "diagnose", "bags/hot_start_clean", "--out", str(out),
                        "--effects", ",".join(_shipped_candidates())],
                       cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["verdict"] == "none" and summary["next_command"] is None
    full = json.loads(out.read_text())
    assert full["verdict"] == "none" and full["chosen"] is None
    assert {e for row in full["ranking"] for e in row["effects"]} <= set(_shipped_candidates())
    assert full["baseline"]["J"] < 1.0
    assert "no effect is missing" in r.stderr
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("args, word", [
    (["bags/no_such_bag"], "no_such_bag"),
    (["bags/hot_start_clean", "--effects", "turbine_compressor_heat,nosuch"], "nosuch"),
    (["bags/hot_start_clean", "--effects", ","], "--effects"),
    (["bags/hot_start_clean", "--out", "bags"], "--out"),
    (["bags/README.md"], "README.md"),
    (["bags/hot_start_clean", "--effect", "nosuch:x=1"], "nosuch"),
    (["bags/hot_start_clean", "--effects", "efficiency_scale", "--effect", "efficiency_scale:turbine=0.9"],
     "--effects"),
])
def test_bad_input_is_one_line_exit_2(args, word):
    r = run_cli("diagnose", *args, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and word in lines[0], r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_two_missing_effects_are_found_in_two_rounds(tmp_path, cfg):
    """A bench with two pieces of physics the twin lacks: heat into the compressor *and* a
    turbine 5 % below its map.  The first search finds the stronger one but J stays
    above 1 ("partial", and it says to search again on top of it); the second, with that
    effect given, finds the other; with both the twin is back inside every band."""
    from mgt_twin.effects import parse_effects
    from mgt_twin.io.synthetic_bench import bench_record
    truth = parse_effects(["turbine_compressor_heat:conductance_w_k=2.0", "efficiency_scale:turbine=0.95"])
    bag = bench_record("hot_start", tmp_path / "two", truth, seed=11, cfg=cfg)
    names = ["turbine_compressor_heat", "efficiency_scale"]
    r1 = diagnose(bag, cfg, names, single_round=True)
    assert r1["verdict"] == "partial", r1["message"]
    top = r1["candidates"][0]
    assert (top["effect"], top["parameter"]) == ("turbine_compressor_heat", "conductance_w_k")
    assert abs(top["value"] - 2.0) <= 0.3 * 2.0
    assert f"--effect {top['spec']}" in r1["message"]
    r2 = diagnose(bag, cfg, names, given=parse_effects([r1["suggestion"]]), single_round=True)
    assert r2["given_effects"] == [top["spec"]]
    assert {c["effect"] for c in r2["candidates"]} == {"efficiency_scale"}
    assert r2["baseline"]["J"] == pytest.approx(top["J"], abs=1e-3)      # the round-1 twin is the baseline
    best = r2["candidates"][0]
    assert r2["verdict"] == "explained", r2["message"]
    assert best["parameter"] == "turbine" and abs(best["value"] - 0.95) <= 0.01
    assert best["signals_within_after"] == r2["baseline"]["signals_scored"]
    assert r2["next_command"].count("--effect ") == 2
