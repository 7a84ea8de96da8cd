"""A streaming health tracker: which effect the bench departs from the twin by, and how much,
estimated as the run goes.

**Choice: a bank of models and recursive least squares with exponential forgetting.**  Each
candidate (an effect of the library at a small strength ``delta``, or an instrument fault
of an output channel) has one engine of the ensemble kernel running beside the twin from
the same initial state (:class:`~mgt_twin.validation.stream.StreamingTwin` ``bank``), so its
sensitivity ``g = (y_candidate - y_twin) / delta`` (an instrument fault's is analytic: the
reading for a scale, 1 for a bias) is the full nonlinear model's, through the
whole history of the run -- thermal lags included -- at the cost of one engine-step per
candidate and step (16 engines at 10 Hz is a few hundred microseconds a second).  Against
the residual ``r = measured - twin`` (both in each reading's band, the instrument's Table 2
accuracy), each candidate's strength ``theta`` is the scalar
least-squares fit with forgetting factor ``lambda = exp(-1 / (TAU_S fs))``, per sample::

    I = lambda I + sum g^2,    b = lambda b + sum g r,    R = lambda R + sum r^2
    theta = b / I,    explained = b^2 / I / (R - sigma^2 N),    sd = s sqrt(K_CORR / I)

(``g`` per unit of the candidate's parameter, so ``theta`` is its departure from neutral;
``explained`` the share of the residual's sum of squares beyond the instruments' noise --
``N`` readings of ``sigma`` bands each -- that the candidate explains alone)
where ``s`` is the residual's standard deviation after the fit (at least the instrument noise,
``sensors.sigma_per_accuracy`` bands) and ``K_CORR`` the samples per independent one (10 Hz
samples of thermocouples and a closed loop are correlated over about a second).  Why not an
extended Kalman filter over all strengths jointly: with sixteen candidates and two dozen
readings the joint problem is ill-conditioned (several effects move the same readings), and a
bank of one-parameter fits ranks hypotheses the way a user reads them -- "this one alone
explains 80 % of what the twin misses" -- with a forgetting time that lets an effect that
starts part-way take over within a couple of minutes.  Why not plain RLS on linear
sensitivities: an effect on a heat path shows through lags of tens of seconds, which only the
model's own response carries.

**Verdict.**  From ``settle_s`` on, the candidate that explains most of the residual is named
when it explains at least ``EXPLAINED_MIN`` of it, its strength is ``K_SIGMA`` standard
deviations from neutral and at least what is worth naming (a tenth of the effect's moderate
strength, 0.5 % or 2 K of an instrument: the twin's own start-up error on a clean hot start
fits a few percent of a heat path's moderate strength at many sigma, a strength no one
would act on); the time it was first named is kept.

References
----------
.. [1] Kobayashi, T. and Simon, D. L., "Evaluation of an Enhanced Bank of Kalman Filters for
   In-Flight Aircraft Engine Sensor Fault Diagnostics", NASA/TM-2004-213203.
.. [2] Ljung, L., *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999,
   ch. 11 (recursive least squares with forgetting).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..effects import REGISTRY
from ..model.config import EngineConfig
from ..model.contract import load_contract
from ..validation.scoring import REL_FLOOR

TAU_S = 120.0          # s of bench time: the forgetting time constant
K_CORR = 10.0          # 10 Hz samples per independent one (EFFECTIVE_RATE_HZ = 1 of the calibration)
K_SIGMA = 4.0          # a named effect is this many standard deviations from neutral ...
EXPLAINED_MIN = 0.5    # ... and alone explains at least half the residual's sum of squares
DELTA_OF_MODERATE = 0.5  # the bank runs each effect at half its moderate strength (near-linear)
INSTRUMENT_DELTA = {"scale": 0.01, "bias": 1.0}      # 1 % of reading; 1 K / 1 unit
LEAST_OF_MODERATE = 0.1  # an effect is named from a tenth of its moderate strength on ...
INSTRUMENT_LEAST = {"scale": 0.005, "bias": 2.0}     # ... an instrument from 0.5 % of reading, 2 K
REFINE_MIN_CHANGE = 0.02  # a secant step is taken when the estimate moved 2 % from the bank's strength


@dataclass(frozen=True)
class Candidate:
    """One hypothesis: ``name`` (an effect, or ``<signal>.scale`` / ``.bias``), its parameter
    ``key``, ``neutral`` value and the ``delta`` the bank runs it at; ``row`` its bank row
    (plant effects) or ``signal`` (an instrument fault of that output channel)."""

    name: str
    key: str
    neutral: float
    delta: float
    kind: str
    row: int | None = None
    signal: str | None = None
    least: float = 0.0            # the least departure from neutral worth naming (parameter unit)


def library(cfg: EngineConfig) -> tuple[list[Candidate], list]:
    """The candidates the tracker weighs by default and the bank's effects (one per plant
    candidate): every diagnosis candidate of the effect library on its first parameter at
    half its moderate strength, and a scale fault (pressures, flows, power, speed) or a bias
    (temperatures) of each output channel."""
    cands, bank = [], []
    for name, cls in REGISTRY.items():
        if not cls.diagnosis_candidate or not cls.moderate:
            continue
        key = next(iter(cls.defaults))
        if key not in cls.moderate:
            continue
        neutral = float(cls.neutral.get(key, cls.defaults[key]))
        value = neutral + DELTA_OF_MODERATE * (float(cls.moderate[key]) - neutral)
        others = {k: float(cls.neutral.get(k, cls.defaults[k])) for k in cls.defaults if k != key}
        bank.append(cls(**{key: value, **others}))
        cands.append(Candidate(name, key, neutral, value - neutral, "plant", row=len(bank) - 1,
                               least=LEAST_OF_MODERATE * abs(float(cls.moderate[key]) - neutral)))
    for name, sig in load_contract().signals.items():
        if sig.role != "output":
            continue
        form = "bias" if sig.unit == "degC" else "scale"
        key, neutral = ("offset", 0.0) if form == "bias" else ("factor", 1.0)
        cands.append(Candidate(f"{name}.{form}", key, neutral, INSTRUMENT_DELTA[form], "instrument", signal=name,
                               least=INSTRUMENT_LEAST[form]))
    return cands, bank


class HealthTracker:
    """Recursive least squares with forgetting over a bank of models (module docstring)."""

    def __init__(self, cfg: EngineConfig, candidates: list[Candidate], *, tau_s: float = TAU_S,
                 settle_s: float = 60.0) -> None:
        self.cfg, self.cands = cfg, list(candidates)
        self.con = load_contract()
        self.fs = float(cfg["sensors.sample_rate_hz"])
        self.lam = math.exp(-1.0 / (tau_s * self.fs))
        self.settle_s = settle_s
        self.sigma = float(cfg["sensors.sigma_per_accuracy"])
        self.outputs = [n for n, s in self.con.signals.items() if s.role == "output"]
        c = len(self.cands)
        self.info, self.cross, self.contrib = np.zeros(c), np.zeros(c), np.zeros((c, len(self.outputs)))
        self.rss = self.count = 0.0
        self.peak = np.zeros(len(self.outputs))
        self.t_s = 0.0
        self.named: dict | None = None

    def _bands(self, j: int, m: np.ndarray, y: np.ndarray, peak: np.ndarray | float) -> np.ndarray:
        """The band of each reading of output ``j``, floored as compare floors it: at REL_FLOOR
        of the largest reading so far (a power near zero at light-off has a band near zero)."""
        sig = self.con.signals[self.outputs[j]]
        ok = np.isfinite(m)
        if sig.unit == "degC":
            return np.maximum(sig.accuracy(self.cfg, np.where(ok, m, y)), 1e-12)
        ref = np.maximum(np.abs(sig.from_si(np.where(ok, m, y))), REL_FLOOR * peak)
        return np.maximum(sig.accuracy(self.cfg, sig.to_si(ref)), 1e-12)

    def update(self, t_s: np.ndarray, meas: dict, twin: dict, bank: dict) -> dict | None:
        """Take samples at bench times ``t_s`` (s): ``meas`` / ``twin`` per output signal (SI,
        NaN where not measured), ``bank`` per signal (bank rows x samples, SI).  Returns the
        verdict when an effect is first named, else None."""
        n = len(t_s)
        if n == 0:
            return None
        w = self.lam ** np.arange(n - 1, -1, -1)                 # newest sample weighs 1
        decay = self.lam ** n
        r = np.zeros((len(self.outputs), n))
        g = np.zeros((len(self.cands), len(self.outputs), n))
        for j, name in enumerate(self.outputs):
            sig = self.con.signals[name]
            m, y = meas[name], twin[name]
            ok = np.isfinite(m)
            peak = np.maximum(self.peak[j], np.maximum.accumulate(np.abs(sig.from_si(np.where(ok, m, y)))))
            self.peak[j] = float(peak[-1])
            band = self._bands(j, m, y, peak)
            r[j] = np.where(ok, (m - y) / band, 0.0)
            for i, c in enumerate(self.cands):
                if c.kind == "plant":                       # per unit of the parameter
                    d = (bank[name][c.row] - y) / c.delta
                elif c.signal == name:                      # d(reading)/d(factor) = reading; /d(offset) = 1
                    d = y if c.key == "factor" else np.ones(n)
                else:
                    continue
                g[i, j] = np.where(ok, d / band, 0.0)
        self.info = decay * self.info + np.einsum("csn,n->c", g * g, w)
        cross_sig = np.einsum("csn,sn,n->cs", g, r, w)
        self.contrib = decay * self.contrib + cross_sig
        self.cross = self.contrib.sum(axis=1)
        self.rss = decay * self.rss + float(np.einsum("sn,n->", r * r, w))
        self.count = decay * self.count + float(w.sum()) * len(self.outputs)
        self.t_s = float(t_s[-1])
        return self._verdict()

    def refine(self, st, meas: dict, twin: dict, min_change: float = REFINE_MIN_CHANGE) -> bool:
        """One secant step of the best plant candidate: its bank row is run again from the
        start at the current estimate (:meth:`StreamingTwin.rebank`), so its sensitivity is
        the secant through the estimate, and its sums are recomputed over the history with
        the forgetting weights.  ``meas`` / ``twin``: every output over the samples stepped
        so far (SI).  Returns whether it moved (by more than ``min_change`` of its strength)."""
        est = [e for e in self.estimates() if e["kind"] == "plant"]
        if not est:
            return False
        e = est[0]
        i = next(k for k, c in enumerate(self.cands) if c.name == e["name"])
        c = self.cands[i]
        cls = REGISTRY[c.name]
        lo, hi = cls.bounds.get(c.key, (-math.inf, math.inf))
        value = float(np.clip(e["value"], lo, hi))
        if abs(value - c.neutral) < 1e-12 or abs(value - (c.neutral + c.delta)) <= min_change * abs(c.delta):
            return False
        others = {k: float(cls.neutral.get(k, cls.defaults[k])) for k in cls.defaults if k != c.key}
        readings = st.rebank(c.row, cls(**{c.key: value, **others}))
        c = Candidate(c.name, c.key, c.neutral, value - c.neutral, c.kind, c.row, c.signal, c.least)
        self.cands[i] = c
        n = st.done
        w = self.lam ** np.arange(n - 1, -1, -1)
        info, contrib = 0.0, np.zeros(len(self.outputs))
        for j, name in enumerate(self.outputs):
            m, y = meas[name][:n], twin[name][:n]
            ok = np.isfinite(m)
            sig = self.con.signals[name]
            peak = np.maximum.accumulate(np.abs(sig.from_si(np.where(ok, m, y))))
            band = self._bands(j, m, y, peak)
            g = np.where(ok, (readings[name][:n] - y) / c.delta / band, 0.0)
            r = np.where(ok, (m - y) / band, 0.0)
            info += float(np.sum(w * g * g))
            contrib[j] = float(np.sum(w * g * r))
        self.info[i], self.contrib[i], self.cross[i] = info, contrib, contrib.sum()
        return True

    def estimates(self) -> list[dict]:
        """Every candidate's estimate, best explanation first: ``name``, ``parameter``,
        ``value`` and ``sd`` (in the parameter's unit), ``neutral``, ``explained`` (the share
        of the residual's sum of squares beyond the noise it explains alone), ``z``
        (|value - neutral| / sd)."""
        out = []
        for i, c in enumerate(self.cands):
            info = self.info[i]
            if info <= 0.0:
                continue
            theta = self.cross[i] / info
            resid = max(self.rss - self.cross[i] ** 2 / info, 0.0)
            s2 = max(self.sigma ** 2, resid / max(self.count, 1.0))
            sd = math.sqrt(s2 * K_CORR / info)
            # the share of the residual beyond the instruments' noise it explains alone
            excess = self.rss - self.sigma ** 2 * self.count
            explained = min(1.0, self.cross[i] ** 2 / info / excess) if excess > 0 else 0.0
            out.append({"name": c.name, "kind": c.kind, "parameter": c.key, "neutral": c.neutral,
                        "value": float(c.neutral + theta), "sd": float(sd),
                        "explained": float(explained), "z": float(abs(theta) / sd) if sd > 0 else 0.0,
                        "worth_naming": bool(abs(theta) >= c.least),
                        "signal": self.outputs[int(np.argmax(np.abs(self.contrib[i])))]})
        return sorted(out, key=lambda e: -e["explained"])

    def _verdict(self) -> dict | None:
        if self.named is not None or self.t_s < self.settle_s:
            return None
        est = self.estimates()
        if not est:
            return None
        best = est[0]
        if best["explained"] >= EXPLAINED_MIN and best["z"] >= K_SIGMA and best["worth_naming"]:
            self.named = {"t_s": round(self.t_s, 2), "name": best["name"], "kind": "tracker",
                          "signal": best["signal"], "value": best["value"], "sd": best["sd"]}
            return self.named
        return None
