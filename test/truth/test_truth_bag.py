"""Bags of the truth engine on the twin's topic contract, read back by the twin's own reader;
the command line."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mgt_truth
from mgt_truth import cli
from mgt_twin.io.bag import read_bag
from mgt_twin.model.config import load_config
from mgt_twin.model.contract import load_contract

ROOT = Path(__file__).resolve().parents[2]
DURATION_S = 20.0


@pytest.fixture(scope="module")
def run():
    return mgt_truth.simulate("load_holds", engine=2, duration_s=DURATION_S, ambient_c=5.0,
                              faults=["turbine_wear:eta_scale=0.97,flow_scale=1.02,t_on_s=8",
                                      "fuel_mass_flow.scale:factor=0.97"])


def test_bag_reads_back_with_every_sample(run, tmp_path):
    path = run.record(11, tmp_path / "bag")
    rec = read_bag(path, load_config())
    n = int(DURATION_S * 10) + 1
    assert rec.n == n and not rec.gaps and not rec.missing
    assert np.allclose(rec.time, np.arange(n) * 0.1, atol=1e-9)
    assert set(rec.signals) == set(load_contract().signals)
    meas = run.measured(11)
    for name, x in rec.signals.items():
        assert rec.mask[name].all(), name
        assert np.allclose(x, meas[name], rtol=1e-12, atol=1e-9), name
    assert np.allclose(rec.commands["n_ref_rpm"], run.commands["n_ref_rpm"])
    assert np.allclose(rec.commands["tot_ref_k"], run.commands["tot_ref_k"], atol=1e-9)
    assert np.array_equal(rec.commands["fuel_closed_loop"], run.commands["fuel_closed_loop"])
    md = rec.metadata
    assert md["generator"] == "mgt_truth" and md["engine"] == 2 and md["seed"] == 11
    assert md["schedule"]["name"] == "load_holds" and md["ambient"]["t_c"] == 5.0
    assert [f["twin_name"] for f in md["faults"]] == ["turbine_deterioration", "fuel_mass_flow.scale"]
    assert md["faults"][0]["params"] == {"eta_scale": 0.97, "flow_scale": 1.02} and md["faults"][0]["t_on_s"] == 8.0


def test_many_seeds_from_one_simulation(run, tmp_path):
    paths = mgt_truth.record_many(run, [1, 2], tmp_path)
    a, b = (read_bag(p, load_config()) for p in paths)
    tot_a, tot_b = a.signals["turbine_outlet_temperature"], b.signals["turbine_outlet_temperature"]
    assert not np.array_equal(tot_a, tot_b)
    assert abs(np.mean(tot_a - tot_b)) < 0.5          # same run, different noise
    again = run.record(1, tmp_path / "again")
    c = read_bag(again, load_config())
    assert all(np.array_equal(a.signals[k], c.signals[k]) for k in a.signals)


def test_input_fault_corrupts_the_reading_not_the_engine(run):
    healthy_fuel = run.true["fuel_mass_flow"]
    meas = run.measured(0, noise=False)
    assert np.allclose(meas["fuel_mass_flow"], 0.97 * healthy_fuel, rtol=1e-12)


@pytest.mark.parametrize("argv,where", [
    (["record", "--schedule", "nope", "--out", "x"], "--schedule"),
    (["record", "--schedule", "speed_steps", "--engine", "3", "--out", "x"], "--engine"),
    (["record", "--schedule", "speed_steps", "--fault", "nosuch", "--out", "x"], "--fault"),
    (["record", "--schedule", "speed_steps", "--fault", "recuperator_fouling:htc_scale=abc", "--out", "x"], "htc_scale"),
    (["record", "--schedule", "speed_steps", "--fault", "recuperator_fouling:ua=0.8", "--out", "x"], "ua"),
    (["record", "--schedule", "speed_steps", "--fault", "shaft_speed.bias", "--out", "x"], "offset"),
    (["record", "--schedule", "speed_steps", "--duration", "-5", "--out", "x"], "--duration"),
    (["record", "--schedule", "speed_steps", "--ambient-c", "80", "--out", "x"], "--ambient-c"),
    (["record", "--schedule", "speed_steps", "--duration", "abc", "--out", "x"], "--duration"),
    (["simulate", "--schedule", "hot_start", "--ambient-pa", "5", "--engine", "2"], "--ambient-pa"),
    (["record", "--schedule", "speed_steps", "--seed", "-1", "--out", "x"], "--seed"),
    (["record", "--schedule", "speed_steps"], "--out"),
])
def test_cli_bad_input_is_one_line_exit_2(argv, where, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                  # nothing may be written, but if it were: not in the checkout
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(cli.main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:") and where in err, err


def test_cli_records_a_bag(tmp_path):
    out = tmp_path / "cli_bag"
    cmd = [sys.executable, "-m", "mgt_truth", "record", "--schedule", "speed_steps", "--engine", "1", "--duration",
           "10", "--seed", "4", "--fault", "bearing_windage_loss:friction_scale=2", "--out", str(out)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(out)
    rec = read_bag(out, load_config())
    assert rec.n == 101 and rec.metadata["faults"][0]["name"] == "bearing_wear"
    # the output exists now: a second call refuses it in one line, exit 2, no traceback
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and proc.stderr.startswith("error:")
