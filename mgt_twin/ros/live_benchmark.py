"""Benchmarks of the live ROS 2 graph (``mgt-twin bench --json``, with ``live``).

:func:`bench_live` starts the four nodes as separate processes (``mgt_twin.ros.launcher``) on
a ROS_DOMAIN_ID of its own (:class:`mgt_twin.ros.domain.DomainLease`, localhost
discovery) twice and reads the plant's own counters from /diagnostics:

``live_late_tick_fraction``
    Free-running at wall time (steady start, sensor noise on): the share of the plant's
    100 Hz ticks, over a window of ``live_seconds`` after a warm-up, that started more
    than 2 ms (``late_tick_ms``) after their clock slot; slots the executor missed count
    as late.  The plant measures this itself (``ticks`` / ``late_ticks`` diagnostics
    values: each tick's start against its slot on the timer's clock), so the probe adds
    no load beyond one /diagnostics subscription.  Target < 1 %.
``lockstep_speedup``
    ``hot_start`` (first ``lockstep_seconds`` simulated seconds, noise off) in lockstep:
    simulated / wall seconds from the plant's first step to its last (process start-up
    and discovery excluded), as the plant reports it when ``duration_s`` is reached.
    Target >= 5, aim 10.
``shadow_status_latency_ms_median`` / ``_p99``
    ``mgt-twin shadow`` following ``mgt-twin play bags/hot_start_clean`` at real time (10 Hz,
    the first ``shadow_seconds``) while the free-running graph runs on the same host: wall
    time from a sample's first reading arriving at the shadow to its residual status being
    published on /diagnostics.  Target < 100 ms.

The machine is shared: run it on a quiet one, and read the figures as ratios.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time

START_TIMEOUT_S = 180.0


def _level(st) -> int:
    return st.level if isinstance(st.level, int) else ord(st.level)


class _Probe:
    """A node in its own context that keeps the latest plant diagnostics."""

    def __init__(self, domain_id: int):
        from diagnostic_msgs.msg import DiagnosticArray

        from ..model.contract import load_contract
        from .runtime import LocalNode
        self.local = LocalNode("mgt_twin_bench_probe", domain_id)
        self.node, self.ex = self.local.node, self.local.ex
        self.last: dict | None = None
        self.node.create_subscription(DiagnosticArray, load_contract().internal["diagnostics"].topic,
                                      self._on_diag, 50)

    def _on_diag(self, arr):
        for st in arr.status:
            if st.name == "mgt_twin/plant":
                d = {kv.key: kv.value for kv in st.values}
                d["_level"], d["_message"], d["_wall"] = _level(st), st.message, time.monotonic()
                self.last = d

    def wait(self, cond, timeout: float, what: str, launch) -> dict:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.last is not None and cond(self.last):
                return self.last
            exited = launch.poll()
            if exited is not None:
                raise RuntimeError(f"{exited[0]} exited with code {exited[1]} while waiting for {what}")
            self.ex.spin_once(timeout_sec=0.05)
        raise TimeoutError(f"no {what} within {timeout:.0f} s (last plant diagnostics: {self.last})")

    def close(self) -> None:
        self.local.close()


def _graph(domain_id: int, **kwargs):
    from .launcher import Launch
    return Launch(domain_id=domain_id, popen_kwargs=dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL),
                  **kwargs)


def _run(domain_id: int, fn, **kwargs):
    la = _graph(domain_id, **kwargs)
    probe = _Probe(domain_id)
    la.start()
    try:
        return fn(probe, la)
    finally:
        la.stop(signal.SIGINT)
        probe.close()


def live_late_ticks(domain_id: int, seconds: float = 20.0, warmup_s: float = 2.0) -> dict:
    """Free-running graph at wall time: late-tick share over ``seconds`` after ``warmup_s``."""

    def fn(probe, la):
        d0 = probe.wait(lambda d: d.get("started") == "true" and "ticks" in d, START_TIMEOUT_S,
                        "free-running start", la)
        t_start = float(d0["sim_time_s"])
        d0 = probe.wait(lambda d: float(d["sim_time_s"]) >= t_start + warmup_s, 60.0 + 3 * warmup_s, "warm-up", la)
        d1 = probe.wait(lambda d: d["_wall"] >= d0["_wall"] + seconds, 3 * seconds + 30.0, "the end of the window", la)
        ticks = int(d1["ticks"]) - int(d0["ticks"])
        late = int(d1["late_ticks"]) - int(d0["late_ticks"])
        wall = d1["_wall"] - d0["_wall"]
        sim = float(d1["sim_time_s"]) - float(d0["sim_time_s"])
        return {"live_late_tick_fraction": round(late / ticks, 5) if ticks else None,
                "live_ticks": ticks, "live_late_ticks": late, "live_window_s": round(wall, 2),
                "live_sim_per_wall": round(sim / wall, 4) if wall > 0 else None,
                "live_max_late_ms": float(d1["max_late_ms"])}

    return _run(domain_id, fn)


def lockstep_speedup(domain_id: int, seconds: float = 60.0) -> dict:
    """``hot_start`` for ``seconds`` simulated in lockstep: simulated / wall seconds of stepping."""

    def fn(probe, la):
        probe.wait(lambda d: d.get("started") == "true", START_TIMEOUT_S, "lockstep start", la)
        d = probe.wait(lambda d: d.get("finished") == "true" and "lockstep_speedup" in d, 60.0 + 10.0 * seconds,
                       "the end of the lockstep run", la)
        return {"lockstep_speedup": float(d["lockstep_speedup"]), "lockstep_sim_seconds": float(d["sim_time_s"]),
                "lockstep_wall_seconds": float(d["lockstep_wall_s"])}

    return _run(domain_id, fn, lockstep=True, scenario="hot_start", noise=False, duration_s=seconds)


def bench_live(live_seconds: float = 20.0, lockstep_seconds: float = 60.0, shadow_seconds: float = 30.0) -> dict:
    """The live-graph figures (see the module docstring) and the executor used."""
    from .domain import DomainLease
    from .runtime import EXECUTOR_ENV
    out = {"live_executor": os.environ.get(EXECUTOR_ENV, "events")}
    with DomainLease() as dom:
        out.update(live_late_ticks(dom, live_seconds))
        out.update(lockstep_speedup(dom, lockstep_seconds))
    with DomainLease() as dom, DomainLease() as dom2:
        la = _graph(dom)
        la.start()
        try:
            out.update(shadow_latency(dom2, shadow_seconds))
        finally:
            la.stop(signal.SIGINT)
    return out


def shadow_latency(domain_id: int, seconds: float = 30.0) -> dict:
    """``mgt-twin shadow`` beside ``mgt-twin play`` at real time for ``seconds``: the status
    latency the shadow measured (its ``overall.status_latency_ms``)."""
    import json
    import sys
    import tempfile

    from ..paths import share_dir
    from .domain import ros_env
    env = ros_env(domain_id)
    with tempfile.TemporaryDirectory(prefix="mgt_twin_shadow_") as tmp:
        cmd = [sys.executable, "-m", "mgt_twin.cli"]
        sh = subprocess.Popen([*cmd, "shadow", "--bench", "/bench", "--out", f"{tmp}/res", "--idle", "2", "--json"],
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        pl = subprocess.run([*cmd, "play", str(share_dir() / "bags" / "hot_start_clean"), "--namespace", "/bench",
                             "--duration", str(seconds), "--wait-subscribers", "1"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=seconds + 120)
        out, _ = sh.communicate(timeout=120)
    if pl.returncode or sh.returncode:
        raise RuntimeError(f"shadow latency: play exited {pl.returncode}, shadow {sh.returncode}")
    lat = json.loads(out)["overall"]["status_latency_ms"]
    return {"shadow_status_latency_ms_median": lat["median"], "shadow_status_latency_ms_p99": lat["p99"],
            "shadow_status_samples": lat["samples"], "shadow_seconds": seconds}


def main(argv=None) -> int:
    import argparse
    import json
    ap = argparse.ArgumentParser(prog="python -m mgt_twin.ros.live_benchmark", description=__doc__.split("\n")[0])
    ap.add_argument("--live-seconds", type=float, default=20.0)
    ap.add_argument("--lockstep-seconds", type=float, default=60.0)
    a = ap.parse_args(argv)
    print(json.dumps(bench_live(a.live_seconds, a.lockstep_seconds), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
