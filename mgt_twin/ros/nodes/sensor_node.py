"""Sensor node: :class:`mgt_twin.model.sensors.SensorEmulator` (bench instruments, Table 2).

Subscribes  truth/<name> of every contract signal (10 Hz, the sample instants; a
            stamp between them is ignored).
Publishes   measured/<name> in the contract type and unit, same stamp as the truth sample;
            Temperature / FluidPressure carry variance = sigma^2 of the emulated instrument
            (0 with noise_enabled false).  Thermocouples get the first-order lag.

A truth sample with the stamp of the last one (the plant's start handshake re-sends step
0) is answered with the same reading again (no new noise draw, no lag step).  A sample of
step 0 after later ones is a restarted plant: that signal's lag starts afresh.

Restart into a running lockstep graph: the truth topics' history (transient local)
arrives in one burst; a fresh lockstep node lets it settle for ``restart_settle_s``
(wall) and then measures only the newest sample of each signal, and every later one as
usual, so the fuel controller is not fed a burst of stale readings (at the start of a run
the newest is step 0's: the first step waits that long).  It logs what it saw: how many
truth samples arrived in that time and the steps of the newest ones (a burst still arriving
when the time is up shows as old steps).
"""
from __future__ import annotations

from rclpy.node import Node

from ...model.contract import load_contract
from ...model.sensors import SensorEmulator
from ..messages import Encoder, decode, loop_qos, msg_class, step_of
from ..params import Param, declare, engine_config
from ..runtime import run_node
from ..settle import SettleWait

NODE_NAME = "sensors"
PARAMS = (
    Param("engine_config", "", "engine config YAML (empty: the installed config/micro10.yaml)"),
    Param("noise_enabled", True, "add Gaussian instrument noise (Table 2 accuracies)"),
    Param("seed", 0, "seed of the per-signal noise streams", 0, 2**31 - 1),
    Param("lockstep", False, "the graph runs in lockstep: truth subscriptions are transient-local, so no "
                             "sample is lost to a late discovery match (see mgt_twin.ros.messages.loop_qos)"),
    Param("restart_settle_s", 0.3, "lockstep, started into a running graph: let the replayed history of the "
                                   "truth topics arrive this long (wall s), then measure the newest sample", 0.0,
          10.0),
)
IGNORED_SHARED = ("scenario", "initial_speed_frac")


class SensorNode(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{"namespace": load_contract().namespace, **kwargs})
        self.prm = declare(self, PARAMS)
        self.cfg = engine_config(self.prm["engine_config"])
        c = self.contract = load_contract()
        self.emu = SensorEmulator(self.cfg, seed=self.prm["seed"], noise=self.prm["noise_enabled"], contract=c)
        self.dt = self.cfg["simulation.dt_s"]
        self.sps = int(round(1.0 / (self.cfg["sensors.sample_rate_hz"] * self.dt)))
        self.last = {}
        self.count = 0
        self.burst = None              # lockstep restart: newest truth sample of each signal
        self.burst_count = 0           # truth samples that arrived in that burst (logged)
        self.settle = SettleWait(self, self.prm["restart_settle_s"], self._settled) if self.prm["lockstep"] else None
        qos, sub_qos = loop_qos(latched=True), loop_qos(latched=self.prm["lockstep"])
        self.pubs = {}
        for name, sig in c.signals.items():
            cls = msg_class(sig.msg_type)
            self.pubs[name] = (self.create_publisher(cls, c.rel(sig.topic), qos), Encoder(sig.msg_type, sig.field))
            self.create_subscription(cls, c.rel(c.truth_topic(name)), lambda m, name=name: self._on_truth(name, m), sub_qos)

    def _on_truth(self, name, msg):
        sig = self.contract.signals[name]
        v, stamp = decode(msg, sig.field)
        k = step_of(stamp, self.dt)
        if k is not None:
            if k % self.sps:
                return                       # between sample instants (100 Hz topic)
            last = self.last.get(name, -1)
            if k == last:                    # a repeated sample (plant start handshake): same reading
                pub, enc = self.pubs[name]
                pub.publish(enc.msg)
                return
            if 0 < k < last:
                return                       # a replay of older samples
            if k == 0 and last > 0:          # a restarted plant: the lag starts afresh
                self.emu.channels[name].state = None
            if self.prm["lockstep"] and (self.burst is not None or not self.last):
                if self.burst is None:       # a fresh lockstep node: a history burst may come
                    self.burst = {}
                    self.burst_count = 0
                    self.settle.start()
                self.burst_count += 1
                if k >= self.burst.get(name, (None, -1, None))[1]:
                    self.burst[name] = (v, k, stamp)
                return
            self.last[name] = k
        self._measure(name, v, stamp)

    def _settled(self):
        """Lockstep restart: the history burst is in; measure the newest sample of each signal."""
        self.settle.stop()
        burst, self.burst = self.burst or {}, None
        for name, (v, k, stamp) in burst.items():
            self.last[name] = k
            self._measure(name, v, stamp)
        if burst:                            # after the readings: a first log line is slow
            steps = sorted(k for _, k, _ in burst.values())
            self.get_logger().info(f"lockstep start: {self.burst_count} truth samples arrived in "
                                   f"{self.prm['restart_settle_s']:g} s; measured the newest of {len(burst)} "
                                   f"signals (steps {steps[0]}..{steps[-1]})")

    def _measure(self, name, v, stamp):
        sig = self.contract.signals[name]
        meas = self.emu.measure(name, sig.to_si(float(v)))
        var = float(self.emu.sigma(name, meas)) ** 2 if self.emu.noise else 0.0
        pub, enc = self.pubs[name]
        pub.publish(enc.fill(sig.from_si(meas), stamp, variance=var))
        self.count += 1


def main(argv=None) -> int:
    return run_node(SensorNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
