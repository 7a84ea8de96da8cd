"""mgt-twin replay: the shipped hot-start bag through the live graph (/clock, rate 10) agrees
with compare on the same span within 0.1 percentage point of mean error on every signal,
the result bag holds every sample, and the residual monitor reported every output signal."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("rclpy")

SPAN_S = 60.0


def test_replay_matches_compare(cfg, tmp_path):
    from mgt_twin.io.bag import read_bag
    from mgt_twin.ros.replay import head, replay
    from mgt_twin.validation.compare import compare

    rec = read_bag(ROOT / "bags" / "hot_start_clean", cfg)
    ref = compare(head(rec, SPAN_S), cfg)
    out = tmp_path / "result"
    res = replay(rec, rate=10.0, cfg=cfg, out=out, duration=SPAN_S)
    n = ref["overall"]["samples"]
    assert n == int(round(SPAN_S / 0.1)) + 1
    assert res["overall"]["samples"] == n
    assert set(res["signals"]) == set(ref["signals"])
    for name, r in ref["signals"].items():
        got = res["signals"][name]
        assert got["samples_used"] == r["samples_used"], name
        assert abs(got["mean_rel_error_pct"] - r["mean_rel_error_pct"]) < 0.1, \
            f"{name}: replay {got['mean_rel_error_pct']:.4f} % vs compare {r['mean_rel_error_pct']:.4f} %"
    rep = res["overall"]["replay"]
    assert rep["all_samples"], rep["samples_recorded"]
    back = read_bag(out, cfg)                   # the result bag: every sample of every signal
    assert back.n == n
    assert all(m.all() for m in back.mask.values())
    outputs = [k for k in ref["signals"]]
    assert set(rep["diagnostics"]) == set(outputs)
    for name, d in rep["diagnostics"].items():
        assert d["level"] in ("OK", "WARN", "ERROR") and d["updates"] > 0, (name, d)
