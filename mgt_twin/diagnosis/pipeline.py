"""``diagnose``: joint fits, forward selection, honest verdicts.

:func:`diagnose` reads the bag once, builds one
:class:`~mgt_twin.diagnosis.ensemble.EnsembleEvaluator` (the initial state estimated once
and shared), fits every candidate through the ensemble kernel and selects up to three
effects by the penalised criterion (:mod:`~mgt_twin.diagnosis.selection`), then decides the
verdict (:mod:`~mgt_twin.diagnosis.verdict`): for ``ambiguous`` it adds the separating test
(:mod:`~mgt_twin.diagnosis.separating`), for ``outside_library`` the residual's signature
(:mod:`~mgt_twin.diagnosis.signature`).  The one-effect-at-a-time search
(:func:`mgt_twin.diagnosis.search.search_single_round`, ``single_round=True``,
``--single-round``) serves the shipped-bag tests.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..effects import REGISTRY
from ..errors import UserError
from ..io.bag import BenchRecord, read_bag
from ..model.config import EngineConfig, load_config
from ..validation.compare import compare
from ..validation.progress import Progress
from .ensemble import EnsembleEvaluator
from .objective import Evaluation, noise_floor
from .search import search_single_round
from .selection import Fitter, Model, Term, bic, forward_select, p_row
from .verdict import ALIAS_D2, at_noise, decide, model_error_variance, prediction_d2


def _terms(m: Model) -> list[dict]:
    out = []
    for t in m.terms:
        e = t.effect()
        kind = getattr(t.cls, "kind", "plant")
        out.append({"effect": t.name, "kind": kind, "spec": e.spec(), "parameters": dict(t.values),
                    "channel": getattr(t.cls, "channel", None) if kind == "instrument" else None,
                    "form": getattr(t.cls, "form", None) if kind == "instrument" else None})
    return out


def _row(m: Model, base: Evaluation) -> dict:
    ev = m.ev
    return {"effects": [t.name for t in m.terms], "terms": _terms(m),
            "J": round(ev.j, 4) if math.isfinite(ev.j) else None,
            "J_reduction_pct": round(100 * (base.j - ev.j) / base.j, 2) if base.j > 0 and math.isfinite(ev.j) else None,
            "BIC": round(bic(ev, m.k()), 2) if math.isfinite(bic(ev, m.k())) else None,
            "parameters_fitted": m.k(), "signals_within": ev.within, "signals_scored": ev.scored}


FORM_TOL = 0.005       # of a search range: a parameter this close to neutral is idle (_form)
WEAK_SPREADS = 2.0     # a weak first effect: J down by > 2 sampling spreads of J (weak_first)


def _pinned(m: Model) -> dict[str, tuple[float, float]]:
    """The amplitude parameters of ``m``'s last term that its fit left at an end of their
    plausible ``search`` range while the effect's physical ``bounds`` go on, each with a
    widened range around that end (one range width further, within ``bounds``).  A shape
    parameter (a lag: ``shape_params``) is never widened -- below its range it is another
    effect (``intake_heat_soak``'s 5 s floor is ``turbine_compressor_heat``)."""
    t = m.terms[-1]
    cls = t.cls
    out = {}
    for key in t.free():
        if key in getattr(cls, "shape_params", ()):
            continue
        lo, hi = cls.search[key]
        b_lo, b_hi = cls.bounds.get(key, (lo, hi))
        w, v = hi - lo, t.values[key]
        if v >= hi and b_hi > hi:
            out[key] = (hi - 0.25 * w, min(hi + w, b_hi))
        elif v <= lo and b_lo < lo:
            out[key] = (max(lo - w, b_lo), lo + 0.25 * w)
    return out


def widen_pinned(fitter: Fitter, sel, chosen: Model | None, j_noise: float) -> int:
    """Refit, over a widened range, the single candidates that sit at the end of their search
    range (:func:`_pinned`) and come within a noise floor of the chosen one's J (the chosen
    one too); a refit replaces its round-1 model when it lowers the BIC.  Returns how many
    were refitted.  The refits only serve the alias test (:func:`on_run_aliases`): a value
    beyond the plausible range never becomes the answer (an unregistered pressure loss drew
    a widened bearing loss to 4.5 x, J 4.64 -> 2.99, which would then "explain a clear share").

    Why: a search range is plausible for the twin's own engine, but what the twin needs
    depends on its calibration -- the bench engine's bearing loss is 640 W, the twin's 521 W
    (not determined by the reference run), so a true scale 2.74 of the bench's loss is a
    scale 3.13 of the twin's, beyond the 3.0 end: the bearing fit stayed at J 0.455 against
    a P_el bias's 0.425 and the exact alias of a steady hold went unseen (bench-diagnosis
    seed 1, case 0: a confident, wrong ``instrument``)."""
    if chosen is None or len(chosen.terms) != 1:
        return 0
    pool = [m for m in sel.round1 if m.ev is not None and math.isfinite(m.ev.j)
            and m.ev.j <= chosen.ev.j + j_noise and _pinned(m)]
    if not pool:
        return 0
    wide = [type(m.terms[0].cls.__name__, (m.terms[0].cls,), {"search": {**m.terms[0].cls.search, **_pinned(m)}})
            for m in pool]
    refits = fitter.fit_terms([], wide)
    for m, r in zip(pool, refits):
        r.terms = [Term(m.terms[0].cls, dict(r.terms[0].values))]      # the registered class again
        if bic(r.ev, r.k()) < bic(m.ev, m.k()):
            i = next(i for i, x in enumerate(sel.round1) if x is m)
            sel.round1[i] = r
    sel.round1.sort(key=lambda m: m.ev.j)
    return len(pool)


def weak_first(sel, base, j_noise: float) -> Model | None:
    """The best single candidate when none earned its place by ``selection.earns_place``
    (J down by 25 % and by a noise floor), if it still explains what noise cannot: the BIC
    falls, J falls by more than ``WEAK_SPREADS`` sampling spreads of J
    (``J sqrt(2 / n_eff)``, ``n_eff`` the effectively independent residuals), and its fit is
    *inside* its plausible range (:func:`_pinned` empty).  Its verdict is ``partial``
    at most.

    Why: on a baseline just above noise no effect can drop J by a whole noise floor
    (bench-diagnosis seed 1: ``recuperator_heat_loss`` J 0.64 -> 0.51, noise floor 0.47, was
    ``outside_library``).  Why inside the range: a fit pinned at the end of its plausible
    range is a candidate straining for something else -- an unregistered combustor pressure
    loss drew ``bearing_windage_loss`` to its 3.0 end (J 4.64 -> 3.56)."""
    if not sel.round1:
        return None
    m = min(sel.round1, key=lambda x: bic(x.ev, x.k()))
    if m.k() == 0 or _pinned(m) or not bic(m.ev, m.k()) < bic(base, 0):
        return None
    n = max(1, sum(int(np.isfinite(v).sum()) for v in (getattr(base, "z", None) or {}).values()))
    return m if base.j - m.ev.j > WEAK_SPREADS * base.j * math.sqrt(2.0 / n) else None


def _form(m: Model) -> tuple:
    """What a model moves in the kernel, whatever its values: the ``P`` columns its plant
    effects change from neutral, and its instrument faults' (channel, form).  A parameter
    within ``FORM_TOL`` of its search range from neutral counts as neutral (a fit nudges an
    idle second parameter for a sliver of J: ``compressor_deterioration``'s flow 0.9997)."""
    effects = []
    for t in m.terms:
        vals = dict(t.values)
        for k in t.free():
            lo, hi = t.cls.search[k]
            nk = float(t.cls.neutral.get(k, t.cls.defaults[k]))
            if abs(vals[k] - nk) <= FORM_TOL * (hi - lo):
                vals[k] = nk
        effects.append(t.cls(**vals))
    plant = [e for e in effects if type(e).kind != "instrument"]
    moved = tuple(np.flatnonzero(p_row(plant) != p_row([])))
    faults = tuple(sorted((getattr(type(e), "channel", ""), getattr(type(e), "form", "")) for e in effects
                          if type(e).kind == "instrument"))
    return moved, faults


def kernel_aliases(sel, chosen: Model | None) -> list[Model]:
    """The single candidates that are the chosen one under another name: they move the same
    kernel columns (:func:`_form`), so with their own fitted values they are one hypothesis
    (``efficiency_scale``'s compressor efficiency and ``compressor_deterioration``'s, both
    ``P.FX_ETA_C``).  Why not ``selection``'s exact test alone: it needs the two fits to land
    on the same value to the last digit; 0.8679 against 0.8682 makes them an "ambiguity"
    (bench-diagnosis seed 2, case 3) or a wrong "explained"."""
    if chosen is None or len(chosen.terms) != 1 or chosen.k() == 0:
        return list(sel.aliases)
    form = _form(chosen)
    out = list(sel.aliases)
    seen = {m.names for m in out} | {chosen.names}
    for m in sel.round1:
        if m.names not in seen and m.k() > 0 and _form(m) == form:
            out.append(m)
            seen.add(m.names)
    return out


def _d2(a: Model, b: Model, error_variance: float = 1.0) -> float | None:
    d = prediction_d2(a.ev, b.ev, error_variance)
    return round(d, 3) if math.isfinite(d) else None


def on_run_aliases(sel, chosen: Model | None, same: list[Model] = (), error_variance: float = 1.0) -> list[Model]:
    """The hypotheses this run cannot tell from ``chosen``, best (lowest BIC) first: the
    selection's BIC ties (``sel.alternatives``) and every other fitted candidate set of the
    same size -- the single candidates for a one-effect answer, the last selection round's
    sets for two or three effects -- whose predictions differ from the chosen one's by less
    than the noise and the twin's model error resolve
    (:func:`~mgt_twin.diagnosis.verdict.prediction_d2` with ``error_variance``, from
    :func:`~mgt_twin.diagnosis.verdict.model_error_variance`, < ``ALIAS_D2``).  Why the
    sets of a later round too: a pair whose second heat path is the wrong one of two that
    the run cannot tell apart was a wrong confident answer (bench-diagnosis seed 2, case 0:
    ``turbine_compressor_heat`` in the place of ``generator_heat_to_intake``).

    Why on the run's own data: whether a bearing loss and a P_el bias are the same thing
    depends on the run -- on a steady hold they are (windage ~ N^3 is constant at constant
    N), on a speed step they are not -- so no fixed table of aliases can decide it.  A
    candidate fitted back to neutral (nothing moved: the baseline twin) is never one, and
    kernel aliases (the same ``P`` row: one hypothesis under two names, ``sel.aliases``)
    are not an ambiguity."""
    if chosen is None:
        return []
    key = lambda m: frozenset(m.names)      # noqa: E731 - a set of effects, in any order
    skip = {key(m) for m in same}
    out = [m for m in sel.alternatives if key(m) not in skip]
    n = len(chosen.terms)
    pool = sel.round1 if n == 1 else (sel.rounds[n - 1] if len(sel.rounds) >= n else [])
    taken = {key(chosen)} | {key(m) for m in out} | {key(m) for m in sel.aliases} | skip
    for m in pool:
        if (len(m.terms) != n or key(m) in taken or any(not t.moved() for t in m.terms) or m.ev is None
                or not math.isfinite(m.ev.j)):
            continue
        if prediction_d2(chosen.ev, m.ev, error_variance) < ALIAS_D2:
            out.append(m)
            taken.add(key(m))
    return sorted(out, key=lambda m: bic(m.ev, m.k()))


ENVELOPE_NOTE_FRACTION = 0.1   # the verdict notes the envelope when more of the run than this lies outside it


def _baseline(baseline, cfg: EngineConfig):
    """The healthy baseline to judge with: the one given (object or file), else the config's."""
    from ..model.config import BASELINE_KEY
    from ..studies.baseline import HealthyBaseline
    if isinstance(baseline, HealthyBaseline):
        return baseline
    if baseline:
        return HealthyBaseline.load(baseline, where="--baseline")
    path = cfg.extra.get(BASELINE_KEY)
    return HealthyBaseline.load(path) if path else None


def _noise_floor(ev, cfg: EngineConfig) -> tuple[float, float, dict]:
    """The noise floor: what a perfect twin scores on this bag (input noise and the initial
    state estimate included, :meth:`EnsembleEvaluator.measured_floor`), never below the
    output-noise floor of :func:`.objective.noise_floor`; (used, output-noise J, the draws)."""
    j_theory = noise_floor(cfg)
    floor = ev.measured_floor()
    j_noise = max(j_theory, floor["J"]) if math.isfinite(floor["J"]) else j_theory
    return j_noise, j_theory, floor


def _result(bag_name, closed_loop, ref, given, ev, base, j_noise, j_theory, floor, verdict, message, chosen, sel,
            alts, same, err_var, fitter, n_widened) -> dict:
    """The JSON-ready result of :func:`diagnose` (before the separating test and the signature)."""
    res = {
        "bag": bag_name, "closed_loop": bool(closed_loop),
        "reference": str(ref.source) if ref is not None else None, "given_effects": [e.spec() for e in given],
        "healthy_baseline": ev.envelope or None,
        "baseline": {"J": round(base.j, 4), "signals_within": base.within, "signals_scored": base.scored,
                     "BIC": round(bic(base, 0), 2)},
        "noise_floor_J": round(j_noise, 4),
        "noise_floor": {"used_J": round(j_noise, 4), "output_noise_J": round(j_theory, 4),
                        "perfect_twin_J": floor["draws"]},
        "verdict": verdict, "message": message,
        "chosen": _row(chosen, base) if chosen else None,
        "selection_path": [_row(m, base) for m in sel.path],
        "alternatives": alts,
        # the top group the run cannot tell apart (best first): the chosen set and, when the
        # verdict is ambiguous, its alternatives
        "isolation_class": ([r["effects"] for r in [_row(chosen, base), *alts]] if chosen is not None
                            and verdict == "ambiguous" else [list(chosen.names)] if chosen is not None else []),
        "aliases": [_row(m, base) for m in same],
        # D^2 in units of noise and the twin's remaining model error together (verdict.model_error_variance)
        "model_error": {"variance_factor": round(err_var, 4),
                        "from": "max(1, J of the chosen set / noise floor)^2" if chosen is not None else None},
        "ranking": [_row(m, base) | ({"prediction_difference_D2": _d2(chosen, m, err_var)} if chosen is not None else {})
                    for m in sel.round1],
        "initial_state": {k: (float(v) if isinstance(v, float) else v) for k, v in ev.info.items()},
        "widened_refits": n_widened,
        "evaluations": fitter.evaluations + 1, "twin_runs": ev.runs, "kernel_calls": ev.calls,
    }
    if chosen is not None:
        specs = [*res["given_effects"], *(t["spec"] for t in res["chosen"]["terms"])]
        res["suggestion"] = res["chosen"]["terms"][0]["spec"] if len(res["chosen"]["terms"]) == 1 else None
        res["next_command"] = f"mgt-twin compare {bag_name} " + " ".join(f"--effect {s}" for s in specs)
    else:
        res["suggestion"], res["next_command"] = None, None
    return res


def _separate(res: dict, cfg: EngineConfig, given, chosen, alt_models, alts) -> None:
    """An ambiguous verdict: the short scenario that would tell the candidates apart."""
    from .separating import separating_test
    sets = [chosen.effects()] + [m.effects() for m in alt_models]
    labels = [" + ".join(t["spec"] for t in r["terms"]) for r in [res["chosen"], *alts]]
    res["separating_test"] = separating_test(cfg, [given + s for s in sets], labels)
    b = res["separating_test"]["best"]
    if b:
        res["message"] += (f"; separating test: {b['scenario']} ({b['signals_over_one_band']} signals differ "
                           f"by more than one band, {b['signal']} by {b['difference_bands']} bands)")


def _add_signature(res: dict, rec, cfg: EngineConfig, given, chosen, closed_loop: bool) -> None:
    """An unexplained residual: the signature of what is left (and, outside the library,
    its paragraph in the message)."""
    from .signature import signature
    base_res = compare(rec, cfg, given + (chosen.effects() if chosen else []), closed_loop=closed_loop,
                       return_series=True)
    res["signature"] = signature(base_res["_series"], base_res["signals"])
    if res["verdict"] == "outside_library":
        res["message"] += ". " + res["signature"]["paragraph"]


def diagnose(bag: str | Path | BenchRecord, cfg: EngineConfig | None = None,
                     effects: list[str] | None = None, *, closed_loop: bool = False,
                     progress: Progress | None = None, given=(), separate: bool = True,
                     reference: str | Path | BenchRecord | None = None, baseline=None,
                     single_round: bool = False) -> dict:
    """Diagnose ``bag``; JSON-ready dict (``verdict``, ``chosen``, ``ranking``, ...).  The one
    public diagnosis (``mgt_twin.diagnosis.diagnose``): ``mgt-twin diagnose``, the demo and
    ``bench-diagnosis`` all call it.

    ``single_round``: the one-effect-at-a-time search of :func:`.search.search_single_round`
    (``diagnose --single-round``: each candidate fitted alone on the plain twin, no healthy
    baseline, reference or separating test) instead of the joint selection.

    ``baseline``: the healthy baseline the run is judged against
    (:class:`~mgt_twin.studies.baseline.HealthyBaseline`, or its file); ``None`` takes the
    config's (``healthy_baseline:``, written by ``mgt-twin calibrate``) when it has one,
    ``False`` none.  Its expected healthy residual at the run's operating condition is added
    to the twin and its uncertainty widens the bands, so the diagnosis explains what lies
    beyond the healthy engine on any schedule.  ``reference``: the special case of a run of
    the healthy engine on the same schedule (same samples); its residual is added to the
    twin before scoring (:meth:`EnsembleEvaluator._reference_offset`), so the diagnosis
    explains what changed since that run (it replaces the baseline)."""
    if single_round:
        if reference is not None or baseline:
            raise UserError("--single-round", "(option)", "no --reference or healthy baseline (the single-round "
                            "search fits each candidate on the plain twin)", "both given")
        return search_single_round(bag, cfg, effects, closed_loop=closed_loop, progress=progress, given=given)
    t0 = time.perf_counter()
    cfg = cfg if cfg is not None else load_config()
    prog = progress if progress is not None else Progress(enabled=False)
    rec = bag if isinstance(bag, BenchRecord) else read_bag(bag, cfg, progress=prog.stage("reading bag"))
    bag_name = str(rec.source)
    given = list(given)
    adv = prog.stage("baseline")
    ref = None
    if reference is not None:
        ref = reference if isinstance(reference, BenchRecord) else read_bag(reference, cfg)
    bl = None if ref is not None or baseline is False else _baseline(baseline, cfg)
    ev = EnsembleEvaluator(rec, cfg, given, closed_loop, reference=ref, baseline=bl)
    base = ev.evaluate([[]])[0]
    adv(1.0)
    j_noise, j_theory, floor = _noise_floor(ev, cfg)
    adv = prog.stage("fitting")
    done = [0]

    def tick(n: int) -> None:
        done[0] += n
        adv(min(done[0] / 600.0, 0.99))
    fitter = Fitter(ev.evaluate, base, given, tick)
    if effects:
        for n in effects:
            if n not in REGISTRY and "." not in n:
                raise UserError("--effects", "name", "a registered effect or CHANNEL.FORM", n)
    sel = forward_select(fitter, effects, j_noise, lambda e: at_noise(e, j_noise), {e.name for e in given})
    adv(1.0)
    if not sel.path and (weak := weak_first(sel, base, j_noise)) is not None:
        sel.path.append(weak)
    chosen = sel.path[-1] if sel.path else None
    n_widened = widen_pinned(fitter, sel, chosen, j_noise)
    same = kernel_aliases(sel, chosen)
    err_var = model_error_variance(chosen.ev.j, j_noise) if chosen is not None else 1.0
    alt_models = on_run_aliases(sel, chosen, same, err_var)
    alts = [_row(m, base) | {"prediction_difference_D2": _d2(chosen, m, err_var)} for m in alt_models]
    verdict, message = decide(base, chosen.ev if chosen else None, _terms(chosen) if chosen else [], alts, j_noise)
    if ev.envelope.get("outside_fraction", 0.0) > ENVELOPE_NOTE_FRACTION:
        message += (f" (outside the healthy envelope for {ev.envelope['outside_s']:.0f} s of the run: the "
                    "baseline's uncertainty widened the bands there)")
    res = _result(bag_name, closed_loop, ref, given, ev, base, j_noise, j_theory, floor, verdict, message, chosen,
                  sel, alts, same, err_var, fitter, n_widened)
    if verdict == "ambiguous" and separate:
        prog.stage("separating test")
        _separate(res, cfg, given, chosen, alt_models, alts)
    if verdict in ("outside_library", "partial"):
        _add_signature(res, rec, cfg, given, chosen, closed_loop)
    res["wall_time_s"] = round(time.perf_counter() - t0, 2)
    return res
