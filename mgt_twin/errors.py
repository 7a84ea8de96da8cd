"""One error hierarchy for everything a user can get wrong.

Every layer raises a subclass of :class:`MgtTwinError`; the command line
(:func:`mgt_twin.cli.main.main`) and the node runtime (:func:`mgt_twin.ros.runtime.run_node`)
catch it once and print ``error: <message>`` with its ``exit_code``, so a user mistake
never ends in a traceback.  A message names the file (or option), the field, what was
expected and what was found: ``<source>: <field>: expected <expected>, got <got>``.

Classes, by layer:

- :class:`UserError` -- a bad option, file or datum (exit 2); the base of the others;
- :class:`ConfigError` -- an engine, scenario, column-map or node parameter file;
- :class:`MapError` -- a compressor or turbine map file (``components/maps.py``);
- :class:`BagError` -- a bench bag or CSV log (``io/bag.py``, ``io/csv_import.py``);
- :class:`SteadyError` -- no steady operating point exists for the set points asked for;
- :class:`OutputError` -- an output path that cannot be written, or would be overwritten.
"""
from __future__ import annotations

import unicodedata


class MgtTwinError(Exception):
    """Base of every error the package reports to a user (one line, ``exit_code``)."""

    exit_code = 2


def _one_line(text: object) -> str:
    """``text`` with its control characters written as escapes (a key or a file name that holds
    a newline would otherwise break the one-line message in two)."""
    s = str(text)
    if s.isprintable():
        return s
    return "".join(repr(c)[1:-1] if unicodedata.category(c) in ("Cc", "Zl", "Zp") else c for c in s)


class UserError(MgtTwinError):
    """A mistake in something the user gave (file, option, data) -- exit code 2."""

    def __init__(self, source: str, field: str = "", expected: str = "", got: object = None) -> None:
        field, expected = _one_line(field), _one_line(expected)
        self.source, self.field, self.expected, self.got = _one_line(source), field, expected, got
        if not field and not expected:          # a complete sentence given as the only argument
            msg = str(source)
        else:
            msg = f"{source}: {field}: expected {expected}"
            if got is not None:
                msg += f", got {got!r}"
        super().__init__(msg)


class ConfigError(UserError):
    """A bad engine, scenario, column-map or node parameter file."""


class MapError(UserError, ValueError):
    """An invalid compressor or turbine map file (a ``ValueError`` too, for callers that
    validate data)."""


class BagError(UserError):
    """A bench bag or CSV log that cannot be used as it is."""


class SteadyError(UserError, RuntimeError):
    """No steady state could be found (e.g. the TOT target needs more fuel than allowed)."""


class OutputError(UserError):
    """An output path that cannot be written, or an existing output that would be replaced."""
