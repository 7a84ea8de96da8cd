"""Compiled map lookups for the plant kernel (Eqs. 4 and 9).

Maps arrive as regular fine grids built by :func:`mgt_twin.components.maps.build_table`
(cubic resampling of the published lines), so a bilinear lookup here is smooth enough
for the matching iteration.  A point outside the map is clamped to its edge *and
reported* through status bits -- never silently extrapolated.

Table layout: ``tab[k, i_speed, j_beta]`` with k = 0 pressure ratio, 1 corrected flow
(kg/s), 2 isentropic efficiency; ``ax = [speed0, dspeed, n_speed, beta0, dbeta, n_beta,
1/dbeta]``.  The reciprocal lets a lookup multiply where it would divide: the matching's
serial chain runs through beta, and a division costs it ~3x a multiplication's latency
(``docs/benchmarks.md``, "Kernel design findings").  The speed's division stays: the corrected speed is
known before the matching starts, so that division is off the chain.
"""
from __future__ import annotations

import numpy as np

from ..thermo.jit import core_jit
from .map_status import BETA_HIGH, BETA_LOW, OK, SPEED_HIGH, SPEED_LOW  # noqa: F401 - the one coding


def pack(speed: np.ndarray, beta: np.ndarray, pr: np.ndarray, wc: np.ndarray, eta: np.ndarray):
    """Pack a regular-grid table into the kernel's (tab, ax) arrays."""
    ds = np.diff(speed)
    db = np.diff(beta)
    if not (np.allclose(ds, ds[0]) and np.allclose(db, db[0])):
        raise ValueError("kernel maps need regular speed and beta grids")
    tab = np.ascontiguousarray(np.stack([pr, wc, eta]), dtype=np.float64)
    inv_db = 1.0 / db[0]
    # the reciprocal rounded down where it must be, so that the top beta line (either of its
    # two spellings) still maps into the grid and is never reported as off the map
    for top in (beta[-1], beta[0] + db[0] * (len(beta) - 1)):
        while (top - beta[0]) * inv_db > len(beta) - 1:
            inv_db = np.nextafter(inv_db, 0.0)
    ax = np.array([speed[0], ds[0], len(speed), beta[0], db[0], len(beta), inv_db], dtype=np.float64)
    return tab, ax


@core_jit(inline=True)
def _speed_cell(ax: np.ndarray, speed: float):
    ns = int(ax[2])
    status = OK
    s = (speed - ax[0]) / ax[1]
    if not s >= 0.0:                 # NaN too: never an index from NaN
        s = 0.0
        status = SPEED_LOW
    elif s > ns - 1:
        s = ns - 1.0
        status = SPEED_HIGH
    i = min(int(s), ns - 2)
    return i, s - i, status


@core_jit(inline=True)
def lookup_d(tab: np.ndarray, ax: np.ndarray, speed: float, beta: float):
    """:func:`lookup` with the slopes along the speed line: (pr, wc, eta, status, dpr/dbeta, dwc/dbeta).

    The bilinear cell is linear in beta, so the slopes are exact (0 where beta is clamped
    to an edge); the matching's Newton iteration uses them instead of a finite difference.
    """
    i, fs, status = _speed_cell(ax, speed)
    nb = int(ax[5])
    b = (beta - ax[3]) * ax[6]
    inside = 1.0
    if not b >= 0.0:                 # NaN too
        b = 0.0
        status |= BETA_LOW
        inside = 0.0
    elif b > nb - 1:
        b = nb - 1.0
        status |= BETA_HIGH
        inside = 0.0
    j = min(int(b), nb - 2)
    fb = b - j
    w00 = (1 - fs) * (1 - fb)
    w01 = (1 - fs) * fb
    w10 = fs * (1 - fb)
    w11 = fs * fb
    pr = w00 * tab[0, i, j] + w01 * tab[0, i, j + 1] + w10 * tab[0, i + 1, j] + w11 * tab[0, i + 1, j + 1]
    wc = w00 * tab[1, i, j] + w01 * tab[1, i, j + 1] + w10 * tab[1, i + 1, j] + w11 * tab[1, i + 1, j + 1]
    eta = w00 * tab[2, i, j] + w01 * tab[2, i, j + 1] + w10 * tab[2, i + 1, j] + w11 * tab[2, i + 1, j + 1]
    k = inside * ax[6]
    dpr = k * ((1 - fs) * (tab[0, i, j + 1] - tab[0, i, j]) + fs * (tab[0, i + 1, j + 1] - tab[0, i + 1, j]))
    dwc = k * ((1 - fs) * (tab[1, i, j + 1] - tab[1, i, j]) + fs * (tab[1, i + 1, j + 1] - tab[1, i + 1, j]))
    return pr, wc, eta, status, dpr, dwc


@core_jit
def lookup(tab: np.ndarray, ax: np.ndarray, speed: float, beta: float):
    """(pr, wc, eta, status) at normalised corrected speed and beta, bilinear."""
    pr, wc, eta, status, _, _ = lookup_d(tab, ax, speed, beta)
    return pr, wc, eta, status


@core_jit
def beta_from_pr(tab: np.ndarray, ax: np.ndarray, speed: float, pr: float):
    """Invert a speed line of increasing pressure ratio: (beta, status).

    The paper's turbine model finds beta from the pressure ratio, then flow and
    efficiency from beta and corrected speed (Eq. 9).
    """
    beta, status, _ = beta_from_pr_d(tab, ax, speed, pr)
    return beta, status


@core_jit(inline=True)
def beta_from_pr_d(tab: np.ndarray, ax: np.ndarray, speed: float, pr: float):
    """:func:`beta_from_pr` with its exact slope: (beta, status, dbeta/dpr), 0 where clamped."""
    i, fs, status = _speed_cell(ax, speed)
    nb = int(ax[5])
    lo_pr = (1 - fs) * tab[0, i, 0] + fs * tab[0, i + 1, 0]
    hi_pr = (1 - fs) * tab[0, i, nb - 1] + fs * tab[0, i + 1, nb - 1]
    if pr <= lo_pr:
        return ax[3], status | (BETA_LOW if pr < lo_pr else 0), 0.0
    if pr >= hi_pr:
        return ax[3] + ax[4] * (nb - 1), status | (BETA_HIGH if pr > hi_pr else 0), 0.0
    # the cell with v(lo) <= pr < v(lo + 1) is unique on a rising line; start where a straight
    # line would put pr and walk (0-2 cells on the smooth lines; a bisection took 7
    # unpredictable branches), which finds the same cell and so the same value
    lo = min(max(int((pr - lo_pr) * ((nb - 1) / (hi_pr - lo_pr))), 0), nb - 2)   # the division off pr's chain
    v0 = (1 - fs) * tab[0, i, lo] + fs * tab[0, i + 1, lo]
    while lo > 0 and v0 > pr:
        lo -= 1
        v0 = (1 - fs) * tab[0, i, lo] + fs * tab[0, i + 1, lo]
    v1 = (1 - fs) * tab[0, i, lo + 1] + fs * tab[0, i + 1, lo + 1]
    while lo < nb - 2 and v1 <= pr:
        lo += 1
        v0 = v1
        v1 = (1 - fs) * tab[0, i, lo + 1] + fs * tab[0, i + 1, lo + 1]
    return ax[3] + ax[4] * (lo + (pr - v0) / (v1 - v0)), status, ax[4] / (v1 - v0)
