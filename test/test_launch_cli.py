"""``mgt-twin launch`` as a user runs it: bad options are one line and exit 2 before any
node starts; ``--duration`` ends the launch by itself; stopping it while the nodes are
still starting prints no traceback and leaves no process."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("rclpy")

from mgt_twin.ros.domain import DomainLease, ros_env  # noqa: E402
from mgt_twin.ros.launcher import _child_setup  # noqa: E402


def _launch(args, dom, **kw):
    return subprocess.Popen([sys.executable, "-m", "mgt_twin.cli.main", "launch", "--domain-id", str(dom), *args],
                            cwd=ROOT, env=ros_env(dom), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=_child_setup(os.getpid(), 0), **kw)


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def _gone(pids, timeout=10.0) -> list[int]:
    end = time.monotonic() + timeout
    left = list(pids)
    while left and time.monotonic() < end:
        left = [p for p in left if os.path.exists(f"/proc/{p}") and
                open(f"/proc/{p}/stat").read().split(")")[-1].split()[0] != "Z"]
        time.sleep(0.1)
    return left


BAD = [
    (["--clock-rate", "0"], "--clock-rate"),
    (["--clock-rate", "-2"], "--clock-rate"),
    (["--clock-rate", "nan"], "--clock-rate"),
    (["--clock-rate", "5000"], "clock.rate"),
    (["--duration", "0"], "--duration"),
    (["--duration", "-1"], "--duration"),
    (["--respawn-delay", "-1"], "--respawn-delay"),
    (["--initial-speed-frac", "3"], "initial_speed_frac"),
    (["-p", "plant:no_such_param:=1"], "no_such_param"),
    (["-p", "plant:fuel_hold_s:=abc"], "fuel_hold_s"),
    (["-p", "irb:n_ref_rpm:=-5"], "n_ref_rpm"),
    (["-p", "nosuchnode:x:=1"], "nosuchnode"),
    (["--config", "/nonexistent/micro10.yaml"], "micro10.yaml"),
    (["--scenario", "no_such_scenario"], "no_such_scenario"),
    (["--domain-id", "500"], "--domain-id"),
]


@pytest.mark.parametrize("args,word", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_option_is_one_line_exit_2(args, word, capsys, monkeypatch):
    """The CLI's main in this process (fast); nothing may be started."""
    from mgt_twin.cli.main import main
    from mgt_twin.ros import launcher
    monkeypatch.setattr(launcher.Launch, "start_node", lambda *a: pytest.fail("a node was started"))
    assert main(["launch", *args]) == 2
    cap = capsys.readouterr()
    lines = [ln for ln in (cap.err + cap.out).splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and word in lines[0], lines


@pytest.mark.parametrize("args,word", [BAD[0], BAD[8]], ids=["clock-rate 0", "unknown param"])
def test_bad_option_in_a_fresh_process(args, word):
    """The same through a fresh interpreter: one line on the terminal, exit 2."""
    with DomainLease() as dom:
        p = _launch(args, dom)
        out = p.communicate(timeout=120)[0]
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert p.returncode == 2, out
    assert len(lines) == 1 and lines[0].startswith("error:") and word in lines[0], out


def test_bad_params_file_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "nodes.yaml"
    bad.write_text("/**/sensors:\n  ros__parameters:\n    seed: -4\n")
    with DomainLease() as dom:
        p = _launch(["--params-file", str(bad)], dom)
        out = p.communicate(timeout=120)[0]
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(lines) == 1 and "/**/sensors.seed" in lines[0], out


def test_stop_while_starting_no_traceback_no_orphans():
    """SIGINT while the nodes are still importing: a clean stop, no KeyboardInterrupt
    tracebacks from the children, none of them left."""
    with DomainLease() as dom:
        p = _launch(["--initial-speed-frac", "0.8"], dom)
        end = time.monotonic() + 60
        while len(_children(p.pid)) < 4 and time.monotonic() < end:
            time.sleep(0.05)
        kids = _children(p.pid)
        assert len(kids) == 4, kids
        time.sleep(0.3)
        p.send_signal(signal.SIGINT)
        out = p.communicate(timeout=60)[0]
    assert p.returncode == 0, out
    assert "Traceback" not in out and "KeyboardInterrupt" not in out, out
    assert not _gone(kids), "nodes left after the launcher stopped"


def test_duration_ends_the_launch(cfg):
    """``--duration 2``: the plant steps 2 simulated seconds, the launcher stops the graph
    and exits 0 by itself (free-running: 2 s after the graph is up, plus ``--linger``)."""
    with DomainLease() as dom:
        p = _launch(["--initial-speed-frac", "0.8", "--no-noise", "--duration", "2", "--linger", "0.5"], dom)
        t0 = time.monotonic()
        try:
            out = p.communicate(timeout=240)[0]
        except subprocess.TimeoutExpired:
            p.kill()
            pytest.fail(f"launch --duration 2 still running after 240 s:\n{p.communicate()[0][-3000:]}")
    print(f"\nlaunch --duration 2: exited after {time.monotonic() - t0:.1f} s wall (start-up included)")
    assert p.returncode == 0, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
