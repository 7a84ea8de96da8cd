"""The truth engine's bench instruments: instrument faults and seeded Gaussian noise.

Order (per channel, on the 10 Hz samples of a :class:`~mgt_truth.simulate.Run`):
true gas value -> thermocouple lag (in the ODE, ``model.py``: flow-dependent first-order
lag, 1.5 s at design flow) -> instrument faults (``CHANNEL.FORM``) -> noise.

Noise: white Gaussian, sigma = ``SIGMA_PER_ACCURACY`` (0.5: the accuracy class read as a
2-sigma bound) x the instrument accuracy at the reading (paper, Table 2):

=======================  =================================================================
temperatures (class 2)   max(2.5 K, 0.75 % of |t| in degC)  (IEC 60584 type K class 2)
TOT (class 1)            max(1.5 K, 0.4 % of |t| in degC)   (type K class 1)
pressures                0.2 % of the reading
shaft speed              0.5 % of the reading
fuel mass flow           1.5 % of the reading
air mass flow            3 % of the reading (Bosch HFM 5)
electrical power         1 % of the reading (not in Table 2; an IRB power measurement)
=======================  =================================================================

Seeding: ``numpy.random.SeedSequence(seed).spawn(16)``, one child per contract channel in
``SIGNALS`` order, so a seed gives the same noise (and the same bag) every time, and a
fault on one channel does not change the noise of another.

Instrument faults act in the channel's wire unit (degC for temperatures; the contract's
conversion) from their onset ``t_on_s``: bias (+ offset), scale (x factor), lag (an extra
first-order lag from the onset, exact for a signal linear between samples), shift
(reading(t) = true(t - delay)), drift (+ rate x hours since the onset).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter, lfilter_zi

from mgt_twin.model.contract import load_contract

SIGMA_PER_ACCURACY = 0.5
TEMPERATURES = ("compressor_inlet_temperature", "compressor_outlet_temperature", "recuperator_cold_outlet_temperature",
                "turbine_inlet_temperature", "recuperator_hot_outlet_temperature")
# relative accuracy of the reading (Table 2) for the channels that are not thermocouples
RELATIVE = {"compressor_inlet_pressure": 0.002, "compressor_outlet_pressure": 0.002,
            "recuperator_cold_outlet_pressure": 0.002, "turbine_inlet_pressure": 0.002,
            "turbine_outlet_pressure": 0.002, "recuperator_hot_outlet_pressure": 0.002,
            "shaft_speed": 0.005, "fuel_mass_flow": 0.015, "air_mass_flow": 0.03, "electrical_power": 0.01}


def accuracy(name: str, reading_si: np.ndarray) -> np.ndarray:
    """Instrument accuracy (SI, same unit as the reading; K for temperatures) of channel ``name``."""
    x = np.asarray(reading_si, float)
    if name == "turbine_outlet_temperature":
        return np.maximum(1.5, 0.004 * np.abs(x - 273.15))
    if name in TEMPERATURES:
        return np.maximum(2.5, 0.0075 * np.abs(x - 273.15))
    return RELATIVE[name] * np.abs(x)


def _first_order_lag(w: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """First-order lag (time constant ``tau``, s) of samples ``w`` taken every ``dt`` s, starting at
    rest on w[0]; exact for an input linear between samples (first-order-hold discretisation):
    y[k+1] = a y[k] + (1 - c) u[k+1] + (c - a) u[k], a = exp(-dt/tau), c = (tau/dt)(1 - a)."""
    if tau <= 0.0 or w.size < 2:
        return w.copy()
    a = math.exp(-dt / tau)
    c = (tau / dt) * (1.0 - a)
    b, den = [1.0 - c, c - a], [1.0, -a]
    y, _ = lfilter(b, den, w, zi=lfilter_zi(b, den) * w[0])
    return y


def apply_fault(fault, t: np.ndarray, reading_si: np.ndarray) -> np.ndarray:
    """The reading (SI) of a channel with the instrument fault ``fault`` from its onset on."""
    sig = load_contract().signals[fault.channel]
    w = np.asarray(sig.from_si(np.asarray(reading_si, float)), float).copy()
    on = t >= fault.t_on_s - 1e-9
    if not on.any():
        return np.asarray(reading_si, float).copy()
    v = next(iter(fault.params.values()))
    k0 = int(np.argmax(on))
    if fault.form == "bias":
        w[on] += v
    elif fault.form == "scale":
        w[on] *= v
    elif fault.form == "drift":
        w[on] += v * (t[on] - fault.t_on_s) / 3600.0
    elif fault.form == "lag":
        dt = float(t[1] - t[0]) if t.size > 1 else 0.1
        w[k0:] = _first_order_lag(w[k0:], dt, v)
    elif fault.form == "shift":
        w[on] = np.interp(t[on] - v, t, w)
    return np.asarray(sig.to_si(w), float)


def measure(run, seed: int = 0, noise: bool = True) -> dict:
    """Every contract signal as the bench logs it (SI): readings, instrument faults, noise."""
    from .simulate import SIGNALS
    out = {k: np.asarray(run.readings[k], float).copy() for k in SIGNALS}
    for f in run.faults:
        if f.kind == "instrument":
            out[f.channel] = apply_fault(f, run.t, out[f.channel])
    if not noise:
        return out
    children = np.random.SeedSequence(int(seed)).spawn(len(SIGNALS))
    for name, ss in zip(SIGNALS, children):
        eps = np.random.default_rng(ss).standard_normal(out[name].size)
        out[name] = out[name] + SIGMA_PER_ACCURACY * accuracy(name, out[name]) * eps
    return out
