"""Checkpoints of long runs (:mod:`mgt_twin.jobs.checkpoint`) and ``bench-diagnosis --resume``.

The store: units stored and read back, refusals (an existing checkpoint without
``--resume``, another run's key, another draw's spec, a torn or foreign file) each one
line.  The command: a ``bench-diagnosis`` killed with SIGKILL after its first finished case
and run again with ``--resume`` prints the JSON an uninterrupted run prints, timings aside.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, assert_cli_refused, assert_one_line, run_cli, untimed

from mgt_twin.errors import UserError
from mgt_twin.jobs.checkpoint import SCHEMA, Checkpoint, config_hash, default_path

KEY = {"command": "bench-diagnosis", "truth": "twin-variant", "seed": 3, "config": "abc", "mgt_twin": "0.1.0"}


def test_units_stored_as_they_finish_and_read_back(tmp_path):
    p = tmp_path / "ck.json"
    ck = Checkpoint(p, KEY, resume=False)
    assert ck.resumed == 0 and not p.exists()
    ck.put(0, {"case": 0, "faults": ("a:b=1",)}, {"verdict": "none", "J": 0.1234567890123})
    on_disk = json.loads(p.read_text())
    assert on_disk["schema"] == SCHEMA and on_disk["key"] == KEY and list(on_disk["units"]) == ["0"]
    again = Checkpoint(p, KEY, resume=True)
    assert again.resumed == 1
    assert again.get(0, {"case": 0, "faults": ["a:b=1"]}) == {"verdict": "none", "J": 0.1234567890123}
    assert again.get(1, {"case": 1}) is None
    again.finish()
    assert not p.exists()
    again.finish()                                  # gone already: nothing to do


def test_resume_with_no_checkpoint_starts_afresh(tmp_path):
    assert Checkpoint(tmp_path / "none.json", KEY, resume=True).resumed == 0


def test_an_existing_checkpoint_is_never_overwritten_without_resume(tmp_path):
    p = tmp_path / "ck.json"
    Checkpoint(p, KEY, resume=False).put(0, {"case": 0}, {"x": 1})
    before = p.read_bytes()
    with pytest.raises(UserError) as e:
        Checkpoint(p, KEY, resume=False)
    assert_one_line(e, str(p), "--resume", "1 finished cases")
    assert p.read_bytes() == before


@pytest.mark.parametrize("change", [{"seed": 4}, {"config": "abd"}, {"truth": "independent"}, {"mgt_twin": "0.2.0"}])
def test_another_runs_checkpoint_is_refused(tmp_path, change):
    p = tmp_path / "ck.json"
    Checkpoint(p, KEY, resume=False).put(0, {"case": 0}, {"x": 1})
    with pytest.raises(UserError) as e:
        Checkpoint(p, {**KEY, **change}, resume=True)
    assert_one_line(e, str(p), f"key.{next(iter(change))}")


def test_another_draws_case_is_refused(tmp_path):
    p = tmp_path / "ck.json"
    Checkpoint(p, KEY, resume=False).put(0, {"case": 0, "kind": "none"}, {"x": 1})
    ck = Checkpoint(p, KEY, resume=True)
    with pytest.raises(UserError) as e:
        ck.get(0, {"case": 0, "kind": "single"})
    assert_one_line(e, str(p), "units.0.spec")


@pytest.mark.parametrize("text", ["", "{not json", "[1, 2]", json.dumps({"schema": "other"}),
                                  json.dumps({"schema": SCHEMA, "key": KEY, "units": {"0": {"spec": 1}}}),
                                  json.dumps({"schema": SCHEMA, "key": [1], "units": {}})])
def test_a_torn_or_foreign_file_is_refused_in_one_line(tmp_path, text):
    p = tmp_path / "ck.json"
    p.write_text(text)
    with pytest.raises(UserError) as e:
        Checkpoint(p, KEY, resume=True)
    assert_one_line(e, str(p))
    assert p.read_text() == text


def test_a_folder_that_cannot_take_it_is_one_line_before_any_work(tmp_path):
    from mgt_twin.errors import OutputError
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError) as e:                 # a path below a file
        Checkpoint(blocker / "ck.json", KEY, resume=False)
    assert_one_line(e, "--checkpoint")
    with pytest.raises(OutputError) as e:                 # /proc cannot hold a temporary file
        Checkpoint(Path("/proc/mgt_twin_ck.json"), KEY, resume=False)
    assert_one_line(e, "--checkpoint")


def test_default_path_is_per_run_in_the_cache(cfg):
    from mgt_twin.jobs.checkpoint import cache_base
    from mgt_twin.model import jitcache
    a, b = default_path("bench-diagnosis", KEY), default_path("bench-diagnosis", {**KEY, "seed": 4})
    assert cache_base() == jitcache.configure().parent          # beside the kernel cache
    assert a.parent == cache_base() / "checkpoints" and a != b
    assert config_hash(cfg) == config_hash(cfg.replace()) != config_hash(cfg.replace(**{"ambient.t_k": 290.0}))


# -- the command ----------------------------------------------------------------------------
ARGS = ("bench-diagnosis", "--truth", "twin-variant", "--cases", "3", "--seed", "5", "--json")


def _start(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "mgt_twin.cli.main", *args], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def test_bench_diagnosis_killed_and_resumed_prints_the_uninterrupted_json(tmp_path):
    ck = tmp_path / "ck.json"
    proc = _start(*ARGS, "--checkpoint", str(ck))
    try:
        end = time.monotonic() + 600
        while time.monotonic() < end and proc.poll() is None:
            if ck.exists() and json.loads(ck.read_text())["units"]:
                break
            time.sleep(0.1)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=30)
    done = len(json.loads(ck.read_text())["units"])
    assert 1 <= done < 3, done
    # the resumed run and an uninterrupted one side by side (2 cores)
    again = _start(*ARGS, "--checkpoint", str(ck), "--resume")
    whole = _start(*ARGS, "--checkpoint", str(tmp_path / "whole.json"))
    (a_out, a_err), (w_out, w_err) = again.communicate(timeout=900), whole.communicate(timeout=900)
    assert again.returncode == 0 and whole.returncode == 0, (a_err[-2000:], w_err[-2000:])
    assert f"{done} finished cases resumed" in a_err
    assert a_err.count(" checkpoint  ") == done, a_err           # the resumed cases, named so
    assert untimed(json.loads(a_out)) == untimed(json.loads(w_out))
    assert not ck.exists()                                        # complete: the checkpoint went


def test_bench_diagnosis_refuses_a_checkpoint_it_would_overwrite(tmp_path):
    ck = tmp_path / "ck.json"
    ck.write_text(json.dumps({"schema": SCHEMA, "key": {}, "units": {}}))
    r = run_cli(*ARGS, "--checkpoint", str(ck), timeout=120)
    assert_cli_refused(r.returncode, r.stderr, r.stdout, str(ck), "--resume")
    r = run_cli(*ARGS, "--checkpoint", str(ck), "--resume", timeout=120)
    assert_cli_refused(r.returncode, r.stderr, r.stdout, str(ck), "key.")
    assert json.loads(ck.read_text()) == {"schema": SCHEMA, "key": {}, "units": {}}
    r = run_cli(*ARGS, "--checkpoint", "-", timeout=120)
    assert_cli_refused(r.returncode, r.stderr, r.stdout, "--checkpoint")
    assert Path(ck).exists()
