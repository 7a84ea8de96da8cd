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

Reading (:func:`read_bag`): a bag directory (``metadata.yaml`` + ``*.mcap``) or a bare
``.mcap`` file -> :class:`BenchRecord` (time base, every signal in SI, commands).  The
MCAP records are streamed in file order (so timestamps that go backwards are seen as
written), decoded with the rosbags typestore.  Problems end in a one-line
:class:`~mgt_twin.errors.UserError` naming file, topic, what is wrong and what to do:
missing path, truncated MCAP, missing required topic, wrong message type, NaN samples,
timestamps going backwards.  A dropout (samples missing on the time base for longer
than ``GAP_S``) is partly usable data: the missing samples are masked (NaN in the
signal, False in ``mask``), counted and listed in ``BenchRecord.gaps``, never dropped
silently.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import atomic_dir
from ..errors import UserError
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
    ``metadata`` the writer's custom data (scenario, seed, effects) if present.
    """

    source: str
    time: np.ndarray
    signals: dict[str, np.ndarray]
    mask: dict[str, np.ndarray]
    commands: dict[str, np.ndarray]
    gaps: list[dict] = field(default_factory=list)
    metadata: dict = field(default_factory=dict)
    start_ns: int = START_NS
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
              omit_nan: bool = False) -> Path:
    """Write a rosbag2 MCAP bag directory at ``path`` (atomically).

    ``measured_si[name]`` (n,) SI values of every measured contract signal;
    ``commands``: ``n_ref_rpm``, ``tot_ref_k``, ``fuel_closed_loop`` (0/1),
    ``fuel_open_loop_kg_s``, each (n,).  Sample k is stamped ``start_ns + k * Ts``.
    ``compress``: zstd-compressed MCAP chunks (the rosbag2 ``mcap`` storage preset
    ``zstd_fast`` layout; read by rosbag2, Foxglove, PlotJuggler and the ``mcap``
    library alike) -- about a third of the uncompressed size.  ``omit_nan``: a NaN
    measured sample is not written at all (a logger dropout: the reader masks and counts
    it) instead of being written as a NaN message.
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
    return path


# ----------------------------------------------------------------------------- reading
def _mcap_files(path: Path) -> list[Path]:
    if not path.exists():
        raise UserError(path, "(path)", "an existing rosbag2 directory or .mcap file; check the path "
                        "(record one with `mgt-twin bench-record`)")
    if path.is_file():
        if path.suffix != ".mcap":
            raise UserError(path, "(file)", "a .mcap file or a rosbag2 directory", path.suffix or "no suffix")
        return [path]
    meta = path / "metadata.yaml"
    files: list[Path] = []
    if meta.is_file():
        import yaml
        try:
            doc = yaml.safe_load(meta.read_text()) or {}
            rel = doc.get("rosbag2_bagfile_information", {}).get("relative_file_paths") or []
        except Exception:
            rel = []
        files = [path / r for r in rel]
        for f in files:
            if not f.is_file():
                raise UserError(meta, "relative_file_paths", "files that exist in the bag directory; the bag is "
                                "incomplete, copy it again", f.name)
    if not files:
        files = sorted(path.glob("*.mcap"))
    if not files:
        raise UserError(path, "(directory)", "a rosbag2 bag with .mcap storage (metadata.yaml + *.mcap)",
                        "no .mcap file")
    return files


def _custom_data(path: Path) -> dict:
    meta = path / "metadata.yaml" if path.is_dir() else None
    if not meta or not meta.is_file():
        return {}
    import yaml
    try:
        doc = yaml.safe_load(meta.read_text()) or {}
        raw = (doc.get("rosbag2_bagfile_information", {}).get("custom_data") or {}).get("mgt_twin")
        return json.loads(raw) if raw else {}
    except Exception:
        return {}


def _codec_errors() -> tuple:
    """Exceptions of the chunk decompressors (corrupt zstd / lz4 data)."""
    errs: list = []
    try:
        import zstandard
        errs.append(zstandard.ZstdError)
    except ImportError:
        pass
    errs.append(RuntimeError)          # lz4.frame raises RuntimeError on corrupt frames
    return tuple(errs)


def _stream(file: Path):
    """Yield (topic, schema_name, stamp_ns, decoded message) in file order; detect truncation."""
    import struct

    from mcap.exceptions import McapError
    from mcap.records import Channel, DataEnd, Footer, Message, Schema
    from mcap.stream_reader import StreamReader
    ts = typestore()
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    complete = False
    try:
        with file.open("rb") as fh:
            for rec in StreamReader(fh, skip_magic=False, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    channels[rec.id] = (rec.topic, schemas.get(rec.schema_id, ""))
                elif isinstance(rec, Message):
                    topic, sname = channels[rec.channel_id]
                    yield topic, sname, rec.log_time, rec.data
                elif isinstance(rec, (DataEnd, Footer)):
                    complete = True
    except (McapError, EOFError, ValueError, KeyError, OSError, struct.error, *_codec_errors()) as exc:
        raise UserError(file, "(mcap)", "a complete MCAP file; it is truncated or corrupt "
                        f"({type(exc).__name__}) -- re-record it or try `mcap recover`") from None
    if not complete:
        raise UserError(file, "(mcap)", "a complete MCAP file; it ends without its footer (truncated "
                        "recording) -- re-record it or try `mcap recover`")
    del ts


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


def _message_count(path: Path, files: list[Path]) -> int | None:
    """Messages in the bag according to metadata.yaml (None if unknown) -- for progress only."""
    if not path.is_dir():
        return None
    import yaml
    try:
        doc = yaml.safe_load((path / "metadata.yaml").read_text()) or {}
        return int(doc["rosbag2_bagfile_information"]["message_count"]) or None
    except Exception:
        return None


def read_bag(path: str | Path, cfg: EngineConfig, *, allow_nan: bool = False,
             contract: Contract | None = None, progress=None) -> BenchRecord:
    """Read a bench bag (directory or bare .mcap) onto its 10 Hz time base.

    ``progress``: optional callable getting the fraction of messages read (0..1).
    """
    con = contract or load_contract()
    ts = typestore()
    path = Path(path)
    files = _mcap_files(path)
    total = _message_count(path, files) if progress else None
    seen = 0
    wanted: dict[str, tuple[str, str, str]] = {}       # topic -> (key, expected type, field)
    for name, sig in con.signals.items():
        wanted[sig.topic] = (name, sig.msg_type, sig.field)
    for key in COMMANDS:
        top = con.commands[key]
        wanted[top.topic] = ("cmd:" + key, top.msg_type, top.field)
    raw: dict[str, tuple[list[int], list[float]]] = {}
    last: dict[str, int] = {}
    for f in files:
        for topic, sname, log_ns, data in _stream(f):
            seen += 1
            if progress and total and seen % 2000 == 0:
                progress(seen / total)
            if topic not in wanted:
                continue
            key, mtype, fld = wanted[topic]
            if sname != mtype:
                raise UserError(f, topic, f"messages of type {mtype} (topic contract msg_defs/topics.yaml); "
                                "fix the recorder's publisher type", sname)
            try:
                msg = ts.deserialize_cdr(data, mtype)
            except Exception as exc:   # noqa: BLE001 - any decoder failure is a corrupt record
                raise UserError(f, topic, f"decodable CDR messages of type {mtype}; the file is corrupt "
                                f"({type(exc).__name__}) -- re-record it or try `mcap recover`") from None
            t = _stamp_ns(msg, log_ns)
            if topic in last and t < last[topic]:
                raise UserError(f, topic, "time stamps that never go backwards; the recording mixes runs or the "
                                f"clock jumped at t={(t - min(last.values())) / 1e9:.3f} s -- split or re-record the bag",
                                f"{(t - last[topic]) / 1e9:+.3f} s step")
            last[topic] = t
            ts_l, vs = raw.setdefault(topic, ([], []))
            ts_l.append(t)
            vs.append(_value(msg, fld))
    if progress:
        progress(1.0)
    present = {key for topic, (key, _m, _f) in wanted.items() if topic in raw and raw[topic][0]}
    for topic, (key, mtype, _) in wanted.items():
        if key in REQUIRED_SIGNALS and key not in present:
            raise UserError(path, topic, f"a recorded topic of type {mtype} (the twin needs fuel flow and inlet "
                            "T and p to run); record it", "missing")
    if not present & set(SPEED_SOURCES):
        raise UserError(path, f"{con.commands['n_ref'].topic} or {con.signals['shaft_speed'].topic}",
                        "a speed reference or a measured shaft speed (the twin's IRB needs one)", "missing")
    if not present:
        raise UserError(path, "(topics)", "contract topics (msg_defs/topics.yaml)", "none")
    missing = [key for key in (k for k, _m, _f in wanted.values()) if key not in present]
    sample_ns = int(round(1e9 / cfg["sensors.sample_rate_hz"]))
    t0 = min(v[0][0] for v in raw.values())
    t1 = max(v[0][-1] for v in raw.values())
    n = int(round((t1 - t0) / sample_ns)) + 1
    time = np.arange(n) * (sample_ns / 1e9)
    gap_samples = int(round(GAP_S * 1e9 / sample_ns))
    signals: dict[str, np.ndarray] = {}
    mask: dict[str, np.ndarray] = {}
    commands: dict[str, np.ndarray] = {}
    gaps: list[dict] = []
    for topic, (key, _mtype, _) in wanted.items():
        if key not in present:
            if not key.startswith("cmd:"):
                signals[key] = np.full(n, np.nan)
                mask[key] = np.zeros(n, bool)
            continue
        tl, vl = raw[topic]
        idx = np.rint((np.asarray(tl) - t0) / sample_ns).astype(np.int64)
        vals = np.asarray(vl, float)
        bad = ~np.isfinite(vals)
        if bad.any() and not allow_nan:
            k = int(np.argmax(bad))
            raise UserError(path, topic, "finite samples; mask them with allow_nan (CLI --allow-nan) or fix "
                            f"the logger ({int(bad.sum())} non-finite, first at t={time[idx[k]]:.1f} s)", "NaN")
        arr = np.full(n, np.nan)
        arr[idx] = vals
        ok = np.isfinite(arr)
        # dropouts: runs of missing samples longer than GAP_S
        miss = ~np.zeros(n, bool)
        miss[idx] = False
        if miss.any():
            edges = np.flatnonzero(np.diff(np.concatenate([[0], miss.astype(np.int8), [0]])))
            for a, b in zip(edges[::2], edges[1::2]):
                if b - a > gap_samples:
                    gaps.append({"topic": topic, "t_start": round(float(time[a]), 3), "t_end": round(float(time[b - 1]), 3),
                                 "samples": int(b - a)})
        if key.startswith("cmd:"):
            # commands are set points: held between messages (zero-order hold)
            good = np.flatnonzero(ok)
            pos = np.clip(np.searchsorted(good, np.arange(n), side="right") - 1, 0, None)
            held = arr[good][pos]
            c = key[4:]
            name = {"n_ref": "n_ref_rpm", "tot_ref": "tot_ref_k", "fuel_mode": "fuel_closed_loop",
                    "fuel_open_loop": "fuel_open_loop_kg_s"}[c]
            commands[name] = c_to_k(held) if c == "tot_ref" else held
        else:
            sig = con.signals[key]
            signals[key] = sig.to_si(arr)
            mask[key] = ok
    _default_commands(commands, signals, mask, n, cfg)
    return BenchRecord(str(path), time, signals, mask, commands, gaps, _custom_data(path), int(t0), missing)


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
