"""Fault acceptance under the real ``mgt-twin launch``: every node killed in turn.

One ``python -m mgt_twin.cli.main launch --respawn`` per mode (free-running at wall speed,
and lockstep), steady start at 80 % speed, noise off.  For the fuel controller, the sensor
node, the IRB and the plant in turn the test sends SIGKILL and checks:

* ERROR on /diagnostics naming the node within 0.5 s of simulated time (the plant hears of
  the loss through the launcher's notice pipe as well as its /diagnostics status, see
  :mod:`mgt_twin.ros.notice`).  The kill instant is bounded from below by the stamp of the newest control/shaft_speed step the
  test has seen before sending the signal (the plant publishes one every step), so the
  check is, if anything, stricter.  For the IRB, fuel and sensor nodes it is the plant's
  ERROR ("irb node lost", ...; for the sensor node not "fuel command lost": "no
  measured TOT"); a lost plant is reported by the launcher ("plant lost") and its
  simulated time stands still;
* the graph keeps stepping with the safe action: the plant's simulated time advances
  while the node is away, with ``fuel`` = hold / ramp / min (fuel controller, sensor
  node) or ``irb`` = hold and the shaft speed held at its value (IRB); a lost plant
  leaves the other three processes running;
* ``--respawn`` brings the node back and both the launcher's and the plant's status
  return to OK (safe action ended).

At the end SIGKILL of the launcher must leave none of the processes it started (checked
by pid, every respawned one included).  The launcher itself is started with
PR_SET_PDEATHSIG, so a killed pytest run leaves nothing either.
"""
from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
rclpy = pytest.importorskip("rclpy")

from mgt_twin.model.contract import load_contract  # noqa: E402
from mgt_twin.ros.domain import DomainLease, ros_env  # noqa: E402
from mgt_twin.ros.launcher import _child_setup  # noqa: E402
from mgt_twin.ros.messages import decode, msg_class  # noqa: E402

SPEED_FRAC = 0.8
RESPAWN_DELAY_S = 2.0
KILL_ORDER = ("fuel_controller", "sensors", "irb", "plant")


def _level(st) -> int:
    return st.level if isinstance(st.level, int) else ord(st.level)


class Watcher:
    """Plant and launcher diagnostics, the newest plant step, the measured speed."""

    def __init__(self, dom: int):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

        from mgt_twin.ros.runtime import LocalNode
        self.local = LocalNode("launch_fault_watcher", dom)
        c = load_contract()
        self.plant, self.launcher = [], []          # (wall, level, message, values)
        self.step_ns = None                         # newest control/shaft_speed stamp
        self.speed = []                             # (sim s, rad/s) measured shaft speed
        node = self.local.node
        node.create_subscription(DiagnosticArray, c.internal["diagnostics"].topic, self._on_diag, 100)
        sp = c.internal["shaft_speed_irb"]
        newest = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(msg_class(sp.msg_type), sp.topic,
                                 lambda m: setattr(self, "step_ns", decode(m, sp.field)[1]), newest)
        ms = c.signals["shaft_speed"]
        node.create_subscription(msg_class(ms.msg_type), ms.topic,
                                 lambda m: self.speed.append((decode(m, ms.field)[1] * 1e-9, decode(m, ms.field)[0])),
                                 100)

    def _on_diag(self, arr):
        for st in arr.status:
            rec = (time.monotonic(), _level(st), st.message, {kv.key: kv.value for kv in st.values})
            if st.name == "mgt_twin/plant":
                self.plant.append(rec)
            elif st.name == "mgt_twin/launcher":
                self.launcher.append(rec)

    def spin(self, seconds: float = 0.0):
        end = time.monotonic() + seconds
        while True:
            self.local.ex.spin_once(timeout_sec=0.01)
            if time.monotonic() >= end:
                return

    def until(self, cond, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return True
            self.local.ex.spin_once(timeout_sec=0.02)
        return bool(cond())

    def first(self, store, pred, start=0):
        return next((d for d in store[start:] if pred(d)), None)

    def pids(self) -> dict[str, int]:
        """Node name -> pid, from the launcher's newest status."""
        if not self.launcher:
            return {}
        out = {}
        for k, v in self.launcher[-1][3].items():
            m = re.match(r"running \(pid (\d+)\)", v)
            if m:
                out[k] = int(m.group(1))
        return out

    def state(self) -> str:
        p = self.plant[-1] if self.plant else None
        la = self.launcher[-1] if self.launcher else None
        return (f"plant: {p[1:3] if p else None} {p[3] if p else ''}\n"
                f"launcher: {la[1:3] if la else None}")

    def close(self):
        self.local.close()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                                         # a zombie is dead for our purpose
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _ok(w: Watcher, i_plant: int, i_launch: int) -> bool:
    p = w.first(w.plant, lambda d: d[1] == 0 and d[3].get("started") == "true" and d[3].get("fuel") == "ok"
                and d[3].get("irb") == "ok" and not d[3].get("lost_nodes"), i_plant)
    la = w.first(w.launcher, lambda d: d[1] == 0, i_launch)
    return p is not None and la is not None and w.launcher[-1][1] == 0


@pytest.mark.parametrize("mode", ["free_running", "lockstep"])
def test_every_node_killed_and_respawned_under_mgt_twin_launch(mode, cfg, tmp_path):
    lockstep = mode == "lockstep"
    n_hold = SPEED_FRAC * cfg["design.speed_rpm"] * 2 * math.pi / 60
    with DomainLease() as dom:
        w = Watcher(dom)
        args = [sys.executable, "-m", "mgt_twin.cli.main", "launch", "--domain-id", str(dom), "--initial-speed-frac",
                str(SPEED_FRAC), "--no-noise", "--respawn", "--respawn-delay", str(RESPAWN_DELAY_S)]
        if lockstep:
            args.append("--lockstep")
        log = open(tmp_path / "launch.log", "w+")             # a file: a full pipe would block the nodes
        proc = subprocess.Popen(args, cwd=ROOT, env=ros_env(dom), stdout=log, stderr=subprocess.STDOUT, text=True,
                                preexec_fn=_child_setup(os.getpid(), 0))

        def output() -> str:
            log.flush()
            return (tmp_path / "launch.log").read_text()[-3000:]

        seen: set[int] = set()
        report = []
        try:
            assert w.until(lambda: _ok(w, 0, 0) and len(w.pids()) == 4 or proc.poll() is not None, 240.0), \
                f"graph did not come up:\n{w.state()}"
            assert proc.poll() is None, output()
            for name in KILL_ORDER:
                pids = w.pids()
                seen.update(pids.values())
                w.spin(0.05)
                # under load the first step stamps can still be on their way
                assert w.until(lambda: w.step_ns is not None, 60.0), f"no plant step seen:\n{w.state()}"
                bound = w.step_ns * 1e-9                         # the plant is at or past this step
                ip, il = len(w.plant), len(w.launcher)
                os.kill(pids[name], signal.SIGKILL)
                wall_kill = time.monotonic()
                if name == "plant":
                    def lost_err(il=il):
                        return w.first(w.launcher, lambda r: r[1] == 2 and "plant lost" in r[2], il)

                    assert w.until(lost_err, 10.0), w.state()
                    err = lost_err()
                    others = {n: p for n, p in pids.items() if n != "plant"}
                    assert all(_alive(p) for p in others.values()), f"other nodes died with the plant: {others}"
                    report.append(f"plant lost: launcher ERROR {err[0] - wall_kill:.2f} s (wall) after the kill")
                    jp = len(w.plant)
                else:
                    label = f"{name} node lost"
                    def named_err(ip=ip, label=label):
                        return w.first(w.plant, lambda r: r[1] == 2 and label in r[2], ip)

                    assert w.until(named_err, 10.0), w.state()
                    err = named_err()
                    jp = w.plant.index(err) + 1
                    t_err = float(err[3]["sim_time_s"])
                    assert t_err - bound <= 0.5, f"ERROR {t_err - bound:.2f} s (simulated) after the kill: {err}"
                    # the launcher's notice pipe is in place (DDS alone can stall ~1 s on a kill)
                    assert err[3]["launcher_notice"] == "pipe", err
                    if name == "sensors":
                        assert "fuel command lost" not in err[2] and "no measured TOT" in err[2], err[2]
                    # the safe action, with the plant still stepping
                    key, act = ("irb", ("hold",)) if name == "irb" else ("fuel", ("hold", "ramp", "min"))

                    def stepping(d, key=key, act=act, t_err=t_err):
                        return d[3].get(key) in act and float(d[3]["sim_time_s"]) >= t_err + 0.5

                    assert w.until(lambda ip=ip, stepping=stepping: w.first(w.plant, stepping, ip), 30.0), \
                        f"no safe action with the plant stepping after the {name} kill:\n{w.state()}"
                    assert all(d[1] == 2 for d in w.plant[w.plant.index(err):]
                               if d[3].get(key) in act), "ERROR must persist during the safe action"
                    if name == "irb":
                        # under load the speed samples after the kill may still be on their way
                        assert w.until(lambda t_err=t_err: any(t >= t_err + 0.5 for t, _ in w.speed), 30.0), \
                            f"no shaft speed sample after the irb kill:\n{w.state()}"
                        held = [v for t, v in w.speed if t >= t_err]
                        assert held and all(abs(v - n_hold) < 0.01 * n_hold for v in held), held[-5:]
                    report.append(f"{name}: ERROR at +{t_err - bound:.2f} s simulated, safe action "
                                  f"{w.first(w.plant, stepping, ip)[3][key]}")
                # --respawn: back to OK (launcher and plant, no safe action left)
                jl = w.launcher.index(w.first(w.launcher, lambda d: d[1] == 2, il)) + 1
                def back(jp=jp, jl=jl, name=name, old=pids[name]):
                    return _ok(w, jp, jl) and name in w.pids() and w.pids()[name] != old

                assert w.until(back, 180.0), \
                    f"not OK again after the {name} respawn:\n{w.state()}"
                report.append(f"  {name} respawned: OK again {time.monotonic() - wall_kill:.1f} s (wall) after "
                              f"the kill")
                assert proc.poll() is None, output()
            seen.update(w.pids().values())
            print(f"\n{mode}: " + "\n".join(report))
        finally:
            # SIGKILL of the launcher: nothing it started may survive
            seen.update(w.pids().values())
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=30)
            out = output()
            log.close()
            w.close()
        end = time.monotonic() + 10.0
        while time.monotonic() < end and any(_alive(p) for p in seen):
            time.sleep(0.1)
        left = [p for p in seen if _alive(p)]
        for p in left:                               # pragma: no cover - clean up, then fail
            os.kill(p, signal.SIGKILL)
        assert not left, f"processes left after SIGKILL of the launcher: {left}"
        assert "Traceback" not in out, out[-3000:]



def _rpm(v: float) -> float:
    return v * 60 / (2 * math.pi)


class DeskGraph:
    """``mgt-twin launch --lockstep`` (noise off, steady start) with a watcher and a control
    desk publishing cmd/n_ref; on exit SIGKILL of the launcher must leave none of the four
    nodes, and the log no traceback."""

    def __init__(self, tmp_path):
        self.tmp_path = tmp_path
        self.pids: dict[str, int] = {}

    def __enter__(self) -> "DeskGraph":
        from std_msgs.msg import Float64
        self.Float64 = Float64
        self.lease = DomainLease()
        dom = self.lease.__enter__()
        self.w = w = Watcher(dom)
        nref = load_contract().commands["n_ref"]
        self.pub = w.local.node.create_publisher(msg_class(nref.msg_type), nref.topic, 10)
        args = [sys.executable, "-m", "mgt_twin.cli.main", "launch", "--domain-id", str(dom), "--initial-speed-frac",
                str(SPEED_FRAC), "--no-noise", "--lockstep"]
        self.log = open(self.tmp_path / "launch.log", "w+")
        self.proc = subprocess.Popen(args, cwd=ROOT, env=ros_env(dom), stdout=self.log, stderr=subprocess.STDOUT,
                                     text=True, preexec_fn=_child_setup(os.getpid(), 0))
        try:
            assert w.until(lambda: _ok(w, 0, 0) and len(w.pids()) == 4 and self.pub.get_subscription_count() >= 1
                           or self.proc.poll() is not None, 240.0), f"graph did not come up:\n{w.state()}"
            assert self.proc.poll() is None, self.text()
        except BaseException as e:                # __exit__ is not called for a failed __enter__
            self.pids = w.pids()
            self.__exit__(type(e), e, None)
            raise
        self.pids = w.pids()
        return self

    def text(self) -> str:
        self.log.flush()
        return (self.tmp_path / "launch.log").read_text()

    def desk(self, n_ref_rpm: float, cond):
        """A condition for ``Watcher.until`` that sends the set point at 10 Hz while it waits,
        as a control desk does (a node just continued or restarted gets it too)."""
        def f():
            self.pub.publish(self.Float64(data=float(n_ref_rpm)))
            self.w.spin(0.1)
            return cond() or self.proc.poll() is not None
        return f

    def __exit__(self, exc_type, exc, tb):
        try:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait(timeout=30)
            out = self.text()
            self.log.close()
        finally:
            self.w.close()
            self.lease.__exit__(None, None, None)
        end = time.monotonic() + 10.0
        while time.monotonic() < end and any(_alive(p) for p in self.pids.values()):
            time.sleep(0.1)
        left = [p for p in self.pids.values() if _alive(p)]
        for p in left:                               # pragma: no cover - clean up, then fail
            os.kill(p, signal.SIGKILL)
        if exc_type is None:
            assert not left, f"processes left after SIGKILL of the launcher: {left}"
            assert "Traceback" not in out, out[-3000:]
        return False


def test_irb_stall_in_lockstep_hands_back_without_a_loop_delay(cfg, tmp_path):
    """The IRB's link stalls in lockstep (the process stopped, as a DDS stall stops it), the
    plant declares the command lost and steps on with its stand-in governor, the IRB comes
    back: a speed step right then must be followed as from a fresh loop.

    The failure this guards against: the IRB's deep speed queue holds every sample the
    plant published during the stall, and in lockstep each answer lets the plant take one
    step, so an IRB that answers them in turn goes on answering samples as old as the
    stall -- a loop delay of seconds that never drains.  A speed step then drives the shaft
    to 155-236 krpm, and a fuel transient can do the same (630 krpm).
    """
    target = 1.1 * SPEED_FRAC * cfg["design.speed_rpm"]
    with DeskGraph(tmp_path) as g:
        w = g.w
        assert w.until(lambda: int(w.plant[-1][3]["step"]) > 300, 60.0), w.state()   # the IRB well past its start
        ip = len(w.plant)
        os.kill(g.pids["irb"], signal.SIGSTOP)
        try:
            # the plant gives up waiting (lockstep_irb_timeout_s) and steps on without the
            # IRB; let it run a while, so that a queue would hold hundreds of samples
            assert w.until(lambda: w.first(w.plant, lambda d: d[3].get("irb") == "hold", ip), 30.0), w.state()
            k_lost = int(w.first(w.plant, lambda d: d[3].get("irb") == "hold", ip)[3]["step"])
            assert w.until(lambda: int(w.plant[-1][3]["step"]) > k_lost + 500, 30.0), w.state()
        finally:
            os.kill(g.pids["irb"], signal.SIGCONT)
        t_step = w.speed[-1][0]
        # DDS may take a moment to deliver to a process just continued
        assert w.until(g.desk(target, lambda: _rpm(w.speed[-1][1]) > 0.99 * target), 120.0), w.state()
        t_reach = w.speed[-1][0]
        assert w.until(g.desk(target, lambda: w.speed[-1][0] > t_reach + 15.0), 120.0), w.state()
        after = [_rpm(v) for t, v in w.speed if t >= t_step]
        late = [_rpm(v) for t, v in w.speed if t >= t_reach + 5.0]
        assert max(after) < 1.02 * target, f"overspeed after the hand-back: {max(after):.0f} rpm"
        assert late and all(abs(n - target) < 0.01 * target for n in late), late[-5:]
        assert w.plant[-1][3]["irb"] == "ok" and w.plant[-1][1] == 0, w.state()
        # the IRB says it re-engaged bumpless (the launcher relays its log: give it time)
        assert w.until(lambda: "re-engaging" in g.text(), 20.0), g.text()[-2000:]


def test_overspeed_trip_under_mgt_twin_launch(cfg, tmp_path):
    """A control desk commands more speed than the engine may run (lockstep graph of
    ``mgt-twin launch``): the IRB follows it up to ``shaft.overspeed_trip_rpm``, where the
    plant trips -- ERROR naming the trip, fuel off, latched -- and the rotor is run down to
    the cool-down speed and held there, however the desk insists."""
    limit = cfg["shaft.overspeed_trip_rpm"]
    target = 1.08 * limit                          # inside the n_ref topic's range
    with DeskGraph(tmp_path) as g:
        w = g.w
        ip = len(w.plant)

        def tripped():
            return w.first(w.plant, lambda d: d[3].get("trip") == "overspeed", ip)

        assert w.until(g.desk(target, tripped), 180.0), f"no trip:\n{w.state()}"
        d = tripped()
        assert d[1] == 2 and "overspeed trip" in d[2] and f"{limit:.0f} rpm limit" in d[2], d
        t_trip = float(d[3]["sim_time_s"])
        cool = cfg["shaft.trip_cooldown_rpm"]
        ramp_s = (limit - cool) / cfg["irb.ramp_rpm_per_s"]
        # the desk keeps asking for more: the rotor is run down all the same, and held
        assert w.until(g.desk(target, lambda: w.speed[-1][0] > t_trip + ramp_s + 10.0), 180.0), w.state()
        after = [_rpm(v) for t, v in w.speed if t >= t_trip]
        assert max(after) < 1.05 * limit, max(after)
        held = [_rpm(v) for t, v in w.speed if t >= t_trip + ramp_s + 5.0]
        assert held and all(abs(n - cool) < 0.02 * cool for n in held), held[-5:]
        last = w.plant[-1]
        assert last[1] == 2 and last[3]["trip"] == "overspeed" and last[3]["irb"] == "trip", last
        assert float(last[3]["fuel_flow_kg_s"]) == 0.0, last
        assert g.proc.poll() is None
