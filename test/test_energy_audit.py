"""Energy audit of both scenarios from the 10 Hz record, with Cantera as the enthalpy oracle.

Such an audit finds two model faults of a plain record: the hot start closes its energy
balance only to 1.05 % of the fuel energy when the 10 Hz N_ref staircase kicks the IRB's
feed-forward at every sample and the record takes P_el from exactly that 10 ms step
(recorded 10.00 kW against 11.20 kW true at 140-150 s).  The model's answer
(control/irb.py: a reference shaper; kernel._power_meter: P_el averaged over the sample
period) is checked here three ways:

* the whole-engine energy balance of each scenario, integrated from what the run
  *records* at 10 Hz, closes to 1e-4 of the fuel energy with every heat store counted
  (compressor and turbine casings, combustor liner, each recuperator wall cell, the
  shaft's kinetic energy).  Stream enthalpies come from Cantera (GRI-Mech 3.0, absolute
  enthalpies with formation; complete-combustion products built from the element
  balance here, not from the model's fuel-air-ratio mixing rule), the heating value too;
* the recorded P_el equals the mean of the true per-step P_el (a 100 Hz run through the
  live path: ``Plant.step`` as the plant node calls it, the IRB of the kernel and the
  IRB node's :class:`IRBSpeedController` side by side) over each sample period to 0.1 %;
* the 10 Hz staircase of the hot-start ramp does not kick the IRB (step-to-step changes
  of P_el during the ramp of 1.5 W, where the raw staircase gives 1413 W).
"""
from __future__ import annotations

import cantera as ct
import numpy as np
import pytest

from mgt_twin.control.irb import IRBSpeedController
from mgt_twin.model import kernel
from mgt_twin.model.layout import NY, P, U, X, Y
from mgt_twin.model.plant import Plant
from mgt_twin.model.scenario import build_inputs, initialise, load_scenario

AUDIT_TOL = 1e-4          # of the fuel energy (the energy goal)
METER_TOL = 1e-3          # recorded P_el against the mean of the true P_el (the power-meter goal)
T0 = 298.15               # K, reference temperature of the heating value
SCENARIOS = ("hot_start", "speed_steps")


def _composition(cfg, prefix, names):
    return {n: cfg[f"composition.{prefix}_{n.lower()}"] for n in names}


class CanteraStreams:
    """Absolute mass enthalpies of air, fuel and complete-combustion products (Cantera)."""

    def __init__(self, cfg):
        self.gas = ct.Solution("gri30.yaml")
        air = {"AR" if k == "AR" else k: v for k, v in _composition(cfg, "air", ("N2", "O2", "AR", "CO2")).items()}
        fuel = _composition(cfg, "fuel", ("CH4", "C2H6", "CO2"))
        self.y_air = self._mass_fractions(air)
        self.y_fuel = self._mass_fractions(fuel)
        self.lhv = self._lhv()

    def _mass_fractions(self, x):
        self.gas.TPX = T0, ct.one_atm, x
        return self.gas.Y.copy()

    def products(self, far):
        """Mass fractions of the burnt mixture of 1 kg air and ``far`` kg fuel (element balance)."""
        g = self.gas
        y = (self.y_air + far * self.y_fuel) / (1.0 + far)
        el = {e: sum(y[k] / g.molecular_weights[k] * g.n_atoms(k, e) for k in range(g.n_species))
              for e in ("C", "H", "O", "N", "Ar")}
        x = {"CO2": el["C"], "H2O": el["H"] / 2.0, "N2": el["N"] / 2.0, "AR": el["Ar"],
             "O2": el["O"] / 2.0 - el["C"] - el["H"] / 4.0}
        assert x["O2"] > 0.0
        g.TPX = T0, ct.one_atm, x
        return g.Y.copy()

    def h(self, y, t):
        self.gas.TPY = t, ct.one_atm, y
        return self.gas.enthalpy_mass

    def _lhv(self):
        far = 0.02
        return (self.h(self.y_air, T0) + far * self.h(self.y_fuel, T0)
                - (1.0 + far) * self.h(self.products(far), T0)) / far


def _stores(x, cfg, p):
    """Energy held by every store, J (constant heat capacities, as Eqs. 8, 11, 16, 19; Eq. 20)."""
    n = int(p[P.N_CELLS])
    return {
        "compressor casing": cfg["compressor.casing_heat_capacity_j_k"] * x[X.T_C_OUT],
        "combustor liner": cfg["combustor.heat_capacity_j_k"] * x[X.T_CC_OUT],
        "turbine casing": cfg["turbine.casing_heat_capacity_j_k"] * x[X.T_T_OUT],
        "recuperator wall": cfg["recuperator.wall_heat_capacity_j_k"] / n * float(np.sum(x[X.T_W0:X.T_W0 + n])),
        "shaft kinetic": 0.5 * cfg["shaft.inertia_kg_m2"] * x[X.OMEGA] ** 2,
    }


@pytest.fixture(scope="module")
def streams(cfg):
    return CanteraStreams(cfg)


_RUNS: dict = {}


def _run(cfg, name):
    """The batch run's 10 Hz record at t_0 .. t_N (one sample more than the scenario), the
    inputs and the states at t_0 and t_N."""
    if name not in _RUNS:
        sc = load_scenario(name)
        u = build_inputs(sc, cfg)
        pl = Plant(cfg, n=1)
        initialise(pl, sc, u[0])
        x0 = pl.x[0].copy()
        y = pl.simulate(u).y[0]
        x_end = pl.x[0].copy()
        y_next = pl.simulate(u[-1:], t0=len(u) * float(pl.p[0, P.SAMPLE_DT])).y[0]
        _RUNS[name] = (pl, u, x0, x_end, np.concatenate([y, y_next]))
    return _RUNS[name]


def _audit(cfg, streams, pl, y, x0, x_end):
    """(residual / fuel energy, fuel energy J, store changes J) of the whole engine over [t_0, t_N]."""
    p = pl.p[0]
    ts = float(p[P.SAMPLE_DT])
    n = len(y) - 1
    h_air = np.array([streams.h(streams.y_air, t) for t in y[:, Y.T1]])
    h_fuel = streams.h(streams.y_fuel, cfg["combustor.t_fuel_k"])

    def trapz(f):                        # smooth flows, sampled at t_0 .. t_N
        return ts * (0.5 * f[0] + f[1:-1].sum() + 0.5 * f[-1])

    m_f = y[:n, Y.M_F]                   # the fuel command is held over each sample period
    # exhaust: the fuel part of the flow is held over the period, the rest is smooth, so
    # each period is a trapezoid between its start and its end (t_{j+1} from the left:
    # the air flow and T6 of t_{j+1}, the fuel of period j)
    m_a = y[:, Y.M_AIR]
    ends = ((m_a[:n], y[:n, Y.T6]), (m_a[1:], y[1:, Y.T6]))
    h_exh = [np.array([(ma + mf) * streams.h(streams.products(mf / ma), t) for ma, mf, t in zip(m, m_f, t6)])
             for m, t6 in ends]
    e_exh = ts * np.sum(0.5 * (h_exh[0] + h_exh[1]))
    e_fuel = ts * np.sum(m_f) * streams.lhv
    p_el = y[1:, Y.P_EL]                 # the power meter: mean over [t_{j-1}, t_j)
    eta = p[P.ETA_GEN] * p[P.ETA_PE]
    p_pe = np.where(p_el >= 0.0, p_el / eta - p_el, p_el * eta - p_el)
    e_in = trapz(y[:, Y.M_AIR] * h_air) + ts * np.sum(m_f) * h_fuel + trapz(np.full(n + 1, p[P.FX_Q_C]))
    e_out = (e_exh + ts * np.sum(p_el + p_pe) + trapz(y[:, Y.P_B])
             + trapz(y[:, Y.Q_T_LOSS]) + trapz(y[:, Y.Q_REC_LOSS])
             + (1.0 - p[P.ETA_CC]) * e_fuel)                 # unburnt share of the heating value
    s0, s1 = _stores(x0, cfg, p), _stores(x_end, cfg, p)
    d_store = {k: s1[k] - s0[k] for k in s0}
    return (e_in - e_out - sum(d_store.values())) / e_fuel, e_fuel, d_store


def test_cantera_heating_value_matches_the_model(cfg, streams):
    """The oracle's LHV (element balance, gri30) and the model's agree: same data, other route."""
    pl = Plant(cfg)
    assert streams.lhv == pytest.approx(float(pl.p[0, P.LHV]), rel=1e-9)


@pytest.mark.parametrize("name", SCENARIOS)
def test_energy_balance_closes_from_the_record(cfg, streams, name):
    pl, u, x0, x_end, y = _run(cfg, name)
    res, e_fuel, d_store = _audit(cfg, streams, pl, y, x0, x_end)
    assert abs(res) < AUDIT_TOL, f"{name}: energy residual {res:.2e} of {e_fuel / 1e6:.1f} MJ fuel"
    if name == "hot_start":
        # every store matters: leaving any one out of the audit would break the tolerance
        for k, v in d_store.items():
            assert abs(res + v / e_fuel) > 2 * AUDIT_TOL, (k, v / e_fuel)


def test_audit_detects_a_single_10ms_power_sample(cfg, streams):
    """The audit can fail: the hot start with a plain record (P_el as one 10 ms value per
    sample) and the raw staircase reaching the IRB misses the tolerance by far.

    The plain model is built from this one: one input row per step (the 10 Hz rows held
    over their 10 steps), so the shaper's period is one step (no shaping) and every step
    is recorded; every 10th row is the plain 10 Hz record.  Fuel is open loop here, so the
    fuel law running every step changes nothing.
    """
    pl, u, x0, _, _ = _run(cfg, "hot_start")
    raw = Plant(cfg)
    raw.x[0] = x0
    raw.p[0, P.SAMPLE_DT] = raw.p[0, P.DT]
    sps = pl.steps_per_sample
    yy = raw.simulate(np.repeat(u, sps, axis=0)).y[0]
    x_end = raw.x[0].copy()
    tail = raw.simulate(u[-1:]).y[0]
    y = np.concatenate([yy[::sps], tail])
    y[1:, Y.P_EL] = y[:-1, Y.P_EL_INST]       # the 10 ms value at t_j read as the power of [t_j, t_j+1)
    raw.p[0, P.SAMPLE_DT] = pl.p[0, P.SAMPLE_DT]
    res, _, _ = _audit(cfg, streams, raw, y, x0, x_end)
    assert abs(res) > 10 * AUDIT_TOL, f"old record: energy residual {res:.2e} (measured 1.05e-2)"


@pytest.mark.parametrize("name", SCENARIOS)
def test_recorded_power_is_the_period_mean_of_the_true_power(cfg, name):
    """Batch record (kernel.run) vs a 100 Hz run of the live path, step by step."""
    sc = load_scenario(name)
    u = build_inputs(sc, cfg)
    pl = Plant(cfg, n=1)
    initialise(pl, sc, u[0])
    x0 = pl.x[0].copy()
    rec = pl.simulate(u).y[0]
    live = Plant(cfg, n=1)                               # the plant node's Plant
    live.x[0] = x0
    xl = live.x[0]
    ctl = IRBSpeedController.from_config(cfg)            # as the IRB node sets it up
    ctl.integ, ctl.ref = float(x0[X.IRB_INT]), float(x0[X.IRB_REF])
    sps = pl.steps_per_sample
    true = np.empty(len(u) * sps)
    y_live = np.empty((len(u), NY))
    for j in range(len(u)):
        for k in range(sps):
            p_node = ctl.step(float(xl[X.OMEGA]), float(u[j, U.N_REF_RPM]))
            p_el, m_f, _ = kernel.control_tick(xl, live.p[0], u[j], xl[X.T_T_OUT], k == 0)
            assert p_node == p_el, (j, k, p_node, p_el)   # IRB node and kernel: one law, bit for bit
            yk = live.step(p_el, m_f, u[j, U.T_IN], u[j, U.P_IN], u[j, U.P_AMB])
            true[j * sps + k] = yk[Y.P_EL_INST]
            if k == 0:
                y_live[j] = yk
    # the live plant records what the batch kernel records
    np.testing.assert_allclose(y_live[:, Y.P_EL], rec[:, Y.P_EL], rtol=0, atol=1e-9)
    mean = true.reshape(-1, sps).mean(axis=1)            # mean over [t_j, t_{j+1})
    got = rec[1:, Y.P_EL]
    np.testing.assert_allclose(got, mean[:-1], rtol=METER_TOL, atol=1e-6 * np.abs(mean).max())
    # the check has teeth: within some period the true P_el moves by more than the tolerance
    spread = np.ptp(true.reshape(-1, sps), axis=1)
    assert np.max(spread / np.maximum(np.abs(mean), 1.0)) > METER_TOL
    if name == "hot_start":
        ramp = slice(int(10.0 / 0.01), int(140.0 / 0.01))
        kick = np.max(np.abs(np.diff(true[ramp])))
        assert kick < 10.0, f"P_el changes by {kick:.0f} W between two steps of the ramp (staircase kicks)"
