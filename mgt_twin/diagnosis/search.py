"""``mgt-twin diagnose BAG``: which candidate physical effect is the twin missing?

The validation story is *compare the twin with the bench, see where it fails, learn which
physics is missing, add it and watch the error fall*.  :func:`mgt_twin.validation.compare`
scores one twin; the report's rule-based hints name a likely cause.  This module answers
the question by measurement instead: it puts every registered candidate effect
(:data:`mgt_twin.effects.REGISTRY`) into the twin in turn, fits its strength to the bag,
and ranks the candidates by how much of the misfit each one removes.

Objective.  ``J`` = mean over the scored output signals of
``mean_rel_error_pct / uncertainty_pct`` -- each signal's paper Eq. 22 mean error in units
of its own Table 2 sensor band, so a 0.2 % pressure band and a 3 % air-flow band weigh
alike; ``J = 1`` is "on average at the instrument band".  ``signals_within`` counts the
signals with ``within_uncertainty``.

Search.  For every effect and each of its parameters, one at a time, with the effect's
other parameters at their ``neutral`` value (conductances 0, multipliers 1 -- so the
candidate is that one piece of physics alone): ``J`` is evaluated on a coarse grid of
``GRID_POINTS`` over the parameter's plausible ``search`` range (a ClassVar of the effect,
with the physics of the range next to it), then refined by bounded Brent minimisation
(``scipy.optimize.minimize_scalar(method="bounded")``) between the grid neighbours of the
best grid point.  The grid guards against a local minimum; the refinement is on a grid of
``XTOL_FRAC`` of the range, coarse enough that the printed value is exactly the evaluated
one and fine enough that ``J`` is flat there.  ``J`` at the neutral value is the baseline
(no re-run: a neutral effect is the baseline twin to the last bit).  The bag is read once.

Verdict.  A candidate *explains* the residuals only if its fit lowers ``J`` by more than
``MIN_REL_REDUCTION`` (25 %) of the baseline **and** by more than the noise floor
``J_noise = sqrt(2/pi) * sensors.sigma_per_accuracy`` -- the expected ``J`` of a perfect
twin against instrument noise alone (mean |error| of Gaussian noise of sigma =
``sigma_per_accuracy`` x band; 0.40 for the shipped sensors; the clean hot-start bag
measures 0.42).  Why these two: a fit can never remove noise, so on a bag the twin already
matches (``J`` close to ``J_noise``) one free parameter buys only a little of ``J`` by
fitting noise and start-up transients (measured: ``bags/hot_start_clean`` at most 0.33 %
of J, 0.0014; ``bags/speed_steps`` < 0.1 %) -- far below 25 % and below ``J_noise``.  A
missing effect that matters moves signals by a band or more, so ``J`` starts well above 1
and its fit removes most of ``J - J_noise`` (``bags/hot_start_heat``: 6.47 -> 0.43,
-93 %), while a wrong candidate that mimics only part of its signature removes much less
(there: compressor efficiency, which copies the hotter compressor outlet but not the
lower pressure, -18 %).  The absolute margin stops a 25 % cut of an already small ``J``
from counting.  The best explaining candidate is the suggestion ("explained" when its
``J`` ends at or below 1, "partial" when it explains a clear share but ``J`` stays above 1
-- another effect is missing as well); with none the verdict is "none": no candidate
effect explains the residuals (the expected answer for ``bags/hot_start_clean``).

Iteration.  ``given`` (``--effect SPEC`` on the command line) puts effects the twin already
carries into every run, the baseline included, and leaves their names out of the
candidates: after a "partial" verdict the next search looks for what is missing besides
the effect just found (two hidden effects are recovered in two rounds in
``test/test_diagnosis.py``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.optimize import minimize_scalar

from ..effects import REGISTRY, Effect
from ..errors import UserError
from ..io.bag import BenchRecord, read_bag
from ..model.config import EngineConfig, load_config
from ..model.steady import SteadyError
from ..validation.compare import compare
from ..validation.progress import Progress
from ..validation.scoring import band_ratio

GRID_POINTS = 5            # coarse grid over the search range (ends included)
XTOL_FRAC = 0.005          # refinement tolerance and value grid: 0.5 % of the search range
MAX_REFINE = 14            # bounded-Brent iterations after the grid
MIN_REL_REDUCTION = 0.25   # an explanation lowers J by > 25 % of the baseline (and by > J_noise)
TOP_SIGNALS = 3            # the signals whose error fell most, reported per candidate


@dataclass
class Evaluation:
    """One twin run: J, the signals within band and the per-signal scores."""

    value: float | None
    j: float
    within: int
    scored: int
    signals: dict


@dataclass
class Candidate:
    """One effect parameter to fit: the effect class, the parameter and its range."""

    cls: type[Effect]
    key: str
    lo: float
    hi: float
    neutral: float
    evals: list[Evaluation] = field(default_factory=list)

    @property
    def label(self) -> str:
        return f"{self.cls.name}.{self.key}"

    def effect(self, value: float) -> Effect:
        params = {k: self.cls.neutral.get(k, v) for k, v in self.cls.defaults.items()}
        params[self.key] = value
        return self.cls(**params)


def objective(result: dict) -> Evaluation:
    """J and the within-band count of one :func:`compare` result."""
    sig = {k: v for k, v in result["signals"].items() if v["mean_rel_error_pct"] is not None}
    if not sig:
        raise UserError(result["overall"]["bag"], "signals", "at least one scored output signal")
    ratios = [band_ratio(v) for v in sig.values()]
    j = float(np.mean(ratios))
    within = sum(bool(v["within_uncertainty"]) for v in sig.values())
    return Evaluation(None, j if math.isfinite(j) else math.inf, within, len(sig), sig)


def noise_floor(cfg: EngineConfig) -> float:
    """Expected J of a perfect twin: mean |N(0, s)| / band with s = sigma_per_accuracy x band."""
    return math.sqrt(2.0 / math.pi) * float(cfg["sensors.sigma_per_accuracy"])


def candidates(names: list[str] | None = None, exclude=()) -> tuple[list[Candidate], list[str]]:
    """The parameters to fit (all registered effects, or ``names``; none of ``exclude``,
    the effects the twin already carries) and the ones skipped."""
    chosen = sorted(REGISTRY) if not names else names
    out, skipped = [], []
    for name in chosen:
        if name in exclude:
            continue
        cls = REGISTRY[name]
        for key in cls.defaults:
            if key not in cls.search:
                skipped.append(f"{name}.{key}")
                continue
            lo, hi = cls.search[key]
            out.append(Candidate(cls, key, float(lo), float(hi), float(cls.neutral.get(key, cls.defaults[key]))))
    return out, skipped


def parse_names(text: str | None) -> list[str] | None:
    """``--effects a,b`` -> ["a", "b"] (registered names only); None/empty -> all."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise UserError("--effects", "(value)", "NAME[,NAME] with names from " + ", ".join(sorted(REGISTRY)), text)
    for n in names:
        if n not in REGISTRY:
            raise UserError("--effects", "name", "one of " + ", ".join(sorted(REGISTRY)), n)
    return list(dict.fromkeys(names))


def _quantum(cand: Candidate) -> float:
    """Value grid of the fit: a power of ten at most ``XTOL_FRAC`` of the range."""
    return 10.0 ** math.floor(math.log10(XTOL_FRAC * (cand.hi - cand.lo)))


def fit(cand: Candidate, run: Callable[[list[Effect]], Evaluation], base: Evaluation,
        tick: Callable[[], None] = lambda: None) -> Evaluation:
    """Coarse grid + bounded Brent refinement of one parameter; the best evaluation."""
    q = _quantum(cand)
    seen: dict[float, Evaluation] = {}

    def at(x: float) -> Evaluation:
        x = float(min(max(round(x / q) * q, cand.lo), cand.hi))
        x = float(f"{x:.12g}")
        if x not in seen:
            if x == cand.neutral:
                seen[x] = Evaluation(x, base.j, base.within, base.scored, base.signals)
            else:
                try:
                    ev = run([cand.effect(x)])
                except SteadyError:         # no steady start with this effect: not a candidate value
                    ev = Evaluation(x, math.inf, 0, base.scored, {})
                ev.value = x
                seen[x] = ev
                cand.evals.append(ev)
                tick()
        return seen[x]

    grid = sorted(set(np.linspace(cand.lo, cand.hi, GRID_POINTS).tolist()) | {cand.neutral})
    js = [at(x).j for x in grid]
    k = int(np.argmin(js))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    if b - a > 2 * q:
        # scipy's bounded Brent stops at a tolerance of xatol / 3 (+ a relative eps): 3 q -> q
        minimize_scalar(lambda x: at(x).j, bounds=(a, b), method="bounded",
                        options={"xatol": 3 * q, "maxiter": MAX_REFINE})
    return min(seen.values(), key=lambda e: e.j)


def _top_signals(before: Evaluation, after: Evaluation, n: int = TOP_SIGNALS) -> list[dict]:
    """The ``n`` signals whose error fell most, in units of their band."""
    def gain(name: str) -> float:
        b, a = before.signals[name], after.signals.get(name)
        if a is None or a["mean_rel_error_pct"] is None:
            return -math.inf
        return (b["mean_rel_error_pct"] - a["mean_rel_error_pct"]) / max(b["uncertainty_pct"], 1e-12)
    names = [s for s in sorted(before.signals, key=gain, reverse=True) if gain(s) > -math.inf][:n]
    return [{"signal": s,
             "mean_rel_error_pct_before": round(before.signals[s]["mean_rel_error_pct"], 4),
             "mean_rel_error_pct_after": round(after.signals[s]["mean_rel_error_pct"], 4),
             "uncertainty_pct": round(before.signals[s]["uncertainty_pct"], 4)} for s in names]


def _entry(cand: Candidate, best: Evaluation, base: Evaluation, j_noise: float) -> dict:
    drop = base.j - best.j
    q = _quantum(cand)
    return {
        "effect": cand.cls.name,
        "parameter": cand.key,
        "spec": cand.effect(best.value).spec(),
        "value": best.value,
        "search_range": [cand.lo, cand.hi],
        "neutral": cand.neutral,
        # the fit ended on an end of the range (other than the neutral one): widen the range?
        "at_search_bound": bool(best.value != cand.neutral and min(abs(best.value - cand.lo),
                                                                   abs(best.value - cand.hi)) < q / 2),
        "J": round(best.j, 4) if math.isfinite(best.j) else None,
        "J_reduction": round(drop, 4),
        "J_reduction_pct": round(100.0 * drop / base.j, 2) if base.j > 0 else 0.0,
        "signals_within_before": base.within,
        "signals_within_after": best.within,
        "explains": bool(drop > MIN_REL_REDUCTION * base.j and drop > j_noise),
        "top_signals": _top_signals(base, best),
        "evaluations": len(cand.evals),
        "failed_evaluations": sum(not math.isfinite(e.j) for e in cand.evals),
    }


def _verdict(ranked: list[dict], base: Evaluation, j_noise: float, bag: str, given=()) -> dict:
    good = [c for c in ranked if c["explains"]]
    if not good:
        why = ("the twin already agrees with the bench to within the instrument bands" if base.j <= 1.0
               else "the missing physics is none of the candidates fitted")
        return {"verdict": "none", "suggestion": None, "next_command": None,
                "message": f"no candidate effect explains the residuals ({why})"}
    top = good[0]
    verdict = "explained" if top["J"] <= 1.0 else "partial"
    msg = (f"{top['effect']} explains the residuals: J {base.j:.2f} -> {top['J']:.2f}, "
           f"signals within band {top['signals_within_before']} -> {top['signals_within_after']} "
           f"of {base.scored}")
    if verdict == "partial":
        msg += "; J stays above 1 -- another effect is probably missing as well"
    if verdict == "partial":
        msg += (f" (search again on top of it: mgt-twin diagnose {bag} "
                + " ".join(f"--effect {e}" for e in (*given, top["spec"])) + ")")
    return {"verdict": verdict, "suggestion": top["spec"],
            "next_command": f"mgt-twin compare {bag} " + " ".join(f"--effect {e}" for e in (*given, top["spec"])),
            "message": msg}


def progress_stages(effects: list[str] | None = None, exclude=()) -> dict[str, float]:
    """Weights of the progress-bar stages of :func:`diagnose` (~ evaluations per stage)."""
    per = GRID_POINTS + MAX_REFINE // 2
    return {"reading bag": 2.0, "baseline": 1.0,
            **{c.label: float(per) for c in candidates(effects, exclude)[0]}}


def diagnose(bag: str | Path | BenchRecord, cfg: EngineConfig | None = None, effects: list[str] | None = None,
             *, closed_loop: bool = False, progress: Progress | None = None, given=()) -> dict:
    """Fit every candidate effect parameter to ``bag`` and rank them; JSON-ready dict.

    ``effects``: registered effect names to try (default all); ``closed_loop`` is passed
    to :func:`~mgt_twin.validation.compare.compare`.  ``given``: effects (instances) the
    twin already carries -- found by an earlier search, or known from the bench -- so
    the search looks for what is missing *besides* them (the baseline then includes
    them, and their effect names are not candidates).  See the module docstring.
    """
    t0 = time.perf_counter()
    cfg = cfg if cfg is not None else load_config()
    given = list(given)
    cands, skipped = candidates(effects, {e.name for e in given})
    if not cands:
        raise UserError("--effects", "(value)", "at least one candidate effect the twin does not carry already",
                        ",".join(effects or sorted(REGISTRY)))
    per = GRID_POINTS + MAX_REFINE // 2
    prog = progress if progress is not None else Progress(enabled=False)
    rec = bag if isinstance(bag, BenchRecord) else read_bag(bag, cfg, progress=prog.stage("reading bag"))
    bag_name = str(bag) if not isinstance(bag, BenchRecord) else str(rec.source)

    def run(fx: list[Effect]) -> Evaluation:
        return objective(compare(rec, cfg, given + fx, closed_loop=closed_loop))

    j_noise = noise_floor(cfg)
    ranked = []
    prog.stage("baseline")
    base = run([])
    for c in cands:
        adv, n = prog.stage(c.label), [0]

        def tick(adv=adv, n=n) -> None:
            n[0] += 1
            adv(n[0] / per)
        ranked.append(_entry(c, fit(c, run, base, tick), base, j_noise))
    ranked.sort(key=lambda e: math.inf if e["J"] is None else e["J"])
    return {
        "bag": bag_name,
        "closed_loop": bool(closed_loop),
        "given_effects": [e.spec() for e in given],
        "baseline": {"J": round(base.j, 4), "signals_within": base.within, "signals_scored": base.scored},
        "noise_floor_J": round(j_noise, 4),
        "threshold": {"min_rel_reduction": MIN_REL_REDUCTION, "min_abs_reduction": round(j_noise, 4)},
        **_verdict(ranked, base, j_noise, bag_name, [e.spec() for e in given]),
        "candidates": ranked,
        "skipped_parameters": skipped,
        "evaluations": 1 + sum(c["evaluations"] for c in ranked),
        "wall_time_s": round(time.perf_counter() - t0, 2),
    }


def render_table(res: dict) -> str:
    """A short table for people: candidates best first, then the verdict."""
    b = res["baseline"]
    twin = "twin with " + ", ".join(res["given_effects"]) if res.get("given_effects") else "baseline twin"
    lines = [f"{twin}: J {b['J']:.3f} (mean error / sensor band), {b['signals_within']} of "
             f"{b['signals_scored']} signals within band; noise floor J {res['noise_floor_J']:.2f}",
             f"{'candidate':45s} {'value':>9s} {'J':>7s} {'dJ %':>6s} {'within':>7s}  explains"]
    for c in res["candidates"]:
        flag = "yes" if c["explains"] else "no"
        bound = " (at search bound)" if c["at_search_bound"] else ""
        lines.append(f"{c['effect'] + '.' + c['parameter']:45s} {c['value']:9.4g} {c['J']:7.3f} "
                     f"{-c['J_reduction_pct']:6.1f} {c['signals_within_after']:3d}/{b['signals_scored']:<3d}  "
                     f"{flag}{bound}")
    lines.append(res["message"])
    if res["next_command"]:
        lines.append("next: " + res["next_command"])
    return "\n".join(lines)
