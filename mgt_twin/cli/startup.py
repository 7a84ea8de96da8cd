"""Start-up figures of the command line, for ``mgt-twin bench`` (never a timed test)."""
from __future__ import annotations

import statistics
import subprocess
import sys
import time

REPEATS = 5


def _median_wall(cmd: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=False)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def startup_figures(repeats: int = REPEATS) -> dict:
    """Median wall time of ``mgt-twin --help`` and of a refused argument, in new processes.

    Both must come back at once: the parser imports no command's work modules (numba,
    scipy, the kernel), only ``argparse`` and the command modules' argument lists.
    """
    py = [sys.executable, "-m", "mgt_twin.cli"]
    bare = _median_wall([sys.executable, "-c", "pass"], repeats)
    return {
        "cli_help_seconds": round(_median_wall(py + ["--help"], repeats), 3),
        "cli_bad_argument_seconds": round(_median_wall(py + ["steady", "--speed-rpm", "nan"], repeats), 3),
        "python_start_seconds": round(bare, 3),
    }
