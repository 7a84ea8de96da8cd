"""Node parameters: specs, declaration with descriptors, and the parameter-file check.

Every node lists its parameters as :class:`Param` specs (type from the default,
description, numeric range).  They are declared with a ``ParameterDescriptor``
(description + range), so ``ros2 param describe`` shows them, and a parameter file is
checked against the same specs *before* rclpy reads it, so a malformed file or an
out-of-range value ends as one line ``error: <file>: <node>.<param>: expected ...`` and
exit code 2 (:func:`mgt_twin.ros.runtime.run_node`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from ..errors import ConfigError


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None

    @property
    def kind(self) -> type:
        return type(self.default)

    def expected(self) -> str:
        k = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}[self.kind]
        if self.lo is not None and self.hi is not None:
            k += f" in [{self.lo}, {self.hi}]"
        return k

    def check(self, source: str, where: str, value: Any) -> Any:
        """Validated value (ints accepted for floats) or :class:`ConfigError`."""
        ok = True
        if self.kind is bool:
            ok = isinstance(value, bool)
        elif self.kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif self.kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
            if ok:
                value = float(value)
        elif self.kind is str:
            ok = isinstance(value, str)
        if ok and self.lo is not None and not (self.lo <= value <= self.hi):
            ok = False
        if not ok:
            raise ConfigError(source, f"{where}{self.name}", self.expected(), value)
        return value


SHARED = (
    Param("engine_config", "", "engine config YAML (empty: the installed config/micro10.yaml)"),
    Param("scenario", "", "scenario name or YAML path giving the initial state, boundary conditions and "
                          "set-point profiles (empty: steady start at initial_speed_frac, set points "
                          "from parameters / cmd topics)"),
    Param("initial_speed_frac", 1.0, "steady start speed as a fraction of design speed (no scenario)", 0.2, 1.1),
    Param("lockstep", False, "plant waits for the IRB (and, at sample instants, the fuel) command of each "
                             "step before stepping; runs as fast as the graph answers"),
)


def declare(node, specs: Sequence[Param]) -> dict:
    """Declare ``specs`` on ``node`` with descriptors; return the validated values."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    out = {}
    for s in specs:
        d = ParameterDescriptor(description=s.description)
        if s.lo is not None and s.kind is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(s.lo), to_value=float(s.hi), step=0.0)]
        elif s.lo is not None and s.kind is int:
            d.integer_range = [IntegerRange(from_value=int(s.lo), to_value=int(s.hi), step=1)]
        try:
            value = node.declare_parameter(s.name, s.default, d).value
        except (InvalidParameterValueException, InvalidParameterTypeException):
            raise ConfigError("parameter", f"{node.get_name()}.{s.name}", s.expected()) from None
        if s.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        out[s.name] = s.check("parameter", f"{node.get_name()}.", value)
    return out


def section_applies(key: str, fqn: str) -> bool:
    """Whether the parameter-file section ``key`` applies to the node ``fqn`` (its fully
    qualified name, ``/mgt/plant``), as rcl matches them: a leading ``/`` is implied, ``*``
    stands for one name token and ``**`` for any number of them (``/**`` every node,
    ``/**/plant`` a node called plant in any namespace).  A bare ``plant`` is ``/plant``:
    the node in the root namespace only."""
    pat = [t for t in ("/" + str(key).lstrip("/")).split("/")[1:]]
    name = [t for t in fqn.split("/") if t]

    def match(i: int, j: int) -> bool:
        if i == len(pat):
            return j == len(name)
        if pat[i] == "**":
            return any(match(i + 1, k) for k in range(j, len(name) + 1))
        return j < len(name) and pat[i] in ("*", name[j]) and match(i + 1, j + 1)
    return match(0, 0)


def check_params_file(path: str, node_name: str, specs: Sequence[Param], namespace: str = "/") -> None:
    """Check a ROS parameter file (``node: ros__parameters: ...``) against ``specs``.

    The sections that apply to the node ``<namespace>/<node_name>`` (:func:`section_applies`:
    ``/**``, ``/**/<node_name>``, the full name) are checked: known parameters for type
    and range; in a section for this node an unknown name is an error too (a typo would
    otherwise be silently ignored).  A section named after the node that rcl would not apply
    to it (``plant`` for ``/mgt/plant``: rcl reads it as ``/plant``) is an error naming the
    forms that do, instead of parameters silently left at their defaults.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(path, "(file)", "an existing ROS parameter file")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise ConfigError(path, f"line {mark.line + 1}" if mark else "(file)", "valid YAML") from None
    if not isinstance(doc, dict):
        raise ConfigError(path, "(top level)", "a mapping of node names to {ros__parameters: ...}")
    by_name = {s.name: s for s in specs}
    by_name.setdefault("use_sim_time", Param("use_sim_time", False, "use /clock"))
    fqn = f"{namespace.rstrip('/')}/{node_name}"
    for key, sec in doc.items():
        if not isinstance(sec, dict) or not isinstance(sec.get("ros__parameters"), dict):
            raise ConfigError(path, f"{key}.ros__parameters", "a mapping of parameter names to values")
        named = str(key).strip("/").split("/")[-1] == node_name
        if not section_applies(str(key), fqn):
            if named:
                raise ConfigError(path, str(key), f"a section that applies to the node {fqn} "
                                  f"(/**/{node_name} or {fqn})", key)
            continue
        for name, value in sec["ros__parameters"].items():
            spec = by_name.get(name)
            if spec is None:
                if named:
                    raise ConfigError(path, f"{key}.{name}", "one of " + ", ".join(sorted(by_name)))
                continue
            spec.check(path, f"{key}.", value)


def node_namespace(argv: Sequence[str], default: str) -> str:
    """The namespace a node started with ``argv`` runs in: the last ``-r/--remap __ns:=NS``
    after ``--ros-args`` (``__ns`` is a remap rule of rcl), else ``default``."""
    ns = default
    for i, a in enumerate(argv[:-1]):
        if a in ("-r", "--remap") and argv[i + 1].startswith("__ns:="):
            ns = argv[i + 1][len("__ns:="):]
    return ns if ns.startswith("/") else "/" + ns


def params_files(argv: Sequence[str]) -> list[str]:
    out = []
    for i, a in enumerate(argv):
        if a == "--params-file" and i + 1 < len(argv):
            out.append(argv[i + 1])
    return out


def engine_config(path: str):
    from ..model.config import load_config
    from ..paths import default_config
    return load_config(path or default_config())
