"""The MICRO-10 plant as a Python object around the compiled kernel.

:class:`Plant` holds an ensemble of engines -- states ``x`` (n, NX) and parameters
``p`` (n, NP) as numpy arrays with a leading ensemble axis -- plus the gas data and the
two maps they share.  ``simulate`` runs the closed loop (plant + IRB + fuel controller +
TOT thermocouple) over a table of inputs in one compiled call; ``step`` advances one
10 ms step with external commands, for the ROS plant node.  Both call the same
:func:`mgt_twin.model.kernel.plant_step`, so the batch path and the live graph are one model.

Extra physics (``mgt_twin.effects``) plugs in through the ``P.FX_*`` channels.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numba
import numpy as np

from ..components import recuperator
from ..components.map_lookup import pack
from ..components.maps import build_table, load_map
from ..errors import ConfigError
from ..thermo import isentropic
from ..thermo.gas import GasModel
from ..thermo.nasa7 import h as h_np
from ..units import RPM_TO_RAD_S
from . import jitcache, kernel
from .config import EngineConfig, effect_parser, load_config
from .layout import FX_NEUTRAL, MAX_CELLS, NP, NU, NX, NY, P, U, X, Y

RPM = RPM_TO_RAD_S        # rad/s per rpm (kept as the short name callers use)
SPEED_LINE_KEYS = ("pr_c1", "pr_c2", "flow_c1", "flow_c2", "eta_c1", "eta_c2")   # compressor.speed_*


def gas_model(cfg: EngineConfig) -> GasModel:
    """Air and natural gas of the config (paper: CH4 90 %, C2H6 9.3 %, CO2 0.7 %)."""
    air = {"N2": cfg["composition.air_n2"], "O2": cfg["composition.air_o2"],
           "AR": cfg["composition.air_ar"], "CO2": cfg["composition.air_co2"]}
    fuel = {"CH4": cfg["composition.fuel_ch4"], "C2H6": cfg["composition.fuel_c2h6"],
            "CO2": cfg["composition.fuel_co2"]}
    for name, x in (("composition.air_*", air), ("composition.fuel_*", fuel)):
        if abs(sum(x.values()) - 1.0) > 1e-4:
            raise ConfigError(cfg.path, name, "mole fractions summing to 1", round(sum(x.values()), 6))
    return GasModel(air, fuel)


def parameter_row(cfg: EngineConfig, gas: GasModel) -> np.ndarray:
    """One engine's parameter vector (NP,) from the config, in SI units."""
    ka = gas.kernel_arrays()
    p = np.full(NP, np.nan)          # every column must be set below: a forgotten one stays NaN
    rec_model = recuperator.PAPER if cfg["recuperator.model"] == "paper" else recuperator.BOUNDED
    n_cells = int(cfg["recuperator.bounded_cells"]) if rec_model == recuperator.BOUNDED else 1
    if n_cells > MAX_CELLS:
        raise ConfigError(cfg.path, "recuperator.bounded_cells", f"an integer <= {MAX_CELLS}", n_cells)
    vals = {
        P.T_REF: cfg["reference.t_ref_k"], P.P_REF: cfg["reference.p_ref_pa"],
        P.OMEGA_NOM: cfg["design.speed_rpm"] * RPM, P.DT: cfg["simulation.dt_s"],
        P.C_FLOW_SCALE: 1.0, P.C_CASING: cfg["compressor.casing_heat_capacity_j_k"],
        P.G_TC: cfg["compressor.g_turbine_to_compressor_w_k"],
        P.T_FLOW_SCALE: 1.0, P.T_CASING: cfg["turbine.casing_heat_capacity_j_k"],
        P.G_T_LOSS: cfg["turbine.g_loss_w_k"], P.T_TIT_DESIGN: cfg["turbine.tit_design_k"],
        P.REC_MODEL: rec_model,
        P.UA: cfg["recuperator.ua_w_k"] if rec_model == recuperator.PAPER else cfg["recuperator.ua_bounded_w_k"],
        P.N_CELLS: n_cells, P.C_WALL: cfg["recuperator.wall_heat_capacity_j_k"],
        P.DP_COLD: cfg["recuperator.dp_cold_pa_per_kg_s"], P.DP_HOT_A: cfg["recuperator.dp_hot_a_pa_per_kg2_s2"],
        P.DP_HOT_B: cfg["recuperator.dp_hot_b_pa_per_kg_s"],
        P.C_CC: cfg["combustor.heat_capacity_j_k"], P.ETA_CC: cfg["combustor.eta_cc"],
        P.H_FUEL: float(h_np(ka["c_fuel"], cfg["combustor.t_fuel_k"])), P.LHV: ka["lhv"],
        P.CC_A: cfg["combustor.dp_a"], P.CC_B: cfg["combustor.dp_b"],
        P.PIPE_CR_A: cfg["pipes.compressor_recuperator_a"], P.PIPE_CR_B: cfg["pipes.compressor_recuperator_b"],
        P.PIPE_RC_A: cfg["pipes.recuperator_combustor_a"], P.PIPE_RC_B: cfg["pipes.recuperator_combustor_b"],
        P.PIPE_TR_A: cfg["pipes.turbine_recuperator_a"], P.PIPE_TR_B: cfg["pipes.turbine_recuperator_b"],
        P.PIPE_EX_A: cfg["pipes.exhaust_a"], P.PIPE_EX_B: cfg["pipes.exhaust_b"],
        P.INERTIA: cfg["shaft.inertia_kg_m2"], P.P_BEARING_NOM: cfg["shaft.bearing_loss_nominal_w"],
        P.BEARING_EXP: cfg["shaft.bearing_loss_exponent"], P.ETA_GEN: cfg["shaft.eta_generator"],
        P.ETA_PE: cfg["shaft.eta_power_electronics"],
        P.IRB_KP: cfg["irb.kp_w_per_rad_s"], P.IRB_KI: cfg["irb.ki_w_per_rad"],
        P.IRB_RAMP: cfg["irb.ramp_rpm_per_s"] * RPM, P.IRB_PMAX: cfg["irb.p_generate_max_w"],
        P.IRB_PMOTOR: cfg["irb.p_motor_max_w"], P.IRB_JFF: cfg["irb.inertia_estimate_kg_m2"],
        P.FUEL_KP: cfg["fuel_controller.kp_kg_s_per_k"], P.FUEL_KI: cfg["fuel_controller.ki_kg_s2_per_k"],
        P.FUEL_MIN: cfg["fuel_controller.mf_min_kg_s"], P.FUEL_MAX: cfg["fuel_controller.mf_max_kg_s"],
        P.TC_TAU: cfg["sensors.thermocouple_tau_s"], P.SAMPLE_DT: 1.0 / cfg["sensors.sample_rate_hz"],
        P.ISEN_METHOD: isentropic.PAPER if cfg["simulation.isentropic_method"] == "paper" else isentropic.ENTROPY,
        P.MATCH_TOL: cfg["simulation.matching_tolerance"],
        P.THERMAL_SCALE: 1.0, P.WALL_FROZEN: 0.0, P.T_AMB: cfg["ambient.t_k"],
        P.SPEED_HELD: 0.0, P.M_REF: cfg["design.exhaust_flow_kg_s"],
        P.IRB_B: 0.0,                # unused column (kept so no member moves)
        **FX_NEUTRAL,                # every effect channel at its neutral value (layout.py)
        # the per-engine calibration channels (layout.CAL_NEUTRAL when the keys are absent)
        P.CAL_PR_SCALE: 1.0, P.CAL_UA_FLOW_EXP: cfg["recuperator.ua_flow_exponent"],
        **{P[f"CAL_SPEED_{k.upper()}"]: cfg[f"compressor.speed_{k}"] for k in SPEED_LINE_KEYS},
    }
    for k, v in vals.items():
        p[k] = v
    missing = [P(i).name for i in np.flatnonzero(np.isnan(p))]
    if missing:                      # a programming error (a new P column without a value), not user input
        raise RuntimeError(f"parameter_row leaves P columns unset: {', '.join(missing)}")
    ratio = cfg["irb.rate_hz"] * cfg["simulation.dt_s"]
    if abs(ratio - 1.0) > 1e-9:
        raise ConfigError(cfg.path, "simulation.dt_s", "the IRB period 1/irb.rate_hz", cfg["simulation.dt_s"])
    return p


def check_speed_lines(cm, cfg: EngineConfig) -> None:
    """The optional speed-line corrections of the compressor map (config keys
    ``compressor.speed_{pr,flow,eta}_c{1,2}``, default 0): PR - 1, corrected flow and
    efficiency at map speed n times 1 + c1 (n - 1) + c2 (n - 1)^2, applied per engine in the
    kernel (``channels.compressor_lines``, ``P.CAL_SPEED_*``).  Zero at the design speed, so
    the design point (and the Table 1 calibration) is untouched; a real engine's lines
    differ from the public map's mostly away from design, which one constant scaler of
    Eq. 4 cannot express.  Every factor must stay > 0 over the map's speed range."""
    c = {k: cfg[f"compressor.speed_{k}"] for k in SPEED_LINE_KEYS}
    if not any(c.values()):
        return
    d = np.asarray(cm.speed) - 1.0
    f = {k: 1.0 + c[f"{k}_c1"] * d + c[f"{k}_c2"] * d * d for k in ("pr", "flow", "eta")}
    if min(float(v.min()) for v in f.values()) <= 0.0:
        raise ConfigError(cfg.path, "compressor.speed_*", "speed-line corrections keeping every factor > 0",
                          {k: round(float(v.min()), 3) for k, v in f.items()})


@dataclass
class Maps:
    """The compressor and turbine tables packed for the kernel, plus the tables themselves."""

    compressor: object
    turbine: object
    ctab: np.ndarray
    cax: np.ndarray
    ttab: np.ndarray
    tax: np.ndarray


_MAPS_CACHE: dict[tuple, Maps] = {}
_MAPS_CACHE_MAX = 64


def load_maps(cfg: EngineConfig) -> Maps:
    """Load, validate, scale (Eq. 4 / 9 design values from the config) and pack both maps.

    The scaled tables are kept per (map files with their mtime and size, design values):
    resampling them is ~7 ms, ten times a direct steady solve.  Plants share the arrays;
    nothing writes into them (they stay writeable so numba keeps one kernel signature).
    """
    key = []
    for comp in ("compressor", "turbine"):
        f = cfg.file(f"{comp}.map_file")
        try:
            st = f.stat()
        except OSError:
            key = None                   # missing: load_map reports it
            break
        key += [str(f), st.st_mtime_ns, st.st_size, cfg[f"{comp}.pr_design"], cfg[f"{comp}.flow_design_kg_s"],
                cfg[f"{comp}.eta_design"]]
    if key is not None and tuple(key) in _MAPS_CACHE:
        return _MAPS_CACHE[tuple(key)]
    maps = _load_maps(cfg)
    if key is not None:
        if len(_MAPS_CACHE) >= _MAPS_CACHE_MAX:
            _MAPS_CACHE.pop(next(iter(_MAPS_CACHE)))
        _MAPS_CACHE[tuple(key)] = maps
    return maps


def _load_maps(cfg: EngineConfig) -> Maps:
    cm = build_table(load_map(cfg.file("compressor.map_file")), cfg["compressor.pr_design"],
                     cfg["compressor.flow_design_kg_s"], cfg["compressor.eta_design"])
    tm = build_table(load_map(cfg.file("turbine.map_file")), cfg["turbine.pr_design"],
                     cfg["turbine.flow_design_kg_s"], cfg["turbine.eta_design"])
    ctab, cax = pack(cm.speed, cm.beta, cm.pr, cm.wc, cm.eta)
    ttab, tax = pack(tm.speed, tm.beta, tm.pr, tm.wc, tm.eta)
    return Maps(cm, tm, ctab, cax, ttab, tax)


@dataclass
class SimResult:
    """Outputs ``y`` (n, n_samples, NY) at the sample instants and status bits per engine."""

    y: np.ndarray
    status: np.ndarray
    sample_dt: float

    def signal(self, col: int, engine: int = 0) -> np.ndarray:
        return self.y[engine, :, col]

    @property
    def time(self) -> np.ndarray:
        return self.y[0, :, Y.TIME]


class Plant:
    """An ensemble of ``n`` MICRO-10 engines sharing maps and gas data."""

    def __init__(self, cfg: EngineConfig | None = None, n: int = 1, effects: Iterable = ()) -> None:
        self.cfg = cfg if cfg is not None else load_config()
        self.gas = gas_model(self.cfg)
        ka = self.gas.kernel_arrays()
        self.c_air, self.c_nu = ka["c_air"], ka["c_nu"]
        self.r_air, self.r_nu = float(ka["r_air"]), float(ka["r_nu"])
        self.maps = load_maps(self.cfg)
        check_speed_lines(self.maps.compressor, self.cfg)
        self.p = np.tile(parameter_row(self.cfg, self.gas), (n, 1))
        self.x = np.zeros((n, NX))
        self.effects = list(effects)
        # the config's own effects (its ``effects:`` section) first, then the given ones;
        # instrument faults do not touch the plant (compare and the bench apply them)
        own = [effect_parser(self.cfg.path)(s) for s in self.cfg.effects] if self.cfg.effects else []
        for eff in own + self.effects:
            eff.apply(self.p)
        self._y = np.zeros(NY)
        self._c_gas = np.empty((2, 7))
        self._dtw = np.empty(NX)

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def steps_per_sample(self) -> int:
        return int(round(self.p[0, P.SAMPLE_DT] / self.p[0, P.DT]))

    # --- batch path -------------------------------------------------------------------
    def simulate(self, u: np.ndarray, t0: float = 0.0) -> SimResult:
        """Closed-loop run over input rows ``u`` (n_samples, NU), one row per sample instant."""
        u = np.ascontiguousarray(u, dtype=np.float64)
        if u.ndim != 2 or u.shape[1] != NU:
            raise ValueError(f"inputs must have shape (n_samples, {NU})")
        out = np.zeros((self.n, u.shape[0], NY))
        m = self.maps
        jitcache.notice_if_cold("kernel.run")      # one line on stderr before a cold compile, not silence
        status = kernel.run(self.x, self.p, self.c_air, self.c_nu, self.r_air, self.r_nu, m.ctab, m.cax,
                            m.ttab, m.tax, u, self.steps_per_sample, t0, out, numba.get_num_threads())
        jitcache.compiled()
        return SimResult(out, status, float(self.p[0, P.SAMPLE_DT]))

    # --- live path (one engine, external commands) -------------------------------------
    def step(self, p_el: float, m_f: float, t_in: float, p_in: float, p_amb: float, engine: int = 0) -> np.ndarray:
        """Advance one engine by one step with external commands; returns a copy of its outputs."""
        m = self.maps
        jitcache.notice_if_cold("kernel.plant_step")
        st = kernel.plant_step(self.x[engine], self.p[engine], self.c_air, self.c_nu, self.r_air, self.r_nu,
                               m.ctab, m.cax, m.ttab, m.tax, t_in, p_in, p_amb, p_el, m_f, self._y,
                               self._c_gas, self._dtw)
        jitcache.compiled()                         # times a cold compile (once; a no-op after)
        self._y[Y.STATUS] = st
        return self._y.copy()

    # --- initial states -----------------------------------------------------------------
    def set_state(self, speed_rpm: float, m_f: float, p_el: float, t_wall: float, tot: float,
                  tit: float, t_c_out: float, engine: slice | int = slice(None)) -> None:
        """Put engines at a guessed state (then :func:`mgt_twin.model.steady.settle` refines it)."""
        x = self.x[engine]
        x[..., X.OMEGA] = speed_rpm * RPM
        x[..., X.T_C_OUT] = t_c_out
        x[..., X.T_CC_OUT] = tit
        x[..., X.T_T_OUT] = tot
        x[..., X.IRB_INT] = p_el
        x[..., X.IRB_REF] = speed_rpm * RPM
        x[..., X.P_EL] = p_el
        x[..., X.FUEL_INT] = m_f
        x[..., X.M_F] = m_f
        x[..., X.TOT_MEAS] = tot
        x[..., X.BETA_C] = 0.5
        x[..., X.T_REC_C_OUT] = t_wall
        x[..., X.T_REC_H_OUT] = t_wall
        x[..., X.M_AIR] = 0.1
        x[..., X.T_W0:X.T_W0 + MAX_CELLS] = t_wall
        for col in (X.Q_LAG_INLET, X.Q_LAG_C_CASING, X.Q_LAG_COMBUSTOR, X.Q_LAG_T_CASING, X.Q_LAG_WALL,
                    X.T_RUN, X.M_LEAK, X.P_PE_LAST):
            x[..., col] = 0.0        # effect states start neutral (lags fill during the settle)
        self.restart_memories(engine)

    def restart_memories(self, engine: slice | int = slice(None)) -> None:
        """Make the state a start state for the IRB's reference shaper, the power meter, the
        matching's beta predictor (kernel._beta_start: no history, so the first steps start
        from the last beta), the recuperator cells' memory (recuperator.step) and the last
        isentropic outlets (the Newton on T(s°) then starts from the constant-kappa outlet).

        The shaper then starts at the IRB's reference on the first tick and the meter's
        first period at the first step, exactly as a freshly started IRB node and plant
        node do (control/irb.py, kernel._power_meter) -- so the batch run from this state
        and the live graph record the same.
        """
        x = self.x[engine]
        for col in (X.NREF_STARTED, X.NREF_SAMPLE, X.NREF_SHAPED, X.NREF_RATE,
                    X.PEL_SUM, X.PEL_COUNT, X.PEL_MEAN, X.PEL_HAVE, X.BETA_C1, X.BETA_C2, X.BETA_HIST,
                    X.REC_HAVE, X.T_IS_C, X.T_IS_T):
            x[..., col] = 0.0


def inputs(n_samples: int, *, n_ref_rpm: float | Sequence[float], tot_ref: float | Sequence[float] = 0.0,
           fuel_mode: int | Sequence[int] = 1, m_f_open: float | Sequence[float] = 0.0,
           t_in: float | Sequence[float], p_in: float | Sequence[float], p_amb: float | Sequence[float],
           tot_noise: float | Sequence[float] = 0.0) -> np.ndarray:
    """Assemble an input table (n_samples, NU) from scalars or per-sample sequences."""
    u = np.zeros((n_samples, NU))
    for col, v in ((U.N_REF_RPM, n_ref_rpm), (U.TOT_REF, tot_ref), (U.FUEL_MODE, fuel_mode),
                   (U.M_F_OPEN, m_f_open), (U.T_IN, t_in), (U.P_IN, p_in), (U.P_AMB, p_amb),
                   (U.TOT_NOISE, tot_noise)):
        u[:, col] = v
    return u
