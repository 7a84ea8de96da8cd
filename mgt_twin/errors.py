"""User-facing errors: one line naming the file, the field and what was expected.

The CLI catches :class:`UserError` and prints ``error: <message>`` with exit code 2, so a
user mistake never ends in a traceback.
"""
from __future__ import annotations


class UserError(Exception):
    """A mistake in something the user gave (file, option, data) -- exit code 2."""

    exit_code = 2

    def __init__(self, source: str, field: str, expected: str, got: object = None) -> None:
        self.source, self.field, self.expected, self.got = str(source), field, expected, got
        msg = f"{source}: {field}: expected {expected}"
        if got is not None:
            msg += f", got {got!r}"
        super().__init__(msg)


class ConfigError(UserError):
    """A bad engine, scenario or node parameter file."""
