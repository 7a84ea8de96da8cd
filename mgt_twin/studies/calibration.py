"""Calibrate the twin to the user's engine from its own bags (``mgt-twin calibrate BAG ...``).

Gas-path practice (adaptive modelling in GSP, GasTurb's test analysis, GPA) first adapts
the model to a reference run of the engine and only then diagnoses later runs against
that baseline; Table 1 fixes a handful of numbers at one point, a real engine differs in
maps, losses, heat paths and time constants.  This module fits those numbers.

**What is fitted** is declared in the config's ``calibration:`` section, one entry per
parameter: ``target`` (a config key), ``kind`` (``scale``: the value is the config value
times theta, prior 1; ``value``: theta is the config value itself), ``lower``/``upper``
bounds of theta, ``prior`` (also the initial value), ``excited_by`` (``level``: any run;
``speed_range``: needs runs at several speeds; ``transient``: needs a transient) and a
``note`` of one line of physics.

**Model of the data.** The bag's inputs drive the twin as in ``compare`` (measured fuel
open loop, measured inlet T and p, N_ref through the IRB; initial state from the bag's
first samples, :func:`mgt_twin.io.drive.initial_plant`); the twin's outputs go
through each instrument's lag.  Residuals: (twin - measured) / accuracy of the reading,
i.e. in units of each sensor's *declared band* (``instruments:``; % of reading + % of full
scale), for every present output sample -- so a signal with a wide band at part load is
weighted less there, exactly as the band says it should be.  Robust loss ``soft_l1``
(f_scale 1 band): a dropout spike or a transient the twin cannot follow does not drag the
fit.  A weak Gaussian prior (one band unit per prior half-width) keeps directions the data
do not see at their prior instead of letting them wander.

**Jacobian.** Forward differences from ONE ensemble call of the kernel: a Plant with one
engine per perturbed parameter, every engine starting from the same initial state (its
parameter row differs).  Every shipped parameter is a per-engine column of the kernel's
parameter array (flow, pressure-ratio and efficiency scalers of the maps, the compressor
speed-line corrections and the UA flow exponent through the ``P.CAL_*`` channels, UA,
losses, conductances, capacities, bearing loss; the thermocouple lag is applied outside
the kernel), so they all share that call.  A parameter that changes a map table itself
(a map file, the turbine's pressure ratio: the table is shared by an ensemble) would need
its own one-engine call.

**Identifiability.** From the Jacobian at the prior and at the solution, in units of each
parameter's prior half-width: information F = J^T J / s^2 (s: residual RMS, at least the
instrument noise sigma), posterior covariance C = (F + I)^-1.  The ratio of posterior to
prior standard deviation says how much the data determined a parameter; >= ``RHO_FREE``
at the prior means "not determined": it stays at its prior, is named, and the reason is
given from its ``excited_by`` and the run (e.g. a run at one speed carries no speed-line
information).  Reported: value, standard error (from C), correlation matrix.

**Confounded, not unseen.**  A parameter the run does excite -- alone it would be
determined (``1 / sqrt(F_kk + 1)`` < ``RHO_FREE``), every signal is present and its
``excited_by`` condition holds -- but cannot separate from others is *fitted* under its
prior, not pinned (``confounded`` in the result, with the parameter it is most correlated
with).  Pinning it throws away the combination the data do determine: the gas-side
recuperator loss and the turbine-recuperator duct loss are seen only through their sum in
the turbine outlet pressure, and with both pinned the calibrated twin of the bench engine
missed that pressure by 1.6-2.4 bands on every schedule (J 0.51-0.59, 12 of 13 signals in
band).  Fitted, the prior splits the sum by the prior widths (the MAP estimate of a
Gaussian prior), and the twin calibrated on the benchmark's 90 s hot start met every
signal on four other schedules (J 0.41-0.44 against a noise floor of about 0.42, 13 of 13).
"""
from __future__ import annotations

import datetime
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import lfilter

from ..errors import ConfigError, UserError
from ..io.bag import BenchRecord, read_bag
from ..model.config import OPTIONAL, SCHEMA, EngineConfig
from ..model.contract import load_contract
from ..model.layout import P, U
from ..model.plant import RPM, Plant, gas_model, parameter_row

# config keys that shape the map tables (shared by an ensemble) ...
MAP_KEYS = {"compressor.pr_design", "compressor.map_file", "turbine.map_file", "turbine.pr_design"}
# ... and map keys with an exact per-engine column: the table is linear in them (Eq. 4/9);
# pr_design scales PR - 1 (maps.build_table), so its column takes the ratio of PR - 1.  The
# speed-line corrections (compressor.speed_*) and the UA flow exponent are per-engine
# columns of their own (P.CAL_*, written by parameter_row): they need nothing here.
PER_ENGINE_MAP = {"compressor.flow_design_kg_s": P.C_FLOW_SCALE, "compressor.eta_design": P.FX_ETA_C,
                  "compressor.pr_design": P.CAL_PR_SCALE,
                  "turbine.flow_design_kg_s": P.T_FLOW_SCALE, "turbine.eta_design": P.FX_ETA_T}
PR_MINUS_ONE = {"compressor.pr_design"}
TAU_KEY = "sensors.thermocouple_tau_s"
KINDS = ("scale", "value")
EXCITED_BY = ("level", "speed_range", "transient")

RHO_FREE = 0.35         # posterior/prior SD above which a parameter counts as not determined (a choice:
                        # the data must narrow its prior to about a third)
EFFECTIVE_RATE_HZ = 1.0  # independent samples per signal and second in the information (a choice, see information)
FD_STEP = 1e-3          # forward-difference step, fraction of the bound range
F_SCALE = float(os.environ.get("MGT_CAL_FSCALE", "1.0"))  # soft_l1 knee, in band units
PRIOR_WEIGHT = 1.0      # prior pseudo-residual per prior half-width, band units
REL_FLOOR = 0.02        # = mgt_twin.validation.scoring.REL_FLOOR (the band floor of compare; tested equal)
AT_BOUND = 0.01         # a value within 1 % of its range of a bound "ends on the bound" (trf stays interior)
START_SETTLE_S = 20.0   # Jacobian engines: settle the start this long (x0.05 heat capacities: ~400 s)
START_WALL_STEPS = 2    # ... with this many corrections of the recuperator wall
MAX_NFEV = 25           # at most this many evaluations of least_squares (a Jacobian per accepted step)
BROYDEN_EVERY = 3       # a full Jacobian every 3rd accepted step, Broyden updates in between (measured
                        # on the bench hot start: 147 engine runs instead of 194 at every 2nd, same cost)
FTOL = 5e-3             # stop when a step lowers the cost by less than 0.5 % (converged at the noise floor)
SPEED_SPAN_MIN = 0.10   # a run whose speed spans less than 10 % of design is "at one speed"
TRANSIENT_MIN_K = 20.0  # ... whose temperatures move less than 20 K is "without transient"


@dataclass(frozen=True)
class Param:
    name: str
    target: str
    kind: str
    lower: float
    upper: float
    prior: float
    excited_by: str
    note: str

    @property
    def half_width(self) -> float:
        return 0.5 * (self.upper - self.lower)


def parameters(cfg: EngineConfig) -> list[Param]:
    """The validated calibration set of the config (one-line ConfigError on a bad entry)."""
    sec = cfg.calibration
    if not sec:
        raise ConfigError(cfg.path, "calibration", "a calibration: section declaring the parameters to fit "
                          "(see config/micro10.yaml)", "missing")
    known = set(SCHEMA) | set(OPTIONAL)
    out = []
    for name, d in sec.items():
        where = f"calibration.{name}"
        if not isinstance(d, dict):
            raise ConfigError(cfg.path, where, "a mapping {target, kind, lower, upper, prior, excited_by, note}", d)
        tgt = d.get("target")
        if tgt not in known:
            raise ConfigError(cfg.path, f"{where}.target", "a numeric engine-config key (e.g. recuperator.ua_bounded_w_k)",
                              tgt)
        if isinstance(cfg[tgt], str):
            raise ConfigError(cfg.path, f"{where}.target", "a numeric engine-config key", tgt)
        kind = d.get("kind", "scale")
        if kind not in KINDS:
            raise ConfigError(cfg.path, f"{where}.kind", "|".join(KINDS), kind)
        vals = {}
        for k in ("lower", "upper", "prior"):
            v = d.get(k, (1.0 if kind == "scale" else cfg[tgt]) if k == "prior" else None)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise ConfigError(cfg.path, f"{where}.{k}", "a finite number", v)
            vals[k] = float(v)
        if not vals["lower"] < vals["upper"] or not vals["lower"] <= vals["prior"] <= vals["upper"]:
            raise ConfigError(cfg.path, where, "lower < upper and lower <= prior <= upper",
                              f"{vals['lower']}, {vals['upper']}, {vals['prior']}")
        exc = d.get("excited_by", "level")
        if exc not in EXCITED_BY:
            raise ConfigError(cfg.path, f"{where}.excited_by", "|".join(EXCITED_BY), exc)
        out.append(Param(name, tgt, kind, vals["lower"], vals["upper"], vals["prior"], exc, str(d.get("note", ""))))
    return out


def apply(cfg: EngineConfig, params: list[Param], theta: np.ndarray, base: EngineConfig | None = None) -> EngineConfig:
    """The config with the parameters at ``theta`` (scale parameters multiply the value of
    ``base``, the uncalibrated config)."""
    base = base or cfg
    vals = dict(cfg.values)
    for p, t in zip(params, theta):
        vals[p.target] = float(base[p.target] * t) if p.kind == "scale" else float(t)
    return EngineConfig(cfg.path, vals, dict(cfg.provenance), effects=cfg.effects, instruments=dict(cfg.instruments),
                        calibration=dict(cfg.calibration), extra=dict(cfg.extra))


# --- the data ---------------------------------------------------------------------------
@dataclass
class Run:
    """One bag prepared for the fit: inputs, scored outputs, bands."""

    rec: BenchRecord
    u: np.ndarray
    names: list[str]            # scored output signals present in the bag
    missing: list[str]          # contract outputs the bag does not carry
    cols: list[int]
    lagged: list[bool]
    meas: np.ndarray            # (n_signals, n) SI, NaN where not used
    band: np.ndarray            # (n_signals, n) absolute accuracy of the reading, SI
    ok: np.ndarray              # (n_signals, n)
    speed_span: float
    temp_span_k: float
    weight: float = 1.0         # residual weight: every run counts alike, whatever its length (see calibrate)


def prepare(rec: BenchRecord, cfg: EngineConfig) -> Run:
    from ..io.drive import twin_inputs
    con = load_contract()
    u, in_ok = twin_inputs(rec, cfg)
    names, missing, cols, lagged, meas, band, ok = [], [], [], [], [], [], []
    for name, sig in con.signals.items():
        if sig.role != "output":
            continue
        if name not in rec.signals or not rec.mask[name].any():
            missing.append(name)
            continue
        m = rec.signals[name]
        o = rec.mask[name] & in_ok & np.isfinite(m)
        names.append(name)
        cols.append(sig.column)
        lagged.append(sig.tau(cfg) > 0 and sig.lag)
        meas.append(np.where(o, m, 0.0))
        # a reading near zero (electrical power while the IRB motors the shaft at light-off)
        # has a vanishing %-of-reading band: floored at the band of REL_FLOOR x the peak
        # reading, as compare floors its denominator -- else a few such samples dominate
        # the fit with residuals of thousands of bands
        peak = float(np.max(np.abs(m[o]))) if o.any() else 1.0
        acc = np.maximum(sig.accuracy(cfg, np.where(o, m, 1.0)), sig.accuracy(cfg, sig.to_si(
            REL_FLOOR * np.abs(sig.from_si(peak)))))
        band.append(np.where(o, acc, 1.0))
        ok.append(o)
    if not names:
        raise UserError(rec.source, "measured/*", "at least one output signal to calibrate against", "none")
    n_ref = u[:, U.N_REF_RPM]
    spd = rec.signals.get("shaft_speed")
    speed = spd[np.isfinite(spd)] / RPM if spd is not None and np.isfinite(spd).any() else n_ref
    temps = [rec.signals[n][np.isfinite(rec.signals[n])] for n in names if "temperature" in n]
    t_span = max((float(np.ptp(t)) for t in temps if len(t)), default=0.0)
    return Run(rec, u, names, missing, cols, lagged, np.array(meas), np.array(band), np.array(ok),
               float(np.ptp(speed)) / cfg["design.speed_rpm"], t_span)


# --- the model --------------------------------------------------------------------------
class Model:
    """theta -> residuals on every run; Jacobian from one ensemble call per map group."""

    def __init__(self, cfg: EngineConfig, params: list[Param], runs: list[Run]) -> None:
        self.cfg, self.params, self.runs = cfg, params, runs
        self.free = np.ones(len(params), bool)
        self.kernel_calls = 0
        self.engines_run = 0
        self._cache: tuple[bytes, np.ndarray, list] | None = None
        self._jac: tuple[bytes, np.ndarray] | None = None
        self.trace: list[float] = []
        self.ts = 1.0 / cfg["sensors.sample_rate_hz"]

    def _row(self, cfg_theta: EngineConfig, cfg_map: EngineConfig, gas) -> np.ndarray:
        p = parameter_row(cfg_theta, gas)
        for key, col in PER_ENGINE_MAP.items():
            if key in PR_MINUS_ONE:
                p[col] *= (cfg_theta[key] - 1.0) / (cfg_map[key] - 1.0)
            else:
                p[col] *= cfg_theta[key] / cfg_map[key]
        return p

    def _residual(self, run: Run, y: np.ndarray, tau: float) -> np.ndarray:
        """Residual rows of one engine's outputs y (n, NY), band units, masked samples 0."""
        out = np.empty(run.meas.shape)
        a = 1.0 - math.exp(-self.ts / tau) if tau > 0 else 1.0
        for i, col in enumerate(run.cols):
            tw = y[:, col]
            if run.lagged[i] and a < 1.0:
                tw, _ = lfilter([a], [1.0, -(1.0 - a)], tw, zi=[(1.0 - a) * tw[0]])
            out[i] = np.where(run.ok[i], (tw - run.meas[i]) / run.band[i], 0.0)
        return run.weight * out.ravel()

    def _initial(self, cfg_theta: EngineConfig, run: Run) -> tuple[Plant, dict]:
        from ..io.drive import initial_plant
        return initial_plant(run.rec, cfg_theta, run.u)

    def prior_residual(self, theta: np.ndarray) -> np.ndarray:
        return PRIOR_WEIGHT * np.array([(t - p.prior) / p.half_width for t, p in zip(theta, self.params)])

    def _start(self, plant: Plant, x_base: np.ndarray, run: Run, info: dict) -> None:
        """Initial states of an ensemble whose engines differ from the one ``x_base`` was
        settled for: the same procedure as ``compare`` (fast states settled with the
        recuperator wall held, wall chosen so the twin's recuperator outlets start at the
        measured mean; or a steady state), as short settles from ``x_base``, so the
        Jacobian sees how the start moves with each parameter (it moves the first minutes
        of a hot start a lot).  The unperturbed engine goes through the same steps, so the
        differences are consistent."""
        from ..model.layout import MAX_CELLS, X, Y
        from ..model.plant import inputs
        from ..model.scenario import HOT_SETTLE_SCALE
        from ..model.steady import STEADY_THERMAL_SCALE
        plant.x[:] = x_base
        u0 = run.u[0]
        n_set = int(round(START_SETTLE_S * self.cfg["sensors.sample_rate_hz"]))
        saved = plant.p[:, [P.WALL_FROZEN, P.THERMAL_SCALE, P.SPEED_HELD]].copy()
        if info.get("kind") == "hot":
            m_f = float(x_base[0, X.M_F])
            u = inputs(n_set, n_ref_rpm=u0[U.N_REF_RPM], fuel_mode=0, m_f_open=m_f, t_in=u0[U.T_IN],
                       p_in=u0[U.P_IN], p_amb=u0[U.P_AMB])
            plant.p[:, P.WALL_FROZEN] = 1.0
            plant.p[:, P.THERMAL_SCALE] = HOT_SETTLE_SCALE
            present = [c for n, c in (("recuperator_cold_outlet_temperature", Y.T3),
                                      ("recuperator_hot_outlet_temperature", Y.T6)) if run.rec.mask[n].any()]
            target = None
            for _ in range(START_WALL_STEPS):
                y = plant.simulate(u).y[:, -1]
                if not present:
                    break
                f = y[:, present].mean(axis=1)
                target = f[0] if target is None else target     # engine 0 is the reference
                plant.x[:, X.T_W0:X.T_W0 + MAX_CELLS] += (target - f)[:, None]
            plant.simulate(u)
        else:
            m_f = float(x_base[0, X.M_F])
            u = inputs(n_set, n_ref_rpm=u0[U.N_REF_RPM], fuel_mode=0, m_f_open=m_f, t_in=u0[U.T_IN],
                       p_in=u0[U.P_IN], p_amb=u0[U.P_AMB])
            plant.p[:, P.SPEED_HELD] = 1.0
            plant.p[:, P.THERMAL_SCALE] = STEADY_THERMAL_SCALE
            y = plant.simulate(u).y[:, -1]
            plant.x[:, X.IRB_INT] = y[:, Y.P_EL]
            plant.x[:, X.P_EL] = y[:, Y.P_EL]
            plant.x[:, X.FUEL_INT] = m_f
        plant.p[:, [P.WALL_FROZEN, P.THERMAL_SCALE, P.SPEED_HELD]] = saved
        plant.x[:, X.TOT_MEAS] = plant.x[:, X.T_T_OUT]

    def residuals(self, theta: np.ndarray) -> np.ndarray:
        """Residuals at theta: the compare model exactly (its own initial state per run)."""
        key = theta.tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        cfg_t = apply(self.cfg, self.params, theta)
        res, states, infos, ys = [], [], [], []
        for run in self.runs:
            pl, info = self._initial(cfg_t, run)
            states.append(pl.x.copy())
            infos.append(info)
            self.kernel_calls += 1
            self.engines_run += 1
            y = pl.simulate(run.u).y[0]
            ys.append(y)
            res.append(self._residual(run, y, cfg_t[TAU_KEY]))
        self.last_y = ys
        r = np.concatenate(res + [self.prior_residual(theta)])
        self._cache = (key, r, states, infos)
        self.trace.append(float(np.mean(np.abs(r[:-len(theta)]))))
        if os.environ.get("MGT_TWIN_CAL_TRACE"):
            import sys
            print(f"calibrate: eval {len(self.trace)} mean |r| {self.trace[-1]:.4f} band", file=sys.stderr)
        return r

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        """d residuals / d theta (columns of parameters not free are 0); the last one is kept."""
        key = theta.tobytes()
        if self._jac is not None and self._jac[0] == key:
            return self._jac[1]
        self.residuals(theta)
        _, r_exact, states, infos = self._cache
        cfg_t = apply(self.cfg, self.params, theta)
        steps = np.array([FD_STEP * (p.upper - p.lower) for p in self.params])
        steps = np.where(theta + steps > np.array([p.upper for p in self.params]), -steps, steps)
        gas = gas_model(cfg_t)
        jac = np.zeros((len(r_exact), len(theta)))
        ks = [k for k in range(len(theta)) if self.free[k]]
        base_group = [k for k in ks if self.params[k].target not in MAP_KEYS]
        map_group = [k for k in ks if self.params[k].target in MAP_KEYS]
        off = 0
        for run, x0, info in zip(self.runs, states, infos):
            n_r = run.meas.size
            rows, taus, cfgs = [self._row(cfg_t, cfg_t, gas)], [cfg_t[TAU_KEY]], []
            for k in ks:
                th = theta.copy()
                th[k] += steps[k]
                c = apply(self.cfg, self.params, th)
                cfgs.append(c)
                if k in base_group:
                    rows.append(self._row(c, cfg_t, gas))
                    taus.append(c[TAU_KEY])
            # one ensemble call: the unperturbed engine and one per per-engine parameter
            pl = Plant(cfg_t, n=len(rows))
            pl.p[:] = np.array(rows)
            self._start(pl, x0, run, info)
            self.kernel_calls += 1
            self.engines_run += len(rows)
            y = pl.simulate(run.u).y
            r_base = self._residual(run, y[0], taus[0])
            for i, k in enumerate(base_group):
                jac[off:off + n_r, k] = (self._residual(run, y[i + 1], taus[i + 1]) - r_base) / steps[k]
            # the map parameters: one engine each on its own map table
            for k in map_group:
                c = cfgs[ks.index(k)]
                pm = Plant(c, n=1)
                pm.p[:] = self._row(c, c, gas)[None, :]
                self._start(pm, x0, run, info)
                self.kernel_calls += 1
                self.engines_run += 1
                ym = pm.simulate(run.u).y[0]
                jac[off:off + n_r, k] = (self._residual(run, ym, c[TAU_KEY]) - r_base) / steps[k]
            off += n_r
        for k in range(len(theta)):
            jac[off + k, k] = PRIOR_WEIGHT / self.params[k].half_width
        self._jac = (key, jac)
        return jac


# --- identifiability --------------------------------------------------------------------
def information(model: Model, jac: np.ndarray, r: np.ndarray, sigma: float, cols: np.ndarray | None = None,
                misfit: bool = True) -> dict:
    """Posterior SD ratio, SE and correlations from a Jacobian (data rows only; parameters
    ``cols``, default all).  ``misfit`` False: the residual scale is the instrument noise
    alone -- whether the run *excites* a parameter, independent of how far the start is
    from the engine; True (the reported SE): at least the residual RMS of the fit."""
    n_all = len(model.params)
    cols = np.arange(n_all) if cols is None else np.asarray(cols)
    hw = np.array([model.params[k].half_width for k in cols])
    n_p = len(cols)
    jd = jac[:-n_all][:, cols] * hw     # per prior half-width
    m = int(sum(run.ok.sum() for run in model.runs))
    s = sigma if misfit is False else max(sigma, float(np.sqrt(np.sum(r[:-n_all] ** 2) / max(m - n_p, 1))))
    # residuals of a 10 Hz log are not independent (smoothed inputs, lags, model error
    # correlated over seconds): count one effective sample per signal per second
    F = jd.T @ jd / s ** 2 * min(1.0, EFFECTIVE_RATE_HZ / model.cfg["sensors.sample_rate_hz"])
    C = np.linalg.inv(F + np.eye(n_p))
    sd = np.sqrt(np.diag(C))
    corr = C / np.outer(sd, sd)
    # the same ratio were it the only parameter: whether the run sees it at all
    return {"rho": sd, "rho_alone": 1.0 / np.sqrt(np.diag(F) + 1.0), "se": sd * hw, "corr": corr, "s": s}


CONFOUNDED = "the run does not excite it enough to separate it from the others"


def _reason(p: Param, runs: list[Run]) -> str:
    """Why the runs do not determine ``p``; :data:`CONFOUNDED` when nothing in the runs
    is missing for it (its excitation condition holds, every signal is present)."""
    span = max(r.speed_span for r in runs)
    tspan = max(r.temp_span_k for r in runs)
    if p.excited_by == "speed_range" and span < SPEED_SPAN_MIN:
        return (f"the run(s) stay at one speed (span {100 * span:.1f} % of design): no information on the "
                "speed-line shape")
    if p.excited_by == "transient" and tspan < TRANSIENT_MIN_K:
        return f"no thermal transient (temperatures move {tspan:.1f} K): time constants are not seen"
    sig = {n for r in runs for n in r.names}
    miss = sorted({n for r in runs for n in r.missing} - sig)
    if miss:
        return f"the signals present do not separate it from the others (not measured: {', '.join(miss)})"
    return CONFOUNDED


# --- the start point ----------------------------------------------------------------------
HOLD_SPEED_FRAC = 0.95    # anchor samples: measured speed above 95 % of the run's top speed


def anchor(model: Model, theta: np.ndarray) -> tuple[np.ndarray, dict]:
    """A start point from the run's top-speed samples, as map scaling at a test point does
    (GasTurb, GSP): the compressor flow scaler from measured / twin air flow, the pressure
    ratio scaler from (PR - 1) measured / twin, and the turbine capacity from the corrected
    gas flow m sqrt(T4) / p4 measured / twin (p3 when p4 is not measured, twin T4 when TIT
    is not).  A least-squares start at the prior can be far from these (a PR 3.0 engine
    seen by a PR 2.6 twin: pressures 25 bands off), and Gauss-Newton then walks a long
    curved valley (raising the compressor flow first, because the pressures are the most
    sensitive residuals); from the anchor it starts in the right valley.  Only parameters
    whose signals are present are moved; each stays inside its bounds."""
    from ..model.layout import Y
    model.residuals(theta)
    run = model.runs[0]
    y = model.last_y[0]
    rec = run.rec
    spd = rec.signals["shaft_speed"] if rec.mask["shaft_speed"].any() else run.u[:, U.N_REF_RPM] * RPM
    hold = np.isfinite(spd) & (spd >= HOLD_SPEED_FRAC * np.nanmax(spd))

    def meas(name):
        if name not in run.names:
            return None
        ok = run.ok[run.names.index(name)] & hold
        return float(np.mean(rec.signals[name][ok])) if ok.sum() > 10 else None

    twin = {n: float(np.mean(y[hold, c])) for n, c in (("air", Y.M_AIR), ("p1", Y.P1), ("p2", Y.P2), ("p3", Y.P3),
                                                       ("p4", Y.P4), ("t4", Y.T4), ("mf", Y.M_F))}
    m_air, p2, p3, p4, t4 = (meas(n) for n in ("air_mass_flow", "compressor_outlet_pressure",
                                                 "recuperator_cold_outlet_pressure", "turbine_inlet_pressure",
                                                 "turbine_inlet_temperature"))
    factors = {}
    if m_air:
        factors["compressor.flow_design_kg_s"] = m_air / twin["air"]
    if p2:
        p1 = twin["p1"]
        pr_d = model.cfg["compressor.pr_design"]
        factors["compressor.pr_design"] = (1.0 + (pr_d - 1.0) * (p2 / p1 - 1.0) / (twin["p2"] / p1 - 1.0)) / pr_d
    if m_air and (p4 or p3):
        pm, pt = (p4, twin["p4"]) if p4 else (p3, twin["p3"])
        tr = math.sqrt(t4 / twin["t4"]) if t4 else 1.0
        factors["turbine.flow_design_kg_s"] = ((m_air + twin["mf"]) * tr / pm) / ((twin["air"] + twin["mf"]) / pt)
    th = theta.copy()
    for k, p in enumerate(model.params):
        if p.kind == "scale" and p.target in factors:
            th[k] = float(np.clip(theta[k] * factors[p.target], p.lower, p.upper))
    return th, {p: round(f, 4) for p, f in factors.items()}


# --- the fit ----------------------------------------------------------------------------
def _weigh_runs(runs) -> None:
    """Each run weighs as much as the others, whatever its length: residuals of a run of n
    scored samples are scaled by sqrt(mean n / n), so a 900 s run does not drown a 90 s hot
    start that alone shows the thermal transient (the sum of squares per run is what an
    equally long run would give)."""
    counts = np.array([max(int(r.ok.sum()), 1) for r in runs], float)
    for r, n_k in zip(runs, counts):
        r.weight = float(np.sqrt(counts.mean() / n_k))


def _free_set(model, params, runs, theta0, sigma):
    """Steps 0 and 1: the start point (map scaling at the run's top speed) and what these
    data can determine at all (the Jacobian there).  A parameter confounded rather than
    unseen (module docstring) is free, fitted under its prior.  Returns (start point,
    anchor factors, information at the start, confounded mask, free mask)."""
    theta_s, anchors = anchor(model, theta0)
    r0 = model.residuals(theta_s)
    j0 = model.jacobian(theta_s)
    info0 = information(model, j0, r0, sigma, misfit=False)
    confounded = np.array([info0["rho"][k] >= RHO_FREE and info0["rho_alone"][k] < RHO_FREE
                           and _reason(p, runs) == CONFOUNDED for k, p in enumerate(params)])
    free = (info0["rho"] < RHO_FREE) | confounded
    return theta_s, anchors, info0, confounded, free


def _fit(model, params, theta_s, free, lo, hi, max_nfev: int, progress):
    """Step 2: weighted robust least squares over the free parameters, the rest at the
    prior; returns (scipy's solution, the full parameter vector, the free indices)."""
    idx = np.flatnonzero(free)

    def full(z: np.ndarray) -> np.ndarray:
        th = theta_s.copy()
        th[idx] = z
        return th

    nfev = [0]

    def fun(z):
        nfev[0] += 1
        return model.residuals(full(z))

    last: dict = {}

    def jac(z):
        """Every BROYDEN_EVERY-th accepted step a full ensemble Jacobian, in between a
        Broyden rank-one update from the step just taken (its residuals are known): the
        fit's cost is the kernel runs, and near the solution the Jacobian changes little."""
        if progress:
            progress(min(0.9, 0.1 + 0.8 * nfev[0] / max_nfev))
        r = model.residuals(full(z))
        if last and last["age"] + 1 < BROYDEN_EVERY:
            dz = z - last["z"]
            jb = last["J"] + np.outer(r - last["r"] - last["J"] @ dz, dz) / float(dz @ dz)
            last.update(z=z.copy(), r=r, J=jb, age=last["age"] + 1)
            return jb
        jf = model.jacobian(full(z))[:, idx]
        last.update(z=z.copy(), r=r, J=jf, age=0)
        return jf

    x_scale = np.array([params[k].half_width for k in idx])
    z0 = np.clip(theta_s[idx], lo[idx] + 1e-12, hi[idx] - 1e-12)
    sol = least_squares(fun, z0, jac=jac, bounds=(lo[idx], hi[idx]),
                        x_scale="jac" if os.environ.get("MGT_CAL_XJAC") else x_scale,
                        loss=os.environ.get("MGT_CAL_LOSS", "soft_l1"), f_scale=F_SCALE, method="trf",
                        max_nfev=max_nfev, xtol=1e-4, ftol=FTOL,
                        verbose=2 if os.environ.get("MGT_TWIN_CAL_TRACE") else 0)
    return sol, full(sol.x), idx


def _identifiability(model, params, theta, info0, idx, sigma):
    """Step 3: identifiability at the solution, from the last Jacobian of the fit (at the
    last accepted step; at the solution itself when the fit ended there), free parameters;
    returns (the information of every parameter, the residuals at the solution)."""
    r1 = model.residuals(theta)
    j1 = model._jac[1]
    info_f = information(model, j1, r1, sigma, idx)
    info1 = {"rho": info0["rho"].copy(), "se": np.full(len(params), np.nan), "corr": np.eye(len(params)),
             "s": info_f["s"]}
    info1["rho"][idx] = info_f["rho"]
    info1["se"][idx] = info_f["se"]
    info1["corr"][np.ix_(idx, idx)] = info_f["corr"]
    return info1, r1


def _shared(params, info1, confounded) -> list[dict]:
    """Each confounded parameter and the one it is most correlated with at the solution."""
    out = []
    for k in np.flatnonzero(confounded):
        row = np.abs(info1["corr"][k]).copy()
        row[k] = -1.0
        j = int(np.argmax(row))
        out.append({"name": params[k].name, "most_correlated_with": params[j].name,
                    "correlation": round(float(info1["corr"][k, j]), 3)})
    return out


def _table(params, theta, cfg, cfg_fit, info1, free, confounded, at_bound) -> list[dict]:
    """One row per calibration parameter: prior, value, config before and after, standard
    error, posterior-to-prior SD and how the data saw it."""
    return [{"name": p.name, "target": p.target, "kind": p.kind, "prior": p.prior,
             "value": float(theta[k]), "config_before": float(cfg[p.target]),
             "config_after": float(cfg_fit[p.target]),
             "standard_error": float(info1["se"][k]) if free[k] else None,
             "posterior_to_prior_sd": float(info1["rho"][k]),
             "determined": bool(free[k] and not confounded[k]), "confounded": bool(confounded[k]),
             "at_bound": p.name in at_bound, "note": p.note} for k, p in enumerate(params)]


def calibrate(bags: list, cfg: EngineConfig, *, max_nfev: int = MAX_NFEV, progress=None) -> dict:
    """Fit the calibration set to the bags; returns the result dict (see :func:`write_config`)."""
    t_start = time.perf_counter()
    params = parameters(cfg)
    recs = [b if isinstance(b, BenchRecord) else read_bag(b, cfg, allow_nan=True) for b in bags]
    runs = [prepare(r, cfg) for r in recs]
    _weigh_runs(runs)
    model = Model(cfg, params, runs)
    sigma = float(cfg["sensors.sigma_per_accuracy"])
    theta0 = np.array([p.prior for p in params])
    lo = np.array([p.lower for p in params])
    hi = np.array([p.upper for p in params])
    r_prior = model.residuals(theta0)
    theta_s, anchors, info0, confounded, free = _free_set(model, params, runs, theta0, sigma)
    model.free = free
    theta_s = np.where(free, theta_s, theta0)      # what the data cannot determine stays at its prior
    if not free.any():
        raise UserError(recs[0].source, "calibration",
                        "a run that excites at least one calibration parameter (e.g. a hot start or speed steps); "
                        "none is determined by these data: " + ", ".join(p.name for p in params),
                        f"{recs[0].time[-1]:.0f} s")
    if progress:
        progress(0.1)
    sol, theta, idx = _fit(model, params, theta_s, free, lo, hi, max_nfev, progress)
    info1, r1 = _identifiability(model, params, theta, info0, idx, sigma)
    undetermined = [(params[k], _reason(params[k], runs)) for k in range(len(params)) if not free[k]]
    at_bound = [params[k].name for k in idx
                if min(theta[k] - lo[k], hi[k] - theta[k]) <= AT_BOUND * (hi[k] - lo[k])]
    cfg_fit = apply(cfg, params, theta)
    seconds = time.perf_counter() - t_start
    if progress:
        progress(1.0)
    return {
        "bags": [r.source for r in recs],
        "parameters": _table(params, theta, cfg, cfg_fit, info1, free, confounded, at_bound),
        "undetermined": [{"name": p.name, "target": p.target, "kept_at_prior": p.prior, "reason": why}
                         for p, why in undetermined],
        # seen by the run but not separable from others: fitted under the prior (module docstring)
        "confounded": _shared(params, info1, confounded),
        "weakly_determined": [params[k].name for k in idx if info1["rho"][k] >= RHO_FREE],
        "at_bound": at_bound,
        "correlation": {"names": [p.name for p in params], "matrix": np.round(info1["corr"], 3).tolist()},
        "signals_missing": sorted({n for r in runs for n in r.missing}),
        "signals_used": sorted({n for r in runs for n in r.names}),
        "fit": {"status": int(sol.status), "message": sol.message, "nfev": int(sol.nfev),
                "njev": int(sol.njev or 0), "kernel_calls": model.kernel_calls, "engines_run": model.engines_run,
                "cost_before": float(0.5 * np.sum(r_prior ** 2)), "anchor_factors": anchors,
                "cost_after": float(0.5 * np.sum(r1 ** 2)),
                "residual_rms_band": float(info1["s"])},
        "calibrate_seconds": round(seconds, 2),
        "_cfg": cfg_fit,
        "_records": recs,
        "_outputs": list(model.last_y),         # the calibrated twin on each run (the healthy baseline's data)
    }


# --- output -----------------------------------------------------------------------------
def write_config(result: dict, base: EngineConfig, out: str | Path, j_before: float, j_after: float,
                 baseline_file: str | Path | None = None) -> Path:
    """A complete engine config: the input config with the fitted values, each with its
    provenance (``calibrated``, the bags, the date, J); map paths rewritten relative to
    ``out``'s folder when ``out`` is a plain file (or new), absolute when it is stdout
    (``-``), a device or pipe, or a link (which may be read from its own folder or its
    target's).  A copy with absolute map paths is loaded back first, in a temporary folder
    (not beside ``out``, which may be ``/dev/null`` or a folder without room), so a config
    that fails validation gives the usual one-line error (and no file)."""
    import tempfile

    import yaml

    from ..atomic import output_kind, write_text
    from ..model.config import load_config
    relative = output_kind(out) in ("file", "new")
    out = Path(out)
    doc = yaml.safe_load(Path(base.path).read_text())
    date = datetime.date.today().isoformat()
    bags = ", ".join(Path(b).name for b in result["bags"])
    for row in result["parameters"]:
        sec, name = row["target"].split(".")
        entry = doc.setdefault(sec, {}).get(name) or {"unit": "-"}
        if not (row["determined"] or row.get("confounded")):
            continue
        old = entry.get("value", 0.0)
        how = ", confounded: fitted under its prior" if row.get("confounded") else ""
        entry.update({"value": float(f"{row['config_after']:.6g}"), "source": "calibrated",
                      "note": f"calibrated by mgt-twin calibrate from {bags} on {date} (J {j_before:.3f} -> "
                              f"{j_after:.3f}; was {old}, parameter {row['name']}{how}): {row['note']}"})
        doc[sec][name] = entry
    maps = ("compressor.map_file", "turbine.map_file")
    for key in maps:
        sec, name = key.split(".")
        doc[sec][name]["value"] = os.path.relpath(base.file(key), out.resolve().parent) if relative \
            else str(base.file(key))
    doc["calibrated_from"] = {"bags": result["bags"], "date": date, "J_before": round(j_before, 4),
                              "J_after": round(j_after, 4), "base_config": str(base.path),
                              "undetermined": [u["name"] for u in result["undetermined"]],
                              "confounded": [c["name"] for c in result.get("confounded", [])],
                              "at_bound": result["at_bound"]}
    if baseline_file is not None:
        bf = Path(baseline_file)
        doc["healthy_baseline"] = {
            "file": os.path.relpath(bf.resolve(), out.resolve().parent) if relative else str(bf.resolve()),
            "source": "calibrated",
            "note": f"the calibrated twin's residual on {bags}, learned over the operating condition by "
                    f"mgt-twin calibrate on {date} (mgt_twin.studies.baseline); diagnose judges runs against it"}
    elif "healthy_baseline" in doc:
        doc.pop("healthy_baseline")            # the base config's baseline belongs to the base's calibration
    header = (f"# Engine config calibrated by `mgt-twin calibrate` from {bags} on {date}.\n"
              f"# Base: {base.path}.  Fitted entries say source: calibrated.\n")
    text = header + yaml.safe_dump(doc, sort_keys=False, width=120)
    check = yaml.safe_load(text)
    for key in maps:
        sec, name = key.split(".")
        check[sec][name]["value"] = str(base.file(key))
    if baseline_file is not None:
        check["healthy_baseline"]["file"] = str(Path(baseline_file).resolve())
    with tempfile.TemporaryDirectory(prefix="mgt_twin_check_") as d:
        tmp = Path(d) / (out.name if out.suffix == ".yaml" else "calibrated.yaml")
        tmp.write_text(yaml.safe_dump(check, sort_keys=False, width=120))
        load_config(tmp)
    write_text(out, text, option="--out")
    return out
