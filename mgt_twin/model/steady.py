"""Steady operating points of the MICRO-10 (Table 1 calibration, sensitivity study).

A steady point is solved directly: damped Newton on "every state derivative is zero"
(Eqs. 8, 11, 16, 19 and 20 at rest), with the kernel's own :func:`plant_step` as the
residual, so there is no second set of equations to keep in step with the dynamic
model.  The shaft speed is held (the IRB does that at steady state, and Eq. 20 then
fixes P_el); the fuel controller's set point is a constraint: either the TOT is given
and the fuel flow is an unknown, or the fuel flow is given and the TOT is free.  The
step's memories (recuperator outlets and air flow of the previous step, used by the
pipes' corrected flows and the effects) must equal their own outputs.  The solve is
compiled (numba) and takes about a millisecond; no time marching is involved.

The dynamic settle the solver replaced (:func:`steady_state_settled`: heat capacities
scaled down, Brent's method on the fuel) is kept as an independent cross-check
(``test/test_steady.py``): both must agree to 1e-6 on every station.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np
from scipy.optimize import brentq

from ..errors import (
    SteadyError,  # noqa: F401 - raised here, imported from here by callers
    UserError,
)
from ..thermo.jit import core_jit
from ..thermo.nasa7 import T_SOLVE_MAX
from ..thermo.nasa7 import h as h_np
from ..units import k_to_c
from . import jitcache, kernel
from .config import EngineConfig, load_config
from .layout import NY, P, X, Y, describe_status
from .plant import RPM, Plant, inputs

STEADY_THERMAL_SCALE = 0.02   # heat capacities x 0.02: thermal time constants below ~1 s
SETTLE_S = 60.0               # simulated seconds per settling run (>> 20 time constants)
DERIVATIVE_TOL_K_S = 1e-6     # converged when every temperature moves less than this (K/s)
TOT_RUNAWAY_K = 2000.0        # a trial whose TOT passes this is treated as far too much fuel

STATIONS = ("compressor_inlet", "compressor_outlet", "recuperator_cold_outlet", "turbine_inlet",
            "turbine_outlet", "recuperator_hot_outlet")
_STATION_COLS = ((Y.T1, Y.P1, Y.M_AIR), (Y.T2, Y.P2, Y.M_AIR), (Y.T3, Y.P3, Y.M_AIR),
                 (Y.T4, Y.P4, Y.M_GAS), (Y.T5, Y.P5, Y.M_GAS), (Y.T6, Y.P6, Y.M_GAS))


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
            name: {"t_c": float(k_to_c(y[t])), "p_pa": float(y[pp]), "mass_flow_kg_s": float(y[m])}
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
            "tit_c": float(k_to_c(y[Y.T4])),
            "tot_c": float(k_to_c(y[Y.T5])),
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


MEMORY_PASSES = 30     # fixed-point passes over the leak / conversion-loss memories (effects only)
MEMORY_TOL = 1e-12     # relative change of those memories that counts as at rest


def steady_state_settled(cfg: EngineConfig | None = None, *, speed_rpm: float | None = None,
                         tot_ref_k: float | None = None, m_f: float | None = None, t_in: float | None = None,
                         p_in: float | None = None, effects: Iterable = (), plant: Plant | None = None
                         ) -> SteadyPoint:
    """The dynamic cross-check of :func:`steady_state`: march the model to rest.

    Heat capacities scaled by STEADY_THERMAL_SCALE, the speed held, Brent's method on the
    fuel flow for the TOT; 20-60 settling runs, seconds per point.  Kept for the test
    that the direct solve and the dynamic model agree.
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


def _check_set_point(cfg: EngineConfig, speed: float, tot_ref_k: float | None, m_f: float | None,
                     t_in: float, p_in: float) -> None:
    """Refuse a set point no engine can have before any work (UserError, one line)."""
    def finite(v) -> bool:
        return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) and math.isfinite(v)

    from ..components.maps import load_map
    lines = load_map(cfg.file("compressor.map_file")).speed
    lo, hi = float(np.min(lines)) * cfg["design.speed_rpm"], float(np.max(lines)) * cfg["design.speed_rpm"]
    if not finite(speed) or not lo <= speed <= hi:
        raise UserError("steady set point", "speed_rpm",
                        f"a finite speed inside the compressor map, {lo:.0f}..{hi:.0f} rpm", speed)
    if not finite(t_in) or not 0.0 < t_in < T_SOLVE_MAX:
        raise UserError("steady set point", "t_in_k", f"a finite temperature in (0, {T_SOLVE_MAX:.0f}) K", t_in)
    if not finite(p_in) or not p_in > 0.0:
        raise UserError("steady set point", "p_in_pa", "a finite pressure > 0 Pa", p_in)
    if tot_ref_k is not None and (not finite(tot_ref_k) or not t_in < tot_ref_k < T_SOLVE_MAX):
        raise UserError("steady set point", "tot_ref",
                        f"a finite TOT above the inlet ({k_to_c(t_in):.1f} C) and below "
                        f"{k_to_c(T_SOLVE_MAX):.0f} C", None if tot_ref_k is None else k_to_c(tot_ref_k))
    if m_f is not None:
        lo_f, hi_f = cfg["fuel_controller.mf_min_kg_s"], cfg["fuel_controller.mf_max_kg_s"]
        if not finite(m_f) or not lo_f <= m_f <= hi_f:
            raise UserError("steady set point", "m_f", f"a fuel flow in [{lo_f}, {hi_f}] kg/s", m_f)


def _guess(cfg: EngineConfig, pl: Plant, speed: float, tot: float, t_in: float, n_w: int) -> np.ndarray:
    """A physical first guess: isentropic-ish compressor outlet, TOT-based recuperator
    profile at the design effectiveness (the Newton solve does not depend on it)."""
    frac = speed / cfg["design.speed_rpm"]
    t2 = t_in * (1.0 + 1.6 * frac ** 2) ** 0.2857 + 10.0
    eps = cfg["design.recuperator_effectiveness"]
    t3 = t2 + eps * (tot - t2)
    t6 = tot - eps * (tot - t2)
    z = np.empty(6 + n_w)
    z[_Z_T2], z[_Z_T4], z[_Z_T3], z[_Z_T6] = t2, tot + 150.0, t3, t6
    z[_Z_MA] = cfg["design.exhaust_flow_kg_s"] * frac
    for k in range(n_w):                      # cell 0 at the cold inlet / hot outlet
        f = (k + 0.5) / n_w
        z[_Z_W0 + k] = 0.5 * ((t2 + f * (t3 - t2)) + (t6 + f * (tot - t6)))
    return z


def _held_speed_params(pl: Plant) -> np.ndarray:
    """The plant's parameter row for the steady solve: speed held, full thermal scale,
    the wall free, the matching tolerance at most ``MATCH_TOL_STEADY``."""
    pr = pl.p[0].copy()
    pr[P.SPEED_HELD] = 1.0
    pr[P.THERMAL_SCALE] = 1.0
    pr[P.WALL_FROZEN] = 0.0
    pr[P.MATCH_TOL] = min(pr[P.MATCH_TOL], MATCH_TOL_STEADY)
    return pr


def _start(cfg: EngineConfig, pl: Plant, speed: float, mode: int, tot_ref_k, t_in: float, n_w: int, guess):
    """Newton's start: the unknowns ``z`` and the fixed state ``x0`` -- from a previous
    point with the same cell count (``guess``), else from :func:`_guess`."""
    x0 = np.zeros(pl.x.shape[1])
    x0[X.OMEGA] = speed * RPM
    x0[X.BETA_C] = 0.5
    if guess is not None and int(guess.plant.p[0, P.N_CELLS]) == n_w:
        gx = guess.plant.x[0]
        z = np.empty(6 + n_w)
        z[_Z_T2], z[_Z_T4], z[_Z_T3], z[_Z_T6], z[_Z_MA] = (gx[X.T_C_OUT], gx[X.T_CC_OUT], gx[X.T_REC_C_OUT],
                                                          gx[X.T_REC_H_OUT], gx[X.M_AIR])
        z[_Z_V5] = gx[X.M_F] if mode == MODE_TOT else gx[X.T_T_OUT]
        z[_Z_W0:] = gx[X.T_W0:X.T_W0 + n_w]
        x0[X.BETA_C] = gx[X.BETA_C]
        return z, x0
    tot0 = tot_ref_k if mode == MODE_TOT else cfg["fuel_controller.tot_ref_design_k"]
    z = _guess(cfg, pl, speed, tot0, t_in, n_w)
    z[_Z_V5] = (cfg["fuel_controller.fuel_nominal_kg_s"] * (speed / cfg["design.speed_rpm"]) ** 2
                if mode == MODE_TOT else tot0)
    return z, x0


def _bounds(z: np.ndarray, mode: int, lo_f: float, hi_f: float) -> tuple[np.ndarray, np.ndarray]:
    """Newton's box: temperatures within ``Z_T_MIN``..``Z_T_MAX``, air flow 0.1 g/s..100 kg/s,
    the fuel flow (TOT mode) within half the lower to 1.5 x the upper fuel limit."""
    z_lo = np.full(z.shape, Z_T_MIN)
    z_hi = np.full(z.shape, Z_T_MAX)
    z_lo[_Z_MA], z_hi[_Z_MA] = 1e-4, 100.0
    if mode == MODE_TOT:
        z_lo[_Z_V5], z_hi[_Z_V5] = 0.5 * lo_f, hi_f * 1.5
    return z_lo, z_hi


def steady_state(cfg: EngineConfig | None = None, *, speed_rpm: float | None = None,
                 tot_ref_k: float | None = None, m_f: float | None = None, t_in: float | None = None,
                 p_in: float | None = None, effects: Iterable = (), plant: Plant | None = None,
                 guess: "SteadyPoint | None" = None) -> SteadyPoint:
    """Steady point at ``speed_rpm`` with TOT = ``tot_ref_k`` (or a given fuel flow ``m_f``).

    Defaults: design speed, design TOT reference, ISO ambient from the config.  Solved
    directly (see the module docstring); ``guess`` (a previous point) warm-starts it.
    A set point no engine can have raises :class:`UserError`; a valid one that has no
    steady state inside the fuel limits raises :class:`SteadyError`.
    """
    cfg = cfg if cfg is not None else load_config()
    speed = cfg["design.speed_rpm"] if speed_rpm is None else speed_rpm
    t_in = cfg["ambient.t_k"] if t_in is None else t_in
    p_in = cfg["ambient.p_pa"] if p_in is None else p_in
    if m_f is None and tot_ref_k is None:
        tot_ref_k = cfg["fuel_controller.tot_ref_design_k"]
    _check_set_point(cfg, speed, tot_ref_k if m_f is None else None, m_f, t_in, p_in)
    p_amb = cfg["ambient.p_pa"]
    pl = plant if plant is not None else Plant(cfg, n=1, effects=effects)
    pr = _held_speed_params(pl)
    n_w = int(pr[P.N_CELLS])
    mode = MODE_FUEL if m_f is not None else MODE_TOT
    target = float(m_f) if m_f is not None else float(tot_ref_k)
    lo_f, hi_f = cfg["fuel_controller.mf_min_kg_s"], cfg["fuel_controller.mf_max_kg_s"]
    z, x0 = _start(cfg, pl, speed, mode, tot_ref_k, t_in, n_w, guess)
    z_lo, z_hi = _bounds(z, mode, lo_f, hi_f)
    m = pl.maps
    jitcache.notice_if_cold("steady.newton")
    # Two effect memories are not Newton unknowns: the recuperator leak (set from the last
    # step's pressures) and the conversion loss released into the intake.  Where they act,
    # the solve is repeated with them taken from its own answer until they are at rest (a
    # fixed point; they change the cycle only a little); otherwise one solve.
    memories = pr[P.FX_LEAK] != 0.0 or pr[P.FX_GEN_TO_INLET] != 0.0
    for _pass in range(MEMORY_PASSES if memories else 1):
        its, ok, st = newton(z, mode, target, x0, pr, pl.c_air, pl.c_nu, pl.r_air, pl.r_nu, m.ctab, m.cax, m.ttab,
                             m.tax, t_in, p_in, p_amb, n_w, z_lo, z_hi)
        where = f"{speed:.0f} rpm, " + (f"TOT {k_to_c(target):.1f} C" if mode == MODE_TOT else f"fuel {target:.6g} kg/s")
        if not ok:
            raise SteadyError(f"no steady state found at {where} (Newton: {its} iterations)")
        if mode == MODE_TOT and not lo_f <= z[_Z_V5] <= hi_f:
            raise SteadyError(f"no fuel flow in [{lo_f}, {hi_f}] kg/s gives TOT = {target:.1f} K at {speed:.0f} rpm "
                              f"(needs {z[_Z_V5]:.6g} kg/s)")
        # the converged state and its output row, through the kernel once more
        xs = np.empty(pl.x.shape[1])
        m_f_sol = _load_state(z, mode, target, x0, xs, n_w)
        y = np.zeros(NY)
        dtw = np.empty(pl.x.shape[1])
        st = kernel.plant_step(xs, pr, pl.c_air, pl.c_nu, pl.r_air, pl.r_nu, m.ctab, m.cax, m.ttab, m.tax, t_in,
                               p_in, p_amb, 0.0, m_f_sol, y, np.empty((2, 7)), dtw)
        if not memories:
            break
        moved = max(abs(xs[X.M_LEAK] - x0[X.M_LEAK]) / max(abs(xs[X.M_LEAK]), 1e-12),
                    abs(xs[X.P_PE_LAST] - x0[X.P_PE_LAST]) / max(abs(xs[X.P_PE_LAST]), 1e-12))
        x0[X.M_LEAK], x0[X.P_PE_LAST] = xs[X.M_LEAK], xs[X.P_PE_LAST]
        if moved < MEMORY_TOL:
            break
    # the heat-soak lags at rest (the held-speed step above passed each site's heat through
    # into its lag state, channels.heat_sites); _load_state would reset them to x0's zeros,
    # and a steady start would then drop every lagged heat at t = 0 and refill it over tau
    # (an intake heat soak of 10 W/K: P_el 4.4 -> 6.9 -> 5.1 kW on a "steady" hold)
    lags = xs[X.Q_LAG_INLET:X.Q_LAG_WALL + 1].copy()
    _load_state(z, mode, target, x0, xs, n_w)
    xs[X.Q_LAG_INLET:X.Q_LAG_WALL + 1] = lags
    xs[X.BETA_C] = y[Y.BETA_C]
    xs[X.M_F] = m_f_sol
    pl.x[:] = xs
    y[Y.TIME] = 0.0
    y[Y.TOT_MEAS] = y[Y.T5]
    y[Y.N_REF_RPM] = speed
    y[Y.STATUS] = st
    _hold_controllers(pl, y)
    pl.steady_iterations = its
    jitcache.compiled()
    return SteadyPoint(y, pl, int(st))


def _hold_controllers(pl: Plant, y: np.ndarray) -> None:
    """Controller and sensor states consistent with the steady point (bumpless start)."""
    pl.x[:, X.IRB_INT] = y[Y.P_EL]
    pl.x[:, X.P_EL] = y[Y.P_EL]
    pl.x[:, X.IRB_REF] = y[Y.OMEGA]
    pl.x[:, X.FUEL_INT] = y[Y.M_F]
    pl.x[:, X.M_F] = y[Y.M_F]
    pl.x[:, X.TOT_MEAS] = y[Y.T5]
    pl.restart_memories()


# --- direct solver ------------------------------------------------------------------------
# Unknowns z (all in SI): [T2, T4, T5 or m_f, T3 memory, T6 memory, m_air memory, T_w cells...]
_Z_T2, _Z_T4, _Z_V5, _Z_T3, _Z_T6, _Z_MA, _Z_W0 = 0, 1, 2, 3, 4, 5, 6
MODE_FUEL = 0        # fuel flow given, TOT free
MODE_TOT = 1         # TOT given, fuel flow free (the fuel controller's set point)
NEWTON_MAX = 40
NEWTON_STEP_TOL = 1e-11      # converged when every relative Newton step is below this
FD_REL = 1e-6                # relative finite-difference step of the Jacobian columns
MATCH_TOL_STEADY = 1e-13     # matching tolerance inside the solve (noise-free Jacobian)
Z_T_MIN, Z_T_MAX = 150.0, 3500.0   # K: the thermo data's range bounds every temperature trial


@core_jit
def _load_state(z, mode, target, x0, xs, n_w):
    xs[:] = x0
    xs[X.T_C_OUT] = z[_Z_T2]
    xs[X.T_CC_OUT] = z[_Z_T4]
    if mode == MODE_TOT:
        xs[X.T_T_OUT] = target
        m_f = z[_Z_V5]
    else:
        xs[X.T_T_OUT] = z[_Z_V5]
        m_f = target
    xs[X.T_REC_C_OUT] = z[_Z_T3]
    xs[X.T_REC_H_OUT] = z[_Z_T6]
    xs[X.M_AIR] = z[_Z_MA]
    for k in range(n_w):
        xs[X.T_W0 + k] = z[_Z_W0 + k]
    return m_f


@core_jit
def _residual(z, mode, target, x0, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1, p_amb,
              n_w, xs, y, c_gas, dtw, r):
    """Steady residuals at z: heat balances in W (Eqs. 8, 11, 16, 19; every derivative times
    its capacity) and the memories' mismatch (K, kg/s x 1e3).  Returns the status bits."""
    m_f = _load_state(z, mode, target, x0, xs, n_w)
    st = kernel.plant_step(xs, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1, p_amb, 0.0, m_f,
                           y, c_gas, dtw)
    x0[X.BETA_C] = y[Y.BETA_C]           # warm start of the next matching
    r[_Z_T2] = y[Y.DT2] * p[P.C_CASING]
    r[_Z_T4] = y[Y.DT4] * p[P.C_CC]
    r[_Z_V5] = y[Y.DT5] * p[P.T_CASING]
    r[_Z_T3] = y[Y.T3] - z[_Z_T3]
    r[_Z_T6] = y[Y.T6] - z[_Z_T6]
    r[_Z_MA] = 1e3 * (y[Y.M_AIR] - z[_Z_MA])
    cap = p[P.C_WALL] / n_w
    for k in range(n_w):
        r[_Z_W0 + k] = dtw[k] * cap
    return st


@core_jit
def _norm(r, w):
    s = 0.0
    for i in range(r.shape[0]):
        s += (r[i] * w[i]) ** 2
    return math.sqrt(s)


@core_jit
def newton(z, mode, target, x0, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1, p_amb,
           n_w, z_lo, z_hi):
    """Damped Newton on every steady residual (forward-difference Jacobian, one LU per
    iteration).  ``z`` is refined in place.  Returns (iterations, converged, status)."""
    nz = z.shape[0]
    xs = np.empty(x0.shape[0])
    y = np.empty(NY)
    c_gas = np.empty((2, 7))
    dtw = np.empty(x0.shape[0])
    r = np.empty(nz)
    r2 = np.empty(nz)
    jac = np.empty((nz, nz))
    zt = np.empty(nz)
    # weights: heat residuals over an m c_p of ~100 W/K, memories as they are
    w = np.ones(nz)
    w[_Z_T2] = w[_Z_T4] = w[_Z_V5] = 1e-2
    for k in range(n_w):
        w[_Z_W0 + k] = 1e-2
    st = _residual(z, mode, target, x0, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1, p_amb,
                   n_w, xs, y, c_gas, dtw, r)
    f0 = _norm(r, w)
    for it in range(NEWTON_MAX):
        for j in range(nz):
            zt[:] = z
            hj = FD_REL * abs(z[j]) + 1e-12
            zt[j] = z[j] + hj
            _residual(zt, mode, target, x0, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1, p_amb,
                      n_w, xs, y, c_gas, dtw, r2)
            for i in range(nz):
                jac[i, j] = (r2[i] - r[i]) / hj
        dz = np.linalg.solve(jac, -r)
        step_rel = 0.0
        for i in range(nz):
            step_rel = max(step_rel, abs(dz[i]) / (abs(z[i]) + 1e-12))
        lam = 1.0
        accepted = False
        for _ in range(12):                       # backtracking line search on |W r|
            for i in range(nz):
                zt[i] = min(max(z[i] + lam * dz[i], z_lo[i]), z_hi[i])
            st = _residual(zt, mode, target, x0, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1,
                           p_amb, n_w, xs, y, c_gas, dtw, r2)
            f1 = _norm(r2, w)
            if f1 < f0 or f1 == 0.0 or lam * step_rel < NEWTON_STEP_TOL:
                accepted = True
                break
            lam *= 0.5
        z[:] = zt
        r[:] = r2
        f0 = f1
        if step_rel < NEWTON_STEP_TOL or (accepted and f0 == 0.0):
            return it + 1, True, st
        if not accepted:
            return it + 1, False, st
    return NEWTON_MAX, False, st
