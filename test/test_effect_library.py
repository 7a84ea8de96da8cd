"""The effect library: listed, with signatures that hold, each one recorded on a
synthetic bench and recovered by ``diagnose --effects NAME``; instrument faults; plugins.

The recording tests use short scenarios (``test/data/fx_*.yaml``): the truth is the twin
with the effect at its ``moderate`` strength plus the Table 2 sensor noise; the fit sees
only the bag.  "Within 10 %" is read strictly: 10 % of the effect's strength, i.e. of the
true value's distance from neutral (a multiplier of 0.96 must come back within 0.004).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import ROOT, run_cli

from mgt_twin.diagnosis import diagnose
from mgt_twin.effects import BUILTIN, FORMS, REGISTRY, parse_effect, parse_effects
from mgt_twin.effects.instrument import fault_class, fault_names
from mgt_twin.io.synthetic_bench import bench_record
from mgt_twin.model.contract import load_contract
from mgt_twin.model.simulate import run_scenario

RAMP = str(ROOT / "test" / "data" / "fx_ramp_120.yaml")
STEPS = str(ROOT / "test" / "data" / "fx_steps_100.yaml")
SOAK = str(ROOT / "test" / "data" / "fx_soak_600.yaml")
SEED = 7


def test_effects_command_lists_the_library():
    r = run_cli("effects", "--json", timeout=120)
    assert r.returncode == 0, r.stderr
    lib = json.loads(r.stdout)
    plant = lib["plant_effects"]
    assert len(plant) >= 14 and lib["counts"]["plant_effects"] == len(plant)
    assert {f["form"] for f in lib["instrument_faults"]["forms"]} == set(FORMS) == {"bias", "scale", "lag", "shift",
                                                                                  "drift"}
    assert set(lib["instrument_faults"]["channels"]) == set(load_contract().signals)
    for e in plant:
        assert e["physics"] and e["acts_on"], e["name"]
        for p in e["parameters"]:
            assert p["unit"] and p["search"] and p["why_range"] and p["neutral"] is not None, (e["name"], p)
    text = run_cli("effects", timeout=120).stdout
    assert "recuperator_leak" in text and "scale (factor)" in text


@pytest.mark.parametrize("name", BUILTIN)
def test_every_effect_documents_itself(name):
    cls = REGISTRY[name]
    assert cls.__module__.rsplit(".", 1)[1] == name or name in ("turbine_compressor_heat",), "one effect per file"
    assert len(sys.modules[cls.__module__].__doc__ or "") > 200, "a physics docstring"
    assert set(cls.units) == set(cls.why_range) == set(cls.defaults) == set(cls.moderate)
    assert cls.signature and set(cls.signature) <= set(load_contract().signals)


@pytest.fixture(scope="module")
def ramp_base(cfg):
    return run_scenario(RAMP, cfg).y[0]


@pytest.mark.parametrize("name", BUILTIN)
def test_signature(name, cfg, ramp_base):
    """Which signals move, and which way: the mean change over the run, in sensor bands, at
    the effect's moderate strength (no noise), has the declared sign and is > 0.5 band."""
    cls = REGISTRY[name]
    y = run_scenario(RAMP, cfg, [cls(**cls.moderate)]).y[0]
    con = load_contract()
    for sig_name, sign in cls.signature.items():
        sig = con.signals[sig_name]
        band = float(np.mean(sig.accuracy(cfg, ramp_base[:, sig.column])))
        moved = float(np.mean(y[:, sig.column] - ramp_base[:, sig.column])) / band
        assert sign * moved > 0.5, f"{name}: {sig_name} moved {moved:+.2f} bands, expected sign {sign:+d}"


def _close(fit: float, true: float, neutral: float, lo: float, hi: float, shape: bool = False) -> bool:
    """Within 10 % of the strength (distance from neutral); for a shape parameter whose
    neutral value is arbitrary (a lag without the heat it lags), 10 % of the true value."""
    if shape:
        return abs(fit - true) <= 0.1 * abs(true)
    tol = 0.1 * abs(true - neutral) if true != neutral else 0.1 * (hi - lo)
    return abs(fit - true) <= tol


@pytest.mark.parametrize("name", BUILTIN)
def test_recorded_effect_is_recovered_by_diagnose(name, cfg, tmp_path):
    """``diagnose --effects NAME`` (the pipeline the command runs) on a bag recorded with the
    effect: every signal back within band, every fitted value within 10 %.  An effect with a
    lag (``shape_params``) is recorded on load steps held for several lags (``SOAK``): from
    the 120 s ramp the lag is not identifiable to 10 % (its J minimum scatters 30-74 s over
    noise seeds for a true 40 s); on ``SOAK`` four seeds gave 36.8-42.9 s."""
    cls = REGISTRY[name]
    shape = tuple(getattr(cls, "shape_params", ()))
    bag = bench_record(SOAK if shape else RAMP, tmp_path / "bag", [cls(**cls.moderate)], seed=SEED, cfg=cfg)
    res = diagnose(bag, cfg, [name], separate=False)
    base = res["baseline"]
    assert base["signals_within"] < base["signals_scored"], "the effect must show: a signal outside its band"
    top = res["chosen"]
    assert top is not None and res["verdict"] == "explained", (name, res["verdict"], res["message"])
    assert top["signals_within"] == base["signals_scored"], (name, top)
    fitted = top["terms"][0]["parameters"]
    for k, true in cls.moderate.items():
        lo, hi = cls.search[k]
        assert _close(fitted[k], true, cls.neutral[k], lo, hi, k in shape), (name, k, fitted[k], true)


# --- instrument faults ---------------------------------------------------------------------

def test_every_contract_channel_has_the_five_forms():
    con = load_contract()
    names = fault_names()
    assert len(names) == 5 * len(con.signals)
    for n in names:
        cls = fault_class(n)
        assert cls.channel in con.signals and cls.form in FORMS
        assert cls.input == (con.signals[cls.channel].role in ("input", "boundary"))


@pytest.mark.parametrize("spec", ["fuel_mass_flow.bias:offset=2e-5", "fuel_mass_flow.scale:factor=0.97",
                                  "compressor_inlet_temperature.shift:delay_s=1.5",
                                  "compressor_inlet_pressure.drift:rate_per_h=300",
                                  "compressor_outlet_temperature.lag:tau_s=5"])
def test_fault_reading_and_its_inverse(spec):
    f = parse_effect(spec)
    t = np.arange(0, 60, 0.1)
    sig = load_contract().signals[f.channel]
    ramp = 0.5 * (1.0 - np.cos(np.pi * np.clip((t - 15.0) / 25.0, 0.0, 1.0)))       # smooth 25 s ramp
    true = sig.to_si((1.0 + 0.3 * ramp) * (300.0 if sig.unit != "kg/s" else 8e-4))
    r = f.reading(true, t)
    assert not np.allclose(r, true)
    back = f.true_from_reading(r, t)
    inner = slice(100, -100)                               # away from the ends (shift, lag inverse)
    scale = np.ptp(true) or 1.0
    tol = 0.02 if f.form == "lag" else 1e-9     # lag: the inverse differentiates a smoothed reading
    assert np.max(np.abs(back[inner] - true[inner])) <= tol * scale + 1e-12 * np.abs(true).max(), f.form


def test_fuel_flowmeter_3_percent_low_is_the_scale_fault(cfg, tmp_path):
    bag = bench_record(RAMP, tmp_path / "fuel", parse_effects(["fuel_mass_flow.scale:factor=0.97"]), seed=SEED,
                       cfg=cfg)
    names = ["fuel_mass_flow.scale", "fuel_mass_flow.bias", "combustor_inefficiency", "recuperator_heat_loss",
             "turbine_outlet_temperature.bias", "electrical_power.scale"]
    res = diagnose(bag, cfg, names, single_round=True)
    top = res["candidates"][0]
    assert res["verdict"] == "instrument", res["message"]
    assert top["effect"] == "fuel_mass_flow.scale" and abs(top["value"] - 0.97) <= 0.005, top
    assert top["signals_within_after"] == res["baseline"]["signals_scored"]
    assert res["baseline"]["signals_within"] < res["baseline"]["signals_scored"]


def test_slow_compressor_outlet_thermocouple_is_the_lag_fault(cfg, tmp_path):
    name = "compressor_outlet_temperature"
    bag = bench_record(STEPS, tmp_path / "lag", parse_effects([f"{name}.lag:tau_s=5"]), seed=SEED, cfg=cfg)
    res = diagnose(bag, cfg, [f"{name}.{f}" for f in FORMS] + ["thermal_inertia"], single_round=True)
    top = res["candidates"][0]
    assert res["verdict"] == "instrument", res["message"]
    assert top["effect"] == f"{name}.lag" and abs(top["value"] - 5.0) <= 0.5, top
    assert res["baseline"]["signals_within"] < res["baseline"]["signals_scored"]
    assert top["signals_within_after"] == res["baseline"]["signals_scored"]
    assert not top["rerun"]                                 # an output fault: no twin run per value
    assert res["twin_runs"] < res["evaluations"]


# --- configuration and plugins ---------------------------------------------------------------

def test_config_effects_section_enables_effects(cfg, tmp_path):
    import yaml

    from mgt_twin.errors import ConfigError
    from mgt_twin.model.config import load_config
    from mgt_twin.model.layout import P
    from mgt_twin.model.plant import Plant
    doc = yaml.safe_load((ROOT / "config" / "micro10.yaml").read_text())
    for sec in doc.values():
        if isinstance(sec, dict):
            for entry in sec.values():
                if isinstance(entry, dict) and isinstance(entry.get("value"), str) and entry["value"].endswith(".yaml"):
                    entry["value"] = str((ROOT / "config" / entry["value"]).resolve())
    doc["effects"] = {"recuperator_leak": {"leak_g_s": 2.0}, "fuel_mass_flow.scale": {"factor": 0.98}}
    path = tmp_path / "fx.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    c = load_config(path)
    assert c.effects == ("recuperator_leak:leak_g_s=2.0", "fuel_mass_flow.scale:factor=0.98")
    assert Plant(c).p[0, P.FX_LEAK] > 0 and Plant(cfg).p[0, P.FX_LEAK] == 0
    again = load_config(c.with_effects(["bearing_windage_loss:scale=1.2"]).write_with_effects(tmp_path))
    assert again.effects[-1] == "bearing_windage_loss:scale=1.2" and Plant(again).p[0, P.FX_BEARING] == 1.2
    doc["effects"] = ["recuperator_leak:leak_g_s=-1"]
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(ConfigError) as ei:
        load_config(path)
    assert "effects[0]" in str(ei.value) and "\n" not in str(ei.value)


def test_effect_option_on_steady_and_simulate(tmp_path):
    r = run_cli("steady", "--json", "--effect", "exhaust_back_pressure:dp_pa=3000", timeout=300)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["power_el_kw"] < 9.9 and abs(s["energy_balance_residual"]) < 1e-8
    r = run_cli("simulate", "--scenario", RAMP, "--out", str(tmp_path / "x.csv"), "--effect", "nosuch", timeout=120)
    assert r.returncode == 2 and r.stderr.startswith("error:") and len(r.stderr.strip().splitlines()) == 1


PLUGIN = textwrap.dedent('''
    """A test-local effect shipped by another package: extra heat into the compressor casing."""
    import numpy as np
    from mgt_twin.effects import Effect
    from mgt_twin.model.channels import SITE_C_CASING
    from mgt_twin.effects.base import use_heat_site


    class CasingHeater(Effect):
        name = "casing_heater"
        defaults = {"power_w": 500.0}
        bounds = {"power_w": (0.0, 5000.0)}
        neutral = {"power_w": 0.0}
        search = {"power_w": (0.0, 2000.0)}
        units = {"power_w": "W"}
        why_range = {"power_w": "a trace heater"}
        acts_on = "heat site c_casing"
        physics = "an electric trace heater on the compressor casing"

        def apply(self, p):
            use_heat_site(p, SITE_C_CASING, q0=self.params["power_w"], by=self.name)
''')


def test_out_of_tree_effect_through_the_entry_point_group(tmp_path):
    """A package of its own (a module + a dist-info with an entry point on sys.path), no edit
    of mgt_twin: listed by ``mgt-twin effects``, usable by bench-record, compare and diagnose."""
    site = tmp_path / "site"
    (site / "fxplugin-0.1.dist-info").mkdir(parents=True)
    (site / "fxplugin.py").write_text(PLUGIN)
    (site / "fxplugin-0.1.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: fxplugin\nVersion: 0.1\n")
    (site / "fxplugin-0.1.dist-info" / "entry_points.txt").write_text(
        "[mgt_twin.effects]\ncasing_heater = fxplugin:CasingHeater\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]))

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "mgt_twin.cli.main", *args], cwd=ROOT, capture_output=True,
                              text=True, timeout=600, env=env)
    r = cli("effects", "--json")
    assert r.returncode == 0, r.stderr
    lib = json.loads(r.stdout)
    mine = [e for e in lib["plant_effects"] if e["name"] == "casing_heater"]
    assert mine and mine[0]["plugin"] and mine[0]["source"] == "fxplugin" and not lib["plugin_errors"]
    bag = tmp_path / "bag"
    r = cli("bench-record", "--scenario", RAMP, "--out", str(bag), "--effect", "casing_heater:power_w=1200")
    assert r.returncode == 0, r.stderr
    r = cli("diagnose", str(bag), "--effects", "casing_heater")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    term = res["chosen"]["terms"][0]
    assert term["effect"] == "casing_heater", res["message"]
    assert abs(term["parameters"]["power_w"] - 1200) <= 120
    # without the plugin on the path the name is unknown: one line, exit 2
    r = run_cli("compare", str(bag), "--effect", "casing_heater:power_w=1200", timeout=120)
    assert r.returncode == 2 and "casing_heater" in r.stderr
