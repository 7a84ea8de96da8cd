"""``bench-diagnosis --truth independent``: cases recorded on an engine the twin was not built from.

The truth is :mod:`mgt_truth` (``docs/truth_engine.md``): a second simulator of a 10 kWe
recuperated engine that shares no model code with the twin -- Cantera gas tables, the MOOSE
radial maps, plenum volumes, a 32-segment counterflow recuperator with wall conduction, its
own heat paths, controllers and instruments.  Calibration cannot remove its model-form
difference, so this benchmark measures what a user meets on a real engine.

Each case, from its own seed: one of the truth's two engines, a fault (nothing; one plant
fault; two; an instrument fault), and the two sets of runs a user has:

* **healthy history**: a hot start and speed steps at 15 degC and the part-load survey
  (``part_load_map``: 95/85/75 % speed, 20 and 55 K below the design TOT) at 0 and 35 degC
  of the healthy engine (``TRAIN``), each with a noise draw of the case's own.  The twin is calibrated on them
  (:func:`mgt_twin.studies.calibration.calibrate`) and the healthy baseline learned from the
  calibrated twin's residual on them (:mod:`mgt_twin.studies.baseline`);
* **the run to diagnose**: load holds at part speed and part TOT (90/80/70 %, the design TOT
  and 40 K below) at an ambient temperature no training run had (``TEST_AMBIENT_C``) -- a
  schedule the calibration never saw, with no healthy run of it, inside the envelope the
  history spans.

Diagnosis then runs as ``mgt-twin diagnose`` does with a calibrated config: against the
healthy baseline, without a same-schedule reference.  The truth's faults name the twin
effect they correspond to (``mgt_truth.faults``) and their strength is stated in that
effect's parameter (:func:`twin_equivalent`), so the magnitude error compares like with
like.  Healthy truth runs are deterministic: each is simulated once per engine and recorded
with every case's noise.
"""
from __future__ import annotations

import time

import numpy as np

from ..model.config import EngineConfig

DURATION_S = 300.0                     # s: every run of the benchmark (long enough for the holds to settle)
# (schedule, ambient degC) of the healthy history: a hot start and speed steps on a mild day,
# and the part-load survey on a cold and a hot one -- what a test cell records of a healthy
# engine, spanning the speeds, TOTs and ambients the run to diagnose lies between
TRAIN = (("hot_start", 15.0), ("speed_steps", 15.0), ("part_load_map", 0.0), ("part_load_map", 35.0))
TEST_SCHEDULE = "load_holds"
TEST_AMBIENT_C = (5.0, 30.0)           # the run to diagnose: an ambient no training run had
ENGINES = (1, 2)
P_NONE, P_TWO, P_INSTRUMENT = 0.2, 0.1, 0.15

# truth fault -> (parameter, strength range) drawn uniformly; strong enough to matter to an
# operator, inside what the twin's library can express (its search ranges)
PLANT_DRAWS = {
    "recuperator_fouling": ("htc_scale", (0.78, 0.92)),
    "compressor_wear": ("eta_scale", (0.95, 0.98)),
    "turbine_wear": ("eta_scale", (0.95, 0.98)),
    "recuperator_crack": ("area_mm2", (6.0, 20.0)),
    "recuperator_insulation": ("extra_conductance_w_k", (4.0, 12.0)),
    "combustor_unburnt": ("eta_scale", (0.94, 0.975)),
    "intake_filter": ("dp_pa", (1000.0, 2800.0)),
    "exhaust_restriction": ("dp_pa", (2000.0, 4800.0)),
    "bearing_wear": ("friction_scale", (1.4, 2.2)),
    "turbine_lagging": ("extra_conductance_w_k", (3.0, 9.0)),
}
INSTRUMENT_DRAWS = (("fuel_mass_flow.scale", "factor", (0.95, 0.98)),
                    ("compressor_outlet_pressure.scale", "factor", (0.97, 0.99)),
                    ("turbine_outlet_temperature.bias", "offset", (5.0, 15.0)),
                    ("electrical_power.scale", "factor", (0.93, 0.97)))


def _draw(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(f"{rng.uniform(*lo_hi):.4g}")


def make_cases(n: int, seed: int) -> list[dict]:
    """``n`` cases from ``seed``: engine, fault(s), test ambient and noise seeds each."""
    rng = np.random.default_rng(seed)
    names = sorted(PLANT_DRAWS)
    cases = []
    for i in range(n):
        r = rng.uniform()
        case = {"case": i, "engine": int(ENGINES[int(rng.integers(len(ENGINES)))]),
                "ambient_c": float(TEST_AMBIENT_C[int(rng.integers(len(TEST_AMBIENT_C)))]),
                "noise_seed": int(rng.integers(1 << 30)), "scenario": TEST_SCHEDULE}
        if r < P_NONE:
            case.update(kind="none", faults=[])
        elif r < P_NONE + P_TWO:
            a, b = rng.choice(names, 2, replace=False)
            case.update(kind="two", faults=[_plant(str(a), rng), _plant(str(b), rng)])
        elif r < P_NONE + P_TWO + P_INSTRUMENT:
            name, key, rg = INSTRUMENT_DRAWS[int(rng.integers(len(INSTRUMENT_DRAWS)))]
            case.update(kind="instrument", faults=[f"{name}:{key}={_draw(rng, rg)}"])
        else:
            case.update(kind="single", faults=[_plant(str(rng.choice(names)), rng)])
        cases.append(case)
    return cases


def _plant(name: str, rng: np.random.Generator) -> str:
    key, rg = PLANT_DRAWS[name]
    return f"{name}:{key}={_draw(rng, rg)}"


def twin_equivalent(fault, run, healthy) -> tuple[str, str, float] | None:
    """The twin effect a truth fault corresponds to, the effect's primary parameter and the
    fault's strength stated in it (what a perfect diagnosis would fit), from the faulty and
    the healthy truth run: the same physical quantity where the two models share it (film
    coefficients scale UA one for one; efficiencies; added conductances; pressure losses at
    design flow), the run's mean leak flow for a cracked core, and the ratio of the
    bearing losses for worn bearings."""
    if fault.kind == "instrument":
        key, value = next(iter(fault.params.items()))
        return fault.name, key, float(value)
    p = fault.params
    name = fault.twin_name
    if fault.name == "recuperator_fouling":
        return name, "ua_scale", float(p["htc_scale"])
    if fault.name in ("compressor_wear", "turbine_wear"):
        return name, "efficiency", float(p["eta_scale"])
    if fault.name == "recuperator_crack":
        return name, "leak_g_s", 1e3 * float(np.mean(run.aux["m_leak"]))
    if fault.name in ("recuperator_insulation", "turbine_lagging"):
        return name, "conductance_w_k", float(p["extra_conductance_w_k"])
    if fault.name == "combustor_unburnt":
        return name, "eta_scale", float(p["eta_scale"])
    if fault.name in ("intake_filter", "exhaust_restriction"):
        return name, "dp_pa", float(p["dp_pa"])
    if fault.name == "bearing_wear":
        loss = run.aux["P_fric"] + run.aux["P_wind"]
        base = healthy.aux["P_fric"] + healthy.aux["P_wind"]
        return name, "scale", float(np.mean(loss) / np.mean(base))
    return None


class _Truths:
    """Truth runs; the healthy ones are simulated once and shared by every case (a faulty
    run belongs to one case and is not kept)."""

    def __init__(self, duration_s: float) -> None:
        self.duration_s = duration_s
        self._runs: dict = {}

    def run(self, schedule: str, engine: int, ambient_c: float, faults: tuple = ()):
        import mgt_truth
        key = (schedule, engine, ambient_c, tuple(faults))
        if key in self._runs:
            return self._runs[key]
        run = mgt_truth.simulate(schedule, engine=engine, faults=list(faults), duration_s=self.duration_s,
                                 ambient_c=ambient_c)
        if not faults:
            self._runs[key] = run
        return run


def train(truths: _Truths, engine: int, noise_seed: int, cfg: EngineConfig) -> dict:
    """The case's healthy history, calibrated on: the twin config, its healthy baseline and
    the calibration's time."""
    from ..studies.baseline import learn
    from ..studies.calibration import calibrate
    t0 = time.perf_counter()
    recs = [truths.run(s, engine, amb).bench_record(noise_seed + 1 + k) for k, (s, amb) in enumerate(TRAIN)]
    cal = calibrate(recs, cfg)
    t_cal = time.perf_counter() - t0
    baseline = learn(cal["_records"], cal["_outputs"], cal["_cfg"])
    return {"cfg": cal["_cfg"], "baseline": baseline, "calibrate_seconds": round(t_cal, 2),
            "baseline_seconds": round(time.perf_counter() - t0 - t_cal, 2),
            "calibrated": {p["name"]: round(p["value"], 4) for p in cal["parameters"]
                           if p["determined"] or p.get("confounded")}}


def run_case(case: dict, truths: _Truths, cfg: EngineConfig, trained: dict | None = None) -> tuple[dict, dict]:
    """Record, diagnose and score one case; returns (row, the training it used)."""
    import mgt_truth

    from .pipeline import diagnose
    from .scoring import score_truth
    t0 = time.perf_counter()
    trained = trained or train(truths, case["engine"], case["noise_seed"], cfg)
    faults = tuple(case["faults"])
    run = truths.run(case["scenario"], case["engine"], case["ambient_c"], faults)
    healthy = truths.run(case["scenario"], case["engine"], case["ambient_c"])
    rec = run.bench_record(case["noise_seed"])
    res = diagnose(rec, trained["cfg"], separate=False, baseline=trained["baseline"])
    parsed = mgt_truth.parse_faults(list(faults))
    truth = [twin_equivalent(f, run, healthy) for f in parsed]
    row = score_truth(case, res, truth)
    row.update(engine=case["engine"], ambient_c=case["ambient_c"], truth_faults=list(faults),
               signature_J=round(_signature(run, healthy, cfg), 3),
               noise_floor_J=res["noise_floor_J"], calibrate_seconds=trained["calibrate_seconds"],
               baseline_seconds=trained["baseline_seconds"], calibrated=trained["calibrated"],
               healthy_baseline=res.get("healthy_baseline"), seconds=round(time.perf_counter() - t0, 2))
    return row, trained


def _signature(run, healthy, cfg: EngineConfig) -> float:
    """How strongly the fault shows: the mean |change| in bands, on the signal it moves most,
    of the noise-free faulty readings against the healthy ones."""
    from ..model.contract import load_contract
    con = load_contract()
    a, b = run.measured(0, noise=False), healthy.measured(0, noise=False)
    out = 0.0
    for name, s in con.signals.items():
        if s.role != "output":
            continue
        band = np.maximum(s.accuracy(cfg, b[name]), 1e-12)
        out = max(out, float(np.mean(np.abs(a[name] - b[name]) / band)))
    return out


def held_out_schedule(engine: int, cfg: EngineConfig, *, seed: int = 0, duration_s: float = DURATION_S,
                      ambient_c: float = TEST_AMBIENT_C[0], truths: _Truths | None = None) -> dict:
    """How far a twin calibrated on the healthy history (``TRAIN``) stays from a
    healthy run of a schedule it never saw (load holds at another ambient): per signal, with
    and without the healthy baseline."""
    from .ensemble import EnsembleEvaluator
    truths = truths or _Truths(duration_s)
    trained = train(truths, engine, seed, cfg)
    rec = truths.run(TEST_SCHEDULE, engine, ambient_c).bench_record(seed)
    out = {"engine": engine, "schedule": TEST_SCHEDULE, "ambient_c": ambient_c, "duration_s": duration_s,
           "trained_on": [f"{s} at {a:g} degC" for s, a in TRAIN], "calibrate_seconds": trained["calibrate_seconds"]}
    for label, bl in (("calibrated", None), ("calibrated_with_baseline", trained["baseline"])):
        ev = EnsembleEvaluator(rec, trained["cfg"], baseline=bl)
        e = ev.evaluate([[]])[0]
        out[label] = {"J": round(e.j, 4), "signals_within": e.within, "signals_scored": e.scored,
                      "outside": sorted(n for n, v in e.signals.items() if not v["within_uncertainty"]),
                      "envelope": ev.envelope or None}
    return out
