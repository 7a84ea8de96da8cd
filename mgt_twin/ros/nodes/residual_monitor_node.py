"""Residual monitor node: twin readings against a replayed bench bag, live, on /diagnostics.

Subscribes  measured/<name> (the twin's sensor node; run it with noise off) and
            replay/measured/<name> (the bench bag's reading of the same sample, published
            by the replay driver :mod:`mgt_twin.ros.replay`) for every contract output signal
            (role ``output``, the signals :func:`mgt_twin.validation.compare.compare` scores).
Publishes   /diagnostics (DiagnosticArray), one status ``mgt_twin/residual/<name>`` per
            signal: OK while |twin - bench| is inside the reading's sensor band (Table 2
            accuracy, :meth:`mgt_twin.model.contract.Signal.accuracy` of the bench reading), WARN
            outside it, ERROR once outside for ``error_after_s`` (2 s, simulated) or more
            without a break.  Published on every change of a level and every
            ``publish_every`` samples of the TOT signal besides.

Samples are paired by stamp (step) where the type has a header, by arrival order where it
has not (std_msgs/Float64: both sides publish each sample exactly once, in order).  A NaN
bench sample (masked) leaves the signal's level unchanged.
"""
from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from ...model.contract import load_contract
from ...model.layout import Y
from ..messages import decode, loop_qos, msg_class, step_of
from ..params import Param, declare, engine_config
from ..runtime import run_node

NODE_NAME = "residual_monitor"
PARAMS = (
    Param("engine_config", "", "engine config YAML (empty: the installed config/micro10.yaml)"),
    Param("error_after_s", 2.0, "outside the band for this long (simulated s) -> ERROR", 0.0, 3600.0),
    Param("publish_every", 10, "publish all statuses every this many TOT samples (and on every change)", 1,
          100000),
    Param("bench_prefix", "replay", "the bench readings are on <namespace>/<bench_prefix>/<measured topic>"),
)
OK, WARN, ERROR = 0, 1, 2
LEVEL_NAME = ("OK", "WARN", "ERROR")


def bench_topic(contract, name: str, prefix: str = "replay") -> str:
    """Topic of the bench bag's reading of ``name`` during a replay."""
    rel = contract.signals[name].topic[len(contract.namespace) + 1:]
    return f"{contract.namespace}/{prefix}/{rel}"


class _Channel:
    def __init__(self, sig, cfg, error_after_s):
        self.sig, self.cfg, self.error_after_s = sig, cfg, error_after_s
        self.dt = cfg["simulation.dt_s"]                          # plant step: stamps are k dt
        self.sample_dt = 1.0 / cfg["sensors.sample_rate_hz"]      # the 10 Hz sample grid
        self.sps = int(round(self.sample_dt / self.dt))
        self.twin: dict = {}
        self.bench: dict = {}
        self.n_twin = self.n_bench = 0          # arrival counters (no stamp)
        self.level = OK
        self.out_since = None
        self.samples = 0
        self.outside = 0
        self.worst = OK
        self.last = (math.nan, math.nan, math.nan, math.nan)   # t, twin, bench, band (wire unit)

    def key(self, side, stamp):
        if stamp is not None:
            return step_of(stamp, self.dt) // self.sps
        if side == "twin":
            self.n_twin += 1
            return self.n_twin - 1
        self.n_bench += 1
        return self.n_bench - 1

    def add(self, side, value, stamp) -> bool:
        """Store one sample; True if the level changed."""
        j = self.key(side, stamp)
        (self.twin if side == "twin" else self.bench)[j] = float(value)
        if j in self.twin and j in self.bench:
            return self._score(j, self.twin.pop(j), self.bench.pop(j))
        return False

    def _score(self, j, tw, be) -> bool:
        if not (math.isfinite(tw) and math.isfinite(be)):
            return False
        t = j * self.sample_dt
        band = float(self.sig.accuracy(self.cfg, self.sig.to_si(be)))
        self.samples += 1
        self.last = (t, tw, be, band)
        old = self.level
        if abs(tw - be) <= band:                 # wire and SI differ by an offset at most
            self.level, self.out_since = OK, None
        else:
            self.outside += 1
            if self.out_since is None:
                self.out_since = t
            self.level = ERROR if t - self.out_since >= self.error_after_s - 1e-9 else WARN
        self.worst = max(self.worst, self.level)
        return self.level != old


class ResidualMonitorNode(Node):
    """Residual levels of every output signal on /diagnostics (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.prm = prm = declare(self, PARAMS)
        self.cfg = engine_config(prm["engine_config"])
        c = self.contract = load_contract()
        self.done = False
        self.tot_name = next(n for n, s in c.signals.items() if s.column == Y.T5)
        self.ch = {n: _Channel(s, self.cfg, prm["error_after_s"]) for n, s in c.signals.items()
                   if s.role == "output"}
        self.n_tot = 0
        qos = loop_qos()
        for name, ch in self.ch.items():
            sig = ch.sig
            cls = msg_class(sig.msg_type)
            self.create_subscription(cls, sig.topic, lambda m, n=name: self._on(n, "twin", m), qos)
            self.create_subscription(cls, bench_topic(c, name, prm["bench_prefix"]),
                                     lambda m, n=name: self._on(n, "bench", m), qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, c.internal["diagnostics"].topic, 10)

    def _on(self, name, side, msg):
        ch = self.ch[name]
        v, stamp = decode(msg, ch.sig.field)
        changed = ch.add(side, v, stamp)
        periodic = False
        if name == self.tot_name and side == "twin":
            self.n_tot += 1
            periodic = self.n_tot % self.prm["publish_every"] == 0
        if changed or periodic:
            self.publish()

    def publish(self):
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        for name, ch in self.ch.items():
            st = DiagnosticStatus(name=f"mgt_twin/residual/{name}", hardware_id="MICRO-10")
            st.level = bytes([ch.level])
            t, tw, be, band = ch.last
            if ch.level == OK:
                st.message = "inside the sensor band"
            else:
                st.message = (f"outside the sensor band since t = {ch.out_since:.1f} s: twin {tw:.6g} vs bench "
                              f"{be:.6g} {ch.sig.unit} (band +-{band:.3g})")
            vals = {"t_s": f"{t:.1f}", "twin": f"{tw:.6g}", "bench": f"{be:.6g}", "band": f"{band:.6g}",
                    "unit": ch.sig.unit, "samples": str(ch.samples), "samples_outside": str(ch.outside),
                    "worst": LEVEL_NAME[ch.worst]}
            st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
            arr.status.append(st)
        self.diag_pub.publish(arr)


def main(argv=None) -> int:
    return run_node(ResidualMonitorNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
