"""Fuzz of the engine config loader and the scenario loader: generated YAML trees.

Each case mutates a shipped file -- ``config/micro10.yaml`` or one of ``config/scenarios`` --
as a tree (keys dropped, renamed or added with typos and non-string names; values replaced by
wrong types, NaN / inf, negative, zero, huge and 400-digit numbers, nested garbage, raw YAML
tokens: python object tags, bad explicit tags, aliases, 5,000-deep nesting) and as a file
(Latin-1 or UTF-16 text, a BOM, a NUL byte, CRLF, truncation, an empty or non-mapping
document), then loads it.  The property:

* the loader raises a one-line :class:`~mgt_twin.errors.ConfigError` naming the file, the key
  and what was expected -- and the key it names is one that the file's own rules say is wrong
  (or, for a file that is not YAML / not UTF-8, the file or the line), or
* it loads, the file breaks none of the rules, and every value in the loaded config is the
  value the file says (nothing dropped, defaulted or coerced silently) and passes the rule of
  its key.

"The rules" are the loaders' documented schema, checked here independently of the code that
enforces them: ``SCHEMA`` / ``OPTIONAL`` / ``ENTRY_KEYS`` / ``INSTRUMENT_KEYS`` of
:mod:`mgt_twin.model.config` (forms pos, nonneg, frac, unit, int, real, choice, path; unknown
keys refused at every level) and the scenario format of :mod:`mgt_twin.model.scenario`.  A
file the rules reject must be refused; one they accept must load.
"""
from __future__ import annotations

import copy
import math
import re
import unicodedata
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from conftest import ROOT
from hypothesis import example, given
from hypothesis import strategies as st

import mgt_twin.effects  # noqa: F401 - registers the effect parser the config's effects: section needs
from fuzz.support import PROFILES, check_one_line, run, time_limit
from mgt_twin.effects.base import available
from mgt_twin.effects.instrument import fault_names
from mgt_twin.effects.parse import parse_effect
from mgt_twin.errors import ConfigError, UserError
from mgt_twin.model import config as C
from mgt_twin.model import scenario as S
from mgt_twin.model.contract import load_contract

CONFIG = ROOT / "config" / "micro10.yaml"
SCENARIO_FILES = sorted((ROOT / "config" / "scenarios").glob("*.yaml"))
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)       # the test's own reading (fast); the
YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)       # pure-Python one decides disagreements


# ----------------------------------------------------------------------------- the base trees
def _base_config() -> dict:
    """The shipped config with its map paths made absolute (the mutated copy lives in a temp folder)."""
    doc = yaml.safe_load(CONFIG.read_text())
    for key, form in C.SCHEMA.items():
        if form == "path":
            sec, name = key.split(".")
            doc[sec][name]["value"] = str((CONFIG.parent / doc[sec][name]["value"]).resolve())
    return doc


BASE_CONFIG = _base_config()
BASE_SCENARIOS = {p.stem: yaml.safe_load(p.read_text()) for p in SCENARIO_FILES}


def _paths(node, prefix=(), depth=4) -> list[tuple]:
    out = []
    if depth == 0:
        return out
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        out.append(prefix + (k,))
        out += _paths(v, prefix + (k,), depth - 1)
    return out


CONFIG_PATHS = _paths(BASE_CONFIG, depth=3)
SCENARIO_PATHS = sorted({p for doc in BASE_SCENARIOS.values() for p in _paths(doc, depth=4)}, key=repr)


# ----------------------------------------------------------------------------- generated values
@dataclass(frozen=True)
class Raw:
    """A value written into the YAML text verbatim (a tag, an alias, a token the dumper would quote)."""

    text: str


RAW_TOKENS = [
    "!!python/object/apply:os.system ['true']", "!!python/name:os.system", "!!python/object:collections.OrderedDict {}",
    "!!python/tuple [1, 2]", "!!python/bytes AAAA", "!custom 5", "!!float abc", "!!int 1.5", "!!int abc",
    "!!bool maybe", "!!timestamp soon", "!!binary '%%%'", "!!set {a, b}", "!!omap [a: 1]", "!!null x", "!!str 5",
    "!!float 1e400", "1.0e+400", "-1.0e+400", ".nan", ".NaN", ".inf", "-.Inf", "0x1F", "0o17", "017", "1_000.5",
    "190:20:30", "2024-01-01", "2024-01-01T00:00:00Z", "~", "Yes", "off", "<<", "=", "*undefined", "&anchor 5",
    "'unterminated", "[1, 2", "{a: 1", "|", ">", "? complex", "@reserved", "`reserved", '"\\x00"', '"\\ud800"',
    "0b101", "+.5", "1e3", "[[0, 1], [0]]", "[[0, .nan]]", "[[1, 0.5], [0, 0.5]]", "{<<: *undefined}",
]

NUMBERS = st.one_of(
    st.sampled_from([0, 0.0, -0.0, -1, 1, 0.5, 1.0, 1.5, 2, 3, 100000.0, 1e308, -1e308, 5e-324,
                     math.nan, math.inf, -math.inf]),
    st.floats(), st.integers(-10**6, 10**6),
    st.integers(19, 400).map(lambda k: 10**k), st.integers(19, 400).map(lambda k: -10**k))
KEYS = st.one_of(st.text(min_size=1, max_size=12), st.integers(-3, 3), st.none(), st.booleans(),
                 st.sampled_from(["value", "unit", "source", "note", "vlaue", "Value", "value ", "full_scal",
                                  "pct_readng", "tau", "kind", "speed_frac", "duraton_s", "profiles", "n_ref_frc"]))
SCALARS = st.one_of(NUMBERS, st.none(), st.booleans(), st.text(max_size=10), st.dates(), st.binary(max_size=4),
                    st.sampled_from([*C.SOURCES, "paper ", "Paper", "bounded", "entropy", "open_loop", "closed_loop",
                                     "hot", "steady"]))
GARBAGE = st.recursive(SCALARS, lambda ch: st.lists(ch, max_size=3) | st.dictionaries(KEYS, ch, max_size=3),
                       max_leaves=6)
DEEP = st.integers(2, 5000).flatmap(lambda d: st.sampled_from([Raw("[" * d + "]" * d), Raw("{a: " * d + "1" + "}" * d)]))
VALUES = st.one_of(NUMBERS, NUMBERS, GARBAGE, st.sampled_from(RAW_TOKENS).map(Raw), DEEP)
FILE_OPS = st.one_of(st.tuples(st.sampled_from(["latin-1", "utf-16", "bom", "crlf", "empty"])),
                     st.tuples(st.just("nul"), st.floats(0, 1)), st.tuples(st.just("truncate"), st.floats(0, 1)),
                     st.tuples(st.just("bytes"), st.binary(max_size=40)),
                     st.tuples(st.just("root"), GARBAGE))


def _near_miss(key) -> st.SearchStrategy:
    k = str(key)
    if len(k) < 2:
        return st.just(k + "x")
    return st.integers(0, len(k) - 1).flatmap(lambda i: st.sampled_from(
        [k[:i] + k[i + 1:], k[:i] + k[i + 1:i + 2] + k[i:i + 1] + k[i + 2:], k.upper(), k + " ", k[:i] + "_" + k[i:]]))


@st.composite
def mutations(draw, paths, max_ops=4):
    """A list of tree mutations: ("drop", path), ("set", path, value), ("add", path, key, value),
    ("rename", path, new_key) and file-level ("file", op...)."""
    ops = []
    for _ in range(draw(st.integers(1, max_ops))):
        kind = draw(st.sampled_from(["drop", "set", "set", "set", "add", "rename", "file"]))
        if kind == "file":
            ops.append(("file", *draw(FILE_OPS)))
            continue
        path = draw(st.sampled_from(paths))
        if kind == "drop":
            ops.append(("drop", path))
        elif kind == "set":
            ops.append(("set", path, draw(VALUES)))
        elif kind == "add":
            parent = path[:-1]
            ops.append(("add", parent, draw(st.one_of(KEYS, _near_miss(path[-1]))), draw(VALUES)))
        else:
            ops.append(("rename", path, draw(_near_miss(path[-1]))))
    return ops


# ----------------------------------------------------------------------------- building the file
def _container(doc, path):
    node = doc
    for k in path[:-1]:
        if isinstance(node, dict) and k in node:
            node = node[k]
        elif isinstance(node, list) and isinstance(k, int) and 0 <= k < len(node):
            node = node[k]
        else:
            return None
    return node if isinstance(node, (dict, list)) else None


def render(base: dict, muts: list) -> bytes:
    """The bytes of the mutated file (mutations on a path an earlier one removed are skipped)."""
    doc = copy.deepcopy(base)
    raws: dict[str, str] = {}

    def val(v):
        if isinstance(v, Raw):
            ph = f"@@RAW{len(raws)}@@"
            raws[ph] = v.text
            return ph
        return copy.deepcopy(v)

    file_ops = []
    for m in muts:
        if m[0] == "file":
            if m[1] == "root":
                doc = val(m[2])
            else:
                file_ops.append(m[1:])
            continue
        path = m[1]
        if m[0] == "add":
            node = doc
            for k in path:
                node = node.get(k) if isinstance(node, dict) else None
            if isinstance(node, dict):
                node[m[2]] = val(m[3])
            continue
        if not path:
            continue
        node = _container(doc, path)
        key = path[-1]
        if isinstance(node, dict):
            if key not in node:
                continue
        elif not (isinstance(node, list) and isinstance(key, int) and 0 <= key < len(node)):
            continue
        if m[0] == "drop":
            del node[key]
        elif m[0] == "set":
            node[key] = val(m[2])
        elif m[0] == "rename" and isinstance(node, dict):
            node[m[2]] = node.pop(key)
    text = yaml.dump(doc, Dumper=YAML_DUMPER, sort_keys=False, allow_unicode=True, width=10**6)
    for ph, raw in raws.items():
        text = text.replace(f"'{ph}'", raw).replace(ph, raw)
    data = text.encode()
    for op in file_ops:
        if op[0] == "latin-1":
            data = data + "# 15 \u00b0C, \u00b5s\n".encode("latin-1")     # a Latin-1 comment: not UTF-8
        elif op[0] == "utf-16":
            data = data.decode("utf-8", "replace").encode("utf-16")
        elif op[0] == "bom":
            data = b"\xef\xbb\xbf" + data
        elif op[0] == "crlf":
            data = data.replace(b"\n", b"\r\n")
        elif op[0] == "empty":
            data = b""
        elif op[0] == "nul":
            i = int(op[1] * len(data))
            data = data[:i] + b"\x00" + data[i:]
        elif op[0] == "truncate":
            data = data[:int(op[1] * len(data))]
        elif op[0] == "bytes":
            data = op[1]
    return data


def parse_expected(data: bytes):
    """What the file says, read by the test: (True, tree) or (False, why) for a file that is not
    YAML.  PyYAML reads the bytes, so YAML's own encoding rules apply (UTF-8, or UTF-16 with its
    byte-order mark; one leading byte-order mark dropped, any other one is content)."""
    try:
        return True, yaml.load(data, Loader=YAML_LOADER)
    except Exception as exc:            # noqa: BLE001 - any failure of the YAML reader
        return False, type(exc).__name__


def parse_pure(data: bytes):
    try:
        return True, yaml.safe_load(data)
    except Exception as exc:            # noqa: BLE001
        return False, type(exc).__name__


def _number(v) -> float | None:
    """A real number's float value, or None (bools, non-numbers, numbers no float can hold)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _yaml_level(field: str) -> bool:
    """An error about the file as a whole (not YAML, not UTF-8) rather than a key."""
    return field in ("(file)", "(yaml)") or re.fullmatch(r"line \d+", field) is not None


def _blames(field: str, paths) -> bool:
    """``field`` (an error's) is one of ``paths`` or lies on the way to / below one of them."""
    def norm(s):
        # a key's control characters are named as escapes in the one-line message
        s = "".join(repr(c)[1:-1] if unicodedata.category(c) in ("Cc", "Zl", "Zp") else c for c in str(s))
        return re.sub(r"\[(\d+)\]", r".\1", s)
    f = norm(field)
    for p in map(norm, paths):
        if f == p or f.startswith(p + ".") or p.startswith(f + "."):
            return True
    return False


# ----------------------------------------------------------------------------- the config's rules
def judge_refusal(exc: BaseException, path: Path, data: bytes, ok: bool, problems) -> str:
    """A refusal is one line naming the file; of a file that is not YAML at the file or line
    level; else naming one of the keys ``problems()`` (the test's own rules) finds wrong."""
    msg = check_one_line(exc, path, kind=ConfigError)
    if not ok:
        return "refused (not YAML)"
    if _yaml_level(exc.field):
        assert not parse_pure(data)[0], f"a YAML file refused as not YAML: {msg}"
        return "refused (not YAML)"
    bad, maybe = problems()
    assert _blames(exc.field, bad + maybe), f"names {exc.field!r}; the wrong keys are {bad + maybe}: {msg}"
    return "refused"


def value_ok(form: str, v, folder: Path) -> bool:
    if form.startswith("choice:"):
        return isinstance(v, str) and v in form.split(":", 1)[1].split("|")
    if form == "path":
        return isinstance(v, str) and "\x00" not in v and (folder / v).is_file()
    f = _number(v)
    if f is None:
        return False
    return {"real": True, "pos": f > 0, "nonneg": f >= 0, "frac": 0 < f <= 1, "unit": 0 <= f <= 1,
            "int": f >= 1 and f == int(f)}[form]


INSTRUMENT_FIELDS = (*C.INSTRUMENT_KEYS, "tau_s", "unit", "source", "note")


def config_problems(doc, folder: Path) -> tuple[list[str], list[str]]:
    """(keys the rules say are wrong, keys that may be wrong -- effect specs, judged by the effect library)."""
    if not isinstance(doc, dict):
        return ["(top level)"], []
    bad: list[str] = []
    maybe: list[str] = []
    known = [*C.SCHEMA, *C.OPTIONAL]
    sections = {k.split(".")[0] for k in known}
    bad += [str(k) for k in doc if k not in sections and k not in C.TOP_LEVEL]
    for sec in sections:
        if isinstance(doc.get(sec), dict):
            bad += [f"{sec}.{k}" for k in doc[sec] if not isinstance(k, str) or f"{sec}.{k}" not in known]
    for key, form in [*C.SCHEMA.items(), *C.OPTIONAL.items()]:
        sec, name = key.split(".")
        s = doc.get(sec)
        if not isinstance(s, dict) or name not in s:
            if key in C.SCHEMA:
                bad.append(key)
            continue
        e = s[name]
        if not isinstance(e, dict) or "value" not in e:
            bad.append(key)
            continue
        bad += [f"{key}.{f}" for f in e if f not in C.ENTRY_KEYS]
        if not isinstance(e.get("source"), str) or e.get("source") not in C.SOURCES:
            bad.append(f"{key}.source")
        if not value_ok(form, e["value"], folder):
            bad.append(key)
    cal = doc.get("calibration")
    if cal and not isinstance(cal, dict):
        bad.append("calibration")
    eff = doc.get("effects")
    if isinstance(eff, dict):
        for name, params in eff.items():
            if params is not None and not isinstance(params, dict):
                bad.append(f"effects.{name}")
        maybe.append("effects")
    elif isinstance(eff, list) and all(isinstance(x, str) for x in eff):
        for i, spec in enumerate(eff):
            try:
                parse_effect(spec)
            except UserError:
                bad.append(f"effects[{i}]")
    elif eff is not None:
        bad.append("effects")
    inst = doc.get("instruments")
    signals = load_contract().signals
    if isinstance(inst, dict):
        for name, d in inst.items():
            where = f"instruments.{name}"
            if name not in signals or not isinstance(d, dict):
                bad.append(where)
                continue
            bad += [f"{where}.{k}" for k in d if k not in INSTRUMENT_FIELDS]
            if "unit" in d and d["unit"] != signals[name].unit:       # full scale and floor are in the wire unit
                bad.append(f"{where}.unit")
            if not isinstance(d.get("source"), str) or d.get("source") not in C.SOURCES:
                bad.append(f"{where}.source")
            for k, form in C.INSTRUMENT_KEYS.items():
                f = _number(d.get(k, 0.0 if k != "full_scale" else None))
                if f is None or f < 0 or (form == "pos" and f <= 0):
                    bad.append(f"{where}.{k}")
            tau = d.get("tau_s")
            if tau is not None and (_number(tau) is None or _number(tau) < 0):
                bad.append(f"{where}.tau_s")
    elif inst is not None:
        bad.append("instruments")
    return bad, maybe


def check_loaded_config(cfg, doc, folder: Path) -> None:
    """Every value of the loaded config is the file's, and passes its key's rule."""
    for key, form in [*C.SCHEMA.items(), *C.OPTIONAL.items()]:
        sec, name = key.split(".")
        got = cfg.values[key]
        if key in C.OPTIONAL and name not in (doc.get(sec) or {}):
            assert got == C.OPTIONAL_DEFAULT[key], (key, got)
            continue
        want = doc[sec][name]["value"]
        assert value_ok(form, got, folder), f"{key}: loaded {got!r} breaks its rule {form}"
        if form.startswith("choice:") or form == "path":
            assert got == want, (key, got, want)
        else:
            assert type(got) is (int if form == "int" else float), (key, got)
            assert got == float(want), f"{key}: the file says {want!r}, the config holds {got!r}"
    inst = doc.get("instruments") or {}
    assert set(cfg.instruments) == set(inst), (set(cfg.instruments) ^ set(inst))
    for name, d in inst.items():
        i = cfg.instruments[name]
        for k in C.INSTRUMENT_KEYS:
            assert getattr(i, k) == float(d.get(k, 0.0)) and math.isfinite(getattr(i, k)), (name, k)
        assert i.tau_s == (None if d.get("tau_s") is None else float(d["tau_s"])), (name, "tau_s")
    for spec in cfg.effects:
        parse_effect(spec)
    assert isinstance(cfg.calibration, dict)


def check_config(muts, tmp: Path) -> str:
    data = render(BASE_CONFIG, muts)
    path = tmp / "engine.yaml"
    path.write_bytes(data)
    ok, doc = parse_expected(data)
    try:
        with time_limit(what="load_config"):
            cfg = C.load_config(path)
    except Exception as exc:            # noqa: BLE001 - the property: one line, the right key
        return judge_refusal(exc, path, data, ok, lambda: config_problems(doc, path.parent))
    assert ok, f"loaded a file that is not YAML ({doc})"
    bad, maybe = config_problems(doc, path.parent)
    assert not bad, f"loaded a file with wrong keys {bad}"
    check_loaded_config(cfg, doc, path.parent)
    return "loaded"


# ----------------------------------------------------------------------------- the scenario's rules
def _profile_problem(key: str, value) -> str | None:
    """"bad", "maybe" (numbers written as strings or bools, which numpy may read) or None (good)."""
    if not isinstance(value, list) or not value or not all(isinstance(p, list) and len(p) == 2 for p in value):
        return "bad"
    leaves = [x for p in value for x in p]
    nums = [_number(x) for x in leaves]
    if any(n is None for n in nums):
        coercible = all(n is not None or isinstance(x, (str, bytes, bool)) for n, x in zip(nums, leaves))
        return "maybe" if coercible else "bad"
    arr = np.asarray(nums).reshape(-1, 2)
    if np.any(np.diff(arr[:, 0]) < 0):
        return "bad"
    positive = key in ("t_in_k", "p_in_pa")          # an absolute temperature and pressure
    if np.any(arr[:, 1] <= 0) if positive else np.any(arr[:, 1] < 0):
        return "bad"
    return None


def scenario_problems(doc) -> tuple[list[str], list[str]]:
    if not isinstance(doc, dict):
        return ["(top level)"], []
    bad: list[str] = [str(k) for k in doc if k not in S.TOP_KEYS]
    maybe: list[str] = []
    bad += [k for k in ("name", "duration_s", "fuel_mode", "initial", "profiles") if k not in doc]
    if "duration_s" in doc and not (_number(doc["duration_s"]) is not None and _number(doc["duration_s"]) > 0):
        bad.append("duration_s")
    mode = doc.get("fuel_mode")
    if "fuel_mode" in doc and not (isinstance(mode, str) and mode in ("open_loop", "closed_loop")):
        bad.append("fuel_mode")
    init = doc.get("initial")
    if "initial" in doc:
        kind = init.get("kind") if isinstance(init, dict) else None
        if not isinstance(kind, str) or kind not in S.INITIAL_KINDS:
            bad.append("initial.kind")
        else:
            bad += [f"initial.{k}" for k in init if k not in S.INITIAL_KEYS[kind]]
            sf = _number(init.get("speed_frac"))
            if sf is None or not 0.2 <= sf <= 1.1:
                bad.append("initial.speed_frac")
            if kind == "hot":
                bad += [f"initial.{k}" for k in ("fuel_frac", "recuperator_wall_k")
                        if _number(init.get(k)) is None or not _number(init.get(k)) > 0]
    prof = doc.get("profiles")
    if "profiles" in doc:
        if not isinstance(prof, dict):
            bad.append("profiles")
        else:
            bad += [f"profiles.{k}" for k in prof if k not in S.PROFILE_KEYS]
            if "n_ref_frac" not in prof:
                bad.append("profiles.n_ref_frac")
            if mode != "closed_loop" and "fuel_frac" not in prof:
                bad.append("profiles.fuel_frac")
            for k, v in prof.items():
                if k in S.PROFILE_KEYS:
                    p = _profile_problem(k, v)
                    if p:
                        (bad if p == "bad" else maybe).append(f"profiles.{k}")
    return bad, maybe


def check_loaded_scenario(sc, doc) -> None:
    assert sc.duration_s == float(doc["duration_s"]) and math.isfinite(sc.duration_s) and sc.duration_s > 0
    assert sc.closed_loop == (doc["fuel_mode"] == "closed_loop")
    assert sc.initial == doc["initial"] and sc.name == str(doc["name"])
    for k in ("speed_frac", "fuel_frac", "recuperator_wall_k"):
        if k in sc.initial:
            assert math.isfinite(float(sc.initial[k])), k
    assert set(sc.profiles) == set(doc["profiles"])
    for k, arr in sc.profiles.items():
        assert arr.ndim == 2 and arr.shape[1] == 2 and np.all(np.isfinite(arr)) and np.all(np.diff(arr[:, 0]) >= 0), k
        assert np.array_equal(arr, np.asarray(doc["profiles"][k], dtype=float)), k


def check_scenario(name: str, muts, tmp: Path) -> str:
    data = render(BASE_SCENARIOS[name], muts)
    path = tmp / f"{name}.yaml"
    path.write_bytes(data)
    ok, doc = parse_expected(data)
    try:
        with time_limit(what="load_scenario"):
            sc = S.load_scenario(str(path))
    except Exception as exc:            # noqa: BLE001 - the property: one line, the right key
        return judge_refusal(exc, path, data, ok, lambda: scenario_problems(doc))
    assert ok, f"loaded a scenario that is not YAML ({doc})"
    bad, maybe = scenario_problems(doc)
    assert not bad, f"loaded a scenario with wrong keys {bad}"
    check_loaded_scenario(sc, doc)
    return "loaded"


# ----------------------------------------------------------------------------- effect specs
EFFECT_NAMES = st.sampled_from([*available(), *fault_names()[:12]])
EFFECT_SPECS = st.one_of(
    st.text(max_size=30),
    st.tuples(EFFECT_NAMES, st.lists(st.tuples(st.one_of(st.sampled_from(["scale", "efficiency", "flow", "value",
                                                                          "conductance_w_k", "eta_scale"]),
                                                         st.text(max_size=6)),
                                               st.one_of(NUMBERS.map(str), st.text(max_size=6))), max_size=3))
    .map(lambda t: t[0] + (":" + ",".join(f"{k}={v}" for k, v in t[1]) if t[1] else "")))
EFFECTS = st.one_of(st.lists(EFFECT_SPECS, max_size=3),
                    st.dictionaries(EFFECT_NAMES | st.text(max_size=8),
                                    st.none() | st.dictionaries(st.text(max_size=6), SCALARS, max_size=2) | SCALARS,
                                    max_size=2))
# an effects: section (the shipped config has none), plus up to two other mutations
WITH_EFFECTS = st.tuples(EFFECTS, mutations(CONFIG_PATHS, max_ops=2)).map(lambda t: [("add", (), "effects", t[0]), *t[1]])


# ----------------------------------------------------------------------------- the tests
OUTCOMES: dict[str, dict[str, int]] = {}


@PROFILES
def test_engine_config_trees(profile, tmp_path):
    seen = OUTCOMES.setdefault(f"config-{profile}", {})

    @given(muts=st.one_of(mutations(CONFIG_PATHS), WITH_EFFECTS))
    # found: a line break as a key broke the message in two; and the test's own rules on a
    # UTF-16 file (YAML) and on an instrument unit (must be the channel's wire unit)
    @example(muts=[("add", (), "\n", 0)])
    @example(muts=[("file", "utf-16")])
    @example(muts=[("set", ("instruments", "turbine_outlet_temperature", "unit"), 0)])
    def prop(muts):
        out = check_config(muts, tmp_path)
        seen[out] = seen.get(out, 0) + 1

    run(profile, prop)
    print(f"engine config: {seen}")
    assert seen.get("refused", 0) and seen.get("loaded", 0), seen     # the generator reaches both sides


@PROFILES
def test_scenario_trees(profile, tmp_path):
    seen = OUTCOMES.setdefault(f"scenario-{profile}", {})

    @given(name=st.sampled_from(sorted(BASE_SCENARIOS)), muts=mutations(SCENARIO_PATHS))
    # found: a carriage return as a key; a doubled byte-order mark in a UTF-16 file; a \u escape
    # of a lone surrogate, loaded by PyYAML's pure reader (libyaml refuses it)
    @example(name="diag_fuel_step", muts=[("file", "root", {"\r": None})])
    @example(name="diag_fuel_step", muts=[("file", "bom"), ("drop", ("description",)), ("file", "utf-16")])
    @example(name="diag_fuel_step", muts=[("set", ("description",), Raw('"\\ud800"'))])
    def prop(name, muts):
        out = check_scenario(name, muts, tmp_path)
        seen[out] = seen.get(out, 0) + 1

    run(profile, prop)
    print(f"scenarios: {seen}")
    assert seen.get("refused", 0) and seen.get("loaded", 0), seen


def test_unmutated_files_load(tmp_path):
    """The base trees themselves pass the rules and load (so every refusal above is a mutation's)."""
    assert check_config([], tmp_path) == "loaded"
    for name in BASE_SCENARIOS:
        assert check_scenario(name, [], tmp_path) == "loaded"
