"""``mgt-twin shadow``: the twin beside a running bench, on the bench's live topics.

The shadow subscribes to a bench's readings under its namespace (``--bench NS``: the
contract's ``measured/*`` and ``cmd/*`` names, e.g. ``/bench/measured/turbine_outlet_temperature``)
and runs two :class:`~mgt_twin.validation.stream.StreamingTwin` of the same config on them:

* the **live** twin steps on every sample as it arrives (input windows cut at the newest
  reading, as compare's are at a record's end), publishes its readings on
  ``<twin ns>/measured/*`` (default ``<bench>/twin``) and, per sample, each signal's residual
  status on the global ``/diagnostics`` (``mgt_twin/shadow/<signal>``, ``hardware_id`` the
  twin's, :func:`~mgt_twin.ros.messages.twin_id`) with the summary ``mgt_twin/shadow``: J so
  far and over the last ``RECENT_S`` (30 s; J = the mean over signals of mean |error| / band,
  1 = the band's edge), the signals within band, the samples received, held and late;
* the **exact** twin runs ``LOOKAHEAD_S`` (2.5 s) behind the bench, with compare's centred
  input windows, so its figures are compare's on the same readings to round-off (the live
  twin's differ by up to a few hundredths of a percentage point on a hot start, the price of
  answering each sample at once); beside it runs the health tracker's bank of models
  (:mod:`mgt_twin.diagnosis.tracker`: one engine per library effect), whose estimates are on
  ``/diagnostics`` (``mgt_twin/shadow/tracker``) and in the result's ``tracker``.

A signal whose exact-twin error over the last ``RECENT_S`` exceeds ``FLAG_RATIO`` (1.5) bands,
from ``FLAG_SETTLE_S`` (60 s) of bench time on, is *flagged* once (``flags``: ``{t_s, name,
kind, signal}``, ``t_s`` bench seconds from its first sample; ``kind`` ``residual``); ``name``
is the effect the tracker has named by then (``null`` before).  The tracker's own verdict
is a flag of ``kind`` ``tracker``.

When the bench has been silent for ``idle_s`` the shadow finishes both twins, writes the
result bag (the bench's readings as the twin used them, plus the exact twin's readings on
``<namespace>/twin/*``; :func:`mgt_twin.io.bag.write_bag`) whose ``compare`` gives the same
figures, and returns the summary.  A bench topic ``SILENT_S`` (2 s of bench time) behind the
others is reported (the summary status WARN, naming it; ``silences`` in the result); an
input's samples meanwhile are held and counted, and the twin goes on from its own state,
bumpless, when it returns.
"""
from __future__ import annotations

import time
from collections import deque
from pathlib import Path

import numpy as np

from ..model.contract import load_contract
from ..validation.scoring import REL_FLOOR
from ..validation.stream import StreamingTwin

RECENT_S = 30.0         # s of bench time: the window of "J over the last 30 s" and of a flag
REFINE_EVERY_S = 20.0   # s of bench time between two secant steps of the tracker's best candidate
FLAG_RATIO = 1.5        # a flag: the exact twin's error over the last RECENT_S beyond 1.5 bands ...
FLAG_SETTLE_S = 60.0    # ... from this bench time on (the initial state's own error settles over the first
                        # minute: 1.3-1.5 bands of TOT on a clean hot start until then, 0.7 over the run)
SILENT_S = 2.0          # s of bench time: a topic this far behind the bench's newest sample is silent
FIRST_WAIT_S = 60.0     # s (wall): how long the shadow waits for the bench's first reading
NODE_NAME = "shadow"
QOS_DEPTH = 1000


class _Residual:
    """One signal's residual as compare judges it, over the run and the last ``RECENT_S``:
    mean |error| over mean band, both relative to the reading (floored at ``REL_FLOOR`` of
    the largest reading so far, as compare floors it), so 1 is the edge of the band."""

    def __init__(self, n_recent: int) -> None:
        self.recent: deque = deque(maxlen=n_recent)
        self.err = self.band = 0.0               # sums over the run
        self.r_err = self.r_band = 0.0           # sums over the window
        self.n = 0
        self.peak = 0.0
        self.flagged_at: float | None = None

    def add(self, diff: float, meas: float, band: float) -> None:
        self.peak = max(self.peak, abs(meas))
        den = max(abs(meas), REL_FLOOR * self.peak, 1e-12)
        e, b = abs(diff) / den, band / den
        if len(self.recent) == self.recent.maxlen:
            oe, ob = self.recent[0]
            self.r_err -= oe
            self.r_band -= ob
        self.recent.append((e, b))
        self.r_err += e
        self.r_band += b
        self.err += e
        self.band += b
        self.n += 1

    def j(self) -> float:
        return self.err / self.band if self.band > 0 else 0.0

    def j_recent(self) -> float:
        return self.r_err / self.r_band if self.r_band > 0 else 0.0


class Shadow:
    """The shadow twin's ROS side (module docstring): subscriptions, publishers, the loop."""

    def __init__(self, cfg, bench: str, twin_ns: str | None = None, *, closed_loop: bool = False,
                 domain_id: int = 0, idle_s: float = 5.0) -> None:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        from ..diagnosis.tracker import HealthTracker, library
        from .runtime import LocalNode
        self.cfg, self.c = cfg, load_contract()
        self.bench, self.twin_ns = bench.rstrip("/"), (twin_ns or f"{bench.rstrip('/')}/twin").rstrip("/")
        self.idle_s = idle_s
        cands, bank = library(cfg)
        self.exact = StreamingTwin(cfg, closed_loop=closed_loop, source=f"live bench {self.bench}", bank=bank)
        self.tracker = HealthTracker(cfg, cands, settle_s=FLAG_SETTLE_S)
        self._next_refine = FLAG_SETTLE_S
        self.live = StreamingTwin(cfg, closed_loop=closed_loop, source=f"live bench {self.bench}", lookahead_s=0.0)
        self.local = LocalNode(NODE_NAME, domain_id)
        node = self.local.node
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
        self.last_msg: float | None = None
        self.topic_k: dict[str, int] = {}      # topic -> the bench's newest sample when it last spoke
        self.silent: set[str] = set()
        self.silences: list[dict] = []        # {topic, t_start_s, t_end_s} (t_end_s None: still silent)
        self.subs = []
        self._subscribe(node, qos)
        self._publishers(node, qos)
        fs = float(cfg["sensors.sample_rate_hz"])
        outputs = [n for n, s in self.c.signals.items() if s.role == "output"]
        self.res = {n: _Residual(int(round(RECENT_S * fs))) for n in outputs}          # live: the statuses
        self.res_exact = {n: _Residual(int(round(RECENT_S * fs))) for n in outputs}    # exact: the flags
        self.flags: list[dict] = []
        self.latency_ms: list[float] = []
        self._arrived: dict[int, float] = {}     # sample -> wall time its first reading arrived

    # --- wiring ---------------------------------------------------------------------------
    def _subscribe(self, node, qos) -> None:
        from ..units import c_to_k
        from .messages import decode, msg_class
        for name, sig in self.c.signals.items():
            topic = self.c.in_namespace(sig.topic, self.bench)

            def on(m, name=name, sig=sig, topic=topic):
                v, stamp = decode(m, sig.field)
                self._note(topic, stamp)
                for st in (self.exact, self.live):
                    st.put(name, sig.to_si(float(v)), stamp)
            self.subs.append(node.create_subscription(msg_class(sig.msg_type), topic, on, qos))
        for key, top in self.c.commands.items():
            topic = self.c.in_namespace(top.topic, self.bench)

            def on_cmd(m, key=key, top=top, topic=topic):
                v, stamp = decode(m, top.field)
                v = c_to_k(float(v)) if key == "tot_ref" else float(v)
                self._note(topic, stamp)
                for st in (self.exact, self.live):
                    st.put_command(key, v, stamp)
            self.subs.append(node.create_subscription(msg_class(top.msg_type), topic, on_cmd, qos))

    def _publishers(self, node, qos) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        from .messages import Encoder, msg_class
        self.pubs = {}
        for name, sig in self.c.signals.items():
            self.pubs[name] = (node.create_publisher(msg_class(sig.msg_type), self.c.in_namespace(sig.topic, self.twin_ns),
                                                     qos), Encoder(sig.msg_type, sig.field), sig)
        self.diag = node.create_publisher(DiagnosticArray, self.c.internal["diagnostics"].topic, 50)

    def _note(self, topic: str, stamp) -> None:
        now = time.monotonic()
        self.last_msg = now
        st = self.live
        k_now = st.newest if stamp is None else max(st.newest, st.sample_of(stamp))
        self.topic_k[topic] = k_now
        if topic in self.silent:               # back: the twin goes on from its own state (bumpless)
            self.silent.discard(topic)
            for sl in self.silences:
                if sl["topic"] == topic and sl["t_end_s"] is None:
                    sl["t_end_s"] = round(k_now / st.fs, 2)
        if st.plant is None:            # before the initial state: samples wait for it by design
            return
        k = st.newest if stamp is None else st.sample_of(stamp)
        self._arrived.setdefault(max(k, 0), now)

    # --- the loop ---------------------------------------------------------------------------
    def step(self, final: bool = False) -> None:
        """Step both twins over what became final (``final``: the run has ended, all of it);
        publish the live twin's samples, flag on the exact twin's."""
        a, b = self.live.advance(final)
        if b > a:
            self._publish_live(a, b)
        a, b = self.exact.advance(final)
        if b > a:
            self._flag(a, b)

    def _ratios(self, st: StreamingTwin, twin: dict, a: int, b: int, res: dict) -> None:
        """|twin - bench| / band of every sample of [a, b) into the residual windows ``res``."""
        rec = st.record(a, b)
        for name, r in res.items():
            meas = rec.signals[name]
            band = self.c.signals[name].accuracy(self.cfg, np.where(np.isfinite(meas), meas, twin[name]))
            sig = self.c.signals[name]
            mw, tw, bw = sig.from_si(meas), sig.from_si(twin[name]), band
            for i in range(b - a):
                if np.isfinite(mw[i]):
                    r.add(float(tw[i] - mw[i]), float(mw[i]), float(bw[i]))

    def _flag(self, a: int, b: int) -> None:
        """The exact twin's samples [a, b): a signal whose error over the last RECENT_S leaves
        its band is flagged once (named by the tracker's best explanation when it has one);
        the tracker takes the samples and flags the effect it names."""
        st = self.exact
        twin = st.twin_readings(a, b)
        self._ratios(st, twin, a, b, self.res_exact)
        rec = st.record(a, b)
        named = self.tracker.update(np.arange(a, b) / st.fs, {n: rec.signals[n] for n in self.tracker.outputs},
                                    twin, st.bank_readings())
        t = (b - 1) / st.fs
        if t >= self._next_refine:
            self._refine()
            self._next_refine = t + REFINE_EVERY_S
        best = self.tracker.named["name"] if self.tracker.named else None
        for name, r in self.res_exact.items():
            if r.flagged_at is None and t >= FLAG_SETTLE_S and r.n >= r.recent.maxlen and r.j_recent() > FLAG_RATIO:
                r.flagged_at = t
                self.flags.append({"t_s": round(r.flagged_at, 2), "name": best, "kind": "residual", "signal": name})
        if named is not None:
            self.flags.append({k: named[k] for k in ("t_s", "name", "kind", "signal")})

    def _refine(self) -> None:
        """A secant step of the tracker's best candidate over the history so far."""
        from ..model.sensors import SensorEmulator
        st = self.exact
        if not st.done:
            return
        rec = st.record(0, st.done)
        lag = SensorEmulator(self.cfg, noise=False)
        twin = {n: lag.lag_batch(n, st.y.a[:st.done, self.c.signals[n].column]) for n in self.tracker.outputs}
        self.tracker.refine(st, {n: rec.signals[n] for n in self.tracker.outputs}, twin)

    def _publish_live(self, a: int, b: int) -> None:
        st = self.live
        twin = st.twin_readings(a, b)
        for name, (pub, enc, sig) in self.pubs.items():
            for i in range(b - a):
                pub.publish(enc.fill(float(sig.from_si(twin[name][i])), st.t0_ns + (a + i) * st.ts_ns))
        self._ratios(st, twin, a, b, self.res)
        self._publish_status(b)

    def _publish_status(self, b: int) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from .messages import twin_id
        hw = twin_id(self.twin_ns)
        arr = DiagnosticArray()
        arr.header.stamp = self.local.node.get_clock().now().to_msg()
        for name, r in self.res.items():
            st = DiagnosticStatus(name=f"mgt_twin/shadow/{name}", hardware_id=hw)
            out = r.j_recent() > 1.0
            st.level = DiagnosticStatus.WARN if out else DiagnosticStatus.OK
            st.message = (f"outside its band over the last {RECENT_S:g} s" if out else "within its band")
            st.values = [KeyValue(key="j", value=f"{r.j():.4f}"), KeyValue(key="j_recent", value=f"{r.j_recent():.4f}")]
            arr.status.append(st)
        js = [r.j() for r in self.res.values() if r.n]
        jr = [r.j_recent() for r in self.res.values() if r.n]
        summ = DiagnosticStatus(name="mgt_twin/shadow", hardware_id=hw)
        silent = sorted(self.silent)
        summ.level = DiagnosticStatus.WARN if silent or self.flags else DiagnosticStatus.OK
        summ.message = ("bench topic silent: " + ", ".join(silent) if silent else
                        f"{len(self.flags)} signal(s) flagged" if self.flags else "following the bench")
        s = self.live.samples()
        vals = {"J": f"{np.mean(js) if js else 0.0:.4f}", "J_recent": f"{np.mean(jr) if jr else 0.0:.4f}",
                "signals_within": str(sum(1 for r in self.res.values() if r.n and r.j() <= 1.0)),
                "sample": str(b - 1), "bench": self.bench, **{f"samples_{k}": str(v) for k, v in s.items()}}
        summ.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr.status.append(summ)
        trk = DiagnosticStatus(name="mgt_twin/shadow/tracker", hardware_id=hw)
        named = self.tracker.named
        trk.level = DiagnosticStatus.WARN if named else DiagnosticStatus.OK
        trk.message = (f"{named['name']} since t = {named['t_s']:g} s" if named else "no effect named")
        trk.values = [KeyValue(key=str(i + 1), value=f"{e['name']} {e['parameter']}={e['value']:.4g} "
                               f"+- {e['sd']:.2g} (explains {100 * e['explained']:.0f} %)")
                      for i, e in enumerate(self.tracker.estimates()[:3])]
        arr.status.append(trk)
        self.diag.publish(arr)
        now = time.monotonic()
        for k in [k for k in self._arrived if k < b]:
            self.latency_ms.append(1e3 * (now - self._arrived.pop(k)))

    def _check_silent(self) -> None:
        """A topic ``SILENT_S`` of bench time behind the bench's newest sample is silent
        (reported in the summary status and in ``silences``); the whole bench quiet is the
        idle rule's."""
        st = self.live
        lag = int(round(SILENT_S * st.fs))
        for topic, k in self.topic_k.items():
            if topic not in self.silent and st.newest - k >= lag:
                self.silent.add(topic)
                self.silences.append({"topic": topic, "t_start_s": round((k + 1) / st.fs, 2), "t_end_s": None})

    def run(self, stop=None, first_wait_s: float = FIRST_WAIT_S) -> None:
        """Follow the bench until it has been silent for ``idle_s`` (or ``stop`` fills)."""
        from ..errors import UserError
        stop = stop if stop is not None else []
        t_start = time.monotonic()
        next_step = 0.0
        while not stop:
            self.local.ex.spin_once(timeout_sec=0.01)
            now = time.monotonic()
            if self.last_msg is None:
                if now - t_start > first_wait_s:
                    raise UserError("--bench", self.bench, f"a bench publishing on {self.bench}/measured/* "
                                    f"(nothing in {first_wait_s:g} s)")
                continue
            if now >= next_step:
                self.step()
                self._check_silent()
                next_step = now + 0.02
            if now - self.last_msg > self.idle_s:
                break

    def finish(self, out: str | Path | None = None, overwrite: bool = False) -> dict:
        """Finish both twins, write the result bag, the summary (``mgt-twin shadow --json``)."""
        self.step(final=True)
        res = self.exact.summary()
        if out is not None:
            self._write(out, overwrite)
        lat = np.array(self.latency_ms) if self.latency_ms else np.zeros(1)
        live = self.live.summary()
        est = self.tracker.estimates()
        return {"signals": res["signals"], "samples": self.exact.samples(), "flags": self.flags,
                "silences": self.silences,
                "tracker": {"named": _plain(self.tracker.named), "estimates": [_plain(e) for e in est[:5]]},
                "overall": {**res["overall"], "bench": self.bench, "twin_namespace": self.twin_ns,
                            "result_bag": str(out) if out is not None else None,
                            "live_mean_rel_error_pct": {n: e["mean_rel_error_pct"] for n, e in live["signals"].items()},
                            "status_latency_ms": {"median": round(float(np.median(lat)), 2),
                                                  "p99": round(float(np.percentile(lat, 99)), 2),
                                                  "samples": len(self.latency_ms)}}}

    def _write(self, out, overwrite: bool) -> None:
        from ..io.bag import write_bag
        st = self.exact
        rec = st.record(0, st.done)
        from ..model.sensors import SensorEmulator
        lag = SensorEmulator(self.cfg, noise=False)
        twin = {n: lag.lag_batch(n, st.y.a[:st.done, s.column]) for n, s in self.c.signals.items()} if st.done else {}
        measured = {n: v for n, v in rec.signals.items() if rec.mask[n].any()}
        write_bag(out, self.cfg, measured, rec.commands, start_ns=int(st.t0_ns or 0), overwrite=overwrite,
                  omit_nan=True, twin_si=twin,
                  metadata={"shadow": {"bench": self.bench, "samples": st.samples()}})

    def close(self) -> None:
        self.local.close()


def _plain(d: dict | None) -> dict | None:
    """JSON-ready (numpy scalars to floats)."""
    if d is None:
        return None
    return {k: v.item() if isinstance(v, np.generic) else v for k, v in d.items()}
