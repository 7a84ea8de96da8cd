"""Sensor-noise emulator: true plant signals -> what the bench instruments log (Table 2).

Each contract signal gets (1) the first-order lag of its declared instrument
(``instruments.<name>.tau_s``; thermocouples default to ``sensors.thermocouple_tau_s``),
discretised exactly at the 10 Hz sample rate, the same law the plant kernel applies to
the TOT the fuel controller sees, and (2) Gaussian noise with sigma =
``sensors.sigma_per_accuracy`` x the declared accuracy of the reading (% of reading + %
of full scale, with a floor: Table 2; see :class:`mgt_twin.model.config.Instrument`).

The random streams are seeded per signal (``numpy.random.SeedSequence(seed).spawn``) so
the batch path (:meth:`SensorEmulator.measure_batch`) and the streaming path used by the
ROS node (:meth:`SensorEmulator.measure`) draw the same numbers in the same order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from .config import EngineConfig
from .contract import Contract, Signal, load_contract


@dataclass
class _Channel:
    signal: Signal
    alpha: float                    # lag update factor 1 - exp(-Ts/tau) (1 = no lag)
    rng: np.random.Generator
    state: float | None = None      # lag state (SI)
    enabled: bool = True


@dataclass
class SensorEmulator:
    """Lag + noise for every measured signal of the contract."""

    cfg: EngineConfig
    seed: int = 0
    noise: bool = True
    contract: Contract = field(default_factory=load_contract)

    def __post_init__(self) -> None:
        ts = 1.0 / self.cfg["sensors.sample_rate_hz"]
        streams = np.random.SeedSequence(self.seed).spawn(len(self.contract.signals))
        self.channels: dict[str, _Channel] = {}
        for ss, (name, sig) in zip(streams, self.contract.signals.items()):
            tau = sig.tau(self.cfg)
            alpha = 1.0 - math.exp(-ts / tau) if tau > 0 else 1.0
            self.channels[name] = _Channel(sig, alpha, np.random.default_rng(ss))

    def sigma(self, name: str, value_si):
        """Noise standard deviation (SI) of a reading."""
        ch = self.channels[name]
        return self.cfg["sensors.sigma_per_accuracy"] * ch.signal.accuracy(self.cfg, value_si)

    def standard_normals(self, name: str, n: int) -> np.ndarray:
        """Draw the next ``n`` standard normals of a signal's stream (noise off: zeros)."""
        ch = self.channels[name]
        return ch.rng.standard_normal(n) if (self.noise and ch.enabled) else np.zeros(n)

    def lag_batch(self, name: str, true_si: np.ndarray) -> np.ndarray:
        """Thermocouple lag over a whole record, starting settled at the first value."""
        ch = self.channels[name]
        if ch.alpha >= 1.0:
            return np.asarray(true_si, dtype=float).copy()
        a = ch.alpha
        x0 = true_si[0] if ch.state is None else ch.state
        out, _ = lfilter([a], [1.0, -(1.0 - a)], true_si, zi=[(1.0 - a) * x0])
        return out

    def lag_chunk(self, name: str, true_si: np.ndarray, state: np.ndarray | None = None):
        """Thermocouple lag over the next chunk of a record, along its last axis (one row per
        engine when 2-D): (lagged values, the state to pass with the next chunk).  ``state``
        None: the record starts here, settled at its first value, as :meth:`lag_batch`; the
        chunks of a record lagged in turn give :meth:`lag_batch`'s result."""
        x = np.asarray(true_si, dtype=float)
        a = self.channels[name].alpha
        if a >= 1.0:
            return x.copy(), state
        zi = (1.0 - a) * x[..., :1] if state is None else state
        return lfilter([a], [1.0, -(1.0 - a)], x, axis=-1, zi=zi)

    def measure_batch(self, y: np.ndarray, eps: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Measured values (SI) of every signal from plant outputs ``y`` (n_samples, NY).

        ``eps`` may give pre-drawn standard normals for some signals (the TOT noise the
        kernel's fuel controller already saw), so the logged value is the same reading.
        """
        out = {}
        for name, ch in self.channels.items():
            true = y[:, ch.signal.column]
            lagged = self.lag_batch(name, true)
            e = eps[name] if eps and name in eps else self.standard_normals(name, len(true))
            out[name] = lagged + e * self.sigma(name, lagged)
        return out

    def measure(self, name: str, true_si: float) -> float:
        """Streaming: one sample of one signal (ROS sensor node)."""
        ch = self.channels[name]
        ch.state = true_si if ch.state is None else ch.state + ch.alpha * (true_si - ch.state)
        e = self.standard_normals(name, 1)[0]
        return float(ch.state + e * self.sigma(name, ch.state))
