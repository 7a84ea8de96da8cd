"""The verdicts of a diagnosis, and the rules that decide them.

* ``none`` -- the baseline twin is already *explained*: nothing is missing.
* ``explained`` -- the chosen set of plant effects leaves ``J`` within
  ``EXPLAINED_FACTOR`` (1.2) x the noise floor **and** every scored signal within its band.
  (``J <= 1`` alone is not enough: a mean over 13 signals can stay low while 4 of them are
  outside their bands, as on a hand-made CSV log.)
* ``instrument`` -- as explained, by a set that is an instrument fault alone; the channel,
  the form and the fitted value are named.
* ``ambiguous`` -- two or more candidate sets fit within noise of each other (BIC within
  ``selection.AMBIGUITY_BIC``), or their fitted predictions on this run differ by less than
  the noise and the twin's remaining model error can resolve (:func:`prediction_d2` below
  ``ALIAS_D2``, in units of :func:`model_error_variance`: an alias *on this run*, e.g. a
  bearing loss and a P_el bias on a steady hold): they are listed, best first, with
  the separating test (:mod:`~mgt_twin.diagnosis.separating`).  Never a confident
  ``explained``/``instrument`` naming one of them.
* ``partial`` -- the chosen set explains a clear share (it earned its place, see
  :func:`~mgt_twin.diagnosis.selection.earns_place`) but the rest stays above noise.
* ``outside_library`` -- the residual is clearly above noise and no candidate explains a
  clear share of it; the residual's signature is described (:mod:`~.signature`).
"""
from __future__ import annotations

import math

import numpy as np

EXPLAINED_FACTOR = 1.2     # J within 1.2 x the noise floor
CLEAR_FACTOR = 1.2         # "clearly above noise": J above EXPLAINED_FACTOR x floor, or a signal out of band
ALIAS_D2 = 2.0             # two fitted hypotheses whose predictions differ by D^2 < 2 (see prediction_d2)
                           # cannot be told apart on this run: Kass & Raftery's "bare mention" of 2 ln B


def model_error_variance(j_fit: float, j_noise: float) -> float:
    """The variance of one residual, noise and the twin's remaining model error together, in
    units of the noise variance: ``max(1, J_fit / J_noise)^2``, ``J_fit`` the J of the best
    fit of this run (the chosen set), ``J_noise`` the perfect twin's J on this bag.

    Why: a fit the library cannot bring below the noise floor leaves model error of the
    calibrated twin (bench-diagnosis: J 0.46-0.5 against a floor of 0.42 after the healthy
    baseline run's residual is added), and that error is as large for every hypothesis.
    ``J`` is a mean |residual| in noise bands, the Laplace scale of the residuals; its ratio
    to the floor is the ratio of their standard deviations, so its square is the variance
    against which two hypotheses' predictions must differ.  Never below 1: a fit at or under
    the floor leaves noise only.  1 when either is not finite or positive."""
    if not (math.isfinite(j_fit) and math.isfinite(j_noise)) or j_fit <= 0.0 or j_noise <= 0.0:
        return 1.0
    return max(1.0, j_fit / j_noise) ** 2


def prediction_d2(a, b, error_variance: float = 1.0) -> float:
    """How far apart two fitted hypotheses' predictions are on *this run*, in noise units:
    ``D^2 = sum ((z_a - z_b))^2`` over every scored signal and effectively independent
    sample (``Evaluation.z``: residuals in instrument sigmas, one per ``ensemble.DECORR_S``).

    Why: both hypotheses are scored against the same readings, so ``z_a - z_b`` is the
    difference of their predictions in sigmas.  For Gaussian noise the expected log
    likelihood ratio between them is ``D^2 / 2``: ``D^2`` is the ``2 ln B`` the run can ever
    give in favour of the true one, however well each is fitted.  Below ``ALIAS_D2`` the run
    cannot tell them apart -- a bearing loss (~N^3) and a P_el bias on a steady hold, a
    combustor inefficiency and a fuel flowmeter reading high at fixed TOT -- and naming one
    of them with confidence would be a coin toss.  The BIC of two such fits differs only by
    how far each fit converged.  ``error_variance`` (:func:`model_error_variance`): the
    residual variance of noise and model error together, per noise variance; ``D^2`` is
    divided by it, so two hypotheses closer than the twin's own model error are aliases
    (two heat paths into the compressor inlet, D^2 2-3 in noise units, on a twin at J 0.46
    against a floor of 0.415: bench-diagnosis seed 2, case 27).  ``inf`` when either has no
    residuals."""
    za, zb = getattr(a, "z", None) or {}, getattr(b, "z", None) or {}
    if not za or not zb or set(za) != set(zb):
        return math.inf
    d2 = 0.0
    for name, x in za.items():
        y = zb[name]
        if len(x) != len(y):
            return math.inf
        ok = np.isfinite(x) & np.isfinite(y)
        d2 += float(np.sum((x[ok] - y[ok]) ** 2))
    return d2 / max(error_variance, 1.0)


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
