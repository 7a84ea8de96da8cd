"""``mgt-twin bench-diagnosis [--cases N] [--seed S] [--json] [--resume]``: the hidden-effect benchmark.

Every finished case is stored in a checkpoint as it finishes (:mod:`mgt_twin.jobs.checkpoint`;
``--checkpoint PATH``, default a file per run in the user's cache folder, named on stderr
at the start); a run killed part-way continues with the same command and ``--resume``,
and prints the JSON an uninterrupted run prints (timings aside).  The checkpoint goes when
the run completes.  ``--workers N`` / ``--scheduler ADDRESS`` run the cases on a Dask
cluster (:mod:`mgt_twin.jobs.scaleout`): the same JSON, order included.
"""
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
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run of the same options from its checkpoint")
    p.add_argument("--checkpoint", default=None, metavar="PATH",
                   help="the checkpoint file (default: one per run in the user's cache folder)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=a.positive_int, default=1, metavar="N",
                   help="run the cases on a local Dask cluster of N worker processes (default 1: in this process)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the cases on an existing Dask cluster (e.g. tcp://host:8786)")


def run(args) -> int:
    from ..atomic import check_writable, is_stdout, write_text
    out = check_writable(args.out, "--out") if args.out else None
    from ..diagnosis.benchmark import bench_diagnosis, checkpoint_key
    from ..jobs.checkpoint import Checkpoint, default_path
    cfg = a.load(args)
    key = checkpoint_key(args.seed, args.truth, cfg)
    where = (check_writable(args.checkpoint, "--checkpoint", stdout=False) if args.checkpoint
             else default_path("bench-diagnosis", key))
    ck = Checkpoint(where, key, resume=args.resume)
    print(f"bench-diagnosis: checkpoint {where}"
          + (f" ({ck.resumed} finished cases resumed)" if ck.resumed else " (resume a cut run with --resume)"),
          file=sys.stderr, flush=True)

    def show(row: dict, resumed: bool = False) -> None:
        took = "checkpoint" if resumed else f"{row['seconds']:6.1f} s"
        print(f"case {row['case']:3d} {row['kind']:10s} {row['scenario']:17s} {row['verdict']:15s} "
              f"top1 {'ok ' if row['top1_correct'] else '-- '} {took}  {', '.join(row['truth'])}",
              file=sys.stderr, flush=True)
    res = bench_diagnosis(args.cases, args.seed, cfg, progress=show, truth=args.truth, checkpoint=ck,
                          workers=args.workers, scheduler=args.scheduler)
    text = json.dumps(res, indent=2)
    if out is not None:
        write_text(out, text, option="--out")
    if not is_stdout(out):
        print(text if args.json else json.dumps(res["metrics"], indent=2))
    left = ck.finish()
    if left:
        print(f"bench-diagnosis: {left}", file=sys.stderr)
    return 0
