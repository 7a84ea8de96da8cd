"""The fast core's shortcuts against slow, independent references.

Each cheaper form in the kernel is checked here against the plain form it stands for, written
out in Python: the exact matching slope against a central difference, the closed-form inverse
of the pipe loss against Eq. 21 itself, the walked beta(pr) against a bisection, the bounded
recuperator (2 passes, neighbour-predicted mean c_p; or one division from each cell's memory
of the last step) against cells iterated to convergence,
and the Newton stop of T(h) against a bisection of h(T).
"""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.components import pipe, recuperator
from mgt_twin.components.map_lookup import beta_from_pr
from mgt_twin.model import kernel
from mgt_twin.model.layout import MAX_CELLS, NX, P, S, U, X, Y
from mgt_twin.model.plant import Plant
from mgt_twin.model.scenario import build_inputs, initialise, load_scenario
from mgt_twin.thermo.nasa7 import cp as cp_np
from mgt_twin.thermo.nasa7 import h as h_np
from mgt_twin.thermo.nasa7 import t_from_h_scalar


@pytest.fixture(scope="module")
def ramp_states(cfg):
    """(plant, inputs, states, outputs) at 12 sample instants of the hot-start ramp and hold."""
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)
    pl = Plant(cfg, n=1)
    initialise(pl, sc, u[0])
    xs, ys, us = [], [], []
    for j in range(0, 2400, 200):            # 0-240 s: light ramp, end of ramp, hold
        xs.append(pl.x[0].copy())
        us.append(u[j])
        ys.append(pl.simulate(u[j:j + 1], t0=0.1 * j).y[0, 0])
        pl.simulate(u[j + 1:j + 200], t0=0.1 * (j + 1))
    return pl, np.array(us), np.array(xs), np.array(ys)


def _cycle_args(pl, uj, x):
    m = pl.maps
    return (pl.p[0], m.ctab, m.cax, m.ttab, m.tax, x[X.OMEGA], uj[U.T_IN], uj[U.P_IN], uj[U.P_AMB], x[X.T_C_OUT],
            x[X.T_REC_C_OUT], x[X.T_CC_OUT], x[X.T_T_OUT], x[X.T_REC_H_OUT], x[X.M_F])


def test_matching_slope_is_the_derivative_of_the_residual(ramp_states):
    pl, us, xs, ys = ramp_states
    for uj, x, y in zip(us, xs, ys):
        args = _cycle_args(pl, uj, x)
        beta, h = y[Y.BETA_C], 1e-7
        slope = kernel._cycle_residual(*args, beta)[-1]
        fd = (kernel._cycle_residual(*args, beta + h)[0] - kernel._cycle_residual(*args, beta - h)[0]) / (2 * h)
        assert slope > 0.0 and slope == pytest.approx(fd, rel=1e-6)
        # and the matching converges on it: residual below the tolerance at the returned beta
        b, ok, edge, cyc = kernel.match(*args, x[X.BETA_C])
        assert ok and edge == 0 and abs(cyc[0]) < pl.p[0, P.MATCH_TOL]


def test_inlet_pressure_inverts_eq21_exactly():
    rng = np.random.default_rng(3)
    for _ in range(200):
        p_out, t, m = rng.uniform(0.9e5, 4e5), rng.uniform(280.0, 1300.0), rng.uniform(0.005, 0.2)
        a, b = rng.uniform(0.0, 30.0), rng.uniform(0.0, 0.5)
        p_in = pipe.inlet_pressure(p_out, t, m, a, b, 288.15, 101325.0)
        assert pipe.outlet_pressure(p_in, t, m, a, b, 288.15, 101325.0) == pytest.approx(p_out, rel=1e-13)
        # the differential of the inverse, used by the matching's slope
        dm = 1e-6 * m
        _, d = pipe.inlet_pressure_d(p_out, 0.0, t, m, dm, a, b, 288.15, 101325.0)
        fd = pipe.inlet_pressure(p_out, t, m + dm, a, b, 288.15, 101325.0) - p_in
        assert d == pytest.approx(fd, rel=1e-4, abs=1e-9)


def test_walked_beta_from_pr_equals_a_bisection(ramp_states):
    pl = ramp_states[0]
    tab, ax = pl.maps.ttab, pl.maps.tax
    nb = int(ax[5])
    rng = np.random.default_rng(5)
    for _ in range(300):
        speed = rng.uniform(ax[0], ax[0] + ax[1] * (ax[2] - 1))
        i = min(int((speed - ax[0]) / ax[1]), int(ax[2]) - 2)
        fs = (speed - ax[0]) / ax[1] - i
        line = (1 - fs) * tab[0, i] + fs * tab[0, i + 1]
        pr = rng.uniform(line[0], line[-1])
        lo, hi = 0, nb - 1                      # the bisection the walk replaced
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if line[mid] <= pr else (lo, mid)
        expected = ax[3] + ax[4] * (lo + (pr - line[lo]) / (line[hi] - line[lo]))
        assert beta_from_pr(tab, ax, speed, pr)[0] == expected


def _converged_cells(c, m, t_in, t_walls, ua_cell):
    """Cell by cell, each mean-c_p fixed point iterated until it stops moving (the reference)."""
    t, out = t_in, []
    for tw in t_walls:
        h_in, t_out = float(h_np(c, t)), t
        cp = float(cp_np(c, t))
        for _ in range(50):
            new = tw + (t - tw) * np.exp(-ua_cell / (m * cp))
            if abs(new - t_out) < 1e-13 * new:
                break
            t_out = new
            cp = (float(h_np(c, t_out)) - h_in) / (t_out - t) if abs(t_out - t) > 1e-6 else float(cp_np(c, t))
        out.append(t_out)
        t = t_out
    return np.array(out)


@pytest.mark.parametrize("memory", ["none", "run", "stale"])
@pytest.mark.parametrize("profile", ["flat", "ramp"])
def test_bounded_recuperator_matches_converged_cells(cfg, ramp_states, profile, memory):
    """Within 1e-6 K of fully converged cells (the sensors' bands are ~1 K), inside its walls, exact energy.

    memory "run": each cell starts from its own memory of the step before, as in the run (the
    one-division path of recuperator._own_stream); "none": a start state's first step; "stale":
    the memory of a state 20 s earlier (its prediction is far off: the full passes must take over)."""
    pl, _, xs, ys = ramp_states
    n = int(pl.p[0, P.N_CELLS])
    ua = pl.p[0, P.UA]
    c_gas = np.empty((2, 7))
    for j, (x, y) in enumerate(zip(xs[::3], ys[::3])):
        tw = np.full(MAX_CELLS, 700.0) if profile == "flat" else x[X.T_W0:X.T_W0 + MAX_CELLS].copy()
        mem = x[X.REC_E_C0:X.REC_HAVE + 1].copy()
        if memory == "none":
            mem[:] = 0.0
        elif memory == "stale":
            mem = xs[max(3 * j - 1, 1), X.REC_E_C0:X.REC_HAVE + 1].copy()
        else:
            assert mem[-1] == (1.0 if j > 0 else 0.0)      # the run's states carry it, the start state not
        kernel.combustor.products_coeffs(pl.c_air, pl.c_nu, y[Y.FAR], c_gas)
        m_c, m_h, t2, t5 = y[Y.M_AIR], y[Y.M_GAS], y[Y.T2], y[Y.T5]
        dtw = np.empty(NX)
        t3, t6, q_c, q_h, q_loss, crossed = recuperator.step(recuperator.BOUNDED, pl.c_air, m_c, t2, c_gas, m_h, t5,
                                                              tw, n, ua, 0.0, 288.15, 1e4, dtw, mem, MAX_CELLS)
        cold = _converged_cells(pl.c_air, m_c, t2, tw[:n], ua / n)
        hot = _converged_cells(c_gas, m_h, t5, tw[:n][::-1], ua / n)
        assert abs(t3 - cold[-1]) < 1e-6 and abs(t6 - hot[-1]) < 1e-6
        assert min(t2, tw[:n].min()) <= t3 <= max(t2, tw[:n].max())          # second law: never past its walls
        assert min(t5, tw[:n].min()) <= t6 <= max(t5, tw[:n].max())
        assert q_c == pytest.approx(m_c * (float(h_np(pl.c_air, t3)) - float(h_np(pl.c_air, t2))), rel=1e-9)
        assert q_h == pytest.approx(m_h * (float(h_np(c_gas, t5)) - float(h_np(c_gas, t6))), rel=1e-9)
        assert np.sum(dtw[:n]) * 1e4 / n == pytest.approx(q_h - q_c - q_loss, rel=1e-9, abs=1e-6)
        assert not crossed


def test_t_from_h_stop_is_within_1e12_of_the_root(cfg):
    pl = Plant(cfg, n=1)
    rng = np.random.default_rng(11)
    for _ in range(100):
        t = rng.uniform(260.0, 1400.0)
        if abs(t - 1000.0) < 0.01:            # the NASA ranges' own seam (test_thermo bounds it)
            continue
        hh = float(h_np(pl.c_air, t))
        lo, hi = t - 60.0, t + 60.0              # bisection of h(T) = hh to the last bit
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if float(h_np(pl.c_air, mid)) < hh else (lo, mid)
        for guess in (t - 40.0, t + 1.0, t + 35.0):
            assert t_from_h_scalar(pl.c_air, hh, guess) == pytest.approx(0.5 * (lo + hi), rel=1e-12)


def _step_by_step(cfg, scenario, seconds, no_history):
    """Run ``scenario`` step by step through control_tick + plant_step; with ``no_history`` the
    beta predictor's history is wiped before each step (the matching then starts from the last
    beta, the kernel before the predictor).  Returns (outputs per step, steps whose first cycle
    evaluation was already inside the matching tolerance)."""
    sc = load_scenario(scenario)
    u = build_inputs(sc, cfg)
    pl = Plant(cfg, n=1)
    initialise(pl, sc, u[0])
    assert pl.x[0, X.BETA_HIST] == 0.0          # a start state carries no history
    x, p, m = pl.x[0], pl.p[0], pl.maps
    y = np.zeros(len(Y))
    c_gas, dtw = np.empty((2, 7)), np.empty(NX)
    rows, first_hit = [], 0
    for j in range(int(round(seconds / p[P.SAMPLE_DT]))):
        for k in range(pl.steps_per_sample):
            p_el, m_f, _ = kernel.control_tick(x, p, u[j], x[X.T_T_OUT], k == 0)
            if no_history:
                x[X.BETA_HIST] = 0.0
            args = (p, m.ctab, m.cax, m.ttab, m.tax, x[X.OMEGA], u[j, U.T_IN], u[j, U.P_IN], u[j, U.P_AMB],
                    x[X.T_C_OUT], x[X.T_REC_C_OUT], x[X.T_CC_OUT], x[X.T_T_OUT], x[X.T_REC_H_OUT], m_f)
            first_hit += abs(kernel._cycle_residual(*args, kernel._beta_start(x))[0]) < p[P.MATCH_TOL]
            kernel.plant_step(x, p, pl.c_air, pl.c_nu, pl.r_air, pl.r_nu, m.ctab, m.cax, m.ttab, m.tax,
                              u[j, U.T_IN], u[j, U.P_IN], u[j, U.P_AMB], p_el, m_f, y, c_gas, dtw)
            rows.append(y.copy())
    return np.array(rows), first_hit


def test_beta_predictor_skips_the_newton_step_and_keeps_the_root(cfg):
    """The matching starts from beta extrapolated over the last three steps (kernel._beta_start):
    in more than half the steps of the hot-start ramp (0-60 s) the first cycle evaluation is already
    converged, where from the last beta almost none is; the answers are the same root, to the
    matching tolerance."""
    with_pred, hits = _step_by_step(cfg, "hot_start", 60.0, no_history=False)
    without, hits0 = _step_by_step(cfg, "hot_start", 60.0, no_history=True)
    n = len(with_pred)
    assert hits > 0.5 * n and hits0 < 0.01 * n, (hits, hits0, n)     # 56 % and 0.05 % measured
    assert np.abs(with_pred[:, Y.MATCH_RESIDUAL]).max() < cfg["simulation.matching_tolerance"]
    for col in (Y.T3, Y.T4, Y.T5, Y.T6):
        assert np.abs(with_pred[:, col] - without[:, col]).max() < 1e-6          # K
    assert np.abs(with_pred[:, Y.P_EL_INST] - without[:, Y.P_EL_INST]).max() < 1e-3   # W
    assert np.abs(with_pred[:, Y.BETA_C] - without[:, Y.BETA_C]).max() < 1e-8


def test_a_state_outside_the_model_is_a_status_bit_not_an_exception(cfg):
    """An all-zero state divides by zero at once.  Compiled with error_model="numpy" the
    ensemble (prange) carries on with NaN and says so in S.NONFINITE; with numba's default
    Python error model the ZeroDivisionError raised inside the parallel loop was lost or
    came back as `SystemError: _numba_unpickle returned a result with an exception set`
    once the thread pool had run (a calibration after the ensemble benchmark)."""
    from mgt_twin.model.layout import S
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:20]
    good = Plant(cfg, n=4)
    initialise(good, sc, u[0])
    assert not np.any(good.simulate(u).status & S.NONFINITE)   # the thread pool has run
    bad = Plant(cfg, n=4)                                      # never initialised: zeros
    res = bad.simulate(u)
    assert np.all(res.status & S.NONFINITE)
    assert np.all(res.y[:, 0, Y.STATUS].astype(int) & S.NONFINITE)


def _nested_match(args, tol, beta0):
    """The matching as it was written before core5 (Newton loop, then the edges, each its own
    call of the cycle): the reference for the single-loop form the step inlines."""
    beta = min(max(beta0, 0.0), 1.0)
    lo, hi = 0.0, 1.0
    for _ in range(kernel._NEWTON_MAX):
        cyc = kernel._cycle_residual(*args, beta)
        if abs(cyc[0]) < tol:
            return beta, True, 0, cyc
        lo, hi = (lo, beta) if cyc[0] > 0.0 else (beta, hi)
        nb = beta - cyc[0] / cyc[17] if cyc[17] > 0.0 else 0.5 * (lo + hi)
        if nb <= lo or nb >= hi:
            nb = 0.5 * (lo + hi)
        if hi - lo < 1e-12:
            break
        beta = nb
    c0 = kernel._cycle_residual(*args, 0.0)
    if c0[0] > 0.0:
        return 0.0, False, int(S.C_CHOKE), c0
    c1 = kernel._cycle_residual(*args, 1.0)
    if c1[0] < 0.0:
        return 1.0, False, int(S.C_SURGE), c1
    return beta, False, int(S.MATCH_FAILED), kernel._cycle_residual(*args, beta)


def test_single_loop_matching_is_the_nested_one_edges_included(cfg, nominal):
    """kernel.match evaluates the cycle from one call site (so that it inlines); every outcome --
    converged, choke, surge, failed (tolerance 0) -- must be the nested form's, bit for bit."""
    x, m = nominal.plant.x[0], nominal.plant.maps
    p = nominal.plant.p[0].copy()
    seen = set()
    for f_scale in np.geomspace(1e-3, 1e3, 13):
        for w, t4_scale in ((0.5, 1.0), (1.0, 1.0), (1.3, 1.0), (1.3, 0.35)):
            for tol in (nominal.plant.p[0, P.MATCH_TOL], 0.0):
                p[P.MATCH_TOL] = tol
                args = (p, m.ctab, m.cax, m.ttab, m.tax, x[X.OMEGA] * w, 288.15, 101325.0, 101325.0, x[X.T_C_OUT],
                        x[X.T_REC_C_OUT], x[X.T_CC_OUT] * t4_scale, x[X.T_T_OUT], x[X.T_REC_H_OUT], x[X.M_F] * f_scale)
                new, old = kernel.match(*args, 0.4), _nested_match(args, tol, 0.4)
                assert new[:3] == old[:3] and new[3] == old[3]
                seen.add(new[2])
    assert seen == {0, int(S.C_CHOKE), int(S.C_SURGE), int(S.MATCH_FAILED)}
