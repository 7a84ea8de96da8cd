"""Tests of the compressor / turbine map loader and tables (paper Eq. 4 and 9)."""
from __future__ import annotations

import copy
import dataclasses
import importlib.util
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # allow plain `pytest` from any directory
    sys.path.insert(0, str(REPO_ROOT))

from mgt_twin.components.maps import (  # noqa: E402
    MAP_CHOKE,
    MAP_OK,
    MAP_SPEED_HIGH,
    MAP_SPEED_LOW,
    MAP_SURGE,
    MapError,
    MapTable,
    RawMap,
    beta_from_pr,
    build_table,
    load_map,
    lookup,
    resample_normalised,
)

MAP_DIR = REPO_ROOT / "config" / "maps"
COMPRESSOR = MAP_DIR / "compressor.yaml"
TURBINE = MAP_DIR / "turbine.yaml"

# Illustrative MITIS MICRO-10 design values (PR ~3, 160 g/s; turbine corrected
# flow 0.16 kg/s * sqrt(1223/288.15) / (2.9 bar/1.013 bar) ~ 0.115 kg/s).
DESIGN = {"compressor": (3.0, 0.160, 0.78), "turbine": (2.85, 0.115, 0.82)}
# Aligned grids (see aligned_intervals) have at least this many intervals per axis.
ALIGNED_MIN_INTERVALS = 100
NODE_TOL = 1e-9
FINE_TOL = 0.01


def _load_generator() -> Any:
    """Import tools/make_maps.py (not a package) to read the source constants."""
    spec = importlib.util.spec_from_file_location("make_maps", REPO_ROOT / "tools" / "make_maps.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_maps = _load_generator()


def aligned_intervals(nodes: np.ndarray, min_intervals: int = ALIGNED_MIN_INTERVALS,
                      max_base: int = 10000) -> int:
    """Number of intervals of a regular grid over [nodes[0], nodes[-1]] holding every node.

    The smallest such count (e.g. 894 for compressor speeds with 3 decimals on
    [0.25, 1.144], 19 for beta = k/19), multiplied up to at least ``min_intervals``.
    """
    pos = (nodes - nodes[0]) / (nodes[-1] - nodes[0])
    for base in range(1, max_base + 1):
        if np.all(np.abs(pos * base - np.round(pos * base)) < 1e-6):
            return base * -(-min_intervals // base)
    raise AssertionError(f"no regular grid with <= {max_base} intervals holds {nodes}")


@pytest.fixture(scope="module", params=["compressor", "turbine"])
def raw(request: pytest.FixtureRequest) -> RawMap:
    return load_map(MAP_DIR / f"{request.param}.yaml")


@pytest.fixture(scope="module")
def table(raw: RawMap) -> MapTable:
    return build_table(raw, *DESIGN[raw.kind])


def scaled(raw: RawMap, pm1: np.ndarray, flow: np.ndarray,
           eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scale normalised values exactly as build_table does."""
    pr_d, w_d, eta_d = DESIGN[raw.kind]
    return 1.0 + pm1 * (pr_d - 1.0), flow * w_d, eta * eta_d


# --------------------------------------------------------------- shipped maps
def test_shipped_maps_load() -> None:
    comp, turb = load_map(COMPRESSOR), load_map(TURBINE)
    assert comp.kind == "compressor" and turb.kind == "turbine"
    # IPC01's speed lines plus the low-speed similarity extension line
    n_lines = len(make_maps.IPC01_SPEED) + 1
    assert comp.pr_minus_one_norm.shape == (n_lines, make_maps.IPC01_N_BETA)
    np.testing.assert_array_equal(comp.speed[1:], make_maps.IPC01_SPEED)
    assert comp.speed[0] == make_maps.LOW_SPEED_EXTENSION == 0.25
    assert "low_speed_extension" in comp.provenance
    # the 0.25 line: monotonic beta line, below the 0.359 line at every beta
    assert np.all(np.diff(comp.pr_minus_one_norm[0]) > 0.0)
    assert np.all(np.diff(comp.flow_norm[0]) <= 0.0) and np.all(comp.flow_norm[0] > 0.0)
    assert np.all(comp.pr_minus_one_norm[0] < comp.pr_minus_one_norm[1])
    assert np.all(comp.flow_norm[0] < comp.flow_norm[1])
    assert turb.flow_norm.shape == (turb.speed.size, turb.beta.size)
    assert "Himscipy/EAGERS" in comp.provenance and "Dixon" in turb.provenance
    assert comp.design_speed == turb.design_speed == 1.0


def test_compressor_sensible_at_start_speed() -> None:
    """Hot start at 30 % speed lies inside the map (low-speed extension line 0.25)."""
    tab = build_table(load_map(COMPRESSOR), *DESIGN["compressor"])
    assert tab.speed_min <= 0.30
    pr, wc, eta, status = lookup(tab, 0.30, tab.beta)
    assert np.all(status == MAP_OK)
    assert np.mean(pr > 1.0) > 0.7 and pr[-1] > 1.1  # compresses over most of the line
    assert np.all(wc > 0.0) and np.all(np.diff(wc) <= 0.0)
    eta_floor = make_maps.ETA_FLOOR_NORM * DESIGN["compressor"][2]
    assert np.all(eta >= eta_floor - 1e-12)


def test_build_table_rejects_pr_dip_across_speed() -> None:
    """A low line ordered at the nodes but steeper at the choke end than the next line
    (the first, kinked version of the 0.25 extension) makes the increment-form PCHIP
    dip between the speed lines; build_table must refuse that table."""
    raw = load_map(COMPRESSOR)
    speed, _, flow, pr, _ = make_maps.ipc01_arrays()
    _, pr, _ = make_maps.repair_monotonic(flow, pr)
    k, g = raw.speed[0] / speed[0], (make_maps.AIR_GAMMA - 1.0) / make_maps.AIR_GAMMA
    head = pr[0] ** g - 1.0
    kinked = (1.0 + np.where(head > 0.0, head * k * k, head * (2.0 - k * k))) ** (1.0 / g)
    pr_d_minus_one = (pr[0, -1] - 1.0) / raw.pr_minus_one_norm[1, -1]
    pm1 = raw.pr_minus_one_norm.copy()
    pm1[0] = (kinked - 1.0) / pr_d_minus_one
    assert np.all(np.diff(pm1, axis=0) > 0.0) and np.all(np.diff(pm1[0]) > 0.0)  # nodes fine
    with pytest.raises(MapError, match="increase with speed"):
        build_table(dataclasses.replace(raw, pr_minus_one_norm=pm1), *DESIGN["compressor"])


def test_design_point_normalises_to_one(raw: RawMap, table: MapTable) -> None:
    values = resample_normalised(raw, [raw.design_speed], [raw.design_beta])
    for v in values:
        assert v[0, 0] == pytest.approx(1.0, abs=NODE_TOL)
    pr, wc, eta, status = lookup(table, raw.design_speed, raw.design_beta)
    assert status == MAP_OK
    np.testing.assert_allclose([pr, wc, eta], DESIGN[raw.kind], rtol=1e-3)


def test_fine_table_monotonic_and_contiguous(table: MapTable) -> None:
    assert np.all(np.diff(table.pr, axis=1) > 0.0)
    dwc = np.diff(table.wc, axis=1)
    assert np.all(dwc <= 0.0) if table.kind == "compressor" else np.all(dwc >= 0.0)
    assert np.all(table.wc > 0.0)
    if table.kind == "compressor":
        assert np.all(np.diff(table.pr, axis=0) > 0.0)
    for arr in (table.speed, table.beta, table.pr, table.wc, table.eta):
        assert arr.dtype == np.float64 and arr.flags.c_contiguous
    assert np.all((table.eta > 0.0) & (table.eta <= 1.0))
    assert np.allclose(np.diff(table.speed), np.diff(table.speed)[0])
    assert table.beta[0] == 0.0 and table.beta[-1] == 1.0


# ------------------------------------------------------------ interpolation
def test_resample_reproduces_raw_nodes(raw: RawMap) -> None:
    got = resample_normalised(raw, raw.speed, raw.beta)
    for g, ref in zip(got, (raw.pr_minus_one_norm, raw.flow_norm, raw.eta_norm)):
        np.testing.assert_allclose(g, ref, rtol=0.0, atol=NODE_TOL)


def test_lookup_reproduces_raw_nodes_on_aligned_grid(raw: RawMap) -> None:
    n_speed, n_beta = (aligned_intervals(raw.speed) + 1, aligned_intervals(raw.beta) + 1)
    tab = build_table(raw, *DESIGN[raw.kind], n_speed, n_beta)
    for grid, nodes in ((tab.speed, raw.speed), (tab.beta, raw.beta)):  # every raw node on it
        assert np.all(np.min(np.abs(grid[:, None] - nodes[None, :]), axis=0) < NODE_TOL)
    s, b = np.meshgrid(raw.speed, raw.beta, indexing="ij")
    *got, status = lookup(tab, s, b)
    ref = scaled(raw, raw.pr_minus_one_norm, raw.flow_norm, raw.eta_norm)
    assert np.all(status == MAP_OK)
    for g, r in zip(got, ref):
        np.testing.assert_allclose(g, r, rtol=NODE_TOL, atol=0.0)


def test_lookup_at_table_nodes_returns_table_values(table: MapTable) -> None:
    s, b = np.meshgrid(table.speed, table.beta, indexing="ij")
    pr, wc, eta, status = lookup(table, s, b)
    assert np.all(status == MAP_OK)
    np.testing.assert_allclose(pr, table.pr, rtol=1e-12)
    np.testing.assert_allclose(wc, table.wc, rtol=1e-12)
    np.testing.assert_allclose(eta, table.eta, rtol=1e-12)


def _midpoints(x: np.ndarray) -> np.ndarray:
    return 0.5 * (x[1:] + x[:-1])


@pytest.mark.parametrize("where", ["raw_nodes", "midpoints"])
def test_fine_lookup_within_one_percent(raw: RawMap, table: MapTable, where: str) -> None:
    """Bilinear lookup on the default fine grid vs the smooth map surfaces.

    PR and flow: pointwise relative error.  Efficiency: error relative to the
    design value, because the hard efficiency floor puts a corner at raw nodes
    that a bilinear grid cannot resolve exactly (pointwise <= 2 % there).
    """
    if where == "raw_nodes":
        sp, be = raw.speed, raw.beta
        ref = scaled(raw, raw.pr_minus_one_norm, raw.flow_norm, raw.eta_norm)
    else:
        sp, be = _midpoints(raw.speed), _midpoints(raw.beta)
        ref = scaled(raw, *resample_normalised(raw, sp, be))
    s, b = np.meshgrid(sp, be, indexing="ij")
    pr, wc, eta, _ = lookup(table, s, b)
    assert np.max(np.abs(pr / ref[0] - 1.0)) < FINE_TOL
    assert np.max(np.abs(wc / ref[1] - 1.0)) < FINE_TOL
    assert np.max(np.abs(eta - ref[2])) < FINE_TOL * DESIGN[raw.kind][2]
    assert np.max(np.abs(eta / ref[2] - 1.0)) < 2.0 * FINE_TOL


# ------------------------------------------------------------- out of range
@pytest.mark.parametrize("speed_off, beta, expected", [
    (0.0, 1.3, MAP_SURGE), (0.0, -0.2, MAP_CHOKE),
    (-0.1, 0.5, MAP_SPEED_LOW), (0.2, 0.5, MAP_SPEED_HIGH),
    (-0.1, 1.3, MAP_SPEED_LOW), (0.0, 0.5, MAP_OK)])
def test_out_of_range_status_and_clamp(table: MapTable, speed_off: float, beta: float,
                                       expected: int) -> None:
    mid = 0.5 * (table.speed_min + table.speed_max)
    speed = mid if speed_off == 0.0 else (
        table.speed_min + speed_off if speed_off < 0 else table.speed_max + speed_off)
    *values, status = lookup(table, speed, beta)
    assert int(status) == expected
    s_clamped = float(np.clip(speed, table.speed_min, table.speed_max))
    *clamped, _ = lookup(table, s_clamped, float(np.clip(beta, 0.0, 1.0)))
    np.testing.assert_array_equal(values, clamped)  # clamped, never extrapolated


def test_lookup_vectorised_status(table: MapTable) -> None:
    speed = np.array([1.0, 1.0, 1.0, table.speed_min - 0.05, table.speed_max + 0.05])
    beta = np.array([0.5, 1.01, -0.01, 0.5, 0.5])
    pr, wc, eta, status = lookup(table, speed, beta)
    assert pr.shape == wc.shape == eta.shape == status.shape == (5,)
    assert status.tolist() == [MAP_OK, MAP_SURGE, MAP_CHOKE, MAP_SPEED_LOW, MAP_SPEED_HIGH]
    assert np.all((pr >= table.pr.min()) & (pr <= table.pr.max()))


def test_beta_from_pr_inverts_lookup(table: MapTable) -> None:
    rng = np.random.default_rng(7)
    speed = rng.uniform(table.speed_min, table.speed_max, 200)
    beta = rng.uniform(0.0, 1.0, 200)
    pr, *_ = lookup(table, speed, beta)
    beta_back, status = beta_from_pr(table, speed, pr)
    assert np.all(status == MAP_OK)
    np.testing.assert_allclose(beta_back, beta, atol=1e-9)
    pr_back, *_ = lookup(table, speed, beta_back)
    np.testing.assert_allclose(pr_back, pr, rtol=1e-12)


def test_beta_from_pr_out_of_range(table: MapTable) -> None:
    speed = np.array([1.0, 1.0, table.speed_min - 0.05, table.speed_max + 0.05])
    pr = np.array([table.pr.max() + 0.5, 0.5 * table.pr.min(), 2.0, 2.0])
    beta, status = beta_from_pr(table, speed, pr)
    assert status.tolist() == [MAP_SURGE, MAP_CHOKE, MAP_SPEED_LOW, MAP_SPEED_HIGH]
    assert beta[0] == 1.0 and beta[1] == 0.0
    assert np.all((beta >= 0.0) & (beta <= 1.0))


def test_build_table_rejects_bad_design_values() -> None:
    raw = load_map(COMPRESSOR)
    with pytest.raises(MapError, match="pr_design"):
        build_table(raw, 0.9, 0.16, 0.78)
    with pytest.raises(MapError, match="eta_design"):
        build_table(raw, 3.0, 0.16, 1.5)


# ---------------------------------------------------------------- bad files
def _base_doc() -> dict[str, Any]:
    return yaml.safe_load(COMPRESSOR.read_text(encoding="utf-8"))


def _swap_beta(doc: dict) -> None:
    row = doc["pr_minus_one_norm"][3]
    row[4], row[5] = row[5], row[4]


def _bad_speed(doc: dict) -> None:
    doc["speed"][2], doc["speed"][3] = doc["speed"][3], doc["speed"][2]


def _set(key: str, i: int, j: int, value: Any) -> Callable[[dict], None]:
    def mutate(doc: dict) -> None:
        doc[key][i][j] = value
    return mutate


def _drop(key: str) -> Callable[[dict], None]:
    return lambda doc: doc.pop(key)


def _short_row(doc: dict) -> None:
    doc["eta_norm"][2].pop()


def _missing_row(doc: dict) -> None:
    doc["flow_norm"].pop()


def _flow_increasing(doc: dict) -> None:
    doc["flow_norm"][1][7] = doc["flow_norm"][1][6] + 0.01


def _beta_range(doc: dict) -> None:
    doc["beta"][-1] = 1.2


def _eta_negative(doc: dict) -> None:
    doc["eta_norm"][0][0] = -0.5


@pytest.mark.parametrize("mutate, key", [
    (_swap_beta, "pr_minus_one_norm row 3"),
    (_bad_speed, "speed"),
    (_drop("flow_norm"), "flow_norm"),
    (_drop("design_point"), "design_point"),
    (_set("eta_norm", 1, 2, "abc"), "eta_norm[1][2]"),
    (_set("flow_norm", 0, 1, float("nan")), "flow_norm[0][1]"),
    (_set("pr_minus_one_norm", 0, 1, True), "pr_minus_one_norm[0][1]"),
    (_short_row, "eta_norm row 2"),
    (_missing_row, "flow_norm"),
    (_flow_increasing, "flow_norm row 1"),
    (_beta_range, "beta"),
    (_eta_negative, "eta_norm[0][0]"),
], ids=["beta_line", "speed_axis", "missing_key", "missing_design", "non_numeric", "nan",
        "bool", "short_row", "wrong_rows", "flow_up", "beta_range", "eta_negative"])
def test_bad_file_raises_map_error(tmp_path: Path, mutate: Callable[[dict], None],
                                   key: str) -> None:
    doc = _base_doc()
    mutate(doc)
    path = tmp_path / "bad_map.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    with pytest.raises(MapError) as info:
        load_map(path)
    msg = str(info.value)
    assert "bad_map.yaml" in msg and key in msg and "\n" not in msg


def test_turbine_flow_must_not_decrease(tmp_path: Path) -> None:
    doc = yaml.safe_load(TURBINE.read_text(encoding="utf-8"))
    doc["flow_norm"][4][10] = doc["flow_norm"][4][9] - 0.01
    path = tmp_path / "bad_turbine.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    with pytest.raises(MapError, match=r"bad_turbine\.yaml: flow_norm row 4"):
        load_map(path)


def test_missing_and_unparsable_file(tmp_path: Path) -> None:
    with pytest.raises(MapError, match="nope.yaml"):
        load_map(tmp_path / "nope.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("speed: [1, 2\nbeta: ]", encoding="utf-8")
    with pytest.raises(MapError, match="broken.yaml"):
        load_map(broken)


def test_mutation_helpers_start_from_valid_doc(tmp_path: Path) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text(yaml.safe_dump(copy.deepcopy(_base_doc())), encoding="utf-8")
    assert load_map(path).kind == "compressor"


@pytest.mark.parametrize("lo, hi, n", [(0.0, 1.0, 50), (0.1, 0.9, 10), (0.0, 0.7, 4), (0.05, 1.0, 11)])
def test_packed_reciprocal_keeps_the_top_beta_line_inside(lo: float, hi: float, n: int) -> None:
    """``map_lookup.pack`` stores 1/dbeta for the kernel's lookups (a multiplication on the
    matching's chain instead of a division).  On these grids the rounded reciprocal alone
    would put the top beta line a hair past the last index, so the lookup would clamp it and
    report BETA_HIGH; pack rounds it down until both spellings of the top line are inside."""
    from mgt_twin.components import map_lookup
    speed = np.linspace(0.5, 1.1, 7)
    beta = np.linspace(lo, hi, n)
    db = np.diff(beta)[0]
    tops = (beta[-1], beta[0] + db * (n - 1))
    assert any((t - beta[0]) * (1.0 / db) > n - 1 for t in tops), "a grid the naive reciprocal gets wrong"
    grid = np.add.outer(speed, beta)
    tab, ax = map_lookup.pack(speed, beta, 1.0 + grid, 0.1 * grid, 0.5 + 0.1 * grid)
    assert ax[6] <= 1.0 / db and ax[6] >= np.nextafter(1.0 / db, 0.0) * (1.0 - 1e-15)
    for t in tops:
        pr, wc, eta, status, dpr, dwc = map_lookup.lookup_d(tab, ax, 0.8, t)
        assert status == map_lookup.OK, (t, status)
        assert abs(pr - (1.8 + hi)) < 1e-12 and dpr > 0.0
    assert map_lookup.lookup_d(tab, ax, 0.8, np.nextafter(hi, 2.0) + 1e-9)[3] & map_lookup.BETA_HIGH
