"""Joint fits and greedy forward selection of up to three effects, by a penalised criterion.

Fit.  A *model* is a set of effects (each a class with parameter values).  Its free
parameters are fitted one coordinate at a time: for each free parameter, a grid of
``GRID_POINTS`` over its plausible ``search`` range (the effect's ClassVar), then up to
``ZOOM_ROUNDS`` rounds of safeguarded successive parabolic interpolation (one evaluation
per round; bisection of the wider half-bracket when the parabola is no use; stops when the
bracket is down to the value grid, 0.1-0.2 % of the range).  Every model being fitted
proposes its points of a round together, and the whole round is one call of
:class:`~mgt_twin.diagnosis.ensemble.EnsembleEvaluator` (one engine per setting).  An
effect with several parameters is first fitted one parameter at a time (the others
neutral; a *shape* parameter such as a lag from the best fit of the others, since alone it
does nothing), then all together from the best of those (one more local coordinate sweep,
``JOINT_ROUNDS`` zoom rounds per parameter: two points half a spacing either side, the
spacing halved each round): its parameters are fitted jointly, not one at a time.

Objective and criterion.  The fit minimises ``J`` (mean over signals of the mean error in
bands, as ``compare`` reports it).  Which model to prefer is decided by the Bayesian
information criterion of Laplace errors of unknown scale, the likelihood whose maximum
the fit of J finds: ``BIC = 2 n ln(J) + k ln(n)`` (Schwarz 1978; the Laplace ML scale is
the mean |residual|, which J is in band units), ``n`` the number of effectively
independent residuals (one per signal and ``DECORR_S`` of
:mod:`~mgt_twin.diagnosis.ensemble`), ``k`` the number of parameters moved from neutral.
Why not the Gaussian form ``n ln(mean z^2)``: the residuals are heavy-tailed -- a hot
start's first seconds (initial-state estimate, P_el at light-off) give single residuals of
20-30 sigma, and mean z^2 is decided by them.  Measured on ``bags/hot_start_heat``: the
true ``turbine_compressor_heat`` (J 0.473) had mean z^2 2.30, a wrong lagged
``intake_heat_soak`` at its 5 s bound (J 0.476) 1.60, because its lag shaved the one
P_el outlier at 10 s; the Gaussian BIC chose the wrong effect against the objective the
fit minimises.  An extra effect or parameter has to earn
its place: it must lower the BIC, and -- the margins ``search.py`` measured on the shipped
bags -- lower ``J`` by more than ``MIN_REL_REDUCTION`` of the model's ``J`` and by more than
the noise floor.  Two models are *indistinguishable* when their BIC differ by less than
``AMBIGUITY_BIC`` (2: "not worth more than a bare mention", Kass & Raftery 1995).

Forward selection (greedy, up to ``MAX_EFFECTS``).  Round 1 fits every candidate alone.
If the best one earns its place and the residual is still above the noise, round 2 fits
*every* other candidate on top of it (held), then refits every plant candidate and the
``ROUND2_CANDIDATES`` best instrument faults jointly -- all parameters of every term -- by
batched Gauss-Newton steps (:meth:`Fitter.gauss_newton`), and takes the best by BIC; round
3 likewise.  Why both (bench-diagnosis, the two-effect cases of seeds 0-2, 10 cases; both
effects found in 4 of 10 before): a second effect's single fit can rank low in round 1
because the first effect dominates the residual (combustor inefficiency under an exhaust
back pressure ranked 10th and 12th of 84, outside the 6 then fitted in round 2); and the
first effect's fit absorbs part of the second, so a fit that holds it cannot find the pair
(compressor deterioration + bearing loss: held J 0.63, the truth 0.45).  An added effect
also needs a smaller absolute margin (``added`` in :func:`earns_place`).  Candidates
identical in the kernel (the same ``P`` row: ``efficiency_scale.compressor`` and
``compressor_deterioration.efficiency``) are *aliases*: one hypothesis under two names, not
an ambiguity; a chosen set is also listed under its term-wise aliases (:func:`term_aliases`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..effects.base import Effect
from .objective import Evaluation
from .search import MIN_REL_REDUCTION, default_names, effect_class

GRID_POINTS = 5
ZOOM_ROUNDS = 4          # parabolic refinement rounds after the grid
JOINT_ROUNDS = 2
MAX_EFFECTS = 3
ROUND2_CANDIDATES = 6     # instrument faults (best held fits) refitted jointly in rounds 2-3, beside every plant effect
AMBIGUITY_BIC = 2.0
GN_ITERATIONS = 3          # Gauss-Newton iterations of the joint refit in rounds 2 and 3
GN_STEP = 0.02             # finite-difference step, fraction of each search range
GN_ALPHAS = (0.5, 1.0)     # points along each Gauss-Newton step
GN_DAMPING = 1e-3          # Levenberg damping, relative to the mean diagonal
GN_IRLS = 6                # reweighting passes of the least-absolute-deviation step
GN_IRLS_FLOOR = 0.3        # sigma: residuals below it weigh as 0.3 (the L1 weight 1/|r| bounded)
ADDED_EXCESS_SHARE = 0.5   # an added effect removes at least half of the excess above the floor (earns_place)
POLISH_FEV_PER_PARAM = 15   # Nelder-Mead evaluations per parameter of the selected model's polish
POLISH_STEP = 0.15          # initial simplex edge, as a fraction of each search range


@dataclass
class Term:
    """One effect of a model: its class and its parameter values (all of them)."""

    cls: type
    values: dict

    @classmethod
    def neutral(cls_, cls: type) -> "Term":
        return cls_(cls, {k: float(cls.neutral.get(k, v)) for k, v in cls.defaults.items()})

    def effect(self) -> Effect:
        return self.cls(**self.values)

    def free(self) -> list[str]:
        return [k for k in self.cls.defaults if k in self.cls.search]

    def moved(self) -> list[str]:
        return [k for k in self.free() if self.values[k] != float(self.cls.neutral.get(k, self.cls.defaults[k]))]

    @property
    def name(self) -> str:
        return self.cls.name

    def copy(self) -> "Term":
        return Term(self.cls, dict(self.values))


@dataclass
class Model:
    terms: list[Term]
    ev: Evaluation | None = None
    history: list[Evaluation] = field(default_factory=list)

    def effects(self) -> list[Effect]:
        return [t.effect() for t in self.terms]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.terms)

    def k(self) -> int:
        return sum(len(t.moved()) for t in self.terms)

    def copy(self) -> "Model":
        return Model([t.copy() for t in self.terms], self.ev)

    def specs(self) -> list[str]:
        return [t.effect().spec() for t in self.terms]


def bic(ev: Evaluation, k: int) -> float:
    """Schwarz's criterion of Laplace errors (see the module docstring): ``2 n ln J + k ln n``,
    ``n`` the decimated residuals of ``ev`` (``ev.z``)."""
    z = getattr(ev, "z", None) or {}
    if not z or not math.isfinite(ev.j) or ev.j <= 0.0:
        return math.inf
    n = int(sum(np.isfinite(v).sum() for v in z.values()))
    if n == 0:
        return math.inf
    return 2.0 * n * math.log(ev.j) + k * math.log(n)


def _quantum(lo: float, hi: float) -> float:
    return 10.0 ** math.floor(math.log10(0.002 * (hi - lo)))


def _snap(cls, key: str, x: float) -> float:
    lo, hi = cls.search[key]
    q = _quantum(lo, hi)
    return float(f"{min(max(round(x / q) * q, lo), hi):.12g}")


class Fitter:
    """Batched coordinate-zoom fits of many models at once (see the module docstring)."""

    def __init__(self, evaluate: Callable[[list[list[Effect]]], list[Evaluation]], base: Evaluation,
                 given=(), tick: Callable[[int], None] = lambda n: None) -> None:
        self.evaluate, self.base, self.given, self.tick = evaluate, base, list(given), tick
        self.seen: dict[tuple, Evaluation] = {(): base}
        self.evaluations = 0

    @staticmethod
    def key(m: Model) -> tuple:
        return tuple(sorted(e.spec() for e in m.effects() if any(
            v != float(type(e).neutral.get(k, type(e).defaults[k])) for k, v in e.params.items())))

    def _eval_all(self, models: list[Model]) -> list[Evaluation]:
        keys = [self.key(m) for m in models]
        todo, order = [], []
        for kk, m in zip(keys, models):
            if kk not in self.seen and kk not in order:
                order.append(kk)
                todo.append(m.effects())
        if todo:
            for kk, ev in zip(order, self.evaluate(todo)):
                self.seen[kk] = ev
            self.evaluations += len(todo)
            self.tick(len(todo))
        return [self.seen[kk] for kk in keys]

    def zoom(self, models: list[Model], coords: list[list[tuple[int, str]]], rounds: int,
             full_grid: bool = True) -> None:
        """Fit ``coords`` (per model: (term index, parameter) in order) by a coordinate
        search; models are updated in place (``ev`` the best evaluation).

        ``full_grid``: a grid of ``GRID_POINTS`` over the search range, then ``rounds``
        rounds of safeguarded parabolic interpolation (:meth:`_parabola_props`: one
        evaluation per model and round).  Otherwise (a joint sweep from a start point) a
        local zoom: a start spacing of range / 8, two points either side, halved each round."""
        for m in models:
            if m.ev is None:
                m.ev = self._eval_all([m])[0]
        n_coord = max((len(c) for c in coords), default=0)
        for ci in range(n_coord):
            active = [(m, c[ci]) for m, c in zip(models, coords) if ci < len(c)]
            if full_grid:
                pts: dict[int, dict[float, float]] = {}
                props: list[tuple[Model, Model]] = []
                for m, (ti, key) in active:
                    lo, hi = m.terms[ti].cls.search[key]
                    pts[id(m)] = {m.terms[ti].values[key]: m.ev.j}
                    for x in np.linspace(lo, hi, GRID_POINTS):
                        mm = m.copy()
                        mm.terms[ti].values[key] = _snap(mm.terms[ti].cls, key, x)
                        props.append((m, mm))
                self._accept(props, pts, active)
                for _ in range(rounds):
                    props = [pr for m, (ti, key) in active
                             if (pr := self._parabola_props(m, ti, key, pts[id(m)])) is not None]
                    if not props:
                        break
                    self._accept(props, pts, active)
                continue
            spacing = {}
            for m, (ti, key) in active:
                lo, hi = m.terms[ti].cls.search[key]
                spacing[id(m)] = (hi - lo) / 8.0
            for _ in range(rounds):
                props = []
                for m, (ti, key) in active:
                    h = spacing[id(m)] / 2.0
                    spacing[id(m)] = h
                    c = m.terms[ti].values[key]
                    for x in (c - h, c + h):
                        mm = m.copy()
                        mm.terms[ti].values[key] = _snap(mm.terms[ti].cls, key, x)
                        props.append((m, mm))
                self._accept(props)

    @staticmethod
    def _parabola_props(m: Model, ti: int, key: str, pts: dict[float, float]) -> tuple[Model, Model] | None:
        """The next point of a one-parameter fit: the vertex of the parabola through the best
        evaluated value and its evaluated neighbours (Brent's successive parabolic
        interpolation), safeguarded -- a vertex outside the bracket, of a concave triple or
        already evaluated is replaced by the midpoint of the wider half of the bracket
        (bisection).  None when the bracket is down to the value grid (nothing to gain).
        Why not the zoom of the joint sweep: J(theta) is smooth near its minimum (mean
        |error + noise|), so a parabola lands within a few value quanta in two or three
        steps, where halving needs two evaluations per halving (measured on
        ``bags/hot_start_heat``: the zoom's 4 rounds stopped at 2.58 W/K, J 0.485, for a true
        2.5 W/K, J 0.478)."""
        cls = m.terms[ti].cls
        lo_r, hi_r = cls.search[key]
        q = _quantum(lo_r, hi_r)
        xs = sorted(pts)
        finite = [x for x in xs if math.isfinite(pts[x])]
        if not finite:
            return None
        xb = min(finite, key=lambda x: pts[x])
        i = xs.index(xb)
        left = xs[i - 1] if i > 0 else None
        right = xs[i + 1] if i + 1 < len(xs) else None
        cand = None
        if left is not None and right is not None and all(math.isfinite(pts[v]) for v in (left, right)):
            fa, fb, fc = pts[left], pts[xb], pts[right]
            a, b, c = left, xb, right
            den = (b - a) * (fb - fc) - (b - c) * (fb - fa)
            if den != 0.0:
                v = b - 0.5 * ((b - a) ** 2 * (fb - fc) - (b - c) ** 2 * (fb - fa)) / den
                if a < v < c and den < 0.0:      # den < 0: a convex triple
                    cand = _snap(cls, key, v)
        if cand is None or cand in pts:
            sides = [(xb - left, 0.5 * (left + xb)) if left is not None else (0.0, None),
                     (right - xb, 0.5 * (xb + right)) if right is not None else (0.0, None)]
            width, mid = max(sides, key=lambda w: w[0])
            if mid is None or width <= 1.5 * q:
                return None
            cand = _snap(cls, key, mid)
            if cand in pts:
                return None
        mm = m.copy()
        mm.terms[ti].values[key] = cand
        return m, mm

    def _accept(self, props: list[tuple[Model, Model]], pts: dict | None = None, active=None) -> None:
        if not props:
            return
        evs = self._eval_all([p for _, p in props])
        coord = {id(m): c for m, c in (active or [])}
        for (m, mm), ev in zip(props, evs):
            m.history.append(ev)
            if pts is not None:
                ti, key = coord[id(m)]
                pts[id(m)][mm.terms[ti].values[key]] = ev.j
            if ev.j < m.ev.j:
                m.terms, m.ev = mm.terms, ev

    def fit_terms(self, fixed: list[Term], cands: list[type]) -> list[Model]:
        """Each candidate class fitted on top of ``fixed`` (held): singles, then jointly.

        A *shape* parameter (``shape_params`` of the effect, e.g. a heat-soak lag) does
        nothing while the effect's amplitude is neutral, so its single fit starts from the
        best single fit of the other parameters instead of from neutral (fitted alone it
        would be a dozen runs of the baseline twin)."""
        models = [Model([t.copy() for t in fixed] + [Term.neutral(c)]) for c in cands]
        by_model: dict[int, list[tuple[str, Model]]] = {}
        # one parameter at a time (the others neutral), each as its own start model
        for stage in ("amplitude", "shape"):
            starts, coords, singles = [], [], []
            for m in models:
                ti = len(m.terms) - 1
                shape = set(getattr(m.terms[ti].cls, "shape_params", ()))
                for key in m.terms[ti].free():
                    if (key in shape) != (stage == "shape"):
                        continue
                    prev = [s for _, s in by_model.get(id(m), [])]
                    start = min(prev, key=lambda s: s.ev.j) if prev else m
                    starts.append((m, key))
                    coords.append([(ti, key)])
                    singles.append(Model([t.copy() for t in start.terms], start.ev if prev else None))
            self.zoom(singles, coords, ZOOM_ROUNDS)
            for (m, key), s in zip(starts, singles):
                by_model.setdefault(id(m), []).append((key, s))
        joint, jcoords = [], []
        for m in models:
            fits = by_model.get(id(m), [])
            ti = len(m.terms) - 1
            best = min((s for _, s in fits), key=lambda s: s.ev.j) if fits else m
            m.terms, m.ev = [t.copy() for t in best.terms], best.ev
            m.history = [e for _, s in fits for e in s.history]
            if len(fits) > 1:
                for key, s in fits:                       # combine the single fits
                    m.terms[ti].values[key] = s.terms[ti].values[key]
                m.ev = None
                joint.append(m)
                jcoords.append([(ti, key) for key, _ in fits])
        if joint:
            self.zoom(joint, jcoords, JOINT_ROUNDS, full_grid=False)
            for m in joint:                                 # never worse than the best single
                best = min(by_model[id(m)], key=lambda ks: ks[1].ev.j)[1]
                if best.ev.j < m.ev.j:
                    m.terms, m.ev = [t.copy() for t in best.terms], best.ev
        return models

    def polish(self, m: Model) -> Model:
        """All free parameters of ``m`` jointly by Nelder-Mead on ``J`` (scipy), from the
        coordinate fit, in coordinates scaled to each search range; the better of the two.

        Why: a coordinate search crawls along a narrow valley of two parameters that trade
        against each other -- ``efficiency_scale``'s compressor and turbine efficiencies
        both lower the net power, and the coordinate fit of the pair (0.96, 0.97) stopped at
        (1.0, 0.944), J 0.64 and 11 of 13 in band, where the truth scores J 0.42 and 13 of 13.
        The simplex follows the valley.  Serial evaluations (one engine each), so it is run
        only on the model the selection takes, ``POLISH_FEV_PER_PARAM`` per parameter.  The
        simplex minimises J, but a point replaces the start only if it lowers the BIC: a
        parameter nudged off neutral for a sliver of J is one more parameter (measured: the
        J-only polish moved a neutral compressor efficiency to 0.998 and turned the exact
        alias of ``turbine_deterioration.efficiency`` into a two-parameter rival)."""
        coords = [(ti, key) for ti, t in enumerate(m.terms) for key in t.free()]
        if len(coords) < 2 or m.ev is None or not math.isfinite(m.ev.j):
            return m
        from scipy.optimize import minimize
        rng = [m.terms[ti].cls.search[key] for ti, key in coords]
        x0 = np.array([(m.terms[ti].values[key] - lo) / (hi - lo) for (ti, key), (lo, hi) in zip(coords, rng)])
        best = [m]

        def model_at(x: np.ndarray) -> Model:
            mm = m.copy()
            for (ti, key), xi in zip(coords, np.clip(x, 0.0, 1.0)):
                lo, hi = mm.terms[ti].cls.search[key]
                mm.terms[ti].values[key] = _snap(mm.terms[ti].cls, key, lo + xi * (hi - lo))
            return mm

        def fun(x: np.ndarray) -> float:
            mm = model_at(x)
            mm.ev = self._eval_all([mm])[0]
            if bic(mm.ev, mm.k()) < bic(best[0].ev, best[0].k()):
                best[0] = mm
            return mm.ev.j if math.isfinite(mm.ev.j) else 1e30
        simplex = [x0] + [np.clip(x0 + POLISH_STEP * np.eye(len(x0))[i] * (1.0 if x0[i] < 0.5 else -1.0), 0.0, 1.0)
                          for i in range(len(x0))]
        minimize(fun, x0, method="Nelder-Mead",
                 options={"maxfev": POLISH_FEV_PER_PARAM * len(x0), "initial_simplex": np.array(simplex),
                          "xatol": 1e-3, "fatol": 1e-4})
        out = best[0]
        out.history = list(m.history)
        return out

    def refit(self, m: Model) -> Model:
        """All parameters of every term of ``m`` jointly (one local coordinate sweep)."""
        m = m.copy()
        coords = [(ti, key) for ti, t in enumerate(m.terms) for key in t.free()]
        self.zoom([m], [coords], JOINT_ROUNDS, full_grid=False)
        return m

    def gauss_newton(self, models: list[Model], iterations: int = GN_ITERATIONS) -> None:
        """All free parameters of each model jointly by damped Gauss-Newton steps on the
        decimated residuals ``ev.z``, batched over the models; models updated in place.

        Per iteration: one finite-difference point per parameter (``GN_STEP`` of its search
        range, away from the nearer bound), the linearised least-absolute-deviation step
        (IRLS on the residuals, each signal weighted by 1 / its sample count as J weights it,
        Levenberg damping ``GN_DAMPING`` in range-scaled coordinates, clipped to the search
        ranges), then the step at ``GN_ALPHAS`` -- all models' points of a stage in one call --
        and a point kept if it lowers the BIC (as :meth:`polish`: a neutral parameter nudged
        off neutral for a sliver of J is one more parameter).

        Why: a coordinate search holds the first effect while it fits the second, and when the
        first effect's fit has absorbed part of the second, the pair's optimum lies along a
        valley both must move along together (bench-diagnosis seed 1, case 5: compressor
        efficiency 0.904 alone, with the true 2.18 x bearing loss the pair's optimum is 0.93;
        the held fit of the bearing loss stopped at 1.15, J 0.63, where the true pair scores
        0.45).  The linearised step moves all parameters at once, from finite differences
        that cost one run per parameter."""
        for _ in range(iterations):
            live = [m for m in models if m.ev is not None and math.isfinite(m.ev.j) and getattr(m.ev, "z", None)]
            coords = {id(m): [(ti, key) for ti, t in enumerate(m.terms) for key in t.free()] for m in live}
            fd, meta = [], []
            for m in live:
                for ti, key in coords[id(m)]:
                    lo, hi = m.terms[ti].cls.search[key]
                    x = m.terms[ti].values[key]
                    h = GN_STEP * (hi - lo)
                    mm = m.copy()
                    mm.terms[ti].values[key] = _snap(mm.terms[ti].cls, key, x + h if x + h <= hi else x - h)
                    fd.append(mm)
                    meta.append((m, mm.terms[ti].values[key] - x))
            evs = self._eval_all(fd)
            sens: dict[int, list] = {}
            for (m, dx), ev in zip(meta, evs):
                sens.setdefault(id(m), []).append((dx, ev))
            props = []
            for m in live:
                d = self._gn_step(m, coords[id(m)], sens[id(m)])
                if d is None:
                    continue
                for a in GN_ALPHAS:
                    mm = m.copy()
                    for (ti, key), di in zip(coords[id(m)], d):
                        mm.terms[ti].values[key] = _snap(mm.terms[ti].cls, key, m.terms[ti].values[key] + a * di)
                    if self.key(mm) != self.key(m):
                        props.append((m, mm))
            if not props:
                return
            for (m, mm), ev in zip(props, self._eval_all([p for _, p in props])):
                m.history.append(ev)
                if bic(ev, mm.k()) < bic(m.ev, m.k()):     # one more parameter moved must pay for itself
                    m.terms, m.ev = mm.terms, ev

    @staticmethod
    def _gn_step(m: Model, coords, sens) -> np.ndarray | None:
        """The damped, clipped least-absolute-deviation step of :meth:`gauss_newton`."""
        z0 = m.ev.z
        names = [n for n in z0 if all(n in (getattr(ev, "z", None) or {}) and len(ev.z[n]) == len(z0[n])
                                      for _, ev in sens)]
        if not names or any(dx == 0.0 or not math.isfinite(ev.j) for dx, ev in sens):
            return None
        r = np.concatenate([z0[n] for n in names])
        wsig = np.concatenate([np.full(len(z0[n]), 1.0 / max(len(z0[n]), 1)) for n in names])
        cols = [np.concatenate([(ev.z[n] - z0[n]) / dx for n in names]) for dx, ev in sens]
        jac = np.column_stack(cols)
        ok = np.isfinite(r) & np.isfinite(jac).all(axis=1)
        if ok.sum() <= jac.shape[1]:
            return None
        r, jac, wsig = r[ok], jac[ok], wsig[ok]
        scale = np.array([m.terms[ti].cls.search[key][1] - m.terms[ti].cls.search[key][0] for ti, key in coords])
        js = jac * scale                                # per unit of each search range
        d = np.zeros(len(coords))
        for _ in range(GN_IRLS):
            res = r + js @ d
            w = wsig / np.maximum(np.abs(res), GN_IRLS_FLOOR)
            a = js.T @ (w[:, None] * js)
            a += GN_DAMPING * np.trace(a) / len(d) * np.eye(len(d))
            d = np.linalg.solve(a, -(js.T @ (w * r)))
        step = d * scale
        for i, (ti, key) in enumerate(coords):
            lo, hi = m.terms[ti].cls.search[key]
            x = m.terms[ti].values[key]
            step[i] = min(max(x + step[i], lo), hi) - x
        return step if np.any(step != 0.0) else None


def p_row(effects: list[Effect]) -> np.ndarray:
    """The ``P.FX_*`` row of a set of effects on a neutral row (alias detection)."""
    from ..model.layout import FX_NEUTRAL, NP
    p = np.zeros((1, NP))
    for m, v in FX_NEUTRAL.items():
        p[0, m] = v
    for e in effects:
        e.apply(p)
    return p[0]


def _same(a: list[Effect], b: list[Effect]) -> bool:
    fa = sorted((type(e).kind, getattr(type(e), "channel", ""), getattr(type(e), "form", "")) for e in a
                if type(e).kind == "instrument")
    fb = sorted((type(e).kind, getattr(type(e), "channel", ""), getattr(type(e), "form", "")) for e in b
                if type(e).kind == "instrument")
    if fa != fb:
        return False
    return bool(np.array_equal(p_row([e for e in a if type(e).kind != "instrument"]),
                               p_row([e for e in b if type(e).kind != "instrument"])))


def _alias_term(t: Term, other: type) -> Term | None:
    """``t`` written as an effect of class ``other`` with the same kernel row, or None.

    Tried: each free parameter of ``other`` at its neutral value or at one of ``t``'s values
    (aliases such as ``efficiency_scale.turbine`` and ``turbine_deterioration.efficiency``
    write one value into one ``P`` entry)."""
    if other is t.cls or getattr(other, "kind", "plant") == "instrument" or getattr(t.cls, "kind", "plant") == "instrument":
        return None
    keys = [k for k in other.defaults if k in other.search]
    if not keys or len(keys) > 3:
        return None
    import itertools
    target = p_row([t.effect()])
    base = Term.neutral(other)
    vals = sorted(set(t.values.values()))
    for combo in itertools.product(*[[None, *vals] for _ in keys]):
        cand = base.copy()
        for k, v in zip(keys, combo):
            if v is not None:
                lo, hi = other.search[k]
                if not lo <= v <= hi:
                    break
                cand.values[k] = float(v)
        else:
            try:
                if np.array_equal(p_row([cand.effect()]), target):
                    return cand
            except (ValueError, TypeError):
                continue
    return None


def term_aliases(m: Model, classes: list[type]) -> list[Model]:
    """The models that are ``m`` with one or more terms replaced by a kernel alias from
    ``classes`` (same ``P`` row, so the same evaluation).  Why: the selection takes one name
    of an alias pair in round 1 (``efficiency_scale.turbine`` for a turbine deterioration)
    and keeps it in the later rounds, whose pool then holds no model under the other name;
    a two-effect answer is still the same hypothesis under either name."""
    import itertools
    options = []
    for t in m.terms:
        alts = [t] + [a for c in classes if (a := _alias_term(t, c)) is not None]
        options.append(alts)
    out = []
    for combo in itertools.product(*options):
        if all(a is b for a, b in zip(combo, m.terms)):
            continue
        if len({a.name for a in combo}) < len(combo):
            continue
        out.append(Model([a.copy() for a in combo], m.ev))
    return out


def earns_place(new: Evaluation, old: Evaluation, j_noise: float, k_new: int, k_old: int,
                full: bool = False, added: bool = False) -> bool:
    """The penalised test of an extra effect: BIC falls, J falls by more than
    ``MIN_REL_REDUCTION`` of the model's J, and by more than the noise floor -- unless the
    new model is ``full`` (explained: at noise, every signal in band), which a weak effect
    can be with a drop below one noise floor (a 3 % flowmeter error: J 0.69 -> 0.42).

    ``added`` (a second or third effect on top of accepted ones): the absolute part asks for
    a drop of ``ADDED_EXCESS_SHARE`` of what the current model leaves above the floor when
    that is less than one floor.  Why: a model at J 0.82 against a floor of 0.42 cannot fall
    by a whole floor however right the second effect is (bench-diagnosis seed 2, case 30:
    thermal inertia alone 0.82, with the true generator heat 0.53, 13 of 13 in band but just
    above 1.2 x floor); the relative part (25 % of J) still holds."""
    drop = old.j - new.j
    need = j_noise
    if added:
        need = min(j_noise, ADDED_EXCESS_SHARE * max(old.j - j_noise, 0.0))
    return (bic(new, k_new) < bic(old, k_old) and drop > MIN_REL_REDUCTION * old.j
            and (drop > need or full))


@dataclass
class Selection:
    base: Evaluation
    round1: list[Model]
    path: list[Model]                 # the accepted models, 1, 2, 3 effects
    alternatives: list[Model]         # same-size models within AMBIGUITY_BIC of the chosen one
    aliases: list[Model]
    evaluations: int
    rounds: list[list[Model]] = field(default_factory=list)   # each round's fitted candidates (diagnostics)


def forward_select(fitter: Fitter, names: list[str] | None, j_noise: float, at_noise: Callable[[Evaluation], bool],
                   exclude=()) -> Selection:
    """Greedy forward selection of up to ``MAX_EFFECTS`` effects (see the module docstring)."""
    names = [n for n in (names or default_names()) if n not in exclude]
    classes = [c for c in (effect_class(n) for n in names) if c is not None and any(k in c.search for k in c.defaults)]
    base = fitter.base
    round1 = fitter.fit_terms([], classes)
    round1.sort(key=lambda m: m.ev.j)
    path: list[Model] = []
    current, k_cur, cur_ev = [], 0, base
    ranking = round1
    rounds = [round1]
    last_pool: list[Model] = []
    for step in range(MAX_EFFECTS):
        if not ranking:
            break
        best = min(ranking, key=lambda m: bic(m.ev, m.k()))
        best = fitter.polish(best)
        if not earns_place(best.ev, cur_ev, j_noise, best.k(), k_cur, at_noise(best.ev), added=step > 0):
            break
        path.append(best)
        last_pool = ranking
        current, k_cur, cur_ev = best.terms, best.k(), best.ev
        if at_noise(cur_ev) or step == MAX_EFFECTS - 1:
            break
        chosen = {t.name for t in current}
        nxt = [m.terms[-1].cls for m in round1 if m.terms[-1].name not in chosen]
        ranking = fitter.fit_terms(current, nxt)
        ranking.sort(key=lambda m: bic(m.ev, m.k()))
        # refitted jointly (all parameters of every term) before one is taken: every plant
        # candidate and the best ROUND2_CANDIDATES instrument faults of the held fits
        inst = [m for m in ranking if getattr(m.terms[-1].cls, "kind", "plant") == "instrument"]
        joint = [m for m in ranking if getattr(m.terms[-1].cls, "kind", "plant") != "instrument"]
        joint += inst[:ROUND2_CANDIDATES]
        fitter.gauss_newton(joint)
        ranking.sort(key=lambda m: m.ev.j)
        rounds.append(ranking)
    alternatives, aliases = [], []
    if path:
        chosen = path[-1]
        b0 = bic(chosen.ev, chosen.k())
        for m in last_pool:
            if set(m.names) == set(chosen.names):
                continue
            if _same(m.effects(), chosen.effects()):
                aliases.append(m)
            elif bic(m.ev, m.k()) - b0 < AMBIGUITY_BIC and m.ev.j - chosen.ev.j < j_noise:
                alternatives.append(m)
        have = [set(m.names) for m in aliases]
        for a in term_aliases(chosen, classes):
            if set(a.names) not in have:
                aliases.append(a)
                have.append(set(a.names))
    return Selection(base, round1, path, alternatives, aliases, fitter.evaluations, rounds)
