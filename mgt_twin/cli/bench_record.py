"""``mgt-twin bench-record``: a synthetic bench run (truth plant + effects + noise) as a bag."""
from __future__ import annotations

import json

from . import args as a

HELP = "record a synthetic bench run (truth plant + effects + noise) as an MCAP bag"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--scenario", required=True, help="hot_start, speed_steps or a scenario YAML")
    p.add_argument("--effect", action="append", default=None,
                   help="name[:key=value,...], repeatable (e.g. turbine_compressor_heat:conductance_w_k=2.5)")
    p.add_argument("--seed", type=a.non_negative_int, default=0)
    p.add_argument("--no-noise", action="store_true")
    a.add_bag_out(p)


def run(args) -> int:
    out = a.bag_out(args)
    from ..effects import parse_effects
    from ..io.synthetic_bench import bench_record
    cfg = a.load(args)
    effects = parse_effects(args.effect)
    path = bench_record(args.scenario, out, effects=effects, seed=args.seed, cfg=cfg, noise=not args.no_noise,
                        overwrite=args.force)
    print(json.dumps({"bag": str(path), "scenario": args.scenario, "seed": args.seed,
                      "effects": [e.spec() for e in effects]}))
    return 0
