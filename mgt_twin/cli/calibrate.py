"""``mgt-twin calibrate``: fit the twin to the user's engine from its bags, or refit Table 1.

``mgt-twin calibrate BAG [BAG ...] --out ENGINE.yaml [--json] [--report DIR]`` fits the
``calibration:`` set of the config to the bags (:mod:`mgt_twin.studies.calibration`) and
writes a complete engine config that every command takes with ``--config``.
``mgt-twin calibrate --table1 [--write]`` (also: no bag given) refits the calibrated numbers
of the config to the paper's Table 1 (:mod:`mgt_twin.studies.calibrate`).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from . import args as a

HELP = "fit the twin to your engine's bags (--out ENGINE.yaml), or refit Table 1 (--table1 [--write])"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("bags", nargs="*", metavar="BAG", help="reference runs of the engine (rosbag2 folders or .mcap)")
    p.add_argument("--out", default=None, metavar="ENGINE.yaml",
                   help="write the calibrated engine config here ('-': stdout, the summary then on stderr)")
    p.add_argument("--json", action="store_true", help="print the full JSON result (default: a summary)")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write a report: parameters, per signal before/after, plots of both")
    p.add_argument("--baseline", default=None, metavar="FILE.json",
                   help="write the learned healthy baseline here (default: beside --out, ENGINE.baseline.json; "
                        "'none': do not learn one)")
    p.add_argument("--max-steps", type=a.positive_int, default=None,
                   help="at most this many least-squares evaluations (default: studies.calibration.MAX_NFEV, 25)")
    p.add_argument("--table1", action="store_true", help="refit the config's calibrated numbers to Table 1")
    p.add_argument("--write", action="store_true", help="with --table1: write the values back into the config")


def _table1(args) -> int:
    from ..studies.calibrate import calibrate, write
    cfg = a.load(args)
    values = calibrate(cfg)
    if args.write:
        write(cfg.path, values)
    print(json.dumps(values, indent=2))
    return 0


def _baseline_path(args, out) -> Path | None:
    """Where the healthy baseline goes: ``--baseline``, else beside a file ``--out``
    (``ENGINE.baseline.json``); none for ``--baseline none`` or an ``--out`` that is not a
    file (stdout, a device: then give ``--baseline FILE``)."""
    from ..atomic import check_writable, output_kind
    if args.baseline is not None:
        if args.baseline.lower() == "none":
            return None
        return check_writable(args.baseline, "--baseline", suffix=".json")
    if output_kind(out) not in ("file", "new"):
        return None
    return check_writable(Path(out).with_suffix(".baseline.json"), "--baseline", suffix=".json")


def run(args) -> int:
    from ..errors import UserError
    if args.table1 or args.write or not args.bags:
        if args.bags:
            raise UserError("calibrate", "--table1", "either bags (fit to your engine) or --table1, not both",
                            " ".join(args.bags))
        if args.out or args.report:
            raise UserError("calibrate", "--out", "bags to calibrate from (BAG ... --out ENGINE.yaml)", "no bag")
        return _table1(args)
    if not args.out:
        raise UserError("calibrate", "--out", "the engine config to write (--out ENGINE.yaml)", "missing")
    from ..atomic import check_writable, is_stdout
    out = check_writable(args.out, "--out", suffix=".yaml")
    shown = sys.stderr if is_stdout(out) else sys.stdout       # stdout holds the config itself
    baseline_out = _baseline_path(args, out)
    if args.report:
        check_writable(args.report, "--report", kind="dir")
    from ..io.bag import read_bag
    from ..studies.calibration import MAX_NFEV, calibrate
    from ..validation.progress import Progress
    cfg = a.load(args)
    with Progress() as prog:
        recs = [read_bag(b, cfg, allow_nan=True, progress=prog.stage(f"reading {Path(b).name}")) for b in args.bags]
        res = calibrate(recs, cfg, max_nfev=args.max_steps or MAX_NFEV, progress=prog.stage("fitting"))
        fitted = res.pop("_cfg")
        recs_fit, outputs = res.pop("_records"), res.pop("_outputs")
        baseline = None
        if baseline_out is not None:
            adv = prog.stage("healthy baseline")
            baseline = _learn_baseline(res, recs_fit, outputs, fitted, baseline_out)
            adv(1.0)
        adv = prog.stage("scoring")
        before = [_compare_run(r, cfg, bool(args.report)) for r in recs]
        after = [_compare_run(r, fitted, bool(args.report)) for r in recs]
        adv(1.0)
        _write_outputs(res, args, cfg, out, recs, before, after, baseline, baseline_out)
    _warn(res)
    _print_result(res, args, shown)
    return 0


def _compare_run(rec, cfg, series: bool) -> dict:
    from ..validation.compare import compare
    return compare(rec, cfg, return_series=series)


def _learn_baseline(res: dict, recs_fit, outputs, fitted, baseline_out):
    """The healthy baseline of the calibrated twin, its held-out scores in ``res``."""
    from ..studies.baseline import learn
    from ..validation.held_out import held_out_scores
    baseline = learn(recs_fit, outputs, fitted)
    res["healthy_baseline"] = {"file": str(baseline_out), "points": int(baseline.x.shape[0]),
                               "signals": sorted(baseline.signals),
                               "held_out": held_out_scores(recs_fit, outputs, fitted, baseline)}
    return baseline


def _run_scores(rec, b, e, bb, aa) -> dict:
    """One run's figures before and after the fit, per signal."""
    return {"bag": rec.source, "J_before": round(b.j, 4), "J_after": round(e.j, 4),
            "within_before": b.within, "within_after": e.within, "signals_scored": e.scored,
            "signals": {n: {"before_pct": bb["signals"][n]["mean_rel_error_pct"],
                            "after_pct": aa["signals"][n]["mean_rel_error_pct"],
                            "band_pct": aa["signals"][n]["uncertainty_pct"],
                            "within_after": aa["signals"][n]["within_uncertainty"]}
                        for n in aa["signals"] if aa["signals"][n]["mean_rel_error_pct"] is not None}}


def _write_outputs(res, args, cfg, out, recs, before, after, baseline, baseline_out) -> None:
    """The baseline file, the config (with J before and after) and the report; their paths
    and each run's scores into ``res``."""
    from ..diagnosis.objective import noise_floor, objective
    from ..studies.calibration import write_config
    ev_b = [objective(r) for r in before]
    ev_a = [objective(r) for r in after]
    j_b = sum(e.j for e in ev_b) / len(ev_b)
    j_a = sum(e.j for e in ev_a) / len(ev_a)
    if baseline is not None:
        baseline.write(baseline_out, option="--baseline")
    res["config"] = str(write_config(res, cfg, out, j_b, j_a, baseline_out))
    res["noise_floor_J"] = round(noise_floor(cfg), 4)
    res["runs"] = [_run_scores(*z) for z in zip(recs, ev_b, ev_a, before, after)]
    if args.report:
        from ..validation.calibration_report import write_calibration_report
        res["report"] = str(write_calibration_report(res, before, after, args.report, baseline))


def _warn(res: dict) -> None:
    """What the data could not determine, separate or reach, one line each on stderr."""
    for u in res["undetermined"]:
        print(f"calibrate: {u['name']} ({u['target']}) is not determined by these data and stays at its prior "
              f"{u['kept_at_prior']:g}: {u['reason']}", file=sys.stderr)
    for c in res.get("confounded", []):
        print(f"calibrate: {c['name']} is seen by these data but not separable from {c['most_correlated_with']} "
              f"(correlation {c['correlation']:+.2f}): fitted under its prior", file=sys.stderr)
    for name in res["at_bound"]:
        print(f"calibrate: {name} ended on a bound of its range (see calibration: in the config); "
              "the engine may lie outside what the calibration set can express", file=sys.stderr)


def _print_result(res: dict, args, shown) -> None:
    """The full JSON with ``--json``, else its summary."""
    if args.json:
        print(json.dumps(res, indent=2, default=float), file=shown)
        return
    summary = {k: res[k] for k in ("config", "calibrate_seconds", "noise_floor_J", "runs", "at_bound",
                                   "signals_missing")}
    if "healthy_baseline" in res:
        hb = res["healthy_baseline"]
        summary["healthy_baseline"] = {"file": hb["file"], "held_out": [
            {k: h[k] for k in ("bag", "signals_within", "signals_scored")} for h in hb["held_out"]]}
    summary["undetermined"] = [u["name"] for u in res["undetermined"]]
    for run_ in summary["runs"]:
        run_.pop("signals")
    print(json.dumps(summary, indent=2), file=shown)
