"""Isentropic end states for the compressor and the turbine (paper Eqs. 5-7 and 10).

Two methods of computing the isentropic outlet temperature T_is for a pressure ratio pi:

* ``PAPER`` (Eqs. 5-6): perfect-gas relation T_is = T_in * pi**((kappa-1)/kappa) with
  kappa = cp_mean/cv_mean, the mean heat capacities taken between T_in and the actual
  (steady-state) outlet temperature T_ss,out.  Because T_ss,out itself follows from T_is
  through the efficiency (Eq. 7 or 10), the relation is iterated to a fixed point.
* ``ENTROPY``: exact for the ideal gas with T-dependent c_p: s°(T_is) = s°(T_in) + R ln(pi)
  (compression) or - R ln(pi) (expansion); no iteration on the efficiency needed.

``test/test_thermo.py`` measures how far apart the two are over the operating range.
Both functions are numba-compiled scalar kernels used by the plant; the numpy wrappers
below are for tests and tools.
"""
from __future__ import annotations

import numpy as np

from .jit import core_jit
from .nasa7 import (
    NEWTON_MAX_STEPS,
    NEWTON_STOP,
    T_MID,
    T_SOLVE_MAX,
    T_SOLVE_MIN,
    cp_poly,
    h_poly,
    h_scalar,
    s0_poly,
    s0_scalar,
    t_from_h_scalar,
    t_from_s0_scalar,
)

PAPER = 0      # isentropic method code: Eqs. (5)-(6), mean kappa
ENTROPY = 1    # isentropic method code: exact, from s°(T)
_FIXED_POINT_ITERATIONS = 12  # at most, for the kappa iteration of Eq. (6)
_FIXED_POINT_TOL_K = 1e-7      # its convergence on T_ss,out (reached in 4-6 passes)
# Where the iterations start without a better guess: Eq. (5) with a constant kappa, (kappa-1)/kappa
# = 0.2857 for air (kappa 1.4) and 0.25 for the hot gas (kappa 4/3).  Only a start: the answers are
# the roots (ENTROPY) or the fixed points (PAPER), not these.
_START_EXP_COMPRESSION = 0.2857
_START_EXP_EXPANSION = 0.25


@core_jit(inline=True)
def compression_h(c: np.ndarray, r: float, t_in: float, h_in: float, pr: float, eta: float, method: int,
                  t_is_guess: float):
    """The compressor outlet as the kernel needs it (Eqs. 5-7): (h_ss_out, h_is_out, T_is).

    The casing balance, Eq. (8), takes the steady-state outlet *enthalpy*, so T_ss,out is
    not inverted here (that Newton on T(h) was ~30 % of :func:`compression`'s cost and its
    result went unused).  ``h_in`` = h(T_in), which the caller has.  ``t_is_guess`` > 0 starts
    the Newton on T(s°) there (the plant's last isentropic outlet, ``X.T_IS_C``: one step off
    instead of ~30 K, so 1-2 Newton steps instead of 4; the root is the same to the Newton
    stop of ``nasa7.NEWTON_STOP``, ~1e-12 T); 0 starts from the constant-kappa outlet.  T_is
    is returned for the next step's guess (0 for the ``PAPER`` method, which needs no guess).
    """
    if method == ENTROPY:
        guess = t_is_guess if t_is_guess > 0.0 else t_in * pr ** _START_EXP_COMPRESSION
        t_is = t_from_s0_scalar(c, s0_scalar(c, t_in) + r * np.log(pr), guess)
        h_is = h_scalar(c, t_is)
        return h_in + (h_is - h_in) / eta, h_is, t_is
    _, h_ss, h_is = _compression_paper(c, r, t_in, h_in, pr, eta)
    return h_ss, h_is, 0.0


@core_jit(inline=True)
def expansion_h(c: np.ndarray, r: float, t_in: float, h_in: float, pr: float, eta: float, method: int,
                t_is_guess: float):
    """The turbine outlet as the kernel needs it (Eqs. 5, 6, 10): (h_ss_out, h_is_out, T_is);
    as :func:`compression_h` (Eq. 11 takes the enthalpy; the guess is ``X.T_IS_T``)."""
    if method == ENTROPY:
        guess = t_is_guess if t_is_guess > 0.0 else t_in * pr ** -_START_EXP_EXPANSION
        t_is = t_from_s0_scalar(c, s0_scalar(c, t_in) - r * np.log(pr), guess)
        h_is = h_scalar(c, t_is)
        return h_in - (h_in - h_is) * eta, h_is, t_is
    _, h_ss, h_is = _expansion_paper(c, r, t_in, h_in, pr, eta)
    return h_ss, h_is, 0.0


# Rows of the work array of :func:`entropy_lanes` (ISO_ROWS, lanes): the inputs of each lane,
# its answers, then scratch.
(W_T_IN, W_H_IN, W_PR, W_ETA, W_GUESS, W_R, W_H_SS, W_T_IS, W_S, W_T, W_ACT, W_LOG_T) = range(12)
ISO_ROWS = 12


@core_jit(inline=True)
def _lane_coeffs(c, ln, r):
    """The seven NASA-7 coefficients (Eqs. 1-3) of range ``r`` of lane ``ln`` of ``c`` (lanes, 2, 7)."""
    return c[ln, r, 0], c[ln, r, 1], c[ln, r, 2], c[ln, r, 3], c[ln, r, 4], c[ln, r, 5], c[ln, r, 6]


@core_jit(inline=True)
def entropy_lanes(c, per_lane: bool, w, nl: int, expand: bool) -> None:
    """:func:`compression_h` (``expand`` False) or :func:`expansion_h` (True), ``ENTROPY``
    method, for ``nl`` engines side by side, bit for bit: each lane's h_ss,out and T_is
    (s°(T_is) = s°(T_in) +/- R ln pi, then Eq. 7 or 10 for h_ss,out).

    ``w`` (ISO_ROWS, >= nl): rows W_T_IN, W_PR, W_ETA, W_GUESS (the last T_is, <= 0 for
    none), W_R (the gas constant) in; W_H_IN (h(T_in)), W_H_SS and W_T_IS out (the outlets'
    ``h_in``, ``h_ss`` and ``t_is``); the rest scratch.
    ``c`` (lanes, 2, 7): the gas's coefficients, lane ``ln``'s at ``c[ln]`` where ``per_lane``
    (the products, one mixture per engine), else ``c[0]`` for every lane (air); ``per_lane`` and
    ``expand`` are constants at each call site, so only their branches are compiled in.

    Why lanes: one engine's Newton on T(s°) is a serial chain (log, polynomial, division per
    step) that leaves the core idle between its links; the same steps of independent engines
    fill it.  The same operations in the same order as :func:`t_from_s0_scalar` and
    :func:`compression_h` / :func:`expansion_h` per lane -- each lane stops after the step its
    scalar Newton stops after -- so the ensemble's engines keep the run they have alone
    (``test/test_lanes.py``).  The logs of a Newton step are taken in a loop of their own
    (libm has no vector log here), the rest of the step in one without calls.  The start
    guess of a lane without a last T_is (a start state) is computed only when there is one:
    a ``pow`` the step would otherwise pay in every lane.
    """
    need_start = False
    for ln in range(nl):
        if not w[W_GUESS, ln] > 0.0:
            need_start = True
    if need_start:
        for ln in range(nl):
            if not w[W_GUESS, ln] > 0.0:
                if expand:
                    w[W_GUESS, ln] = w[W_T_IN, ln] * w[W_PR, ln] ** -_START_EXP_EXPANSION
                else:
                    w[W_GUESS, ln] = w[W_T_IN, ln] * w[W_PR, ln] ** _START_EXP_COMPRESSION
    for ln in range(nl):
        w[W_LOG_T, ln] = np.log(w[W_PR, ln])
    for ln in range(nl):
        lc = ln if per_lane else 0
        t_in = w[W_T_IN, ln]
        r = 0 if t_in < T_MID else 1
        a0, a1, a2, a3, a4, a5, a6 = _lane_coeffs(c, lc, r)
        w[W_H_IN, ln] = h_poly(t_in, a0, a1, a2, a3, a4, a5)
        s_in = s0_poly(t_in, np.log(t_in), a0, a1, a2, a3, a4, a6)
        w[W_S, ln] = s_in - w[W_R, ln] * w[W_LOG_T, ln] if expand else s_in + w[W_R, ln] * w[W_LOG_T, ln]
        w[W_T, ln] = min(max(w[W_GUESS, ln], T_SOLVE_MIN), T_SOLVE_MAX)
        w[W_ACT, ln] = 1.0
    for _ in range(NEWTON_MAX_STEPS):
        for ln in range(nl):
            w[W_LOG_T, ln] = np.log(w[W_T, ln])
        n_act = 0.0
        for ln in range(nl):
            lc = ln if per_lane else 0
            t = w[W_T, ln]
            lo = t < T_MID
            b0, b1, b2, b3, b4, _, b6 = _lane_coeffs(c, lc, 0)
            d0, d1, d2, d3, d4, _, d6 = _lane_coeffs(c, lc, 1)
            a0 = b0 if lo else d0
            a1 = b1 if lo else d1
            a2 = b2 if lo else d2
            a3 = b3 if lo else d3
            a4 = b4 if lo else d4
            dt = (w[W_S, ln] - s0_poly(t, w[W_LOG_T, ln], a0, a1, a2, a3, a4, b6 if lo else d6)) * t / cp_poly(
                t, a0, a1, a2, a3, a4)
            tn = min(max(t + dt, T_SOLVE_MIN), T_SOLVE_MAX)
            act = w[W_ACT, ln]
            w[W_T, ln] = tn if act != 0.0 else t
            act = 0.0 if abs(dt) < NEWTON_STOP * tn else act
            w[W_ACT, ln] = act
            n_act += act
        if n_act == 0.0:
            break
    for ln in range(nl):
        lc = ln if per_lane else 0
        t = w[W_T, ln]
        r = 0 if t < T_MID else 1
        a0, a1, a2, a3, a4, a5, _ = _lane_coeffs(c, lc, r)
        h_is = h_poly(t, a0, a1, a2, a3, a4, a5)
        h_in = w[W_H_IN, ln]
        w[W_H_SS, ln] = h_in - (h_in - h_is) * w[W_ETA, ln] if expand else h_in + (h_is - h_in) / w[W_ETA, ln]
        w[W_T_IS, ln] = t


@core_jit(inline=True)
def _compression_paper(c: np.ndarray, r: float, t_in: float, h_in: float, pr: float, eta: float):
    """Eqs. (5)-(7) with the mean kappa of Eq. (6), iterated to a fixed point: (T_ss, h_ss, h_is)."""
    t_ss = t_in * pr ** _START_EXP_COMPRESSION + 10.0
    h_is = h_in
    h_ss = h_in
    for _ in range(_FIXED_POINT_ITERATIONS):
        cp_m = (h_scalar(c, t_ss) - h_in) / (t_ss - t_in) if abs(t_ss - t_in) > 1e-6 else 1000.0
        kappa = cp_m / (cp_m - r)
        t_is = t_in * pr ** ((kappa - 1.0) / kappa)
        h_is = h_scalar(c, t_is)
        h_ss = h_in + (h_is - h_in) / eta
        t_new = t_from_h_scalar(c, h_ss, t_ss)
        done = abs(t_new - t_ss) < _FIXED_POINT_TOL_K
        t_ss = t_new
        if done:
            break
    return t_ss, h_ss, h_is


@core_jit
def compression(c: np.ndarray, r: float, t_in: float, pr: float, eta: float, method: int):
    """Compressor outlet (Eq. 5-7): returns (T_ss_out, h_ss_out, h_is_out).

    ``pr`` = p_out/p_in >= 1, ``eta`` the isentropic efficiency from the map (Eq. 4).
    """
    h_in = h_scalar(c, t_in)
    if method == ENTROPY:
        h_ss, h_is, t_is = compression_h(c, r, t_in, h_in, pr, eta, method, 0.0)
        # guess: the outlet with c_p constant, T_in + (T_is - T_in)/eta (~1 K off; T_is was ~30 K off)
        return t_from_h_scalar(c, h_ss, t_in + (t_is - t_in) / eta), h_ss, h_is
    return _compression_paper(c, r, t_in, h_in, pr, eta)


@core_jit(inline=True)
def _expansion_paper(c: np.ndarray, r: float, t_in: float, h_in: float, pr: float, eta: float):
    """Eqs. (5), (6), (10) with the mean kappa, iterated to a fixed point: (T_ss, h_ss, h_is)."""
    t_ss = t_in * pr ** -_START_EXP_EXPANSION - 10.0
    h_is = h_in
    h_ss = h_in
    for _ in range(_FIXED_POINT_ITERATIONS):
        cp_m = (h_in - h_scalar(c, t_ss)) / (t_in - t_ss) if abs(t_ss - t_in) > 1e-6 else 1100.0
        kappa = cp_m / (cp_m - r)
        t_is = t_in * pr ** (-(kappa - 1.0) / kappa)
        h_is = h_scalar(c, t_is)
        h_ss = h_in - (h_in - h_is) * eta
        t_new = t_from_h_scalar(c, h_ss, t_ss)
        done = abs(t_new - t_ss) < _FIXED_POINT_TOL_K
        t_ss = t_new
        if done:
            break
    return t_ss, h_ss, h_is


@core_jit
def expansion(c: np.ndarray, r: float, t_in: float, pr: float, eta: float, method: int):
    """Turbine outlet (Eqs. 5, 6, 10): returns (T_ss_out, h_ss_out, h_is_out).

    ``pr`` = p_in/p_out >= 1 (expansion ratio), ``eta`` from the turbine map (Eq. 9).
    """
    h_in = h_scalar(c, t_in)
    if method == ENTROPY:
        h_ss, h_is, t_is = expansion_h(c, r, t_in, h_in, pr, eta, method, 0.0)
        return t_from_h_scalar(c, h_ss, t_in - (t_in - t_is) * eta), h_ss, h_is   # c_p-constant guess
    return _expansion_paper(c, r, t_in, h_in, pr, eta)


def isentropic_outlet(c: np.ndarray, r: float, t_in, pr, eta, *, expand: bool, method: int) -> np.ndarray:
    """Vectorised front end: T_ss_out for arrays of (t_in, pr, eta)."""
    fn = expansion if expand else compression
    t_in, pr, eta = np.broadcast_arrays(np.asarray(t_in, float), np.asarray(pr, float), np.asarray(eta, float))
    out = np.empty(t_in.shape)
    for i in np.ndindex(t_in.shape):
        out[i] = fn(c, r, float(t_in[i]), float(pr[i]), float(eta[i]), method)[0]
    return out
