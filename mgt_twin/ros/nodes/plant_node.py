"""Plant node: :class:`mgt_twin.model.plant.Plant` on the ROS graph.

Subscribes  control/generator_power (IRB), control/fuel_flow (fuel controller).
Publishes   control/shaft_speed (JointState ['shaft'], velocity rad/s) every 10 ms step,
            for the IRB (which reads speed directly, like the real one);
            truth/<name> of every contract signal at the 10 Hz sample instants, in the
            contract's type and unit (Temperature degC, variance 0; FluidPressure Pa;
            Float64); /diagnostics (DiagnosticArray, status ``mgt_twin/plant``) at once
            on every change of level or fault state and every ``diagnostics_period_s``
            (wall s) besides: plant status bits (describe_status) -> WARN (map edges,
            limits) / ERROR (surge, choke, matching failed); lost or stale command
            input -> ERROR (see *Faults*); waiting for the graph -> WARN.

Time.  One fixed plant step (``simulation.dt_s`` = 10 ms) per tick.  Every stamp is the
plant's simulated time t_k = k dt of the step the value belongs to (integer ns), so
stamps identify steps exactly.

Free-running mode (lockstep false): a timer of period dt on the node clock -- wall time,
or ``/clock`` with ``use_sim_time`` (e.g. from :mod:`mgt_twin.ros.nodes.clock_node`) -- steps
with the latest commands (zero-order hold, one step of transport delay, like a real
bench).  Steps are keyed to the clock: step k runs in the timer slot k after the start,
so a slot the executor missed is caught up in the next tick (at most
``max_catch_up_steps``) and the simulated time tracks the clock.  The plant starts
stepping once its command inputs have publishers and the sensor / fuel loop is
connected (as in lockstep), or after ``start_wait_s`` anyway.  Tick timing is counted
for ``mgt-twin bench`` (diagnostics values ``ticks``, ``late_ticks`` = ticks that started
more than ``late_tick_ms`` after their slot, missed slots included, ``max_late_ms``).

Lockstep mode (lockstep true), the order of the batch kernel (mgt_twin.model.kernel.run):
for step k the plant publishes control/shaft_speed(t_k) and, at a sample instant, the true
TOT (the state x[T_T_OUT], which *is* the output y[T5] of that step) first; then waits for
the IRB command of step k and, at a sample instant, the fuel command of that sample
(IRB <- speed; sensor -> measured TOT -> fuel controller); then steps and publishes the
other truth signals of t_k.  No timer: the graph runs as fast as it answers.  The IRB's
command (a JointState in the contract) carries the stamp of the speed sample it answers
and is matched to its step by stamp (stale or duplicate ones dropped); the fuel command
is std_msgs/Float64 (no stamp), matched by order: reliable QoS with a deep queue, the
controllers answer each input exactly once, and the plant only starts once every loop
endpoint is matched (:mod:`mgt_twin.ros.lockstep`).  When
``duration_s`` is reached the plant reports ``lockstep_wall_s`` and ``lockstep_speedup``
(simulated / wall seconds from the first step, start-up excluded) on /diagnostics; all
along it reports the wall time between steps as a cumulative histogram
(``step_latency_hist``, :mod:`mgt_twin.ros.step_latency`: what the soak reads).

Faults.  The safe actions are plain-Python state machines (:mod:`mgt_twin.ros.safe_action`,
the lockstep pairing :mod:`mgt_twin.ros.lockstep`); all their times are simulated seconds
(plant steps x dt) unless marked wall.
  * Fuel command lost: no control/fuel_flow for ``fuel_timeout_s`` (default 0.4 s = 4
    missed 10 Hz samples) -> /diagnostics ERROR at once ("fuel command lost").  Safe
    action: **hold** the last fuel command for ``fuel_hold_s`` more, then **ramp** the
    fuel flow down at ``fuel_ramp_kg_s2`` to ``fuel_min_kg_s`` (0 = the fuel
    controller's lower limit ``fuel_controller.mf_min_kg_s``) and stay there (the
    combustor stays lit; the IRB keeps holding speed, drawing on the stored heat).
    The ``fuel`` diagnostics value says ``ok`` / ``hold`` / ``ramp`` / ``min``.  The
    first fuel command after the loss ends the fault: the plant applies it and reports
    OK again (a restarted fuel controller starts bumpless from the measured fuel flow).
  * Generator-power command lost (no control/generator_power for ``stale_timeout_s``):
    ERROR, and the plant's **stand-in speed governor** (the IRB's law and limits from the
    engine config, bumpless from the last applied power) holds the shaft at the speed it
    had -- the generator is the rotor's only brake, so neither a fixed power nor no load
    is safe (see :mod:`mgt_twin.ros.safe_action`).  ``irb`` = ``ok`` / ``hold``.  The
    first IRB command ends it (in lockstep: its answer to the plant's current step; a
    restarted IRB starts bumpless from the power the plant applied).
  * A node lost, as reported by ``mgt-twin launch`` (status ``mgt_twin/launcher`` on
    /diagnostics, the moment the process exits, and through the notice pipe the launcher
    hands the plant, polled every ``NOTICE_POLL_S`` wall s, because DDS delivery can stall
    for a second when a process is killed: :mod:`mgt_twin.ros.notice`): the plant names
    it in its ERROR and starts the matching safe action at once instead of waiting for the timeout -- IRB:
    the speed hold; fuel controller: the fuel hold/ramp; sensor node (the fuel
    controller has no TOT left to act on): the same fuel hold/ramp, reported as "no
    measured TOT".  ``lost_nodes`` lists them.
  * The plant never stalls on a silent controller in free-running mode: the timer
    steps regardless.  In lockstep the plant by definition waits; after
    ``stale_timeout_s`` (wall) of waiting it reports ERROR ("lockstep: no command"),
    with the simulated time standing still; after ``lockstep_irb_timeout_s`` /
    ``lockstep_fuel_timeout_s`` (wall) without that answer (or at once on the launcher's
    report) the input is lost: the plant steps on with the safe action, timed in
    simulated steps from there.  Float64 (fuel) commands can no longer be paired with
    steps by order after a loss, so from then on (``fuel_pairing`` = latest) each is
    applied as it arrives, and once one is back the plant waits at each due step, up to
    the same timeout, for one that arrived since the previous one (a restarted
    controller answers the newest input bumpless, see the IRB and fuel nodes).  The
    IRB's stamped commands stay paired by stamp: the first one after a loss, of any
    step, stops the stepping on, the plant waits for the answer to the step it is at
    (answers to older steps, the IRB working off its backlog, are dropped and counted
    in ``irb_stale_dropped``) and that answer ends the speed hold.
  * Overspeed: shaft speed above ``shaft.overspeed_trip_rpm`` (engine config) -> the
    trip (:class:`mgt_twin.ros.safe_action.OverspeedTrip`): fuel shut off, the stand-in
    governor takes the rotor from the IRB down to ``shaft.trip_cooldown_rpm``, ERROR
    (``trip`` = ``overspeed``, ``irb`` = ``trip``), latched until the run restarts,
    whatever the loops do.
  * A restarted plant starts the run again from its initial state (step 0); the IRB,
    fuel and sensor nodes see step 0 again and restart with it.
  * Observers: the truth writers keep ``truth_history_depth`` samples, which is how far
    behind a reliable subscriber (a recorder on a loaded host) may fall and still get
    every sample resent; a recorder that must miss nothing of a long lockstep run at any
    lag sets it to the run's step count (e.g. ``mgt-twin launch -p
    plant:truth_history_depth:=40100`` for the 400 s hot_start).
"""
from __future__ import annotations

import collections
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ...model.contract import load_contract
from ...model.layout import P, S, U, X, Y, describe_status
from ...model.plant import Plant
from ...model.start import initial_state
from .. import notice
from ..lockstep import LOST, PAIRED, CommandChannel
from ..messages import Encoder, decode, loop_qos, msg_class, step_of, twin_id
from ..params import SHARED, Param, declare, engine_config
from ..runtime import run_node
from ..safe_action import FuelLoss, OverspeedTrip, SpeedHold
from ..step_latency import StepLatency

NODE_NAME = "plant"
PARAMS = SHARED + (
    Param("t_in_k", 288.15, "compressor inlet temperature boundary condition, K (no scenario)", 200.0, 350.0),
    Param("p_in_pa", 101325.0, "compressor inlet pressure boundary condition, Pa (no scenario)", 5.0e4, 1.2e5),
    Param("p_amb_pa", 101325.0, "exhaust discharge pressure, Pa (no scenario)", 5.0e4, 1.2e5),
    Param("stale_timeout_s", 0.25, "generator-power command older than this (simulated s; lockstep: waiting this "
                                   "long, wall s) -> diagnostics ERROR; free-running: the plant's stand-in "
                                   "speed governor holds the speed", 0.02, 60.0),
    Param("fuel_timeout_s", 0.4, "no fuel command for this long (simulated s) -> diagnostics ERROR and the "
                                 "fuel-loss safe action (free-running)", 0.05, 60.0),
    Param("fuel_hold_s", 1.0, "fuel loss: hold the last fuel command this long after fuel_timeout_s "
                              "(simulated s), then ramp down", 0.0, 600.0),
    Param("fuel_ramp_kg_s2", 1.0e-4, "fuel loss: ramp-down rate of the fuel flow, kg/s per s", 1.0e-8, 1.0),
    Param("fuel_min_kg_s", 0.0, "fuel loss: fuel flow the ramp ends at, kg/s (0: the fuel controller's lower "
                                "limit fuel_controller.mf_min_kg_s)", 0.0, 0.01),
    Param("diagnostics_period_s", 0.5, "periodic /diagnostics, wall s (changes are published at once)", 0.02, 60.0),
    Param("late_steps_listed", 100, "how many of the newest late steps the diagnostics value late_steps lists "
                                    "(late_commands counts them all)", 1, 100000),
    Param("duration_s", 0.0, "stop stepping after this simulated time, s (0: run forever)", 0.0, 1.0e7),
    Param("wait_subscribers", 1, "matched subscribers each truth topic needs before the first step "
                                 "(1 = the sensor node; more when recorders listen)", 0, 100),
    Param("start_wait_s", 30.0, "free-running: start stepping after this long (wall s) even if the graph "
                                "is not connected yet", 0.0, 3600.0),
    Param("max_catch_up_steps", 10, "free-running: most steps one tick runs to catch up missed clock slots "
                                    "(beyond: the plant falls behind the clock and re-anchors)", 1, 1000),
    Param("sim_answer_wait_s", 0.5, "free-running under use_sim_time: wait up to this long (wall s) for the "
                                     "answers to a step's speed (and TOT) before stepping on an older command "
                                     "(0: never wait)", 0.0, 10.0),
    Param("lockstep_fuel_timeout_s", 2.0, "lockstep: waiting this long (wall s) at a sample for the fuel command, "
                                          "the IRB's being in -> fuel command lost: step on without it (the "
                                          "fuel-loss safe action) and from then on apply fuel commands as they "
                                          "arrive", 0.05, 600.0),
    Param("lockstep_irb_timeout_s", 2.0, "lockstep: waiting this long (wall s) for the IRB command -> generator "
                                         "command lost: step on with the stand-in speed governor and from then "
                                         "on apply IRB commands as they arrive", 0.05, 600.0),
    Param("truth_history_depth", 10000, "history of every truth writer (reliable, KEEP_LAST): how far behind, in "
                                        "samples, a subscriber can fall and still have every lost sample resent "
                                        "(DDS repairs on heartbeats, ~3 s wall apart with Fast DDS: at lockstep "
                                        "speed ~1500 speed samples), so no recorder on a loaded host loses any",
          10, 1000000),
    Param("late_tick_ms", 2.0, "free-running: a tick starting later than this after its slot counts as late", 0.0,
          1000.0),
)

WARN_BITS = (S.C_SPEED_LOW | S.C_SPEED_HIGH | S.T_BETA_HIGH | S.T_BETA_LOW | S.T_SPEED_LOW | S.T_SPEED_HIGH
             | S.REC_SECOND_LAW | S.FUEL_LIMIT | S.IRB_LIMIT)
ERROR_BITS = S.C_SURGE | S.C_CHOKE | S.MATCH_FAILED | S.NONFINITE
START_ANSWER_WAIT_S = 2.0       # lockstep: step 0 may wait this long (wall s) for its answers without an ERROR
DRIVE_PERIOD_S = 0.001          # lockstep, IRB lost: wall period of the timer that drives the steps
LAUNCHER_STATUS = "mgt_twin/launcher"        # mgt_twin.ros.launcher.STATUS_NAME
NOTICE_POLL_S = 0.01            # wall period of the launcher-notice poll: one plant step (dt) at wall speed
# a node the launcher reports lost -> the command input it silences
SILENCES = {"irb": "generator_power", "fuel_controller": "fuel_command", "sensors": "fuel_command"}


class PlantNode(Node):
    """The plant on the graph (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{"namespace": load_contract().namespace, **kwargs})
        self.prm = prm = declare(self, PARAMS)
        self.cfg = engine_config(prm["engine_config"])
        self.contract = c = load_contract()
        self.start = initial_state(self.cfg, prm["scenario"], prm["initial_speed_frac"])
        self.plant = Plant(self.cfg, n=1)
        self.plant.x[0] = self.start.x
        # load the compiled step now, not in the first tick (~0.1 s: ten missed slots)
        self.plant.step(float(self.start.x[X.P_EL]), float(self.start.x[X.M_F]), *self._boundary(0))
        self.plant.x[0] = self.start.x
        self.dt = float(self.plant.p[0, P.DT])
        self.dt_ns = int(round(self.dt * 1e9))
        self.sps = self.plant.steps_per_sample
        self.lockstep = prm["lockstep"]
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.defer_s = prm["sim_answer_wait_s"] if (self.sim_time and not self.lockstep) else 0.0
        self.k = 0
        self.p_el = float(self.start.x[X.P_EL])     # generator power applied
        fuel_min = prm["fuel_min_kg_s"] or float(self.cfg["fuel_controller.mf_min_kg_s"])
        self.fuel = FuelLoss(self.dt, prm["fuel_timeout_s"], prm["fuel_hold_s"], prm["fuel_ramp_kg_s2"], fuel_min,
                             float(self.start.x[X.M_F]))
        self.speed_hold = SpeedHold.from_config(self.cfg, self.dt, prm["stale_timeout_s"])
        self.speed_hold.power(float(self.start.x[X.OMEGA]))     # compile the law now
        self.trip = OverspeedTrip.from_config(self.cfg)
        self._init_state(prm)
        self._init_topics(prm, c)
        self._init_timers(prm)
        self._publish_diag()

    def _init_state(self, prm) -> None:
        """Pairing, fault and timing bookkeeping (see *Faults* and the diagnostics values)."""
        self.chan = {"generator_power": CommandChannel(1), "fuel_command": CommandChannel(self.sps)}
        self.lost_nodes: tuple = ()                # as last reported by the launcher
        self.notice_seq = -1                       # sequence number of the newest launcher notice applied
        self.notice = notice.Reader.from_env()     # the launcher's notice pipe (None: not started by it)
        self.lost_via = ""                         # the path of the newest change applied: pipe / diagnostics
        self.cause = {"generator_power": None, "fuel_command": None}    # node named for a loss
        self.finished = False
        self.done = False                          # never set: the node keeps answering
        self.status_acc = 0
        self.last_status = 0
        self.started = False
        self.t_created = time.monotonic()
        self.cmd_count = {"generator_power": 0, "fuel_command": 0}
        self.cmd_expected = {"generator_power": 0, "fuel_command": 0}   # inputs published for them
        self.late_commands = 0
        self.late_split = [0, 0]             # steps with the IRB / the fuel answer late
        self.late_steps = collections.deque(maxlen=prm["late_steps_listed"])   # the newest: "k:g", "k:f", "k:gf"
        self.waiting_since = None
        # free-running timing
        self.grid0 = None          # clock ns of slot 0
        self.slot_last = -1
        self.k_anchor = 0
        self.ticks = 0
        self.late_ticks = 0
        self.max_late_ns = 0
        self.late_ns = int(prm["late_tick_ms"] * 1e6)
        self.target = 0
        self.slot_now = 0
        self.deferred_since = None
        self.probe_t = None
        self.lock_t0 = self.lock_t1 = None
        self.step_latency = StepLatency()         # lockstep: wall time between steps (the soak's figure)

    def _init_topics(self, prm, c) -> None:
        """Publishers (the 100 Hz speed for the IRB, every truth topic, /diagnostics) and the
        subscriptions to the two commands and to the launcher's status."""
        qos = loop_qos(prm["truth_history_depth"], latched=True)
        sub_qos = loop_qos(latched=self.lockstep)
        # publishers: the 100 Hz speed for the IRB; every truth topic at the sample instants
        sp = c.internal["shaft_speed_irb"]
        self.speed_pub = self.create_publisher(msg_class(sp.msg_type), c.rel(sp.topic), qos)
        self.speed_enc = Encoder(sp.msg_type, sp.field)
        self.truth = {}
        for name, sig in c.signals.items():
            topic = c.truth_topic(name)
            self.truth[name] = (sig, self.create_publisher(msg_class(sig.msg_type), c.rel(topic), qos),
                                Encoder(sig.msg_type, sig.field, variance=0.0))
        self.tot_name = next(n for n, s in c.signals.items() if s.column == Y.T5)
        self.tail = [(sig, pub, enc) for name, (sig, pub, enc) in self.truth.items() if name != self.tot_name]
        self.subs = {}
        for key in ("generator_power", "fuel_command"):
            t = c.internal[key]
            self.subs[key] = self.create_subscription(msg_class(t.msg_type), c.rel(t.topic),
                                                      lambda m, key=key: self._on_cmd(key, m), sub_qos)
        d = c.internal["diagnostics"]
        self.diag_pub = self.create_publisher(DiagnosticArray, d.topic, 10)
        self.create_subscription(DiagnosticArray, d.topic, self._on_diagnostics, 10)
        self.diag_key = None
        self.diag_bits_step = -1

    def _init_timers(self, prm) -> None:
        """The steady-clock diagnostics and notice polls; lockstep's start and watch, or the
        free-running step timer."""
        # periodic diagnostics on the steady (wall) clock: reported even while /clock stands still
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(prm["diagnostics_period_s"], lambda: self._publish_diag(), clock=steady)
        if self.notice is not None:
            self.create_timer(NOTICE_POLL_S, self._poll_notice, clock=steady)
        self._ready_since = None
        self._drive_timer = None
        if self.lockstep:
            self._start_timer = self.create_timer(0.05, self._try_start)
            self.create_timer(0.05, self._lockstep_watch, clock=steady)
        else:
            self.timer = self.create_timer(self.dt, self._tick)
            if self.defer_s > 0:             # ends a deferral whose answers never come
                self.create_timer(0.02, self._catch_up, clock=steady)

    # -- inputs ----------------------------------------------------------------------
    def _boundary(self, k):
        row = self.start.row(k)
        if row is None:
            return self.prm["t_in_k"], self.prm["p_in_pa"], self.prm["p_amb_pa"]
        return float(row[U.T_IN]), float(row[U.P_IN]), float(row[U.P_AMB])

    def _on_cmd(self, key, msg):
        t = self.contract.internal[key]
        value, stamp = decode(msg, t.field)
        (self.speed_hold if key == "generator_power" else self.fuel).heard(self.k)
        self.cmd_count[key] += 1
        if not self.lockstep:
            self._apply(key, float(value))
            if self.deferred_since is not None:
                self._catch_up()
            return
        if self.chan[key].put(float(value), step_of(stamp, self.dt)):
            self._apply(key, float(value))       # not paired (after a loss): applied as it arrives
        self._try_step()

    def _apply(self, key, value: float):
        """Apply a command at once; a first command after a loss ends it (OK again)."""
        if key == "generator_power":
            if self.trip.active:                    # tripped: the IRB no longer has the rotor
                return
            self.p_el = value
            if self.speed_hold.release():
                self.get_logger().info("generator-power command back: the IRB holds the speed again")
                self._recovered(key)
        elif self.fuel.apply(value):
            self.get_logger().info("fuel command back: normal operation")
            self._recovered(key)

    def _recovered(self, key):
        self.cause[key] = None
        self.cmd_count[key] = self.cmd_expected[key]          # a restarted controller: count afresh
        self._publish_diag()

    def _on_diagnostics(self, arr):
        """The launcher's status on /diagnostics: see :meth:`_note_lost`."""
        own = twin_id(self.get_namespace())
        for st in arr.status:
            if st.name != LAUNCHER_STATUS or st.hardware_id != own:      # another twin's launcher
                continue
            vals = {kv.key: kv.value for kv in st.values}
            seq = vals.get("seq", "")
            self._note_lost(tuple(n for n in vals.get("lost", "").split(",") if n), int(seq) if seq.isdigit() else None,
                            "diagnostics")

    def _poll_notice(self):
        """The launcher's notice pipe (:mod:`mgt_twin.ros.notice`): see :meth:`_note_lost`."""
        got = self.notice.poll()
        if got is not None:
            self._note_lost(got[1], got[0], "pipe")

    def _note_lost(self, lost: tuple, seq: int | None, via: str):
        """The launcher's report of lost nodes, from the pipe or /diagnostics, whichever
        comes first: name them, start the safe action at once.  A report older (``seq``)
        than one already applied is dropped: a status delayed on DDS must not undo the newer
        notice the pipe brought."""
        if seq is not None:
            if seq < self.notice_seq:
                return
            self.notice_seq = seq
        new = [n for n in lost if n not in self.lost_nodes and n in SILENCES]
        changed = lost != self.lost_nodes
        self.lost_nodes = lost
        if changed:
            self.lost_via = via
        for n in new:
            self._lose(SILENCES[n], f"{n} node lost (reported by the launcher)", cause=n)
        if changed:
            self._publish_diag()

    def _lose(self, key, why: str, cause: str | None = None):
        """Command input ``key`` is lost now: its safe action from this step on."""
        k = self.k
        if cause is not None:
            self.cause[key] = cause
        if not self.started or self.finished:
            return
        if self.lockstep:
            if not self.chan[key].lose():
                return
        if key == "generator_power":
            if not self.speed_hold.active:
                self.speed_hold.last_step = min(self.speed_hold.last_step,
                                                k - int(self.prm["stale_timeout_s"] / self.dt) - 1)
                self._engage_hold(why)
            # lost again before the IRB's answer to the step ended the hold: the drive
            # timer steps on as on the first loss
            if self.lockstep and self._drive_timer is None:
                self._drive_timer = self.create_timer(DRIVE_PERIOD_S, self._drive,
                                                      clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            if self.fuel.lost:
                return
            self.fuel.declare_lost(k)
            self.get_logger().error(f"{why}: fuel-loss safe action")
            self._safe_actions(k)
        self._publish_diag()
        if self.lockstep:
            self._try_step()

    def _engage_hold(self, why: str):
        self.speed_hold.engage(float(self.plant.x[0, X.OMEGA]), self.p_el)
        self.get_logger().error(f"{why}: {self.speed_hold.describe(self.p_el)}")

    # -- outputs ---------------------------------------------------------------------
    def _publish_head(self, k, count=True):
        """Values of step k known before stepping: shaft speed; the true TOT at samples.
        ``count``: the controllers owe an answer to it (free-running bookkeeping)."""
        ns = k * self.dt_ns
        x = self.plant.x[0]
        # effort: the power applied over the step that ended here (the IRB's check, see irb_node)
        self.speed_pub.publish(self.speed_enc.fill(x[X.OMEGA], ns, effort=self.p_el))
        sample = k % self.sps == 0
        if sample:
            sig, pub, enc = self.truth[self.tot_name]
            pub.publish(enc.fill(sig.from_si(x[X.T_T_OUT]), ns))
        if count:
            self.cmd_expected["generator_power"] += 1
            self.cmd_expected["fuel_command"] += sample

    def _publish_tail(self, k, y):
        if k % self.sps:
            return
        ns = k * self.dt_ns
        for sig, pub, enc in self.tail:
            pub.publish(enc.fill(sig.from_si(y[sig.column]), ns))

    def _advance(self):
        """One plant step on the applied commands (the stand-in governor's power while it
        holds the speed)."""
        k = self.k
        omega = float(self.plant.x[0, X.OMEGA])
        if self.trip.check(omega, k):               # the governor takes the rotor down (OverspeedTrip)
            self.speed_hold.engage(omega, self.p_el, self.trip.cooldown_rpm)
            self.get_logger().error(self.trip.describe(self.dt))
            self._publish_diag()
        if self.speed_hold.active:
            self.p_el = self.speed_hold.power(omega)
        t_in, p_in, p_amb = self._boundary(k)
        y = self.plant.step(self.p_el, self.trip.fuel(self.fuel.m_f), t_in, p_in, p_amb)
        st = int(y[Y.STATUS])
        self.status_acc |= st
        self.last_status = st
        self._publish_tail(k, y)
        self.k = k + 1
        dur = self.prm["duration_s"]
        if dur > 0 and self.k * self.dt > dur + 0.5 * self.dt:
            self.finished = True
            if self.lockstep and self.lock_t0 is not None:
                self.lock_t1 = time.monotonic()
            self._publish_diag()
        elif self.k - self.diag_bits_step >= self.sps:     # level from the status bits: <= 10 Hz
            self._check_diag()

    # -- graph readiness -----------------------------------------------------------
    def _ready(self) -> bool:
        c = self.contract
        need = self.prm["wait_subscribers"]
        tot_meas = c.signals[self.tot_name].topic
        return (self.speed_pub.get_subscription_count() >= 1
                and all(pub.get_subscription_count() >= need for _, pub, _ in self.truth.values())
                and all(s.get_publisher_count() >= 1 for s in self.subs.values())
                and self.count_subscribers(c.rel(tot_meas)) >= 1 and self.count_publishers(c.rel(tot_meas)) >= 1)

    def _settled_ready(self) -> bool:
        """Ready, and for 0.3 s: let discovery settle on the far side too."""
        if not self._ready():
            self._ready_since = None
            return False
        if self._ready_since is None:
            self._ready_since = time.monotonic()
        return time.monotonic() - self._ready_since >= 0.3

    # -- free-running ----------------------------------------------------------------
    def _tick(self):
        now = self.get_clock().now().nanoseconds
        ttnc = self.timer.time_until_next_call()
        sched = now if ttnc is None else now + ttnc - self.dt_ns      # this tick's slot on the clock
        if not self.started:
            self._start_free()
            return
        if self.grid0 is None:               # the first tick after the start: slot 0
            self.grid0, self.slot_last, self.k_anchor = sched, -1, self.k
            self.fuel.heard(self.k)
            self.speed_hold.heard(self.k)
        slot = (sched - self.grid0 + self.dt_ns // 2) // self.dt_ns
        if slot < self.slot_last:            # the clock went backwards (sim restart): re-anchor
            self.grid0, self.slot_last, self.k_anchor = sched, -1, self.k
            slot = 0
        if not self.sim_time:                # tick timing means something on the wall clock only
            missed = max(0, slot - self.slot_last - 1)
            late = now - sched
            self.ticks += 1 + missed
            self.late_ticks += missed + (late > self.late_ns)
            if late > self.max_late_ns:
                self.max_late_ns = late
        self.slot_last = slot
        self.target = self.k_anchor + slot + 1
        self.slot_now = slot
        self._catch_up()

    def _start_free(self) -> bool:
        """Start handshake: once the graph is connected, publish the head of step 0 (speed,
        true TOT) and start the clock grid when both answers are in -- the whole loop
        plant -> IRB -> plant and plant -> sensor -> fuel -> plant has then carried a
        message, so no later sample is lost to a discovery match still under way.  The
        head is re-sent every 0.25 s (the IRB, sensor and fuel nodes answer a repeated
        stamp by repeating their answer).  After ``start_wait_s`` start anyway.  The
        grid starts at the next tick, so nothing slow here (the first log line costs
        ~0.1 s) can make the first steps late."""
        mono = time.monotonic()
        give_up = mono - self.t_created > self.prm["start_wait_s"]
        if self.probe_t is None:
            if not (self._settled_ready() or give_up):
                return False
            self.probe_t = mono
            self._publish_head(self.k)
            return False
        if not (self._answered(self.k) or give_up):
            if mono - self.probe_t > 0.25:
                self.probe_t = mono
                self._publish_head(self.k, count=False)
            return False
        self.started = True
        for key in self.cmd_count:           # repeated answers counted once
            self.cmd_count[key] = min(self.cmd_count[key], self.cmd_expected[key])
        self.grid0 = None
        self.get_logger().info("free-running: starting" + ("" if self._answered(self.k) else
                                                           " (the loop has not answered)"))
        self._publish_diag()
        return True

    def _answered(self, k) -> bool:
        """The answers to step k's speed (and, at a sample, its TOT) are in."""
        cnt, exp = self.cmd_count, self.cmd_expected
        return cnt["generator_power"] >= exp["generator_power"] and \
            (k % self.sps != 0 or cnt["fuel_command"] >= exp["fuel_command"])

    def _catch_up(self):
        """Step until the plant is at the clock's slot (at most max_catch_up_steps now).

        Under use_sim_time a step whose answers are not in yet is deferred (up to
        sim_answer_wait_s wall) and run when they arrive (see clock_node)."""
        n = 0
        while self.k < self.target and not self.finished:
            if n == self.prm["max_catch_up_steps"]:
                self.k_anchor = self.k - self.slot_now - 1    # fall behind the clock, keep stepping from here
                self.target = self.k
                break
            if self.defer_s > 0 and not self._answered(self.k):
                now = time.monotonic()
                if self.deferred_since is None:
                    self.deferred_since = now
                if now - self.deferred_since < self.defer_s:
                    return
            self.deferred_since = None
            self._free_step()
            n += 1

    def _free_step(self):
        """Step k on the latest commands -- the answers to step k's head, published at
        the end of the previous tick, when the graph kept up (then the step is the batch
        kernel's); an older command (zero-order hold) when not, counted in
        ``late_commands`` -- then publish the head of step k+1."""
        k = self.k
        if not self._answered(k):
            self.late_commands += 1
            g = self.cmd_count["generator_power"] < self.cmd_expected["generator_power"]
            f = self.cmd_count["fuel_command"] < self.cmd_expected["fuel_command"]
            self.late_split[0] += g
            self.late_split[1] += f
            self.late_steps.append(f"{k}:{'g' if g else ''}{'f' if f else ''}")
        self._safe_actions(k)
        self._advance()
        if not self.finished:
            self._publish_head(self.k)

    def _safe_actions(self, k):
        """Staleness of the command inputs in simulated time, and their safe actions
        (:mod:`mgt_twin.ros.safe_action`).  In lockstep a paired input is never stale
        (the plant waits for it); the lockstep watch declares it lost."""
        changed = False
        if not self.lockstep or self.chan["fuel_command"].mode != PAIRED:
            was = self.fuel.state
            if self.fuel.step(k):
                changed = True
                if was == 0 and self.cause["fuel_command"] is None:
                    self.get_logger().error(f"fuel command lost for {self.fuel.age(k):.2f} s: holding "
                                            f"{self.fuel.m_cmd:.3e} kg/s for {self.prm['fuel_hold_s']:g} s, then "
                                            f"ramping down to {self.fuel.fuel_min:.3e} kg/s")
        if not self.lockstep and not self.speed_hold.active and self.speed_hold.stale(k):
            self._engage_hold(f"generator-power command lost for {self.speed_hold.age(k):.2f} s")
            changed = True
        if changed:
            self._publish_diag()

    # -- lockstep --------------------------------------------------------------------
    def _try_start(self):
        if not self._settled_ready():
            return
        self._start_timer.cancel()
        self.get_logger().info("lockstep: loop endpoints matched, starting")
        for ch in self.chan.values():        # commands of an earlier run (a transient-local history)
            ch.reset()
        self.started = True
        self._publish_diag()
        self._begin()

    def _begin(self):
        if self.finished:
            return
        self.waiting_since = now = time.monotonic()
        self.step_latency.mark(now)
        self._publish_head(self.k)

    def _try_step(self):
        """Step while every input due has answered: one step per IRB answer normally; up
        to a sample's worth of steps per call while the IRB is lost (nothing answers the
        steps between samples then: the drive timer calls again)."""
        g, f = self.chan["generator_power"], self.chan["fuel_command"]
        for _ in range(self.sps):
            if self.waiting_since is None or self.finished:
                return
            k = self.k
            if not (g.ready(k) and f.ready(k)):
                return
            v = g.take(k)
            if v is not None:
                self._apply("generator_power", v)      # ends a speed hold (the IRB is back)
            if f.due(k):
                v = f.take(k)
                if v is not None:
                    self.fuel.apply(v)
            self._safe_actions(k)
            self.waiting_since = None
            if self.lock_t0 is None:         # the speed figures count from the first step
                self.lock_t0 = time.monotonic()
            self._advance()
            self._begin()
            if g.mode != LOST:
                return

    def _drive(self):
        """Lockstep with the IRB lost: no answer triggers the steps, this timer does."""
        if self.chan["generator_power"].mode != LOST:
            self._drive_timer.cancel()
            self.destroy_timer(self._drive_timer)
            self._drive_timer = None
            return
        self._try_step()

    def _lockstep_watch(self):
        """An answer awaited for too long (wall) -> that input is lost (see *Faults*):
        the IRB's after ``lockstep_irb_timeout_s``; at a sample, the IRB's being in, the
        fuel controller's after ``lockstep_fuel_timeout_s``."""
        if self.waiting_since is None or self.finished:
            return
        k = self.k
        waited = time.monotonic() - self.waiting_since
        g, f = self.chan["generator_power"], self.chan["fuel_command"]
        if not g.ready(k):
            if waited >= self.prm["lockstep_irb_timeout_s"]:
                self._lose("generator_power", f"lockstep: no IRB command for step {k} for {waited:.1f} s (wall); "
                                              "stepping on without it until the IRB answers the step the plant "
                                              "is at")
            return
        if f.ready(k) or waited < self.prm["lockstep_fuel_timeout_s"]:
            return
        self._lose("fuel_command", f"lockstep: no fuel command for step {k} for {waited:.1f} s (wall); "
                                   "stepping on without it, fuel commands applied as they arrive")

    # -- diagnostics -----------------------------------------------------------------
    def _level(self, bits):
        stale = []
        if not self.started:
            return DiagnosticStatus.WARN, ["waiting for the graph (command publishers, sensor loop)"]
        if self.trip.active:
            stale.append(self.trip.describe(self.dt))
        named = [n for n in self.lost_nodes if n in SILENCES]
        stale += [f"{n} node lost" for n in named]
        if not self.finished:
            topics = self.contract.internal
            if self.lockstep:
                now = time.monotonic()
                # step 0 waits for the nodes' start (they let a possible history burst settle)
                if self.waiting_since is not None and now - self.waiting_since > self.prm["stale_timeout_s"] \
                        and (self.k > 0 or now - self.waiting_since > START_ANSWER_WAIT_S):
                    stale.append(f"lockstep: no command for step {self.k} for {now - self.waiting_since:.1f} s")
            if self.fuel.lost:
                age = self.fuel.age(self.k)
                no_tot = self.cause["fuel_command"] == "sensors" or "sensors" in self.lost_nodes
                what = "no measured TOT for the fuel controller" if no_tot else "fuel command lost"
                topic = self.resolve_topic_name(self.contract.rel(topics['fuel_command'].topic))
                stale.append(f"{what} ({topic} silent {age:.2f} s): {self.fuel.describe()}")
            if self.speed_hold.active and not self.trip.active:
                age = self.speed_hold.age(self.k)
                topic = self.resolve_topic_name(self.contract.rel(topics['generator_power'].topic))
                stale.append(f"generator-power command lost ({topic} silent {age:.2f} s): "
                             f"{self.speed_hold.describe(self.p_el)}")
        level = DiagnosticStatus.OK
        if bits & WARN_BITS:
            level = DiagnosticStatus.WARN
        if bits & ERROR_BITS or stale:
            level = DiagnosticStatus.ERROR
        return level, stale

    def _state_key(self, level):
        return (level, self.fuel.state, self.speed_hold.active, self.started, self.finished, self.lost_nodes,
                self.trip.active)

    def _check_diag(self):
        """Publish at once if the level derived from the current state changed."""
        self.diag_bits_step = self.k
        level, _ = self._level(self.last_status)
        if self._state_key(level) != self.diag_key:
            self._publish_diag(self.last_status)

    def _publish_diag(self, bits=None):
        bits = self.status_acc if bits is None else bits
        self.status_acc = 0
        level, stale = self._level(bits)
        self.diag_key = self._state_key(level)
        st = DiagnosticStatus(name="mgt_twin/plant", hardware_id=twin_id(self.get_namespace()))
        st.level = level
        st.message = "; ".join(stale + describe_status(bits)) or ("finished" if self.finished else "OK")
        vals = {"step": str(self.k), "sim_time_s": f"{self.k * self.dt:.3f}", "status_bits": str(bits),
                "lockstep": str(self.lockstep).lower(), "use_sim_time": str(self.sim_time).lower(),
                "started": str(self.started).lower(),
                "finished": str(self.finished).lower(), "fuel": self.fuel.name,
                "irb": "trip" if self.trip.active else "hold" if self.speed_hold.active else "ok",
                "lost_nodes": ",".join(self.lost_nodes), "lost_via": self.lost_via,
                "launcher_notice": "pipe" if self.notice is not None else "diagnostics",
                "trip": "overspeed" if self.trip.active else "none",
                "fuel_flow_kg_s": f"{self.trip.fuel(self.fuel.m_f):.6e}",
                "generator_power_w": f"{self.p_el:.1f}",
                "fuel_cmd_age_s": f"{self.fuel.age(self.k):.3f}",
                "fuel_cmd_count": str(self.cmd_count["fuel_command"]),
                "generator_cmd_count": str(self.cmd_count["generator_power"])}
        if self.lockstep:
            vals["fuel_pairing"] = self.chan["fuel_command"].mode
            vals["irb_pairing"] = self.chan["generator_power"].mode
            vals["irb_stale_dropped"] = str(self.chan["generator_power"].dropped)
            vals["step_latency_hist"] = self.step_latency.encode()
            vals["step_latency_max_ms"] = f"{self.step_latency.max_s * 1e3:.3f}"
        else:
            vals["late_commands"] = str(self.late_commands)
            vals["late_generator_commands"], vals["late_fuel_commands"] = map(str, self.late_split)
            vals["late_steps"] = ",".join(self.late_steps)
        if not self.lockstep and not self.sim_time:
            vals.update(ticks=str(self.ticks), late_ticks=str(self.late_ticks),
                        max_late_ms=f"{self.max_late_ns * 1e-6:.3f}")
        elif self.lock_t0 is not None:
            wall = (self.lock_t1 or time.monotonic()) - self.lock_t0
            vals.update(lockstep_wall_s=f"{wall:.4f}",
                        lockstep_speedup=f"{self.k * self.dt / wall:.3f}" if wall > 0 else "0")
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.diag_pub.publish(arr)


def main(argv=None) -> int:
    return run_node(PlantNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
