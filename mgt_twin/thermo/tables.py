"""Tabulated h(T), T(h) and s°(T) of air and of stoichiometric products.

Why two tables suffice.  Burning ``far`` kg of fuel per kg of air gives products whose
mass fractions are linear in ``far`` (``thermo/gas.py``, Eq. 18), so the products at any
fuel-air ratio are a *mass-weighted mixture* of air (w = 0) and stoichiometric products
(w = 1) with

    w = far (1 + far_st) / (far_st (1 + far)),

and every mass-specific property that is linear in composition -- h (Eq. 1), c_p (Eq. 2),
s° (Eq. 3, without the mixing term, which cancels in an isentropic change at fixed
composition) -- is ``(1 - w) X_air + w X_st``.

The tables hold h, c_p and s° on a uniform temperature grid that has the NASA-7 range
break (1000 K) as a node, so each interval lies inside one polynomial; between nodes h
and s° are cubic Hermite interpolants with their exact derivatives c_p and c_p/T.  The
interpolation error is (dT^4 / 384) max|d^4h/dT^4|: about 1e-12 of c_p T on the 5 K grid
(``test/test_thermo_tables.py`` checks 1e-6 against Cantera).  T(h) is a Hermite table
of the inverse (dT/dh = 1/c_p) on a uniform h grid for the two end compositions, refined
for a mixture by Newton steps on the mixture's tabulated h.

Whether the kernel uses them is a measured choice (docs/benchmarks.md): the NASA-7
evaluation is ~10 flops on coefficients the kernel already mixes once per step, so a
table only pays where it replaces a log (s°) or an iteration (T(h)).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import nasa7
from .jit import core_jit

T_LO = 200.0          # K, table range (the kernel's states stay within 250-1400 K)
T_HI = 3000.0         # K
DT_GRID = 1.0         # K; T_MID = 1000 K is a node (the 5 K grid missed 1e-6 on c_p: 2.6e-6)
N_H_GRID = 4000       # nodes of the inverse table T(h)

# indices of the forward table tab[comp, quantity, end of cell, cell]
AIR, STOICH = 0, 1
Q_H, Q_CP, Q_S0 = 0, 1, 2


@dataclass(frozen=True)
class ThermoTables:
    """Forward table ``tab`` (2 compositions, 3 quantities, 2 ends, n cells of DT_GRID from
    T_LO), inverse tables ``inv`` (2, 2, m)
    (T and dT/dh on ``h0 + k dh``) per end composition, and the stoichiometric FAR."""

    tab: np.ndarray
    inv: np.ndarray
    inv_h0: np.ndarray     # (2,)
    inv_dh: np.ndarray     # (2,)
    far_st: float

    def weight(self, far: float) -> float:
        return mixture_weight(far, self.far_st)


def build(c_air: np.ndarray, c_nu: np.ndarray, far_st: float) -> ThermoTables:
    """Tables from the mass-basis NASA-7 coefficient sets of air and of the fuel's
    products-per-kg-fuel ``c_nu`` (``GasModel.kernel_arrays``), any reference of h."""
    node = (nasa7.T_MID - T_LO) / DT_GRID
    if abs(node - round(node)) > 1e-12:
        raise ValueError("the NASA-7 range break must be a table node")
    t = T_LO + DT_GRID * np.arange(int(round((T_HI - T_LO) / DT_GRID)) + 1)
    c_st = (c_air + far_st * c_nu) / (1.0 + far_st)
    tab = np.empty((2, 3, 2, t.size - 1))
    inv = np.empty((2, 2, N_H_GRID))
    h0 = np.empty(2)
    dh = np.empty(2)
    for k, c in enumerate((c_air, c_st)):
        # each cell's ends from the polynomial range of the cell: the two NASA-7 ranges
        # differ slightly at 1000 K, and a cell that mixed them would be off by 1e-4 in c_p
        lo = np.stack([c[0], c[0]])
        right = t[1:]
        for q, fn in ((Q_H, nasa7.h), (Q_CP, nasa7.cp), (Q_S0, nasa7.s0)):
            tab[k, q, 0] = fn(c, t[:-1])
            tab[k, q, 1] = np.where(right <= nasa7.T_MID, fn(lo, right), fn(c, right))
        h0[k], h1 = tab[k, Q_H, 0, 0], tab[k, Q_H, 1, -1]
        dh[k] = (h1 - h0[k]) / (N_H_GRID - 1)
        hh = h0[k] + dh[k] * np.arange(N_H_GRID)
        tt = nasa7.t_from_h(c, hh, 1000.0)
        inv[k, 0] = tt
        inv[k, 1] = 1.0 / nasa7.cp(c, tt)
    return ThermoTables(tab, inv, h0, dh, float(far_st))


@core_jit
def mixture_weight(far: float, far_st: float) -> float:
    """Mass share w of stoichiometric products in the products at ``far`` (module docstring)."""
    return far * (1.0 + far_st) / (far_st * (1.0 + far))


@core_jit
def _hermite(y0, y1, d0, d1, s, step):
    """Cubic Hermite on [0, 1] at s with end values y and end slopes d (per unit of x, step = dx)."""
    s2 = s * s
    s3 = s2 * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * step * d0
            + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * step * d1)


@core_jit
def _cell(t: float, n: int):
    x = (t - T_LO) / DT_GRID
    i = int(x)
    if i < 0:
        i = 0
    elif i > n - 1:
        i = n - 1
    return i, x - i


@core_jit
def h_tab(tab: np.ndarray, w: float, t: float) -> float:
    """h(T) of the mixture with stoichiometric share ``w``, J/kg."""
    i, s = _cell(t, tab.shape[3])
    out = 0.0
    for k in range(2):
        wk = 1.0 - w if k == 0 else w
        if wk != 0.0:
            out += wk * _hermite(tab[k, Q_H, 0, i], tab[k, Q_H, 1, i], tab[k, Q_CP, 0, i], tab[k, Q_CP, 1, i], s,
                                 DT_GRID)
    return out


@core_jit
def cp_tab(tab: np.ndarray, w: float, t: float) -> float:
    """c_p(T) of the mixture: the derivative of the h interpolant (consistent with h_tab)."""
    i, s = _cell(t, tab.shape[3])
    out = 0.0
    for k in range(2):
        wk = 1.0 - w if k == 0 else w
        if wk != 0.0:
            h0, h1 = tab[k, Q_H, 0, i], tab[k, Q_H, 1, i]
            d0, d1 = tab[k, Q_CP, 0, i], tab[k, Q_CP, 1, i]
            s2 = s * s
            out += wk * ((6 * s2 - 6 * s) * (h0 - h1) / DT_GRID + (3 * s2 - 4 * s + 1) * d0 + (3 * s2 - 2 * s) * d1)
    return out


@core_jit
def s0_tab(tab: np.ndarray, w: float, t: float) -> float:
    """s°(T) of the mixture, J/kg/K (no mixing or pressure term)."""
    i, s = _cell(t, tab.shape[3])
    t0 = T_LO + DT_GRID * i
    t1 = t0 + DT_GRID
    out = 0.0
    for k in range(2):
        wk = 1.0 - w if k == 0 else w
        if wk != 0.0:
            out += wk * _hermite(tab[k, Q_S0, 0, i], tab[k, Q_S0, 1, i], tab[k, Q_CP, 0, i] / t0,
                                 tab[k, Q_CP, 1, i] / t1, s, DT_GRID)
    return out


@core_jit
def t_from_h_tab(tab: np.ndarray, inv: np.ndarray, inv_h0: np.ndarray, inv_dh: np.ndarray, w: float,
                 h: float) -> float:
    """T(h) of the mixture: the end compositions' inverse tables, weighted, as the first
    guess, then Newton on :func:`h_tab` (one or two steps; none at w = 0 or 1 beyond the
    interpolation error)."""
    g = 0.0
    for k in range(2):
        wk = 1.0 - w if k == 0 else w
        if wk != 0.0:
            x = (h - inv_h0[k]) / inv_dh[k]
            i = int(x)
            n = inv.shape[2]
            if i < 0:
                i = 0
            elif i > n - 2:
                i = n - 2
            g += wk * _hermite(inv[k, 0, i], inv[k, 0, i + 1], inv[k, 1, i], inv[k, 1, i + 1], x - i, inv_dh[k])
    t = g
    for _ in range(8):
        dt = (h - h_tab(tab, w, t)) / cp_tab(tab, w, t)
        t += dt
        if abs(dt) < 1e-10 * t:
            break
    return t
