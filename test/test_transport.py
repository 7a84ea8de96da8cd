"""The DDS transport between the graph's processes: user data on UDP loopback, never on
Fast DDS's shared memory (``config/fastdds_localhost.xml``, set by
``mgt_twin.ros.domain.localhost_environ``).

Why it matters: with shared memory a SIGKILLed peer can wedge a live process for good
(``tools/dds_wedge.py``; docs/benchmarks.md, "ROS transport").  Checked here the way it can
be seen from outside: two processes with the environment every node gets
(:func:`mgt_twin.ros.domain.ros_env`) exchange messages, and neither has mapped a Fast
DDS shared-memory *port* (``/dev/shm/fastdds_port*``: a port is mapped by its owner and
by every process that pushes data into it).  The control run -- the same two processes
with a Fast DDS profile file that sets nothing -- must map them, so the check can fail
(and would tell if rmw_fastrtps stopped adding shared memory under the LOCALHOST range).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from mgt_twin.ros.domain import PROFILE_ENV, RANGE_ENV, DomainLease, localhost_environ, ros_env

PEER = textwrap.dedent("""
    import json, os, sys, time
    from std_msgs.msg import Float64
    from mgt_twin.ros.messages import loop_qos
    from mgt_twin.ros.runtime import LocalNode
    ln = LocalNode(f"transport_probe_{os.getpid()}", int(os.environ["ROS_DOMAIN_ID"]))
    me, peer = float(os.getpid()), []
    pub = ln.node.create_publisher(Float64, "transport_probe", loop_qos(latched=True))
    ln.node.create_subscription(Float64, "transport_probe",
                                lambda m: peer.append(m.data) if m.data != me else None, loop_qos(latched=True))
    end = time.monotonic() + float(sys.argv[1])
    while time.monotonic() < end and len(peer) < 200:
        pub.publish(Float64(data=me))
        ln.ex.spin_once(timeout_sec=0.01)
    t_done = time.monotonic() + 1.0          # go on a little: the other side may still be counting
    while time.monotonic() < t_done:
        pub.publish(Float64(data=me))
        ln.ex.spin_once(timeout_sec=0.01)
    maps = open("/proc/self/maps").read().splitlines()
    ports = sorted({l.split()[-1] for l in maps if "/dev/shm/fastdds_port" in l})
    print(json.dumps({"from_peer": len(peer), "shm_ports": ports}), flush=True)
""")
TIMEOUT_S = 60.0


def _pair(env: dict) -> list[dict]:
    procs = [subprocess.Popen([sys.executable, "-c", PEER, str(TIMEOUT_S)], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True, start_new_session=True) for _ in range(2)]
    try:
        out = [p.communicate(timeout=TIMEOUT_S + 30)[0] for p in procs]
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
    return [json.loads(o.strip().splitlines()[-1]) for o in out]


def test_graph_processes_exchange_data_without_shared_memory_ports(tmp_path):
    with DomainLease() as dom:
        env = ros_env(dom)
        assert env[PROFILE_ENV].endswith("fastdds_localhost.xml") and os.path.isfile(env[PROFILE_ENV]), env[PROFILE_ENV]
        res = _pair(env)
        assert all(r["from_peer"] > 0 for r in res), f"no data between the two processes in {TIMEOUT_S} s: {res}"
        assert all(r["shm_ports"] == [] for r in res), f"shared-memory ports mapped with the shipped profile: {res}"

        control = tmp_path / "no_settings.xml"
        control.write_text('<?xml version="1.0"?>\n<dds xmlns="http://www.eprosima.com"><profiles>'
                           '<participant profile_name="unused"/></profiles></dds>\n')
        res0 = _pair({**env, PROFILE_ENV: str(control)})
        assert all(r["from_peer"] > 0 for r in res0), res0
        if not all(r["shm_ports"] for r in res0):
            pytest.fail(f"control: without the profile no shared-memory port was mapped ({res0}): rmw_fastrtps no "
                        "longer adds shared memory under the LOCALHOST range, or this check no longer sees it")


def test_profile_only_under_the_localhost_range():
    """A node run by a user on another discovery range keeps Fast DDS's network locators
    (the loopback profile would make it unreachable from other hosts); a profile the user
    names is never replaced; the project's own processes always get the range and profile."""
    assert PROFILE_ENV not in localhost_environ({RANGE_ENV: "SUBNET"}, force_range=False)
    mine = {PROFILE_ENV: "/etc/my_profile.xml"}
    assert localhost_environ(dict(mine))[PROFILE_ENV] == "/etc/my_profile.xml"
    env = localhost_environ({RANGE_ENV: "SUBNET"})
    assert env[RANGE_ENV] == "LOCALHOST" and env[PROFILE_ENV].endswith("fastdds_localhost.xml")
    env = localhost_environ({}, force_range=False)
    assert env[RANGE_ENV] == "LOCALHOST" and env[PROFILE_ENV].endswith("fastdds_localhost.xml")
