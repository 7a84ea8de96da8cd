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
            One summary status ``mgt_twin/residual`` besides, every ``publish_every`` TOT
            samples: ``J`` -- compare's J of the samples so far, by compare's own
            arithmetic (:func:`mgt_twin.validation.scoring.score_signal`: per signal the
            mean relative error over the mean band, then the mean over the signals) --
            ``J_recent`` (the same over the last ``recent_s`` simulated seconds: the figure
            that *falls* when the twin runs with an effect it was missing, e.g. with the
            config ``diagnose --write-config`` wrote) and the signals within their band
            by compare's criterion (``signals_within`` of ``signals_scored``).

Samples are paired by stamp (step) where the type has a header, by arrival order where it
has not (std_msgs/Float64: both sides publish each sample exactly once, in order; the
subscriptions are transient local, so a late discovery match loses none of either side).  A NaN
bench sample (masked) leaves the signal's level unchanged.
"""
from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from ...model.contract import load_contract
from ...model.layout import Y
from ...validation.scoring import band_ratio, score_signal
from ..messages import decode, loop_qos, msg_class, step_of, twin_id
from ..params import Param, declare, engine_config
from ..runtime import run_node

NODE_NAME = "residual_monitor"
PARAMS = (
    Param("engine_config", "", "engine config YAML (empty: the installed config/micro10.yaml)"),
    Param("error_after_s", 2.0, "outside the band for this long (simulated s) -> ERROR", 0.0, 3600.0),
    Param("publish_every", 10, "publish all statuses every this many TOT samples (and on every change)", 1,
          100000),
    Param("bench_prefix", "replay", "the bench readings are on <namespace>/<bench_prefix>/<measured topic>"),
    Param("recent_s", 30.0, "time constant of the recent error J_recent (simulated s)", 0.1, 3600.0),
)
SUMMARY = "mgt_twin/residual"
OK, WARN, ERROR = 0, 1, 2
LEVEL_NAME = ("OK", "WARN", "ERROR")


def bench_topic(contract, name: str, prefix: str = "replay") -> str:
    """Topic of the bench bag's reading of ``name`` during a replay."""
    rel = contract.signals[name].topic[len(contract.namespace) + 1:]
    return f"{contract.namespace}/{prefix}/{rel}"


class _Channel:
    def __init__(self, sig, cfg, error_after_s, recent_s):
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
        self.t_s: list[float] = []              # the paired samples (SI), for the summary's J
        self.twin_si: list[float] = []
        self.bench_si: list[float] = []
        self.recent_s = recent_s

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

    def scores(self) -> tuple[dict, float, float]:
        """compare's entry of the samples so far, its band ratio, and the band ratio of the
        last ``recent_s`` seconds."""
        t, tw, be = (np.asarray(v) for v in (self.t_s, self.twin_si, self.bench_si))
        ok = np.ones(len(t), dtype=bool)
        entry, _ = score_signal(self.sig, self.cfg, be, tw, ok, t)
        last = t >= t[-1] - self.recent_s + 1e-9
        recent, _ = score_signal(self.sig, self.cfg, be[last], tw[last], ok[last], t[last])
        return entry, band_ratio(entry), band_ratio(recent)

    def _score(self, j, tw, be) -> bool:
        if not (math.isfinite(tw) and math.isfinite(be)):
            return False
        t = j * self.sample_dt
        band = float(self.sig.accuracy(self.cfg, self.sig.to_si(be)))
        self.samples += 1
        self.last = (t, tw, be, band)
        self.t_s.append(t)
        self.twin_si.append(self.sig.to_si(tw))
        self.bench_si.append(self.sig.to_si(be))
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
        super().__init__(NODE_NAME, **{"namespace": load_contract().namespace, **kwargs})
        self.prm = prm = declare(self, PARAMS)
        self.cfg = engine_config(prm["engine_config"])
        c = self.contract = load_contract()
        self.done = False
        self.tot_name = next(n for n, s in c.signals.items() if s.column == Y.T5)
        self.ch = {n: _Channel(s, self.cfg, prm["error_after_s"], prm["recent_s"]) for n, s in c.signals.items()
                   if s.role == "output"}
        self.n_tot = 0
        self._summary, self._ratios = None, {}
        # transient local, as both writers offer (sensor node, replay driver): a reader matched
        # a moment late gets the samples published before the match.  Volatile, the side that
        # matched late would lose its first samples, and the unstamped signals (Float64: P_el,
        # air flow), paired by arrival order, would be paired a few samples apart (a live J
        # far above compare's on the same span, which test_replay.py checks)
        qos = loop_qos(latched=True)
        for name, ch in self.ch.items():
            sig = ch.sig
            cls = msg_class(sig.msg_type)
            self.create_subscription(cls, c.rel(sig.topic), lambda m, n=name: self._on(n, "twin", m), qos)
            self.create_subscription(cls, c.rel(bench_topic(c, name, prm["bench_prefix"])),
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
        if periodic:
            self.update_summary()
        if changed or periodic:
            self.publish()

    def publish(self):
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        for name, ch in self.ch.items():
            st = DiagnosticStatus(name=f"mgt_twin/residual/{name}", hardware_id=twin_id(self.get_namespace()))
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
            vals.update(self._ratios.get(name, {}))
            st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
            arr.status.append(st)
        if self._summary is not None:
            arr.status.append(self._summary)
        self.diag_pub.publish(arr)

    def update_summary(self) -> None:
        """Score the samples so far as compare would (see the module docstring); kept until
        the next periodic publication."""
        scored = {n: ch for n, ch in self.ch.items() if ch.samples >= 2}
        if not scored:
            return
        res = {n: ch.scores() for n, ch in scored.items()}
        self._ratios = {n: {"error_bands": f"{r[1]:.4g}", "error_bands_recent": f"{r[2]:.4g}"}
                        for n, r in res.items()}
        j = sum(r[1] for r in res.values()) / len(res)
        jr = sum(r[2] for r in res.values()) / len(res)
        within = sum(bool(r[0]["within_uncertainty"]) for r in res.values())
        st = DiagnosticStatus(name=SUMMARY, hardware_id=twin_id(self.get_namespace()))
        st.level = bytes([OK if within == len(res) else WARN])
        t = max(ch.last[0] for ch in scored.values())
        st.message = (f"{within} of {len(res)} signals within their sensor band; J {j:.3g} so far, "
                      f"{jr:.3g} over the last {self.prm['recent_s']:g} s")
        vals = {"t_s": f"{t:.1f}", "J": f"{j:.4g}", "J_recent": f"{jr:.4g}", "signals_within": str(within),
                "signals_scored": str(len(res))}
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        self._summary = st


def main(argv=None) -> int:
    return run_node(ResidualMonitorNode, NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
