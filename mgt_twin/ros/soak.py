"""The soak of the live graph: ``mgt-twin bench --soak STEPS``.

The four nodes run in lockstep (``mgt_twin.ros.launcher``, a ROS_DOMAIN_ID of their own,
sensor noise on, steady start at ``SPEED_FRAC``) for STEPS plant steps -- the default
1,000,000 is 2.8 hours simulated at 10 ms -- while a control desk (the probe) moves the
speed set point between two values every ``DESK_PERIOD_S`` (wall), so the loops keep
working.  What a long run breaks, it measures:

``samples``
    Every measured topic (the sensor node's output, 10 Hz of simulated time): samples the
    probe received against the sample instants from step 0 to the plant's last step
    (``lost``); on a stamped type also repeated stamps (``duplicates``), stamps going
    back (``out_of_order``) and the first sample's time (0 when none was missed at the
    start: the probe reads the topics transient local, as the sensor node offers them).  The
    100 Hz loop itself cannot lose a sample without the plant noticing -- in lockstep each
    step waits for the IRB's answer to it and, at a sample, the fuel controller's (an
    answer awaited too long is an ERROR and a lost pairing) -- so for it the plant's own
    counts are reported (``loop``: commands received, pairings, stale answers dropped).
``rss_mb``
    Resident memory of each node process (``psutil``) at 10 % and at 100 % of the run,
    and the growth between them (the goal: <= 5 %).
``step_latency``
    The wall time between consecutive plant steps in the first and the last tenth of the
    run: p50, p99 and max (ms), from the plant's own histogram
    (:mod:`mgt_twin.ros.step_latency`, one bin = 12 % wide), and the steps slower than
    real time (more than one simulated step of wall time, the lockstep counterpart of a
    late tick); ``p99_ratio`` = last tenth / first tenth (the goal: <= 1.2).
``errors``
    Every ERROR the plant reported on /diagnostics during the run (none expected).

The machine is shared: quote the figures with its load (``load_average_1min``).
"""
from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import time

from .runtime import EXECUTOR_ENV

SPEED_FRAC = 0.8
DESK_SPEEDS = (0.8, 0.9)        # set points the desk alternates between, of the design speed
DESK_PERIOD_S = 20.0            # wall s between two set-point changes
START_TIMEOUT_S = 240.0
SNAPSHOTS = (0.1, 0.9)          # fractions of the run: the first tenth ends, the last begins
START_STEPS = 10                # steps of the start handshake, left out of the first tenth
TAIL_WAIT_S = 5.0               # wall s after the plant's last step for the last samples to arrive


class _Probe:
    """The soak's observer and control desk, in a context of its own."""

    def __init__(self, domain_id: int):
        from diagnostic_msgs.msg import DiagnosticArray

        from ..model.contract import load_contract
        from .messages import decode, loop_qos, msg_class
        from .runtime import LocalNode
        self.local = LocalNode("mgt_twin_soak_probe", domain_id)
        node = self.local.node
        c = load_contract()
        self.diag: dict | None = None
        self.errors: list[str] = []
        self.stamps: dict[str, dict] = {}
        node.create_subscription(DiagnosticArray, c.internal["diagnostics"].topic, self._on_diag, 100)
        # transient local, as the sensor node offers: the samples published before the
        # match (the plant starts as soon as its loop is matched) come as history
        qos = loop_qos(latched=True)
        for sig in c.signals.values():
            rec = self.stamps.setdefault(sig.topic, {"n": 0, "first": None, "last": None, "dup": 0, "back": 0})
            node.create_subscription(msg_class(sig.msg_type), sig.topic,
                                     lambda m, rec=rec, f=sig.field: self._on_sample(rec, decode(m, f)[1]), qos)
        nref = c.commands["n_ref"]
        self.nref_pub = node.create_publisher(msg_class(nref.msg_type), nref.topic, 10)
        self.nref_cls = msg_class(nref.msg_type)

    @staticmethod
    def _on_sample(rec: dict, stamp: int | None) -> None:
        rec["n"] += 1
        if rec["last"] is not None and stamp is not None:
            if stamp == rec["last"]:
                rec["dup"] += 1
            elif stamp < rec["last"]:
                rec["back"] += 1
        if rec["first"] is None:
            rec["first"] = stamp
        if stamp is not None and (rec["last"] is None or stamp > rec["last"]):
            rec["last"] = stamp

    def _on_diag(self, arr) -> None:
        for st in arr.status:
            if st.name != "mgt_twin/plant":
                continue
            d = {kv.key: kv.value for kv in st.values}
            level = st.level if isinstance(st.level, int) else ord(st.level)
            d["_level"], d["_message"] = level, st.message
            if level >= 2 and d.get("started") == "true" and (not self.errors or self.errors[-1] != st.message):
                self.errors.append(st.message)
            self.diag = d

    def desk(self, rpm: float) -> None:
        self.nref_pub.publish(self.nref_cls(data=float(rpm)))

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.local.ex.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        self.local.close()


class SoakFailed(RuntimeError):
    """The graph did not come up, a node exited or the run stalled: one line, with the log."""


def _rss_mb(pids: dict[str, int]) -> dict[str, float | None]:
    import psutil
    out = {}
    for name, pid in pids.items():
        try:
            out[name] = round(psutil.Process(pid).memory_info().rss / 2 ** 20, 2)
        except psutil.Error:
            out[name] = None
    return out


def soak(steps: int = 1_000_000, progress=None) -> dict:
    """Run the soak (see the module docstring); ``progress(text)`` gets a line now and then."""
    from ..model.config import load_config
    from . import step_latency as sl
    from .domain import DomainLease
    from .launcher import Launch
    cfg = load_config()
    dt = cfg["simulation.dt_s"]
    sps = int(round(1.0 / (cfg["sensors.sample_rate_hz"] * dt)))
    design_rpm = cfg["design.speed_rpm"]
    log = tempfile.NamedTemporaryFile("w+", prefix="mgt_twin_soak_", suffix=".log", delete=False)
    with DomainLease() as dom:
        probe = _Probe(dom)
        la = Launch(domain_id=dom, lockstep=True, noise=True, initial_speed_frac=SPEED_FRAC, duration_s=steps * dt,
                    popen_kwargs=dict(stdout=log, stderr=subprocess.STDOUT))
        t_launch = time.monotonic()
        la.start()
        try:
            res = _watch(probe, la, steps, dt, sps, design_rpm, sl, progress)
        except (RuntimeError, TimeoutError) as exc:
            raise SoakFailed(f"{exc} (the nodes' output: {log.name})") from None
        finally:
            la.stop(signal.SIGINT)
            probe.close()
    res["startup_s"] = round(res.pop("_t_start") - t_launch, 2)
    log.close()
    if res["soak_errors"]:
        res["log"] = log.name             # the nodes' output, kept for the ERRORs
    else:
        os.unlink(log.name)
        res["log"] = None
    return res


def _watch(probe, la, steps, dt, sps, design_rpm, sl, progress) -> dict:
    def step() -> int:
        return int(probe.diag["step"]) if probe.diag else -1

    def wait(cond, timeout, what):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if cond():
                return
            exited = la.poll()
            if exited is not None:
                raise RuntimeError(f"soak: {exited[0]} exited with code {exited[1]} while waiting for {what}")
            probe.spin(0.1)
            _desk()
        raise TimeoutError(f"soak: no {what} within {timeout:.0f} s (last plant diagnostics: {probe.diag})")

    desk = {"t": 0.0, "i": 0}

    def _desk():
        now = time.monotonic()
        if now - desk["t"] >= DESK_PERIOD_S:
            desk["i"] ^= 1
            desk["t"] = now
        probe.desk(DESK_SPEEDS[desk["i"]] * design_rpm)     # at the probe's rate, as a desk does

    wait(lambda: probe.diag is not None and probe.diag.get("started") == "true", START_TIMEOUT_S, "lockstep start")
    t_start = time.monotonic()
    # the first tenth starts after the start handshake (the first step waits for the
    # controllers' settle time, START_STEPS): from the first report past it
    wait(lambda: step() >= START_STEPS, 60.0, f"step {START_STEPS}")
    snaps = {"start": (step(), sl.decode(probe.diag.get("step_latency_hist", "")))}
    rss = {}
    for frac in SNAPSHOTS:
        # at the fraction, and past the last snapshot: the plant reports at 2 Hz (wall), so
        # on a short soak one report can be past two fractions; a window is never empty
        target = max(int(frac * steps), max(s[0] for s in snaps.values()) + 1)
        wait(lambda target=target: step() >= target, 60.0 + 20.0 * steps * dt, f"step {target}")
        snaps[frac] = (step(), sl.decode(probe.diag.get("step_latency_hist", "")))
        if frac == SNAPSHOTS[0]:
            rss["at_10pct"] = _rss_mb(la.pids())
        if progress:
            progress(f"soak: step {step()} of {steps} ({time.monotonic() - t_start:.0f} s)")
    wait(lambda: probe.diag.get("finished") == "true", 60.0 + 20.0 * steps * dt, "the end of the run")
    rss["at_100pct"] = _rss_mb(la.pids())
    wall = time.monotonic() - t_start
    final = dict(probe.diag)
    probe.spin(TAIL_WAIT_S)
    # the histogram counts head-to-head intervals: the last step publishes no head
    end = (int(final["step"]) - 1, sl.decode(final.get("step_latency_hist", "")))
    first = sl.summary(sl.window(snaps["start"][1], snaps[SNAPSHOTS[0]][1]), dt)
    last = sl.summary(sl.window(snaps[SNAPSHOTS[1]][1], end[1]), dt)
    first["from_step"], first["to_step"] = snaps["start"][0], snaps[SNAPSHOTS[0]][0]
    last["from_step"], last["to_step"] = snaps[SNAPSHOTS[1]][0], end[0]
    k_end = int(final["step"])
    samples = {}
    expected = (k_end - 1) // sps + 1           # the sample instants 0 .. the last one stepped
    for topic, rec in probe.stamps.items():
        first_ns = rec["first"]
        samples[topic] = {"received": rec["n"], "expected": expected, "lost": expected - (rec["n"] - rec["dup"]),
                          "duplicates": rec["dup"], "out_of_order": rec["back"],
                          # None: an unstamped type (std_msgs/Float64), counted only
                          "first_sample_s": None if first_ns is None else round(first_ns * 1e-9, 3)}
    growth = {n: (None if not rss["at_10pct"].get(n) or rss["at_100pct"].get(n) is None
                  else round(rss["at_100pct"][n] / rss["at_10pct"][n] - 1.0, 4)) for n in rss["at_10pct"]}
    ratio = (round(last["p99_ms"] / first["p99_ms"], 3) if first["p99_ms"] and last["p99_ms"] else None)
    return {"soak_steps": steps, "soak_steps_run": k_end, "soak_sim_seconds": round(k_end * dt, 1),
            "soak_wall_seconds": round(wall, 1), "soak_speedup": round(k_end * dt / wall, 3) if wall else None,
            "soak_samples": samples,
            "soak_samples_lost": sum(max(v["lost"], 0) for v in samples.values()),
            "soak_loop": {"generator_commands": int(final["generator_cmd_count"]),
                          "fuel_commands": int(final["fuel_cmd_count"]), "steps": k_end,
                          "irb_pairing": final.get("irb_pairing"), "fuel_pairing": final.get("fuel_pairing"),
                          "irb_stale_dropped": int(final.get("irb_stale_dropped", 0))},
            "soak_rss_mb": rss, "soak_rss_growth": growth,
            "soak_rss_growth_max": max((g for g in growth.values() if g is not None), default=None),
            "soak_step_latency": {"first_tenth": first, "last_tenth": last, "p99_ratio": ratio,
                                  "max_ms_whole_run": float(final.get("step_latency_max_ms", "nan"))},
            "soak_errors": list(probe.errors), "soak_executor": os.environ.get(EXECUTOR_ENV, "events"),
            "_t_start": t_start}
