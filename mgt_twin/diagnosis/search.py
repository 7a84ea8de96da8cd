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
from .objective import Evaluation, noise_floor, objective

GRID_POINTS = 5            # coarse grid over the search range (ends included)
XTOL_FRAC = 0.005          # refinement tolerance and value grid: 0.5 % of the search range
MAX_REFINE = 14            # bounded-Brent iterations after the grid
MIN_REL_REDUCTION = 0.25   # an explanation lowers J by > 25 % of the baseline (and by > J_noise)
TOP_SIGNALS = 3            # the signals whose error fell most, reported per candidate


@dataclass
class Candidate:
    """One effect parameter to fit: the effect class, the parameter and its range.

    ``fixed`` holds values of the effect's other parameters during this fit (default: their
    neutral values -- the parameter alone)."""

    cls: type[Effect]
    key: str
    lo: float
    hi: float
    neutral: float
    evals: list[Evaluation] = field(default_factory=list)
    fixed: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.cls.name}.{self.key}"

    def effect(self, value: float) -> Effect:
        params = {k: self.cls.neutral.get(k, v) for k, v in self.cls.defaults.items()}
        params.update(self.fixed)
        params[self.key] = value
        return self.cls(**params)


@dataclass
class EffectCandidate:
    """One candidate effect with all its fitted parameters (fitted together by :func:`fit_effect`)."""

    cls: type[Effect]
    params: list[Candidate]
    evals: list[Evaluation] = field(default_factory=list)

    @property
    def label(self) -> str:
        return self.cls.name

    def effect(self, values: dict) -> Effect:
        params = {k: self.cls.neutral.get(k, v) for k, v in self.cls.defaults.items()}
        params.update(values)
        return self.cls(**params)

    @property
    def output_fault(self) -> bool:
        """An instrument fault on an output channel: scored on the baseline twin, no re-run."""
        return getattr(self.cls, "kind", "plant") == "instrument" and not getattr(self.cls, "input", False)


# default instrument-fault candidates: every form on the output channels (scored on the one
# baseline run, no re-run), and the gain error of the input channels (each value a re-run;
# the other input forms on request, e.g. --effects fuel_mass_flow.lag)
DEFAULT_INPUT_FAULT_FORMS = ("scale",)
JOINT_MAXFEV_PER_PARAM = 12   # Nelder-Mead evaluations per parameter of the joint refit


def candidate_effects() -> list[str]:
    """The plant effects a plain ``diagnose`` fits: every registered one that is a
    ``diagnosis_candidate`` (an entry whose every kernel column another candidate moves
    alone is not: ``efficiency_scale``, see its module)."""
    return sorted(n for n, c in REGISTRY.items() if getattr(c, "diagnosis_candidate", True))


def default_names() -> list[str]:
    """The candidate set of a plain ``diagnose``: the candidate plant effects
    (:func:`candidate_effects`) and the default instrument faults."""
    from ..effects.instrument import fault_names
    return candidate_effects() + fault_names(("output",)) + fault_names(("input", "boundary"),
                                                                        DEFAULT_INPUT_FAULT_FORMS)


def effect_class(name: str):
    """The class of a candidate name: a registered plant effect or a ``CHANNEL.FORM`` instrument fault."""
    from ..effects.instrument import fault_class
    return REGISTRY.get(name) or fault_class(name)


def effect_candidates(names: list[str] | None = None, exclude=()) -> tuple[list[EffectCandidate], list[str]]:
    """The effects to fit (``names``, default :func:`default_names`; none of ``exclude``, the
    effects the twin already carries), each with its fitted parameters, and the parameters
    skipped (no ``search`` range)."""
    chosen = default_names() if not names else names
    out, skipped = [], []
    for name in chosen:
        if name in exclude:
            continue
        cls = effect_class(name)
        params = []
        for key in cls.defaults:
            if key not in cls.search:
                skipped.append(f"{name}.{key}")
                continue
            lo, hi = cls.search[key]
            params.append(Candidate(cls, key, float(lo), float(hi), float(cls.neutral.get(key, cls.defaults[key]))))
        if params:
            out.append(EffectCandidate(cls, params))
    return out, skipped


def candidates(names: list[str] | None = None, exclude=()) -> tuple[list[Candidate], list[str]]:
    """The parameters to fit, flat (see :func:`effect_candidates`), and the ones skipped."""
    groups, skipped = effect_candidates(names, exclude)
    return [c for g in groups for c in g.params], skipped


def parse_names(text: str | None) -> list[str] | None:
    """``--effects a,b`` -> ["a", "b"] (registered effects or CHANNEL.FORM faults); None -> default set."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise UserError("--effects", "(value)", "NAME[,NAME] with names from " + ", ".join(sorted(REGISTRY)), text)
    for n in names:
        if effect_class(n) is None:
            raise UserError("--effects", "name", "one of " + ", ".join(sorted(REGISTRY))
                            + " or CHANNEL.FORM (an instrument fault)", n)
    return list(dict.fromkeys(names))


def _quantum(cand: Candidate) -> float:
    """Value grid of the fit: a power of ten at most ``XTOL_FRAC`` of the range."""
    return 10.0 ** math.floor(math.log10(XTOL_FRAC * (cand.hi - cand.lo)))


def _snap(cand: Candidate, x: float) -> float:
    q = _quantum(cand)
    x = float(min(max(round(x / q) * q, cand.lo), cand.hi))
    return float(f"{x:.12g}")


def fit(cand: Candidate, run: Callable[[list[Effect]], Evaluation], base: Evaluation,
        tick: Callable[[], None] = lambda: None) -> Evaluation:
    """Coarse grid + bounded Brent refinement of one parameter; the best evaluation."""
    q = _quantum(cand)
    seen: dict[float, Evaluation] = {}

    def at(x: float) -> Evaluation:
        x = _snap(cand, x)
        if x not in seen:
            if x == cand.neutral and not cand.fixed:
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


def fit_effect(group: EffectCandidate, run: Callable[[list[Effect]], Evaluation], base: Evaluation,
               tick: Callable[[], None] = lambda: None) -> tuple[dict, Evaluation]:
    """All parameters of one candidate effect, fitted together: (values, best evaluation).

    First each parameter alone (:func:`fit`, the others neutral) -- a start that sees each
    parameter's own minimum -- then, for an effect with more than one parameter, a
    Nelder-Mead search over all of them at once (coordinates normalised to the search
    ranges, values snapped to each parameter's printed grid, at most
    ``JOINT_MAXFEV_PER_PARAM`` evaluations per parameter), started from the best single
    fits combined.  The best evaluation of the whole search wins.
    """
    from scipy.optimize import minimize
    best: dict[tuple, Evaluation] = {}
    neutral = tuple(c.neutral for c in group.params)
    best[neutral] = Evaluation(None, base.j, base.within, base.scored, base.signals)
    singles = []
    for c in group.params:
        ev = fit(c, run, base, tick)
        singles.append(ev.value)
        key = tuple(ev.value if d is c else d.neutral for d in group.params)
        best[key] = ev
        group.evals.extend(c.evals)
    if len(group.params) > 1:
        def evaluate(vals: tuple) -> Evaluation:
            if vals not in best:
                try:
                    ev = run([group.effect(dict(zip((c.key for c in group.params), vals)))])
                except SteadyError:
                    ev = Evaluation(None, math.inf, 0, base.scored, {})
                best[vals] = ev
                group.evals.append(ev)
                tick()
            return best[vals]

        def f(z: np.ndarray) -> float:
            vals = tuple(_snap(c, c.lo + zi * (c.hi - c.lo)) for c, zi in zip(group.params, z))
            return evaluate(vals).j

        z0 = np.array([(v - c.lo) / (c.hi - c.lo) for c, v in zip(group.params, singles)])
        n = len(z0)
        simplex = [z0] + [np.clip(z0 + 0.1 * np.eye(n)[i] * (1 if z0[i] < 0.5 else -1), 0, 1) for i in range(n)]
        minimize(f, z0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                 options={"maxfev": JOINT_MAXFEV_PER_PARAM * n, "xatol": XTOL_FRAC, "fatol": 1e-4,
                          "initial_simplex": np.array(simplex)})
    vals, ev = min(best.items(), key=lambda kv: kv[1].j)
    return dict(zip((c.key for c in group.params), vals)), ev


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


def _primary(group: EffectCandidate, values: dict) -> str:
    """The parameter that moved furthest from neutral (in units of its search range)."""
    return max(group.params, key=lambda c: abs(values[c.key] - c.neutral) / (c.hi - c.lo)).key


def _entry(cand, best: Evaluation, base: Evaluation, j_noise: float, values: dict | None = None) -> dict:
    """One ranked candidate.  ``cand``: an :class:`EffectCandidate` with ``values`` (all its
    parameters), or a single :class:`Candidate` (its value is ``best.value``)."""
    if isinstance(cand, Candidate):
        group, values = EffectCandidate(cand.cls, [cand], list(cand.evals)), {cand.key: best.value}
    else:
        group = cand
    key = _primary(group, values)
    pc = next(c for c in group.params if c.key == key)
    drop = base.j - best.j
    explains = drop > MIN_REL_REDUCTION * base.j and drop > j_noise
    channel = getattr(group.cls, "channel", None) if group.output_fault else None
    if channel and channel in base.signals and channel in best.signals:
        # an output-channel fault changes that channel only: judge it there, by the same
        # two margins on the channel's own error (in bands) -- and, as one faulty instrument
        # is the whole explanation, every signal must then be within its band
        def ratio(e: dict) -> float:
            return e["mean_rel_error_pct"] / max(e["uncertainty_pct"], 1e-12)
        rb, ra = ratio(base.signals[channel]), ratio(best.signals[channel])
        explains = (rb - ra > MIN_REL_REDUCTION * rb and rb - ra > j_noise and best.within == best.scored)
    q = _quantum(pc)
    at_bound = [c.key for c in group.params if values[c.key] != c.neutral
                and min(abs(values[c.key] - c.lo), abs(values[c.key] - c.hi)) < _quantum(c) / 2]
    return {
        "effect": group.cls.name,
        "kind": getattr(group.cls, "kind", "plant"),
        "parameter": key,
        "value": values[key],
        "parameters": dict(values),
        "spec": group.effect(values).spec(),
        "search_range": [pc.lo, pc.hi],
        "search_ranges": {c.key: [c.lo, c.hi] for c in group.params},
        "neutral": pc.neutral,
        # the fit ended on an end of the range (other than the neutral one): widen the range?
        "at_search_bound": bool(values[key] != pc.neutral and min(abs(values[key] - pc.lo),
                                                                   abs(values[key] - pc.hi)) < q / 2),
        "parameters_at_search_bound": at_bound,
        "J": round(best.j, 4) if math.isfinite(best.j) else None,
        "J_reduction": round(drop, 4),
        "J_reduction_pct": round(100.0 * drop / base.j, 2) if base.j > 0 else 0.0,
        "signals_within_before": base.within,
        "signals_within_after": best.within,
        "explains": bool(explains),
        "judged_on": channel or "J",
        "top_signals": _top_signals(base, best) if best.signals else [],
        "evaluations": len(group.evals),
        "failed_evaluations": sum(not math.isfinite(e.j) for e in group.evals),
        "rerun": not group.output_fault,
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
    if verdict == "explained" and top["kind"] == "instrument":
        verdict = "instrument"
    what = (f"an instrument fault ({top['effect'].rpartition('.')[2]} of {top['effect'].rpartition('.')[0]})"
            if top["kind"] == "instrument" else top["effect"])
    msg = (f"{what} explains the residuals: J {base.j:.2f} -> {top['J']:.2f}, "
           f"signals within band {top['signals_within_before']} -> {top['signals_within_after']} "
           f"of {base.scored}")
    if verdict == "partial":
        msg += "; J stays above 1 -- another effect is probably missing as well"
        msg += (f" (search again on top of it: mgt-twin diagnose {bag} "
                + " ".join(f"--effect {e}" for e in (*given, top["spec"])) + ")")
    return {"verdict": verdict, "suggestion": top["spec"],
            "next_command": f"mgt-twin compare {bag} " + " ".join(f"--effect {e}" for e in (*given, top["spec"])),
            "message": msg}


def progress_stages(effects: list[str] | None = None, exclude=()) -> dict[str, float]:
    """Weights of the progress-bar stages of :func:`diagnose` (~ evaluations per stage)."""
    per = GRID_POINTS + MAX_REFINE // 2
    stages = {"reading bag": 2.0, "baseline": 1.0}
    for g in effect_candidates(effects, exclude)[0]:
        n = len(g.params)
        w = per * n + (JOINT_MAXFEV_PER_PARAM * n if n > 1 else 0)
        stages[g.label] = float(w) * (0.02 if g.output_fault else 1.0)
    return stages


class _Rescorer:
    """Output-channel instrument faults on one twin run: the twin's series seen through the
    faulty instrument, rescored with :func:`~mgt_twin.validation.compare.score_signal` (the
    arithmetic of ``compare``), without running the twin again."""

    def __init__(self, rec: BenchRecord, cfg: EngineConfig, result: dict) -> None:
        from ..model.contract import load_contract
        self.rec, self.cfg = rec, cfg
        self.con = load_contract()
        ser = result["_series"]
        self.series = {k: v for k, v in ser.items() if k != "time"}
        self.signals = {k: v for k, v in result["signals"].items()}

    def __call__(self, fx: list[Effect]) -> Evaluation:
        from ..validation.compare import score_signal
        signals = dict(self.signals)
        for f in fx:
            name = f.channel
            if name not in self.series:        # not scored (masked or not an output): no change
                continue
            ser = self.series[name]
            sig = self.con.signals[name]
            twin_si = f.reading(sig.to_si(ser["twin"]), self.rec.time)
            entry, _ = score_signal(sig, self.cfg, self.rec.signals[name], twin_si, ser["ok"], self.rec.time)
            signals[name] = entry
        return objective({"signals": signals, "overall": {"bag": str(self.rec.source)}})


def search_single_round(bag: str | Path | BenchRecord, cfg: EngineConfig | None = None, effects: list[str] | None = None,
             *, closed_loop: bool = False, progress: Progress | None = None, given=()) -> dict:
    """Fit every candidate effect to ``bag`` (all its parameters together) and rank them;
    JSON-ready dict.

    ``effects``: names to try -- registered plant effects and ``CHANNEL.FORM`` instrument
    faults (default :func:`default_names`); ``closed_loop`` is passed to
    :func:`~mgt_twin.validation.compare.compare`.  ``given``: effects (instances) the twin
    already carries -- found by an earlier search, or known from the bench -- so the search
    looks for what is missing *besides* them (the baseline then includes them, and their
    names are not candidates).  Output-channel faults are scored on the baseline run
    (:class:`_Rescorer`); every other candidate value is a twin run.  See the module docstring.
    """
    t0 = time.perf_counter()
    cfg = cfg if cfg is not None else load_config()
    given = list(given)
    groups, skipped = effect_candidates(effects, {e.name for e in given})
    if not groups:
        raise UserError("--effects", "(value)", "at least one candidate effect the twin does not carry already",
                        ",".join(effects or sorted(REGISTRY)))
    prog = progress if progress is not None else Progress(enabled=False)
    rec = bag if isinstance(bag, BenchRecord) else read_bag(bag, cfg, progress=prog.stage("reading bag"))
    bag_name = str(bag) if not isinstance(bag, BenchRecord) else str(rec.source)
    stages = progress_stages(effects, {e.name for e in given})

    def run(fx: list[Effect]) -> Evaluation:
        return objective(compare(rec, cfg, given + fx, closed_loop=closed_loop))

    j_noise = noise_floor(cfg)
    ranked = []
    prog.stage("baseline")
    base_res = compare(rec, cfg, given, closed_loop=closed_loop, return_series=True)
    base = objective(base_res)
    rescore = _Rescorer(rec, cfg, base_res)
    for g in groups:
        adv, n = prog.stage(g.label), [0]
        per = max(stages.get(g.label, 1.0), 1.0)

        def tick(adv=adv, n=n, per=per) -> None:
            n[0] += 1
            adv(min(n[0] / per, 1.0))
        values, best = fit_effect(g, rescore if g.output_fault else run, base, tick)
        ranked.append(_entry(g, best, base, j_noise, values))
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
        "twin_runs": 1 + sum(c["evaluations"] for c in ranked if c["rerun"]),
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
