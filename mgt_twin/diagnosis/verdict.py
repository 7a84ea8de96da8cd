"""The verdicts of a diagnosis, and the rules that decide them.

* ``none`` -- the baseline twin is already *explained*: nothing is missing.
* ``explained`` -- the chosen set of plant effects leaves ``J`` within
  ``EXPLAINED_FACTOR`` (1.2) x the noise floor **and** every scored signal within its band.
  (``J <= 1`` alone is not enough: a hand-made CSV log got "explained" with 4 of 13 signals
  outside their bands, issue 13.)
* ``instrument`` -- as explained, by a set that is an instrument fault alone; the channel,
  the form and the fitted value are named.
* ``ambiguous`` -- two or more candidate sets fit within noise of each other (BIC within
  ``selection.AMBIGUITY_BIC``): they are listed with the separating test
  (:mod:`~mgt_twin.diagnosis.separating`).
* ``partial`` -- the chosen set explains a clear share (it earned its place, see
  :func:`~mgt_twin.diagnosis.selection.earns_place`) but the rest stays above noise.
* ``outside_library`` -- the residual is clearly above noise and no candidate explains a
  clear share of it; the residual's signature is described (:mod:`~.signature`).
"""
from __future__ import annotations

EXPLAINED_FACTOR = 1.2     # J within 1.2 x the noise floor (issue 13)
CLEAR_FACTOR = 1.2         # "clearly above noise": J above EXPLAINED_FACTOR x floor, or a signal out of band


def at_noise(ev, j_noise: float) -> bool:
    """J within ``EXPLAINED_FACTOR`` x the noise floor and every scored signal within band."""
    sig = [v for v in ev.signals.values() if v.get("mean_rel_error_pct") is not None]
    return bool(sig) and ev.j <= EXPLAINED_FACTOR * j_noise and all(v["within_uncertainty"] for v in sig)


def _describe(spec_terms: list[dict]) -> str:
    return " + ".join(t["spec"] for t in spec_terms)


def decide(base, chosen, chosen_terms: list[dict], alternatives: list[dict], j_noise: float) -> tuple[str, str]:
    """(verdict, message) from the baseline evaluation, the chosen model (or None), its
    terms (dicts with ``spec``, ``kind``, ``channel``, ``form``) and the ambiguous alternatives."""
    if at_noise(base, j_noise):
        return "none", (f"the baseline twin already agrees with the bench within noise (J {base.j:.2f} <= "
                        f"{EXPLAINED_FACTOR} x noise floor {j_noise:.2f}, every signal within band): no effect is missing")
    if chosen is None:
        return "outside_library", (f"the residual is above noise (J {base.j:.2f}, noise floor {j_noise:.2f}, "
                                   f"{base.within} of {base.scored} signals within band) and no library candidate "
                                   "explains a clear share of it")
    what = _describe(chosen_terms)
    if alternatives:
        names = "; ".join(_describe(a["terms"]) for a in alternatives)
        return "ambiguous", (f"{what} and {names} fit within noise of each other (J {chosen.j:.2f}); "
                             "the separating test tells them apart")
    full = at_noise(chosen, j_noise)
    if full:
        if all(t["kind"] == "instrument" for t in chosen_terms):
            t = chosen_terms[0]
            return "instrument", (f"an instrument fault explains the data: {t['form']} of {t['channel']} "
                                  f"({t['spec']}); J {base.j:.2f} -> {chosen.j:.2f}, every signal within band")
        return "explained", (f"{what} explains the data: J {base.j:.2f} -> {chosen.j:.2f} (noise floor "
                             f"{j_noise:.2f}), every signal within band")
    return "partial", (f"{what} explains a clear share: J {base.j:.2f} -> {chosen.j:.2f}, signals within band "
                       f"{base.within} -> {chosen.within} of {base.scored}; the rest is still above noise "
                       "(another effect is missing, or one outside the library)")
