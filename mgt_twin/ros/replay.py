"""Live comparison: replay a bench bag through the running ROS graph and score the twin.

``replay(bag, rate=10.0, ...)`` -- ``mgt-twin replay BAG [--rate R] [--out DIR] [--duration S]``:

1. reads the bag and builds the twin's inputs exactly as :func:`mgt_twin.validation.compare.compare`
   does (:func:`~mgt_twin.validation.compare.twin_inputs`: N_ref, the measured fuel flow in
   open loop, the measured compressor inlet temperature and pressure, each smoothed as
   there) and the same initial state (:func:`~mgt_twin.validation.compare.initial_plant`,
   a hot or steady start at the bag's first samples);
2. writes them as a scenario file (initial state + one profile point per 10 Hz sample:
   ``n_ref_frac``, ``fuel_frac``, ``t_in_k``, ``p_in_pa``, ``tot_ref_frac``; fuel open
   loop).  The nodes take their set points and the plant its inlet boundary from that
   table at each step's own stamp, so the inputs reach every step on time however fast
   or slow the graph runs -- no race between a command topic and the plant's step;
3. starts the four nodes as processes (:class:`mgt_twin.ros.launcher.Launch`) on ``/clock``
   at ``rate`` x real time (the paced clock node: a ceiling, every step runs on the
   answers to its own head), sensor noise off, plus the residual monitor node
   (:mod:`mgt_twin.ros.nodes.residual_monitor_node`), all in a leased ROS_DOMAIN_ID;
4. the driver (this process) records every truth/<name> sample of the twin, and on each
   sample's head (true TOT) publishes the bag's readings of that sample on
   ``replay/measured/<name>`` for the monitor, which publishes each signal's OK / WARN /
   ERROR on /diagnostics while the replay runs; the driver keeps the last status and
   the worst level of each signal;
5. writes the twin's true outputs into a result bag (``out``, same contract, the bag's
   commands, every sample), and scores them like ``compare`` (the same thermocouple lag,
   Eq. 22 errors, bands and failing windows) into the same JSON, with
   ``overall["replay"]`` (rate, wall time, samples recorded, result bag, live
   diagnostics).

``duration`` (s) replays only the bag's first ``duration`` seconds (:func:`head`);
``compare(head(read_bag(bag), duration))`` scores the same span.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from ..errors import UserError
from ..io.bag import MIN_SAMPLES, BenchRecord, read_bag, write_bag
from ..model.config import EngineConfig, load_config
from ..model.contract import load_contract
from ..model.layout import NY, U, Y
from ..validation.compare import initial_plant, twin_inputs
from ..validation.scoring import json_safe, score_signal, summarise

WAIT_PER_SIM_S = 2.0      # give up when the graph is slower than 1 simulated s per this many wall s ...
WAIT_BASE_S = 90.0        # ... plus start-up


def head(rec: BenchRecord, duration_s: float | None) -> BenchRecord:
    """The first ``duration_s`` seconds of a record (all of it for None)."""
    if duration_s is None or duration_s >= rec.time[-1]:
        return rec
    if duration_s <= 0:
        raise UserError("--duration", str(duration_s), "a duration > 0 s", duration_s)
    n = int(np.searchsorted(rec.time, duration_s + 1e-9))
    if n < MIN_SAMPLES:
        fs = 1.0 / float(np.median(np.diff(rec.time))) if rec.n > 1 else 10.0
        raise UserError("--duration", "value", f"at least {MIN_SAMPLES} samples of the bag "
                        f"({MIN_SAMPLES / fs:g} s at {fs:g} Hz)", duration_s)
    return BenchRecord(rec.source, rec.time[:n].copy(), {k: v[:n].copy() for k, v in rec.signals.items()},
                       {k: v[:n].copy() for k, v in rec.mask.items()},
                       {k: v[:n].copy() for k, v in rec.commands.items()},
                       [g for g in rec.gaps if g.get("t_start", 0.0) <= rec.time[n - 1]], dict(rec.metadata),
                       rec.start_ns, resampling=dict(rec.resampling), integrity=dict(rec.integrity),
                       missing=list(rec.missing))


def scenario_doc(rec: BenchRecord, cfg: EngineConfig) -> tuple[dict, dict, np.ndarray, np.ndarray]:
    """The scenario that gives the live graph compare's inputs and initial state.

    Returns (scenario dict, initial-state info, input table u, valid-input mask)."""
    u, in_ok = twin_inputs(rec, cfg)
    _, info = initial_plant(rec, cfg, u)
    t = [float(x) for x in np.round(rec.time, 6)]
    design, nominal = cfg["design.speed_rpm"], cfg["fuel_controller.fuel_nominal_kg_s"]
    tot_design = cfg["fuel_controller.tot_ref_design_k"]

    def prof(col, scale=1.0):
        return [[ti, float(v) / scale] for ti, v in zip(t, u[:, col], strict=False)]
    profiles = {"n_ref_frac": prof(U.N_REF_RPM, design), "fuel_frac": prof(U.M_F_OPEN, nominal),
                "t_in_k": prof(U.T_IN), "p_in_pa": prof(U.P_IN), "tot_ref_frac": prof(U.TOT_REF, tot_design)}
    if info["kind"] == "steady":
        # the steady start solves at the measured TOT (the scenario reads it from u[0]'s TOT_REF);
        # open loop, TOT_REF drives nothing else
        initial = {"kind": "steady", "speed_frac": info["speed_rpm"] / design}
        profiles["tot_ref_frac"] = [[0.0, info["tot_k"] / tot_design]]
    else:
        initial = {"kind": "hot", "speed_frac": info["speed_rpm"] / design, "fuel_frac": info["fuel_kg_s"] / nominal,
                   "recuperator_wall_k": float(info["recuperator_wall_k"])}
    doc = {"name": "replay", "description": f"replay of {rec.source}", "duration_s": float(rec.time[-1]),
           "fuel_mode": "open_loop", "initial": initial, "profiles": profiles}
    return doc, info, u, in_ok


def score(rec: BenchRecord, cfg: EngineConfig, y: np.ndarray, u: np.ndarray, in_ok: np.ndarray, info: dict,
          status: int = 0) -> dict:
    """Score twin outputs ``y`` (n, NY, true values) against ``rec`` -- the JSON of ``compare``
    (open loop, no effects), computed the same way (the same helpers and constants)."""
    from ..model.sensors import SensorEmulator
    con = load_contract()
    lag = SensorEmulator(cfg, noise=False)
    t = rec.time
    signals: dict[str, dict] = {}
    for name, sig in con.signals.items():
        if sig.role != "output":
            continue
        meas_si = rec.signals[name]
        twin_si = lag.lag_batch(name, y[:, sig.column])
        ok = rec.mask[name] & in_ok & np.isfinite(meas_si)
        entry, _ = score_signal(sig, cfg, meas_si, twin_si, ok, t)
        signals[name] = entry
    overall = {
        "bag": str(rec.source), **summarise(signals, rec, in_ok),
        "gaps": rec.gaps, "effects": [], "fuel": "measured (open loop)",
        "initial_state": json_safe(info), "bag_metadata": rec.metadata, "twin_status_bits": int(status),
    }
    return {"signals": signals, "overall": overall}


class _Driver:
    """In-process rclpy node: records the twin's truth, feeds the monitor the bag's readings."""

    def __init__(self, dom: int, rec: BenchRecord, cfg: EngineConfig):
        from diagnostic_msgs.msg import DiagnosticArray

        from .messages import Encoder, loop_qos, msg_class
        from .nodes.residual_monitor_node import SUMMARY, bench_topic
        from .runtime import LocalNode
        self.c = c = load_contract()
        self.rec = rec
        dt = cfg["simulation.dt_s"]                                  # plant step: stamps are k dt
        self.step_ns = int(round(dt * 1e9))
        self.sps = int(round(1.0 / (cfg["sensors.sample_rate_hz"] * dt)))   # steps per 10 Hz sample
        self.local = LocalNode("replay_driver", dom)
        self.node, self.ex = self.local.node, self.local.ex
        self.truth: dict[str, dict[int, float]] = {n: {} for n in c.signals}
        self.tot_name = next(n for n, s in c.signals.items() if s.column == Y.T5)
        self.sent = -1
        self.diag: dict[str, dict] = {}
        self.plant_diag: dict = {}
        self.live_j: list[list[float]] = []    # [t_s, J, J_recent, signals_within] per summary
        self.summary_name = SUMMARY
        qos = loop_qos(latched=True)
        self.bench = {}
        for name, sig in c.signals.items():
            cls = msg_class(sig.msg_type)
            self.node.create_subscription(cls, c.truth_topic(name), lambda m, n=name: self._on_truth(n, m), qos)
            if sig.role == "output":
                self.bench[name] = (sig, self.node.create_publisher(cls, bench_topic(c, name), qos),
                                    Encoder(sig.msg_type, sig.field))
        self.node.create_subscription(DiagnosticArray, c.internal["diagnostics"].topic, self._on_diag, 100)

    def _on_truth(self, name, msg):
        from .messages import decode
        sig = self.c.signals[name]
        v, stamp = decode(msg, sig.field)
        store = self.truth[name]
        if stamp is None:                     # no header: samples in order, each once
            j = len(store)
        else:
            k = int(round(stamp / self.step_ns))
            if k % self.sps:
                return                        # 100 Hz speed between the sample instants
            j = k // self.sps
        store[j] = sig.to_si(float(v))
        if name == self.tot_name and j > self.sent and j < self.rec.n:
            self.sent = j                     # head of sample j: the bag's readings of sample j
            ns = j * self.sps * self.step_ns
            for bname, (bsig, pub, enc) in self.bench.items():
                x = self.rec.signals[bname][j]
                pub.publish(enc.fill(bsig.from_si(float(x)) if math.isfinite(x) else math.nan, ns))

    def _on_diag(self, arr):
        for st in arr.status:
            vals = {kv.key: kv.value for kv in st.values}
            lvl = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
            if st.name.startswith("mgt_twin/residual/"):
                name = st.name.rsplit("/", 1)[1]
                d = self.diag.setdefault(name, {"updates": 0, "worst": "OK"})
                d.update(level=("OK", "WARN", "ERROR", "STALE")[lvl], message=st.message,
                         samples=int(vals.get("samples", 0)), updates=d["updates"] + 1,
                         error_bands=float(vals.get("error_bands", "nan")))
                d["worst"] = vals.get("worst", d["worst"])
            elif st.name == self.summary_name:
                row = [float(vals.get(k, "nan")) for k in ("t_s", "J", "J_recent", "signals_within")]
                if math.isfinite(row[0]) and (not self.live_j or row[0] > self.live_j[-1][0]):
                    self.live_j.append(row)
            elif st.name == "mgt_twin/plant":
                self.plant_diag = vals

    def complete(self) -> bool:
        n = self.rec.n
        return all(len(d) >= n for d in self.truth.values())

    def spin(self, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)

    def close(self):
        self.local.close()


def replay(bag, rate: float = 10.0, cfg: EngineConfig | None = None, out=None, duration: float | None = None,
           timeout_s: float | None = None, overwrite: bool = False) -> dict:
    """Replay ``bag`` (path or :class:`BenchRecord`) through the live graph at ``rate`` x real
    time; the JSON of :func:`~mgt_twin.validation.compare.compare` plus ``overall["replay"]``."""
    from .domain import DomainLease, ros_env
    from .launcher import Launch, _child_setup
    cfg = cfg if cfg is not None else load_config()
    rec = bag if isinstance(bag, BenchRecord) else read_bag(bag, cfg)
    rec = head(rec, duration)
    if not rate > 0:
        raise UserError("--rate", str(rate), "a rate > 0 (simulated s per wall s)", rate)
    doc, info, u, in_ok = scenario_doc(rec, cfg)
    tmp = tempfile.TemporaryDirectory(prefix="mgt_twin_replay_")
    lease = DomainLease()
    graph = mon = drv = None
    try:
        sc_path = Path(tmp.name) / "replay_scenario.yaml"
        sc_path.write_text(yaml.safe_dump(doc, default_flow_style=None, sort_keys=False))
        dom = lease.domain_id
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL} \
            if not os.environ.get("MGT_TWIN_REPLAY_LOG") else {}
        drv = _Driver(dom, rec, cfg)
        mon = subprocess.Popen([sys.executable, "-m", "mgt_twin.ros.nodes.residual_monitor_node", "--ros-args",
                                "-p", f"engine_config:={cfg.path}"], env=ros_env(dom),
                               preexec_fn=_child_setup(os.getpid(), 0), **quiet)   # dies with the replay
        graph = Launch(config=cfg.path, domain_id=dom, scenario=str(sc_path), noise=False,
                       duration_s=float(rec.time[-1]), wait_subscribers=2, clock_rate=rate,
                       popen_kwargs=quiet).start()
        t0 = time.monotonic()
        limit = timeout_s or WAIT_BASE_S + WAIT_PER_SIM_S * float(rec.time[-1]) * max(1.0, 10.0 / rate)
        while not drv.complete():
            drv.spin(0.1)
            dead = graph.poll() or ((NODE_MON, mon.returncode) if mon.poll() is not None else None)
            if dead:
                raise RuntimeError(f"replay: node {dead[0]} exited with code {dead[1]}")
            if time.monotonic() - t0 > limit:
                got = min(len(d) for d in drv.truth.values())
                raise RuntimeError(f"replay: {got} of {rec.n} samples after {limit:.0f} s wall "
                                   f"(plant diagnostics: {drv.plant_diag})")
        wall = time.monotonic() - t0
        drv.spin(0.5)                          # the monitor's last statuses
    finally:
        if graph is not None:
            graph.stop()
        if mon is not None:
            if mon.poll() is None:
                mon.send_signal(2)
            try:
                mon.wait(timeout=10)
            except subprocess.TimeoutExpired:
                mon.kill()
                mon.wait()
        if drv is not None:
            drv.close()
        lease.close()
        tmp.cleanup()
    con = load_contract()
    n = rec.n
    y = np.full((n, NY), np.nan)
    counts = {}
    for name, sig in con.signals.items():
        d = drv.truth[name]
        counts[name] = sum(1 for j in d if j < n)
        y[:, sig.column] = [d.get(j, np.nan) for j in range(n)]
    res = score(rec, cfg, y, u, in_ok, info, status=int(drv.plant_diag.get("status_bits", 0) or 0))
    rep = {"rate": float(rate), "wall_s": round(wall, 3), "samples_recorded": counts,
           "all_samples": bool(all(c == n for c in counts.values())),
           "late_commands": int(drv.plant_diag.get("late_commands", 0) or 0), "diagnostics": drv.diag,
           "live_J": _thin(drv.live_j, LIVE_J_EVERY_S),
           "inputs": "scenario table at each step's stamp (compare's twin_inputs), sensor noise off, /clock paced"}
    if out:
        measured = {name: y[:, sig.column] for name, sig in con.signals.items()}
        cmds = {"n_ref_rpm": rec.commands["n_ref_rpm"], "tot_ref_k": rec.commands["tot_ref_k"],
                "fuel_closed_loop": np.zeros(n), "fuel_open_loop_kg_s": u[:, U.M_F_OPEN]}
        meta = {"replay_of": str(rec.source), "values": "twin true outputs (no sensor lag, no noise)",
                "rate": float(rate), "duration_s": float(rec.time[-1])}
        rep["result_bag"] = str(write_bag(out, cfg, measured, cmds, start_ns=rec.start_ns, metadata=meta,
                                                 overwrite=overwrite))
    res["overall"]["replay"] = rep
    return res


NODE_MON = "residual_monitor_node"
LIVE_J_EVERY_S = 5.0      # the replay JSON keeps the monitor's summary once per this many simulated s


def _thin(rows: list[list[float]], every_s: float) -> list[dict]:
    """The monitor's summary history, one row per ``every_s`` (and the last)."""
    out, t_next = [], -math.inf
    for i, (t, j, jr, w) in enumerate(rows):
        if t >= t_next - 1e-9 or i == len(rows) - 1:
            out.append({"t_s": t, "J": j, "J_recent": jr, "signals_within": int(w) if math.isfinite(w) else None})
            t_next = t + every_s
    return out
