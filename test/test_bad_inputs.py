"""Every bad input a clear error: bags, CSV logs, configs, arguments and output paths.

Each case runs the command line (:func:`mgt_twin.cli.main.main`, in-process for speed; a
representative handful through ``python -m mgt_twin.cli`` in a fresh interpreter) and
requires exit code 2, exactly ONE line on stderr starting ``error:`` that names the input,
no traceback, and no output left behind (the case's ``--out`` / ``--report`` / ``--plot``
paths do not exist afterwards).  The valid inputs at the end give the right result: a
50 Hz bag is averaged as an instrument would (the mean of its samples in each 0.1 s
period, every merged sample counted), identical duplicates are dropped and counted, header
stamps 0.35 s off the log time lose no message, the config at 5 Hz averages a 10 Hz bag
pairwise, and a sqlite3 rosbag2 bag reads like its MCAP twin.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, assert_cli_refused
from test_importcsv import MAP, write_csv

from mgt_twin.cli.main import main
from mgt_twin.io import bag as bagio
from mgt_twin.io.bag import BenchRecord, read_bag
from mgt_twin.model.contract import load_contract

N = 100                        # 10 s of the shipped clean hot start
T_NS = 100_000_000
CONFIG = ROOT / "config" / "micro10.yaml"


# ----------------------------------------------------------------------------- builders
@pytest.fixture(scope="module")
def base(cfg):
    """The first N samples of a shipped bag (data the bad-input builders start from)."""
    rec = read_bag(ROOT / "bags" / "hot_start_clean", cfg)
    cut = lambda d: {k: v[:N].copy() for k, v in d.items()}        # noqa: E731
    return BenchRecord(rec.source, rec.time[:N].copy(), cut(rec.signals), cut(rec.mask), cut(rec.commands),
                       [], rec.metadata, rec.start_ns)


def _streams(rec: BenchRecord):
    """[(topic, msg type, wire values)] of every contract topic."""
    con = load_contract()
    out = [(s.topic, s.msg_type, np.asarray(s.from_si(rec.signals[n]), float)) for n, s in con.signals.items()]
    c = rec.commands
    out += [(con.commands["n_ref"].topic, "std_msgs/msg/Float64", c["n_ref_rpm"]),
            (con.commands["tot_ref"].topic, "sensor_msgs/msg/Temperature", c["tot_ref_k"] - 273.15),
            (con.commands["fuel_mode"].topic, "std_msgs/msg/Bool", c["fuel_closed_loop"]),
            (con.commands["fuel_open_loop"].topic, "std_msgs/msg/Float64", c["fuel_open_loop_kg_s"])]
    return out


def raw_bag(path: Path, rec: BenchRecord, *, n=None, rate_hz=10.0, edit=None, storage="mcap", crcs=True):
    """A bag written message by message: ``edit(topic, k, stamp_ns, log_ns, value)`` returns a list of
    (stamp_ns, log_ns, value) to write for sample k (empty: leave it out)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    ts = bagio.typestore()
    n = len(rec.time) if n is None else n
    step = int(round(1e9 / rate_hz))
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = [(w.add_connection(t, m, typestore=ts), t, m, v) for t, m, v in _streams(rec)]
        for k in range(n):
            log = bagio.START_NS + k * step
            for c, topic, mtype, vals in conns:
                v = vals[min(k * step // T_NS, len(vals) - 1)]
                items = edit(topic, k, log, log, v) if edit else [(log, log, v)]
                for stamp, lg, val in items:
                    w.write(c, lg, bytes(ts.serialize_cdr(bagio._message(ts, mtype, val, stamp), mtype)))
    if storage == "mcap" and crcs:
        for f in path.glob("*.mcap"):
            bagio.add_crcs(f)
    return path


P2 = "/mgt/measured/compressor_outlet_pressure"
FUEL = "/mgt/measured/fuel_mass_flow"
TOT = "/mgt/measured/turbine_outlet_temperature"


def _on(topic, fn):
    """An edit touching one topic only."""
    return lambda t, k, s, lg, v: fn(k, s, lg, v) if t == topic else [(s, lg, v)]


def _flip_mid(p: Path) -> Path:
    f = next(p.glob("*.mcap"))
    d = bytearray(f.read_bytes())
    d[len(d) // 2] ^= 0x10
    f.write_bytes(bytes(d))
    return p


def _zstd_file(p: Path, base) -> Path:
    import zstandard
    src = raw_bag(p.parent / "src", base)
    out = p.parent / "run.mcap.zstd"
    out.write_bytes(zstandard.ZstdCompressor().compress(next(src.glob("*.mcap")).read_bytes()))
    return out


def _file_compressed_dir(p: Path, base) -> Path:
    raw_bag(p, base)
    f = next(p.glob("*.mcap"))
    f.rename(f.with_name(f.name + ".zstd"))
    meta = p / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    info = doc["rosbag2_bagfile_information"]
    info.update(compression_mode="file", compression_format="zstd", relative_file_paths=[f.name + ".zstd"])
    meta.write_text(yaml.safe_dump(doc))
    return p


def _missing_file_dir(p: Path, base) -> Path:
    raw_bag(p, base)
    next(p.glob("*.mcap")).unlink()
    return p


# name -> (builder(path, base) -> bag path, words the message must contain)
BAGS = {
    "missing path": (lambda p, b: p / "nope", ["nope", "existing"]),
    "truncated mcap": (lambda p, b: _truncate(raw_bag(p, b)), ["truncated"]),
    "flipped byte": (lambda p, b: _flip_mid(raw_bag(p, b)), ["CRC"]),
    "zero-length mcap": (lambda p, b: _touch(p.parent / "empty.mcap", b""), ["truncated or corrupt"]),
    "random bytes mcap": (lambda p, b: _touch(p.parent / "noise.mcap", bytes(range(256)) * 40), ["corrupt"]),
    "not a bag suffix": (lambda p, b: _touch(p.parent / "log.txt", b"x"), [".txt", ".mcap file"]),
    "empty directory": (lambda p, b: _mkdir(p), ["no .mcap file"]),
    "metadata lists a missing file": (_missing_file_dir, ["relative_file_paths", "incomplete"]),
    "zstd-compressed .mcap.zstd": (_zstd_file, ["not supported", "zstd -d"]),
    "rosbag2 file compression": (_file_compressed_dir, ["not supported", "zstd -d"]),
    "bare .db3 file": (lambda p, b: _bare_db3(p, b), ["sqlite3", "give the folder"]),
    "wrong message type": (lambda p, b: _wrong_type(p, b), [P2, "FluidPressure", "Float64"]),
    # a bench may lack an output (partial instrument sets), never an input the twin needs
    "missing input topic": (lambda p, b: raw_bag(p, b, edit=lambda t, k, s, lg, v: [] if t == FUEL else [(s, lg, v)]),
                            [FUEL, "missing"]),
    "NaN sample": (lambda p, b: raw_bag(p, b, edit=_on(P2, lambda k, s, lg, v: [(s, lg, np.nan if k == 30 else v)])),
                   [P2, "NaN", "t=3.0 s"]),
    "stamps go backwards at 5 s": (
        lambda p, b: raw_bag(p, b, edit=_on(P2, lambda k, s, lg, v: [(s - 300_000_000 if k == 51 else s, lg, v)])),
        [P2, "backwards", "t=5.000 s"]),
    "one sample": (lambda p, b: raw_bag(p, b, n=1), ["at least 10 samples", "1 sample"]),
    "two samples": (lambda p, b: raw_bag(p, b, n=2), ["at least 10 samples", "2 sample"]),
    "header stamps from 0": (
        lambda p, b: raw_bag(p, b, edit=lambda t, k, s, lg, v: [(s - bagio.START_NS, lg, v)]),
        ["header stamps within 10 s of the log time"]),
    "pressure in bar on a Pa topic": (lambda p, b: raw_bag(p, b, edit=_on(P2, lambda k, s, lg, v: [(s, lg, v / 1e5)])),
                                      [P2, "plausible", "Pa"]),
    "negative fuel": (lambda p, b: raw_bag(p, b, edit=_on(FUEL, lambda k, s, lg, v: [(s, lg, -v if k == 40 else v)])),
                      [FUEL, "plausible", "t=4.0 s"]),
    "fuel 1e30": (lambda p, b: raw_bag(p, b, edit=_on(FUEL, lambda k, s, lg, v: [(s, lg, 1e30 if k == 40 else v)])),
                  [FUEL, "plausible", "1e+30"]),
    "TOT in kelvin on a degC topic": (
        lambda p, b: raw_bag(p, b, edit=_on(TOT, lambda k, s, lg, v: [(s, lg, v + 1273.15)])), [TOT, "plausible"]),
    "conflicting duplicate stamp": (
        lambda p, b: raw_bag(p, b, edit=_on(P2, lambda k, s, lg, v: [(s, lg, v)] + ([(s, lg, 1.2 * v)] if k == 20 else []))),
        [P2, "one value per time stamp", "t=2.000 s"]),
    "5 Hz bag, 10 Hz config": (lambda p, b: raw_bag(p, b, rate_hz=5.0, n=50), ["up-sampling", "5 Hz"]),
}


def _truncate(p: Path) -> Path:
    f = next(p.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[:-300])
    return p


def _touch(p: Path, data: bytes) -> Path:
    p.write_bytes(data)
    return p


def _mkdir(p: Path) -> Path:
    p.mkdir()
    return p


def _bare_db3(p: Path, base) -> Path:
    raw_bag(p, base, storage="sqlite3")
    return next(p.glob("*.db3"))


def _wrong_type(p: Path, base) -> Path:
    from rosbags.rosbag2 import StoragePlugin, Writer
    ts = bagio.typestore()
    with Writer(p, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        for topic, mtype, vals in _streams(base):
            mtype = "std_msgs/msg/Float64" if topic == P2 else mtype
            c = w.add_connection(topic, mtype, typestore=ts)
            for k, v in enumerate(vals):
                t = bagio.START_NS + k * T_NS
                w.write(c, t, bytes(ts.serialize_cdr(bagio._message(ts, mtype, v, t), mtype)))
    return p


# ----------------------------------------------------------------------------- the check
def _one_line_error(capsys, argv, words=(), outputs=()):
    """``mgt-twin ARGV`` refuses with one line naming ``words`` and leaves none of ``outputs``."""
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:          # argparse refusals exit from the parser (same one line, code 2)
        rc = exc.code
    cap = capsys.readouterr()
    line = assert_cli_refused(rc, cap.err, cap.out, *words)
    for o in outputs:
        assert not Path(o).exists(), f"{o} left behind"
        assert not list(Path(o).parent.glob(f".{Path(o).name}.*")), f"temporary of {o} left behind"
    return line


@pytest.mark.parametrize("case", list(BAGS))
def test_bad_bag_compare(case, base, tmp_path, capsys):
    build, words = BAGS[case]
    bag = build(tmp_path / "bag", base)
    out, report = tmp_path / "res.json", tmp_path / "report"
    _one_line_error(capsys, ["compare", bag, "--out", out, "--report", report], words, [out, report])


@pytest.mark.parametrize("command", ["diagnose", "replay"])
@pytest.mark.parametrize("case", ["one sample", "two samples", "header stamps from 0", "fuel 1e30"])
def test_bad_bag_diagnose_and_replay(command, case, base, tmp_path, capsys):
    build, words = BAGS[case]
    bag = build(tmp_path / "bag", base)
    out = tmp_path / ("res.json" if command == "diagnose" else "result_bag")
    _one_line_error(capsys, [command, bag, "--out", out], words, [out])


# ----------------------------------------------------------------------------- CSV logs
def _map_edit(tmp_path, fn):
    doc = yaml.safe_load(MAP.read_text())
    fn(doc)
    p = tmp_path / "map.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


def _del(d, *path):
    for k in path[:-1]:
        d = d[k]
    d.pop(path[-1])


def _rename(d, section, old, new):
    d[section][new] = d[section].pop(old)


def _csv_time_scale(scale):
    def edit(cols, rows):
        for r in rows:
            r[0] = f"{float(r[0]) * scale:.9g}"
    return edit


def _csv_header(i, name):
    def edit(cols, rows):
        cols[i] = name
    return edit


def _csv_rows(fn):
    def edit(cols, rows):
        rows[:] = fn(rows)
    return edit


# name -> (map edit or None, csv edit or None, words)
CSVS = {
    "time in ms declared s": (None, _csv_time_scale(1000.0), ["0.01 Hz", "time.unit: s"]),
    "time in s declared ms": (lambda d: d["time"].update(unit="ms", column="time"), _csv_header(0, "time"),
                              ["1e+04 Hz", "time.unit: ms"]),
    "map top-level typo": (lambda d: d.__setitem__("delimeter", d.pop("delimiter")), None,
                           ["delimeter", "did you mean 'delimiter'"]),
    "map signal typo": (lambda d: _rename(d, "signals", "shaft_speed", "shaft_sped"), None,
                        ["signals.shaft_sped", "did you mean 'shaft_speed'"]),
    "map command typo fuel_mod": (lambda d: _rename(d, "commands", "fuel_mode", "fuel_mod"), None,
                                  ["commands.fuel_mod", "did you mean 'fuel_mode'"]),
    "map entry typo": (lambda d: d["signals"]["shaft_speed"].__setitem__("colum", "x"), None,
                       ["signals.shaft_speed.colum", "did you mean 'column'"]),
    "map missing signal": (lambda d: _del(d, "signals", "air_mass_flow"), None, ["signals.air_mass_flow", "missing"]),
    "map without a unit": (lambda d: _del(d, "signals", "shaft_speed", "unit"), None, ["shaft_speed.unit", "never guessed"]),
    "map with a wrong-kind unit": (lambda d: d["signals"]["shaft_speed"].update(unit="bar"), None,
                                   ["shaft_speed.unit", "speed unit"]),
    "map column not in CSV": (lambda d: d["signals"]["shaft_speed"].update(column="N_rotor"), None,
                              ["'N_rotor'", "not found"]),
    "header unit disagrees": (lambda d: d["signals"]["shaft_speed"].update(unit="rpm"), None, ["krpm", "header says"]),
    "pressure column in bar declared Pa": (lambda d: d["signals"]["compressor_outlet_pressure"].update(unit="Pa",
                                                                                                        column="p2 [bar]"),
                                           None, ["compressor_outlet_pressure", "header says"]),
    "time not increasing": (None, _csv_rows(lambda rows: rows[:10] + rows[9:]), ["time increasing"]),
    "header only": (None, _csv_rows(lambda rows: []), ["at least one data row"]),
    "text in the time column": (None, _csv_rows(lambda rows: [["x" if i == 0 else c for i, c in enumerate(r)]
                                                             if j == 5 else r for j, r in enumerate(rows)]),
                                ["number in every row", "row 7"]),
}


@pytest.mark.parametrize("case", list(CSVS))
def test_bad_csv(case, base, tmp_path, capsys):
    map_edit, csv_edit, words = CSVS[case]
    cmap = _map_edit(tmp_path, map_edit) if map_edit else MAP
    log = write_csv(tmp_path / "log.csv", base, MAP, edit=csv_edit)
    out = tmp_path / "bag"
    _one_line_error(capsys, ["import-csv", log, "--columns", cmap, "--out", out], words, [out])


def test_csv_missing_files(tmp_path, capsys):
    out = tmp_path / "bag"
    _one_line_error(capsys, ["import-csv", tmp_path / "nope.csv", "--columns", MAP, "--out", out], ["nope.csv"], [out])
    _one_line_error(capsys, ["import-csv", tmp_path / "nope.csv", "--columns", tmp_path / "m.yaml", "--out", out],
                    ["m.yaml"], [out])
    bad = tmp_path / "bad.yaml"
    bad.write_text("time: [unclosed\n")
    _one_line_error(capsys, ["import-csv", tmp_path / "nope.csv", "--columns", bad, "--out", out],
                    ["bad.yaml", "valid YAML"], [out])


# ----------------------------------------------------------------------------- engine config, scenarios
def _cfg_text(old, new, count=1):
    text = CONFIG.read_text()
    assert old in text
    return text.replace(old, new, count)


CONFIGS = {
    "key typo eta_desing": (lambda: _cfg_text("eta_design:", "eta_desing:"), ["eta_desing", "did you mean 'eta_design'"]),
    "section typo recuperatr": (lambda: _cfg_text("\nrecuperator:", "\nrecuperatr:"),
                                ["recuperatr", "did you mean 'recuperator'"]),
    "entry field typo vlaue": (lambda: _cfg_text("speed_rpm: {value:", "speed_rpm: {vlaue: 1, value:"),
                               ["design.speed_rpm.vlaue", "did you mean 'value'"]),
    "missing key": (lambda: _cfg_text("  speed_rpm: {value: 100000.0", "  speed_rpmX: {value: 100000.0"),
                    ["speed_rpmX"]),
    "negative value": (lambda: _cfg_text("speed_rpm: {value: 100000.0", "speed_rpm: {value: -1.0"),
                       ["design.speed_rpm", "> 0"]),
    "text value": (lambda: _cfg_text("speed_rpm: {value: 100000.0", "speed_rpm: {value: fast"),
                   ["design.speed_rpm", "a number"]),
    "bad source": (lambda: _cfg_text("speed_rpm: {value: 100000.0, unit: rpm, source: paper",
                                     "speed_rpm: {value: 100000.0, unit: rpm, source: guess"), ["source", "guess"]),
    "invalid YAML": (lambda: CONFIG.read_text() + "\n  : - [\n", ["valid YAML"]),
}


@pytest.mark.parametrize("case", list(CONFIGS))
def test_bad_engine_config(case, tmp_path, capsys):
    make, words = CONFIGS[case]
    p = ROOT / "config" / f".test_bad_{tmp_path.name}.yaml"     # beside the maps it names
    try:
        p.write_text(make())
        out = tmp_path / "run.csv"
        _one_line_error(capsys, ["simulate", "--scenario", "hot_start", "--config", p, "--out", out], words, [out])
    finally:
        p.unlink()


def _scenario(tmp_path, fn):
    doc = yaml.safe_load((ROOT / "config" / "scenarios" / "hot_start.yaml").read_text())
    fn(doc)
    p = tmp_path / "sc.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


SCENARIOS = {
    "top-level typo": (lambda d: d.__setitem__("duraton_s", 10.0), ["duraton_s", "did you mean 'duration_s'"]),
    "initial typo": (lambda d: d["initial"].__setitem__("speed_fac", 0.3), ["initial.speed_fac", "did you mean"]),
    "profile typo": (lambda d: d["profiles"].__setitem__("n_ref_frc", [[0, 1]]),
                     ["profiles.n_ref_frc", "did you mean 'n_ref_frac'"]),
    "fuel_mode typo": (lambda d: d.__setitem__("fuel_mode", "open_lop"), ["fuel_mode", "open_loop"]),
    "negative duration": (lambda d: d.__setitem__("duration_s", -5), ["duration_s", "> 0"]),
}


@pytest.mark.parametrize("case", list(SCENARIOS))
def test_bad_scenario(case, tmp_path, capsys):
    fn, words = SCENARIOS[case]
    out = tmp_path / "run.csv"
    _one_line_error(capsys, ["simulate", "--scenario", _scenario(tmp_path, fn), "--out", out], words, [out])


# ----------------------------------------------------------------------------- arguments
ARGS = {
    "steady --speed-rpm 0": (["steady", "--speed-rpm", "0"], ["--speed-rpm"]),
    "steady --speed-rpm -5": (["steady", "--speed-rpm", "-5"], ["--speed-rpm"]),
    "steady --speed-rpm nan": (["steady", "--speed-rpm", "nan"], ["--speed-rpm"]),
    "steady --speed-rpm 1e9": (["steady", "--speed-rpm", "1e9"], []),
    "steady --tot-c nan": (["steady", "--tot-c", "nan"], ["--tot-c"]),
    "steady --tot-c -300": (["steady", "--tot-c", "-300"], ["--tot-c"]),
    "unknown scenario": (["simulate", "--scenario", "cold_start", "--out", "{tmp}/x.csv"], ["cold_start", "hot_start"]),
    "unknown effect": (["compare", "bags/hot_start_clean", "--effect", "warp_drive"], ["warp_drive"]),
    "replay --rate 0": (["replay", "bags/hot_start_clean", "--rate", "0"], ["--rate"]),
    "replay --duration shorter than 10 samples": (["replay", "bags/hot_start_clean", "--duration", "0.3"],
                                                  ["--duration", "10 samples"]),
    "launch --clock-rate 0": (["launch", "--clock-rate", "0"], ["--clock-rate"]),
    "bench-record --seed -1": (["bench-record", "--scenario", "hot_start", "--out", "{tmp}/b", "--seed", "-1"],
                               ["--seed"]),
    "unknown command": (["frobnicate"], ["frobnicate"]),
}


@pytest.mark.parametrize("case", list(ARGS))
def test_bad_arguments(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    argv, words = ARGS[case]
    _one_line_error(capsys, [a.replace("{tmp}", str(tmp_path)) for a in argv], words,
                    [tmp_path / "x.csv", tmp_path / "b"])


# ----------------------------------------------------------------------------- output paths
def _blocker(tmp_path):
    f = tmp_path / "plain_file"
    f.write_text("not a folder")
    return f


def _full_dir(tmp_path):
    d = tmp_path / "full"
    d.mkdir(exist_ok=True)
    (d / "keep.txt").write_text("user data")
    return d


OUTPUTS = {
    "compare --out under a file": lambda t: (["compare", "bags/hot_start_clean", "--out", _blocker(t) / "r.json"],
                                             ["--out"]),
    "compare --report under a file": lambda t: (["compare", "bags/hot_start_clean", "--report", _blocker(t) / "rep"],
                                                ["--report"]),
    "diagnose --out under a file": lambda t: (["diagnose", "bags/hot_start_clean", "--out", _blocker(t) / "d.json"],
                                              ["--out"]),
    "simulate --out under a file": lambda t: (["simulate", "--scenario", "hot_start", "--out", _blocker(t) / "a.csv"],
                                              ["--out"]),
    "simulate --plot under a file": lambda t: (["simulate", "--scenario", "hot_start", "--out", t / "a.csv",
                                                "--plot", _blocker(t) / "a.png"], ["--plot"]),
    "simulate --out not .csv": lambda t: (["simulate", "--scenario", "hot_start", "--out", t / "a.txt"], [".csv"]),
    "bench-record --out under a file": lambda t: (["bench-record", "--scenario", "hot_start", "--out",
                                                   _blocker(t) / "bag"], ["--out"]),
    "bench-record --out non-empty folder": lambda t: (["bench-record", "--scenario", "hot_start", "--out",
                                                       _full_dir(t)], ["--force"]),
    "import-csv --out non-empty folder": lambda t: (["import-csv", write_csv(t / "log.csv", _BASE[0], MAP), "--columns",
                                                     MAP, "--out", _full_dir(t)], ["--force"]),
    "import-csv --out under a file": lambda t: (["import-csv", write_csv(t / "log.csv", _BASE[0], MAP), "--columns",
                                                 MAP, "--out", _blocker(t) / "bag"], ["--out"]),
    "replay --out under a file": lambda t: (["replay", "bags/hot_start_clean", "--out", _blocker(t) / "res"],
                                            ["--out"]),
}
_BASE: list = []


@pytest.mark.parametrize("case", list(OUTPUTS))
def test_bad_output_paths(case, base, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    _BASE[:] = [base]
    argv, words = OUTPUTS[case](tmp_path)
    outs = [Path(a) for a in argv if str(a).startswith(str(tmp_path)) and not str(a).endswith(("log.csv", "full"))]
    _one_line_error(capsys, argv, words, outs)
    full = tmp_path / "full"
    if full.exists():                           # a refused folder keeps what it held
        assert [p.name for p in full.iterdir()] == ["keep.txt"]
    if "--plot" in argv:                        # nothing written before the refusal: not even the CSV
        assert not (tmp_path / "a.csv").exists()


# ----------------------------------------------------------------------------- fresh interpreters
@pytest.mark.parametrize("case", ["flipped byte", "two samples", "pressure in bar on a Pa topic",
                                  "zstd-compressed .mcap.zstd"])
def test_subprocess_one_line(case, base, tmp_path):
    """The same through ``python -m mgt_twin.cli`` as a user runs it (no in-process state)."""
    build, words = BAGS[case]
    bag = build(tmp_path / "bag", base)
    out = tmp_path / "res.json"
    proc = subprocess.run([sys.executable, "-m", "mgt_twin.cli", "compare", str(bag), "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith("error:") and all(w in lines[0] for w in words), lines[0]
    assert not out.exists() and proc.stdout == ""


def test_subprocess_config_typo(tmp_path):
    p = ROOT / "config" / f".test_typo_{tmp_path.name}.yaml"
    try:
        p.write_text(_cfg_text("eta_design:", "eta_desing:"))
        proc = subprocess.run([sys.executable, "-m", "mgt_twin.cli", "steady", "--config", str(p)], cwd=ROOT,
                              capture_output=True, text=True, timeout=300)
    finally:
        p.unlink()
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "did you mean 'eta_design'" in lines[0], proc.stderr


# ----------------------------------------------------------------------------- valid inputs, right results
def _wire(rec, topic):
    con = load_contract()
    for n, s in con.signals.items():
        if s.topic == topic:
            return s.from_si(rec.signals[n])
    raise KeyError(topic)


def test_50_hz_bag_is_averaged_per_period(base, tmp_path, cfg):
    """Five samples per 0.1 s period at -2d, -d, 0, +d, +2d around the 10 Hz value: the instrument
    mean is the 10 Hz value; 4 of every 5 messages are merged, and counted."""
    def edit(topic, k, s, lg, v):
        j = k % 5 - 2                           # k = 5 * period + j + 2: samples centred on the grid point
        stamp = bagio.START_NS + (k // 5) * T_NS + j * 20_000_000
        val = v if topic.startswith("/mgt/cmd/") else v * (1 + 1e-3 * j)
        return [(stamp, stamp, val)] if stamp >= bagio.START_NS else []
    bag = raw_bag(tmp_path / "b50", base, n=5 * N, rate_hz=50.0, edit=edit)
    rec = read_bag(bag, cfg)
    ref = read_bag(raw_bag(tmp_path / "b10", base), cfg)
    assert rec.n == ref.n == N
    for name in ("compressor_outlet_pressure", "shaft_speed", "turbine_outlet_temperature"):
        inner = slice(1, N)                     # the first period holds 3 samples (none before t = 0)
        assert np.allclose(rec.signals[name][inner], ref.signals[name][inner], rtol=1e-12), name
    topic = load_contract().signals["compressor_outlet_pressure"].topic
    info = rec.resampling["topics"][topic]
    assert info["messages"] == 5 * N - 2 and info["samples_merged"] == info["messages"] - N
    assert rec.resampling["samples_merged"] == 20 * (5 * N - 2 - N)


def test_identical_duplicates_dropped_and_counted(base, tmp_path, cfg):
    bag = raw_bag(tmp_path / "d", base, edit=_on(P2, lambda k, s, lg, v: [(s, lg, v)] * (2 if k in (20, 70) else 1)))
    rec = read_bag(bag, cfg)
    ref = read_bag(raw_bag(tmp_path / "r", base), cfg)
    assert np.array_equal(rec.signals["compressor_outlet_pressure"], ref.signals["compressor_outlet_pressure"])
    assert rec.resampling["topics"][P2]["duplicates_dropped"] == 2 and rec.resampling["duplicates_dropped"] == 2


def test_header_stamps_off_the_log_time_lose_nothing(base, tmp_path, cfg):
    """Header stamps 0.35 s after the log time (on every stamped topic): no message collides."""
    bag = raw_bag(tmp_path / "o", base, edit=lambda t, k, s, lg, v: [(s + 350_000_000, lg, v)])
    rec = read_bag(bag, cfg)
    con = load_contract()
    for name, sig in con.signals.items():
        assert int(rec.mask[name].sum()) == N, name           # every message on its own sample
        assert rec.resampling["topics"][sig.topic]["samples_merged"] == 0
    assert rec.resampling["topics"][P2]["stamp_minus_log_time_s"] == pytest.approx(0.35)
    assert np.array_equal(_wire(rec, P2)[~np.isnan(_wire(rec, P2))],
                          load_contract().signals["compressor_outlet_pressure"].from_si(
                              base.signals["compressor_outlet_pressure"]))


def test_config_at_5_hz_averages_a_10_hz_bag(base, tmp_path, cfg):
    bag = raw_bag(tmp_path / "b", base)
    rec = read_bag(bag, cfg.replace(sensors__sample_rate_hz=5.0))
    assert rec.n == N // 2 + 1 and np.allclose(np.diff(rec.time), 0.2)
    p2 = base.signals["compressor_outlet_pressure"]
    got = rec.signals["compressor_outlet_pressure"]
    # period k of 0.2 s is [0.2 k - 0.1, 0.2 k + 0.1): the 10 Hz samples 2k - 1 and 2k
    assert got[0] == p2[0] and got[-1] == p2[-1]
    assert np.allclose(got[1:-1], 0.5 * (p2[1:-1:2] + p2[2::2]), rtol=1e-12)
    assert rec.resampling["topics"][P2]["samples_merged"] == N // 2 - 1


def test_sqlite3_bag_reads_like_the_mcap_one(base, tmp_path, cfg):
    a = read_bag(raw_bag(tmp_path / "s", base, storage="sqlite3"), cfg)
    b = read_bag(raw_bag(tmp_path / "m", base), cfg)
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name]), name
    assert a.integrity["files"][0]["storage"] == "sqlite3"


def test_valid_small_bag_compares(base, tmp_path, capsys):
    """The valid twin of the bad bags: exit 0, the counts in the JSON, every CRC checked."""
    out = tmp_path / "res.json"
    assert main(["compare", str(raw_bag(tmp_path / "ok", base)), "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    ov = res["overall"]
    assert ov["samples"] == N and ov["resampling"]["samples_merged"] == 0
    f = ov["bag_integrity"]["files"][0]
    assert f["chunk_crcs"] == f["chunks"] >= 1 and f["data_crc"] and f["summary_crc"]
    assert all(v["samples_merged"] == 0 and v["duplicates_dropped"] == 0 for v in res["signals"].values())
    capsys.readouterr()



def test_a_run_that_turns_nan_is_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """A state outside the model's domain (here: every state zeroed after initialisation,
    which divides by zero at the first step) sets S.NONFINITE in the compiled kernel;
    `simulate` then names the config, the scenario and the time, and leaves no CSV."""
    from mgt_twin.model import simulate as sim

    real = sim.initialise

    def zeroed(plant, sc, u0):
        real(plant, sc, u0)
        plant.x[:] = 0.0
    monkeypatch.setattr(sim, "initialise", zeroed)
    out = tmp_path / "run.csv"
    _one_line_error(capsys, ["simulate", "--scenario", "hot_start", "--out", out],
                    ["micro10.yaml", "scenario hot_start", "finite plant states", "t = 0.00 s"], [out])
