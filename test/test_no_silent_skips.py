"""CI must not pass on skipped tests: under MGT_TWIN_NO_SKIPS=1 (set by .ci/run) a skip fails.

Runs pytest on two synthetic test modules with this suite's conftest: one that skips at
import (``importorskip`` of a missing package, as the ROS suites do without rclpy) and
one that skips inside a test.  Both must turn the run red with the flag, and stay plain
skips without it.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _run(tmp_path: Path, flag: bool) -> subprocess.CompletedProcess:
    shutil.copy(HERE / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_mod_skip.py").write_text(
        "import pytest\nrclpy_like = pytest.importorskip('no_such_ros_module_for_this_test')\n"
        "def test_a():\n    pass\n")
    # the skip under test: a synthetic module in tmp_path (never collected by this suite),
    # which the guard in conftest.py must turn into a failure under MGT_TWIN_NO_SKIPS=1
    (tmp_path / "test_fn_skip.py").write_text(
        "import pytest\ndef test_b():\n"
        "    pytest.skip('written into tmp_path by the guard test: MGT_TWIN_NO_SKIPS=1 must fail it')\n"
        "def test_c():\n    pass\n")
    env = dict(os.environ)
    env.pop("MGT_TWIN_NO_SKIPS", None)
    if flag:
        env["MGT_TWIN_NO_SKIPS"] = "1"
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:xdist", "-p", "no:cacheprovider",
                           str(tmp_path)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)


def test_skips_fail_the_run_in_ci(tmp_path):
    r = _run(tmp_path, flag=True)
    assert r.returncode != 0, r.stdout
    assert "skipped module is a failure" in r.stdout and "no_such_ros_module_for_this_test" in r.stdout


def test_skips_are_listed_without_the_flag(tmp_path):
    r = _run(tmp_path, flag=False)
    assert r.returncode == 0, r.stdout
    assert "SKIPPED" in r.stdout and "MGT_TWIN_NO_SKIPS=1 must fail it" in r.stdout
