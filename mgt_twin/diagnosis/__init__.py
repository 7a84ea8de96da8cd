"""Which physical effect is the twin missing?  :func:`diagnose` fits the candidate effects
to a bench bag, selects what explains the residual and gives an honest verdict
(``mgt-twin diagnose BAG``; :mod:`mgt_twin.diagnosis.pipeline`).  It is the one public
diagnosis: the CLI, the demo and ``bench-diagnosis`` call it."""
from __future__ import annotations

from .objective import noise_floor, objective
from .pipeline import diagnose
from .search import render_table

__all__ = ["diagnose", "objective", "noise_floor", "render_table"]
