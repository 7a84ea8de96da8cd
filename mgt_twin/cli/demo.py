"""``mgt-twin demo``: the main job on the shipped data.

First the model: the steady point (Table 1), the sensitivity study and both scenarios
(CSV and plot).  Then the user's loop, :func:`demo_hook`:

1. **calibrate** the twin to another engine from one of its runs: ``bags/bench_hot_start``
   (the bench engine, ``config/bench_engine.yaml``) -> ``out_dir/bench_engine_calibrated.yaml``
   (:func:`mgt_twin.studies.calibration.calibrate`, J before and after);
2. on ``bags/hot_start_heat`` (a hot start recorded with heat flowing from the turbine into
   the compressor, see bags/README.md; the twin is not told): **compare** the twin with the
   bag -> report ``out_dir/report_hot_start_heat/``;
3. **diagnose** (:func:`mgt_twin.diagnosis.diagnose`, the full library:
   joint fits, forward selection, verdict) -> ``out_dir/diagnosis_hot_start_heat.json``, and
   ``--write-config``: the engine config with the found effects ->
   ``out_dir/micro10_diagnosed.yaml``;
4. **compare again** with that config -> report ``out_dir/report_hot_start_heat_effect/``,

and prints one line for each with the headline numbers (about a minute on a quiet 2-core
machine; the older one-effect search took five).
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
    from ..atomic import check_writable, make_dirs, write_text
    from ..model.simulate import plot, run_scenario, write_csv
    from ..model.steady import steady_state
    from ..studies.sensitivity import sensitivity
    cfg = a.load(args)
    out = Path(make_dirs(check_writable(args.out, "--out", kind="dir"), "--out"))
    steady = steady_state(cfg).summary()
    write_text(out / "steady.json", json.dumps(steady, indent=2), option="--out")
    print(f"steady: P_el {steady['power_el_kw']:.2f} kW, eta_el {100 * steady['eta_el']:.2f} %, "
          f"TIT {steady['tit_c']:.0f} C, TOT {steady['tot_c']:.0f} C -> {out / 'steady.json'}")
    sens = sensitivity(cfg)
    write_text(out / "sensitivity.json", json.dumps(sens, indent=2), option="--out")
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


CALIBRATE_BAG = "bags/bench_hot_start"


def demo_hook(cfg, out_dir, effects: list[str] | None = None, max_nfev: int | None = None) -> dict:
    """Calibrate, compare, diagnose (``--write-config``), compare with the written config.
    ``effects`` (default: the full library) and ``max_nfev`` (default: calibrate's) exist
    for the lean test of this flow."""
    from ..diagnosis import diagnose
    from ..diagnosis.objective import objective
    from ..diagnosis.outputs import write_found_config
    from ..io.bag import read_bag
    from ..model.config import load_config
    from ..paths import share_dir
    from ..studies.calibration import MAX_NFEV, calibrate, write_config
    from ..validation.compare import compare
    from ..validation.progress import Progress
    out = Path(out_dir)
    # 1. the twin calibrated to the bench engine from one of its runs
    rec_b = read_bag(share_dir() / CALIBRATE_BAG, cfg, allow_nan=True)
    rec_b.source = CALIBRATE_BAG
    with Progress() as prog:
        cal = calibrate([rec_b], cfg, max_nfev=max_nfev or MAX_NFEV, progress=prog.stage("calibrating"))
    fitted = cal.pop("_cfg")
    ev_b, ev_a = objective(compare(rec_b, cfg)), objective(compare(rec_b, fitted))
    cal_path = write_config(cal, cfg, out / "bench_engine_calibrated.yaml", ev_b.j, ev_a.j)
    print(f"calibrate {CALIBRATE_BAG}: J {ev_b.j:.2f} -> {ev_a.j:.2f}, within band {ev_b.within} -> {ev_a.within} "
          f"of {ev_a.scored}, {len(cal['undetermined'])} parameters not determined -> {cal_path}")
    # 2-4. what is the twin missing on the heat bag?
    bag = share_dir() / BAG
    rec = read_bag(bag, cfg)
    rec.source = BAG                  # reports name the shipped bag, not this machine's path
    results = {"calibration": {k: cal[k] for k in ("parameters", "undetermined", "at_bound")},
               "baseline": _compare(rec, cfg, [], "baseline", out / "report_hot_start_heat")}
    with Progress() as prog:
        diag = diagnose(rec, cfg, effects, progress=prog)
    found = None
    if diag["chosen"]:
        found = write_found_config(diag, cfg, out / "micro10_diagnosed.yaml")
        diag["written_config"] = str(found)
    _write_json(out / "diagnosis_hot_start_heat.json", diag)
    print(f"diagnose {BAG}: {diag['verdict']}: {diag['message']} ({diag['wall_time_s']:.0f} s) -> "
          f"{out / 'diagnosis_hot_start_heat.json'}" + (f", config {found}" if found else ""))
    if found:
        cfg_found = load_config(found)
        results["with " + found.name] = _compare(rec, cfg_found, [], "--config " + found.name,
                                                 out / "report_hot_start_heat_effect")
    _write_json(out / "compare_hot_start_heat.json",
                {k: {"signals": v["signals"], "overall": v["overall"]} for k, v in results.items() if k != "calibration"})
    results["diagnosis"] = diag
    results["calibrated_config"] = str(cal_path)
    return results
