"""mgt_truth -- an independent truth engine for the mgt_twin digital twin.

A second simulator of a 10 kWe recuperated micro gas turbine that shares no model code
with ``mgt_twin``: Cantera gas tables, the MOOSE radial maps, a lumped-volume
(filling-and-emptying) model with a 32-segment counterflow recuperator, its own
controllers and sensors, integrated with scipy's BDF.  Its recordings are bags on the
twin's topic contract.  See ``docs/truth_engine.md``.

API: :func:`simulate` (a :class:`Run` of true signals), :meth:`Run.record` /
:func:`record_many` (bags from one simulation with many seeds), :func:`record` (both),
:func:`steady` (a steady operating point and its figures), :func:`get_schedule`,
:func:`parse_fault`.  CLI: ``python -m mgt_truth record ...``.
"""
from __future__ import annotations

__version__ = "0.1.0"

from .faults import parse_fault, parse_faults  # noqa: E402
from .schedules import SCHEDULES, get_schedule  # noqa: E402
from .simulate import Run, record, record_many, simulate  # noqa: E402
from .steady import steady  # noqa: E402

__all__ = ["SCHEDULES", "Run", "get_schedule", "parse_fault", "parse_faults", "record", "record_many", "simulate",
           "steady", "__version__"]
