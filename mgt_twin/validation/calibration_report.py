"""The report of ``mgt-twin calibrate --report DIR``: what was fitted, how well, before/after.

``DIR/index.md``: the parameters (prior, fitted value, standard error, determined or not
and why, on a bound), the strongest correlations, and per run and signal the mean error
before and after against the band; ``DIR/<run>/before`` and ``DIR/<run>/after`` are the
``compare`` reports (a plot per signal) of the uncalibrated and the calibrated twin.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..atomic import atomic_dir
from ..errors import OutputError

TOP_CORRELATIONS = 8


def _fmt(v, nd=4) -> str:
    return "—" if v is None else f"{v:.{nd}g}"


def render(res: dict) -> str:
    lines = ["# Calibration", "", f"Bags: {', '.join(res['bags'])}  ", f"Config written: `{res.get('config')}`  ",
             f"calibrate_seconds: {res['calibrate_seconds']}, noise floor J {res.get('noise_floor_J')}", ""]
    if res["signals_missing"]:
        lines += [f"Signals not measured (not scored, not fitted): {', '.join(res['signals_missing'])}", ""]
    lines += ["## Parameters", "", "| parameter | target | prior | fitted | std. error | determined | note |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for p in res["parameters"]:
        det = ("yes" if p["determined"] else "confounded (fitted under its prior)" if p.get("confounded")
               else "**no** (prior kept)")
        if p["at_bound"]:
            det += ", **on a bound**"
        lines.append(f"| {p['name']} | `{p['target']}` | {_fmt(p['prior'])} | {_fmt(p['value'])} | "
                     f"{_fmt(p['standard_error'], 2)} | {det} | {p['note']} |")
    if res["undetermined"]:
        lines += ["", "Not determined by these data:", ""]
        lines += [f"* **{u['name']}**: {u['reason']}" for u in res["undetermined"]]
    if res.get("confounded"):
        lines += ["", "Seen by these data but not separable from another parameter (fitted under the prior, "
                  "which splits what the data determine together):", ""]
        lines += [f"* **{c['name']}**: most correlated with {c['most_correlated_with']} ({c['correlation']:+.2f})"
                  for c in res["confounded"]]
    names = res["correlation"]["names"]
    c = np.array(res["correlation"]["matrix"])
    pairs = sorted(((abs(c[i, j]), names[i], names[j], c[i, j]) for i in range(len(names))
                    for j in range(i + 1, len(names))), reverse=True)[:TOP_CORRELATIONS]
    lines += ["", "## Strongest correlations", ""] + [f"* {a} / {b}: {v:+.2f}" for _, a, b, v in pairs]
    for run in res.get("runs", []):
        lines += ["", f"## {run['bag']}", "",
                  f"J {run['J_before']:.3f} -> {run['J_after']:.3f}; within band {run['within_before']} -> "
                  f"{run['within_after']} of {run['signals_scored']}", "",
                  "| signal | before % | after % | band % | within after |", "| --- | --- | --- | --- | --- |"]
        for n, s in run["signals"].items():
            lines.append(f"| {n} | {s['before_pct']:.3f} | {s['after_pct']:.3f} | {s['band_pct']:.3f} | "
                         f"{'yes' if s['within_after'] else 'no'} |")
    return "\n".join(lines) + "\n"


def write_calibration_report(res: dict, before: list[dict], after: list[dict], out_dir: str | Path) -> Path:
    from .report import write_report
    out = Path(out_dir)
    if out.is_dir() and any(out.iterdir()) and not (out / "calibration.json").is_file():
        raise OutputError(out, "--report", "a new folder, or an earlier calibration report to replace", str(out))
    with atomic_dir(out, overwrite=True, option="--report") as tmp:
        for i, (b, a) in enumerate(zip(before, after)):
            sub = tmp / (Path(res["bags"][i]).name or f"run{i}")
            write_report(b, sub / "before", title="uncalibrated twin")
            write_report(a, sub / "after", title="calibrated twin")
        (tmp / "calibration.json").write_text(json.dumps(res, indent=2, default=float))
        (tmp / "index.md").write_text(render(res))
    return out
