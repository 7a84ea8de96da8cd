"""``mgt-twin play BAG``: publish a bench bag's readings live, at their recorded pace."""
from __future__ import annotations

import json
import os

from . import args as a

HELP = "publish a bench bag's measured/* and cmd/* readings live under a namespace (a bench for shadow)"


def add_arguments(p) -> None:
    p.add_argument("bag", help="bag directory or .mcap")
    p.add_argument("--namespace", default="/mgt", metavar="NS", help="publish under NS (default /mgt): "
                   "NS/measured/<signal>, NS/cmd/<command>")
    p.add_argument("--rate", type=a.positive, default=1.0, help="times the recorded pace (default 1: real time)")
    p.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                   help="hold the first message until every topic has N subscribers (at most 30 s)")
    p.add_argument("--duration", type=a.positive, default=None, metavar="S", help="play only the bag's first S seconds")
    p.add_argument("--silence", action="append", default=[], metavar="SIGNAL:T0:T1",
                   help="leave out SIGNAL's messages over [T0, T1) s of bag time: an instrument falling silent "
                        "(repeatable)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: the environment's, or 0)")
    p.add_argument("--json", action="store_true", help="print what was played as JSON")


def run(args) -> int:
    import signal

    from ..errors import UserError
    from ..ros.launcher import check_namespace
    from ..ros.player import play
    ns = check_namespace(args.namespace)
    if args.wait_subscribers < 0:
        raise UserError("command line", "--wait-subscribers", "a count >= 0", args.wait_subscribers)
    dom = args.domain_id if args.domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    if not 0 <= dom <= 232:
        raise UserError("command line", "--domain-id", "a ROS_DOMAIN_ID in [0, 232]", dom)
    silence = [_silence(item) for item in args.silence]
    stop: list = []
    old = {s: signal.signal(s, lambda n, _f: stop.append(n)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        res = play(args.bag, namespace=ns, rate=args.rate, wait_subscribers=args.wait_subscribers, domain_id=dom,
                   stop=stop, duration_s=args.duration, silence=tuple(silence))
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    print(json.dumps(res, indent=2) if args.json else
          f"played {res['messages']} messages of {res['bag']} on {res['topics']} topics under {ns} "
          f"({res['bag_span_s']:g} s at {args.rate:g}x in {res['wall_s']:g} s)")
    return 0


def _silence(item: str) -> tuple[str, float, float]:
    from ..errors import UserError
    from ..model.contract import load_contract
    name, _, rest = item.partition(":")
    t0, _, t1 = rest.partition(":")
    try:
        lo, hi = float(t0), float(t1)
    except ValueError:
        lo = hi = float("nan")
    if name not in load_contract().signals or not 0.0 <= lo < hi:
        raise UserError("command line", f"--silence {item}", "SIGNAL:T0:T1 with a contract signal and "
                        "0 <= T0 < T1 (s of bag time)", item)
    return name, lo, hi
