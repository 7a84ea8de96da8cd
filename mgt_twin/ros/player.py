"""``mgt-twin play BAG``: a bench bag's readings published live at their recorded pace.

What ``ros2 bag play`` does on a full ROS install, for the topics a bench publishes: every
``measured/*`` and ``cmd/*`` message of the bag (the twin's own ``truth/*`` and ``twin/*``
topics are left out), unchanged -- the recorded CDR bytes, header stamps included -- on
the same relative name under ``--namespace`` (``/bench/measured/turbine_outlet_temperature``),
each at ``t_start + (log time - first log time) / rate``.  The bag is read and checked
first (:func:`mgt_twin.io.bag.read_bag`: CRCs, types, ranges), so a bad bag is one line
before anything is published.

QoS: reliable, keep last ``QOS_DEPTH``, volatile -- rosbag2's default for a player, so a
reliable recorder and a best-effort viewer both take it, and ``ros2 bag play`` can stand in
for this command (remapped with ``--remap /mgt/measured/...:=/bench/measured/...``).
``wait_subscribers``: hold the first message until every topic has that many subscribers
(a test or a shadow twin that must not miss the start); the player ends when the bag does,
after every reliable reader acknowledged what it was sent (``wait_for_all_acked``).
"""
from __future__ import annotations

import time
from pathlib import Path

from ..model.contract import load_contract

QOS_DEPTH = 1000          # messages each topic keeps for a slow reader (100 s at 10 Hz)
ACK_WAIT_S = 10.0         # at the end: how long the player waits for reliable readers to acknowledge
NODE_NAME = "player"


def bench_messages(bag: str | Path) -> list[tuple[str, str, int, bytes]]:
    """The bag's bench messages (``measured/*``, ``cmd/*`` of the contract), in log-time order
    (stable: messages of one instant keep their file order)."""
    from ..io.bag import raw_messages
    c = load_contract()
    wanted = {s.topic for s in c.signals.values()} | {t.topic for t in c.commands.values()}
    msgs = [m for m in raw_messages(bag) if m[0] in wanted]
    return sorted(msgs, key=lambda m: m[2])


def play(bag: str | Path, *, namespace: str = "/mgt", rate: float = 1.0, wait_subscribers: int = 0,
         wait_s: float = 30.0, domain_id: int = 0, stop=None, duration_s: float | None = None,
         silence: tuple = ()) -> dict:
    """Publish the bag (module docstring); returns what was played.  ``stop``: a list that,
    once non-empty (a signal handler appends), ends the playback early; ``duration_s``: only
    the bag's first seconds; ``silence``: ``(signal, t0_s, t1_s)`` triples, a bench
    instrument that stops publishing over [t0, t1) of bag time (a test of what follows it)."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from ..io.bag import read_bag
    from ..model.config import load_config
    from .messages import msg_class
    from .runtime import LocalNode
    read_bag(bag, load_config())                    # every check of the reader, one line on a bad bag
    msgs = bench_messages(bag)
    c = load_contract()
    log0 = msgs[0][2]
    if duration_s is not None:
        msgs = [m for m in msgs if (m[2] - log0) * 1e-9 <= duration_s + 1e-9]
    quiet = [(c.signals[n].topic, t0, t1) for n, t0, t1 in silence]
    msgs = [m for m in msgs if not any(m[0] == tp and t0 <= (m[2] - log0) * 1e-9 < t1 for tp, t0, t1 in quiet)]
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    local = LocalNode(NODE_NAME, domain_id)
    stop = stop if stop is not None else []
    try:
        pubs = {}
        for topic, mtype, _, _ in msgs:
            if topic not in pubs:
                pubs[topic] = local.node.create_publisher(msg_class(mtype), c.in_namespace(topic, namespace), qos)
        t_wait = time.monotonic()
        while wait_subscribers and not stop and time.monotonic() - t_wait < wait_s:
            if all(p.get_subscription_count() >= wait_subscribers for p in pubs.values()):
                break
            local.ex.spin_once(timeout_sec=0.05)
        t0 = time.monotonic()
        sent = 0
        for topic, _, log_ns, data in msgs:
            if stop:
                break
            due = t0 + (log_ns - log0) * 1e-9 / rate
            while (left := due - time.monotonic()) > 0 and not stop:
                local.ex.spin_once(timeout_sec=min(left, 0.05))
            pubs[topic].publish(data)
            sent += 1
        wall = time.monotonic() - t0
        for p in pubs.values():
            p.wait_for_all_acked(Duration(seconds=ACK_WAIT_S))
    finally:
        local.close()
    return {"bag": str(bag), "namespace": namespace, "topics": len(pubs), "messages": sent,
            "messages_in_bag": len(msgs), "bag_span_s": round((msgs[-1][2] - log0) * 1e-9, 3),
            "rate": rate, "wall_s": round(wall, 3), "stopped": bool(stop)}
