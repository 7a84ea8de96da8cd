"""``mgt-twin launch``: start the four mgt_twin nodes as processes and supervise them.

:class:`Launch` runs ``python -m mgt_twin.ros.nodes.<node> --ros-args --params-file <file>
-p ...`` for the plant, IRB, fuel controller and sensor nodes (with ``clock_rate``, also
the clock node driving /clock at that many times real time, and ``use_sim_time:=true``
for the four), each with localhost discovery and the given ROS_DOMAIN_ID.

Children never outlive the launcher.  Each child is started with
``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (Linux; set in the child between fork and exec, so
even a SIGKILL of the launcher, which runs no handler, kills them) and in a process group
of its own that the launcher owns (all children in one group, not the terminal's: a
Ctrl-C reaches the launcher only, which then stops the nodes in order).  A pytest process
that starts a :class:`Launch` is their parent in the same way, so a killed test run
leaves no node behind either.

:func:`main` (the command line) supervises the graph, like ``ros2 launch`` with
``respawn``:

* a node that exits is reported at once as ERROR on /diagnostics, status
  ``mgt_twin/launcher`` (message "<node> node lost (exit code)", e.g. "sensors node
  lost", or "plant lost"; value ``lost`` = the lost nodes' names), published by the
  launcher's own small rclpy node on every change and every 0.5 s, and written at once
  into a pipe the launcher hands to the plant (:mod:`mgt_twin.ros.notice`: DDS delivery
  can stall for a second when a process is killed).  The plant reads the notice, names
  the node in its own ERROR and applies the matching safe action (see
  :mod:`mgt_twin.ros.nodes.plant_node`); the other nodes keep running;
* ``--respawn`` restarts a lost node after ``--respawn-delay`` seconds; the status is OK
  again once every node runs;
* ``--duration N``: the plant stops stepping after N simulated seconds, and the launcher
  then stops the graph and exits 0 (after ``--linger`` wall seconds for subscribers
  still catching up);
* a node that exits with code 2 (a user error: it printed one line) ends the launch with
  exit code 2.  Everything the nodes would check -- parameter file, ``-p`` overrides,
  engine config, scenario, numeric options -- is checked first, so a bad launch
  configuration is one line and exit 2 before any node starts;
* SIGINT / SIGTERM stop the nodes (SIGTERM, which every node handles like SIGINT once it
  runs and which ends it silently before that: no KeyboardInterrupt tracebacks), and
  a child that does not stop within ``grace_s`` is killed;
* the Fast DDS segments that dead processes left in ``/dev/shm`` (a SIGKILLed process never
  removes its own, 0.55 MB) are removed at the start, after each lost node and at the end
  (:mod:`mgt_twin.ros.shm`).
"""
from __future__ import annotations

import argparse
import ctypes
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from . import notice
from .domain import ros_env
from .shm import clean_dead_segments

NODES = ("plant_node", "irb_node", "fuel_node", "sensor_node")
NODE_NAMES = {"plant_node": "plant", "irb_node": "irb", "fuel_node": "fuel_controller", "sensor_node": "sensors",
              "clock_node": "clock"}
STATUS_NAME = "mgt_twin/launcher"
STATUS_PERIOD_S = 0.5            # periodic launcher status, wall s (changes: at once)
POLL_S = 0.02                    # how often the children are polled, wall s
PR_SET_PDEATHSIG = 1             # <linux/prctl.h>

try:                             # resolved once in the parent: the child only calls it
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
    _PRCTL(ctypes.c_int(2), ctypes.byref(ctypes.c_int()), 0, 0, 0)     # PR_GET_PDEATHSIG: load the call
except (OSError, AttributeError):  # pragma: no cover - not Linux
    _PRCTL = None


def _child_setup(parent_pid: int, pgid: int):
    """preexec_fn of a child: die with the parent (PR_SET_PDEATHSIG), join group ``pgid``
    (0: a new group led by the child).  Runs between fork and exec, so it only calls
    what was resolved before the fork."""

    def setup():
        if _PRCTL is not None:
            _PRCTL(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
            if os.getppid() != parent_pid:      # the parent died before the prctl
                os._exit(1)
        try:
            os.setpgid(0, pgid)
        except OSError:                          # that group is gone (every member died): a new one
            os.setpgid(0, 0)

    return setup


def _node_module(node: str):
    import importlib
    return importlib.import_module(f"mgt_twin.ros.nodes.{node}")


def check_namespace(ns) -> str:
    """A ROS namespace for the twin's nodes: absolute, name tokens of letters, digits and
    ``_`` not starting with a digit (rcl's rules); a relative one is taken from the root."""
    import re

    from ..errors import UserError
    text = str(ns).strip()
    text = text if text.startswith("/") else "/" + text
    tokens = text.strip("/").split("/")
    if text == "/" or not all(re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", t) for t in tokens) or "//" in text:
        raise UserError("command line", "--namespace", "a ROS namespace such as /mgt or /bench2/twin "
                        "(tokens of letters, digits and _, not starting with a digit)", ns)
    return text.rstrip("/")


def node_label(node: str) -> str:
    """How a lost node is named: "plant lost", "sensors node lost"."""
    name = NODE_NAMES[node]
    return name if node == "plant_node" else f"{name} node"


def default_params_file() -> Path:
    from ..paths import share_dir
    return share_dir() / "config" / "nodes.yaml"


class Launch:
    """The running graph: ``start()``, ``poll()``, ``start_node()``, ``stop()``."""

    def __init__(self, config=None, params_file=None, lockstep=False, domain_id=None, scenario=None,
                 noise=None, duration_s=None, wait_subscribers=None, initial_speed_frac=None, grace_s=10.0,
                 extra=None, popen_kwargs=None, clock_rate=None, namespace=None):
        from ..model.contract import load_contract
        self.params_file = Path(params_file) if params_file else default_params_file()
        self.namespace = check_namespace(namespace) if namespace is not None else load_contract().namespace
        over = {}
        if config:
            over["engine_config"] = str(Path(config).resolve())
        if lockstep:
            over["lockstep"] = "true"
        if scenario:
            over["scenario"] = scenario
        if initial_speed_frac is not None:
            over["initial_speed_frac"] = repr(float(initial_speed_frac))
        self.nodes = list(NODES)
        if clock_rate:
            over["use_sim_time"] = "true"
            self.nodes.append("clock_node")
        self.overrides = {n: dict(over) for n in NODES}
        self.overrides["sensor_node"] = {k: v for k, v in over.items()
                                         if k in ("engine_config", "lockstep", "use_sim_time")}
        self.overrides["clock_node"] = {k: v for k, v in over.items() if k == "engine_config"}
        if clock_rate:
            self.overrides["clock_node"]["rate"] = repr(float(clock_rate))
        if noise is not None:
            self.overrides["sensor_node"]["noise_enabled"] = "true" if noise else "false"
        if duration_s is not None:
            self.overrides["plant_node"]["duration_s"] = repr(float(duration_s))
        if wait_subscribers is not None:
            self.overrides["plant_node"]["wait_subscribers"] = str(int(wait_subscribers))
        for node, kv in (extra or {}).items():       # {"plant_node": {"fuel_hold_s": "1.0"}, ...}
            self.overrides[node].update({k: str(v).lower() if isinstance(v, bool) else str(v) for k, v in kv.items()})
        self.env = ros_env(domain_id)
        kw = dict(popen_kwargs or {})
        for k in ("start_new_session", "process_group", "preexec_fn"):   # the launcher owns the group
            kw.pop(k, None)
        self.popen_kwargs = kw
        self.grace_s = grace_s
        self.procs: dict[str, subprocess.Popen] = {}
        self.pgid = 0                  # the children's process group (0: none yet)
        self.notice: notice.Writer | None = None    # the lost-node notice pipe to the plant
        self.notice_state: tuple[int, tuple] = (0, ())   # the newest notice, for a restarted plant
        self._tmp: Path | None = None  # the per-node override files (removed by stop())

    def command(self, node: str) -> list[str]:
        """The node's command line: the parameter file, then a file of this launch's
        overrides for that node, and the namespace as rcl's ``__ns`` remap.

        The overrides are a second parameter file with a ``/**/<node>`` section rather than
        ``-p node:name:=value``: a later file's section of the same name wins over the
        first file's (rcl merges them in order), while a node-qualified ``-p`` cannot name a
        node outside the root namespace and a plain ``-p`` loses against the file's node
        section."""
        cmd = [sys.executable, "-m", f"mgt_twin.ros.nodes.{node}", "--ros-args", "--params-file", str(self.params_file)]
        if self.overrides[node]:
            cmd += ["--params-file", str(self._override_file(node))]
        return cmd + ["-r", f"__ns:={self.namespace}"]

    def _override_file(self, node: str) -> Path:
        import tempfile

        import yaml
        if self._tmp is None:
            self._tmp = Path(tempfile.mkdtemp(prefix="mgt-twin-launch-"))
        kinds = {p.name: p.kind for p in _node_module(node).PARAMS}
        values = {k: v if kinds.get(k) is str else yaml.safe_load(v) for k, v in self.overrides[node].items()}
        path = self._tmp / f"{NODE_NAMES[node]}.yaml"
        path.write_text(yaml.safe_dump({f"/**/{NODE_NAMES[node]}": {"ros__parameters": values}}))
        return path

    def start(self) -> "Launch":
        for node in self.nodes:
            self.start_node(node)
        return self

    def start_node(self, node: str) -> subprocess.Popen:
        """(Re)start one node (e.g. after it crashed); returns its process.  Call it from
        the thread that will outlive the node (PR_SET_PDEATHSIG fires when the creating
        thread ends): the main thread."""
        old = self.procs.get(node)
        if old is not None and old.poll() is None:
            raise RuntimeError(f"{node} is still running (pid {old.pid})")
        env, kw, read_end = self.env, dict(self.popen_kwargs), None
        if node == "plant_node":       # a new notice pipe for each plant process
            read_end, writer = notice.pipe()
            env = {**self.env, notice.ENV: str(read_end)}
            kw["pass_fds"] = tuple(kw.get("pass_fds", ())) + (read_end,)
        try:
            p = subprocess.Popen(self.command(node), env=env, preexec_fn=_child_setup(os.getpid(), self.pgid), **kw)
        except BaseException:
            if read_end is not None:
                writer.close()
            raise
        finally:
            if read_end is not None:
                os.close(read_end)     # the child holds it now
        if read_end is not None:
            if self.notice is not None:
                self.notice.close()
            self.notice = writer
            self.notice.send(*self.notice_state)
        try:
            self.pgid = os.getpgid(p.pid)
        except ProcessLookupError:     # died at once; the next one starts a group
            self.pgid = 0
        self.procs[node] = p
        return p

    def pids(self) -> dict[str, int]:
        return {n: p.pid for n, p in self.procs.items()}

    def notify(self, seq: int, lost) -> None:
        """Tell the plant (through its notice pipe) which nodes are lost now."""
        self.notice_state = (int(seq), tuple(lost))
        if self.notice is not None:
            self.notice.send(*self.notice_state)

    def poll(self):
        """Name and code of the first node that has exited, or None."""
        for n, p in self.procs.items():
            if p.poll() is not None:
                return n, p.returncode
        return None

    def stop(self, sig=None) -> int:
        """Stop every node: SIGTERM (``sig`` is accepted for compatibility; SIGTERM ends a
        node cleanly once it runs and silently while it is still starting), SIGKILL after
        ``grace_s``.  0 if all ended cleanly, else the first other exit code."""
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        end = time.monotonic() + self.grace_s
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if self.pgid:                  # anything a node left in the group
            try:
                os.killpg(self.pgid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        if self.notice is not None:
            self.notice.close()
            self.notice = None
        if self._tmp is not None:
            import shutil
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None
        codes = [p.returncode for p in self.procs.values()]
        # SIGINT / SIGTERM delivered by us count as a clean stop
        bad = [c for c in codes if c not in (0, -signal.SIGINT, -signal.SIGTERM)]
        return bad[0] if bad else 0

    def wait(self) -> int:
        """Block until a signal arrives; supervise meanwhile (see :class:`Supervisor`)."""
        return Supervisor(self).run()


class Supervisor:
    """Watches the children of a started :class:`Launch` (module docstring): reports lost
    nodes on /diagnostics, respawns them, ends on a signal, a user error or the end of
    ``--duration``."""

    def __init__(self, launch: Launch, respawn: bool = False, respawn_delay_s: float = 1.0,
                 duration: bool = False, linger_s: float = 2.0, domain_id: int | None = None):
        self.la, self.respawn, self.delay, self.duration, self.linger = launch, respawn, respawn_delay_s, duration, \
            linger_s
        self.domain_id = domain_id if domain_id is not None else int(launch.env.get("ROS_DOMAIN_ID", "0") or 0)
        self.lost: dict[str, tuple[int, float]] = {}       # node -> (exit code, wall time lost)
        self.respawns = {n: 0 for n in launch.nodes}
        self.finished_at = None
        self.local = None
        self.last_pub = 0.0
        self.seq = 0                   # counts the changes of the lost set (notice and status)

    # -- ROS side ----------------------------------------------------------------------
    def _open(self):
        from diagnostic_msgs.msg import DiagnosticArray

        from ..model.contract import load_contract
        from .runtime import LocalNode
        self.local = LocalNode("launcher", self.domain_id)
        topic = load_contract().internal["diagnostics"].topic
        self.pub = self.local.node.create_publisher(DiagnosticArray, topic, 10)
        self.local.node.create_subscription(DiagnosticArray, topic, self._on_diag, 10)

    def _on_diag(self, arr):
        from .messages import twin_id
        own = twin_id(self.la.namespace)
        for st in arr.status:
            if st.name == "mgt_twin/plant" and st.hardware_id == own and self.duration and self.finished_at is None:
                if any(kv.key == "finished" and kv.value == "true" for kv in st.values):
                    self.finished_at = time.monotonic()

    def publish(self):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from .messages import twin_id
        st = DiagnosticStatus(name=STATUS_NAME, hardware_id=twin_id(self.la.namespace))
        lost = self._lost()
        st.level = DiagnosticStatus.ERROR if lost else DiagnosticStatus.OK
        parts = []
        for n in lost:
            code, _ = self.lost[n]
            parts.append(f"{node_label(n)} lost (exit code {code})" + ("; respawning" if self.respawn else ""))
        st.message = "; ".join(parts) or "all nodes running"
        vals = {"lost": ",".join(NODE_NAMES[n] for n in lost), "respawn": str(self.respawn).lower(),
                "seq": str(self.seq)}
        for n in self.la.nodes:
            p = self.la.procs.get(n)
            vals[NODE_NAMES[n]] = (f"lost (exit code {self.lost[n][0]})" if n in self.lost else
                                   f"running (pid {p.pid})" if p is not None else "not started")
            vals[f"{NODE_NAMES[n]}_respawns"] = str(self.respawns[n])
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.local.node.get_clock().now().to_msg()
        arr.status = [st]
        self.pub.publish(arr)
        self.last_pub = time.monotonic()

    # -- the loop ----------------------------------------------------------------------
    def run(self) -> int:
        """Supervise until a signal, a node's user error (-> 2) or the end of the duration
        (-> 0); then stop every node."""
        got: list[int] = []

        def handler(signum, _frame):
            got.append(signum)

        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        result = 0
        try:
            self._open()
            self.publish()
            while not got:
                if self._poll_children():
                    result = 2
                    break
                if self.finished_at is not None and time.monotonic() - self.finished_at >= self.linger:
                    break
                self.local.ex.spin_once(timeout_sec=POLL_S)
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            self.la.stop()
            if self.local is not None:
                try:
                    self.local.close()
                except Exception:  # noqa: BLE001 - shutting down anyway
                    pass
        return result

    def _poll_children(self) -> bool:
        """Note lost nodes, respawn due ones, publish the status; True on a user error."""
        changed = False
        for n, p in list(self.la.procs.items()):
            if n in self.lost or p.poll() is None:
                continue
            if p.returncode == 2:                # a user error, printed by the node in one line
                return True
            self.lost[n] = (p.returncode, time.monotonic())
            print(f"mgt-twin launch: {node_label(n)} lost (exit code {p.returncode})"
                  + (f", respawning in {self.delay:g} s" if self.respawn else ""), file=sys.stderr, flush=True)
            changed = True
        if changed:                              # report first, respawn later
            self._changed()
            clean_dead_segments()                # a killed node's Fast DDS segment (ros/shm.py)
            changed = False
        if self.respawn:
            now = time.monotonic()
            for n, (_, t) in list(self.lost.items()):
                if now - t >= self.delay:
                    self.la.start_node(n)
                    self.respawns[n] += 1
                    del self.lost[n]
                    changed = True
        if changed:
            self._changed()
        elif time.monotonic() - self.last_pub >= STATUS_PERIOD_S:
            self.publish()
        return False

    def _lost(self) -> list[str]:
        """The lost nodes (launch names), in the launch's order: what status and notice report."""
        return [n for n in self.la.nodes if n in self.lost]

    def _changed(self):
        """The lost set changed: the plant's notice pipe first (no DDS on that path), then
        the /diagnostics status, both with the new sequence number."""
        self.seq += 1
        self.la.notify(self.seq, [NODE_NAMES[n] for n in self._lost()])
        self.publish()


def launch(config=None, params_file=None, lockstep=False, domain_id=None, respawn=False, respawn_delay_s=1.0,
           linger_s=2.0, **kwargs) -> int:
    """Run and supervise the nodes until SIGINT/SIGTERM, a user error or the end of the
    duration; returns the exit code."""
    la = Launch(config, params_file, lockstep, domain_id, **kwargs)
    sup = Supervisor(la, respawn=respawn, respawn_delay_s=respawn_delay_s,
                     duration=kwargs.get("duration_s") is not None, linger_s=linger_s, domain_id=domain_id)
    clean_dead_segments()                        # what killed processes left in /dev/shm (ros/shm.py)
    la.start()
    try:
        return sup.run()
    finally:
        clean_dead_segments()                    # children that needed SIGKILL to stop


def _positive(opt: str, value, allow_zero: bool = False):
    from ..errors import UserError
    if value is None:
        return None
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise UserError("command line", opt, "a number >= 0" if allow_zero else "a number > 0", value)
    return value


def check(a, extra: dict) -> None:
    """Everything the nodes would reject, checked before any starts (one-line UserError)."""
    import yaml

    from ..errors import UserError
    from ..model.config import load_config
    from ..model.contract import load_contract
    from ..paths import default_config
    from .nodes import clock_node, fuel_node, irb_node, plant_node, sensor_node
    from .params import check_params_file
    _positive("--clock-rate", a.clock_rate)
    _positive("--duration", a.duration)
    _positive("--respawn-delay", a.respawn_delay, allow_zero=True)
    _positive("--linger", a.linger, allow_zero=True)
    specs = {"plant_node": plant_node, "irb_node": irb_node, "fuel_node": fuel_node, "sensor_node": sensor_node,
             "clock_node": clock_node}
    if a.clock_rate is not None:
        spec = next(p for p in clock_node.PARAMS if p.name == "rate")
        spec.check("command line", "--clock-rate: clock.", a.clock_rate)
    if a.domain_id is not None and not 0 <= a.domain_id <= 232:
        raise UserError("command line", "--domain-id", "a ROS_DOMAIN_ID in [0, 232]", a.domain_id)
    if a.initial_speed_frac is not None:
        spec = next(p for p in plant_node.PARAMS if p.name == "initial_speed_frac")
        spec.check("command line", "--initial-speed-frac: ", a.initial_speed_frac)
    if a.wait_subscribers is not None:
        spec = next(p for p in plant_node.PARAMS if p.name == "wait_subscribers")
        spec.check("command line", "--wait-subscribers: ", a.wait_subscribers)
    pfile = a.params_file or str(default_params_file())
    ns = check_namespace(a.namespace) if a.namespace is not None else load_contract().namespace
    for mod in specs.values():
        check_params_file(pfile, mod.NODE_NAME, mod.PARAMS, ns)
    for node, kv in extra.items():
        by = {p.name: p for p in specs[node].PARAMS}
        for name, text in kv.items():
            spec = by.get(name)
            where = f"--param {NODE_NAMES[node]}:{name}"
            if spec is None and name != "use_sim_time":
                raise UserError("command line", where, "a parameter of that node: " + ", ".join(sorted(by)), name)
            try:
                value = text if spec is None or spec.kind is str else yaml.safe_load(text)
            except yaml.YAMLError:
                value = text
            if spec is not None:
                spec.check("command line", f"--param {NODE_NAMES[node]}:", value)
    cfg = load_config(a.config or default_config())
    if a.scenario:
        from ..model.scenario import build_inputs, load_scenario
        build_inputs(load_scenario(a.scenario), cfg)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="mgt-twin launch", description=__doc__.split("\n")[0])
    ap.add_argument("--config", help="engine config YAML")
    ap.add_argument("--params-file", help="ROS parameter file (default: config/nodes.yaml)")
    ap.add_argument("--lockstep", action="store_true", help="plant waits for each step's commands")
    ap.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID for all nodes")
    ap.add_argument("--namespace", metavar="NS", help="the twin's ROS namespace (default /mgt): its topics are "
                                                      "NS/measured/..., NS/cmd/...; two twins in two namespaces "
                                                      "share a domain without cross-talk")
    ap.add_argument("--scenario", help="scenario name or YAML (initial state and profiles)")
    ap.add_argument("--no-noise", action="store_true", help="sensor noise off")
    ap.add_argument("--duration", type=float, help="simulated seconds the plant steps; then the launcher stops "
                                                   "the graph and exits")
    ap.add_argument("--linger", type=float, default=2.0, help="with --duration: wall seconds the graph stays up "
                                                              "after the plant finished (subscribers catching up)")
    ap.add_argument("--wait-subscribers", type=int, help="lockstep: subscribers per truth topic before start")
    ap.add_argument("--initial-speed-frac", type=float, help="steady start speed fraction (no scenario)")
    ap.add_argument("--clock-rate", type=float, help="run on /clock at this many times real time (clock node, "
                                                    "use_sim_time for all)")
    ap.add_argument("--respawn", action="store_true", help="restart a node that exits (like respawn in ros2 launch)")
    ap.add_argument("--respawn-delay", type=float, default=1.0, help="wall seconds before a lost node is restarted")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NODE:NAME:=VALUE",
                    help="set one node parameter, e.g. plant:truth_history_depth:=50000 (repeatable; "
                         f"nodes: {', '.join(NODE_NAMES.values())})")
    a = ap.parse_args(argv)
    extra = parse_params(a.param)
    check(a, extra)
    return launch(a.config, a.params_file, a.lockstep, a.domain_id, respawn=a.respawn,
                  respawn_delay_s=a.respawn_delay, linger_s=a.linger, scenario=a.scenario,
                  noise=False if a.no_noise else None, duration_s=a.duration, wait_subscribers=a.wait_subscribers,
                  initial_speed_frac=a.initial_speed_frac, clock_rate=a.clock_rate, extra=extra,
                  namespace=a.namespace)


def parse_params(items) -> dict:
    """``["plant:duration_s:=10", ...]`` -> ``{"plant_node": {"duration_s": "10"}, ...}``.

    A malformed item or an unknown node is a :class:`mgt_twin.errors.UserError` naming it;
    the parameter name and value are checked against the node's specs by :func:`check`."""
    from ..errors import UserError
    by_name = {v: k for k, v in NODE_NAMES.items()}
    out: dict = {}
    for item in items:
        node, sep, rest = item.partition(":")
        name, sep2, value = rest.partition(":=")
        if not (sep and sep2 and node and name):
            raise UserError("command line", "--param", "NODE:NAME:=VALUE, e.g. plant:duration_s:=10", item)
        if node not in by_name:
            raise UserError("command line", f"--param {item}", f"a node out of {', '.join(by_name)}", node)
        out.setdefault(by_name[node], {})[name] = value
    return out


if __name__ == "__main__":
    from ..errors import UserError
    try:
        raise SystemExit(main())
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(exc.exit_code) from None
