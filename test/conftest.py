"""Shared fixtures: the shipped config, a cached nominal steady point and scenario runs."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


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


@pytest.fixture(scope="session")
def cfg():
    from mgt_twin.io.config import load_config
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
