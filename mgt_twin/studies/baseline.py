"""The healthy baseline: what the calibrated twin still misses on the healthy engine, learned
as a smooth map of where the engine runs.

Calibration (:mod:`mgt_twin.studies.calibration`) fits a handful of numbers; what it cannot
remove is model-form error -- a recuperator of another construction, maps that are not the
twin's, heat paths it does not have -- and that error depends on the operating condition:
on a real engine the pressures are 0.5 % off at part speed and in band at full speed, the
recuperator outlets drift while the core heats.  A diagnosis that took that residual for a
fault would flag every healthy run of a schedule the calibration did not see.  Gas-path
practice judges a run against the engine's own healthy baseline (ProDiMES's baseline model,
GSP's adaptive modelling); this module learns that baseline from healthy runs of any
schedules, so it can be applied to a run of another one.

**Target.** Per output signal, the residual ``(measured - twin) / band`` of the calibrated
twin on each healthy run (the twin's output through the instrument's lag; ``band`` the
instrument's accuracy of the reading, Table 2), smoothed over ``SMOOTH_S`` (the measurement
noise averaged out; what is left is model error) and taken every ``DECIMATE_S`` (model error
is correlated over the casing and thermocouple time scales, tens of seconds).

**Operating condition** (:data:`FEATURES`): corrected speed N / (N_design sqrt(theta)),
corrected fuel flow m_f / (m_f,nominal delta sqrt(theta)) (theta = T1 / T_ref, delta =
p1 / p_ref: the similarity parameters of the gas path), the inlet temperature itself (heat
soak and generator heat that similarity does not scale) and the thermal state: the twin's
recuperator wall rate dT_w/dt (Eq. 16), zero at rest, large while the core heats or cools.

**Model.** A Gaussian process per signal (scikit-learn ``GaussianProcessRegressor``;
constant x anisotropic RBF + white noise, hyperparameters by maximum marginal likelihood on
standardised features).  Why a GP rather than a regularised low-order regression: its
predictive standard deviation grows where the healthy runs never took the engine, which is
exactly what the diagnosis must know -- far from the healthy envelope the learned residual
reverts to its mean and its uncertainty to the prior's, so the bands there widen instead of
trusting an extrapolated polynomial.

**Envelope.** The GP is trusted where it interpolates: inside the convex hull of the healthy
runs' operating conditions (features in units of ``ENVELOPE_SCALE``; a feature the healthy
runs do not vary is a slab ``ENVELOPE_SCALE`` wide around what they saw), or within
``ENVELOPE_SCALE`` of a healthy sample.  Holds are clusters, so the hull is what makes a hold
between two healthy holds (85 % and 75 % speed around a run at 80 %) interpolation rather
than "far from every sample".  Beyond it ``outside the healthy envelope`` is reported and the
SD is at least the RMS of the healthy runs' residual, since the fitted length scales make
the GP over-confident far away.  A few hundred points per signal keep the exact GP cheap
(``MAX_POINTS``).

**Use.** :meth:`HealthyBaseline.predict` gives, for any run, each signal's expected healthy
residual (SI, added to the twin before scoring, as a same-schedule reference run's residual
is) and its standard deviation (SI, which widens that signal's band: the diagnosis then
explains only what is beyond the healthy engine's own departure from the twin).

References
----------
.. [1] Simon, D. L. et al., "A Benchmarking Technique for Engine Gas Path Diagnostics" (ProDiMES),
   NASA/TM-2008-215307.
.. [2] Rasmussen, C. E. and Williams, C. K. I., *Gaussian Processes for Machine Learning*,
   MIT Press, 2006, ch. 2 and 5.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..io.bag import BenchRecord
from ..io.drive import _fill, _smooth
from ..model.config import EngineConfig
from ..model.contract import load_contract
from ..model.layout import Y
from ..model.plant import RPM
from ..model.sensors import SensorEmulator

SCHEMA = "mgt_twin/healthy-baseline/1"
FEATURES = ("corrected_speed", "corrected_fuel", "inlet_temperature_k", "wall_rate_k_s")
SMOOTH_S = 5.0          # s: centred mean of the residual (noise of 50 samples averaged: 1/7 of a band)
DECIMATE_S = 5.0        # s: one training point per signal every 5 s
SKIP_START_S = 20.0     # s: the first seconds carry the initial-state estimate's own error
MAX_POINTS = 400        # training points per signal (evenly thinned beyond): the exact GP stays < 1 s
PREDICT_EVERY_S = 1.0   # s: predictions at this spacing, linear in between
LENGTH_SCALE_MIN = 0.3  # standardised feature units: the baseline is a smooth map, not a fit to single holds
WINSOR_QUANTILE = 0.9   # targets beyond this quantile of |residual| are clipped to it (:func:`_winsorise`)
GP_MAXITER = 60         # L-BFGS-B iterations of the hyperparameter fit
# what "near" means per feature (their units): a run closer than this to a healthy sample in
# every feature together (normalised distance <= 1) is inside the healthy envelope
ENVELOPE_SCALE = np.array([0.05, 0.10, 10.0, 0.5])
# the least spread a feature is standardised by: a feature the healthy runs do not vary
# (every run at one ambient) is not blown up into a spurious direction
FEATURE_SCALE_FLOOR = 0.5 * ENVELOPE_SCALE


def features(rec: BenchRecord, y: np.ndarray, cfg: EngineConfig) -> np.ndarray:
    """The operating condition (n, len(FEATURES)) of each sample of ``rec``; ``y`` is the
    twin's output on the run (its wall rate is the thermal state)."""
    fs = float(cfg["sensors.sample_rate_hz"])
    n_s = max(1, int(round(SMOOTH_S * fs)))

    def reading(name: str, fallback: np.ndarray) -> np.ndarray:
        x = rec.signals.get(name)
        if x is None:
            return fallback
        ok = rec.mask[name] & np.isfinite(x)
        return _smooth(_fill(np.where(ok, x, 0.0), ok), n_s) if ok.any() else fallback

    t1 = reading("compressor_inlet_temperature", y[:, Y.T1])
    p1 = reading("compressor_inlet_pressure", y[:, Y.P1])
    omega = reading("shaft_speed", y[:, Y.OMEGA])
    m_f = reading("fuel_mass_flow", y[:, Y.M_F])
    theta = t1 / cfg["reference.t_ref_k"]
    delta = p1 / cfg["reference.p_ref_pa"]
    n_corr = omega / (cfg["design.speed_rpm"] * RPM) / np.sqrt(theta)
    f_corr = m_f / cfg["fuel_controller.fuel_nominal_kg_s"] / (delta * np.sqrt(theta))
    wall = _smooth(y[:, Y.DTW], n_s)
    return np.column_stack([n_corr, f_corr, t1, wall])


def _bands(rec: BenchRecord, cfg: EngineConfig, name: str, twin: np.ndarray) -> np.ndarray:
    sig = load_contract().signals[name]
    meas = rec.signals[name]
    return sig.accuracy(cfg, np.where(np.isfinite(meas), meas, twin))


def residuals(rec: BenchRecord, y: np.ndarray, cfg: EngineConfig) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per output signal of the bag: (smoothed residual in bands, usable mask)."""
    con = load_contract()
    lag = SensorEmulator(cfg, noise=False)
    n_s = max(1, int(round(SMOOTH_S * float(cfg["sensors.sample_rate_hz"]))))
    out = {}
    for name, sig in con.signals.items():
        if sig.role != "output" or name not in rec.signals:
            continue
        meas = rec.signals[name]
        ok = rec.mask[name] & np.isfinite(meas)
        if ok.sum() < n_s:
            continue
        twin = lag.lag_batch(name, y[:, sig.column])
        band = _bands(rec, cfg, name, twin)
        r = np.where(ok, (meas - twin) / band, 0.0)
        out[name] = (_smooth(_fill(r, ok), n_s), ok)
    return out


def _kernel(n_features: int):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    return (ConstantKernel(1.0, (1e-4, 1e3)) * RBF(np.ones(n_features), (LENGTH_SCALE_MIN, 100.0))
            + WhiteKernel(0.05, (1e-6, 10.0)))


def _lbfgs(obj_func, initial_theta, bounds):
    """The marginal-likelihood maximiser: scipy's L-BFGS-B, as scikit-learn's default, with
    at most ``GP_MAXITER`` iterations (the likelihood is flat near its optimum; the
    hyperparameters need not be exact to a digit)."""
    from scipy.optimize import minimize
    res = minimize(obj_func, initial_theta, method="L-BFGS-B", jac=True, bounds=bounds,
                   options={"maxiter": GP_MAXITER})
    return res.x, res.fun


def _gp(theta: np.ndarray | None, x: np.ndarray, y: np.ndarray):
    """A GP on (x, y); ``theta`` (log hyperparameters) fixed, or fitted when None."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    k = _kernel(x.shape[1])
    if theta is not None:
        k = k.clone_with_theta(np.asarray(theta, float))
    gp = GaussianProcessRegressor(k, normalize_y=True, optimizer=None if theta is not None else _lbfgs,
                                  random_state=0)
    with warnings.catch_warnings():
        # a length scale at its upper bound is an answer (the residual does not vary along
        # that feature), not a failure
        warnings.simplefilter("ignore", ConvergenceWarning)
        return gp.fit(x, y)


@dataclass
class SignalBaseline:
    """One signal's learned residual: training targets (bands) and fitted hyperparameters."""

    y: np.ndarray
    theta: np.ndarray
    rms: float                  # RMS of the training targets (bands): how large the model error is
    _gp: object = field(default=None, repr=False, compare=False)


@dataclass
class HealthyBaseline:
    """The learned healthy residual of every output signal (see the module docstring)."""

    x_mean: np.ndarray
    x_std: np.ndarray
    x: np.ndarray                      # standardised training features (n, F)
    signals: dict[str, SignalBaseline]
    runs: list[dict]
    path: Path | None = None
    _hull: object = field(default=None, repr=False, compare=False)

    # --- prediction --------------------------------------------------------------------
    def _model(self, name: str):
        s = self.signals[name]
        if s._gp is None:
            s._gp = _gp(s.theta, self.x, s.y)
        return s._gp

    def _standardise(self, f: np.ndarray) -> np.ndarray:
        return (f - self.x_mean) / self.x_std

    def outside(self, xq: np.ndarray) -> np.ndarray:
        """True where the standardised condition ``xq`` is beyond the healthy envelope: neither
        inside the hull of the healthy conditions (:meth:`_in_hull`) nor within
        ``ENVELOPE_SCALE`` (a normalised distance of 1) of a healthy training point."""
        scale = ENVELOPE_SCALE / self.x_std
        far = np.empty(len(xq), bool)
        for a in range(0, len(xq), 2048):
            d2 = (((xq[a:a + 2048, None, :] - self.x[None, :, :]) / scale) ** 2).sum(axis=2)
            far[a:a + 2048] = d2.min(axis=1) > 1.0
        return far & ~self._in_hull(xq)

    def _in_hull(self, xq: np.ndarray) -> np.ndarray:
        """Inside the convex hull of the training conditions (scipy's Delaunay triangulation,
        in units of ``ENVELOPE_SCALE``) over the features the healthy runs vary by more than
        one such unit; within one unit of their range in each feature they do not vary."""
        from scipy.spatial import Delaunay, QhullError
        unit = ENVELOPE_SCALE / self.x_std
        x, q = self.x / unit, xq / unit
        lo, hi = x.min(axis=0), x.max(axis=0)
        vary = hi - lo > 1.0
        inside = np.all((q[:, ~vary] >= lo[~vary] - 1.0) & (q[:, ~vary] <= hi[~vary] + 1.0), axis=1)
        if not vary.any():
            return inside
        xs = x[:, vary]
        if vary.sum() == 1:
            return inside & (q[:, vary][:, 0] >= xs.min()) & (q[:, vary][:, 0] <= xs.max())
        if self._hull is None:
            try:
                self._hull = Delaunay(xs, qhull_options="QJ")
            except QhullError:          # fewer distinct conditions than dimensions: no interior
                self._hull = False
        if self._hull is False:
            return np.zeros(len(xq), bool)
        return inside & (self._hull.find_simplex(q[:, vary]) >= 0)

    def predict(self, rec: BenchRecord, y: np.ndarray, cfg: EngineConfig) -> dict:
        """The healthy residual at the run's operating condition (``y``: the twin's output on
        the run): ``signals[name]`` with ``offset`` (SI, measured - twin) and ``sd`` (SI: its
        standard deviation, latent and scatter) per sample, for each learned signal present
        in ``rec``; ``outside`` (bool per sample) beyond the healthy envelope."""
        f = features(rec, y, cfg)
        n = rec.n
        fs = float(cfg["sensors.sample_rate_hz"])
        step = max(1, int(round(PREDICT_EVERY_S * fs)))
        idx = np.unique(np.append(np.arange(0, n, step), n - 1))
        xq = self._standardise(f[idx])
        lag = SensorEmulator(cfg, noise=False)
        con = load_contract()
        i = np.arange(n)
        far = self.outside(xq)
        signals = {}
        for name in self.signals:
            if name not in rec.signals:
                continue
            mu, sd = self._model(name).predict(xq, return_std=True)
            # beyond the envelope the GP's mean is an extrapolation its own SD under-states
            # (length scales fitted on the healthy runs): there the SD is at least the model
            # error's whole spread on the healthy runs, so noise alone is not a detection
            sd = np.where(far, np.maximum(sd, self.signals[name].rms), sd)
            twin = lag.lag_batch(name, y[:, con.signals[name].column])
            band = _bands(rec, cfg, name, twin)
            signals[name] = {"offset": np.interp(i, idx, mu) * band, "sd": np.interp(i, idx, sd) * band}
        return {"signals": signals, "outside": np.interp(i, idx, far.astype(float)) > 0.5}

    # --- storage ----------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"schema": SCHEMA, "features": list(FEATURES),
                "smooth_s": SMOOTH_S, "decimate_s": DECIMATE_S,
                "x_mean": self.x_mean.tolist(), "x_std": self.x_std.tolist(), "x": self.x.tolist(),
                "runs": self.runs,
                "signals": {n: {"y": s.y.tolist(), "theta": s.theta.tolist(), "rms_band": s.rms}
                            for n, s in self.signals.items()}}

    def write(self, path: str | Path, option: str = "--out") -> Path:
        from ..atomic import write_text
        write_text(path, json.dumps(self.to_dict()) + "\n", option=option)
        return Path(path)

    @classmethod
    def load(cls, path: str | Path, where: str = "healthy_baseline.file") -> "HealthyBaseline":
        """Read a baseline file; a missing or malformed one is a one-line ConfigError."""
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(path, where, "a healthy-baseline JSON file written by mgt-twin calibrate",
                              type(exc).__name__) from None
        if not isinstance(doc, dict) or doc.get("schema") != SCHEMA or list(doc.get("features", [])) != list(FEATURES):
            raise ConfigError(path, "schema", f"{SCHEMA} with features {', '.join(FEATURES)}",
                              doc.get("schema") if isinstance(doc, dict) else type(doc).__name__)
        try:
            x = np.asarray(doc["x"], float)
            sig = {n: SignalBaseline(np.asarray(d["y"], float), np.asarray(d["theta"], float), float(d["rms_band"]))
                   for n, d in doc["signals"].items()}
            b = cls(np.asarray(doc["x_mean"], float), np.asarray(doc["x_std"], float), x, sig, list(doc["runs"]), path)
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(path, "signals", "x, x_mean, x_std and per signal y, theta, rms_band",
                              str(exc)) from None
        n_pts = x.shape[0]
        bad = [n for n, s in sig.items() if s.y.shape != (n_pts,) or s.theta.shape != (len(FEATURES) + 2,)]
        if x.ndim != 2 or x.shape[1] != len(FEATURES) or bad or not np.isfinite(x).all():
            raise ConfigError(path, f"signals.{bad[0]}" if bad else "x",
                              f"{n_pts} training points of {len(FEATURES)} features", "other shapes")
        return b


def _winsorise(y: np.ndarray) -> np.ndarray:
    """The targets with their largest ``1 - WINSOR_QUANTILE`` clipped to that quantile of |y|:
    the few samples no smooth map of the operating condition can explain (a reading taken
    across a step, a power near zero whose band is near zero) would otherwise set the GP's
    amplitude and shortest length scale for the whole envelope."""
    cap = float(np.quantile(np.abs(y), WINSOR_QUANTILE)) if len(y) else 0.0
    return np.clip(y, -cap, cap) if cap > 0.0 else y


def _thin(idx: np.ndarray, n_max: int) -> np.ndarray:
    if len(idx) <= n_max:
        return idx
    return idx[np.round(np.linspace(0, len(idx) - 1, n_max)).astype(int)]


def learn(records: list[BenchRecord], outputs: list[np.ndarray], cfg: EngineConfig,
          hyper: "HealthyBaseline | None" = None) -> HealthyBaseline:
    """Fit the baseline from healthy runs ``records`` and the calibrated twin's outputs on
    each (``outputs[k]``: (n_k, NY)).  Each run contributes points in proportion to its
    length, thinned evenly to ``MAX_POINTS`` in all.  ``hyper``: take the hyperparameters
    of this baseline instead of fitting them (the leave-one-run-out refits)."""
    fs = float(cfg["sensors.sample_rate_hz"])
    step = max(1, int(round(DECIMATE_S * fs)))
    skip = int(round(SKIP_START_S * fs))
    feats, targets, runs = [], [], []
    names: list[str] | None = None
    for rec, y in zip(records, outputs):
        res = residuals(rec, y, cfg)
        f = features(rec, y, cfg)
        keep = np.arange(min(skip, rec.n - 1), rec.n, step)
        names = sorted(res) if names is None else [n for n in names if n in res]
        feats.append(f[keep])
        targets.append({n: res[n] for n in res})
        runs.append({"bag": str(rec.source), "samples": int(rec.n), "points": int(len(keep)),
                     "_keep": keep})
    names = names or []
    x = np.vstack(feats)
    okf = np.isfinite(x).all(axis=1)
    cols = {n: np.concatenate([targets[k][n][0][r["_keep"]] for k, r in enumerate(runs)]) for n in names}
    used = {n: np.concatenate([targets[k][n][1][r["_keep"]] for k, r in enumerate(runs)]) for n in names}
    good = okf & np.all([used[n] for n in names], axis=0) if names else okf
    pts = _thin(np.flatnonzero(good), MAX_POINTS)
    x_mean = x[pts].mean(axis=0)
    x_std = np.maximum(x[pts].std(axis=0), FEATURE_SCALE_FLOOR)
    xs = (x[pts] - x_mean) / x_std
    signals = {}
    for n in names:
        yv = _winsorise(cols[n][pts])
        gp = _gp(hyper.signals[n].theta if hyper is not None and n in hyper.signals else None, xs, yv)
        signals[n] = SignalBaseline(yv, np.asarray(gp.kernel_.theta), float(np.sqrt(np.mean(yv ** 2))), gp)
    for r in runs:
        r.pop("_keep")
    return HealthyBaseline(x_mean, x_std, xs, signals, runs)
