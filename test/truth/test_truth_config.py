"""The truth engine's configurations and schedules: every number sourced, schedules as documented."""
from __future__ import annotations

import pytest

from mgt_truth import get_schedule
from mgt_truth.engine import SOURCES, load_engine
from mgt_twin.errors import UserError


@pytest.mark.parametrize("eng", [1, 2])
def test_every_number_has_a_unit_source_and_note(eng):
    spec = load_engine(eng)
    assert len(spec.p) > 80
    for key, meta in spec.meta.items():
        assert meta["source"] in SOURCES, key
        assert str(meta["unit"]).strip() and len(str(meta["note"]).strip()) > 10, key
    assert spec["design.speed_rpm"] == 100000.0
    assert spec["recuperator.segments"] >= 30


def test_engine_2_notes_name_the_difference():
    one, two = load_engine(1), load_engine(2)
    for key in one.p:
        if one.p[key] != two.p[key] and two.meta[key]["source"] != "tuned":
            assert "engine 1:" in two.meta[key]["note"], key


def test_bad_engine_number():
    with pytest.raises(UserError, match="engine"):
        load_engine(3)


def test_schedules_shape():
    hs = get_schedule("hot_start", duration_s=120.0, ambient_c=30.0)
    assert hs.segments[0].t1_s == 60.0 and hs.segments[0].n_ref_frac == (0.30, 1.00)
    assert hs.segments[-1].t1_s == 120.0 and hs.t_amb_k == pytest.approx(303.15)
    assert get_schedule("hot_start").segments[0].t1_s == 150.0
    ss = get_schedule("speed_steps")
    assert ss.duration_s == 900.0
    assert [s.n_ref_frac[0] for s in ss.segments] == [1.0, 0.9, 0.8, 0.9, 1.0]
    lh = get_schedule("load_holds", duration_s=60.0, ambient_c=5.0, ambient_pa=98000.0)
    assert [(s.n_ref_frac[0], s.tot_ref_dk[0]) for s in lh.segments] == \
        [(0.9, 0.0), (0.9, -40.0), (0.8, 0.0), (0.8, -40.0), (0.7, 0.0), (0.7, -40.0)]
    assert lh.ambient_pa == 98000.0 and lh.segments[-1].t1_s == 60.0
    for sc in (hs, ss, lh):
        for a, b in zip(sc.segments, sc.segments[1:]):
            assert a.t1_s == b.t0_s


@pytest.mark.parametrize("kw,field", [({"duration_s": 1.0}, "duration_s"), ({"ambient_c": 70.0}, "ambient_c"),
                                      ({"ambient_pa": 5e4}, "ambient_pa")])
def test_bad_schedule_parameters(kw, field):
    with pytest.raises(UserError, match=field):
        get_schedule("speed_steps", **kw)
