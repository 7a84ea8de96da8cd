"""Command line of the truth engine: ``python -m mgt_truth record|simulate|steady|faults``.

``record --schedule NAME --engine N [--fault SPEC ...] [--seed S] [--duration S]
[--ambient-c T] [--ambient-pa P] [--fuel-mode closed_loop|open_loop] --out DIR [--overwrite]``
simulates the engine through the schedule and writes a rosbag2 MCAP bag on the twin's
topic contract at DIR.  ``simulate`` (same options, no ``--out``) runs the schedule only and
prints the wall time of the simulation and the end state as JSON.
``steady --engine N [--speed-frac F] [--tot-ref-k T] [--ambient-c T]`` prints the steady
operating point's figures as JSON.  ``faults`` lists the fault names.

Bad input: one line ``error: <argument or field>: expected ..., got ...`` on stderr, exit
code 2, no traceback.
"""
from __future__ import annotations

import argparse
import json
import sys

from mgt_twin.errors import MgtTwinError, UserError


class _Parser(argparse.ArgumentParser):
    def error(self, message):            # one line, exit 2 (argparse would print the usage too)
        sys.stderr.write(f"error: {self.prog}: {message}\n")
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="mgt_truth", description="independent truth engine of a 10 kWe recuperated micro gas turbine")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("record", help="simulate a schedule and write a bag on the topic contract")
    r.add_argument("--schedule", required=True, help="hot_start | speed_steps | load_holds | part_load_map")
    r.add_argument("--engine", type=int, default=1, choices=(1, 2))
    r.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="NAME[:key=value,...], e.g. recuperator_fouling:htc_scale=0.8,t_on_s=60 or "
                        "fuel_mass_flow.scale:factor=0.97 (repeatable)")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--duration", type=float, default=None, metavar="S", help="run length, s (default 900)")
    r.add_argument("--ambient-c", type=float, default=15.0, metavar="T", help="test-cell temperature, degC")
    r.add_argument("--ambient-pa", type=float, default=101325.0, metavar="P", help="test-cell pressure, Pa")
    r.add_argument("--fuel-mode", default=None, choices=("closed_loop", "open_loop"), help="hot_start only")
    r.add_argument("--out", required=True, metavar="DIR", help="bag directory to write")
    r.add_argument("--overwrite", action="store_true", help="replace an existing bag at --out")
    m = sub.add_parser("simulate", help="simulate a schedule (no bag) and print its wall time and end state (JSON)")
    m.add_argument("--schedule", required=True, help="hot_start | speed_steps | load_holds | part_load_map")
    m.add_argument("--engine", type=int, default=1, choices=(1, 2))
    m.add_argument("--fault", action="append", default=[], metavar="SPEC")
    m.add_argument("--duration", type=float, default=None, metavar="S")
    m.add_argument("--ambient-c", type=float, default=15.0, metavar="T")
    m.add_argument("--ambient-pa", type=float, default=101325.0, metavar="P")
    s = sub.add_parser("steady", help="print a steady operating point's figures (JSON)")
    s.add_argument("--engine", type=int, default=1, choices=(1, 2))
    s.add_argument("--speed-frac", type=float, default=1.0)
    s.add_argument("--tot-ref-k", type=float, default=None)
    s.add_argument("--ambient-c", type=float, default=15.0)
    s.add_argument("--ambient-pa", type=float, default=101325.0)
    s.add_argument("--fault", action="append", default=[], metavar="SPEC")
    sub.add_parser("faults", help="list the fault names (truth name -> twin name)")
    return ap


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except MgtTwinError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return exc.exit_code


def _run(args) -> int:
    from . import record
    from .faults import PLANT_FAULTS, parse_faults
    from .schedules import SCHEDULES, get_schedule
    if args.command == "faults":
        for t in PLANT_FAULTS.values():
            print(f"{t.name} -> {t.twin_name}: " + ", ".join(f"{k}={d[0]:g} {d[3]}" for k, d in t.params.items())
                  + f" -- {t.physics}")
        print("CHANNEL.FORM (any contract channel): bias:offset, scale:factor, lag:tau_s, shift:delay_s, "
              "drift:rate_per_h (wire units)")
        return 0
    if args.command == "steady":
        from .steady import steady
        if not 0.3 <= args.speed_frac <= 1.1:
            raise UserError("--speed-frac", "(value)", "a number in [0.3, 1.1]", args.speed_frac)
        sp = steady(engine=args.engine, speed_frac=args.speed_frac, tot_ref_k=args.tot_ref_k,
                    ambient_c=args.ambient_c, ambient_pa=args.ambient_pa, faults=args.fault)
        print(json.dumps(sp.figures, indent=2, sort_keys=True))
        return 0
    if args.command == "simulate":
        import time

        from . import simulate
        if args.schedule not in SCHEDULES:
            raise UserError("--schedule", "(value)", "one of " + ", ".join(SCHEDULES), args.schedule)
        _check_ranges(args)
        t0 = time.perf_counter()
        run = simulate(args.schedule, engine=args.engine, faults=args.fault, duration_s=args.duration,
                       ambient_c=args.ambient_c, ambient_pa=args.ambient_pa)
        wall = time.perf_counter() - t0
        end = {k: float(v[-1]) for k, v in run.true.items()}
        print(json.dumps({"schedule": run.schedule.name, "engine": args.engine, "duration_s": run.schedule.duration_s,
                          "samples": int(run.t.size), "wall_time_s": round(wall, 2), "end_true_si": end}, indent=2))
        return 0
    if args.schedule not in SCHEDULES:
        raise UserError("--schedule", "(value)", "one of " + ", ".join(SCHEDULES), args.schedule)
    if args.seed < 0:
        raise UserError("--seed", "(value)", "a non-negative integer", args.seed)
    _check_ranges(args)
    faults = parse_faults(args.fault)
    kw = {"duration_s": args.duration, "ambient_c": args.ambient_c, "ambient_pa": args.ambient_pa}
    if args.fuel_mode is not None:
        if args.schedule != "hot_start":
            raise UserError("--fuel-mode", "(value)", "only with --schedule hot_start", args.fuel_mode)
        kw["fuel_mode"] = args.fuel_mode
        sc = SCHEDULES["hot_start"](**kw)
    else:
        sc = get_schedule(args.schedule, **kw)
    path = record(sc, engine=args.engine, faults=faults, seed=args.seed, out=args.out, overwrite=args.overwrite)
    print(path)
    return 0


def _check_ranges(args) -> None:
    """The run options against the schedules' ranges, named as the command line names them."""
    from .schedules import MAX_DURATION_S, MIN_DURATION_S
    for opt, v, lo, hi, unit in (("--duration", args.duration, MIN_DURATION_S, MAX_DURATION_S, "s"),
                                 ("--ambient-c", args.ambient_c, -30.0, 45.0, "degC"),
                                 ("--ambient-pa", args.ambient_pa, 80000.0, 106000.0, "Pa")):
        if v is not None and not lo <= v <= hi:
            raise UserError(opt, "(value)", f"a number in [{lo:g}, {hi:g}] {unit}", v)
