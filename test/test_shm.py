"""mgt_twin.ros.shm.clean_dead_segments: removes the Fast DDS segments of dead processes,
never a live one's.

In a folder of this test (not /dev/shm): three segment + lock-file pairs laid out as Fast
DDS does (``fastdds_<16 hex>`` and ``fastdds_<hex>_el``).  One lock is held (``flock``, as
Fast DDS holds it) by a child process that lives through the clean; one is held by a child
killed with SIGKILL before it (its lock goes with it, as a killed node's does); one was never
held.  The two dead ones go, the live one and an unrelated file stay; a port file is left
alone.  Then against the real /dev/shm: a live rclpy process's own segment survives a clean.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

from mgt_twin.ros.shm import clean_dead_segments

HOLD = textwrap.dedent("""
    import fcntl, os, sys, time
    fd = os.open(sys.argv[1], os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    print("locked", flush=True)
    time.sleep(600)
""")


def _holder(lock: Path) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(lock)], stdout=subprocess.PIPE, text=True,
                         start_new_session=True)
    assert p.stdout.readline().strip() == "locked"
    return p


def _kill(p: subprocess.Popen) -> None:
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    p.wait()


def test_clean_removes_dead_segments_only(tmp_path):
    names = {"live": "fastdds_00000000000000aa", "killed": "fastdds_00000000000000bb",
             "never": "fastdds_00000000000000cc"}
    for n in names.values():
        (tmp_path / n).write_bytes(b"\0" * 64)
        (tmp_path / f"{n}_el").write_bytes(b"")
    (tmp_path / "fastdds_port7000").write_bytes(b"")
    (tmp_path / "fastdds_port7000_el").write_bytes(b"")
    (tmp_path / "other_el").write_bytes(b"")
    live = _holder(tmp_path / f"{names['live']}_el")
    killed = _holder(tmp_path / f"{names['killed']}_el")
    try:
        _kill(killed)
        assert clean_dead_segments(tmp_path) == 2
        left = sorted(p.name for p in tmp_path.iterdir())
        assert left == sorted([names["live"], f"{names['live']}_el", "fastdds_port7000", "fastdds_port7000_el",
                               "other_el"]), left
        assert clean_dead_segments(tmp_path) == 0
    finally:
        _kill(live)
        _kill(killed)
    assert clean_dead_segments(tmp_path) == 1            # the live one, once its owner is gone


def test_clean_keeps_a_live_rclpy_process_segment():
    from mgt_twin.ros.domain import DomainLease, ros_env
    shm = Path("/dev/shm")
    with DomainLease() as dom:
        p = subprocess.Popen([sys.executable, "-c", "import os, sys, time\n"
                              "from mgt_twin.ros.runtime import LocalNode\n"
                              "ln = LocalNode('shm_probe', int(os.environ['ROS_DOMAIN_ID']))\n"
                              "print('up', flush=True)\ntime.sleep(600)\n"],
                             env=ros_env(dom), stdout=subprocess.PIPE, text=True, start_new_session=True)
        try:
            assert p.stdout.readline().strip() == "up"
            # its own lock files: the ones it has open (other processes may come and go meanwhile)
            fds = Path(f"/proc/{p.pid}/fd")
            mine = {Path(os.readlink(f)).name for f in fds.iterdir() if os.path.exists(f)}
            mine = {m for m in mine if m.startswith("fastdds_") and m.endswith("_el") and "port" not in m}
            assert mine, "the rclpy process holds no Fast DDS segment lock"
            clean_dead_segments(shm)
            assert all((shm / m).exists() and (shm / m[:-3]).exists() for m in mine), mine
        finally:
            _kill(p)
