"""Drive the twin with a bench bag's inputs and score it against the bag's measurements.

Like the paper's validation: the twin gets N_ref through its IRB, the *measured* fuel
flow in open loop, and the measured compressor inlet temperature and pressure as
boundary conditions (discharge pressure: ``ambient.p_pa`` of the config, the bench does
not log it).  Boundary/fuel channels are averaged with a centred moving window before
they drive the twin (``smooth_s``: 1 s for fuel, 5 s for inlet T/p) -- instrument noise
is not physics, and unaveraged inlet-temperature noise alone would move the compressor
operating point by more than the 0.2 % pressure band.  Masked input samples are
interpolated linearly; the outputs during such samples are masked too.

Optionally (``closed_loop=True``, CLI ``--closed-loop``) the twin's fuel controller closes
on the bag's TOT_ref wherever the bag's ``cmd/fuel_closed_loop`` is true, like the bench
did; its controller is then fed the bench's TOT reading noise (reading minus its 5 s
centred mean), and the fuel mass flow is scored as an output as well.

Initial state: a hot start as in :func:`mgt_twin.model.scenario.initialise` at the bag's
first samples.  "The value at t = 0" of a measured signal is the intercept of a
straight line fitted to its first ``INIT_FIT_S`` (3 s) -- a plain average would be
biased by the start of a ramp (a 1 s mean of a hot start's speed reads ~200 rpm high
and starts the twin visibly off the bench) and a single sample carries its full noise.
Speed and fuel = those t = 0 values of measured shaft speed and fuel flow; recuperator
wall temperature: start at the mean of the t = 0 values of the cold- and hot-outlet
readings (with the wall held, the paper-form recuperator delivers both outlets at the
wall temperature in a settled hot start), then up to two secant steps on T_wall so that
the twin's settled mean of the two outlet temperatures equals the measured one.  A bag
whose recuperator hot outlet drifts less than 1 K over its first 10 s starts at a
steady state instead: :func:`mgt_twin.model.steady.steady_state` at the measured speed and TOT
(means over those first 10 s) and the inlet conditions (all thermal states, casings and
recuperator wall, in equilibrium).

Scores per contract output signal (role ``output``), on the wire unit (degC for
temperatures, as the Table 2 classes are stated), on the twin output seen through the
same thermocouple lag as the instrument (no noise):

* ``mean_rel_error_pct`` / ``max_rel_error_pct``: paper Eq. 22, 100 |y_twin - y_meas| / |y_meas|;
* ``bias``: mean(y_twin - y_meas) in the wire unit, ``bias_pct`` relative;
* ``nrmse``: RMS error / (max - min) of the measurement;
* ``uncertainty_pct``: mean over the samples of the Table 2 accuracy of the reading, in %;
* ``within_uncertainty``: mean_rel_error_pct <= uncertainty_pct;
* ``failing_windows``: [t_start, t_end] (first and last failing sample) where |error|
  exceeds the sample's accuracy at every sample and t_end - t_start >= ``FAIL_WINDOW_S``
  (2 s); ``failing_time_s`` the sum of t_end - t_start;
* ``samples_used`` / ``samples_masked``;
* ``samples_merged`` / ``duplicates_dropped``: bag messages averaged into one sample
  period, identical copies left out (:func:`mgt_twin.io.bag.read_bag`); ``overall.resampling``
  has the totals and the method, ``overall.bag_integrity`` the CRCs checked.

Readings near zero (electrical power while the IRB motors the shaft at light-off) make
Eq. 22 meaningless; the denominator is floored at ``REL_FLOOR`` (2 %) of the signal's
largest reading, and the band uses the same denominator.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.bag import BenchRecord, read_bag
from ..io.drive import (  # noqa: F401 - re-exported: compare's bench model, used by diagnose and replay
    INIT_FIT_S,
    SMOOTH_S,
    STEADY_CHECK_S,
    STEADY_DRIFT_K,
    TOT_NOISE_HP_S,
    WALL_BELOW_TOT_K,
    WALL_SIGNALS,
    _fill,
    _head_mean,
    _smooth,
    initial_plant,
    twin_inputs,
)
from ..model.config import EngineConfig, load_config
from ..model.contract import load_contract
from ..model.layout import U
from ..model.sensors import SensorEmulator
from .scoring import json_safe, score_signal, summarise

SIM_CHUNK_S = 20.0        # the twin is simulated in chunks of 20 s (progress; same result as one call)


def _simulate(plant, u: np.ndarray, n: int, fs: float, adv) -> tuple[np.ndarray, int]:
    """The twin over the whole record, ``SIM_CHUNK_S`` at a time (the progress bar moves):
    its outputs (n x Y) and the OR of its status bits."""
    chunk = max(1, int(round(SIM_CHUNK_S * fs)))
    y = np.empty((n, plant.simulate(u[:0]).y.shape[2]))
    status = 0
    for a in range(0, n, chunk):
        r = plant.simulate(u[a:a + chunk], t0=a / fs)
        y[a:a + chunk] = r.y[0]
        status |= int(r.status[0])
        adv(min(a + chunk, n) / n)
    return y, status


def _score_outputs(outputs, rec: BenchRecord, cfg: EngineConfig, y: np.ndarray, in_ok: np.ndarray, out_faults: dict,
                   return_series: bool, adv) -> tuple[dict, dict]:
    """Each output signal scored (:func:`score_signal`): the twin's output as its instrument
    reads it (lag, an output fault) against the measurement; (entries, series)."""
    lag = SensorEmulator(cfg, noise=False)
    t = rec.time
    signals: dict[str, dict] = {}
    series: dict[str, dict] = {}
    for i, (name, sig) in enumerate(outputs):
        meas_si = rec.signals[name]
        twin_si = lag.lag_batch(name, y[:, sig.column])
        if name in out_faults:
            twin_si = out_faults[name].reading(twin_si, t)
        ok = rec.mask[name] & in_ok & np.isfinite(meas_si)
        entry, ser = score_signal(sig, cfg, meas_si, twin_si, ok, t)
        rs = rec.resampling.get("topics", {}).get(sig.topic, {})
        entry["samples_merged"] = int(rs.get("samples_merged", 0))          # messages averaged into a period
        entry["duplicates_dropped"] = int(rs.get("duplicates_dropped", 0))  # identical copies left out
        signals[name] = entry
        if return_series and ser is not None:
            series[name] = ser
        adv((i + 1) / len(outputs))
    return signals, series


def compare(bag: str | Path | BenchRecord, cfg: EngineConfig | None = None, effects=(), *,
            allow_nan: bool = False, smooth_s: dict | None = None, return_series: bool = False,
            progress=None, closed_loop: bool = False) -> dict:
    """Score the twin (with ``effects``) against a bench bag; JSON-ready dict.

    ``bag``: a bag directory, a bare ``.mcap`` or an already read :class:`BenchRecord`
    (to compare one recording with several twins without reading it again).
    ``return_series``: add ``"_series"`` (numpy arrays per signal, for
    :func:`mgt_twin.validation.report.write_report`; not JSON).  ``progress``: a
    :class:`~mgt_twin.validation.progress.Progress` (stderr bar) or None.
    ``closed_loop``: fuel from the twin's own TOT controller where the bag says closed
    loop (see :func:`twin_inputs`); the fuel mass flow is then scored as an output too.
    """
    from .progress import Progress
    prog = progress if progress is not None else Progress(enabled=False)
    cfg = cfg if cfg is not None else load_config()
    effects = list(effects)
    con = load_contract()
    if isinstance(bag, BenchRecord):
        rec = bag
    else:
        rec = read_bag(bag, cfg, allow_nan=allow_nan, progress=prog.stage("reading bag"))
    bag_path = rec.source
    # instrument faults (mgt_twin.effects.instrument): input readings corrected before they
    # drive the twin, output faults applied to the twin's output as the instrument sees it
    from ..effects.instrument import corrected_inputs, split_faults
    listed = list(effects)
    from ..effects.parse import config_effects
    effects, faults = split_faults(effects)
    faults = split_faults(config_effects(cfg))[1] + faults       # the config's faults too (Plant applies its plant effects)
    rec = corrected_inputs(faults, rec)
    out_faults = {f.channel: f for f in faults if not f.input}
    adv = prog.stage("initial state")
    u, in_ok = twin_inputs(rec, cfg, smooth_s, closed_loop)
    plant, info = initial_plant(rec, cfg, u, effects)
    adv(1.0)
    y, status = _simulate(plant, u, rec.n, cfg["sensors.sample_rate_hz"], prog.stage("simulating"))
    outputs = [(n, s) for n, s in con.signals.items()
               if s.role == "output" or (closed_loop and n == "fuel_mass_flow" and u[:, U.FUEL_MODE].any())]
    signals, series = _score_outputs(outputs, rec, cfg, y, in_ok, out_faults, return_series, prog.stage("scoring"))
    t = rec.time
    overall = {
        "bag": str(bag_path),
        **summarise(signals, rec, in_ok),
        "gaps": rec.gaps,
        "resampling": {k: v for k, v in rec.resampling.items() if k != "topics"},
        "bag_integrity": rec.integrity,
        "signals_missing": [n for n in rec.missing if n in con.signals],
        "effects": [e.spec() if hasattr(e, "spec") else repr(e) for e in listed],
        "fuel": ("closed loop on cmd/tot_ref where cmd/fuel_closed_loop, measured elsewhere" if closed_loop
                 else "measured (open loop)"),
        "initial_state": json_safe(info),
        "bag_metadata": rec.metadata,
        "twin_status_bits": int(status),
    }
    out = {"signals": signals, "overall": overall}
    if return_series:
        out["_series"] = {"time": t, **series}
    return out
