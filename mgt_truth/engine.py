"""Engine configurations of the truth engine: ``mgt_truth/data/engine{1,2}.yaml``.

Every number is ``{value, unit, source, note}`` (as in the twin's ``config/micro10.yaml``);
``source`` is one of ``paper`` (Gaitanis et al., Table 1/2 or text), ``moose`` (the MOOSE
map data, ``data/moose_radial_maps.yaml``), ``literature`` (the reference in the note),
``assumed`` (engineering estimate for a 10 kWe recuperated micro gas turbine, the note says
why) or ``tuned`` (set so that the steady nominal point meets Table 1; the note gives the
figure it was set for).  :func:`load_engine` returns an :class:`EngineSpec` whose
``p[section.key]`` are SI floats.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources

import yaml

from mgt_twin.errors import ConfigError

ENGINES = (1, 2)
SOURCES = ("paper", "moose", "literature", "assumed", "tuned")
SCHEMA = "mgt_truth/engine/1"


@dataclass(frozen=True)
class EngineSpec:
    """One truth engine: ``number``, ``name``, parameters ``p`` (``"section.key"`` -> float,
    SI units as declared), ``meta`` (``"section.key"`` -> the YAML entry), ``path``."""

    number: int
    name: str
    p: dict = field(repr=False)
    meta: dict = field(repr=False)
    path: str = ""

    def __getitem__(self, key: str) -> float:
        return self.p[key]

    @property
    def omega_des(self) -> float:
        """Design shaft speed, rad/s."""
        return self.p["design.speed_rpm"] * 2.0 * math.pi / 60.0


def engine_file(number: int) -> str:
    return f"engine{number}.yaml"


def load_engine(number: int) -> EngineSpec:
    """Engine ``number`` (1 or 2) from ``mgt_truth/data/engineN.yaml``."""
    if isinstance(number, bool) or not isinstance(number, int) or number not in ENGINES:
        raise ConfigError("engine", "number", "one of " + ", ".join(map(str, ENGINES)), number)
    return _load(number)


@lru_cache(maxsize=None)
def _load(number: int) -> EngineSpec:
    res = resources.files("mgt_truth").joinpath("data", engine_file(number))
    src = f"mgt_truth/data/{engine_file(number)}"
    doc = yaml.safe_load(res.read_text())
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise ConfigError(src, "schema", SCHEMA, doc.get("schema") if isinstance(doc, dict) else doc)
    p, meta = {}, {}
    for section, body in doc.items():
        if section in ("schema", "name"):
            continue
        if not isinstance(body, dict):
            raise ConfigError(src, section, "a mapping of parameters", body)
        for key, entry in body.items():
            where = f"{section}.{key}"
            if not isinstance(entry, dict) or "value" not in entry:
                raise ConfigError(src, where, "{value, unit, source, note}", entry)
            for k in ("unit", "source", "note"):
                if k not in entry:
                    raise ConfigError(src, f"{where}.{k}", "a value here (missing)")
            if entry["source"] not in SOURCES:
                raise ConfigError(src, f"{where}.source", "|".join(SOURCES), entry["source"])
            v = entry["value"]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise ConfigError(src, f"{where}.value", "a finite number", v)
            p[where] = float(v)
            meta[where] = dict(entry)
    return EngineSpec(number, str(doc.get("name", f"engine {number}")), p, meta, src)
