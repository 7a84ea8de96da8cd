"""Lockstep pairing of the plant's command inputs with its steps (plain Python, no rclpy).

In lockstep the plant steps only when it has the answers to the step's head: the IRB's
generator power for every step, the fuel controller's command at every sample.  The
command topics are std_msgs/Float64 in the contract (no stamp), so an answer is paired
with its step by order (reliable QoS with a deep queue, and every controller answers each
input exactly once); a stamped type is paired by stamp instead (stale ones dropped).

One :class:`CommandChannel` per input holds that pairing and what happens when the
sender is lost (its node died, or it has nothing to answer):

``paired``  normal: the next queued (or the stamped) command answers step k;
``lost``    nothing is awaited; the plant steps on with its safe action
            (:mod:`mgt_twin.ros.safe_action`);
``latest``  the sender is back after a loss.  Pairing by order is gone (the plant
            stepped on without it, a restarted controller answers the newest input
            only), so each command is applied as it arrives and the plant waits at a due
            step for one that arrived since the previous due step (``fresh``) -- up to
            the node's timeout, after which the channel is lost again.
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

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def put(self, value: float, step: int | None = None) -> bool:
        """One command received; True if it is to be applied now (not paired: ``lost`` /
        ``latest``), False if queued for its step."""
        if self.mode != PAIRED:
            self.arrivals += 1
            self.mode = LATEST
            return True
        if step is None:
            self.queue.append(float(value))
        else:
            self.stamped[step] = float(value)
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
            for old in [i for i in st if i < k]:
                del st[old]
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
