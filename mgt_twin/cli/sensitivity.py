"""``mgt-twin sensitivity``: eta_el against the isentropic efficiencies (paper, Results)."""
from __future__ import annotations

import json

from . import args as a

HELP = "eta_el sensitivity to isentropic efficiencies"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--json", action="store_true")


def run(args) -> int:
    from ..studies.sensitivity import PAPER_POINTS, sensitivity
    res = sensitivity(a.load(args))
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"{'component':12s} {'drop %':>7s} {'twin pp':>8s} {'paper pp':>9s}")
        for comp, vals in res.items():
            for k, v in vals.items():
                print(f"{comp:12s} {k:>7s} {v:8.2f} {PAPER_POINTS[comp][k]:9.2f}")
    return 0
