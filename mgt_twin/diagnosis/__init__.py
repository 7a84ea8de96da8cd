"""Which physical effect is the twin missing?  Fit every candidate effect to a bench bag
and rank them (``mgt-twin diagnose BAG``; see :mod:`mgt_twin.diagnosis.search`)."""
from __future__ import annotations

from .search import diagnose, noise_floor, objective, render_table

__all__ = ["diagnose", "objective", "noise_floor", "render_table"]
