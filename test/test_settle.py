"""mgt_twin.ros.settle.SettleWait: the lockstep restart's settle time, kept by one timer
made with the node (never created, cancelled or reset at run time).

In a node of its own (leased ROS_DOMAIN_ID, localhost), spun by the nodes' executor:
nothing is called before ``start``; ``on_due`` comes one settle time after it (not
before, and not pushed back by a second ``start``); it is called again each settle time
until it stops the wait; and the node's timers are the same before and after.
"""
from __future__ import annotations

import time

import pytest

from mgt_twin.ros.domain import DomainLease

SETTLE_S = 0.2


@pytest.fixture
def node():
    from mgt_twin.ros.runtime import LocalNode
    lease = DomainLease()
    ln = LocalNode("settle_probe", lease.domain_id)
    yield ln
    ln.close()
    lease.close()


def _spin(ln, seconds: float, until=None) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end and not (until and until()):
        ln.ex.spin_once(timeout_sec=0.02)


def test_settle_wait_calls_after_the_settle_time_until_stopped(node):
    from mgt_twin.ros.settle import SettleWait
    calls: list[float] = []
    keep = {"periods": 3}

    def on_due():
        # the poll's own clock reading: one read later in the callback can come before the
        # deadline the poll set by as much as the callback took to get there
        calls.append(w.called_at)
        if w.polls >= keep["periods"]:
            w.stop()

    w = SettleWait(node.node, SETTLE_S, on_due)
    timers = len(list(node.node.timers))
    _spin(node, 3 * SETTLE_S)
    assert calls == [] and not w.running, "called before start"

    t0 = time.monotonic()
    w.start()
    _spin(node, 0.5 * SETTLE_S)
    w.start()                                   # running: the deadline stays where it was
    _spin(node, 30.0, until=lambda: not w.running)
    assert not w.running, f"the wait never ended: {len(calls)} calls"
    assert len(calls) == keep["periods"], calls
    assert calls[0] - t0 >= SETTLE_S, f"first call {calls[0] - t0:.3f} s after start"
    gaps = [b - a for a, b in zip(calls, calls[1:])]
    assert all(g >= SETTLE_S for g in gaps), gaps
    _spin(node, 3 * SETTLE_S)
    assert len(calls) == keep["periods"], "called after stop"

    keep["periods"] = 1                         # a second wait in the same node
    t1 = time.monotonic()
    w.start()
    _spin(node, 30.0, until=lambda: not w.running)
    assert len(calls) == 4 and calls[-1] - t1 >= SETTLE_S, calls
    assert len(list(node.node.timers)) == timers, "a timer was created at run time"


def test_run_start_pending_tells_a_young_run_s_burst_from_the_start():
    """run_start_pending: a burst whose newest sample is step 0 waits a second settle period,
    and with a reading of the plant's outputs in (the run is under way) waits for newer
    samples, up to the limit; a newer sample, or no burst, never waits here."""
    from mgt_twin.ros.settle import RUN_START_MAX_POLLS, RUN_START_POLLS, run_start_pending
    step0, later = (850.0, 0, 0), (850.0, 590, 59_000_000_00)
    assert RUN_START_POLLS == 2
    assert run_start_pending(step0, 1, False)                      # first period: the rest may come
    assert not run_start_pending(step0, RUN_START_POLLS, False)    # stayed step 0, no reading: the start
    assert run_start_pending(step0, RUN_START_POLLS, True)         # a reading: a running graph, wait
    assert run_start_pending(step0, RUN_START_MAX_POLLS - 1, True)
    assert not run_start_pending(step0, RUN_START_MAX_POLLS, True)  # the limit: step 0 after all
    assert not run_start_pending(later, 1, False) and not run_start_pending(later, 1, True)
    assert not run_start_pending(None, 1, True)
    assert not run_start_pending(step0, 3, True, max_polls=3)
