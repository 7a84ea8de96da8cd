"""Real bench logs: a CSV file (any column names, declared units) -> a bench bag of the contract.

``mgt-twin import-csv FILE --columns MAP.yaml --out DIR`` reads the CSV, takes each
contract signal and command from the column the map names, converts it from the unit
the map declares to SI, checks it, and writes a rosbag2 MCAP bag exactly like
``bench-record`` does (:func:`mgt_twin.io.bag.write_bag`), so ``compare`` and the ROS
tools read both alike.  See ``config/csv_columns_example.yaml`` for the map format.

Checks, each a one-line :class:`~mgt_twin.errors.UserError` (exit 2) naming the file,
column or map key, what is wrong and what to do:

* every contract signal and command has a map entry with a ``column`` (or, for commands,
  a constant ``value``; or ``not_measured`` for a channel this bench does not log -- all but
  fuel flow and inlet T and p, and N_ref or the speed; it is then absent from the bag,
  listed, and never scored) and a declared ``unit``; a pressure says ``reference:
  absolute`` or ``gauge`` (with ``gauge_reference: {value|column, unit}``, added to make it
  absolute) (no unit, no import: a number without a
  unit is a guess), the unit is one this quantity can have, and a unit written in the
  column header (``"T2 [K]"``, ``"p2 (bar)"``) agrees with the declared one;
* every mapped column exists in the CSV and holds numbers; the time column increases;
* unknown keys in the map (``fuel_mod``, ``colum``) are refused with the nearest valid one;
* the time column gives a sample rate of 1 Hz .. 1 kHz and a run under 7 days (a time in
  ms declared as s reads 0.01 Hz);
* values are physically plausible for the quantity (the contract's ``range``).  A column whose
  samples are mostly implausible has the wrong unit -- error, with the range it would
  have in the declared unit.  A few implausible or empty/non-numeric cells are dropouts:
  those samples are left out of the bag (the reader masks and counts them in
  ``samples_masked``) and listed in the import summary, never silently changed.

A log that is not at the bench's 10 Hz is resampled onto a 10 Hz grid (measured signals
linearly, commands held); rows more than 1 s apart are not bridged (the samples in
between are left out, i.e. masked).
"""
from __future__ import annotations

import csv
import hashlib
import re
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..model.config import EngineConfig, load_config, read_yaml, refuse_unknown
from ..model.contract import load_contract
from ..units import RPM_TO_RAD_S, ZERO_CELSIUS_K, c_to_k
from .bag import GAP_S, MAX_DURATION_S, MIN_SAMPLES, REQUIRED_SIGNALS, START_NS, write_bag

SCHEMA = "mgt_twin/csv-columns/1"

# quantity -> {unit: (scale, offset)} with SI = value * scale + offset
UNITS: dict[str, dict[str, tuple[float, float]]] = {
    "temperature": {"degC": (1.0, ZERO_CELSIUS_K), "K": (1.0, 0.0)},
    "pressure": {"Pa": (1.0, 0.0), "kPa": (1e3, 0.0), "bar": (1e5, 0.0), "mbar": (1e2, 0.0), "hPa": (1e2, 0.0)},
    "speed": {"rpm": (RPM_TO_RAD_S, 0.0), "krpm": (RPM_TO_RAD_S * 1e3, 0.0), "rad/s": (1.0, 0.0)},
    "mass_flow": {"kg/s": (1.0, 0.0), "g/s": (1e-3, 0.0), "kg/h": (1.0 / 3600.0, 0.0)},
    "power": {"W": (1.0, 0.0), "kW": (1e3, 0.0)},
    "bool": {"bool": (1.0, 0.0)},
    "time": {"s": (1.0, 0.0), "ms": (1e-3, 0.0), "min": (60.0, 0.0), "iso8601": (1.0, 0.0)},
}
ALIASES = {"°C": "degC", "degc": "degC", "c": "degC", "celsius": "degC", "k": "K", "kelvin": "K", "pa": "Pa",
           "kpa": "kPa", "bar": "bar", "mbar": "mbar", "hpa": "hPa", "rpm": "rpm", "1/min": "rpm", "krpm": "krpm",
           "rad/s": "rad/s", "kg/s": "kg/s", "g/s": "g/s", "kg/h": "kg/h", "w": "W", "kw": "kW", "s": "s",
           "ms": "ms", "min": "min", "bool": "bool", "iso8601": "iso8601"}
# quantity of each contract wire unit (the SI form the bag stores, before from_si)
KIND_OF_WIRE = {"degC": "temperature", "Pa": "pressure", "rad/s": "speed", "kg/s": "mass_flow", "W": "power"}
# plausible ranges of a MICRO-10 bench reading: the contract's ``range`` (msg_defs/topics.yaml,
# wire unit; the bag reader checks the same), in SI here -- a wrong unit lands outside by
# orders of magnitude, a degC <-> K swap on the cooler stations by 273 K
TOP_KEYS = ("schema", "delimiter", "decimal", "start_time", "time", "signals", "commands")
# a bench log is sampled between 1 Hz and 1 kHz: a time column in ms declared as s reads 0.01 Hz
RATE_HZ = (1.0, 1000.0)
# a run's largest reading must reach this (SI), else the unit is too small by a factor (rpm for krpm, g/s for kg/s)
MAX_AT_LEAST = {"shaft_speed": 1000.0, "air_mass_flow": 0.01, "n_ref": 1000.0}
COMMAND_KIND = {"n_ref": "speed", "tot_ref": "temperature", "fuel_mode": "bool", "fuel_open_loop": "mass_flow"}
MOSTLY_BAD = 0.5           # more than half of a column implausible or unreadable -> the column is wrong
HEADER_UNIT = re.compile(r"[\[(]\s*([^\])]+?)\s*[\])]\s*$")
TRUE = {"1", "true", "yes", "on", "closed", "closed_loop"}
FALSE = {"0", "false", "no", "off", "open", "open_loop"}


def _canon(unit) -> str | None:
    if unit is None:
        return None
    u = str(unit).strip()
    return ALIASES.get(u.lower(), ALIASES.get(u, u))


def _si_range(top, name: str) -> tuple[float, float]:
    """The contract's plausible range of a signal or command, in SI (K, Pa, rad/s, kg/s, W)."""
    lo, hi = top.plausible
    if top.unit == "degC":
        return float(c_to_k(lo)), float(c_to_k(hi))
    if top.unit == "rpm":
        return lo * RPM_TO_RAD_S, hi * RPM_TO_RAD_S
    return lo, hi


def _pretty_range(kind: str, unit: str, rng: tuple[float, float]) -> str:
    scale, off = UNITS[kind][unit]
    lo, hi = ((v - off) / scale for v in rng)
    return f"{lo:.4g}..{hi:.4g} {unit}"


class ColumnMap:
    """A parsed and checked column map (see ``config/csv_columns_example.yaml``)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise UserError(self.path, "(file)", "an existing column map YAML (see config/csv_columns_example.yaml)")
        doc = read_yaml(self.path, UserError) or {}
        if not isinstance(doc, dict):
            raise UserError(self.path, "(top level)", "a mapping with time, signals and commands")
        refuse_unknown(self.path, "", doc, TOP_KEYS)
        if doc.get("schema", SCHEMA) != SCHEMA:
            raise UserError(self.path, "schema", SCHEMA, doc.get("schema"))
        self.delimiter = doc.get("delimiter")
        self.decimal = str(doc.get("decimal", "."))
        self.start_time = doc.get("start_time")
        con = load_contract()
        t = doc.get("time")
        if not isinstance(t, dict):
            raise UserError(self.path, "time", "{column: NAME, unit: s|ms|min|iso8601}")
        self.time = self._entry("time", t, "time")
        sigs = doc.get("signals") or {}
        cmds = doc.get("commands") or {}
        if not isinstance(sigs, dict) or not isinstance(cmds, dict):
            raise UserError(self.path, "signals/commands", "mappings of contract name -> {column, unit}")
        refuse_unknown(self.path, "signals.", sigs, con.signals)
        refuse_unknown(self.path, "commands.", cmds, con.commands)
        self.signals: dict[str, dict] = {}
        self.not_measured: list[str] = []
        for name, sig in con.signals.items():
            if name not in sigs:
                raise UserError(self.path, f"signals.{name}", "a column for every contract signal, or "
                                "`not_measured` for one the bench does not log; add `{column: ..., unit: ...}`",
                                "missing")
            if sigs[name] == "not_measured" or (isinstance(sigs[name], dict) and sigs[name].get("not_measured")):
                if name in REQUIRED_SIGNALS:
                    raise UserError(self.path, f"signals.{name}", "a column: the twin needs fuel flow and inlet "
                                    "T and p to run", "not_measured")
                self.not_measured.append(name)
                continue
            kind = KIND_OF_WIRE[sig.unit]
            self.signals[name] = self._entry(f"signals.{name}", sigs[name], kind)
            if kind == "pressure":
                self.signals[name]["gauge"] = self._gauge(f"signals.{name}", sigs[name])
        if "shaft_speed" in self.not_measured and cmds.get("n_ref") in (None, "not_measured"):
            raise UserError(self.path, "commands.n_ref", "a speed reference column or value when shaft_speed is "
                            "not measured (the twin's IRB needs one of them)", "neither")
        self.commands: dict[str, dict] = {}
        for name, kind in COMMAND_KIND.items():
            if cmds.get(name) == "not_measured" and (name != "n_ref" or "shaft_speed" not in self.not_measured):
                continue       # read_bag fills it in (N_ref from the measured speed, open-loop fuel)
            if name not in cmds:
                raise UserError(self.path, f"commands.{name}", "a column or a constant `value` for every desk "
                                "command (n_ref, tot_ref, fuel_mode, fuel_open_loop)", "missing")
            self.commands[name] = self._entry(f"commands.{name}", cmds[name], kind, constant_ok=True)

    def _gauge(self, key: str, d: dict) -> dict | None:
        """A pressure must say whether it is absolute or gauge (then with the reference it is
        gauge to: a constant ``gauge_reference: {value, unit}`` or a ``{column, unit}``)."""
        ref = d.get("reference")
        if ref == "absolute":
            return None
        if ref != "gauge":
            raise UserError(self.path, f"{key}.reference", "absolute | gauge (a pressure must say which; gauge "
                            "needs gauge_reference: {value: ..., unit: ...} or {column: ..., unit: ...})", ref)
        g = d.get("gauge_reference")
        if not isinstance(g, dict):
            raise UserError(self.path, f"{key}.gauge_reference", "{value: ..., unit: ...} or {column: ..., unit: ...}"
                            " (the pressure the gauge reads against, e.g. the cell's barometer)", g)
        return self._entry(f"{key}.gauge_reference", g, "pressure", constant_ok=True)

    def _entry(self, key: str, d, kind: str, constant_ok: bool = False) -> dict:
        if not isinstance(d, dict):
            raise UserError(self.path, key, "{column: NAME, unit: UNIT}", d)
        keys = ["column", "unit", *(["value"] if constant_ok else [])]
        if kind == "pressure" and key.startswith("signals."):
            keys += ["reference", "gauge_reference"]      # absolute or gauge (with what it reads against)
        refuse_unknown(self.path, f"{key}.", d, keys)
        unit = _canon(d.get("unit")) if kind != "bool" else "bool"
        allowed = UNITS[kind]
        if unit is None:
            raise UserError(self.path, f"{key}.unit", f"a declared unit, one of {', '.join(allowed)} -- the CSV's "
                            "units must be stated in the map, they are never guessed", "not declared")
        if unit not in allowed:
            raise UserError(self.path, f"{key}.unit", f"a {kind.replace('_', ' ')} unit: {', '.join(allowed)}",
                            d.get("unit"))
        e = {"kind": kind, "unit": unit}
        if "column" in d:
            e["column"] = str(d["column"])
        elif constant_ok and "value" in d:
            e["value"] = d["value"]
        else:
            raise UserError(self.path, key, "a `column:` (CSV header)" + (" or a constant `value:`" if constant_ok
                                                                          else ""), "neither")
        return e


def _read_csv(path: Path, cmap: ColumnMap) -> tuple[list[str], list[list[str]]]:
    if not path.is_file():
        raise UserError(path, "(file)", "an existing CSV bench log; check the path")
    text = path.read_text(encoding="utf-8-sig", errors="replace")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if len(lines) < 2:
        raise UserError(path, "(content)", "a header row and at least one data row", f"{len(lines)} line(s)")
    delim = cmap.delimiter
    if not delim:
        try:
            delim = csv.Sniffer().sniff(lines[0], delimiters=",;\t|").delimiter
        except csv.Error:
            delim = ","
    rows = list(csv.reader(lines, delimiter=delim))
    header = [h.strip() for h in rows[0]]
    mapped = [e["column"] for e in (*cmap.signals.values(), *cmap.commands.values()) if "column" in e]
    mapped += [e["gauge"]["column"] for e in cmap.signals.values() if "column" in (e.get("gauge") or {})]
    if cmap.time.get("column"):
        mapped.append(cmap.time["column"])
    twice = sorted({c for c in mapped if header.count(c) > 1})
    if twice:          # which of the two would be the reading? refused, not guessed
        raise UserError(path, f"column {twice[0]!r}", "each mapped column named once in the header",
                        f"{header.count(twice[0])} columns of that name")
    return header, rows[1:]


def _column(path: Path, header: list[str], rows: list[list[str]], e: dict, key: str, cmap: ColumnMap):
    """(values as float with NaN for unreadable cells, count of unreadable) of one mapped column."""
    col = e["column"]
    if col not in header:
        near = [h for h in header if h.lower().startswith(col.lower()[:3])][:3]
        raise UserError(path, f"column {col!r}", f"a column of the CSV (map {cmap.path.name}: {key}); the header "
                        f"has {len(header)} columns" + (f", e.g. {near}" if near else ""), "not found")
    m = HEADER_UNIT.search(col)
    if m and e["kind"] != "bool":
        hu = _canon(m.group(1))
        if hu in UNITS[e["kind"]] and hu != e["unit"]:
            raise UserError(path, f"column {col!r}", f"the unit the map declares ({key}.unit: {e['unit']}); the "
                            f"header says {hu} -- fix the map or the header", hu)
    j = header.index(col)
    vals = np.full(len(rows), np.nan)
    bad = 0
    for i, r in enumerate(rows):
        cell = r[j].strip() if j < len(r) else ""
        if not cell:                       # empty cell: the logger had no value (a dropout, not text)
            continue
        if e["kind"] == "bool":
            c = cell.lower()
            if c in TRUE:
                vals[i] = 1.0
                continue
            if c in FALSE:
                vals[i] = 0.0
                continue
        if cmap.decimal != ".":
            cell = cell.replace(cmap.decimal, ".")
        try:
            vals[i] = float(cell)
        except ValueError:
            bad += 1
    return vals, bad


def _times(path: Path, header, rows, cmap: ColumnMap) -> tuple[np.ndarray, int]:
    """Row times in s from the first row, and the start stamp in ns."""
    e = cmap.time
    start_ns = START_NS
    if cmap.start_time:
        start_ns = _iso_ns(cmap.path, "start_time", str(cmap.start_time))
    if e["unit"] == "iso8601":
        col = e["column"]
        if col not in header:
            raise UserError(path, f"column {col!r}", f"the time column of the map ({cmap.path.name}: time)",
                            "not found")
        j = header.index(col)
        ns = np.array([_iso_ns(path, f"row {i + 2} {col!r}", r[j] if j < len(r) else "") for i, r in enumerate(rows)],
                      dtype=np.int64)
        start_ns = int(ns[0])
        t = (ns - ns[0]) / 1e9
    else:
        t, bad = _column(path, header, rows, e, "time", cmap)
        if bad or not np.isfinite(t).all():
            i = int(np.argmax(~np.isfinite(t)))
            raise UserError(path, f"column {e['column']!r}", "a number in every row of the time column",
                            f"row {i + 2}: {rows[i][header.index(e['column'])]!r}")
        t = (t - t[0]) * UNITS["time"][e["unit"]][0]
    d = np.diff(t)
    if (d <= 0).any():
        i = int(np.argmax(d <= 0))
        raise UserError(path, f"column {e['column']!r}", "time increasing from row to row; the log mixes runs or the "
                        "clock jumped -- split the file", f"row {i + 3}: {t[i + 1]:.3f} s after {t[i]:.3f} s")
    return t, start_ns


def _iso_ns(src, key: str, text: str) -> int:
    try:
        dt = datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise UserError(src, key, "an ISO 8601 time such as 2024-05-03T10:15:00.1Z", text) from None
    if dt.tzinfo is None:
        dt = dt.replace(tzinfo=timezone.utc)
    return int(round(dt.timestamp() * 1e6)) * 1000


def _resample(t: np.ndarray, x: np.ndarray, grid: np.ndarray, hold: bool) -> np.ndarray:
    """Values on the 10 Hz grid; NaN where the log has a hole (> GAP_S) or an invalid sample nearby."""
    ok = np.isfinite(x)
    if ok.sum() == 0:
        return np.full(len(grid), np.nan)
    tt, xx = t[ok], x[ok]
    k = np.clip(np.searchsorted(tt, grid, side="right") - 1, 0, len(tt) - 1)
    if hold:
        out = xx[k]
        out[grid < tt[0] - 1e-9] = np.nan
        return out
    out = np.interp(grid, tt, xx)
    nxt = np.clip(k + 1, 0, len(tt) - 1)
    span = tt[nxt] - tt[k]
    exact = np.abs(tt[k] - grid) < 1e-6
    out[(span > GAP_S + 1e-9) & ~exact] = np.nan
    out[(grid < tt[0] - 1e-6) | (grid > tt[-1] + 1e-6)] = np.nan
    return out


def _timing(csv_path: Path, t: np.ndarray, cmap, fs: float):
    """The log's time column against the twin's sample rate: a plausible rate and length,
    whether the rows sit on the 0.1 s grid, one row per sample there.  Returns (period,
    median row interval, on the grid, samples, each row's sample index)."""
    dt = 1.0 / fs
    med = float(np.median(np.diff(t))) if len(t) > 1 else dt
    tcol = f"column {cmap.time.get('column')!r}"
    if not RATE_HZ[0] <= 1.0 / med <= RATE_HZ[1]:
        raise UserError(csv_path, tcol, f"a bench log sampled at {RATE_HZ[0]:g}..{RATE_HZ[1]:g} Hz; check the time "
                        f"unit in {cmap.path.name} (time.unit: {cmap.time['unit']})",
                        f"one row every {med:.4g} s ({1.0 / med:.4g} Hz)")
    if t[-1] > MAX_DURATION_S:
        raise UserError(csv_path, tcol, f"a run shorter than {MAX_DURATION_S / 86400:g} days; check the time unit "
                        f"in {cmap.path.name} (time.unit: {cmap.time['unit']})", f"{t[-1]:.4g} s")
    on_grid = abs(med - dt) < 0.01 * dt and np.all(np.abs(t / dt - np.rint(t / dt)) < 0.25)
    n = int(round(t[-1] / dt)) + 1
    if n < MIN_SAMPLES:      # the bag would be refused by every command that reads it
        raise UserError(csv_path, f"column {cmap.time['column']!r}", f"a run of at least {MIN_SAMPLES} samples "
                        f"({MIN_SAMPLES * dt:g} s at {1.0 / dt:g} Hz) to set the twin's initial state", f"{n} sample(s)")
    idx = np.rint(t / dt).astype(np.int64)
    if on_grid and len(np.unique(idx)) != len(idx):
        i = int(np.argmax(np.diff(idx) == 0))
        raise UserError(csv_path, f"column {cmap.time['column']!r}", "one row per 0.1 s sample",
                        f"rows {i + 2} and {i + 3} fall on the same sample")
    return dt, med, on_grid, n, idx


def _gridder(t: np.ndarray, dt: float, n: int, idx: np.ndarray, on_grid: bool):
    """``to_grid(x, hold)``: a column on the twin's sample grid -- placed where the rows sit
    on it (``hold``: a missing sample holds the last value), else resampled."""
    grid = np.arange(n) * dt

    def to_grid(x: np.ndarray, hold: bool) -> np.ndarray:
        if on_grid:
            g = np.full(n, np.nan)
            g[idx] = x
            if hold:
                good = np.flatnonzero(np.isfinite(g))
                if len(good):
                    pos = np.clip(np.searchsorted(good, np.arange(n), side="right") - 1, 0, None)
                    g = g[good][pos]
            return g
        return _resample(t, x, grid, hold)
    return to_grid


def _signal(csv_path: Path, header, rows, cmap, con, name: str, e: dict, to_grid):
    """One measured column in SI on the grid (implausible cells left out and counted; a
    column mostly out of range, or never reaching what a run must, refused) and its summary."""
    raw, unreadable = _column(csv_path, header, rows, e, f"signals.{name}", cmap)
    scale, off = UNITS[e["kind"]][e["unit"]]
    si = raw * scale + off
    if e.get("gauge"):
        g = e["gauge"]
        gs, go = UNITS["pressure"][g["unit"]]
        if "value" in g:
            si = si + float(g["value"]) * gs + go
        else:
            gr, _ = _column(csv_path, header, rows, g, f"signals.{name}.gauge_reference", cmap)
            si = si + gr * gs + go
    lo, hi = _si_range(con.signals[name], name)
    finite = np.isfinite(si)
    empty = int((~finite).sum()) - unreadable
    implausible = finite & ((si < lo) | (si > hi))
    n_bad = int(implausible.sum()) + unreadable
    if finite.sum() == 0 or n_bad > MOSTLY_BAD * len(si):
        shown = raw[np.isfinite(raw)]
        got = f"{np.min(shown):.4g}..{np.max(shown):.4g} {e['unit']}" if len(shown) else "no number"
        raise UserError(csv_path, f"column {e['column']!r}", f"{name} values in "
                        f"{_pretty_range(e['kind'], e['unit'], (lo, hi))} (plausible for the MICRO-10); "
                        f"check the unit in {cmap.path.name} ({'signals.' + name}.unit: {e['unit']})", got)
    if name in MAX_AT_LEAST and np.nanmax(si) < MAX_AT_LEAST[name]:
        raise UserError(csv_path, f"column {e['column']!r}", f"{name} reaching at least "
                        f"{(MAX_AT_LEAST[name] - off) / scale:.4g} {e['unit']} somewhere in the run; check the "
                        f"unit in {cmap.path.name} "
                        f"(signals.{name}.unit: {e['unit']})", f"max {np.nanmax(raw):.4g} {e['unit']}")
    si[implausible] = np.nan
    g = to_grid(si, hold=False)
    return g, {"column": e["column"], "unit": e["unit"], "implausible": int(implausible.sum()),
               "unreadable": unreadable, "empty": empty, "samples_left_out": int((~np.isfinite(g)).sum())}


def _command_values(csv_path: Path, header, rows, cmap, name: str, e: dict, n_rows: int):
    """A command's raw values: a constant of the map (``value``) or a column; (values, unreadable cells)."""
    if "value" not in e:
        x, unreadable = _column(csv_path, header, rows, e, f"commands.{name}", cmap)
        if unreadable > MOSTLY_BAD * len(x):
            raise UserError(csv_path, f"column {e['column']!r}", f"numbers for the {name} command", "mostly text")
        return x, unreadable
    v = e["value"]
    if e["kind"] == "bool":
        sv = str(v).strip().lower()
        if sv not in TRUE | FALSE:
            raise UserError(cmap.path, f"commands.{name}.value", "true or false", v)
        return np.full(n_rows, 1.0 if sv in TRUE else 0.0), 0
    try:
        return np.full(n_rows, float(v)), 0
    except (TypeError, ValueError):
        raise UserError(cmap.path, f"commands.{name}.value", "a number", v) from None


def _command(csv_path: Path, header, rows, cmap, con, name: str, e: dict, n_rows: int, to_grid):
    """One command in SI on the grid, held between set points (a set point out of range is
    a spoilt cell: held like an empty one, and counted), and its summary (None for a constant)."""
    scale, off = UNITS[e["kind"]][e["unit"]]
    x, unreadable = _command_values(csv_path, header, rows, cmap, name, e, n_rows)
    si = x * scale + off
    # a switch reads true/false (or 1/0): any other number is a spoilt cell, held and counted
    implausible = np.isfinite(si) & (si != 0.0) & (si != 1.0) if e["kind"] == "bool" else np.zeros(len(si), bool)
    si[implausible] = np.nan
    if e["kind"] != "bool":
        lo, hi = _si_range(con.commands[name], name)
        fin = si[np.isfinite(si)]
        too_small = name in MAX_AT_LEAST and len(fin) and fin.max() < MAX_AT_LEAST[name]
        if len(fin) and (((fin < lo) | (fin > hi)).mean() > MOSTLY_BAD or too_small):
            lim = (MAX_AT_LEAST[name], hi) if too_small else (lo, hi)
            raise UserError(csv_path if "column" in e else cmap.path, f"commands.{name}",
                            f"values in {_pretty_range(e['kind'], e['unit'], lim)}; check the unit "
                            f"({e['unit']})", f"{(fin.min() - off) / scale:.4g}..{(fin.max() - off) / scale:.4g} "
                            f"{e['unit']}")
        implausible = np.isfinite(si) & ((si < lo) | (si > hi))
        si[implausible] = np.nan
    summary = None
    if "column" in e:
        summary = {"column": e["column"], "unit": e["unit"], "implausible": int(implausible.sum()),
                   "unreadable": unreadable,
                   "empty": int((~np.isfinite(si)).sum()) - unreadable - int(implausible.sum()),
                   "held": int((~np.isfinite(si)).sum())}
    g = to_grid(si, hold=True)
    if not np.isfinite(g).all():
        first = g[np.isfinite(g)]
        if not len(first):
            raise UserError(csv_path, f"commands.{name}", "at least one readable value", "none")
        g[~np.isfinite(g)] = first[0]          # before the first logged set point: hold it backwards
    if name == "n_ref":
        g = g / RPM_TO_RAD_S          # write_bag takes rpm
    return g, summary


COMMAND_KEYS = {"n_ref": "n_ref_rpm", "tot_ref": "tot_ref_k", "fuel_mode": "fuel_closed_loop",
                "fuel_open_loop": "fuel_open_loop_kg_s"}     # column map name -> write_bag's command key


def import_csv(csv_path: str | Path, columns: str | Path, out_dir: str | Path,
               cfg: EngineConfig | None = None, *, overwrite: bool = False) -> dict:
    """Convert a CSV bench log into a bag at ``out_dir``; returns the import summary (JSON-ready)."""
    cfg = cfg if cfg is not None else load_config()
    con = load_contract()
    csv_path = Path(csv_path)
    cmap = ColumnMap(columns)
    header, rows = _read_csv(csv_path, cmap)
    t, start_ns = _times(csv_path, header, rows, cmap)
    dt, med, on_grid, n, idx = _timing(csv_path, t, cmap, cfg["sensors.sample_rate_hz"])
    to_grid = _gridder(t, dt, n, idx, on_grid)
    measured: dict[str, np.ndarray] = {}
    summary_sig: dict[str, dict] = {}
    for name, e in cmap.signals.items():
        measured[name], summary_sig[name] = _signal(csv_path, header, rows, cmap, con, name, e, to_grid)
    commands: dict[str, np.ndarray] = {}
    summary_cmd: dict[str, dict] = {}
    for name, e in cmap.commands.items():
        commands[COMMAND_KEYS[name]], summary = _command(csv_path, header, rows, cmap, con, name, e, len(t), to_grid)
        if summary is not None:
            summary_cmd[name] = summary
    src = csv_path.read_bytes()
    meta = {"generator": "mgt_twin.io.csv_import.import_csv", "source_csv": csv_path.name,
            "source_sha256": hashlib.sha256(src).hexdigest(), "columns_map": cmap.path.name,
            "rows": len(rows), "resampled_from_hz": None if on_grid else round(1.0 / med, 4)}
    out = write_bag(out_dir, cfg, measured, commands, start_ns=start_ns, metadata=meta, omit_nan=True, overwrite=overwrite,
                    contract=con)
    return {"bag": str(out), "rows": len(rows), "samples": n, "duration_s": round(float((n - 1) * dt), 3),
            "resampled_from_hz": meta["resampled_from_hz"], "signals": summary_sig, "commands": summary_cmd,
            "not_measured": list(cmap.not_measured),
            "samples_left_out": int(sum(v["samples_left_out"] for v in summary_sig.values()))}
