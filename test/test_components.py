"""Component laws on their own: recuperator forms (Eqs. 12-16), controllers, shaft (Eq. 20)."""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.components import recuperator, shaft
from mgt_twin.control import fuel as fuel_ctl
from mgt_twin.control.fuel import FuelController
from mgt_twin.control.irb import IRBSpeedController
from mgt_twin.model.layout import MAX_CELLS
from mgt_twin.thermo.gas import GasModel
from mgt_twin.thermo.nasa7 import h as h_np

AIR = {"N2": 0.78084, "O2": 0.20946, "AR": 0.00934, "CO2": 0.00036}
FUEL = {"CH4": 0.9, "C2H6": 0.093, "CO2": 0.007}


@pytest.fixture(scope="module")
def gas():
    g = GasModel(AIR, FUEL)
    return g.air.coeffs_s, g.products(0.005).coeffs_s


def _rec(model, c_air, c_gas, m_c, m_h, t_w, ua, cells=1):
    tw = np.full(MAX_CELLS, t_w) if np.isscalar(t_w) else np.asarray(t_w, float)
    dtw = np.zeros(MAX_CELLS)
    mem = np.zeros(4 * MAX_CELLS + 3)          # no memory of a last step
    out = recuperator.step(model, c_air, m_c, 440.0, c_gas, m_h, 850.0, tw, cells, ua, 0.0, 288.15, 2e4, dtw, mem,
                           MAX_CELLS)
    return out, dtw, tw


@pytest.mark.parametrize("m", [0.16, 0.05, 0.02])
def test_paper_form_crosses_wall_when_ua_over_2mcp_and_is_flagged(gas, m):
    """Eqs. 12-13 with UA ~ 18 m c_p: the cold outlet ends hotter than its wall (flagged)."""
    c_air, c_gas = gas
    t_w = 645.0
    (t_c, t_h, q_c, q_h, _, crossed), _, _ = _rec(recuperator.PAPER, c_air, c_gas, m, m * 1.005, t_w, 3000.0)
    cp = h_np(c_air, 541.0) - h_np(c_air, 540.0)        # J/(kg K) of the model's air, mid-recuperator
    assert 3000.0 > 2 * m * cp, (m, cp)     # the regime the case is about: UA above 2 m c_p
    assert t_c > t_w and t_h < t_w and crossed
    # energy bookkeeping of Eqs. 14-15 is exact even then
    assert q_c == pytest.approx(m * (h_np(c_air, t_c) - h_np(c_air, 440.0)), rel=1e-12)


@pytest.mark.parametrize("f", [0.9, 1.1])
def test_paper_form_crosses_the_wall_above_ntu_2(gas, f):
    """Eqs. 12-13 with the outlet in the mean: T_out - T_w = (T_in - T_w)(1 - NTU/2)/(1 + NTU/2), so the
    cold outlet crosses its wall exactly when NTU = UA/(m c_p) exceeds 2 -- checked 10 % either side."""
    c_air, c_gas = gas
    m, t_w = 0.05, 645.0
    cp = h_np(c_air, 543.0) - h_np(c_air, 542.0)        # c_p at the stream's mean temperature
    (t_c, _t_h, *_), _, _ = _rec(recuperator.PAPER, c_air, c_gas, m, m, t_w, f * 2 * m * cp)
    assert (t_c > t_w) == (f > 1), (f, t_c)


def test_paper_form_within_bounds_at_small_ua(gas):
    c_air, c_gas = gas
    (t_c, t_h, *_, crossed), _, _ = _rec(recuperator.PAPER, c_air, c_gas, 0.16, 0.161, 645.0, 100.0)
    assert 440.0 < t_c < 645.0 < t_h < 850.0 and not crossed


@pytest.mark.parametrize("m", [0.16, 0.05, 0.01, 1e-4])
def test_bounded_form_never_crosses_its_walls(gas, m):
    c_air, c_gas = gas
    cells = 12
    t_w = np.linspace(460.0, 830.0, MAX_CELLS)     # a counterflow wall profile
    t_w[cells:] = 0.0
    (t_c, t_h, q_c, q_h, q_l, crossed), dtw, _ = _rec(recuperator.BOUNDED, c_air, c_gas, m, m, t_w, 3300.0, cells)
    assert not crossed
    assert 440.0 <= t_c <= t_w[cells - 1] + 1e-9
    assert t_h >= t_w[0] - 1e-9 and t_h <= 850.0
    # the wall stores exactly what the hot side gives minus what the cold side takes (Eq. 16)
    assert np.sum(dtw[:cells]) * 2e4 / cells == pytest.approx(q_h - q_c, rel=1e-9, abs=1e-9)


def test_irb_limits_and_anti_windup():
    c = IRBSpeedController(kp=60.0, ki=200.0, ramp_rad_s2=523.0, p_gen_max=20e3, p_motor_max=6e3, dt=0.01)
    c.reset(omega=10472.0, p_el=10e3)
    # a huge speed excess drives the power to the generating limit and holds it there
    for _ in range(500):
        p = c.step(omega_meas=12000.0, n_ref_rpm=100000.0)
    assert p == 20e3 and c.limited
    integ_at_limit = c.integ
    for _ in range(500):
        c.step(omega_meas=12000.0, n_ref_rpm=100000.0)
    assert c.integ == integ_at_limit           # no wind-up while saturated
    # back at the reference the output leaves the limit at once (no stored wind-up)
    p = c.step(omega_meas=10472.0, n_ref_rpm=100000.0)
    assert p < 20e3


def test_irb_reference_is_slew_limited():
    c = IRBSpeedController(kp=0.0, ki=0.0, ramp_rad_s2=100.0, p_gen_max=1e5, p_motor_max=1e5, dt=0.01)
    c.reset(omega=1000.0, p_el=0.0)
    c.step(1000.0, n_ref_rpm=100000.0)
    assert c.ref == pytest.approx(1001.0)


def test_fuel_controller_modes_and_bumpless_switch():
    c = FuelController(kp=4.5e-5, ki=1e-6, m_min=2e-5, m_max=1.2e-3, ts=0.1)
    c.reset(8e-4)
    m = c.step(tot_meas=850.0, tot_ref=849.0, mode=fuel_ctl.OPEN_LOOP, m_f_open=6e-4)
    assert m == 6e-4
    m2 = c.step(tot_meas=850.0, tot_ref=849.0, mode=fuel_ctl.CLOSED_LOOP)
    assert m2 == pytest.approx(6e-4, abs=1e-6)          # bumpless: no jump at the switch
    for _ in range(2000):                                # TOT far too low: up to the limit, no wind-up
        m = c.step(tot_meas=500.0, tot_ref=849.0, mode=fuel_ctl.CLOSED_LOOP)
    assert m == 1.2e-3 and c.limited
    m = c.step(tot_meas=849.0 + 5.0, tot_ref=849.0, mode=fuel_ctl.CLOSED_LOOP)
    assert m < 1.2e-3


def test_shaft_conversion_losses():
    assert shaft.conversion_loss(10e3, 0.99, 0.95) == pytest.approx(10e3 / (0.99 * 0.95) - 10e3)
    assert shaft.conversion_loss(-2e3, 0.99, 0.95) == pytest.approx(-2e3 * 0.99 * 0.95 + 2e3)
    assert shaft.balancing_power(30e3, 19e3, 500.0, 0.99, 0.95) == pytest.approx(10.5e3 * 0.99 * 0.95)
