"""CLI: sensitivity JSON, bench keys, and one-line errors with exit code 2 for bad input."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, assert_one_line, run_cli

PAPER = {"compressor": {"1": 0.36, "5": 1.92, "10": 4.15}, "turbine": {"1": 0.58, "5": 3.01, "10": 6.24}}


def test_sensitivity_within_30_percent_of_paper():
    proc = run_cli("sensitivity", "--json")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    for comp, vals in PAPER.items():
        for k, ref in vals.items():
            assert res[comp][k] > 0
            assert res[comp][k] == pytest.approx(ref, rel=0.30), (comp, k, res[comp][k])
    # the turbine matters more than the compressor, as in the paper
    assert all(res["turbine"][k] > res["compressor"][k] for k in ("1", "5", "10"))


def _config_copy(tmp_path: Path) -> Path:
    """A copy of the engine config with its map files, to break one thing at a time."""
    shutil.copytree(ROOT / "config", tmp_path / "config")
    return tmp_path / "config" / "micro10.yaml"


def _assert_one_line_error(proc, *needles: str) -> None:
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in err
    assert_one_line(err, *needles)


def _edit(path: Path, section: str, key: str, value) -> None:
    text = path.read_text()
    pat = re.compile(rf"(^{section}:\n(?:(?:  .*|\s*)\n)*?  {key}:\s*\{{value:\s*)([^,]+)(,)", re.M)
    text, n = pat.subn(lambda m: f"{m.group(1)}{value}{m.group(3)}", text, count=1)
    assert n == 1
    path.write_text(text)


@pytest.mark.parametrize("value, expected", [("-0.5", "a number > 0"), ("abc", "a number > 0"), (".nan", "a number > 0")])
def test_bad_parameter_value(tmp_path, value, expected):
    cfg = _config_copy(tmp_path)
    _edit(cfg, "shaft", "inertia_kg_m2", value)
    _assert_one_line_error(run_cli("steady", "--json", "--config", str(cfg)), "micro10.yaml", "shaft.inertia_kg_m2", expected)


def test_missing_parameter(tmp_path):
    cfg = _config_copy(tmp_path)
    text = "\n".join(ln for ln in cfg.read_text().splitlines() if not ln.strip().startswith("eta_cc:"))
    cfg.write_text(text)
    _assert_one_line_error(run_cli("steady", "--config", str(cfg)), "micro10.yaml", "combustor.eta_cc", "missing")


def test_missing_config_file(tmp_path):
    _assert_one_line_error(run_cli("steady", "--config", str(tmp_path / "nope.yaml")), "nope.yaml")


def test_unknown_scenario(tmp_path):
    _assert_one_line_error(run_cli("simulate", "--scenario", "cold_crank", "--out", str(tmp_path / "x.csv")),
                           "--scenario", "cold_crank", "hot_start")
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("kind, field", [("compressor", "pr_minus_one_norm"), ("turbine", "speed")])
def test_non_monotonic_map(tmp_path, kind, field):
    cfg = _config_copy(tmp_path)
    mpath = cfg.parent / "maps" / f"{kind}.yaml"
    doc = yaml.safe_load(mpath.read_text())
    if field == "speed":
        doc["speed"][2], doc["speed"][3] = doc["speed"][3], doc["speed"][2]
    else:
        row = doc[field][4]
        row[5], row[6] = row[6], row[5]
    mpath.write_text(yaml.safe_dump(doc))
    _assert_one_line_error(run_cli("steady", "--config", str(cfg)), f"{kind}.yaml", field)


def test_simulate_writes_csv_and_plot(tmp_path):
    out, png = tmp_path / "hs.csv", tmp_path / "hs.png"
    proc = run_cli("simulate", "--scenario", "hot_start", "--out", str(out), "--plot", str(png))
    assert proc.returncode == 0, proc.stderr
    lines = out.read_text().splitlines()
    assert lines[0].startswith("time_s,speed_rpm")
    assert len(lines) == 1 + 4001                      # 400 s at 10 Hz, both ends included
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))


def test_bench_json_keys():
    proc = run_cli("bench", "--json", "--repeats", "1", "--ensemble-n", "8", "--no-live", "--no-studies")
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    assert res["realtime_factor"] > 0 and res["ensemble_sim_seconds_per_second"] > 0
    assert res["ensemble_n"] == 8
    assert res["steady_point_ms"] > 0 and res["cli_help_seconds"] > 0 and "load_average_1min" in res


def test_bench_against_refuses_a_bad_revision_before_any_work():
    proc = run_cli("bench", "--json", "--no-live", "--no-studies", "--against", "no-such-rev-0123")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "--against" in proc.stderr and "no-such-rev-0123" in proc.stderr and not proc.stdout
    proc = run_cli("bench", "--base", "HEAD")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "--against" in proc.stderr, proc.stderr
    proc = run_cli("bench", "--against-ensemble")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "--against-ensemble" in proc.stderr, proc.stderr
    assert not proc.stdout


def test_bench_against_times_a_tree_and_its_ensemble_in_a_fresh_interpreter():
    """What each round of ``--against`` measures: the step of one engine and, with
    ``--against-ensemble``, the engines of one ensemble run -- here for this tree, 2 engines.
    (A figure, not a speed: the speed goals live in ``mgt-twin bench --json``.)"""
    from mgt_twin.studies.revision_bench import _time_tree
    step_s, ens = _time_tree(None, 1, 2)
    assert 0.0 < step_s < 1e-3 and ens is not None and ens > 0.0
    step_s, ens = _time_tree(None, 1)
    assert 0.0 < step_s < 1e-3 and ens is None


def test_bench_against_exports_the_tree_of_a_commit(tmp_path):
    """The tree ``--against`` times is the commit's own (git archive), not the working copy."""
    from mgt_twin.studies.revision_bench import export_revision
    sha = export_revision("HEAD", tmp_path / "tree")
    assert len(sha) == 40
    head = subprocess.run(["git", "-C", str(ROOT), "show", "HEAD:mgt_twin/studies/benchmark.py"],
                          capture_output=True, check=True).stdout
    assert (tmp_path / "tree" / "mgt_twin" / "studies" / "benchmark.py").read_bytes() == head
    assert (tmp_path / "tree" / "config" / "micro10.yaml").is_file() and not (tmp_path / "tree.tar").exists()
