"""``mgt-twin diagnose BAG``: which candidate effect is the twin missing?"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import UserError
from . import args as a

HELP = "which candidate effect is the twin missing? fit each to a bench bag, rank them"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--effects", default=None, metavar="NAME[,NAME]", help="try only these effects (default: all)")
    p.add_argument("--effect", action="append", default=[], metavar="NAME:key=value",
                   help="an effect the twin already carries (found before, or known): search for what is "
                        "missing besides it (repeatable)")
    p.add_argument("--json", action="store_true", help="print the JSON result (default; the table goes to stderr)")
    p.add_argument("--out", default=None, help="write the full JSON result here (atomically; '-': stdout)")
    p.add_argument("--closed-loop", action="store_true", help="passed to compare: fuel from the twin's TOT controller")
    p.add_argument("--single-round", action="store_true",
                   help="the older one-effect search (explained/partial/instrument/none only)")
    p.add_argument("--reference", default=None, metavar="BAG",
                   help="a run of the healthy engine on the same schedule: its residual is the twin's known "
                        "model error, so the diagnosis explains what changed since that run")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write the ranking, before/after reports of the chosen effects and the verdict paragraph")
    p.add_argument("--write-config", default=None, metavar="OUT.yaml",
                   help="write the engine config with the found effects in its effects: section")


def run(args) -> int:
    """The JSON result goes to stdout (only the verdict part when ``--out`` is given, the
    full result then in the file, written atomically); the table and the suggested next
    command go to stderr, so stdout stays clean JSON (with ``--out -`` the full result is
    its one document).
    """
    from ..atomic import check_writable, is_stdout, write_text
    out = check_writable(args.out, "--out") if args.out else None
    if not Path(args.bag).exists():
        raise UserError(str(args.bag), "BAG", "an existing bag directory or .mcap file")
    if getattr(args, "reference", None) and not Path(args.reference).exists():
        raise UserError(str(args.reference), "--reference", "an existing bag directory or .mcap file")
    from ..diagnosis.search import diagnose, parse_names, progress_stages, render_table
    from ..effects import parse_effects
    from ..validation.progress import Progress
    names = parse_names(getattr(args, "effects", None))
    cfg = a.load(args)
    given = parse_effects(getattr(args, "effect", None) or [])
    both = sorted({e.name for e in given} & set(names or ()))
    if both:
        raise UserError("--effects", "names", "effects not already given with --effect (a given effect is part of the "
                        "twin, not a candidate)", ",".join(both))
    if not getattr(args, "single_round", False):
        from ..diagnosis.trusted import run_cli
        return run_cli(args, cfg, names, given, out)
    with Progress(stages=progress_stages(names, {e.name for e in given})) as prog:
        res = diagnose(args.bag, cfg, names, closed_loop=bool(args.closed_loop), progress=prog, given=given)
    text = json.dumps(res, indent=2)
    if out is not None:
        write_text(out, text, option="--out")
    if out is not None and not is_stdout(out):
        keys = ("bag", "baseline", "verdict", "suggestion", "next_command", "message")
        print(json.dumps({k: res[k] for k in keys} | {"out": str(out)}, indent=2))
    elif out is None:
        print(text)
    print(render_table(res), file=sys.stderr)
    return 0
