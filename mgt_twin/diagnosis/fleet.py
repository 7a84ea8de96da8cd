"""A fleet's runs diagnosed one by one (``mgt-twin diagnose-many``): one summary per bag.

Each bag is diagnosed exactly as ``mgt-twin diagnose BAG`` does it (:func:`.pipeline.diagnose`,
with the config's healthy baseline), independently of the others, so the bags can be spread
over a Dask cluster (:mod:`mgt_twin.jobs.scaleout`) and come back in the order given.  A bag
that cannot be read or judged is reported on its own line with the one-line error a single
``diagnose`` would print, and does not stop the others.
"""
from __future__ import annotations

from ..errors import MgtTwinError
from ..model.config import EngineConfig

SUMMARY_KEYS = ("bag", "verdict", "message", "suggestion", "next_command")


def summary(res: dict) -> dict:
    """The line of one bag: the verdict, what was chosen, how well the twin fits before and after."""
    chosen = res.get("chosen")
    base = res["baseline"]
    out = {k: res.get(k) for k in SUMMARY_KEYS}
    out.update(chosen=[t["spec"] for t in chosen["terms"]] if chosen else [],
               isolation_class=[" + ".join(c) for c in res.get("isolation_class", [])],
               J_baseline=base["J"], signals_within_baseline=base["signals_within"],
               J_chosen=chosen["J"] if chosen else None,
               signals_within_chosen=chosen["signals_within"] if chosen else None,
               signals_scored=base["signals_scored"], noise_floor_J=res.get("noise_floor_J"),
               healthy_baseline=res.get("healthy_baseline"), seconds=res.get("wall_time_s"))
    return out


def bag_line(bag: str, cfg: EngineConfig, effects: list[str] | None = None, given_specs: tuple = (),
                 closed_loop: bool = False, full: bool = False) -> dict:
    """One bag: its summary (or the full result with ``full``), or ``{"bag", "error"}``."""
    from ..effects import parse_effects
    from .pipeline import diagnose
    try:
        res = diagnose(bag, cfg, effects, closed_loop=closed_loop, given=parse_effects(list(given_specs)))
    except MgtTwinError as exc:
        return {"bag": str(bag), "error": str(exc)}
    res["bag"] = str(bag)
    return res if full else summary(res)
