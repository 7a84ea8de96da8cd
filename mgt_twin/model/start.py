"""The state a live graph starts from, shared by the plant and both controller nodes.

:func:`initial_state` gives the scenario's initial state (same
:func:`mgt_twin.model.scenario.initialise` as the batch run) or a steady state at a
fraction of design speed.  Plant, IRB and fuel controller each compute it (it is
deterministic), so the controllers start bumpless from the same integrator values as the
batch kernel.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layout import P


@dataclass
class Start:
    """Initial plant state and the per-sample input table (None without a scenario)."""

    x: np.ndarray
    u: np.ndarray | None
    steps_per_sample: int
    dt: float

    def row(self, k: int):
        """Scenario input row of plant step ``k`` (held after the scenario's end)."""
        if self.u is None:
            return None
        j = min(max(k, 0) // self.steps_per_sample, len(self.u) - 1)
        return self.u[j]


def initial_state(cfg, scenario: str, speed_frac: float) -> Start:
    from .plant import Plant
    pl = Plant(cfg, n=1)
    sps = pl.steps_per_sample
    dt = float(pl.p[0, P.DT])
    if scenario:
        from .scenario import build_inputs, initialise, load_scenario
        sc = load_scenario(scenario)
        u = build_inputs(sc, cfg)
        initialise(pl, sc, u[0])
        return Start(pl.x[0].copy(), u, sps, dt)
    from .steady import steady_state
    pt = steady_state(cfg, speed_rpm=speed_frac * cfg["design.speed_rpm"])
    return Start(pt.plant.x[0].copy(), None, sps, dt)
