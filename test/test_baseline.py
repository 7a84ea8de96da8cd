"""The healthy baseline (mgt_twin.studies.baseline): learned from healthy runs of some
schedules, it carries to a run of another schedule of the same engine; stored and read
back exactly; a bad file is one line; the envelope says where it never saw the engine.

The truth is the independent engine (mgt_truth), whose model form the twin does not share,
on short schedules so the file stays a few tens of seconds."""
from __future__ import annotations

import json

import numpy as np
import pytest

from mgt_twin.errors import ConfigError
from mgt_twin.io.drive import initial_plant, twin_inputs
from mgt_twin.studies import baseline as B

DUR = 150.0


def _twin(rec, cfg):
    u, _ = twin_inputs(rec, cfg)
    pl, _ = initial_plant(rec, cfg, u)
    return pl.simulate(u).y[0]


@pytest.fixture(scope="module")
def truth_runs():
    import mgt_truth
    return {"hot_start": mgt_truth.simulate("hot_start", engine=1, duration_s=DUR),
            "speed_steps": mgt_truth.simulate("speed_steps", engine=1, duration_s=DUR),
            "load_holds": mgt_truth.simulate("load_holds", engine=1, duration_s=DUR, ambient_c=25.0)}


@pytest.fixture(scope="module")
def learned(truth_runs, cfg):
    recs = [truth_runs[s].bench_record(k + 1) for k, s in enumerate(("hot_start", "speed_steps"))]
    ys = [_twin(r, cfg) for r in recs]
    return recs, ys, B.learn(recs, ys, cfg)


def test_features_are_the_similarity_parameters(truth_runs, cfg):
    rec = truth_runs["speed_steps"].bench_record(0, noise=False)
    y = _twin(rec, cfg)
    f = B.features(rec, y, cfg)
    assert f.shape == (rec.n, len(B.FEATURES))
    theta = rec.signals["compressor_inlet_temperature"] / cfg["reference.t_ref_k"]
    n = rec.signals["shaft_speed"] / (cfg["design.speed_rpm"] * 2 * np.pi / 60) / np.sqrt(theta)
    d = np.abs(f[:, 0] / n - 1.0)
    assert np.median(d) < 1e-5 and d.max() < 0.05, (np.median(d), d.max())   # smoothed over 5 s: apart in steps only
    assert np.all(np.abs(f[:, 3]) < 50.0)                                # a wall rate in K/s


def _gain_and_z(bl, rec, cfg):
    """Per signal the twin misses by more than a band: mean |residual - baseline| over mean
    |residual| (how much of the miss the baseline explains), and the miss beyond the
    baseline in widened bands (|r - offset| / sqrt(1 + sd^2): ~1 where the band is honest)."""
    y = _twin(rec, cfg)
    pred = bl.predict(rec, y, cfg)
    gains, zs = [], []
    for name, (r, ok) in B.residuals(rec, y, cfg).items():
        band = B._bands(rec, cfg, name, y[:, 0])
        off, sd = pred["signals"][name]["offset"] / band, pred["signals"][name]["sd"] / band
        if np.mean(np.abs(r[ok])) > 1.0:
            gains.append(np.mean(np.abs(r[ok] - off[ok])) / np.mean(np.abs(r[ok])))
            zs.append(np.mean(np.abs(r[ok] - off[ok]) / np.sqrt(1.0 + sd[ok] ** 2)))
    assert gains, "the uncalibrated twin should miss some signal of the truth by more than a band"
    return np.array(gains), np.array(zs), pred["outside"].mean()


def test_baseline_explains_the_miss_inside_the_envelope(learned, cfg):
    """Speed steps at 20 degC (the history was at 15 degC, a noise draw of its own): inside the
    healthy envelope the baseline explains over half of what the uncalibrated twin misses."""
    import mgt_truth
    _, _, bl = learned
    rec = mgt_truth.simulate("speed_steps", engine=1, duration_s=DUR, ambient_c=20.0).bench_record(5)
    gains, zs, outside = _gain_and_z(bl, rec, cfg)
    assert outside < 0.1, outside
    assert np.median(gains) < 0.5 and np.median(zs) < 1.5, (gains, zs)       # explains over half


def test_beyond_the_envelope_it_says_so_and_widens_the_bands(truth_runs, learned, cfg):
    """Load holds at 25 degC go to corrected speed 0.69 and a quarter of nominal fuel, where no
    healthy run took the engine: most of the run is reported outside the envelope, and the
    baseline's own uncertainty there covers what it cannot explain."""
    _, _, bl = learned
    gains, zs, outside = _gain_and_z(bl, truth_runs["load_holds"].bench_record(7), cfg)
    assert outside > 0.5, outside
    assert np.median(zs) < 1.5, (gains, zs)


def test_written_and_read_back_predicts_the_same(tmp_path, truth_runs, learned, cfg):
    _, _, bl = learned
    path = bl.write(tmp_path / "engine.baseline.json")
    back = B.HealthyBaseline.load(path)
    rec = truth_runs["load_holds"].bench_record(3)
    y = _twin(rec, cfg)
    a, b = bl.predict(rec, y, cfg), back.predict(rec, y, cfg)
    for name in a["signals"]:
        assert np.allclose(a["signals"][name]["offset"], b["signals"][name]["offset"], rtol=1e-9, atol=1e-12)
        assert np.allclose(a["signals"][name]["sd"], b["signals"][name]["sd"], rtol=1e-9, atol=1e-12)
    assert np.array_equal(a["outside"], b["outside"])


def test_outside_the_envelope_far_from_every_training_point(learned):
    _, _, bl = learned
    near = bl.x[:5]
    far = bl.x[:5] + 10.0 * B.ENVELOPE_SCALE / bl.x_std
    assert not bl.outside(near).any()
    assert bl.outside(far).all()


@pytest.mark.parametrize("edit, where", [
    (lambda d: d.update(schema="something/else"), "schema"),
    (lambda d: d.update(features=["a"]), "schema"),
    (lambda d: d.pop("x"), "signals"),
    (lambda d: d["signals"][next(iter(d["signals"]))].update(y=[1.0]), "signals."),
])
def test_a_bad_baseline_file_is_one_line(tmp_path, learned, edit, where):
    _, _, bl = learned
    d = bl.to_dict()
    edit(d)
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ConfigError) as e:
        B.HealthyBaseline.load(p)
    msg = str(e.value)
    assert "\n" not in msg and str(p) in msg and where in msg, msg
    p.write_text("{not json")
    with pytest.raises(ConfigError, match="healthy-baseline JSON"):
        B.HealthyBaseline.load(p)


def test_held_out_runs_are_scored_each_by_the_others(learned, cfg):
    recs, ys, bl = learned
    from mgt_twin.validation.held_out import held_out_scores
    rows = held_out_scores(recs, ys, cfg, bl)
    assert [r["bag"] for r in rows] == [str(r.source) for r in recs]
    for r in rows:
        assert 0 <= r["signals_within"] <= r["signals_scored"] >= 10
    assert held_out_scores(recs[:1], ys[:1], cfg, bl) == []
