"""The test that would separate candidate sets that explain a bag equally well.

Candidates that fit one run within noise of each other make different predictions
elsewhere: a recuperator leak and fouling both warm the exhaust at steady state, but not
in the same way when the speed steps.  :func:`separating_test` simulates every candidate
set (each fitted strength) over the scenario library ``SCENARIOS`` -- short runs in
``config/scenarios`` (a speed step, a hot start, a fuel step via TOT_ref, a steady hold;
60-90 s each) -- as rows of one ensemble ``Plant(n=K)`` per scenario, and, for every pair
of sets, measures per signal the mean absolute difference of their predictions (the
outputs through the instrument lag and any output fault of the set) in units of the
signal's band.  The separating scenario is the one with the most signals that differ by
more than one band (ties: the largest difference); it is reported with that count, the
signal that differs most and by how many bands.
"""
from __future__ import annotations

import itertools

import numpy as np

from ..effects.instrument import split_faults
from ..model.config import EngineConfig
from ..model.contract import load_contract
from ..model.layout import Y
from ..model.plant import Plant
from ..model.scenario import build_inputs, initialise, load_scenario
from ..model.sensors import SensorEmulator
from ..model.steady import SteadyError

SCENARIOS = ("diag_speed_step", "diag_hot_start", "diag_fuel_step", "diag_steady_hold")


def _predict(cfg: EngineConfig, sets: list[list], scenario: str) -> tuple[list[np.ndarray | None], np.ndarray]:
    sc = load_scenario(scenario)
    u = build_inputs(sc, cfg)
    out: list[np.ndarray | None] = []
    con = load_contract()
    lag = SensorEmulator(cfg, noise=False)
    for fx in sets:                 # a steady start is per set (the effects change it)
        plant_fx, faults = split_faults(fx)
        try:
            pl = Plant(cfg, n=1, effects=plant_fx)
            initialise(pl, sc, u[0])
        except SteadyError:
            out.append(None)
            continue
        y = pl.simulate(u).y[0]
        t = y[:, Y.TIME]
        of = {f.channel: f for f in faults if not f.input}
        sig = {}
        for name, s in con.signals.items():
            if s.role != "output":
                continue
            w = lag.lag_batch(name, y[:, s.column])
            if name in of:
                w = of[name].reading(w, t)
            sig[name] = w
        out.append(sig)
    return out, u


def separating_test(cfg: EngineConfig, sets: list[list], labels: list[str], scenarios=SCENARIOS) -> dict:
    """The scenario where the candidate sets' predictions differ by the most bands."""
    con = load_contract()
    best = None
    table = []
    for sc_name in scenarios:
        preds, _ = _predict(cfg, sets, sc_name)
        for (i, a), (j, b) in itertools.combinations(enumerate(preds), 2):
            if a is None or b is None:
                continue
            diffs = {}
            for name in a:
                s = con.signals[name]
                band = np.maximum(s.accuracy(cfg, np.abs(a[name])), 1e-12)
                diffs[name] = float(np.mean(np.abs(a[name] - b[name]) / band))
            top = max(diffs, key=diffs.get)
            n_over = sum(v > 1.0 for v in diffs.values())
            row = {"scenario": sc_name, "sets": [labels[i], labels[j]], "signals_over_one_band": n_over,
                   "signal": top, "difference_bands": round(diffs[top], 2)}
            table.append(row)
            if best is None or (n_over, diffs[top]) > (best["signals_over_one_band"], best["difference_bands"]):
                best = row
    return {"best": best, "table": table}
