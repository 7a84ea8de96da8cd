"""Write every figure the docs quote, between markers, from where it comes from.

Run from the repository root (``make docs-figures`` does)::

    .venv/bin/python tools/doc_figures.py                          # bag and config figures
    .venv/bin/python tools/doc_figures.py --bench out/bench.json   # + the benchmark table
    .venv/bin/python tools/doc_figures.py --diagnosis out/bd0.json out/bd1.json   # + bench-diagnosis
    .venv/bin/python tools/doc_figures.py --check                  # only say which blocks differ
    .venv/bin/python tools/doc_figures.py measure out/bench.json -- bench --json   # run and record

A generated block sits between ``<!-- figures:NAME begin -->`` and ``<!-- figures:NAME
end -->`` in README.md, bags/README.md or a page of docs/; everything between the two
markers is this tool's output, so edit the renderer here, never the block.  The sources:

* ``bags/figures.json`` -- what ``tools/refresh_bag_docs.py`` measured on the shipped bags
  (compare per signal, diagnose, calibrate, the conductance sweep, the replay span);
* the shipped configs -- the Table 1 point and the sensitivity study, solved here (a few
  steady solves, so the first run in a tree compiles the steady solver);
* the code -- the effect library's table, from its registry;
* result files of ``mgt-twin bench --json`` and ``mgt-twin bench-diagnosis --json``, as
  written by ``measure`` (the result plus the commit, the CPU model, the core count and
  the load average before and after).  These are machine figures: without ``--bench`` /
  ``--diagnosis`` their blocks are left as they are (or, when empty, say how to make them).

``test/test_docs.py`` renders every bag and config block again and fails when a page
differs, so a page can only show what the shipped bags and configs give.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

FIGURES = ROOT / "bags" / "figures.json"
BEGIN = "<!-- figures:{} begin -->"
END = "<!-- figures:{} end -->"
_BLOCK = re.compile(r"<!-- figures:([a-z0-9-]+) begin -->\n(.*?)<!-- figures:\1 end -->", re.S)
PAGES = ("README.md", "bags/README.md", "docs/*.md")
RESULT_BLOCKS = ("bench", "bench-diagnosis", "soak")     # machine figures: only from a result file
MODEL_PATHS = ("mgt_twin", "config", "msg_defs")  # uncommitted changes here mark a result "+dirty"

HEAT = "`hot_start_heat`"
HEAT_FX = "`hot_start_heat` `--effect turbine_compressor_heat`"
CLEAN = "`hot_start_clean`"
STEPS = "`speed_steps`"
SHORT = ("compressor_outlet_pressure", "compressor_outlet_temperature", "shaft_speed", "electrical_power")


# --- helpers ------------------------------------------------------------------------------
def pages(root: Path = ROOT) -> list[Path]:
    out = []
    for pat in PAGES:
        out += sorted(root.glob(pat))
    return out


def blocks(text: str) -> dict[str, str]:
    """Every generated block of a page: name -> its text (between the markers)."""
    return {m.group(1): m.group(2) for m in _BLOCK.finditer(text)}


def splice(text: str, name: str, body: str) -> str:
    """``text`` with the block ``name`` replaced by ``body`` (every occurrence)."""
    body = body.rstrip("\n") + "\n"
    pat = re.compile(re.escape(BEGIN.format(name)) + r"\n.*?" + re.escape(END.format(name)), re.S)
    return pat.sub(lambda _m: f"{BEGIN.format(name)}\n{body}{END.format(name)}", text)


def load_figures(path: Path = FIGURES) -> dict:
    return json.loads(path.read_text())


def _sig(fig: dict, col: str, name: str) -> dict:
    return fig["columns"][col]["signals"][name]


def _pct(x: float, nd: int = 2) -> str:
    return f"{x:.{nd}f} %"


def _label(name: str) -> str:
    return name.replace("_", " ")


def _windows(v: dict) -> int:
    w = v["failing_windows"]
    return len(w) if isinstance(w, list) else int(w)


def _param(effect: str, name: str, value: float) -> str:
    """``conductance 2.52 W/K`` from the effect's declared units (``conductance_w_k = 2.52`` without)."""
    try:
        from mgt_twin.effects import REGISTRY
        unit = REGISTRY[effect].units.get(name)
    except Exception:  # noqa: BLE001 - the library not importable: the plain form
        unit = None
    if not unit:
        return f"{name} = {value:.2f}"
    suffix = "_" + unit.lower().replace("/", "_")
    base = name[:-len(suffix)] if name.endswith(suffix) else name
    return f"{base.replace('_', ' ')} {value:.2f} {unit}"


def _short(sha: str) -> str:
    dirty = sha.endswith("+dirty")
    return sha[:9] + (" (uncommitted changes)" if dirty else "")


# --- bags/figures.json: compare per signal -----------------------------------------------------
def _cell(v: dict, windows: bool) -> str:
    txt = f"{v['mean_rel_error_pct']:.2f} / {v['uncertainty_pct']:.2f}"
    if not v["within_uncertainty"]:
        txt = f"**{txt} ✗**"
    if windows and _windows(v):
        txt += f" ({_windows(v)} w)"
    return txt


def signal_table(fig: dict, names=None, windows: bool = True, sep: str = " of ") -> str:
    cols = [c for c in fig["columns"] if c in (HEAT, HEAT_FX, CLEAN, STEPS)]
    first = fig["columns"][cols[0]]["signals"]
    rows = ["| signal | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for n in names or first:
        label = f"`{n}`" if windows else _label(n)
        rows.append(f"| {label} | " + " | ".join(_cell(_sig(fig, c, n), windows) for c in cols) + " |")
    rows.append("| signals inside the band | " + " | ".join(
        f"{fig['columns'][c]['inside']}{sep}{fig['columns'][c]['scored']}" for c in cols) + " |")
    return "\n".join(rows)


def render_bags_provenance(fig: dict) -> str:
    return (f"Recorded by the model of git commit `{fig['model_commit']}` (config `config/micro10.yaml` with "
            f"SHA-256 `{fig['recorded_config_sha256']}`). The figures below were measured at commit "
            f"`{_short(fig['measured_at_commit'])}` with the config of SHA-256 `{fig['config_sha256']}`.")


def render_bags_table(fig: dict) -> str:
    return signal_table(fig, None, True, " of ")


def render_validation_table(fig: dict) -> str:
    return signal_table(fig, SHORT, False, " / ")


def _ratio(v: dict) -> float:
    return v["mean_rel_error_pct"] / v["uncertainty_pct"]


def _failing(fig: dict, col: str) -> list[str]:
    return [n for n, v in fig["columns"][col]["signals"].items() if not v["within_uncertainty"]]


def render_tour(fig: dict) -> str:
    """The README's tour: the heat bag compared, diagnosed, and compared with the effect."""
    st = fig["studies"]
    base, fx = fig["columns"][HEAT], fig["columns"][HEAT_FX]
    p2, t2, n = (_sig(fig, HEAT, k) for k in ("compressor_outlet_pressure", "compressor_outlet_temperature",
                                               "shaft_speed"))
    d = st["diagnose_heat"]
    hint = st["hint_heat"]
    term = d["chosen"]["terms"][0]
    (par, val), = term["parameters"].items()
    par = _param(term["effect"], par, val)
    return "\n".join([
        "| step | on `bags/hot_start_heat` |",
        "|---|---|",
        f"| compare | {base['inside']} of {base['scored']} signals inside their band; compressor outlet pressure "
        f"{_pct(p2['mean_rel_error_pct'])} mean error against a {_pct(p2['uncertainty_pct'])} band, its temperature "
        f"{_pct(t2['mean_rel_error_pct'])} against {_pct(t2['uncertainty_pct'])}; shaft speed inside "
        f"({_pct(n['mean_rel_error_pct'])} against {_pct(n['uncertainty_pct'])}) |",
        f"| report | first hint: *{hint['title'].lower()}* → `--effect {hint['effect']}` |",
        f"| diagnose | `{d['verdict']}`: `{term['effect']}`, {par}; J {d['baseline']['J']:.2f} → "
        f"{d['chosen']['J']:.2f} (noise floor {d['noise_floor_J']:.2f}) |",
        f"| compare `--effect {' '.join(fx['effects'])}` | {fx['inside']} of {fx['scored']} inside; compressor outlet pressure "
        f"{_pct(_sig(fig, HEAT_FX, 'compressor_outlet_pressure')['mean_rel_error_pct'])} |",
    ])


def render_validation_heat(fig: dict) -> str:
    """Step 1 of docs/validation.md: where the baseline twin fails on the heat bag."""
    st = fig["studies"]["settled_heat"]
    base = fig["columns"][HEAT]
    p2, t2, n = (_sig(fig, HEAT, k) for k in ("compressor_outlet_pressure", "compressor_outlet_temperature",
                                               "shaft_speed"))
    others = [f"`{k}`" for k in _failing(fig, HEAT) if k not in ("compressor_outlet_pressure",
                                                                  "compressor_outlet_temperature")]
    return "\n".join([
        f"* {base['inside']} of {base['scored']} signals inside their band.",
        f"* Compressor outlet pressure: {_pct(p2['mean_rel_error_pct'])} mean error against a "
        f"{_pct(p2['uncertainty_pct'])} band ({_ratio(p2):.1f} × the band); over the settled last "
        f"{st['window_s']:.0f} s the twin reads {st['p2_twin_bar']:.3f} bar, the bench {st['p2_bench_bar']:.3f} bar.",
        f"* Compressor outlet temperature: {_pct(t2['mean_rel_error_pct'])} (in °C) against "
        f"{_pct(t2['uncertainty_pct'])}; settled, the bench is {st['t2_bench_minus_twin_k']:.1f} K hotter.",
        f"* Shaft speed inside: {_pct(n['mean_rel_error_pct'])} against {_pct(n['uncertainty_pct'])}.",
        "* Outside as well: " + ", ".join(others) + ".",
    ])


def render_validation_effect(fig: dict) -> str:
    """Step 3 of docs/validation.md: the same bag with the effect."""
    fx = fig["columns"][HEAT_FX]
    rows = [f"{fx['inside']} of {fx['scored']} signals inside. Mean error, baseline → with the effect:", ""]
    for k in ("compressor_outlet_pressure", "compressor_outlet_temperature", "electrical_power", "air_mass_flow"):
        a, b = _sig(fig, HEAT, k), _sig(fig, HEAT_FX, k)
        c = _sig(fig, CLEAN, k)["mean_rel_error_pct"]
        rows.append(f"* {_label(k)}: {_pct(a['mean_rel_error_pct'])} → {_pct(b['mean_rel_error_pct'])} "
                    f"(band {_pct(b['uncertainty_pct'])}; on `hot_start_clean` {_pct(c)})")
    return "\n".join(rows)


def render_validation_sweep(fig: dict) -> str:
    sw = fig["studies"]["sweep"]
    gs = [r["conductance_w_k"] for r in sw["rows"]]
    best = min(sw["rows"], key=lambda r: r["J"])["conductance_w_k"]

    def fmt(r, key, nd=2):
        v = f"{r[key]:.{nd}f}" if isinstance(r[key], float) else str(r[key])
        return f"**{v}**" if r["conductance_w_k"] == best else v
    return "\n".join([
        "| G, W/K | " + " | ".join(f"{g:g}" for g in gs) + " |",
        "|---|" + "---:|" * len(gs),
        "| p2 mean error, % | " + " | ".join(fmt(r, "p2_pct") for r in sw["rows"]) + " |",
        "| T2 mean error, % | " + " | ".join(fmt(r, "t2_pct") for r in sw["rows"]) + " |",
        "| J | " + " | ".join(fmt(r, "J") for r in sw["rows"]) + " |",
        "| signals inside | " + " | ".join(fmt(r, "inside") for r in sw["rows"]) + " |",
    ])


def render_validation_noise(fig: dict) -> str:
    """The noise floor: what the twin scores on the bag recorded without any effect."""
    sig = fig["columns"][CLEAN]["signals"]
    groups = (("pressures", [k for k in sig if k.endswith("_pressure")]),
              ("temperatures", [k for k in sig if k.endswith("_temperature")]),
              ("shaft speed", ["shaft_speed"]), ("air flow", ["air_mass_flow"]),
              ("electrical power", ["electrical_power"]))
    rows = ["| `hot_start_clean` | mean error, % | band, % |", "|---|---:|---:|"]
    for label, names in groups:
        e = [sig[k]["mean_rel_error_pct"] for k in names]
        b = [sig[k]["uncertainty_pct"] for k in names]
        rng = (lambda v: f"{min(v):.2f}" if f"{min(v):.2f}" == f"{max(v):.2f}" else f"{min(v):.2f}–{max(v):.2f}")
        rows.append(f"| {label} | {rng(e)} | {rng(b)} |")
    win = [w for k, v in sig.items() for w in (v["failing_windows"] if isinstance(v["failing_windows"], list) else [])]
    rows += ["", f"{fig['columns'][CLEAN]['inside']} of {fig['columns'][CLEAN]['scored']} inside. Failing windows: "
             + ("; ".join(f"`{k}` " + ", ".join(f"{a:.1f}–{b:.1f} s" for a, b in v["failing_windows"])
                          for k, v in sig.items() if v["failing_windows"]) if win else "none") + "."]
    return "\n".join(rows)


def render_validation_initial(fig: dict) -> str:
    st = fig["studies"]["initial_state"]
    wall = fig["studies"]["recorded_wall_k"]
    rows = []
    for label in ("hot_start_heat", "hot_start_clean"):
        rows.append(f"* `{label}`: hot start, T_wall estimated at {st[label]['recuperator_wall_k']:.1f} K "
                    f"(recorded with {wall:.0f} K).")
    s = st["speed_steps"]
    rows.append(f"* `speed_steps`: steady start at {s['speed_rpm']:,.0f} rpm, TOT {s['tot_k'] - 273.15:.1f} °C."
                .replace(",", " "))
    return "\n".join(rows)


def render_validation_closed_loop(fig: dict) -> str:
    v = fig["studies"]["closed_loop_steps"]["fuel_mass_flow"]
    return (f"With `--closed-loop` on `speed_steps` the twin's own fuel controller gives a fuel flow "
            f"{abs(v['bias_pct']):.2f} % {'above' if v['bias_pct'] > 0 else 'below'} the bench's on average "
            f"(mean error {_pct(v['mean_rel_error_pct'])} against its {_pct(v['uncertainty_pct'])} band).")


def render_diagnose(fig: dict) -> str:
    """docs/diagnosis.md: the full library on the shipped bags."""
    st = fig["studies"]
    rows = ["| bag | verdict | chosen | J baseline → chosen | noise floor | inside | twin runs |",
            "|---|---|---|---:|---:|---:|---:|"]
    for key, bag in (("diagnose_heat", "hot_start_heat"), ("diagnose_clean", "hot_start_clean")):
        d = st[key]
        if d["chosen"]:
            chosen = " + ".join(t["spec"] for t in d["chosen"]["terms"])
            j = f"{d['baseline']['J']:.2f} → {d['chosen']['J']:.2f}"
            inside = f"{d['baseline']['signals_within']} → {d['chosen']['signals_within']} of {d['chosen']['signals_scored']}"
        else:
            chosen, j = "—", f"{d['baseline']['J']:.2f}"
            inside = f"{d['baseline']['signals_within']} of {d['baseline']['signals_scored']}"
        rows.append(f"| `{bag}` | `{d['verdict']}` | {f'`{chosen}`' if d['chosen'] else chosen} | {j} | "
                    f"{d['noise_floor_J']:.2f} | {inside} | {d['twin_runs']} |")
    d = st["diagnose_heat"]
    rows += ["", f"The output noise alone gives J {d['noise_floor']['output_noise_J']:.2f} "
             f"(√(2/π) × `sensors.sigma_per_accuracy`); the floor measured through the bag's instruments "
             f"(three noise draws of the twin's own run, scored as compare scores) is "
             f"{d['noise_floor']['used_J']:.2f}."]
    return "\n".join(rows)


def render_calibration(fig: dict) -> str:
    c = fig["studies"]["calibration"]
    rows = ["| run | uncalibrated twin (`config/micro10.yaml`) | after `calibrate bags/bench_hot_start` |",
            "|---|---|---|"]
    for key, label in (("fit", "`bench_hot_start` (the fit)"), ("held_out", "`bench_speed_steps` (held out)")):
        r = c[key]
        rows.append(f"| {label} | {r['before']['inside']} of {r['before']['scored']} within band, "
                    f"J {r['before']['J']:.2f} | {r['after']['inside']} of {r['after']['scored']}, J {r['after']['J']:.3f} |")
    f = c["fit_stats"]
    rows += ["", f"Noise floor of these bags: J {c['noise_floor_J']:.3f}; so the fit ends at "
             f"{c['fit']['after']['J'] / c['noise_floor_J']:.2f} × and the held-out run at "
             f"{c['held_out']['after']['J'] / c['noise_floor_J']:.2f} × the floor. The fit took {f['nfev']} evaluations, "
             f"{f['kernel_calls']} kernel calls and {f['engines_run']} engine runs "
             f"(least squares: {f['message'].rstrip('.')}).", "",
             "| parameter | fitted | ± | bench engine's own | note |", "|---|---:|---:|---:|---|"]
    for p in c["parameters"]:
        se = p["standard_error"]
        se = "—" if se is None else (f"{se:.3f}" if se >= 5e-4 else f"{se:.1e}")
        truth = f"{p['truth']:.3f}" if p["truth"] is not None else "—"
        note = "confounded" if p["confounded"] else ("not determined" if not p["determined"] else "")
        if p["at_bound"]:
            note = (note + ", at a bound").lstrip(", ")
        rows.append(f"| `{p['name']}` ({p['kind']}) | {p['value']:.3f} | {se} | {truth} | {note} |")
    return "\n".join(rows)


def render_replay(fig: dict) -> str:
    r = fig["studies"]["replay_span"]
    rows = [f"Compare's J on the first {r['span_s']:.0f} s of `bags/hot_start_heat` (the figure the monitor's "
            "`J` reaches at the end of that replay; the monitor takes the band per sample, so it may differ a little):", "",
            "| twin | J | signals within band |", "|---|---:|---:|"]
    for row in r["rows"]:
        rows.append(f"| {row['twin']} | {row['J']:.2f} | {row['inside']} of {row['scored']} |")
    return "\n".join(rows)


# --- the shipped configs -------------------------------------------------------------------
PAPER_SENSITIVITY = {"compressor": {"1": 0.36, "5": 1.92, "10": 4.15},
                     "turbine": {"1": 0.58, "5": 3.01, "10": 6.24}}


def config_figures() -> dict:
    """Table 1 point, the isentropic methods compared, and the sensitivity study, from the
    shipped config (the steady solver; cheap once it is compiled)."""
    import mgt_twin.effects  # noqa: F401 - the config may name effects
    from mgt_twin.model.config import load_config
    from mgt_twin.model.steady import steady_state
    from mgt_twin.studies.sensitivity import sensitivity
    cfg = load_config()
    s = steady_state(cfg).summary()
    paper = steady_state(cfg.replace(simulation__isentropic_method="paper")).summary()
    return {"steady": {k: v for k, v in s.items() if isinstance(v, (int, float))},
            "steady_paper_method": {k: paper[k] for k in ("compressor_power_kw", "turbine_power_kw", "power_el_kw")},
            "isentropic_method": cfg["simulation.isentropic_method"],
            "sensitivity": sensitivity(cfg)}


def render_table1(cf: dict) -> str:
    s = cf["steady"]
    rows = ["| quantity | Table 1 / target | twin |", "| --- | --- | --- |",
            f"| electric power | 10 kWe | {s['power_el_kw']:.2f} kW |",
            f"| electrical efficiency | 25 % | {100 * s['eta_el']:.2f} % |",
            f"| exhaust mass flow | 160 g/s | {1e3 * s['exhaust_mass_flow_kg_s']:.1f} g/s |",
            f"| recuperator effectiveness | ≈ 0.90 | {s['recuperator_effectiveness']:.3f} |",
            f"| recuperator pressure loss cold / hot | < 4 % | {100 * s['recuperator_dp_cold_frac']:.1f} % / "
            f"{100 * s['recuperator_dp_hot_frac']:.1f} % |",
            f"| TIT (uncooled radial turbine) | 500–950 °C | {s['tit_c']:.0f} °C |",
            f"| TOT | — | {s['tot_c']:.0f} °C |",
            f"| compressor pressure ratio | — | {s['pressure_ratio']:.2f} |",
            f"| compressor / turbine power | — | {s['compressor_power_kw']:.1f} kW / {s['turbine_power_kw']:.1f} kW |",
            f"| energy balance residual | < 0.1 % of fuel power | {abs(s['energy_balance_residual']):.0e} |"]
    p = cf["steady_paper_method"]
    dc = 100 * (p["compressor_power_kw"] / s["compressor_power_kw"] - 1)
    dt = 100 * (p["turbine_power_kw"] / s["turbine_power_kw"] - 1)
    rows += ["", f"With `simulation.isentropic_method: paper` (the mean-κ relation) instead of the default "
             f"`{cf['isentropic_method']}`, the same point gives {abs(dc):.2f} % {'less' if dc < 0 else 'more'} "
             f"compressor power and {abs(dt):.2f} % {'less' if dt < 0 else 'more'} turbine power "
             f"(P_el {p['power_el_kw']:.2f} kW against {s['power_el_kw']:.2f} kW)."]
    return "\n".join(rows)


def render_sensitivity(cf: dict) -> str:
    sens = cf["sensitivity"]
    steps = list(sens["compressor"])
    rows = ["| efficiency lowered | " + " | ".join(f"{k} %" for k in steps) + " |",
            "| --- |" + " --- |" * len(steps)]
    ratios = []
    for comp in ("compressor", "turbine"):
        rows.append(f"| {comp}, twin | " + " | ".join(f"{sens[comp][k]:.2f}" for k in steps) + " |")
        rows.append(f"| {comp}, paper | " + " | ".join(f"{PAPER_SENSITIVITY[comp][k]:.2f}" for k in steps) + " |")
        ratios += [sens[comp][k] / PAPER_SENSITIVITY[comp][k] - 1 for k in steps]
    t_over_c = [sens["turbine"][k] / sens["compressor"][k] for k in steps]
    s = cf["steady"]
    rows += ["", f"The twin is {100 * min(ratios):.0f}–{100 * max(ratios):.0f} % above the paper's figures "
             f"(acceptance ±30 %); the turbine weighs {min(t_over_c):.2f}–{max(t_over_c):.2f} × as much as the "
             f"compressor. The twin's compressor absorbs {s['compressor_power_kw']:.1f} kW and its turbine delivers "
             f"{s['turbine_power_kw']:.1f} kW to net {s['power_el_kw']:.0f} kWe."]
    return "\n".join(rows)


# --- the effect library (the code) ------------------------------------------------------------------
def render_effects_table(_=None) -> str:
    """docs/effects.md: the built-in plant effects with their search ranges, from the registry."""
    from mgt_twin.effects import BUILTIN, REGISTRY
    plant = [n for n in BUILTIN if getattr(REGISTRY[n], "kind", "plant") == "plant"]
    rows = [f"{len(plant)} built-in plant effects (`mgt-twin effects --json` has every field):", "",
            "| name | parameters (search range, unit) | acts on |", "| --- | --- | --- |"]
    def rng(c, k, lo_hi):
        unit = c.units.get(k, "")
        unit = "" if unit in ("", "-") else f", {unit}"
        sep = " to " if lo_hi[0] < 0 else "–"
        return f"{k} ({lo_hi[0]:g}{sep}{lo_hi[1]:g}{unit})"
    for n in plant:
        c = REGISTRY[n]
        params = ", ".join(rng(c, k, v) for k, v in c.search.items())
        mark = " ¹" if not getattr(c, "diagnosis_candidate", True) else ""
        rows.append(f"| `{n}`{mark} | {params} | {c.acts_on} |")
    return "\n".join(rows)


# --- machine results: mgt-twin bench / bench-diagnosis --------------------------------------------
BENCH_ROWS = (  # key, what, goal (text), test(value) -> met, format
    ("steady_point_ms", "one direct steady solve, ms", "≤ 5", lambda v: v <= 5, "{:.2f}"),
    ("realtime_factor", "simulated s per wall s, `hot_start`, one engine, no ROS", "≥ 5000",
     lambda v: v >= 5000, "{:.0f}"),
    ("ensemble_sim_seconds_per_second", "simulated s × engines per wall s, 256 engines", "≥ 20000",
     lambda v: v >= 20000, "{:.0f}"),
    ("ensemble_speedup_over_one_engine", "the ensemble over one engine", "—", None, "{:.2f}"),
    ("live_late_tick_fraction", "plant ticks > 2 ms late, four node processes at wall time", "< 1 %",
     lambda v: v < 0.01, "pct"),
    ("lockstep_speedup", "simulated / wall s, 60 s of `hot_start` in lockstep", "≥ 5 (aim 10)",
     lambda v: v >= 5, "{:.1f}"),
    ("calibrate_seconds", "`calibrate bags/bench_hot_start`, s", "≤ 60", lambda v: v <= 60, "{:.1f}"),
    ("diagnose_seconds", "`diagnose bags/hot_start_heat`, full library, s", "≤ 30", lambda v: v <= 30, "{:.1f}"),
    ("cli_help_seconds", "`mgt-twin --help`, s", "< 1", lambda v: v < 1, "{:.2f}"),
    ("step_cost_ratio", "kernel step against `--against REV`", "—", None, "{:.3f}"),
)
BENCH_HOWTO = ("Make it with `make docs-bench` (runs `mgt-twin bench --json` through "
               "`tools/doc_figures.py measure out/bench.json`, then writes this table), or from a result file "
               "made that way: `make docs-figures BENCH=out/bench.json`.")
DIAG_HOWTO = ("Make it with `tools/doc_figures.py measure out/bd0.json -- bench-diagnosis --cases 80 --seed 0 --json "
              "--workers 2` (the independent truth by default: about 11 s per case on 2 cores with two workers, the "
              "same JSON as one process; seed 1 likewise), then "
              "`make docs-figures DIAGNOSIS=\"out/bd0.json out/bd1.json\"`.")


def _machine(env: dict) -> str:
    if "commit" not in env:
        return "commit and machine not recorded in the result file"
    la0, la1 = env.get("load_average_start"), env.get("load_average_end")
    load = (f"load average {la0[0]:.2f} at the start, {la1[0]:.2f} at the end (1 min)" if la0 and la1 else "load not recorded")
    return (f"commit `{_short(env['commit'] + ('+dirty' if env.get('dirty') else ''))}`, {env['cpu_model']}, "
            f"{env['cores']} cores, {load}")


def _result(env: dict) -> dict:
    return env["result"] if "result" in env and "commit" in env else env


def render_bench(env: dict | None) -> str:
    if env is None:
        return "No result recorded. " + BENCH_HOWTO
    r = _result(env)
    cmd = " ".join(env.get("command", ["bench", "--json"]))
    rows = [f"`mgt-twin {cmd}`: {_machine(env)}.", "",
            "| figure | what | value | goal |", "| --- | --- | ---: | --- |"]
    for key, what, goal, ok, fmt in BENCH_ROWS:
        if key not in r or not isinstance(r[key], (int, float)):
            continue
        val = f"{100 * r[key]:.2f} %" if fmt == "pct" else fmt.format(r[key])
        if key == "diagnose_seconds" and "diagnose_verdict" in r:
            val += f" (`{r['diagnose_verdict']}`)"
        if key == "step_cost_ratio":
            what += f" `{str(r.get('against_rev', '?'))[:9]}`"
        mark = "" if ok is None else (" ✓" if ok(r[key]) else " ✗")
        rows.append(f"| `{key}` | {what} | {val} | {goal}{mark} |")
    la = [x[0] for x in (env.get("load_average_start"), env.get("load_average_end")) if x]
    if la and env.get("cores") and max(la) > env["cores"]:
        rows += ["", f"The machine was busy with other work (load average above its {env['cores']} cores): these "
                 "figures are lower bounds of what the code does on a quiet machine, and a goal marked ✗ here "
                 "says more about the load than about the code."]
    missing = [k for k in ("live_error", "calibrate_bench_error", "diagnose_seconds_error") if k in r]
    if missing:
        rows += ["", "Not measured: " + "; ".join(f"{k}: {r[k]}" for k in missing) + "."]
    rows += ["", BENCH_HOWTO.replace("Make it with", "Measure it again with", 1)]
    return "\n".join(rows)


SOAK_HOWTO = ("Make it with `tools/doc_figures.py measure out/soak.json -- bench --soak 1000000 --json` "
              "(about 6 minutes on 2 cores: the graph runs ~30 x real time), then `make docs-figures SOAK=out/soak.json`.")


def render_soak(env: dict | None) -> str:
    """The soak of the live graph (``bench --soak``): loss, memory growth, step latency."""
    if env is None:
        return "No result recorded. " + SOAK_HOWTO
    r = _result(env)
    lat = r["soak_step_latency"]
    first, last = lat["first_tenth"], lat["last_tenth"]
    rss0, rss1 = r["soak_rss_mb"]["at_10pct"], r["soak_rss_mb"]["at_100pct"]
    lost = r["soak_samples_lost"]
    ratio = lat["p99_ratio"]
    gmax = r["soak_rss_growth_max"]
    rows = [f"`mgt-twin {' '.join(env.get('command', ['bench', '--soak']))}`: {_machine(env)}.", "",
            f"{r['soak_steps_run']:,} lockstep steps ({r['soak_sim_seconds'] / 3600:.2f} h simulated) in "
            f"{r['soak_wall_seconds'] / 60:.1f} min of wall time ({r['soak_speedup']:.2f} x real time); "
            f"ERRORs on /diagnostics: {len(r['soak_errors'])}.", "",
            "| figure | value | goal |", "| --- | ---: | --- |",
            f"| measured samples lost (all {len(r['soak_samples'])} topics) | {lost} | 0{' ✓' if lost == 0 else ' ✗'} |",
            f"| stale IRB answers dropped / pairings at the end | {r['soak_loop']['irb_stale_dropped']} / "
            f"{r['soak_loop']['irb_pairing']}, {r['soak_loop']['fuel_pairing']} | 0 / sample, sample |",
            f"| node memory growth, 10 % to 100 % of the run (largest) | "
            f"{'n/a' if gmax is None else f'{100 * gmax:+.2f} %'} | ≤ 5 %"
            f"{'' if gmax is None else (' ✓' if gmax <= 0.05 else ' ✗')} |",
            f"| step latency p50, first / last tenth | {first['p50_ms']:.3f} / {last['p50_ms']:.3f} ms | |",
            f"| step latency p99, first / last tenth | {first['p99_ms']:.3f} / {last['p99_ms']:.3f} ms "
            f"(× {ratio:.2f}) | ≤ 1.2 ×{' ✓' if ratio is not None and ratio <= 1.2 else ' ✗'} |",
            f"| step latency max, first / last tenth | {first['max_ms']:.1f} / {last['max_ms']:.1f} ms | |",
            f"| steps slower than real time, first / last tenth | {first['slower_than_real_time']} / "
            f"{last['slower_than_real_time']} | |", "",
            "Resident memory per node (MB, 10 % → 100 %): "
            + ", ".join(f"{n} {rss0[n]:.1f} → {rss1[n]:.1f}" for n in sorted(rss0)) + ".",
            "", SOAK_HOWTO.replace("Make it with", "Measure it again with", 1)]
    return "\n".join(rows)


DIAG_ROWS = (  # metric key, label, goal
    ("cases", "cases", ""),
    ("false_alarm_rate", "false-alarm rate", "≤ 0.05"),
    ("detection_rate", "detection rate", ""),
    ("top1_strong_single", "top-1, strong single effects (strict)", "≥ 0.90"),
    ("top1_group_strong_single", "top-1 by alias group / isolation class, strong singles", "≥ 0.90"),
    ("top3_single", "top-3, all single effects", ""),
    ("rest_not_wrong_confident", "the rest: not a wrong confident answer", "≥ 0.80"),
    ("instrument_top1", "instrument faults: top-1", ""),
    ("instrument_named_as_instrument", "instrument faults named as instrument faults", "≥ 0.90"),
    ("two_effects_both_found", "two effects: both found", "≥ 0.60"),
    ("median_magnitude_error", "median fitted-magnitude error", "≤ 0.15"),
    ("seconds_per_case", "seconds per case", ""),
)


def render_bench_diagnosis(envs: list[dict] | None) -> str:
    if not envs:
        return "No result recorded. " + DIAG_HOWTO
    res = [_result(e) for e in envs]
    seeds = [r.get("seed", "?") for r in res]
    machines = [_machine(e) for e in envs]
    where = (machines[0].replace("result file", "result files") if len(set(machines)) == 1
             else "; ".join(f"seed {s}: {m}" for s, m in zip(seeds, machines)))
    truth = res[0].get("truth", "twin-variant")          # results before --truth existed: the twin variant
    plural = "s" if len(seeds) > 1 else ""
    rows = [f"`mgt-twin bench-diagnosis --truth {truth} --cases {res[0]['metrics']['cases']}`, seed{plural} "
            f"{', '.join(str(s) for s in seeds)}: {where}.", "",
            "| metric | " + " | ".join(f"seed {s}" for s in seeds) + " | goal |",
            "| --- |" + " ---: |" * len(seeds) + " --- |"]
    for key, label, goal in DIAG_ROWS:
        vals = []
        for r in res:
            v = r["metrics"].get(key)
            vals.append("—" if v is None else (f"{v:g}" if isinstance(v, (int, float)) else str(v)))
        rows.append(f"| {label} | " + " | ".join(vals) + f" | {goal} |")
    rows.append("| verdicts | " + " | ".join(", ".join(f"{k} {v}" for k, v in sorted(r["metrics"]["verdicts"].items()))
                                          for r in res) + " | |")
    rows += ["", DIAG_HOWTO.replace("Make it with", "Measure it again with", 1)]
    return "\n".join(rows)


# --- all blocks --------------------------------------------------------------------------------------
BAG_BLOCKS = {
    "bags-provenance": render_bags_provenance, "bags-table": render_bags_table,
    "validation-table": render_validation_table, "tour": render_tour,
    "validation-heat": render_validation_heat, "validation-effect": render_validation_effect,
    "validation-sweep": render_validation_sweep, "validation-noise": render_validation_noise,
    "validation-initial": render_validation_initial, "validation-closed-loop": render_validation_closed_loop,
    "diagnose": render_diagnose, "calibration": render_calibration, "replay": render_replay,
}
CONFIG_BLOCKS = {"table1": render_table1, "sensitivity": render_sensitivity}
CODE_BLOCKS = {"effects-table": render_effects_table}


def render_all(fig: dict | None = None, cf: dict | None = None) -> dict[str, str]:
    """Every bag and config block (the ones a test can check), name -> text."""
    fig = fig if fig is not None else load_figures()
    cf = cf if cf is not None else config_figures()
    out = {k: f(fig) for k, f in BAG_BLOCKS.items()}
    out.update({k: f(cf) for k, f in CONFIG_BLOCKS.items()})
    out.update({k: f() for k, f in CODE_BLOCKS.items()})
    return out


def write(rendered: dict[str, str], root: Path = ROOT, check: bool = False) -> list[str]:
    """Splice ``rendered`` into every page that has the block; the (page, block) pairs that
    differed.  ``check``: write nothing."""
    stale = []
    for page in pages(root):
        text = page.read_text()
        new = text
        for name in blocks(text):
            if name in rendered:
                new = splice(new, name, rendered[name])
        for name in blocks(text):
            if blocks(text)[name] != blocks(new)[name]:
                stale.append(f"{page.relative_to(root)}: {name}")
        if new != text and not check:
            page.write_text(new)
    return stale


def _read_result(path: str) -> dict:
    return json.loads(Path(path).read_text())


# --- measure: run mgt-twin and keep the machine with the result --------------------------------------
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_state(root: Path = ROOT) -> tuple[str, bool]:
    sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", *MODEL_PATHS],
                                cwd=root, capture_output=True, text=True).stdout.strip())
    return sha, dirty


def measure(out: Path, argv: list[str]) -> int:
    """``mgt-twin ARGV`` (which prints one JSON document) in a fresh interpreter; ``out``: its
    result with the commit, the CPU, the core count and the load before and after."""
    sha, dirty = git_state()
    env = {"command": argv, "commit": sha, "dirty": dirty, "cpu_model": cpu_model(), "cores": os.cpu_count(),
           "load_average_start": list(os.getloadavg())}
    proc = subprocess.run([sys.executable, "-m", "mgt_twin.cli", *argv], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        print(f"mgt-twin {' '.join(argv)} failed (exit {proc.returncode})", file=sys.stderr)
        return proc.returncode
    text = proc.stdout
    env["load_average_end"] = list(os.getloadavg())
    env["result"] = json.loads(text[text.index("{"):])
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(env, indent=2) + "\n")
    print(f"{out}: mgt-twin {' '.join(argv)} at {sha[:9]}{' (dirty)' if dirty else ''}, "
          f"{env['cpu_model']}, {env['cores']} cores")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["measure"]:
        if len(argv) < 2:
            raise SystemExit("usage: doc_figures.py measure OUT.json [-- MGT-TWIN ARGS]")
        rest = argv[2:]
        rest = rest[1:] if rest[:1] == ["--"] else rest
        return measure(Path(argv[1]), rest or ["bench", "--json"])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bench", metavar="FILE", help="a result of `measure ... -- bench --json` (or a raw bench JSON)")
    ap.add_argument("--diagnosis", metavar="FILE", nargs="+", help="results of bench-diagnosis --json, one per seed")
    ap.add_argument("--soak", metavar="FILE", help="a result of `measure ... -- bench --soak 1000000 --json`")
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 naming the blocks that differ")
    a = ap.parse_args(argv)
    rendered = render_all()
    if a.bench:
        rendered["bench"] = render_bench(_read_result(a.bench))
    if a.diagnosis:
        rendered["bench-diagnosis"] = render_bench_diagnosis([_read_result(f) for f in a.diagnosis])
    if a.soak:
        rendered["soak"] = render_soak(_read_result(a.soak))
    for page in pages():                      # an empty result block says how to fill it
        for name, body in blocks(page.read_text()).items():
            if name in RESULT_BLOCKS and name not in rendered and not body.strip():
                rendered[name] = {"bench": render_bench, "soak": render_soak}.get(name, render_bench_diagnosis)(None)
    unknown = sorted({n for p in pages() for n in blocks(p.read_text())} - set(rendered) - set(RESULT_BLOCKS))
    if unknown:
        raise SystemExit(f"blocks without a renderer: {', '.join(unknown)}")
    stale = write(rendered, check=a.check)
    for s in stale:
        print(("differs: " if a.check else "rewritten: ") + s)
    return 1 if (a.check and stale) else 0


if __name__ == "__main__":
    raise SystemExit(main())
