"""The report of ``mgt-twin calibrate --report DIR``: what was fitted, how well, before/after.

``DIR/index.md``: the parameters (prior, fitted value, standard error, determined or not
and why, on a bound), the strongest correlations, and per run and signal the mean error
before and after against the band; ``DIR/<run>/before`` and ``DIR/<run>/after`` are the
``compare`` reports (a plot per signal) of the uncalibrated and the calibrated twin;
``DIR/healthy_baseline.png`` the learned healthy residual of every signal over the
operating envelope with its band (:func:`plot_baseline`), and the held-out runs' scores.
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
    hb = res.get("healthy_baseline")
    if hb:
        lines += ["", "## Healthy baseline", "",
                  f"What the calibrated twin still misses on these healthy runs, learned over the operating "
                  f"condition ({hb['points']} points; `{hb['file']}`): ![healthy baseline](healthy_baseline.png)", ""]
        if hb.get("held_out"):
            lines += ["Each run judged by the baseline learned from the others (leave one run out):", "",
                      "| held-out run | signals within band | outside the envelope |", "| --- | --- | --- |"]
            lines += [f"| {h['bag']} | {h['signals_within']} of {h['signals_scored']} | "
                      f"{100 * h['outside_envelope_fraction']:.0f} % |" for h in hb["held_out"]]
    for run in res.get("runs", []):
        lines += ["", f"## {run['bag']}", "",
                  f"J {run['J_before']:.3f} -> {run['J_after']:.3f}; within band {run['within_before']} -> "
                  f"{run['within_after']} of {run['signals_scored']}", "",
                  "| signal | before % | after % | band % | within after |", "| --- | --- | --- | --- | --- |"]
        for n, s in run["signals"].items():
            lines.append(f"| {n} | {s['before_pct']:.3f} | {s['after_pct']:.3f} | {s['band_pct']:.3f} | "
                         f"{'yes' if s['within_after'] else 'no'} |")
    return "\n".join(lines) + "\n"


def plot_baseline(baseline, path: Path) -> None:
    """One panel per signal: the training residuals (bands) against corrected speed, and the
    learned residual along corrected speed with the other conditions at their median, with
    its +-2 SD band; the instrument band is +-1."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = sorted(baseline.signals)
    cols = 3
    rows = max(1, (len(names) + cols - 1) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), squeeze=False)
    x = baseline.x
    speed = x[:, 0] * baseline.x_std[0] + baseline.x_mean[0]
    grid = np.linspace(x[:, 0].min(), x[:, 0].max(), 60)
    xq = np.tile(np.median(x, axis=0), (len(grid), 1))
    xq[:, 0] = grid
    gs = grid * baseline.x_std[0] + baseline.x_mean[0]
    for ax, name in zip(axes.ravel(), names):
        s = baseline.signals[name]
        mu, sd = baseline._model(name).predict(xq, return_std=True)
        ax.axhspan(-1.0, 1.0, color="0.9", label="instrument band")
        ax.scatter(speed, s.y, s=4, color="tab:blue", alpha=0.5, label="healthy runs")
        ax.plot(gs, mu, color="tab:red", label="learned")
        ax.fill_between(gs, mu - 2 * sd, mu + 2 * sd, color="tab:red", alpha=0.2, label="+-2 SD")
        ax.set_title(name.replace("_", " "), fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(names):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=6, loc="best")
    fig.supxlabel("corrected speed (fraction of design)", fontsize=8)
    fig.supylabel("measured - twin (bands)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_calibration_report(res: dict, before: list[dict], after: list[dict], out_dir: str | Path,
                             baseline=None) -> Path:
    from .report import write_report
    out = Path(out_dir)
    if out.is_dir() and any(out.iterdir()) and not (out / "calibration.json").is_file():
        raise OutputError(out, "--report", "a new folder, or an earlier calibration report to replace", str(out))
    with atomic_dir(out, overwrite=True, option="--report") as tmp:
        for i, (b, a) in enumerate(zip(before, after)):
            sub = tmp / (Path(res["bags"][i]).name or f"run{i}")
            write_report(b, sub / "before", title="uncalibrated twin")
            write_report(a, sub / "after", title="calibrated twin")
        if baseline is not None:
            plot_baseline(baseline, tmp / "healthy_baseline.png")
        (tmp / "calibration.json").write_text(json.dumps(res, indent=2, default=float))
        (tmp / "index.md").write_text(render(res))
    return out
