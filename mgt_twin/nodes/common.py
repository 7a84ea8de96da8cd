"""Helpers shared by the mgt_twin nodes: parameters, messages, QoS, initial state, main().

Parameters
    Every node lists its parameters as :class:`Param` specs (type from the default,
    description, numeric range or choices).  They are declared with a
    ``ParameterDescriptor`` (description + range), so ``ros2 param describe`` shows them,
    and a parameter file is checked against the same specs *before* rclpy reads it, so a
    malformed file or an out-of-range value ends as one line ``error: <file>: <node>.<param>:
    expected ...`` and exit code 2 (:func:`run_node`).

Messages
    Topic names, message types, fields and units all come from the topic contract
    (``msg_defs/topics.yaml`` via :func:`mgt_twin.contract.load_contract`).  :func:`encode`
    / :func:`decode` fill / read the contract field of any of the standard types used; a
    header stamp, when the type has one, carries the plant's simulated time of the step
    (step index k -> k * dt exactly, in integer nanoseconds).

Initial state
    :func:`initial_state` gives the plant state the whole graph starts from: the
    scenario's (``scenario`` parameter, same :func:`mgt_twin.scenario.initialise` as the
    batch run) or a steady state at ``initial_speed_frac``.  Plant, IRB and fuel
    controller each compute it (it is deterministic), so the controllers start bumpless
    from the same integrator values as the batch kernel.
"""
from __future__ import annotations

import gc
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from ..errors import ConfigError, UserError

# -- environment ----------------------------------------------------------------------------


def ros_env(domain_id: int | None = None, base: dict | None = None) -> dict:
    """Environment for a process that starts rclpy: localhost discovery, own domain id."""
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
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


# -- parameters -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    name: str
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None

    @property
    def kind(self) -> type:
        return type(self.default)

    def expected(self) -> str:
        k = {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}[self.kind]
        if self.lo is not None and self.hi is not None:
            k += f" in [{self.lo}, {self.hi}]"
        return k

    def check(self, source: str, where: str, value: Any) -> Any:
        """Validated value (ints accepted for floats) or :class:`ConfigError`."""
        ok = True
        if self.kind is bool:
            ok = isinstance(value, bool)
        elif self.kind is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif self.kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
            if ok:
                value = float(value)
        elif self.kind is str:
            ok = isinstance(value, str)
        if ok and self.lo is not None and not (self.lo <= value <= self.hi):
            ok = False
        if not ok:
            raise ConfigError(source, f"{where}{self.name}", self.expected(), value)
        return value


SHARED = (
    Param("engine_config", "", "engine config YAML (empty: the installed config/micro10.yaml)"),
    Param("scenario", "", "scenario name or YAML path giving the initial state, boundary conditions and "
                          "set-point profiles (empty: steady start at initial_speed_frac, set points "
                          "from parameters / cmd topics)"),
    Param("initial_speed_frac", 1.0, "steady start speed as a fraction of design speed (no scenario)", 0.2, 1.1),
    Param("lockstep", False, "plant waits for the IRB (and, at sample instants, the fuel) command of each "
                             "step before stepping; runs as fast as the graph answers"),
)


def declare(node, specs: Sequence[Param]) -> dict:
    """Declare ``specs`` on ``node`` with descriptors; return the validated values."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    out = {}
    for s in specs:
        d = ParameterDescriptor(description=s.description)
        if s.lo is not None and s.kind is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(s.lo), to_value=float(s.hi), step=0.0)]
        elif s.lo is not None and s.kind is int:
            d.integer_range = [IntegerRange(from_value=int(s.lo), to_value=int(s.hi), step=1)]
        try:
            value = node.declare_parameter(s.name, s.default, d).value
        except (InvalidParameterValueException, InvalidParameterTypeException):
            raise ConfigError("parameter", f"{node.get_name()}.{s.name}", s.expected()) from None
        if s.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        out[s.name] = s.check("parameter", f"{node.get_name()}.", value)
    return out


def check_params_file(path: str, node_name: str, specs: Sequence[Param]) -> None:
    """Check a ROS parameter file (``node: ros__parameters: ...``) against ``specs``.

    Sections ``/**`` (all nodes) and this node's own (``node`` or ``/ns/node``) are checked:
    known parameters for type and range; in the node's own section an unknown name is an
    error too (a typo would otherwise be silently ignored).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(path, "(file)", "an existing ROS parameter file")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise ConfigError(path, f"line {mark.line + 1}" if mark else "(file)", "valid YAML") from None
    if not isinstance(doc, dict):
        raise ConfigError(path, "(top level)", "a mapping of node names to {ros__parameters: ...}")
    by_name = {s.name: s for s in specs}
    by_name.setdefault("use_sim_time", Param("use_sim_time", False, "use /clock"))
    for key, sec in doc.items():
        if not isinstance(sec, dict) or not isinstance(sec.get("ros__parameters"), dict):
            raise ConfigError(path, f"{key}.ros__parameters", "a mapping of parameter names to values")
        own = str(key).strip("/").split("/")[-1] == node_name
        if not own and key != "/**":
            continue
        for name, value in sec["ros__parameters"].items():
            spec = by_name.get(name)
            if spec is None:
                if own:
                    raise ConfigError(path, f"{key}.{name}", "one of " + ", ".join(sorted(by_name)))
                continue
            spec.check(path, f"{key}.", value)


def params_files(argv: Sequence[str]) -> list[str]:
    out = []
    for i, a in enumerate(argv):
        if a == "--params-file" and i + 1 < len(argv):
            out.append(argv[i + 1])
    return out


# -- messages -------------------------------------------------------------------------------


def msg_class(type_str: str):
    pkg, _, name = type_str.split("/")
    mod = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(mod, name)


def stamp_msg(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def encode(type_str: str, field: str, value, stamp_ns: int | None = None, variance: float | None = None,
           joint: str = "shaft"):
    """A message of ``type_str`` with ``field`` = ``value`` (wire units)."""
    cls = msg_class(type_str)
    m = cls()
    if stamp_ns is not None and hasattr(m, "header"):
        m.header.stamp = stamp_msg(stamp_ns)
    if type_str == "sensor_msgs/msg/JointState":
        m.name = [joint]
        setattr(m, field, [float(value)])
    elif type_str == "std_msgs/msg/Bool":
        m.data = bool(value)
    else:
        setattr(m, field, float(value))
    if variance is not None and hasattr(m, "variance"):
        m.variance = float(variance)
    return m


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

    def fill(self, value, stamp_ns: int | None = None, variance: float | None = None):
        m = self.msg
        if self.stamp is not None and stamp_ns is not None:
            self.stamp.sec = stamp_ns // 1_000_000_000
            self.stamp.nanosec = stamp_ns % 1_000_000_000
        if self.kind == "joint":
            setattr(m, self.field, [float(value)])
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
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


# -- engine, scenario and initial state --------------------------------------------------------


def engine_config(path: str):
    from .. import default_config
    from ..config import load_config
    return load_config(path or default_config())


@dataclass
class Start:
    """Initial plant state and the per-sample input table (None without a scenario)."""

    x: np.ndarray
    u: np.ndarray | None
    steps_per_sample: int
    dt: float

    def row(self, k: int):
        """Scenario input row of plant step ``k`` (held after the scenario's end)."""
        if self.u is None:
            return None
        j = min(max(k, 0) // self.steps_per_sample, len(self.u) - 1)
        return self.u[j]


def initial_state(cfg, scenario: str, speed_frac: float) -> Start:
    from ..plant import Plant
    pl = Plant(cfg, n=1)
    sps = pl.steps_per_sample
    dt = float(pl.p[0, 3])
    if scenario:
        from ..scenario import build_inputs, initialise, load_scenario
        sc = load_scenario(scenario)
        u = build_inputs(sc, cfg)
        initialise(pl, sc, u[0])
        return Start(pl.x[0].copy(), u, sps, dt)
    from ..steady import steady_state
    pt = steady_state(cfg, speed_rpm=speed_frac * cfg["design.speed_rpm"])
    return Start(pt.plant.x[0].copy(), None, sps, dt)


def step_of(stamp_ns: int | None, dt: float) -> int | None:
    if stamp_ns is None:
        return None
    return int(round(stamp_ns / (dt * 1e9)))


# -- main -----------------------------------------------------------------------------------

EXECUTOR_ENV = "MGT_TWIN_EXECUTOR"


def make_executor(context=None, kind: str | None = None):
    """The executor the nodes spin in: rclpy's ``EventsExecutor`` when this rclpy has it.

    The EventsExecutor (``rclpy.experimental``, C++ event queue) dispatches a message
    without rebuilding a wait set, which is what bounds the lockstep speed.
    ``kind`` (or the environment variable ``MGT_TWIN_EXECUTOR``) = ``single`` forces
    the classic ``SingleThreadedExecutor``.
    """
    kind = kind or os.environ.get(EXECUTOR_ENV, "events")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            kind = "single"
        else:
            return EventsExecutor(context=context)
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor(context=context)


class LocalNode:
    """A plain rclpy node in a context of its own, on ``domain_id`` with localhost
    discovery, and the executor spinning it: what a tool process (replay driver, bench
    probe, test recorder) needs to take part in a graph.  ``close()`` ends both."""

    def __init__(self, name: str, domain_id: int):
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"   # before the context starts
        self._rclpy = rclpy
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node(name, context=self.ctx)
        self.ex = make_executor(context=self.ctx)
        self.ex.add_node(self.node)

    def close(self) -> None:
        try:
            self.node.destroy_node()
        finally:
            self._rclpy.shutdown(context=self.ctx)


def spin(ex, node=None, stop: list | None = None) -> None:
    """Spin until shutdown, ``node.done`` or a signal recorded in ``stop``.

    A loop of short ``spin_once`` calls: the EventsExecutor's own ``spin()`` of this rclpy
    never returns and fires no timer here, and the loop lets a SIGINT / SIGTERM handler
    (run between two calls) end the node cleanly between callbacks.
    """
    import rclpy
    ctx = getattr(ex, "context", None)
    while (rclpy.ok(context=ctx) if ctx is not None else rclpy.ok()) and not stop:
        ex.spin_once(timeout_sec=0.1)
        if node is not None and getattr(node, "done", False):
            break


def run_node(factory, node_name: str, specs: Sequence[Param], argv: Sequence[str] | None = None) -> int:
    """Start rclpy, build the node, spin until SIGINT/SIGTERM; user errors -> one line, exit 2."""
    argv = list(sys.argv if argv is None else argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    node = None
    stop: list = []
    # our own SIGINT/SIGTERM handler instead of rclpy's: rclpy's shuts the context down at
    # once, under a running callback (whose next publish then fails); ours stops the spin
    # loop between callbacks and the node is destroyed cleanly
    old = {s: signal.signal(s, lambda signum, _f: stop.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for f in params_files(argv):
            check_params_file(f, node_name, specs)
        try:
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # noqa: BLE001 - rcl's parser errors are one RCLError
            files = params_files(argv)
            raise ConfigError(files[0] if files else "--ros-args", "(arguments)",
                              "valid ROS arguments / parameter file", str(exc).split("\n")[0]) from None
        node = factory()
        # everything built so far (numba, numpy, rclpy, maps) lives for the whole run: keep it out
        # of the cyclic collector, so a full collection cannot pause a 10 ms tick for milliseconds
        gc.collect()
        gc.freeze()
        ex = make_executor()
        ex.add_node(node)
        spin(ex, node, stop)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        return exc.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        if rclpy.ok():
            rclpy.shutdown()
        for s, h in old.items():
            signal.signal(s, h)
    return 0
