"""Base class, registry and command-line parser of the plant effects."""
from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..errors import UserError

REGISTRY: dict[str, type["Effect"]] = {}


def register(cls: type["Effect"]) -> type["Effect"]:
    """Class decorator: make an effect available to :func:`parse_effect` under ``cls.name``."""
    REGISTRY[cls.name] = cls
    return cls


def available() -> list[str]:
    return sorted(REGISTRY)


class Effect:
    """One piece of extra physics.

    Subclasses set ``name`` (registry key), ``defaults`` (parameter name -> default float),
    optionally ``bounds`` (name -> (lo, hi), inclusive) and implement :meth:`apply`,
    which writes the effect's ``P.FX_*`` columns for all engines (rows) of ``p``.

    For :mod:`mgt_twin.diagnosis` (``mgt-twin diagnose``) an effect also states, per
    parameter, its ``neutral`` value (the effect switched off: conductances 0,
    multipliers 1) and a physically plausible ``search`` range (lo, hi) inside ``bounds``
    over which the parameter is fitted to a bag; a parameter without a ``search`` range
    is not fitted.
    """

    name: ClassVar[str] = ""
    defaults: ClassVar[dict[str, float]] = {}
    bounds: ClassVar[dict[str, tuple[float, float]]] = {}
    neutral: ClassVar[dict[str, float]] = {}
    search: ClassVar[dict[str, tuple[float, float]]] = {}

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


def parse_effect(text: str) -> Effect:
    """``"name"`` or ``"name:key=value,key=value"`` -> an :class:`Effect` instance."""
    if not isinstance(text, str) or not text.strip():
        raise UserError("--effect", "(value)", "name[:key=value,...] with name one of " + ", ".join(available()),
                        text)
    name, _, rest = text.strip().partition(":")
    name = name.strip()
    if name not in REGISTRY:
        raise UserError("--effect", "name", "one of " + ", ".join(available()), name)
    params: dict[str, str] = {}
    if rest.strip():
        for item in rest.split(","):
            key, eq, val = item.partition("=")
            if not eq or not key.strip() or not val.strip():
                raise UserError(f"--effect {name}", "parameters", "key=value pairs separated by commas", item)
            params[key.strip()] = val.strip()
    return REGISTRY[name](**params)


def parse_effects(texts) -> list[Effect]:
    """Several ``--effect`` values (None or empty -> no effect)."""
    return [parse_effect(t) for t in (texts or [])]
