"""Shared machinery of the fuzz suites: Hypothesis profiles, the per-case time limit, the one-line check.

Profiles: ``fuzz`` (100 examples, derandomized: ``make test`` sees the same cases every run)
and ``fuzz-long`` (1,000 examples, a fresh random draw each run; ``make test-long``).  Each
property test is parametrized with both (:data:`PROFILES`); the long one carries the
``long`` marker, which ``make test`` deselects and ``make test-long`` selects.  The
environment variable ``MGT_TWIN_FUZZ_EXAMPLES`` overrides the long count (e.g. 5000 for a
deeper search).  No example database is kept (``database=None``): every failing case the
suites ever found is written into its test file as an ``@example(...)`` regression.

A case must finish within :data:`CASE_S` seconds: :func:`time_limit` interrupts a hang with
``SIGALRM`` (raised as a ``BaseException`` so that no ``except Exception`` in a parser can
swallow it) and Hypothesis' ``deadline`` reports any case that ran longer (also one stuck in C
code, where the signal waits for it to return).
"""
from __future__ import annotations

import contextlib
import os
import signal
from datetime import timedelta

import pytest
from conftest import ROOT
from hypothesis import HealthCheck, settings
from hypothesis.configuration import set_hypothesis_home_dir

from mgt_twin.errors import UserError

CASE_S = 60.0          # every case (build the input, parse it, check the result) under this
set_hypothesis_home_dir(ROOT / ".pytest_cache" / "hypothesis")     # git-ignored; no database is written

_COMMON = dict(deadline=timedelta(seconds=CASE_S), database=None, print_blob=True,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
                                      HealthCheck.function_scoped_fixture, HealthCheck.large_base_example])
settings.register_profile("fuzz", max_examples=100, derandomize=True, **_COMMON)
settings.register_profile("fuzz-long", max_examples=int(os.environ.get("MGT_TWIN_FUZZ_EXAMPLES", "1000")), **_COMMON)

# every property test: parametrized "profile", once per profile; the long one is marked
PROFILES = pytest.mark.parametrize("profile", [pytest.param("fuzz", id="100"),
                                               pytest.param("fuzz-long", id="1000", marks=pytest.mark.long)])


def run(profile: str, prop) -> None:
    """Run the Hypothesis test ``prop`` (a function made with ``@given`` / ``@example`` inside the
    pytest test, so each profile decorates its own copy) under the settings profile ``profile``."""
    settings(settings.get_profile(profile))(prop)()


class Hang(BaseException):
    """Raised by the alarm: not an ``Exception``, so a parser's ``except Exception`` lets it through."""


def _alarm(signum, frame):
    raise Hang()


@contextlib.contextmanager
def time_limit(seconds: float = CASE_S, what: str = "case"):
    """Fail (AssertionError, which Hypothesis reports with the example) if the block runs longer."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except Hang:
        raise AssertionError(f"{what}: hang (> {seconds:g} s)") from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def check_one_line(exc: BaseException, *sources, kind: type = UserError) -> str:
    """``exc`` is a one-line ``kind`` (a :class:`UserError` by default) that names the file
    (its message starts with one of ``sources``), the field or key and what was expected --
    the ``<source>: <field>: expected <expected>[, got <got>]`` form the CLI prints as
    ``error: ...`` with exit code 2.  Returns the message."""
    assert isinstance(exc, kind), f"{type(exc).__name__} instead of a {kind.__name__}: {exc}"
    msg = str(exc)
    assert "\n" not in msg and "\r" not in msg, f"not one line: {msg!r}"
    assert msg.startswith(tuple(str(s) for s in sources)), f"does not name the file {sources}: {msg!r}"
    assert exc.field and exc.expected, f"names no field or no expectation: {msg!r}"
    assert msg.startswith(f"{exc.source}: {exc.field}: expected {exc.expected}"), msg
    return msg
