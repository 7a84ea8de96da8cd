"""Fuel-controller node: :class:`mgt_twin.control.fuel.FuelController` (10 Hz).

Subscribes  measured/turbine_outlet_temperature (Temperature degC, the lagged, noisy
            thermocouple from the sensor node), cmd/tot_ref (Temperature degC),
            cmd/fuel_closed_loop (Bool), cmd/fuel_open_loop (Float64 kg/s).
Publishes   control/fuel_flow (contract type, kg/s): exactly one command per measured TOT
            sample (10 Hz, driven by the plant's sample instants), so the plant's lockstep
            can match commands to samples by order (stamped if the contract type has a header).

Set points: the last cmd received on each topic; before any, the scenario's profile at the
sample instant (``scenario``), else the parameters (``fuel_closed_loop``, ``tot_ref_k`` 0 ->
config design TOT_ref, ``fuel_open_loop_kg_s`` 0 -> initial fuel flow).
"""
from __future__ import annotations

from rclpy.node import Node

from ..contract import load_contract
from ..control.fuel import CLOSED_LOOP, OPEN_LOOP, FuelController
from ..layout import U, X, Y
from .common import SHARED, Param, declare, decode, encode, engine_config, initial_state, loop_qos, msg_class, \
    run_node, step_of

NODE_NAME = "fuel_controller"
PARAMS = SHARED + (
    Param("fuel_closed_loop", True, "closed loop on TOT_ref before any cmd/fuel_closed_loop (no scenario)"),
    Param("tot_ref_k", 0.0, "TOT set point before any cmd/tot_ref, K (0: config design value)", 0.0, 1300.0),
    Param("fuel_open_loop_kg_s", 0.0, "open-loop fuel flow before any cmd/fuel_open_loop, kg/s (0: initial flow)",
          0.0, 0.01),
)


class FuelNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.prm = declare(self, PARAMS)
        self.cfg = engine_config(self.prm["engine_config"])
        c = self.contract = load_contract()
        self.start = initial_state(self.cfg, self.prm["scenario"], self.prm["initial_speed_frac"])
        self.ctl = FuelController.from_config(self.cfg)
        self.ctl.integ = float(self.start.x[X.FUEL_INT])
        self.defaults = {
            "mode": CLOSED_LOOP if self.prm["fuel_closed_loop"] else OPEN_LOOP,
            "tot_ref": self.prm["tot_ref_k"] or self.cfg["fuel_controller.tot_ref_design_k"],
            "m_open": self.prm["fuel_open_loop_kg_s"] or float(self.start.x[X.M_F]),
        }
        self.cmd = {}
        self.j = -1
        qos = loop_qos()
        self.tot = next(s for s in c.signals.values() if s.column == Y.T5)
        self.out = c.internal["fuel_command"]
        self.pub = self.create_publisher(msg_class(self.out.msg_type), self.out.topic, qos)
        self.create_subscription(msg_class(self.tot.msg_type), self.tot.topic, self._on_tot, qos)
        for key, name, conv in (("tot_ref", "tot_ref", lambda v: v + 273.15), ("mode", "fuel_mode", lambda v: int(bool(v))),
                                ("m_open", "fuel_open_loop", float)):
            t = c.commands[name]
            if key == "tot_ref" and t.unit != "degC":
                conv = float
            self.create_subscription(msg_class(t.msg_type), t.topic,
                                     lambda m, key=key, t=t, conv=conv: self.cmd.__setitem__(
                                         key, conv(decode(m, t.field)[0])), 10)

    def setpoint(self, key, k):
        if key in self.cmd:
            return self.cmd[key]
        row = self.start.row(k)
        if row is None:
            return self.defaults[key]
        col = {"mode": U.FUEL_MODE, "tot_ref": U.TOT_REF, "m_open": U.M_F_OPEN}[key]
        return int(row[col]) if key == "mode" else float(row[col])

    def _on_tot(self, msg):
        v, stamp = decode(msg, self.tot.field)
        k = step_of(stamp, self.start.dt)
        k = (self.j + 1) * self.start.steps_per_sample if k is None else k
        self.j = k // self.start.steps_per_sample
        m_f = self.ctl.step(self.tot.to_si(float(v)), self.setpoint("tot_ref", k), self.setpoint("mode", k),
                            self.setpoint("m_open", k))
        self.pub.publish(encode(self.out.msg_type, self.out.field, m_f, stamp, joint="fuel"))


def main(argv=None) -> int:
    return run_node(FuelNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
