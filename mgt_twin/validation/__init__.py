"""Validation of the twin against bench recordings (paper Sec. 4, Fig. 7 / Fig. 8)."""
from __future__ import annotations

from .compare import compare
from .report import write_report

__all__ = ["compare", "write_report"]
