"""Messages of the topic contract: classes, header stamps, reusable encoders, decoding, QoS.

Topic names, message types, fields and units all come from the topic contract
(``msg_defs/topics.yaml`` via :func:`mgt_twin.model.contract.load_contract`).
:class:`Encoder` / :func:`decode` fill / read the contract field of any of the standard
types used; a header stamp, when the type has one, carries the plant's simulated time of
the step (step index k -> k * dt exactly, in integer nanoseconds, :func:`step_of`).
"""
from __future__ import annotations


def msg_class(type_str: str):
    pkg, _, name = type_str.split("/")
    mod = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(mod, name)


def stamp_msg(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


class Encoder:
    """One reusable message of a contract topic: ``fill(value, stamp_ns)`` -> the message.

    rclpy serialises at ``publish``, so re-filling the same object each step is safe and
    saves the per-step construction (a JointState with a header costs ~25 us to build).
    """

    def __init__(self, type_str: str, field: str, joint: str = "shaft", variance: float | None = None):
        self.msg = msg_class(type_str)()
        self.field = field
        self.kind = ("joint" if type_str == "sensor_msgs/msg/JointState" else
                     "bool" if type_str == "std_msgs/msg/Bool" else "scalar")
        self.stamp = self.msg.header.stamp if hasattr(self.msg, "header") else None
        if self.kind == "joint":
            self.msg.name = [joint]
        if variance is not None and hasattr(self.msg, "variance"):
            self.msg.variance = float(variance)
        self.has_variance = hasattr(self.msg, "variance")

    def fill(self, value, stamp_ns: int | None = None, variance: float | None = None,
             effort: float | None = None):
        """``effort``: a JointState's second quantity beside the contract field (the plant's
        speed sample carries the generator power it applied, see :func:`joint_effort`)."""
        m = self.msg
        if self.stamp is not None and stamp_ns is not None:
            self.stamp.sec = stamp_ns // 1_000_000_000
            self.stamp.nanosec = stamp_ns % 1_000_000_000
        if self.kind == "joint":
            setattr(m, self.field, [float(value)])
            if effort is not None:
                m.effort = [float(effort)]
        elif self.kind == "bool":
            m.data = bool(value)
        else:
            setattr(m, self.field, float(value))
        if variance is not None and self.has_variance:
            m.variance = float(variance)
        return m


def decode(msg, field: str):
    """(value, stamp in ns or None) of the contract field of a message."""
    v = getattr(msg, field)
    if not isinstance(v, (bool, float, int)):
        v = v[0] if len(v) else float("nan")
    stamp = None
    if hasattr(msg, "header"):
        st = msg.header.stamp
        stamp = int(st.sec) * 1_000_000_000 + int(st.nanosec)
    return v, stamp


def joint_effort(msg) -> float | None:
    """The ``effort`` of a one-joint JointState, or None (another type, or none sent)."""
    e = getattr(msg, "effort", None)
    return float(e[0]) if e is not None and len(e) else None


def loop_qos(depth: int = 1000, latched: bool = False):
    """Reliable, deep queue: the closed loop must not lose a sample.

    ``latched`` = durability TRANSIENT_LOCAL.  Loop *publishers* always offer it; loop
    *subscribers* request it in lockstep mode only.  Discovery is asymmetric: a writer
    can match a reader a moment after the reader has matched the writer, and a volatile
    sample published in that gap is never delivered -- in lockstep, where every message
    is answered exactly once, one such sample at the start deadlocks the graph (seen
    under load).  With transient-local durability the late match receives the writer's
    history, so no sample is lost however slowly discovery completes.  Free-running
    subscribers stay volatile, so a restarted node does not replay old samples.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def subscribe_newest(node, type_str: str, topic: str, callback, qos, newest_only: bool = True):
    """``node.create_subscription`` whose ``callback`` gets the newest queued message only
    (:func:`newest`) when ``newest_only``, else every message in turn."""
    cls = msg_class(type_str)
    if not newest_only:
        return node.create_subscription(cls, topic, callback, qos)
    holder = []         # the subscription, once created (an executor thread may deliver before)
    sub = node.create_subscription(cls, topic, lambda m: callback(newest(holder[0], m) if holder else m), qos)
    holder.append(sub)
    return sub


def newest(sub, msg):
    """The newest message of subscription ``sub``: ``msg`` (the one just delivered), or the
    last of any already queued behind it, which are taken now and dropped.

    For a controller that must act on the present, never on a queue: after a stall of its
    link a lockstep controller would otherwise answer every queued sample in turn, one
    plant step each, and so keep a loop delay as long as the stall (see the IRB node's
    *Stalls*).  The queue itself stays deep (reliable, transient local: what the restart
    and start-up paths rely on); only the reader skips to its end.  It takes the way
    rclpy's own executors and ``wait_for_message`` do (``handle.take_message``).
    """
    with sub.handle:
        while True:
            got = sub.handle.take_message(sub.msg_type, sub.raw)
            if got is None:
                return msg
            msg = got[0]


def step_of(stamp_ns: int | None, dt: float) -> int | None:
    if stamp_ns is None:
        return None
    return int(round(stamp_ns / (dt * 1e9)))


def twin_id(namespace: str) -> str:
    """The ``hardware_id`` of every status a twin puts on the global ``/diagnostics``: the
    engine and the twin's namespace (``MICRO-10 /mgt``), so the statuses of two twins on one
    domain stay apart and each node of a twin reads only its own twin's launcher status."""
    return f"MICRO-10 {namespace}"
