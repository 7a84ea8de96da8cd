"""``mgt-twin simulate``: a scenario through the closed loop, to CSV (and a plot)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from . import args as a

HELP = "run a scenario"


def add_arguments(p) -> None:
    a.add_config(p)
    a.add_effect(p)
    p.add_argument("--scenario", required=True, help="hot_start, speed_steps or a scenario YAML")
    p.add_argument("--out", required=True, help="CSV output file ('-': stdout, the summary then on stderr)")
    p.add_argument("--plot", default=None, help="PNG plot file")


def run(args) -> int:
    """Write the CSV (and the plot), print a JSON summary (on stderr when the CSV goes to
    stdout, so stdout stays clean CSV)."""
    from ..atomic import check_writable, is_stdout
    out = check_writable(args.out, "--out", suffix=".csv")
    plot_path = check_writable(args.plot, "--plot", suffix=".png", stdout=False) if args.plot else None
    from ..model.layout import describe_status
    from ..model.scenario import load_scenario
    from ..model.simulate import plot, run_scenario, write_csv
    cfg = a.load_with_effects(args)
    sc = load_scenario(args.scenario)
    res = run_scenario(sc, cfg)
    if plot_path is not None:          # the plot first: a CSV is never left without its plot
        plot(res, Path(plot_path), f"{sc.name}: {sc.description}")
    write_csv(res, out)
    events = describe_status(int(res.status[0]))
    print(json.dumps({"scenario": sc.name, "samples": int(res.y.shape[1]), "out": str(out),
                      "plot": args.plot, "events": events}), file=sys.stderr if is_stdout(out) else sys.stdout)
    return 0
