"""The report for people: files, worst-first sentences, physics hint, atomic writing, progress bar."""
import argparse
import json

import pytest
from conftest import ROOT

from mgt_twin.cli import compare as compare_cmd
from mgt_twin.effects import parse_effects
from mgt_twin.io.bag import read_bag
from mgt_twin.validation import compare, report
from mgt_twin.validation.progress import Progress

HEAT = ROOT / "bags" / "hot_start_heat"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def rec(cfg):
    return read_bag(HEAT, cfg)


@pytest.fixture(scope="module")
def cli_report(tmp_path_factory):
    """``mgt-twin compare bags/hot_start_heat --report DIR --out res.json`` through the command module."""
    d = tmp_path_factory.mktemp("rep")
    args = argparse.Namespace(config=None, bag=str(HEAT), effect=None, out=str(d / "res.json"), json=False,
                              allow_nan=False, report=str(d / "report"))
    assert compare_cmd.run(args) == 0
    return d


@pytest.fixture(scope="module")
def fixed(cfg, rec):
    return compare(rec, cfg, parse_effects(["turbine_compressor_heat"]), return_series=True)


def test_report_files(cli_report):
    rep = cli_report / "report"
    res = json.loads((cli_report / "res.json").read_text())
    assert res["overall"]["report"] == str(rep)
    assert json.loads((rep / "result.json").read_text())["signals"] == res["signals"]
    assert (rep / "errors.png").read_bytes()[:8] == PNG
    for name in res["signals"]:
        assert (rep / f"{name}.png").read_bytes()[:8] == PNG, name
    assert not [p for p in cli_report.iterdir() if p.name.startswith(".")]    # no temp dir left


def test_index_worst_first_with_hint(cli_report):
    text = (cli_report / "report" / "index.md").read_text()
    res = json.loads((cli_report / "res.json").read_text())["signals"]
    fails = text.split("## Where the twin fails, worst first")[1].split("\n## ")[0]
    items = [ln for ln in fails.splitlines() if ln[:1].isdigit()]
    named = [ln.split("**")[1] for ln in items]
    failing = [n for n, v in res.items() if not v["within_uncertainty"]]
    assert sorted(named) == sorted(failing)
    ratio = [res[n]["mean_rel_error_pct"] / res[n]["uncertainty_pct"] for n in named]
    assert ratio == sorted(ratio, reverse=True)                      # worst first
    p2 = next(ln for ln in items if "**compressor_outlet_pressure**" in ln)
    assert "band" in p2 and "× the band" in p2 and "whole run" in p2 and "See hint 1" in p2
    assert "shaft_speed" not in named
    hints = text.split("## What is probably missing")[1]
    assert "Heat entering the compressor" in hints and "diabatic" in hints
    assert "--effect turbine_compressor_heat" in hints and "shaft speed" in hints
    assert "![errors per signal vs sensor uncertainty](errors.png)" in text
    assert "Most likely missing: heat entering the compressor" in text


def test_hint_rule_needs_both_signs(cli_report):
    res = json.loads((cli_report / "res.json").read_text())
    assert report.hints(res)[0]["effect"] == "turbine_compressor_heat"
    flipped = json.loads(json.dumps(res))
    flipped["signals"]["compressor_outlet_temperature"]["bias"] *= -1       # T2 low: not heat in the compressor
    assert all(h["effect"] != "turbine_compressor_heat" for h in report.hints(flipped))
    fast = json.loads(json.dumps(res))
    fast["signals"]["shaft_speed"]["within_uncertainty"] = False             # speed off: not at the same speed
    assert all(h["effect"] != "turbine_compressor_heat" for h in report.hints(fast))


def test_report_with_the_effect_says_inside(fixed, tmp_path):
    out = report.write_report(fixed, tmp_path / "r")
    text = (out / "index.md").read_text()
    assert "stays inside the sensor band on all 13 signals" in text
    assert "## Where the twin fails" not in text and "Heat entering" not in text
    assert report.hints(fixed) == []


def _small(res, names=("compressor_outlet_pressure", "shaft_speed", "air_mass_flow")):
    """The result cut down to a few signals (faster plots)."""
    return {"signals": {n: res["signals"][n] for n in names}, "overall": res["overall"],
            "_series": {"time": res["_series"]["time"], **{n: res["_series"][n] for n in names}}}


def test_atomic_replace_and_no_half_written_report(fixed, tmp_path, monkeypatch):
    fixed = _small(fixed)
    out = tmp_path / "r"
    report.write_report(fixed, out)
    (out / "marker").write_text("old report")
    calls = {"n": 0}
    real = report.plot_signal

    def boom(*a, **k):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("disk full")
        return real(*a, **k)
    monkeypatch.setattr(report, "plot_signal", boom)
    with pytest.raises(RuntimeError):
        report.write_report(fixed, out)
    assert (out / "marker").read_text() == "old report"      # the old report is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]  # no temp dir left behind
    monkeypatch.setattr(report, "plot_signal", real)
    report.write_report(fixed, out)
    assert not (out / "marker").exists() and (out / "index.md").is_file()   # replaced whole


def test_report_needs_series_and_a_directory(fixed, tmp_path):
    fixed = _small(fixed)
    with pytest.raises(ValueError):
        report.write_report({k: v for k, v in fixed.items() if k != "_series"}, tmp_path / "x")
    f = tmp_path / "file"
    f.write_text("")
    from mgt_twin.errors import UserError
    with pytest.raises(UserError):
        report.write_report(fixed, f)


def test_progress_bar_on_stderr(capsys):
    with Progress(enabled=True) as prog:
        adv = prog.stage("simulating")
        for k in range(5):
            adv(k / 4)
    err = capsys.readouterr().err
    assert "simulating" in err
    with Progress(enabled=False) as prog:
        prog.stage("reading bag")(0.5)
    assert capsys.readouterr().err == ""


def test_demo_hook(cfg, tmp_path, capsys, monkeypatch):
    """The demo's flow on the shipped data: calibrate (bench engine), compare, diagnose with
    --write-config, compare with the written config.  Lean: three candidates instead of the
    library and a 3-step calibration (the full demo runs both in full)."""
    from mgt_twin.cli import demo
    from mgt_twin.model.config import load_config

    def stub(res, name, path):             # the plots themselves are tested above; keep this one fast
        path.write_bytes(PNG)
    monkeypatch.setattr(report, "plot_signal", stub)
    out = demo.demo_hook(cfg, tmp_path, effects=["turbine_compressor_heat", "intake_heat_soak",
                                                 "compressor_deterioration"], max_nfev=3)
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 4, lines
    # 1. calibration lowers J on the bench engine's run and writes a loadable config
    assert lines[0].startswith("calibrate bags/bench_hot_start: J "), lines[0]
    j_before, j_after = (float(x) for x in lines[0].split(": J ")[1].split(",")[0].split(" -> "))
    assert j_after < 0.5 * j_before
    assert load_config(out["calibrated_config"]).provenance
    base_sig = out["baseline"]["signals"]
    inside = {k for k, v in base_sig.items() if v["within_uncertainty"]}
    # Why these three (not the code's own output): heat into the compressor, the effect hidden in
    # the bag, lowers p2 and with it every pressure up to the turbine inlet (paper, Fig. 7: "three
    # pressure values present a relative error higher than 2 %", the worst at the compressor
    # outlet) and heats the cycle; the speed is held by the IRB on the measured N_ref ("the
    # lowest error"), and the two pressures after the turbine sit at ambient plus the exhaust loss
    assert inside == {"shaft_speed", "turbine_outlet_pressure", "recuperator_hot_outlet_pressure"}, inside
    assert lines[1].startswith(f"compare bags/hot_start_heat (baseline): inside {len(inside)}/{len(base_sig)}")
    assert "compressor_outlet_pressure 2." in lines[1] and "OUT" in lines[1]
    # the diagnosis finds the hidden effect by itself and writes it into a config; the second
    # compare runs that config
    assert lines[2].startswith("diagnose bags/hot_start_heat: explained: turbine_compressor_heat:"), lines[2]
    found = load_config(tmp_path / "micro10_diagnosed.yaml")
    assert [e.split(":")[0] for e in found.effects] == ["turbine_compressor_heat"]
    assert "(--config micro10_diagnosed.yaml): inside 13/13" in lines[3] and "OUT" not in lines[3], lines[3]
    assert (tmp_path / "report_hot_start_heat" / "index.md").is_file()
    assert (tmp_path / "report_hot_start_heat_effect" / "index.md").is_file()
    assert json.loads((tmp_path / "compare_hot_start_heat.json").read_text()).keys() == {
        "baseline", "with micro10_diagnosed.yaml"}
    assert json.loads((tmp_path / "diagnosis_hot_start_heat.json").read_text())["verdict"] == "explained"
    assert out["baseline"]["overall"]["bag"] == "bags/hot_start_heat"
