"""Clock node: drives `/clock` (rosgraph_msgs/Clock) so the graph runs on simulated time.

Publishes  /clock, advancing by one plant step (``simulation.dt_s`` of the engine config,
           10 ms) every ``step / rate`` wall seconds: ``rate`` = 5 runs the graph five
           times faster than real time.  Nodes started with ``use_sim_time:=true`` (the
           plant's step timer, every node's clock and stamps) follow it.

The clock starts at ``start_s`` and holds there until ``wait_subscribers`` nodes subscribe
to /clock (the four twin nodes), so nothing is lost to a late start; then it advances in
fixed steps on a steady wall timer, at most ``rate`` x real time.

Paced (``pace`` true, the default): the clock advances to the next step only once the
graph has answered the step it caused -- the plant has published control/shaft_speed of a
new step, the IRB's control/generator_power answer to it has arrived and, at a sample
instant (stamp), the fuel controller's control/fuel_flow answer to that sample's TOT.
Because /clock and a command are different topics, the plant may still see the new
clock before the command; under ``use_sim_time`` it therefore waits (up to
``sim_answer_wait_s``) for a step's answers before stepping.  Every plant step then runs
on the answers to its own head, exactly as at wall speed when the graph keeps up, so the
same inputs give the same outputs at wall speed and under /clock.  ``rate`` is a ceiling:
the graph's round trips set the floor of the step time (three hops, ~1.5 ms here, so up
to ~6x).  If the graph stops answering (plant finished, a controller gone) the clock
moves on after ``pace_timeout_s`` (wall) per step.  Unpaced, the clock just runs at
``rate`` and the plant holds whatever command it has (zero-order hold), like a real bench
that is too slow.
"""
from __future__ import annotations

import time

from rclpy.node import Node

from ...model.contract import load_contract
from ..params import Param, declare, engine_config
from ..runtime import run_node

NODE_NAME = "clock"
PARAMS = (
    Param("engine_config", "", "engine config YAML (empty: the installed config/micro10.yaml); gives the step"),
    Param("rate", 5.0, "simulated seconds per wall second", 0.01, 1000.0),
    Param("start_s", 0.0, "simulated time the clock starts at, s", 0.0, 1.0e9),
    Param("duration_s", 0.0, "stop advancing after this simulated time from the start, s (0: never)", 0.0, 1.0e7),
    Param("wait_subscribers", 4, "hold the clock until this many /clock subscribers are matched", 0, 100),
    Param("max_catch_up_steps", 10, "most steps one late wall tick advances (unpaced)", 1, 1000),
    Param("pace", True, "advance only when the graph has answered the previous step (deterministic)"),
    Param("pace_timeout_s", 0.5, "paced: advance anyway after this long (wall s) without the answers", 0.001, 60.0),
)


class ClockNode(Node):
    def __init__(self, **kwargs):
        from rclpy.clock import Clock as RclClock
        from rclpy.clock import ClockType
        from rosgraph_msgs.msg import Clock
        super().__init__(NODE_NAME, **{"namespace": load_contract().namespace, **kwargs})
        self.prm = declare(self, PARAMS)
        if self.get_parameter("use_sim_time").value:
            from ...errors import ConfigError
            raise ConfigError("parameter", f"{NODE_NAME}.use_sim_time", "false (the clock node drives /clock)")
        cfg = engine_config(self.prm["engine_config"])
        self.step_ns = int(round(cfg["simulation.dt_s"] * 1e9))
        self.t_ns = int(round(self.prm["start_s"] * 1e9))
        self.end_ns = self.t_ns + int(round(self.prm["duration_s"] * 1e9)) if self.prm["duration_s"] > 0 else None
        self.period = self.step_ns * 1e-9 / self.prm["rate"]
        self.msg = Clock()
        self.pub = self.create_publisher(Clock, "/clock", 10)
        self.running = False
        self.done = False
        self.steps = 0
        self.t0 = None
        self._publish()
        self.create_timer(min(self.period, 0.05), self._tick, clock=RclClock(clock_type=ClockType.STEADY_TIME))
        if self.prm["pace"]:
            from ..messages import decode, loop_qos, msg_class, step_of
            c = load_contract()
            self.sps = int(round(1.0 / (cfg["sensors.sample_rate_hz"] * cfg["simulation.dt_s"])))
            self.dt = cfg["simulation.dt_s"]
            self._decode, self._step_of = decode, step_of
            self.seen = {"speed": 0, "irb": 0, "fuel": 0}
            self.last_k = None          # last plant step seen (speed stamp)
            self.snap = dict(self.seen)  # counts when the clock last advanced
            self.t_advance = None
            qos = loop_qos()
            sp = c.internal["shaft_speed_irb"]
            self.create_subscription(msg_class(sp.msg_type), c.rel(sp.topic), lambda m: self._on_step(m, sp.field), qos)
            for key, name in (("irb", "generator_power"), ("fuel", "fuel_command")):
                t = c.internal[name]
                self.create_subscription(msg_class(t.msg_type), c.rel(t.topic),
                                         lambda m, key=key: self._count(key), qos)

    # -- pacing --------------------------------------------------------------------------
    def _on_step(self, msg, field):
        self.seen["speed"] += 1
        self.last_k = self._step_of(self._decode(msg, field)[1], self.dt)
        self._tick()

    def _count(self, key):
        self.seen[key] += 1
        self._tick()

    def _answered(self) -> bool:
        """The graph has stepped for the last advance and answered that step (counts since
        the advance: the subscriptions may have matched at different moments)."""
        s, a = self.seen, self.snap
        if s["speed"] == 0:                       # plant not stepping yet: run free
            return True
        if s["speed"] <= a["speed"] or s["irb"] <= a["irb"]:
            return False
        if self.last_k is not None and self.last_k % self.sps == 0:
            return s["fuel"] > a["fuel"]
        return True

    def _publish(self):
        self.msg.clock.sec, self.msg.clock.nanosec = divmod(self.t_ns, 1_000_000_000)
        self.pub.publish(self.msg)

    def _tick(self):
        now = time.monotonic()
        if not self.running:
            if self.pub.get_subscription_count() < self.prm["wait_subscribers"]:
                return
            self.running = True
            self.t0 = now
            self.get_logger().info(f"/clock: {self.prm['rate']:g}x real time from {self.t_ns * 1e-9:.3f} s")
        due = int((now - self.t0) / self.period)
        if self.prm["pace"]:
            if self.steps >= due:
                return
            if not self._answered() and now - (self.t_advance or now) < self.prm["pace_timeout_s"]:
                return
            if self.end_ns is not None and self.t_ns >= self.end_ns:
                return
            self.t_ns += self.step_ns
            self.steps += 1
            self.snap, self.t_advance = dict(self.seen), now
            self._publish()
            if due - self.steps > 1:                  # behind the rate ceiling: never burst
                self.t0 = now - self.steps * self.period
            return
        n = 0
        while self.steps < due and n < self.prm["max_catch_up_steps"]:
            if self.end_ns is not None and self.t_ns >= self.end_ns:
                return
            self.t_ns += self.step_ns
            self.steps += 1
            n += 1
            self._publish()
        if self.steps < due:                      # fell behind: re-anchor instead of bursting
            self.t0 = now - self.steps * self.period


def main(argv=None) -> int:
    return run_node(ClockNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
