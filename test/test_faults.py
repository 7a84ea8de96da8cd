"""Fault acceptance: the fuel controller dies mid-run and comes back (separate processes).

The four nodes run as separate processes (``mgt_twin.ros.launcher.Launch``) from a steady
start at 80 % speed, free-running at wall speed, and again in lockstep (as fast as the
graph answers).  The test kills the fuel controller with SIGKILL and checks, in the
plant's simulated time (the ``sim_time_s`` value of its /diagnostics and the stamps of
the measured signals):

* the plant reports ERROR ("fuel command lost") within 0.5 s of simulated time after
  the kill; the kill instant is bounded from below (by the stamp of the last measured
  TOT the test saw before sending the signal, and by the plant's last fuel command), so
  the check is, if anything, stricter;
* the documented safe action: the last fuel command is held for ``fuel_hold_s``, then
  the fuel flow ramps down (``fuel`` = hold -> ramp, flow decreasing);
* the plant does not stall: its simulated time keeps pace with the wall clock (in
  lockstep the plant stops at the first sample without a fuel answer, reports ERROR at
  once and, after ``lockstep_fuel_timeout_s`` of wall time, steps on without it);
* after the fuel controller is restarted, /diagnostics is back to OK, the plant applies
  the controller's commands again (``fuel`` = ok) and the TOT is under control again:
  the fuel flow climbs back from the ramped-down value and the measured TOT settles at
  TOT_ref.

Each test leases its own ROS_DOMAIN_ID, uses localhost discovery and leaves no process.
"""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
rclpy = pytest.importorskip("rclpy")
# One pytest worker runs this file's tests one after the other (``make test`` distributes
# by group, ``--dist loadgroup``).  Side by side -- a four-process lockstep graph on one
# worker, a restart rig on the other, as load scheduling pairs them -- 9 of 45 runs of
# the four lockstep tests failed on a 2-core machine (none with the graph alone, 10 runs,
# or the rigs alone, 20; none in 8 runs grouped).  Seen: a rig's fuel node answered a TOT
# sample (j = 60) its own publisher never sent; the graph's watcher had not yet discovered
# the fuel controller at the kill (node names logged).  The leased domains were distinct;
# the first is not explained (docs/benchmarks.md, "ROS tests on one worker").
pytestmark = pytest.mark.xdist_group("faults_graphs")

from mgt_twin.model.contract import load_contract  # noqa: E402
from mgt_twin.model.layout import X  # noqa: E402
from mgt_twin.ros.domain import DomainLease  # noqa: E402
from mgt_twin.ros.launcher import Launch  # noqa: E402
from mgt_twin.ros.messages import decode, loop_qos, msg_class  # noqa: E402
from mgt_twin.ros.nodes.plant_node import PARAMS  # noqa: E402
from mgt_twin.ros.runtime import make_executor  # noqa: E402

# the shipped defaults (config/nodes.yaml repeats them): the test checks what users get
HOLD_S = next(p.default for p in PARAMS if p.name == "fuel_hold_s")
RAMP_KG_S2 = next(p.default for p in PARAMS if p.name == "fuel_ramp_kg_s2")
TIMEOUT_S = next(p.default for p in PARAMS if p.name == "fuel_timeout_s")


def _level(st) -> int:
    return st.level if isinstance(st.level, int) else ord(st.level)


class Watcher:
    """A plain rclpy node: plant diagnostics, measured TOT and fuel flow, fuel commands."""

    def __init__(self, dom: int):
        from diagnostic_msgs.msg import DiagnosticArray

        from mgt_twin.ros.runtime import LocalNode
        self.local = LocalNode("fault_watcher", dom)
        self.node, self.ex = self.local.node, self.local.ex
        c = self.c = load_contract()
        self.diag = []                      # (wall, level, message, {key: value})
        self.tot = []                       # (sim s, degC)
        self.flow = []                      # (sim s, kg/s) measured fuel flow
        self.cmds = []                      # (wall, kg/s) control/fuel_flow
        self.node.create_subscription(DiagnosticArray, c.internal["diagnostics"].topic, self._on_diag, 100)
        tot = next(s for s in c.signals.values() if s.name == "turbine_outlet_temperature")
        flow = c.signals["fuel_mass_flow"]
        self.node.create_subscription(msg_class(tot.msg_type), tot.topic,
                                      lambda m: self._on_sig(self.tot, tot, m, self.last_stamp_tot), loop_qos())
        self.node.create_subscription(msg_class(flow.msg_type), flow.topic,
                                      lambda m: self.flow.append((self.sim_now(), decode(m, flow.field)[0])),
                                      loop_qos())
        fc = c.internal["fuel_command"]
        # transient local: a restarted controller's first commands reach this reader even
        # when it matches the new publisher late (the controller's publisher keeps them).
        # A volatile reader can miss them and take a later command, wound up towards the
        # valve limit, for the first: "not bumpless" with the node's log saying bumpless
        self.node.create_subscription(msg_class(fc.msg_type), fc.topic,
                                      lambda m: self.cmds.append((time.monotonic(), decode(m, fc.field)[0])),
                                      loop_qos(latched=True))
        self.stamp_tot = [None]

    def last_stamp_tot(self, ns):
        self.stamp_tot[0] = ns

    def _on_sig(self, store, sig, msg, hook):
        v, stamp = decode(msg, sig.field)
        hook(stamp)
        store.append((stamp * 1e-9, v))

    def sim_now(self) -> float:
        return self.stamp_tot[0] * 1e-9 if self.stamp_tot[0] is not None else float("nan")

    def _on_diag(self, arr):
        for st in arr.status:
            if st.name == "mgt_twin/plant":
                self.diag.append((time.monotonic(), _level(st), st.message, {kv.key: kv.value for kv in st.values}))

    def spin_until(self, cond, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return True
            self.ex.spin_once(timeout_sec=0.02)
        return cond()

    def last(self):
        return self.diag[-1] if self.diag else None

    def status(self) -> str:
        d = self.last()
        return "no plant diagnostics" if d is None else f"plant level {d[1]} '{d[2]}' {d[3]}"

    def close(self):
        self.local.close()


def _exited(la) -> str:
    """Which node exited, with the end of its output (for an assertion message)."""
    first = la.poll()
    if first is None:
        return "all nodes running"
    out = la.procs[first[0]].communicate()[0] or ""
    return f"{first[0]} exited with code {first[1]}:\n{out[-3000:]}"


@pytest.fixture(params=["free_running", "lockstep"])
def graph(request):
    lease = DomainLease()
    la = Launch(domain_id=lease.domain_id, initial_speed_frac=0.8, noise=False, lockstep=request.param == "lockstep",
                extra={"plant_node": {"diagnostics_period_s": 0.5}},
                popen_kwargs=dict(stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT))
    w = Watcher(lease.domain_id)
    la.start()
    try:
        yield la, w
    finally:
        la.stop(signal.SIGINT)
        for p in la.procs.values():
            if p.poll() is None:          # pragma: no cover - stop() kills after its grace time
                p.kill()
                p.wait()
        w.close()
        lease.close()


def test_fuel_controller_killed_and_restarted(graph, cfg):
    la, w = graph
    tot_ref_c = cfg["fuel_controller.tot_ref_design_k"] - 273.15

    def running(d):
        return d is not None and d[3].get("started") == "true" and d[1] == 0 and int(d[3]["fuel_cmd_count"]) >= 20

    assert w.spin_until(lambda: running(w.last()) and len(w.tot) >= 20 or la.poll() is not None, 180.0), \
        f"graph did not come up: {w.status()}; exited: {la.poll()}"
    assert la.poll() is None, _exited(la)

    # -- kill -9 the fuel controller ------------------------------------------------------
    t_kill_sim = w.sim_now()              # lower bound of the plant's simulated time at the kill
    la.procs["fuel_node"].send_signal(signal.SIGKILL)
    la.procs["fuel_node"].wait(timeout=30)
    wall_kill = time.monotonic()
    last_cmd = w.cmds[-1][1]
    i0 = len(w.diag)

    def first(pred, start=0):
        return next((d for d in w.diag[start:] if pred(d)), None)

    assert w.spin_until(lambda: first(lambda d: d[1] == 2, i0) is not None, 30.0), w.status()
    err = first(lambda d: d[1] == 2, i0)
    t_err = float(err[3]["sim_time_s"])
    lockstep = err[3]["lockstep"] == "true"
    # the safe action starts with the ERROR (free-running) or once lockstep_fuel_timeout_s
    # of waiting has run out, at the same simulated time (lockstep)
    assert w.spin_until(lambda: first(lambda d: "fuel command lost" in d[2], i0) is not None, 30.0), w.status()
    lost = first(lambda d: "fuel command lost" in d[2], i0)
    assert lost[3]["fuel"] == "hold" and lost[1] == 2, lost
    assert lost is err or (lockstep and "lockstep: no command" in err[2] and lost[3]["sim_time_s"] == err[3][
        "sim_time_s"] and lost[3]["fuel_pairing"] in ("lost", "latest")), (err, lost)
    # two lower bounds of the kill instant in simulated time: the last TOT stamp the test saw
    # before the signal, and the plant's last fuel command (the dead node sent it earlier)
    t_last_cmd = t_err - float(err[3]["fuel_cmd_age_s"])
    delay = t_err - max(t_kill_sim, t_last_cmd)
    print(f"\nfuel controller killed at sim >= {max(t_kill_sim, t_last_cmd):.2f} s; ERROR at sim {t_err:.2f} s "
          f"(+{delay:.2f} s; last command at {t_last_cmd:.2f} s)")
    assert delay <= 0.5, f"ERROR {delay:.2f} s (simulated) after the kill: {err}"
    # every report between the kill and the ERROR was OK (no false alarm before)
    assert all(d[1] == 0 for d in w.diag[i0:w.diag.index(err)]), w.diag[i0:w.diag.index(err)]

    # -- safe action: hold the last command, then ramp down; the plant keeps stepping ------
    assert w.spin_until(lambda: w.last()[3]["fuel"] in ("ramp", "min"), 30.0), w.status()
    holds = [d for d in w.diag[i0:] if d[3]["fuel"] == "hold"]
    assert all(abs(float(d[3]["fuel_flow_kg_s"]) - last_cmd) <= 1e-6 * last_cmd for d in holds), (last_cmd, holds)
    ramp0 = first(lambda d: d[3]["fuel"] in ("ramp", "min"), i0)
    held = float(ramp0[3]["sim_time_s"]) - t_err
    assert HOLD_S - 0.1 <= held <= HOLD_S + 0.3, f"held {held:.2f} s, expected {HOLD_S} s"
    assert w.spin_until(lambda: float(w.last()[3]["fuel_flow_kg_s"]) < 0.9 * last_cmd, 30.0), w.status()
    assert all(d[1] == 2 for d in w.diag[w.diag.index(err):]), "ERROR must persist while the fuel command is lost"
    assert float(w.last()[3]["sim_time_s"]) > t_err + HOLD_S, f"plant stalled: {w.status()}"
    sim_span = float(w.last()[3]["sim_time_s"]) - t_err
    wall_span = w.last()[0] - wall_kill
    assert sim_span > 0.5 * wall_span - 0.5, f"plant stalled: {sim_span:.2f} s simulated in {wall_span:.2f} s wall"
    m_low = float(w.last()[3]["fuel_flow_kg_s"])

    # -- restart: diagnostics back to OK, the TOT loop closed again ------------------------
    i1, n_new = len(w.diag), len(w.cmds)
    la.start_node("fuel_node")
    assert w.spin_until(lambda: first(lambda d: d[1] == 0 and d[3]["fuel"] == "ok", i1) is not None, 180.0), \
        w.status()
    ok = first(lambda d: d[1] == 0 and d[3]["fuel"] == "ok", i1)
    t_ok = float(ok[3]["sim_time_s"])
    assert w.spin_until(lambda: len(w.cmds) >= n_new + 3, 30.0), "no commands from the restarted controller"
    first_new = w.cmds[n_new][1]
    before = w.diag[w.diag.index(ok) - 1]                                 # the status just before
    m_before = float(before[3]["fuel_flow_kg_s"])                         # applied flow then
    # the flow may ramp on between that status and the restart's first answer: diagnostics
    # come every 0.5 s wall, and under load the ramp of that gap alone can exceed the
    # 10 % allowance
    ramp_on = RAMP_KG_S2 * max(t_ok - float(before[3]["sim_time_s"]), 0.0) if before[3]["fuel"] == "ramp" else 0.0
    print(f"fuel controller restarted: OK again at sim {t_ok:.2f} s; fuel ramped down to {m_before:.3e} kg/s, "
          f"first new command {first_new:.3e} kg/s (ramp since that status {ramp_on:.1e} kg/s)")
    # bumpless from the measured (ramped-down) flow, not a jump back to the start value
    assert m_before <= m_low and abs(first_new - m_before) <= 0.1 * last_cmd + ramp_on, \
        (first_new, m_before, last_cmd, ramp_on)

    # TOT control back: the plant applies the controller's commands, which drive the fuel
    # flow back up while the TOT is below TOT_ref (the thermal recovery itself takes ~50 s)
    def loop_closed():
        d = w.last()
        recent = [v for t, v in w.tot if t >= t_ok]
        return (d[1] == 0 and d[3]["fuel"] == "ok" and float(d[3]["fuel_cmd_age_s"]) <= TIMEOUT_S
                and float(d[3]["fuel_flow_kg_s"]) > first_new + 0.2 * last_cmd and recent and recent[-1] < tot_ref_c)

    assert w.spin_until(loop_closed, 120.0), \
        f"TOT loop not back: TOT {[round(v, 2) for _, v in w.tot[-3:]]} (ref {tot_ref_c:.2f}), {w.status()}"
    d = w.last()
    applied = float(d[3]["fuel_flow_kg_s"])
    # the status reports a command the plant applied: one the controller sent.  This reader
    # takes the commands on their own topic, which under load can arrive seconds after the
    # status that reports one of them (a transient-local reader matching the restarted
    # publisher takes its history first: seen 4.4e-4 kg/s received against 1.1e-3 applied),
    # so it waits for that command (the status prints 7 digits) before comparing
    came = w.spin_until(lambda: any(abs(v - applied) <= 1e-6 * applied for _, v in w.cmds), 15.0)
    sent = [v for _, v in w.cmds]
    print(f"TOT loop closed again: fuel {applied:.3e} kg/s at sim {float(d[3]['sim_time_s']):.2f} s, "
          f"TOT {w.tot[-1][1]:.2f} degC (ref {tot_ref_c:.2f})")
    assert came, f"the plant applied {applied:.6e} kg/s, a command the controller never sent: {sent[-5:]}"
    # normal operation: OK from the recovery on.  On a heavily loaded machine a starved
    # process can miss fuel_timeout_s worth of samples once; such an alarm must clear
    # again by itself (and is printed), a persistent one fails
    again = [d for d in w.diag[w.diag.index(ok):] if d[1]]
    if again:
        print(f"transient alarms after the recovery (load?): {[(d[3]['sim_time_s'], d[2]) for d in again]}")
    assert w.spin_until(lambda: w.last()[1] == 0, 10.0), w.status()
    assert la.poll() is None, _exited(la)


@pytest.mark.parametrize("graph", ["free_running"], indirect=True)
def test_launcher_notice_pipe_alone_names_the_node_and_starts_the_safe_action(graph):
    """The launcher's notice pipe (:mod:`mgt_twin.ros.notice`) works with no /diagnostics
    status at all: a bare :class:`Launch` runs no supervisor, so nothing but the pipe can
    tell the plant.  The plant must name the node, hold the speed, report ``lost_via`` =
    pipe, clear it on the next notice and ignore a notice older than one it applied."""
    la, w = graph

    def running(d):
        return d is not None and d[3].get("started") == "true" and d[1] == 0 and int(d[3]["fuel_cmd_count"]) >= 5

    assert w.spin_until(lambda: running(w.last()) or la.poll() is not None, 180.0), \
        f"graph did not come up: {w.status()}; exited: {la.poll()}"
    assert la.poll() is None, _exited(la)
    assert w.last()[3]["launcher_notice"] == "pipe", w.status()

    def first(pred, start):
        return next((d for d in w.diag[start:] if pred(d)), None)

    i0 = len(w.diag)
    la.notify(5, ["irb"])                 # the IRB is in fact running: only the notice says lost
    named = lambda d: d[1] == 2 and "irb node lost" in d[2]   # noqa: E731
    assert w.spin_until(lambda: first(named, i0) is not None, 10.0), w.status()
    err = first(named, i0)
    assert err[3]["lost_nodes"] == "irb" and err[3]["lost_via"] == "pipe" and err[3]["irb"] == "hold", err
    i1 = len(w.diag)
    la.notify(6, [])
    assert w.spin_until(lambda: first(lambda d: d[3]["lost_nodes"] == "", i1) is not None, 10.0), w.status()
    i2 = len(w.diag)
    la.notify(4, ["irb"])                 # older than 6: a delayed report must not undo the newer one
    w.spin_until(lambda: False, 1.0)
    assert all("irb" not in d[3]["lost_nodes"] for d in w.diag[i2:]), w.diag[-1]
    # the running IRB's next command ends the hold: OK again
    assert w.spin_until(lambda: w.last()[1] == 0 and w.last()[3]["irb"] == "ok", 30.0), w.status()
    assert la.poll() is None, _exited(la)


class _FuelRig:
    """A lockstep fuel-controller node alone on a leased domain, with a stand-in sensor node
    (TOT and flow publishers, transient local as the sensor node's) and a command reader;
    one executor spins both.  A context manager: the node and the context go at exit."""

    def __init__(self, cfg):
        self.cfg = cfg

    def __enter__(self):
        from rclpy.context import Context
        from rclpy.node import Node

        from mgt_twin.ros.messages import Encoder

        c = load_contract()
        self.tot, self.flow = c.signals["turbine_outlet_temperature"], c.signals["fuel_mass_flow"]
        cmd = c.internal["fuel_command"]
        self.lease = DomainLease()
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=self.lease.domain_id)
        self.fuel = None
        try:
            self.src = Node("sensor_history", context=self.ctx)
            qos = loop_qos(latched=True)
            self.pub_t = self.src.create_publisher(msg_class(self.tot.msg_type), self.tot.topic, qos)
            self.pub_f = self.src.create_publisher(msg_class(self.flow.msg_type), self.flow.topic, qos)
            self.enc_t = Encoder(self.tot.msg_type, self.tot.field)
            self.enc_f = Encoder(self.flow.msg_type, self.flow.field)
            self.got = []
            self.src.create_subscription(msg_class(cmd.msg_type), cmd.topic,
                                         lambda msg: self.got.append(decode(msg, cmd.field)[0]), qos)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def start_node(self):
        from rclpy.parameter import Parameter

        from mgt_twin.ros.nodes.fuel_node import FuelNode
        self.fuel = FuelNode(context=self.ctx, parameter_overrides=[
            Parameter("lockstep", value=True), Parameter("engine_config", value=str(self.cfg.path)),
            Parameter("initial_speed_frac", value=0.8)])
        self.ex = make_executor(context=self.ctx)
        self.ex.add_node(self.src)
        self.ex.add_node(self.fuel)
        return self.fuel

    def publish_tot(self, j, t_k=850.0):
        self.pub_t.publish(self.enc_t.fill(self.tot.from_si(t_k), j * 100_000_000))

    def publish_flow(self, j, m):
        self.pub_f.publish(self.enc_f.fill(self.flow.from_si(m), j * 100_000_000))

    def spin(self, cond, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not cond():
            self.ex.spin_once(timeout_sec=0.02)
        return cond()

    def __exit__(self, *exc):
        if self.fuel is not None:
            self.fuel.destroy_node()
        rclpy.shutdown(context=self.ctx)
        self.lease.close()
        return False


def test_lockstep_restart_answers_the_newest_replayed_sample(cfg):
    """A fuel controller restarted into a lockstep graph receives the TOT topic's history in
    a burst (transient local), oldest first, and the flow readings live (volatile: the
    replayed old ones once made its first command the pre-loss flow).  It must answer
    once, for the newest TOT sample, bumpless from the live flow reading that follows it
    -- not from an old one -- and keep running (a flow sample arriving during the burst
    once crashed it)."""
    with _FuelRig(cfg) as rig:
        m_hist = [4.0e-4 + 1e-6 * j for j in range(50, 60)]          # kg/s, samples 50..59
        for j, m in zip(range(50, 60), m_hist, strict=True):
            rig.publish_tot(j)
            rig.publish_flow(j, m)
        fuel = rig.start_node()
        rig.spin(lambda: fuel.burst is not None and fuel.burst[1] == 59 * 10, 30.0)
        rig.spin(lambda: False, 0.6)              # past the settle time: no live flow reading yet
        assert not rig.got, f"answered before a live flow reading: {rig.got}"
        m_live = 2.0e-5                           # the flow the plant applies now (ramped down)
        rig.publish_flow(59, m_live)
        rig.spin(lambda: rig.got, 30.0)
        rig.spin(lambda: False, 1.0)              # anything more the burst would cause
        assert len(rig.got) == 1, f"{len(rig.got)} answers to the replayed burst: {rig.got}"
        assert fuel.j == 59, f"answered sample {fuel.j}, the newest is 59"
        assert abs(rig.got[0] - m_live) <= 1e-9 + 1e-6 * m_live, (rig.got[0], m_live, m_hist[-1])
        # the next live sample is answered as usual
        rig.publish_tot(60)
        rig.spin(lambda: len(rig.got) >= 2, 10.0)
        assert len(rig.got) == 2 and fuel.j == 60, (rig.got, fuel.j)


def test_lockstep_restart_into_a_young_run_waits_for_the_rest_of_the_burst(cfg):
    """Restarted into a run younger than its reader's depth, the fuel controller's TOT
    burst starts at step 0 -- which is also all a node sees at the start of a run.  Should
    the rest of the burst come a settle period late (under load), the node would answer
    step 0 as the start, from the run's initial state: not bumpless.  So step 0 counts as
    the start only after two settle periods with no flow reading (one means the plant has
    stepped); here the burst's rest comes late, after a reading, and the answer is for its
    newest sample, bumpless from the live flow."""
    with _FuelRig(cfg) as rig:
        fuel = rig.start_node()
        assert rig.spin(lambda: rig.pub_f.get_subscription_count() >= 1, 30.0), "flow reader not matched"
        rig.publish_tot(0)
        rig.publish_flow(0, 3.0e-4)               # a reading: the plant has stepped, the run is under way
        rig.spin(lambda: rig.got or (fuel.burst is not None and fuel.settle.polls >= 3), 30.0)
        assert not rig.got, f"answered step 0 with a flow reading in (a running graph): {rig.got}"
        assert fuel.settle.polls >= 3 and fuel.m_meas is not None, (fuel.settle.polls, fuel.m_meas)
        for j in range(1, 60):                    # the rest of the burst, late
            rig.publish_tot(j)
        assert rig.spin(lambda: fuel.burst is not None and fuel.burst[1] == 59 * 10, 30.0), fuel.burst
        m_live = 2.0e-5
        rig.publish_flow(59, m_live)
        rig.spin(lambda: rig.got, 30.0)
        rig.spin(lambda: False, 1.0)
        assert len(rig.got) == 1 and fuel.j == 59, (rig.got, fuel.j)
        assert abs(rig.got[0] - m_live) <= 1e-9 + 1e-6 * m_live, (rig.got[0], m_live)


def test_lockstep_start_of_a_run_is_answered_after_two_settle_periods(cfg):
    """The start of a run: step 0's TOT and no flow reading.  The fuel controller answers
    step 0 once, from the run's initial state, after two settle periods -- not at the first
    (the rest of a restart's burst could still come), and not never."""
    from mgt_twin.control.fuel import FuelController
    from mgt_twin.model.start import initial_state
    with _FuelRig(cfg) as rig:
        fuel = rig.start_node()
        rig.publish_tot(0, 850.0)
        assert rig.spin(lambda: rig.got, 30.0), "step 0 never answered"
        rig.spin(lambda: False, 0.5)
        assert len(rig.got) == 1 and fuel.j == 0 and fuel.settle.polls == 2, (rig.got, fuel.j, fuel.settle.polls)
        st = initial_state(cfg, "", 0.8)
        ctl = FuelController.from_config(cfg)
        ctl.integ = float(st.x[X.FUEL_INT])
        want = ctl.step(850.0, fuel.setpoint("tot_ref", 0), fuel.setpoint("mode", 0), fuel.setpoint("m_open", 0))
        assert rig.got[0] == pytest.approx(want, rel=1e-12), (rig.got[0], want)
