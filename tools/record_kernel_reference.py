"""Record the kernel's reference outputs: ``test/data/kernel_reference.json``.

``test/test_channels.py`` and ``test/test_cpu_targets.py`` compare the kernel with this file
within stated tolerances (a regression check of the model's arithmetic against the commit
that wrote it).  It holds the outputs ``Y.TIME .. Y.TOT_REF`` of the shipped ``hot_start``
run at every 10th sample (1 s apart) and of the nominal steady point, each float written
with ``repr`` so it reads back exactly, plus the commit and machine it was recorded on.

A deliberate change of the kernel's arithmetic (a new model version) re-records it::

    .venv/bin/python tools/record_kernel_reference.py        # writes test/data/kernel_reference.json

and the commit message says by how much the outputs moved (``--diff`` prints it against
the file before writing).
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "test" / "data" / "kernel_reference.json"
BASELINE_COLS = 49        # Y.TIME .. Y.TOT_REF: the outputs every model version has
EVERY = 10                # hot start rows kept: one per second


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def reference() -> dict:
    """The outputs this checkout's kernel gives (hot start rows, steady point)."""
    sys.path.insert(0, str(ROOT))
    from mgt_twin.model.config import load_config
    from mgt_twin.model.simulate import run_scenario
    from mgt_twin.model.steady import steady_state
    cfg = load_config(ROOT / "config" / "micro10.yaml")
    hot = run_scenario("hot_start", cfg).y[0][::EVERY, :BASELINE_COLS]
    steady = steady_state(cfg).y[:BASELINE_COLS]
    return {"hot_start_every_10th": [[float(v) for v in r] for r in hot],
            "steady_nominal": [float(v) for v in steady]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--diff", action="store_true", help="print the largest relative change against --out first")
    a = ap.parse_args(argv)
    ref = reference()
    if a.diff and a.out.exists():
        import numpy as np
        old = json.loads(a.out.read_text())
        for key in ("hot_start_every_10th", "steady_nominal"):
            o, n = np.asarray(old[key]), np.asarray(ref[key])
            rel = np.abs(n - o) / np.maximum(np.abs(o), 1e-300)
            print(f"{key}: largest relative change {np.nanmax(rel):.3e}")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    doc = {"what": "kernel outputs Y.TIME..Y.TOT_REF: hot_start every 10th sample, nominal steady point",
           "recorded_on": {"commit": commit, "cpu": _cpu(), "machine": platform.machine()},
           "columns": BASELINE_COLS, **ref}
    a.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
