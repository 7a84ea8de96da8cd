"""Where a graph runs: localhost discovery and a ROS_DOMAIN_ID of its own.

Every process that starts rclpy gets :func:`localhost_environ` (directly, or through
:func:`ros_env` for a child process): ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, so no
traffic leaves this host, and the Fast DDS profile ``config/fastdds_localhost.xml``
(``FASTDDS_DEFAULT_PROFILES_FILE``), which keeps user data on UDP loopback instead of
shared memory: a SIGKILLed peer can wedge a live process for good through Fast DDS's
shared-memory transport (the profile's comment has the measurements).  Tests,
benchmarks and replays take a :class:`DomainLease`, so two graphs on one host never see
each other's topics.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import MutableMapping

RANGE_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
PROFILE_ENV = "FASTDDS_DEFAULT_PROFILES_FILE"


def localhost_environ(env: MutableMapping[str, str], force_range: bool = True) -> MutableMapping[str, str]:
    """Set the localhost discovery range (``force_range``; else only if unset) and, if no
    Fast DDS profile file is named yet, the shipped one, in ``env`` (``os.environ`` before
    the first rclpy context of a process: Fast DDS reads its profile file once).

    The profile only under the LOCALHOST range: its loopback data locators would make a
    node that a user runs on another range (``ros2 run`` with
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``, a twin beside a bench PC) discoverable but
    unreachable from other hosts.  An install without the shipped file
    (``test_packaging.py`` checks it is installed) gets Fast DDS's defaults rather than an
    error line from every process."""
    from ..paths import fastdds_profile
    if force_range:
        env[RANGE_ENV] = "LOCALHOST"
    else:
        env.setdefault(RANGE_ENV, "LOCALHOST")
    profile = fastdds_profile()
    if env[RANGE_ENV] == "LOCALHOST" and not env.get(PROFILE_ENV) and profile.is_file():
        env[PROFILE_ENV] = str(profile)
    return env


def ros_env(domain_id: int | None = None, base: dict | None = None) -> dict:
    """Environment for a process that starts rclpy: :func:`localhost_environ`, own domain id."""
    env = localhost_environ(dict(os.environ if base is None else base))
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    return env


class DomainLease:
    """A ROS_DOMAIN_ID no other process on this host holds (``flock`` on a lock file).

    Tests and benchmarks that start a graph take one (``with DomainLease() as dom:``), so
    two runs at once -- pytest workers, another checkout's tests, a benchmark -- never
    share a domain and see each other's topics.  A pid-derived id can collide; a lease
    cannot (among processes that use it).  The lock is released when the lease is
    closed or the process dies.
    """

    LO, HI = 1, 100                 # Fast DDS port ranges are safe for 0..101 on Linux

    def __init__(self, lock_dir: str | None = None):
        import fcntl
        import random
        import tempfile
        d = Path(lock_dir or os.path.join(tempfile.gettempdir(), "mgt_twin_ros_domains"))
        d.mkdir(parents=True, exist_ok=True)
        ids = list(range(self.LO, self.HI + 1))
        random.Random(os.getpid() ^ int.from_bytes(os.urandom(4), "little")).shuffle(ids)
        for i in ids:
            fh = open(d / f"{i}.lock", "a+")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                continue
            self.domain_id, self._fh = i, fh
            return
        raise RuntimeError(f"no free ROS_DOMAIN_ID in {self.LO}..{self.HI} (locks in {d})")

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> int:
        return self.domain_id

    def __exit__(self, *exc) -> None:
        self.close()
