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
from .nasa7 import h_scalar, s0_scalar, t_from_h_scalar, t_from_s0_scalar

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
    stop of ``nasa7._NEWTON_STOP``, ~1e-12 T); 0 starts from the constant-kappa outlet.  T_is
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
