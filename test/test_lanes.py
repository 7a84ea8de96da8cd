"""The ensemble's blocked step against the one-engine step.

``kernel.run`` steps blocks of engines together, with their recuperators side by side
(``recuperator.step_lanes``, vectorised across engines).  Its promise is that every engine's
run is, bit for bit, the run it has alone (``plant_step``, which the live plant node also
takes).  Checked here with engines that differ where the lanes could disagree: parameters,
effect channels that reach the recuperator or the step around it (leak, wall heat loss, UA
flow exponent), cell memory missing or stale, a stagnant stream, and a block whose engines
differ in recuperator form (it falls back to plant_step).
"""
from __future__ import annotations

import numpy as np
import pytest

from mgt_twin.components import combustor, recuperator
from mgt_twin.model import kernel
from mgt_twin.model.config import load_config
from mgt_twin.model.layout import MAX_CELLS, NX, P, S, U, X, Y
from mgt_twin.model.plant import Plant
from mgt_twin.model.scenario import build_inputs, initialise, load_scenario
from mgt_twin.paths import share_dir
from mgt_twin.thermo import isentropic, nasa7

N_MEM = 4 * MAX_CELLS + 3


def _states(cfg, scenario, every):
    """(plant, states, outputs): the state before, and the outputs of, every ``every``-th step of
    the scenario run step by step (control_tick + plant_step, as kernel.run orders them), so
    that steps at the sample instants (a new fuel command) and between them are both there."""
    sc = load_scenario(scenario)
    u = build_inputs(sc, cfg)
    pl = Plant(cfg, n=1)
    initialise(pl, sc, u[0])
    x, p, m = pl.x[0], pl.p[0], pl.maps
    y, c_gas, dtw = np.zeros(len(Y)), np.empty((2, 7)), np.empty(NX)
    xs, ys, i = [], [], 0
    for j in range(len(u)):
        for k in range(pl.steps_per_sample):
            p_el, m_f, _ = kernel.control_tick(x, p, u[j], x[X.T_T_OUT], k == 0)
            keep = i % every == 0
            if keep:
                xs.append(x.copy())
            kernel.plant_step(x, p, pl.c_air, pl.c_nu, pl.r_air, pl.r_nu, m.ctab, m.cax, m.ttab, m.tax,
                              u[j, U.T_IN], u[j, U.P_IN], u[j, U.P_AMB], p_el, m_f, y, c_gas, dtw)
            if keep:
                ys.append(y.copy())
            i += 1
    return pl, np.array(xs), np.array(ys)


@pytest.mark.parametrize("scenario", ["hot_start", "speed_steps"])
def test_recuperator_lanes_are_the_scalar_step_bit_for_bit(cfg, scenario):
    """16 lanes at a time, each a different recorded state (mixed sample and mid-sample steps,
    so the lanes take every path of the cell: common, further passes, scalar), some with their
    memory wiped or taken from another state, one with a stagnant cold stream and a wall loss."""
    pl, xs, ys = _states(cfg, scenario, 3)
    n = int(pl.p[0, P.N_CELLS])
    ua, cap = pl.p[0, P.UA], pl.p[0, P.C_WALL]
    lanes = recuperator.LANES
    rng = np.random.default_rng(7)
    b = np.zeros(recuperator.N_LANE_ROWS * lanes)
    tw, mem, dtw = np.empty((MAX_CELLS, lanes)), np.empty((N_MEM, lanes)), np.empty((MAX_CELLS, lanes))
    wc, wh, cg = np.empty((MAX_CELLS, lanes)), np.empty((MAX_CELLS, lanes)), np.empty((lanes, 2, 7))
    checked = 0
    for start in range(0, len(xs) - lanes, 5):
        want = []
        for ln in range(lanes):
            q = start + ln
            x, y = xs[q], ys[q]
            combustor.products_coeffs(pl.c_air, pl.c_nu, y[Y.FAR], cg[ln])
            m_c, m_h, g_loss = y[Y.M_AIR], y[Y.M_GAS], 0.0
            memory = x[X.REC_E_C0:X.REC_E_C0 + N_MEM].copy()
            kind = rng.integers(0, 8)
            if kind == 0:
                memory[:] = 0.0                                   # a start state's first step
            elif kind == 1:
                memory = xs[rng.integers(0, len(xs)), X.REC_E_C0:X.REC_E_C0 + N_MEM].copy()   # stale
            elif kind == 2:
                m_c, g_loss = 0.0, 3.0                            # stagnant cold stream, a wall loss
            walls = x[X.T_W0:X.T_W0 + MAX_CELLS]
            tw[:, ln], mem[:, ln] = walls, memory
            recuperator.lane_inputs(b, ln, n, m_c, y[Y.T2], m_h, y[Y.T5], cg[ln], ua, cap, g_loss, 288.15)
            d1, m1 = np.empty(NX), memory.copy()
            out = recuperator.step(recuperator.BOUNDED, pl.c_air, m_c, y[Y.T2], cg[ln], m_h, y[Y.T5], walls.copy(),
                                   n, ua, g_loss, 288.15, cap, d1, m1, MAX_CELLS)
            want.append((out, d1[:n].copy(), m1))
        recuperator.step_lanes(lanes, n, pl.c_air, cg, b, tw, mem, dtw, wc, wh, MAX_CELLS)
        for ln, (out, d1, m1) in enumerate(want):
            t_c, t_h, q_c, q_h, q_loss = recuperator.lane_outputs(b, ln)
            assert (t_c, t_h, q_c, q_h, q_loss) == out[:5], (start, ln)
            assert np.array_equal(dtw[:n, ln], d1), (start, ln)
            assert np.array_equal(mem[:, ln], m1), (start, ln)
            checked += 1
    assert checked >= 40 * lanes


@pytest.mark.parametrize("expand", [False, True])
def test_isentropic_lanes_are_the_scalar_outlets_bit_for_bit(cfg, expand):
    """``isentropic.entropy_lanes`` against ``compression_h`` / ``expansion_h`` lane by lane:
    outlets either side of the NASA range break, guesses from none (a start state's pow) to
    a step old or far off, the products' coefficients per lane (turbine) or the air's for all
    (compressor), and lanes whose Newtons stop after different numbers of steps."""
    g = Plant(cfg, n=1)
    rng = np.random.default_rng(11 + expand)
    lanes = recuperator.LANES
    w = np.zeros((isentropic.ISO_ROWS, lanes))
    c = np.empty((lanes, 2, 7))
    crossed = checked = 0
    for trial in range(300):
        nl = int(rng.integers(1, lanes + 1))
        want = []
        for ln in range(nl):
            if expand:
                far = rng.uniform(0.005, 0.03)
                combustor.products_coeffs(g.c_air, g.c_nu, far, c[ln])
                cl, r = c[ln], (g.r_air + far * g.r_nu) / (1.0 + far)
                t_in, pr = rng.uniform(900.0, 1400.0), rng.uniform(1.2, 5.0)
            else:
                cl, r = g.c_air, g.r_air
                t_in, pr = rng.uniform(250.0, 900.0), rng.uniform(1.2, 5.0)
            eta = rng.uniform(0.6, 0.9)
            fn = isentropic.expansion_h if expand else isentropic.compression_h
            h_in = float(nasa7.h(cl, t_in))
            h_ss, _, t_is = fn(cl, r, t_in, h_in, pr, eta, isentropic.ENTROPY, 0.0)
            kind = rng.integers(0, 4)
            guess = (0.0, t_is * (1.0 + rng.normal(0.0, 1e-4)), t_is + rng.normal(0.0, 30.0), np.nan)[kind]
            want.append(fn(cl, r, t_in, h_in, pr, eta, isentropic.ENTROPY, guess) + (h_in,))
            crossed += (t_in < nasa7.T_MID) != (t_is < nasa7.T_MID)
            w[isentropic.W_T_IN, ln], w[isentropic.W_PR, ln], w[isentropic.W_ETA, ln] = t_in, pr, eta
            w[isentropic.W_GUESS, ln], w[isentropic.W_R, ln] = guess, r
        if not expand:
            c[0] = g.c_air
        isentropic.entropy_lanes(c, expand, w, nl, expand)
        for ln, (h_ss, _, t_is, h_in) in enumerate(want):
            assert (w[isentropic.W_H_SS, ln], w[isentropic.W_T_IS, ln], w[isentropic.W_H_IN, ln]) == (
                h_ss, t_is, h_in), (trial, ln)
            checked += 1
    assert checked > 1000 and crossed > 20


def _varied_plant(cfg, n, sc, u):
    """``n`` engines that differ: UA, efficiencies, leak, wall loss, UA flow exponent."""
    pl = Plant(cfg, n=n)
    initialise(pl, sc, u[0])
    rng = np.random.default_rng(3)
    pl.p[:, P.FX_UA] = rng.uniform(0.9, 1.1, n)
    pl.p[:, P.FX_ETA_C] = rng.uniform(0.97, 1.0, n)
    pl.p[:, P.FX_ETA_T] = rng.uniform(0.97, 1.0, n)
    pl.p[::3, P.FX_LEAK] = 2e-6                     # a cold-to-hot leak (mixes after the recuperator)
    pl.p[1::4, P.FX_G_REC_LOSS] = 4.0               # wall heat loss (a lane input)
    pl.p[2::5, P.CAL_UA_FLOW_EXP] = 0.6             # UA moves with the gas flow
    return pl


def _alone(cfg, x, p, u, t0=0.0):
    one = Plant(cfg, n=1)
    one.x[0], one.p[0] = x, p
    res = one.simulate(u, t0)
    return res, one


@pytest.mark.parametrize("engine", ["micro10", "bench_engine", "bench_engine_entropy"])
@pytest.mark.parametrize("scenario", ["hot_start", "speed_steps"])
def test_each_engine_of_an_ensemble_runs_as_it_runs_alone(cfg, scenario, engine):
    """19 engines: two blocks on two threads (or one block of 16 and one of 3), outputs, final
    states and parameters equal to the last bit to each engine run by itself -- on the twin's
    config and on the second engine's (``config/bench_engine.yaml``: its own compressor and
    turbine maps, recuperator and losses), with its own mean-kappa isentropic method (each
    lane's scalar outlets) and with the exact one (``isentropic.entropy_lanes``).  On the
    twin's config engine 17 takes the mean-kappa method, so that its block mixes the two."""
    if engine != "micro10":
        cfg = load_config(share_dir() / "config" / "bench_engine.yaml")
    sc = load_scenario(scenario)
    u = build_inputs(sc, cfg)[:1500]
    many = _varied_plant(cfg, 19, sc, u)
    if engine == "bench_engine_entropy":
        many.p[:, P.ISEN_METHOD] = isentropic.ENTROPY
    elif engine == "micro10":
        assert np.all(many.p[:, P.ISEN_METHOD] == isentropic.ENTROPY)
        many.p[17, P.ISEN_METHOD] = isentropic.PAPER
    else:
        assert np.all(many.p[:, P.ISEN_METHOD] == isentropic.PAPER)
    x0, p0 = many.x.copy(), many.p.copy()
    res = many.simulate(u)
    assert not np.any(res.status & S.NONFINITE)
    for e in range(19):
        alone, one = _alone(cfg, x0[e], p0[e], u)
        assert np.array_equal(alone.y[0], res.y[e]), e
        assert np.array_equal(one.x[0], many.x[e]) and np.array_equal(one.p[0], many.p[e]), e
        assert alone.status[0] == res.status[e]


def test_a_run_goes_on_from_where_a_blocked_run_left_its_memory(cfg):
    """The cells' memory lives lane-wise during a run and is written back to the state at its
    end: a run cut in two is the run in one piece (but for the rounding of its time stamps)."""
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:600]
    many = _varied_plant(cfg, 16, sc, u)
    x0, p0 = many.x.copy(), many.p.copy()
    whole = many.simulate(u).y
    many.x[:], many.p[:] = x0, p0
    first = many.simulate(u[:300]).y
    assert np.any(many.x[:, X.REC_E_C0:X.REC_E_C0 + MAX_CELLS] != x0[:, X.REC_E_C0:X.REC_E_C0 + MAX_CELLS])
    second = many.simulate(u[300:], t0=30.0).y
    both = np.concatenate([first, second], axis=1)
    keep = np.arange(whole.shape[2]) != Y.TIME       # t0 + j dt rounds differently from j' dt
    assert np.array_equal(both[:, :, keep], whole[:, :, keep])


def test_a_block_of_mixed_recuperator_forms_falls_back_to_the_scalar_step(cfg):
    """Lanes need one form and one cell count per block; a block with a paper-form engine
    steps each of its engines by plant_step, with the same answers."""
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:300]
    many = _varied_plant(cfg, 6, sc, u)
    many.p[4, P.REC_MODEL] = recuperator.PAPER
    many.p[4, P.N_CELLS] = 1
    many.p[4, P.UA] = cfg["recuperator.ua_w_k"]
    x0, p0 = many.x.copy(), many.p.copy()
    res = many.simulate(u)
    for e in range(6):
        alone, _ = _alone(cfg, x0[e], p0[e], u)
        assert np.array_equal(alone.y[0], res.y[e]), e


def test_blocks_cover_every_engine_once(cfg):
    """Block bounds for awkward counts: every engine stepped exactly once (its own outputs)."""
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:50]
    for n in (1, 2, 3, 15, 16, 17, 33):
        pl = Plant(cfg, n=n)
        initialise(pl, sc, u[0])
        pl.p[:, P.FX_UA] = np.linspace(0.9, 1.1, n)
        x0, p0 = pl.x.copy(), pl.p.copy()
        res = pl.simulate(u)
        for e in range(n):
            alone, _ = _alone(cfg, x0[e], p0[e], u)
            assert np.array_equal(alone.y[0], res.y[e]), (n, e)
    assert kernel.LANES == recuperator.LANES
