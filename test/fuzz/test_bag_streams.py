"""Fuzz of the bag reader: generated message streams.

Each case writes a bag message by message (``raw_bag`` of ``test_bad_inputs``, from the first
samples of ``bags/hot_start_clean``) with generated edits per topic -- stamps jittered,
jumped forward or back, header stamps skewed from the log time, log times at the ends of the
uint64 range; gaps and whole topics left out; identical and conflicting duplicates; values
replaced by NaN, inf, zero, negatives, unit slips and extremes; a topic of the wrong message
type, an unknown extra topic; rates of 5 to 50 Hz; MCAP with and without CRCs, sqlite3; the file
truncated; metadata.yaml replaced by garbage -- and reads it (with and without ``allow_nan``).

The property: :func:`~mgt_twin.io.bag.read_bag` either raises a one-line
:class:`~mgt_twin.errors.BagError` naming the bag, the topic (or part) and what was expected,
or returns a :class:`~mgt_twin.io.bag.BenchRecord` that accounts for every message written on
every contract topic:

* ``resampling.topics[t].messages`` is the number written, and equals
  ``duplicates_dropped + samples_merged + (grid samples that got a message)``;
* each signal's ``mask`` is True exactly on the grid samples with a finite message, and its
  value there is the mean of those messages (converted to SI) -- nothing changed silently;
  every other sample is masked (``samples_masked``), and every run longer than ``GAP_S`` is
  listed in ``gaps``;
* each command is the last message of its period, held;
* and the accepted stream breaks none of the reader's documented refusals (non-finite samples
  without ``allow_nan``, implausible values, backwards stamps, conflicting duplicates,
  skewed clocks, topics slower than the grid, too short or too long a record).

A case made only of edits that a correct bag may carry (jitter, identical duplicates, short
gaps, small clock skew, faster topics, NaN with ``allow_nan``) must be accepted.
"""
from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path
from typing import NamedTuple
from unittest import mock

import numpy as np
import test_bad_inputs as tbi
from hypothesis import example, given
from hypothesis import strategies as st
from test_bad_inputs import base  # noqa: F401 - the fixture: the first 100 samples of a shipped bag

from fuzz.support import PROFILES, check_one_line, run, time_limit
from mgt_twin.errors import BagError
from mgt_twin.io import bag as bagio
from mgt_twin.io.bag import read_bag
from mgt_twin.model.contract import load_contract
from mgt_twin.units import c_to_k

CON = load_contract()
SIGNALS = {s.topic: name for name, s in CON.signals.items()}
COMMANDS = {t.topic: key for key, t in CON.commands.items()}
TYPES = {**{s.topic: s.msg_type for s in CON.signals.values()}, **{t.topic: t.msg_type for t in CON.commands.values()}}
TOPICS = sorted(TYPES)
STAMPED = ("sensor_msgs/msg/Temperature", "sensor_msgs/msg/FluidPressure", "sensor_msgs/msg/JointState")
MSG_TYPES = sorted(set(TYPES.values()))
REQUIRED = {CON.signals[k].topic for k in bagio.REQUIRED_SIGNALS}
EXTRA = "/mgt/measured/extra_probe"          # not a contract topic: the reader ignores it
S = 1_000_000_000


class Stream(NamedTuple):
    """One generated bag.  ``ops``: (kind, topic, k, arg) edits of message k of a topic (see ``_edit``)."""

    n: int = 20                  # grid samples (0.1 s) the stream spans before its edits
    rate_hz: float = 10.0        # message rate of every topic
    ops: tuple = ()
    allow_nan: bool = False
    storage: str = "mcap"        # mcap | sqlite3
    crcs: bool = True
    read: str = "file"           # file (the bare .mcap) | dir (the bag folder, metadata.yaml and all)
    cut: float | None = None     # truncate the .mcap to this fraction of its bytes
    retype: tuple | None = None  # (topic, message type) written instead of the contract's
    extra: bool = False          # an unknown extra topic
    meta: str | None = None      # metadata.yaml replaced by this text
    topics: tuple | None = None  # the contract topics written (None: all; a bench may log fewer)


SPECIALS = ("nan", "inf", "-inf", "zero", "neg", "x1e5", "/1e5", "max", "-max", "tiny", "ulp", "other")
BENIGN_VALUES = ("ulp", "other")
META = ("", "rosbag2_bagfile_information: 5\n", "[1, 2\n", "rosbag2_bagfile_information: {relative_file_paths: [nope.mcap]}\n",
        "rosbag2_bagfile_information: {compression_mode: file, compression_format: zstd}\n",
        "rosbag2_bagfile_information: {storage_identifier: sqlite3}\n",
        "rosbag2_bagfile_information: {relative_file_paths: 7, custom_data: {mgt_twin: '{bad json'}}\n",
        "\x00\xff garbage", "!!python/object/apply:os.system ['true']\n", "[" * 3000)


def _op(topics):
    topic = st.sampled_from(topics)
    k = st.integers(0, 45)
    benign_ops = st.one_of(
        st.tuples(st.just("drop"), topic, k, st.integers(1, 4)),
        st.tuples(st.just("dup"), topic, k, st.just(0)),
        st.tuples(st.just("jitter"), topic, k, st.floats(-0.45, 0.45)),
        st.tuples(st.just("value"), topic, k, st.sampled_from(BENIGN_VALUES)),
        st.tuples(st.just("skew"), topic, st.just(0), st.integers(-S // 2, S // 2)))
    other_ops = st.one_of(
        st.tuples(st.just("drop"), topic, k, st.integers(1, 30)),
        st.tuples(st.just("drop_all"), topic, st.just(0), st.just(0)),
        st.tuples(st.just("conflict"), topic, k, st.just(0)),
        st.tuples(st.just("value"), topic, k, st.sampled_from(SPECIALS)),
        st.tuples(st.just("value_all"), topic, st.just(0), st.sampled_from(("nan", "inf", "zero", "x1e5"))),
        st.tuples(st.just("jump"), topic, k, st.integers(-600 * S, 600 * S)),
        st.tuples(st.just("jump_all"), st.none(), k, st.one_of(st.integers(0, 600 * S),
                                                               st.integers(7 * 86400 * S, 9 * 86400 * S))),
        st.tuples(st.just("skew"), topic, st.just(0), st.one_of(st.integers(11 * S, 10**6 * S),
                                                                st.integers(-10**6 * S, -11 * S))),
        st.tuples(st.just("stamp"), topic, k, st.sampled_from([0, -2**31 * S, (2**31 - 1) * S, 10 * S])),
        st.tuples(st.just("log"), topic, k, st.sampled_from([0, 1, 2**62, 2**63 - 1, 2**63, 2**64 - 1])),
    )
    return st.one_of(benign_ops, benign_ops, other_ops)


SPEED = (CON.commands["n_ref"].topic, CON.signals["shaft_speed"].topic)
OPTIONAL_TOPICS = [t for t in TOPICS if t not in REQUIRED and t not in SPEED]


@st.composite
def streams(draw) -> Stream:
    storage = draw(st.sampled_from(["mcap"] * 7 + ["sqlite3"]))
    topics = None
    if draw(st.integers(0, 2)):         # two cases in three: a partial instrument set (and a smaller bag)
        topics = sorted({*REQUIRED, *draw(st.sets(st.sampled_from(SPEED), min_size=1)),
                         *draw(st.lists(st.sampled_from(OPTIONAL_TOPICS), max_size=5))})
        if not draw(st.integers(0, 9)):  # and now and then without a topic the twin needs
            topics.remove(draw(st.sampled_from(sorted(REQUIRED))))
        topics = tuple(topics)
    written = topics or TOPICS
    return Stream(
        n=draw(st.one_of(st.integers(16, 24), st.integers(16, 40), st.integers(1, 15))),
        rate_hz=draw(st.sampled_from([10.0, 10.0, 10.0, 10.0, 20.0, 50.0, 12.5, 5.0])),
        topics=topics,
        ops=tuple(draw(st.lists(_op(list(written)), max_size=6))),
        allow_nan=draw(st.booleans()),
        storage=storage,
        crcs=draw(st.sampled_from([True, True, False])),
        read="dir" if storage == "sqlite3" else draw(st.sampled_from(["file", "file", "dir"])),
        cut=draw(st.one_of(st.none(), st.none(), st.none(), st.floats(0.0, 1.0))) if storage == "mcap" else None,
        retype=draw(st.one_of(st.none(), st.none(), st.none(), st.tuples(st.sampled_from(TOPICS), st.sampled_from(MSG_TYPES)))),
        extra=draw(st.booleans()),
        meta=draw(st.one_of(st.none(), st.none(), st.sampled_from(META))),
    )


def benign(case: Stream) -> bool:
    """Only edits a correct bag may carry: it must be read."""
    if case.n < 16 or case.rate_hz == 5.0 or case.cut is not None or case.meta is not None:
        return False
    if case.topics is not None and not (REQUIRED <= set(case.topics) and set(SPEED) & set(case.topics)):
        return False
    if case.retype and case.retype[1] != TYPES[case.retype[0]]:
        return False
    drops: dict[str, int] = {}
    for kind, topic, _k, arg in case.ops:
        if kind == "drop":
            drops[topic] = drops.get(topic, 0) + 1
            if drops[topic] > 1 or arg > case.n // 4:
                return False
        elif kind == "value":
            if arg not in BENIGN_VALUES and not (case.allow_nan and arg in ("nan", "inf", "-inf")):
                return False
        elif kind == "skew":
            if abs(arg) > S // 2:
                return False
        elif kind not in ("dup", "jitter"):
            return False
    return True


# ----------------------------------------------------------------------------- writing the stream
def _special(v: float, what: str, rec_vals: np.ndarray, k: int) -> float:
    return {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "zero": 0.0, "neg": -abs(v) - 1.0, "x1e5": v * 1e5,
            "/1e5": v / 1e5, "max": 1.7976931348623157e308, "-max": -1.7976931348623157e308, "tiny": 5e-324,
            "ulp": v * (1 + 1e-9), "other": float(rec_vals[(k * 7 + 3) % len(rec_vals)])}[what]


def write_stream(case: Stream, rec, folder: Path):
    """Write ``case``; returns (bag path to read, {topic: [(reader stamp, log time, value)]} as written)."""
    step = int(round(1e9 / case.rate_hz))
    n_msgs = max(1, int(round(case.n * case.rate_hz / 10.0)))
    per: dict[str, list] = {}
    jumps = []
    for op in case.ops:
        if op[0] == "jump_all":
            jumps.append(op)
        else:
            per.setdefault(op[1], []).append(op)
    streams = {t: np.asarray(v, float) for t, _m, v in tbi._streams(rec)}
    written: dict[str, list] = {}
    mtypes = dict(TYPES)
    if case.retype:
        mtypes[case.retype[0]] = case.retype[1]
    if case.extra:
        mtypes[EXTRA] = "std_msgs/msg/Float64"

    def edit(topic, k, s, lg, v):
        ops = per.get(topic, [])
        for kind, _t, kk, arg in ops:
            if kind == "value" and kk == k or kind == "value_all":
                v = _special(v, arg, streams.get(topic, np.array([v])), k)
        if any(o[0] == "drop_all" or (o[0] == "drop" and o[2] <= k < o[2] + o[3]) for o in ops):
            return []
        shift = sum(o[3] for o in ops if o[0] == "jump" and k >= o[2]) + sum(o[3] for o in jumps if k >= o[2])
        shift += sum(int(o[3] * step) for o in ops if o[0] == "jitter" and o[2] == k)
        s2, lg2 = s + shift, lg + shift
        s2 += sum(o[3] for o in ops if o[0] == "skew")
        for kind, _t, kk, arg in ops:
            if kind == "stamp" and kk == k:      # a header stamp of its own (an unset or foreign clock)
                s2 = arg
        for kind, _t, kk, arg in ops:
            if kind == "log" and kk == k:
                lg2 = arg if case.storage == "mcap" else min(arg, 2**62)
        items = [(s2, lg2, v)]
        if any(o[0] == "dup" and o[2] == k for o in ops):
            items.append((s2, lg2, v))
        if any(o[0] == "conflict" and o[2] == k for o in ops):
            items.append((s2, lg2, (not v) if mtypes[topic] == "std_msgs/msg/Bool" else v * 1.001 + 1.0))
        mtype = mtypes[topic]
        for st_, lg_, val in items:
            wire = float(bool(val)) if mtype == "std_msgs/msg/Bool" else float(val)
            written.setdefault(topic, []).append((st_ if mtype in STAMPED else lg_, lg_, wire))
        return items

    real_streams = tbi._streams

    def retyped(r):
        out = [(t, mtypes[t], v) for t, _m, v in real_streams(r) if case.topics is None or t in case.topics]
        if case.extra:
            out.append((EXTRA, "std_msgs/msg/Float64", out[0][2]))
        return out

    path = folder / "bag"
    with mock.patch.object(tbi, "_streams", retyped):
        tbi.raw_bag(path, rec, n=n_msgs, rate_hz=case.rate_hz, edit=edit, storage=case.storage, crcs=case.crcs)
    if case.storage == "mcap":
        mcap = next(path.glob("*.mcap"))
        if case.cut is not None:
            data = mcap.read_bytes()
            mcap.write_bytes(data[:int(case.cut * len(data))])
    if case.meta is not None:
        (path / "metadata.yaml").write_bytes(case.meta.encode("utf-8", "surrogateescape"))
    target = path if case.read == "dir" else next(path.glob("*.mcap"))
    return target, written


# ----------------------------------------------------------------------------- the accounting
def check_record(rec, case: Stream, written: dict, cfg) -> None:
    fs = cfg["sensors.sample_rate_hz"]
    sample_ns = int(round(1e9 / fs))
    gap_samples = int(round(bagio.GAP_S * 1e9 / sample_ns))
    present = {t: w for t, w in written.items() if t in TYPES and w}
    # the accepted stream breaks none of the reader's documented refusals
    assert REQUIRED <= set(present), f"read without {REQUIRED - set(present)}"
    assert case.retype is None or case.retype[1] == TYPES[case.retype[0]] or case.retype[0] not in present, case.retype
    for t, w in present.items():
        stamps = np.array([x[0] for x in w], np.int64)
        vals = np.array([x[2] for x in w])
        logs = np.array([x[1] for x in w], float)         # MCAP log times are uint64: floats hold them all
        assert np.all(np.diff(stamps) >= 0), f"{t}: read with stamps going backwards"
        assert case.allow_nan or np.isfinite(vals).all(), f"{t}: read non-finite samples without allow_nan"
        rng = (CON.signals[SIGNALS[t]] if t in SIGNALS else CON.commands[COMMANDS[t]]).plausible
        if rng is not None:
            fin = vals[np.isfinite(vals)]
            assert np.all((fin >= rng[0]) & (fin <= rng[1])), f"{t}: read implausible values {fin.min()}..{fin.max()}"
        same = np.flatnonzero(np.diff(stamps) == 0)
        assert all(vals[j] == vals[j + 1] or (np.isnan(vals[j]) and np.isnan(vals[j + 1])) for j in same), \
            f"{t}: read conflicting duplicates"
        assert abs(float(np.median(stamps.astype(float) - logs)) / 1e9) <= bagio.MAX_STAMP_SKEW_S, f"{t}: read a skewed clock"
    t0 = min(w[0][0] for w in present.values())     # stamps never go backwards: the first is the least
    t1 = max(w[-1][0] for w in present.values())
    n = (t1 - t0 + sample_ns // 2) // sample_ns + 1
    assert rec.start_ns == t0 and rec.n == n, (rec.start_ns, t0, rec.n, n)
    assert n >= bagio.MIN_SAMPLES and (t1 - t0) / 1e9 <= bagio.MAX_DURATION_S
    topics = rec.resampling["topics"]
    assert set(topics) == set(present), set(topics) ^ set(present)
    want_gaps = []
    for t, w in present.items():
        info = topics[t]
        assert info["messages"] == len(w), (t, info, len(w))
        keep = [w[i] for i in range(len(w))
                if not (i + 1 < len(w) and w[i + 1][0] == w[i][0]
                        and (w[i + 1][2] == w[i][2] or (math.isnan(w[i][2]) and math.isnan(w[i + 1][2]))))]
        assert info["duplicates_dropped"] == len(w) - len(keep), (t, info)
        bins: dict[int, list[float]] = {}
        for stamp, _lg, v in keep:
            bins.setdefault((stamp - t0 + sample_ns // 2) // sample_ns, []).append(v)
        assert all(0 <= b < n for b in bins)
        assert info["samples_merged"] == sum(len(v) - 1 for v in bins.values()), (t, info)
        # every message: a sample of its own, merged into one (counted) or a duplicate dropped (counted)
        assert info["messages"] == info["duplicates_dropped"] + info["samples_merged"] + len(bins)
        if len(keep) > 1:
            period = float(np.median(np.diff([x[0] for x in keep])))
            assert period <= bagio.SLOW_FACTOR * sample_ns, f"{t}: read a topic slower than the grid"
        empty = np.ones(n, bool)
        empty[list(bins)] = False
        edges = np.flatnonzero(np.diff(np.concatenate([[0], empty.astype(np.int8), [0]])))
        want_gaps += [(t, int(b - a)) for a, b in zip(edges[::2], edges[1::2]) if b - a > gap_samples]
        if t in SIGNALS:
            name = SIGNALS[t]
            mask = np.zeros(n, bool)
            value = np.full(n, np.nan)
            for b, vs in bins.items():
                fin = [x for x in vs if math.isfinite(x)]
                if fin:
                    mask[b] = True
                    value[b] = sum(fin) / len(fin)
            assert np.array_equal(rec.mask[name], mask), f"{name}: mask differs from the messages written"
            assert rec.samples_masked[name] == n - mask.sum()
            got = rec.signals[name]
            want = CON.signals[name].to_si(value)
            assert np.all(np.isnan(got[~mask])), f"{name}: a value where no finite message was"
            assert np.allclose(got[mask], want[mask], rtol=1e-12, atol=0), f"{name}: values changed silently"
        else:
            key = COMMANDS[t]
            last = np.full(n, np.nan)
            for b, vs in bins.items():
                last[b] = vs[-1]
            good = np.flatnonzero(np.isfinite(last))
            assert len(good), f"{t}: read without a finite set point"
            held = last[good][np.clip(np.searchsorted(good, np.arange(n), side="right") - 1, 0, None)]
            name = {"n_ref": "n_ref_rpm", "tot_ref": "tot_ref_k", "fuel_mode": "fuel_closed_loop",
                    "fuel_open_loop": "fuel_open_loop_kg_s"}[key]
            want = c_to_k(held) if key == "tot_ref" else held
            assert np.allclose(rec.commands[name], want, rtol=1e-12, atol=0), f"{name}: set points changed silently"
    assert sorted((g["topic"], g["samples"]) for g in rec.gaps) == sorted(want_gaps), (rec.gaps, want_gaps)
    assert rec.resampling["samples_merged"] == sum(v["samples_merged"] for v in topics.values())
    assert rec.resampling["duplicates_dropped"] == sum(v["duplicates_dropped"] for v in topics.values())
    absent = [SIGNALS[t] if t in SIGNALS else "cmd:" + COMMANDS[t] for t in TYPES if t not in present]
    assert sorted(rec.missing) == sorted(absent), (rec.missing, absent)
    for name in CON.signals:
        if name not in rec.missing:
            continue
        assert not rec.mask[name].any() and np.isnan(rec.signals[name]).all(), name
    assert np.isfinite(rec.commands["n_ref_rpm"]).all(), "N_ref has non-finite samples"
    assert rec.commands["n_ref_rpm"].shape == (n,) and rec.time.shape == (n,)


def check_stream(case: Stream, rec0, cfg) -> str:
    folder = Path(tempfile.mkdtemp(prefix="fuzzbag"))
    try:
        with time_limit(what="write and read a bag"):
            target, written = write_stream(case, rec0, folder)
            try:
                rec = read_bag(target, cfg, allow_nan=case.allow_nan)
            except Exception as exc:    # noqa: BLE001 - the property: a one-line BagError naming the bag
                msg = check_one_line(exc, folder / "bag", kind=BagError)
                assert not benign(case), f"a bag with only benign edits was refused: {msg}"
                return "refused"
        check_record(rec, case, written, cfg)
        return "read"
    finally:
        shutil.rmtree(folder, ignore_errors=True)


OUTCOMES: dict[str, dict[str, int]] = {}


@PROFILES
def test_bag_streams(profile, base, cfg):  # noqa: F811 - base: the imported fixture
    seen = OUTCOMES.setdefault(profile, {})

    @given(case=streams())
    # found: an MCAP log time of 2**63 ns (uint64) overflowed the clock-skew check
    @example(case=Stream(n=16, ops=(("log", "/mgt/measured/compressor_inlet_pressure", 0, 2 ** 63),)))
    def prop(case):
        out = check_stream(case, base, cfg)
        seen[out] = seen.get(out, 0) + 1

    run(profile, prop)
    print(f"bag streams: {seen}")
    assert seen.get("refused", 0) and seen.get("read", 0), seen       # the generator reaches both sides


def test_plain_stream_is_read(base, cfg):  # noqa: F811
    """The unedited stream reads, in every storage and form (so each refusal above is an edit's)."""
    for case in (Stream(), Stream(read="dir"), Stream(storage="sqlite3", read="dir"), Stream(crcs=False),
                 Stream(rate_hz=50.0, extra=True)):
        assert check_stream(case, base, cfg) == "read", case
