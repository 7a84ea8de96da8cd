"""The validation step of ``mgt-twin demo``: the shipped hot-start bag, without and with the effect.

:func:`demo_hook` is registered in ``mgt_twin.cli._DEMO_HOOKS``.  It compares
``bags/hot_start_heat`` (a hot start recorded with heat flowing from the turbine into
the compressor, see bags/README.md) with the baseline twin and writes the report to
``out_dir/report_hot_start_heat/``, then with the twin carrying
``turbine_compressor_heat`` (report in ``out_dir/report_hot_start_heat_effect/``), and
prints one line each with the headline numbers.
"""
from __future__ import annotations

import json
from pathlib import Path

from .. import share_dir
from ..bagio import read_bag
from ..effects import parse_effects
from ..simulate import _atomic
from .compare import compare
from .progress import Progress
from .report import hints, write_report

BAG = "bags/hot_start_heat"
EFFECT = "turbine_compressor_heat"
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


def demo_hook(cfg, out_dir) -> dict:
    """Compare the shipped heat bag with the baseline twin and with the effect; write both reports."""
    out = Path(out_dir)
    bag = share_dir() / BAG
    rec = read_bag(bag, cfg)
    rec.source = BAG                  # reports name the shipped bag, not this machine's path
    results = {}
    for label, effects, sub in (("baseline", [], "report_hot_start_heat"),
                                (f"+{EFFECT}", parse_effects([EFFECT]), "report_hot_start_heat_effect")):
        with Progress() as prog:
            res = compare(rec, cfg, effects, return_series=True, progress=prog)
            rep = write_report(res, out / sub, progress=prog.stage("report"))
        res.pop("_series")
        results[label] = res
        print(f"compare {BAG} ({label}): {headline(res)} -> {rep / 'index.md'}")
    path = out / "compare_hot_start_heat.json"
    tmp = _atomic(path)
    tmp.write_text(json.dumps({k: {"signals": v["signals"], "overall": v["overall"]} for k, v in results.items()},
                              indent=2))
    tmp.replace(path)
    return results
