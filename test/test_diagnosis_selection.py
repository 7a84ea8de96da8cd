"""Forward selection's later rounds (two effects at once): the joint Gauss-Newton
refit, the added-effect margin and the kernel aliases of a chosen set.

The fits run on a synthetic evaluator (no kernel): residuals linear in two effects'
parameters whose signatures nearly coincide, so a coordinate fit that holds the first
effect cannot reach the pair's optimum -- as in a bench-diagnosis case of a worn compressor
with a bearing loss (compressor efficiency 0.904 fitted alone; with the true 2.18 x bearing
loss the pair's optimum is 0.93).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from mgt_twin.diagnosis.objective import Evaluation
from mgt_twin.diagnosis.selection import Fitter, Model, Term, bic, earns_place, forward_select, term_aliases
from mgt_twin.effects import REGISTRY

COMP, BEAR = REGISTRY["compressor_deterioration"], REGISTRY["bearing_windage_loss"]
TRUE = {"efficiency": 0.92, "scale": 2.2}
T = np.linspace(0.0, 1.0, 60)
rng = np.random.default_rng(4)
NOISE = {s: rng.normal(0.0, 1.0, T.size) for s in ("p_el", "tot", "speed")}
# per unit of each parameter's deviation from the truth: the two signatures differ only a little
SIG = {"p_el": (90.0, 3.5), "tot": (-36.0, 0.2), "speed": (24.0, 0.4 + 0.8 * T)}


def _evaluate(settings):
    out = []
    for fx in settings:
        eff, scale = 1.0, 1.0
        for e in fx:
            if type(e) is COMP:
                eff = e.params["efficiency"]
            elif type(e) is BEAR:
                scale = e.params["scale"]
        z = {s: NOISE[s] + a * (eff - TRUE["efficiency"]) + b * (scale - TRUE["scale"]) for s, (a, b) in SIG.items()}
        per = {s: float(np.mean(np.abs(v))) * 0.8 for s, v in z.items()}      # J in bands (0.8 band per sigma)
        signals = {s: {"mean_rel_error_pct": j, "uncertainty_pct": 1.0, "within_uncertainty": j <= 1.0}
                   for s, j in per.items()}
        ev = Evaluation(None, float(np.mean(list(per.values()))), sum(j <= 1.0 for j in per.values()), 3, signals)
        ev.z = z
        out.append(ev)
    return out


def _model(eff: float, scale: float | None) -> Model:
    terms = [Term(COMP, {"efficiency": eff, "flow": 1.0})]
    if scale is not None:
        terms.append(Term(BEAR, {"scale": scale}))
    m = Model(terms)
    m.ev = _evaluate([m.effects()])[0]
    return m


def test_gauss_newton_moves_both_effects_along_their_valley():
    fitter = Fitter(_evaluate, _evaluate([[]])[0])
    # the first effect alone (it absorbed part of the second), the second fitted on top of it
    first = fitter.fit_terms([], [COMP])[0]
    eff_alone = first.terms[0].values["efficiency"]
    held = fitter.fit_terms(first.terms, [BEAR])[0]
    assert abs(eff_alone - TRUE["efficiency"]) > 0.01           # the first effect's fit is biased
    truth = _model(TRUE["efficiency"], TRUE["scale"])
    assert held.ev.j > truth.ev.j + 0.05                         # and the held fit cannot repair it,
    assert fitter.refit(held).ev.j > truth.ev.j + 0.02           # nor a joint coordinate sweep
    joint = held.copy()
    fitter.gauss_newton([joint])
    assert joint.ev.j < truth.ev.j + 0.02
    assert joint.terms[0].values["efficiency"] == pytest.approx(TRUE["efficiency"], abs=0.008)
    assert joint.terms[1].values["scale"] == pytest.approx(TRUE["scale"], rel=0.05)
    assert joint.terms[0].values["flow"] == 1.0                  # a parameter that buys nothing stays neutral
    assert bic(joint.ev, joint.k()) < bic(held.ev, held.k())


def test_forward_selection_finds_both():
    fitter = Fitter(_evaluate, _evaluate([[]])[0])
    floor = 0.8 * math.sqrt(2.0 / math.pi)
    sel = forward_select(fitter, ["compressor_deterioration", "bearing_windage_loss", "thermal_inertia"], floor,
                         lambda e: e.j <= 1.2 * floor and e.within == e.scored)
    assert set(sel.path[-1].names) == {"compressor_deterioration", "bearing_windage_loss"}
    assert len(sel.rounds) >= 2


def _ev(j: float, n: int = 247) -> Evaluation:
    e = Evaluation(None, j, 13, 13, {})
    e.z = {"s": np.zeros(n)}
    return e


def test_an_added_effect_needs_half_the_excess_not_a_whole_floor():
    # bench-diagnosis seed 2, case 30: thermal inertia alone J 0.82, with the true second effect 0.52
    old, new, floor = _ev(0.823), _ev(0.52), 0.416
    assert not earns_place(new, old, floor, 2, 1)               # as a first effect: a whole floor
    assert earns_place(new, old, floor, 2, 1, added=True)
    assert not earns_place(_ev(0.63), old, floor, 2, 1, added=True)    # 0.19 < half of 0.41 excess
    assert not earns_place(_ev(0.49), _ev(0.5278), floor, 3, 2, added=True)   # < 25 % of J


def test_a_chosen_pair_is_listed_under_its_kernel_aliases():
    es, ti, td = REGISTRY["efficiency_scale"], REGISTRY["thermal_inertia"], REGISTRY["turbine_deterioration"]
    m = Model([Term(es, {"compressor": 1.0, "turbine": 0.9122}), Term(ti, {"scale": 2.4})])
    names = [set(a.names) for a in term_aliases(m, [es, ti, td, COMP])]
    assert names == [{"turbine_deterioration", "thermal_inertia"}]
    moved = Model([Term(es, {"compressor": 0.99, "turbine": 0.9122})])    # two entries: no one-class alias
    assert term_aliases(moved, [es, ti, td, COMP]) == []


def test_an_entry_that_is_no_candidate_is_neither_fitted_by_default_nor_drawn_by_the_benchmark():
    from mgt_twin.diagnosis.benchmark import make_cases
    from mgt_twin.diagnosis.search import candidate_effects, default_names
    assert "efficiency_scale" in REGISTRY                        # still registered (--effect, compare, calibrate)
    assert "efficiency_scale" not in default_names()
    assert {"compressor_deterioration", "turbine_deterioration"} <= set(candidate_effects())
    drawn = {n for c in make_cases(400, 0) if c["kind"] in ("single", "two") for n, _ in c["truth"]}
    assert drawn <= set(candidate_effects()) and "efficiency_scale" not in drawn


@pytest.mark.parametrize("name", sorted(n for n, c in REGISTRY.items() if not c.diagnosis_candidate))
def test_what_a_non_candidate_moves_a_candidate_moves_alone(name):
    """The promise of ``diagnosis_candidate = False``: every kernel column the entry moves
    is moved by one candidate effect alone, so no one-effect hypothesis is lost."""
    from mgt_twin.diagnosis.search import candidate_effects
    from mgt_twin.diagnosis.selection import p_row
    cls = REGISTRY[name]
    assert cls.why_not_candidate
    neutral = p_row([])

    def cols(c, key):
        t = Term.neutral(c)
        lo, hi = c.search[key]
        t.values[key] = lo if t.values[key] != lo else hi
        return set(np.flatnonzero(p_row([t.effect()]) != neutral))
    for key in cls.search:
        mine = cols(cls, key)
        assert mine and any(mine == cols(REGISTRY[c], k) for c in candidate_effects() for k in REGISTRY[c].search), key


def _zev(j: float, shift: float) -> Evaluation:
    """An evaluation whose residuals differ from ``_zev(., 0)``'s by ``shift`` on 10 samples."""
    e = Evaluation(None, j, 13, 13, {})
    e.z = {"s": np.r_[np.full(10, shift), np.zeros(40)]}
    return e


def test_model_error_widens_what_a_run_cannot_tell_apart():
    """Two heat paths 2.3 apart in noise units (D^2) on a twin whose best fit leaves J 0.46
    against a floor of 0.415 (bench-diagnosis seed 2, case 27): apart in noise alone, not in
    noise and the twin's model error together; the pair then is ambiguous, not a confident
    answer naming one of them."""
    from types import SimpleNamespace

    from mgt_twin.diagnosis.pipeline import on_run_aliases
    from mgt_twin.diagnosis.verdict import ALIAS_D2, model_error_variance, prediction_d2
    tch, ihs = REGISTRY["turbine_compressor_heat"], REGISTRY["intake_heat_soak"]
    chosen = Model([Term(tch, {"conductance_w_k": 5.0})], _zev(0.46, 0.0))
    other = Model([Term(ihs, {"conductance_w_k": 7.0, "tau_s": 30.0})], _zev(0.47, math.sqrt(0.23)))
    assert prediction_d2(chosen.ev, other.ev) == pytest.approx(2.3)
    var = model_error_variance(0.46, 0.415)
    assert var == pytest.approx((0.46 / 0.415) ** 2)
    assert model_error_variance(0.40, 0.415) == 1.0                 # at or below the floor: noise only
    assert prediction_d2(chosen.ev, other.ev, var) < ALIAS_D2 < prediction_d2(chosen.ev, other.ev)
    sel = SimpleNamespace(alternatives=[], aliases=[], round1=[chosen, other], rounds=[[chosen, other]])
    assert on_run_aliases(sel, chosen) == []                        # noise alone: told apart
    assert [m.names for m in on_run_aliases(sel, chosen, error_variance=var)] == [other.names]
    # the same test for a two-effect answer, against the last round's pairs
    loss, gen = REGISTRY["turbine_casing_heat_loss"], REGISTRY["generator_heat_to_intake"]
    pair = Model([Term(loss, {"conductance_w_k": 6.6}), Term(tch, {"conductance_w_k": 5.0})], _zev(0.46, 0.0))
    rival = Model([Term(loss, {"conductance_w_k": 6.5}), Term(gen, {"fraction": 0.7})], _zev(0.47, 0.4))
    idle = Model([Term(loss, {"conductance_w_k": 6.5}), Term.neutral(gen)], _zev(0.47, 0.0))
    sel2 = SimpleNamespace(alternatives=[], aliases=[], round1=[], rounds=[[], [pair, rival, idle]])
    assert [m.names for m in on_run_aliases(sel2, pair, error_variance=var)] == [rival.names]
