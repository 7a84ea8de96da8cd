"""Extra physics for the MICRO-10 plant, plugged in through the ``P.FX_*`` channels.

An :class:`Effect` writes its parameter channels into the plant's parameter array for
every engine of the ensemble (``Plant(cfg, n, effects=[...])`` calls ``apply(p)`` once).
The components are not edited: each effect is a statement about the test bench that the
paper's model leaves out, one per file here.  Instrument faults (``CHANNEL.FORM``,
:mod:`mgt_twin.effects.instrument`) travel the same way but act on the readings.
Effects of other packages come in through the entry-point group ``mgt_twin.effects``
(:func:`load_plugins`, called at the end of this import).
``parse_effect("name:key=value,key=value")`` builds one from the command line; unknown
names, keys or bad values raise :class:`UserError`.
"""
from __future__ import annotations

from .base import (
                   ENTRY_POINT_GROUP,
                   PLUGIN_ERRORS,
                   REGISTRY,
                   Effect,
                   available,
                   load_plugins,
                   register,
)
from .bearing_windage_loss import BearingWindageLoss
from .combustor_heat_loss import CombustorHeatLoss
from .combustor_inefficiency import CombustorInefficiency
from .compressor_deterioration import CompressorDeterioration
from .efficiency_scale import EfficiencyScale
from .exhaust_back_pressure import ExhaustBackPressure
from .generator_heat_to_intake import GeneratorHeatToIntake
from .instrument import FORMS, InstrumentFault, fault_class, fault_names, split_faults
from .intake_heat_soak import IntakeHeatSoak
from .intake_pressure_loss import IntakePressureLoss
from .parse import config_effects, parse_effect, parse_effects
from .recuperator_fouling import RecuperatorFouling
from .recuperator_heat_loss import RecuperatorHeatLoss
from .recuperator_leak import RecuperatorLeak
from .thermal_inertia import ThermalInertia
from .turbine_casing_heat_loss import TurbineCasingHeatLoss
from .turbine_compressor_heat import TurbineToCompressorHeat
from .turbine_deterioration import TurbineDeterioration

BUILTIN = tuple(sorted(REGISTRY))
load_plugins()

__all__ = ["Effect", "REGISTRY", "BUILTIN", "register", "available", "parse_effect", "parse_effects", "config_effects",
           "load_plugins", "ENTRY_POINT_GROUP", "PLUGIN_ERRORS", "InstrumentFault", "FORMS", "fault_class",
           "fault_names", "split_faults",
           "TurbineToCompressorHeat", "EfficiencyScale", "RecuperatorHeatLoss", "IntakeHeatSoak",
           "RecuperatorFouling", "RecuperatorLeak", "TurbineCasingHeatLoss", "CombustorInefficiency",
           "CombustorHeatLoss", "IntakePressureLoss", "ExhaustBackPressure", "GeneratorHeatToIntake",
           "BearingWindageLoss", "CompressorDeterioration", "TurbineDeterioration", "ThermalInertia"]

# the model reads configs with an effects: section through this parser (the model sits
# below the effect library and does not import it; see mgt_twin.model.config)
from ..model.config import set_effect_parser as _set_effect_parser  # noqa: E402

_set_effect_parser(parse_effect)
