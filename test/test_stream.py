"""The streaming twin (mgt_twin.validation.stream): fed a bag's readings one at a time, in
any order within a sample, it is compare's twin -- the same per-signal figures to round-off
-- and it counts what came late or was missing instead of dropping it silently."""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.io.bag import COMMAND_KEYS, read_bag
from mgt_twin.model.contract import load_contract
from mgt_twin.validation.compare import compare
from mgt_twin.validation.stream import StreamingTwin

STAMPED = ("Temperature", "FluidPressure", "JointState")


def _feed(st: StreamingTwin, rec, k: int, unstamped_first: bool = False, skip=()) -> None:
    con = load_contract()
    stamp = rec.start_ns + k * 100_000_000
    items = []
    for name, sig in con.signals.items():
        if rec.mask[name][k] and (name, k) not in skip:
            items.append((any(s in sig.msg_type for s in STAMPED), "signal", name, float(rec.signals[name][k])))
    for key, rk in COMMAND_KEYS.items():
        items.append((any(s in con.commands[key].msg_type for s in STAMPED), "command", key, float(rec.commands[rk][k])))
    items.sort(key=lambda it: it[0] if unstamped_first else not it[0])
    for stamped, kind, name, v in items:
        (st.put if kind == "signal" else st.put_command)(name, v, stamp if stamped else None)


@pytest.fixture(scope="module")
def hot(cfg):
    from mgt_twin.paths import share_dir
    return read_bag(share_dir() / "bags" / "hot_start_clean", cfg)


@pytest.mark.parametrize("unstamped_first", [False, True])
def test_streamed_twin_is_compares_twin(cfg, hot, unstamped_first):
    st = StreamingTwin(cfg)
    stepped = []
    for k in range(hot.n):
        _feed(st, hot, k, unstamped_first)
        a, b = st.advance()
        stepped.append(b)
        assert b <= k + 1 - st.lookahead or b == 0           # never ahead of what the windows need
    st.finish()
    assert st.samples() == {"received": st.received, "grid": hot.n, "stepped": hot.n, "late": 0, "held": 0,
                            "merged": 0}
    assert max(stepped) == hot.n - st.lookahead                # it kept up with the bench while it ran
    ref, got = compare(hot, cfg), st.summary()
    for name, e in ref["signals"].items():
        assert abs(got["signals"][name]["mean_rel_error_pct"] - e["mean_rel_error_pct"]) < 1e-9, name
        assert got["signals"][name]["within_uncertainty"] == e["within_uncertainty"], name
    rec = st.record()
    for name in hot.signals:
        assert np.array_equal(rec.mask[name], hot.mask[name]), name
        assert np.allclose(rec.signals[name][rec.mask[name]], hot.signals[name][hot.mask[name]], rtol=1e-15), name


def test_late_and_missing_readings_are_counted(cfg, hot):
    """A reading for a sample the twin already stepped over is late (counted, not used); a
    sample stepped without its fuel reading is held (filled as compare fills it, counted)."""
    st = StreamingTwin(cfg)
    n = 300
    gone = {("fuel_mass_flow", 200)}
    for k in range(n):
        _feed(st, hot, k, skip=gone)
        st.advance()
    assert not st.put("turbine_outlet_temperature", 900.0, hot.start_ns + 10 * 100_000_000)
    st.finish()
    s = st.samples()
    assert s["late"] == 1 and s["held"] == 1 and s["stepped"] == n, s
    assert st.summary()["overall"]["stream"] == s


def test_nothing_before_the_initial_state_has_its_readings(cfg, hot):
    st = StreamingTwin(cfg)
    for k in range(st.start_n + st.lookahead - 1):
        _feed(st, hot, k)
        assert st.advance() == (0, 0) and st.plant is None
    _feed(st, hot, st.start_n + st.lookahead - 1)
    assert st.advance() == (0, st.start_n) and st.plant is not None
