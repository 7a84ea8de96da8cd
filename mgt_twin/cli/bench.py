"""``mgt-twin bench``: the speed figures (medians and ratios; never timed tests)."""
from __future__ import annotations

import json
import os

from . import args as a

HELP = "benchmarks"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--json", action="store_true")
    p.add_argument("--repeats", type=a.positive_int, default=5)
    p.add_argument("--ensemble-n", type=a.positive_int, default=256)
    p.add_argument("--no-live", action="store_true", help="skip the live ROS 2 graph figures")
    p.add_argument("--no-studies", action="store_true",
                   help="skip calibrate_seconds and diagnose_seconds (a calibration and a diagnosis, minutes)")


def run(args) -> int:
    from ..studies.benchmark import bench
    res = bench(a.load(args), repeats=args.repeats, ensemble_n=args.ensemble_n)
    if not args.no_live:
        try:
            from ..ros.live_benchmark import bench_live
            res.update(bench_live())
        except Exception as exc:  # noqa: BLE001 - no ROS runtime here: say so, keep the core figures
            res["live_error"] = f"{type(exc).__name__}: {exc}"
    if not args.no_studies:
        from ..diagnosis.benchmark import diagnose_seconds
        from ..studies.benchmark import calibrate_bench
        res.update(calibrate_bench(cfg=a.load(args)))
        res.update(diagnose_seconds(cfg=a.load(args)))
    from .startup import startup_figures
    res.update(startup_figures())
    res["load_average_1min"] = round(os.getloadavg()[0], 2)      # how loaded the machine was
    print(json.dumps(res, indent=2) if args.json else res)
    return 0
