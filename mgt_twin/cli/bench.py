"""``mgt-twin bench``: the speed figures (medians and ratios; never timed tests)."""
from __future__ import annotations

import json
import os
import subprocess
import sys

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
    p.add_argument("--against", metavar="REV",
                   help="also time the kernel step of git commit REV, alternately with this tree in fresh "
                        "interpreters (kernel_step_us, kernel_step_us_against, step_cost_ratio)")
    p.add_argument("--base", metavar="REV0",
                   help="with --against: time commit REV0 instead of this tree (e.g. a change and its parent)")
    p.add_argument("--against-rounds", type=a.positive_int, default=3, metavar="N",
                   help="alternating rounds for --against (default 3)")
    p.add_argument("--against-ensemble", action="store_true",
                   help="with --against: each round also runs the --ensemble-n engines once in each tree "
                        "(ensemble_sim_seconds_per_second_rounds, ..._against_rounds, ensemble_ratio)")
    p.add_argument("--diagnosis-cases", type=a.non_negative_int, default=0, metavar="N",
                   help="also run bench-diagnosis with N cases and report its metrics (40 cases: ~20 min here)")
    p.add_argument("--soak", type=a.positive_int, default=None, metavar="STEPS", nargs="?", const=1_000_000,
                   help="instead of the speed figures: the soak of the live graph, the four nodes in lockstep for "
                        "STEPS plant steps (default 1,000,000: 2.8 h simulated, about 6 min here); samples "
                        "lost, node memory growth, step latency of the first and last tenth")


def run(args) -> int:
    from ..errors import UserError
    if args.soak is not None:
        return _soak(args)
    from ..studies.benchmark import bench
    if args.base and not args.against:
        raise UserError("--base", "REV0", "--against REV as well (--base names the tree compared with REV)", args.base)
    if args.against_ensemble and not args.against:
        raise UserError("--against-ensemble", "--against", "REV as well (the ensemble is timed against REV)")
    if args.against:            # checked (and the tree exported) before the long figures
        from ..studies.revision_bench import against
        versus = against(args.against, repeats=args.repeats, rounds=args.against_rounds, base=args.base,
                         ensemble_n=args.ensemble_n if args.against_ensemble else 0)
    res = bench(a.load(args), repeats=args.repeats, ensemble_n=args.ensemble_n)
    if not args.no_live:
        try:
            from ..ros.live_benchmark import bench_live
            res.update(bench_live())
        except Exception as exc:  # noqa: BLE001 - no ROS runtime here: say so, keep the core figures
            res["live_error"] = f"{type(exc).__name__}: {exc}"
    if not args.no_studies:
        # each study in a fresh process: a calibration after the ensemble benchmark in one
        # process trips numba's cache loader (SystemError from _numba_unpickle)
        for mod, fn in (("mgt_twin.studies.benchmark", "calibrate_bench"),
                        ("mgt_twin.diagnosis.benchmark", "diagnose_seconds")):
            res.update(_study(mod, fn, args.config))
    if args.against:
        res.update(versus)
    if args.diagnosis_cases:
        res.update(_study("mgt_twin.diagnosis.benchmark", "bench_figures", args.config, n_cases=args.diagnosis_cases))
    from .startup import startup_figures
    res.update(startup_figures())
    res["load_average_1min"] = round(os.getloadavg()[0], 2)      # how loaded the machine was
    print(json.dumps(res, indent=2) if args.json else res)
    return 0


def _study(module: str, func: str, config: str | None, **kw) -> dict:
    """``func(cfg=..., **kw)`` of ``module`` in a new interpreter; its JSON figures (or the error)."""
    extra = "".join(f", {k}={v!r}" for k, v in kw.items())
    code = ("import json, mgt_twin.effects; from mgt_twin.model.config import load_config; "
            f"from {module} import {func}; print(json.dumps({func}(cfg=load_config({config!r}){extra})))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        return {f"{func}_error": (proc.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _soak(args) -> int:
    """``bench --soak STEPS``: :func:`mgt_twin.ros.soak.soak` and the machine's load."""
    from ..ros.soak import SoakFailed, soak
    try:
        res = soak(args.soak, progress=lambda line: print(line, file=sys.stderr, flush=True))
    except SoakFailed as exc:
        print(f"error: bench --soak: {exc}", file=sys.stderr)
        return 1
    res["load_average_1min"] = round(os.getloadavg()[0], 2)
    print(json.dumps(res, indent=2) if args.json else res)
    return 0
