"""rosbag2 (MCAP) recording and reading of bench data, on the topic contract.

Writing (:func:`write_bag`): one message per contract topic per 10 Hz sample -- every
measured signal of ``msg_defs/topics.yaml`` in its standard message type and wire unit
(degC for ``sensor_msgs/Temperature``), plus the desk commands ``cmd/n_ref`` (rpm),
``cmd/tot_ref`` (degC), ``cmd/fuel_closed_loop`` (Bool) and ``cmd/fuel_open_loop``
(kg/s).  Log time = header stamp = ``start_ns + k * 100 ms`` (the 10 Hz time base);
``variance`` of Temperature / FluidPressure is the square of the noise sigma of the
sensor model (``sensors.sigma_per_accuracy`` x the Table 2 accuracy of the reading), in
the wire unit squared.  MCAP chunks are zstd-compressed (standard MCAP chunk
compression, as rosbag2's own ``zstd_fast`` / ``zstd_small`` MCAP storage presets write it; rosbag2,
Foxglove, PlotJuggler and the ``mcap`` library read it) -- a 400 s run is ~2.3 MB
instead of 6.6 MB.  The bag is written into a temporary sibling directory and
renamed into place, so a crash never leaves a half-written bag under the final name.

Integrity: the MCAP is rewritten through the ``mcap`` package's ``Writer`` with chunk,
data-section and summary CRCs (:func:`add_crcs`; rosbags writes them as 0), keeping the
rosbag2 layout (``metadata.yaml``, the ``rosbag2`` metadata record, QoS on channels).

Reading (:func:`read_bag`): a bag directory (``metadata.yaml`` + ``*.mcap``, or a sqlite3
rosbag2 bag), or a bare ``.mcap`` file -> :class:`BenchRecord` (time base, every signal in
SI, commands).  The MCAP is parsed and every CRC checked before a message is decoded;
records are taken in file order (so timestamps that go backwards are seen as written)
and decoded with the rosbags typestore.  Messages are put on the sample grid as an
averaging instrument would (see :func:`read_bag`), every merged or dropped message
counted.  Problems end in a one-line :class:`~mgt_twin.errors.BagError` naming file,
topic, what is wrong and what to do.  A dropout (no message for longer than ``GAP_S``)
is partly usable data: the missing samples are masked (NaN in the signal, False in
``mask``), counted and listed in ``BenchRecord.gaps``, never dropped silently.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import atomic_dir, atomic_file
from ..errors import BagError
from ..model.config import EngineConfig
from ..model.contract import Contract, load_contract
from ..units import c_to_k, k_to_c

START_NS = 1_704_067_200 * 10**9     # 2024-01-01T00:00:00Z: fixed, so recordings are reproducible
GAP_S = 1.0                          # a hole in a topic longer than this is a dropout (masked, reported)
COMMANDS = ("n_ref", "tot_ref", "fuel_mode", "fuel_open_loop")
# Partial instrument sets: a real bench does not log every contract channel.  The twin needs
# only what drives it: fuel flow, inlet T and p, and the speed reference or the measured
# speed (an absent N_ref is taken from the measured speed); every other channel may be
# missing (it is then NaN, masked, listed in ``BenchRecord.missing`` and not scored).
REQUIRED_SIGNALS = ("fuel_mass_flow", "compressor_inlet_temperature", "compressor_inlet_pressure")
SPEED_SOURCES = ("cmd:n_ref", "shaft_speed")
NREF_FROM_SPEED_S = 1.0     # an N_ref taken from the measured speed is its 1 s centred mean
FRAME = "micro10"
TWIN_PREFIX = "twin"        # a result bag's twin readings: <namespace>/twin/<signal> (write_bag's twin_si)


def typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_KILTED)


@dataclass
class BenchRecord:
    """A bench recording on its 10 Hz time base, everything in SI units.

    ``time`` (n,) s from the first sample; ``signals[name]`` (n,) SI values of each
    measured contract signal (NaN where masked); ``mask[name]`` True where the sample is
    valid; ``commands`` n_ref_rpm, tot_ref_k, fuel_closed_loop (bool as float),
    fuel_open_loop_kg_s; ``gaps`` list of {topic, t_start, t_end, samples};
    ``metadata`` the writer's custom data (scenario, seed, effects) if present;
    ``resampling`` how the messages were put on the grid (per topic: messages,
    samples_merged, duplicates_dropped, stamp_minus_log_time_s; and totals);
    ``integrity`` per file: chunks, chunk_crcs checked, data_crc / summary_crc checked.
    """

    source: str
    time: np.ndarray
    signals: dict[str, np.ndarray]
    mask: dict[str, np.ndarray]
    commands: dict[str, np.ndarray]
    gaps: list[dict] = field(default_factory=list)
    metadata: dict = field(default_factory=dict)
    start_ns: int = START_NS
    resampling: dict = field(default_factory=dict)
    integrity: dict = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)   # contract signals / commands the bag does not carry

    @property
    def n(self) -> int:
        return len(self.time)

    @property
    def samples_masked(self) -> dict[str, int]:
        return {k: int((~m).sum()) for k, m in self.mask.items()}


# ----------------------------------------------------------------------------- writing
def _stamp(ts, ns: int):
    Time = ts.types["builtin_interfaces/msg/Time"]
    return Time(sec=int(ns // 10**9), nanosec=int(ns % 10**9))


def _header(ts, ns: int):
    Header = ts.types["std_msgs/msg/Header"]
    return Header(stamp=_stamp(ts, ns), frame_id=FRAME)


def _message(ts, msg_type: str, value: float, ns: int, variance: float = 0.0, name: str = "shaft"):
    """A contract message carrying ``value`` (wire unit)."""
    cls = ts.types[msg_type]
    if msg_type == "sensor_msgs/msg/Temperature":
        return cls(header=_header(ts, ns), temperature=float(value), variance=float(variance))
    if msg_type == "sensor_msgs/msg/FluidPressure":
        return cls(header=_header(ts, ns), fluid_pressure=float(value), variance=float(variance))
    if msg_type == "sensor_msgs/msg/JointState":
        return cls(header=_header(ts, ns), name=[name], position=np.zeros(0), velocity=np.array([float(value)]),
                   effort=np.zeros(0))
    if msg_type == "std_msgs/msg/Float64":
        return cls(data=float(value))
    if msg_type == "std_msgs/msg/Bool":
        return cls(data=bool(value))
    raise ValueError(f"no writer for message type {msg_type}")


def write_bag(path: str | Path, cfg: EngineConfig, measured_si: dict[str, np.ndarray],
              commands: dict[str, np.ndarray], *, start_ns: int = START_NS, metadata: dict | None = None,
              contract: Contract | None = None, overwrite: bool = False, compress: bool = True,
              omit_nan: bool = False, twin_si: dict[str, np.ndarray] | None = None) -> Path:
    """Write a rosbag2 MCAP bag directory at ``path`` (atomically).

    ``measured_si[name]`` (n,) SI values of every measured contract signal;
    ``commands``: ``n_ref_rpm``, ``tot_ref_k``, ``fuel_closed_loop`` (0/1),
    ``fuel_open_loop_kg_s``, each (n,).  Sample k is stamped ``start_ns + k * Ts``.
    ``compress``: zstd-compressed MCAP chunks (the rosbag2 ``mcap`` storage preset
    ``zstd_fast`` layout; read by rosbag2, Foxglove, PlotJuggler and the ``mcap``
    library alike) -- about a third of the uncompressed size.  ``omit_nan``: a NaN
    measured sample is not written at all (a logger dropout: the reader masks and counts
    it) instead of being written as a NaN message.  ``twin_si[name]``: a twin's reading of
    the signal beside the bench's, on ``<namespace>/twin/<name>`` (:data:`TWIN_PREFIX`; same
    type and unit; the reader leaves these topics alone, so the bag still compares as the
    bench's).
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    con = contract or load_contract()
    ts = typestore()
    path = Path(path)
    missing = [s for s in REQUIRED_SIGNALS if s not in measured_si]
    if missing:
        raise ValueError(f"write_bag: no data for signal {missing[0]} (the twin needs it)")
    n = len(next(iter(measured_si.values())))
    ts_ns = int(round(1e9 / cfg["sensors.sample_rate_hz"]))
    sigma_k = cfg["sensors.sigma_per_accuracy"]
    def cmd(key):
        return np.asarray(commands[key], float) if commands.get(key) is not None else None
    cmd_vals = {"n_ref": cmd("n_ref_rpm"), "tot_ref": None if cmd("tot_ref_k") is None else k_to_c(cmd("tot_ref_k")),
                "fuel_mode": cmd("fuel_closed_loop"), "fuel_open_loop": cmd("fuel_open_loop_kg_s")}
    if cmd_vals["n_ref"] is None and "shaft_speed" not in measured_si:
        raise ValueError("write_bag: neither n_ref nor shaft_speed (the twin needs one)")
    with atomic_dir(path, overwrite=overwrite, create=False) as tmp:
        writer = Writer(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        writer.open()
        try:
            streams = []     # (connection, msg_type, wire values, variances)
            for name, sig in con.signals.items():
                if name not in measured_si:      # not measured on this bench: no topic at all
                    continue
                si = np.asarray(measured_si[name], float)
                if len(si) != n:
                    raise ValueError(f"write_bag: signal {name} has {len(si)} samples, expected {n}")
                var = (sigma_k * sig.accuracy(cfg, si)) ** 2
                conn = writer.add_connection(sig.topic, sig.msg_type, typestore=ts)
                streams.append((conn, sig.msg_type, sig.from_si(si), var))
            for name, si in (twin_si or {}).items():
                sig = con.signals[name]
                si = np.asarray(si, float)
                conn = writer.add_connection(f"{con.namespace}/{TWIN_PREFIX}/{name}", sig.msg_type, typestore=ts)
                streams.append((conn, sig.msg_type, sig.from_si(si), np.zeros(n)))
            for key in COMMANDS:
                if cmd_vals[key] is None:
                    continue
                top = con.commands[key]
                conn = writer.add_connection(top.topic, top.msg_type, typestore=ts)
                streams.append((conn, top.msg_type, cmd_vals[key], np.zeros(n)))
            if metadata:
                writer.set_custom_data("mgt_twin", json.dumps(metadata, sort_keys=True))
            for k in range(n):
                t = start_ns + k * ts_ns
                for conn, mtype, vals, var in streams:
                    if omit_nan and not math.isfinite(vals[k]):
                        continue
                    msg = _message(ts, mtype, vals[k], t, var[k])
                    writer.write(conn, t, bytes(ts.serialize_cdr(msg, mtype)))
        finally:
            writer.close()
        for f in tmp.glob("*.mcap"):
            add_crcs(f, compress=compress)
    return path


def add_crcs(file: str | Path, *, compress: bool | None = None) -> Path:
    """Rewrite an MCAP file with its chunk, data-section and summary CRCs set (in place, atomically).

    rosbags' MCAP storage writes every CRC as 0 ("not computed"), so a flipped byte in a
    chunk or a record header went unnoticed.  The records are streamed through the
    ``mcap`` package's ``Writer`` with ``enable_crcs`` (chunk ``uncompressed_crc`` and the
    footer's summary CRC) and ``enable_data_crcs`` (``DataEnd.data_section_crc``); header
    profile, schemas, channels (with their ``offered_qos_profiles`` metadata), messages
    (log time, publish time, sequence, bytes) and the ``rosbag2`` metadata record are copied
    unchanged, so ``metadata.yaml`` stays valid and rosbag2, rosbags and mcap-ros2-support
    read the file as before.  ``compress``: zstd chunks (None: as the source was written).
    """
    import io

    from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter

    file = Path(file)
    data = file.read_bytes()
    if compress is None:
        compress = any(isinstance(r, Chunk) and r.compression for r in
                       StreamReader(io.BytesIO(data), emit_chunks=True).records)
    with atomic_file(file) as tmp, tmp.open("wb") as fh:
        w = McapWriter(fh, chunk_size=1 << 20,
                       compression=CompressionType.ZSTD if compress else CompressionType.NONE,
                       enable_crcs=True, enable_data_crcs=True)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        started = False
        for rec in StreamReader(io.BytesIO(data), validate_crcs=True).records:
            if isinstance(rec, Header):
                w.start(profile=rec.profile, library=rec.library)
                started = True
            elif isinstance(rec, Schema) and rec.id not in schema_ids:
                schema_ids[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
            elif isinstance(rec, Channel) and rec.id not in channel_ids:
                channel_ids[rec.id] = w.register_channel(rec.topic, rec.message_encoding,
                                                         schema_ids.get(rec.schema_id, 0), dict(rec.metadata))
            elif isinstance(rec, Message):
                w.add_message(channel_ids[rec.channel_id], rec.log_time, rec.data, rec.publish_time,
                              rec.sequence)
            elif isinstance(rec, Metadata):
                w.add_metadata(rec.name, dict(rec.metadata))
        if not started:
            raise ValueError(f"add_crcs: {file} has no MCAP header")
        w.finish()
    return file


# ----------------------------------------------------------------------------- reading
MIN_SAMPLES = 10                 # a record shorter than 1 s at 10 Hz cannot set an initial state
MAX_DURATION_S = 7 * 86400.0     # a bag longer than a week is a clock error (stamps from 0, mixed epochs)
MAX_STAMP_SKEW_S = 10.0          # header stamp vs log time: more than this is an unset or foreign clock
SLOW_FACTOR = 1.5                # a topic whose median period exceeds 1.5 sample periods is slower than the grid
UNSUPPORTED = {".zstd": "zstd -d", ".zst": "zstd -d", ".lz4": "lz4 -d", ".gz": "gunzip", ".bz2": "bunzip2",
               ".xz": "unxz"}
RESAMPLING = ("signals: mean of the samples inside each sample period (centred on the grid point); commands: "
              "the last value in the period; identical duplicates dropped; every merged or dropped sample counted")


@dataclass
class _Source:
    kind: str            # "mcap" | "sqlite3"
    path: Path           # the .mcap file, or the bag directory for sqlite3


def _compressed_hint(p: Path) -> str | None:
    tool = UNSUPPORTED.get(p.suffix.lower())
    return f"{tool} {p}" if tool else None


def _unsupported(p: Path, what: str):
    raise BagError(p, "(file)", f"an uncompressed bag: {what} is not supported -- decompress it with "
                   f"`{_compressed_hint(p)}` and read the result", p.suffix)


def _sources(path: Path) -> list[_Source]:
    if not path.exists():
        raise BagError(path, "(path)", "an existing rosbag2 directory or .mcap file; check the path "
                       "(record one with `mgt-twin bench-record`)")
    if path.is_file():
        if _compressed_hint(path):
            _unsupported(path, f"a {path.suffix} compressed file")
        if path.suffix == ".db3":
            raise BagError(path, "(file)", "the rosbag2 directory of this sqlite3 file (metadata.yaml + .db3); "
                           "give the folder, not the .db3", path.name)
        if path.suffix != ".mcap":
            raise BagError(path, "(file)", "a .mcap file or a rosbag2 directory", path.suffix or "no suffix")
        return [_Source("mcap", path)]
    meta = path / "metadata.yaml"
    doc: dict = {}
    if meta.is_file():
        import yaml
        try:
            doc = (yaml.safe_load(meta.read_text(errors="replace")) or {}).get("rosbag2_bagfile_information") or {}
            if not isinstance(doc, dict):
                doc = {}
        except Exception:      # noqa: BLE001 - an unreadable metadata.yaml: fall back to the files present
            doc = {}
    rel = doc.get("relative_file_paths") or []
    rel = [r for r in rel if isinstance(r, str)] if isinstance(rel, list) else []
    storage = str(doc.get("storage_identifier", ""))
    if doc.get("compression_mode") or any(_compressed_hint(Path(r)) for r in rel):
        bad = next((Path(r) for r in rel if _compressed_hint(Path(r))), Path(rel[0]) if rel else meta)
        _unsupported(path / bad, f"rosbag2 file compression ({doc.get('compression_format') or bad.suffix})")
    files = [path / r for r in rel]
    for f in files:
        if not f.is_file():
            raise BagError(meta, "relative_file_paths", "files that exist in the bag directory; the bag is "
                           "incomplete, copy it again", f.name)
    if storage == "sqlite3" or (files and all(f.suffix == ".db3" for f in files)) or (
            not files and list(path.glob("*.db3")) and meta.is_file()):
        return [_Source("sqlite3", path)]
    files = [f for f in files if f.suffix == ".mcap"] or sorted(path.glob("*.mcap"))
    if not files:
        packed = sorted(p for p in path.iterdir() if _compressed_hint(p))
        if packed:
            _unsupported(packed[0], f"a {packed[0].suffix} compressed file")
        raise BagError(path, "(directory)", "a rosbag2 bag with .mcap or sqlite3 storage (metadata.yaml + "
                       "*.mcap or *.db3)", "no .mcap file")
    return [_Source("mcap", f) for f in files]


def _custom_data(path: Path) -> dict:
    meta = path / "metadata.yaml" if path.is_dir() else None
    if not meta or not meta.is_file():
        return {}
    import yaml
    try:
        doc = yaml.safe_load(meta.read_text()) or {}
        raw = (doc.get("rosbag2_bagfile_information", {}).get("custom_data") or {}).get("mgt_twin")
        out = json.loads(raw) if raw else {}
        return out if isinstance(out, dict) else {}
    except Exception:      # noqa: BLE001 - provenance only; a damaged one is left out
        return {}


def _parse_errors() -> tuple:
    """Everything a damaged MCAP can make the ``mcap`` library or a decompressor raise.

    Byte flips in record lengths and fields end in ``McapError``, ``EOFError``,
    ``struct.error``, ``ValueError`` / ``UnicodeDecodeError`` (names), ``KeyError`` (ids),
    ``OverflowError`` (a flipped length or time beyond 64 bits), ``MemoryError`` (a flipped
    size asked for), ``IndexError``; corrupt zstd / lz4 data in ``ZstdError`` / ``RuntimeError``.
    """
    import struct

    from mcap.exceptions import McapError
    errs: list = [McapError, EOFError, ValueError, KeyError, OSError, struct.error, OverflowError, MemoryError,
                  IndexError, TypeError, RuntimeError]
    try:
        import zstandard
        errs.append(zstandard.ZstdError)
    except ImportError:
        pass
    return tuple(errs)


def _mcap_records(file: Path) -> tuple[list[tuple[str, str, int, bytes]], dict]:
    """(topic, schema name, log time ns, CDR bytes) of every message, in file order, after every CRC is checked.

    The whole file is parsed (and its CRCs checked) before any message is decoded, so a
    damaged file is refused quickly.  Checked: chunk ``uncompressed_crc``, the data
    section CRC of ``DataEnd``, and the footer's summary CRC (the ``mcap`` reader skips the
    last); a CRC of 0 means "not written" (older recordings) and is reported as such.
    """
    import io
    import zlib

    from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
    from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise BagError(file, "(file)", "a readable file", type(exc).__name__) from None
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    out: list[tuple[str, str, int, bytes]] = []
    integ = {"chunks": 0, "chunk_crcs": 0, "data_crc": False, "summary_crc": False}
    footer = None
    try:
        reader = StreamReader(io.BytesIO(data), emit_chunks=True, validate_crcs=True, record_size_limit=len(data))
        for rec in reader.records:
            recs = [rec]
            if isinstance(rec, Chunk):
                integ["chunks"] += 1
                integ["chunk_crcs"] += rec.uncompressed_crc != 0
                recs = breakup_chunk(rec, validate_crc=True)
            for r in recs:
                if isinstance(r, Schema):
                    schemas[r.id] = r.name
                elif isinstance(r, Channel):
                    channels[r.id] = (r.topic, schemas.get(r.schema_id, ""))
                elif isinstance(r, Message):
                    topic, sname = channels[r.channel_id]
                    out.append((topic, sname, r.log_time, r.data))
                elif isinstance(r, DataEnd):
                    integ["data_crc"] = r.data_section_crc != 0
                elif isinstance(r, Footer):
                    footer = r
    except CRCValidationError as exc:
        where = {"Chunk": "chunk", "DataEnd": "data section"}.get(type(getattr(exc, "record", None)).__name__,
                                                                   "record")
        raise BagError(file, "(mcap)", f"matching CRCs; the {where} CRC does not match, the file is corrupt "
                       "-- copy it again or re-record it") from None
    except _parse_errors() as exc:
        raise BagError(file, "(mcap)", "a complete MCAP file; it is truncated or corrupt "
                       f"({type(exc).__name__}) -- re-record it or try `mcap recover`") from None
    if footer is None:
        raise BagError(file, "(mcap)", "a complete MCAP file; it ends without its footer (truncated "
                       "recording) -- re-record it or try `mcap recover`")
    if footer.summary_crc:
        foot_at = len(data) - 8 - 29         # footer record: opcode, length, two offsets, CRC; then the magic
        start = footer.summary_start or foot_at
        if not 0 < start <= foot_at or zlib.crc32(data[start:len(data) - 8 - 4]) != footer.summary_crc:
            raise BagError(file, "(mcap)", "matching CRCs; the summary section CRC does not match, the file is "
                           "corrupt -- copy it again or re-record it")
        integ["summary_crc"] = True
    return out, integ


def raw_messages(path: str | Path) -> list[tuple[str, str, int, bytes]]:
    """(topic, type, log time ns, CDR bytes) of every message of a bag, in file order, every
    CRC checked: what a player republishes unchanged."""
    out: list[tuple[str, str, int, bytes]] = []
    for src in _sources(Path(path)):
        out += (_mcap_records(src.path) if src.kind == "mcap" else _sqlite_records(src.path))[0]
    return out


def _sqlite_records(path: Path) -> tuple[list[tuple[str, str, int, bytes]], dict]:
    """Messages of a rosbag2 sqlite3 bag (read with rosbags; sqlite has no CRCs), in storage order."""
    from rosbags.rosbag2 import Reader
    try:
        with Reader(path) as r:
            out = [(c.topic, c.msgtype, int(t), bytes(raw)) for c, t, raw in r.messages()]
    except Exception as exc:   # noqa: BLE001 - rosbags raises its own and sqlite3 errors on a damaged bag
        raise BagError(path, "(sqlite3)", f"a readable rosbag2 sqlite3 bag ({type(exc).__name__}: "
                       f"{str(exc).splitlines()[0][:80] if str(exc) else ''}) -- re-record or copy it again") from None
    return out, {"storage": "sqlite3"}


def _value(msg, field: str) -> float:
    v = getattr(msg, field)
    if isinstance(v, np.ndarray) or isinstance(v, (list, tuple)):
        return float(v[0]) if len(v) else math.nan
    return float(v)


def _stamp_ns(msg, log_ns: int) -> int:
    h = getattr(msg, "header", None)
    if h is None:
        return int(log_ns)
    return int(h.stamp.sec) * 10**9 + int(h.stamp.nanosec)


def _resample(stamps: np.ndarray, vals: np.ndarray, t0: int, sample_ns: int, n: int, hold: bool):
    """(grid values, samples per period) of one topic: mean per period (``hold``: last value)."""
    idx = (stamps - t0 + sample_ns // 2) // sample_ns
    cnt = np.bincount(idx, minlength=n)[:n]
    if hold:
        arr = np.full(n, np.nan)
        arr[idx] = vals                   # stamps are sorted: the last value of each period wins
        return arr, cnt
    ok = np.isfinite(vals)
    s = np.bincount(idx[ok], weights=vals[ok], minlength=n)[:n]
    c = np.bincount(idx[ok], minlength=n)[:n]
    with np.errstate(invalid="ignore", divide="ignore"):
        arr = np.where(c > 0, s / np.maximum(c, 1), np.nan)
    return arr, cnt


def _wanted(con: Contract) -> dict[str, tuple[str, str, str, tuple | None]]:
    """Topic -> (signal name or ``cmd:<command>``, message type, field, plausible range)."""
    wanted = {sig.topic: (name, sig.msg_type, sig.field, sig.plausible) for name, sig in con.signals.items()}
    for key in COMMANDS:
        top = con.commands[key]
        wanted[top.topic] = ("cmd:" + key, top.msg_type, top.field, top.plausible)
    return wanted


def _collect(path: Path, wanted: dict, progress):
    """Every wanted message of every file of the bag, decoded: topic -> (stamps, values,
    log times); the files' integrity; the first stamp.  Refused: a wrong type, an
    undecodable record, stamps that go backwards."""
    ts = typestore()
    raw: dict[str, tuple[list[int], list[float], list[int]]] = {}
    last: dict[str, int] = {}
    first_ns: int | None = None
    integrity: dict = {}
    for src in _sources(path):
        records, integ = _mcap_records(src.path) if src.kind == "mcap" else _sqlite_records(src.path)
        integrity.setdefault("files", []).append({"file": src.path.name, **integ})
        f = src.path
        total = len(records)
        for i, (topic, sname, log_ns, data) in enumerate(records):
            if progress and i % 4000 == 0:
                progress(i / max(total, 1))
            if topic not in wanted:
                continue
            key, mtype, fld, _rng = wanted[topic]
            if sname != mtype:
                raise BagError(f, topic, f"messages of type {mtype} (topic contract msg_defs/topics.yaml); "
                               "fix the recorder's publisher type", sname)
            try:
                msg = ts.deserialize_cdr(data, mtype)
                t = _stamp_ns(msg, log_ns)
                v = _value(msg, fld)
            except Exception as exc:   # noqa: BLE001 - any decoder failure is a corrupt record
                raise BagError(f, topic, f"decodable CDR messages of type {mtype}; the file is corrupt "
                               f"({type(exc).__name__}) -- re-record it or try `mcap recover`") from None
            if first_ns is None:
                first_ns = t
            if topic in last and t < last[topic]:
                raise BagError(f, topic, "time stamps that never go backwards; the recording mixes runs or the "
                               f"clock jumped at t={(last[topic] - first_ns) / 1e9:.3f} s after the bag's first "
                               "stamp -- split or re-record the bag", f"{(t - last[topic]) / 1e9:+.3f} s step")
            last[topic] = t
            st, vs, lg = raw.setdefault(topic, ([], [], []))
            st.append(t)
            vs.append(v)
            lg.append(int(log_ns))
    if progress:
        progress(1.0)
    return raw, integrity, first_ns


def _present(path: Path, con: Contract, wanted: dict, raw: dict) -> tuple[set, list]:
    """The signals and commands recorded, and those missing; refused without what the twin
    needs to run (fuel flow, inlet T and p, a speed reference or a measured speed)."""
    present = {key for topic, (key, _m, _f, _r) in wanted.items() if topic in raw and raw[topic][0]}
    for topic, (key, mtype, _, _) in wanted.items():
        if key in REQUIRED_SIGNALS and key not in present:
            raise BagError(path, topic, f"a recorded topic of type {mtype} (the twin needs fuel flow and inlet "
                           "T and p to run); record it", "missing")
    if not present & set(SPEED_SOURCES):
        raise BagError(path, f"{con.commands['n_ref'].topic} or {con.signals['shaft_speed'].topic}",
                       "a speed reference or a measured shaft speed (the twin's IRB needs one)", "missing")
    return present, [key for key in (k for k, _m, _f, _r in wanted.values()) if key not in present]


def _checked(path: Path, con: Contract, topic: str, key: str, rng, st, vs, lg, first_ns: int, allow_nan: bool,
             fs: float, sample_ns: int):
    """One topic's samples checked: stamps near the log time, identical duplicates dropped
    (conflicting ones refused), finite, plausible, at least as fast as the grid.
    Returns (stamps, values, the topic's resampling entry)."""
    stamps = np.asarray(st, np.int64)
    vals = np.asarray(vs, float)
    # log times are MCAP's uint64 (up to 2**64 - 1 ns): compared as floats, exact to well under a microsecond
    skew = float(np.median(stamps.astype(float) - np.asarray(lg, float))) / 1e9
    if abs(skew) > MAX_STAMP_SKEW_S:
        raise BagError(path, topic, f"header stamps within {MAX_STAMP_SKEW_S:g} s of the log time (the "
                       "publisher's clock is unset or foreign, e.g. stamps counted from 0) -- fix the stamps",
                       f"{skew:+.6g} s")
    same = np.flatnonzero(np.diff(stamps) == 0)
    dup_drop = np.zeros(len(stamps), bool)
    for j in same:
        a, b = vals[j], vals[j + 1]
        if a == b or (math.isnan(a) and math.isnan(b)):
            dup_drop[j] = True
        else:
            raise BagError(path, topic, "one value per time stamp; two messages share the stamp "
                           f"t={(stamps[j] - first_ns) / 1e9:.3f} s with different values -- the recorder "
                           "logged the topic twice or the stamps are wrong", f"{a:.6g} and {b:.6g}")
    stamps, vals = stamps[~dup_drop], vals[~dup_drop]
    bad = ~np.isfinite(vals)
    if bad.any() and not allow_nan:
        k = int(np.argmax(bad))
        raise BagError(path, topic, "finite samples; mask them with allow_nan (CLI --allow-nan) or fix "
                       f"the logger ({int(bad.sum())} non-finite, first at "
                       f"t={(stamps[k] - first_ns) / 1e9:.1f} s)", "NaN")
    if rng is not None:
        out = np.isfinite(vals) & ((vals < rng[0]) | (vals > rng[1]))
        if out.any():
            k = int(np.argmax(out))
            unit = con.signals[key].unit if key in con.signals else con.commands[key[4:]].unit
            raise BagError(path, topic, f"plausible MICRO-10 readings in {rng[0]:.6g}..{rng[1]:.6g} {unit} "
                           f"(msg_defs/topics.yaml range); {int(out.sum())} sample(s) outside, first at "
                           f"t={(stamps[k] - first_ns) / 1e9:.1f} s -- a wrong unit or a bad sensor",
                           float(f"{vals[k]:.6g}"))
    if len(stamps) > 1:
        period = float(np.median(np.diff(stamps)))
        if period > SLOW_FACTOR * sample_ns:
            raise BagError(path, topic, f"samples at least every {1e3 / fs:g} ms (sensors.sample_rate_hz: "
                           f"{fs:g} in the engine config); up-sampling would invent readings -- set "
                           f"sensors.sample_rate_hz to the bag's rate in a config copy (--config)",
                           f"{1e9 / period:.4g} Hz")
    return stamps, vals, {"messages": len(st), "duplicates_dropped": int(dup_drop.sum()),
                          "stamp_minus_log_time_s": round(skew, 9)}


def _span(path: Path, arrays: dict, fs: float, sample_ns: int) -> tuple[int, int]:
    """The first stamp of the record and its number of samples on the grid; refused when
    the stamps span more than ``MAX_DURATION_S`` or give fewer than ``MIN_SAMPLES``."""
    t0 = min(v[0][0] for v in arrays.values())
    t1 = max(v[0][-1] for v in arrays.values())
    if (t1 - t0) / 1e9 > MAX_DURATION_S:
        far = max(arrays, key=lambda k: abs(int(arrays[k][0][0]) - int(np.median([a[0][0] for a in arrays.values()]))))
        raise BagError(path, far, f"a record shorter than {MAX_DURATION_S / 86400:g} days; its stamps span "
                       f"{(t1 - t0) / 86400e9:.4g} days (topics on different clocks, or stamps from 0)",
                       f"first stamp {arrays[far][0][0] / 1e9:.6g} s")
    n = int((t1 - t0 + sample_ns // 2) // sample_ns) + 1
    if n < MIN_SAMPLES:
        raise BagError(path, "(duration)", f"at least {MIN_SAMPLES} samples ({MIN_SAMPLES / fs:g} s at "
                       f"{fs:g} Hz) to set the twin's initial state and score it", f"{n} sample(s)")
    return int(t0), n


def _dropouts(topic: str, cnt: np.ndarray, time: np.ndarray, gap_samples: int) -> list[dict]:
    """Runs of grid periods without any message of the topic longer than ``GAP_S``."""
    miss = cnt == 0
    if not miss.any():
        return []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], miss.astype(np.int8), [0]])))
    return [{"topic": topic, "t_start": round(float(time[a]), 3), "t_end": round(float(time[b - 1]), 3),
             "samples": int(b - a)} for a, b in zip(edges[::2], edges[1::2]) if b - a > gap_samples]


def hold(arr: np.ndarray) -> np.ndarray:
    """Set points held between readings (zero-order hold; before the first: the first; NaN
    throughout when there is none)."""
    good = np.flatnonzero(np.isfinite(arr))
    if not len(good):
        return np.full(len(arr), np.nan)
    pos = np.clip(np.searchsorted(good, np.arange(len(arr)), side="right") - 1, 0, None)
    return arr[good][pos]


def _held(path: Path, topic: str, arr: np.ndarray, n: int) -> np.ndarray:
    """A command on the grid: set points held between messages (zero-order hold)."""
    if not np.isfinite(arr[:n]).any():
        raise BagError(path, topic, "at least one finite set point", "none")
    return hold(arr[:n])


COMMAND_KEYS = {"n_ref": "n_ref_rpm", "tot_ref": "tot_ref_k", "fuel_mode": "fuel_closed_loop",
                "fuel_open_loop": "fuel_open_loop_kg_s"}     # contract command -> BenchRecord command key


def read_bag(path: str | Path, cfg: EngineConfig, *, allow_nan: bool = False,
             contract: Contract | None = None, progress=None) -> BenchRecord:
    """Read a bench bag (directory or bare .mcap, or a sqlite3 rosbag2 directory) onto its sample grid.

    The grid is ``sensors.sample_rate_hz`` (10 Hz).  Each topic is put on it as an
    instrument averaging over its period would be: a signal's value at grid point k is the
    mean of its samples stamped within half a period of k (a 50 Hz bag: 5 samples each; a
    10 Hz bag with the config at 5 Hz: 2 each); a command's is its last value in the period
    (a set point, held).  A topic slower than the grid (median period over 1.5 sample
    periods) is refused: up-sampling would invent readings.  Identical duplicates (same
    stamp, same value) are dropped; two different values at one stamp are refused (no
    copy is more right than the other).  Every merged and dropped message is counted in
    ``BenchRecord.resampling`` (per topic and in total), never lost silently.

    Refused with a one-line :class:`BagError`: a path that is not a bag, a compressed file
    (decompress it), a CRC mismatch or a damaged record, a missing topic or wrong type,
    timestamps that go backwards (with the time since the bag's start), header stamps more
    than ``MAX_STAMP_SKEW_S`` from the log time, a record shorter than ``MIN_SAMPLES`` or
    longer than ``MAX_DURATION_S``, non-finite samples (unless ``allow_nan``), a sample
    outside the contract's plausible range (``msg_defs/topics.yaml`` ``range``).
    ``progress``: optional callable getting the fraction of messages decoded (0..1).
    """
    con = contract or load_contract()
    path = Path(path)
    wanted = _wanted(con)
    raw, integrity, first_ns = _collect(path, wanted, progress)
    present, missing = _present(path, con, wanted, raw)
    fs = cfg["sensors.sample_rate_hz"]
    sample_ns = int(round(1e9 / fs))
    arrays: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    resampling: dict = {"method": RESAMPLING, "sample_rate_hz": fs, "topics": {}}
    for topic, (st, vs, lg) in raw.items():
        if st:
            key, _mtype, _, rng = wanted[topic]
            stamps, vals, resampling["topics"][topic] = _checked(path, con, topic, key, rng, st, vs, lg, first_ns,
                                                                 allow_nan, fs, sample_ns)
            arrays[topic] = (stamps, vals)
    t0, n = _span(path, arrays, fs, sample_ns)
    time = np.arange(n) * (sample_ns / 1e9)
    gap_samples = int(round(GAP_S * 1e9 / sample_ns))
    signals: dict[str, np.ndarray] = {}
    mask: dict[str, np.ndarray] = {}
    commands: dict[str, np.ndarray] = {}
    gaps: list[dict] = []
    for topic, (key, _mtype, _, _) in wanted.items():
        if key not in present:
            if not key.startswith("cmd:"):
                signals[key] = np.full(n, np.nan)
                mask[key] = np.zeros(n, bool)
            continue
        stamps, vals = arrays[topic]
        arr, cnt = _resample(stamps, vals, t0, sample_ns, n, hold=key.startswith("cmd:"))
        resampling["topics"][topic]["samples_merged"] = int(np.maximum(cnt - 1, 0).sum())
        gaps += _dropouts(topic, cnt, time, gap_samples)
        if key.startswith("cmd:"):
            c = key[4:]
            held = _held(path, topic, arr, n)
            commands[COMMAND_KEYS[c]] = c_to_k(held) if c == "tot_ref" else held
        else:
            signals[key] = con.signals[key].to_si(arr)
            mask[key] = np.isfinite(arr)
    tops = resampling["topics"].values()
    resampling["samples_merged"] = int(sum(v["samples_merged"] for v in tops))
    resampling["duplicates_dropped"] = int(sum(v["duplicates_dropped"] for v in tops))
    _default_commands(commands, signals, mask, n, cfg)
    return BenchRecord(str(path), time, signals, mask, commands, gaps, _custom_data(path), int(t0),
                       resampling=resampling, integrity=integrity, missing=missing)


def _default_commands(commands: dict, signals: dict, mask: dict, n: int, cfg: EngineConfig) -> None:
    """Commands a partial bag does not carry: N_ref from the measured speed (1 s centred
    mean, rpm), open-loop fuel (the measured fuel drives the twin), TOT_ref the config's
    design value (used only by a closed-loop twin, which such a bag cannot ask for)."""
    from ..units import RPM_TO_RAD_S
    if "n_ref_rpm" not in commands:
        w = signals["shaft_speed"]
        ok = mask["shaft_speed"]
        i = np.arange(n)
        filled = np.interp(i, i[ok], w[ok])
        k = max(1, int(round(NREF_FROM_SPEED_S * cfg["sensors.sample_rate_hz"])))
        sm = np.convolve(filled, np.ones(k), "same") / np.convolve(np.ones(n), np.ones(k), "same")
        commands["n_ref_rpm"] = sm / RPM_TO_RAD_S
    commands.setdefault("fuel_closed_loop", np.zeros(n))
    commands.setdefault("tot_ref_k", np.full(n, cfg["fuel_controller.tot_ref_design_k"]))
    commands.setdefault("fuel_open_loop_kg_s", np.full(n, np.nan))
