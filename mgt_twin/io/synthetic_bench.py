"""Synthetic bench recordings: the "truth" plant (twin + effects) with instrument noise -> bag.

The truth is the twin with extra physics switched on (``mgt_twin.effects``), run through
the scenario in closed loop with the bench's noisy TOT reading: the fuel controller sees
``lag(TOT) + eps_tot * sigma(TOT_ref)`` (kernel input ``U.TOT_NOISE``), and the very same
standard normals ``eps_tot`` go to :meth:`SensorEmulator.measure_batch` for
``turbine_outlet_temperature``, so the logged TOT is the reading the controller acted on
(the only difference is that the logged noise is scaled with the sigma of the lagged
reading rather than of TOT_ref: sub-millikelvin at steady state).

What the bench logs as inputs: N_ref, TOT_ref, the fuel mode, the *measured* fuel flow,
compressor inlet temperature and pressure (measured topics) plus the desk's open-loop
fuel set point.
"""
from __future__ import annotations

from pathlib import Path

from ..model.config import EngineConfig, load_config
from ..model.layout import U, Y
from ..model.plant import Plant
from ..model.scenario import Scenario, build_inputs, initialise, load_scenario
from ..model.sensors import SensorEmulator
from .bag import START_NS, write_bag

TOT_SIGNAL = "turbine_outlet_temperature"
# the files that decide what bench_record writes (the ROS nodes and the launcher do not)
MODEL_PATHS = ("mgt_twin", "config", "msg_defs", ":(exclude)mgt_twin/ros", ":(exclude)mgt_twin/validation",
               ":(exclude)mgt_twin/diagnosis", ":(exclude)mgt_twin/cli")


def provenance(cfg: EngineConfig) -> dict:
    """Which model made a recording: package version, git commit of the source tree (if it is
    one, "+dirty" with uncommitted changes to the files that make a recording, ``MODEL_PATHS``),
    config file (relative to the package root when
    inside it) and the SHA-256 of its text."""
    import hashlib
    import subprocess

    from .. import __version__
    from ..paths import share_dir
    path = Path(cfg.path)
    try:
        rel = str(path.resolve().relative_to(share_dir().resolve()))
    except ValueError:
        rel = str(path)
    out = {"mgt_twin_version": __version__, "config": rel,
           "config_sha256": hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None}
    try:
        root = Path(__file__).resolve().parents[2]
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=5).stdout.strip()
        if commit:
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", *MODEL_PATHS],
                                   cwd=root, capture_output=True, text=True, timeout=5).stdout.strip()
            out["git_commit"] = commit + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def simulate_bench(sc: Scenario | str, cfg: EngineConfig, effects=(), seed: int = 0, noise: bool = True):
    """Run the truth plant with a noisy TOT loop; return (inputs u, outputs y, measured dict)."""
    sc = load_scenario(sc) if isinstance(sc, str) else sc
    u = build_inputs(sc, cfg)
    sens = SensorEmulator(cfg, seed=seed, noise=noise)
    eps_tot = sens.standard_normals(TOT_SIGNAL, len(u))
    u[:, U.TOT_NOISE] = eps_tot * sens.sigma(TOT_SIGNAL, u[:, U.TOT_REF])
    from ..effects.instrument import faulted_outputs, split_faults
    from ..effects.parse import config_effects
    effects, faults = split_faults(effects)          # instrument faults: on the readings only
    faults = split_faults(config_effects(cfg))[1] + faults
    plant = Plant(cfg, n=1, effects=effects)
    initialise(plant, sc, u[0])
    res = plant.simulate(u)
    y = res.y[0]
    measured = sens.measure_batch(faulted_outputs(faults, y, y[:, Y.TIME]), eps={TOT_SIGNAL: eps_tot})
    return u, y, measured


def bench_record(scenario: Scenario | str, out_dir: str | Path, effects=(), seed: int = 0,
                 cfg: EngineConfig | None = None, *, start_ns: int = START_NS, noise: bool = True,
                 overwrite: bool = False) -> Path:
    """Record a synthetic bench run of ``scenario`` as a rosbag2 MCAP bag at ``out_dir``."""
    cfg = cfg if cfg is not None else load_config()
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    effects = list(effects)
    u, y, measured = simulate_bench(sc, cfg, effects, seed, noise)
    commands = {"n_ref_rpm": u[:, U.N_REF_RPM], "tot_ref_k": u[:, U.TOT_REF],
                "fuel_closed_loop": u[:, U.FUEL_MODE], "fuel_open_loop_kg_s": u[:, U.M_F_OPEN]}
    meta = {"scenario": sc.name, "seed": int(seed), "noise": bool(noise),
            "effects": [e.spec() if hasattr(e, "spec") else repr(e) for e in effects],
            "generator": "mgt_twin.io.synthetic_bench.bench_record", **provenance(cfg)}
    return write_bag(out_dir, cfg, measured, commands, start_ns=start_ns, metadata=meta, overwrite=overwrite)
