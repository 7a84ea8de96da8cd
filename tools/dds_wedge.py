"""Does a SIGKILLed DDS peer wedge a live one?  Kill loops on this host's Fast DDS.

    python tools/dds_wedge.py --kill receiver --rounds 40          # the shipped profile (UDP loopback)
    python tools/dds_wedge.py --kill sender --rounds 40 --shm      # rmw_fastrtps' LOCALHOST default (+ shared memory)

Processes of one leased ROS_DOMAIN_ID, localhost discovery, 13 reliable transient-local
Float64 topics (the loop QoS of the nodes, ``mgt_twin.ros.messages.loop_qos``), each
sender flooding them as fast as it can:

``--kill receiver``  one sender; each round a new receiver starts, receives, and is
                     SIGKILLed at a random moment.  Wedged: the sender's count stops.
``--kill sender``    one receiver and a steady sender; each round a second sender starts
                     and is SIGKILLed at a random moment.  Wedged: the steady sender's
                     count stops, or the receiver's.

Also reported, not counted as a wedge: a new receiver that got nothing within
``--recv-wait`` s (discovery slow under load, or a receiver starved for good).  Ends at
the first wedge (exit 1) or after ``--rounds`` (exit 0).  Every child is in a process
group of its own and killed at the end, also on Ctrl-C.  What it shows and what the
project changed for it: ``docs/benchmarks.md``, "ROS transport".
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

TOPICS = 13
REPORT_S = 0.25          # children print their count this often
PROGRESS_S = 2.0         # a count that does not move for this long after a kill: wedged


def _child(role: str) -> None:
    from std_msgs.msg import Float64

    from mgt_twin.ros.messages import loop_qos
    from mgt_twin.ros.runtime import LocalNode
    ln = LocalNode(f"wedge_{role}_{os.getpid()}", int(os.environ["ROS_DOMAIN_ID"]))
    n = [0]
    t_next = time.monotonic() + REPORT_S
    if role == "send":
        pubs = [ln.node.create_publisher(Float64, f"wedge{i}", loop_qos(latched=True)) for i in range(TOPICS)]
        m = Float64()
        while True:
            for p in pubs:
                m.data = float(n[0])
                p.publish(m)
            n[0] += 1
            if n[0] % 10 == 0:
                time.sleep(0.002)
            if time.monotonic() > t_next:
                print(n[0], flush=True)
                t_next += REPORT_S
    for i in range(TOPICS):
        ln.node.create_subscription(Float64, f"wedge{i}", lambda _m: n.__setitem__(0, n[0] + 1),
                                    loop_qos(latched=True))
    while True:
        ln.ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > t_next:
            print(n[0], flush=True)
            t_next += REPORT_S


class Child:
    """A role in a process group of its own; ``count()`` = the last number it printed."""

    def __init__(self, role: str, env: dict, log_dir: Path):
        self.log = log_dir / f"{role}_{time.monotonic_ns()}.log"
        self.fh = open(self.log, "w")
        self.p = subprocess.Popen([sys.executable, __file__, "--role", role], env=env, stdout=self.fh,
                                  stderr=subprocess.STDOUT, start_new_session=True)

    def count(self) -> int:
        lines = [x for x in self.log.read_text().split() if x.isdigit()]
        return int(lines[-1]) if lines else 0

    def moves(self, seconds: float = PROGRESS_S) -> bool:
        a = self.count()
        time.sleep(seconds)
        return self.count() > a

    def kill(self) -> None:
        try:
            os.killpg(self.p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.p.wait()
        self.fh.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--kill", choices=("receiver", "sender"), default="receiver")
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--shm", action="store_true", help="no profile: rmw_fastrtps' LOCALHOST transports (+ SHM)")
    ap.add_argument("--recv-wait", type=float, default=10.0, help="s a new receiver may take to receive")
    ap.add_argument("--role", choices=("send", "recv"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.role:
        _child(a.role)
        return 0
    from mgt_twin.ros.domain import PROFILE_ENV, DomainLease, ros_env
    tmp = Path(tempfile.mkdtemp(prefix="dds_wedge_"))
    kids: list[Child] = []
    with DomainLease() as dom:
        env = ros_env(dom)
        if a.shm:
            empty = tmp / "no_profile.xml"
            empty.write_text('<?xml version="1.0"?>\n<dds xmlns="http://www.eprosima.com"><profiles>'
                             '<participant profile_name="unused"/></profiles></dds>\n')
            env[PROFILE_ENV] = str(empty)
        print(f"domain {dom}, {PROFILE_ENV}={env[PROFILE_ENV]}, kill the {a.kill}", flush=True)
        try:
            steady = Child("send", env, tmp)
            kids.append(steady)
            recv = None
            if a.kill == "sender":
                recv = Child("recv", env, tmp)
                kids.append(recv)
            silent = 0
            for r in range(1, a.rounds + 1):
                victim = Child("recv" if a.kill == "receiver" else "send", env, tmp)
                kids.append(victim)
                watch = victim if a.kill == "receiver" else recv
                base = watch.count()
                t0 = time.monotonic()
                while watch.count() <= base and time.monotonic() - t0 < a.recv_wait:
                    time.sleep(REPORT_S)
                got = watch.count() > base
                silent += not got
                time.sleep(random.uniform(0.3, 1.5))
                victim.kill()
                kids.remove(victim)
                ok_send = steady.moves()
                ok_recv = True if recv is None else recv.moves()
                print(f"round {r}: {'received' if got else 'NOTHING received in %g s' % a.recv_wait}; "
                      f"after the kill the sender {'goes on' if ok_send else 'is WEDGED'}"
                      + ("" if recv is None else f", the receiver {'goes on' if ok_recv else 'is WEDGED'}"),
                      flush=True)
                if not (ok_send and ok_recv):
                    print(f"wedged after {r} kills ({silent} rounds without data)")
                    return 1
            print(f"no wedge in {a.rounds} kills ({silent} rounds without data)")
            return 0
        finally:
            for k in kids:
                k.kill()


if __name__ == "__main__":
    raise SystemExit(main())
