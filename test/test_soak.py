"""The soak of the live graph (:mod:`mgt_twin.ros.soak`, ``mgt-twin bench --soak``) at 20,000 steps.

The full soak (1,000,000 steps, half an hour) is a benchmark, not a test; this short one
runs the same code on the real four-node lockstep graph and holds it to what must be true
at any length: no measured sample lost or repeated, the loop never lost a pairing, no
ERROR, and every figure the benchmark reports present and sane.  The step-latency
histogram it reads is checked on its own against known data.
"""
from __future__ import annotations

import json
import math

import pytest
from conftest import run_cli

from mgt_twin.ros import step_latency as sl

rclpy = pytest.importorskip("rclpy")

STEPS = 20_000


def test_latency_histogram_quantiles_and_windows():
    h = sl.StepLatency()
    t = 0.0
    h.mark(t)
    for k in range(1000):                         # 990 steps of 1 ms, 10 of 50 ms
        t += 0.05 if k % 100 == 0 else 0.001
        h.mark(t)
    assert h.n == 1000 and h.max_s == pytest.approx(0.05)
    counts = sl.decode(h.encode())
    assert counts == h.counts and sum(counts) == 1000
    width = 10 ** (0.5 / sl.BINS_PER_DECADE)        # a bin centre is within this factor of any value in it
    assert 1e-3 / width <= sl.quantile(counts, 0.5) <= 1e-3 * width
    assert 1e-3 / width <= sl.quantile(counts, 0.98) <= 1e-3 * width
    assert 0.05 / width <= sl.quantile(counts, 0.995) <= 0.05 * width
    s = sl.summary(counts, 0.01)
    assert s["steps"] == 1000 and s["slower_than_real_time"] == 10
    assert 50 / width <= s["max_ms"] <= 50 * width
    before = list(counts)
    for _ in range(10):
        t += 0.002
        h.mark(t)
    w = sl.window(before, h.counts)
    assert sum(w) == 10 and 2e-3 / width <= sl.quantile(w, 0.5) <= 2e-3 * width
    assert sl.bin_of(0.0) == 0 and sl.bin_of(1e9) == sl.N_BINS - 1 and sl.quantile([0] * sl.N_BINS, 0.5) is None


def test_soak_of_the_live_graph_loses_nothing():
    r = run_cli("bench", "--soak", str(STEPS), "--json", timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout)
    assert res["soak_steps"] == STEPS and res["soak_steps_run"] >= STEPS
    assert res["soak_errors"] == [], res["soak_errors"]
    assert res["soak_samples_lost"] == 0, res["soak_samples"]
    for topic, v in res["soak_samples"].items():
        assert v["lost"] == 0 and v["duplicates"] == 0 and v["out_of_order"] == 0, (topic, v)
        assert v["expected"] == STEPS // 10 + 1, (topic, v)          # steps 0 .. STEPS, every 10th
        assert v["first_sample_s"] in (0.0, None), (topic, v)        # None: an unstamped type
    loop = res["soak_loop"]
    assert loop["irb_pairing"] == "sample" and loop["fuel_pairing"] == "sample", loop
    assert loop["generator_commands"] >= loop["steps"] and loop["fuel_commands"] >= loop["steps"] // 10, loop
    assert loop["irb_stale_dropped"] == 0, loop
    nodes = {"plant_node", "irb_node", "fuel_node", "sensor_node"}
    for at in ("at_10pct", "at_100pct"):
        assert set(res["soak_rss_mb"][at]) == nodes and all(v and v > 10 for v in res["soak_rss_mb"][at].values())
    assert all(g is not None and -0.5 < g < 0.5 for g in res["soak_rss_growth"].values()), res["soak_rss_growth"]
    lat = res["soak_step_latency"]
    for part in ("first_tenth", "last_tenth"):
        s = lat[part]
        assert s["steps"] == s["to_step"] - s["from_step"] > 0, s
        assert 0 < s["p50_ms"] <= s["p99_ms"] <= s["max_ms"] <= lat["max_ms_whole_run"] * 1.2, s
    assert lat["p99_ratio"] is not None and math.isfinite(lat["p99_ratio"])
    assert res["soak_speedup"] > 1.0, res                           # lockstep runs faster than real time
