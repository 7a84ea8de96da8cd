"""Instrument faults: what a bench instrument reads, wrong, for any contract channel.

The five forms (``FORMS``), all in the channel's wire unit (degC, Pa, kg/s, W, rad/s;
``msg_defs/topics.yaml`` via :func:`mgt_twin.model.contract.load_contract`):

* ``bias``  -- reading = true + offset (a zero error: a cold junction, a transducer offset);
* ``scale`` -- reading = factor x true (a gain / calibration-factor error: the classic
  flowmeter K-factor error);
* ``lag``   -- reading = first-order lag of the true value, time constant tau (a thermocouple
  in a thick well, a clogged pressure line), on top of the modelled thermocouple lag;
* ``shift`` -- reading(t) = true(t - delay) (a DAQ channel logged late, a buffered channel);
* ``drift`` -- reading = true + rate x t (an aging transducer, a thermocouple going off).

A fault is named ``CHANNEL.FORM`` (``fuel_mass_flow.scale:factor=0.97``) and travels through
the same ``--effect`` option, ``effects:`` config section and diagnosis as the plant
effects, but it does not touch the plant: ``apply(p)`` writes nothing.

Where it acts: for an *output* channel the fault is applied to the twin's output as the
instrument would see it (:meth:`InstrumentFault.reading`; no re-run -- the diagnosis
rescores one twin run).  For an *input* channel (role ``input`` or ``boundary``: fuel
flow, compressor inlet temperature and pressure) the bag's reading drives the twin, so the
twin is re-run with the corrected input (:meth:`InstrumentFault.true_from_reading`).  The
synthetic bench (:mod:`mgt_twin.io.synthetic_bench`) applies the fault to the true signal
before the sensor emulator's thermocouple lag and noise (all five forms are linear and
commute with the lag).  Not modelled: a fault on the TOT thermocouple does not reach the
fuel controller of the synthetic bench.
"""
from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from scipy.signal import lfilter

from ..errors import UserError
from .base import Effect

FORMS = ("bias", "scale", "lag", "shift", "drift")


class InstrumentFault(Effect):
    """One fault form on one contract channel (subclassed per channel by :func:`fault_class`)."""

    kind = "instrument"
    form: ClassVar[str] = ""
    channel: ClassVar[str] = ""
    key: ClassVar[str] = ""

    def apply(self, p: np.ndarray) -> None:
        """An instrument fault does not change the plant."""

    @property
    def value(self) -> float:
        return self.params[self.key]

    # --- the forms --------------------------------------------------------------------
    def _forward(self, w: np.ndarray, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _inverse(self, w: np.ndarray, t: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _sig(self):
        from ..model.contract import load_contract
        return load_contract().signals[self.channel]

    def reading(self, true_si: np.ndarray, t: np.ndarray) -> np.ndarray:
        """What the faulty instrument reads (SI) for the signal ``true_si`` sampled at ``t``."""
        sig = self._sig()
        return sig.to_si(self._forward(sig.from_si(np.asarray(true_si, float)), np.asarray(t, float)))

    def true_from_reading(self, reading_si: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The true signal behind a faulty reading (SI): the corrected input of the twin."""
        sig = self._sig()
        return sig.to_si(self._inverse(sig.from_si(np.asarray(reading_si, float)), np.asarray(t, float)))


class _Bias(InstrumentFault):
    form = "bias"
    key = "offset"
    physics = "reading = true + offset (zero error)"

    def _forward(self, w, t):
        return w + self.value

    def _inverse(self, w, t):
        return w - self.value


class _Scale(InstrumentFault):
    form = "scale"
    key = "factor"
    physics = "reading = factor x true (gain / calibration-factor error)"

    def _forward(self, w, t):
        return w * self.value

    def _inverse(self, w, t):
        return w / self.value


def _lag(w: np.ndarray, t: np.ndarray, tau: float) -> np.ndarray:
    if tau <= 0.0 or len(w) < 2:
        return w.copy()
    a = 1.0 - math.exp(-(t[1] - t[0]) / tau)
    out, _ = lfilter([a], [1.0, -(1.0 - a)], w, zi=[(1.0 - a) * w[0]])
    return out


class _Lag(InstrumentFault):
    form = "lag"
    key = "tau_s"
    physics = "reading = first-order lag of the true value (slow sensor), time constant tau"

    def _forward(self, w, t):
        return _lag(w, t, self.value)

    def _inverse(self, w, t):
        # true = reading + tau d(reading)/dt, the derivative of the reading smoothed over
        # ~tau/2 first (the plain inverse filter multiplies the noise by 1/(1 - exp(-Ts/tau)))
        tau = self.value
        if tau <= 0.0 or len(w) < 3:
            return w.copy()
        dt = t[1] - t[0]
        n = max(1, int(round(0.5 * tau / dt)))
        k = np.ones(n) / n
        ws = np.convolve(np.pad(w, (n, n), mode="edge"), k, mode="same")[n:-n]
        return w + tau * np.gradient(ws, dt)


class _Shift(InstrumentFault):
    form = "shift"
    key = "delay_s"
    physics = "reading(t) = true(t - delay) (channel logged late; negative: early)"

    def _forward(self, w, t):
        return np.interp(t - self.value, t, w)

    def _inverse(self, w, t):
        return np.interp(t + self.value, t, w)


class _Drift(InstrumentFault):
    form = "drift"
    key = "rate_per_h"
    physics = "reading = true + rate x t (linear drift from the start of the record)"

    def _forward(self, w, t):
        return w + self.value * (t - t[0]) / 3600.0

    def _inverse(self, w, t):
        return w - self.value * (t - t[0]) / 3600.0


_FORM_CLASSES = {c.form: c for c in (_Bias, _Scale, _Lag, _Shift, _Drift)}
_CACHE: dict[str, type[InstrumentFault]] = {}


def _ranges(sig, cfg) -> dict:
    """Bounds, search ranges and their justification per form for one channel.

    The absolute ranges scale with the channel's instrument accuracy at its design reading
    (``band``): a bias or a drift beyond ten bands would be caught by the daily zero check
    and is not a subtle fault; a gain error beyond 10 % by any energy balance at
    commissioning; a lag beyond 20 s is a broken sensor; a DAQ shift beyond 5 s
    (50 samples) by looking at any step.
    """
    band = _design_band(sig, cfg)
    return {
        "bias": ((-100 * band, 100 * band), (-10 * band, 10 * band),
                 "+-10 instrument bands at the design reading: larger offsets fail the daily zero check", sig.unit),
        "scale": ((0.5, 1.5), (0.9, 1.1), "+-10 % gain: a larger error fails the energy balance at "
                  "commissioning", "-"),
        "lag": ((0.0, 120.0), (0.0, 20.0), "0-20 s: a sensor slower than that is broken, not drifting", "s"),
        "shift": ((-60.0, 60.0), (-5.0, 5.0), "+-5 s (50 samples at 10 Hz): a larger offset shows on any step", "s"),
        "drift": ((-1000 * band, 1000 * band), (-20 * band, 20 * band),
                  "+-20 bands per hour: a run of minutes then drifts by at most a few bands", sig.unit + "/h"),
    }


def _design_band(sig, cfg) -> float:
    """Instrument accuracy (wire unit) at the channel's value at the design point."""
    from ..model.layout import Y
    design = {Y.T1: cfg["ambient.t_k"], Y.P1: cfg["ambient.p_pa"], Y.M_F: cfg["fuel_controller.fuel_nominal_kg_s"],
              Y.M_AIR: cfg["design.exhaust_flow_kg_s"], Y.P_EL: cfg["design.p_el_w"],
              Y.OMEGA: cfg["design.speed_rpm"] * 2 * math.pi / 60.0, Y.T5: cfg["fuel_controller.tot_ref_design_k"]}
    v = design.get(sig.column)
    if v is None:         # other temperatures and pressures: a mid-cycle value of their kind
        v = 700.0 if sig.unit == "degC" else 2.5 * cfg["ambient.p_pa"]
    return float(sig.accuracy(cfg, v))


def _default_config():
    """The shipped config, read once (the ranges scale with its instrument bands; reading the
    YAML per fault class cost 0.27 s each, 18 s of a full-library diagnose under load)."""
    global _DEFAULT_CFG
    if _DEFAULT_CFG is None:
        from ..model.config import load_config
        _DEFAULT_CFG = load_config()
    return _DEFAULT_CFG


_DEFAULT_CFG = None


def fault_class(name: str) -> type[InstrumentFault] | None:
    """The fault class of ``CHANNEL.FORM`` (None if the name is not one)."""
    if name in _CACHE:
        return _CACHE[name]
    channel, dot, form = name.rpartition(".")
    if not dot or form not in _FORM_CLASSES:
        return None
    from ..model.contract import load_contract
    con = load_contract()
    if channel not in con.signals:
        return None
    sig = con.signals[channel]
    base = _FORM_CLASSES[form]
    bounds, search, why, unit = _ranges(sig, _default_config())[form]
    neutral = 1.0 if form == "scale" else 0.0
    cls = type(f"Fault_{channel}_{form}", (base,), {
        "name": name, "channel": channel, "defaults": {base.key: neutral}, "neutral": {base.key: neutral},
        "bounds": {base.key: bounds}, "search": {base.key: search}, "why_range": {base.key: why},
        "units": {base.key: unit}, "acts_on": f"{channel} reading ({sig.role})",
        "input": sig.role in ("input", "boundary")})
    _CACHE[name] = cls
    return cls


def fault_names(roles=("output", "input", "boundary"), forms=FORMS) -> list[str]:
    """Every ``CHANNEL.FORM`` for the contract channels of the given roles."""
    from ..model.contract import load_contract
    return [f"{n}.{f}" for n, s in load_contract().signals.items() if s.role in roles for f in forms]


def split_faults(effects) -> tuple[list, list[InstrumentFault]]:
    """(plant effects, instrument faults) of a mixed list."""
    effects = list(effects)
    return ([e for e in effects if not isinstance(e, InstrumentFault)],
            [e for e in effects if isinstance(e, InstrumentFault)])


def faulted_outputs(faults, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Copy of plant outputs ``y`` (n, NY) with the faulty channels as their instruments see them
    (synthetic bench: the sensor emulator then adds the thermocouple lag and noise)."""
    if not faults:
        return y
    y = y.copy()
    for f in faults:
        col = f._sig().column
        y[:, col] = f.reading(y[:, col], t)
    return y


def corrected_inputs(faults, rec):
    """A bench record whose input readings are corrected for the given input faults (the
    twin then runs with the true inputs); the record itself is not changed."""
    inp = [f for f in faults if f.input]
    if not inp:
        return rec
    import copy
    out = copy.copy(rec)
    out.signals = dict(rec.signals)
    for f in inp:
        x = out.signals[f.channel]
        ok = np.isfinite(x)
        fixed = np.full_like(x, np.nan)
        if ok.any():
            i = np.arange(len(x))
            filled = np.interp(i, i[ok], x[ok])
            fixed = np.where(ok, f.true_from_reading(filled, rec.time), np.nan)
        out.signals[f.channel] = fixed
    return out


def describe_forms() -> list[dict]:
    """The five forms for ``mgt-twin effects``."""
    return [{"name": f"CHANNEL.{form}", "kind": "instrument", "form": form,
             "parameters": [{"name": c.key, "neutral": 1.0 if form == "scale" else 0.0}],
             "physics": c.physics,
             "acts_on": "any contract channel (msg_defs/topics.yaml); output channels: on the twin's output, "
                        "no re-run; input channels (fuel flow, inlet T and p): the twin re-runs with the "
                        "corrected input"} for form, c in _FORM_CLASSES.items()]


def check_name(name: str) -> None:
    if fault_class(name) is None:
        raise UserError("--effect", "name", "CHANNEL.FORM with a contract channel and FORM one of "
                        + "|".join(FORMS), name)
