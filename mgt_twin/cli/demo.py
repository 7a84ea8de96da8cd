"""The validation step of ``mgt-twin demo``: compare, diagnose, add the effect, compare again.

:func:`demo_hook` is registered in ``mgt_twin.cli.main._DEMO_HOOKS``.  On the shipped
``bags/hot_start_heat`` (a hot start recorded with heat flowing from the turbine into
the compressor, see bags/README.md; the twin is not told) it runs the user's loop:

1. compare the baseline twin with the bag -> report ``out_dir/report_hot_start_heat/``;
2. diagnose (:func:`mgt_twin.diagnosis.diagnose`): fit every candidate effect to the bag
   and rank them -> ``out_dir/diagnosis_hot_start_heat.json`` and a table;
3. compare again with the effect the diagnosis found, at its fitted strength -> report
   ``out_dir/report_hot_start_heat_effect/``,

and prints one line for each with the headline numbers.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..paths import share_dir
from ..io.bag import read_bag
from ..effects import parse_effects
from ..model.simulate import _atomic
from ..validation.compare import compare
from ..progress import Progress
from ..validation.report import hints, write_report

BAG = "bags/hot_start_heat"
HEADLINE = ("compressor_outlet_pressure", "compressor_outlet_temperature", "shaft_speed")


def headline(res: dict) -> str:
    """``inside k/n; p2 2.79 % (band 0.20 %) OUT; ...; hint: ...``."""
    ov, s = res["overall"], res["signals"]
    parts = [f"inside {ov['signals_within_uncertainty']}/{ov['signals_scored']}"]
    for n in HEADLINE:
        v = s[n]
        parts.append(f"{n} {v['mean_rel_error_pct']:.2f} % (band {v['uncertainty_pct']:.2f} %) "
                     f"{'in' if v['within_uncertainty'] else 'OUT'}")
    hs = hints(res)
    if hs:
        parts.append(f"hint: {hs[0]['title'].lower()} -> --effect {hs[0]['effect']}")
    return "; ".join(parts)


def _compare(rec, cfg, effects, label: str, report_dir: Path) -> dict:
    with Progress() as prog:
        res = compare(rec, cfg, effects, return_series=True, progress=prog)
        rep = write_report(res, report_dir, progress=prog.stage("report"))
    res.pop("_series")
    print(f"compare {BAG} ({label}): {headline(res)} -> {rep / 'index.md'}")
    return res


def _write_json(path: Path, doc: dict) -> None:
    tmp = _atomic(path)
    tmp.write_text(json.dumps(doc, indent=2))
    tmp.replace(path)


def demo_hook(cfg, out_dir) -> dict:
    """Baseline compare, diagnosis, compare with the diagnosed effect; reports and JSON."""
    from ..diagnosis import diagnose
    from ..diagnosis.search import progress_stages
    out = Path(out_dir)
    bag = share_dir() / BAG
    rec = read_bag(bag, cfg)
    rec.source = BAG                  # reports name the shipped bag, not this machine's path
    results = {"baseline": _compare(rec, cfg, [], "baseline", out / "report_hot_start_heat")}
    with Progress(stages=progress_stages()) as prog:
        diag = diagnose(rec, cfg, progress=prog)
    _write_json(out / "diagnosis_hot_start_heat.json", diag)
    best = diag["candidates"][0]
    print(f"diagnose {BAG}: {diag['message']}; best {best['effect']}.{best['parameter']} = {best['value']:.4g} "
          f"-> {out / 'diagnosis_hot_start_heat.json'}")
    if diag["suggestion"]:
        results["+" + diag["suggestion"]] = _compare(rec, cfg, parse_effects([diag["suggestion"]]),
                                                     "+" + diag["suggestion"], out / "report_hot_start_heat_effect")
    _write_json(out / "compare_hot_start_heat.json",
                {k: {"signals": v["signals"], "overall": v["overall"]} for k, v in results.items()})
    results["diagnosis"] = diag
    return results
