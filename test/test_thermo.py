"""Tests of the gas thermodynamics (paper Eqs. 1-3, 5-7, 10, 18-19) against Cantera.

Cantera (``gri30.yaml``, the source the data file was copied from) is the independent
oracle; it is a test-only dependency.  The model code never imports it.
"""
from __future__ import annotations

import itertools
import sys
from pathlib import Path

import cantera as ct
import numpy as np
import pytest
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # allow plain `pytest` from any directory
    sys.path.insert(0, str(REPO_ROOT))

from mgt_twin.thermo import isentropic, nasa7  # noqa: E402
from mgt_twin.thermo.gas import GasModel, Mixture, mole_to_mass  # noqa: E402

# Dry air and the bench's natural gas as in config/micro10.yaml (mole fractions).
AIR_X = {"N2": 0.78084, "O2": 0.20946, "AR": 0.00934, "CO2": 0.00036}
FUEL_X = {"CH4": 0.900, "C2H6": 0.093, "CO2": 0.007}
SPECIES = ("N2", "O2", "AR", "CO2", "H2O", "CH4", "C2H6")
FARS = (0.005, 0.012, 0.025)
ELEMENTS = ("C", "H", "O", "N", "Ar")

REL_TOL = 5e-4                       # 0.05 %
# ~40 temperatures over 250-2000 K, plus points just either side of T_mid = 1000 K.
T_GRID = np.unique(np.concatenate([np.linspace(250.0, 2000.0, 38), [999.0, 1001.0]]))
PRESSURES = (101325.0, 4.0e5)


@pytest.fixture(scope="module")
def model() -> GasModel:
    return GasModel(AIR_X, FUEL_X)


@pytest.fixture(scope="module")
def ct_gas() -> ct.Solution:
    return ct.Solution("gri30.yaml")


def _mixtures(model: GasModel) -> dict[str, Mixture]:
    out = {"air": model.air}
    out.update({f"products far={f}": model.products(f) for f in FARS})
    return out


MIXTURE_IDS = ["air"] + [f"products far={f}" for f in FARS]


# --- 1. data file -------------------------------------------------------------------------

def test_data_file_regenerates_from_cantera(ct_gas: ct.Solution) -> None:
    """nasa7.yaml holds exactly Cantera's gri30 NASA-7 data for every species, with provenance."""
    doc = yaml.safe_load(nasa7.DATA_FILE.read_text())
    prov = doc.get("provenance")
    assert isinstance(prov, str) and prov.strip()
    for word in ("Cantera", "gri30", "gen_nasa7", "McBride"):
        assert word in prov, f"provenance lacks {word!r}: {prov!r}"
    assert doc["gas_constant_j_per_mol_k"] == pytest.approx(ct.gas_constant / 1000.0, rel=1e-14)
    assert nasa7.gas_constant() == pytest.approx(ct.gas_constant / 1000.0, rel=1e-14)
    assert set(doc["species"]) == set(SPECIES)
    for name in SPECIES:
        d = doc["species"][name]
        th = ct_gas.species(name).thermo
        coeffs = np.asarray(th.coeffs)
        assert th.n_coeffs == 15 and isinstance(th, ct.NasaPoly2), name
        assert d["t_mid_k"] == coeffs[0] == nasa7.T_MID, name
        np.testing.assert_allclose(d["high"], coeffs[1:8], rtol=1e-14, atol=0, err_msg=name)
        np.testing.assert_allclose(d["low"], coeffs[8:15], rtol=1e-14, atol=0, err_msg=name)
        assert d["t_min_k"] == th.min_temp and d["t_max_k"] == th.max_temp, name
        mw = ct_gas.molecular_weights[ct_gas.species_index(name)] / 1000.0
        assert d["molar_mass_kg_per_mol"] == pytest.approx(mw, rel=1e-14), name
        sp = nasa7.species(name)
        np.testing.assert_array_equal(sp.coeffs, np.array([d["low"], d["high"]]), err_msg=name)
        assert sp.molar_mass == d["molar_mass_kg_per_mol"]


# --- 2. cp, h, s against Cantera --------------------------------------------------------------

@pytest.mark.parametrize("which", MIXTURE_IDS)
def test_properties_match_cantera(model: GasModel, ct_gas: ct.Solution, which: str) -> None:
    """c_p, absolute h and s(T, p) of air and products agree with Cantera within 0.05 %.

    40 temperatures over 250-2000 K (both sides of T_mid = 1000 K), 2 pressures.  c_p and s
    are compared relative to Cantera's value.  h (absolute, formation included) crosses zero
    for air near 298 K, so its error is taken relative to max(|h_ct|, c_p,ct * T):
    |h_ours - h_ct| <= 5e-4 * max(|h_ct|, c_p,ct T).  s includes the ideal-mixing term and
    the pressure term -R ln(p/p0) (p0 = 1 atm, Cantera's reference pressure for gri30).
    """
    mix = _mixtures(model)[which]
    cp_ours = mix.cp(T_GRID)
    h_ours = mix.h(T_GRID)
    assert cp_ours.shape == h_ours.shape == T_GRID.shape
    for p in PRESSURES:
        s_ours = mix.s(T_GRID, p)
        for i, t in enumerate(T_GRID):
            ct_gas.TPY = t, p, dict(mix.y)
            cp_ct, h_ct, s_ct = ct_gas.cp_mass, ct_gas.enthalpy_mass, ct_gas.entropy_mass
            assert abs(cp_ours[i] - cp_ct) <= REL_TOL * cp_ct, (which, t, p, cp_ours[i], cp_ct)
            assert abs(h_ours[i] - h_ct) <= REL_TOL * max(abs(h_ct), cp_ct * t), (which, t, h_ours[i], h_ct)
            assert abs(s_ours[i] - s_ct) <= REL_TOL * abs(s_ct), (which, t, p, s_ours[i], s_ct)
            # scalar calls give the same numbers
            assert float(mix.s(float(t), p)) == pytest.approx(s_ours[i], rel=1e-13)
    # specific gas constant
    ct_gas.TPY = 300.0, 101325.0, dict(mix.y)
    assert mix.r == pytest.approx(ct.gas_constant / ct_gas.mean_molecular_weight, rel=1e-12)


# --- 3. sensible enthalpy ---------------------------------------------------------------------

@pytest.mark.parametrize("which", MIXTURE_IDS)
def test_sensible_enthalpy(model: GasModel, ct_gas: ct.Solution, which: str) -> None:
    """h_sensible(298.15 K) = 0 and h_sensible(T) = h_ct(T) - h_ct(298.15 K) within 0.05 %.

    The error is taken relative to max(|dh_ct|, c_p,ct * 1 K) so that the comparison stays
    meaningful next to 298.15 K, where dh -> 0.
    """
    mix = _mixtures(model)[which]
    assert abs(float(mix.h_sensible(nasa7.T_STD))) < 1e-6
    ct_gas.TPY = nasa7.T_STD, 101325.0, dict(mix.y)
    h_ref = ct_gas.enthalpy_mass
    grid = np.concatenate([T_GRID, [290.0, 298.15, 300.0]])
    hs = mix.h_sensible(grid)
    for t, h_s in zip(grid, hs):
        ct_gas.TPY = t, 101325.0, dict(mix.y)
        dh = ct_gas.enthalpy_mass - h_ref
        assert abs(h_s - dh) <= REL_TOL * max(abs(dh), ct_gas.cp_mass * 1.0), (which, t, h_s, dh)
    # the sensible and absolute sets differ by a constant only (same c_p, same s)
    np.testing.assert_allclose(nasa7.cp(mix.coeffs_s, grid), mix.cp(grid), rtol=1e-14)
    np.testing.assert_allclose(nasa7.s0(mix.coeffs_s, grid), nasa7.s0(mix.coeffs, grid), rtol=1e-14)


# --- 4. products composition ------------------------------------------------------------------

def _element_moles(ct_gas: ct.Solution, y: dict[str, float], mass: float) -> np.ndarray:
    """mol of each element in `mass` kg of a mixture with mass fractions `y` (our molar masses)."""
    out = np.zeros(len(ELEMENTS))
    for name, yi in y.items():
        n = mass * yi / nasa7.species(name).molar_mass
        out += n * np.array([ct_gas.n_atoms(name, el) for el in ELEMENTS])
    return out


@pytest.mark.parametrize("far", FARS + (0.0,))
def test_products_element_balance(model: GasModel, ct_gas: ct.Solution, far: float) -> None:
    """C, H, O, N and Ar atoms of 1 kg air + far kg fuel = those of (1 + far) kg products."""
    y_air = mole_to_mass(AIR_X)
    y_fuel = mole_to_mass(FUEL_X)
    prod = model.products(far)
    assert sum(prod.y.values()) == pytest.approx(1.0, abs=1e-14)
    assert all(v >= -1e-15 for v in prod.y.values())
    before = _element_moles(ct_gas, y_air, 1.0) + _element_moles(ct_gas, y_fuel, far)
    after = _element_moles(ct_gas, dict(prod.y), 1.0 + far)
    np.testing.assert_allclose(after, before, rtol=1e-12, atol=1e-15)
    if far > 0:
        # complete combustion: no hydrocarbon left
        assert prod.y.get("CH4", 0.0) == pytest.approx(0.0, abs=1e-15)
        assert prod.y.get("C2H6", 0.0) == pytest.approx(0.0, abs=1e-15)


def test_stoichiometric_and_nu(model: GasModel, ct_gas: ct.Solution) -> None:
    """O2 is fully consumed at the stoichiometric FAR (= Cantera's); nu sums to 1."""
    far_st = model.stoichiometric_far()
    assert 0.05 < far_st < 0.07
    prod = model.products(far_st)
    assert abs(prod.y.get("O2", 0.0)) < 1e-12
    afr = ct_gas.stoich_air_fuel_ratio(FUEL_X, AIR_X, basis="mole")
    assert far_st == pytest.approx(1.0 / afr, rel=1e-10)
    with pytest.raises(ValueError):
        model.products(far_st * 1.001)
    with pytest.raises(ValueError):
        model.products(-1e-3)
    nu = model.nu()
    assert sum(nu.values()) == pytest.approx(1.0, abs=1e-14)
    assert nu["O2"] < 0 and nu["CO2"] > 0 and nu["H2O"] > 0
    assert set(nu) <= set(SPECIES)
    # the kernel's linear products rule equals the explicit products mixture
    k = model.kernel_arrays()
    for far in FARS:
        p = model.products(far)
        np.testing.assert_allclose((k["c_air"] + far * k["c_nu"]) / (1 + far), p.coeffs_s,
                                   rtol=1e-12, atol=1e-9)
        assert (k["r_air"] + far * k["r_nu"]) / (1 + far) == pytest.approx(p.r, rel=1e-12)


# --- 5. heating value -------------------------------------------------------------------------

def _cantera_lhv(ct_gas: ct.Solution, fuel_x: dict[str, float]) -> float:
    """LHV in J/kg fuel: enthalpy of complete combustion at 298.15 K, water as vapour."""
    ct_gas.TP = nasa7.T_STD, ct.one_atm
    h_mol = ct_gas.standard_enthalpies_RT * ct.gas_constant * nasa7.T_STD   # J/kmol
    hk = {n: h_mol[ct_gas.species_index(n)] for n in SPECIES}
    mw = {n: ct_gas.molecular_weights[ct_gas.species_index(n)] for n in SPECIES}
    h_react = h_prod = mass = 0.0
    for name, x in fuel_x.items():
        c, h, o = (ct_gas.n_atoms(name, el) for el in ("C", "H", "O"))
        mass += x * mw[name]
        if name == "CO2":            # inert diluent: enters and leaves unchanged
            continue
        h_react += x * (hk[name] + (c + h / 4 - o / 2) * hk["O2"])
        h_prod += x * (c * hk["CO2"] + h / 2 * hk["H2O"])
    return (h_react - h_prod) / mass


def test_lhv(model: GasModel, ct_gas: ct.Solution) -> None:
    """LHV of methane ~ 50.0 MJ/kg (0.5 %), of the bench gas = Cantera's (0.1 %)."""
    lhv_ch4 = GasModel(AIR_X, {"CH4": 1.0}).lhv()
    assert lhv_ch4 == pytest.approx(50.0e6, rel=5e-3)
    assert lhv_ch4 == pytest.approx(_cantera_lhv(ct_gas, {"CH4": 1.0}), rel=1e-3)
    lhv = model.lhv()
    assert lhv == pytest.approx(_cantera_lhv(ct_gas, FUEL_X), rel=1e-3)
    # Eq. (19) consistency: absolute enthalpy balance of the burner at 298.15 K
    for far in FARS:
        lhs = model.air.h(nasa7.T_STD) + far * model.fuel.h(nasa7.T_STD)
        rhs = (1 + far) * model.products(far).h(nasa7.T_STD)
        assert (lhs - rhs) / far == pytest.approx(lhv, rel=1e-9)


# --- 6. T from h ------------------------------------------------------------------------------

@pytest.mark.parametrize("which", MIXTURE_IDS)
def test_t_from_h_round_trip(model: GasModel, which: str) -> None:
    """t_from_h and t_from_h_scalar invert h(T) to 1e-6 K over 250-2000 K.

    The NASA data's two ranges do not meet exactly at T_mid: h_low(1000 K) exceeds
    h_high(1000 K) by ~0.14 J/kg for these mixtures, so within ~1.2e-4 K of 1000 K an h value
    belongs to both ranges and the inverse is not unique.  The 1e-6 K check therefore skips
    |T - 1000| < 1e-3 K; there the error is asserted to stay below jump / c_p.
    """
    mix = _mixtures(model)[which]
    for c in (mix.coeffs, mix.coeffs_s):
        t = np.linspace(250.0, 2000.0, 701)
        t = t[np.abs(t - nasa7.T_MID) >= 1e-3]
        hh = nasa7.h(c, t)
        for guess in (800.0, 300.0, 1900.0):
            assert np.max(np.abs(nasa7.t_from_h(c, hh, guess) - t)) < 1e-6
        assert np.max(np.abs(nasa7.t_from_h(c, hh, t + 50.0) - t)) < 1e-6
        for ti, hi in zip(t[::7], hh[::7]):
            for guess in (ti, 300.0, 1500.0):
                assert abs(nasa7.t_from_h_scalar(c, hi, guess) - ti) < 1e-6
        # at the range boundary: bounded by the data's own discontinuity
        jump = abs(float(nasa7.h(c, np.nextafter(nasa7.T_MID, 0.0))) - float(nasa7.h(c, nasa7.T_MID)))
        assert jump < 1.0  # J/kg
        bound = jump / float(mix.cp(nasa7.T_MID)) * 1.01 + 1e-9
        tb = nasa7.T_MID + np.array([-1e-3, -1e-4, -1e-6, 0.0, 1e-6, 1e-4, 1e-3])
        assert np.max(np.abs(nasa7.t_from_h(c, nasa7.h(c, tb)) - tb)) <= bound
        for ti in tb:
            assert abs(nasa7.t_from_h_scalar(c, float(nasa7.h(c, ti)), 800.0) - ti) <= bound


# --- 7. isentropic end states -----------------------------------------------------------------

COMP_GRID = list(itertools.product(np.linspace(250.0, 320.0, 4), np.linspace(1.5, 4.0, 6),
                                   np.linspace(0.70, 0.85, 4)))
TURB_GRID = list(itertools.product(np.linspace(800.0, 1200.0, 5), np.linspace(1.5, 3.5, 5),
                                   np.linspace(0.75, 0.88, 4)))
P_AMB = 101325.0


def _check_entropy_method(ct_gas, mix, t_in, pr, eta, expand):
    c, r = mix.coeffs, mix.r
    fn = isentropic.expansion if expand else isentropic.compression
    p_in, p_out = (pr * P_AMB, P_AMB) if expand else (P_AMB, pr * P_AMB)
    t_ss, h_ss, h_is = fn(c, r, t_in, pr, eta, isentropic.ENTROPY)
    t_is = nasa7.t_from_h_scalar(c, h_is, t_in)
    t_is1 = fn(c, r, t_in, pr, 1.0, isentropic.ENTROPY)[0]        # eta = 1: T_ss = T_is
    assert abs(t_is1 - t_is) < 1e-6
    # Cantera: s(T_is, p_out) == s(T_in, p_in)
    ct_gas.TPY = t_in, p_in, dict(mix.y)
    s_in, h_in = ct_gas.entropy_mass, ct_gas.enthalpy_mass
    ct_gas.TPY = t_is, p_out, dict(mix.y)
    assert abs(ct_gas.entropy_mass - s_in) < 1e-3, (t_in, pr, ct_gas.entropy_mass - s_in)
    ct_gas.SP = s_in, p_out
    assert abs(ct_gas.T - t_is) < 0.01, (t_in, pr, ct_gas.T, t_is)
    # efficiency definition (Eq. 7 / Eq. 10) and the actual outlet state
    ratio = (h_is - h_in) / (h_ss - h_in) if not expand else (h_in - h_ss) / (h_in - h_is)
    assert ratio == pytest.approx(eta, rel=1e-6)
    assert abs(nasa7.h_scalar(c, t_ss) - h_ss) < 1e-6 * abs(h_ss) + 1e-3
    return t_ss


def _check_paper_fixed_point(mix, t_in, pr, eta, expand):
    """The PAPER result satisfies Eq. (5)-(6) with kappa from the mean c_p over [T_in, T_ss]."""
    c, r = mix.coeffs, mix.r
    fn = isentropic.expansion if expand else isentropic.compression
    t_ss, h_ss, h_is = fn(c, r, t_in, pr, eta, isentropic.PAPER)
    h_in = nasa7.h_scalar(c, t_in)
    cp_m = (h_ss - h_in) / (t_ss - t_in)
    kappa = cp_m / (cp_m - r)
    expo = (kappa - 1.0) / kappa
    t_is_expected = t_in * pr ** (-expo if expand else expo)
    assert abs(nasa7.t_from_h_scalar(c, h_is, t_in) - t_is_expected) < 1e-4
    return t_ss


def test_isentropic_compression_air(model: GasModel, ct_gas: ct.Solution) -> None:
    """Air compression, pr 1.5-4, T_in 250-320 K, eta 0.70-0.85 (96 points).

    ENTROPY method: Cantera finds the same isentropic end state (s equal to 1e-3 J/kg/K,
    T from Cantera's SP solve within 0.01 K).  PAPER method (Eqs. 5-6, mean kappa over
    T_in..T_ss): outlet temperature deviates from the exact one by at most
    measured: max 1.42 K (paper lower than exact everywhere, 0.01 K at pr 1.5 up to 1.42 K
    at T_in 320 K, pr 4, eta 0.70); asserted bound 2 K.
    """
    mix = model.air
    diffs = []
    for t_in, pr, eta in COMP_GRID:
        t_exact = _check_entropy_method(ct_gas, mix, t_in, pr, eta, expand=False)
        t_paper = _check_paper_fixed_point(mix, t_in, pr, eta, expand=False)
        diffs.append(t_paper - t_exact)
    t, pr, eta = (np.array(v) for v in zip(*COMP_GRID))
    vec = isentropic.isentropic_outlet(mix.coeffs, mix.r, t, pr, eta, expand=False,
                                       method=isentropic.PAPER) - \
        isentropic.isentropic_outlet(mix.coeffs, mix.r, t, pr, eta, expand=False,
                                     method=isentropic.ENTROPY)
    np.testing.assert_allclose(vec, diffs, atol=1e-9)
    max_diff = float(np.max(np.abs(diffs)))
    assert max_diff < 2.0, f"PAPER vs ENTROPY compressor outlet: max {max_diff:.3f} K"


def test_isentropic_expansion_products(model: GasModel, ct_gas: ct.Solution) -> None:
    """Products expansion (far 0.005/0.012/0.025), pr 1.5-3.5, T_in 800-1200 K, eta 0.75-0.88.

    ENTROPY method checked against Cantera as for the compressor (300 points).  PAPER method
    (Eqs. 5-6, mean kappa over T_ss..T_in): outlet temperature deviates from the exact one by
    measured: max 1.70 K (paper higher than exact everywhere, 0.09 K at pr 1.5 up to 1.70 K
    at far 0.025, T_in 1100 K, pr 3.5, eta 0.75); asserted bound 2 K.
    """
    diffs = []
    for far in FARS:
        mix = model.products(far)
        for t_in, pr, eta in TURB_GRID:
            t_exact = _check_entropy_method(ct_gas, mix, t_in, pr, eta, expand=True)
            t_paper = _check_paper_fixed_point(mix, t_in, pr, eta, expand=True)
            diffs.append(t_paper - t_exact)
    max_diff = float(np.max(np.abs(diffs)))
    assert max_diff < 2.0, f"PAPER vs ENTROPY turbine outlet: max {max_diff:.3f} K"


# --- 8. numpy == numba ------------------------------------------------------------------------

@pytest.mark.parametrize("which", MIXTURE_IDS + ["fuel"])
def test_vectorised_equals_scalar(model: GasModel, which: str) -> None:
    """nasa7.cp/h/s0 on arrays equal cp_scalar/h_scalar/s0_scalar to 1e-12 relative."""
    mix = model.fuel if which == "fuel" else _mixtures(model)[which]
    rng = np.random.default_rng(7)
    t = np.concatenate([rng.uniform(250.0, 2000.0, 200), [250.0, 999.999, 1000.0, 1000.001, 2000.0]])
    for c in (mix.coeffs, mix.coeffs_s):
        cp_v, h_v, s_v = nasa7.cp(c, t), nasa7.h(c, t), nasa7.s0(c, t)
        cp_s = np.array([nasa7.cp_scalar(c, float(x)) for x in t])
        h_s = np.array([nasa7.h_scalar(c, float(x)) for x in t])
        s_s = np.array([nasa7.s0_scalar(c, float(x)) for x in t])
        np.testing.assert_allclose(cp_v, cp_s, rtol=1e-12, atol=0)
        np.testing.assert_allclose(s_v, s_s, rtol=1e-12, atol=0)
        # h may cross zero: relative to max(|h|, c_p T) as in test_properties_match_cantera
        assert np.all(np.abs(h_v - h_s) <= 1e-12 * np.maximum(np.abs(h_s), cp_s * t))
        # 2-D arrays and 0-d scalars keep their shape
        t2 = t[:200].reshape(10, 20)
        assert nasa7.h(c, t2).shape == (10, 20)
        np.testing.assert_array_equal(nasa7.h(c, t2).ravel(), h_v[:200])
        assert np.ndim(nasa7.cp(c, 500.0)) == 0
        assert float(nasa7.cp(c, 500.0)) == pytest.approx(nasa7.cp_scalar(c, 500.0), rel=1e-12)
