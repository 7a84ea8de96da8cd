"""Scenarios hot_start (Fig. 8) and speed_steps (Fig. 12): solver health and control quality."""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.model.layout import S, Y, describe_status

STEPS_S = (60.0, 240.0, 420.0, 600.0)      # N_ref step times of config/scenarios/speed_steps.yaml
OVERSHOOT_MAX = 0.02                       # of the step size
SETTLE_S = 5.0
SETTLE_BAND = 0.02                         # of the step size
TOT_BAND_K = 5.0
TOT_FROM_S = 30.0


@pytest.mark.parametrize("name", ["hot_start", "speed_steps"])
def test_runs_clean(request, name):
    res = request.getfixturevalue(name)
    y = res.y[0]
    assert np.all(np.isfinite(y))
    bad = S.MATCH_FAILED | S.C_SURGE | S.C_CHOKE | S.C_SPEED_LOW | S.C_SPEED_HIGH | S.T_SPEED_LOW | S.T_SPEED_HIGH
    assert not int(res.status[0]) & bad, describe_status(int(res.status[0]))
    # compressor and turbine flows and pressures agree at every recorded step
    assert np.max(np.abs(y[:, Y.MATCH_RESIDUAL])) < 1e-8
    assert y[-1, Y.TIME] >= (399.9 if name == "hot_start" else 779.9)


def test_hot_start_covers_30_to_100_percent_speed(hot_start, cfg):
    n = hot_start.y[0, :, Y.SPEED_RPM] / cfg["design.speed_rpm"]
    assert n.min() == pytest.approx(0.30, abs=0.005) and n.max() > 0.995
    # 21 % -> 100 % of nominal fuel over 150 s, then held (open loop, Fig. 8)
    mf = hot_start.y[0, :, Y.M_F] / cfg["fuel_controller.fuel_nominal_kg_s"]
    assert mf[0] == pytest.approx(0.21, rel=1e-6) and mf[-1] == pytest.approx(1.0, rel=1e-6)
    # TIT stays within an uncooled radial turbine's range
    assert hot_start.y[0, :, Y.T4].max() - 273.15 < 950.0


def _step_metrics(res, t_step: float):
    y = res.y[0]
    t = y[:, Y.TIME]
    before = y[np.searchsorted(t, t_step) - 1, Y.N_REF_RPM]
    after = y[np.searchsorted(t, t_step + 1.0), Y.N_REF_RPM]
    size = after - before
    win = (t >= t_step) & (t < t_step + 170.0)
    n = y[win, Y.SPEED_RPM]
    overshoot = max(0.0, np.max((n - after) * np.sign(size))) / abs(size)
    late = (t >= t_step + SETTLE_S) & (t < t_step + 170.0)
    settle_err = np.max(np.abs(y[late, Y.SPEED_RPM] - after)) / abs(size)
    return size, overshoot, settle_err


@pytest.mark.parametrize("t_step", STEPS_S)
def test_speed_step_overshoot_and_settling(speed_steps, cfg, t_step):
    size, overshoot, settle_err = _step_metrics(speed_steps, t_step)
    assert abs(size) / cfg["design.speed_rpm"] == pytest.approx(0.1, abs=1e-9)   # 10 % of nominal speed
    assert overshoot < OVERSHOOT_MAX
    assert settle_err < SETTLE_BAND


@pytest.mark.parametrize("t_step", STEPS_S)
def test_tot_held_after_each_step(speed_steps, t_step):
    y = speed_steps.y[0]
    t = y[:, Y.TIME]
    nxt = [s for s in STEPS_S if s > t_step]
    end = nxt[0] if nxt else t[-1] + 1.0
    win = (t >= t_step + TOT_FROM_S) & (t < end)
    err = np.abs(y[win, Y.T5] - y[win, Y.TOT_REF])
    assert err.max() < TOT_BAND_K


def test_ensemble_equals_single_engine(cfg):
    """The batch of N engines runs the same code path as N = 1: identical results."""
    from mgt_twin.model.plant import Plant
    from mgt_twin.model.scenario import build_inputs, initialise, load_scenario
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:600]
    one = Plant(cfg, n=1)
    initialise(one, sc, u[0])
    many = Plant(cfg, n=4)
    many.x[:] = one.x[0]
    many.p[2, :] = many.p[0, :]
    r1 = one.simulate(u)
    r4 = many.simulate(u)
    for e in range(4):
        np.testing.assert_array_equal(r4.y[e], r1.y[0])
