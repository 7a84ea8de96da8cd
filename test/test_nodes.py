"""The rclpy graph: the four nodes against the batch closed loop, lockstep and live.

(a) the four nodes composed in this process, one executor, lockstep, hot_start for 20 s
    simulated, noise off: every truth signal equals the batch run_scenario within 0.1 %
    and the sample count is the same;
(b) the same with the nodes as separate processes (mgt_twin.ros.launcher), the whole 400 s,
    every 100 Hz speed step counted as well;
(c) a supervisor with plain rclpy on the free-running graph: a 10 % N_ref step, the
    measured speed settles within 5 s, /diagnostics is read;
(d) a bad parameter file -> exit code 2 and one line naming the parameter.

Every test leases its own ROS_DOMAIN_ID (mgt_twin.ros.domain.DomainLease: a lock file
per id, so parallel workers and other runs on the host never share one) with localhost
discovery and kills the processes it started.  Waits are on conditions with generous,
bounded timeouts, never fixed sleeps; a timeout reports where the graph stood.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
rclpy = pytest.importorskip("rclpy")

from conftest import spin_until, start_launcher, stop_launcher  # noqa: E402

from mgt_twin.model.contract import load_contract  # noqa: E402
from mgt_twin.ros.domain import DomainLease, ros_env  # noqa: E402
from mgt_twin.ros.messages import decode, msg_class  # noqa: E402
from mgt_twin.ros.runtime import make_executor  # noqa: E402

PARAMS_FILE = ROOT / "config" / "nodes.yaml"


@pytest.fixture
def dom():
    """A ROS_DOMAIN_ID held by this test alone."""
    lease = DomainLease()
    yield lease.domain_id
    lease.close()


class Recorder:
    """Collects every truth (and optionally measured) sample of the contract, keyed by step."""

    def __init__(self, node, measured: bool = False, dt: float = 0.01, depth: int = 1000):
        self.c = load_contract()
        self.dt = dt
        self.truth: dict[str, dict[int, float]] = {n: {} for n in self.c.signals}
        self.speed_steps: set[int] = set()      # every step of the plant's 100 Hz speed topic seen
        self.measured: dict[str, dict[int, float]] = {n: {} for n in self.c.signals}
        self.diag = []
        from mgt_twin.ros.messages import loop_qos
        qos = loop_qos(depth)
        for name, sig in self.c.signals.items():
            cls = msg_class(sig.msg_type)
            node.create_subscription(cls, self.c.truth_topic(name),
                                     lambda m, n=name: self._on(self.truth, n, m), qos)
            if measured:
                node.create_subscription(cls, sig.topic, lambda m, n=name: self._on(self.measured, n, m), qos)
        sp = self.c.internal["shaft_speed_irb"]
        node.create_subscription(msg_class(sp.msg_type), sp.topic, lambda m: self.speed_steps.add(
            int(round(decode(m, sp.field)[1] / (self.dt * 1e9)))), qos)
        from diagnostic_msgs.msg import DiagnosticArray
        node.create_subscription(DiagnosticArray, self.c.internal["diagnostics"].topic, self.diag.append, 10)

    def _on(self, store, name, msg):
        sig = self.c.signals[name]
        v, stamp = decode(msg, sig.field)
        if stamp is None:                   # std_msgs/Float64: no stamp, samples in order
            store[name][len(store[name])] = sig.to_si(float(v))
            return
        k = int(round(stamp / (self.dt * 1e9)))
        if k % 10 == 0:
            store[name][k // 10] = sig.to_si(float(v))

    def complete(self, n: int) -> bool:
        return all(len(d) >= n for d in self.truth.values())


def batch(cfg, seconds: float):
    from mgt_twin.model.simulate import run_scenario
    res = run_scenario("hot_start", cfg)
    n = int(round(seconds / res.sample_dt)) + 1
    return res.y[0, :n]


def compare(rec: Recorder, yb: np.ndarray) -> None:
    n = len(yb)
    for name, sig in rec.c.signals.items():
        got = rec.truth[name]
        assert len(got) == n, f"{name}: {len(got)} samples, batch {n}"
        assert sorted(got) == list(range(n)), f"{name}: sample indices differ"
        live = np.array([got[j] for j in range(n)])
        ref = yb[:, sig.column]
        err = np.max(np.abs(live - ref) / np.maximum(np.abs(ref), 1e-12))
        assert err < 1e-3, f"{name}: max relative deviation {err:.2e}"


def test_composed_lockstep_matches_batch(cfg, dom):
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from mgt_twin.ros.nodes.fuel_node import FuelNode
    from mgt_twin.ros.nodes.irb_node import IRBNode
    from mgt_twin.ros.nodes.plant_node import PlantNode
    from mgt_twin.ros.nodes.sensor_node import SensorNode

    seconds = 20.0
    yb = batch(cfg, seconds)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = Context()
    rclpy.init(context=ctx, domain_id=dom)
    nodes = []
    try:
        common = [Parameter("scenario", value="hot_start"), Parameter("lockstep", value=True),
                  Parameter("engine_config", value=str(cfg.path))]
        nodes = [
            PlantNode(context=ctx, parameter_overrides=common + [Parameter("duration_s", value=seconds),
                                                                 Parameter("wait_subscribers", value=2)]),
            IRBNode(context=ctx, parameter_overrides=common),
            FuelNode(context=ctx, parameter_overrides=common),
            SensorNode(context=ctx, parameter_overrides=[Parameter("noise_enabled", value=False)]),
        ]
        sup = Node("recorder", context=ctx)
        nodes.append(sup)
        rec = Recorder(sup)
        ex = make_executor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        t0 = time.monotonic()
        assert spin_until(ex, lambda: nodes[0].finished and rec.complete(len(yb)), 180.0), \
            f"plant at step {nodes[0].k}, truth samples {min(len(d) for d in rec.truth.values())}"
        wall = time.monotonic() - t0
        print(f"\ncomposed lockstep: {seconds:.0f} s simulated in {wall:.1f} s wall incl. discovery "
              f"({seconds / wall:.2f}x)")
        spin_until(ex, lambda: False, 0.2)      # nothing more may arrive after duration_s
        compare(rec, yb)
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)


def _Client(dom: int, name: str):
    """A plain rclpy process-local node for the supervisor side."""
    from mgt_twin.ros.runtime import LocalNode
    return LocalNode(name, dom)


def _plant_status(rec: Recorder) -> str:
    st = [s for a in rec.diag for s in a.status if s.name == "mgt_twin/plant"]
    if not st:
        return "no plant diagnostics received"
    lvl = st[-1].level
    lvl = lvl if isinstance(lvl, int) else ord(lvl)
    return f"plant: level {lvl} '{st[-1].message}' " + \
        ", ".join(f"{kv.key}={kv.value}" for kv in st[-1].values)


def test_processes_lockstep_matches_batch(cfg, dom):
    """The whole hot_start (400 s) through the four nodes as separate processes in
    lockstep, noise off, equals the batch run within 0.1 % on every signal, every sample
    counted (40001 speed steps, 4001 samples of every other signal).

    The graph loses nothing by construction (lockstep: the clock advances only when the
    plant has published the step).  The observer must not either: this test's recorder is
    one rclpy process taking ~3000 msg/s, and on a loaded host it falls tens of thousands
    of samples behind the graph (which runs at ~10x real time).  A reliable DDS reader
    that far behind only gets what the *writer* still holds (measured here: a reader
    that takes nothing for 12 s receives the writer's history plus a few thousand), so
    the plant's truth writers hold the whole run (``truth_history_depth``) and the
    recorder's reader caches too -- what a bag recorder that must miss nothing needs.
    Robust against load: the graph's start-up is
    a condition (the plant starts once every loop endpoint is matched, and transient-local
    loop topics make a late match lose nothing), the wait is bounded but generous, and a
    failure says where it stood."""
    seconds = 400.0
    yb = batch(cfg, seconds)
    cl = _Client(dom, "recorder")
    depth = int(round(seconds / 0.01)) + 100
    rec = Recorder(cl.node, depth=depth)
    proc = start_launcher(dom, "--lockstep", "--scenario", "hot_start", "--no-noise",
                           "--duration", str(seconds), "--linger", "600", "--wait-subscribers", "2",
                           "--param", f"plant:truth_history_depth:={depth}",
                           # the batch equality needs every step's own answers: a node starved for
                           # the 2 s lockstep timeouts on a loaded host (a step of 2.05 s seen in CI)
                           # would let the plant step on without one -- the safe action the fault
                           # tests check, not this test's subject
                           "--param", "plant:lockstep_fuel_timeout_s:=60.0",
                           "--param", "plant:lockstep_irb_timeout_s:=60.0")
    try:
        t0 = time.monotonic()
        ok = spin_until(cl.ex, lambda: rec.complete(len(yb)) or proc.poll() is not None, 600.0)
        wall = time.monotonic() - t0
        if not (ok and proc.poll() is None):
            got = min(len(d) for d in rec.truth.values())
            pytest.fail(f"after {wall:.0f} s: {got}/{len(yb)} truth samples, launcher "
                        f"{'exited ' + str(proc.returncode) if proc.poll() is not None else 'running'}; "
                        f"{_plant_status(rec)}\n{stop_launcher(proc)}")
        print(f"\nprocesses lockstep: {seconds:.0f} s simulated in {wall:.1f} s wall incl. start-up; "
              f"{_plant_status(rec)}")
        spin_until(cl.ex, lambda: False, 0.2)
        compare(rec, yb)
        steps = int(round(seconds * rec.c.internal["shaft_speed_irb"].rate_hz)) + 1
        assert rec.speed_steps == set(range(steps)), \
            f"{rec.c.internal['shaft_speed_irb'].topic}: {len(rec.speed_steps)} of {steps} 100 Hz steps received"
    finally:
        out = stop_launcher(proc)
        cl.close()
    assert proc.returncode == 0, out


def test_supervisor_speed_step(cfg, dom):
    cl = _Client(dom, "supervisor")
    c = load_contract()
    from std_msgs.msg import Float64
    speed = []
    sig = c.signals["shaft_speed"]
    cl.node.create_subscription(msg_class(sig.msg_type), sig.topic,
                                lambda m: speed.append((decode(m, sig.field)[1] * 1e-9, decode(m, sig.field)[0])), 100)
    from diagnostic_msgs.msg import DiagnosticArray
    diag = []
    cl.node.create_subscription(DiagnosticArray, c.internal["diagnostics"].topic, diag.append, 10)
    nref = c.commands["n_ref"]
    pub = cl.node.create_publisher(msg_class(nref.msg_type), nref.topic, 10)
    proc = start_launcher(dom, "--initial-speed-frac", "0.8")
    try:
        n0 = 80000.0
        assert spin_until(cl.ex, lambda: len(speed) > 5 and diag and pub.get_subscription_count() >= 1
                          or proc.poll() is not None, 60.0), stop_launcher(proc)
        assert proc.poll() is None
        w0 = speed[-1][1] * 60 / (2 * math.pi)
        assert abs(w0 - n0) < 0.01 * n0
        target = 1.1 * n0
        pub.publish(Float64(data=target))
        t_cmd = speed[-1][0]
        w_cmd = time.monotonic()
        assert spin_until(cl.ex, lambda: speed[-1][0] > t_cmd + 5.0, 60.0), "plant stopped stepping"
        print(f"\nfree-running: 5 s simulated in {time.monotonic() - w_cmd:.1f} s wall")
        late = [w * 60 / (2 * math.pi) for t, w in speed if t > t_cmd + 5.0 - 0.5]
        assert late and all(abs(n - target) < 0.01 * target for n in late), late[:5]
        # diagnostics: the plant reports, free-running, with its status
        st = [s for a in diag for s in a.status if s.name == "mgt_twin/plant"]
        assert st and {kv.key for kv in st[-1].values} >= {"step", "status_bits"}
    finally:
        out = stop_launcher(proc)
        cl.close()
    assert proc.returncode == 0, out


def test_bad_parameter_file(tmp_path, dom):
    """An out-of-range value, a section rcl would not apply to the node (``plant`` is
    ``/plant``; the node is ``/mgt/plant``, or ``/bench2/plant`` in that namespace) and
    malformed YAML: one line each, exit 2."""
    bad = tmp_path / "nodes.yaml"
    env = ros_env(dom)

    def run(*extra):
        r = subprocess.run([sys.executable, "-m", "mgt_twin.ros.nodes.plant_node", "--ros-args", "--params-file",
                            str(bad), *extra], cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert r.returncode == 2 and len(lines) == 1, r.stderr
        return lines[0]
    bad.write_text("/**/plant:\n  ros__parameters:\n    stale_timeout_s: -3.0\n")
    assert "stale_timeout_s" in run()
    bad.write_text("plant:\n  ros__parameters:\n    stale_timeout_s: 0.3\n")
    line = run()
    assert "/mgt/plant" in line and "/**/plant" in line, line
    assert "/bench2/plant" in run("-r", "__ns:=/bench2")
    bad.write_text("plant: [unclosed\n")
    run()


def test_launch_param_option(capsys):
    """``mgt-twin launch -p NODE:NAME:=VALUE`` reaches that node, typed, in a second parameter
    file whose ``/**/<node>`` section wins over the first's, in the launch's namespace; a
    malformed item or an unknown node is one line and exit 2 before anything starts."""
    import yaml

    from mgt_twin.cli.main import main
    from mgt_twin.ros.launcher import Launch, parse_params
    extra = parse_params(["plant:truth_history_depth:=40100", "fuel_controller:restart_settle_s:=0.5"])
    assert extra == {"plant_node": {"truth_history_depth": "40100"}, "fuel_node": {"restart_settle_s": "0.5"}}
    la = Launch(extra=extra, namespace="bench2")
    try:
        for node, section, value in (("plant_node", "/**/plant", {"truth_history_depth": 40100}),
                                     ("fuel_node", "/**/fuel_controller", {"restart_settle_s": 0.5})):
            cmd = la.command(node)
            assert cmd[-2:] == ["-r", "__ns:=/bench2"], cmd
            files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--params-file"]
            assert len(files) == 2 and files[0] == str(la.params_file), cmd
            assert yaml.safe_load(Path(files[1]).read_text()) == {section: {"ros__parameters": value}}
        assert len([a for a in la.command("irb_node") if a == "--params-file"]) == 1    # nothing to override
    finally:
        la.stop()
    assert not Path(files[1]).exists()
    for item, what in (("plantx:duration_s:=3", "plantx"), ("plant:duration_s", "NODE:NAME:=VALUE")):
        assert main(["launch", "-p", item]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and what in err[0] and "--param" in err[0], err
    for ns in ("1bad", "/a//b", "/"):
        assert main(["launch", "--namespace", ns]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--namespace" in err[0], err


def _free_run(dom: int, seconds: float, *extra: str) -> tuple[Recorder, dict]:
    """hot_start free-running (noise off) for ``seconds`` simulated; truth samples and the
    plant's last diagnostics values."""
    cl = _Client(dom, "recorder")
    rec = Recorder(cl.node)
    n = int(round(seconds / 0.1)) + 1
    proc = start_launcher(dom, "--scenario", "hot_start", "--no-noise", "--duration", str(seconds),
                           "--linger", "600", "--wait-subscribers", "2", *extra)      # stopped here, when complete
    try:
        def done():
            st = [s for a in rec.diag for s in a.status if s.name == "mgt_twin/plant"]
            fin = bool(st) and {kv.key: kv.value for kv in st[-1].values}.get("finished") == "true"
            return (fin and rec.complete(n)) or proc.poll() is not None
        ok = spin_until(cl.ex, done, 240.0)
        if not (ok and proc.poll() is None):
            pytest.fail(f"{extra}: {min(len(d) for d in rec.truth.values())}/{n} samples; {_plant_status(rec)}\n"
                        f"{stop_launcher(proc)}")
        st = [s for a in rec.diag for s in a.status if s.name == "mgt_twin/plant"][-1]
        return rec, {kv.key: kv.value for kv in st.values}
    finally:
        out = stop_launcher(proc)
        cl.close()
        assert proc.returncode == 0, out


def test_clock_matches_wall(cfg, dom):
    """use_sim_time: the same inputs (hot_start profiles, noise off) give the same outputs
    free-running at wall speed and 4x faster under /clock (clock node), within 0.1 %.

    The paced /clock run answers every step in time, so it is the batch run too, sample by
    sample.  At wall speed on a loaded machine an answer can miss its 10 ms deadline: the
    plant then holds the older command for that step and lists it in ``late_steps``
    (``mgt-twin bench`` measures how often ticks are late).  Such a step is a different
    input: one late IRB answer moves the electrical power by ~0.16 % of its range, decaying
    below 0.1 % within 0.3 s (the same as a batch loop with that one step held), and a late
    fuel answer shifts that sample's fuel flow by one profile step.  So samples within 1 s
    after a late step are left out of the wall comparison (counted and printed), and the
    rest must agree within 0.1 % of each signal's largest magnitude in the run.  The plant
    lists every late step of the run here (``late_steps_listed`` above the run's 800 steps;
    its default lists the newest 100, and a run under load can have more: late steps would
    then pass for timely ones and their samples be compared)."""
    seconds = 8.0
    n = int(round(seconds / 0.1)) + 1
    every = ("--param", f"plant:late_steps_listed:={int(round(seconds / 0.01)) + 100}")
    wall, dw = _free_run(dom, seconds, *every)
    fast, df = _free_run(dom, seconds, "--clock-rate", "4", *every)
    assert dw["use_sim_time"] == "false" and df["use_sim_time"] == "true"
    late = [int(e.split(":")[0]) for e in dw["late_steps"].split(",") if e]
    assert len(late) == int(dw["late_commands"]), f"late steps not all listed: {len(late)} of {dw['late_commands']}"
    keep = [j for j in range(n) if not any(k <= 10 * j < k + 100 for k in late)]
    print(f"\nlate commands (zero-order hold of an older command): wall {dw['late_commands']} "
          f"({dw['late_steps'] or '-'}), /clock 4x {df['late_commands']} of {int(seconds / 0.01)} steps; "
          f"{len(keep)}/{n} wall samples compared")
    assert df["late_commands"] == "0", df
    compare(fast, batch(cfg, seconds))
    # how many wall steps miss their deadline is a speed figure of the machine, measured by
    # `mgt-twin bench` (live_late_tick_fraction), not asserted here: under a loaded CI machine it can be
    # most of them.  What must hold is that every step that got its answers in time agrees.
    assert keep, f"every wall sample followed a late step: {dw['late_steps']}"
    worst = {}
    for name in wall.c.signals:
        a = np.array([wall.truth[name][j] for j in keep])
        b = np.array([fast.truth[name][j] for j in keep])
        worst[name] = float(np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-12))
    name = max(worst, key=worst.get)
    print(f"largest wall vs /clock deviation: {name} {worst[name]:.2e} of its largest magnitude")
    bad = {k: v for k, v in worst.items() if v >= 1e-3}
    assert not bad, f"wall vs /clock deviations >= 0.1 %: {bad}; late steps {dw['late_steps']}"
    # the run really moved: N_ref ramps in hot_start
    speed = np.array([wall.truth["shaft_speed"][j] for j in range(n)])
    assert speed[-1] > 1.01 * speed[0]


def test_docs_and_params_file_current():
    """docs/nodes.md's generated reference and config/nodes.yaml match the code."""
    import yaml

    from mgt_twin.ros.docs import BEGIN, END, render
    from mgt_twin.ros.nodes import clock_node, fuel_node, irb_node, plant_node, sensor_node
    text = (ROOT / "docs" / "nodes.md").read_text()
    generated = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert generated == render().strip(), "docs/nodes.md is stale: python -m mgt_twin.ros.docs --write docs/nodes.md"
    doc = yaml.safe_load(PARAMS_FILE.read_text())
    shared = doc["/**"]["ros__parameters"]
    for mod in (plant_node, irb_node, fuel_node, sensor_node, clock_node):
        own = doc[f"/**/{mod.NODE_NAME}"]["ros__parameters"]
        for p in mod.PARAMS:
            v = own.get(p.name, shared.get(p.name))
            assert v is not None, f"config/nodes.yaml: {mod.NODE_NAME}.{p.name} missing"
            assert v == p.default, f"config/nodes.yaml: {mod.NODE_NAME}.{p.name} = {v!r}, code default {p.default!r}"


@pytest.mark.slow
def test_bench_live_keys():
    """mgt_twin.ros.live_benchmark measures both live figures (short windows here; speed goals
    live in ``mgt-twin bench``, never in timed tests)."""
    from mgt_twin.ros.live_benchmark import bench_live
    r = bench_live(live_seconds=3.0, lockstep_seconds=5.0, shadow_seconds=15.0)
    print(f"\nbench_live (short windows): {r}")
    assert 0.0 <= r["live_late_tick_fraction"] <= 1.0 and r["live_ticks"] >= 250
    assert 0.5 < r["live_sim_per_wall"] < 1.5
    assert r["lockstep_speedup"] > 0 and abs(r["lockstep_sim_seconds"] - 5.0) < 0.05
    assert r["shadow_status_samples"] >= 40 and 0.0 < r["shadow_status_latency_ms_median"] <= r[
        "shadow_status_latency_ms_p99"]
