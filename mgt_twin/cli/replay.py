"""``mgt-twin replay BAG``: a bench bag through the live ROS graph on /clock, scored like compare."""
from __future__ import annotations

import json

from . import args as a

HELP = "replay a bench bag through the live ROS graph (/clock) and score it like compare"


def add_arguments(p) -> None:
    a.add_config(p)
    a.add_effect(p)
    p.add_argument("bag", help="bag directory or .mcap")
    p.add_argument("--rate", type=a.positive, default=10.0, help="simulated s per wall s (ceiling; paced /clock)")
    p.add_argument("--out", metavar="DIR", help="result bag of the twin's true outputs (same contract)")
    p.add_argument("--duration", type=a.positive, metavar="S", help="replay only the bag's first S seconds")
    p.add_argument("--force", action="store_true", help="replace an existing --out folder")


def run(args) -> int:
    """Print the JSON of compare plus ``overall.replay``."""
    from ..atomic import check_writable
    if args.out:
        check_writable(args.out, "--out", kind="dir", overwrite=args.force)
    import tempfile

    from ..model.config import load_config
    from ..ros.replay import replay
    cfg = a.load_with_effects(args)
    keep = None
    if cfg.effects:               # the nodes read a config file: give them one with the effects section
        keep = tempfile.TemporaryDirectory(prefix="mgt_twin_effects_")
        cfg = load_config(cfg.write_with_effects(keep.name))
    res = replay(args.bag, rate=args.rate, cfg=cfg, out=args.out, duration=args.duration,
                 overwrite=args.force)
    if keep is not None:
        keep.cleanup()
    print(json.dumps(res, indent=2))
    return 0
