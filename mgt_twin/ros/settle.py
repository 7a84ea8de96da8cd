"""The settle time of a lockstep (re)start, kept by a timer made with the node.

A lockstep node started into a running graph receives the history of its transient-local
inputs in one burst; it lets the burst settle for a wall time, then acts on the newest
sample (the IRB, fuel and sensor nodes' *Start* / *Restarts*).  The wait is not a timer
created inside the subscription callback that sees the first sample of the burst and
cancelled in its own callback: timers created, cancelled or reset at run time are where
the events executors have had their races (rclcpp's reports 2177, 2803 and 2889: an
entity added under load whose event is dropped, a one-shot timer created in an
overrunning callback never run, a heap left unordered by a reset), and a lost settle
timer would leave the node alive and silent.  So a single periodic timer, created with
the node on the steady clock and never cancelled, polls a deadline that the callbacks
only set and clear.  (A silent respawned node is better explained by Fast DDS's
shared-memory transport, ``docs/benchmarks.md`` "ROS transport", which
``config/fastdds_localhost.xml`` keeps out of the data path; a lost timer has not been
observed.)
"""
from __future__ import annotations

import time

POLL_FRACTION = 0.25     # poll period as a fraction of the settle time: the wait ends <= 25 % late
POLL_MIN_S = 0.01        # s; a settle time of 0 ends at the next poll
POLL_MAX_S = 0.1         # s


class SettleWait:
    """Calls ``on_due()`` every ``settle_s`` (wall) from :meth:`start` until :meth:`stop`.

    ``on_due`` decides: it calls :meth:`stop` when it has acted, or returns and is called
    again one settle time later (the fuel and IRB nodes wait for a live reading that way).
    The poll runs in the node's executor behind the callbacks queued before it, so the
    samples of a burst that arrived up to one poll period before the deadline are in when
    ``on_due`` runs.
    """

    def __init__(self, node, settle_s: float, on_due):
        from rclpy.clock import Clock, ClockType
        self.settle_s = float(settle_s)
        self._on_due = on_due
        self._due: float | None = None
        self.polls = 0                  # periods elapsed since start (the callers' retry count)
        self.called_at: float | None = None     # monotonic time of the poll that called on_due last
        poll = min(max(self.settle_s * POLL_FRACTION, POLL_MIN_S), POLL_MAX_S)
        node.create_timer(poll, self._poll, clock=Clock(clock_type=ClockType.STEADY_TIME))

    @property
    def running(self) -> bool:
        return self._due is not None

    def start(self) -> None:
        """Begin the wait (no effect if it is running)."""
        if self._due is None:
            self._due = time.monotonic() + self.settle_s
            self.polls = 0

    def stop(self) -> None:
        self._due = None

    def _poll(self) -> None:
        now = time.monotonic()
        if self._due is None or now < self._due:
            return
        self._due = now + self.settle_s      # the next period, unless on_due stops it
        self.called_at = now                 # one clock reading: calls are >= settle_s apart by it
        self.polls += 1
        self._on_due()


RUN_START_POLLS = 2      # settle periods a burst's newest sample must stay step 0 to count as the run's start
RUN_START_MAX_POLLS = 60  # settle periods after which it counts anyway (0.3 s each: 18 s)


def run_start_pending(burst, polls: int, have_reading: bool, max_polls: int = RUN_START_MAX_POLLS) -> bool:
    """True while a lockstep node cannot yet tell a burst whose newest sample is step 0
    from the start of the run (the IRB and fuel nodes' ``_settled`` then wait a period more).

    At the start of a run the plant waits at step 0 for the loop's answers: step 0's is
    the only sample, and no reading of the plant's outputs exists yet (those are published
    after a step).  A node restarted into a young run -- younger than its reader's depth --
    sees step 0 first as well, because its history burst starts there; should the rest of
    the burst come a settle period late (under load), a restarted fuel controller would
    answer step 0 as the start, from the run's initial state: not bumpless.  So step 0 counts as the start only once it
    stayed the newest for ``RUN_START_POLLS`` settle periods with no reading in (a reading
    means the plant has stepped: wait for the burst's newer samples), and after
    ``max_polls`` periods in any case.
    """
    return (burst is not None and burst[1] == 0 and polls < max_polls
            and (polls < RUN_START_POLLS or have_reading))
