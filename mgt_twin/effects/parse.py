"""The command-line form of an effect: ``"name"`` or ``"name:key=value,key=value"``.

One parser for the plant effects (:data:`.base.REGISTRY`) and the instrument faults
(``CHANNEL.FORM``, :mod:`.instrument`); it sits above both, so neither imports the other
back.  Unknown names, keys or bad values raise :class:`~mgt_twin.errors.UserError`.
"""
from __future__ import annotations

from ..errors import UserError
from .base import REGISTRY, Effect, available
from .instrument import fault_class


def parse_effect(text: str) -> Effect:
    """``"name"`` or ``"name:key=value,key=value"`` -> an :class:`Effect` instance."""
    if not isinstance(text, str) or not text.strip():
        raise UserError("--effect", "(value)", "name[:key=value,...] with name one of " + ", ".join(available()),
                        text)
    name, _, rest = text.strip().partition(":")
    name = name.strip()
    cls = REGISTRY.get(name) or fault_class(name)
    if cls is None:
        raise UserError("--effect", "name", "one of " + ", ".join(available())
                        + " or CHANNEL.FORM (an instrument fault, FORM bias|scale|lag|shift|drift)", name)
    params: dict[str, str] = {}
    if rest.strip():
        for item in rest.split(","):
            key, eq, val = item.partition("=")
            if not eq or not key.strip() or not val.strip():
                raise UserError(f"--effect {name}", "parameters", "key=value pairs separated by commas", item)
            params[key.strip()] = val.strip()
    return cls(**params)


def parse_effects(texts) -> list[Effect]:
    """Several ``--effect`` values (None or empty -> no effect)."""
    return [parse_effect(t) for t in (texts or [])]


def config_effects(cfg) -> list[Effect]:
    """The effects of a config's ``effects:`` section (``EngineConfig.effects``), parsed."""
    return [parse_effect(s) for s in getattr(cfg, "effects", ()) or ()]
