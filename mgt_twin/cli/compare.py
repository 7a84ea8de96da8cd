"""``mgt-twin compare BAG``: the twin against a bench bag (Eq. 22 errors, Table 2 bands)."""
from __future__ import annotations

import json

from . import args as a

HELP = "validate the twin against a bench bag (Eq. 22 errors, Table 2 bands)"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--effect", action="append", default=None, help="effects to switch on in the twin")
    p.add_argument("--out", default=None, help="write the full JSON result here ('-': stdout)")
    p.add_argument("--json", action="store_true", help="print the JSON result (default)")
    p.add_argument("--allow-nan", action="store_true", help="mask NaN samples instead of rejecting the bag")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write the report for people (index.md, Fig. 7 chart, a PNG per signal) into DIR")
    p.add_argument("--closed-loop", action="store_true",
                   help="fuel from the twin's TOT controller where the bag's cmd/fuel_closed_loop is true "
                        "(default: the measured fuel, open loop)")


def run(args) -> int:
    """Print the JSON result (only its ``overall`` part when ``--out`` names a file; with
    ``--out -`` the full result is the one document on stdout); with
    ``--report DIR`` also write the report for people (:mod:`mgt_twin.validation.report`).
    A progress bar runs on stderr (when stderr is a terminal, or with ``MGT_TWIN_PROGRESS=1``).
    """
    from ..atomic import check_writable, is_stdout, write_text
    out = check_writable(args.out, "--out") if args.out else None
    report_dir = getattr(args, "report", None)
    if report_dir:
        check_writable(report_dir, "--report", kind="dir")
    from ..effects import parse_effects
    from ..validation.compare import compare
    from ..validation.progress import Progress
    cfg = a.load(args)
    effects = parse_effects(args.effect)
    with Progress() as prog:
        res = compare(args.bag, cfg, effects, allow_nan=args.allow_nan, return_series=bool(report_dir),
                      progress=prog, closed_loop=bool(getattr(args, "closed_loop", False)))
        if report_dir:
            from ..validation.report import write_report
            res["overall"]["report"] = str(write_report(res, report_dir, progress=prog.stage("report")))
    res.pop("_series", None)
    text = json.dumps(res, indent=2)
    if out is not None:
        write_text(out, text, option="--out")
    if out is None:
        print(text)
    elif not is_stdout(out):
        print(json.dumps(res["overall"], indent=2))
    return 0
