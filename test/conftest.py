"""Shared fixtures: the shipped config, a cached nominal steady point and scenario runs."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# every rclpy context a test makes in this process: localhost discovery and the shipped Fast
# DDS profile (user data on UDP loopback; mgt_twin.ros.domain), set before the first one
from mgt_twin.model.layout import Y  # noqa: E402
from mgt_twin.ros.domain import localhost_environ  # noqa: E402

localhost_environ(os.environ)


def pytest_sessionfinish(session, exitstatus):
    """The fault tests SIGKILL dozens of nodes; each leaves a 0.55 MB Fast DDS segment in
    /dev/shm (``mgt_twin.ros.shm``): remove those of dead processes."""
    from mgt_twin.ros.shm import clean_dead_segments
    clean_dead_segments()


def pytest_configure(config):
    """In CI (``CI`` set) a missing rclpy is an error, not a silent skip of every ROS test
    (they use ``pytest.importorskip("rclpy")`` so a machine without ROS can still run the
    rest locally; run pytest with ``-rs`` to list any skip)."""
    if os.environ.get("CI"):
        try:
            import rclpy  # noqa: F401
        except ImportError as exc:
            raise pytest.UsageError(f"CI is set but rclpy cannot be imported ({exc}): the ROS tests would be "
                                    "skipped") from None


# --- the kernel against a reference: its recorded outputs, or another build of it -----------
BASELINE_COLS = 49            # Y.TIME .. Y.TOT_REF: the outputs every model version has
REFERENCE = ROOT / "test" / "data" / "kernel_reference.json"   # tools/record_kernel_reference.py
# Tolerance against the recorded reference, which another machine may have written.  The
# same source compiled for another CPU (or linked to another BLAS kernel) may round the
# last bits of a few operations differently; the iterations then stop on the same root
# one step apart.  The loosest stop is the matching's (simulation.matching_tolerance,
# 1e-9 of the flow), so outputs may move by that much relative; REF_RTOL leaves 10x.
# Columns that pass through zero (rates, power at idle) are judged against their largest
# magnitude over the run; the matching residual, which is anything below that tolerance,
# against twice the tolerance.
REF_RTOL = 1e-8
REF_ATOL = np.full(BASELINE_COLS, 1e-12)
REF_ATOL[Y.MATCH_RESIDUAL] = 2e-9


def baseline_cols(y: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(y[..., :BASELINE_COLS])


def assert_near_reference(got: np.ndarray, want: np.ndarray, scale: np.ndarray, what: str) -> None:
    """|got - want| <= REF_RTOL * max(|want|, scale of its column), column by column.

    ``scale`` is each column's typical magnitude over the run, so a column that crosses zero
    (a rate, a residual) is judged against the size of what it is made of."""
    bound = REF_RTOL * np.maximum(np.abs(want), scale) + REF_ATOL
    bad = np.argwhere(~(np.abs(got - want) <= bound))
    if len(bad):
        idx = tuple(bad[0])
        col = Y(idx[-1]).name
        raise AssertionError(f"{what}: {len(bad)} values off the reference, first {col} at {idx}: "
                             f"{got[idx]!r} against {want[idx]!r} (bound {bound[idx]:.3g})")


@pytest.fixture(scope="session")
def cfg():
    from mgt_twin.model.config import load_config
    return load_config(ROOT / "config" / "micro10.yaml")


@pytest.fixture(scope="session")
def nominal(cfg):
    from mgt_twin.model.steady import steady_state
    return steady_state(cfg)


@pytest.fixture(scope="session")
def hot_start(cfg):
    from mgt_twin.model.simulate import run_scenario
    return run_scenario("hot_start", cfg)


@pytest.fixture(scope="session")
def speed_steps(cfg):
    from mgt_twin.model.simulate import run_scenario
    return run_scenario("speed_steps", cfg)


def run_cli(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run ``mgt-twin`` as a user would (a fresh interpreter)."""
    return subprocess.run([sys.executable, "-m", "mgt_twin.cli.main", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


# -- no silent skips ------------------------------------------------------------------------
# The ROS suites skip (importorskip) where rclpy is missing, which is right on a laptop
# without ROS but would hide a broken install in CI.  With MGT_TWIN_NO_SKIPS=1 (set by
# .ci/run) every skip is reported as a failure instead, naming its reason.
NO_SKIPS = os.environ.get("MGT_TWIN_NO_SKIPS", "") not in ("", "0")


def untimed(obj):
    """A command's JSON with every timing (a key naming seconds) taken out: what two runs of
    the same work must agree on (a resumed and an uninterrupted run, one process and a cluster)."""
    if isinstance(obj, dict):
        return {k: untimed(v) for k, v in obj.items() if "seconds" not in k}
    if isinstance(obj, list):
        return [untimed(v) for v in obj]
    return obj


def assert_one_line(message, *words: str) -> str:
    """``message`` (an exception, a pytest ``ExceptionInfo`` or text) is one non-empty line
    that holds every one of ``words``: the form of every refusal of bad input (the file, the
    field, what was expected).  Returns the line."""
    if hasattr(message, "value") and isinstance(message.value, BaseException):
        message = message.value
    msg = str(message)
    assert msg and "\n" not in msg and "\r" not in msg, f"not one line: {msg!r}"
    assert "Traceback" not in msg, msg
    for w in words:
        assert w in msg, (w, msg)
    return msg


def assert_cli_refused(rc: int, err: str, out: str = "", *words: str) -> str:
    """A command refused bad input: exit code 2, one ``error:`` line on stderr holding every
    one of ``words``, no traceback anywhere.  Returns the line."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, (rc, err[-2000:])
    assert "Traceback" not in err and "Traceback" not in out, err[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error:"), err[-2000:]
    return assert_one_line(lines[0], *words)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if NO_SKIPS and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped test is a failure under MGT_TWIN_NO_SKIPS=1 (CI): {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    """A module that skips at import (``importorskip`` at the top) fails the run too."""
    outcome = yield
    report = outcome.get_result()
    if NO_SKIPS and report.skipped:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped module is a failure under MGT_TWIN_NO_SKIPS=1 (CI): {reason}"


def start_launcher(dom: int, *args: str) -> subprocess.Popen:
    """The launcher in a process group of its own, dying with this test process
    (PR_SET_PDEATHSIG: a killed test run leaves neither the launcher nor its nodes)."""
    from mgt_twin.ros.domain import ros_env
    from mgt_twin.ros.launcher import _child_setup
    code = ("import sys; from mgt_twin.ros.launcher import main; sys.exit(main(sys.argv[1:]))")
    return subprocess.Popen([sys.executable, "-c", code, "--domain-id", str(dom), *args], cwd=ROOT,
                            env=ros_env(dom), preexec_fn=_child_setup(os.getpid(), 0), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def stop_launcher(proc: subprocess.Popen) -> str:
    """Stop the launcher (SIGINT, then SIGKILL of its group); its output (idempotent)."""
    if hasattr(proc, "_mgt_out"):
        return proc._mgt_out
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
    else:
        out, _ = proc.communicate()
    try:                                        # anything left of the group
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc._mgt_out = out
    return out


def spin_until(executor, cond, timeout: float) -> bool:
    """Spin ``executor`` until ``cond()`` holds or ``timeout`` wall seconds pass; ``cond()``."""
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        executor.spin_once(timeout_sec=0.05)
    return cond()
