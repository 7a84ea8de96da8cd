"""calibrate: the twin fitted to another engine (config/bench_engine.yaml) from its bags.

The bench engine is not the twin: design PR 3.0, a differently shaped compressor map,
other losses, heat paths and thermocouples.  The fit is tested on the bag it was fitted
to and on a held-out run of the same engine it never saw (generalisation), on partial
instrument sets and on a run that excites nothing.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT

from mgt_twin.diagnosis.objective import noise_floor, objective
from mgt_twin.io.bag import BenchRecord, read_bag, write_bag
from mgt_twin.model.config import load_config
from mgt_twin.model.contract import load_contract
from mgt_twin.model.layout import Y
from mgt_twin.studies.calibration import MAX_NFEV, calibrate
from mgt_twin.validation.compare import compare

HOT = ROOT / "bags" / "bench_hot_start"
STEPS = ROOT / "bags" / "bench_speed_steps"
NO_TIT_SET = ("turbine_inlet_temperature", "air_mass_flow", "turbine_inlet_pressure",
              "recuperator_hot_outlet_pressure")


def _cli(*argv, timeout=900):
    return subprocess.run([sys.executable, "-m", "mgt_twin.cli.main", *argv], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """`mgt-twin calibrate bags/bench_hot_start --out ENGINE.yaml --json --report DIR`, once."""
    d = tmp_path_factory.mktemp("cal")
    out, rep = d / "engine.yaml", d / "report"
    p = _cli("calibrate", str(HOT), "--out", str(out), "--json", "--report", str(rep))
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout), out, rep, p.stderr


def _subset(rec: BenchRecord, n: int | None = None, drop=()) -> tuple[dict, dict]:
    cut = slice(0, n)
    meas = {k: v[cut] for k, v in rec.signals.items() if k not in drop}
    return meas, {k: v[cut] for k, v in rec.commands.items()}


def test_bands_follow_the_declared_instruments(cfg):
    """Table 2: pressures 0.2 % of full scale (wider relative band at part load), fuel flow
    1 % of reading + 0.5 % of full scale; the emulator's noise follows the same numbers."""
    from mgt_twin.model.sensors import SensorEmulator
    con = load_contract()
    p2, fuel = con.signals["compressor_outlet_pressure"], con.signals["fuel_mass_flow"]
    fs = cfg.instruments["compressor_outlet_pressure"].full_scale
    for reading in (1.1e5, 2.6e5):
        assert p2.accuracy(cfg, reading) == pytest.approx(0.002 * fs)
    # at a hot start's 1.1 bar a 4 bar transducer's band is ~0.7 % of reading
    assert 100 * p2.accuracy(cfg, 1.1e5) / 1.1e5 == pytest.approx(0.727, abs=0.01)
    ffs = cfg.instruments["fuel_mass_flow"].full_scale
    for m in (2e-4, 8e-4):
        assert fuel.accuracy(cfg, m) == pytest.approx(0.01 * m + 0.005 * ffs)
    sens = SensorEmulator(cfg, seed=3)
    assert sens.sigma("compressor_outlet_pressure", 1.1e5) == pytest.approx(
        cfg["sensors.sigma_per_accuracy"] * 0.002 * fs)
    # the fit floors near-zero readings' bands exactly as compare floors its denominator
    from mgt_twin.studies import calibration
    from mgt_twin.validation import scoring
    assert calibration.REL_FLOOR == scoring.REL_FLOOR
    # a config without declarations keeps the legacy percentage of reading
    bare = load_config()
    bare.instruments.clear()
    assert p2.accuracy(bare, 1.1e5) == pytest.approx(bare["sensors.pressure_accuracy"] * 1.1e5)


def test_speed_line_corrections_reach_the_engine(cfg):
    """Each compressor.speed_* coefficient changes the engine away from design speed and
    nothing at design speed.  (A map-table cache keyed on the design values without these
    keys would give every speed_* parameter a zero Jacobian column: the fit would leave them
    at their prior and the calibration would miss its goal.)"""
    from mgt_twin.model.steady import steady_state
    part = 0.8 * cfg["design.speed_rpm"]
    base = steady_state(cfg, speed_rpm=part, m_f=6e-4).y
    nom = steady_state(cfg, m_f=8e-4).y
    for k in ("pr_c1", "pr_c2", "flow_c1", "flow_c2", "eta_c1", "eta_c2"):
        bent = cfg.replace(**{f"compressor__speed_{k}": 0.5})       # at 80 % speed: factor 1 - 10 % / + 2 %
        y = steady_state(bent, speed_rpm=part, m_f=6e-4).y
        col = {"pr": Y.PR_C, "flow": Y.M_AIR, "eta": Y.ETA_C}[k[:-3]]
        assert abs(y[col] / base[col] - 1.0) > 2e-3, k
        assert steady_state(bent, m_f=8e-4).y[Y.P2] == pytest.approx(nom[Y.P2], rel=1e-12), k


def test_calibration_channels_are_set_from_the_config_and_neutral_by_default(cfg):
    """The per-engine calibration channels (P.CAL_*, appended to the layout): every one is
    written by parameter_row, at CAL_NEUTRAL for a config without the optional keys (the
    all-neutral kernel is the baseline to the last bit: test_channels), from the config's
    keys otherwise; a UA flow exponent changes the part-load recuperator."""
    from mgt_twin.model.layout import CAL_NEUTRAL, P
    from mgt_twin.model.plant import gas_model, parameter_row
    from mgt_twin.model.steady import steady_state
    assert set(CAL_NEUTRAL) == {m for m in P if m.name.startswith("CAL_")}
    assert max(CAL_NEUTRAL) == max(P)                         # appended at the end of the layout
    row = parameter_row(cfg, gas_model(cfg))
    for m, v in CAL_NEUTRAL.items():
        assert row[m] == v, m.name
    c = cfg.replace(compressor__speed_flow_c2=-0.3, recuperator__ua_flow_exponent=0.6)
    row = parameter_row(c, gas_model(c))
    assert row[P.CAL_SPEED_FLOW_C2] == -0.3 and row[P.CAL_UA_FLOW_EXP] == 0.6
    part = 0.7 * cfg["design.speed_rpm"]
    e0 = steady_state(cfg, speed_rpm=part, m_f=5e-4).y[Y.EPS_REC]
    e1 = steady_state(cfg.replace(recuperator__ua_flow_exponent=0.6), speed_rpm=part, m_f=5e-4).y[Y.EPS_REC]
    assert e1 < e0 - 0.005                                    # less flow than the reference: smaller UA


def test_ensemble_jacobian_columns_are_the_serial_differences(tmp_path, cfg):
    """The Jacobian from one ensemble call (per-engine channels for the map scalers, the
    speed-line corrections and the UA exponent; a short settle from the shared start) equals
    the forward differences of serial re-runs through compare's own start, and no column is
    zero on a run that spans speeds (120 s of the bench hot start)."""
    from mgt_twin.studies import calibration as cal
    rec = read_bag(HOT, cfg)
    meas, cmds = _subset(rec, n=1200)
    short = read_bag(write_bag(tmp_path / "short", cfg, meas, cmds), cfg)
    params = cal.parameters(cfg)
    model = cal.Model(cfg, params, [cal.prepare(short, cfg)])
    theta = cal.anchor(model, np.array([p.prior for p in params]))[0]
    jac = model.jacobian(theta)[:-len(params)]
    r0 = model.residuals(theta)[:-len(params)]
    names = [p.name for p in params]
    assert all(np.linalg.norm(jac[:, k]) > 0 for k in range(len(params))), names
    for name in ("compressor_pr", "speed_flow_c2", "speed_eta_c2", "recuperator_ua_exponent", "turbine_flow"):
        k = names.index(name)
        th = theta.copy()
        th[k] += cal.FD_STEP * (params[k].upper - params[k].lower)
        serial = (model.residuals(th)[:-len(params)] - r0) / (th[k] - theta[k])
        assert np.linalg.norm(jac[:, k] - serial) < 1e-3 * np.linalg.norm(serial), name


def test_the_bench_engine_is_not_the_twin(cfg):
    """The mismatch is real: the uncalibrated twin has >= 8 of 13 signals outside their band."""
    for bag in (HOT, STEPS):
        ev = objective(compare(bag, cfg))
        assert ev.scored == 13
        assert ev.scored - ev.within >= 8, (bag, ev.within)


def test_calibrated_twin_is_within_band_on_the_fit_and_the_held_out_run(fitted):
    res, out, rep, _ = fitted
    cal = load_config(out)
    floor = noise_floor(cal)
    results = {}
    for bag in (HOT, STEPS):            # STEPS was not used in the fit
        ev = objective(compare(bag, cal))
        results[bag.name] = (ev.within, round(ev.j, 3))
    print("calibrated:", results, "noise floor", round(floor, 3), "seconds", res["calibrate_seconds"])
    # the calibration goal: >= 12 of 13 within band and J <= 1.5 x the noise floor, on the fit
    # run and on the run the fit never saw (uncalibrated: 11 of 13 outside, J 9.6 / 11.5)
    for name, (within, j) in results.items():
        assert within >= 12 and j <= 1.5 * floor, (name, results, floor)
    # the fit stopped because it converged, not on its evaluation budget
    assert res["fit"]["status"] in (2, 3, 4) and res["fit"]["nfev"] < MAX_NFEV, res["fit"]


def test_calibrated_config_is_complete_and_says_where_it_came_from(fitted, tmp_path):
    res, out, rep, _ = fitted
    doc = yaml.safe_load(out.read_text())
    cal = load_config(out)                  # a complete, valid engine config
    fitted_rows = [r for r in res["parameters"] if r["determined"]]
    assert fitted_rows
    for r in fitted_rows:
        sec, name = r["target"].split(".")
        assert doc[sec][name]["source"] == "calibrated"
        assert HOT.name in doc[sec][name]["note"] and "J" in doc[sec][name]["note"]
        assert cal[r["target"]] == pytest.approx(r["config_after"], rel=1e-5)
    assert doc["calibrated_from"]["bags"] == res["bags"]
    for r in res["parameters"]:
        assert r["determined"] == (r["standard_error"] is not None)
    c = np.array(res["correlation"]["matrix"])
    assert np.allclose(np.diag(c), 1.0) and np.allclose(c, c.T)
    assert (rep / "index.md").is_file() and (rep / HOT.name / "after" / "errors.png").is_file()
    assert (rep / HOT.name / "before" / "compressor_outlet_pressure.png").is_file()
    # every command takes it: steady runs on the calibrated engine
    p = _cli("steady", "--config", str(out), "--json", timeout=300)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)


def test_fewer_instruments_still_calibrate_and_name_what_became_unidentifiable(fitted, tmp_path, cfg):
    res_full = fitted[0]
    rec = read_bag(HOT, cfg)
    meas, cmds = _subset(rec, drop=NO_TIT_SET)
    bag = write_bag(tmp_path / "partial", cfg, meas, cmds)
    part = read_bag(bag, cfg)
    assert sorted(part.missing) == sorted(NO_TIT_SET)
    cmp = compare(part, cfg)
    assert sorted(cmp["overall"]["signals_missing"]) == sorted(NO_TIT_SET)
    assert cmp["overall"]["signals_scored"] == 13 - len(NO_TIT_SET)
    res = calibrate([part], cfg, max_nfev=3)
    assert sorted(res["signals_missing"]) == sorted(NO_TIT_SET)
    und_full = {u["name"] for u in res_full["undetermined"]}
    und = {u["name"]: u["reason"] for u in res["undetermined"]}
    # acceptance: the result names the parameters that became unidentifiable.  The full
    # instrument set determines every parameter of the hot start; without TIT, air flow, p4
    # and p6 some are not, each named with the missing signals as the reason
    assert not und_full, und_full
    newly = set(und) - und_full
    assert newly, und
    for name in newly:
        assert "not measured" in und[name] and "turbine_inlet_temperature" in und[name], (name, und[name])


def test_a_run_that_excites_nothing_names_the_parameters(tmp_path, cfg):
    """20 s at constant speed: no speed-line or time-constant information; said, per parameter."""
    rec = read_bag(STEPS, cfg)
    meas, cmds = _subset(rec, n=201)
    bag = write_bag(tmp_path / "flat", cfg, meas, cmds)
    doc = yaml.safe_load((ROOT / "config" / "micro10.yaml").read_text())
    # a bound the data push against: the bench engine's turbine capacity is 0.83 x micro10's
    # (the flat run alone fits 0.84 with this bound open)
    doc["calibration"]["turbine_flow"]["lower"] = 0.95
    for k in ("compressor", "turbine"):
        doc[k]["map_file"]["value"] = str(ROOT / "config" / doc[k]["map_file"]["value"])
    tight = tmp_path / "tight.yaml"
    tight.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = tmp_path / "e.yaml"
    p = _cli("calibrate", str(bag), "--config", str(tight), "--out", str(out), "--json", "--max-steps", "4")
    assert p.returncode == 0, p.stderr[-2000:]
    res = json.loads(p.stdout)
    und = {u["name"]: u["reason"] for u in res["undetermined"]}
    for name in ("speed_pr_c1", "speed_flow_c1", "speed_eta_c1", "recuperator_ua_exponent"):
        assert "one speed" in und.get(name, ""), und
        assert f"calibrate: {name} " in p.stderr
    assert any("transient" in r for r in und.values())
    # a parameter ending on a bound is named, in the result and on stderr
    assert "turbine_flow" in res["at_bound"], res["at_bound"]
    row = next(r for r in res["parameters"] if r["name"] == "turbine_flow")
    assert row["at_bound"] and row["value"] == pytest.approx(0.95, abs=0.01 * (1.25 - 0.95))
    for name in res["at_bound"]:
        assert f"{name} ended on a bound" in p.stderr, (name, p.stderr[-2000:])


def test_bad_calibration_entries_are_one_line_errors(tmp_path):
    doc = yaml.safe_load((ROOT / "config" / "micro10.yaml").read_text())
    for k in ("compressor", "turbine"):
        doc[k]["map_file"]["value"] = str(ROOT / "config" / doc[k]["map_file"]["value"])
    doc["calibration"]["recuperator_ua"]["lower"] = 2.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc, sort_keys=False))
    p = _cli("calibrate", str(HOT), "--config", str(bad), "--out", str(tmp_path / "x.yaml"))
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "calibration.recuperator_ua" in p.stderr
    assert not (tmp_path / "x.yaml").exists()
    p = _cli("calibrate", str(HOT))
    assert p.returncode == 2 and "--out" in p.stderr
    # a speed-line correction that turns a factor negative inside the map: one line, exit 2
    doc["calibration"]["recuperator_ua"]["lower"] = 0.6
    doc["compressor"]["speed_pr_c1"] = {"value": 2.0, "unit": "-", "source": "calibrated", "note": "test"}
    bad.write_text(yaml.safe_dump(doc, sort_keys=False))
    p = _cli("steady", "--config", str(bad), "--json")
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "compressor.speed_*" in p.stderr, p.stderr


def test_csv_with_unmeasured_channels_and_gauge_pressure(tmp_path, cfg):
    from mgt_twin.io.csv_import import import_csv
    rec = read_bag(HOT, cfg)
    n = 300
    cmap = {"schema": "mgt_twin/csv-columns/1", "time": {"column": "t", "unit": "s"}, "signals": {},
            "commands": {"n_ref": "not_measured", "tot_ref": "not_measured", "fuel_mode": "not_measured",
                         "fuel_open_loop": "not_measured"}}
    cols = {"t": rec.time[:n]}
    con = load_contract()
    for name, sig in con.signals.items():
        if name in ("air_mass_flow", "turbine_inlet_temperature"):
            cmap["signals"][name] = "not_measured"
            continue
        unit = {"degC": "K"}.get(sig.unit, sig.unit)
        e = {"column": name, "unit": unit}
        x = rec.signals[name][:n]
        if sig.unit == "Pa":
            e["reference"] = "absolute"
        if name == "compressor_outlet_pressure":
            e.update(reference="gauge", gauge_reference={"value": 1013.25, "unit": "mbar"})
            x = x - 101325.0
        cmap["signals"][name] = e
        cols[name] = x
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(cmap, sort_keys=False))
    lines = [",".join(cols)] + [",".join(f"{cols[c][k]:.9g}" for c in cols) for k in range(n)]
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    import_csv(tmp_path / "log.csv", tmp_path / "map.yaml", tmp_path / "bag")
    back = read_bag(tmp_path / "bag", cfg)
    assert {"air_mass_flow", "turbine_inlet_temperature"} <= set(back.missing)
    ok = back.mask["compressor_outlet_pressure"]
    assert np.allclose(back.signals["compressor_outlet_pressure"][ok], rec.signals["compressor_outlet_pressure"][:n][ok],
                       rtol=1e-6)
    # N_ref came from the measured speed
    assert np.allclose(back.commands["n_ref_rpm"][50:250] * 2 * np.pi / 60, rec.signals["shaft_speed"][50:250],
                       rtol=0.01)
    r = compare(back, cfg)
    assert {"air_mass_flow", "turbine_inlet_temperature"} <= set(r["overall"]["signals_missing"])
    assert r["overall"]["signals_scored"] == 11


# --- diagnosis on top of the calibration: the bench engine is the truth, the
# calibrated config the twin; short scenarios and small candidate sets keep these lean (the
# full library runs in `mgt-twin bench-diagnosis`)
BENCH = ROOT / "config" / "bench_engine.yaml"


def test_diagnose_on_the_calibrated_engine_finds_turbine_compressor_heat(fitted, tmp_path):
    """`bench-record --config config/bench_engine.yaml --effect turbine_compressor_heat`, then
    `diagnose BAG --config CALIBRATED.yaml`: the hidden heat path is found and sized."""
    cal = fitted[1]
    bag = tmp_path / "heat"
    p = _cli("bench-record", "--config", str(BENCH), "--scenario", "diag_hot_start", "--seed", "21",
             "--effect", "turbine_compressor_heat:conductance_w_k=2.5", "--out", str(bag))
    assert p.returncode == 0, p.stderr[-2000:]
    p = _cli("diagnose", str(bag), "--config", str(cal), "--json", "--effects",
             "turbine_compressor_heat,intake_heat_soak,compressor_deterioration,recuperator_fouling")
    assert p.returncode == 0, p.stderr[-2000:]
    res = json.loads(p.stdout)
    assert res["baseline"]["signals_within"] < res["baseline"]["signals_scored"], res["baseline"]   # visible
    # on a 90 s hot start a heat soak's lag (tau ~50 s) is hardly visible: the run cannot tell
    # intake_heat_soak from the instantaneous path (their predictions within D^2 < 2, diagnosis.verdict),
    # so `ambiguous` with the truth first is as honest as `explained`; a confident other answer is not
    assert res["verdict"] in ("explained", "ambiguous"), res["message"]
    assert res["isolation_class"][0] == ["turbine_compressor_heat"], res["isolation_class"]
    assert res["chosen"]["effects"] == ["turbine_compressor_heat"], res["chosen"]
    assert res["chosen"]["terms"][0]["parameters"]["conductance_w_k"] == pytest.approx(2.5, rel=0.15)


@pytest.mark.parametrize("spec, key, true, candidates", [
    ("recuperator_fouling:ua_scale=0.85", "ua_scale", 0.85,
     "recuperator_fouling,recuperator_heat_loss,recuperator_leak,turbine_compressor_heat"),
    ("combustor_inefficiency:eta_scale=0.97", "eta_scale", 0.97,
     "combustor_inefficiency,bearing_windage_loss,efficiency_scale,recuperator_fouling"),
])
def test_diagnose_on_the_calibrated_engine_finds_other_library_effects(fitted, spec, key, true, candidates):
    from mgt_twin.diagnosis import diagnose
    from mgt_twin.diagnosis.benchmark import record
    from mgt_twin.effects import parse_effect
    cal = load_config(fitted[1])
    rec, _ = record(load_config(BENCH), "diag_hot_start", [parse_effect(spec)], seed=7)
    res = diagnose(rec, cal, candidates.split(","), separate=False)
    name = spec.split(":")[0]
    assert res["verdict"] == "explained", res["message"]
    assert res["chosen"]["effects"] == [name], res["chosen"]
    assert res["chosen"]["terms"][0]["parameters"][key] == pytest.approx(true, abs=0.03)


def test_diagnose_reports_nothing_missing_on_the_effect_free_held_out_run(fitted):
    """The held-out speed-step run of the bench engine hides no effect: verdict none."""
    from mgt_twin.diagnosis import diagnose
    res = diagnose(STEPS, load_config(fitted[1]), ["turbine_compressor_heat", "recuperator_fouling",
                                                           "combustor_inefficiency"], separate=False)
    assert res["verdict"] == "none", res["message"]
    assert res["chosen"] is None or not res["chosen"]["effects"], res["chosen"]


def test_confounded_parameters_are_fitted_under_the_prior_not_pinned(cfg, tmp_path):
    """The gas-side recuperator loss and the turbine-recuperator duct loss reach the
    measurements only through their sum (the turbine outlet pressure): on the bench engine's
    90 s hot start each alone is well seen, together they are not separable.  Pinning both
    at the prior would throw the determined sum away (turbine outlet pressure 1.6-2.4 bands
    off on every other schedule); fitted under the prior they are named ``confounded``, written to
    the calibrated config, and the other schedules' turbine outlet pressure is in band."""
    from mgt_twin.diagnosis.benchmark import REF_SCENARIO, record, truth_engine
    from mgt_twin.studies.calibration import write_config
    truth = truth_engine()
    ref, _ = record(truth, REF_SCENARIO, [], 1001)
    res = calibrate([ref], cfg)
    pair = {"recuperator_dp_hot", "duct_dp"}
    assert pair <= {c["name"] for c in res["confounded"]}, res["confounded"]
    assert not pair & {u["name"] for u in res["undetermined"]}, res["undetermined"]
    rows = {r["name"]: r for r in res["parameters"]}
    for name in pair:
        assert rows[name]["confounded"] and not rows[name]["determined"], rows[name]
    # the sum the data determine has moved towards the truth's larger hot-side losses
    assert rows["recuperator_dp_hot"]["value"] * rows["duct_dp"]["value"] > 1.05, rows
    for sc in ("diag_fuel_step", "diag_steady_hold"):
        rec, _ = record(truth, sc, [], 1000)
        top = compare(rec, res["_cfg"])["signals"]["turbine_outlet_pressure"]
        assert top["within_uncertainty"], (sc, top)
    out = write_config(res, cfg, tmp_path / "cal.yaml", 1.0, 0.5)
    doc = yaml.safe_load(out.read_text())
    assert doc["calibrated_from"]["confounded"] == [c["name"] for c in res["confounded"]]
    note = doc["recuperator"]["dp_hot_a_pa_per_kg2_s2"]["note"]
    assert "confounded: fitted under its prior" in note, note


def test_calibrate_writes_the_healthy_baseline_beside_the_config(fitted, cfg):
    """The learned healthy baseline goes beside ``--out`` (ENGINE.baseline.json), the written
    config names it in its ``healthy_baseline:`` section (so diagnose with that config judges
    against it), and the report plots it per signal over the operating envelope."""
    from mgt_twin.model.config import BASELINE_KEY
    from mgt_twin.studies.baseline import HealthyBaseline
    res, out, rep, _ = fitted
    path = out.with_suffix(".baseline.json")
    assert res["healthy_baseline"]["file"] == str(path) and path.is_file()
    bl = HealthyBaseline.load(path)
    assert len(bl.signals) >= 10 and bl.x.shape[0] == res["healthy_baseline"]["points"] > 10
    assert res["healthy_baseline"]["held_out"] == []          # one run: nothing to hold out
    found = load_config(out)
    assert Path(found.extra[BASELINE_KEY]) == path.resolve()
    assert cfg.extra.get(BASELINE_KEY) is None                  # the shipped config has none
    assert (rep / "healthy_baseline.png").stat().st_size > 10_000
    assert "## Healthy baseline" in (rep / "index.md").read_text()
