"""Engine configuration: ``config/micro10.yaml`` loaded, validated and made typed.

Every engine number lives in the YAML with a one-line provenance; this module only knows
which keys must exist and what form each takes (the schema below), never their values.
A key the schema does not know (a section ``recuperatr``, a key ``eta_desing``, an entry
field ``vlaue``) is refused with the nearest valid key suggested: ignored, it would leave
the shipped value in use without a word.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError
from ..paths import default_config

SOURCES = ("paper", "assumed", "calibrated")
TOP_LEVEL = ("schema", "effects", "instruments", "calibration", "calibrated_from",   # besides the sections
             "healthy_baseline")
BASELINE_KEY = "healthy_baseline.file"      # in EngineConfig.extra: the learned healthy baseline, or None
ENTRY_KEYS = ("value", "unit", "source", "note")        # fields of one parameter

# key -> expected form.  pos: > 0; nonneg: >= 0; frac: in (0, 1]; unit: in [0, 1];
# int: positive integer; choice:a|b; path: a file relative to the config file.
SCHEMA: dict[str, str] = {
    "ambient.t_k": "pos", "ambient.p_pa": "pos",
    "reference.t_ref_k": "pos", "reference.p_ref_pa": "pos",
    "composition.air_n2": "unit", "composition.air_o2": "unit", "composition.air_ar": "unit",
    "composition.air_co2": "unit", "composition.fuel_ch4": "unit", "composition.fuel_c2h6": "unit",
    "composition.fuel_co2": "unit",
    "design.speed_rpm": "pos", "design.p_el_w": "pos", "design.eta_el": "frac",
    "design.exhaust_flow_kg_s": "pos", "design.recuperator_effectiveness": "frac",
    "compressor.map_file": "path", "compressor.pr_design": "pos", "compressor.flow_design_kg_s": "pos",
    "compressor.eta_design": "frac", "compressor.casing_heat_capacity_j_k": "pos",
    "compressor.g_turbine_to_compressor_w_k": "nonneg",
    "turbine.map_file": "path", "turbine.pr_design": "pos", "turbine.flow_design_kg_s": "pos",
    "turbine.eta_design": "frac", "turbine.tit_design_k": "pos", "turbine.casing_heat_capacity_j_k": "pos",
    "turbine.g_loss_w_k": "nonneg",
    "recuperator.model": "choice:paper|bounded", "recuperator.ua_w_k": "pos",
    "recuperator.ua_bounded_w_k": "pos", "recuperator.bounded_cells": "int",
    "recuperator.wall_heat_capacity_j_k": "pos", "recuperator.dp_cold_pa_per_kg_s": "nonneg",
    "recuperator.dp_hot_a_pa_per_kg2_s2": "nonneg", "recuperator.dp_hot_b_pa_per_kg_s": "nonneg",
    "combustor.heat_capacity_j_k": "pos", "combustor.eta_cc": "frac", "combustor.t_fuel_k": "pos",
    "combustor.dp_a": "nonneg", "combustor.dp_b": "nonneg",
    "pipes.compressor_recuperator_a": "nonneg", "pipes.compressor_recuperator_b": "nonneg",
    "pipes.recuperator_combustor_a": "nonneg", "pipes.recuperator_combustor_b": "nonneg",
    "pipes.turbine_recuperator_a": "nonneg", "pipes.turbine_recuperator_b": "nonneg",
    "pipes.exhaust_a": "nonneg", "pipes.exhaust_b": "nonneg",
    "shaft.inertia_kg_m2": "pos", "shaft.bearing_loss_nominal_w": "nonneg", "shaft.bearing_loss_exponent": "nonneg",
    "shaft.eta_generator": "frac", "shaft.eta_power_electronics": "frac",
    "shaft.overspeed_trip_rpm": "pos", "shaft.trip_cooldown_rpm": "pos",
    "irb.rate_hz": "pos", "irb.kp_w_per_rad_s": "nonneg", "irb.ki_w_per_rad": "nonneg",
    "irb.ramp_rpm_per_s": "pos", "irb.p_generate_max_w": "pos",
    "irb.p_motor_max_w": "nonneg", "irb.inertia_estimate_kg_m2": "nonneg",
    "fuel_controller.rate_hz": "pos", "fuel_controller.kp_kg_s_per_k": "nonneg",
    "fuel_controller.ki_kg_s2_per_k": "nonneg", "fuel_controller.mf_min_kg_s": "nonneg",
    "fuel_controller.mf_max_kg_s": "pos", "fuel_controller.tot_ref_design_k": "pos",
    "fuel_controller.fuel_nominal_kg_s": "pos",
    "sensors.sigma_per_accuracy": "nonneg", "sensors.sample_rate_hz": "pos",
    "sensors.temperature_accuracy": "nonneg", "sensors.temperature_accuracy_abs_k": "nonneg",
    "sensors.tot_accuracy_abs_k": "nonneg", "sensors.power_accuracy": "nonneg", "sensors.tot_accuracy": "nonneg",
    "sensors.pressure_accuracy": "nonneg", "sensors.speed_accuracy": "nonneg",
    "sensors.fuel_flow_accuracy": "nonneg", "sensors.air_flow_accuracy": "nonneg",
    "sensors.thermocouple_tau_s": "nonneg",
    "simulation.dt_s": "pos", "simulation.isentropic_method": "choice:paper|entropy",
    "simulation.matching_tolerance": "pos",
}

# Optional keys (default when absent): the compressor map's speed-line corrections and the
# recuperator UA's flow exponent.  The map file gives the shape of the speed lines; a real
# engine's lines bend differently, and one constant scaler cannot bend a line, so the
# calibration may fit a quadratic in (n - 1):
# PR-1, flow and efficiency of speed line n are multiplied by 1 + c1 (n - 1) + c2 (n - 1)^2.
OPTIONAL: dict[str, str] = {
    "compressor.speed_pr_c1": "real", "compressor.speed_pr_c2": "real",
    "compressor.speed_flow_c1": "real", "compressor.speed_flow_c2": "real",
    "compressor.speed_eta_c1": "real", "compressor.speed_eta_c2": "real",
    # recuperator UA x (m_gas / design exhaust flow)^n: film coefficients rising with flow
    "recuperator.ua_flow_exponent": "real",
}
OPTIONAL_DEFAULT: dict[str, Any] = {k: 0.0 for k in OPTIONAL}

_EXPECT = {
    "real": "a finite number",
    "pos": "a number > 0", "nonneg": "a number >= 0", "frac": "a number in (0, 1]",
    "unit": "a number in [0, 1]", "int": "a positive integer", "path": "a path to an existing file",
}


@dataclass(frozen=True)
class Instrument:
    """One bench channel's declared instrument (``instruments:`` section of the config).

    Accuracy of a reading x (wire unit, e.g. degC, Pa, kg/s):
    ``max(pct_reading/100 |x| + pct_full_scale/100 full_scale, floor)``.  Table 2 states
    pressures as 0.2 % of full scale, fuel flow as 1 % of reading + 0.5 % of full scale and
    the thermocouple classes as "x degC or y %, the larger" (the ``floor``); a %-of-full-scale
    term makes the band *wider in relative terms at part load*, which is why the bands and
    the fit weights must come from here rather than from a fixed percentage of reading.
    ``tau_s``: first-order lag of the instrument (None: the thermocouple lag
    ``sensors.thermocouple_tau_s`` if the contract says ``lag``, else none).
    """

    name: str
    full_scale: float
    pct_reading: float
    pct_full_scale: float
    floor: float
    tau_s: float | None
    note: str = ""

    def accuracy(self, reading):
        import numpy as np
        acc = self.pct_reading / 100.0 * np.abs(reading) + self.pct_full_scale / 100.0 * self.full_scale
        return np.maximum(acc, self.floor)

    def describe(self) -> str:
        parts = []
        if self.pct_reading:
            parts.append(f"{self.pct_reading:g} % of reading")
        if self.pct_full_scale:
            parts.append(f"{self.pct_full_scale:g} % of {self.full_scale:g} full scale")
        out = " + ".join(parts) or "0"
        if self.floor:
            out += f", at least {self.floor:g}"
        return out


INSTRUMENT_KEYS = {"full_scale": "pos", "pct_reading": "nonneg", "pct_full_scale": "nonneg",
                   "floor": "nonneg"}
INSTRUMENT_FIELDS = (*INSTRUMENT_KEYS, "tau_s", "unit", "source", "note")   # every key an instrument may have


# The effect library (mgt_twin.effects) sits above the model: its effects are written
# against the model's channels (model/layout.py).  So the model does not import it; the
# library registers its spec parser here when it is imported (every command, node and
# study that runs a config with effects imports it), and a config that names effects
# before that is refused loudly -- never run without them.
_EFFECT_PARSER: list = []


def set_effect_parser(parse) -> None:
    """Called by :mod:`mgt_twin.effects` on import: ``parse(spec) -> Effect``."""
    _EFFECT_PARSER[:] = [parse]


def effect_parser(source: object):
    """The registered effect-spec parser, or a one-line error naming ``source``."""
    if not _EFFECT_PARSER:
        raise ConfigError(source, "effects", "the effect library loaded (import mgt_twin.effects) before effects "
                          "are read", "not loaded")
    return _EFFECT_PARSER[0]


@dataclass
class EngineConfig:
    """Validated engine parameters: ``cfg["compressor.pr_design"]`` -> float (or str).

    ``instruments``: the declared bench instruments by contract signal name (may be empty:
    then the legacy ``sensors.*_accuracy`` figures apply as a percentage of reading).
    ``calibration``: the raw ``calibration:`` section (parameters ``mgt-twin calibrate``
    may fit), validated by :mod:`mgt_twin.studies.calibration`.
    """

    path: Path
    values: dict[str, Any]
    provenance: dict[str, str]
    # effects the twin runs with (the optional ``effects:`` section; specs as on the command
    # line, ``name:key=value,...`` or ``CHANNEL.FORM:key=value``): every Plant built from this
    # config applies the plant effects, compare and the synthetic bench the instrument faults
    effects: tuple[str, ...] = ()
    instruments: dict[str, Instrument] = field(default_factory=dict)
    calibration: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)     # map shape corrections etc. (see maps)

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def file(self, key: str) -> Path:
        """A ``path`` parameter resolved relative to the config file."""
        return (self.path.parent / self.values[key]).resolve()

    def replace(self, **changes: Any) -> "EngineConfig":
        """Copy with some values changed (keys with dots given as ``section__key``)."""
        vals = dict(self.values)
        for k, v in changes.items():
            key = k.replace("__", ".")
            if key not in vals:
                raise KeyError(key)
            vals[key] = v
        return EngineConfig(self.path, vals, dict(self.provenance), effects=self.effects,
                            instruments=dict(self.instruments), calibration=dict(self.calibration),
                            extra=dict(self.extra))

    def with_effects(self, specs) -> "EngineConfig":
        """Copy with effects (``--effect`` specs) added to the config's own (validated)."""
        specs = tuple(specs or ())
        for spec in specs:
            effect_parser(self.path)(spec)
        return EngineConfig(self.path, dict(self.values), dict(self.provenance), effects=self.effects + specs,
                            instruments=dict(self.instruments), calibration=dict(self.calibration),
                            extra=dict(self.extra))

    def write_with_effects(self, directory: str | Path) -> Path:
        """This config as a YAML file in ``directory`` with its effects in the ``effects:``
        section and its file paths made absolute -- for processes that read a config file
        (the ROS nodes of ``replay``)."""
        doc = yaml.safe_load(self.path.read_text())
        for key, form in SCHEMA.items():
            if form == "path":
                section, name = key.split(".")
                doc[section][name]["value"] = str(self.file(key))
        if self.extra.get(BASELINE_KEY):
            doc["healthy_baseline"]["file"] = self.extra[BASELINE_KEY]
        doc["effects"] = list(self.effects)
        out = Path(directory) / f"{self.path.stem}_with_effects.yaml"
        out.write_text(yaml.safe_dump(doc, sort_keys=False))
        return out


def nearest(word: object, valid) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``valid`` to a mistyped key (difflib), or ``""``."""
    import difflib
    near = difflib.get_close_matches(str(word), [str(v) for v in valid], n=1, cutoff=0.6)
    return f"; did you mean {near[0]!r}?" if near else ""


def refuse_unknown(source: object, where: str, keys, valid, cls: type | None = None) -> None:
    """Raise ``cls`` (default :class:`ConfigError`) for the first key of ``keys`` not in ``valid``.

    A typo key (``eta_desing``) would otherwise be ignored silently and its default used;
    the message names the key, lists what is allowed and suggests the nearest valid one.
    """
    valid = list(valid)
    for k in keys:
        if k not in valid:
            shown = ", ".join(map(str, valid)) if len(valid) <= 12 else ", ".join(map(str, valid[:12])) + ", ..."
            raise (cls or ConfigError)(source, f"{where}{k}" if where else str(k),
                                       f"a known key ({shown}){nearest(k, valid)}", "unknown key")


def read_yaml(path: Path, cls: type = ConfigError) -> Any:
    """The YAML document of the file ``path``, or a one-line ``cls`` error naming the file.

    Read as bytes, so YAML's own encoding rules apply (UTF-8, or UTF-16 with a byte-order
    mark).  Refused: an unreadable file; text that is not UTF-8 or holds control characters
    (a Latin-1 export, a NUL byte); invalid YAML (with its line); a value its explicit tag
    cannot convert (``!!float abc`` -- PyYAML raises ValueError, KeyError or AttributeError for
    those, not a YAMLError); nesting deeper than the parser's recursion allows.
    """
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise cls(path, "(file)", "a readable file", type(exc).__name__) from None
    try:
        doc = yaml.safe_load(data)
    except yaml.reader.ReaderError as exc:
        c = exc.character
        raise cls(path, "(file)", "UTF-8 text (or UTF-16 with a byte-order mark) without control characters",
                  f"{f'byte 0x{c:02x}' if isinstance(c, int) else repr(c)} at position {exc.position}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise cls(path, f"line {mark.line + 1}" if mark else "(file)", "valid YAML"
                  + (f" ({' '.join(str(exc.problem).split())})" if exc.problem else "")) from None
    except yaml.YAMLError:
        raise cls(path, "(file)", "valid YAML") from None
    except RecursionError:
        raise cls(path, "(file)", "valid YAML nested at most a few hundred levels deep", "deeper") from None
    except (ValueError, TypeError, KeyError, AttributeError, OverflowError) as exc:
        raise cls(path, "(file)", "valid YAML: a value its explicit tag (!!float, !!int, !!bool, !!timestamp, ...) "
                  "can convert", type(exc).__name__) from None
    bad = _lone_surrogate(doc)
    if bad is not None:
        raise cls(path, "(file)", "valid YAML: a \\u escape names a lone surrogate (U+D800..U+DFFF), which is no "
                  "character (PyYAML's pure reader lets it through, libyaml and the YAML spec do not)", bad)
    return doc


def _lone_surrogate(doc: Any) -> str | None:
    """The first string (key or value) of a loaded tree that holds a lone surrogate, escaped;
    None if there is none.  Iterative, and each container once (an alias can make a tree
    refer to itself)."""
    stack, seen = [doc], set()
    while stack:
        node = stack.pop()
        if isinstance(node, str):
            if any("\ud800" <= ch <= "\udfff" for ch in node):
                return node.encode("unicode_escape").decode("ascii")
        elif isinstance(node, (dict, list, tuple, set)) and id(node) not in seen:
            seen.add(id(node))
            stack.extend([*node.keys(), *node.values()] if isinstance(node, dict) else node)
    return None


def real(v: Any) -> float | None:
    """``float(v)`` of a real number (not a bool) that a float holds finitely, else None
    (a 400-digit integer, NaN and inf included)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _check(path: Path, key: str, form: str, entry: Any) -> Any:
    if not isinstance(entry, dict) or "value" not in entry:
        raise ConfigError(path, key, "a mapping {value, unit, source, note}", entry)
    refuse_unknown(path, f"{key}.", entry, ENTRY_KEYS)
    src = entry.get("source")
    if src not in SOURCES:
        raise ConfigError(path, f"{key}.source", "one of " + "|".join(SOURCES), src)
    v = entry["value"]
    if form.startswith("choice:"):
        options = form.split(":", 1)[1].split("|")
        if v not in options:
            raise ConfigError(path, key, "one of " + "|".join(options), v)
        return v
    if form == "path":
        if not isinstance(v, str) or not (path.parent / v).is_file():
            raise ConfigError(path, key, _EXPECT[form] + " (relative to the config file)", v)
        return v
    f = real(v)
    if f is None:
        raise ConfigError(path, key, _EXPECT[form], v)
    v = f
    ok = {"real": True, "pos": v > 0, "nonneg": v >= 0, "frac": 0 < v <= 1, "unit": 0 <= v <= 1,
          "int": v >= 1 and v == int(v)}[form]
    if not ok:
        raise ConfigError(path, key, _EXPECT[form], entry["value"])
    return int(v) if form == "int" else v


def load_config(path: str | Path | None = None) -> EngineConfig:
    """Load and validate an engine config; raises :class:`ConfigError` (one line) on any fault."""
    path = Path(path) if path is not None else default_config()
    if not path.is_file():
        raise ConfigError(path, "(file)", "an existing engine config YAML file")
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise ConfigError(path, "(top level)", "a mapping of sections")
    # unknown sections and keys are typos (a misspelt key would leave the shipped value in use)
    known = [*SCHEMA, *OPTIONAL]
    sections = dict.fromkeys(k.split(".")[0] for k in known)
    refuse_unknown(path, "", doc, [*sections, *TOP_LEVEL])
    for sec in sections:
        if isinstance(doc.get(sec), dict):
            refuse_unknown(path, f"{sec}.", doc[sec], [k.split(".")[1] for k in known if k.startswith(sec + ".")])
    values: dict[str, Any] = {}
    prov: dict[str, str] = {}
    for key, form in SCHEMA.items():
        section, name = key.split(".")
        sec = doc.get(section)
        if not isinstance(sec, dict) or name not in sec:
            raise ConfigError(path, key, "a parameter here (missing)")
        values[key] = _check(path, key, form, sec[name])
        prov[key] = f"{sec[name].get('source')}: {sec[name].get('note', '')}"
    extra: dict[str, Any] = {}
    for key, form in OPTIONAL.items():
        section, name = key.split(".")
        sec = doc.get(section)
        if isinstance(sec, dict) and name in sec:
            extra[key] = _check(path, key, form, sec[name])
            prov[key] = f"{sec[name].get('source')}: {sec[name].get('note', '')}"
        else:
            extra[key] = OPTIONAL_DEFAULT[key]
    values.update(extra)
    cal = doc.get("calibration") or {}
    if not isinstance(cal, dict):
        raise ConfigError(path, "calibration", "a mapping of parameter name -> {target, lower, upper, prior, note}",
                          type(cal).__name__)
    extra[BASELINE_KEY] = _baseline_section(path, doc.get("healthy_baseline"))
    return EngineConfig(path.resolve(), values, prov, effects=_effects_section(path, doc.get("effects")),
                        instruments=_instruments(path, doc.get("instruments")), calibration=cal, extra=extra)


def _baseline_section(path: Path, sec: Any) -> str | None:
    """The optional ``healthy_baseline:`` section ``{file, source, note}`` that ``mgt-twin
    calibrate`` writes: the file of the learned healthy baseline (relative to the config),
    which ``diagnose`` then judges runs against (:mod:`mgt_twin.studies.baseline`)."""
    if sec is None:
        return None
    if not isinstance(sec, dict) or not isinstance(sec.get("file"), str):
        raise ConfigError(path, "healthy_baseline", "a mapping {file: BASELINE.json, source, note}", sec)
    refuse_unknown(path, "healthy_baseline.", sec, ["file", "source", "note"])
    f = (path.parent / sec["file"]).resolve()
    if not f.is_file():
        raise ConfigError(path, "healthy_baseline.file", "an existing healthy-baseline file", sec["file"])
    return str(f)


def _effects_section(path: Path, sec: Any) -> tuple[str, ...]:
    """The optional ``effects:`` section: a list of specs (``name:key=value,...``) or a mapping
    ``name: {key: value}``; each one is validated like ``--effect``."""
    if sec is None:
        return ()
    if isinstance(sec, dict):
        specs = []
        for name, params in sec.items():
            if params is not None and not isinstance(params, dict):
                raise ConfigError(path, f"effects.{name}", "a mapping of parameter: value", params)
            specs.append(str(name) + (":" + ",".join(f"{k}={v}" for k, v in params.items()) if params else ""))
    elif isinstance(sec, list) and all(isinstance(x, str) for x in sec):
        specs = list(sec)
    else:
        raise ConfigError(path, "effects", "a list of effect specs (name:key=value,...) or a mapping name: {key: value}",
                          sec)
    from ..errors import UserError
    parse_effect = effect_parser(path)
    for i, spec in enumerate(specs):
        try:
            parse_effect(spec)
        except UserError as exc:
            raise ConfigError(path, f"effects[{i}]", f"a valid effect ({exc})", spec) from None
    return tuple(specs)



def _instruments(path: Path, sec: Any) -> dict[str, Instrument]:
    """The ``instruments:`` section: signal name -> Instrument.

    Names are contract signals (``msg_defs/topics.yaml``) and keys those of
    ``INSTRUMENT_FIELDS``: a misspelt one would leave the legacy accuracy, or a zero term, in
    use without a word.  ``unit``, when given, is the channel's wire unit -- the unit the
    full scale and floor are in (a full scale declared in kPa on a Pa channel would shrink
    the band a thousandfold)."""
    if sec is None:
        return {}
    if not isinstance(sec, dict):
        raise ConfigError(path, "instruments", "a mapping of contract signal name -> instrument", type(sec).__name__)
    from .contract import load_contract
    signals = load_contract().signals
    refuse_unknown(path, "instruments.", sec, signals)
    out = {}
    for name, d in sec.items():
        if not isinstance(d, dict):
            raise ConfigError(path, f"instruments.{name}", "a mapping {full_scale, pct_reading, pct_full_scale, "
                              "floor, tau_s, unit, source, note}", d)
        refuse_unknown(path, f"instruments.{name}.", d, INSTRUMENT_FIELDS)
        if "unit" in d and d["unit"] != signals[name].unit:
            raise ConfigError(path, f"instruments.{name}.unit", f"{signals[name].unit} (the channel's wire unit, "
                              "msg_defs/topics.yaml: full_scale and floor are in it)", d["unit"])
        if d.get("source") not in SOURCES:
            raise ConfigError(path, f"instruments.{name}.source", "one of " + "|".join(SOURCES), d.get("source"))
        vals = {}
        for k, form in INSTRUMENT_KEYS.items():
            v = d.get(k, 0.0 if k != "full_scale" else None)
            f = real(v)
            if f is None or (form == "pos" and f <= 0) or f < 0:
                raise ConfigError(path, f"instruments.{name}.{k}", _EXPECT[form], v)
            vals[k] = f
        tau = d.get("tau_s")
        if tau is not None and (real(tau) is None or real(tau) < 0):
            raise ConfigError(path, f"instruments.{name}.tau_s", "a finite number >= 0 (s) or absent", tau)
        out[name] = Instrument(name, vals["full_scale"], vals["pct_reading"], vals["pct_full_scale"], vals["floor"],
                               None if tau is None else float(tau), str(d.get("note", "")))
    return out
