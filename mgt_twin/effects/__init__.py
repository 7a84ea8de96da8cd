"""Extra physics for the MICRO-10 plant, plugged in through the ``P.FX_*`` channels.

An :class:`Effect` writes its parameter channels into the plant's parameter array for
every engine of the ensemble (``Plant(cfg, n, effects=[...])`` calls ``apply(p)`` once).
The components are not edited: each effect is a statement about the test bench that the
paper's model leaves out.  ``parse_effect("name:key=value,key=value")`` builds one from
the command line; unknown names, keys or bad values raise :class:`UserError`.
"""
from __future__ import annotations

from .base import REGISTRY, Effect, available, parse_effect, parse_effects, register
from .simple import EfficiencyScale, RecuperatorHeatLoss
from .turbine_compressor_heat import TurbineToCompressorHeat

__all__ = ["Effect", "REGISTRY", "register", "available", "parse_effect", "parse_effects",
           "TurbineToCompressorHeat", "EfficiencyScale", "RecuperatorHeatLoss"]
