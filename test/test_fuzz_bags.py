"""Byte flips in a shipped bag: refused with one clear line, or read exactly as unflipped.

100 copies of ``bags/hot_start_clean`` (200 others in ``make test-long``), each with one bit of its MCAP file flipped at a
position drawn with a fixed seed.  Each copy must either be refused with a one-line
:class:`~mgt_twin.errors.BagError` (CRC mismatch, a damaged record) -- no other exception,
no hang -- or give a :class:`BenchRecord` identical to the original's, so every score
``compare`` computes from it is unchanged (``compare`` is a pure function of the record
and the config: an accepted flip with an identical record cannot move a score).  The
shipped bags carry chunk, data-section and summary CRCs (``bags/README.md``).
"""
from __future__ import annotations

import shutil
import signal
import time

import numpy as np
import pytest
from conftest import ROOT

from mgt_twin.errors import BagError
from mgt_twin.io.bag import read_bag

BAG = ROOT / "bags" / "hot_start_clean"
COPIES = 100
SEED = 20240901
HANG_S = 20.0              # one read takes ~0.5 s; 40x that is a hang


def _same(a, b) -> bool:
    if a.n != b.n or not np.array_equal(a.time, b.time) or a.start_ns != b.start_ns:
        return False
    for d1, d2 in ((a.signals, b.signals), (a.mask, b.mask), (a.commands, b.commands)):
        if d1.keys() != d2.keys() or not all(np.array_equal(d1[k], d2[k], equal_nan=True) for k in d1):
            return False
    return a.gaps == b.gaps


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


def test_shipped_bag_has_crcs(cfg):
    rec = read_bag(BAG, cfg)
    f = rec.integrity["files"][0]
    assert f["chunks"] >= 1 and f["chunk_crcs"] == f["chunks"] and f["data_crc"] and f["summary_crc"], (
        "bags/hot_start_clean has no CRCs: rewrite the shipped bags (tools/add_bag_crcs.py, bags/README.md)")


@pytest.mark.parametrize("copies, seed", [pytest.param(COPIES, SEED, id=str(COPIES)),
                                           pytest.param(2 * COPIES, SEED + 1, id=str(2 * COPIES), marks=pytest.mark.long)])
def test_byte_flips(cfg, tmp_path, copies, seed):
    ref = read_bag(BAG, cfg)
    mcap = next(BAG.glob("*.mcap"))
    data = mcap.read_bytes()
    rng = np.random.default_rng(seed)
    work = tmp_path / "bag"
    shutil.copytree(BAG, work)
    target = work / mcap.name
    outcome = {"refused": 0, "accepted_same": 0}
    bad: list[str] = []
    old = signal.signal(signal.SIGALRM, _alarm)
    t0 = time.monotonic()
    try:
        for i in range(copies):
            pos = int(rng.integers(len(data)))
            bit = int(rng.integers(8))
            flipped = bytearray(data)
            flipped[pos] ^= 1 << bit
            target.write_bytes(bytes(flipped))
            signal.setitimer(signal.ITIMER_REAL, HANG_S)
            try:
                rec = read_bag(work, cfg)
            except BagError as exc:
                msg = str(exc)
                if "\n" in msg or not msg.startswith(str(work)):
                    bad.append(f"flip {i} at {pos}: not one line naming the bag: {msg!r}")
                outcome["refused"] += 1
                continue
            except _Hang:
                bad.append(f"flip {i} at byte {pos} bit {bit}: hang (> {HANG_S} s)")
                continue
            except Exception as exc:      # noqa: BLE001 - what the test is looking for
                bad.append(f"flip {i} at byte {pos} bit {bit}: {type(exc).__name__}: {exc}")
                continue
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
            if _same(rec, ref):
                outcome["accepted_same"] += 1
            else:
                bad.append(f"flip {i} at byte {pos} bit {bit}: accepted with changed data")
    finally:
        signal.signal(signal.SIGALRM, old)
    elapsed = time.monotonic() - t0
    assert not bad, bad[:10]
    assert outcome["refused"] + outcome["accepted_same"] == copies
    print(f"{copies} flips: {outcome} in {elapsed:.1f} s")


@pytest.mark.parametrize("where", ["first chunk", "summary", "footer"])
def test_flip_in_each_section_is_refused(cfg, tmp_path, where):
    """One flip in each CRC-covered part of the file: chunk data, the summary, the footer's offsets."""
    mcap = next(BAG.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    import struct
    summary_start = struct.unpack_from("<Q", data, len(data) - 8 - 20)[0]
    pos = {"first chunk": 200, "summary": summary_start + 12, "footer": len(data) - 8 - 12}[where]
    data[pos] ^= 0x04
    work = tmp_path / "bag"
    shutil.copytree(BAG, work)
    (work / mcap.name).write_bytes(bytes(data))
    with pytest.raises(BagError) as ei:
        read_bag(work, cfg)
    assert "\n" not in str(ei.value)
