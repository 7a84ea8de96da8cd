"""``mgt-twin``: the command line of the MICRO-10 digital twin.

Every user mistake (bad file, key, option, data) ends in one line ``error: ...`` and
exit code 2 -- never a traceback.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Callable

from ..errors import UserError


def _cfg(args):
    """The engine config with the command's ``--effect`` specs added to its ``effects:`` section."""
    from ..io.config import load_config
    return load_config(args.config).with_effects(getattr(args, "effect", None))


def cmd_steady(args) -> int:
    from ..model.steady import steady_state
    cfg = _cfg(args)
    pt = steady_state(cfg, speed_rpm=args.speed_rpm, tot_ref_k=None if args.tot_c is None else args.tot_c + 273.15)
    summary = pt.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for k, v in summary.items():
            if k != "stations":
                print(f"{k:32s} {v}")
    return 0


def cmd_sensitivity(args) -> int:
    from ..studies.sensitivity import PAPER_POINTS, sensitivity
    res = sensitivity(_cfg(args))
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(f"{'component':12s} {'drop %':>7s} {'twin pp':>8s} {'paper pp':>9s}")
        for comp, vals in res.items():
            for k, v in vals.items():
                print(f"{comp:12s} {k:>7s} {v:8.2f} {PAPER_POINTS[comp][k]:9.2f}")
    return 0


def cmd_simulate(args) -> int:
    from ..model.layout import describe_status
    from ..model.simulate import plot, run_scenario, write_csv
    from ..model.scenario import load_scenario
    cfg = _cfg(args)
    sc = load_scenario(args.scenario)
    res = run_scenario(sc, cfg)
    out = Path(args.out)
    if out.suffix.lower() != ".csv":
        raise UserError("--out", "path", "a .csv file name", str(out))
    write_csv(res, out)
    if args.plot:
        if not args.plot.lower().endswith(".png"):
            raise UserError("--plot", "path", "a .png file name", args.plot)
        plot(res, Path(args.plot), f"{sc.name}: {sc.description}")
    events = describe_status(int(res.status[0]))
    print(json.dumps({"scenario": sc.name, "samples": int(res.y.shape[1]), "out": str(out),
                      "plot": args.plot, "events": events}))
    return 0


def cmd_bench(args) -> int:
    from ..studies.benchmark import bench
    res = bench(_cfg(args), repeats=args.repeats, ensemble_n=args.ensemble_n, live=not args.no_live)
    print(json.dumps(res, indent=2) if args.json else res)
    return 0


def cmd_calibrate(args) -> int:
    from ..studies.calibrate import calibrate, write
    cfg = _cfg(args)
    values = calibrate(cfg)
    if args.write:
        write(cfg.path, values)
    print(json.dumps(values, indent=2))
    return 0


def cmd_demo(args) -> int:
    """The main job on the shipped data: steady point, sensitivity, both scenarios."""
    from ..studies.sensitivity import sensitivity
    from ..model.simulate import plot, run_scenario, write_csv
    from ..model.steady import steady_state
    cfg = _cfg(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    steady = steady_state(cfg).summary()
    (out / "steady.json").write_text(json.dumps(steady, indent=2))
    print(f"steady: P_el {steady['power_el_kw']:.2f} kW, eta_el {100 * steady['eta_el']:.2f} %, "
          f"TIT {steady['tit_c']:.0f} C, TOT {steady['tot_c']:.0f} C -> {out / 'steady.json'}")
    sens = sensitivity(cfg)
    (out / "sensitivity.json").write_text(json.dumps(sens, indent=2))
    print(f"sensitivity -> {out / 'sensitivity.json'}: {sens}")
    for name in ("hot_start", "speed_steps"):
        res = run_scenario(name, cfg)
        write_csv(res, out / f"{name}.csv")
        plot(res, out / f"{name}.png", name)
        print(f"{name}: {res.y.shape[1]} samples -> {out / (name + '.csv')}, {out / (name + '.png')}")
    for hook in _DEMO_HOOKS:
        hook(cfg, out)
    return 0


# later stages (bench data, comparison, diagnosis) register extra demo steps here
_DEMO_HOOKS: list[Callable] = []


def _validation_demo(cfg, out) -> None:
    """Shipped hot-start heat bag: baseline twin and twin with the effect, both reports."""
    from .demo import demo_hook
    demo_hook(cfg, out)


_DEMO_HOOKS.append(_validation_demo)


def _effect_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--effect", action="append", default=None, metavar="NAME:key=value",
                   help="an effect to run the twin with, on top of the config's effects: section "
                        "(repeatable; see mgt-twin effects)")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="mgt-twin", description="MITIS MICRO-10 digital twin")
    sub = ap.add_subparsers(dest="command", required=True)

    def add(name: str, fn, help_: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_)
        p.add_argument("--config", default=None, help="engine config YAML (default config/micro10.yaml)")
        p.set_defaults(fn=fn)
        return p

    p = add("steady", cmd_steady, "steady operating point (Table 1)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--speed-rpm", type=float, default=None)
    p.add_argument("--tot-c", type=float, default=None, help="TOT reference in degC (default: design)")
    _effect_option(p)
    p = add("sensitivity", cmd_sensitivity, "eta_el sensitivity to isentropic efficiencies")
    p.add_argument("--json", action="store_true")
    p = add("simulate", cmd_simulate, "run a scenario")
    p.add_argument("--scenario", required=True, help="hot_start, speed_steps or a scenario YAML")
    p.add_argument("--out", required=True, help="CSV output file")
    p.add_argument("--plot", default=None, help="PNG plot file")
    _effect_option(p)
    p = add("bench", cmd_bench, "benchmarks")
    p.add_argument("--json", action="store_true")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--ensemble-n", type=int, default=256)
    p.add_argument("--no-live", action="store_true", help="skip the live ROS 2 graph figures")
    from ..io.synthetic_bench import cli_bench_record
    from ..validation.compare import cli_compare
    p = add("bench-record", cli_bench_record, "record a synthetic bench run (truth plant + effects + noise) as an MCAP bag")
    p.add_argument("--scenario", required=True, help="hot_start, speed_steps or a scenario YAML")
    p.add_argument("--out", required=True, help="bag directory to create")
    p.add_argument("--effect", action="append", default=None,
                   help="name[:key=value,...], repeatable (e.g. turbine_compressor_heat:conductance_w_k=2.5)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-noise", action="store_true")
    p = add("compare", cli_compare, "validate the twin against a bench bag (Eq. 22 errors, Table 2 bands)")
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--effect", action="append", default=None, help="effects to switch on in the twin")
    p.add_argument("--out", default=None, help="write the full JSON result here")
    p.add_argument("--json", action="store_true", help="print the JSON result (default)")
    p.add_argument("--allow-nan", action="store_true", help="mask NaN samples instead of rejecting the bag")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write the report for people (index.md, Fig. 7 chart, a PNG per signal) into DIR")
    p.add_argument("--closed-loop", action="store_true",
                   help="fuel from the twin's TOT controller where the bag's cmd/fuel_closed_loop is true "
                        "(default: the measured fuel, open loop)")
    from ..diagnosis import cli_diagnose
    p = add("diagnose", cli_diagnose, "which candidate effect is the twin missing? fit each to a bench bag, rank them")
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--effects", default=None, metavar="NAME[,NAME]", help="try only these effects (default: all)")
    p.add_argument("--effect", action="append", default=[], metavar="NAME:key=value",
                   help="an effect the twin already carries (found before, or known): search for what is "
                        "missing besides it (repeatable)")
    p.add_argument("--json", action="store_true", help="print the JSON result (default; the table goes to stderr)")
    p.add_argument("--out", default=None, help="write the full JSON result here (atomically)")
    p.add_argument("--closed-loop", action="store_true", help="passed to compare: fuel from the twin's TOT controller")
    from ..io.csv_import import cli_import_csv
    p = add("import-csv", cli_import_csv, "convert a CSV bench log into a bench bag (units declared in a column map)")
    p.add_argument("file", help="CSV bench log")
    p.add_argument("--columns", required=True, help="column map YAML (see config/csv_columns_example.yaml)")
    p.add_argument("--out", required=True, help="bag directory to create")
    from ..ros.replay import cli_replay
    p = add("replay", cli_replay, "replay a bench bag through the live ROS graph (/clock) and score it like compare")
    p.add_argument("bag", help="bag directory or .mcap")
    p.add_argument("--rate", type=float, default=10.0, help="simulated s per wall s (ceiling; paced /clock)")
    p.add_argument("--out", metavar="DIR", help="result bag of the twin's true outputs (same contract)")
    p.add_argument("--duration", type=float, metavar="S", help="replay only the bag's first S seconds")
    _effect_option(p)
    lp = sub.add_parser("launch", help="start the four nodes as separate processes (Ctrl-C stops them)",
                        add_help=False)
    lp.set_defaults(fn=None)
    from .effects import add_parser as _add_effects   # issue 11 (the lead may move this line)
    _add_effects(sub)
    p = add("calibrate", cmd_calibrate, "fit calibrated parameters to Table 1")
    p.add_argument("--write", action="store_true", help="write the values back into the config")
    p = add("demo", cmd_demo, "the main job on the shipped data")
    p.add_argument("--out", default="out/demo")
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv and argv[0] == "launch":
            from ..ros.launcher import main as launch_main
            return int(launch_main(argv[1:]) or 0)
        args = ap.parse_args(argv)
        return int(args.fn(args) or 0)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except ValueError as exc:  # map and data validation errors carry file/key context
        from ..components.maps import MapError
        if isinstance(exc, MapError):
            print(f"error: {exc}", file=sys.stderr)
            return 2
        raise
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into head & co.
        return 0


if __name__ == "__main__":
    sys.exit(main())
