"""The lockstep plant's step latency as a log-binned histogram (plain Python, no rclpy).

The soak (``mgt-twin bench --soak``) asks for the step latency's p50 / p99 / max in the
first and the last tenth of a run of a million steps.  Keeping every step's time would
grow with the run -- the very thing the soak measures -- so the plant keeps a fixed
histogram of the wall time between two consecutive steps (head published to head
published: the loop's round trip plus the step), cumulative since its start, and
publishes it on /diagnostics (``step_latency_hist``).  A reader takes two snapshots and
subtracts them to get any window's histogram (:func:`window`), and reads quantiles off it
(:func:`quantile`).

Bins are logarithmic, ``BINS_PER_DECADE`` per decade from ``LO_S`` to ``HI_S`` (with an
underflow and an overflow bin), so a quantile is known to within one bin: a factor
10 ** (1 / 20) = 1.122, i.e. +-6 % around the bin's geometric centre, which is what is
reported.  That resolves the 1.2x growth the soak checks for.
"""
from __future__ import annotations

import math

LO_S = 1e-5                # s, the lowest bin edge (10 us)
HI_S = 100.0               # s, the highest bin edge
BINS_PER_DECADE = 20
N_BINS = int(round(math.log10(HI_S / LO_S) * BINS_PER_DECADE)) + 2       # + underflow, overflow


def bin_of(seconds: float) -> int:
    """The bin of a latency: 0 below ``LO_S``, ``N_BINS - 1`` at or above ``HI_S``."""
    if not seconds >= LO_S:
        return 0
    i = int(math.log10(seconds / LO_S) * BINS_PER_DECADE) + 1
    return min(i, N_BINS - 1)


def centre_s(i: int) -> float:
    """The geometric centre of bin ``i`` (its edge for the under- and overflow bins), s."""
    if i <= 0:
        return LO_S
    if i >= N_BINS - 1:
        return HI_S
    return LO_S * 10 ** ((i - 0.5) / BINS_PER_DECADE)


class StepLatency:
    """Cumulative histogram of the wall time between consecutive steps."""

    def __init__(self) -> None:
        self.counts = [0] * N_BINS
        self.n = 0
        self.max_s = 0.0
        self._last: float | None = None

    def mark(self, now: float) -> None:
        """A step's head is out at wall time ``now`` (s, monotonic)."""
        if self._last is not None:
            dt = now - self._last
            self.counts[bin_of(dt)] += 1
            self.n += 1
            if dt > self.max_s:
                self.max_s = dt
        self._last = now

    def encode(self) -> str:
        """The non-empty bins as ``bin:count`` pairs, space separated (a diagnostics value)."""
        return " ".join(f"{i}:{c}" for i, c in enumerate(self.counts) if c)


def decode(text: str) -> list[int]:
    """The counts of :meth:`StepLatency.encode`'s text."""
    counts = [0] * N_BINS
    for pair in text.split():
        i, c = pair.split(":")
        counts[int(i)] = int(c)
    return counts


def window(before: list[int], after: list[int]) -> list[int]:
    """The histogram of the steps between two cumulative snapshots."""
    return [b - a for a, b in zip(before, after)]


def quantile(counts: list[int], q: float) -> float | None:
    """The ``q`` quantile (0..1) of a histogram, s (the centre of its bin); None if empty."""
    n = sum(counts)
    if n == 0:
        return None
    rank = q * (n - 1)
    seen = 0
    for i, c in enumerate(counts):
        seen += c
        if seen > rank:
            return centre_s(i)
    return centre_s(N_BINS - 1)


def summary(counts: list[int], slower_than_s: float) -> dict:
    """p50, p99 and max (ms, bin centres) of a window and the steps slower than ``slower_than_s``."""
    top = max((i for i, c in enumerate(counts) if c), default=None)
    edge = bin_of(slower_than_s)
    return {"steps": sum(counts),
            "p50_ms": _ms(quantile(counts, 0.50)), "p99_ms": _ms(quantile(counts, 0.99)),
            "max_ms": _ms(None if top is None else centre_s(top)),
            "slower_than_real_time": sum(counts[edge + 1:])}


def _ms(s: float | None) -> float | None:
    return None if s is None else round(s * 1e3, 4)
