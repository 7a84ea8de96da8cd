#!/usr/bin/env python3
"""Generate the normalised compressor and turbine map files of the MGT twin.

Writes ``config/maps/compressor.yaml`` and ``config/maps/turbine.yaml``, and the bench
engine's differently shaped compressor ``config/maps/compressor_bench.yaml``.  The
files are *generated* (never hand-edited) so that every number in them can be
traced back to a public source or to the documented model below.

Both maps feed the 0D model of the MITIS MICRO-10 micro gas turbine:

* paper Eq. (4): compressor ``(pi, eta_is) = f_c,map(beta, N/sqrt(T_in/T_ref))``
* paper Eq. (9): turbine ``(mdot*sqrt(T_in/T_ref)/(p_in/p_ref), eta_is)
  = f_t,map(beta, N/sqrt(T_in/T_ref))``, beta found from the pressure ratio.

All values are stored normalised at a design point (speed 1.0, ``design_beta``)::

    pr_minus_one_norm = (PR - 1) / (PR_d - 1)
    flow_norm         = W_corr / W_corr,d
    eta_norm          = eta_is / eta_is,d

and the engine model rescales them with its own design values
(``mgt_twin.components.maps.build_table``).

Compressor: the public generic radial compressor map "IPC01" as published in
Himscipy/EAGERS ``Simulation/BasicFunctions/BuildCompressorMapFile.m``.  Only the
published numbers are transcribed below (public data); no code is reused.

Turbine: a documented mean-line model of a radial inflow turbine (see
``turbine_flow_norm`` and ``turbine_eta_norm``):

* corrected flow from the Stodola ellipse law / swallowing capacity, with a mild
  speed-dependent reduction of swallowing capacity from the rotor's centrifugal
  pressure field;
* isentropic efficiency from the blade-speed ratio ``U/C0`` with a parabolic
  characteristic peaking at ``U/C0 ~ 0.7`` (S. L. Dixon & C. A. Hall, *Fluid
  Mechanics and Thermodynamics of Turbomachinery*, radial turbine chapter,
  "optimum efficiency considerations" / nominal design ``U2/c0 = 0.707``).

Usage::

    .venv/bin/python tools/make_maps.py [--out-dir config/maps]
"""
from __future__ import annotations

import argparse
import datetime
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.interpolate import PchipInterpolator

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT_DIR = REPO_ROOT / "config" / "maps"

# Significant digits written to YAML: the source data have <= 7 significant
# digits, 12 keeps the design point exactly 1.0 and all repaired increments.
YAML_SIG_DIGITS = 12

# Physically meaningful efficiency floor, fraction of design efficiency.  A
# negative or near-zero isentropic efficiency is not a valid map value (IPC01
# goes down to -2.2 at its 0.359 speed line, choke end); 0.30 of design keeps
# the map usable for start-up transients without inventing a power source.
ETA_FLOOR_NORM = 0.30

# ---------------------------------------------------------------------------
# Compressor: IPC01 data (public), transcribed from the source file.
# ---------------------------------------------------------------------------
IPC01_REPO = "Himscipy/EAGERS"
IPC01_FILE = "Simulation/BasicFunctions/BuildCompressorMapFile.m"
IPC01_COMMIT = "dc7ad87d93f742cfc11283ab8ad924b4e6b80626"

# Normalisers used by the source file itself (flow/274, (PR-1)/1.24+1, eta/0.80).
IPC01_FLOW_DIVISOR = 274.0
IPC01_PR_MINUS_ONE_DIVISOR = 1.24
IPC01_ETA_DIVISOR = 0.80

# Relative corrected speed of the 9 speed lines.
IPC01_SPEED = (0.359, 0.528, 0.661, 0.791, 0.88, 0.952, 1.0, 1.028, 1.144)
# The source lists beta = linspace(0, 1, 20) rounded to 5 decimals.
IPC01_N_BETA = 20

# Corrected flow as published (before /274); rows = speed lines, beta 0 -> 1.
IPC01_FLOW = (
    (124.65775, 121.75579, 118.85383, 115.95188, 113.04992, 110.06981, 106.94243,
     103.60024, 100.03992, 96.23795, 92.22882, 88.13062, 84.05632, 80.00694,
     76.04159, 72.14340, 68.28065, 64.41790, 60.55515, 56.692400),
    (159.94666, 158.07774, 156.13965, 153.98351, 151.63368, 149.1465, 146.27401,
     143.16527, 139.78906, 136.09641, 132.29239, 128.41141, 124.45399, 120.42741,
     116.3747, 112.29303, 108.21136, 104.12969, 100.04802, 95.966350),
    (191.17928, 190.10637, 189.02541, 187.58557, 186.12389, 184.23666, 182.22597,
     179.76842, 177.02192, 174.04072, 170.75139, 167.35222, 163.75404, 159.98319,
     156.11904, 152.05645, 147.97521, 143.89396, 139.81272, 135.73147),
    (223.80188, 223.7814, 223.5571, 223.3328, 222.91831, 222.26956, 221.56322,
     220.31363, 219.0129, 217.07583, 215.00973, 212.49969, 209.78584, 206.70699,
     203.37328, 199.74565, 195.84441, 191.70381, 187.56322, 183.42262),
    (251.990, 251.9900, 251.9900, 251.95132, 251.89044, 251.80959, 251.39489,
     250.98019, 250.16428, 249.21887, 247.78455, 246.21073, 244.09721, 241.87838,
     239.18795, 236.31107, 233.06111, 229.54917, 225.7572, 221.96523),
    (274.921, 274.9210, 274.9210, 274.92100, 274.92100, 274.92100, 274.90015,
     274.83182, 274.6744, 274.3091, 273.7423, 272.96622, 271.76761, 270.34153,
     268.67402, 266.59303, 264.28247, 261.74229, 258.76241, 255.77952),
    (289.956, 289.9560, 289.9560, 289.95600, 289.95600, 289.95600, 289.95600,
     289.9560, 289.9560, 289.90237, 289.79107, 289.43447, 288.87666, 288.06252,
     286.96419, 285.60089, 283.96005, 281.99595, 279.74861, 277.45013),
    (295.367, 295.3670, 295.3670, 295.36700, 295.36700, 295.36700, 295.36700,
     295.3670, 295.3670, 295.36702, 295.32713, 295.1582, 294.82257, 294.27031,
     293.4573, 292.38318, 291.05662, 289.47158, 287.62652, 285.72779),
    (313.9295, 313.9295, 313.9295, 313.9295, 313.9295, 313.9295, 313.9295,
     313.9295, 313.9295, 313.9295, 313.9295, 313.9295, 313.88497, 313.79592,
     313.66234, 313.3862, 312.88562, 312.29459, 311.55263, 310.80288),
)

# Total pressure ratio as published (before (PR-1)/1.24+1).
IPC01_PR = (
    (0.92409, 0.94734, 0.96963, 0.99096, 1.01134, 1.03053, 1.04829, 1.06435,
     1.07862, 1.09093, 1.10134, 1.11018, 1.11784, 1.12432, 1.12985, 1.13438,
     1.13781, 1.13998, 1.14089, 1.14053),
    (1.02208, 1.05309, 1.08321, 1.11185, 1.13901, 1.16485, 1.18827, 1.20977,
     1.22913, 1.24602, 1.26129, 1.27504, 1.28725, 1.29792, 1.30725, 1.31519,
     1.32188, 1.32732, 1.33149, 1.3344),
    (1.13784, 1.17678, 1.21531, 1.25178, 1.28764, 1.32089, 1.35288, 1.38187,
     1.40852, 1.43302, 1.45487, 1.47509, 1.49313, 1.50907, 1.52333, 1.53523,
     1.54583, 1.55521, 1.56338, 1.57032),
    (1.28787, 1.3376, 1.38622, 1.43475, 1.4821, 1.52789, 1.5731, 1.61464,
     1.65541, 1.69154, 1.72617, 1.75708, 1.78578, 1.81105, 1.83355, 1.85292,
     1.86922, 1.8826, 1.89482, 1.90586),
    (1.44146, 1.49658, 1.55171, 1.60658, 1.6613, 1.71585, 1.76806, 1.82012,
     1.86911, 1.91685, 1.96055, 2.00269, 2.04006, 2.07593, 2.10726, 2.13624,
     2.16125, 2.1831, 2.20155, 2.21894),
    (1.58279, 1.64213, 1.70147, 1.7608, 1.82014, 1.87947, 1.93865, 1.99745,
     2.05553, 2.11185, 2.16638, 2.21895, 2.26762, 2.3139, 2.35757, 2.39698,
     2.43365, 2.46747, 2.49641, 2.52445),
    (1.68344, 1.74549, 1.80755, 1.86961, 1.93167, 1.99373, 2.05579, 2.11784,
     2.1799, 2.2415, 2.30258, 2.36145, 2.41837, 2.47274, 2.52417, 2.57273,
     2.61817, 2.65993, 2.69827, 2.73541),
    (1.72120, 1.78423, 1.84726, 1.91029, 1.97332, 2.03635, 2.09938, 2.16241,
     2.22544, 2.28847, 2.35115, 2.41265, 2.47255, 2.53032, 2.58541, 2.6377,
     2.68715, 2.7336, 2.77692, 2.81912),
    (1.85698, 1.92331, 1.98964, 2.05598, 2.12231, 2.18864, 2.25497, 2.3213,
     2.38763, 2.45396, 2.52029, 2.58663, 2.65253, 2.71797, 2.78294, 2.8464,
     2.90744, 2.96736, 3.02546, 3.08323),
)

# Isentropic efficiency as published (before /0.80).
IPC01_ETA = (
    (-2.20156, -1.2245, -0.5726, -0.1429, 0.15738, 0.37411, 0.53422, 0.6505,
     0.72569, 0.76754, 0.78904, 0.79595, 0.79617, 0.79078, 0.78185, 0.76968,
     0.75349, 0.73236, 0.70691, 0.67762),
    (0.14171, 0.31251, 0.45157, 0.56155, 0.64785, 0.71562, 0.76491, 0.79737,
     0.81328, 0.82081, 0.82336, 0.8219, 0.81707, 0.80978, 0.80034, 0.78918,
     0.77599, 0.75589, 0.73584, 0.71078),
    (0.45429, 0.54588, 0.62478, 0.68708, 0.74015, 0.78035, 0.81018, 0.82807,
     0.83789, 0.8407, 0.84048, 0.83776, 0.83241, 0.82495, 0.81593, 0.80517,
     0.79298, 0.77719, 0.76053, 0.74035),
    (0.55133, 0.61502, 0.66861, 0.71648, 0.75647, 0.78861, 0.81608, 0.83368,
     0.84504, 0.84962, 0.85053, 0.84842, 0.84481, 0.83789, 0.82887, 0.81758,
     0.80566, 0.79386, 0.7807, 0.76754),
    (0.58742, 0.63419, 0.677, 0.71477, 0.7484, 0.77879, 0.80391, 0.82436,
     0.8388, 0.84842, 0.85263, 0.85415, 0.85285, 0.85042, 0.84566, 0.83965,
     0.83188, 0.82286, 0.81208, 0.80027),
    (0.59161, 0.62825, 0.6634, 0.69501, 0.72398, 0.7507, 0.77486, 0.79583,
     0.81411, 0.82856, 0.83948, 0.84701, 0.85021, 0.85156, 0.85132, 0.84887,
     0.84518, 0.84033, 0.8337, 0.82689),
    (0.59311, 0.62569, 0.65576, 0.6834, 0.70822, 0.73146, 0.75342, 0.77392,
     0.79233, 0.80857, 0.82269, 0.83319, 0.84071, 0.84526, 0.84741, 0.84799,
     0.84701, 0.8446, 0.84092, 0.83683),
    (0.59132, 0.62153, 0.64956, 0.67561, 0.69841, 0.72092, 0.74044, 0.75923,
     0.77712, 0.79379, 0.80808, 0.8201, 0.82966, 0.83636, 0.8402, 0.84216,
     0.84285, 0.84216, 0.84027, 0.83794),
    (0.55993, 0.58794, 0.61411, 0.63863, 0.66179, 0.68241, 0.70227, 0.7196,
     0.73587, 0.74994, 0.76316, 0.775, 0.78531, 0.79484, 0.80361, 0.81088,
     0.81703, 0.82076, 0.82265, 0.82341),
)

# Published surge line of the 1.0 speed line (flow before /274, PR before the
# 1.24 scaling): used only to report the surge margin of the chosen design beta.
IPC01_SURGE_FLOW_AT_DESIGN_SPEED = 279.052
IPC01_SURGE_PR_AT_DESIGN_SPEED = 2.7096

# Design-point rule: efficiency within 1 % of the 1.0-line maximum, on the choke
# side of the peak; of those candidates the most choke-side node is taken
# (largest surge margin).
DESIGN_SPEED = 1.0
DESIGN_ETA_TOLERANCE = 0.01

# Data repair: minimum pressure-ratio step along a beta line (source resolution
# is 5 decimals), used to make the characteristic strictly monotonic.
IPC01_MIN_PR_STEP = 1.0e-5

# ---------------------------------------------------------------------------
# Turbine: radial inflow turbine mean-line model constants.
# ---------------------------------------------------------------------------
# Design pressure ratio assumed for the *shape* of the curves (MITIS MICRO-10
# cycle, compressor PR ~3 minus recuperator/combustor losses); the engine
# rescales the PR with its own design value.
TURBINE_PR_DESIGN = 2.85
# Beta maps linearly to PR in [PR_MIN, PR_MAX] on every speed line.
TURBINE_PR_MIN = 1.05
TURBINE_PR_MAX = 4.0
# 60 beta nodes (59 intervals) put PR_d = 2.85 exactly on node 36.
TURBINE_N_BETA = 60
# Speed lines 0.25 ... 1.15, denser around design; all lie on a 0.075 grid.
TURBINE_SPEED = (0.25, 0.40, 0.55, 0.70, 0.775, 0.85, 0.925, 1.0, 1.075, 1.15)
# Ratio of specific heats of lean combustion products at 900-1200 K
# (typical MGT turbine inlet), only shapes U/C0 through dh_is.
TURBINE_GAMMA = 1.33
# Optimum blade-speed ratio U/C0 of a radial inflow turbine (Dixon & Hall:
# ~0.7, nominal design 0.707); the design point is placed at the optimum.
TURBINE_NU_OPT = 0.70
# Curvature of the parabolic eta(U/C0) characteristic.  K = 1 makes
# eta = eta_peak * x * (2 - x) with x = nu/nu_opt, i.e. zero work at U = 0
# and at U/C0 = 2 nu_opt, the classic parabola of Euler work minus leaving loss.
TURBINE_ETA_CURVATURE = 1.0
# Swallowing-capacity reduction with corrected speed from the centrifugal
# pressure field in the rotor: phi(N) = 1 - K * N^2.  K = 0.04 gives a 4.5 %
# drop between 30 % and 110 % speed (the "few %" typical of radial turbines).
TURBINE_K_CENTRIFUGAL = 0.04

# Public cross-check data: idaholab/moose
# modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_turb_90k.csv,
# (pressure ratio, mass flow / mass flow at PR 3.8214) at selected points.
# Same for rp_turb_50k.csv, normalised at its highest PR 1.9957.
MOOSE_CHECK = (
    ("90k", 3.8214, ((1.2932, 0.6466), (1.9997, 0.9344), (2.8277, 0.9763))),
    ("50k", 1.9957, ((1.1197, 0.4344), (1.4967, 0.9027))),
)


# ---------------------------------------------------------------------------
# Compressor generation.
# ---------------------------------------------------------------------------
def ipc01_arrays() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return IPC01 (speed, beta, flow, pr, eta) with the source's own scaling.

    Applies exactly the normalisation of the source file: flow/274,
    PR -> (PR-1)/1.24 + 1, eta/0.80.  beta = linspace(0, 1, 20).
    """
    speed = np.asarray(IPC01_SPEED, dtype=np.float64)
    beta = np.linspace(0.0, 1.0, IPC01_N_BETA)
    flow = np.asarray(IPC01_FLOW, dtype=np.float64) / IPC01_FLOW_DIVISOR
    pr = (np.asarray(IPC01_PR, dtype=np.float64) - 1.0) / IPC01_PR_MINUS_ONE_DIVISOR + 1.0
    eta = np.asarray(IPC01_ETA, dtype=np.float64) / IPC01_ETA_DIVISOR
    return speed, beta, flow, pr, eta


def repair_monotonic(flow: np.ndarray, pr: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Make each compressor beta line monotonic with the smallest possible change.

    Why: the map loader requires PR strictly increasing and flow non-increasing
    in beta (a unique beta per operating point, paper Eq. 4).  IPC01 violates
    this at two points by rounding-level amounts.  Flow: running minimum along
    beta.  PR: each value at least the previous one plus ``IPC01_MIN_PR_STEP``
    (scaled by the source's 1.24 divisor).  Returns repaired copies and a list of
    human-readable change notes for the provenance block.
    """
    flow_r = np.minimum.accumulate(flow, axis=1)
    pr_r = pr.copy()
    step = IPC01_MIN_PR_STEP / IPC01_PR_MINUS_ONE_DIVISOR
    for i in range(pr_r.shape[0]):
        for j in range(1, pr_r.shape[1]):
            pr_r[i, j] = max(pr_r[i, j], pr_r[i, j - 1] + step)
    notes = []
    for name, old, new, unit in (("flow", flow, flow_r, IPC01_FLOW_DIVISOR),
                                 ("pressure ratio", pr, pr_r, None)):
        for i, j in zip(*np.nonzero(old != new)):
            if unit is None:  # report in the source's published units
                o = (old[i, j] - 1.0) * IPC01_PR_MINUS_ONE_DIVISOR + 1.0
                n = (new[i, j] - 1.0) * IPC01_PR_MINUS_ONE_DIVISOR + 1.0
            else:
                o, n = old[i, j] * unit, new[i, j] * unit
            notes.append(f"{name} at speed {IPC01_SPEED[i]} beta index {j}: "
                         f"{o:.5f} -> {n:.5f} (published units)")
    return flow_r, pr_r, notes


def choose_design_beta_index(eta_line: np.ndarray) -> int:
    """Pick the design beta node on the design speed line.

    Rule: among nodes on the choke side of (or at) the efficiency peak whose
    efficiency is within ``DESIGN_ETA_TOLERANCE`` of the peak, take the most
    choke-side one.  It keeps near-peak efficiency while maximising the distance
    to the surge end (beta = 1).
    """
    j_peak = int(np.argmax(eta_line))
    ok = eta_line[: j_peak + 1] >= (1.0 - DESIGN_ETA_TOLERANCE) * eta_line[j_peak]
    return int(np.flatnonzero(ok)[0])


def surge_margin(pr_d: float, flow_d: float) -> float:
    """Surge margin SM = (PR_s/PR_d) * (W_d/W_s) - 1 at the design speed.

    Uses the published IPC01 surge point of the 1.0 line (same source scaling).
    """
    pr_s = (IPC01_SURGE_PR_AT_DESIGN_SPEED - 1.0) / IPC01_PR_MINUS_ONE_DIVISOR + 1.0
    w_s = IPC01_SURGE_FLOW_AT_DESIGN_SPEED / IPC01_FLOW_DIVISOR
    return (pr_s / pr_d) * (flow_d / w_s) - 1.0


LOW_SPEED_EXTENSION = 0.25   # normalised speed of the similarity-extrapolated line (hot start at 30 %)
AIR_GAMMA = 1.4              # ratio of specific heats of the similarity scaling (cold air)


def _along_line(u: np.ndarray, y: np.ndarray, u_new: np.ndarray) -> np.ndarray:
    """Evaluate a beta line y(u) at u_new: PCHIP on [0, 1], tangent continuation for u < 0.

    The continuation uses the PCHIP end derivative at u = 0, so the line stays C1 where
    it leaves the source data.
    """
    interp = PchipInterpolator(u, y)
    slope0 = float(interp.derivative()(0.0))
    return np.where(u_new < 0.0, y[0] + slope0 * u_new, interp(np.clip(u_new, 0.0, 1.0)))


def extend_low_speed(speed: np.ndarray, beta: np.ndarray, flow: np.ndarray, pr: np.ndarray,
                     eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                               dict[str, float]]:
    """Add a speed line at ``LOW_SPEED_EXTENSION`` by similarity from the lowest IPC01 line.

    Why: IPC01's lowest line is 0.359, the MICRO-10 hot start begins at 30 % speed.

    Physics (fan laws, point by point along the characteristic): at equal flow coefficient
    phi = W/N the velocity triangles are similar, so the isentropic head coefficient
    psi = (PR^((g-1)/g) - 1)/N^2 and the efficiency are the same.  The 0.25 characteristic
    is therefore the 0.359 one mapped by W -> k W, head -> k^2 head (k = 0.25/0.359); this
    includes the throttling part (PR < 1), whose loss also scales with the dynamic head.

    Beta: beta is only an auxiliary coordinate along a line.  Keeping beta fixed under the
    mapping would put the 0.25 choke end *above* the 0.359 one (head k^2 h > h for h < 0),
    i.e. pressure ratio would fall with speed at fixed beta, which the map format forbids.
    IPC01 itself resolves this by extending its low-speed lines further into throttling:
    the choke-end flow coefficient rises as speed falls (W/N at beta 0: 303 at 0.528, 347 at
    0.359, published units).  The 0.25 choke end is placed on that trend (linear in N,
    ~376), reached by continuing the 0.359 characteristic along its choke-end tangent in
    (phi, psi); the line from there to the mapped surge end is re-parametrised uniformly,
    beta_0.25 = (u - u0)/(1 - u0), u = beta on the 0.359 line, u0 < 0 the continuation.
    Efficiency of the continuation = the 0.359 choke-end value (far below the floor anyway).

    Returns (speed, flow, pr, eta) with the new line prepended, plus a summary dict for
    the provenance block.  Raises ValueError if the result would not be ordered in speed.
    """
    n0, n_low = float(speed[0]), LOW_SPEED_EXTENSION
    g = (AIR_GAMMA - 1.0) / AIR_GAMMA
    phi = flow[0] / n0
    psi = (pr[0] ** g - 1.0) / n0 ** 2
    # Choke-end flow coefficient of the two lowest source lines, extrapolated linearly in N.
    phi_c = flow[:2, 0] / speed[:2]
    phi_c_low = phi_c[0] + (phi_c[1] - phi_c[0]) / (speed[1] - speed[0]) * (n_low - n0)
    dphi0 = float(PchipInterpolator(beta, phi).derivative()(0.0))
    u0 = min((phi_c_low - phi[0]) / dphi0, 0.0)
    u_new = u0 + (1.0 - u0) * beta
    flow_low = n_low * _along_line(beta, phi, u_new)
    head_low = n_low ** 2 * _along_line(beta, psi, u_new)
    pr_low = (1.0 + head_low) ** (1.0 / g)
    eta_low = np.where(u_new < 0.0, eta[0, 0], PchipInterpolator(beta, eta[0])(np.clip(u_new, 0, 1)))
    if np.any(pr_low >= pr[0]) or np.any(np.diff(pr_low) <= 0.0) or np.any(np.diff(flow_low) > 0.0):
        raise ValueError("low-speed extension is not ordered below the lowest source line")
    info = {"phi_choke_low": float(phi_c_low * IPC01_FLOW_DIVISOR), "u0": float(u0),
            "pr_margin_choke": float((pr[0, 0] - pr_low[0]) * IPC01_PR_MINUS_ONE_DIVISOR)}
    return (np.concatenate([[n_low], speed]), np.vstack([flow_low, flow]),
            np.vstack([pr_low, pr]), np.vstack([eta_low, eta]), info)


def compressor_document(date: str) -> dict[str, Any]:
    """Build the compressor YAML document (normalised IPC01 map)."""
    speed, beta, flow, pr, eta = ipc01_arrays()
    flow, pr, repairs = repair_monotonic(flow, pr)
    speed, flow, pr, eta, ext = extend_low_speed(speed, beta, flow, pr, eta)
    i_d = int(np.flatnonzero(np.isclose(speed, DESIGN_SPEED))[0])
    j_d = choose_design_beta_index(eta[i_d])
    pr_d, flow_d, eta_d = pr[i_d, j_d], flow[i_d, j_d], eta[i_d, j_d]
    eta_norm_raw = eta / eta_d
    n_clipped = int(np.count_nonzero(eta_norm_raw < ETA_FLOOR_NORM))
    eta_norm = np.maximum(eta_norm_raw, ETA_FLOOR_NORM)
    sm = surge_margin(pr_d, flow_d)
    provenance = {
        "source": f"github.com/{IPC01_REPO} (commit {IPC01_COMMIT}), file {IPC01_FILE}, "
                  "generic radial compressor map 'IPC01' (9 speed lines x 20 beta points); "
                  "public data transcribed, no code reused",
        "generated_by": "tools/make_maps.py (do not edit by hand)",
        "date": date,
        "beta_convention": "beta = linspace(0, 1, 20) as in the source; beta = 0 choke end "
                           "(high flow, low PR), beta = 1 surge end",
        "normalisation": "step 1, source scaling: flow/274, PR -> (PR-1)/1.24+1, eta/0.80; "
                         "step 2, design-point scaling: pr_minus_one_norm = (PR-1)/(PR_d-1), "
                         "flow_norm = W/W_d, eta_norm = eta/eta_d (the 1.24, 274 and 0.80 "
                         "factors cancel)",
        "design_point_rule": f"speed line {DESIGN_SPEED}: efficiency peak at beta node "
                             f"{int(np.argmax(eta[i_d]))} (eta/eta_d = "
                             f"{float(eta_norm[i_d].max()):.4f}); candidates = nodes on the "
                             f"choke side of the peak with eta >= {1 - DESIGN_ETA_TOLERANCE:.2f}"
                             " * max; the most choke-side candidate is taken (node "
                             f"{j_d}, beta = {beta[j_d]:.6f}), surge margin to the published "
                             f"IPC01 surge line (PR_s/PR_d)*(W_d/W_s)-1 = {sm:.3f}",
        "design_values_in_source_scaling": f"PR_d = {pr_d:.6f}, W_d = {flow_d:.6f}, "
                                           f"eta_d = {eta_d:.6f}",
        "efficiency_floor": f"eta_norm clipped to >= {ETA_FLOOR_NORM} (IPC01 efficiency goes "
                            f"negative, down to -2.2, at the low-speed choke end; a negative "
                            f"isentropic efficiency is not a valid map value); "
                            f"{n_clipped} of {eta.size} points clipped",
        "monotonic_repairs": repairs or ["none"],
        "low_speed_extension": f"speed line {LOW_SPEED_EXTENSION} added by similarity (fan laws) "
                               f"from the {IPC01_SPEED[0]} line, not in the source: at equal flow "
                               "coefficient W/N, head coefficient (PR^((g-1)/g) - 1)/N^2 (g = "
                               f"{AIR_GAMMA}, source PR scaling) and efficiency are kept, i.e. "
                               "W ~ N, head ~ N^2, also in the throttling part (PR < 1). The choke "
                               "end follows IPC01's own trend of choke-end W/N with speed (linear "
                               f"in N: {ext['phi_choke_low']:.1f}, published flow units), reached by "
                               f"continuing the {IPC01_SPEED[0]} characteristic along its choke-end "
                               "tangent; beta is re-parametrised uniformly along the line "
                               f"(source beta u = {ext['u0']:.4f} + {1 - ext['u0']:.4f} beta), so "
                               "PR rises with speed at every beta (choke-end PR margin "
                               f"{ext['pr_margin_choke']:.5f}, published units); efficiency of the "
                               "continuation = the source choke-end value (floored) "
                               "(tools/make_maps.py extend_low_speed)",
        "repair_rule": "flow: running minimum along beta; PR: at least previous + "
                       f"{IPC01_MIN_PR_STEP:g} (published units)",
    }
    return {
        "provenance": provenance,
        "kind": "compressor",
        "design_point": {"speed": float(speed[i_d]), "beta": float(beta[j_d])},
        "speed": speed,
        "beta": beta,
        "pr_minus_one_norm": (pr - 1.0) / (pr_d - 1.0),
        "flow_norm": flow / flow_d,
        "eta_norm": eta_norm,
    }


# ---------------------------------------------------------------------------
# The bench engine's compressor: IPC01 with distorted speed lines.
# ---------------------------------------------------------------------------
# A second, differently shaped compressor for the "bench engine" (config/bench_engine.yaml),
# the engine mgt-twin calibrate is tested against.  The distortion is chosen so that the
# calibration set (constant flow/PR/efficiency scalers plus a quadratic in speed) can absorb
# it only approximately: a cubic speed term on flow, a tilt of PR-1 along each beta line
# (steeper lines, as a backswept impeller with a vaned diffuser), and an efficiency island
# that falls off faster away from design speed and tilts towards surge.  Every factor is 1
# at the design point, so the file stays normalised there.
BENCH_FLOW_CUBIC = 0.35        # flow_norm x (1 + 0.35 (n-1)^3 - 0.10 (n-1)): lines bunch at low speed
BENCH_FLOW_LINEAR = -0.10
BENCH_PR_SPEED = 0.12          # (PR-1) x (1 + 0.12 (n-1)) x (1 + 0.08 (beta - beta_d))
BENCH_PR_TILT = 0.08
BENCH_ETA_SPEED2 = 0.30        # eta_norm x (1 - 0.30 (n-1)^2) x (1 + 0.02 (beta - beta_d))
BENCH_ETA_TILT = 0.02


def bench_compressor_document(date: str) -> dict[str, Any]:
    """The bench engine's compressor map: the IPC01 document with distorted speed lines."""
    doc = compressor_document(date)
    speed = np.asarray(doc["speed"], float)[:, None]
    beta = np.asarray(doc["beta"], float)[None, :]
    b_d = doc["design_point"]["beta"]
    d = speed - 1.0
    flow = np.asarray(doc["flow_norm"]) * (1.0 + BENCH_FLOW_CUBIC * d ** 3 + BENCH_FLOW_LINEAR * d)
    pm1 = np.asarray(doc["pr_minus_one_norm"]) * (1.0 + BENCH_PR_SPEED * d) * (1.0 + BENCH_PR_TILT * (beta - b_d))
    eta = np.asarray(doc["eta_norm"]) * (1.0 - BENCH_ETA_SPEED2 * d ** 2) * (1.0 + BENCH_ETA_TILT * (beta - b_d))
    doc["flow_norm"], doc["pr_minus_one_norm"] = flow, pm1
    doc["eta_norm"] = np.maximum(eta, ETA_FLOOR_NORM)
    prov = dict(doc["provenance"])
    prov["source"] = ("derived from the IPC01 map below (a second, differently shaped compressor for the "
                      "bench engine of config/bench_engine.yaml; not a published map): " + prov["source"])
    prov["distortion"] = (f"flow_norm x (1 + {BENCH_FLOW_CUBIC} (n-1)^3 + {BENCH_FLOW_LINEAR} (n-1)); "
                          f"pr_minus_one_norm x (1 + {BENCH_PR_SPEED} (n-1)) (1 + {BENCH_PR_TILT} (beta - beta_d)); "
                          f"eta_norm x (1 - {BENCH_ETA_SPEED2} (n-1)^2) (1 + {BENCH_ETA_TILT} (beta - beta_d)), "
                          f"floored at {ETA_FLOOR_NORM}; every factor is 1 at the design point "
                          "(tools/make_maps.py bench_compressor_document)")
    doc["provenance"] = prov
    return doc


# ---------------------------------------------------------------------------
# Turbine mean-line model.
# ---------------------------------------------------------------------------
def turbine_pr(beta: np.ndarray) -> np.ndarray:
    """Total-to-static pressure ratio of a beta line: linear in beta."""
    return TURBINE_PR_MIN + np.asarray(beta) * (TURBINE_PR_MAX - TURBINE_PR_MIN)


def isentropic_work_fraction(pr: np.ndarray, gamma: float = TURBINE_GAMMA) -> np.ndarray:
    """Return dh_is / (cp T_in) = 1 - PR^(-(gamma-1)/gamma) (ideal gas)."""
    return 1.0 - np.asarray(pr) ** (-(gamma - 1.0) / gamma)


def ellipse_law(pr: np.ndarray) -> np.ndarray:
    """Stodola ellipse law shape sqrt(1 - (1/PR)^2) of the swallowing capacity.

    Corrected flow rises steeply at low PR and saturates (approaching choke) at
    high PR; cf. Dixon & Hall, steam/gas turbine off-design (Stodola cone law).
    """
    pr = np.asarray(pr)
    return np.sqrt(1.0 - pr ** -2.0)


def swallowing_capacity(speed: np.ndarray) -> np.ndarray:
    """Speed factor phi(N) = 1 - K N^2 of the corrected flow, normalised phi(1) = 1.

    In a radial inflow rotor the centrifugal pressure rise (U1^2 - U2^2)/2 acts
    against the through-flow, so the swallowing capacity at a fixed pressure
    ratio drops mildly as corrected speed increases.
    """
    n = np.asarray(speed)
    return (1.0 - TURBINE_K_CENTRIFUGAL * n**2) / (1.0 - TURBINE_K_CENTRIFUGAL)


def turbine_flow_norm(speed: np.ndarray, pr: np.ndarray) -> np.ndarray:
    """Corrected flow / design corrected flow (paper Eq. 9 flow parameter).

    flow_norm = phi(N) * sqrt(1 - PR^-2) / sqrt(1 - PR_d^-2).
    """
    return swallowing_capacity(speed) * ellipse_law(pr) / ellipse_law(TURBINE_PR_DESIGN)


def blade_speed_ratio(speed: np.ndarray, pr: np.ndarray) -> np.ndarray:
    """Blade-speed ratio U/C0 with C0 = sqrt(2 dh_is), design at the optimum.

    With corrected speed N/sqrt(T_in/T_ref) proportional to U/sqrt(T_in) and
    C0 proportional to sqrt(T_in * (1 - PR^-(g-1)/g)):
    U/C0 = nu_opt * N_norm * sqrt(f(PR_d) / f(PR)).
    """
    f_d = isentropic_work_fraction(TURBINE_PR_DESIGN)
    return TURBINE_NU_OPT * np.asarray(speed) * np.sqrt(f_d / isentropic_work_fraction(pr))


def turbine_eta_norm(speed: np.ndarray, pr: np.ndarray) -> np.ndarray:
    """Isentropic efficiency / design efficiency from U/C0 (Dixon & Hall).

    eta/eta_peak = 1 - k ((U/C0 - nu_opt)/nu_opt)^2, clipped to ETA_FLOOR_NORM.
    The design point sits at nu_opt so eta_d = eta_peak and eta_norm <= 1.
    """
    x = (blade_speed_ratio(speed, pr) - TURBINE_NU_OPT) / TURBINE_NU_OPT
    return np.maximum(1.0 - TURBINE_ETA_CURVATURE * x**2, ETA_FLOOR_NORM)


def moose_cross_check() -> str:
    """Compare the ellipse-law flow shape with public MOOSE radial turbine curves.

    Shape only: each curve and the model are normalised at the curve's highest
    pressure ratio; nothing is fitted to these data.
    """
    lines = []
    for name, pr_ref, points in MOOSE_CHECK:
        ref = ellipse_law(pr_ref)
        parts = [f"PR {p}: MOOSE {w:.3f} vs model {float(ellipse_law(p) / ref):.3f}"
                 for p, w in points]
        lines.append(f"{name} (normalised at PR {pr_ref}): " + ", ".join(parts))
    return ("flow-shape cross-check against idaholab/moose modules/thermal_hydraulics/test/"
            "tests/problems/brayton_cycle/rp_turb_50k.csv ... rp_turb_90k.csv (mass_flow_rate "
            "vs pressure_ratio): " + "; ".join(lines) + ". The 90k line agrees within 4 % and "
            "both are nearly choked above PR ~3; the 50k line saturates earlier. The MOOSE "
            "curves are dimensional flows of another machine, so the model is not fitted to them")


def turbine_document(date: str) -> dict[str, Any]:
    """Build the turbine YAML document from the mean-line model."""
    speed = np.asarray(TURBINE_SPEED, dtype=np.float64)
    beta = np.linspace(0.0, 1.0, TURBINE_N_BETA)
    pr = turbine_pr(beta)
    j_d = int(np.argmin(np.abs(pr - TURBINE_PR_DESIGN)))
    n_grid, pr_grid = np.meshgrid(speed, pr, indexing="ij")
    eta_unclipped = 1.0 - TURBINE_ETA_CURVATURE * (
        (blade_speed_ratio(n_grid, pr_grid) - TURBINE_NU_OPT) / TURBINE_NU_OPT) ** 2
    provenance = {
        "source": "mean-line model of a radial inflow turbine, tools/make_maps.py "
                  "(turbine_flow_norm, turbine_eta_norm); no measured data",
        "generated_by": "tools/make_maps.py (do not edit by hand)",
        "date": date,
        "beta_convention": f"beta in [0, 1] maps linearly to total-to-static PR in "
                           f"[{TURBINE_PR_MIN}, {TURBINE_PR_MAX}] on every speed line "
                           f"({TURBINE_N_BETA} nodes); beta = 0 low PR, beta = 1 high PR",
        "design_point_rule": f"speed 1.0, PR_d = {TURBINE_PR_DESIGN} (assumed for curve shape; "
                        f"the engine rescales PR), beta node {j_d}",
        "normalisation": "pr_minus_one_norm = (PR-1)/(PR_d-1), flow_norm = W_c/W_c,d, "
                         "eta_norm = eta/eta_d",
        "flow_model": "Stodola ellipse law / swallowing capacity: flow_norm = phi(N) * "
                      "sqrt(1-PR^-2)/sqrt(1-PR_d^-2), phi(N) = (1-K N^2)/(1-K), K = "
                      f"{TURBINE_K_CENTRIFUGAL} (centrifugal pressure field of the rotor, "
                      f"{100 * float(1 - swallowing_capacity(1.1) / swallowing_capacity(0.3)):.1f}"
                      " % lower swallowing capacity at 110 % than at 30 % speed)",
        "efficiency_model": "blade-speed ratio U/C0, C0 = sqrt(2 dh_is), dh_is = cp T_in "
                            f"(1-PR^-(g-1)/g), g = {TURBINE_GAMMA}; U/C0 = nu_opt N "
                            "sqrt(f(PR_d)/f(PR)); eta/eta_peak = 1 - k ((U/C0-nu_opt)/nu_opt)^2"
                            f", nu_opt = {TURBINE_NU_OPT}, k = {TURBINE_ETA_CURVATURE} "
                            "(Dixon & Hall, Fluid Mechanics and Thermodynamics of "
                            "Turbomachinery, radial turbine chapter); design at nu_opt",
        "efficiency_floor": f"eta_norm clipped to >= {ETA_FLOOR_NORM}; "
                            f"{int(np.count_nonzero(eta_unclipped < ETA_FLOOR_NORM))} of "
                            f"{eta_unclipped.size} points clipped (high speed at very low PR, "
                            "very low speed at high PR)",
        "cross_check": moose_cross_check(),
    }
    return {
        "provenance": provenance,
        "kind": "turbine",
        "design_point": {"speed": DESIGN_SPEED, "beta": float(beta[j_d])},
        "speed": speed,
        "beta": beta,
        "pr_minus_one_norm": np.broadcast_to((pr - 1.0) / (pr[j_d] - 1.0), n_grid.shape),
        "flow_norm": turbine_flow_norm(n_grid, pr_grid) / turbine_flow_norm(1.0, pr[j_d]),
        "eta_norm": turbine_eta_norm(n_grid, pr_grid),
    }


# ---------------------------------------------------------------------------
# Output.
# ---------------------------------------------------------------------------
def _round(x: float) -> float:
    """Round to ``YAML_SIG_DIGITS`` significant digits (tidy, exact round trip)."""
    return float(f"{x:.{YAML_SIG_DIGITS}g}")


def _plain(value: Any) -> Any:
    """Convert numpy arrays/scalars to rounded plain Python lists/floats for YAML."""
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (float, np.floating)):
        return _round(float(value))
    return value


class _Dumper(yaml.SafeDumper):
    """SafeDumper that writes lists of numbers inline (one speed line per row)."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(isinstance(v, (int, float)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _represent_list)


def write_map(path: Path, doc: dict[str, Any]) -> None:
    """Write one map document with a 'generated' header."""
    header = ("# GENERATED by tools/make_maps.py -- do not edit by hand.\n"
              f"# {doc['kind']} map, normalised at the design point (see provenance).\n")
    body = yaml.dump(_plain(doc), Dumper=_Dumper, sort_keys=False, width=100)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + body, encoding="utf-8")


def generation_date() -> str:
    """ISO date for provenance; honours SOURCE_DATE_EPOCH for reproducible output."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch:
        return datetime.datetime.fromtimestamp(int(epoch), datetime.timezone.utc).date().isoformat()
    return datetime.date.today().isoformat()


def main(argv: list[str] | None = None) -> int:
    """Generate both maps and validate them with the package loader."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=DEFAULT_OUT_DIR)
    args = parser.parse_args(argv)
    sys.path.insert(0, str(REPO_ROOT))
    from mgt_twin.components.maps import build_table, load_map  # noqa: E402  (after path setup)

    date = generation_date()
    for name, doc in (("compressor.yaml", compressor_document(date)),
                      ("turbine.yaml", turbine_document(date)),
                      ("compressor_bench.yaml", bench_compressor_document(date))):
        path = args.out_dir / name
        write_map(path, doc)
        raw = load_map(path)  # raises MapError if the generated file is invalid
        # the default fine table must keep monotonicity (incl. PR rising with speed) too;
        # the checks do not depend on the engine's design values
        build_table(raw, 2.0, 1.0, 0.999 / float(raw.eta_norm.max()))
        print(f"wrote {path} ({raw.kind}: {raw.speed.size} speed lines x "
              f"{raw.beta.size} beta, design beta {raw.design_beta:.6f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
