"""The scores of a benchmark case and the metrics over many (ProDiMES, Simon et al. 2008).

:func:`score_case` scores a case of the twin-variant truth (the truth given as twin effects
it drew), :func:`score_truth` one of the independent truth (the truth's faults stated as the
twin effect and parameter they correspond to); :func:`metrics` turns the rows into the
benchmark's figures: detection and false-alarm rates, top-1 / top-3 isolation (strict, and
by alias group / isolation class beside it, never instead), instrument faults named as
such, both effects of a two-effect case, the median fitted-magnitude error, the verdicts
and the confusion matrix.  Used by :mod:`.benchmark` and :mod:`.independent_truth`.
"""
from __future__ import annotations

import numpy as np

from ..effects import REGISTRY
from ..effects.instrument import fault_class


def _names(row: dict) -> set[str]:
    return {t["effect"] for t in row["terms"]}


def score_case(case: dict, res: dict, j_noise: float) -> dict:
    truth = {n for n, _ in case["truth"]}
    verdict = res["verdict"]
    top = res["chosen"] or (res["ranking"][0] if res["ranking"] else None)
    aliases = [_names(a) for a in res.get("aliases", [])]
    top_names = _names(top) if top else set()
    chosen_names = _names(res["chosen"]) if res["chosen"] else set()
    ranked = [_names(r) for r in res["ranking"]]
    top1 = bool(res["chosen"]) and (chosen_names == truth or any(a == truth for a in aliases)
                                    or (len(truth) == 1 and truth <= chosen_names and len(chosen_names) == 1))
    top3 = any(truth <= s for s in ranked[:3]) or top1
    if case["kind"] == "two":
        top1 = bool(res["chosen"]) and (chosen_names == truth or any(a == truth for a in aliases))
        top3 = top1 or (bool(res["chosen"]) and len(truth & chosen_names) >= 1)
    # top-1 by isolation class: the truth in the top group the run cannot tell apart (the
    # chosen set and, when ambiguous, its alternatives; ``diagnose``'s
    # ``isolation_class``) -- reported beside the strict top-1, never instead of it
    top1_class = top1 or any(set(c) == truth for c in res.get("isolation_class", []))
    ambiguous_lists = verdict == "ambiguous" and any(truth <= _names(r) for r in [res["chosen"], *res["alternatives"]]
                                                    if r)
    mag = None
    if top1 and case["kind"] in ("single", "instrument") and res["chosen"]:
        eff = case["effects"][0]
        name, key = case["truth"][0]
        t = res["chosen"]["terms"][0]
        cls = type(eff)
        neutral = float(cls.neutral.get(key, cls.defaults[key]))
        k_fit = key if key in t["parameters"] else max(t["parameters"], key=lambda k: abs(
            t["parameters"][k] - float(REGISTRY[t["effect"]].neutral.get(k, 0.0)) if t["effect"] in REGISTRY else 0.0))
        fit_neutral = neutral
        dev_true = eff.params[key] - neutral
        dev_fit = t["parameters"][k_fit] - fit_neutral
        mag = abs(dev_fit - dev_true) / abs(dev_true) if dev_true else None
    confident = verdict in ("explained", "instrument")
    return {"case": case["case"], "kind": case["kind"], "scenario": case["scenario"],
            "truth": [e.spec() for e in case["effects"]], "verdict": verdict,
            "top1": " + ".join(sorted(top_names)) if top_names else None, "top1_correct": bool(top1),
            "top1_class_correct": bool(top1_class),
            "isolation_class": [" + ".join(sorted(c)) for c in res.get("isolation_class", [])],
            "top3_correct": bool(top3), "ambiguity_lists_truth": bool(ambiguous_lists),
            "wrong_confident": bool(confident and not top1 and case["kind"] != "none"),
            "magnitude_error": None if mag is None else round(mag, 4),
            "J_base": res["baseline"]["J"], "J_chosen": res["chosen"]["J"] if res["chosen"] else None,
            "seconds": res["wall_time_s"]}


def _neutral(name: str, key: str) -> float:
    cls = REGISTRY.get(name) or fault_class(name)
    return float(cls.neutral.get(key, cls.defaults[key]))


def score_truth(case: dict, res: dict, truth: list[tuple[str, str, float] | None]) -> dict:
    """The scores of one case whose truth is given as twin effects: ``truth`` lists, per
    hidden fault, (twin effect, its primary parameter, the strength in it).

    ``top1_correct`` is the strict top-1 (the chosen set is the truth);
    ``top1_group_correct`` counts the truth anywhere in the group the run cannot tell apart
    -- the chosen set's kernel aliases (one hypothesis under two names) and, when the verdict
    is ambiguous, its alternatives (``isolation_class``) -- and is reported beside it."""
    names = {t[0] for t in truth if t is not None}
    verdict = res["verdict"]
    chosen = res["chosen"]
    chosen_names = _names(chosen) if chosen else set()
    groups = [chosen_names] + [_names(a) for a in res.get("aliases", [])] \
        + [set(c) for c in res.get("isolation_class", [])]
    found = bool(chosen) and verdict not in ("none",)
    top1 = found and bool(names) and chosen_names == names
    group = found and bool(names) and any(g == names for g in groups)
    ranked = [_names(r) for r in res["ranking"]]
    top3 = top1 or any(names <= r for r in ranked[:3])
    mag = None
    if top1 and len(truth) == 1 and truth[0] is not None:
        name, key, value = truth[0]
        term = next(t for t in chosen["terms"] if t["effect"] == name)
        if key in term["parameters"]:
            dev = value - _neutral(name, key)
            mag = abs(term["parameters"][key] - value) / abs(dev) if dev else None
    confident = verdict in ("explained", "instrument")
    return {"case": case["case"], "kind": case["kind"], "scenario": case["scenario"],
            "truth": [f"{t[0]}:{t[1]}={t[2]:.4g}" for t in truth if t is not None], "verdict": verdict,
            "top1": " + ".join(sorted(chosen_names)) if chosen_names else None,
            "top1_correct": bool(top1), "top1_group_correct": bool(group), "top1_class_correct": bool(group),
            "isolation_class": [" + ".join(sorted(c)) for c in res.get("isolation_class", [])],
            "aliases": [" + ".join(sorted(_names(a))) for a in res.get("aliases", [])],
            "top3_correct": bool(top3), "wrong_confident": bool(confident and not group and case["kind"] != "none"),
            "instrument_named": bool(found and chosen and all(t.get("kind") == "instrument" for t in chosen["terms"])),
            "magnitude_error": None if mag is None else round(mag, 4),
            "J_base": res["baseline"]["J"], "J_chosen": chosen["J"] if chosen else None,
            "seconds": res["wall_time_s"]}


def metrics(rows: list[dict]) -> dict:
    def rate(xs):
        return round(sum(xs) / len(xs), 3) if xs else None
    none = [r for r in rows if r["kind"] == "none"]
    faulty = [r for r in rows if r["kind"] != "none"]
    singles = [r for r in rows if r["kind"] == "single"]
    strong = [r for r in singles if r["strong"]]
    rest = [r for r in faulty if r not in strong]
    mags = [r["magnitude_error"] for r in rows if r["magnitude_error"] is not None]
    confusion: dict[str, dict[str, int]] = {}
    for r in rows:
        tk = "none" if r["kind"] == "none" else " + ".join(sorted(s.split(":")[0] for s in r["truth"]))
        pk = r["top1"] if r["verdict"] not in ("none", "outside_library") and r["top1"] else r["verdict"]
        confusion.setdefault(tk, {}).setdefault(pk, 0)
        confusion[tk][pk] += 1
    return {
        "cases": len(rows), "noise_only": len(none), "single": len(singles), "strong_single": len(strong),
        "two": sum(r["kind"] == "two" for r in rows), "instrument": sum(r["kind"] == "instrument" for r in rows),
        "detection_rate": rate([r["verdict"] != "none" for r in faulty]),
        "false_alarm_rate": rate([r["verdict"] != "none" for r in none]),
        "top1_strong_single": rate([r["top1_correct"] for r in strong]),
        "top1_class_strong_single": rate([r.get("top1_class_correct", r["top1_correct"]) for r in strong]),
        "top1_group_strong_single": rate([r.get("top1_group_correct", r.get("top1_class_correct", r["top1_correct"]))
                                          for r in strong]),
        "instrument_named_as_instrument": rate([r["instrument_named"] for r in rows
                                                if r["kind"] == "instrument" and "instrument_named" in r]),
        "top1_single": rate([r["top1_correct"] for r in singles]),
        "top3_single": rate([r["top3_correct"] for r in singles]),
        "rest_not_wrong_confident": rate([not r["wrong_confident"] for r in rest]),
        "instrument_top1": rate([r["top1_correct"] for r in rows if r["kind"] == "instrument"]),
        "two_effects_both_found": rate([r["top1_correct"] for r in rows if r["kind"] == "two"]),
        "median_magnitude_error": None if not mags else round(float(np.median(mags)), 4),
        "seconds_per_case": round(float(np.mean([r["seconds"] for r in rows])), 2) if rows else None,
        "calibrate_seconds_per_case": (round(float(np.mean([r["calibrate_seconds"] for r in rows])), 2)
                                       if rows and all("calibrate_seconds" in r for r in rows) else None),
        "verdicts": {v: sum(r["verdict"] == v for r in rows) for v in sorted({r["verdict"] for r in rows})},
        "confusion": confusion,
    }
