"""Relative names: every topic of a twin's nodes resolves in the node's namespace (``/mgt``
by default), so ``mgt-twin launch --namespace``, ``ros2 run ... --ros-args -r __ns:=`` and a
remap of one topic move it, and two twins in two namespaces share one ROS domain without
seeing each other's samples.  ``/diagnostics`` and ``/clock`` stay global; each status
names its twin in ``hardware_id``."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import spin_until, start_launcher, stop_launcher

from mgt_twin.model.contract import load_contract
from mgt_twin.ros.params import node_namespace, section_applies

ROOT = Path(__file__).resolve().parents[1]
rclpy = pytest.importorskip("rclpy")

from mgt_twin.ros.domain import DomainLease, ros_env  # noqa: E402
from mgt_twin.ros.messages import decode, msg_class, twin_id  # noqa: E402


def test_contract_names_are_relative_to_the_namespace():
    c = load_contract()
    sig = c.signals["turbine_outlet_temperature"]
    assert sig.topic == "/mgt/measured/turbine_outlet_temperature"
    assert c.rel(sig.topic) == "measured/turbine_outlet_temperature"
    assert c.rel(c.truth_topic("shaft_speed")) == "truth/shaft_speed"
    assert c.rel(c.internal["diagnostics"].topic) == "/diagnostics"          # global stays global
    assert c.in_namespace(sig.topic, "/bench2") == "/bench2/measured/turbine_outlet_temperature"
    assert c.in_namespace(sig.topic, None) == sig.topic
    assert c.in_namespace("/diagnostics", "/bench2") == "/diagnostics"


@pytest.mark.parametrize("key, fqn, applies", [
    ("/**", "/mgt/plant", True), ("/**/plant", "/mgt/plant", True), ("/**/plant", "/a/b/plant", True),
    ("/**/plant", "/plant", True), ("/mgt/plant", "/mgt/plant", True), ("mgt/plant", "/mgt/plant", True),
    ("/*/plant", "/mgt/plant", True), ("/*/plant", "/a/b/plant", False), ("plant", "/mgt/plant", False),
    ("plant", "/plant", True), ("/mgt/irb", "/mgt/plant", False), ("/bench2/plant", "/mgt/plant", False)])
def test_parameter_file_sections_match_as_rcl_does(key, fqn, applies):
    assert section_applies(key, fqn) is applies


def test_namespace_from_the_ros_arguments():
    assert node_namespace(["x", "--ros-args", "--params-file", "f"], "/mgt") == "/mgt"
    assert node_namespace(["x", "--ros-args", "-r", "__ns:=/bench2"], "/mgt") == "/bench2"
    assert node_namespace(["x", "--ros-args", "--remap", "__ns:=bench3"], "/mgt") == "/bench3"


def test_two_twins_on_one_domain_do_not_cross_talk():
    """Two launches in /twin_a and /twin_b on one domain: a speed set point sent to twin_b
    moves twin_b only; every topic their nodes publish or take is under their namespace or
    global; each plant's and launcher's status carries its twin."""
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float64

    from mgt_twin.ros.runtime import LocalNode
    c = load_contract()
    sig, nref = c.signals["shaft_speed"], c.commands["n_ref"]
    with DomainLease() as dom:
        cl = LocalNode("observer", dom)
        speed = {"a": [], "b": []}
        for k in speed:
            cl.node.create_subscription(msg_class(sig.msg_type), c.in_namespace(c.truth_topic(sig.name), f"/twin_{k}"),
                                        lambda m, k=k: speed[k].append(decode(m, sig.field)[0] * 60 / (2 * math.pi)),
                                        100)
        diag = []
        cl.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, 50)
        pub = cl.node.create_publisher(msg_class(nref.msg_type), c.in_namespace(nref.topic, "/twin_b"), 10)
        procs = {k: start_launcher(dom, "--namespace", f"twin_{k}", "--initial-speed-frac", "0.8") for k in speed}
        try:
            assert spin_until(cl.ex, lambda: all(len(v) > 5 for v in speed.values()) and pub.get_subscription_count() >= 1
                         or any(p.poll() is not None for p in procs.values()), 90.0), \
                {k: stop_launcher(p) for k, p in procs.items()}
            assert all(p.poll() is None for p in procs.values())
            n0 = 80000.0
            assert abs(speed["a"][-1] - n0) < 0.01 * n0 and abs(speed["b"][-1] - n0) < 0.01 * n0
            pub.publish(Float64(data=1.1 * n0))
            mark = {k: len(v) for k, v in speed.items()}
            assert spin_until(cl.ex, lambda: len(speed["b"]) > mark["b"] + 80 and len(speed["a"]) > mark["a"] + 80, 90.0)
            late_b, late_a = speed["b"][-20:], speed["a"][mark["a"]:]
            assert all(abs(n - 1.1 * n0) < 0.01 * n0 for n in late_b), late_b[:5]
            assert all(abs(n - n0) < 0.001 * n0 for n in late_a), (min(late_a), max(late_a))
            # every topic each twin's nodes publish or take is under its namespace or global
            # (asked per node: a graph of another test on this host must not decide this test)
            for k in ("a", "b"):
                ns = f"/twin_{k}"
                names = set()
                for node in ("plant", "irb", "fuel_controller", "sensors"):
                    for query in (cl.node.get_publisher_names_and_types_by_node,
                                  cl.node.get_subscriber_names_and_types_by_node):
                        names |= {t for t, _ in query(node, ns)}
                assert names and all(t.startswith(ns + "/") or t in ("/diagnostics", "/parameter_events", "/rosout")
                                     for t in names), sorted(names)
                assert c.in_namespace(c.signals["turbine_outlet_temperature"].topic, ns) in names
                assert c.in_namespace(c.truth_topic("shaft_speed"), ns) in names
            ids = {s.hardware_id for a in diag for s in a.status if s.name == "mgt_twin/plant"}
            assert ids == {twin_id("/twin_a"), twin_id("/twin_b")}, ids
            launchers = {s.hardware_id for a in diag for s in a.status if s.name == "mgt_twin/launcher"}
            assert launchers == ids, launchers
        finally:
            outs = {k: stop_launcher(p) for k, p in procs.items()}
            cl.close()
        assert all(p.returncode == 0 for p in procs.values()), outs


def test_ros2_run_namespace_and_a_single_topic_remap():
    """``ros2 run mgt_twin sensor_noise_node --ros-args -r __ns:=/solo -r
    measured/turbine_outlet_temperature:=/cell/tot``: the node's topics move to /solo and
    the one remapped topic to its new name."""
    from mgt_twin.ros.launcher import _child_setup
    from mgt_twin.ros.runtime import LocalNode
    c = load_contract()
    with DomainLease() as dom:
        cl = LocalNode("observer", dom)
        p = subprocess.Popen([sys.executable, "-m", "mgt_twin.ros.nodes.sensor_node", "--ros-args",
                              "-r", "__ns:=/solo", "-r", "measured/turbine_outlet_temperature:=/cell/tot"],
                             cwd=ROOT, env=ros_env(dom), preexec_fn=_child_setup(os.getpid(), 0),
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            def pubs():
                try:
                    return {n for n, _ in cl.node.get_publisher_names_and_types_by_node("sensors", "/solo")}
                except Exception:  # noqa: BLE001 - the node is not discovered yet
                    return set()
            want = {"/cell/tot", c.in_namespace(c.signals["shaft_speed"].topic, "/solo")}
            assert spin_until(cl.ex, lambda: want <= pubs() or p.poll() is not None, 60.0), (pubs(), p.poll())
            got = pubs()
            assert "/solo/measured/turbine_outlet_temperature" not in got and not any(t.startswith("/mgt/") for t in got)
        finally:
            p.terminate()
            out = p.communicate(timeout=20)[0]
            cl.close()
        assert p.returncode in (0, -15), out
