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


def test_diagnostics_show_the_error_falling_with_the_found_effect(cfg, tmp_path):
    """Diagnosis for people: replayed with the config ``diagnose --write-config`` writes
    (here the effect ``bags/hot_start_heat`` hides), the residual monitor's summary on
    /diagnostics reports a J far below the baseline twin's, on the same span, and close to
    what compare scores; its recent-window J is what an operator watches fall."""
    from mgt_twin.diagnosis.objective import objective
    from mgt_twin.io.bag import read_bag
    from mgt_twin.model.config import load_config
    from mgt_twin.ros.replay import head, replay
    from mgt_twin.validation.compare import compare

    rec = head(read_bag(ROOT / "bags" / "hot_start_heat", cfg), SPAN_S)
    found = load_config(cfg.with_effects(["turbine_compressor_heat:conductance_w_k=2.5"]).write_with_effects(tmp_path))
    live = {}
    for label, c in (("baseline", cfg), ("found", found)):
        rep = replay(rec, rate=10.0, cfg=c, duration=SPAN_S)["overall"]["replay"]
        rows = rep["live_J"]
        assert rows and rows[-1]["t_s"] >= SPAN_S - 1.0, rows[-3:]
        assert all(r2["t_s"] > r1["t_s"] for r1, r2 in zip(rows, rows[1:]))
        assert all(d["error_bands"] >= 0 for d in rep["diagnostics"].values()), rep["diagnostics"]
        live[label] = rows[-1]
        j_cmp = objective(compare(rec, c)).j
        # the live J is the per-sample mean of |error| / band: the same measure as compare's
        # J up to the band being taken per sample, not as the mean band
        assert abs(rows[-1]["J"] - j_cmp) <= 0.25 * j_cmp + 0.05, (label, rows[-1], j_cmp)
    b, f = live["baseline"], live["found"]
    assert f["J"] < 0.2 * b["J"] and f["J_recent"] < 0.2 * b["J_recent"], live
    assert f["signals_within"] > b["signals_within"], live
