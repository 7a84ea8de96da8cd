"""IRB node: :class:`mgt_twin.control.irb.IRBSpeedController` (100 Hz speed loop).

Subscribes  control/shaft_speed (JointState, rad/s, every plant step; the IRB reads speed directly),
            cmd/n_ref (Float64, rpm), measured/electrical_power (W; for a bumpless restart).
Publishes   control/generator_power (contract type, a JointState; W, > 0 generating):
            exactly one command per speed sample answered (100 Hz, driven by the plant's
            steps), carrying the stamp of that sample, so the plant's lockstep pairs
            commands with steps by stamp.

A speed sample with the stamp of the step just answered (the plant's start handshake
re-sends step 0 until the loop answers) gets the same answer again, without stepping the
controller; older stamps (a replay) are ignored, except step 0 (a restarted plant).

Restarts.  A speed sample of step 0 after later ones is a restarted plant (the run starts
again from its initial state): the controller restarts from that state too.  Started into a
running graph (first speed sample later than step 0: a restart after a crash), with
``restart_bumpless`` the IRB starts bumpless from the *measured* electrical power
(measured/electrical_power, the power meter), as a converter reads its own output back:
the reference starts at the measured speed and the integrator at the measured power, so
the first command equals the power the plant's stand-in governor was drawing; until a
power reading is in, speed samples go unanswered (the plant's governor still holds).  In
lockstep the restarted node first receives the speed topic's history (transient local)
in one burst: it lets the burst settle for ``restart_settle_s`` (wall), then answers only
the newest speed sample, and every later one as usual.  A fresh lockstep node does this
at the start of a run too (the burst of a run younger than the reader's depth starts at
step 0, which would pass for the start), which delays the first step by that time; and a
burst whose newest sample is still step 0 counts as the start only after two settle
periods with no power reading in (:func:`mgt_twin.ros.settle.run_start_pending`).

Stalls.  In lockstep the plant steps only on the IRB's answers, so any queue of speed
samples in front of the IRB would become a loop delay that never drains: after a stall of
the IRB's link (the plant declared the command lost and stepped on with its stand-in
governor), a reader that answers every sample of the loop's deep queue in turn gets one
plant step per answer, so the IRB would keep acting on samples as old as the stall -- seconds
of delay in a 100 Hz speed loop, which drives the shaft to 155-236 krpm after a speed step
(`test_launch_faults.py::test_irb_stall_in_lockstep...`).  So in lockstep the IRB answers
only the newest speed sample queued (:func:`mgt_twin.ros.messages.newest` takes and drops
the older ones; the plant waits for the answer to each step, so in normal operation no
more than one is ever queued), and it reads the newest power reading in every mode.  The
queues stay deep: with a depth-1 reader of the transient-local speed topic a respawned IRB
has been seen never to answer (cause not traced).  A speed sample more than ``resume_gap_s`` after the last
one answered means the plant's stand-in governor held the shaft meanwhile: the IRB
re-engages bumpless from the power the plant applied and the speed (as after a restart)
instead of going on from its pre-stall state.

Newest-only is not enough on its own: DDS delivers a stalled reader's backlog in pieces
(what its socket held, then the writer's resends), so for a while the newest sample
queued is still an old one, and a run of old samples can even come in order.  Two checks
make the hand-back safe by construction.  The plant pairs the IRB's answers with its
steps by stamp and drops answers to old steps (:mod:`mgt_twin.ros.lockstep`), so an
answer to an old sample cannot act and the plant waits until the IRB has caught up.  And
every speed sample carries, in ``effort``, the generator power the plant applied over the
step that ended there: in lockstep that is exactly the IRB's own last answer unless the
plant applied something else (its stand-in governor, a trip, a dropped answer), and then
the IRB's state is not the loop's -- it re-engages bumpless from the applied power and
the sample's speed.  So an IRB working off a backlog tracks the governor's trajectory,
and its answer to the plant's current step is bumpless from the power the plant last
applied (without these checks: 108-116 krpm after a speed step to 88 krpm).

Set point N_ref: the last cmd/n_ref received; before any, the scenario's profile at the
step's sample instant (``scenario`` parameter, as the batch input table), else ``n_ref_rpm``
(0: the initial speed).  The controller starts bumpless from the same initial state as
the plant (:func:`mgt_twin.model.start.initial_state`).
"""
from __future__ import annotations

from rclpy.node import Node

from ...control.irb import RPM_TO_RAD_S, IRBSpeedController
from ...model.contract import load_contract
from ...model.layout import U, X, Y
from ...model.start import initial_state
from ..messages import Encoder, decode, joint_effort, loop_qos, msg_class, step_of, subscribe_newest
from ..params import SHARED, Param, declare, engine_config
from ..runtime import run_node
from ..settle import SettleWait, run_start_pending

NODE_NAME = "irb"
PARAMS = SHARED + (
    Param("n_ref_rpm", 0.0, "speed set point before any cmd/n_ref, rpm (0: initial speed; ignored with a "
                            "scenario)", 0.0, 130000.0),
    Param("restart_bumpless", True, "started into a running graph: start from the measured electrical power"),
    Param("restart_settle_s", 0.3, "lockstep, started into a running graph: let the replayed history of the "
                                   "speed topic arrive this long (wall s), then answer the newest sample", 0.0, 10.0),
    Param("resume_gap_s", 0.25, "a speed sample this long (simulated s) after the last one answered: re-engage "
                                "bumpless from the applied power (the plant's stand-in governor held the speed "
                                "meanwhile; the plant's stale_timeout_s). 0: never", 0.0, 3600.0),
)


class IRBNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{"namespace": load_contract().namespace, **kwargs})
        self.prm = declare(self, PARAMS)
        self.cfg = engine_config(self.prm["engine_config"])
        c = self.contract = load_contract()
        self.start = initial_state(self.cfg, self.prm["scenario"], self.prm["initial_speed_frac"])
        self.ctl = IRBSpeedController.from_config(self.cfg)
        self.ctl.step(float(self.start.x[X.OMEGA]), 0.0)         # load the compiled law now, not at step 0
        self._initial()
        self.n_ref_default = self.prm["n_ref_rpm"] or float(self.start.x[X.OMEGA]) / RPM_TO_RAD_S
        self.n_ref_cmd = None
        self.k = -1
        gap = self.prm["resume_gap_s"]
        self.gap_steps = max(1, int(round(gap / self.start.dt))) if gap else 0
        self.p_meas = None             # latest measured electrical power, W (restart, resume)
        self.last_answer = None        # P_el of the last answer, W (lockstep: the applied-power check)
        self.overridden = 0            # re-engagements since the last answer the plant applied (logged once)
        self.restarting = False        # started into a running graph, not answered yet
        self.burst = None              # lockstep restart: newest speed sample of the history burst
        self.settle = SettleWait(self, self.prm["restart_settle_s"], self._settled) if self.prm["lockstep"] else None
        pw = next(s for s in c.signals.values() if s.column == Y.P_EL)
        # the power reading: volatile and the newest queued, a live reading, never a replayed
        # or queued old one (see Stalls)
        subscribe_newest(self, pw.msg_type, c.rel(pw.topic), lambda m: self._on_power(pw.to_si(float(decode(m, pw.field)[0]))),
                         loop_qos())
        qos, sub_qos = loop_qos(latched=True), loop_qos(latched=self.prm["lockstep"])
        sp = c.internal["shaft_speed_irb"]
        self.speed_field = sp.field
        self.out = c.internal["generator_power"]
        self.pub = self.create_publisher(msg_class(self.out.msg_type), c.rel(self.out.topic), qos)
        self.enc = Encoder(self.out.msg_type, self.out.field, joint="generator")
        # lockstep: the newest speed sample queued (Stalls)
        subscribe_newest(self, sp.msg_type, c.rel(sp.topic), self._on_speed, sub_qos, newest_only=self.prm["lockstep"])
        n = c.commands["n_ref"]
        self.create_subscription(msg_class(n.msg_type), c.rel(n.topic), lambda m: self._on_nref(decode(m, n.field)[0]), 10)

    def _initial(self):
        """Controller state of the run's initial state (start, or a restarted plant)."""
        self.ctl.integ = float(self.start.x[X.IRB_INT])
        self.ctl.ref = float(self.start.x[X.IRB_REF])

    def _on_power(self, p):
        self.p_meas = float(p)

    def _on_nref(self, v):
        self.n_ref_cmd = float(v)

    def n_ref(self, k):
        if self.n_ref_cmd is not None:
            return self.n_ref_cmd
        row = self.start.row(k)
        return self.n_ref_default if row is None else float(row[U.N_REF_RPM])

    def _on_speed(self, msg):
        omega, stamp = decode(msg, self.speed_field)
        applied = joint_effort(msg)                # power the plant applied over the last step, W
        k = step_of(stamp, self.start.dt)
        if k is not None and k == self.k:          # a repeated step (the plant's start handshake)
            self.pub.publish(self.enc.msg)         # same answer again, the controller does not step
            return
        if k is not None and 0 < k < self.k:       # older than the last step: a replay, ignore
            return
        if k == 0 and self.k > 0:                  # the plant restarted its run
            self.get_logger().info("the plant restarted at step 0: the IRB restarts from the initial state")
            self._initial()
        if self.k < 0 and k is not None and ((k > 0 and self.prm["restart_bumpless"]) or self.prm["lockstep"]):
            # started into a running graph; in lockstep a fresh node always lets a possible
            # history burst settle first (one from a young run starts at step 0)
            self.restarting = True
        p_back = applied if applied is not None else self.p_meas
        if (self.gap_steps and self.k >= 0 and k is not None and k > self.k + self.gap_steps
                and self.prm["restart_bumpless"] and p_back is not None and not self.restarting):
            self._resume(float(omega), k, stamp, f"speed samples {self.k + 1}..{k - 1} not answered (the plant's "
                                                 f"stand-in governor held the speed): re-engaging at step {k}",
                         p=p_back, quiet=self._episode())
            return
        if self.restarting:
            if self.prm["lockstep"]:
                if self.burst is None or k >= self.burst[1]:
                    self.burst = (float(omega), k, stamp, applied)
                self.settle.start()
                return
            if p_back is None:                     # no power reading yet: the plant's governor holds
                return
            self._resume(float(omega), k, stamp, p=p_back)
            return
        if self._overridden(applied, k):
            self._resume(float(omega), k, stamp, f"the plant applied {applied:.0f} W over step {k - 1}, not this "
                                                 f"IRB's answer ({self.last_answer:.0f} W at step {self.k}; a "
                                                 f"stand-in governor, a trip or an answer to an old sample): "
                                                 f"re-engaging at step {k}", p=applied, quiet=self._episode())
            return
        if self.overridden:
            self.get_logger().info(f"in step with the plant again at step {k} (re-engaged bumpless "
                                   f"{self.overridden} times while the plant applied another power)")
            self.overridden = 0
        self._answer(float(omega), self.k + 1 if k is None else k, stamp)

    def _overridden(self, applied, k) -> bool:
        """Lockstep: did the plant step without this IRB's answers -- a sample skipped, or
        another power than the last answer applied over the step?  (*Stalls*.  Paired by
        stamp, the plant cannot take a step without the answer to it, and a float sent on
        DDS arrives to the last bit, so in normal operation neither happens.)"""
        return (self.prm["lockstep"] and applied is not None and self.last_answer is not None
                and k is not None and self.k >= 0 and k > self.k
                and (k != self.k + 1 or applied != self.last_answer))

    def _episode(self) -> bool:
        """Count a re-engagement; True if one of the same episode was logged already (the
        plant applied its own power since: a backlog worked off re-engages at most samples)."""
        logged = bool(self.overridden)
        self.overridden += 1
        return logged

    def _settled(self):
        """Lockstep (re)start: the history burst is in; answer its newest sample (step 0:
        the start of the run, from the initial state, as :func:`mgt_twin.ros.settle.run_start_pending`
        decides; later: bumpless from the power the plant applied, or once a live power
        reading is in -- called again each settle time until then)."""
        if run_start_pending(self.burst, self.settle.polls, self.p_meas is not None):
            return
        if self.burst is not None and self.burst[1] > 0 and self.burst[3] is None and self.p_meas is None:
            return
        self.settle.stop()
        if self.burst is not None:
            (omega, k, stamp, applied), self.burst = self.burst, None
            if k == 0:
                self.restarting = False
                self._answer(omega, k, stamp)
            else:
                self._resume(omega, k, stamp, p=applied if applied is not None else self.p_meas)

    def _resume(self, omega, k, stamp, why: str | None = None, p: float | None = None, quiet: bool = False):
        """First answer of a restarted IRB, or after a gap or an override (``why``):
        bumpless from the speed and the power ``p`` (W) the plant applied or the meter read."""
        self.restarting = False
        p = 0.0 if p is None else float(p)
        self.ctl.reset(omega, p)
        self._answer(omega, k, stamp)
        if quiet:
            return
        # after the answer: a log line is slow.  One call site per severity: rclpy refuses a
        # call site that changes its severity (a ValueError that once killed this node)
        how = f"bumpless from {p:.0f} W at {omega / RPM_TO_RAD_S:.0f} rpm"
        if why:
            self.get_logger().warning(f"{why}: {how}")
        else:
            self.get_logger().info(f"started into a running graph at step {k}: {how}")

    def _answer(self, omega, k, stamp):
        self.k = k
        p_el = self.ctl.step(omega, self.n_ref(k))
        self.last_answer = p_el
        self.pub.publish(self.enc.fill(p_el, stamp))


def main(argv=None) -> int:
    return run_node(IRBNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
