"""Fast DDS shared-memory segments of dead processes: found and removed.

Every rclpy process here creates a Fast DDS shared-memory segment, ``/dev/shm/fastdds_<16
hex>`` (549 KB: the transport's default size), and its lock file ``fastdds_<hex>_el``, which
it holds (``flock``) while it lives.  rmw_fastrtps adds the transport under the LOCALHOST
range whatever the profile says, so the segment is made even though the data path does not
use it (``config/fastdds_localhost.xml``).  A process that ends cleanly removes both; a
SIGKILLed one never does, so every killed node -- the fault tests kill dozens, a user's
crashed node one each time -- leaves 0.55 MB of RAM behind in ``/dev/shm`` until the host
reboots (a day of kill loops and test runs can leave hundreds of them, hundreds of MB).

A segment whose lock file nobody holds belongs to no live process: :func:`clean_dead_segments`
removes it and its lock file, as Fast DDS's own ``fastdds shm clean`` does.  A live owner's
segment is never touched (its lock is held), and a mapping another process still has of a
removed segment stays valid (unlink does not unmap).  Shared-memory *ports*
(``fastdds_port*``) are left alone: none is opened with the shipped profile.

Called by the launcher at its start and after each lost node, and by the tests at the end
of a session.
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

SHM_DIR = Path("/dev/shm")
SEGMENT_GLOB = "fastdds_*_el"        # the lock file of a participant's segment
LOCK_SUFFIX = "_el"


def clean_dead_segments(shm_dir: Path | str = SHM_DIR) -> int:
    """Remove the Fast DDS segments (and lock files) whose lock no process holds; return
    how many were removed.  Never raises: a file another process removes first, or one
    this process may not open, is skipped."""
    removed = 0
    for lock in sorted(Path(shm_dir).glob(SEGMENT_GLOB)):
        if lock.name.startswith("fastdds_port"):
            continue
        try:
            fd = os.open(lock, os.O_RDONLY)
        except OSError:
            continue
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue                     # held: its owner lives
            for f in (lock.with_name(lock.name[:-len(LOCK_SUFFIX)]), lock):
                try:
                    f.unlink()
                except FileNotFoundError:
                    pass
                except OSError:
                    break
            else:
                removed += 1
        finally:
            os.close(fd)
    return removed
