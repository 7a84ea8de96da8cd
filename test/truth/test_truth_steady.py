"""Steady operating points of the truth engines: Table 1 at 100 krpm, the part-load trend,
the second law in the recuperator.

Tolerances (nominal point, ISO ambient, TOT loop at the design TOT) and why: the truth
engines are two builds of a MICRO-10-class engine, deliberately not tuned to the twin's
numbers, so they must be of the Table 1 class, not equal to it -- P_el 10 kWe +-10 %
(two prototypes of one design differ by that much before calibration), electrical
efficiency 23-27 % (the 25 % target +-2 points), exhaust flow 0.160 kg/s +-5 % (the air
meter's 3 % class plus build spread), TOT 550-600 degC, recuperator effectiveness
0.85-0.90 (MITIS: 90 % target), pressure ratio p2/p1 2.75-3.25 (the design range 2.8-3.2
less the intake heating's corrected-speed loss).
"""
from __future__ import annotations

import numpy as np
import pytest

from mgt_truth import solver, steady
from mgt_truth.simulate import model_for

CAPSTONE_C65 = ((0.75, 0.92), (0.48, 0.84), (0.28, 0.69))   # load fraction -> relative electrical efficiency
TREND_BAND = 0.08


@pytest.fixture(scope="module", params=[1, 2])
def nominal(request):
    return request.param, steady(engine=request.param)


def test_nominal_meets_table_1(nominal):
    eng, sp = nominal
    f = sp.figures
    assert sp.residual < 1e-6
    assert abs(f["speed_rpm"] - 100000.0) < 1.0
    assert 9000.0 <= f["p_el_w"] <= 11000.0, f
    assert 0.23 <= f["eta_el"] <= 0.27, f
    assert 0.152 <= f["exhaust_flow_kg_s"] <= 0.168, f
    assert 823.15 <= f["tot_k"] <= 873.15, f
    assert 0.85 <= f["effectiveness"] <= 0.90, f
    assert 2.75 <= f["pr"] <= 3.25, f
    assert f["tit_k"] > f["tot_k"] + 100.0
    # the tuned references of the config are those of this point
    spec = model_for(eng).spec
    assert abs(f["fuel_kg_s"] / spec["design.fuel_nominal_kg_s"] - 1.0) < 0.01
    assert abs(f["tit_k"] - spec["turbine.t4_des_k"]) < 2.0
    assert abs(f["eta_t"] / spec["turbine.eta_des"] - 1.0) < 1e-3       # at its design blade-speed ratio


def test_engines_differ_by_a_few_percent():
    a, b = steady(engine=1).figures, steady(engine=2).figures
    for k in ("p_el_w", "exhaust_flow_kg_s", "tot_k", "pr", "fuel_kg_s"):
        rel = abs(a[k] / b[k] - 1.0)
        assert 0.001 < rel < 0.08, (k, a[k], b[k])


@pytest.mark.parametrize("eng", [1, 2])
def test_part_load_trend_like_capstone_c65(eng):
    """Part load by speed at the design TOT (how a recuperated micro turbine is run): the
    relative electrical efficiency at 75 / 48 / 28 % load within +-0.08 of the Capstone C65's
    0.92 / 0.84 / 0.69, and falling monotonically with load."""
    model = model_for(eng)
    nom = solver.steady_state(model)
    p0, e0 = nom.figures["p_el_w"], nom.figures["eta_el"]
    loads, rel = [1.0], [1.0]
    y = nom.y
    for n in (0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.65):
        sp = solver.steady_state(model, speed_frac=n, y_guess=y)
        y = sp.y
        loads.append(sp.figures["p_el_w"] / p0)
        rel.append(sp.figures["eta_el"] / e0)
        # second law at every steady point: cold outlet below hot inlet, hot outlet above cold inlet
        a = sp.aux
        assert a["T_cold_out"] < a["T_hot_in"] and a["T_hot_out"] > a["T_cold_in"]
    loads, rel = np.array(loads), np.array(rel)
    assert np.all(np.diff(loads) < 0) and np.all(np.diff(rel) < 0)
    for lf, ref in CAPSTONE_C65:
        got = float(np.interp(lf, loads[::-1], rel[::-1]))
        assert abs(got - ref) <= TREND_BAND, (lf, got, ref)


def test_second_law_at_nominal(nominal):
    _, sp = nominal
    a = sp.aux
    assert a["T_cold_out"] < a["T_hot_in"]
    assert a["T_hot_out"] > a["T_cold_in"]
    assert a["Tw_max"] < a["T_hot_in"] and a["Tw_min"] > a["T_cold_in"]
