"""NASA Glenn 7-coefficient polynomials (McBride et al. 2002, paper ref. [40]).

The paper's Eqs. (1)-(3) build the mixture properties from species properties weighted by
mole fraction over molar weight.  On a mass basis that weighting is linear in the species
coefficients, so a mixture of fixed composition is itself a NASA-7 polynomial with
coefficients ``A = R_u * sum_i (y_i / M_i) a_i`` (all species here share T_mid = 1000 K).
This module therefore reduces every gas in the cycle to one coefficient array of shape
(2, 7) -- row 0 the low range (T < T_mid), row 1 the high range -- in J/kg/K units, and
evaluates c_p, h and s from it.

The same formula functions serve the numpy path (arrays, any shape) and the numba path
(scalars, compiled into the plant kernel), so there is one implementation of the physics.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Mapping

import numpy as np
import yaml

from .jit import core_jit

DATA_FILE = Path(__file__).with_name("data") / "nasa7.yaml"
T_MID = 1000.0          # K, common range boundary of every species used (checked at load)
T_STD = 298.15          # K, reference temperature of formation enthalpies and of the LHV
P_STD = 101325.0        # Pa, standard-state pressure of the NASA data (1 atm in Cantera's copy)
T_SOLVE_MIN = 150.0     # K, bracket of the T-from-h inversion (well outside the cycle)
T_SOLVE_MAX = 3500.0    # K, upper end of the data's validity
# h and s° integrate c_p term by term (a_k T^k / (k+1)); the 1/3 and 1/5 as multipliers, not
# divisions: a division sits on every serial chain of enthalpies in the kernel (~1 ulp apart)
_THIRD = 1.0 / 3.0
_FIFTH = 0.2


@dataclass(frozen=True)
class Species:
    """One species: molar mass and its two 7-coefficient ranges."""

    name: str
    molar_mass: float          # kg/mol
    coeffs: np.ndarray         # (2, 7): [low, high], dimensionless (per R_u)
    t_min: float
    t_max: float


@lru_cache(maxsize=None)
def _load(path: str) -> tuple[float, dict[str, Species]]:
    doc = yaml.safe_load(Path(path).read_text())
    r_u = float(doc["gas_constant_j_per_mol_k"])
    out: dict[str, Species] = {}
    for name, d in doc["species"].items():
        if float(d["t_mid_k"]) != T_MID:
            raise ValueError(f"{path}: species.{name}.t_mid_k: expected {T_MID}, got {d['t_mid_k']}")
        coeffs = np.array([d["low"], d["high"]], dtype=float)
        out[name] = Species(name, float(d["molar_mass_kg_per_mol"]), coeffs,
                            float(d["t_min_k"]), float(d["t_max_k"]))
    return r_u, out


def gas_constant() -> float:
    """Universal gas constant R_u in J/(mol K), from the data file."""
    return _load(str(DATA_FILE))[0]


def species(name: str) -> Species:
    """Look up one species of the shipped data file."""
    return _load(str(DATA_FILE))[1][name]


def molar_mass(mass_fractions: Mapping[str, float]) -> float:
    """Mixture molar mass (kg/mol) from mass fractions."""
    inv = sum(y / species(n).molar_mass for n, y in mass_fractions.items())
    return 1.0 / inv


def mass_coeffs(mass_fractions: Mapping[str, float], sensible: bool = False) -> np.ndarray:
    """Mass-basis mixture coefficients (2, 7) in J/kg/K, Eqs. (1)-(3) made linear.

    With ``sensible=True`` the enthalpy constant is shifted so that h(298.15 K) = 0 for
    every species, which is the convention Eq. (19) needs when it adds the LHV explicitly.
    """
    r_u = gas_constant()
    total = np.zeros((2, 7))
    for name, y in mass_fractions.items():
        sp = species(name)
        a = sp.coeffs.copy()
        if sensible:
            shift = _h_over_r(a[0], T_STD)     # formation enthalpy / R of the species
            a[:, 5] -= shift
        total += (y / sp.molar_mass) * a
    return r_u * total


# --- formula functions: one implementation for floats (numba) and arrays (numpy) ---------

def _h_over_r(a: np.ndarray, t: float) -> float:
    return t * (a[0] + t * (a[1] * 0.5 + t * (a[2] * _THIRD + t * (a[3] * 0.25 + t * (a[4] * _FIFTH))))) + a[5]


@core_jit(inline=True)
def cp_poly(t: float, a0: float, a1: float, a2: float, a3: float, a4: float) -> float:
    """c_p(T) of one range's coefficients (Eq. 2); :func:`cp_scalar` picks the range.  Also
    the form the recuperator's lanes evaluate with coefficients chosen per lane by a select."""
    return a0 + t * (a1 + t * (a2 + t * (a3 + t * a4)))


@core_jit(inline=True)
def h_poly(t: float, a0: float, a1: float, a2: float, a3: float, a4: float, a5: float) -> float:
    """h(T) of one range's coefficients (Eq. 1); :func:`h_scalar` picks the range."""
    return t * (a0 + t * (a1 * 0.5 + t * (a2 * _THIRD + t * (a3 * 0.25 + t * (a4 * _FIFTH))))) + a5


@core_jit(inline=True)
def cp_scalar(c: np.ndarray, t: float) -> float:
    """Specific heat c_p(T) in J/kg/K of a mass-basis coefficient set (Eq. 2)."""
    r = 0 if t < T_MID else 1
    return cp_poly(t, c[r, 0], c[r, 1], c[r, 2], c[r, 3], c[r, 4])


@core_jit(inline=True)
def h_scalar(c: np.ndarray, t: float) -> float:
    """Specific enthalpy h(T) in J/kg (Eq. 1)."""
    r = 0 if t < T_MID else 1
    return h_poly(t, c[r, 0], c[r, 1], c[r, 2], c[r, 3], c[r, 4], c[r, 5])


@core_jit(inline=True)
def s0_poly(t: float, log_t: float, a0: float, a1: float, a2: float, a3: float, a4: float, a6: float) -> float:
    """s°(T) of one range's coefficients (Eq. 3), with ln T given: :func:`s0_scalar` picks the
    range and takes the log; the isentropic lanes (``isentropic.entropy_lanes``) take the logs
    of all lanes in a loop of their own, so that the rest vectorises."""
    return a0 * log_t + t * (a1 + t * (a2 * 0.5 + t * (a3 * _THIRD + t * (a4 * 0.25)))) + a6


@core_jit(inline=True)
def s0_scalar(c: np.ndarray, t: float) -> float:
    """Standard-state specific entropy s°(T) in J/kg/K (Eq. 3, no mixing or pressure term)."""
    r = 0 if t < T_MID else 1
    return s0_poly(t, np.log(t), c[r, 0], c[r, 1], c[r, 2], c[r, 3], c[r, 4], c[r, 6])


# Newton's stop for the two scalar inversions below.  Newton converges quadratically:
# after a step dT the error left is about K dT^2, with K = |f''/2f'| = |c_p'|/(2 c_p) < 2e-4 /K
# for T(h) and |c_p'/c_p - 1/T|/2 < 1/T for T(s0).  Stopping after the first step with
# |dT| < 1e-6 T therefore leaves at most ~1e-12 T (relative 1e-12), and saves the one extra
# confirming step a 1e-9 T stop needed (the scalar kernels run four of these per plant step).
# At T_MID the two NASA ranges do not meet exactly (h jumps ~0.1 J/kg); there the root is
# ambiguous by jump / c_p ~ 1e-4 K whatever the stop.
NEWTON_STOP = 1e-6
NEWTON_MAX_STEPS = 30     # at most, for both inversions (they stop after 1-4 from the kernel's guesses)


@core_jit(inline=True)
def t_from_h_scalar(c: np.ndarray, h: float, t_guess: float) -> float:
    """Invert h(T) = h by Newton steps (dh/dT = c_p > 0, so it converges monotonically)."""
    t = min(max(t_guess, T_SOLVE_MIN), T_SOLVE_MAX)
    for _ in range(NEWTON_MAX_STEPS):
        dt = (h - h_scalar(c, t)) / cp_scalar(c, t)
        t = min(max(t + dt, T_SOLVE_MIN), T_SOLVE_MAX)
        if abs(dt) < NEWTON_STOP * t:
            break
    return t


@core_jit(inline=True)
def t_from_s0_scalar(c: np.ndarray, s0: float, t_guess: float) -> float:
    """Invert s°(T) = s0 by Newton steps (ds°/dT = c_p / T > 0)."""
    t = min(max(t_guess, T_SOLVE_MIN), T_SOLVE_MAX)
    for _ in range(NEWTON_MAX_STEPS):
        dt = (s0 - s0_scalar(c, t)) * t / cp_scalar(c, t)
        t = min(max(t + dt, T_SOLVE_MIN), T_SOLVE_MAX)
        if abs(dt) < NEWTON_STOP * t:
            break
    return t


# --- numpy (vectorised) front ends: same formulas, any array shape --------------------------

def _rows(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Coefficient array broadcast to T: shape (7, *T.shape)."""
    t = np.asarray(t, dtype=float)
    return np.where(t < T_MID, c[0].reshape((7,) + (1,) * t.ndim), c[1].reshape((7,) + (1,) * t.ndim))


def cp(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Vectorised c_p(T), J/kg/K."""
    t = np.asarray(t, dtype=float)
    a = _rows(c, t)
    return a[0] + t * (a[1] + t * (a[2] + t * (a[3] + t * a[4])))


def h(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Vectorised h(T), J/kg."""
    t = np.asarray(t, dtype=float)
    a = _rows(c, t)
    return t * (a[0] + t * (a[1] * 0.5 + t * (a[2] * _THIRD + t * (a[3] * 0.25 + t * (a[4] * _FIFTH))))) + a[5]


def s0(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Vectorised s°(T), J/kg/K."""
    t = np.asarray(t, dtype=float)
    a = _rows(c, t)
    return a[0] * np.log(t) + t * (a[1] + t * (a[2] * 0.5 + t * (a[3] * _THIRD + t * (a[4] * 0.25)))) + a[6]


def t_from_h(c: np.ndarray, hh: np.ndarray, t_guess: float | np.ndarray = 800.0) -> np.ndarray:
    """Vectorised inverse of h(T) (Newton on all elements at once)."""
    hh = np.asarray(hh, dtype=float)
    t = np.clip(np.broadcast_to(np.asarray(t_guess, dtype=float), hh.shape).copy(), T_SOLVE_MIN, T_SOLVE_MAX)
    for _ in range(NEWTON_MAX_STEPS):
        dt = (hh - h(c, t)) / cp(c, t)
        t = np.clip(t + dt, T_SOLVE_MIN, T_SOLVE_MAX)
        if np.all(np.abs(dt) < 1e-9 * t):
            break
    return t
