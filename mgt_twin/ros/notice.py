"""The launcher's lost-node notice to the plant, over a pipe as well as on /diagnostics.

``mgt-twin launch`` reports a node that exits on /diagnostics (status ``mgt_twin/launcher``),
and the plant starts the matching safe action when it reads that report.  Over DDS the
report can arrive a whole second late.  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` makes
rmw_fastrtps install Fast DDS's shared-memory transport itself, with its default settings
(``FASTDDS_BUILTIN_TRANSPORTS`` and XML profiles do not reach it: checked in this
process's memory maps), and when a process is killed some other process stops sending or
receiving for 1.0 s -- the transport's default ``healthy_check_timeout_ms`` for a port
whose owner does not answer, the likely cause (not traced inside Fast DDS).  Measured
under ``mgt-twin launch`` with the IRB killed 80 times (40 on a quiet machine, 40 beside
two CPU hogs), DDS alone: the plant named the loss 0.02-0.4 s after the kill, but 1.0 s
after it in 2 kills (the launcher's status had reached another subscriber within 0.1 s),
and in 2 more the plant's report itself reached that subscriber 1.0 s late -- the 0.5 s
promise of the fault acceptance (``test/test_launch_faults.py``) broken.
With the pipe, 20 kills beside the same hogs: at most 0.16 s, though 4 of them still had
a DDS stall of the fuel loop.  (The shipped Fast DDS profile, ``config/fastdds_localhost.xml``,
gives every participant UDP loopback locators for its user data, so no shared-memory port
is pushed to -- it does not remove the transport, it takes it out of the data path; kill
loops showed the transport can also wedge a live process for good.  The pipe stays with
that profile: it costs nothing and needs no DDS.)

So the launcher also writes the notice into a pipe it hands to the plant it starts (the
read end's number in ``MGT_TWIN_LAUNCHER_FD``), and the plant polls that pipe on a wall
timer.  A pipe involves no DDS thread: the notice is read within one poll period of the
launcher noticing the exit.  Each notice is one line ``<seq> <lost,...>\\n`` with the
full set of lost nodes (never a difference, so a lost line loses nothing) and a sequence
number that the /diagnostics status carries too (value ``seq``): the plant applies a
notice only if it is newer than the last one applied, so a report delayed on DDS cannot
undo a newer one read from the pipe.  A plant started any other way (``ros2 run``,
``ros2 launch``) has no pipe and relies on /diagnostics and its command timeouts.
"""
from __future__ import annotations

import os

ENV = "MGT_TWIN_LAUNCHER_FD"       # the read end of the notice pipe, in the plant's environment
MAX_READ = 65536                   # bytes read per poll: far more than the notices of a poll period


def encode(seq: int, lost) -> bytes:
    """One notice line: sequence number and the full set of lost node names."""
    return f"{int(seq)} {','.join(lost)}\n".encode()


def decode(line: str) -> tuple[int, tuple[str, ...]]:
    """``"<seq> <a,b>"`` -> ``(seq, ("a", "b"))``; ValueError on anything else."""
    seq, _, names = line.strip().partition(" ")
    return int(seq), tuple(n for n in names.split(",") if n)


class Writer:
    """The launcher's end: a non-blocking write end (the launcher never waits on the plant)."""

    def __init__(self, fd: int):
        os.set_blocking(fd, False)
        self.fd = fd

    def send(self, seq: int, lost) -> bool:
        """Write a notice; False if the plant is gone or not reading (the /diagnostics
        status still carries the same state, so nothing is lost but the shortcut)."""
        if self.fd < 0:
            return False
        try:
            os.write(self.fd, encode(seq, lost))
            return True
        except (BlockingIOError, BrokenPipeError):
            return False

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def pipe() -> tuple[int, Writer]:
    """A new notice pipe: (read end for the child, :class:`Writer`)."""
    r, w = os.pipe()
    return r, Writer(w)


class Reader:
    """The plant's end: ``poll()`` returns the newest complete notice, or None."""

    def __init__(self, fd: int):
        os.set_blocking(fd, False)
        self.fd = fd
        self.buf = b""

    @classmethod
    def from_env(cls, environ=None) -> "Reader | None":
        """The reader of ``MGT_TWIN_LAUNCHER_FD``, or None (started without a launcher,
        or the descriptor is not open in this process)."""
        value = (os.environ if environ is None else environ).get(ENV, "")
        if not value.isdigit():
            return None
        try:
            os.fstat(int(value))
        except OSError:
            return None
        return cls(int(value))

    def poll(self) -> tuple[int, tuple[str, ...]] | None:
        if self.fd < 0:
            return None
        try:
            chunk = os.read(self.fd, MAX_READ)
        except BlockingIOError:
            return None
        if not chunk:                      # the launcher closed its end (it is stopping)
            self.close()
            return None
        self.buf += chunk
        *lines, self.buf = self.buf.split(b"\n")
        newest = None
        for line in lines:
            try:
                newest = decode(line.decode())
            except (ValueError, UnicodeDecodeError):
                continue                   # not ours: ignore, the next full line counts
        return newest

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
