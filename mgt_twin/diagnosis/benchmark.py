"""``mgt-twin bench-diagnosis``: a hidden-effect benchmark with ProDiMES-style metrics.

Each case draws, from its own seed: a scenario of the separating-test library (60-90 s),
a noise seed and what the truth hides -- nothing (``P_NONE``, 20 %), two plant effects
(``P_TWO``, 10 %), an instrument fault (``P_INSTRUMENT``, 10 %: a gain or bias error of a
flowmeter, a transducer or a thermocouple) or one plant effect (the rest).  Plant effects
are drawn from the candidate set the diagnosis fits (``search.candidate_effects``, the
built-in ones): an entry that is no candidate (``efficiency_scale``) is never the truth.  A strength is
drawn uniformly between ``STRENGTH_LO`` and ``STRENGTH_HI`` of the way from the effect's
neutral value to the far end of its plausible ``search`` range (the near-neutral part is
undetectable by construction and would only test the noise).

Truth engine: **not the twin**: ``config/bench_engine.yaml`` (``TRUTH_CONFIG``; design PR 3.0,
a distorted compressor map, other losses, heat paths and thermocouples).  Each case first
records an effect-free *reference run* of the truth engine (``REF_SCENARIO``, a 90 s hot
start that moves speed, fuel and every temperature; its own noise seed, the case's seed +
1, so no two cases share a reference run) and calibrates the shipped twin to it in process
(:func:`mgt_twin.studies.calibration.calibrate`, ``REF_MAX_NFEV`` evaluations: the
command's own budget, so the fit converges as a user's does), then diagnoses the case's run
against that calibrated config -- the gas-path practice of adapting the model to a reference
run before diagnosing later runs.  The calibration leaves model error (converged, J 0.51-0.59
on the other schedules against a noise floor of 0.42, the turbine outlet pressure 1.6-2.4
bands off: every healthy case would be a detection), so each case also records a healthy
*baseline run* on its own schedule (noise seed + 2, ``USE_BASELINE``) whose residual is
added to the twin (``diagnose(reference=...)``): the diagnosis explains the change
since that run, as ProDiMES's engine baseline model does.  Every bag is
recorded with instrument noise (:class:`~mgt_twin.model.sensors.SensorEmulator`), in
memory.  ``near_engine`` (the shipped config with ``TRUTH_CHANGES``) is a cheap stand-in
for the lean tests, which cannot afford a calibration per case.

Metrics (ProDiMES, Simon et al. 2008): detection rate (a verdict other than ``none`` on a
case with a hidden effect), false-alarm rate (any other verdict than ``none`` on the
noise-only cases), top-1 / top-3 isolation accuracy on the single-effect cases (the truth's
effect, or a kernel alias of it, first / among the first three of the ranking), the
median fitted-magnitude error (|fitted - true| / |true - neutral| of the primary parameter,
when top-1 is right), top-1 by isolation class (the truth within the top group of
hypotheses the run cannot tell apart, ``diagnose``'s ``isolation_class``: a second
figure beside the strict top-1, never instead of it), the confusion matrix (truth -> top-1 / verdict) and seconds per case.
The "signature" of a single-effect case is the mean |change| in bands, on the signal it moves
most, of the noise-free truth with the effect against the noise-free truth without it; a case
is *strong* when it exceeds 2 x the noise floor (0.4 band of noise per signal).
"""
from __future__ import annotations

import functools
import time

import numpy as np

from ..effects import BUILTIN, REGISTRY
from ..effects.instrument import fault_class, faulted_outputs
from ..io.bag import BenchRecord
from ..model.config import EngineConfig, load_config
from ..model.contract import load_contract
from ..model.layout import U, Y
from ..model.plant import Plant
from ..model.scenario import build_inputs, initialise, load_scenario
from ..model.sensors import SensorEmulator
from ..studies.calibration import MAX_NFEV as CALIBRATE_MAX_NFEV
from .objective import noise_floor
from .scoring import metrics, score_case
from .search import candidate_effects
from .separating import SCENARIOS

P_NONE, P_TWO, P_INSTRUMENT = 0.2, 0.1, 0.1
STRENGTH_LO, STRENGTH_HI = 0.3, 0.9
TRUTH_CONFIG = "bench_engine.yaml"      # config/ : the truth engine of the benchmark
REF_SCENARIO = "diag_hot_start"         # the effect-free reference run each case calibrates on
USE_BASELINE = True                     # also a healthy run on the case's own schedule (seed + 2): the
                                        # twin's remaining model error, see EnsembleEvaluator._reference_offset
REF_MAX_NFEV = CALIBRATE_MAX_NFEV       # the reference calibrated as `calibrate` does it, to convergence (8, the
                                        # old budget, left J 1.1-1.9 of model error on the other schedules)
# a nearby engine for the lean tests: small, Table-1-compatible changes of the shipped config
TRUTH_CHANGES = {"recuperator__ua_w_k": 1.01, "shaft__bearing_loss_nominal_w": 1.03, "turbine__g_loss_w_k": 1.05}
INSTRUMENT_CASES = (("fuel_mass_flow.scale", "factor", (0.95, 0.98)),
                    ("compressor_outlet_pressure.scale", "factor", (0.97, 0.99)),
                    ("turbine_outlet_temperature.bias", "offset", (5.0, 15.0)),
                    ("electrical_power.scale", "factor", (0.93, 0.97)))


def truth_engine() -> EngineConfig:
    """The benchmark's truth: ``config/bench_engine.yaml``."""
    from ..paths import share_dir
    return load_config(share_dir() / "config" / TRUTH_CONFIG)


def near_engine(cfg: EngineConfig) -> EngineConfig:
    """The shipped config with ``TRUTH_CHANGES`` (the lean tests' stand-in truth)."""
    return cfg.replace(**{k: cfg[k.replace("__", ".")] * f for k, f in TRUTH_CHANGES.items()})


def _strength(cls, key: str, rng: np.random.Generator) -> float:
    lo, hi = cls.search[key]
    n = float(cls.neutral.get(key, cls.defaults[key]))
    far = lo if abs(lo - n) > abs(hi - n) else hi
    f = rng.uniform(STRENGTH_LO, STRENGTH_HI)
    return float(f"{n + f * (far - n):.4g}")


def draw_effect(name: str, rng: np.random.Generator):
    """A library effect with its primary parameter drawn (the others neutral)."""
    cls = REGISTRY[name]
    params = {k: float(cls.neutral.get(k, v)) for k, v in cls.defaults.items()}
    key = next(k for k in cls.defaults if k in cls.search)
    params[key] = _strength(cls, key, rng)
    return cls(**params), key


def record(truth: EngineConfig, scenario: str, effects, seed: int) -> tuple[BenchRecord, float]:
    """The truth's noisy recording of ``scenario`` with ``effects`` (in memory), and the
    signature J (noise-free truth with vs without the effects)."""
    from ..effects.instrument import split_faults
    sc = load_scenario(scenario)
    u = build_inputs(sc, truth)
    sens = SensorEmulator(truth, seed=seed, noise=True)
    plant_fx, faults = split_faults(list(effects))
    ys = []
    for fx in ([], plant_fx):
        pl = Plant(truth, n=1, effects=fx)
        initialise(pl, sc, u[0])
        ys.append(pl.simulate(u).y[0])
    y0, y = ys
    t = y[:, Y.TIME]
    yf = faulted_outputs(faults, y, t)
    meas = sens.measure_batch(yf)
    con = load_contract()
    clean = SensorEmulator(truth, noise=False)
    ratios = []
    for name, s in con.signals.items():
        if s.role != "output":
            continue
        a = clean.lag_batch(name, yf[:, s.column])
        b = clean.lag_batch(name, y0[:, s.column])
        band = np.maximum(s.accuracy(truth, b), 1e-12)
        ratios.append(float(np.mean(np.abs(a - b) / band)))
    # signature strength: the signal the hidden effect moves most, mean |change| in bands
    # (the mean over all 13 signals dilutes an effect that moves two of them)
    time_s = t - t[0]
    signals = {n: np.asarray(v, float) for n, v in meas.items()}
    mask = {n: np.isfinite(v) for n, v in signals.items()}
    commands = {"n_ref_rpm": u[:, U.N_REF_RPM], "tot_ref_k": u[:, U.TOT_REF],
                "fuel_closed_loop": u[:, U.FUEL_MODE], "fuel_open_loop_kg_s": u[:, U.M_F_OPEN]}
    rec = BenchRecord(f"bench-diagnosis:{scenario}:seed{seed}", time_s, signals, mask, commands,
                      metadata={"scenario": scenario, "seed": seed, "effects": [e.spec() for e in effects]})
    return rec, float(np.max(ratios))


def make_cases(n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    lib = [n for n in candidate_effects() if n in BUILTIN]     # what a plain diagnose fits, and no plugin
    cases = []
    for i in range(n):
        r = rng.uniform()
        sc = SCENARIOS[int(rng.integers(len(SCENARIOS)))]
        case = {"case": i, "scenario": sc, "noise_seed": int(rng.integers(1 << 30))}
        if r < P_NONE:
            case.update(kind="none", effects=[], truth=[])
        elif r < P_NONE + P_TWO:
            a, b = rng.choice(lib, 2, replace=False)
            ea, ka = draw_effect(str(a), rng)
            eb, kb = draw_effect(str(b), rng)
            case.update(kind="two", effects=[ea, eb], truth=[(str(a), ka), (str(b), kb)])
        elif r < P_NONE + P_TWO + P_INSTRUMENT:
            name, key, (lo, hi) = INSTRUMENT_CASES[int(rng.integers(len(INSTRUMENT_CASES)))]
            cls = fault_class(name)
            case.update(kind="instrument", effects=[cls(**{key: float(f"{rng.uniform(lo, hi):.4g}")})],
                        truth=[(name, key)])
        else:
            a = str(rng.choice(lib))
            e, k = draw_effect(a, rng)
            case.update(kind="single", effects=[e], truth=[(a, k)])
        cases.append(case)
    return cases


def bench_diagnosis(n_cases: int = 40, seed: int = 0, cfg: EngineConfig | None = None, progress=None,
                    truth: str = "independent", checkpoint=None, workers: int | None = None,
                    scheduler: str | None = None) -> dict:
    """The benchmark on ``truth`` ``independent`` (:mod:`mgt_twin.diagnosis.independent_truth`,
    the default) or ``twin-variant`` (the twin's own equations with other numbers).

    ``progress(row, resumed)`` is called after every case; ``checkpoint`` (a
    :class:`mgt_twin.jobs.checkpoint.Checkpoint` keyed by :func:`checkpoint_key`) stores each
    finished case and supplies those of an earlier, interrupted run.  ``workers`` > 1 runs
    the cases on a local Dask cluster of that many processes, ``scheduler`` on an existing
    one (:mod:`mgt_twin.jobs.scaleout`): the same result, order included."""
    if truth == "independent":
        return bench_independent(n_cases, seed, cfg, progress, checkpoint, workers, scheduler)
    if truth != "twin-variant":
        from ..errors import UserError
        raise UserError("bench-diagnosis", "--truth", "independent or twin-variant", truth)
    return bench_twin_variant(n_cases, seed, cfg, progress, checkpoint, workers, scheduler)


def checkpoint_key(seed: int, truth: str, cfg: EngineConfig) -> dict:
    """What a case's result depends on besides its own draw: a checkpoint of another key is
    not this run's.  The number of cases is not in it (case i's draw does not depend on it)."""
    from .. import __version__
    from ..jobs.checkpoint import config_hash
    return {"command": "bench-diagnosis", "truth": truth, "seed": int(seed), "config": config_hash(cfg),
            "mgt_twin": __version__}


def _case_spec(case: dict) -> dict:
    """A case as drawn, in JSON terms (effects by their spec): what the checkpoint compares."""
    return {k: ([e.spec() for e in v] if k == "effects" else v) for k, v in case.items()}


def _run_cases(cases, compute, cfg, progress, checkpoint, workers=None, scheduler=None) -> list[dict]:
    """``compute(case, cfg)`` for every case not in the checkpoint -- in this process, or
    on a Dask cluster (:mod:`mgt_twin.jobs.scaleout`) -- each stored there as it finishes; the
    rows in case order."""
    from ..jobs.scaleout import run
    rows: dict[int, dict] = {}
    todo = []
    for case in cases:
        row = checkpoint.get(case["case"], _case_spec(case)) if checkpoint is not None else None
        if row is None:
            todo.append(case)
            continue
        rows[case["case"]] = row
        if progress:
            progress(row, True)

    def done(i, row):
        case = todo[i]
        if checkpoint is not None:
            checkpoint.put(case["case"], _case_spec(case), row)
        rows[case["case"]] = row
        if progress:
            progress(row, False)
    run(compute, todo, args=(cfg,), workers=workers, scheduler=scheduler, on_result=done)
    return [rows[c["case"]] for c in cases]


@functools.lru_cache(maxsize=1)
def _truth_runs():
    """Per process: the independent truth's healthy runs, shared by every case of a worker."""
    from . import independent_truth as it
    return it._Truths(it.DURATION_S)


@functools.lru_cache(maxsize=1)
def _variant_truth() -> EngineConfig:
    """Per process: the twin-variant truth engine, read once."""
    return truth_engine()


def independent_case(case: dict, cfg: EngineConfig) -> dict:
    """One case of ``--truth independent``: recorded, trained, diagnosed and scored."""
    from . import independent_truth as it
    row, _ = it.run_case(case, _truth_runs(), cfg)
    row["strong"] = bool(row["signature_J"] > 2.0 * noise_floor(cfg))
    return row


def bench_independent(n_cases: int, seed: int, cfg: EngineConfig | None = None, progress=None,
                      checkpoint=None, workers=None, scheduler=None) -> dict:
    from . import independent_truth as it
    cfg = cfg if cfg is not None else load_config()
    rows = _run_cases(it.make_cases(n_cases, seed), independent_case, cfg, progress, checkpoint, workers, scheduler)
    return {"cases": rows, "metrics": metrics(rows), "noise_floor_J": round(noise_floor(cfg), 4),
            "truth_engine": {"kind": "independent", "package": "mgt_truth", "doc": "docs/truth_engine.md",
                             "engines": list(it.ENGINES), "duration_s": it.DURATION_S,
                             "healthy_history": [f"{s} at {a:g} degC" for s, a in it.TRAIN],
                             "diagnosed": f"{it.TEST_SCHEDULE} at one of {list(it.TEST_AMBIENT_C)} degC",
                             "reference": "none: the healthy baseline learned from the history",
                             "twin_base": str(cfg.path)},
            "seed": seed, "truth": "independent"}


def twin_variant_case(case: dict, cfg: EngineConfig) -> dict:
    """One case of ``--truth twin-variant``: reference run, calibration, case run, baseline
    run, diagnosis and score."""
    from ..studies.calibration import calibrate
    from .pipeline import diagnose
    truth = _variant_truth()
    j_noise = noise_floor(cfg)
    t0 = time.perf_counter()
    ref, _ = record(truth, REF_SCENARIO, [], case["noise_seed"] + 1)
    cal = calibrate([ref], cfg, max_nfev=REF_MAX_NFEV)
    twin = cal["_cfg"]
    t_cal = time.perf_counter() - t0
    rec, sig = record(truth, case["scenario"], case["effects"], case["noise_seed"])
    base_ref = None
    if USE_BASELINE:
        base_ref, _ = record(truth, case["scenario"], [], case["noise_seed"] + 2)
    res = diagnose(rec, twin, separate=False, reference=base_ref)
    row = score_case(case, res, j_noise)
    row["signature_J"] = round(sig, 3)
    row["strong"] = bool(sig > 2.0 * j_noise)
    row["noise_floor_J"] = res["noise_floor_J"]
    row["calibrate_seconds"] = round(t_cal, 2)
    row["calibrated"] = {p["name"]: round(p["value"], 4) for p in cal["parameters"] if p["determined"] or p.get("confounded")}
    row["seconds"] = round(time.perf_counter() - t0, 2)
    return row


def bench_twin_variant(n_cases: int = 40, seed: int = 0, cfg: EngineConfig | None = None, progress=None,
                       checkpoint=None, workers=None, scheduler=None) -> dict:
    cfg = cfg if cfg is not None else load_config()
    j_noise = noise_floor(cfg)
    rows = _run_cases(make_cases(n_cases, seed), twin_variant_case, cfg, progress, checkpoint, workers, scheduler)
    return {"cases": rows, "metrics": metrics(rows), "noise_floor_J": round(j_noise, 4),
            "truth_engine": {"config": f"config/{TRUTH_CONFIG}", "reference_run": REF_SCENARIO,
                             "reference_seed": "case noise seed + 1 (one reference run per case)",
                             "baseline_run": ("the case's scenario, healthy, noise seed + 2: its residual is the "
                                              "calibrated twin's model error" if USE_BASELINE else None),
                             "calibration": f"mgt_twin.studies.calibration.calibrate, max_nfev {REF_MAX_NFEV}",
                             "twin_base": str(cfg.path)},
            "seed": seed, "truth": "twin-variant"}


def bench_figures(cfg: EngineConfig | None = None, n_cases: int = 40, seed: int = 0) -> dict:
    """``mgt-twin bench --json --diagnosis-cases N``: the metrics of :func:`bench_diagnosis`."""
    res = bench_diagnosis(n_cases, seed, cfg)
    return {"bench_diagnosis": res["metrics"], "bench_diagnosis_seed": seed}


DIAGNOSE_BAG = "bags/hot_start_heat"


def diagnose_seconds(bag: str | None = None, cfg: EngineConfig | None = None) -> dict:
    """``diagnose_seconds``: one ``mgt-twin diagnose`` of a 400 s shipped bag with the full
    library (every plant effect and instrument fault), kernel compiled before the timing.
    Reported by ``mgt-twin bench --json`` (skip with ``--no-studies``)."""
    from ..model.scenario import build_inputs, load_scenario
    from ..paths import share_dir
    from .pipeline import diagnose
    cfg = cfg if cfg is not None else load_config()
    Plant(cfg, n=1).simulate(build_inputs(load_scenario("hot_start"), cfg)[:2])     # compile outside
    t = time.perf_counter()
    res = diagnose(str(share_dir() / (bag or DIAGNOSE_BAG)), cfg, separate=True)
    return {"diagnose_seconds": round(time.perf_counter() - t, 2), "diagnose_bag": bag or DIAGNOSE_BAG,
            "diagnose_verdict": res.get("verdict")}
