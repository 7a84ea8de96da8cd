"""Integration of the truth model: steady states and runs through a schedule.

Integrator: ``scipy.integrate.solve_ivp`` with the BDF method (variable order 1-5, implicit).
The system is stiff: the plenum pressures and the duct flows settle in ~0.1-10 ms
(eigenvalues down to ~-1e4 1/s: small volumes, the compressor's steep characteristic),
the shaft and the controllers in 0.1-10 s, the recuperator walls and the casings in
100-1000 s.  An explicit method would be held by stability to steps of ~0.1 ms (some 10^7
right-hand sides for a 900 s run); BDF takes steps set by the accuracy of the slow
dynamics (seconds in a steady hold).  BDF rather than Radau: one LU per step and cheap
order changes; LSODA's stiffness switching gains nothing on a system that is always stiff.
The right-hand side is vectorised, so the finite-difference Jacobian is one call.  One
``solve_ivp`` call per schedule segment (the set points are linear in time within a
segment, steps and mode changes fall on segment boundaries), dense output sampled at
10 Hz.  A plant fault with an onset inside a segment: that segment is integrated healthy
first (identically to a healthy run), the samples before the onset taken from it, and the
rest integrated from the dense-output state at the onset with the fault on.

Steady state: a pseudo-transient settle (the same equations, every heat capacity scaled by
1e-2, BDF over 60 s) from a cycle estimate, then Newton polishing of dy/dt = 0
(``scipy.optimize.root``, MINPACK hybrd) on every state but the energy quadratures.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

from mgt_twin.errors import UserError

from .faults import PlantMods
from .model import Inputs, TruthModel

RTOL = 1e-4
SETTLE_SCALE = 1e-2         # heat-capacity scale of the pseudo-transient settle
SETTLE_S = 60.0             # settle span, s (x 1/SETTLE_SCALE in thermal time)
_STEADY_CACHE: dict = {}    # steady points computed from cycle_guess, by their exact inputs


def atol_vector(model: TruthModel) -> np.ndarray:
    """Absolute tolerances per state (SI units of each state)."""
    L = model.lay
    a = np.full(L.n, 1e-3)                         # temperatures, K
    a[L.omega] = 1e-2
    for k in (L.m_c, L.m_rc, L.m_cc, L.m_rh):
        a[k] = 1e-6
    for k in (L.M2, L.M3, L.M4, L.M5):
        a[k] = 1e-9
    a[L.z4] = a[L.z5] = 1e-8
    a[L.w_f] = 1e-3
    a[L.I_s] = 1e-2
    a[L.I_f] = a[L.m_f] = 1e-10
    a[L.quad] = 1.0
    return a


def make_inputs(t0, t1, amb, n_ref, tot_ref, fuel_open, closed, mods=None, thermal_scale=1.0, frozen=None):
    return Inputs(float(t0), float(t1), float(amb[0]), float(amb[1]), tuple(map(float, n_ref)),
                  tuple(map(float, tot_ref)), tuple(map(float, fuel_open)), bool(closed),
                  mods if mods is not None else PlantMods(), thermal_scale, frozen)


def integrate(model: TruthModel, y0: np.ndarray, u: Inputs, t_span=None):
    """One ``solve_ivp`` BDF call over ``t_span`` (default [u.t0, u.t1]); the OdeResult, dense output."""
    t_span = (u.t0, u.t1) if t_span is None else (float(t_span[0]), float(t_span[1]))
    fun = lambda t, y: model.evaluate(t, y, u)
    sol = solve_ivp(fun, t_span, y0, method="BDF", vectorized=True, rtol=RTOL,
                    atol=atol_vector(model), dense_output=True)
    if not sol.success:
        raise UserError("truth engine", "integration", f"a solvable run (solve_ivp BDF: {sol.message}) on "
                        f"[{t_span[0]:g}, {t_span[1]:g}] s")
    return sol


# --------------------------------------------------------------------------- steady states
def cycle_guess(model: TruthModel, speed_frac: float, tot_k: float, t_amb: float, p_amb: float) -> np.ndarray:
    """A rough steady state from textbook cycle relations (the start of the settle)."""
    p, L, g = model.spec.p, model.lay, model.gas
    n = float(speed_frac)
    y = np.zeros(L.n)
    w = n * model.w_des
    m = model.m_des * n ** 1.4
    pr = 1.0 + (p["compressor.pr_des"] - 1.0) * n ** 2
    t2 = t_amb * (1.0 + (pr ** 0.2857 - 1.0) / p["compressor.eta_des"])
    p2 = p_amb * pr * 0.995
    p3 = p2 * (1.0 - 0.018 * n ** 1.75)
    p4 = p3 * (1.0 - 0.02 * n ** 2)
    p5 = p_amb * (1.0 + 0.03 * n ** 1.75)
    t5 = tot_k
    t4 = t5 / (1.0 - p["turbine.eta_des"] * (1.0 - (p4 / p5) ** -0.25))
    t3 = t2 + 0.87 * (t5 - t2)
    t6 = t5 - (t3 - t2) * 0.95
    m_f = m * 1150.0 * (t4 - t3) / model.lhv
    z = m_f / (m + m_f)
    for nameM, nameT, pp, tt, v, zz in (("M2", "T2", p2, t2, "v2_m3", 0.0), ("M3", "T3", p3, t3, "v3_m3", 0.0),
                                         ("M4", "T4", p4, t4, "v4_m3", z), ("M5", "T5", p5, t5, "v5_m3", z)):
        y[getattr(L, nameM)] = pp * p[f"plenums.{v}"] / (float(g.r_of(zz)) * tt)
        y[getattr(L, nameT)] = tt
    y[L.z4] = y[L.z5] = z
    y[L.omega] = y[L.w_f] = w
    y[L.m_c] = y[L.m_rc] = y[L.m_cc] = m
    y[L.m_rh] = m + m_f
    y[L.T_cw], y[L.T_tw], y[L.T_lin], y[L.T_gen] = t2 + 20.0, t5 - 20.0, 0.5 * (t3 + t4), t_amb + 15.0
    y[L.I_s] = 11000.0 * n ** 3
    y[L.I_f] = y[L.m_f] = m_f
    for j, tt in enumerate((t_amb, t2, t3, t4, t5, t6)):
        y[getattr(L, f"tc{j + 1}")] = tt
    y[L.wall] = np.linspace(0.5 * (t2 + t6), 0.5 * (t3 + t5), L.n_seg)
    return y


@dataclass
class SteadyPoint:
    """A steady operating point: the state ``y``, its ``aux`` quantities and the headline figures."""

    y: np.ndarray
    aux: dict
    figures: dict
    residual: float


def figures(model: TruthModel, y: np.ndarray, aux: dict) -> dict:
    """Headline figures of a state (SI): P_el W, efficiency -, exhaust flow kg/s, TOT/TIT K,
    pressure ratio p2/p1, recuperator effectiveness (T3 - T2)/(T5 - T2), fuel flow, air flow, speed."""
    L = model.lay
    m_f = y[L.m_f]
    t2, t3, t5 = y[L.T2], y[L.T3], y[L.T5]
    return {"p_el_w": float(aux["P_el"]), "eta_el": float(aux["P_el"] / (m_f * model.lhv)),
            "exhaust_flow_kg_s": float(aux["m_exh"]), "air_flow_kg_s": float(y[L.m_c]), "fuel_kg_s": float(m_f),
            "tot_k": float(t5), "tit_k": float(y[L.T4]), "pr": float(aux["p2"] / aux["p1"]),
            "pr_map": float(aux["pr_c"]), "effectiveness": float((t3 - t2) / (t5 - t2)),
            "speed_rpm": float(y[L.omega] * 60.0 / (2.0 * math.pi)), "t_face_k": float(aux["T_face"]),
            "eta_c": float(aux["eta_c"]), "eta_t": float(aux["eta_t"]), "x_c": float(aux["x_c"]),
            "n_c": float(aux["n_c"]), "p2_pa": float(aux["p2"]), "p4_pa": float(aux["p4"]), "p5_pa": float(aux["p5"]),
            "t2_k": float(t2), "t3_k": float(t3), "t6_k": float(aux["T6"])}


def _polish(model: TruthModel, y: np.ndarray, u: Inputs, free: np.ndarray) -> tuple[np.ndarray, float]:
    idx = np.nonzero(free)[0]
    scale = np.maximum(np.abs(y[idx]), atol_vector(model)[idx] * 1e3)

    def fun(xs):
        yy = y.copy()
        yy[idx] = xs * scale
        return model.evaluate(0.0, yy, u)[idx] * (1.0 / scale)

    def jac(xs):
        """Forward-difference Jacobian in one vectorised call (all columns at once)."""
        yy = y.copy()
        yy[idx] = xs * scale
        h = 1e-7 * np.maximum(np.abs(xs), 1.0)
        Y = np.repeat(yy[:, None], len(idx) + 1, axis=1)
        Y[idx, np.arange(1, len(idx) + 1)] += h * scale
        F = model.evaluate(0.0, Y, u)[idx] * (1.0 / scale)[:, None]
        return (F[:, 1:] - F[:, :1]) / h

    res = root(fun, y[idx] / scale, jac=jac, method="hybr", options={"xtol": 1e-12, "maxfev": 200 * (len(idx) + 1)})
    out = y.copy()
    out[idx] = res.x * scale
    return out, float(np.max(np.abs(fun(res.x))))


def steady_state(model: TruthModel, *, speed_frac: float = 1.0, tot_ref_k: float | None = None,
                 t_amb_k: float = 288.15, p_amb_pa: float = 101325.0, mods: PlantMods | None = None,
                 y_guess: np.ndarray | None = None, tol: float = 1e-6) -> SteadyPoint:
    """The steady state at ``speed_frac`` x design speed with the TOT loop at ``tot_ref_k``
    Newton (hybrd) straight from ``y_guess`` if given (a nearby steady state); if that does
    not converge, or without a guess, a pseudo-transient settle from ``y_guess`` or
    :func:`cycle_guess` first."""
    p, L = model.spec.p, model.lay
    tot = p["design.tot_ref_k"] if tot_ref_k is None else float(tot_ref_k)
    key = None
    if y_guess is None:              # deterministic: a cached point is the one computed from cycle_guess
        key = (model.spec.path, model.spec.name, tuple(sorted(p.items())), float(speed_frac), tot, float(t_amb_k),
               float(p_amb_pa), tuple(sorted(vars(mods or PlantMods()).items())), tol)
        if key in _STEADY_CACHE:
            sp = _STEADY_CACHE[key]
            return SteadyPoint(sp.y.copy(), dict(sp.aux), dict(sp.figures), sp.residual)
    n_rpm = speed_frac * p["design.speed_rpm"]
    amb = (t_amb_k, p_amb_pa)
    u = make_inputs(0.0, 1.0, amb, (n_rpm, n_rpm), (tot, tot), (0.0, 0.0), True, mods)
    free = np.ones(L.n, bool)
    free[L.quad] = False
    resid = np.inf
    if y_guess is not None:          # Newton straight from a nearby steady state (continuation)
        y0 = np.array(y_guess, float)
        y0[L.omega] = y0[L.w_f] = speed_frac * model.w_des     # the speed loop at its set point
        with np.errstate(all="ignore"):
            y, resid = _polish(model, y0, u, free)
    if not resid < tol:              # settle first (pseudo-transient), then Newton
        y = cycle_guess(model, speed_frac, tot, t_amb_k, p_amb_pa) if y_guess is None else np.array(y_guess, float)
        us = make_inputs(0.0, SETTLE_S, amb, (n_rpm, n_rpm), (tot, tot), (0.0, 0.0), True, mods,
                         thermal_scale=SETTLE_SCALE)
        y = integrate(model, y, us).y[:, -1]
        y, resid = _polish(model, y, u, free)
    if not resid < tol:
        raise UserError("truth engine", "steady state", f"a converged steady state at {speed_frac:.3g} x design "
                        f"speed, TOT {tot:.1f} K (relative residual {resid:.2g})")
    y[L.quad] = 0.0
    _, aux = model.evaluate(0.0, y, u, aux=True)
    sp = SteadyPoint(y, aux, figures(model, y, aux), resid)
    if key is not None:
        if len(_STEADY_CACHE) > 64:
            _STEADY_CACHE.clear()
        _STEADY_CACHE[key] = SteadyPoint(y.copy(), dict(aux), dict(sp.figures), resid)
    return sp


def hot_state(model: TruthModel, u0: Inputs, y_nominal: np.ndarray, hot_fraction: float, speed_frac: float,
              tot_k: float) -> np.ndarray:
    """A hot restart: the recuperator walls, casings, liner and generator at ``hot_fraction`` of
    their nominal excess over ambient (``y_nominal``), the gas, flows, shaft and controllers at
    their quasi-steady state for those walls at ``speed_frac`` and the set points of ``u0``
    (walls held while the rest settles, then Newton-polished)."""
    L = model.lay
    t_amb = u0.t_amb_k
    y = cycle_guess(model, speed_frac, tot_k, t_amb, u0.p_amb_pa)
    thermal = np.zeros(L.n, bool)
    thermal[L.wall] = True
    for k in (L.T_cw, L.T_tw, L.T_lin, L.T_gen):
        thermal[k] = True
    y[thermal] = t_amb + hot_fraction * (y_nominal[thermal] - t_amb)
    frozen = thermal.copy()
    frozen[L.quad] = True
    u = Inputs(**{**u0.__dict__, "frozen": frozen, "t0": 0.0, "t1": 1.0,
                  "n_ref_rpm": (u0.n_ref_rpm[0],) * 2, "tot_ref_k": (u0.tot_ref_k[0],) * 2,
                  "fuel_open_kg_s": (u0.fuel_open_kg_s[0],) * 2})
    y = integrate(model, y, u, (0.0, 15.0)).y[:, -1]
    y, resid = _polish(model, y, u, ~frozen)
    if not resid < 1e-6:
        raise UserError("truth engine", "hot start", f"a converged initial state at {speed_frac:.3g} x design speed "
                        f"(relative residual {resid:.2g})")
    y[L.quad] = 0.0
    return y
