"""Candidate effect sets evaluated through the ensemble kernel: one engine per setting.

:func:`mgt_twin.validation.compare.compare` runs one twin per call and estimates its
initial state anew each time (two or three settle runs of a hot start).  A diagnosis
needs hundreds of such runs on the same bag, and they differ only in the ``P.FX_*``
parameter rows.  :class:`EnsembleEvaluator` therefore

* reads the bag's inputs and estimates the initial state **once** (the baseline's
  :func:`~mgt_twin.validation.compare.initial_plant`, with the effects the twin already
  carries): a hot start reuses the baseline's recuperator wall temperature and is then
  settled per engine (each with its own effect, in the same ensemble call); a steady
  start is the direct steady solve per setting (``steady_point_ms`` ~1 ms);
* runs every plant setting of a batch as one row of ``Plant(cfg, n=K)`` -- one compiled
  ``kernel.run`` call, engines spread over the cores by ``prange`` -- in batches of at
  most ``MAX_BATCH`` engines (memory: K x samples x NY doubles);
* scores each row with the arithmetic of ``compare`` (:func:`score_signal`, thermocouple
  lag of the instrument, output-channel faults applied to the twin's output);
* needs **no run** for a setting that only adds output-channel instrument faults to an
  already simulated plant (a faulty instrument does not change the engine): the plant part
  of each setting is simulated once per distinct plant part.

Settings with an *input*-channel fault (fuel flow, inlet T/p read wrong) change the input
table, which the kernel shares across an ensemble, so they are run one engine at a time
with the corrected inputs and ``compare``'s initial-state estimate (same J as ``compare``
to the last digit, without its chunked run and report bookkeeping).

Each :class:`~mgt_twin.diagnosis.objective.Evaluation` also carries ``z``: the residuals of
every scored signal in units of one instrument sigma (``sensors.sigma_per_accuracy`` x the
band), decimated to one sample per ``DECORR_S`` -- the input of the penalised criterion of
:mod:`mgt_twin.diagnosis.selection`.
"""
from __future__ import annotations

import math

import numpy as np

from ..effects.base import Effect
from ..effects.instrument import corrected_inputs, split_faults
from ..effects.parse import config_effects
from ..io.bag import BenchRecord
from ..io.drive import WALL_TOL_K, outlet_mean, wall_thermocouples
from ..model.config import EngineConfig
from ..model.contract import load_contract
from ..model.layout import U, Y
from ..model.plant import Plant
from ..model.scenario import Scenario, initialise
from ..model.sensors import SensorEmulator
from ..model.steady import SteadyError, steady_state
from ..validation.compare import compare, initial_plant, twin_inputs
from ..validation.scoring import score_signal
from .objective import Evaluation, objective

WALL_ITERATIONS = 3   # secant steps of the per-row wall match (drive.initial_plant: 1 + 2)
MAX_BATCH = 24        # engines per kernel call (24 x 4000 samples x NY doubles ~ 50 MB)
REF_SMOOTH_S = 5.0    # s: centred mean of the reference run's residual (1/sqrt(50) of its noise left)
FLOOR_SEEDS = (9001, 9002, 9003)   # noise seeds of the measured noise floor (three draws: single draws
                                   # on bags/hot_start_heat spread by 0.04 of J, 0.423-0.462)
DECORR_S = 5.0        # s: model error is correlated over the casing/thermocouple time scales
                      # (tens of s); one residual per 5 s per signal counts as independent


def _plant_key(fx: list[Effect]) -> tuple:
    plant, _ = split_faults(fx)
    return tuple(sorted(e.spec() for e in plant))


class EnsembleEvaluator:
    """Evaluate lists of effect sets on one bag (see the module docstring)."""

    def __init__(self, rec: BenchRecord, cfg: EngineConfig, given=(), closed_loop: bool = False,
                 reference: BenchRecord | None = None, start_kind: str | None = None,
                 baseline=None) -> None:
        self.rec, self.cfg, self.closed_loop = rec, cfg, closed_loop
        self.offset: dict[str, np.ndarray] = {}
        self.extra_band: dict[str, np.ndarray] = {}
        self.envelope: dict = {}
        self.given = list(given)
        g_plant, g_faults = split_faults(self.given)
        self.g_plant = g_plant
        self.g_faults = split_faults(config_effects(cfg))[1] + g_faults
        self.rec_c = corrected_inputs(self.g_faults, rec)
        self.u, self.in_ok = twin_inputs(self.rec_c, cfg, None, closed_loop)
        pl, self.info = initial_plant(self.rec_c, cfg, self.u, g_plant)
        if start_kind == "steady" and self.info.get("kind") != "steady":
            pl, self.info = self._steady_start(g_plant)
        self.x0 = pl.x[0].copy()
        self.con = load_contract()
        self.lag = SensorEmulator(cfg, noise=False)
        self.outputs = [(n, s) for n, s in self.con.signals.items()
                        if s.role == "output" or (closed_loop and n == "fuel_mass_flow"
                                                  and self.u[:, U.FUEL_MODE].any())]
        self.sigma_per_band = float(cfg["sensors.sigma_per_accuracy"])
        fs = float(cfg["sensors.sample_rate_hz"])
        self.decim = max(1, int(round(DECORR_S * fs)))
        self.runs = 0          # twin runs (engines simulated)
        self.calls = 0         # kernel calls
        self._cache: dict[tuple, np.ndarray | None] = {}
        self._scored: dict[tuple, Evaluation] = {}
        if reference is not None:
            self.offset = self._reference_offset(reference)
        elif baseline is not None:
            self._baseline_offset(baseline)

    def _steady_start(self, effects) -> tuple[Plant, dict]:
        """The steady start of ``drive.initial_plant`` (speed and TOT averaged over its 10 s
        check window), for a reference run of a schedule that starts steady but whose noise
        draw failed the drift check (a 1 K drift of 25-sample means is a 3-sigma event of
        the TOT noise; it happened in the benchmark and put the reference on a hot start)."""
        from ..io.drive import STEADY_CHECK_S
        from ..model.plant import RPM
        rec, u0 = self.rec_c, self.u[0]
        n10 = min(rec.n, int(round(STEADY_CHECK_S / (rec.time[1] - rec.time[0]))))

        def mean(name: str) -> float:
            x = rec.signals[name][:n10]
            return float(np.mean(x[np.isfinite(x)]))
        speed = mean("shaft_speed") / RPM
        tot = mean("turbine_outlet_temperature")
        pt = steady_state(self.cfg, speed_rpm=speed, tot_ref_k=tot, t_in=u0[U.T_IN], p_in=u0[U.P_IN],
                          effects=list(effects))
        pl = Plant(self.cfg, n=1, effects=list(effects))
        pl.x[:] = pt.plant.x[0]
        return pl, {"kind": "steady", "speed_rpm": speed, "tot_k": tot}

    def _reference_offset(self, ref: BenchRecord) -> dict[str, np.ndarray]:
        """The healthy engine's own residual on this schedule: (reading - twin) of the
        reference run per output signal, smoothed over ``REF_SMOOTH_S`` (its noise averaged
        out), added to every twin output before scoring.

        Why: a calibration leaves model error -- the bench engine calibrated on a 90 s hot
        start still has J 0.7-1.0 (TOT 2 bands, P_el 1.2) on other short runs, against a noise
        floor of 0.42, so without this every healthy run is a "detection".  Gas-path
        diagnosis (ProDiMES's baseline model, GSP adaptive modelling) judges a run against
        the engine's own healthy baseline on the same schedule; this is that baseline: what
        the diagnosis then explains is the *change* since the reference run."""
        from ..errors import UserError
        from ..io.drive import _fill, _smooth
        if ref.n != self.rec.n:
            raise UserError(str(ref.source), "reference", f"a run of the same schedule ({self.rec.n} samples)",
                            f"{ref.n} samples")
        ev = EnsembleEvaluator(ref, self.cfg, self.given, self.closed_loop, start_kind=self.info.get("kind"))
        y = ev._simulate([[]])[0]
        self.runs += ev.runs
        self.calls += ev.calls
        out = {}
        if y is None:
            return out
        t = ref.time
        faults = {f.channel: f for f in self.g_faults if not f.input}
        n = max(1, int(round(REF_SMOOTH_S * float(self.cfg["sensors.sample_rate_hz"]))))
        for name, sig in self.outputs:
            twin = self.lag.lag_batch(name, y[:, sig.column])
            if name in faults:
                twin = faults[name].reading(twin, t)
            meas = ev.rec_c.signals[name]
            ok = ev.rec_c.mask[name] & np.isfinite(meas)
            if not ok.any():
                continue
            out[name] = _smooth(_fill(np.where(ok, meas - twin, 0.0), ok), n)
        return out

    def _baseline_offset(self, baseline) -> None:
        """The healthy baseline's expected residual at this run's operating condition, added
        to every twin output before scoring, and its standard deviation, which widens each
        signal's band (:mod:`mgt_twin.studies.baseline`): what the diagnosis then explains is
        what lies beyond the healthy engine's own departure from the twin, on any schedule.
        The SD enters as a band (the accuracy a band stands for is ``1 / sigma_per_accuracy``
        noise SDs).  ``envelope`` records the share of the run outside the healthy envelope."""
        y = self._simulate([[]])[0]
        if y is None:
            return
        pred = baseline.predict(self.rec_c, y, self.cfg)
        names = dict(self.outputs)
        for name, d in pred["signals"].items():
            if name not in names:
                continue
            self.offset[name] = d["offset"]
            self.extra_band[name] = d["sd"] / self.sigma_per_band
        outside = pred["outside"]
        self.envelope = {"baseline": str(baseline.path) if baseline.path else None,
                         "outside_fraction": round(float(outside.mean()), 4),
                         "outside_s": round(float(outside.sum() / float(self.cfg["sensors.sample_rate_hz"])), 1)}

    # --- one plant part per row --------------------------------------------------------
    def _initial_states(self, pl: Plant, plants: list[list[Effect]]) -> np.ndarray:
        """Initial state per row; rows whose steady start does not exist get NaN."""
        ok = np.ones(pl.n, bool)
        u0 = self.u[0].copy()
        if self.info.get("kind") == "steady":
            for k, fx in enumerate(plants):
                if not fx:
                    pl.x[k] = self.x0
                    continue
                try:
                    pt = steady_state(self.cfg, speed_rpm=self.info["speed_rpm"], tot_ref_k=self.info["tot_k"],
                                      t_in=u0[U.T_IN], p_in=u0[U.P_IN], effects=self.g_plant + fx)
                    pl.x[k] = pt.plant.x[0]
                except SteadyError:
                    ok[k] = False
                    pl.x[k] = self.x0
            return ok
        # hot start: the baseline's wall temperature, settled per row with its own effect
        rec, cfg = self.rec_c, self.cfg
        u0[U.M_F_OPEN] = self.info["fuel_kg_s"]
        sc = Scenario("bag", "initial state from the bag", float(rec.time[-1]), False,
                      {"kind": "hot", "speed_frac": self.info["speed_rpm"] / cfg["design.speed_rpm"],
                       "fuel_frac": self.info["fuel_kg_s"] / cfg["fuel_controller.fuel_nominal_kg_s"],
                       "recuperator_wall_k": float(self.info["recuperator_wall_k"])}, {}, rec.source)
        initialise(pl, sc, u0)
        self._match_walls(pl, plants, sc, u0)
        return ok

    def _match_walls(self, pl: Plant, plants: list[list[Effect]], sc: Scenario, u0: np.ndarray) -> None:
        """Per row with effects, the wall temperature that puts the row's recuperator outlets
        at the bag's first samples -- the secant of :func:`~mgt_twin.io.drive.initial_plant`,
        batched over the rows.

        Why: an effect that changes the recuperator's streams at a given wall (a cold-to-hot
        leak, fouling, a heat loss) moves the outlets the start is matched to; the
        baseline's wall then starts that twin off the bag, and the fit of the effect absorbs
        the offset (measured: the true 3 g/s leak scored J 0.68 and 11 of 13 in band with the
        baseline's wall, 0.42 and 13 of 13 with its own, as ``compare`` gives).  Rows
        without effects keep the baseline's start bit for bit."""
        cols, target = wall_thermocouples(self.rec_c)
        rows = np.array([bool(fx) for fx in plants])
        if target is None or not rows.any():
            return
        tw = np.full(pl.n, float(self.info["recuperator_wall_k"]))
        f = outlet_mean(pl, u0, cols)
        prev = None
        for _ in range(WALL_ITERATIONS):
            move = rows & np.isfinite(f) & (np.abs(target - f) >= WALL_TOL_K)
            if not move.any():
                break
            slope = np.ones(pl.n)
            if prev is not None:              # secant from the last two points, else slope 1
                dtw = tw - prev[0]
                ok = dtw != 0.0
                slope[ok] = (f[ok] - prev[1][ok]) / dtw[ok]
                slope = np.where(np.abs(slope) > 1e-3, slope, 1.0)
            prev = (tw, f)
            tw = np.where(move, tw + (target - f) / slope, tw)
            x_keep = pl.x[~rows].copy()
            initialise(pl, sc, u0, wall_k=tw)
            pl.x[~rows] = x_keep                       # the baseline rows exactly as before
            f = outlet_mean(pl, u0, cols)

    def _simulate(self, plants: list[list[Effect]]) -> list[np.ndarray | None]:
        """Outputs (n, NY) per plant part (None: no initial state), cached by spec."""
        todo = [fx for fx in plants if _plant_key(fx) not in self._cache]
        uniq: dict[tuple, list[Effect]] = {}
        for fx in todo:
            uniq.setdefault(_plant_key(fx), split_faults(fx)[0])
        items = list(uniq.items())
        for a in range(0, len(items), MAX_BATCH):
            chunk = items[a:a + MAX_BATCH]
            pl = Plant(self.cfg, n=len(chunk), effects=self.g_plant)
            for k, (_, fx) in enumerate(chunk):
                for e in fx:
                    e.apply(pl.p[k:k + 1])
            ok = self._initial_states(pl, [fx for _, fx in chunk])
            y = pl.simulate(self.u).y
            self.calls += 1
            self.runs += len(chunk)
            for k, (key, _) in enumerate(chunk):
                self._cache[key] = y[k].copy() if ok[k] and np.isfinite(y[k]).all() else None
        return [self._cache[_plant_key(fx)] for fx in plants]

    # --- scoring -------------------------------------------------------------------------
    def _score(self, y: np.ndarray, faults, key: tuple | None = None) -> Evaluation:
        """Score one run; with ``key`` the fault-free scores of that plant part are cached and
        only the channels of ``faults`` are scored again (an output fault changes one channel)."""
        if key is not None and faults:
            if key not in self._scored:
                self._scored[key] = self._score(y, [], None)
            base = self._scored[key]
            chans = {f.channel for f in faults}
            part = self._score_all(y, faults, only=chans)
            signals = {**base.signals, **part.signals}
            z = {**base.z, **part.z}
            ev = objective({"signals": signals, "overall": {"bag": str(self.rec.source)}})
            ev.z = z
            return ev
        return self._score_all(y, faults)

    def _score_all(self, y: np.ndarray, faults, only=None, rec=None, in_ok=None) -> Evaluation:
        out_faults = {f.channel: f for f in [*self.g_faults, *faults] if not f.input}
        rec = rec if rec is not None else self.rec_c
        in_ok = in_ok if in_ok is not None else self.in_ok
        t = self.rec.time
        signals, z = {}, {}
        for name, sig in self.outputs:
            if only is not None and name not in only:
                continue
            meas = rec.signals[name]
            twin = self.lag.lag_batch(name, y[:, sig.column])
            if name in out_faults:
                twin = out_faults[name].reading(twin, t)
            if name in self.offset:
                twin = twin + self.offset[name]
            ok = rec.mask[name] & in_ok & np.isfinite(meas)
            entry, ser = score_signal(sig, self.cfg, meas, twin, ok, t, self.extra_band.get(name))
            signals[name] = entry
            if ser is not None:
                zz = ser["err_pct"] / np.maximum(ser["band_pct"] * self.sigma_per_band, 1e-12)
                z[name] = zz[::self.decim]
        if only is not None:
            ev = Evaluation(None, math.nan, 0, len(signals), signals)
        else:
            ev = objective({"signals": signals, "overall": {"bag": str(self.rec.source)}})
        ev.z = z
        return ev

    def _fallback(self, fx: list[Effect]) -> Evaluation:
        """A setting with an input fault: the twin driven by the corrected inputs, its
        initial state estimated from them as ``compare`` does (one engine, one kernel call
        for the run; ``compare`` itself would add its chunked run and report bookkeeping)."""
        plant_fx, faults = split_faults(fx)
        rec_f = corrected_inputs(self.g_faults + faults, self.rec)
        u, in_ok = twin_inputs(rec_f, self.cfg, None, self.closed_loop)
        try:
            pl, _ = initial_plant(rec_f, self.cfg, u, self.g_plant + plant_fx)
        except SteadyError:
            return Evaluation(None, math.inf, 0, 0, {})
        y = pl.simulate(u).y[0]
        self.runs += 1
        self.calls += 1
        if not np.isfinite(y).all():
            return Evaluation(None, math.inf, 0, 0, {})
        return self._score_all(y, faults, rec=rec_f, in_ok=in_ok)

    def measured_floor(self, seeds=FLOOR_SEEDS) -> dict:
        """J of a *perfect* twin on this bag: the baseline twin's own run taken as the truth,
        recorded through this bag's instruments (the config's lags and noise, the bag's masks,
        the config's instrument faults), then compared with the twin as ``compare`` does it
        (inputs read from the noisy record and smoothed, initial state estimated from it).

        Why: ``objective.noise_floor`` (sqrt(2/pi) x sigma per band, 0.40) counts only the
        output noise.  The twin is driven by *measured* inputs: the noise on the fuel flow
        and inlet readings and the initial state estimated from noisy first samples move its
        TOT and P_el by more than their own noise (``bags/hot_start_clean``, the truth's own
        model: J 0.457, TOT 0.72 and P_el 0.62 bands; ``hot_start_heat`` with its true
        effect: 0.478).  A verdict threshold of 1.2 x 0.40 = 0.48 then sits inside the
        spread of a perfect twin and turns a found effect into ``partial``.  The mean J of
        ``seeds`` draws is what a perfect twin scores on *this* bag."""
        from ..effects.instrument import faulted_outputs
        y = self._simulate([[]])[0]
        if y is None:
            return {"J": math.nan, "draws": []}
        t = self.rec.time
        yf = faulted_outputs(self.g_faults, y, y[:, Y.TIME])
        js = []
        for seed in seeds:
            meas = SensorEmulator(self.cfg, seed=seed, noise=True).measure_batch(yf)
            sig, mask = {}, {}
            for name, v in meas.items():
                ok = self.rec.mask[name].copy() if name in self.rec.mask else np.ones(len(t), bool)
                sig[name] = np.where(ok, v, np.nan)
                mask[name] = ok
            syn = BenchRecord(f"{self.rec.source} (noise-floor draw {seed})", t.copy(), sig, mask,
                              dict(self.rec.commands), metadata={})
            try:
                js.append(objective(compare(syn, self.cfg, self.given, closed_loop=self.closed_loop)).j)
            except SteadyError:
                continue
            self.runs += 1
        return {"J": float(np.mean(js)) if js else math.nan, "draws": [round(j, 4) for j in js]}

    def evaluate(self, settings: list[list[Effect]]) -> list[Evaluation]:
        """One :class:`Evaluation` per effect set (on top of the given effects)."""
        settings = [list(s) for s in settings]
        has_input = [any(f.input for f in split_faults(s)[1]) for s in settings]
        direct = [s for s, inp in zip(settings, has_input) if not inp]
        ys = iter(self._simulate(direct)) if direct else iter(())
        out = []
        for s, inp in zip(settings, has_input):
            if inp:
                out.append(self._fallback(s))
                continue
            y = next(ys)
            if y is None:
                out.append(Evaluation(None, math.inf, 0, 0, {}))
                continue
            out.append(self._score(y, split_faults(s)[1], _plant_key(s)))
        return out
