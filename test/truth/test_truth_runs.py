"""Runs of the truth engine: energy balance, second law, fault onsets, fault signatures."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import mgt_truth
from mgt_truth import solver
from mgt_truth.faults import PLANT_FAULTS, parse_fault, plant_mods
from mgt_truth.simulate import model_for

DURATION_S = 60.0


@pytest.fixture(scope="module")
def steps():
    return mgt_truth.simulate("speed_steps", engine=1, duration_s=DURATION_S)


@pytest.fixture(scope="module")
def hot():
    return mgt_truth.simulate("hot_start", engine=2, duration_s=DURATION_S)


def _balance(run):
    """Fuel energy (LHV) and the balance terms over the run, J."""
    L = run.model.lay
    e = {k: run.y[getattr(L, k)][-1] for k in ("E_in", "E_exh", "E_el", "E_loss", "E_fuel")}
    storage = run.stored_j[-1] - run.stored_j[0]
    exhaust_rise = e["E_exh"] - e["E_in"] + e["E_fuel"]    # exhaust enthalpy over the inflow's, LHV basis
    return e["E_fuel"], e["E_el"], e["E_loss"], exhaust_rise, storage


@pytest.mark.parametrize("which", ["steps", "hot"])
def test_energy_balance_closes(which, request):
    """Fuel energy in (m_f LHV) = electric + losses to the test cell (walls, casings, liner,
    generator, bearings, inverter, auxiliaries, fuel booster, unburnt fuel) + exhaust
    enthalpy rise + energy stored (gas, walls, rotor), integrated with the states.  The
    model conserves energy by construction (absolute enthalpies, every heat leaving one node
    enters another), so the residual is the integrator's: within 1e-6 of the fuel energy."""
    run = request.getfixturevalue(which)
    fuel, el, loss, exh, storage = _balance(run)
    assert fuel > 1e6 and el > 0.05 * fuel and loss > 0.005 * fuel and exh > 0.3 * fuel
    assert abs(fuel - el - loss - exh - storage) < 1e-6 * fuel
    if which == "hot":                       # a hot start stores heat: the storage term is not idle
        assert storage > 0.05 * fuel


@pytest.mark.parametrize("which", ["steps", "hot"])
def test_recuperator_second_law(which, request):
    """Cold outlet below the hot inlet, hot outlet above the cold inlet, at every sample (and,
    as the law holds with wall storage too, within the wall temperatures' range)."""
    a = request.getfixturevalue(which).aux
    assert np.all(a["T_cold_out"] < a["T_hot_in"])
    assert np.all(a["T_hot_out"] > a["T_cold_in"])
    assert np.all(a["T_cold_out"] <= np.maximum(a["T_hot_in"], a["Tw_max"]) + 1e-9)
    assert np.all(a["T_hot_out"] >= np.minimum(a["T_cold_in"], a["Tw_min"]) - 1e-9)


def test_speed_and_tot_follow_the_desk(steps):
    run = steps
    t, w = run.t, run.true["shaft_speed"]
    w_ref = run.commands["n_ref_rpm"] * 2 * np.pi / 60
    hold_ends = [int(round((k + 1) * DURATION_S / 5 * 10)) - 1 for k in range(5)]
    for i in hold_ends:
        assert abs(w[i] / w_ref[i] - 1.0) < 0.005
    tot = run.readings["turbine_outlet_temperature"]
    assert np.max(np.abs(tot - run.commands["tot_ref_k"])) < 40.0
    assert abs(tot[-1] - run.commands["tot_ref_k"][-1]) < 10.0
    assert np.all(np.diff(t) > 0) and abs(t[1] - t[0] - 0.1) < 1e-12


def test_hot_start_ramps_up(hot):
    w = hot.true["shaft_speed"]
    assert w[0] < 0.35 * model_for(2).w_des and w[-1] > 0.98 * model_for(2).w_des
    assert hot.true["fuel_mass_flow"][-1] > 2.5 * hot.true["fuel_mass_flow"][0]
    assert hot.commands["fuel_closed_loop"].min() == 1.0


def test_open_loop_hot_start_follows_the_fuel_schedule():
    sc = mgt_truth.SCHEDULES["hot_start"](duration_s=30.0, fuel_mode="open_loop")
    run = mgt_truth.simulate(sc, engine=1)
    cmd = run.commands["fuel_open_loop_kg_s"]
    assert run.commands["fuel_closed_loop"].max() == 0.0
    # the valve lags the command by its 0.15 s time constant only
    assert np.max(np.abs(run.true["fuel_mass_flow"][20:] - cmd[20:])) < 0.02 * cmd.max()


def test_fault_onset_leaves_the_run_before_it_identical(steps):
    """A plant fault switched on at t_on: every state sample before t_on equals the healthy
    run's exactly; after it the run departs."""
    t_on = 30.0                    # inside the third hold (24-36 s)
    run = mgt_truth.simulate("speed_steps", engine=1, duration_s=DURATION_S,
                             faults=[f"recuperator_fouling:htc_scale=0.7,t_on_s={t_on}"])
    before = steps.t < t_on - 1e-9
    assert np.array_equal(run.y[:, before], steps.y[:, before])
    for name in steps.true:
        assert np.array_equal(run.true[name][before], steps.true[name][before]), name
    # the same seed gives the same noise: the logged readings before t_on agree too
    m_h, m_f = steps.measured(5), run.measured(5)
    for name in m_h:
        assert np.array_equal(m_h[name][before], m_f[name][before]), name
    after = steps.t > t_on + 10.0
    d = run.true["recuperator_cold_outlet_temperature"][after] - steps.true["recuperator_cold_outlet_temperature"][after]
    assert np.all(d < -1.0)


# expected change of each plant fault at its default strength, steady at 100 % speed in the TOT loop
SIGNATURES = {
    "recuperator_fouling": {"recuperator_cold_outlet_temperature": -1, "recuperator_hot_outlet_temperature": +1,
                            "fuel_mass_flow": +1},
    "compressor_wear": {"electrical_power": -1, "compressor_outlet_pressure": -1, "air_mass_flow": -1,
                        "compressor_outlet_temperature": +1},
    "turbine_wear": {"electrical_power": -1, "compressor_outlet_pressure": -1, "air_mass_flow": +1,
                     "turbine_inlet_temperature": -1},
    "recuperator_crack": {"electrical_power": -1, "recuperator_hot_outlet_temperature": -1,
                          "compressor_outlet_pressure": -1, "air_mass_flow": +1},
    "recuperator_insulation": {"recuperator_cold_outlet_temperature": -1, "recuperator_hot_outlet_temperature": -1,
                               "fuel_mass_flow": +1},
    "combustor_unburnt": {"fuel_mass_flow": +1},
    "intake_filter": {"compressor_outlet_pressure": -1, "electrical_power": -1, "air_mass_flow": -1},
    "exhaust_restriction": {"recuperator_hot_outlet_pressure": +1, "turbine_outlet_pressure": +1,
                            "electrical_power": -1},
    "bearing_wear": {"electrical_power": -1},
    "turbine_lagging": {"fuel_mass_flow": +1, "turbine_inlet_temperature": +1},
}
THRESHOLD = {"temperature": 0.5, "pressure": 2e-4, "default": 2e-3}   # K, relative, relative


def _steady_signals(sp):
    f, a = sp.figures, sp.aux
    return {"recuperator_cold_outlet_temperature": f["t3_k"], "recuperator_hot_outlet_temperature": f["t6_k"],
            "compressor_outlet_temperature": f["t2_k"], "turbine_inlet_temperature": f["tit_k"],
            "compressor_outlet_pressure": f["p2_pa"], "turbine_outlet_pressure": f["p5_pa"],
            "recuperator_hot_outlet_pressure": float(a["p6"]), "fuel_mass_flow": f["fuel_kg_s"],
            "air_mass_flow": f["air_flow_kg_s"], "electrical_power": f["p_el_w"]}


def test_every_plant_fault_has_a_signature():
    assert set(SIGNATURES) == set(PLANT_FAULTS)
    names = {t.twin_name for t in PLANT_FAULTS.values()}
    assert names == {"recuperator_fouling", "compressor_deterioration", "turbine_deterioration", "recuperator_leak",
                     "recuperator_heat_loss", "combustor_inefficiency", "intake_pressure_loss",
                     "exhaust_back_pressure", "bearing_windage_loss", "turbine_casing_heat_loss"}


@pytest.mark.parametrize("name", sorted(SIGNATURES))
def test_plant_fault_moves_its_signals(name):
    model = model_for(1)
    nom = solver.steady_state(model)
    sp = solver.steady_state(model, mods=plant_mods([parse_fault(name)], 0.0), y_guess=nom.y)
    base, got = _steady_signals(nom), _steady_signals(sp)
    for sig, sign in SIGNATURES[name].items():
        if sig.endswith("temperature"):
            d, th = got[sig] - base[sig], THRESHOLD["temperature"]
        else:
            d, th = got[sig] / base[sig] - 1.0, THRESHOLD["pressure" if sig.endswith("pressure") else "default"]
        assert d * sign > th, (name, sig, d)


def test_twin_names_parse_as_aliases():
    f = parse_fault("recuperator_leak:area_mm2=5,t_on_s=12")
    assert f.name == "recuperator_crack" and f.twin_name == "recuperator_leak" and f.t_on_s == 12.0
    assert f.params == {"area_mm2": 5.0}
    assert parse_fault(f.spec()) == f


def test_instrument_faults_change_the_reading_only(steps):
    """The five forms on the 10 Hz readings (wire units), from the onset; an input-channel fault
    leaves the engine alone (same true signals)."""
    t = steps.t
    t_on = 20.0
    on = t >= t_on

    def meas(spec):
        run = replace(steps, faults=(parse_fault(spec),))
        return run.measured(noise=False)

    base = steps.measured(noise=False)
    m = meas(f"fuel_mass_flow.scale:factor=0.97,t_on_s={t_on}")
    assert np.allclose(m["fuel_mass_flow"][on], 0.97 * base["fuel_mass_flow"][on], rtol=1e-12)
    assert np.array_equal(m["fuel_mass_flow"][~on], base["fuel_mass_flow"][~on])
    m = meas("turbine_outlet_temperature.bias:offset=4")
    assert np.allclose(m["turbine_outlet_temperature"] - base["turbine_outlet_temperature"], 4.0)
    m = meas(f"compressor_outlet_pressure.drift:rate_per_h=3600,t_on_s={t_on}")
    assert np.allclose((m["compressor_outlet_pressure"] - base["compressor_outlet_pressure"])[on], t[on] - t_on)
    m = meas("shaft_speed.shift:delay_s=2")
    assert np.allclose(m["shaft_speed"][20:], base["shaft_speed"][:-20])
    m = meas("electrical_power.lag:tau_s=5")
    x, y = base["electrical_power"], m["electrical_power"]
    assert np.max(np.abs(np.diff(y))) < 0.5 * np.max(np.abs(np.diff(x)))
    resid = np.gradient(y, t)[5:-5] - ((x - y) / 5.0)[5:-5]       # dy/dt = (x - y) / tau
    assert np.max(np.abs(resid)) < 0.1 * np.max(np.abs(x - y) / 5.0)   # central differences at a step
    # the noise: seeded and reproducible, its spread like the accuracy class
    a, b, c = steps.measured(3), steps.measured(3), steps.measured(4)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["turbine_outlet_temperature"], c["turbine_outlet_temperature"])
    r = (a["air_mass_flow"] - base["air_mass_flow"]) / base["air_mass_flow"]
    assert 0.010 < np.std(r) < 0.020                       # sigma = 0.5 x 3 %
