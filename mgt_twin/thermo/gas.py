"""Working fluids of the cycle: ambient air, the paper's natural gas and its products.

Single-step complete combustion (paper Eq. 18): every hydrocarbon C_xH_y of the fuel is
burnt to x CO2 + y/2 H2O with O2 from the air; N2, Ar and the fuel's CO2 are inert.
Burning ``f`` kg of fuel per kg of air changes the species masses linearly in ``f``, so
the products are fully described by the fuel-air ratio ``far``::

    y_products = (y_air + far * nu) / (1 + far)

where ``nu`` (kg of species per kg of fuel, summing to 1) is fixed by the fuel.  Any
mass-specific property X of the products is then ``(X_air + far * X_nu) / (1 + far)``,
which the plant kernel evaluates with two coefficient arrays and no composition vector.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from . import nasa7

# Atoms (C, H, O) of the reacting species; everything else is treated as inert.
_ATOMS = {"CH4": (1, 4, 0), "C2H6": (2, 6, 0)}


def mole_to_mass(x: Mapping[str, float]) -> dict[str, float]:
    """Mass fractions from mole fractions (normalised)."""
    m = {n: xi * nasa7.species(n).molar_mass for n, xi in x.items()}
    tot = sum(m.values())
    return {n: v / tot for n, v in m.items()}


def mass_to_mole(y: Mapping[str, float]) -> dict[str, float]:
    """Mole fractions from mass fractions (normalised)."""
    n_ = {n: yi / nasa7.species(n).molar_mass for n, yi in y.items() if yi != 0.0}
    tot = sum(n_.values())
    return {n: v / tot for n, v in n_.items()}


@dataclass(frozen=True)
class Mixture:
    """A gas of fixed composition (mass fractions), with Eq. (1)-(3) properties."""

    y: Mapping[str, float]
    coeffs: np.ndarray = field(init=False, repr=False)      # absolute h (with formation)
    coeffs_s: np.ndarray = field(init=False, repr=False)    # sensible h, h(298.15 K) = 0
    r: float = field(init=False)                            # specific gas constant, J/kg/K

    def __post_init__(self) -> None:
        object.__setattr__(self, "coeffs", nasa7.mass_coeffs(self.y))
        object.__setattr__(self, "coeffs_s", nasa7.mass_coeffs(self.y, sensible=True))
        object.__setattr__(self, "r", nasa7.gas_constant() / nasa7.molar_mass(self.y))

    def cp(self, t):
        """c_p in J/kg/K (Eq. 2)."""
        return nasa7.cp(self.coeffs, t)

    def h(self, t):
        """Absolute specific enthalpy (formation included) in J/kg (Eq. 1)."""
        return nasa7.h(self.coeffs, t)

    def h_sensible(self, t):
        """Sensible specific enthalpy h(T) - h(298.15 K) in J/kg."""
        return nasa7.h(self.coeffs_s, t)

    def s(self, t, p=nasa7.P_STD):
        """Specific entropy of the ideal mixture in J/kg/K at (T, p).

        Eq. (3) gives the composition-weighted standard-state entropy; the ideal-mixing
        term -R sum x ln x and the pressure term -R ln(p/p°) are added here so the value
        is comparable with any thermo library.  Neither changes an isentropic outlet of a
        fixed composition.
        """
        x = mass_to_mole(self.y)
        mixing = -sum(xi * np.log(xi) for xi in x.values() if xi > 0.0)
        return nasa7.s0(self.coeffs, t) + self.r * (mixing - np.log(np.asarray(p) / nasa7.P_STD))


@dataclass(frozen=True)
class GasModel:
    """Air, fuel and combustion products of the MICRO-10 cycle (paper Eq. 18-19).

    ``air_x`` and ``fuel_x`` are mole fractions (from config/micro10.yaml).
    """

    air_x: Mapping[str, float]
    fuel_x: Mapping[str, float]

    def __post_init__(self) -> None:
        for name, x in (("air", self.air_x), ("fuel", self.fuel_x)):
            if abs(sum(x.values()) - 1.0) > 1e-6:
                raise ValueError(f"{name} mole fractions must sum to 1, got {sum(x.values())}")

    @property
    def air(self) -> Mixture:
        return Mixture(mole_to_mass(self.air_x))

    @property
    def fuel(self) -> Mixture:
        return Mixture(mole_to_mass(self.fuel_x))

    def reaction_mass_change(self) -> dict[str, float]:
        """Species mass change per kg of fuel burnt completely (negative = consumed)."""
        y_f = mole_to_mass(self.fuel_x)
        mol = {n: nasa7.species(n).molar_mass for n in ("O2", "CO2", "H2O")}
        out = {"O2": 0.0, "CO2": 0.0, "H2O": 0.0}
        for name, (c, hh, o) in _ATOMS.items():
            yi = y_f.get(name, 0.0)
            if yi == 0.0:
                continue
            n = yi / nasa7.species(name).molar_mass          # mol of fuel species per kg fuel
            out[name] = -yi
            out["O2"] -= n * (c + hh / 4.0 - o / 2.0) * mol["O2"]
            out["CO2"] += n * c * mol["CO2"]
            out["H2O"] += n * hh / 2.0 * mol["H2O"]
        return out

    def nu(self) -> dict[str, float]:
        """Product species added to 1 kg of air per kg of fuel (sums to 1)."""
        nu = dict(mole_to_mass(self.fuel_x))
        for n, d in self.reaction_mass_change().items():
            nu[n] = nu.get(n, 0.0) + d
        return {n: v for n, v in nu.items() if abs(v) > 0.0}

    def stoichiometric_far(self) -> float:
        """Fuel-air mass ratio that consumes all O2 of the air."""
        return -mole_to_mass(self.air_x)["O2"] / self.reaction_mass_change()["O2"]

    def products(self, far: float) -> Mixture:
        """Complete-combustion products of air at fuel-air ratio ``far`` (Eq. 18)."""
        if far < 0 or far > self.stoichiometric_far():
            raise ValueError(f"fuel-air ratio {far} outside [0, stoichiometric]")
        y_a = mole_to_mass(self.air_x)
        nu = self.nu()
        names = set(y_a) | set(nu)
        return Mixture({n: (y_a.get(n, 0.0) + far * nu.get(n, 0.0)) / (1.0 + far) for n in names})

    def lhv(self) -> float:
        """Lower heating value in J/kg of fuel at 298.15 K, water as vapour.

        Computed from the same NASA data: minus the enthalpy of reaction of complete
        combustion, so LHV and the cycle's enthalpies are mutually consistent.
        """
        dh = 0.0
        for n, d in self.reaction_mass_change().items():
            dh += d * float(nasa7.h(nasa7.mass_coeffs({n: 1.0}), nasa7.T_STD))
        return -dh

    def kernel_arrays(self) -> dict[str, np.ndarray | float]:
        """Coefficient arrays for the plant kernel (sensible enthalpies, Eq. 19 convention).

        ``c_air`` and ``c_nu`` are (2, 7); products at ``far`` are (c_air + far c_nu)/(1+far).
        ``r_air`` and ``r_nu`` follow the same rule for the specific gas constant.
        """
        nu = self.nu()
        c_nu = np.zeros((2, 7))
        r_nu = 0.0
        r_u = nasa7.gas_constant()
        for n, v in nu.items():
            c_nu += nasa7.mass_coeffs({n: v}, sensible=True)
            r_nu += v * r_u / nasa7.species(n).molar_mass
        return {
            "c_air": self.air.coeffs_s,
            "c_nu": c_nu,
            "c_fuel": self.fuel.coeffs_s,
            "r_air": self.air.r,
            "r_nu": r_nu,
            "lhv": self.lhv(),
        }
