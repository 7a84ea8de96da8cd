"""The topic contract of ``msg_defs/topics.yaml``, typed.

One source of truth for topics, message types, fields, units, rates and sensor
accuracies; nodes, bag I/O and validation all go through :func:`load_contract`.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from ..errors import ConfigError
from ..paths import share_dir
from ..units import c_to_k, k_to_c
from .layout import Y

if TYPE_CHECKING:       # annotations only: the config loader reads the contract (no cycle at run time)
    from .config import EngineConfig

CONTRACT_FILE = "msg_defs/topics.yaml"
ROLES = ("boundary", "input", "output")


@dataclass(frozen=True)
class Signal:
    """A measured bench signal."""

    name: str
    topic: str            # full topic name (namespace applied)
    msg_type: str         # e.g. sensor_msgs/msg/Temperature
    field: str
    unit: str             # unit on the wire (degC for Temperature)
    rate_hz: float
    column: int           # plant output column (mgt_twin.model.layout.Y), SI inside
    accuracy_key: str
    accuracy_abs_key: str | None
    lag: bool
    role: str
    plausible: tuple[float, float] | None = None   # plausible wire-unit range of a reading (``range``)

    def to_si(self, value):
        """Wire unit -> SI (degC -> K)."""
        return c_to_k(value) if self.unit == "degC" else value

    def from_si(self, value):
        """SI -> wire unit (K -> degC)."""
        return k_to_c(value) if self.unit == "degC" else value

    def accuracy(self, cfg: EngineConfig, value_si):
        """Absolute accuracy in SI units of a reading.

        From the channel's declared instrument (``instruments.<name>`` of the engine config:
        % of reading + % of full scale, with a floor) when there is one; otherwise the legacy
        Table 2 figure as a fraction of the reading (thermocouple classes with their floors).
        Instruments work on the wire unit (the thermocouple classes are stated in degC); a
        temperature *difference* is the same in degC and K, so the result is SI.
        """
        import numpy as np
        ref = np.abs(self.from_si(value_si))
        inst = cfg.instruments.get(self.name)
        if inst is not None:
            return inst.accuracy(ref)
        rel = cfg[f"sensors.{self.accuracy_key}"]
        acc = rel * ref
        if self.accuracy_abs_key:
            acc = np.maximum(acc, cfg[f"sensors.{self.accuracy_abs_key}"])
        return acc

    def tau(self, cfg: EngineConfig) -> float:
        """First-order lag of the channel's instrument, s (0: none)."""
        inst = cfg.instruments.get(self.name)
        if inst is not None and inst.tau_s is not None:
            return inst.tau_s
        return cfg["sensors.thermocouple_tau_s"] if self.lag else 0.0

    def describe_accuracy(self, cfg: EngineConfig) -> str:
        inst = cfg.instruments.get(self.name)
        if inst is not None:
            out = inst.describe()
        else:
            out = f"{cfg[f'sensors.{self.accuracy_key}'] * 100:g} %"
            if self.accuracy_abs_key:
                out += f" or {cfg[f'sensors.{self.accuracy_abs_key}']:g} K (larger)"
        tau = self.tau(cfg)
        return out + (f", lag {tau:g} s" if tau > 0 else "")


@dataclass(frozen=True)
class Topic:
    name: str
    topic: str
    msg_type: str
    field: str
    unit: str
    rate_hz: float
    plausible: tuple[float, float] | None = None   # plausible wire-unit range (``range``)


@dataclass(frozen=True)
class Contract:
    namespace: str
    signals: dict[str, Signal]
    commands: dict[str, Topic]
    internal: dict[str, Topic]
    path: str

    def truth_topic(self, name: str) -> str:
        return f"{self.namespace}/{self.internal['truth_prefix'].topic}/{name}"

    def rel(self, topic: str) -> str:
        """The name a node uses for ``topic`` (a full name of this contract): relative to the
        contract's namespace, so it resolves in the node's own namespace (``/mgt`` by default,
        ``__ns:=`` or ``--namespace`` elsewhere) and a remap of it applies; a global name
        (``/diagnostics``, ``/clock``) as it is, as ROS tools expect."""
        pre = self.namespace.rstrip("/") + "/"
        return topic[len(pre):] if topic.startswith(pre) else topic

    def in_namespace(self, topic: str, namespace: str | None) -> str:
        """``topic`` (a full name of this contract) as the twin in ``namespace`` has it
        (``None``: the contract's own namespace)."""
        rel = self.rel(topic)
        if namespace is None or rel.startswith("/"):
            return topic if namespace is None else rel
        return f"{namespace.rstrip('/')}/{rel}"


def _range(p: Path, key: str, d: dict) -> tuple[float, float] | None:
    """The ``range: [lo, hi]`` of a contract entry (wire unit), checked."""
    r = d.get("range")
    if r is None:
        return None
    ok = isinstance(r, list) and len(r) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                     for v in r)
    if not ok or not float(r[0]) < float(r[1]):
        raise ConfigError(p, f"{key}.range", "[low, high] with low < high (wire unit)", r)
    return float(r[0]), float(r[1])


def _full(ns: str, topic: str) -> str:
    return topic if topic.startswith("/") else f"{ns}/{topic}"


@lru_cache(maxsize=None)
def load_contract(path: str | None = None) -> Contract:
    """Load and validate ``msg_defs/topics.yaml``."""
    p = Path(path) if path else share_dir() / CONTRACT_FILE
    if not p.is_file():
        raise ConfigError(p, "(file)", "the topic contract YAML")
    doc = yaml.safe_load(p.read_text())
    ns = doc.get("namespace", "/mgt")
    sigs: dict[str, Signal] = {}
    for name, d in (doc.get("measured") or {}).items():
        for k in ("topic", "type", "field", "unit", "rate_hz", "column", "accuracy", "role"):
            if k not in d:
                raise ConfigError(p, f"measured.{name}.{k}", "a value here (missing)")
        if d["column"] not in Y.__members__:
            raise ConfigError(p, f"measured.{name}.column", "a plant output name of mgt_twin.model.layout.Y", d["column"])
        if d["role"] not in ROLES:
            raise ConfigError(p, f"measured.{name}.role", "|".join(ROLES), d["role"])
        sigs[name] = Signal(name, _full(ns, d["topic"]), d["type"], d["field"], d["unit"], float(d["rate_hz"]),
                            int(Y[d["column"]]), d["accuracy"], d.get("accuracy_abs"), bool(d.get("lag", False)),
                            d["role"], _range(p, f"measured.{name}", d))

    def topics(section: str) -> dict[str, Topic]:
        out = {}
        for name, d in (doc.get(section) or {}).items():
            out[name] = Topic(name, _full(ns, d["topic"]) if name != "truth_prefix" else d["topic"],
                              d.get("type", ""), d.get("field", ""), d.get("unit", ""), float(d.get("rate_hz", 0)),
                              _range(p, f"{section}.{name}", d))
        return out

    return Contract(ns, sigs, topics("commands"), topics("internal"), str(p))
