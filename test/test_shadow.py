"""``mgt-twin play`` and ``mgt-twin shadow`` as the user runs them: two real processes on
one ROS domain, the player publishing a shipped bag under /bench, the shadow following it.

The shadow's figures are compare's on the same bag (the exact twin: to round-off; the live
twin that answers each sample at once: within 0.05 percentage points), every message is
received and stepped, the result bag compares the same, a clean run is flagged by nothing
and a run with an effect from the start is flagged once the start has settled; statuses
and the twin's readings are on the graph while it runs; bad input is one line."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from mgt_twin.ros.domain import DomainLease, ros_env  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RATE = 20.0


def _cli(dom: int, *args: str) -> subprocess.Popen:
    from mgt_twin.ros.launcher import _child_setup
    return subprocess.Popen([sys.executable, "-m", "mgt_twin.cli", *args], cwd=ROOT, env=ros_env(dom),
                            preexec_fn=_child_setup(os.getpid(), 0), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _end(p: subprocess.Popen, timeout: float) -> tuple[str, str]:
    try:
        return p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGKILL)
        out, err = p.communicate()
        pytest.fail(f"{p.args[3]} did not end in {timeout:g} s\n{err}")


def _shadowed(tmp_path, bag: str, watch=None, play_args=()) -> tuple[dict, Path]:
    """Shadow ``bag`` played at RATE x; the shadow's JSON and its result bag.  ``watch``:
    called with the domain while both run (a probe of the live graph)."""
    out = tmp_path / "result"
    with DomainLease() as dom:
        sh = _cli(dom, "shadow", "--bench", "/bench", "--out", str(out), "--idle", "3", "--json")
        pl = _cli(dom, "play", f"bags/{bag}", "--namespace", "/bench", "--rate", str(RATE), "--wait-subscribers", "1",
                  *play_args)
        try:
            if watch is not None:
                watch(dom)
            _, perr = _end(pl, 120)
            sout, serr = _end(sh, 60)
        finally:
            for p in (pl, sh):
                if p.poll() is None:
                    p.kill()
                    p.wait()
    assert pl.returncode == 0, perr
    assert sh.returncode == 0, serr
    return json.loads(sout), out


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    seen = {"status": [], "twin": 0}

    def watch(dom):
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import Temperature

        from mgt_twin.ros.runtime import LocalNode
        cl = LocalNode("probe", dom)
        try:
            cl.node.create_subscription(DiagnosticArray, "/diagnostics",
                                        lambda a: seen["status"].extend(s for s in a.status
                                                                        if s.name == "mgt_twin/shadow"), 50)
            cl.node.create_subscription(Temperature, "/bench/twin/measured/turbine_outlet_temperature",
                                        lambda m: seen.__setitem__("twin", seen["twin"] + 1), 100)
            end = time.monotonic() + 60
            while time.monotonic() < end and not (seen["status"] and seen["twin"] > 100):
                cl.ex.spin_once(timeout_sec=0.05)
        finally:
            cl.close()
    res, out = _shadowed(tmp_path_factory.mktemp("clean"), "hot_start_clean", watch)
    return res, out, seen


def test_shadow_is_compare_and_misses_nothing(clean, cfg):
    from mgt_twin.validation.compare import compare
    res, out, _ = clean
    ref = compare(ROOT / "bags" / "hot_start_clean", cfg)
    again = compare(out, cfg)
    assert res["samples"] == {"received": 80020, "grid": 4001, "stepped": 4001, "late": 0, "held": 0,
                              "merged": 0}, res["samples"]
    live = res["overall"]["live_mean_rel_error_pct"]
    for name, e in ref["signals"].items():
        assert abs(res["signals"][name]["mean_rel_error_pct"] - e["mean_rel_error_pct"]) < 1e-6, name
        assert abs(again["signals"][name]["mean_rel_error_pct"] - e["mean_rel_error_pct"]) < 1e-6, name
        assert abs(live[name] - e["mean_rel_error_pct"]) < 0.05, (name, live[name], e["mean_rel_error_pct"])
        assert res["signals"][name]["within_uncertainty"] == e["within_uncertainty"], name
    assert res["flags"] == [], res["flags"]                        # a clean run is flagged by nothing
    assert res["tracker"]["named"] is None and res["tracker"]["estimates"][0]["explained"] < 0.5
    lat = res["overall"]["status_latency_ms"]
    assert 3500 < lat["samples"] < 4001 and lat["median"] >= 0.0      # the samples after the initial state


def test_statuses_and_twin_readings_are_live(clean):
    from mgt_twin.ros.messages import twin_id
    _, _, seen = clean
    assert seen["twin"] > 100, "no twin reading on /bench/twin/measured/turbine_outlet_temperature"
    st = seen["status"][-1]
    vals = {kv.key for kv in st.values}
    assert st.hardware_id == twin_id("/bench/twin") and {"J", "J_recent", "signals_within", "samples_late"} <= vals


def test_an_effect_is_flagged_and_named_once_the_start_has_settled(tmp_path):
    """hot_start_heat carries turbine_compressor_heat (2.5 W/K) from its first sample: the
    residual flags come at the first bench time a flag may be raised (FLAG_SETTLE_S), on the
    signals it moves, and the health tracker names that effect first, with a strength of the
    right order (the bank starts every candidate from the healthy twin's initial state, so an
    effect present from the first sample is estimated low)."""
    from mgt_twin.ros.shadow import FLAG_SETTLE_S
    res, _ = _shadowed(tmp_path, "hot_start_heat")
    residual = [f for f in res["flags"] if f["kind"] == "residual"]
    tracker = [f for f in res["flags"] if f["kind"] == "tracker"]
    assert residual and all(f["t_s"] >= FLAG_SETTLE_S for f in res["flags"]), res["flags"]
    assert "compressor_outlet_temperature" in {f["signal"] for f in residual}
    assert [f["name"] for f in tracker] == ["turbine_compressor_heat"], res["flags"]
    best = res["tracker"]["estimates"][0]
    assert best["name"] == "turbine_compressor_heat" and best["explained"] > 0.95, res["tracker"]
    assert 1.5 < best["value"] < 3.5, best


def test_a_silent_instrument_is_reported_and_the_twin_goes_on(tmp_path, clean, cfg):
    """The fuel flowmeter (an input) silent over 100-104 s and the TOT thermocouple over
    200-203 s of the clean hot start: both silences reported with their span, the 40 fuel
    samples held (the last reading held while no later one is in), and the twin goes on
    bumpless: every signal within 0.05 percentage points of the run without the silences,
    and the result bag compares the same as the shadow to 0.01 pp."""
    from mgt_twin.validation.compare import compare
    res, out = _shadowed(tmp_path, "hot_start_clean",
                         play_args=("--silence", "fuel_mass_flow:100:104", "--silence",
                                    "turbine_outlet_temperature:200:203"))
    spans = {s["topic"].rsplit("/", 1)[-1]: (s["t_start_s"], s["t_end_s"]) for s in res["silences"]}
    assert set(spans) == {"fuel_mass_flow", "turbine_outlet_temperature"}, res["silences"]
    assert abs(spans["fuel_mass_flow"][0] - 100.0) <= 0.2 and abs(spans["fuel_mass_flow"][1] - 104.0) <= 0.2
    assert abs(spans["turbine_outlet_temperature"][0] - 200.0) <= 0.2
    assert res["samples"]["held"] == 40 and res["samples"]["late"] == 0, res["samples"]
    full, again = clean[0], compare(out, cfg)
    for name, e in full["signals"].items():
        assert abs(res["signals"][name]["mean_rel_error_pct"] - e["mean_rel_error_pct"]) < 0.05, name
        # over an input gap longer than the exact twin's 2.5 s lookahead the twin held the last
        # reading where compare of the result bag interpolates across the gap (0.0011 pp on TOT)
        assert abs(again["signals"][name]["mean_rel_error_pct"] - res["signals"][name]["mean_rel_error_pct"]) < 0.01


@pytest.mark.parametrize("args, words", [
    (["play", "bags/nope"], ["nope"]),
    (["play", "bags/hot_start_clean", "--namespace", "1bad"], ["--namespace"]),
    (["play", "bags/hot_start_clean", "--silence", "fuel:3:1"], ["--silence"]),
    (["shadow", "--bench", "/bench", "--out", "OUT", "--wait", "1"], ["--bench", "/bench"]),
    (["shadow", "--bench", "/b", "--twin-namespace", "/b", "--out", "OUT"], ["--twin-namespace"]),
])
def test_bad_input_is_one_line(tmp_path, args, words):
    args = [str(tmp_path / "res") if a == "OUT" else a for a in args]
    with DomainLease() as dom:
        p = _cli(dom, *args)
        out, err = _end(p, 90)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1 and all(w in lines[0] for w in words), err
    assert not (tmp_path / "res").exists()
