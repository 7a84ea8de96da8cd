"""``mgt-twin bench-diagnosis [--cases N] [--seed S] [--json]``: the hidden-effect benchmark."""
from __future__ import annotations

import json
import sys

from . import args as a

HELP = "hidden-effect benchmark of diagnose (detection, false alarms, isolation, magnitude)"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--cases", type=a.positive_int, default=40, help="number of cases (default 40)")
    p.add_argument("--seed", type=a.non_negative_int, default=0, help="seed of the case draw")
    p.add_argument("--truth", choices=("independent", "twin-variant"), default="independent",
                   help="the truth engine: independent (mgt_truth, an engine the twin was not built from; "
                        "default) or twin-variant (the twin's equations with other numbers)")
    p.add_argument("--json", action="store_true", help="print the full JSON (cases and metrics)")
    p.add_argument("--out", default=None, help="also write the JSON to this file ('-': the full JSON on stdout)")


def run(args) -> int:
    from ..atomic import check_writable, is_stdout, write_text
    out = check_writable(args.out, "--out") if args.out else None
    from ..diagnosis.benchmark import bench_diagnosis

    def show(row: dict) -> None:
        print(f"case {row['case']:3d} {row['kind']:10s} {row['scenario']:17s} {row['verdict']:15s} "
              f"top1 {'ok ' if row['top1_correct'] else '-- '} {row['seconds']:6.1f} s  {', '.join(row['truth'])}",
              file=sys.stderr, flush=True)
        print("row " + json.dumps(row), file=sys.stderr, flush=True)     # the cases so far, if the run is cut
    res = bench_diagnosis(args.cases, args.seed, a.load(args), progress=show, truth=args.truth)
    text = json.dumps(res, indent=2)
    if out is not None:
        write_text(out, text, option="--out")
    if not is_stdout(out):
        print(text if args.json else json.dumps(res["metrics"], indent=2))
    return 0
