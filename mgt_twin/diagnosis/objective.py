"""The measure the diagnosis minimises: J, the mean over the scored output signals of each
signal's mean error in bands (:func:`mgt_twin.validation.scoring.band_ratio`), and the J a
perfect twin would score on noise alone (:func:`noise_floor`).  Shared by the single-round
search, the ensemble evaluator and the selection."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import UserError
from ..model.config import EngineConfig
from ..validation.scoring import band_ratio


@dataclass
class Evaluation:
    """One twin run: J, the signals within band and the per-signal scores."""

    value: float | None
    j: float
    within: int
    scored: int
    signals: dict



def objective(result: dict) -> Evaluation:
    """J and the within-band count of one :func:`compare` result."""
    sig = {k: v for k, v in result["signals"].items() if v["mean_rel_error_pct"] is not None}
    if not sig:
        raise UserError(result["overall"]["bag"], "signals", "at least one scored output signal")
    ratios = [band_ratio(v) for v in sig.values()]
    j = float(np.mean(ratios))
    within = sum(bool(v["within_uncertainty"]) for v in sig.values())
    return Evaluation(None, j if math.isfinite(j) else math.inf, within, len(sig), sig)


def noise_floor(cfg: EngineConfig) -> float:
    """Expected J of a perfect twin: mean |N(0, s)| / band with s = sigma_per_accuracy x band."""
    return math.sqrt(2.0 / math.pi) * float(cfg["sensors.sigma_per_accuracy"])
