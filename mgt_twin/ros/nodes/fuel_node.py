"""Fuel-controller node: :class:`mgt_twin.control.fuel.FuelController` (10 Hz).

Subscribes  measured/turbine_outlet_temperature (Temperature degC, the lagged, noisy
            thermocouple from the sensor node), cmd/tot_ref (Temperature degC),
            cmd/fuel_closed_loop (Bool), cmd/fuel_open_loop (Float64 kg/s).
Publishes   control/fuel_flow (contract type, kg/s): exactly one command per measured TOT
            sample (10 Hz, driven by the plant's sample instants), so the plant's lockstep
            can match commands to samples by order (stamped if the contract type has a header).

            Also subscribes measured/fuel_mass_flow (the flow meter) for the restart below.

Set points: the last cmd received on each topic; before any, the scenario's profile at the
sample instant (``scenario``), else the parameters (``fuel_closed_loop``, ``tot_ref_k`` 0 ->
config design TOT_ref, ``fuel_open_loop_kg_s`` 0 -> initial fuel flow).

A TOT sample with the stamp of the sample just answered (the plant's start handshake)
gets the same answer again without stepping the controller; older ones are ignored.

Start.  At the start of a run (first TOT sample at step 0) the controller starts from the
graph's initial state, like the batch kernel.  Started into a running graph (first TOT
sample later than step 0: a restart after a crash), with ``restart_bumpless`` it starts
bumpless from the *measured* fuel flow of that sample, as a real ECU reads its valve
back: the integrator is set so that the first command equals the measured flow.  The
flow subscription is volatile in every mode, so that reading is a live one.  In
free-running mode the node waits for that sample's measured flow (it comes right after
the TOT).  In lockstep the restarted node first receives the TOT topic's history
(transient local, up to the loop depth of old samples) in one burst: it lets that burst
settle for ``restart_settle_s`` (wall), then answers only the newest TOT sample, bumpless
from a live flow reading that arrived after it, and every later one as usual (the plant,
which declared the fuel command lost and stepped on, applies commands as they arrive by
then).  Replayed old flow readings once made that first command the pre-loss flow (the
TOT and flow bursts arrive on two topics, interleaved with the settle timer).  A burst whose
newest sample is still step 0 -- the history of a run younger than the reader's depth, or
the start of a run -- counts as the start only after two settle periods with no flow
reading in (:func:`mgt_twin.ros.settle.run_start_pending`).

Gaps.  A TOT sample more than ``resume_gap_s`` after the last one answered means the
sensor loop was down (the sensor node died and was restarted) and the plant has applied
its fuel-loss safe action meanwhile: the controller re-engages exactly as after a restart,
bumpless from the measured flow, instead of jumping back to its pre-loss command.  A TOT
sample of step 0 after later ones is a restarted plant: the controller restarts from the
run's initial state.
"""
from __future__ import annotations

import time

from rclpy.node import Node

from ...control.fuel import CLOSED_LOOP, OPEN_LOOP, FuelController
from ...model.contract import load_contract
from ...model.layout import U, X, Y
from ...model.start import initial_state
from ...units import c_to_k
from ..messages import Encoder, decode, loop_qos, msg_class, step_of, subscribe_newest
from ..params import SHARED, Param, declare, engine_config
from ..runtime import run_node
from ..settle import SettleWait, run_start_pending

NODE_NAME = "fuel_controller"
RESTART_WAIT_PERIODS = 60      # lockstep restart: most settle periods (0.3 s) to wait for a live flow reading;
#                                over UDP loopback under load a volatile reader can match late, and 6 s can run out
PARAMS = SHARED + (
    Param("fuel_closed_loop", True, "closed loop on TOT_ref before any cmd/fuel_closed_loop (no scenario)"),
    Param("tot_ref_k", 0.0, "TOT set point before any cmd/tot_ref, K (0: config design value)", 0.0, 1300.0),
    Param("fuel_open_loop_kg_s", 0.0, "open-loop fuel flow before any cmd/fuel_open_loop, kg/s (0: initial flow)",
          0.0, 0.01),
    Param("restart_bumpless", True, "started into a running graph: start from the measured fuel flow"),
    Param("restart_settle_s", 0.3, "lockstep, started into a running graph: let the replayed history of the "
                                   "sensor topics arrive this long (wall s), then answer the newest sample", 0.0,
          10.0),
    Param("resume_gap_s", 0.4, "a TOT sample this long (simulated s) after the last one answered: re-engage "
                               "bumpless from the measured flow (the plant held / ramped the fuel meanwhile)",
          0.0, 3600.0),
)


class FuelNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{"namespace": load_contract().namespace, **kwargs})
        self.prm = declare(self, PARAMS)
        self.cfg = engine_config(self.prm["engine_config"])
        c = self.contract = load_contract()
        self.start = initial_state(self.cfg, self.prm["scenario"], self.prm["initial_speed_frac"])
        self.ctl = FuelController.from_config(self.cfg)
        t = float(self.start.x[X.T_T_OUT])
        self.ctl.step(t, t, CLOSED_LOOP, 0.0)                    # load the compiled law now, not at step 0
        self._initial()
        rate = self.cfg["sensors.sample_rate_hz"]
        self.gap_samples = max(1, int(round(self.prm["resume_gap_s"] * rate))) if self.prm["resume_gap_s"] else 0
        self.defaults = {
            "mode": CLOSED_LOOP if self.prm["fuel_closed_loop"] else OPEN_LOOP,
            "tot_ref": self.prm["tot_ref_k"] or self.cfg["fuel_controller.tot_ref_design_k"],
            "m_open": self.prm["fuel_open_loop_kg_s"] or float(self.start.x[X.M_F]),
        }
        self.cmd = {}
        self.j = -1
        self.first = True
        self.pending = None            # restart: a TOT sample waiting for its measured fuel flow
        self.burst = None              # lockstep restart: the newest TOT sample of the history burst
        self.settle = SettleWait(self, self.prm["restart_settle_s"], self._settled) if self.prm["lockstep"] else None
        self.t_tot = self.t_flow = 0.0  # arrival (monotonic) of the latest TOT and flow samples
        self.m_meas = None             # latest measured fuel flow (kg/s) and its step
        self.m_meas_k = None
        qos, sub_qos = loop_qos(latched=True), loop_qos(latched=self.prm["lockstep"])
        self.tot = next(s for s in c.signals.values() if s.column == Y.T5)
        self.flow = next(s for s in c.signals.values() if s.column == Y.M_F)
        self.out = c.internal["fuel_command"]
        self.pub = self.create_publisher(msg_class(self.out.msg_type), c.rel(self.out.topic), qos)
        self.enc = Encoder(self.out.msg_type, self.out.field, joint="fuel")
        # lockstep: the newest TOT sample queued -- the plant's sample steps wait for this
        # node's answers, so a queue in front of it would be a loop delay that never drains
        # (see the IRB node's Stalls); in normal operation one at most is queued
        subscribe_newest(self, self.tot.msg_type, c.rel(self.tot.topic), self._on_tot, sub_qos,
                         newest_only=self.prm["lockstep"])
        # the flow reading only serves a bumpless restart: always volatile and the newest
        # queued, so it is a live reading, never a replayed or queued old one
        subscribe_newest(self, self.flow.msg_type, c.rel(self.flow.topic), self._on_flow, loop_qos())
        for key, name, conv in (("tot_ref", "tot_ref", c_to_k),
                                ("mode", "fuel_mode", lambda v: int(bool(v))),
                                ("m_open", "fuel_open_loop", float)):
            t = c.commands[name]
            if key == "tot_ref" and t.unit != "degC":
                conv = float
            self.create_subscription(msg_class(t.msg_type), c.rel(t.topic),
                                     lambda m, key=key, t=t, conv=conv: self.cmd.__setitem__(
                                         key, conv(decode(m, t.field)[0])), 10)

    def _initial(self):
        """Controller state of the run's initial state (start, or a restarted plant)."""
        self.ctl.integ = float(self.start.x[X.FUEL_INT])
        self.ctl.limited = False

    def setpoint(self, key, k):
        if key in self.cmd:
            return self.cmd[key]
        row = self.start.row(k)
        if row is None:
            return self.defaults[key]
        col = {"mode": U.FUEL_MODE, "tot_ref": U.TOT_REF, "m_open": U.M_F_OPEN}[key]
        return int(row[col]) if key == "mode" else float(row[col])

    def _on_flow(self, msg):
        v, stamp = decode(msg, self.flow.field)
        self.t_flow = time.monotonic()
        self.m_meas = self.flow.to_si(float(v))
        self.m_meas_k = step_of(stamp, self.start.dt)
        if self.pending is not None and (self.m_meas_k is None or self.m_meas_k >= self.pending[1]):
            (v, k, stamp), self.pending = self.pending, None
            self._control(v, k, stamp)

    def _on_tot(self, msg):
        v, stamp = decode(msg, self.tot.field)
        self.t_tot = time.monotonic()
        k = step_of(stamp, self.start.dt)
        if k is not None and self.j >= 0:
            j = k // self.start.steps_per_sample
            if j == self.j:                        # a repeated sample (start handshake): same answer
                self.pub.publish(self.enc.msg)
                return
            if 0 < j < self.j:                     # a replay of older samples: ignore
                return
            if j == 0 and self.j > 0:              # the plant restarted its run
                self.get_logger().info("the plant restarted at step 0: the fuel controller restarts from the "
                                       "initial state")
                self._initial()
            elif self.gap_samples and not self.first and j > self.j + self.gap_samples:
                self.get_logger().warning(f"TOT samples {self.j + 1}..{j - 1} missing (sensor loop down): "
                                          "re-engaging bumpless from the measured fuel flow")
                self.first = True                  # as after a restart
        k = (self.j + 1) * self.start.steps_per_sample if k is None else k
        # lockstep: a fresh node always lets a possible history burst settle first -- a
        # burst from a run younger than the reader's depth starts at sample 0, which
        # would otherwise pass for the start of the run (the node then answered every
        # replayed sample in turn, from the initial state: the flaky first command)
        if self.first and self.prm["lockstep"] and (self.j < 0 or (k > 0 and self.prm["restart_bumpless"])):
            if self.burst is None or k >= self.burst[1]:
                self.burst = (float(v), k, stamp)      # the newest sample of the burst so far
            self.settle.start()
            return
        if self.first and k > 0 and self.prm["restart_bumpless"] and not self.prm["lockstep"] \
                and (self.m_meas_k is None or self.m_meas_k < k):
            self.pending = (float(v), k, stamp)        # wait for this sample's measured fuel flow
            return
        self._control(float(v), k, stamp)

    def _settled(self):
        """Lockstep restart: the history burst is in; answer its newest sample -- once a
        live flow reading has arrived after the newest TOT (the flow of a sample follows
        its TOT), so the command starts from the flow the plant applies now.  Called again
        each settle time until then, at most ``RESTART_WAIT_PERIODS`` times (then without
        a reading: not bumpless).  A burst whose newest sample is still step 0 is the start
        of the run only as :func:`mgt_twin.ros.settle.run_start_pending` decides."""
        if run_start_pending(self.burst, self.settle.polls, self.m_meas is not None, RESTART_WAIT_PERIODS):
            return
        fresh = self.burst is None or self.burst[1] == 0 or (self.m_meas is not None and self.t_flow >= self.t_tot)
        if self.burst is not None and not fresh and self.settle.polls < RESTART_WAIT_PERIODS:
            return
        self.settle.stop()
        if self.burst is None:
            return
        (v, k, stamp), self.burst = self.burst, None
        self._control(v, k, stamp)
        if k > 0 and self.m_meas is None:          # after the command: a first log line is slow
            self.get_logger().warning(f"started into a running graph at step {k}: no measured fuel flow in "
                                      f"{RESTART_WAIT_PERIODS} settle periods, so not bumpless (from the run's "
                                      "initial controller state)")

    def _control(self, v, k, stamp):
        self.j = k // self.start.steps_per_sample
        tot, ref, mode = self.tot.to_si(v), self.setpoint("tot_ref", k), self.setpoint("mode", k)
        note = None
        if self.first:
            self.first = False
            if k > 0 and self.prm["restart_bumpless"] and self.m_meas is not None:
                # first command = measured flow: I + kp e = m_meas (closed loop)
                self.ctl.integ = self.m_meas - (self.ctl.kp * (ref - tot) if mode else 0.0)
                note = (f"started into a running graph at step {k}: bumpless from the measured fuel flow "
                        f"{self.m_meas:.3e} kg/s")
        m_f = self.ctl.step(tot, ref, mode, self.setpoint("m_open", k))
        self.pub.publish(self.enc.fill(m_f, stamp))
        if note:                                   # after the command: a first log line is slow
            self.get_logger().info(note)


def main(argv=None) -> int:
    return run_node(FuelNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
