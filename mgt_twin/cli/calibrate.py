"""``mgt-twin calibrate``: refit the calibrated numbers of the config to Table 1."""
from __future__ import annotations

import json

from . import args as a

HELP = "fit calibrated parameters to Table 1"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--write", action="store_true", help="write the values back into the config")


def run(args) -> int:
    from ..studies.calibrate import calibrate, write
    cfg = a.load(args)
    values = calibrate(cfg)
    if args.write:
        write(cfg.path, values)
    print(json.dumps(values, indent=2))
    return 0
