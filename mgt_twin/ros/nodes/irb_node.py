"""IRB node: :class:`mgt_twin.control.irb.IRBSpeedController` (100 Hz speed loop).

Subscribes  control/shaft_speed (JointState, rad/s, every plant step; the IRB reads speed directly),
            cmd/n_ref (Float64, rpm).
Publishes   control/generator_power (contract type; W, > 0 generating): exactly one
            command per speed sample received (100 Hz, driven by the plant's steps), so the
            plant's lockstep can match commands to steps by order.  If the contract type has
            a header, the command carries the stamp of the speed sample it answers.

A speed sample with the stamp of the step just answered (the plant's start handshake
re-sends step 0 until the loop answers) gets the same answer again, without stepping the
controller; older stamps (a replay) are ignored, except step 0 (a restarted plant).

Set point N_ref: the last cmd/n_ref received; before any, the scenario's profile at the
step's sample instant (``scenario`` parameter, as the batch input table), else ``n_ref_rpm``
(0: the initial speed).  The controller starts bumpless from the same initial state as
the plant (:func:`mgt_twin.model.start.initial_state`).
"""
from __future__ import annotations

from rclpy.node import Node

from ...control.irb import RPM_TO_RAD_S, IRBSpeedController
from ...model.contract import load_contract
from ...model.layout import U, X
from ...model.start import initial_state
from ..messages import Encoder, decode, loop_qos, msg_class, step_of
from ..params import SHARED, Param, declare, engine_config
from ..runtime import run_node

NODE_NAME = "irb"
PARAMS = SHARED + (
    Param("n_ref_rpm", 0.0, "speed set point before any cmd/n_ref, rpm (0: initial speed; ignored with a "
                            "scenario)", 0.0, 130000.0),
)


class IRBNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.prm = declare(self, PARAMS)
        self.cfg = engine_config(self.prm["engine_config"])
        c = self.contract = load_contract()
        self.start = initial_state(self.cfg, self.prm["scenario"], self.prm["initial_speed_frac"])
        self.ctl = IRBSpeedController.from_config(self.cfg)
        self.ctl.step(float(self.start.x[X.OMEGA]), 0.0)         # load the compiled law now, not at step 0
        self.ctl.integ = float(self.start.x[X.IRB_INT])
        self.ctl.ref = float(self.start.x[X.IRB_REF])
        self.n_ref_default = self.prm["n_ref_rpm"] or float(self.start.x[X.OMEGA]) / RPM_TO_RAD_S
        self.n_ref_cmd = None
        self.k = -1
        qos, sub_qos = loop_qos(latched=True), loop_qos(latched=self.prm["lockstep"])
        sp = c.internal["shaft_speed_irb"]
        self.speed_field = sp.field
        self.out = c.internal["generator_power"]
        self.pub = self.create_publisher(msg_class(self.out.msg_type), self.out.topic, qos)
        self.enc = Encoder(self.out.msg_type, self.out.field, joint="generator")
        self.create_subscription(msg_class(sp.msg_type), sp.topic, self._on_speed, sub_qos)
        n = c.commands["n_ref"]
        self.create_subscription(msg_class(n.msg_type), n.topic, lambda m: self._on_nref(decode(m, n.field)[0]), 10)

    def _on_nref(self, v):
        self.n_ref_cmd = float(v)

    def n_ref(self, k):
        if self.n_ref_cmd is not None:
            return self.n_ref_cmd
        row = self.start.row(k)
        return self.n_ref_default if row is None else float(row[U.N_REF_RPM])

    def _on_speed(self, msg):
        omega, stamp = decode(msg, self.speed_field)
        k = step_of(stamp, self.start.dt)
        if k is not None and k == self.k:          # a repeated step (the plant's start handshake)
            self.pub.publish(self.enc.msg)         # same answer again, the controller does not step
            return
        if k is not None and 0 < k < self.k:       # older than the last step: a replay, ignore
            return
        k = self.k + 1 if k is None else k
        self.k = k
        p_el = self.ctl.step(float(omega), self.n_ref(k))
        self.pub.publish(self.enc.fill(p_el, stamp))


def main(argv=None) -> int:
    return run_node(IRBNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
