"""import-csv: a CSV bench log in mixed units -> a bag of the contract; units and ranges checked."""
import csv
import math
import sys

import numpy as np
import pytest
import yaml
from conftest import ROOT, assert_one_line

from mgt_twin.errors import UserError
from mgt_twin.io import csv_import as importcsv
from mgt_twin.io.bag import BenchRecord, read_bag
from mgt_twin.validation import compare

MAP = ROOT / "config" / "csv_columns_example.yaml"
N = 600            # the first 60 s of the shipped hot start


@pytest.fixture(scope="module")
def source(cfg):
    rec = read_bag(ROOT / "bags" / "hot_start_heat", cfg)
    cut = lambda d: {k: v[:N].copy() for k, v in d.items()}        # noqa: E731
    return BenchRecord(rec.source, rec.time[:N].copy(), cut(rec.signals), cut(rec.mask), cut(rec.commands),
                       [], rec.metadata, rec.start_ns)


def _from_si(x, kind, unit):
    scale, off = importcsv.UNITS[kind][unit]
    return (np.asarray(x) - off) / scale


def write_csv(path, rec, cmap_path=MAP, *, every=1, edit=None):
    """The CSV a desk would export, in the units of the column map; ``edit(header, rows)`` breaks it."""
    doc = yaml.safe_load(cmap_path.read_text())
    cols = [doc["time"]["column"]]
    data = [rec.time]
    for name, e in doc["signals"].items():
        kind = importcsv.KIND_OF_WIRE[_wire_unit(name)]
        cols.append(e["column"])
        data.append(_from_si(rec.signals[name], kind, importcsv._canon(e["unit"])))
    cmd = {"n_ref": rec.commands["n_ref_rpm"] * 2 * math.pi / 60, "tot_ref": rec.commands["tot_ref_k"],
           "fuel_mode": rec.commands["fuel_closed_loop"]}
    for name, e in doc["commands"].items():
        if "column" in e:
            cols.append(e["column"])
            data.append(cmd[name] if name == "fuel_mode" else
                        _from_si(cmd[name], importcsv.COMMAND_KIND[name], importcsv._canon(e["unit"])))
    rows = []
    for k in range(0, len(rec.time), every):
        row = []
        for c, d in zip(cols, data):
            if c == "fuel closed loop":
                row.append("closed" if d[k] > 0.5 else "open")
            else:
                row.append(f"{d[k]:.9g}")
        rows.append(row)
    if edit:
        edit(cols, rows)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(rows)
    return path


def _wire_unit(name):
    from mgt_twin.model.contract import load_contract
    return load_contract().signals[name].unit


def test_example_map_covers_the_contract():
    m = importcsv.ColumnMap(MAP)
    units = {e["unit"] for e in m.signals.values()}
    assert {"degC", "K", "bar", "kPa", "Pa", "krpm", "g/s", "kg/h", "kW"} <= units     # mixed on purpose


def test_roundtrip_mixed_units(source, tmp_path, cfg):
    log = write_csv(tmp_path / "log.csv", source)
    res = importcsv.import_csv(log, MAP, tmp_path / "bag", cfg)
    assert res["samples"] == N and res["samples_left_out"] == 0 and res["resampled_from_hz"] is None
    rec = read_bag(tmp_path / "bag", cfg)
    assert rec.n == N and rec.metadata["source_csv"] == "log.csv"
    for name, x in source.signals.items():
        assert np.allclose(rec.signals[name], x, rtol=1e-8, atol=1e-9), name         # 9 significant digits
    assert np.allclose(rec.commands["n_ref_rpm"], source.commands["n_ref_rpm"], rtol=1e-8)
    assert np.allclose(rec.commands["tot_ref_k"], source.commands["tot_ref_k"], rtol=1e-8)
    assert np.array_equal(rec.commands["fuel_closed_loop"], source.commands["fuel_closed_loop"])
    # and the twin scores the imported bag like the recording it came from
    a, b = compare(rec, cfg), compare(source, cfg)
    for name in a["signals"]:
        assert abs(a["signals"][name]["mean_rel_error_pct"] - b["signals"][name]["mean_rel_error_pct"]) < 1e-3, name


def test_resampled_from_5_hz(source, tmp_path, cfg):
    log = write_csv(tmp_path / "log5.csv", source, every=2)
    res = importcsv.import_csv(log, MAP, tmp_path / "bag5", cfg)
    assert res["resampled_from_hz"] == pytest.approx(5.0)
    rec = read_bag(tmp_path / "bag5", cfg)
    assert rec.n == N - 1                               # last row at 59.8 s
    p2 = source.signals["compressor_outlet_pressure"]
    assert np.allclose(rec.signals["compressor_outlet_pressure"][::2], p2[:N - 1:2], rtol=1e-8)
    assert np.allclose(rec.signals["compressor_outlet_pressure"][1::2], 0.5 * (p2[0:N - 2:2] + p2[2:N:2]), rtol=1e-8)


def test_spikes_and_text_cells_are_masked_and_counted(source, tmp_path, cfg):
    def edit(cols, rows):
        j = cols.index("p2 [bar]")
        for k in (100, 101, 300):
            rows[k][j] = "250.0"        # implausible: 250 bar
        rows[200][j] = "ERR"
        rows[201][j] = ""
    log = write_csv(tmp_path / "spiky.csv", source, edit=edit)
    res = importcsv.import_csv(log, MAP, tmp_path / "bag", cfg)
    s = res["signals"]["compressor_outlet_pressure"]
    assert (s["implausible"], s["unreadable"], s["empty"], s["samples_left_out"]) == (3, 1, 1, 5)
    rec = read_bag(tmp_path / "bag", cfg)
    assert rec.samples_masked["compressor_outlet_pressure"] == 5
    out = compare(rec, cfg)
    assert out["signals"]["compressor_outlet_pressure"]["samples_masked"] == 5


def _map_with(tmp_path, fn):
    doc = yaml.safe_load(MAP.read_text())
    fn(doc)
    p = tmp_path / "map.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


BAD_MAPS = [
    ("undeclared", lambda d: d["signals"]["compressor_outlet_pressure"].pop("unit"),
     ("signals.compressor_outlet_pressure.unit", "not declared", "bar")),
    ("unknown unit", lambda d: d["signals"]["compressor_outlet_pressure"].update(unit="psi"), ("psi", "pressure unit")),
    ("wrong kind", lambda d: d["signals"]["turbine_inlet_temperature"].update(unit="bar"), ("temperature unit", "bar")),
    ("missing signal", lambda d: d["signals"].pop("air_mass_flow"), ("signals.air_mass_flow", "missing")),
    ("unknown signal", lambda d: d["signals"].update(oil_temperature={"column": "x", "unit": "K"}), ("oil_temperature",)),
    ("no column", lambda d: d["commands"]["n_ref"].pop("column"), ("commands.n_ref", "column")),
]


@pytest.mark.parametrize("case, fn, words", BAD_MAPS, ids=[c[0] for c in BAD_MAPS])
def test_bad_map(source, tmp_path, cfg, case, fn, words):
    log = write_csv(tmp_path / "log.csv", source)
    with pytest.raises(UserError) as ei:
        importcsv.import_csv(log, _map_with(tmp_path, fn), tmp_path / "bag", cfg)
    assert_one_line(ei, "map.yaml", *words)
    assert not (tmp_path / "bag").exists()


def _header_K(cols, rows):
    cols[cols.index("T2 [degC]")] = "T2 [K]"


def _backwards(cols, rows):
    rows[50][0], rows[51][0] = rows[51][0], rows[50][0]


def _rename(cols, rows):
    cols[cols.index("N [krpm]")] = "speed"


def _bare(col):
    """Strip the unit from a header (so only the range check can catch a wrong unit)."""
    def edit(cols, rows):
        cols[cols.index(col)] = col.split(" [")[0]
    return edit


def _declare(signal, col, unit):
    return lambda d: d["signals"][signal].update(column=col.split(" [")[0], unit=unit)


BAD_LOGS = [
    ("header unit differs", _header_K, lambda d: d["signals"]["compressor_outlet_temperature"].update(column="T2 [K]"),
     ("T2 [K]", "degC", "header says K")),
    ("pressure in bar declared Pa", _bare("p2 [bar]"), _declare("compressor_outlet_pressure", "p2 [bar]", "Pa"),
     ("'p2'", "check the unit", "Pa", "5e+04..1e+06 Pa", "got '1.")),     # a hot start's p2 in bar: 1.x
    ("speed in krpm declared rpm", _bare("N [krpm]"), _declare("shaft_speed", "N [krpm]", "rpm"),
     ("'N'", "shaft_speed reaching at least 9549 rpm", "check the unit")),
    ("inlet temperature in degC declared K", _bare("T1 [degC]"), _declare("compressor_inlet_temperature", "T1 [degC]", "K"),
     ("'T1'", "compressor_inlet_temperature values in 223.1..333.1 K", "check the unit")),
    ("column missing", _rename, None, ("N [krpm]", "not found")),
    ("time backwards", _backwards, None, ("time [s]", "increasing", "row 53")),
]


@pytest.mark.parametrize("case, edit, fn, words", BAD_LOGS, ids=[c[0] for c in BAD_LOGS])
def test_bad_log(source, tmp_path, cfg, case, edit, fn, words):
    log = write_csv(tmp_path / "log.csv", source, edit=edit)
    cmap = _map_with(tmp_path, fn) if fn else MAP
    with pytest.raises(UserError) as ei:
        importcsv.import_csv(log, cmap, tmp_path / "bag", cfg)
    assert_one_line(ei, *words)
    assert not (tmp_path / "bag").exists()


def test_cli_exit_2_one_line(source, tmp_path):
    import subprocess
    log = write_csv(tmp_path / "log.csv", source)
    bad = _map_with(tmp_path, lambda d: d["signals"]["shaft_speed"].pop("unit"))
    for argv in ([str(log), "--columns", str(bad), "--out", str(tmp_path / "b")],
                 [str(tmp_path / "nope.csv"), "--columns", str(MAP), "--out", str(tmp_path / "b")]):
        proc = subprocess.run([sys.executable, "-m", "mgt_twin.cli", "import-csv", *argv], cwd=ROOT, capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        err = proc.stderr.strip()
        assert len(err.splitlines()) == 1 and err.startswith("error: ") and "Traceback" not in err, err
    assert not (tmp_path / "b").exists()


def test_semicolon_and_decimal_comma(source, tmp_path, cfg):
    log = write_csv(tmp_path / "log.csv", source)
    text = log.read_text().replace(",", ";").replace(".", ",")
    (tmp_path / "de.csv").write_text(text)
    cmap = _map_with(tmp_path, lambda d: (d.pop("delimiter"), d.update(decimal=",")))
    importcsv.import_csv(tmp_path / "de.csv", cmap, tmp_path / "bag", cfg)
    rec = read_bag(tmp_path / "bag", cfg)
    assert np.allclose(rec.signals["turbine_inlet_temperature"], source.signals["turbine_inlet_temperature"], rtol=1e-8)
