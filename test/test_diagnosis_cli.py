"""``mgt-twin diagnose`` for people (report, written config) and the separating test, kept lean:
one 90 s bag in tmp_path, two or three candidates.

The bag here is recorded by the shipped engine itself: these tests check what the command
writes (the report, the config with the found effect, the separating scenario), not
generalisation -- that is ``test_diagnosis_pipeline.py`` (a different truth engine) and
``mgt-twin bench-diagnosis`` (the bench engine, calibrated per case).
"""
from __future__ import annotations

import json

import pytest

from mgt_twin.cli.main import main
from mgt_twin.diagnosis import diagnose, selection
from mgt_twin.diagnosis.benchmark import near_engine, record
from mgt_twin.diagnosis.objective import objective
from mgt_twin.diagnosis.separating import SCENARIOS, separating_test
from mgt_twin.effects import parse_effect, parse_effects
from mgt_twin.model.config import load_config
from mgt_twin.validation.compare import compare

HIDDEN = "recuperator_fouling:ua_scale=0.8"


@pytest.fixture(scope="module")
def fouled_bag(tmp_path_factory, cfg):
    from mgt_twin.io.synthetic_bench import bench_record
    out = tmp_path_factory.mktemp("diag_cli") / "bag"
    bench_record("diag_speed_step", out, [parse_effect(HIDDEN)], seed=21, cfg=cfg)
    return out


def test_report_and_write_config(fouled_bag, cfg, tmp_path, capsys):
    rep, wcfg, res_path = tmp_path / "rep", tmp_path / "found.yaml", tmp_path / "res.json"
    rc = main(["diagnose", str(fouled_bag), "--effects", "recuperator_fouling,recuperator_heat_loss",
               "--report", str(rep), "--write-config", str(wcfg), "--out", str(res_path)])
    assert rc == 0
    res = json.loads(res_path.read_text())
    assert res["verdict"] == "explained", res["message"]
    assert res["chosen"]["effects"] == ["recuperator_fouling"]
    # the report: verdict paragraph, the ranking of both candidates, before/after compare reports with plots
    text = (rep / "verdict.md").read_text()
    assert f"**Verdict: {res['verdict']}.**" in text and res["message"] in text
    assert "| recuperator_fouling:" in text and "| recuperator_heat_loss:" in text
    for side in ("before", "after"):
        assert (rep / side / "index.md").is_file(), side
        assert list((rep / side).rglob("*.png")), f"no plots in {side}"
    # the written config carries the found effect, and compare with it has the lower error
    found = load_config(wcfg)
    assert [s.split(":")[0] for s in found.effects] == ["recuperator_fouling"]
    j_base = objective(compare(fouled_bag, cfg)).j
    j_found = objective(compare(fouled_bag, found)).j
    assert j_found < 0.5 * j_base and j_found == pytest.approx(res["chosen"]["J"], abs=2e-3)
    err = capsys.readouterr().err
    assert "verdict: explained" in err


def test_ambiguous_verdict_names_the_separating_scenario(cfg, monkeypatch):
    """Two candidates whose fits on one steady hold differ by less than the noise floor in J
    (an instant intake heat path, J 0.40, and a lagged heat soak, J 0.73, for a hidden
    2 W/K path) are reported as ambiguous once their BIC counts as close (AMBIGUITY_BIC
    widened here: on this run the BIC does separate them), with the scenario that tells
    them apart and by how many bands; the point is what the verdict then carries."""
    rec, _ = record(near_engine(cfg), "diag_steady_hold", [parse_effect("turbine_compressor_heat:conductance_w_k=2")],
                    seed=4)
    monkeypatch.setattr(selection, "AMBIGUITY_BIC", 1e9)
    res = diagnose(rec, cfg, ["turbine_compressor_heat", "intake_heat_soak"])
    assert res["verdict"] == "ambiguous", res["message"]
    best = res["separating_test"]["best"]
    assert best["scenario"] in SCENARIOS
    assert best["difference_bands"] > 0
    assert f"separating test: {best['scenario']}" in res["message"]
    assert f"by {best['difference_bands']} bands" in res["message"]
    assert [a["effects"] for a in res["alternatives"]] == [["intake_heat_soak"]]


def test_separating_test_picks_the_scenario_with_the_larger_difference(cfg):
    """Recuperator fouling and a recuperator heat loss both warm the exhaust; the test finds
    a scenario where they differ by more than a band, and the table holds every scenario."""
    sets = [parse_effects(["recuperator_fouling:ua_scale=0.8"]), parse_effects(["recuperator_heat_loss:conductance_w_k=10"])]
    out = separating_test(cfg, sets, ["fouling", "heat loss"], scenarios=("diag_steady_hold", "diag_speed_step"))
    assert {r["scenario"] for r in out["table"]} == {"diag_steady_hold", "diag_speed_step"}
    best = out["best"]
    assert best["signals_over_one_band"] >= 1 and best["difference_bands"] > 1.0
    assert all((r["signals_over_one_band"], r["difference_bands"]) <= (best["signals_over_one_band"],
                                                                       best["difference_bands"]) for r in out["table"])
