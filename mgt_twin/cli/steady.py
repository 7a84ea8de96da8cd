"""``mgt-twin steady``: one steady operating point (Table 1)."""
from __future__ import annotations

import json

from ..errors import UserError
from . import args as a

HELP = "steady operating point (Table 1)"
MAX_SPEED_FRAC = 1.5      # a set point beyond 1.5 x design speed is a typo, not an operating point


def add_arguments(p) -> None:
    a.add_config(p)
    a.add_effect(p)
    p.add_argument("--json", action="store_true")
    p.add_argument("--speed-rpm", type=a.positive, default=None)
    p.add_argument("--tot-c", type=a.celsius, default=None, help="TOT reference in degC (default: design)")


def run(args) -> int:
    from ..model.steady import steady_state
    from ..units import c_to_k
    cfg = a.load_with_effects(args)
    if args.speed_rpm is not None and args.speed_rpm > MAX_SPEED_FRAC * cfg["design.speed_rpm"]:
        raise UserError("--speed-rpm", "value", f"a speed up to {MAX_SPEED_FRAC} x design "
                        f"({MAX_SPEED_FRAC * cfg['design.speed_rpm']:.0f} rpm)", args.speed_rpm)
    pt = steady_state(cfg, speed_rpm=args.speed_rpm, tot_ref_k=None if args.tot_c is None else c_to_k(args.tot_c))
    summary = pt.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for k, v in summary.items():
            if k != "stations":
                print(f"{k:32s} {v}")
    return 0
