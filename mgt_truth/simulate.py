"""Runs of the truth engine: :func:`simulate` a schedule once, record it as bags with any seeds.

:func:`simulate` integrates the engine through a schedule (``solver.py``) and returns a
:class:`Run`: the 10 Hz time base, the states, every algebraic quantity, the *true*
value of every contract signal, the thermocouple readings (lagged, noise-free) and the
desk commands.  Noise and instrument faults are applied afterwards (``sensors.py``), so
one simulation is recorded with as many seeds as wanted (:meth:`Run.record`,
:func:`record_many`); :func:`record` does both in one call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from mgt_twin.errors import OutputError, UserError

from . import solver
from .engine import EngineSpec, load_engine
from .faults import parse_faults, plant_mods
from .model import TC_SIGNALS, TruthModel
from .schedules import Schedule, get_schedule

SAMPLE_RATE_HZ = 10.0
SIGNALS = ("compressor_inlet_temperature", "compressor_inlet_pressure", "compressor_outlet_temperature",
           "compressor_outlet_pressure", "recuperator_cold_outlet_temperature", "recuperator_cold_outlet_pressure",
           "turbine_inlet_temperature", "turbine_inlet_pressure", "turbine_outlet_temperature",
           "turbine_outlet_pressure", "recuperator_hot_outlet_temperature", "recuperator_hot_outlet_pressure",
           "shaft_speed", "fuel_mass_flow", "air_mass_flow", "electrical_power")
_MODELS: dict = {}


def model_for(engine: int | EngineSpec) -> TruthModel:
    """The (cached) model of engine 1 or 2, or of a given :class:`EngineSpec`."""
    if isinstance(engine, EngineSpec):
        return TruthModel(engine)
    if engine not in _MODELS:
        _MODELS[engine] = TruthModel(load_engine(engine))
    return _MODELS[engine]


@dataclass
class Run:
    """One simulated run (SI units): ``t`` (n,) s; ``y`` (n_states, n); ``aux`` algebraic
    quantities (n,) each; ``true`` / ``readings`` per contract signal (n,) -- the gas value
    and what a noise-free instrument shows (thermocouples lagged); ``commands`` n_ref_rpm,
    tot_ref_k, fuel_closed_loop, fuel_open_loop_kg_s; ``stored_j`` (n,) energy stored in the
    engine."""

    engine: int | str
    schedule: Schedule
    faults: tuple
    t: np.ndarray
    y: np.ndarray
    aux: dict
    true: dict
    readings: dict
    commands: dict
    stored_j: np.ndarray
    model: TruthModel = field(repr=False)

    def measured(self, seed: int = 0, noise: bool = True) -> dict:
        """The bench's readings with the instrument faults and seeded noise (``sensors.measure``)."""
        from .sensors import measure
        return measure(self, seed, noise=noise)

    def metadata(self, seed: int, noise: bool = True) -> dict:
        from . import __version__
        return {"generator": "mgt_truth", "truth_engine": {"package": "mgt_truth", "version": __version__,
                                                           "model": "lumped-volume truth engine (docs/truth_engine.md)"},
                "engine": self.engine, "engine_name": self.model.spec.name, "schedule": self.schedule.describe(),
                "scenario": self.schedule.name, "faults": [f.describe() for f in self.faults],
                "twin_effects": [f.twin_name for f in self.faults], "seed": int(seed), "noise": bool(noise),
                "ambient": {"t_c": self.schedule.ambient_c, "t_k": self.schedule.t_amb_k,
                            "p_pa": self.schedule.ambient_pa}}

    def bench_record(self, seed: int, noise: bool = True):
        """This run as the twin reads a bag of it (``mgt_twin.io.bag.BenchRecord``), in memory:
        the same readings, noise and commands a :meth:`record` bag holds, without the write
        and read (what a benchmark of many cases needs)."""
        from mgt_twin.io.bag import BenchRecord
        meas = self.measured(seed, noise=noise)
        signals = {k: np.asarray(v, float) for k, v in meas.items()}
        mask = {k: np.isfinite(v) for k, v in signals.items()}
        return BenchRecord(f"mgt_truth:{self.schedule.name}:engine{self.engine}:seed{seed}", self.t - self.t[0],
                           signals, mask, {k: np.asarray(v, float) for k, v in self.commands.items()},
                           metadata=self.metadata(seed, noise))

    def record(self, seed: int, out: str | Path, *, overwrite: bool = False, noise: bool = True) -> Path:
        """Write this run as a rosbag2 MCAP bag on the topic contract (``mgt_twin.io.bag.write_bag``)."""
        from mgt_twin.io.bag import write_bag
        from mgt_twin.model.config import load_config
        meas = self.measured(seed, noise=noise)
        return write_bag(Path(out), load_config(), meas, self.commands, metadata=self.metadata(seed, noise),
                         overwrite=overwrite)


def _sample_range(t0: float, t1: float, n: int, last: bool) -> np.ndarray:
    k0 = int(math.ceil(t0 * SAMPLE_RATE_HZ - 1e-9))
    k1 = int(math.ceil(t1 * SAMPLE_RATE_HZ - 1e-9)) + (1 if last else 0)
    return np.arange(k0, min(k1, n))


def simulate(schedule: str | Schedule = "speed_steps", *, engine: int | EngineSpec = 1, faults=(),
             duration_s: float | None = None, ambient_c: float = 15.0, ambient_pa: float = 101325.0) -> Run:
    """Simulate the truth engine through a schedule; returns a :class:`Run` (true signals, no noise)."""
    sc = get_schedule(schedule, duration_s=duration_s, ambient_c=ambient_c, ambient_pa=ambient_pa) \
        if isinstance(schedule, str) else schedule
    faults = tuple(parse_faults(faults))
    model = model_for(engine)
    p = model.spec.p
    amb = (sc.t_amb_k, sc.ambient_pa)
    n = int(round(sc.duration_s * SAMPLE_RATE_HZ)) + 1
    t_all = np.arange(n) / SAMPLE_RATE_HZ
    tot_des, n_des, mf_nom = p["design.tot_ref_k"], p["design.speed_rpm"], p["design.fuel_nominal_kg_s"]

    def inputs(seg, mods):
        return solver.make_inputs(seg.t0_s, seg.t1_s, amb, [v * n_des for v in seg.n_ref_frac],
                                  [tot_des + v for v in seg.tot_ref_dk], [v * mf_nom for v in seg.fuel_frac],
                                  seg.closed_loop, mods)

    seg0 = sc.segments[0]
    u0 = inputs(seg0, plant_mods(faults, 0.0))
    if sc.initial.get("kind") == "hot":
        # a hot restart: walls from the healthy nominal point, cooled; the fast states settled at the
        # start speed on the start fuel (open loop); the TOT loop then starts from the TOT it finds
        nominal = solver.steady_state(model, t_amb_k=amb[0], p_amb_pa=amb[1])
        u_open = replace(u0, closed_loop=False,
                         fuel_open_kg_s=(sc.initial["fuel_frac"] * mf_nom, sc.initial["fuel_frac"] * mf_nom))
        y = solver.hot_state(model, u_open, nominal.y, sc.initial["hot_fraction"], sc.initial["speed_frac"],
                             u0.tot_ref_k[0])
        L = model.lay
        y[L.I_f] = y[L.m_f]
        if seg0.closed_loop:
            tot0 = float(y[L.tc5]) - tot_des
            sc = replace(sc, segments=(replace(seg0, tot_ref_dk=(tot0, seg0.tot_ref_dk[1])),) + tuple(sc.segments[1:]))
    else:
        y = solver.steady_state(model, speed_frac=seg0.n_ref_frac[0], tot_ref_k=u0.tot_ref_k[0], t_amb_k=amb[0],
                                p_amb_pa=amb[1], mods=u0.mods).y
    Y = np.empty((model.lay.n, n))
    aux_parts: list[tuple[np.ndarray, dict]] = []
    onsets = sorted({f.t_on_s for f in faults if f.kind == "plant"})
    for si, seg in enumerate(sc.segments):
        last = si == len(sc.segments) - 1
        t_a = seg.t0_s
        cuts = [t for t in onsets if seg.t0_s < t < seg.t1_s] + [seg.t1_s]
        for t_cut in cuts:
            u = inputs(seg, plant_mods(faults, t_a))
            sol = solver.integrate(model, y, u, (t_a, seg.t1_s))
            end = t_cut
            idx = _sample_range(t_a, end, n, last and end == seg.t1_s)
            if idx.size:
                ys = sol.sol(t_all[idx])
                Y[:, idx] = ys
                _, aux = model.evaluate(t_all[idx], ys, u, aux=True)
                aux_parts.append((idx, aux))
            y = sol.sol(end) if end < seg.t1_s else sol.y[:, -1]
            t_a = end
    aux = {k: np.empty(n) for k in aux_parts[0][1]}
    for idx, a in aux_parts:
        for k, v in a.items():
            aux[k][idx] = v
    L = model.lay
    true = {"compressor_inlet_temperature": np.full(n, sc.t_amb_k), "compressor_inlet_pressure": aux["p1"],
            "compressor_outlet_temperature": Y[L.T2], "compressor_outlet_pressure": aux["p2"],
            "recuperator_cold_outlet_temperature": Y[L.T3], "recuperator_cold_outlet_pressure": aux["p3"],
            "turbine_inlet_temperature": Y[L.T4], "turbine_inlet_pressure": aux["p4"],
            "turbine_outlet_temperature": Y[L.T5], "turbine_outlet_pressure": aux["p5"],
            "recuperator_hot_outlet_temperature": aux["T6"], "recuperator_hot_outlet_pressure": aux["p6"],
            "shaft_speed": Y[L.omega], "fuel_mass_flow": Y[L.m_f], "air_mass_flow": Y[L.m_c],
            "electrical_power": aux["P_el"]}
    readings = dict(true)
    for j, name in enumerate(TC_SIGNALS):
        readings[name] = Y[getattr(L, f"tc{j + 1}")]
    seg_of = np.searchsorted([s.t1_s for s in sc.segments[:-1]], t_all, side="right")
    n_ref = np.array([_lin(sc.segments[i], ti, "n_ref_frac") for i, ti in zip(seg_of, t_all)]) * n_des
    tot_ref = tot_des + np.array([_lin(sc.segments[i], ti, "tot_ref_dk") for i, ti in zip(seg_of, t_all)])
    closed = np.array([1.0 if sc.segments[i].closed_loop else 0.0 for i in seg_of])
    fuel_open = np.array([_lin(sc.segments[i], ti, "fuel_frac") for i, ti in zip(seg_of, t_all)]) * mf_nom
    commands = {"n_ref_rpm": n_ref, "tot_ref_k": tot_ref, "fuel_closed_loop": closed, "fuel_open_loop_kg_s": fuel_open}
    eng = engine if not isinstance(engine, EngineSpec) else engine.name
    return Run(eng, sc, faults, t_all, Y, aux, true, readings, commands, model.stored_energy(Y), model)


def _lin(seg, t, key):
    a, b = getattr(seg, key)
    if seg.t1_s <= seg.t0_s:
        return a
    return a + (b - a) * (t - seg.t0_s) / (seg.t1_s - seg.t0_s)


def record(schedule: str | Schedule = "speed_steps", *, engine: int = 1, faults=(), seed: int = 0,
           duration_s: float | None = None, ambient_c: float = 15.0, ambient_pa: float = 101325.0,
           out: str | Path, overwrite: bool = False) -> Path:
    """Simulate and write one bag at ``out`` (a rosbag2 directory); returns its path."""
    _check_seed(seed)
    if Path(out).exists() and not overwrite:         # refuse before the work, not after it
        raise OutputError(str(out), "(output)", "a path that does not exist yet (or overwrite)", str(out))
    run = simulate(schedule, engine=engine, faults=faults, duration_s=duration_s, ambient_c=ambient_c,
                   ambient_pa=ambient_pa)
    return run.record(seed, out, overwrite=overwrite)


def record_many(run: Run, seeds, out_dir: str | Path, *, overwrite: bool = False) -> list[Path]:
    """One bag per seed of the same simulation, ``out_dir/<schedule>_e<engine>_s<seed>``."""
    out_dir = Path(out_dir)
    paths = []
    for s in seeds:
        _check_seed(s)
        paths.append(run.record(int(s), out_dir / f"{run.schedule.name}_e{run.engine}_s{int(s)}", overwrite=overwrite))
    return paths


def _check_seed(seed) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UserError("--seed", "(value)", "a non-negative integer", seed)
