"""The comparison report for people: plots per signal, a Fig. 7-style error chart, index.md.

:func:`write_report` takes the result of :func:`mgt_twin.validation.compare.compare`
called with ``return_series=True`` and writes into ``out_dir``:

* ``index.md``: where the twin fails, in sentences, worst first (signal, how far outside
  its band, when) and what physics is probably missing (:func:`hints`), then a table of
  every signal and the figures;
* ``errors.png``: mean and max relative error (Eq. 22) per signal against the sensor
  uncertainty (Table 2), like the paper's Fig. 7;
* ``<signal>.png`` per scored signal: measurement with its uncertainty band and the twin
  (top), relative error with the band (bottom), failing windows shaded in both;
* ``result.json``: the JSON result of ``compare``.

The directory is assembled in a temporary sibling and renamed into place: a crash never
leaves a half-written report, and an existing report of the same name is replaced whole.

"Worst first" ranks the failing signals by how many times the sensor band their mean
error is (mean_rel_error_pct / uncertainty_pct); signals that are inside the band on
average but leave it for 2 s or more (``failing_windows``) follow as excursions.

The hints are rules about signs of the bias (twin - measurement) that a gas-turbine
engineer would read off Fig. 7; they point at an effect to try (``--effect``) and say
why, they prove nothing.  The compare-with-the-effect run is the test.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..atomic import atomic_dir
from ..errors import OutputError
from ..units import k_to_c
from .scoring import band_ratio

# display units for people: wire unit -> (label, factor)
DISPLAY = {"Pa": ("bar", 1e-5), "rad/s": ("krpm", 60.0 / (2.0 * math.pi) / 1000.0), "W": ("kW", 1e-3),
           "kg/s": ("g/s", 1e3), "degC": ("°C", 1.0)}
LABEL = {
    "compressor_outlet_temperature": "compressor outlet temperature",
    "compressor_outlet_pressure": "compressor outlet pressure",
    "recuperator_cold_outlet_temperature": "recuperator cold-side outlet temperature",
    "recuperator_cold_outlet_pressure": "recuperator cold-side outlet pressure",
    "turbine_inlet_temperature": "turbine inlet temperature (TIT)",
    "turbine_inlet_pressure": "turbine inlet pressure",
    "turbine_outlet_temperature": "turbine outlet temperature (TOT)",
    "turbine_outlet_pressure": "turbine outlet pressure",
    "recuperator_hot_outlet_temperature": "recuperator hot-side outlet temperature",
    "recuperator_hot_outlet_pressure": "recuperator hot-side outlet pressure",
    "shaft_speed": "shaft speed",
    "air_mass_flow": "air mass flow",
    "electrical_power": "electrical power",
}
# the gas path downstream of the compressor, up to the turbine: their pressure level is set by p2
PRESSURE_CHAIN = ("recuperator_cold_outlet_pressure", "turbine_inlet_pressure")
NEAR_ZERO = 0.10        # a window whose median |reading| is below 10 % of the signal's max is "near zero"


def _label(name: str) -> str:
    return LABEL.get(name, name.replace("_", " "))


def _fmt_abs(value: float, unit: str) -> str:
    """A bias in a readable unit (Pa -> kPa, rad/s -> rpm, W, kg/s -> g/s, degC -> K)."""
    if unit == "Pa":
        return f"{value / 1e3:+.2f} kPa"
    if unit == "rad/s":
        return f"{value * 60 / (2 * math.pi):+.0f} rpm"
    if unit == "W":
        return f"{value:+.0f} W"
    if unit == "kg/s":
        return f"{value * 1e3:+.2f} g/s"
    if unit == "degC":
        return f"{value:+.1f} K"
    return f"{value:+.4g} {unit}"


def _fmt_windows(wins: list, duration: float, total: float) -> str:
    if not wins:
        return "never for 2 s or more"
    if len(wins) == 1 and wins[0][1] - wins[0][0] >= 0.98 * duration:
        return f"for the whole run ({wins[0][0]:.1f}–{wins[0][1]:.1f} s)"
    longest = max(wins, key=lambda w: w[1] - w[0])
    if len(wins) == 1:
        return f"from {wins[0][0]:.1f} s to {wins[0][1]:.1f} s ({total:.0f} s of {duration:.0f} s)"
    shown = ", ".join(f"{a:.1f}–{b:.1f} s" for a, b in wins[:3]) + (", ..." if len(wins) > 3 else "")
    return (f"in {len(wins)} windows totalling {total:.0f} s of {duration:.0f} s ({shown}; "
            f"longest {longest[0]:.1f}–{longest[1]:.1f} s)")


# ----------------------------------------------------------------------------- analysis
def _severity(v: dict) -> float:
    return band_ratio(v)


def _failing(sig: dict, name: str) -> bool:
    v = sig.get(name)
    return bool(v) and v.get("mean_rel_error_pct") is not None and not v["within_uncertainty"]


def _inside(sig: dict, name: str) -> bool:
    v = sig.get(name)
    return bool(v) and v.get("mean_rel_error_pct") is not None and v["within_uncertainty"] and not v["failing_windows"]


def _meas_low(sig: dict, name: str) -> bool:
    """Measured below the twin, beyond the band (twin reads high)."""
    return _failing(sig, name) and sig[name]["bias"] > 0


def _meas_high(sig: dict, name: str) -> bool:
    return _failing(sig, name) and sig[name]["bias"] < 0


def _tail(series: dict | None, name: str, frac: float = 0.1) -> float | None:
    """Mean |relative error| over the last ``frac`` of the run (settled part), in %."""
    if not series or name not in series:
        return None
    e = series[name]["err_pct"]
    n = max(1, int(len(e) * frac))
    x = np.abs(e[-n:])
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else None


def _near_zero_windows(series: dict | None, name: str, wins: list, t: np.ndarray | None) -> bool:
    """All of a signal's failing windows lie where its reading is near zero."""
    if not series or name not in series or not wins or t is None:
        return False
    m = np.abs(series[name]["meas"])
    top = np.nanmax(m)
    for a, b in wins:
        sel = (t >= a - 1e-9) & (t <= b + 1e-9)
        if not np.nanmedian(m[sel]) < NEAR_ZERO * top:
            return False
    return True


def _diabatic_compression(sig: dict) -> dict:
    """Rule 1 of :func:`hints`: compressor outlet pressure low and temperature high at the
    right speed -- heat entering the compressor; with what the air flow and the pressures
    downstream add to the picture."""
    p2, t2 = "compressor_outlet_pressure", "compressor_outlet_temperature"
    spd, air = "shaft_speed", "air_mass_flow"
    s_p, s_t, s_n = sig[p2], sig[t2], sig[spd]
    air_txt = ""
    if air in sig and sig[air].get("mean_rel_error_pct") is not None:
        if _meas_low(sig, air):
            air_txt = (f" The measured air mass flow is lower too ({-sig[air]['bias_pct']:+.1f} % on average, "
                       f"band {sig[air]['uncertainty_pct']:.1f} %): warmer air at the impeller has a lower "
                       "corrected speed N/sqrt(T), hence lower corrected flow and pressure ratio on the same map.")
        elif not _failing(sig, air):
            air_txt = " The air mass flow is inside its band: the operating point moved at unchanged air flow."
    chain = [n for n in PRESSURE_CHAIN if _meas_low(sig, n)
             and abs(sig[n]["bias_pct"] - s_p["bias_pct"]) < 0.3 * abs(s_p["bias_pct"])]
    chain_txt = ""
    if chain:
        fracs = ", ".join("%+.2f %%" % -sig[n]["bias_pct"] for n in chain)
        chain_txt = (" The " + " and ".join(_label(n) for n in chain) + " are low by about the same fraction "
                     f"({fracs}): the cycle pressure level downstream is set by the compressor, they follow it.")
    return {
        "title": "Heat entering the compressor (diabatic compression)",
        "effect": "turbine_compressor_heat",
        "signals": [p2, t2, *chain],
        "text": (f"The compressor outlet pressure is low ({-s_p['bias_pct']:+.2f} %, band "
                 f"{s_p['uncertainty_pct']:.2f} %) AND the compressor outlet temperature is high "
                 f"({_fmt_abs(-s_t['bias'], 'degC')}, {-s_t['bias_pct']:+.1f} % in degC) together, while the "
                 f"shaft speed is where the twin has it (mean error {s_n['mean_rel_error_pct']:.2f} %, band "
                 f"{s_n['uncertainty_pct']:.2f} %). An adiabatic compressor at the same speed cannot do this: "
                 "lower pressure ratio and hotter outlet at once means the air took up heat before or during "
                 "compression -- heat conducted from the turbine through the common housing and shaft into "
                 "the intake and impeller (the paper's explanation of its > 2 % steady compressor outlet "
                 "pressure error, Sec. 4 / Fig. 7)." + air_txt + chain_txt +
                 " Try the twin with this physics: `mgt-twin compare BAG --effect turbine_compressor_heat` "
                 "(parameter conductance_w_k, default 2.5 W/K)."),
    }


def hints(result: dict) -> list[dict]:
    """Likely missing physics from the pattern of biases: [{"title", "text", "effect", "signals"}].

    Each hint names the signals it explains; ``effect`` is an ``--effect`` spec to try or
    None.  Rules (bias = twin - measurement, "low" = measured below the twin beyond the band):

    1. compressor outlet pressure low AND compressor outlet temperature high while the
       shaft speed is inside its band: heat entering the compressor (diabatic
       compression; paper Sec. 4, Fig. 7 discussion) -> ``turbine_compressor_heat``.
    2. compressor outlet temperature high, pressure inside: compressor efficiency below the map.
    3. compressor outlet pressure low, temperature inside: compressor pressure ratio / flow
       characteristic below the map (map scaling, fouling).
    4. recuperator cold outlet AND turbine inlet temperatures low at the measured fuel
       flow, compressor outlet inside: heat lost from the recuperator to the test cell.
    5. turbine outlet temperature high with the turbine inlet temperature inside:
       turbine efficiency below the map.
    6. electrical power off while the gas path is inside: generator / power-electronics
       efficiency or bearing losses.
    7. shaft speed outside its band: the speed loop (IRB) of the twin does not follow the
       bench's -- check that cmd/n_ref is the set point the bench used.
    """
    sig = result["signals"]
    out: list[dict] = []
    p2, t2 = "compressor_outlet_pressure", "compressor_outlet_temperature"
    spd = "shaft_speed"
    if _meas_low(sig, p2) and _meas_high(sig, t2) and not _failing(sig, spd):
        out.append(_diabatic_compression(sig))
    elif _meas_high(sig, t2) and not _failing(sig, p2):
        out.append({"title": "Compressor efficiency below the map", "effect": "efficiency_scale:compressor=0.97",
                    "signals": [t2],
                    "text": (f"The compressor outlet temperature is high ({_fmt_abs(-sig[t2]['bias'], 'degC')}) at "
                             "the right outlet pressure: more work per unit pressure ratio, i.e. a lower isentropic "
                             "efficiency (fouling, tip clearance). Try `--effect efficiency_scale:compressor=0.97`.")})
    elif _meas_low(sig, p2) and not _failing(sig, t2):
        out.append({"title": "Compressor characteristic below the map", "effect": None, "signals": [p2],
                    "text": (f"The compressor outlet pressure is low ({-sig[p2]['bias_pct']:+.2f} %) with the "
                             "outlet temperature inside its band: the map's pressure ratio / flow at this speed is "
                             "too high for this machine -- check compressor.pr_design and flow_design_kg_s, or "
                             "fouling (efficiency_scale:compressor).")})
    t3, t4, t5 = "recuperator_cold_outlet_temperature", "turbine_inlet_temperature", "turbine_outlet_temperature"
    if _meas_low(sig, t3) and _meas_low(sig, t4) and not _failing(sig, t2) and not _failing(sig, p2):
        out.append({"title": "Heat lost from the recuperator", "effect": "recuperator_heat_loss", "signals": [t3, t4],
                    "text": ("The recuperator cold-side outlet and the turbine inlet temperatures are both low at "
                             "the measured fuel flow while the compressor is right: less heat reaches the air "
                             "than the adiabatic recuperator delivers -- the shell loses heat to the test cell. "
                             "Try `--effect recuperator_heat_loss`.")})
    if _meas_high(sig, t5) and not _failing(sig, t4) and not out:
        out.append({"title": "Turbine efficiency below the map", "effect": "efficiency_scale:turbine=0.97",
                    "signals": [t5],
                    "text": ("The turbine outlet temperature is high at the right inlet temperature: less "
                             "expansion work, i.e. a lower turbine isentropic efficiency. Try "
                             "`--effect efficiency_scale:turbine=0.97`.")})
    gas_path = [n for n in sig if n not in ("electrical_power", spd)]
    if _failing(sig, "electrical_power") and not any(_failing(sig, n) for n in gas_path):
        out.append({"title": "Losses between shaft and grid", "effect": None, "signals": ["electrical_power"],
                    "text": ("The electrical power is off while the gas path is inside its bands: check the "
                             "generator and power-electronics efficiencies (shaft.eta_generator, "
                             "shaft.eta_power_electronics) and the bearing loss of the config.")})
    if _failing(sig, spd):
        out.append({"title": "Speed loop", "effect": None, "signals": [spd],
                    "text": ("The shaft speed leaves its band: the twin's IRB follows cmd/n_ref, so either the "
                             "bag's cmd/n_ref is not the set point the bench used, or the IRB limits / inertia of "
                             "the config differ from the bench's.")})
    return out


def findings(result: dict) -> list[dict]:
    """Failing signals, worst first, each with a sentence: [{"signal", "severity", "kind", "text", "hint"}].

    ``kind``: ``"fails"`` (mean error outside the band), ``"excursion"`` (inside on average,
    out of band for >= 2 s somewhere) or ``"unscored"`` (no usable sample).
    """
    sig = result["signals"]
    ser = result.get("_series")
    t = ser["time"] if ser else None
    dur = float(result["overall"].get("duration_s") or 0.0)
    hs = hints(result)
    hint_of = {}
    for i, h in enumerate(hs):
        for n in h["signals"]:
            hint_of.setdefault(n, i + 1)
    out = []
    for name, v in sig.items():
        lab = _label(name)
        if v.get("mean_rel_error_pct") is None:
            out.append({"signal": name, "severity": math.inf, "kind": "unscored", "hint": None,
                        "text": f"**{name}** ({lab}) could not be scored: every sample is masked "
                                f"({v['samples_masked']} samples)."})
            continue
        wins = v["failing_windows"]
        if v["within_uncertainty"] and not wins:
            continue
        mean, mx, unc = v["mean_rel_error_pct"], v["max_rel_error_pct"], v["uncertainty_pct"]
        side = "high" if v["bias"] > 0 else "low"
        when = _fmt_windows(wins, dur, v.get("failing_time_s", 0.0))
        peak = ""
        if ser and name in ser:
            e = np.abs(ser[name]["err_pct"])
            if np.isfinite(e).any():
                k = int(np.nanargmax(e))
                peak = f", peak {e[k]:.2f} % at t = {t[k]:.1f} s"
        if not v["within_uncertainty"]:
            tail = _tail(ser, name)
            tail_txt = f"; over the last 10 % of the run the error is {tail:.2f} %" if tail is not None else ""
            if abs(v["bias_pct"]) >= 0.5 * mean:
                bias_txt = (f"The twin reads {side} by {_fmt_abs(v['bias'], v['unit'])} on average "
                            f"({v['bias_pct']:+.2f} %).")
            else:
                bias_txt = (f"The error changes sign along the run (average {_fmt_abs(v['bias'], v['unit'])}, "
                            f"{v['bias_pct']:+.2f} %): a dynamic mismatch more than an offset.")
            text = (f"**{name}** ({lab}): mean error {mean:.2f} % against a {unc:.2f} % sensor band -- "
                    f"{mean / unc:.1f}× the band, {mean - unc:.2f} percentage points outside (max {mx:.2f} %{peak}). "
                    f"{bias_txt} Outside the band {when}{tail_txt}.")
            kind = "fails"
        else:
            near0 = _near_zero_windows(ser, name, wins, t)
            text = (f"**{name}** ({lab}): inside its band on average (mean {mean:.2f} % vs {unc:.2f} %), but out "
                    f"of it {when} (max {mx:.2f} %{peak}).")
            if near0:
                text += (" These windows are where the reading is near zero (below 10 % of its maximum): Eq. 22 "
                         "divides by the reading, so the relative error and the reading-proportional band "
                         "are ill-conditioned there -- noise floor, not missing physics.")
            kind = "excursion"
        h = hint_of.get(name)
        if h:
            text += f" See hint {h}."
        out.append({"signal": name, "severity": _severity(v) if kind == "fails" else
                    v.get("failing_time_s", 0.0) / max(dur, 1e-9), "kind": kind, "text": text, "hint": h})
    rank = {"unscored": 0, "fails": 1, "excursion": 2}
    out.sort(key=lambda f: (rank[f["kind"]], -f["severity"]))
    return out


def verdict(result: dict) -> str:
    """One or two sentences: how many signals inside, the worst one, the leading hint."""
    ov = result["overall"]
    sig = result["signals"]
    n = ov["signals_scored"]
    k = ov["signals_within_uncertainty"]
    fx = ov.get("effects") or []
    who = "The twin with " + ", ".join(fx) if fx else "The baseline twin (no effect)"
    if ov["all_within_uncertainty"]:
        lo = min(v["mean_rel_error_pct"] for v in sig.values() if v["mean_rel_error_pct"] is not None)
        hi = max(v["mean_rel_error_pct"] for v in sig.values() if v["mean_rel_error_pct"] is not None)
        s = f"{who} stays inside the sensor band on all {n} signals: mean errors {lo:.2f}–{hi:.2f} %."
        exc = [f for f in findings(result) if f["kind"] == "excursion"]
        if exc:
            s += f" {len(exc)} signal(s) leave the band for 2 s or more somewhere (listed below)."
        return s
    worst = ov["worst_signal"]
    w = sig[worst]
    s = (f"{who} is inside the sensor band on {k} of {n} signals and fails on {n - k}; "
         f"the worst is {worst} at {w['mean_rel_error_pct']:.2f} % mean error against a "
         f"{w['uncertainty_pct']:.2f} % band.")
    hs = hints(result)
    if hs:
        s += f" Most likely missing: {hs[0]['title'].lower()} (hint 1)."
    return s


# ----------------------------------------------------------------------------- figures
def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _shade(ax, wins) -> None:
    for a, b in wins:
        ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0)


def plot_signal(result: dict, name: str, path: Path) -> None:
    """Measurement with its band and the twin (top), relative error with the band (bottom)."""
    plt = _plt()
    ser = result["_series"]
    s, t = ser[name], ser["time"]
    v = result["signals"][name]
    lab, f = DISPLAY.get(s["unit"], (s["unit"], 1.0))
    meas, twin, band = s["meas"] * f, s["twin"] * f, s["band"] * f
    fig, (a0, a1) = plt.subplots(2, 1, figsize=(9, 5.6), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    a0.fill_between(t, meas - band, meas + band, color="0.6", alpha=0.35, lw=0, label="sensor band (Table 2)")
    a0.plot(t, meas, color="0.25", lw=0.6, label="bench (measured)")
    a0.plot(t, twin, color="tab:blue", lw=1.3, label="twin")
    a0.set_ylabel(f"{_label(name)}, {lab}", fontsize=8)
    a1.fill_between(t, -s["band_pct"], s["band_pct"], color="0.6", alpha=0.35, lw=0, label="± band")
    a1.plot(t, s["err_pct"], color="tab:red", lw=0.8, label="twin − bench, % (Eq. 22)")
    a1.axhline(0.0, color="k", lw=0.5)
    a1.set_ylabel("relative error, %")
    a1.set_xlabel("time, s")
    e = s["err_pct"][np.isfinite(s["err_pct"])]
    if len(e):   # keep light-off spikes from flattening the rest
        lim = max(np.percentile(np.abs(e), 99.5), 1.5 * np.nanmax(s["band_pct"][s["ok"]]) if s["ok"].any() else 0.0)
        a1.set_ylim(-1.15 * lim, 1.15 * lim)
    for ax in (a0, a1):
        _shade(ax, v["failing_windows"])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", ncol=3, framealpha=0.8)   # not "best": slow on 4000 points
    status = "inside the band" if v["within_uncertainty"] else "OUTSIDE the band"
    a0.set_title(f"{name}: mean {v['mean_rel_error_pct']:.2f} % / max {v['max_rel_error_pct']:.2f} %, band "
                 f"{v['uncertainty_pct']:.2f} % -- {status}; failing windows shaded", fontsize=9)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.93, bottom=0.09, hspace=0.08)
    fig.savefig(path, dpi=80, format="png")
    plt.close(fig)


def plot_errors(result: dict, path: Path, title: str = "") -> None:
    """Fig. 7 style: mean and max relative error per signal against its sensor uncertainty."""
    plt = _plt()
    sig = {k: v for k, v in result["signals"].items() if v.get("mean_rel_error_pct") is not None}
    names = list(sig)
    y = np.arange(len(names))[::-1]
    mean = np.array([sig[n]["mean_rel_error_pct"] for n in names])
    mx = np.array([sig[n]["max_rel_error_pct"] for n in names])
    unc = np.array([sig[n]["uncertainty_pct"] for n in names])
    fig, ax = plt.subplots(figsize=(9, 0.42 * len(names) + 1.6))
    lo = 10 ** math.floor(math.log10(max(min(mean.min(), unc.min()) / 2, 1e-4)))
    ax.barh(y + 0.18, mx, height=0.34, left=0, color="tab:orange", alpha=0.55, label="max |error|")
    ax.barh(y - 0.18, mean, height=0.34, left=0, color="tab:blue", label="mean |error| (Eq. 22)")
    ax.scatter(unc, y, marker="|", s=420, color="k", linewidths=2.2, zorder=3, label="sensor uncertainty (Table 2)")
    ax.set_xscale("log")
    ax.set_xlim(lo, max(mx.max(), unc.max()) * 2)
    ax.set_yticks(y)
    ax.set_yticklabels(names, fontsize=8)
    for lab, n in zip(ax.get_yticklabels(), names):
        if not sig[n]["within_uncertainty"]:
            lab.set_color("tab:red")
    ax.set_xlabel("relative error, % (log scale); red names: mean error outside the band")
    ax.grid(alpha=0.3, axis="x", which="both")
    ax.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, frameon=False)
    fig.suptitle(title or "Relative error per signal vs sensor uncertainty (cf. paper Fig. 7)", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=90, format="png")
    plt.close(fig)


# ----------------------------------------------------------------------------- index.md
def _md_table(result: dict) -> list[str]:
    rows = ["| signal | mean error % | max error % | band % | inside | bias | NRMSE | failing windows | samples used / masked |",
            "|---|---:|---:|---:|:---:|---:|---:|---|---:|"]
    for n, v in result["signals"].items():
        if v.get("mean_rel_error_pct") is None:
            rows.append(f"| {n} | – | – | – | no | – | – | – | 0 / {v['samples_masked']} |")
            continue
        w = v["failing_windows"]
        wt = "–" if not w else (f"{len(w)}: " + ", ".join(f"{a:.0f}–{b:.0f} s" for a, b in w[:2])
                                + (", ..." if len(w) > 2 else ""))
        rows.append(f"| {n} | {v['mean_rel_error_pct']:.3f} | {v['max_rel_error_pct']:.2f} | "
                    f"{v['uncertainty_pct']:.2f} | {'yes' if v['within_uncertainty'] else '**no**'} | "
                    f"{_fmt_abs(v['bias'], v['unit'])} | {v['nrmse']:.4f} | {wt} | "
                    f"{v['samples_used']} / {v['samples_masked']} |")
    return rows


def render_index(result: dict, title: str | None = None) -> str:
    """The text of index.md."""
    ov = result["overall"]
    bag = ov["bag"]
    ini = ov.get("initial_state") or {}
    lines = [f"# {title or 'Twin vs bench: ' + Path(bag).name}", ""]
    fx = ", ".join(ov.get("effects") or []) or "none (baseline twin)"
    lines.append(f"Bag `{bag}`: {ov['samples']} samples, {ov['duration_s']:.1f} s. Twin effects: {fx}. "
                 f"Fuel: {ov.get('fuel', 'measured (open loop)')}. "
                 f"Masked input samples: {ov['samples_masked']}"
                 + (f"; dropouts: {len(ov['gaps'])}" if ov.get("gaps") else "") + ".")
    if ini.get("kind") == "hot":
        lines.append(f"Initial state: hot start at {ini['speed_rpm']:.0f} rpm, fuel {1e3 * ini['fuel_kg_s']:.4f} g/s, "
                     f"recuperator wall {ini['recuperator_wall_k']:.1f} K (from the first 3 s of the bag).")
    elif ini.get("kind") == "steady":
        lines.append(f"Initial state: steady state at {ini['speed_rpm']:.0f} rpm and TOT {k_to_c(ini['tot_k']):.1f} °C "
                     "(the bag starts settled).")
    lines += ["", "## Verdict", "", verdict(result), ""]
    fs = findings(result)
    fails = [f for f in fs if f["kind"] in ("fails", "unscored")]
    exc = [f for f in fs if f["kind"] == "excursion"]
    if fails:
        lines += ["## Where the twin fails, worst first", "",
                  "Ranked by mean error in multiples of the sensor band. \"The twin reads high\" = the bench "
                  "measured less than the twin.", ""]
        lines += [f"{i}. {f['text']}" for i, f in enumerate(fails, 1)]
        lines.append("")
    if exc:
        lines += ["## Short excursions (inside the band on average)", ""]
        lines += [f"- {f['text']}" for f in exc]
        lines.append("")
    hs = hints(result)
    if hs:
        lines += ["## What is probably missing", ""]
        for i, h in enumerate(hs, 1):
            lines.append(f"{i}. **{h['title']}.** {h['text']}")
        if fails:
            explained = {n for h in hs for n in h["signals"]}
            rest = [f["signal"] for f in fails if f["signal"] not in explained]
            if rest:
                lines.append("")
                if any(n.startswith("compressor_outlet") for n in hs[0]["signals"]):
                    lines.append("The other failing signals (" + ", ".join(rest) + ") are downstream of hint 1 in "
                                 "the cycle (the compressor delivers the air every later station sees, and the "
                                 "power is what is left of the turbine work after the compressor's): switch the "
                                 "effect on and compare again before chasing them one by one.")
                else:
                    lines.append("No hint covers: " + ", ".join(rest) + "; start from their plots.")
        lines.append("")
    elif fails:
        lines += ["## What is probably missing", "",
                  "No rule of `mgt_twin.validation.report.hints` matches this pattern of biases; start from the "
                  "worst signal and its plot.", ""]
    lines += ["## All signals", "", *_md_table(result), "",
              "Mean/max error: paper Eq. 22, 100·|twin − bench|/|bench| (denominator floored at 2 % of the "
              "signal's largest reading); band: the Table 2 accuracy of each reading; a failing window is "
              "where |error| stays above the band for 2 s or more; temperatures in °C as the Table 2 classes are "
              "stated. See docs/validation.md.", "",
              "## Figures", "", "![errors per signal vs sensor uncertainty](errors.png)", ""]
    order = [f["signal"] for f in fails + exc if f["kind"] != "unscored"]
    order += [n for n, v in result["signals"].items() if n not in order and v.get("mean_rel_error_pct") is not None]
    for n in order:
        lines += [f"### {n}", "", f"![{n}]({n}.png)", ""]
    if ov.get("bag_metadata"):
        lines += ["## Recording metadata (as stored in the bag)", "", "```json",
                  json.dumps(ov["bag_metadata"], indent=2, sort_keys=True), "```", ""]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- writer
def _jsonable(result: dict) -> dict:
    return {k: v for k, v in result.items() if not k.startswith("_")}


def is_report(folder: Path) -> bool:
    """True for a folder an earlier ``write_report`` made (it may be replaced by a new report)."""
    return (folder / "index.md").is_file() and (folder / "result.json").is_file()


def write_report(result: dict, out_dir: str | Path, *, title: str | None = None, progress=None) -> Path:
    """Write the report of a ``compare(..., return_series=True)`` result into ``out_dir`` atomically."""
    if "_series" not in result:
        raise ValueError("write_report needs compare(..., return_series=True)")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError(out, "--report", "a directory for the report (it exists and is not a folder)", str(out))
    if out.is_dir() and any(out.iterdir()) and not is_report(out):
        raise OutputError(out, "--report", "a new folder, or an earlier report to replace (this folder holds "
                          "other files)", str(out))
    with atomic_dir(out, overwrite=True, option="--report") as tmp:
        names = [n for n, v in result["signals"].items() if v.get("mean_rel_error_pct") is not None]
        steps = len(names) + 2
        plot_errors(result, tmp / "errors.png")
        if progress:
            progress(1 / steps)
        for i, n in enumerate(names):
            plot_signal(result, n, tmp / f"{n}.png")
            if progress:
                progress((i + 2) / steps)
        (tmp / "result.json").write_text(json.dumps(_jsonable(result), indent=2))
        (tmp / "index.md").write_text(render_index(result, title))
    if progress:
        progress(1.0)
    return out
