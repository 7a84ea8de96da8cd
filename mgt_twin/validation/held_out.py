"""Leave-one-run-out scores of the healthy baseline (:mod:`mgt_twin.studies.baseline`):
how well a baseline learned from some healthy runs carries to one it never saw, scored as
``compare`` scores (:func:`mgt_twin.validation.scoring.score_signal`, the band widened by
the baseline's own uncertainty).  Here, above the studies layer, because it scores."""
from __future__ import annotations

import numpy as np

from ..io.bag import BenchRecord
from ..model.config import EngineConfig
from ..model.contract import load_contract
from ..model.sensors import SensorEmulator
from ..studies.baseline import HealthyBaseline, learn
from .scoring import score_signal


def held_out_scores(records: list[BenchRecord], outputs: list[np.ndarray], cfg: EngineConfig,
                    full: HealthyBaseline) -> list[dict]:
    """Leave one run out: for each run, the baseline learned from the others (the full fit's
    hyperparameters) judges it -- per signal its mean error beyond the baseline against the
    widened band, and the count within band.  How well the baseline carries to a run it
    never saw; with a single run there is nothing to hold out (empty list)."""
    if len(records) < 2:
        return []
    con = load_contract()
    lag = SensorEmulator(cfg, noise=False)
    sigma = float(cfg["sensors.sigma_per_accuracy"])
    out = []
    for k, (rec, y) in enumerate(zip(records, outputs)):
        others = [i for i in range(len(records)) if i != k]
        part = learn([records[i] for i in others], [outputs[i] for i in others], cfg, hyper=full)
        pred = part.predict(rec, y, cfg)
        signals, within, scored = {}, 0, 0
        for name, d in pred["signals"].items():
            sig = con.signals[name]
            twin = lag.lag_batch(name, y[:, sig.column]) + d["offset"]
            meas = rec.signals[name]
            ok = rec.mask[name] & np.isfinite(meas)
            entry, _ = score_signal(sig, cfg, meas, twin, ok, rec.time, d["sd"] / sigma)
            if entry["mean_rel_error_pct"] is None:
                continue
            scored += 1
            within += bool(entry["within_uncertainty"])
            signals[name] = {"mean_rel_error_pct": round(entry["mean_rel_error_pct"], 4),
                             "uncertainty_pct": round(entry["uncertainty_pct"], 4),
                             "within_uncertainty": bool(entry["within_uncertainty"])}
        out.append({"bag": str(rec.source), "signals_within": within, "signals_scored": scored,
                    "outside_envelope_fraction": round(float(pred["outside"].mean()), 4), "signals": signals})
    return out
