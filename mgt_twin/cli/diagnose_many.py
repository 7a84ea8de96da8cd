"""``mgt-twin diagnose-many BAG... [--workers N | --scheduler ADDRESS]``: a fleet's runs, one JSON line each.

Every bag is diagnosed as ``mgt-twin diagnose BAG`` does it (:mod:`mgt_twin.diagnosis.fleet`),
on a Dask cluster with ``--workers``/``--scheduler``.  stdout carries one JSON document per
line, per bag in the order given (JSON Lines): the verdict, the chosen effects, J and the
signals within band before and after (``--full``: the whole result).  A bag that cannot be
read or judged gets a line ``{"bag": ..., "error": ...}`` and the others go on; the exit
code is then 2.  Bags that do not exist are refused before any work, in one line.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import UserError
from . import args as a

HELP = "diagnose many bags (a fleet's runs): one JSON line per bag, on a Dask cluster if asked"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("bags", nargs="+", metavar="BAG", help="rosbag2 directories or .mcap files")
    p.add_argument("--effects", default=None, metavar="NAME[,NAME]", help="try only these effects (default: all)")
    p.add_argument("--effect", action="append", default=[], metavar="NAME:key=value",
                   help="an effect every twin already carries (repeatable)")
    p.add_argument("--closed-loop", action="store_true", help="fuel from the twin's TOT controller")
    p.add_argument("--full", action="store_true", help="each line the whole diagnose result, not its summary")
    p.add_argument("--out", default=None, help="also write the lines to this file (atomically, at the end)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=a.positive_int, default=1, metavar="N",
                   help="diagnose on a local Dask cluster of N worker processes (default 1: in this process)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS", help="diagnose on an existing Dask cluster")


def run(args) -> int:
    from ..atomic import check_writable, is_stdout, write_text
    from ..diagnosis.fleet import bag_line
    from ..diagnosis.search import parse_names
    from ..effects import parse_effects
    from ..jobs.scaleout import run as run_cases
    out = check_writable(args.out, "--out") if args.out else None
    missing = [b for b in args.bags if not Path(b).exists()]
    if missing:
        raise UserError(str(missing[0]), "BAG", "an existing bag directory or .mcap file"
                        + (f" ({len(missing)} of {len(args.bags)} bags do not exist)" if len(missing) > 1 else ""))
    names = parse_names(args.effects)
    parse_effects(args.effect)                      # a bad --effect is refused now, not in every worker
    cfg = a.load(args)
    lines: list[str | None] = [None] * len(args.bags)
    shown = {"next": 0}

    def done(i, row):
        lines[i] = json.dumps(row)
        print(f"{row['bag']}: {row.get('verdict') or 'error: ' + row['error']}", file=sys.stderr, flush=True)
        while shown["next"] < len(lines) and lines[shown["next"]] is not None:     # stdout in the order given
            print(lines[shown["next"]], flush=True)
            shown["next"] += 1
    rows = run_cases(bag_line, list(args.bags), args=(cfg, names, tuple(args.effect), bool(args.closed_loop),
                                                          bool(args.full)),
                     workers=args.workers, scheduler=args.scheduler, on_result=done)
    if out is not None and not is_stdout(out):
        write_text(out, "".join(ln + "\n" for ln in lines), option="--out")
    return 2 if any("error" in r for r in rows) else 0
