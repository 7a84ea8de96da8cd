"""Tabulated thermo (``mgt_twin/thermo/tables.py``) against Cantera, to 1e-6 relative.

Cantera (GRI-Mech 3.0) is the oracle, with the products built here from the element
balance at each fuel-air ratio -- not from the tables' mixing rule, which is what is
being checked.  "Relative" is taken against the size of each quantity: h (sensible,
zero at 298.15 K) against c_p T, the enthalpy content at T, so the check does not divide
by the zero crossing at 298.15 K; s° and T against themselves.  Temperatures are drawn
off the grid nodes, over the table's working range and at both sides of 1000 K.
"""
from __future__ import annotations

import cantera as ct
import numpy as np
import pytest

from mgt_twin.thermo import tables
from mgt_twin.thermo.gas import GasModel

AIR_X = {"N2": 0.78084, "O2": 0.20946, "AR": 0.00934, "CO2": 0.00036}
FUEL_X = {"CH4": 0.900, "C2H6": 0.093, "CO2": 0.007}
REL = 1e-6
T0 = 298.15
_rng = np.random.default_rng(7)
TEMPS = np.concatenate([_rng.uniform(250.0, 2500.0, 60), [999.9, 1000.0, 1000.1, 252.5, 2497.5]])


@pytest.fixture(scope="module")
def gm():
    return GasModel(AIR_X, FUEL_X)


@pytest.fixture(scope="module")
def tabs(gm):
    ka = gm.kernel_arrays()
    return tables.build(ka["c_air"], ka["c_nu"], gm.stoichiometric_far())


@pytest.fixture(scope="module")
def ctgas():
    return ct.Solution("gri30.yaml")


def _ct_products(g, far):
    """Mass fractions of 1 kg air + far kg fuel, burnt completely (element balance)."""
    g.TPX = T0, ct.one_atm, AIR_X
    y_air = g.Y.copy()
    g.TPX = T0, ct.one_atm, FUEL_X
    y = (y_air + far * g.Y) / (1.0 + far)
    el = {e: sum(y[k] / g.molecular_weights[k] * g.n_atoms(k, e) for k in range(g.n_species))
          for e in ("C", "H", "O", "N", "Ar")}
    x = {"CO2": el["C"], "H2O": el["H"] / 2.0, "N2": el["N"] / 2.0, "AR": el["Ar"],
         "O2": max(el["O"] / 2.0 - el["C"] - el["H"] / 4.0, 0.0)}
    g.TPX = T0, ct.one_atm, x
    return g.Y.copy()


def _ct_props(g, y, t):
    """(sensible h, c_p, s°) of composition y at t, mass basis, standard state."""
    g.TPY = T0, ct.one_atm, y
    h_ref = g.enthalpy_mass
    g.TPY = t, ct.one_atm, y
    s0 = float(np.sum(y * g.standard_entropies_R * ct.gas_constant / g.molecular_weights))
    return g.enthalpy_mass - h_ref, g.cp_mass, s0


def _fars(gm):
    st = gm.stoichiometric_far()
    return (0.0, 0.005, 0.012, 0.025, st)


def test_h_cp_s0_match_cantera(gm, tabs, ctgas):
    worst = {"h": 0.0, "cp": 0.0, "s0": 0.0}
    for far in _fars(gm):
        y = _ct_products(ctgas, far)
        w = tables.mixture_weight(far, tabs.far_st)
        for t in TEMPS:
            h, cp, s0 = _ct_props(ctgas, y, t)
            worst["h"] = max(worst["h"], abs(tables.h_tab(tabs.tab, w, t) - h) / (cp * t))
            worst["cp"] = max(worst["cp"], abs(tables.cp_tab(tabs.tab, w, t) - cp) / cp)
            worst["s0"] = max(worst["s0"], abs(tables.s0_tab(tabs.tab, w, t) - s0) / abs(s0))
    assert max(worst.values()) < REL, worst


def test_t_from_h_matches_cantera(gm, tabs, ctgas):
    worst = 0.0
    for far in _fars(gm):
        y = _ct_products(ctgas, far)
        w = tables.mixture_weight(far, tabs.far_st)
        for t in TEMPS:
            h, _, _ = _ct_props(ctgas, y, t)
            worst = max(worst, abs(tables.t_from_h_tab(tabs.tab, tabs.inv, tabs.inv_h0, tabs.inv_dh, w, h) - t) / t)
    assert worst < REL, worst


def test_mixture_weight_ends_and_linearity(gm, tabs):
    """w(0) = 0, w(far_st) = 1; a mixing rule that is wrong by the (1 + far) factor fails
    the Cantera check above at far = 0.025 by ~2e-4 (so that check has teeth)."""
    st = tabs.far_st
    assert tables.mixture_weight(0.0, st) == 0.0
    assert tables.mixture_weight(st, st) == pytest.approx(1.0, rel=1e-15)
    far = 0.025
    y = np.array([tables.h_tab(tabs.tab, tables.mixture_weight(far, st), 1200.0),
                  tables.h_tab(tabs.tab, far / st, 1200.0)])
    assert abs(y[0] - y[1]) / abs(y[0]) > 10 * REL
