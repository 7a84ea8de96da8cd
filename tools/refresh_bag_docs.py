"""Re-record the shipped bench bags and measure every figure the docs quote from them.

Run from the repository root after a change of the model (a test,
``test_validation.py::test_shipped_heat_bag_is_what_the_model_records``, says when)::

    .venv/bin/python tools/refresh_bag_docs.py                          # re-record, re-measure, rewrite
    .venv/bin/python tools/refresh_bag_docs.py --no-record              # re-measure and rewrite only
    .venv/bin/python tools/refresh_bag_docs.py --no-record --no-reports # ... and keep bags/reports/

It

1. records the five bags of ``bags/README.md`` with ``bench-record`` (the exact commands
   listed there; recordings are deterministic);
2. compares the twin with each (baseline twin, and with the hidden effect on the heat bag)
   and measures the studies the docs quote: ``diagnose`` on the heat and the clean bag,
   ``calibrate`` on the bench engine's hot start with its held-out run, the conductance
   sweep, the closed-loop speed steps and the replay span (a few minutes on 2 cores);
3. writes ``bags/figures.json`` (the numbers, for tests and people) and rewrites every
   generated block of the docs from it (``tools/doc_figures.py``);
4. rewrites the two reference reports in ``bags/reports/``.

Commit the result only from a clean tree (the bags carry the git commit of the model that
made them; ``+dirty`` marks uncommitted changes).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BAGS = (  # name, scenario, effect spec or None, seed, engine config (None: config/micro10.yaml)
    ("hot_start_heat", "hot_start", "turbine_compressor_heat", 1, None),
    ("speed_steps", "speed_steps", None, 5, None),
    ("hot_start_clean", "hot_start", None, 2, None),
    ("bench_hot_start", "hot_start", None, 11, "config/bench_engine.yaml"),
    ("bench_speed_steps", "speed_steps", None, 12, "config/bench_engine.yaml"),
)
COLUMNS = (  # column title, bag, effects
    ("`hot_start_heat`", "hot_start_heat", []),
    ("`hot_start_heat` `--effect turbine_compressor_heat`", "hot_start_heat", ["turbine_compressor_heat"]),
    ("`hot_start_clean`", "hot_start_clean", []),
    ("`speed_steps`", "speed_steps", []),
)
SWEEP_W_K = (0.0, 1.0, 2.0, 2.25, 2.5, 2.75, 3.0, 4.0)   # turbine_compressor_heat conductances swept on the heat bag
SETTLED_S = 40.0          # the heat bag's settled window: its last 40 s
REPLAY_SPAN_S = 60.0      # the span test_replay.py replays
MODEL_PATHS = ("mgt_twin", "config", "msg_defs")   # what makes a figure: uncommitted changes here mark it +dirty


def record() -> None:
    from mgt_twin.cli.main import main
    for name, scenario, effect, seed, config in BAGS:
        argv = ["bench-record", "--scenario", scenario, "--out", f"bags/{name}", "--seed", str(seed), "--force"]
        if config:
            argv += ["--config", config]
        if effect:
            argv += ["--effect", effect]
        print("mgt-twin " + " ".join(argv), flush=True)
        if main(argv) != 0:
            raise SystemExit(f"bench-record failed for {name}")


def measure() -> dict:
    from mgt_twin.effects import parse_effects
    from mgt_twin.model.config import load_config
    from mgt_twin.validation.compare import compare
    cfg = load_config()
    out = {}
    for title, bag, fx in COLUMNS:
        res = compare(ROOT / "bags" / bag, cfg, parse_effects(fx))
        out[title] = {"bag": bag, "effects": fx,
                      "signals": {k: {key: v[key] for key in ("mean_rel_error_pct", "uncertainty_pct",
                                                               "within_uncertainty")}
                                  | {"failing_windows": [[round(a, 1), round(b, 1)] for a, b in v["failing_windows"]]}
                                  for k, v in res["signals"].items()},
                      "inside": res["overall"]["signals_within_uncertainty"],
                      "scored": res["overall"]["signals_scored"],
                      "initial_state": res["overall"]["initial_state"]}
        print(f"compare {bag} {fx}: inside {out[title]['inside']}/{out[title]['scored']}", flush=True)
    return out


def _ev(res: dict) -> dict:
    from mgt_twin.diagnosis.objective import objective
    ev = objective(res)
    return {"J": round(ev.j, 4), "inside": ev.within, "scored": ev.scored}


def measure_studies() -> dict:
    """The figures the docs quote beyond the per-signal table: diagnose, calibrate, the
    conductance sweep, the settled heat-bag readings, closed loop, the replay span."""
    import numpy as np

    from mgt_twin.diagnosis import diagnose
    from mgt_twin.diagnosis.objective import noise_floor
    from mgt_twin.effects import parse_effects
    from mgt_twin.io.bag import read_bag
    from mgt_twin.model.config import load_config
    from mgt_twin.model.scenario import load_scenario
    from mgt_twin.ros.replay import head
    from mgt_twin.studies.calibration import MAX_NFEV, calibrate
    from mgt_twin.validation.compare import compare
    from mgt_twin.validation.report import hints
    cfg = load_config()
    out: dict = {}
    heat = read_bag(ROOT / "bags" / "hot_start_heat", cfg)
    heat.source = "bags/hot_start_heat"
    base = compare(heat, cfg, return_series=True)
    h = hints(base)[0]
    out["hint_heat"] = {"title": h["title"], "effect": h["effect"]}
    ser = base.pop("_series")
    t = np.asarray(ser["time"])
    late = t >= t[-1] - SETTLED_S
    p2, t2 = ser["compressor_outlet_pressure"], ser["compressor_outlet_temperature"]   # wire units: Pa, degC
    out["settled_heat"] = {"window_s": SETTLED_S,
                           "p2_twin_bar": float(np.nanmean(p2["twin"][late]) / 1e5),
                           "p2_bench_bar": float(np.nanmean(p2["meas"][late]) / 1e5),
                           "t2_bench_minus_twin_k": float(np.nanmean(t2["meas"][late] - t2["twin"][late]))}
    print("settled heat bag", out["settled_heat"], flush=True)
    rows = []
    for g in SWEEP_W_K:
        res = compare(heat, cfg, parse_effects([f"turbine_compressor_heat:conductance_w_k={g}"]))
        rows.append({"conductance_w_k": g, **_ev(res),
                     "p2_pct": res["signals"]["compressor_outlet_pressure"]["mean_rel_error_pct"],
                     "t2_pct": res["signals"]["compressor_outlet_temperature"]["mean_rel_error_pct"]})
        print("sweep", rows[-1], flush=True)
    out["sweep"] = {"rows": rows}
    steps = compare(ROOT / "bags" / "speed_steps", cfg, closed_loop=True)
    out["closed_loop_steps"] = {"fuel_mass_flow": {k: steps["signals"]["fuel_mass_flow"][k] for k in
                                                   ("mean_rel_error_pct", "uncertainty_pct", "bias_pct")}}
    out["initial_state"] = {}
    out["recorded_wall_k"] = float(load_scenario("hot_start").initial["recuperator_wall_k"])
    span = head(heat, REPLAY_SPAN_S)
    found = [f"turbine_compressor_heat:conductance_w_k={SWEEP_W_K[4]}"]
    out["replay_span"] = {"span_s": REPLAY_SPAN_S, "rows": [
        {"twin": "baseline", **_ev(compare(span, cfg))},
        {"twin": f"`--effect {found[0]}`", **_ev(compare(span, cfg, parse_effects(found)))}]}
    print("replay span", out["replay_span"], flush=True)
    for key, bag in (("diagnose_heat", "hot_start_heat"), ("diagnose_clean", "hot_start_clean")):
        rec = heat if bag == "hot_start_heat" else read_bag(ROOT / "bags" / bag, cfg)
        rec.source = f"bags/{bag}"
        d = diagnose(rec, cfg)
        out[key] = {k: d[k] for k in ("verdict", "message", "baseline", "noise_floor_J", "noise_floor", "chosen",
                                      "twin_runs", "kernel_calls", "evaluations")}
        out[key]["chosen"] = ({k: d["chosen"][k] for k in ("terms", "J", "signals_within", "signals_scored")}
                              if d["chosen"] else None)
        print(key, out[key]["verdict"], out[key]["message"], flush=True)
    # the bench engine: calibrated on its hot start, checked on its speed steps
    bench_cfg = load_config(ROOT / "config" / "bench_engine.yaml")
    fit_rec = read_bag(ROOT / "bags" / "bench_hot_start", cfg, allow_nan=True)
    fit_rec.source = "bags/bench_hot_start"
    cal = calibrate([fit_rec], cfg, max_nfev=MAX_NFEV)
    fitted = cal.pop("_cfg")
    held = ROOT / "bags" / "bench_speed_steps"
    params = []
    for p in cal["parameters"]:
        ref = cfg[p["target"]]
        truth = bench_cfg[p["target"]]
        truth = (truth / ref if ref else None) if p["kind"] == "scale" else truth
        if p["kind"] == "value" and truth == 0.0 and p["name"].startswith("speed_"):
            truth = None                  # the bench engine's own map is distorted instead
        params.append({k: p[k] for k in ("name", "kind", "value", "standard_error", "determined", "confounded",
                                         "at_bound")} | {"truth": truth})
    out["calibration"] = {
        "noise_floor_J": round(noise_floor(cfg), 4),
        "fit": {"before": _ev(compare(fit_rec, cfg)), "after": _ev(compare(fit_rec, fitted))},
        "held_out": {"before": _ev(compare(held, cfg)), "after": _ev(compare(held, fitted))},
        "fit_stats": {k: cal["fit"][k] for k in ("nfev", "kernel_calls", "engines_run", "message")},
        "parameters": params, "undetermined": [u["name"] for u in cal["undetermined"]],
        "confounded": cal["confounded"]}
    print("calibration", out["calibration"]["fit"], out["calibration"]["held_out"], flush=True)
    return out


def _bag_info(name: str = "hot_start_heat") -> dict:
    import yaml
    meta = yaml.safe_load((ROOT / "bags" / name / "metadata.yaml").read_text())
    return json.loads(meta["rosbag2_bagfile_information"]["custom_data"]["mgt_twin"])


def recorded_config_sha() -> str:
    """The config SHA-256 the heat bag was recorded with (its metadata)."""
    return _bag_info()["config_sha256"]


def provenance(recorded: bool) -> tuple[str, str, str]:
    """(commit the bags were recorded by, config SHA-256, commit the figures are measured at)."""
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", *MODEL_PATHS], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    measured = commit + ("+dirty" if dirty else "")
    sha = hashlib.sha256((ROOT / "config" / "micro10.yaml").read_bytes()).hexdigest()
    if recorded:
        return measured, sha, measured
    return _bag_info()["git_commit"], sha, measured


def reports() -> None:
    from mgt_twin.effects import parse_effects
    from mgt_twin.model.config import load_config
    from mgt_twin.validation.compare import compare
    from mgt_twin.validation.report import write_report
    cfg = load_config()
    for sub, fx in (("hot_start_heat", []), ("hot_start_heat_effect", ["turbine_compressor_heat"])):
        res = compare(ROOT / "bags" / "hot_start_heat", cfg, parse_effects(fx), return_series=True)
        res["overall"]["bag"] = "bags/hot_start_heat"
        write_report(res, ROOT / "bags" / "reports" / sub)
        print(f"report bags/reports/{sub}", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-record", action="store_true", help="keep the bags, re-measure and rewrite the docs")
    ap.add_argument("--no-reports", action="store_true", help="keep the reference reports in bags/reports/")
    a = ap.parse_args(argv)
    if not a.no_record:
        record()
    fig = measure()
    studies = measure_studies()
    for title in fig:                       # the initial state compare estimated, per bag
        studies["initial_state"].setdefault(fig[title]["bag"], fig[title].pop("initial_state"))
        fig[title].pop("initial_state", None)
    commit, sha, measured = provenance(not a.no_record)
    (ROOT / "bags" / "figures.json").write_text(json.dumps({"model_commit": commit,
                                                            "recorded_config_sha256": recorded_config_sha(),
                                                            "config_sha256": sha, "measured_at_commit": measured,
                                                            "columns": fig, "studies": studies}, indent=2) + "\n")
    sys.path.insert(0, str(ROOT / "tools"))
    import doc_figures
    for s in doc_figures.write(doc_figures.render_all()):
        print("rewritten:", s)
    if not a.no_reports:
        reports()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
