"""Lockstep pairing of the plant's command inputs with its steps (plain Python, no rclpy).

In lockstep the plant steps only when it has the answers to the step's head: the IRB's
generator power for every step, the fuel controller's command at every sample.  A
command of a stamped type (the IRB's JointState in the contract) carries the stamp of
the step it answers and is paired by stamp; an unstamped one (the fuel controller's
std_msgs/Float64) is paired by order (reliable QoS with a deep queue, and every
controller answers each input exactly once).

One :class:`CommandChannel` per input holds that pairing and what happens when the
sender is lost (its node died, or it has nothing to answer):

``paired``  normal: the next queued (or the stamped) command answers step k;
``lost``    nothing is awaited; the plant steps on with its safe action
            (:mod:`mgt_twin.ros.safe_action`);
``latest``  an unstamped sender is back after a loss.  Pairing by order is gone (the
            plant stepped on without it, a restarted controller answers the newest
            input only), so each command is applied as it arrives and the plant waits
            at a due step for one that arrived since the previous due step (``fresh``)
            -- up to the node's timeout, after which the channel is lost again.

A stamped sender that is back goes straight to ``paired``: the plant waits for the
answer to the step it is at and drops answers to older steps (``dropped`` counts them).
That is what makes the hand-back after a stall safe.  A controller whose link stalled
meets a backlog of the samples the plant published meanwhile, and DDS delivers it in
pieces (what the reader's socket held, then the writer's resends), so even a reader that
takes only the newest queued sample answers old ones for a while.  Applied as they
arrive, those answers close the loop on a speed seconds old: seen driving the shaft from
80 to 108-116 krpm after a speed step (``test_launch_faults.py::test_irb_stall...``).
Paired by stamp, an answer to an old step cannot act, and the plant does not step until
the controller has caught up with it.
"""
from __future__ import annotations

import collections

PAIRED, LOST, LATEST = "sample", "lost", "latest"


class CommandChannel:
    """Pairing state of one command input; ``every`` = steps between its due steps."""

    def __init__(self, every: int = 1):
        self.every = int(every)
        self.reset()

    def reset(self) -> None:
        """Fresh pairing (the plant starts): drop anything received before its first head."""
        self.mode = PAIRED
        self.queue: collections.deque = collections.deque()
        self.stamped: dict[int, float] = {}
        self.arrivals = self.seen = 0
        self.dropped = 0             # stamped answers to steps already taken, dropped

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def put(self, value: float, step: int | None = None) -> bool:
        """One command received; True if it is to be applied now (unstamped and not
        paired: ``lost`` / ``latest``), False if held for its step.  A stamped command
        always waits for its step (and ends a loss: see the module docstring)."""
        if step is not None:
            self.mode = PAIRED
            self.stamped[step] = float(value)
            return False
        if self.mode != PAIRED:
            self.arrivals += 1
            self.mode = LATEST
            return True
        self.queue.append(float(value))
        return False

    def have(self, k: int) -> bool:
        """Paired: the answer for step k is in."""
        return (k in self.stamped) or bool(self.queue)

    def fresh(self) -> bool:
        """Latest: a command arrived since the last due step."""
        return self.arrivals > self.seen

    def ready(self, k: int) -> bool:
        """This input does not hold step k back."""
        if not self.due(k) or self.mode == LOST:
            return True
        if self.mode == PAIRED:
            return self.have(k)
        return self.fresh()

    def take(self, k: int) -> float | None:
        """Paired: the answer for step k (None if none).  Otherwise mark the due step
        consumed (the value was applied on arrival) and return None."""
        if self.mode != PAIRED:
            if self.due(k):
                self.seen = self.arrivals
            return None
        st = self.stamped
        if st:
            old = [i for i in st if i < k]
            self.dropped += len(old)
            for i in old:
                del st[i]
            if k in st:
                return st.pop(k)
        return self.queue.popleft() if self.queue else None

    def lose(self) -> bool:
        """The sender is lost: await nothing; True if it was not lost already."""
        was = self.mode
        self.mode = LOST
        self.queue.clear()
        self.stamped.clear()
        self.seen = self.arrivals
        return was != LOST
