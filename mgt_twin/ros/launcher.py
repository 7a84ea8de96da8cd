"""Start the four mgt_twin nodes as separate processes and stop them cleanly.

``launch(...)`` runs ``python -m mgt_twin.ros.nodes.<node> --ros-args --params-file <file>
-p ...`` for the plant, IRB, fuel controller and sensor nodes (with ``clock_rate``, also
the clock node driving /clock at that many times real time, and ``use_sim_time:=true``
for the four), each with localhost
discovery and the given ROS_DOMAIN_ID, forwards SIGINT/SIGTERM to them, and returns when
they have all exited (0 if all ended cleanly, else the first non-zero code; a child that
does not stop within ``grace_s`` after the signal is killed).  If one node dies the
others are stopped too.  ``main(argv)`` is the command-line form (``mgt-twin launch``).
"""
from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time
from pathlib import Path

from .domain import ros_env

NODES = ("plant_node", "irb_node", "fuel_node", "sensor_node")
NODE_NAMES = {"plant_node": "plant", "irb_node": "irb", "fuel_node": "fuel_controller", "sensor_node": "sensors",
              "clock_node": "clock"}


def default_params_file() -> Path:
    from ..paths import share_dir
    return share_dir() / "config" / "nodes.yaml"


class Launch:
    """The running graph: ``start()``, ``wait()``, ``stop()``."""

    def __init__(self, config=None, params_file=None, lockstep=False, domain_id=None, scenario=None,
                 noise=None, duration_s=None, wait_subscribers=None, initial_speed_frac=None, grace_s=10.0,
                 extra=None, popen_kwargs=None, clock_rate=None):
        self.params_file = Path(params_file) if params_file else default_params_file()
        over = {}
        if config:
            over["engine_config"] = str(Path(config).resolve())
        if lockstep:
            over["lockstep"] = "true"
        if scenario:
            over["scenario"] = scenario
        if initial_speed_frac is not None:
            over["initial_speed_frac"] = repr(float(initial_speed_frac))
        self.nodes = list(NODES)
        if clock_rate:
            over["use_sim_time"] = "true"
            self.nodes.append("clock_node")
        self.overrides = {n: dict(over) for n in NODES}
        self.overrides["sensor_node"] = {k: v for k, v in over.items()
                                         if k in ("engine_config", "lockstep", "use_sim_time")}
        self.overrides["clock_node"] = {k: v for k, v in over.items() if k == "engine_config"}
        if clock_rate:
            self.overrides["clock_node"]["rate"] = repr(float(clock_rate))
        if noise is not None:
            self.overrides["sensor_node"]["noise_enabled"] = "true" if noise else "false"
        if duration_s is not None:
            self.overrides["plant_node"]["duration_s"] = repr(float(duration_s))
        if wait_subscribers is not None:
            self.overrides["plant_node"]["wait_subscribers"] = str(int(wait_subscribers))
        for node, kv in (extra or {}).items():       # {"plant_node": {"fuel_hold_s": "1.0"}, ...}
            self.overrides[node].update({k: str(v).lower() if isinstance(v, bool) else str(v) for k, v in kv.items()})
        self.env = ros_env(domain_id)
        self.popen_kwargs = dict(popen_kwargs or {})
        self.grace_s = grace_s
        self.procs: dict[str, subprocess.Popen] = {}

    def command(self, node: str) -> list[str]:
        cmd = [sys.executable, "-m", f"mgt_twin.ros.nodes.{node}", "--ros-args", "--params-file", str(self.params_file)]
        for k, v in self.overrides[node].items():
            # node-qualified: a plain -p loses against the file's node section in rcl
            cmd += ["-p", f"{NODE_NAMES[node]}:{k}:={v}"]
        return cmd

    def start(self) -> "Launch":
        for node in self.nodes:
            self.start_node(node)
        return self

    def start_node(self, node: str) -> subprocess.Popen:
        """(Re)start one node (e.g. after it crashed); returns its process."""
        old = self.procs.get(node)
        if old is not None and old.poll() is None:
            raise RuntimeError(f"{node} is still running (pid {old.pid})")
        self.procs[node] = subprocess.Popen(self.command(node), env=self.env, **self.popen_kwargs)
        return self.procs[node]

    def poll(self):
        """Name and code of the first node that has exited, or None."""
        for n, p in self.procs.items():
            if p.poll() is not None:
                return n, p.returncode
        return None

    def stop(self, sig=signal.SIGINT) -> int:
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(sig)
        end = time.monotonic() + self.grace_s
        for p in self.procs.values():
            try:
                p.wait(timeout=max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        codes = [p.returncode for p in self.procs.values()]
        # SIGINT / SIGTERM delivered by us count as a clean stop
        bad = [c for c in codes if c not in (0, -signal.SIGINT, -signal.SIGTERM)]
        return bad[0] if bad else 0

    def wait(self) -> int:
        """Block until a signal arrives or a node exits; then stop all of them."""
        got = []

        def handler(signum, _frame):
            got.append(signum)

        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            while not got and self.poll() is None:
                time.sleep(0.05)
            first = self.poll()
            code = self.stop(got[0] if got else signal.SIGINT)
            if first is not None and not got:
                code = first[1] or code
            return code
        finally:
            for s, h in old.items():
                signal.signal(s, h)


def launch(config=None, params_file=None, lockstep=False, domain_id=None, **kwargs) -> int:
    """Run the four nodes until SIGINT/SIGTERM (forwarded) or one exits; returns the exit code."""
    return Launch(config, params_file, lockstep, domain_id, **kwargs).start().wait()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="mgt-twin launch", description=__doc__.split("\n")[0])
    ap.add_argument("--config", help="engine config YAML")
    ap.add_argument("--params-file", help="ROS parameter file (default: config/nodes.yaml)")
    ap.add_argument("--lockstep", action="store_true", help="plant waits for each step's commands")
    ap.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID for all nodes")
    ap.add_argument("--scenario", help="scenario name or YAML (initial state and profiles)")
    ap.add_argument("--no-noise", action="store_true", help="sensor noise off")
    ap.add_argument("--duration", type=float, help="simulated seconds before the plant stops stepping")
    ap.add_argument("--wait-subscribers", type=int, help="lockstep: subscribers per truth topic before start")
    ap.add_argument("--initial-speed-frac", type=float, help="steady start speed fraction (no scenario)")
    ap.add_argument("--clock-rate", type=float, help="run on /clock at this many times real time (clock node, "
                                                    "use_sim_time for all)")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NODE:NAME:=VALUE",
                    help="set one node parameter, e.g. plant:truth_history_depth:=50000 (repeatable; "
                         f"nodes: {', '.join(NODE_NAMES.values())})")
    a = ap.parse_args(argv)
    return launch(a.config, a.params_file, a.lockstep, a.domain_id, scenario=a.scenario,
                  noise=False if a.no_noise else None, duration_s=a.duration, wait_subscribers=a.wait_subscribers,
                  initial_speed_frac=a.initial_speed_frac, clock_rate=a.clock_rate, extra=parse_params(a.param))


def parse_params(items) -> dict:
    """``["plant:duration_s:=10", ...]`` -> ``{"plant_node": {"duration_s": "10"}, ...}``.

    A malformed item or an unknown node is a :class:`mgt_twin.errors.UserError` naming it;
    the parameter name and value are checked by the node itself (one-line error, exit 2)."""
    from ..errors import UserError
    by_name = {v: k for k, v in NODE_NAMES.items()}
    out: dict = {}
    for item in items:
        node, sep, rest = item.partition(":")
        name, sep2, value = rest.partition(":=")
        if not (sep and sep2 and node and name):
            raise UserError("command line", "--param", "NODE:NAME:=VALUE, e.g. plant:duration_s:=10", item)
        if node not in by_name:
            raise UserError("command line", f"--param {item}", f"a node out of {', '.join(by_name)}", node)
        out.setdefault(by_name[node], {})[name] = value
    return out


if __name__ == "__main__":
    raise SystemExit(main())
