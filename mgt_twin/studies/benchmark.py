"""Benchmarks (``mgt-twin bench --json``): speed goals live here, never in timed tests.

Figures are medians over repeats, and ratios where a ratio is what matters, because the
machines are shared and noisy.
"""
from __future__ import annotations

import statistics
import time

from ..model.config import EngineConfig, load_config
from ..model.plant import Plant
from ..model.scenario import build_inputs, initialise, load_scenario
from ..model.steady import steady_state

REPEATS = 5
ENSEMBLE_N = 256


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench(cfg: EngineConfig | None = None, repeats: int = REPEATS, ensemble_n: int = ENSEMBLE_N) -> dict:
    """steady_point_ms (one direct steady solve), realtime_factor (hot_start, one engine,
    model + controllers, no ROS) and ensemble_sim_seconds_per_second (``ensemble_n``
    engines at once).  The live-graph figures (:mod:`mgt_twin.ros.live_benchmark`) and the
    start-up time are added by the command (``mgt_twin.cli.bench``): the core does not
    import ROS."""
    cfg = cfg if cfg is not None else load_config()
    steady_state(cfg)  # compile / load the cache outside the timing
    # a full `steady_state` call (plant built, direct Newton solve) at the design point and
    # at 80 % speed, each from the cold first guess (no warm start)
    t_steady = _median_time(lambda: (steady_state(cfg), steady_state(cfg, speed_rpm=0.8 * cfg["design.speed_rpm"])),
                            4 * repeats) / 2.0
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)
    one = Plant(cfg, n=1)
    initialise(one, sc, u[0])
    x0 = one.x.copy()

    def run_one():
        one.x[:] = x0
        one.simulate(u)

    run_one()  # compile / load the cache outside the timing
    t1 = _median_time(run_one, repeats)
    many = Plant(cfg, n=ensemble_n)
    many.x[:] = x0
    xs = many.x.copy()

    def run_many():
        many.x[:] = xs
        many.simulate(u)

    tn = _median_time(run_many, max(1, repeats // 2))
    out = {
        "scenario": "hot_start",
        "simulated_seconds": sc.duration_s,
        "dt_s": cfg["simulation.dt_s"],
        "realtime_factor": round(sc.duration_s / t1, 1),
        "wall_seconds_median": round(t1, 4),
        "ensemble_n": ensemble_n,
        "ensemble_sim_seconds_per_second": round(sc.duration_s * ensemble_n / tn, 1),
        "ensemble_wall_seconds_median": round(tn, 3),
        # the ensemble's speed-up over one engine: up to 2.0 from the two cores of this machine,
        # times what stepping a block's recuperators side by side (vectorised) saves
        "ensemble_speedup_over_one_engine": round(t1 * ensemble_n / tn, 2),
        "repeats": repeats,
        "steady_point_ms": round(1e3 * t_steady, 3),
    }
    return out


CALIBRATE_BAG = "bags/bench_hot_start"     # 400 s hot start of the bench engine (config/bench_engine.yaml)


def calibrate_bench(bag: str | None = None, cfg: EngineConfig | None = None) -> dict:
    """``calibrate_seconds``: ``mgt-twin calibrate`` of the shipped twin on the bench engine's
    400 s hot start (read, fit, identifiability; the before/after comparison excluded),
    one run (a fit takes tens of seconds; the kernel is compiled before the timing).
    Reported by ``mgt-twin bench --json`` (skip with ``--no-studies``)."""
    from ..paths import share_dir
    from .calibration import calibrate
    cfg = cfg if cfg is not None else load_config()
    path = str(share_dir() / (bag or CALIBRATE_BAG))
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:2]
    warm = Plant(cfg, n=1)
    initialise(warm, sc, u[0])
    warm.simulate(u)                                   # compile / load the cache outside the timing
    t = time.perf_counter()
    res = calibrate([path], cfg)
    return {"calibrate_seconds": round(time.perf_counter() - t, 2), "calibrate_bag": bag or CALIBRATE_BAG,
            "calibrate_kernel_calls": res["fit"]["kernel_calls"], "calibrate_engines_run": res["fit"]["engines_run"]}
