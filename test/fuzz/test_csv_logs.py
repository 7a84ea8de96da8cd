"""Fuzz of the CSV importer: generated logs and column maps.

Each case builds a column map (every contract signal in a unit drawn from the ones its
quantity may have, spelled as the map may spell it; the unit in the header in brackets,
parentheses or not at all; channels ``not_measured``; commands from a column, a constant or
absent; time in s, ms, min or ISO 8601) and a CSV log written by ``write_csv`` of
``test_importcsv`` from the first rows of ``bags/hot_start_heat`` in those units, then
rewrites it: separators ``, ; TAB |`` (declared or sniffed), a decimal comma, quoting, CRLF
or CR line ends, UTF-8 with or without BOM, Latin-1, UTF-16; comment and blank lines, short
and long rows, duplicated header names; rows dropped, duplicated, swapped, thinned to a
lower rate or jittered off the 10 Hz grid; cells emptied, made text, NaN, inf or
implausible (x 1e6); and map faults (an unknown key, a missing or wrong unit, a wrong type).

The property: :func:`~mgt_twin.io.csv_import.import_csv` either raises a one-line
:class:`~mgt_twin.errors.UserError` naming the CSV or the map, the column or key and what was
expected, or returns a summary whose counts account for every row:

* ``rows`` is the number of data rows written; for each measured signal ``implausible``,
  ``unreadable`` and ``empty`` are exactly the cells of its column that were spoilt so;
* the bag it wrote reads back (:func:`~mgt_twin.io.bag.read_bag`), with ``samples`` grid
  samples and, per signal, ``samples_masked == samples_left_out``;
* on the 10 Hz grid every row is one sample: ``rows == kept + implausible + unreadable +
  empty`` per signal, and every kept value is the CSV's, converted from its declared unit
  (nothing changed silently); commands likewise (a spoilt command cell is held, and counted).

A case with only what a correct log may have (any separator declared or sniffed, units
declared right, a few spoilt cells, comments and blank lines, UTF-8) must be imported.
"""
from __future__ import annotations

import csv
import io
import shutil
import tempfile
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml
from hypothesis import example, given
from hypothesis import strategies as st
from test_importcsv import MAP, source, write_csv  # noqa: F401 - source: the fixture (60 s of a shipped bag)

from fuzz.support import PROFILES, check_one_line, run, time_limit
from mgt_twin.errors import UserError
from mgt_twin.io import csv_import as ci
from mgt_twin.io.bag import REQUIRED_SIGNALS, START_NS, BenchRecord, read_bag
from mgt_twin.model.contract import load_contract

CON = load_contract()
EXAMPLE = yaml.safe_load(MAP.read_text())
LABELS = {name: e["column"].split(" [")[0] for name, e in EXAMPLE["signals"].items()}
LABELS.update({"n_ref": "N_ref", "tot_ref": "TOT_ref", "fuel_mode": "fuel closed loop", "time": "time"})
SPELLINGS = {u: sorted({u, *(a for a, c in ci.ALIASES.items() if c == u)}) for q in ci.UNITS.values() for u in q}
SAFE_LABEL = st.text(alphabet="abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./ \u00b0\u00b5",
                     min_size=1, max_size=8)
CELL_SPOILS = ("empty", "text", "nan", "inf", "implausible", "spaces")
MAP_FAULTS = ("unknown top key", "unknown signal", "unknown entry key", "no unit", "wrong unit", "alien unit",
              "entry not a mapping", "schema", "not_measured required", "time not a mapping", "bool value",
              "number value", "gauge without reference", "list top level", "map in latin-1", "map with a bad tag",
              "map nested 3000 deep")
ENCODINGS = ("utf-8", "utf-8", "utf-8", "utf-8-sig", "latin-1", "cp1252", "utf-16")
TRUE_FALSE = (("1", "0"), ("true", "false"), ("closed", "open"), ("Yes", "No"), ("ON", "off"), ("closed_loop", "open_loop"))


class Log(NamedTuple):
    """One generated CSV log and its column map."""

    rows: int = 20                   # 10 Hz rows of the source taken
    units: tuple = ()                # (signal, unit as the map spells it) for those not in their example unit
    header: str = "[]"               # "[]" | "()" | "bare": how the unit is written in the header
    labels: tuple = ()               # (channel, header label) replacing the example's
    not_measured: tuple = ()         # signals the map declares not measured
    commands: tuple = ()             # (command, "column" | "value" | "not_measured")
    bools: int = 2                   # index into TRUE_FALSE: how fuel_mode is written
    time_unit: str = "s"             # s | ms | min | iso8601
    t0_s: float = 0.0                # time of the first row
    delimiter: str = ","
    declare_delimiter: bool = True
    decimal: str = "."
    declare_decimal: str | None = None      # the map's decimal (None: the right one)
    quoting: int = csv.QUOTE_MINIMAL
    newline: str = "\n"
    encoding: str = "utf-8"
    comments: tuple = ()             # line numbers before which a comment / blank line goes
    every: int = 1                   # keep every n-th row (a lower rate: resampled)
    jitter: float = 0.0              # times moved by up to this fraction of a period (off the grid)
    drop_rows: tuple = ()
    dup_rows: tuple = ()
    swap_rows: tuple = ()
    short_rows: tuple = ()           # rows cut short (their last cells missing)
    long_rows: tuple = ()            # rows with an extra cell
    spoils: tuple = ()               # (row, channel, kind) spoilt cells
    dup_header: str | None = None    # a second column with this channel's header (other data)
    map_fault: str | None = None


CHANNELS = [*CON.signals, "n_ref", "tot_ref", "fuel_mode", "time"]
OPTIONAL_SIGNALS = [s for s in CON.signals if s not in REQUIRED_SIGNALS]


@st.composite
def logs(draw) -> Log:
    rows = draw(st.one_of(st.integers(12, 30), st.integers(12, 30), st.integers(1, 40)))
    units = []
    for name, sig in CON.signals.items():
        if draw(st.integers(0, 3)) == 0:
            kind = ci.KIND_OF_WIRE[sig.unit]
            u = draw(st.sampled_from(sorted(ci.UNITS[kind])))
            units.append((name, draw(st.sampled_from(SPELLINGS[u]))))
    row = st.integers(0, 45)
    spoil = st.tuples(row, st.sampled_from(CHANNELS), st.sampled_from(CELL_SPOILS))
    commands = []
    for c in ("n_ref", "tot_ref", "fuel_mode"):
        how = draw(st.sampled_from(["column", "column", "value", "not_measured"]))
        if how != "column":
            commands.append((c, how))
    return Log(
        rows=rows, units=tuple(units), header=draw(st.sampled_from(["[]", "[]", "()", "bare"])),
        labels=tuple(draw(st.lists(st.tuples(st.sampled_from(CHANNELS), SAFE_LABEL), max_size=2))),
        not_measured=tuple(draw(st.lists(st.sampled_from(OPTIONAL_SIGNALS + ["fuel_mass_flow"]), max_size=3, unique=True))),
        commands=tuple(commands), bools=draw(st.integers(0, len(TRUE_FALSE) - 1)),
        time_unit=draw(st.sampled_from(["s", "s", "ms", "min", "iso8601"])),
        t0_s=draw(st.sampled_from([0.0, 0.0, 12.5, 3600.0, 1e6])),
        delimiter=draw(st.sampled_from([",", ",", ";", "\t", "|"])), declare_delimiter=draw(st.booleans()),
        decimal=draw(st.sampled_from([".", ".", ","])),
        declare_decimal=draw(st.one_of(st.none(), st.none(), st.none(), st.sampled_from([".", ","]))),
        quoting=draw(st.sampled_from([csv.QUOTE_MINIMAL, csv.QUOTE_MINIMAL, csv.QUOTE_ALL, csv.QUOTE_NONNUMERIC])),
        newline=draw(st.sampled_from(["\n", "\n", "\r\n", "\r"])), encoding=draw(st.sampled_from(ENCODINGS)),
        comments=tuple(draw(st.lists(st.integers(0, 40), max_size=3))),
        every=draw(st.sampled_from([1, 1, 1, 1, 2, 3])),
        jitter=draw(st.sampled_from([0.0, 0.0, 0.0, 0.2, 0.4])),
        drop_rows=tuple(draw(st.lists(row, max_size=3))), dup_rows=tuple(draw(st.lists(row, max_size=1))),
        swap_rows=tuple(draw(st.lists(row, max_size=1))), short_rows=tuple(draw(st.lists(row, max_size=1))),
        long_rows=tuple(draw(st.lists(row, max_size=1))),
        spoils=tuple(draw(st.lists(spoil, max_size=8))),
        dup_header=draw(st.one_of(st.none(), st.none(), st.none(), st.sampled_from(CHANNELS))),
        map_fault=draw(st.one_of(*[st.none()] * 5, st.sampled_from(MAP_FAULTS))),
    )


def benign(log: Log, labels: dict) -> bool:
    """Only what a correct log may have: it must be imported."""
    if log.rows < 12 or log.map_fault or log.dup_header or log.dup_rows or log.swap_rows or log.short_rows:
        return False
    if log.every != 1 or log.jitter or log.encoding not in ("utf-8", "utf-8-sig"):
        return False
    if log.declare_decimal not in (None, log.decimal) or (log.decimal == "," and log.delimiter == ","):
        return False
    if "fuel_mass_flow" in log.not_measured:
        return False
    if "shaft_speed" in log.not_measured and dict(log.commands).get("n_ref") == "not_measured":
        return False
    if any(lab != lab.strip() for lab in labels.values()) or len(set(labels.values())) != len(labels):
        return False
    if not log.declare_delimiter and any(c in lab for lab in labels.values() for c in ",;\t|\"'"):
        return False
    if len(set(log.drop_rows)) > 2:
        return False
    spoilt = {}
    for r, ch, kind in log.spoils:
        if ch == "time" or (ch in ("n_ref", "tot_ref", "fuel_mode") and kind != "spaces"):
            return False
        spoilt.setdefault(ch, set()).add(r)
    return all(len(v) <= 3 for v in spoilt.values())


# ----------------------------------------------------------------------------- writing the log
def _unit_of(log: Log, name: str) -> str:
    return dict(log.units).get(name, EXAMPLE["signals"][name]["unit"])


def _column(label: str, unit: str, style: str) -> str:
    return {"[]": f"{label} [{unit}]", "()": f"{label} ({unit})", "bare": label}[style]


def build_map(log: Log, labels: dict) -> tuple[dict, dict]:
    """(the map to write the CSV with, every channel a column; the map the importer is given)."""
    full = {"schema": ci.SCHEMA, "time": {"column": "", "unit": log.time_unit}, "signals": {}, "commands": {}}
    tu = {"s": "s", "ms": "ms", "min": "min", "iso8601": "iso8601"}[log.time_unit]
    full["time"]["column"] = labels["time"] if tu == "iso8601" else _column(labels["time"], tu, log.header)
    for name, sig in CON.signals.items():
        unit = _unit_of(log, name)
        e = {"column": _column(labels[name], unit, log.header), "unit": unit}
        if ci.KIND_OF_WIRE[sig.unit] == "pressure":
            e["reference"] = "absolute"
        full["signals"][name] = e
    full["commands"] = {"n_ref": {"column": _column(labels["n_ref"], "rpm", log.header), "unit": "rpm"},
                        "tot_ref": {"column": _column(labels["tot_ref"], "degC", log.header), "unit": "degC"},
                        "fuel_mode": {"column": labels["fuel_mode"], "unit": "bool"},
                        "fuel_open_loop": {"value": 0.0, "unit": "kg/s"}}
    used = {k: dict(v) for k, v in full["commands"].items()}
    for c, how in log.commands:
        if how == "value":
            used[c] = {"value": {"n_ref": 30000.0, "tot_ref": 600.0, "fuel_mode": TRUE_FALSE[log.bools][1]}[c],
                       "unit": used[c]["unit"]}
        else:
            used[c] = "not_measured"
    imp = {"schema": ci.SCHEMA, "time": dict(full["time"]), "signals": {}, "commands": used}
    if log.declare_delimiter:
        imp["delimiter"] = log.delimiter
    imp["decimal"] = log.declare_decimal or log.decimal
    for name, e in full["signals"].items():
        imp["signals"][name] = "not_measured" if name in log.not_measured else dict(e)
    sig = imp["signals"]
    entry = next((e for e in sig.values() if isinstance(e, dict) and "unit" in e), {})
    f = log.map_fault
    if f == "unknown top key":
        imp["delimeter"] = ","
    elif f == "unknown signal":
        sig["oil_temperature"] = {"column": "x", "unit": "K"}
    elif f == "unknown entry key":
        entry["colum"] = "x"
    elif f == "no unit":
        entry.pop("unit", None)
    elif f == "wrong unit":
        entry["unit"] = "bar" if entry.get("unit") not in ci.UNITS["pressure"] else "K"
    elif f == "alien unit":
        entry["unit"] = "psi"
    elif f == "entry not a mapping":
        sig["compressor_inlet_temperature"] = [1, 2]
    elif f == "schema":
        imp["schema"] = "mgt_twin/csv-columns/0"
    elif f == "not_measured required":
        sig["compressor_inlet_pressure"] = "not_measured"
    elif f == "time not a mapping":
        imp["time"] = "time [s]"
    elif f == "bool value":
        imp["commands"]["fuel_mode"] = {"value": "maybe", "unit": "bool"}
    elif f == "number value":
        imp["commands"]["fuel_open_loop"] = {"value": "lots", "unit": "kg/s"}
    elif f == "gauge without reference" and isinstance(sig["compressor_outlet_pressure"], dict):
        sig["compressor_outlet_pressure"]["reference"] = "gauge"
    elif f == "list top level":
        imp = [imp]
    return full, imp


def _fmt_time(log: Log, t: float) -> str:
    t = t + log.t0_s
    if log.time_unit == "s":
        return f"{t:.9g}"
    if log.time_unit == "ms":
        return f"{t * 1e3:.12g}"
    if log.time_unit == "min":
        return f"{t / 60.0:.12g}"
    dt = datetime.fromtimestamp(START_NS / 1e9, timezone.utc) + timedelta(seconds=t)
    return dt.isoformat().replace("+00:00", "Z")


def _spoil(cell: str, kind: str) -> tuple[str, str]:
    """(new cell, its category for the summary: empty | unreadable | nan | implausible | good)."""
    if kind == "empty":
        return "", "empty"
    if kind == "text":
        return "ERR", "unreadable"
    if kind == "nan":
        return "nan", "nan"
    if kind == "inf":
        return "-inf", "nan"
    if kind == "spaces":
        return f"  {cell} ", "good"
    try:
        return f"{float(cell) * 1e6 + 1e7:.9g}", "implausible"
    except ValueError:
        return cell, "good"


class Written(NamedTuple):
    path: Path
    cmap: Path
    header: list
    data_rows: int
    cats: dict            # channel -> list of categories, one per data row
    times: np.ndarray     # s from the first data row, per data row
    rows_src: list        # source sample index of each data row
    mapped: dict          # channel -> header name the importer is told


def write_log(log: Log, rec, folder: Path) -> Written:
    labels = dict(LABELS)
    labels.update(dict(log.labels))
    full, imp = build_map(log, labels)
    n = min(log.rows, len(rec.time))
    cut = BenchRecord(rec.source, rec.time[:n].copy(), {k: v[:n].copy() for k, v in rec.signals.items()},
                      {k: v[:n].copy() for k, v in rec.mask.items()}, {k: v[:n].copy() for k, v in rec.commands.items()})
    wmap = folder / "write_map.yaml"
    wmap.write_text(yaml.safe_dump(full, sort_keys=False, allow_unicode=True))
    raw = write_csv(folder / "raw.csv", cut, wmap)
    table = list(csv.reader(io.StringIO(raw.read_text(), newline="")))
    header, body = table[0], table[1:]
    col = {"time": header.index(full["time"]["column"])}
    col.update({name: header.index(e["column"]) for name, e in full["signals"].items()})
    col.update({c: header.index(full["commands"][c]["column"]) for c in ("n_ref", "tot_ref", "fuel_mode")})
    src = list(range(len(body)))
    t = [float(rec.time[i]) for i in src]
    yes, no = TRUE_FALSE[log.bools]
    for r in body:
        r[col["fuel_mode"]] = yes if r[col["fuel_mode"]] in ("closed", "1") else no
    # rows: thinned, jittered, dropped, duplicated, swapped
    keep = [i for i in range(len(body)) if i % log.every == 0 and i not in log.drop_rows]
    body, src, t = [body[i] for i in keep], [src[i] for i in keep], [t[i] for i in keep]
    if log.jitter:
        t = [x + (log.jitter * 0.1 * (1 if k % 2 else -1) if 0 < k < len(t) - 1 else 0.0) for k, x in enumerate(t)]
    for r in log.dup_rows:
        if r < len(body):
            body.insert(r, list(body[r]))
            src.insert(r, src[r])
            t.insert(r, t[r])
    for r in log.swap_rows:
        if r + 1 < len(body):
            body[r], body[r + 1] = body[r + 1], body[r]
            src[r], src[r + 1] = src[r + 1], src[r]
            t[r], t[r + 1] = t[r + 1], t[r]
    for r, x in zip(body, t):
        r[col["time"]] = _fmt_time(log, x - t[0] if t else 0.0) if log.time_unit == "iso8601" else _fmt_time(log, x)
    cats = {ch: ["good"] * len(body) for ch in col}
    for r, ch, kind in log.spoils:
        if r < len(body):
            body[r][col[ch]], c = _spoil(body[r][col[ch]], kind)
            if c != "good" or cats[ch][r] == "good":
                cats[ch][r] = c
    if log.decimal == ",":
        for r in body:
            for j, cell in enumerate(r):
                if j != col["time"] or log.time_unit != "iso8601":
                    r[j] = cell.replace(".", ",")
    if log.dup_header:
        ch = log.dup_header
        header = header + [header[col[ch]]]
        for r in body:
            r.append("0")
    for r in log.long_rows:
        if r < len(body):
            body[r].append("1.0")
    # cut last, from the finished row: a short row loses its last cells whatever they hold
    # (the duplicate column's too), and a cell is read by its position
    for r in log.short_rows:
        if r < len(body):
            body[r] = body[r][:-2]
            for ch, j in col.items():
                if j >= len(body[r]):
                    cats[ch][r] = "empty"
    lines = []
    for row in [header, *body]:
        buf = io.StringIO()
        csv.writer(buf, delimiter=log.delimiter, quoting=log.quoting, lineterminator="").writerow(row)
        lines.append(buf.getvalue())
    for pos in sorted(log.comments, reverse=True):
        if pos <= len(lines):
            lines.insert(pos, "# desk export, comment line" if pos % 2 else "")
    text = log.newline.join(lines) + log.newline
    path = folder / "log.csv"
    path.write_bytes(text.encode(log.encoding, errors="replace"))
    cmap = folder / "map.yaml"
    text = yaml.safe_dump(imp, sort_keys=False, allow_unicode=True)
    if log.map_fault == "map in latin-1":
        cmap.write_bytes(("# units: \u00b0C\n" + text).encode("latin-1", "replace"))
    elif log.map_fault == "map with a bad tag":
        cmap.write_text(text.replace(f"schema: {ci.SCHEMA}", "schema: !!float abc"))
    elif log.map_fault == "map nested 3000 deep":
        cmap.write_text(text + "start_time: " + "[" * 3000 + "]" * 3000 + "\n")
    else:
        cmap.write_text(text)
    mapped = {"time": full["time"]["column"], **{k: e["column"] for k, e in full["signals"].items()},
              **{c: full["commands"][c]["column"] for c in ("n_ref", "tot_ref", "fuel_mode")}}
    t_arr = np.asarray(t) - (t[0] if t else 0.0)
    return Written(path, cmap, header, len(body), cats, t_arr, src, mapped)


# ----------------------------------------------------------------------------- the accounting
def check_summary(res: dict, log: Log, w: Written, rec, cfg) -> None:
    imp = yaml.safe_load(w.cmap.read_text())
    assert res["rows"] == w.data_rows, (res["rows"], w.data_rows)
    names = [h for h in w.header]
    for ch, col in w.mapped.items():
        used = (ch == "time" or (ch in imp["signals"] and imp["signals"][ch] != "not_measured")
                or (ch in imp["commands"] and isinstance(imp["commands"][ch], dict) and "column" in imp["commands"][ch]))
        if used:
            assert names.count(col) == 1, f"imported with the column {col!r} {names.count(col)} times in the header"
    bag = read_bag(next(Path(res["bag"]).glob("*.mcap")), cfg)
    assert bag.n == res["samples"], (bag.n, res["samples"])
    on_grid = res["resampled_from_hz"] is None
    for name in CON.signals:
        if name in log.not_measured:
            assert name in res["not_measured"] and name in bag.missing, name
            continue
        s = res["signals"][name]
        cats = w.cats[name]
        assert (s["implausible"], s["unreadable"], s["empty"]) == (
            cats.count("implausible"), cats.count("unreadable"), cats.count("empty") + cats.count("nan")), \
            f"{name}: summary {s} against the spoilt cells {cats}"
        assert bag.samples_masked[name] == s["samples_left_out"], (name, bag.samples_masked[name], s)
        if on_grid:
            kept = int(bag.mask[name].sum())
            assert w.data_rows == kept + s["implausible"] + s["unreadable"] + s["empty"], \
                f"{name}: {w.data_rows} rows, {kept} kept + {s} refused"
            idx = np.rint(w.times / 0.1).astype(int)
            good = [k for k, c in enumerate(cats) if c == "good"]
            want = rec.signals[name][[w.rows_src[k] for k in good]]
            got = bag.signals[name][idx[good]]
            assert np.allclose(got, want, rtol=1e-7, atol=1e-9), f"{name}: values changed silently"
    for c in ("n_ref", "tot_ref", "fuel_mode"):
        e = imp["commands"].get(c)
        if isinstance(e, dict) and "column" in e:
            s, cats = res["commands"][c], w.cats[c]
            assert (s["implausible"], s["unreadable"], s["empty"]) == (
                cats.count("implausible"), cats.count("unreadable"), cats.count("empty") + cats.count("nan")), \
                f"{c}: summary {s} against the spoilt cells {cats}"
    if on_grid:
        idx = np.rint(w.times / 0.1).astype(int)
        for c, key, conv in (("n_ref", "n_ref_rpm", 1.0), ("tot_ref", "tot_ref_k", 1.0), ("fuel_mode", "fuel_closed_loop", 1.0)):
            e = imp["commands"].get(c)
            if not isinstance(e, dict) or "column" not in e:
                continue
            good = [k for k, cat in enumerate(w.cats[c]) if cat == "good"]
            want = rec.commands[key][[w.rows_src[k] for k in good]] * conv
            assert np.allclose(bag.commands[key][idx[good]], want, rtol=1e-7), f"{c}: set points changed silently"


def check_log(log: Log, rec, cfg) -> str:
    folder = Path(tempfile.mkdtemp(prefix="fuzzcsv"))
    try:
        labels = dict(LABELS)
        labels.update(dict(log.labels))
        with time_limit(what="write and import a CSV log"):
            w = write_log(log, rec, folder)
            try:
                res = ci.import_csv(w.path, w.cmap, folder / "bag", cfg)
            except Exception as exc:    # noqa: BLE001 - the property: a one-line UserError naming the file
                msg = check_one_line(exc, w.path, w.cmap, kind=UserError)
                assert not (folder / "bag").exists(), "a refused import left a bag behind"
                assert not benign(log, labels), f"a log with only benign edits was refused: {msg}"
                return "refused"
            check_summary(res, log, w, rec, cfg)
        return "imported"
    finally:
        shutil.rmtree(folder, ignore_errors=True)


OUTCOMES: dict[str, dict[str, int]] = {}


@PROFILES
def test_csv_logs(profile, source, cfg):  # noqa: F811 - source: the imported fixture
    seen = OUTCOMES.setdefault(profile, {})

    @given(log=logs())
    # found: a one-row log became a bag no command could read; a map with a bad tag, nested 3,000
    # deep or in Latin-1 gave a traceback; a mapped column named twice was imported from one of them;
    # (the oracle) a short row was cut before the duplicate column was added to it; a number other
    # than 0/1 in a switch column was taken as the switch; the time column named twice was read
    @example(log=Log(rows=1))
    @example(log=Log(map_fault="map with a bad tag"))
    @example(log=Log(map_fault="map nested 3000 deep"))
    @example(log=Log(map_fault="map in latin-1"))
    @example(log=Log(dup_header="compressor_inlet_temperature"))
    @example(log=Log(short_rows=(0,), dup_header="fuel_mode", commands=(("fuel_mode", "value"),)))
    @example(log=Log(spoils=((0, "fuel_mode", "implausible"),)))
    @example(log=Log(dup_header="time"))
    def prop(log):
        out = check_log(log, source, cfg)
        seen[out] = seen.get(out, 0) + 1

    run(profile, prop)
    print(f"csv logs: {seen}")
    assert seen.get("refused", 0) and seen.get("imported", 0), seen     # the generator reaches both sides


def test_plain_log_is_imported(source, cfg):  # noqa: F811
    """The unedited log imports, in each separator and time unit (so each refusal above is an edit's)."""
    for log in (Log(), Log(delimiter=";", declare_delimiter=False), Log(delimiter="\t", decimal=","),
                Log(time_unit="iso8601"), Log(time_unit="ms", header="()"), Log(encoding="utf-8-sig", newline="\r\n")):
        assert check_log(log, source, cfg) == "imported", log
