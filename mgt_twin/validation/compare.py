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
* ``samples_used`` / ``samples_masked``.

Readings near zero (electrical power while the IRB motors the shaft at light-off) make
Eq. 22 meaningless; the denominator is floored at ``REL_FLOOR`` (2 %) of the signal's
largest reading, and the band uses the same denominator.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.bag import BenchRecord, read_bag
from ..model.config import EngineConfig, load_config
from ..model.contract import load_contract
from ..model.layout import NU, U, Y
from ..model.plant import RPM, Plant
from ..model.scenario import Scenario, initialise
from ..model.sensors import SensorEmulator
from .scoring import json_safe, score_signal, summarise

SMOOTH_S = {"fuel_mass_flow": 1.0, "compressor_inlet_temperature": 5.0, "compressor_inlet_pressure": 5.0}
TOT_NOISE_HP_S = 5.0      # closed loop: TOT reading noise = reading - its 5 s centred mean
INIT_FIT_S = 3.0          # t = 0 values: intercept of a line fitted to the first 3 s
STEADY_CHECK_S = 10.0     # a bag whose recuperator hot outlet drifts less than STEADY_DRIFT_K
STEADY_DRIFT_K = 1.0      # over its first 10 s starts at a steady state


def _fill(x: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Linear interpolation over masked samples (held at the ends)."""
    i = np.arange(len(x))
    if ok.all():
        return x.copy()
    return np.interp(i, i[ok], x[ok])


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples, window shrinking at the record ends."""
    if n <= 1:
        return x.copy()
    k = np.ones(n)
    num = np.convolve(x, k, mode="same")
    den = np.convolve(np.ones_like(x), k, mode="same")
    return num / den


def twin_inputs(rec: BenchRecord, cfg: EngineConfig, smooth_s: dict | None = None,
                closed_loop: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Input table (n, NU) for the twin from the bag, and a mask of samples with valid inputs.

    ``closed_loop``: the twin's fuel controller closes on the bag's ``cmd/tot_ref`` wherever
    the bag's ``cmd/fuel_closed_loop`` is true (elsewhere the measured fuel drives it);
    default: measured fuel everywhere (open loop, as the paper validates).
    """
    sm = dict(SMOOTH_S, **(smooth_s or {}))
    fs = cfg["sensors.sample_rate_hz"]
    u = np.zeros((rec.n, NU))
    ok_all = np.ones(rec.n, bool)
    mode = (rec.commands["fuel_closed_loop"] > 0.5) if closed_loop else np.zeros(rec.n, bool)
    for name, col in (("fuel_mass_flow", U.M_F_OPEN), ("compressor_inlet_temperature", U.T_IN),
                      ("compressor_inlet_pressure", U.P_IN)):
        ok = rec.mask[name]
        ok_all &= (ok | mode) if name == "fuel_mass_flow" else ok
        if not ok.any():          # (closed loop: a bag without any fuel reading still runs)
            u[:, col] = 0.0
            continue
        u[:, col] = _smooth(_fill(rec.signals[name], ok), int(round(sm[name] * fs)))
    u[:, U.N_REF_RPM] = rec.commands["n_ref_rpm"]
    u[:, U.TOT_REF] = rec.commands["tot_ref_k"]
    u[:, U.FUEL_MODE] = mode.astype(float)
    u[:, U.P_AMB] = cfg["ambient.p_pa"]
    if closed_loop and mode.any():
        # the bench's controller acted on the bench's noisy TOT reading: give the twin's
        # controller the same noise (the reading minus its 5 s centred mean), else the
        # bench's fuel jitter (its PI answering thermocouple noise) counts as model error
        name = "turbine_outlet_temperature"
        x = _fill(rec.signals[name], rec.mask[name])
        u[:, U.TOT_NOISE] = np.where(mode, x - _smooth(x, int(round(TOT_NOISE_HP_S * fs))), 0.0)
    return u, ok_all


def _head_mean(rec: BenchRecord, name: str, seconds: float = INIT_FIT_S) -> float:
    """Value of a measured signal at t = 0: intercept of a line fitted to its first ``seconds``."""
    dt = float(rec.time[1] - rec.time[0]) if rec.n > 1 else 1.0
    n = max(2, int(round(seconds / dt)))
    x, t = rec.signals[name][:n], rec.time[:n]
    ok = np.isfinite(x)
    if ok.sum() < 3:                           # masked start: first valid samples, averaged
        x = rec.signals[name][np.isfinite(rec.signals[name])][:n]
        return float(np.mean(x)) if len(x) else float("nan")
    slope, icpt = np.polyfit(t[ok], x[ok], 1)
    return float(icpt)


def initial_plant(rec: BenchRecord, cfg: EngineConfig, u: np.ndarray, effects=()) -> tuple[Plant, dict]:
    """A twin put at the bag's first samples (see the module docstring); returns (plant, info)."""
    present = [n for n in WALL_SIGNALS if rec.mask[n].any()]
    speed_rpm = (_head_mean(rec, "shaft_speed") / RPM if rec.mask["shaft_speed"].any()
                 else float(rec.commands["n_ref_rpm"][0]))
    m_f = _head_mean(rec, "fuel_mass_flow")
    if present:
        target = float(np.mean([_head_mean(rec, n) for n in present]))
    elif rec.mask["turbine_outlet_temperature"].any():
        target = _head_mean(rec, "turbine_outlet_temperature") - WALL_BELOW_TOT_K
    else:
        target = cfg["fuel_controller.tot_ref_design_k"] - WALL_BELOW_TOT_K
    u0 = u[0].copy()
    u0[U.M_F_OPEN] = m_f

    def settled(t_wall: float) -> tuple[Plant, float]:
        sc = Scenario("bag", "initial state from the bag", float(rec.time[-1]), False,
                      {"kind": "hot", "speed_frac": speed_rpm / cfg["design.speed_rpm"],
                       "fuel_frac": m_f / cfg["fuel_controller.fuel_nominal_kg_s"],
                       "recuperator_wall_k": float(t_wall)}, {}, rec.source)
        pl = Plant(cfg, n=1, effects=list(effects))
        initialise(pl, sc, u0)
        probe = Plant.__new__(Plant)
        probe.__dict__.update(pl.__dict__)
        probe.x = pl.x.copy()
        y = probe.simulate(u0[None, :]).y[0, 0]
        cols = [{"recuperator_cold_outlet_temperature": Y.T3, "recuperator_hot_outlet_temperature": Y.T6}[n]
                for n in present]
        return pl, float(np.mean([y[c] for c in cols])) if cols else target

    n10 = min(rec.n, int(round(STEADY_CHECK_S / (rec.time[1] - rec.time[0]))))
    drift = next((n for n in ("recuperator_hot_outlet_temperature", "turbine_outlet_temperature",
                              "recuperator_cold_outlet_temperature") if rec.mask[n].any()), None)
    t6 = rec.signals[drift][:n10] if drift else np.zeros(0)
    t6 = t6[np.isfinite(t6)]
    if len(t6) > 10 and abs(np.mean(t6[-len(t6) // 4:]) - np.mean(t6[:len(t6) // 4])) < STEADY_DRIFT_K:
        # the bag starts at a steady state: solve it at the speed and TOT averaged over the
        # steady check window (a 10 s mean: a quarter of the variance of a 3 s intercept)
        from ..model.steady import steady_state

        def steady_mean(name: str) -> float:
            x = rec.signals[name][:n10]
            return float(np.mean(x[np.isfinite(x)]))
        speed_rpm = steady_mean("shaft_speed") / RPM if rec.mask["shaft_speed"].any() else speed_rpm
        if rec.mask["turbine_outlet_temperature"].any():
            tot = steady_mean("turbine_outlet_temperature")
            pt = steady_state(cfg, speed_rpm=speed_rpm, tot_ref_k=tot, t_in=u0[U.T_IN], p_in=u0[U.P_IN],
                              effects=list(effects))
        else:        # no TOT thermocouple: the steady state of the measured fuel flow
            tot = None
            pt = steady_state(cfg, speed_rpm=speed_rpm, m_f=steady_mean("fuel_mass_flow"), t_in=u0[U.T_IN],
                              p_in=u0[U.P_IN], effects=list(effects))
        pl = Plant(cfg, n=1, effects=list(effects))
        pl.x[:] = pt.plant.x[0]
        return pl, {"kind": "steady", "speed_rpm": speed_rpm, "tot_k": tot}
    tw0 = target
    pl, f0 = settled(tw0)
    info = {"kind": "hot", "speed_rpm": speed_rpm, "fuel_kg_s": m_f, "recuperator_wall_first_guess_k": tw0}
    tw1 = tw0 + (target - f0)
    for _ in range(2):
        if abs(target - f0) < 0.05:
            break
        pl1, f1 = settled(tw1)
        slope = (f1 - f0) / (tw1 - tw0) if tw1 != tw0 else 1.0
        tw0, f0, pl = tw1, f1, pl1
        tw1 = tw0 + (target - f0) / (slope if abs(slope) > 1e-3 else 1.0)
    info["recuperator_wall_k"] = tw0
    info["recuperator_mean_mismatch_k"] = target - f0
    return pl, info


WALL_SIGNALS = ("recuperator_cold_outlet_temperature", "recuperator_hot_outlet_temperature")
WALL_BELOW_TOT_K = 30.0   # no recuperator thermocouple: wall start guess this far below the TOT (then the secant)
SIM_CHUNK_S = 20.0        # the twin is simulated in chunks of 20 s (progress; same result as one call)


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
    adv = prog.stage("initial state")
    u, in_ok = twin_inputs(rec, cfg, smooth_s, closed_loop)
    plant, info = initial_plant(rec, cfg, u, effects)
    adv(1.0)
    adv = prog.stage("simulating")
    fs = cfg["sensors.sample_rate_hz"]
    chunk = max(1, int(round(SIM_CHUNK_S * fs)))
    y = np.empty((rec.n, plant.simulate(u[:0]).y.shape[2]))
    status = 0
    for a in range(0, rec.n, chunk):
        r = plant.simulate(u[a:a + chunk], t0=a / fs)
        y[a:a + chunk] = r.y[0]
        status |= int(r.status[0])
        adv(min(a + chunk, rec.n) / rec.n)
    adv = prog.stage("scoring")
    lag = SensorEmulator(cfg, noise=False)
    t = rec.time
    signals: dict[str, dict] = {}
    series: dict[str, dict] = {}
    outputs = [(n, s) for n, s in con.signals.items()
               if s.role == "output" or (closed_loop and n == "fuel_mass_flow" and u[:, U.FUEL_MODE].any())]
    for i, (name, sig) in enumerate(outputs):
        meas_si = rec.signals[name]
        twin_si = lag.lag_batch(name, y[:, sig.column])
        ok = rec.mask[name] & in_ok & np.isfinite(meas_si)
        entry, ser = score_signal(sig, cfg, meas_si, twin_si, ok, t)
        signals[name] = entry
        if return_series and ser is not None:
            series[name] = ser
        adv((i + 1) / len(outputs))
    overall = {
        "bag": str(bag_path),
        **summarise(signals, rec, in_ok),
        "gaps": rec.gaps,
        "signals_missing": [n for n in rec.missing if n in con.signals],
        "effects": [e.spec() if hasattr(e, "spec") else repr(e) for e in effects],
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
