"""Bag I/O: round trip through three independent readers, and every bad-input case."""
import math
import shutil

import numpy as np
import pytest

from mgt_twin.errors import UserError
from mgt_twin.io import bag as bagio
from mgt_twin.model.config import load_config
from mgt_twin.model.contract import load_contract

N = 60          # 6 s at 10 Hz


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _data(n=None):
    n = N if n is None else n
    con = load_contract()
    rng = np.random.default_rng(3)
    meas = {}
    for i, (name, sig) in enumerate(con.signals.items()):
        base = 300.0 + 10 * i if sig.unit == "degC" else (1.0e5 + 1e3 * i if sig.unit == "Pa" else 1.0 + i)
        scale = 1.0
        if sig.plausible and not sig.plausible[0] <= sig.from_si(base) <= sig.plausible[1]:   # flows: kg/s
            scale = 0.5 * sig.plausible[1] / base
        meas[name] = scale * (base + rng.normal(0, 0.1, n))
    cmds = {"n_ref_rpm": np.linspace(30000, 40000, n), "tot_ref_k": np.full(n, 900.0),
            "fuel_closed_loop": (np.arange(n) > n // 2).astype(float), "fuel_open_loop_kg_s": np.full(n, 1e-3)}
    return meas, cmds


@pytest.fixture(scope="module")
def bag(tmp_path_factory, cfg):
    meas, cmds = _data()
    path = bagio.write_bag(tmp_path_factory.mktemp("b") / "bag", cfg, meas, cmds, metadata={"seed": 1})
    return path, meas, cmds


def _mcap(path):
    return next(path.glob("*.mcap"))


def test_roundtrip_own_reader(bag, cfg):
    path, meas, cmds = bag
    rec = bagio.read_bag(path, cfg)
    assert rec.n == N and np.allclose(np.diff(rec.time), 0.1)
    for k, v in meas.items():
        assert np.allclose(rec.signals[k], v, rtol=0, atol=1e-9), k
    for k, v in cmds.items():
        assert np.allclose(rec.commands[k], v), k
    assert rec.metadata == {"seed": 1} and rec.gaps == []
    rec2 = bagio.read_bag(_mcap(path), cfg)        # bare .mcap
    assert np.allclose(rec2.signals["shaft_speed"], meas["shaft_speed"])
    assert not list(path.parent.glob(".bag.*"))     # no temp dir left behind


def test_rosbags_reader(bag, cfg):
    from rosbags.rosbag2 import Reader
    path, meas, cmds = bag
    con = load_contract()
    ts = bagio.typestore()
    sig = con.signals["compressor_outlet_temperature"]
    vals, var, stamps = [], [], []
    with Reader(path) as r:
        conns = [c for c in r.connections if c.topic == sig.topic]
        assert conns[0].msgtype == "sensor_msgs/msg/Temperature"
        for c, t, raw in r.messages(connections=conns):
            m = ts.deserialize_cdr(raw, c.msgtype)
            vals.append(m.temperature)
            var.append(m.variance)
            stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
            assert stamps[-1] == t
    assert np.allclose(vals, meas["compressor_outlet_temperature"] - 273.15)
    sigma = cfg["sensors.sigma_per_accuracy"] * sig.accuracy(cfg, meas["compressor_outlet_temperature"])
    assert np.allclose(var, sigma ** 2) and min(var) > 0
    assert np.all(np.diff(stamps) == 100_000_000) and stamps[0] == bagio.START_NS


def test_mcap_ros2_reader(bag):
    from mcap_ros2.reader import read_ros2_messages
    path, meas, cmds = bag
    con = load_contract()
    got = {}
    for m in read_ros2_messages(str(_mcap(path))):
        got.setdefault(m.channel.topic, []).append(m.ros_msg)
    assert len(got[con.signals["shaft_speed"].topic]) == N
    assert np.allclose([m.velocity[0] for m in got[con.signals["shaft_speed"].topic]], meas["shaft_speed"])
    assert np.allclose([m.fluid_pressure for m in got[con.signals["compressor_outlet_pressure"].topic]],
                       meas["compressor_outlet_pressure"])
    assert [m.data for m in got[con.commands["fuel_mode"].topic]] == [bool(x) for x in cmds["fuel_closed_loop"]]


def test_rclpy_deserialize(bag):
    rclpy_ser = pytest.importorskip("rclpy.serialization")
    try:
        from rosidl_runtime_py.utilities import get_message
    except ImportError:        # rosidl_runtime_py not in the venv: same lookup by hand
        import importlib

        def get_message(name):
            pkg, _, cls = name.split("/")
            return getattr(importlib.import_module(f"{pkg}.msg"), cls)
    from mcap.reader import make_reader
    path, meas, cmds = bag
    con = load_contract()
    want = {con.signals["electrical_power"].topic: ("std_msgs/msg/Float64", "data", meas["electrical_power"]),
            con.signals["turbine_outlet_temperature"].topic:
                ("sensor_msgs/msg/Temperature", "temperature", meas["turbine_outlet_temperature"] - 273.15),
            con.commands["n_ref"].topic: ("std_msgs/msg/Float64", "data", cmds["n_ref_rpm"])}
    got = {t: [] for t in want}
    with _mcap(path).open("rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(topics=list(want)):
            mtype, field, _ = want[channel.topic]
            assert schema.name == mtype
            msg = rclpy_ser.deserialize_message(message.data, get_message(mtype))
            got[channel.topic].append(getattr(msg, field))
    for t, (_, _, ref) in want.items():
        assert np.allclose(got[t], ref), t


# ------------------------------------------------------------------ bad input
def _write(path, cfg, *, skip=None, wrong=None, nan_at=None, backwards=None, drop=None):
    """Hand-written bag with one defect."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    con = load_contract()
    ts = bagio.typestore()
    meas, cmds = _data(N)
    topics = [(s.topic, s.msg_type, s.from_si(meas[n])) for n, s in con.signals.items()]
    topics += [(con.commands["n_ref"].topic, "std_msgs/msg/Float64", cmds["n_ref_rpm"]),
               (con.commands["tot_ref"].topic, "sensor_msgs/msg/Temperature", cmds["tot_ref_k"] - 273.15),
               (con.commands["fuel_mode"].topic, "std_msgs/msg/Bool", cmds["fuel_closed_loop"]),
               (con.commands["fuel_open_loop"].topic, "std_msgs/msg/Float64", cmds["fuel_open_loop_kg_s"])]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = []
        for topic, mtype, vals in topics:
            if topic == skip:
                continue
            if topic == wrong:
                mtype = "std_msgs/msg/Float64"
            conns.append((w.add_connection(topic, mtype, typestore=ts), topic, mtype, vals))
        for k in range(N):
            t = bagio.START_NS + k * 100_000_000
            for c, topic, mtype, vals in conns:
                v = vals[k]
                tt = t
                if topic == nan_at and k == 10:
                    v = math.nan
                if topic == backwards and k == 20:
                    tt = t - 300_000_000
                if drop and topic == drop[0] and drop[1] <= k < drop[2]:
                    continue
                w.write(c, tt, bytes(ts.serialize_cdr(bagio._message(ts, mtype, v, tt), mtype)))
    return path


def _err(path, cfg, *words, **kw):
    with pytest.raises(UserError) as ei:
        bagio.read_bag(path, cfg, **kw)
    msg = str(ei.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg
    return msg


P2 = "/mgt/measured/compressor_outlet_pressure"


def test_missing_path(tmp_path, cfg):
    _err(tmp_path / "nope", cfg, "nope", "existing")


def test_truncated(bag, tmp_path, cfg):
    src = _mcap(bag[0])
    cut = tmp_path / "cut.mcap"
    data = src.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    _err(cut, cfg, "cut.mcap", "truncated")
    d = tmp_path / "cutdir"
    shutil.copytree(bag[0], d)
    f = _mcap(d)
    f.write_bytes(f.read_bytes()[:-200])
    _err(d, cfg, "truncated")


def test_missing_topic(tmp_path, cfg):
    """A topic the twin needs (fuel flow, inlet T and p; N_ref or speed) is an error; any other
    contract channel may be absent (a partial instrument set): masked and listed."""
    fuel = "/mgt/measured/fuel_mass_flow"
    _err(_write(tmp_path / "b", cfg, skip=fuel), cfg, fuel, "missing", "record it")
    rec = bagio.read_bag(_write(tmp_path / "c", cfg, skip=P2), cfg)
    assert rec.missing == ["compressor_outlet_pressure"]
    assert not rec.mask["compressor_outlet_pressure"].any()
    assert np.isnan(rec.signals["compressor_outlet_pressure"]).all()


def test_wrong_type(tmp_path, cfg):
    _err(_write(tmp_path / "b", cfg, wrong=P2), cfg, P2, "sensor_msgs/msg/FluidPressure", "std_msgs/msg/Float64")


def test_nan(tmp_path, cfg):
    p = _write(tmp_path / "b", cfg, nan_at=P2)
    _err(p, cfg, P2, "NaN", "t=1.0 s", "allow_nan")
    rec = bagio.read_bag(p, cfg, allow_nan=True)
    assert rec.samples_masked["compressor_outlet_pressure"] == 1


def test_backwards(tmp_path, cfg):
    _err(_write(tmp_path / "b", cfg, backwards=P2), cfg, P2, "backwards")


def test_dropout_is_masked_and_counted(tmp_path, cfg):
    global N
    saved, N = N, 600       # 60 s record, 30 s dropout on one signal
    try:
        p = _write(tmp_path / "b", cfg, drop=(P2, 150, 450))
    finally:
        N = saved
    rec = bagio.read_bag(p, cfg)
    assert rec.n == 600
    assert rec.samples_masked["compressor_outlet_pressure"] == 300
    assert np.isnan(rec.signals["compressor_outlet_pressure"][150:450]).all()
    assert rec.gaps == [{"topic": P2, "t_start": 15.0, "t_end": 44.9, "samples": 300}]


# ------------------------------------------------------------------ compression, shipped bags
def test_chunks_are_zstd_and_uncompressed_still_reads(bag, tmp_path, cfg):
    from mcap.reader import make_reader
    path, meas, cmds = bag
    with _mcap(path).open("rb") as fh:
        summary = make_reader(fh).get_summary()
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    raw = bagio.write_bag(tmp_path / "raw", cfg, meas, cmds, compress=False)
    with _mcap(raw).open("rb") as fh:
        assert {c.compression for c in make_reader(fh).get_summary().chunk_indexes} == {""}
    assert np.allclose(bagio.read_bag(raw, cfg).signals["shaft_speed"], meas["shaft_speed"])


def test_corrupt_chunk(bag, tmp_path, cfg):
    d = tmp_path / "corrupt"
    shutil.copytree(bag[0], d)
    f = _mcap(d)
    data = bytearray(f.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 64] = bytes(64)          # zero 64 bytes inside the compressed chunk
    f.write_bytes(bytes(data))
    _err(d, cfg, "bag.mcap", "corrupt")


SHIPPED = bagio.Path(__file__).resolve().parents[1] / "bags"


@pytest.mark.parametrize("name", ["hot_start_heat", "hot_start_clean", "speed_steps"])
def test_shipped_bags_read_by_rosbags_and_mcap_ros2(name, cfg):
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.rosbag2 import Reader
    path = SHIPPED / name
    con = load_contract()
    rec = bagio.read_bag(path, cfg)
    sig = con.signals["compressor_outlet_pressure"]
    with Reader(path) as r:
        assert {c.topic for c in r.connections} >= {s.topic for s in con.signals.values()}
        assert all(c.msgcount == rec.n for c in r.connections)
        conns = [c for c in r.connections if c.topic == sig.topic]
        ts = bagio.typestore()
        vals = [ts.deserialize_cdr(raw, c.msgtype).fluid_pressure for c, _, raw in r.messages(connections=conns)]
    assert np.allclose(vals, rec.signals["compressor_outlet_pressure"])
    speed = [m.ros_msg.velocity[0] for m in read_ros2_messages(str(_mcap(path)),
                                                               topics=[con.signals["shaft_speed"].topic])]
    assert np.allclose(speed, rec.signals["shaft_speed"])
    assert path.stat().st_size < 5e6 and _mcap(path).stat().st_size < 5e6      # a few MB at most


@pytest.mark.parametrize("case", ["missing", "truncated", "wrong_type"])
def test_compare_cli_bad_bag_exit_2_one_line(case, bag, tmp_path, cfg):
    """The user-facing path: `mgt-twin compare BAD` -> one line on stderr, exit 2, no traceback,
    no report directory left behind."""
    import subprocess
    import sys

    from conftest import ROOT
    if case == "missing":
        path = tmp_path / "nope"
    elif case == "truncated":
        path = tmp_path / "cut.mcap"
        data = _mcap(bag[0]).read_bytes()
        path.write_bytes(data[: len(data) // 2])
    else:
        path = _write(tmp_path / "b", cfg, wrong=P2)
    report = tmp_path / "report"
    proc = subprocess.run([sys.executable, "-m", "mgt_twin.cli.main", "compare", str(path), "--report", str(report)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in proc.stderr and path.name in err[0], proc.stderr
    assert not report.exists()
