"""``mgt-twin demo``: the main job on the shipped data.

First the model: the steady point (Table 1), the sensitivity study and both scenarios
(CSV and plot).  Then the user's loop, :func:`demo_hook`: on the shipped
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

from . import args as a

HELP = "the main job on the shipped data"

BAG = "bags/hot_start_heat"
HEADLINE = ("compressor_outlet_pressure", "compressor_outlet_temperature", "shaft_speed")


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--out", default="out/demo")


def run(args) -> int:
    """Steady point, sensitivity, both scenarios, then :func:`demo_hook`."""
    from ..atomic import write_text
    from ..model.simulate import plot, run_scenario, write_csv
    from ..model.steady import steady_state
    from ..studies.sensitivity import sensitivity
    cfg = a.load(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    steady = steady_state(cfg).summary()
    write_text(out / "steady.json", json.dumps(steady, indent=2))
    print(f"steady: P_el {steady['power_el_kw']:.2f} kW, eta_el {100 * steady['eta_el']:.2f} %, "
          f"TIT {steady['tit_c']:.0f} C, TOT {steady['tot_c']:.0f} C -> {out / 'steady.json'}")
    sens = sensitivity(cfg)
    write_text(out / "sensitivity.json", json.dumps(sens, indent=2))
    print(f"sensitivity -> {out / 'sensitivity.json'}: {sens}")
    for name in ("hot_start", "speed_steps"):
        res = run_scenario(name, cfg)
        write_csv(res, out / f"{name}.csv")
        plot(res, out / f"{name}.png", name)
        print(f"{name}: {res.y.shape[1]} samples -> {out / (name + '.csv')}, {out / (name + '.png')}")
    demo_hook(cfg, out)
    return 0


def headline(res: dict) -> str:
    """``inside k/n; p2 2.79 % (band 0.20 %) OUT; ...; hint: ...``."""
    ov, s = res["overall"], res["signals"]
    parts = [f"inside {ov['signals_within_uncertainty']}/{ov['signals_scored']}"]
    for n in HEADLINE:
        v = s[n]
        parts.append(f"{n} {v['mean_rel_error_pct']:.2f} % (band {v['uncertainty_pct']:.2f} %) "
                     f"{'in' if v['within_uncertainty'] else 'OUT'}")
    from ..validation.report import hints
    hs = hints(res)
    if hs:
        parts.append(f"hint: {hs[0]['title'].lower()} -> --effect {hs[0]['effect']}")
    return "; ".join(parts)


def _compare(rec, cfg, effects, label: str, report_dir: Path) -> dict:
    from ..validation.compare import compare
    from ..validation.progress import Progress
    from ..validation.report import write_report
    with Progress() as prog:
        res = compare(rec, cfg, effects, return_series=True, progress=prog)
        rep = write_report(res, report_dir, progress=prog.stage("report"))
    res.pop("_series")
    print(f"compare {BAG} ({label}): {headline(res)} -> {rep / 'index.md'}")
    return res


def _write_json(path: Path, doc: dict) -> None:
    from ..atomic import write_text
    write_text(path, json.dumps(doc, indent=2))


def demo_hook(cfg, out_dir) -> dict:
    """Baseline compare, diagnosis, compare with the diagnosed effect; reports and JSON."""
    from ..diagnosis import diagnose
    from ..diagnosis.search import progress_stages
    from ..effects import parse_effects
    from ..io.bag import read_bag
    from ..paths import share_dir
    from ..validation.progress import Progress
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
