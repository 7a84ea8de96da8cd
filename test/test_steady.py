"""Calibration to Table 1 and the steady-state JSON of ``mgt-twin steady``."""
from __future__ import annotations

import json

import cantera as ct
import pytest
from conftest import run_cli

STATIONS = ("compressor_inlet", "compressor_outlet", "recuperator_cold_outlet", "turbine_inlet",
            "turbine_outlet", "recuperator_hot_outlet")
KEYS = ("power_el_kw", "eta_el", "speed_rpm", "air_mass_flow_kg_s", "exhaust_mass_flow_kg_s",
        "fuel_mass_flow_kg_s", "pressure_ratio", "tit_c", "tot_c", "recuperator_effectiveness",
        "energy_balance_residual", "compressor_power_kw", "turbine_power_kw", "bearing_loss_kw", "stations")


@pytest.fixture(scope="module")
def steady_json():
    proc = run_cli("steady", "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_json_has_every_key(steady_json):
    for k in KEYS:
        assert k in steady_json, k
    for s in STATIONS:
        assert set(steady_json["stations"][s]) >= {"t_c", "p_pa", "mass_flow_kg_s"}


def test_table1_bounds(steady_json):
    s = steady_json
    assert s["power_el_kw"] == pytest.approx(10.0, rel=0.01)
    assert abs(s["eta_el"] - 0.25) <= 0.005
    assert s["exhaust_mass_flow_kg_s"] == pytest.approx(0.160, rel=0.02)
    assert s["speed_rpm"] == pytest.approx(100000.0, rel=1e-6)
    assert s["recuperator_effectiveness"] == pytest.approx(0.90, abs=0.01)
    assert 0.0 < s["recuperator_dp_cold_frac"] < 0.04
    assert 0.0 < s["recuperator_dp_hot_frac"] < 0.04
    assert 500.0 <= s["tit_c"] <= 950.0
    assert abs(s["energy_balance_residual"]) < 1e-3
    assert s["events"] == []


def _cantera_h(y_mass: dict, t_k: float) -> float:
    gas = ct.Solution("gri30.yaml")
    gas.TPY = t_k, ct.one_atm, y_mass
    return gas.enthalpy_mass


def test_stations_consistent_with_cantera(steady_json, nominal):
    """Recompute station enthalpies with Cantera: compressor and turbine powers and the
    combustor energy balance must follow from the reported stations (independent thermo)."""
    s = steady_json
    st = s["stations"]
    gas = nominal.plant.gas
    air = dict(gas.air.y)
    far = s["fuel_mass_flow_kg_s"] / s["air_mass_flow_kg_s"]
    prod = dict(gas.products(far).y)
    m_a, m_g, m_f = s["air_mass_flow_kg_s"], s["exhaust_mass_flow_kg_s"], s["fuel_mass_flow_kg_s"]
    assert m_g == pytest.approx(m_a + m_f, rel=1e-12)
    assert st["turbine_inlet"]["mass_flow_kg_s"] == pytest.approx(m_g)
    h = {k: _cantera_h(air if k in STATIONS[:3] else prod, v["t_c"] + 273.15) for k, v in st.items()}
    # compressor: shaft work + turbine-to-compressor heat = air enthalpy rise (Eq. 8 at steady state)
    q_tc = s["q_turbine_to_compressor_kw"] * 1e3
    lhs = m_a * (h["compressor_outlet"] - h["compressor_inlet"])
    assert lhs == pytest.approx(s["compressor_power_kw"] * 1e3 + q_tc, rel=2e-4)
    # recuperator: heat given by the hot side = heat taken by the cold side (adiabatic, Eq. 16)
    q_cold = m_a * (h["recuperator_cold_outlet"] - h["compressor_outlet"])
    q_hot = m_g * (h["turbine_outlet"] - h["recuperator_hot_outlet"])
    assert q_cold == pytest.approx(q_hot, rel=2e-4)
    # turbine: enthalpy drop = shaft power + casing heat loss (ambient + to compressor), Eq. 11
    q_loss = s["q_turbine_loss_ambient_kw"] * 1e3 + q_tc
    assert m_g * (h["turbine_inlet"] - h["turbine_outlet"]) == pytest.approx(s["turbine_power_kw"] * 1e3 + q_loss, rel=2e-4)
    # shaft: Eq. 20 at steady state
    p_net = s["turbine_power_kw"] - s["compressor_power_kw"] - s["bearing_loss_kw"] - s["conversion_loss_kw"]
    assert p_net == pytest.approx(s["power_el_kw"], rel=1e-6)
    # pressures fall along the flow path except across the compressor
    p = [st[k]["p_pa"] for k in STATIONS]
    assert p[1] > p[2] > p[3] and p[4] > p[5] > st["compressor_inlet"]["p_pa"] * 0.99


def test_eta_el_is_power_over_fuel_power(steady_json, nominal):
    lhv = nominal.plant.gas.lhv()
    s = steady_json
    assert s["eta_el"] == pytest.approx(s["power_el_kw"] * 1e3 / (s["fuel_mass_flow_kg_s"] * lhv), rel=1e-9)


@pytest.mark.parametrize("frac", [0.70, 0.90, 1.05])
def test_matching_converges_over_speed_range(cfg, frac):
    """Steady part-load points on TOT control: matched, converged, energy closes.

    Below ~70 % speed the recuperated engine cannot hold the design TOT at a steady point
    with positive fuel margin; the 30-70 % range is covered step by step by the hot-start
    transient in test_scenarios.py."""
    from mgt_twin.model.layout import S, Y
    from mgt_twin.model.steady import steady_state
    speed = frac * cfg["design.speed_rpm"]
    # part load the way the MICRO-10 runs it: TOT held at its design reference
    pt = steady_state(cfg, speed_rpm=speed)
    y = pt.y
    assert abs(y[Y.MATCH_RESIDUAL]) < 1e-8
    assert y[Y.T5] == pytest.approx(cfg["fuel_controller.tot_ref_design_k"], abs=0.05)
    assert not (pt.status & (S.MATCH_FAILED | S.C_SURGE | S.C_CHOKE | S.C_SPEED_LOW | S.C_SPEED_HIGH))
    assert abs(pt.energy_balance_residual()) < 1e-3
    assert 0.0 < y[Y.BETA_C] < 1.0


def test_paper_recuperator_form_meets_table1_and_reports_second_law(cfg):
    """Eqs. 12-13 as written reach the same nominal point with their own UA, and every
    step where an outlet passes the wall temperature is reported."""
    from mgt_twin.model.steady import steady_state
    pt = steady_state(cfg.replace(recuperator__model="paper"))
    s = pt.summary()
    assert s["recuperator_effectiveness"] == pytest.approx(0.90, abs=0.005)
    assert s["power_el_kw"] == pytest.approx(10.0, rel=0.01)
    assert "recuperator (paper form) outlet crossed the wall temperature" in s["events"]


_CMP_COLS = ("T1", "P1", "T2", "P2", "T3", "P3", "T4", "P4", "T5", "P5", "T6", "P6", "M_AIR", "M_GAS", "M_F",
             "P_EL", "P_C", "P_T", "BETA_C", "T_WALL")


@pytest.mark.parametrize("case", ["tot_nominal", "tot_80", "fuel_given", "paper_recuperator"])
def test_direct_solve_equals_dynamic_settle(cfg, case):
    """The direct Newton solve and the dynamic model marched to rest (the old solver, an
    independent path: time integration and Brent on the fuel) agree to 1e-6 relative on
    every station, flow and power."""
    from mgt_twin.model.layout import Y
    from mgt_twin.model.steady import steady_state, steady_state_settled
    kw = {"tot_nominal": {}, "tot_80": {"speed_rpm": 0.8 * cfg["design.speed_rpm"]},
          "fuel_given": {"m_f": 0.85 * cfg["fuel_controller.fuel_nominal_kg_s"]},
          "paper_recuperator": {}}[case]
    c = cfg.replace(recuperator__model="paper") if case == "paper_recuperator" else cfg
    direct = steady_state(c, **kw).y
    marched = steady_state_settled(c, **kw).y
    for name in _CMP_COLS:
        col = getattr(Y, name)
        assert direct[col] == pytest.approx(marched[col], rel=1e-6), name
    # and the direct point is at rest: one dynamic step moves nothing
    assert max(abs(direct[Y.DT2]), abs(direct[Y.DT4]), abs(direct[Y.DT5]), abs(direct[Y.DTW])) < 1e-9


@pytest.mark.parametrize("effect", [None, "intake_heat_soak:conductance_w_k=10,tau_s=30"])
def test_steady_point_starts_a_run_at_rest(cfg, effect):
    """A free-running simulation (IRB and fuel controller in the loop) started from the
    direct steady point stays there: after 20 s every station moves less than 1e-6 -- also
    with a lagged effect heat, whose lag state the steady point must hand over at rest (it
    was returned at zero: a heat soak's "steady" start dropped its 5 kW at t = 0)."""
    from mgt_twin.effects import parse_effects
    from mgt_twin.model.layout import Y
    from mgt_twin.model.plant import inputs
    from mgt_twin.model.steady import steady_state
    pt = steady_state(cfg, speed_rpm=0.9 * cfg["design.speed_rpm"], effects=parse_effects([effect] if effect else []))
    u = inputs(200, n_ref_rpm=pt.y[Y.SPEED_RPM], tot_ref=pt.y[Y.T5], fuel_mode=1, t_in=pt.y[Y.T1],
               p_in=pt.y[Y.P1], p_amb=cfg["ambient.p_pa"])
    res = pt.plant.simulate(u)
    for name in ("T2", "T3", "T4", "T5", "T6", "P2", "M_AIR", "P_EL", "SPEED_RPM"):
        col = getattr(Y, name)
        assert res.y[0, -1, col] == pytest.approx(pt.y[col], rel=1e-6), name


@pytest.mark.parametrize("opt", [("--speed-rpm", "0"), ("--speed-rpm", "-100"), ("--speed-rpm", "nan"),
                                 ("--speed-rpm", "1e9"), ("--tot-c", "nan"), ("--tot-c", "-300")])
def test_bad_set_point_is_one_line_exit_2(opt):
    proc = run_cli("steady", *opt)
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in proc.stderr, proc.stderr
