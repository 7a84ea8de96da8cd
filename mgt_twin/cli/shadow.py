"""``mgt-twin shadow --bench NS --out RESULT``: the twin beside a running bench."""
from __future__ import annotations

import json
import os

from . import args as a

HELP = "follow a live bench's topics with the twin: residuals on /diagnostics, a result bag, compare's figures"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--bench", required=True, metavar="NS", help="the bench's namespace: NS/measured/*, NS/cmd/*")
    p.add_argument("--out", required=True, metavar="RESULT", help="result bag to write (bench readings and the "
                   "twin's beside them; its compare gives the same figures)")
    p.add_argument("--twin-namespace", default=None, metavar="NS", help="where the twin's readings go "
                   "(default <bench>/twin: <bench>/twin/measured/*)")
    p.add_argument("--closed-loop", action="store_true", help="the twin's own TOT loop where the bench says "
                   "closed loop (default: the measured fuel drives it)")
    p.add_argument("--idle", type=a.positive, default=5.0, metavar="S", help="stop when the bench has been "
                   "silent for S wall seconds (default 5)")
    p.add_argument("--wait", type=a.positive, default=60.0, metavar="S",
                   help="wait at most S wall seconds for the bench's first reading (default 60)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: the environment's, or 0)")
    p.add_argument("--force", action="store_true", help="replace an existing RESULT folder")
    p.add_argument("--json", action="store_true", help="print the full summary as JSON")


def run(args) -> int:
    import signal

    from ..atomic import check_writable
    from ..errors import UserError
    from ..ros.launcher import check_namespace
    from ..ros.shadow import Shadow
    bench = check_namespace(args.bench)
    twin_ns = check_namespace(args.twin_namespace) if args.twin_namespace else None
    if twin_ns == bench:
        raise UserError("command line", "--twin-namespace", "a namespace other than the bench's", twin_ns)
    check_writable(args.out, "--out", kind="dir", overwrite=args.force)
    dom = args.domain_id if args.domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    if not 0 <= dom <= 232:
        raise UserError("command line", "--domain-id", "a ROS_DOMAIN_ID in [0, 232]", dom)
    cfg = a.load(args)
    stop: list = []
    old = {s: signal.signal(s, lambda n, _f: stop.append(n)) for s in (signal.SIGINT, signal.SIGTERM)}
    sh = Shadow(cfg, bench, twin_ns, closed_loop=args.closed_loop, domain_id=dom, idle_s=args.idle)
    try:
        sh.run(stop, first_wait_s=args.wait)
        res = sh.finish(args.out, overwrite=args.force)
    finally:
        sh.close()
        for s, h in old.items():
            signal.signal(s, h)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        o = res["overall"]
        print(f"shadowed {bench}: {o['signals_within_uncertainty']} of {o['signals_scored']} signals within band, "
              f"{res['samples']['stepped']} samples ({res['samples']['held']} held, {res['samples']['late']} late), "
              f"{len(res['flags'])} flag(s); result bag {args.out}")
    return 0
