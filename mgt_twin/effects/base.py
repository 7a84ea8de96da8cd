"""Base class and registry of the plant effects (their command-line parser: :mod:`.parse`).

Adding an effect is one new file: a subclass of :class:`Effect` decorated with
:func:`register` in ``mgt_twin/effects/`` (imported by the package ``__init__``), or in a
package of your own exposed through the entry-point group ``mgt_twin.effects``
(:func:`load_plugins`; see ``docs/effects.md``).  An effect only writes ``P.FX_*``
channels (``mgt_twin/model/layout.py``): it composes with others on the same channel
(multipliers multiply, heats and losses add).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import UserError

REGISTRY: dict[str, type["Effect"]] = {}


def register(cls: type["Effect"]) -> type["Effect"]:
    """Class decorator: make an effect available to :func:`.parse.parse_effect` under ``cls.name``."""
    REGISTRY[cls.name] = cls
    return cls


def available() -> list[str]:
    return sorted(REGISTRY)


ENTRY_POINT_GROUP = "mgt_twin.effects"
PLUGIN_ERRORS: list[str] = []


def load_plugins() -> list[str]:
    """Register the effects other packages ship through the entry-point group ``mgt_twin.effects``.

    Each entry point names an :class:`Effect` subclass (``pkg.module:Class``) or a module
    whose import registers its effects with :func:`register`.  A plugin that fails to load
    is reported in ``PLUGIN_ERRORS`` (and by ``mgt-twin effects``), not fatal: one broken
    package must not take the twin down.  Returns the names added.
    """
    from importlib.metadata import entry_points
    before = set(REGISTRY)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
        except Exception as exc:            # noqa: BLE001 - any import failure of a third-party plugin
            PLUGIN_ERRORS.append(f"{ep.name} ({ep.value}): {type(exc).__name__}: {exc}")
            continue
        if isinstance(obj, type) and issubclass(obj, Effect) and obj.name and obj.name not in REGISTRY:
            register(obj)
    return sorted(set(REGISTRY) - before)


@dataclass(frozen=True)
class EffectParam:
    """One parameter of an effect, everything said about it in one record (as a node's
    :class:`mgt_twin.ros.params.Param`).

    ``default`` the value when none is given; ``unit``; ``bounds`` (lo, hi) the values
    accepted at all, inclusive; ``neutral`` the value that switches the effect off
    (conductances 0, multipliers 1); ``search`` the physically plausible range (lo, hi),
    inside ``bounds``, over which :mod:`mgt_twin.diagnosis` fits it to a bag (None: not
    fitted); ``why`` the reason for that range; ``moderate`` a clearly visible strength
    (the recording tests)."""

    name: str
    default: float
    unit: str
    bounds: tuple[float, float] | None = None
    neutral: float | None = None
    search: tuple[float, float] | None = None
    why: str = ""
    moderate: float | None = None


class Effect:
    """One piece of extra physics.

    Subclasses set ``name`` (registry key) and ``parameters`` (one :class:`EffectParam`
    each) and implement :meth:`apply`, which writes the effect's ``P.FX_*`` columns for
    all engines (rows) of ``p``.  The per-field views the library reads -- ``defaults``,
    ``bounds``, ``neutral``, ``search``, ``units``, ``why_range``, ``moderate``, each a
    dict by parameter name in the order of ``parameters`` -- are made from the records
    when the class is defined.
    """

    name: ClassVar[str] = ""
    parameters: ClassVar[tuple[EffectParam, ...]] = ()
    defaults: ClassVar[dict[str, float]] = {}
    bounds: ClassVar[dict[str, tuple[float, float]]] = {}
    neutral: ClassVar[dict[str, float]] = {}
    search: ClassVar[dict[str, tuple[float, float]]] = {}
    # for people (``mgt-twin effects``) and the tests
    kind: ClassVar[str] = "plant"
    units: ClassVar[dict[str, str]] = {}
    acts_on: ClassVar[str] = ""                  # where it acts (kernel channels / component equation)
    physics: ClassVar[str] = ""                  # one line of physics
    why_range: ClassVar[dict[str, str]] = {}     # justification of each search range
    moderate: ClassVar[dict[str, float]] = {}    # a moderate, clearly visible strength (recording tests)
    signature: ClassVar[dict[str, int]] = {}     # contract signal -> +1 / -1: its expected change at ``moderate``
    # whether a plain ``diagnose`` (and ``bench-diagnosis``) fits it: False for an entry every
    # kernel column of which another candidate moves alone (``why_not_candidate`` says which);
    # it stays registered for ``--effect``, ``--effects``, compare, calibration and the reports
    diagnosis_candidate: ClassVar[bool] = True
    why_not_candidate: ClassVar[str] = ""

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        ps = cls.__dict__.get("parameters")
        if not ps:
            return
        cls.defaults = {p.name: p.default for p in ps}
        cls.bounds = {p.name: p.bounds for p in ps if p.bounds is not None}
        cls.neutral = {p.name: p.neutral for p in ps if p.neutral is not None}
        cls.search = {p.name: p.search for p in ps if p.search is not None}
        cls.units = {p.name: p.unit for p in ps}
        cls.why_range = {p.name: p.why for p in ps if p.why}
        cls.moderate = {p.name: p.moderate for p in ps if p.moderate is not None}

    @classmethod
    def describe(cls) -> dict:
        """The JSON of ``mgt-twin effects`` for this effect."""
        return {"name": cls.name, "kind": cls.kind, "acts_on": cls.acts_on, "physics": cls.physics,
                "source": cls.__module__,
                "parameters": [{"name": k, "unit": cls.units.get(k, ""), "default": cls.defaults[k],
                                "neutral": cls.neutral.get(k), "bounds": list(cls.bounds.get(k, (None, None))),
                                "search": list(cls.search[k]) if k in cls.search else None,
                                "why_range": cls.why_range.get(k, "")} for k in cls.defaults],
                "signature": dict(cls.signature), "diagnosis_candidate": cls.diagnosis_candidate,
                **({"why_not_candidate": cls.why_not_candidate} if not cls.diagnosis_candidate else {})}

    def __init__(self, **params: float) -> None:
        src = f"effect {self.name}"
        unknown = set(params) - set(self.defaults)
        if unknown:
            raise UserError(src, sorted(unknown)[0], "one of " + ", ".join(sorted(self.defaults)))
        self.params: dict[str, float] = dict(self.defaults)
        for k, v in params.items():
            if isinstance(v, bool):
                raise UserError(src, k, "a number", v)
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise UserError(src, k, "a number", v) from None
            lo, hi = self.bounds.get(k, (-math.inf, math.inf))
            if not math.isfinite(fv) or not lo <= fv <= hi:
                raise UserError(src, k, f"a finite number in [{lo}, {hi}]", v)
            self.params[k] = fv

    def apply(self, p: np.ndarray) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def spec(self) -> str:
        """The ``name:key=value,...`` string that rebuilds this effect."""
        return self.name + ":" + ",".join(f"{k}={v:g}" for k, v in self.params.items())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v:g}' for k, v in self.params.items())})"

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.params == other.params  # type: ignore[attr-defined]


def use_heat_site(p: np.ndarray, site: int, *, g: float = 0.0, a: int = 0, b: int = 0, q0: float = 0.0,
                  tau: float = 0.0, src: int = 0, by: str = "") -> None:
    """Write one heat site of ``mgt_twin.model.channels`` (Q = q0 + g (T_a - T_b), lag tau,
    taken from node ``src``) for all engines.  A site holds one law, so a second effect on
    the same site is refused rather than silently overwriting the first."""
    from ..model.layout import HEAT_SITE_NAMES, heat_col
    if g == 0.0 and q0 == 0.0:
        return
    if np.any(p[:, heat_col(site, "G")] != 0.0) or np.any(p[:, heat_col(site, "Q0")] != 0.0):
        raise UserError(f"effect {by}", "heat site", f"a free heat site ({HEAT_SITE_NAMES[site]} is used by "
                        "another effect)", HEAT_SITE_NAMES[site])
    for field_, v in (("Q0", q0), ("G", g), ("A", a), ("B", b), ("TAU", tau), ("SRC", src)):
        p[:, heat_col(site, field_)] = v
