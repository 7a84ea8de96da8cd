"""One progress bar over the stages of a comparison (read bag, initial state, simulate, score, report).

The bar goes to stderr, so ``--json`` output on stdout stays clean.  It is shown when
stderr is a terminal; ``MGT_TWIN_PROGRESS=1`` forces it on (``0`` off) -- e.g. to see it
through a pipe.  ``leave=False``: the bar is erased when the run ends, so a following
``error: ...`` line stays the only line on stderr.
"""
from __future__ import annotations

import os
import sys

# relative weights of the stages: roughly their share of the wall time on a 400 s bag
STAGES = {"reading bag": 0.30, "initial state": 0.10, "simulating": 0.20, "scoring": 0.05, "report": 0.35}


def enabled_by_default() -> bool:
    env = os.environ.get("MGT_TWIN_PROGRESS", "").strip().lower()
    if env in ("1", "true", "yes", "on"):
        return True
    if env in ("0", "false", "no", "off"):
        return False
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


class Progress:
    """``prog.stage(name)(fraction)`` moves the bar; a disabled ``Progress`` does nothing.

    Stages not used by a run (no report) simply leave the bar short of 100 % until
    :meth:`close`, which fills it.
    """

    def __init__(self, enabled: bool | None = None, stages: dict[str, float] | None = None) -> None:
        self.enabled = enabled_by_default() if enabled is None else bool(enabled)
        w = dict(stages or STAGES)
        tot = sum(w.values())
        self._start, acc = {}, 0.0
        for k, v in w.items():
            self._start[k] = (acc / tot, v / tot)
            acc += v
        self._bar = None
        self._pos = 0.0
        if self.enabled:
            from tqdm import tqdm
            self._bar = tqdm(total=1000, file=sys.stderr, leave=False, dynamic_ncols=True, mininterval=0.2,
                             bar_format="{desc:<14} {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def stage(self, name: str):
        """A callable ``advance(fraction in [0, 1])`` for stage ``name``."""
        a, w = self._start.get(name, (self._pos, 0.0))
        if self._bar is not None:
            self._bar.set_description_str(name, refresh=True)
        self._set(a)

        def advance(frac: float) -> None:
            self._set(a + w * min(max(float(frac), 0.0), 1.0))
        return advance

    def _set(self, pos: float) -> None:
        if pos < self._pos:
            return
        self._pos = pos
        if self._bar is not None:
            n = int(round(1000 * pos))
            if n > self._bar.n:
                self._bar.update(n - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._set(1.0)
            self._bar.close()
            self._bar = None

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


NULL = Progress(enabled=False)
