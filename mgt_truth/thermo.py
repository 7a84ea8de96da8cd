"""Gas properties of the truth engine, tabulated from Cantera at construction.

Working fluids (ideal gases, species and data of GRI-Mech 3.0, ``gri30.yaml`` as shipped
with Cantera -- NASA-polynomial thermodynamics and mixture-averaged transport):

* dry air, mole fractions N2 0.7808, O2 0.2095, AR 0.0093, CO2 0.0004 (US Standard
  Atmosphere 1976 composition with today's ~400 ppm CO2);
* the bench's natural gas (paper, Combustion Chamber section): CH4 0.900, C2H6 0.093,
  CO2 0.007 (mole fractions);
* combustion products of complete, lean combustion of that gas in that air (every C to
  CO2, every H to H2O vapour, the O2 taken from the air; N2, AR and the CO2 of air and fuel
  inert), at fuel-air ratio ``f`` (kg fuel / kg air).

Tables (``GasTables``): on a uniform 1 K temperature grid 200-2400 K and on fuel-air
ratio nodes 0..``F_MAX``, from Cantera (``SolutionArray``, state set by ``TPY``):
``h`` = ``enthalpy_mass`` (J/kg, absolute: formation enthalpies included, so combustion
heat appears by itself in an enthalpy balance), ``cp`` = ``cp_mass`` (J/(kg K)), ``s0`` =
``entropy_mass`` at the standard pressure 101325 Pa (J/(kg K)), ``R`` = gas constant
(J/(kg K)); and, for air, viscosity (Pa s), thermal conductivity (W/(m K)) and the Prandtl
number, for the heat-transfer and pressure-loss correlations.

Interpolation: the composition coordinate is the burnt-fuel mass fraction z = f/(1+f).
Per kg of mixture the species mass fractions of complete-combustion products are linear
in z, so h, cp and R are *exactly* linear in z (an ideal-gas mixture property is the
mass-weighted sum of its species' properties); the tables confirm it (interior nodes on
the line through the end nodes to round-off, checked in ``test/truth``).  The entropy
``s0`` carries the ideal-mixing term -R sum(x ln x), which is not linear in z but does
not depend on T: it cancels in every isentropic calculation (same composition at both
ends), so linear interpolation in z is exact for entropy *differences* too.  The
right-hand side therefore reads the z = 0 and z = z_max columns only, with linear
interpolation in T on the 1 K grid (numpy indexing; error < 0.05 J/kg in h and < 1e-6 in cp, checked
against Cantera in the tests).

Inversions (T from h, T from s at a pressure ratio) are Newton iterations on the tables
(dh/dT = cp, ds/dT = cp/T), three steps from a guess within ~100 K, vectorised.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

MECHANISM = "gri30.yaml"
AIR_X = {"N2": 0.7808, "O2": 0.2095, "AR": 0.0093, "CO2": 0.0004}   # dry air, mole fractions
FUEL_X = {"CH4": 0.900, "C2H6": 0.093, "CO2": 0.007}                # bench natural gas (paper)
SPECIES = ("N2", "O2", "AR", "CO2", "H2O", "CH4", "C2H6")
P_STD_PA = 101325.0          # standard pressure of s0, Pa
T_MIN_K, T_MAX_K, DT_K = 200.0, 2400.0, 1.0
F_NODES = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)   # fuel-air ratio nodes, kg/kg (stoichiometric ~0.058)
F_MAX = F_NODES[-1]
T_REF_LHV_K = 298.15         # lower heating value reference temperature, K
NEWTON_STEPS = 3
H0, CP0, S0, MU, K, PR, FILM, HFUEL = 0, 2, 4, 6, 7, 8, 9, 10   # columns of the fast table


def z_from_f(f):
    """Burnt-fuel mass fraction z (kg fuel-derived / kg mixture) of fuel-air ratio f (kg/kg)."""
    return np.asarray(f, float) / (1.0 + np.asarray(f, float))


def f_from_z(z):
    """Fuel-air ratio f (kg/kg) of burnt-fuel mass fraction z."""
    return np.asarray(z, float) / (1.0 - np.asarray(z, float))


def _gas():
    import cantera as ct
    return ct.Solution(MECHANISM)


def _mass_fractions(gas, x: dict) -> np.ndarray:
    """Mass fractions (over the mechanism's species) of a mole-fraction dict."""
    gas.TPX = 300.0, P_STD_PA, x
    return gas.Y.copy()


def product_mass_fractions(gas, z: float) -> np.ndarray:
    """Mass fractions of 1 kg of (1 - z) kg air + z kg natural gas burnt completely (lean)."""
    w = gas.molecular_weights                     # kg/kmol
    y_air = _mass_fractions(gas, AIR_X)
    y_fuel = _mass_fractions(gas, FUEL_X)
    n = ((1.0 - z) * y_air + z * y_fuel) / w      # kmol of each species per kg of mixture
    i = {s: gas.species_index(s) for s in SPECIES}
    carbon = hydrogen = 0.0
    for s in ("CH4", "C2H6"):                     # the hydrocarbons burn; the fuel's CO2 is inert
        carbon += n[i[s]] * gas.n_atoms(s, "C")
        hydrogen += n[i[s]] * gas.n_atoms(s, "H")
        n[i[s]] = 0.0
    n[i["CO2"]] += carbon
    n[i["H2O"]] += hydrogen / 2.0
    n[i["O2"]] -= carbon + hydrogen / 4.0
    if n[i["O2"]] < 0.0:
        raise ValueError(f"z = {z}: richer than stoichiometric (complete lean combustion assumed)")
    y = n * w
    return y / y.sum()


@dataclass(frozen=True)
class GasTables:
    """Cantera tables of air / combustion products and their fast interpolation (SI units).

    Arrays: ``t_k`` (nT,) grid, K; ``f_nodes`` (nf,) fuel-air ratios, kg/kg; ``z_nodes``
    (nf,) burnt-fuel mass fractions; ``h`` / ``cp`` / ``s0`` (nT, nf) J/kg, J/(kg K),
    J/(kg K); ``r`` (nf,) J/(kg K); ``mu_air`` (nT,) Pa s; ``k_air`` (nT,) W/(m K);
    ``pr_air`` (nT,) -; ``h_fuel`` (nT,) J/kg absolute enthalpy of the natural gas;
    ``lhv_j_kg`` lower heating value of the fuel at 298.15 K, J/kg; ``r_fuel`` its gas constant, J/(kg K).
    """

    t_k: np.ndarray
    f_nodes: np.ndarray
    z_nodes: np.ndarray
    h: np.ndarray
    cp: np.ndarray
    s0: np.ndarray
    r: np.ndarray
    mu_air: np.ndarray
    k_air: np.ndarray
    pr_air: np.ndarray
    h_fuel: np.ndarray
    lhv_j_kg: float
    r_fuel: float = 0.0

    # ---- interpolation on the uniform T grid ------------------------------------------
    # One gather per call: the columns of ``_fast`` (see _COLS) are read at the two grid
    # points around each temperature, with their forward differences in ``_dfast``.
    def __post_init__(self):
        zmax = self.z_nodes[-1]
        f = np.column_stack([self.h[:, 0], (self.h[:, -1] - self.h[:, 0]) / zmax,
                             self.cp[:, 0], (self.cp[:, -1] - self.cp[:, 0]) / zmax,
                             self.s0[:, 0], (self.s0[:, -1] - self.s0[:, 0]) / zmax,
                             self.mu_air, self.k_air, self.pr_air,
                             self.mu_air ** 0.2 * self.cp[:, 0] * self.pr_air ** -0.6, self.h_fuel])
        d = np.vstack([np.diff(f, axis=0), np.zeros((1, f.shape[1]))])
        object.__setattr__(self, "_fast", f)
        object.__setattr__(self, "_dfast", d)
        object.__setattr__(self, "_rb", (self.r[-1] - self.r[0]) / zmax)

    def rows(self, t):
        """(values, differences, weight) of every tabulated column around temperatures t (K):
        column c at t is ``v[..., c] + w * d[..., c]`` (linear in T, clamped to the grid)."""
        u = (np.asarray(t, float) - T_MIN_K) * (1.0 / DT_K)
        u = np.fmin(np.fmax(u, 0.0), self._fast.shape[0] - 1.000001)   # fmin/fmax: NaN -> bound
        i = u.astype(np.intp)
        return self._fast[i], self._dfast[i], u - i

    @staticmethod
    def col(r, c):
        v, d, w = r
        return v[..., c] + w * d[..., c]

    def mix(self, r, c, z):
        """Column pair (c: z = 0 value, c + 1: slope in z) at composition z."""
        v, d, w = r
        return (v[..., c] + w * d[..., c]) + z * (v[..., c + 1] + w * d[..., c + 1])

    def h_of(self, t, z=0.0):
        """Absolute specific enthalpy, J/kg, at temperature t (K) and burnt-fuel fraction z."""
        return self.mix(self.rows(t), H0, z)

    def cp_of(self, t, z=0.0):
        """Specific heat at constant pressure, J/(kg K)."""
        return self.mix(self.rows(t), CP0, z)

    def s0_of(self, t, z=0.0):
        """Specific entropy at 101325 Pa, J/(kg K) (ideal mixing term included; cancels at fixed z)."""
        return self.mix(self.rows(t), S0, z)

    def hcp(self, t, z=0.0):
        """(h J/kg, cp J/(kg K)) at t (K), z, one gather."""
        r = self.rows(t)
        return self.mix(r, H0, z), self.mix(r, CP0, z)

    def r_of(self, z=0.0):
        """Specific gas constant, J/(kg K)."""
        return self.r[0] + self._rb * np.asarray(z)

    def air(self, t):
        """(h J/kg, cp J/(kg K)) of dry air at t (K)."""
        r = self.rows(t)
        return self.col(r, H0), self.col(r, CP0)

    def transport_air(self, t):
        """(viscosity Pa s, thermal conductivity W/(m K), Prandtl number) of air at t (K)."""
        r = self.rows(t)
        return self.col(r, MU), self.col(r, K), self.col(r, PR)

    def film_factor(self, t):
        """mu^0.2 cp Pr^-0.6 of air at t (K): the property group of a Dittus-Boelter film coefficient
        at a given mass flow (h = 0.023 (m D / (A mu))^0.8 Pr^0.4 k / D, k = mu cp / Pr)."""
        return self.col(self.rows(t), FILM)

    def h_fuel_of(self, t):
        """Absolute specific enthalpy of the natural gas, J/kg, at t (K)."""
        return self.col(self.rows(t), HFUEL)

    # ---- inversions ---------------------------------------------------------------------
    def t_from_h(self, h, z=0.0, t_guess=None, steps=NEWTON_STEPS):
        """Temperature (K) whose enthalpy is ``h`` (J/kg) at composition z; ``steps`` Newton steps
        on h(T) (quadratic: a guess within 20 K is within ~1e-3 K after one, 1e-9 K after two)."""
        h = np.asarray(h, float)
        t = np.full_like(h, 800.0) if t_guess is None else np.array(t_guess, float) + 0.0 * h
        for _ in range(steps):
            hh, cp = self.hcp(t, z)
            t = t - (hh - h) / cp
        return t

    def t_isentropic(self, t_in, pr, z=0.0, t_guess=None, steps=NEWTON_STEPS):
        """Outlet temperature (K) of an isentropic change from t_in (K) by pressure ratio
        ``pr`` = p_out/p_in at fixed composition: s0(T_out) = s0(T_in) + R ln(pr)
        (ideal gas; the mixing term of s0 cancels).  Newton on s0(T), ds0/dT = cp/T."""
        r_in = self.rows(t_in)
        rg = self.r_of(z)
        target = self.mix(r_in, S0, z) + rg * np.log(pr)
        if t_guess is None:      # constant-kappa estimate at the inlet: within ~20 K
            t_guess = t_in * np.power(pr, rg / self.mix(r_in, CP0, z))
        t = np.array(t_guess, float) + 0.0 * target
        for _ in range(steps):
            r = self.rows(t)
            t = t - (self.mix(r, S0, z) - target) * t / self.mix(r, CP0, z)
        return t

    def du_dz(self, t):
        """d(u)/dz at fixed T, J/kg: the change of internal energy with composition
        (u = h - R T, both linear in z)."""
        r = self.rows(t)
        return self.col(r, H0 + 1) - self._rb * t


@lru_cache(maxsize=1)
def gas_tables() -> GasTables:
    """The tables (built once per process from Cantera, ~0.5 s)."""
    import cantera as ct
    gas = _gas()
    t = np.arange(T_MIN_K, T_MAX_K + 0.5 * DT_K, DT_K)
    f_nodes = np.asarray(F_NODES, float)
    z_nodes = z_from_f(f_nodes)
    arr = ct.SolutionArray(gas, shape=t.shape)
    h = np.empty((t.size, f_nodes.size))
    cp = np.empty_like(h)
    s0 = np.empty_like(h)
    r = np.empty(f_nodes.size)
    for j, z in enumerate(z_nodes):
        y = product_mass_fractions(gas, float(z))
        arr.TPY = t, P_STD_PA, y
        h[:, j] = arr.enthalpy_mass
        cp[:, j] = arr.cp_mass
        s0[:, j] = arr.entropy_mass
        r[j] = ct.gas_constant / float(arr.mean_molecular_weight[0])
    arr.TPX = t, P_STD_PA, AIR_X
    mu = np.asarray(arr.viscosity, float)
    k = np.asarray(arr.thermal_conductivity, float)
    pr = mu * np.asarray(arr.cp_mass, float) / k
    arr.TPX = t, P_STD_PA, FUEL_X
    h_fuel = np.asarray(arr.enthalpy_mass, float)
    r_fuel = ct.gas_constant / float(arr.mean_molecular_weight[0])
    # LHV: 1 kg air + f kg fuel at 298.15 K -> (1 + f) kg products (H2O vapour) at 298.15 K
    i0 = int(round((T_REF_LHV_K - T_MIN_K) / DT_K))
    w0 = (T_REF_LHV_K - t[i0]) / DT_K
    def at_ref(col):
        return col[i0] + w0 * (col[i0 + 1] - col[i0])
    f = f_nodes[-1]
    lhv = (at_ref(h[:, 0]) + f * at_ref(h_fuel) - (1.0 + f) * at_ref(h[:, -1])) / f
    return GasTables(t, f_nodes, z_nodes, h, cp, s0, r, mu, k, pr, h_fuel, float(lhv), float(r_fuel))
