"""The truth engine's gas tables against Cantera itself, and its maps against the MOOSE data."""
from __future__ import annotations

import numpy as np
import pytest

ct = pytest.importorskip("cantera")

from mgt_truth import maps, thermo  # noqa: E402


@pytest.fixture(scope="module")
def tables():
    return thermo.gas_tables()


@pytest.fixture(scope="module")
def gas():
    return ct.Solution(thermo.MECHANISM)


def _cantera_state(gas, t, f):
    gas.TPY = t, thermo.P_STD_PA, thermo.product_mass_fractions(gas, float(thermo.z_from_f(f)))
    return gas


def test_tables_are_linear_in_the_burnt_fuel_fraction(tables):
    """h, cp (and R) of complete-combustion products are exactly linear in z: the interior
    nodes lie on the line through the end nodes (what the interpolation relies on)."""
    w = tables.z_nodes / tables.z_nodes[-1]
    for tab in (tables.h, tables.cp):
        line = tab[:, :1] + (tab[:, -1:] - tab[:, :1]) * w
        assert np.max(np.abs(tab - line)) <= 1e-9 * np.max(np.abs(tab)) + 1e-6
    rl = tables.r[0] + (tables.r[-1] - tables.r[0]) * w
    assert np.max(np.abs(tables.r - rl)) < 1e-9
    # s0 carries the ideal-mixing term, linear in z only up to a constant in T (cancels in isentropic steps)
    s_off = tables.s0 - (tables.s0[:, :1] + (tables.s0[:, -1:] - tables.s0[:, :1]) * w)
    assert np.max(np.ptp(s_off, axis=0)) < 1e-6


def test_interpolation_against_cantera(tables, gas):
    """h within 1 J/kg, cp within 0.01 %, entropy differences within 0.01 J/(kg K), at random
    temperatures and fuel-air ratios off the grid nodes."""
    rng = np.random.default_rng(7)
    for t, f in zip(rng.uniform(250.0, 1800.0, 40), rng.uniform(0.0, 0.045, 40)):
        z = thermo.z_from_f(f)
        g = _cantera_state(gas, t, f)
        assert abs(float(tables.h_of(t, z)) - g.enthalpy_mass) < 1.0
        assert abs(float(tables.cp_of(t, z)) / g.cp_mass - 1.0) < 1e-4
        s1 = g.entropy_mass
        g2 = _cantera_state(gas, t + 137.0, f)
        ds = float(tables.s0_of(t + 137.0, z) - tables.s0_of(t, z))
        assert abs(ds - (g2.entropy_mass - s1)) < 0.01
        assert abs(float(tables.r_of(z)) - ct.gas_constant / g.mean_molecular_weight) < 1e-6


def test_air_transport_against_cantera(tables, gas):
    for t in (300.0, 612.3, 1033.7):
        gas.TPX = t, thermo.P_STD_PA, thermo.AIR_X
        mu, k, pr = tables.transport_air(t)
        assert abs(float(mu) / gas.viscosity - 1.0) < 1e-4
        assert abs(float(k) / gas.thermal_conductivity - 1.0) < 1e-4


@pytest.mark.parametrize("t_in,pr,f", [(288.15, 3.0, 0.0), (1020.0, 1 / 2.6, 0.018), (700.0, 1.5, 0.01)])
def test_isentropic_step_against_cantera(tables, gas, t_in, pr, f):
    """T_out of an isentropic change at frozen composition: Cantera's SP setter vs the tables' Newton."""
    z = thermo.z_from_f(f)
    g = _cantera_state(gas, t_in, f)
    s = g.entropy_mass
    g.SP = s, thermo.P_STD_PA * pr
    assert abs(float(tables.t_isentropic(np.array(t_in), pr, z)) - g.T) < 0.01
    # and T from h
    assert abs(float(tables.t_from_h(np.array(g.enthalpy_mass), z, g.T + 80.0)) - g.T) < 1e-4


def test_lower_heating_value(tables, gas):
    """LHV of the bench gas (90 % CH4, 9.3 % C2H6, 0.7 % CO2): from the species' heats of
    formation at 298.15 K, H2O as vapour (~48.7 MJ/kg)."""
    y = thermo._mass_fractions(gas, thermo.FUEL_X)
    lhv = {"CH4": 50.03e6, "C2H6": 47.51e6}      # NIST / standard tables, per kg of species
    expect = sum(y[gas.species_index(s)] * v for s, v in lhv.items())
    assert abs(tables.lhv_j_kg / expect - 1.0) < 0.003


def test_compressor_map_reproduces_the_moose_lines():
    """The normalised map returns every MOOSE point (up to the reference head) within 0.1 %."""
    cm = maps.compressor_map(0.2495)
    for n, phi, h in cm.lines:
        got, x = cm.lookup(np.full(phi.shape, n), phi)
        keep = x <= 1.0
        assert np.max(np.abs(got[keep] - h[keep])) < 1e-3
    assert abs(cm.pr_raw_des - 3.228) < 0.002
    # head rises with speed at every line coordinate (no wiggles between the lines)
    assert np.all(np.diff(cm.h_tab, axis=0) >= -1e-12)


def test_turbine_lines_collapse():
    tf = maps.turbine_flow()
    assert tf.spread < 0.04
    pr = np.linspace(1.0, 5.0, 400)
    phi = tf.phi(pr)
    assert phi[0] == 0.0 and np.all(np.diff(phi) >= 0.0)
    assert abs(float(tf.phi(np.array(maps.TURBINE_PR_REF))) - 1.0) < 1e-9


def test_map_provenance():
    data = maps.load_map_data()
    for kind, prefix in (("compressor", "rp_comp_"), ("turbine", "rp_turb_")):
        lines = data[kind]["lines"]
        assert [ln["speed_rpm"] for ln in lines] == [50000, 60000, 70000, 80000, 90000]
        for ln in lines:
            src = ln["source"]
            assert src["repo"] == "idaholab/moose" and prefix in src["path"] and len(src["commit"]) == 40
            assert len(ln["mass_flow_kg_s"]) == len(ln["pressure_ratio"]) >= 12
