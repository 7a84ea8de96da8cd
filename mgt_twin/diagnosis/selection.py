"""Joint fits and greedy forward selection of up to three effects, by a penalised criterion.

Fit.  A *model* is a set of effects (each a class with parameter values).  Its free
parameters are fitted by a batched coordinate zoom: for each free parameter in turn, a
grid of ``GRID_POINTS`` over its plausible ``search`` range (the effect's ClassVar), then
``ZOOM_ROUNDS`` rounds that test the two points half a spacing either side of the best
value and halve the spacing (final resolution: range / (GRID_POINTS - 1) / 2^ZOOM_ROUNDS,
1.6 % of the range).  Every model being fitted proposes its points of a round together, and
the whole round is one call of :class:`~mgt_twin.diagnosis.ensemble.EnsembleEvaluator`
(one engine per setting).  An effect with several parameters is first fitted one parameter
at a time (the others neutral), then all together from the best of those (one more
coordinate sweep, ``JOINT_ROUNDS`` zoom rounds per parameter): its parameters are fitted
jointly, not one at a time.

Objective and criterion.  The fit minimises ``J`` (mean over signals of the mean error in
bands, as ``compare`` reports it).  Which model to prefer is decided by the Bayesian
information criterion on the residuals in units of one instrument sigma (``z``, decimated
to one sample per ``DECORR_S`` of :mod:`~mgt_twin.diagnosis.ensemble`):
``BIC = n ln(mean z^2) + k ln(n)`` (Gaussian errors of unknown variance; ``k`` the number of
parameters moved from neutral; Schwarz 1978).  An extra effect or parameter has to earn
its place: it must lower the BIC, and -- the margins ``search.py`` measured on the shipped
bags -- lower ``J`` by more than ``MIN_REL_REDUCTION`` of the model's ``J`` and by more than
the noise floor.  Two models are *indistinguishable* when their BIC differ by less than
``AMBIGUITY_BIC`` (2: "not worth more than a bare mention", Kass & Raftery 1995).

Forward selection (greedy, up to ``MAX_EFFECTS``).  Round 1 fits every candidate alone.
If the best one earns its place and the residual is still above the noise, round 2 fits
the ``ROUND2_CANDIDATES`` next best candidates on top of it, then refits the pair jointly
(all parameters of both); round 3 likewise.  Candidates identical in the kernel (the same
``P`` row: ``efficiency_scale.compressor`` and ``compressor_deterioration.efficiency``) are
*aliases*: one hypothesis under two names, not an ambiguity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..effects.base import Effect
from .search import MIN_REL_REDUCTION, Evaluation, _cls, default_names

GRID_POINTS = 5
ZOOM_ROUNDS = 4
JOINT_ROUNDS = 2
MAX_EFFECTS = 3
ROUND2_CANDIDATES = 6
AMBIGUITY_BIC = 2.0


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
    """Schwarz's criterion on the decimated sigma-unit residuals of ``ev``."""
    z = getattr(ev, "z", None) or {}
    if not z or not math.isfinite(ev.j):
        return math.inf
    zz = np.concatenate([v[np.isfinite(v)] for v in z.values()])
    n = len(zz)
    if n == 0:
        return math.inf
    mse = max(float(np.mean(zz ** 2)), 1e-300)
    return n * math.log(mse) + k * math.log(n)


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
        """Fit ``coords`` (per model: (term index, parameter) in order) by coordinate zoom;
        models are updated in place (``ev`` the best evaluation)."""
        for m in models:
            if m.ev is None:
                m.ev = self._eval_all([m])[0]
        n_coord = max((len(c) for c in coords), default=0)
        for ci in range(n_coord):
            active = [(m, c[ci]) for m, c in zip(models, coords) if ci < len(c)]
            spacing = {}
            # grid (or, for a joint sweep, a local start spacing of range / 8)
            props: list[tuple[Model, Model]] = []
            for m, (ti, key) in active:
                lo, hi = m.terms[ti].cls.search[key]
                if full_grid:
                    xs = np.linspace(lo, hi, GRID_POINTS)
                    spacing[id(m)] = (hi - lo) / (GRID_POINTS - 1)
                else:
                    spacing[id(m)] = (hi - lo) / 8.0
                    xs = []
                for x in xs:
                    mm = m.copy()
                    mm.terms[ti].values[key] = _snap(mm.terms[ti].cls, key, x)
                    props.append((m, mm))
            self._accept(props)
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

    def _accept(self, props: list[tuple[Model, Model]]) -> None:
        if not props:
            return
        evs = self._eval_all([p for _, p in props])
        for (m, mm), ev in zip(props, evs):
            m.history.append(ev)
            if ev.j < m.ev.j:
                m.terms, m.ev = mm.terms, ev

    def fit_terms(self, fixed: list[Term], cands: list[type]) -> list[Model]:
        """Each candidate class fitted on top of ``fixed`` (held): singles, then jointly."""
        models = [Model([t.copy() for t in fixed] + [Term.neutral(c)]) for c in cands]
        # one parameter at a time (the others neutral), each as its own start model
        starts, coords = [], []
        for m in models:
            ti = len(m.terms) - 1
            for key in m.terms[ti].free():
                starts.append((m, key))
                coords.append([(ti, key)])
        singles = [Model([t.copy() for t in m.terms]) for m, _ in starts]
        self.zoom(singles, coords, ZOOM_ROUNDS)
        by_model: dict[int, list[tuple[str, Model]]] = {}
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

    def refit(self, m: Model) -> Model:
        """All parameters of every term of ``m`` jointly (one local coordinate sweep)."""
        m = m.copy()
        coords = [(ti, key) for ti, t in enumerate(m.terms) for key in t.free()]
        self.zoom([m], [coords], JOINT_ROUNDS, full_grid=False)
        return m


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


def earns_place(new: Evaluation, old: Evaluation, j_noise: float, k_new: int, k_old: int,
                full: bool = False) -> bool:
    """The penalised test of an extra effect: BIC falls, J falls by more than
    ``MIN_REL_REDUCTION`` of the model's J, and by more than the noise floor -- unless the
    new model is ``full`` (explained: at noise, every signal in band), which a weak effect
    can be with a drop below one noise floor (a 3 % flowmeter error: J 0.69 -> 0.42)."""
    drop = old.j - new.j
    return (bic(new, k_new) < bic(old, k_old) and drop > MIN_REL_REDUCTION * old.j
            and (drop > j_noise or full))


@dataclass
class Selection:
    base: Evaluation
    round1: list[Model]
    path: list[Model]                 # the accepted models, 1, 2, 3 effects
    alternatives: list[Model]         # same-size models within AMBIGUITY_BIC of the chosen one
    aliases: list[Model]
    evaluations: int


def forward_select(fitter: Fitter, names: list[str] | None, j_noise: float, at_noise: Callable[[Evaluation], bool],
                   exclude=()) -> Selection:
    """Greedy forward selection of up to ``MAX_EFFECTS`` effects (see the module docstring)."""
    names = [n for n in (names or default_names()) if n not in exclude]
    classes = [c for c in (_cls(n) for n in names) if c is not None and any(k in c.search for k in c.defaults)]
    base = fitter.base
    round1 = fitter.fit_terms([], classes)
    round1.sort(key=lambda m: m.ev.j)
    path: list[Model] = []
    current, k_cur, cur_ev = [], 0, base
    ranking = round1
    last_pool: list[Model] = []
    for step in range(MAX_EFFECTS):
        if not ranking:
            break
        best = min(ranking, key=lambda m: bic(m.ev, m.k()))
        if step > 0:
            best = fitter.refit(best)
        if not earns_place(best.ev, cur_ev, j_noise, best.k(), k_cur, at_noise(best.ev)):
            break
        path.append(best)
        last_pool = ranking
        current, k_cur, cur_ev = best.terms, best.k(), best.ev
        if at_noise(cur_ev) or step == MAX_EFFECTS - 1:
            break
        chosen = {t.name for t in current}
        nxt = [m.terms[-1].cls for m in round1 if m.terms[-1].name not in chosen][:ROUND2_CANDIDATES]
        ranking = fitter.fit_terms(current, nxt)
        ranking.sort(key=lambda m: m.ev.j)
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
    return Selection(base, round1, path, alternatives, aliases, fitter.evaluations)
