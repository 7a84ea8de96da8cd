"""Cases on a Dask cluster (:mod:`mgt_twin.jobs.scaleout`, ``bench-diagnosis --workers N``).

In one process :func:`run` is a plain loop; on a local cluster of two worker processes the
benchmark's JSON is the single-process JSON, order included (timings aside); and a worker
killed with SIGKILL mid-run loses no case: the result is complete and the same.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import psutil
import pytest
from conftest import ROOT, assert_cli_refused, run_cli, untimed

from mgt_twin.jobs.scaleout import run

ARGS = ("bench-diagnosis", "--truth", "twin-variant", "--cases", "4", "--seed", "7", "--json")


def _double(x, k):
    return k * x


def _blas_threads(_item):
    from threadpoolctl import threadpool_info
    return sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})


def test_every_case_runs_with_one_blas_thread():
    """A BLAS reduction's result depends on its thread count: in this process as on a worker,
    a case sees one thread, whatever the machine has."""
    assert run(_blas_threads, [0]) == [[1]]


def test_run_in_process_keeps_the_order_and_reports_each():
    seen = []
    assert run(_double, [1, 2, 3], args=(10,), on_result=lambda i, r: seen.append((i, r))) == [10, 20, 30]
    assert seen == [(0, 10), (1, 20), (2, 30)]
    assert run(_double, [], args=(1,), workers=2) == []


def _start(tmp_path, name, *extra):
    return subprocess.Popen([sys.executable, "-m", "mgt_twin.cli.main", *ARGS, "--checkpoint",
                             str(tmp_path / f"{name}.json"), *extra], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    """The benchmark in one process: the reference JSON."""
    p = _start(tmp_path_factory.mktemp("single"), "single")
    out, err = p.communicate(timeout=900)
    assert p.returncode == 0, err[-3000:]
    return json.loads(out)


def test_two_workers_give_the_single_process_json(single, tmp_path):
    p = _start(tmp_path, "two", "--workers", "2")
    out, err = p.communicate(timeout=900)
    assert p.returncode == 0, err[-3000:]
    assert untimed(json.loads(out)) == untimed(single)
    assert [r["case"] for r in json.loads(out)["cases"]] == [0, 1, 2, 3]


def test_a_killed_worker_loses_no_case(single, tmp_path):
    ck = tmp_path / "killed.json"
    p = _start(tmp_path, "killed", "--workers", "2")
    killed = None
    try:
        end = time.monotonic() + 600
        while time.monotonic() < end and p.poll() is None and killed is None:
            # the worker processes: the client's children that multiprocessing spawned (the
            # nannies live in the client; its resource tracker is no worker)
            workers = [c for c in psutil.Process(p.pid).children(recursive=True)
                       if "spawn_main" in " ".join(c.cmdline())]
            if ck.exists() and json.loads(ck.read_text())["units"] and workers:
                killed = workers[-1].pid
                os.kill(killed, signal.SIGKILL)
            time.sleep(0.1)
        out, err = p.communicate(timeout=900)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate(timeout=30)
    assert killed is not None, "no worker to kill before the run ended"
    assert p.returncode == 0, err[-3000:]
    assert untimed(json.loads(out)) == untimed(single)


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    """Refused before any case: exit 2, the error one line naming the option and the address
    (after the line that names the checkpoint), no traceback, no result."""
    r = run_cli(*ARGS, "--scheduler", "tcp://127.0.0.1:9", "--checkpoint", str(tmp_path / "ck.json"), timeout=120)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines and lines[0].startswith("bench-diagnosis: checkpoint"), r.stderr
    assert_cli_refused(r.returncode, "\n".join(lines[1:]), r.stdout, "--scheduler", "tcp://127.0.0.1:9")
    assert r.stdout == "" and not (tmp_path / "ck.json").exists()
