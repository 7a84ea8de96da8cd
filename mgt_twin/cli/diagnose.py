"""``mgt-twin diagnose BAG``: which candidate effect is the twin missing?"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from ..errors import UserError
from . import args as a

HELP = "which candidate effect is the twin missing? fit each to a bench bag, rank them"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("bag", help="rosbag2 directory or .mcap file")
    p.add_argument("--effects", default=None, metavar="NAME[,NAME]", help="try only these effects (default: all)")
    p.add_argument("--effect", action="append", default=[], metavar="NAME:key=value",
                   help="an effect the twin already carries (found before, or known): search for what is "
                        "missing besides it (repeatable)")
    p.add_argument("--json", action="store_true", help="print the JSON result (default; the table goes to stderr)")
    p.add_argument("--out", default=None, help="write the full JSON result here (atomically; '-': stdout)")
    p.add_argument("--closed-loop", action="store_true", help="passed to compare: fuel from the twin's TOT controller")
    p.add_argument("--single-round", action="store_true",
                   help="the older one-effect search (explained/partial/instrument/none only)")
    p.add_argument("--reference", default=None, metavar="BAG",
                   help="a run of the healthy engine on the same schedule: its residual is the twin's known "
                        "model error, so the diagnosis explains what changed since that run")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write the ranking, before/after reports of the chosen effects and the verdict paragraph")
    p.add_argument("--write-config", default=None, metavar="OUT.yaml",
                   help="write the engine config with the found effects in its effects: section")


def run(args) -> int:
    """The JSON result goes to stdout (only the verdict part when ``--out`` is given, the
    full result then in the file, written atomically); the table and the suggested next
    command go to stderr, so stdout stays clean JSON (with ``--out -`` the full result is
    its one document).
    """
    from ..atomic import check_writable, is_stdout, write_text
    out = check_writable(args.out, "--out") if args.out else None
    if not Path(args.bag).exists():
        raise UserError(str(args.bag), "BAG", "an existing bag directory or .mcap file")
    if getattr(args, "reference", None) and not Path(args.reference).exists():
        raise UserError(str(args.reference), "--reference", "an existing bag directory or .mcap file")
    from ..diagnosis import diagnose
    from ..diagnosis.search import parse_names, progress_stages, render_table
    from ..effects import parse_effects
    from ..validation.progress import Progress
    names = parse_names(getattr(args, "effects", None))
    cfg = a.load(args)
    given = parse_effects(getattr(args, "effect", None) or [])
    both = sorted({e.name for e in given} & set(names or ()))
    if both:
        raise UserError("--effects", "names", "effects not already given with --effect (a given effect is part of the "
                        "twin, not a candidate)", ",".join(both))
    if not getattr(args, "single_round", False):
        return _run_joint(args, cfg, names, given, out)
    with Progress(stages=progress_stages(names, {e.name for e in given})) as prog:
        res = diagnose(args.bag, cfg, names, closed_loop=bool(args.closed_loop), progress=prog, given=given,
                       single_round=True)
    text = json.dumps(res, indent=2)
    if out is not None:
        write_text(out, text, option="--out")
    if out is not None and not is_stdout(out):
        keys = ("bag", "baseline", "verdict", "suggestion", "next_command", "message")
        print(json.dumps({k: res[k] for k in keys} | {"out": str(out)}, indent=2))
    elif out is None:
        print(text)
    print(render_table(res), file=sys.stderr)
    return 0


def _joint_table(res: dict) -> str:
    """The joint diagnosis for people, on stderr: the baseline, the ten best candidate sets,
    the verdict and what the run cannot tell apart."""
    b = res["baseline"]
    lines = [f"baseline twin: J {b['J']:.3f}, {b['signals_within']} of {b['signals_scored']} signals within band; "
             f"noise floor J {res['noise_floor_J']:.2f}",
             f"{'candidate':60s} {'J':>7s} {'dJ %':>6s} {'BIC':>9s} within"]
    for r in res["ranking"][:10]:
        lines.append(f"{' + '.join(t['spec'] for t in r['terms'])[:60]:60s} {r['J'] or math.inf:7.3f} "
                     f"{-(r['J_reduction_pct'] or 0):6.1f} {r['BIC'] or math.inf:9.1f} "
                     f"{r['signals_within']}/{r['signals_scored']}")
    lines.append(f"verdict: {res['verdict']} -- {res['message']}")
    if len(res.get("isolation_class", [])) > 1:
        d2 = [a.get("prediction_difference_D2") for a in res["alternatives"]]
        lines.append("this run cannot tell apart (best first): " + " | ".join(" + ".join(c) for c in res["isolation_class"])
                     + f" (predictions within D^2 {', '.join(str(d) for d in d2)} of the first, in units of the noise and "
                     f"the twin's model error, x{res.get('model_error', {}).get('variance_factor', 1.0)} the noise variance)")
    if res.get("next_command"):
        lines.append("next: " + res["next_command"])
    return "\n".join(lines)


def _run_joint(args, cfg, names, given, out) -> int:
    """The ``mgt-twin diagnose`` call site: JSON on stdout, the table on stderr, and the
    optional ``--report DIR`` and ``--write-config OUT.yaml`` (not ``-``: stdout carries
    the JSON)."""
    from ..atomic import check_writable, is_stdout, write_text
    from ..diagnosis import diagnose
    from ..diagnosis.outputs import write_diagnosis_report, write_found_config
    from ..validation.progress import Progress
    report = check_writable(args.report, "--report", kind="dir") if args.report else None
    wcfg = check_writable(args.write_config, "--write-config", suffix=".yaml", stdout=False) \
        if args.write_config else None
    with Progress() as prog:
        res = diagnose(args.bag, cfg, names, closed_loop=bool(args.closed_loop), progress=prog, given=given,
                       reference=getattr(args, "reference", None))
    specs = [*res["given_effects"], *((t["spec"] for t in res["chosen"]["terms"]) if res["chosen"] else ())]
    if wcfg is not None:
        res["written_config"] = str(write_found_config(res, cfg, wcfg))
    if report is not None:
        res["report"] = str(write_diagnosis_report(res, args.bag, cfg, specs, report, bool(args.closed_loop)))
    text = json.dumps(res, indent=2)
    if out is not None:
        write_text(out, text, option="--out")
    if out is not None and not is_stdout(out):
        keys = ("bag", "baseline", "verdict", "suggestion", "next_command", "message")
        print(json.dumps({k: res.get(k) for k in keys} | {"out": str(out)}, indent=2))
    elif out is None:
        print(text)
    print(_joint_table(res), file=sys.stderr)
    return 0
