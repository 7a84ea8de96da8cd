"""Compressor and turbine characteristics of the truth engine, from the MOOSE radial maps.

Data: ``mgt_truth/data/moose_radial_maps.yaml`` -- the raw speed lines of the MOOSE
Brayton-cycle tests (idaholab/moose, ``modules/thermal_hydraulics/test/tests/problems/
brayton_cycle/rp_comp_*k.csv`` and ``rp_turb_*k.csv``; file, path and commit per line).
A micro-turbine-class machine: 50-90 krpm lines of a 96 krpm / 0.25 kg/s design.

Compressor (``CompressorMap``).  The lines are pressure ratio against mass flow at fixed
speed, surge end first.  Normalisation on a design point of the 90 krpm line (the map's
top line, flow ``m_raw_des`` chosen per engine):

    n = N / N_line90,  phi = m / m_raw_des,  H = (PR - 1) / (PR_raw_des - 1)

and the standard scaling to an engine (e.g. Kurzke, "How to get component maps for
aircraft gas turbine performance calculations", ASME 96-GT-164): at corrected speed
n x N_des the engine's map gives PR = 1 + H (PR_des - 1) at corrected flow phi x m_des.
Along each line a flow coordinate x = (phi - phi_s(n)) / (phi_r(n) - phi_s(n)) runs from
the surge end (x = 0, the line's first point) to the point where the head has fallen to
``HEAD_REF_FRACTION`` of its surge value (x = 1), a point every MOOSE line reaches; H(n, x)
is shape-preserving (PCHIP) along each line and across the lines.  Below the lowest line
(n < 0.556) and above the top one the lines follow the similarity laws of a
centrifugal stage at fixed flow coefficient (flow ~ N, head ~ N^2; Dixon & Hall, Fluid
Mechanics and Thermodynamics of Turbomachinery, 7th ed., ch. 1), from the nearest line.
Beyond x = 1 (towards choke) and left of the surge line the head is extended linearly
with the end slopes.  Efficiency: the MOOSE data have none (the MOOSE tests use a
constant 0.79); the truth uses an efficiency island of its own (assumed, generic
radial-stage shape): eta = eta_des (1 - a_n (n - 1)^2) (1 - b (x - x_des)^2), b larger
towards choke than towards surge.

Turbine (``TurbineFlow``).  The MOOSE turbine lines are an "inverse compressor" (flow
rising with speed, pressure ratio 1 at zero speed), which a radial inflow turbine is not:
its swallowing capacity hardly depends on speed.  Divided by their flow at PR 3.4 the
three lines that reach choke (70, 80, 90 krpm) collapse onto one curve within a few
percent (``TurbineFlow.spread``); the truth uses that mean curve phi_t(PR) (flow / choke
flow) and a mild speed correction of its own, phi x (1 - k_n (n_t^2 - 1)) -- the
centrifugal pressure field of a radial rotor lowers its flow as speed rises (Watson &
Janota, Turbocharging the Internal Combustion Engine, 1982, ch. 5).  Below the lowest
data pressure ratio the curve follows Stodola's ellipse law phi ~ sqrt(1 - PR^-2)
(Dixon & Hall, ch. 4; scaled to meet the data), linear in (PR - 1) just above PR = 1 and
through zero at PR = 1.  Turbine efficiency is a function of the blade-speed ratio
U/C0 (``turbine_efficiency``).

Everything is evaluated through fine uniform tables built here once (scipy PCHIP), read in
the right-hand side with vectorised linear interpolation.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
import yaml
from scipy.interpolate import PchipInterpolator

MAP_FILE = "moose_radial_maps.yaml"
TOP_LINE_RPM = 90000.0          # the map's design line (n = 1)
HEAD_REF_FRACTION = 0.70        # x = 1 where (PR - 1) = 0.70 x its surge-end value
TURBINE_LINES_RPM = (70000, 80000, 90000)   # the lines that reach choke
TURBINE_PR_REF = 3.4            # their common reference (choke) pressure ratio
N_FINE = np.linspace(0.0, 1.25, 251)       # corrected-speed grid of the fast table
X_FINE = np.linspace(0.0, 1.0, 101)        # line-coordinate grid of the fast table
PR_T_FINE = np.linspace(1.0, 6.0, 5001)    # turbine pressure-ratio grid


def load_map_data() -> dict:
    """The raw MOOSE lines (``mgt_truth/data/moose_radial_maps.yaml``)."""
    return yaml.safe_load(resources.files("mgt_truth").joinpath("data", MAP_FILE).read_text())


def _uniform_index(grid: np.ndarray, v):
    """Index and weight of values ``v`` on a uniform ``grid`` (clamped)."""
    d = grid[1] - grid[0]
    u = (np.fmin(np.fmax(v, grid[0]), grid[-1] - 1e-9 * d) - grid[0]) / d     # fmin/fmax: NaN -> bound
    i = u.astype(np.intp)
    return i, u - i


def _line_ref_flow(m: np.ndarray, pr: np.ndarray) -> float:
    """Flow (raw kg/s) where the line's head (PR - 1) last falls to HEAD_REF_FRACTION of its first point."""
    head = pr - 1.0
    target = HEAD_REF_FRACTION * head[0]
    above = np.nonzero(head >= target)[0]
    j = int(above[-1])
    if j == len(m) - 1:
        raise ValueError("speed line does not fall to the reference head")
    w = (head[j] - target) / (head[j] - head[j + 1])
    return float(m[j] + w * (m[j + 1] - m[j]))


@dataclass(frozen=True)
class CompressorMap:
    """Normalised compressor characteristic on fast uniform tables.

    ``h_tab`` (len(N_FINE), len(X_FINE)) normalised head H(n, x); ``dhdx0`` / ``dhdx1``
    (len(N_FINE),) its x-slope at x = 0 and x = 1 (linear extensions); ``phi_s`` / ``phi_r``
    (len(N_FINE),) the normalised flows at x = 0 and x = 1; ``pr_raw_des`` and ``x_des``
    the raw design pressure ratio and its line coordinate; ``m_raw_des`` raw design flow, kg/s.
    """

    h_tab: np.ndarray
    dhdx0: np.ndarray
    dhdx1: np.ndarray
    phi_s: np.ndarray
    phi_r: np.ndarray
    m_raw_des: float
    pr_raw_des: float
    x_des: float
    lines: tuple          # (n, phi array, H array) of the MOOSE lines, normalised (for tests / docs)

    def lookup(self, n, phi):
        """(H, x) at corrected speed ``n`` and corrected flow ``phi`` (both normalised)."""
        i, w = _uniform_index(N_FINE, n)
        ps = self.phi_s[i] + w * (self.phi_s[i + 1] - self.phi_s[i])
        pr_ = self.phi_r[i] + w * (self.phi_r[i + 1] - self.phi_r[i])
        x = (phi - ps) / np.maximum(pr_ - ps, 1e-9)
        j, v = _uniform_index(X_FINE, x)
        t = self.h_tab
        h0 = t[i, j] + v * (t[i, j + 1] - t[i, j])
        h1 = t[i + 1, j] + v * (t[i + 1, j + 1] - t[i + 1, j])
        h = h0 + w * (h1 - h0)
        s0 = self.dhdx0[i] + w * (self.dhdx0[i + 1] - self.dhdx0[i])
        s1 = self.dhdx1[i] + w * (self.dhdx1[i + 1] - self.dhdx1[i])
        h = h + np.where(x < 0.0, s0 * x, 0.0) + np.where(x > 1.0, s1 * (x - 1.0), 0.0)
        return h, x


def compressor_map(m_raw_des: float) -> CompressorMap:
    """The compressor map normalised on the 90 krpm line at raw flow ``m_raw_des`` (kg/s)."""
    return _compressor_map(round(float(m_raw_des), 9))


@lru_cache(maxsize=8)
def _compressor_map(m_raw_des: float) -> CompressorMap:
    data = load_map_data()["compressor"]["lines"]
    top = next(ln for ln in data if float(ln["speed_rpm"]) == TOP_LINE_RPM)
    m_top, pr_top = np.asarray(top["mass_flow_kg_s"]), np.asarray(top["pressure_ratio"])
    if not m_top[0] < m_raw_des < m_top[-1]:
        raise ValueError(f"design flow {m_raw_des} kg/s is not on the 90 krpm line ({m_top[0]}..{m_top[-1]})")
    pr_raw_des = float(PchipInterpolator(m_top, pr_top)(m_raw_des))
    head_des = pr_raw_des - 1.0
    n_list, ps_list, pr_list, h_rows, lines = [], [], [], [], []
    for ln in sorted(data, key=lambda d: d["speed_rpm"]):
        m, pr = np.asarray(ln["mass_flow_kg_s"], float), np.asarray(ln["pressure_ratio"], float)
        n = float(ln["speed_rpm"]) / TOP_LINE_RPM
        m_s, m_r = float(m[0]), _line_ref_flow(m, pr)
        x = (m - m_s) / (m_r - m_s)
        keep = x <= 1.0 + 1e-9
        # the line up to its reference point, and the first point beyond it (so PCHIP reaches x = 1)
        k_end = int(np.nonzero(keep)[0][-1]) + 1
        xs, hs = x[: k_end + 1], (pr[: k_end + 1] - 1.0) / head_des
        h_line = PchipInterpolator(xs, hs)(X_FINE)
        n_list.append(n); ps_list.append(m_s / m_raw_des); pr_list.append(m_r / m_raw_des); h_rows.append(h_line)
        lines.append((n, m / m_raw_des, (pr - 1.0) / head_des))
    n_arr, h_arr = np.asarray(n_list), np.asarray(h_rows)
    ps_arr, pr_arr = np.asarray(ps_list), np.asarray(pr_list)
    # similarity-law lines below the lowest and above the top line (flow ~ n, head ~ n^2)
    lo = [0.05, 0.15, 0.25, 0.35, 0.45]
    hi = [1.12, 1.25]
    ext_n = np.r_[lo, n_arr, hi]
    ext_h = np.vstack([*(h_arr[0] * (v / n_arr[0]) ** 2 for v in lo), h_arr,
                       *(h_arr[-1] * (v / n_arr[-1]) ** 2 for v in hi)])
    ext_ps = np.r_[[ps_arr[0] * v / n_arr[0] for v in lo], ps_arr, [ps_arr[-1] * v / n_arr[-1] for v in hi]]
    ext_pr = np.r_[[pr_arr[0] * v / n_arr[0] for v in lo], pr_arr, [pr_arr[-1] * v / n_arr[-1] for v in hi]]
    # across speed: shape-preserving interpolation (PCHIP), through n = 0 (no flow, no head)
    ext_n = np.r_[0.0, ext_n]
    ext_h = np.vstack([np.zeros_like(X_FINE), ext_h])
    ext_ps, ext_pr = np.r_[0.0, ext_ps], np.r_[0.0, ext_pr]
    h_tab = PchipInterpolator(ext_n, ext_h, axis=0)(N_FINE)
    phi_s = PchipInterpolator(ext_n, ext_ps)(N_FINE)
    phi_r = PchipInterpolator(ext_n, ext_pr)(N_FINE)
    dx = X_FINE[1] - X_FINE[0]
    dhdx0 = (h_tab[:, 1] - h_tab[:, 0]) / dx
    dhdx1 = (h_tab[:, -1] - h_tab[:, -2]) / dx
    x_des = (m_raw_des - float(m_top[0])) / (_line_ref_flow(m_top, pr_top) - float(m_top[0]))
    return CompressorMap(h_tab, dhdx0, dhdx1, phi_s, phi_r, m_raw_des, pr_raw_des, float(x_des), tuple(lines))


def compressor_efficiency(eta_des, n, x, x_des, a_n, b_surge, b_choke, eta_min=0.30):
    """Isentropic efficiency (-) of the compressor at corrected speed n and line coordinate x.

    eta = eta_des (1 - a_n (n - 1)^2) (1 - b (x - x_des)^2), b = ``b_surge`` for x < x_des and
    ``b_choke`` above (assumed island shape, see the module docstring); at least ``eta_min``.
    """
    dx = x - x_des
    b = np.where(dx < 0.0, b_surge, b_choke)
    eta = eta_des * (1.0 - a_n * (n - 1.0) ** 2) * (1.0 - b * dx * dx)
    return np.maximum(eta, eta_min)


@dataclass(frozen=True)
class TurbineFlow:
    """Collapsed turbine swallowing characteristic phi_t(PR) = flow / flow at PR 3.4.

    ``phi_tab`` on ``PR_T_FINE``; ``spread`` the largest relative deviation of a MOOSE line
    from the mean curve over their common pressure-ratio range; ``pr_lo`` the lowest
    pressure ratio all three lines cover (Stodola's law below it).
    """

    phi_tab: np.ndarray
    spread: float
    pr_lo: float

    def phi(self, pr):
        """phi_t(PR) (-); PR < 1 (reverse flow) mirrored, phi_t(PR) = -phi_t(1 + (1 - PR))."""
        pr = np.asarray(pr, float)
        q = np.where(pr >= 1.0, pr, 2.0 - pr)
        i, w = _uniform_index(PR_T_FINE, q)
        v = self.phi_tab[i] + w * (self.phi_tab[i + 1] - self.phi_tab[i])
        return np.where(pr >= 1.0, v, -v)


@lru_cache(maxsize=1)
def turbine_flow() -> TurbineFlow:
    data = {int(ln["speed_rpm"]): ln for ln in load_map_data()["turbine"]["lines"]}
    curves = []
    for rpm in TURBINE_LINES_RPM:
        m = np.asarray(data[rpm]["mass_flow_kg_s"], float)
        pr = np.asarray(data[rpm]["pressure_ratio"], float)
        f = PchipInterpolator(pr, m)
        curves.append((pr, f, float(f(TURBINE_PR_REF))))
    pr_lo = max(c[0][0] for c in curves)
    grid = np.linspace(pr_lo, TURBINE_PR_REF, 200)
    norm = np.array([c[1](grid) / c[2] for c in curves])
    mean = norm.mean(axis=0)
    spread = float(np.max(np.abs(norm / mean - 1.0)))
    mean = np.maximum.accumulate(mean)                 # a swallowing line never falls with PR
    # above PR 3.4: the mean slope of the lines beyond it (flow still creeping up towards full choke)
    top = curves[-1]
    pr_top = top[0][-1]
    slope_hi = float((top[1](pr_top) / top[2] - 1.0) / (pr_top - TURBINE_PR_REF))
    # below pr_lo: Stodola's ellipse law, scaled to meet the data at pr_lo; linear near PR = 1
    def stodola(p):
        return np.sqrt(np.maximum(1.0 - p ** -2.0, 0.0))
    k = mean[0] / stodola(pr_lo)
    pr_lin = 1.02                                      # below: straight to (1, 0), slope of Stodola at 1.02
    phi = np.empty_like(PR_T_FINE)
    lo = PR_T_FINE < pr_lo
    phi[lo] = k * stodola(PR_T_FINE[lo])
    lin = PR_T_FINE < pr_lin
    phi[lin] = k * stodola(pr_lin) * (PR_T_FINE[lin] - 1.0) / (pr_lin - 1.0)
    mid = (PR_T_FINE >= pr_lo) & (PR_T_FINE <= TURBINE_PR_REF)
    phi[mid] = np.interp(PR_T_FINE[mid], grid, mean)
    hi = PR_T_FINE > TURBINE_PR_REF
    phi[hi] = 1.0 + slope_hi * (PR_T_FINE[hi] - TURBINE_PR_REF)
    return TurbineFlow(phi, spread, float(pr_lo))


def turbine_efficiency(eta_des, nu_ratio, eta_min=0.05):
    """Turbine isentropic efficiency (-) from the blade-speed ratio.

    ``nu_ratio`` = (U/C0) / (U/C0)_design, U the rotor tip speed and C0 = sqrt(2 dh_is) the
    spouting velocity.  The efficiency of a radial inflow turbine is close to a parabola in
    U/C0 with its peak near U/C0 ~ 0.7 (Dixon & Hall, ch. 8; Whitfield & Baines, Design of
    Radial Turbomachines, 1990): eta = eta_des (2 r - r^2), r = nu_ratio, the design taken at
    the peak; at least ``eta_min``.
    """
    r = np.clip(nu_ratio, 0.0, 2.0)
    return np.maximum(eta_des * (2.0 * r - r * r), eta_min)
