"""Steady operating points of the MICRO-10 (Table 1 calibration, sensitivity study).

A steady point is found with the dynamic model itself, so there is no second set of
equations to keep in step: the shaft speed is held (the IRB does that at steady state,
and Eq. 20 then fixes P_el), the heat capacities are scaled down so the thermal states
settle in seconds instead of minutes (steady values do not depend on capacities), and
the fuel flow is found by Brent's method so that TOT meets its reference, as the fuel
controller does.  Convergence is checked on the state derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np
from scipy.optimize import brentq

from ..io.config import EngineConfig, load_config
from .layout import P, X, Y, describe_status
from .plant import Plant, inputs
from ..thermo.nasa7 import h as h_np

STEADY_THERMAL_SCALE = 0.02   # heat capacities x 0.02: thermal time constants below ~1 s
SETTLE_S = 60.0               # simulated seconds per settling run (>> 20 time constants)
DERIVATIVE_TOL_K_S = 1e-6     # converged when every temperature moves less than this (K/s)
TOT_RUNAWAY_K = 2000.0        # a trial whose TOT passes this is treated as far too much fuel

STATIONS = ("compressor_inlet", "compressor_outlet", "recuperator_cold_outlet", "turbine_inlet",
            "turbine_outlet", "recuperator_hot_outlet")
_STATION_COLS = ((Y.T1, Y.P1, Y.M_AIR), (Y.T2, Y.P2, Y.M_AIR), (Y.T3, Y.P3, Y.M_AIR),
                 (Y.T4, Y.P4, Y.M_GAS), (Y.T5, Y.P5, Y.M_GAS), (Y.T6, Y.P6, Y.M_GAS))


class SteadyError(RuntimeError):
    """No steady state could be found (e.g. the TOT target needs more fuel than allowed)."""


@dataclass
class SteadyPoint:
    """One converged operating point: the output row ``y`` and derived figures."""

    y: np.ndarray
    plant: Plant
    status: int

    def energy_balance_residual(self) -> float:
        """(energy in - energy out) / fuel power, from the station enthalpies.

        In: air at the compressor inlet, fuel (sensible + LHV), and the net heat the effect
        heat sites take in from the test cell (``Y.Q_FX_ENV``; negative for losses).  Out:
        the exhaust after the recuperator (turbine flow + any leak, mixed: the products at
        the overall fuel-air ratio m_f / m_air), electrical power, bearing and conversion
        losses (less the share of the conversion loss released into the intake air,
        ``Y.Q_GEN_INLET``), turbine heat loss to ambient, recuperator heat loss and the
        unburnt part (1 - eta_cc, with its effect multiplier) of the LHV.  Heat moved between
        nodes by an effect (diabatic compression, a heat soak taken from the turbine casing)
        is internal and cancels.  Closes to round-off at a converged steady state with any
        combination of effect channels (``test/test_channels.py``).
        """
        y, pl = self.y, self.plant
        p = pl.p[0]
        far = y[Y.M_F] / y[Y.M_AIR]
        c_gas = (pl.c_air + far * pl.c_nu) / (1.0 + far)
        fuel_power = y[Y.M_F] * p[P.LHV]
        eta_cc = p[P.ETA_CC] * p[P.FX_ETA_CC]
        e_in = (y[Y.M_AIR] * float(h_np(pl.c_air, y[Y.T1])) + y[Y.M_F] * (p[P.H_FUEL] + p[P.LHV])
                + y[Y.Q_FX_ENV])
        e_out = ((y[Y.M_AIR] + y[Y.M_F]) * float(h_np(c_gas, y[Y.T6])) + y[Y.P_EL] + y[Y.P_B] + y[Y.P_PE]
                 - y[Y.Q_GEN_INLET] + y[Y.Q_T_LOSS] + y[Y.Q_REC_LOSS] + (1.0 - eta_cc) * fuel_power)
        return float((e_in - e_out) / fuel_power)

    def summary(self) -> dict:
        """The JSON object of ``mgt-twin steady``."""
        y, p = self.y, self.plant.p[0]
        fuel_power = y[Y.M_F] * p[P.LHV]
        stations = {
            name: {"t_c": float(y[t] - 273.15), "p_pa": float(y[pp]), "mass_flow_kg_s": float(y[m])}
            for name, (t, pp, m) in zip(STATIONS, _STATION_COLS)
        }
        # recuperator core alone (Eq. 17), without the connecting pipes of Eq. (21)
        dp_cold = p[P.DP_COLD] * p[P.FX_DP_SCALE] * y[Y.M_AIR] / y[Y.P2]
        dp_hot_pa = p[P.FX_DP_SCALE] * (p[P.DP_HOT_A] * y[Y.M_GAS] ** 2 + p[P.DP_HOT_B] * y[Y.M_GAS])
        dp_hot = dp_hot_pa / (y[Y.P6] + dp_hot_pa)
        return {
            "power_el_kw": float(y[Y.P_EL] / 1e3),
            "eta_el": float(y[Y.P_EL] / fuel_power),
            "speed_rpm": float(y[Y.SPEED_RPM]),
            "air_mass_flow_kg_s": float(y[Y.M_AIR]),
            "exhaust_mass_flow_kg_s": float(y[Y.M_GAS]),
            "fuel_mass_flow_kg_s": float(y[Y.M_F]),
            "fuel_power_kw": float(fuel_power / 1e3),
            "pressure_ratio": float(y[Y.PR_C]),
            "turbine_expansion_ratio": float(y[Y.PR_T]),
            "compressor_beta": float(y[Y.BETA_C]),
            "compressor_efficiency": float(y[Y.ETA_C]),
            "turbine_efficiency": float(y[Y.ETA_T]),
            "tit_c": float(y[Y.T4] - 273.15),
            "tot_c": float(y[Y.T5] - 273.15),
            "recuperator_effectiveness": float(y[Y.EPS_REC]),
            "recuperator_dp_cold_frac": float(dp_cold),
            "recuperator_dp_hot_frac": float(dp_hot),
            "energy_balance_residual": self.energy_balance_residual(),
            "compressor_power_kw": float(y[Y.P_C] / 1e3),
            "turbine_power_kw": float(y[Y.P_T] / 1e3),
            "bearing_loss_kw": float(y[Y.P_B] / 1e3),
            "conversion_loss_kw": float(y[Y.P_PE] / 1e3),
            "q_turbine_to_compressor_kw": float(y[Y.Q_TC] / 1e3),
            "q_turbine_loss_ambient_kw": float(y[Y.Q_T_LOSS] / 1e3),
            "stations": stations,
            "events": describe_status(self.status),
        }


def _settle(plant: Plant, speed_rpm: float, m_f: float, t_in: float, p_in: float, p_amb: float,
            seconds: float = SETTLE_S) -> np.ndarray:
    n = int(round(seconds / plant.p[0, P.SAMPLE_DT]))
    u = inputs(n, n_ref_rpm=speed_rpm, fuel_mode=0, m_f_open=m_f, t_in=t_in, p_in=p_in, p_amb=p_amb)
    res = plant.simulate(u)
    plant._last_status = int(res.y[0, -1, Y.STATUS])
    return res.y[0, -1]


def _bracket_and_solve(f, lo: float, hi: float, guess: float) -> float | None:
    """Brent's method on f(m_f) = TOT - TOT_ref after bracketing outward from ``guess``.

    Bracketing from a physical guess (fuel ~ speed^2) avoids trials at absurd fuel flows,
    where the recuperated cycle runs away thermally and the settle cannot converge.
    """
    a = min(max(guess, lo), hi)
    fa = f(a)
    b = a
    fb = fa
    factor = 1.25
    for _ in range(40):
        b = min(b * factor, hi) if fa < 0 else max(b / factor, lo)
        fb = f(b)
        if fa * fb <= 0.0:
            break
        a, fa = b, fb
        if b in (lo, hi):
            return None
    else:
        return None
    lo_, hi_ = (a, b) if a < b else (b, a)
    return brentq(f, lo_, hi_, xtol=1e-11, rtol=1e-10)


def _converged(y: np.ndarray) -> bool:
    return max(abs(y[Y.DT2]), abs(y[Y.DT4]), abs(y[Y.DT5]), abs(y[Y.DTW])) / STEADY_THERMAL_SCALE < DERIVATIVE_TOL_K_S


def steady_state(cfg: EngineConfig | None = None, *, speed_rpm: float | None = None,
                 tot_ref_k: float | None = None, m_f: float | None = None, t_in: float | None = None,
                 p_in: float | None = None, effects: Iterable = (), plant: Plant | None = None) -> SteadyPoint:
    """Steady point at ``speed_rpm`` with TOT = ``tot_ref_k`` (or a given fuel flow ``m_f``).

    Defaults: design speed, design TOT reference, ISO ambient from the config.
    """
    cfg = cfg if cfg is not None else load_config()
    speed = cfg["design.speed_rpm"] if speed_rpm is None else speed_rpm
    t_in = cfg["ambient.t_k"] if t_in is None else t_in
    p_in = cfg["ambient.p_pa"] if p_in is None else p_in
    p_amb = cfg["ambient.p_pa"]
    pl = plant if plant is not None else Plant(cfg, n=1, effects=effects)
    pl.p[:, P.SPEED_HELD] = 1.0
    pl.p[:, P.THERMAL_SCALE] = STEADY_THERMAL_SCALE
    m_nom = cfg["fuel_controller.fuel_nominal_kg_s"]
    if plant is None:
        frac = speed / cfg["design.speed_rpm"]
        pl.set_state(speed, m_nom, 0.0, t_wall=600.0, tot=cfg["fuel_controller.tot_ref_design_k"],
                     tit=1000.0, t_c_out=t_in * (1 + 2 * frac ** 2) ** 0.2857)
        _settle(pl, speed, m_nom if m_f is None else m_f, t_in, p_in, p_amb, seconds=2 * SETTLE_S)
    if m_f is None:
        target = cfg["fuel_controller.tot_ref_design_k"] if tot_ref_k is None else tot_ref_k
        x_start = pl.x.copy()

        def tot_error(mf: float) -> float:
            # every trial starts from the same state, so a run-away trial cannot spoil the next
            pl.x[:] = x_start
            y = _settle(pl, speed, mf, t_in, p_in, p_amb)
            for _ in range(10):
                if _converged(y) or not y[Y.T5] < TOT_RUNAWAY_K:
                    break
                y = _settle(pl, speed, mf, t_in, p_in, p_amb)
            tot = y[Y.T5]
            return tot - target if np.isfinite(tot) and tot < TOT_RUNAWAY_K else TOT_RUNAWAY_K

        lo, hi = cfg["fuel_controller.mf_min_kg_s"], cfg["fuel_controller.mf_max_kg_s"]
        m_f = _bracket_and_solve(tot_error, lo, hi, m_nom * (speed / cfg["design.speed_rpm"]) ** 2)
        if m_f is None:
            raise SteadyError(f"no fuel flow in [{lo}, {hi}] kg/s gives TOT = {target:.1f} K at {speed:.0f} rpm")
        pl.x[:] = x_start
    y = _settle(pl, speed, m_f, t_in, p_in, p_amb)
    for _ in range(30):
        if _converged(y):
            break
        y = _settle(pl, speed, m_f, t_in, p_in, p_amb)
    else:
        raise SteadyError(f"steady state at {speed:.0f} rpm did not converge")
    pl.p[:, P.SPEED_HELD] = 0.0
    pl.p[:, P.THERMAL_SCALE] = 1.0
    _hold_controllers(pl, y)
    return SteadyPoint(y.copy(), pl, pl._last_status)


def _hold_controllers(pl: Plant, y: np.ndarray) -> None:
    """Controller and sensor states consistent with the steady point (bumpless start)."""
    pl.x[:, X.IRB_INT] = y[Y.P_EL]
    pl.x[:, X.P_EL] = y[Y.P_EL]
    pl.x[:, X.IRB_REF] = y[Y.OMEGA]
    pl.x[:, X.FUEL_INT] = y[Y.M_F]
    pl.x[:, X.M_F] = y[Y.M_F]
    pl.x[:, X.TOT_MEAS] = y[Y.T5]
