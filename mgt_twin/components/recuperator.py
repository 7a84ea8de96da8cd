"""Recuperator (paper Eqs. 12-17), as written and in a bounded, second-law-safe form.

``PAPER`` form, Eqs. (12)-(13): each stream exchanges with one lumped wall at T_w by
Q = UA (T_w - (T_in + T_out)/2), the mean heat capacity iterated to convergence.  This
reaches the MICRO-10's 90 % effectiveness only with UA ~ 18 m c_p per side, and whenever
UA/2 > m c_p the outlet crosses the wall temperature: the cold stream leaves hotter than
the wall that heats it, which the second law forbids.  It is implemented exactly as the
paper writes it, and every step on which it happens is flagged (``S.REC_SECOND_LAW``).

``BOUNDED`` form: the core is split into n counterflow cells, each with its own wall
temperature (capacity m_rec c_rec / n) and the exact solution of a stream flowing past
an isothermal wall, T_out = T_w + (T_in - T_w) exp(-UA_cell / (m c_p)).  No outlet can
pass its wall, and as n grows the steady effectiveness tends to the counterflow value,
so 0.90 is reached with a UA of the same order.

Both conserve energy exactly: Q_c, Q_h of Eqs. (14)-(15) are computed as m (h_out - h_in)
with the NASA enthalpies, and the wall integrates their difference, Eq. (16).
"""
from __future__ import annotations

import math

import numpy as np

from ..thermo.jit import core_jit
from ..thermo.nasa7 import T_MID, cp_poly, cp_scalar, h_poly, h_scalar

PAPER = 0
BOUNDED = 1
_CP_ITER = 12          # mean-c_p fixed point of Eqs. (12)-(13)
_CP_TOL_K = 1e-7       # convergence of that fixed point, K
_M_MIN = 1e-9          # kg/s, below this a stream is treated as stagnant


@core_jit(inline=True)
def _mean_cp(c: np.ndarray, t_in: float, t_out: float) -> float:
    if abs(t_out - t_in) < 1e-6:
        return cp_scalar(c, t_in)
    return (h_scalar(c, t_out) - h_scalar(c, t_in)) / (t_out - t_in)


@core_jit(inline=True)
def paper_stream(c: np.ndarray, m: float, t_in: float, t_w: float, ua: float):
    """Eq. (12)/(13) for one stream: (T_out, Q gained by the stream, crossed_wall)."""
    if m < _M_MIN:
        return t_w, 0.0, False
    cp = cp_scalar(c, t_in)
    t_out = t_in
    for _ in range(_CP_ITER):
        mcp = m * cp
        t_new = ((mcp - ua / 2.0) * t_in + ua * t_w) / (ua / 2.0 + mcp)
        done = abs(t_new - t_out) < _CP_TOL_K
        t_out = t_new
        cp = _mean_cp(c, t_in, t_out)
        if done:
            break
    q = m * (h_scalar(c, t_out) - h_scalar(c, t_in))
    crossed = (t_out - t_w) * (t_in - t_w) < 0.0
    return t_out, q, crossed


# passes of the mean-c_p fixed point in a cell without a prediction (the first of each walk); 2 with one.
# Over hot_start the outlets stay within 8e-7 K of fully converged cells (test/test_kernel_core.py).
_WALL_ITER = 3
_SMALL_DX = 1e-3       # change of exponent below which a pass updates exp by its quadratic Taylor factor


@core_jit(inline=True)
def wall_stream_h(c: np.ndarray, m: float, t_in: float, h_in: float, t_w: float, ua: float):
    """A stream past an isothermal wall, exact exponential solution: (T_out, h_out).

    T_out = T_w + (T_in - T_w) exp(-UA / (m c_p,mean)), with the mean c_p between inlet
    and outlet iterated (each pass cuts the error ~1000x; three give ~2e-9 K).  The inlet
    enthalpy is passed in, and the outlet's is returned, because in a chain of cells one
    cell's outlet is the next one's inlet: each enthalpy is evaluated once.
    """
    if m < _M_MIN:
        return t_w, h_scalar(c, t_w)
    cp = cp_scalar(c, t_in)
    t_out = t_in
    h_out = h_in
    for it in range(_WALL_ITER):
        t_out = t_w + (t_in - t_w) * np.exp(-ua / (m * cp))
        h_out = h_scalar(c, t_out)
        if it < _WALL_ITER - 1:
            cp = (h_out - h_in) / (t_out - t_in) if abs(t_out - t_in) >= 1e-6 else cp_scalar(c, t_in)
    return t_out, h_out


@core_jit(inline=True)
def _wall_pair_h(c1: np.ndarray, m1: float, t1_in: float, h1_in: float, tw1: float, e1: float, c2: np.ndarray,
                 m2: float, t2_in: float, h2_in: float, tw2: float, e2: float, ua: float):
    """:func:`wall_stream_h` for two independent streams at once: (T1_out, h1_out, E1, T2_out, h2_out, E2).

    Interleaved so that the two serial exp -> h -> divide chains overlap.  ``e1``, ``e2``
    are predictions of each stream's factor E = exp(-UA/(m c_p,mean)) (the neighbouring
    cell's, <= 0 for none).  Without one, the mean c_p starts at c_p(T_in) and takes
    ``_WALL_ITER`` passes, as in :func:`wall_stream_h`.  With one, the outlet it predicts
    gives the first mean c_p as a secant (no exponential), which is ~1e-5 of c_p off
    instead of ~1e-2, so ``_WALL_ITER - 1`` passes reach the same ~1e-8 K.  Returns the
    factors E used last, the next cell's predictions.
    """
    if m1 < _M_MIN or m2 < _M_MIN:
        a, b = wall_stream_h(c1, m1, t1_in, h1_in, tw1, ua)
        c, d = wall_stream_h(c2, m2, t2_in, h2_in, tw2, ua)
        return a, b, 0.0, c, d, 0.0
    # the exponent -UA/(m c_p,mean) with c_p,mean = dh/dT as one division, a dT/dh
    a1 = -ua / m1
    a2 = -ua / m2
    n_pass = _WALL_ITER
    if e1 > 0.0 and e2 > 0.0:
        n_pass = _WALL_ITER - 1
        t1 = tw1 + (t1_in - tw1) * e1
        t2 = tw2 + (t2_in - tw2) * e2
        x1 = a1 * (t1 - t1_in) / (h_scalar(c1, t1) - h1_in) if abs(t1 - t1_in) >= 1e-6 else a1 / cp_scalar(c1, t1_in)
        x2 = a2 * (t2 - t2_in) / (h_scalar(c2, t2) - h2_in) if abs(t2 - t2_in) >= 1e-6 else a2 / cp_scalar(c2, t2_in)
    else:
        x1 = a1 / cp_scalar(c1, t1_in)
        x2 = a2 / cp_scalar(c2, t2_in)
    t1 = t1_in
    t2 = t2_in
    h1 = h1_in
    h2 = h2_in
    xp1 = 1.0                            # last pass's exponent (none yet: exp is taken)
    xp2 = 1.0
    for it in range(n_pass):
        # a later pass moves the exponent by ~1e-5: exp(x) = exp(x_prev) (1 + d + d^2/2) to
        # d^3/6 < 2e-10 relative (< 1e-11 K on the outlet), off the libm call on the chain
        d1 = x1 - xp1
        d2 = x2 - xp2
        e1 = e1 * (1.0 + d1 * (1.0 + 0.5 * d1)) if abs(d1) < _SMALL_DX else np.exp(x1)
        e2 = e2 * (1.0 + d2 * (1.0 + 0.5 * d2)) if abs(d2) < _SMALL_DX else np.exp(x2)
        xp1 = x1
        xp2 = x2
        t1 = tw1 + (t1_in - tw1) * e1
        t2 = tw2 + (t2_in - tw2) * e2
        h1 = h_scalar(c1, t1)
        h2 = h_scalar(c2, t2)
        if it < n_pass - 1:
            x1 = a1 * (t1 - t1_in) / (h1 - h1_in) if abs(t1 - t1_in) >= 1e-6 else a1 / cp_scalar(c1, t1_in)
            x2 = a2 * (t2 - t2_in) / (h2 - h2_in) if abs(t2 - t2_in) >= 1e-6 else a2 / cp_scalar(c2, t2_in)
    return t1, h1, e1, t2, h2, e2


# A cell's own factor E and dT/dh from the last step (``step``'s memory) predict its mean c_p
# to ~1e-6 (only the temperatures move it; the flow's share of the exponent is known exactly).
# When the first secant moves the exponent X by less than _OWN_DX, the outlet is corrected
# linearly from there (_own_stream): the fixed point contracts ~5e-4 per pass, so the error left
# is ~1e-3 K per unit of that move.  test/test_kernel_core.py (1e-6 K against converged cells,
# with a stale memory too) fails at 1e-3 and passes at 1e-4; at 1e-5 the hot start and the
# speed steps move by <= 2.3e-7 K against 1e-6.  The linear path alone is the exception in a
# transient: counted on 16 engines, one step every 2 s, 92 % of the cells of the hot start and
# 91 % of the speed steps' moved the exponent by more and took the two further passes.
_OWN_DX = 1e-5


@core_jit(inline=True)
def _taylor_exp(e: float, d: float) -> float:
    """exp(x + d) from e = exp(x) for |d| < _SMALL_DX: the cubic Taylor factor, d^4/24 < 5e-14
    relative (a cell's factor is carried from step to step through this, so it must not drift)."""
    return e * (1.0 + d * (1.0 + 0.5 * d * (1.0 + d * (1.0 / 3.0))))


@core_jit(inline=True)
def _own_stream(c: np.ndarray, a: float, t_in: float, h_in: float, t_w: float, em: float, km: float, am: float):
    """One stream through one cell from the cell's own memory of the last step: (T_out, h_out, E, k).

    ``a`` = -UA_cell/m of this step, ``am``, ``em``, ``km`` those of the last step (E and
    k = dT/dh = 1/c_p,mean): the exponent X = a k.  The predicted exponent a km differs from
    the last one only by the flow's change (exact), so E_p is carried by a Taylor factor, off
    the serial chain of cells (it needs neither this cell's inlet nor its neighbour).  The
    predicted outlet T_p's secant gives k and the exponent's correction d.  When |d| < _OWN_DX
    the outlet is T_p moved by (T_in - T_w) E_p (e^d - 1) and its enthalpy by c_p(T_p) times
    that (the moves are < 1e-4 K: the neglected c_p' term is < 1e-9 J/kg; energy stays exact,
    Q = m dh of the returned enthalpies), so the chain of a cell is one enthalpy and one
    division.  Otherwise full passes, as without memory.
    """
    x = a * km
    d = x - am * km
    e = _taylor_exp(em, d) if abs(d) < _SMALL_DX else np.exp(x)
    t = t_w + (t_in - t_w) * e
    h = h_scalar(c, t)
    k = (t - t_in) / (h - h_in) if abs(t - t_in) >= 1e-6 else 1.0 / cp_scalar(c, t_in)
    xn = a * k
    d = xn - x
    if abs(d) < _OWN_DX:
        f = d * (1.0 + 0.5 * d)              # e^d - 1 to d^3/6 < 2e-16
        g = (t_in - t_w) * e * f
        return t + g, h + cp_scalar(c, t) * g, e + e * f, k
    for it in range(2):
        e = _taylor_exp(e, d) if abs(d) < _SMALL_DX else np.exp(xn)
        x = xn
        t = t_w + (t_in - t_w) * e
        h = h_scalar(c, t)
        if it == 0:
            k = (t - t_in) / (h - h_in) if abs(t - t_in) >= 1e-6 else 1.0 / cp_scalar(c, t_in)
            xn = a * k
            d = xn - x
    return t, h, e, k


@core_jit(inline=True)
def _pair_cell(c_cold, m_c, a_c, tc, hc, tw_c, ec, c_hot, m_h, a_h, th, hh, tw_h, eh, ua_cell):
    """A cold and a hot cell without memory (:func:`_wall_pair_h`), with the dT/dh behind each
    factor E (once, off the chain): (T_c, h_c, E_c, k_c, T_h, h_h, E_h, k_h)."""
    tc, hc_next, ec, th, hh_next, eh = _wall_pair_h(c_cold, m_c, tc, hc, tw_c, ec, c_hot, m_h, th, hh, tw_h, eh,
                                                   ua_cell)
    kc = math.log(ec) / a_c if ec > 0.0 else 0.0
    kh = math.log(eh) / a_h if eh > 0.0 else 0.0
    return tc, hc_next, ec, kc, th, hh_next, eh, kh


@core_jit
def wall_stream(c: np.ndarray, m: float, t_in: float, t_w: float, ua: float):
    """:func:`wall_stream_h` from a temperature alone: (T_out, Q gained)."""
    h_in = h_scalar(c, t_in)
    t_out, h_out = wall_stream_h(c, m, t_in, h_in, t_w, ua)
    if m < _M_MIN:
        return t_out, 0.0
    return t_out, m * (h_out - h_in)


@core_jit(inline=True)
def step(model: int, c_cold: np.ndarray, m_c: float, t_c_in: float, c_hot: np.ndarray, m_h: float,
         t_h_in: float, t_w: np.ndarray, n_cells: int, ua: float, g_loss: float, t_amb: float,
         capacity: float, dtw: np.ndarray, mem: np.ndarray, stride: int):
    """Outlets and wall rates: (T_c,out, T_h,out, Q_c, Q_h, Q_loss, crossed_wall).

    ``t_w`` holds the wall temperature(s) from the previous step (the paper's T_w);
    ``dtw`` receives dT_w/dt of Eq. (16) for each cell, with an optional heat loss of
    conductance ``g_loss`` to ambient (an effect channel; the paper's recuperator is
    adiabatic behind its insulation).

    ``mem`` is the bounded form's memory of the last step, read and rewritten here (it only
    predicts each cell's fixed point, the answer is the same to ~1e-8 K): per cell the factor
    E and k = dT/dh of the cold stream (``mem[i]``, ``mem[stride + i]``) and of the hot stream
    (``2 stride``, ``3 stride``), then -UA_cell/m of each stream (``4 stride``, ``4 stride + 1``)
    and a flag (``4 stride + 2``): 0 in a start state, where the cells start as without memory.
    """
    if model == PAPER:
        mem[4 * stride + 2] = 0.0
        t_c_out, q_c, x_c = paper_stream(c_cold, m_c, t_c_in, t_w[0], ua)
        t_h_out, q_h_neg, x_h = paper_stream(c_hot, m_h, t_h_in, t_w[0], ua)
        q_h = -q_h_neg
        q_loss = g_loss * (t_w[0] - t_amb)
        dtw[0] = (q_h - q_c - q_loss) / capacity
        return t_c_out, t_h_out, q_c, q_h, q_loss, x_c or x_h
    ua_cell = ua / n_cells
    cap_cell = capacity / n_cells
    gl_cell = g_loss / n_cells
    q_c = 0.0
    q_h = 0.0
    q_loss = 0.0
    for k in range(n_cells):
        dtw[k] = 0.0
    tc = t_c_in
    hc = h_scalar(c_cold, tc)
    th = t_h_in
    hh = h_scalar(c_hot, th)
    ec = 0.0
    eh = 0.0
    a_c = -ua_cell / m_c if m_c >= _M_MIN else 0.0
    a_h = -ua_cell / m_h if m_h >= _M_MIN else 0.0
    own = mem[4 * stride + 2] != 0.0 and a_c < 0.0 and a_h < 0.0
    a_c_mem = mem[4 * stride]
    a_h_mem = mem[4 * stride + 1]
    for i in range(n_cells):
        # Both streams see last step's walls, so the cold walk (cell 0 -> n-1) and the hot
        # walk (cell n-1 -> 0, counterflow) are independent: stepping them in one loop lets
        # the CPU overlap the two dependency chains (each cell is h -> divide -> h, a
        # serial chain of ~100 cycles).  Same operations as two walks, bit for bit.
        k = n_cells - 1 - i
        if own and mem[i] > 0.0 and mem[2 * stride + k] > 0.0:
            tc, hc_next, ec, kc = _own_stream(c_cold, a_c, tc, hc, t_w[i], mem[i], mem[stride + i], a_c_mem)
            th, hh_next, eh, kh = _own_stream(c_hot, a_h, th, hh, t_w[k], mem[2 * stride + k],
                                              mem[3 * stride + k], a_h_mem)
        else:
            tc, hc_next, ec, kc, th, hh_next, eh, kh = _pair_cell(c_cold, m_c, a_c, tc, hc, t_w[i], ec, c_hot, m_h,
                                                                  a_h, th, hh, t_w[k], eh, ua_cell)
        mem[i] = ec
        mem[stride + i] = kc
        mem[2 * stride + k] = eh
        mem[3 * stride + k] = kh
        qc = m_c * (hc_next - hc) if m_c >= _M_MIN else 0.0
        qh = m_h * (hh_next - hh) if m_h >= _M_MIN else 0.0
        hc = hc_next
        hh = hh_next
        q_c += qc
        q_h -= qh
        ql = gl_cell * (t_w[k] - t_amb)
        q_loss += ql
        dtw[i] -= qc / cap_cell                # (-a) + b == b - a: the order of the two walks is free
        dtw[k] += (-qh - ql) / cap_cell
    mem[4 * stride] = a_c
    mem[4 * stride + 1] = a_h
    mem[4 * stride + 2] = 1.0 if a_c < 0.0 and a_h < 0.0 else 0.0
    return tc, th, q_c, q_h, q_loss, False


@core_jit(inline=True)
def cold_outlet_pressure(p_in: float, m: float, k_cold: float) -> float:
    """Eq. (17), cold side: p_out = p_in + f(m) with f linear, f = -k m."""
    return p_in - k_cold * m


@core_jit(inline=True)
def hot_inlet_pressure(p_out: float, m: float, a: float, b: float) -> float:
    """Eq. (17), hot side: p_out = p_in + f(m) with f = -(a m^2 + b m); solved for p_in."""
    return p_out + a * m * m + b * m


# --- the bounded form for a block of engines at once (lanes innermost) ----------------------
# step_lanes works in one flat buffer ``b`` of rows of LANES values (b[row * LANES + lane]):
# with the row stride a compile-time constant every access of its vector loops sits at a
# known distance from the others, so LLVM proves them independent and vectorises them
# without run-time alias checks (with 2-D arrays of run-time stride it kept loops slow).
LANES = 16             # engines per block: 4 AVX2 vectors of 4 doubles
# rows shared by both streams
_B_UAC, _B_CAPC, _B_GLC, _B_T_AMB, _B_OWN, _B_Q_C, _B_Q_H, _B_Q_LOSS, _B_CT, _B_HT = range(10)
# one block of rows per stream, at these offsets: flow; temperature as it walks the cells
# (the inlet, then the outlet); its enthalpy; the last cell's factor E; the exponent per
# unit dT/dh -UA_cell/m, now and in the memory's step; the tentative cell (T, h, E, dT/dh,
# flag, first-pass factor); the cell's wall and memory (E, dT/dh); 14 coefficient rows (the
# hot stream's; the cold stream's air is one for all lanes and is not stored per lane)
(_O_M, _O_T, _O_H, _O_E, _O_A, _O_AM, _O_TN, _O_HN, _O_EN, _O_KN, _O_FL, _O_ER, _O_TW, _O_EM, _O_KM,
 _O_C) = range(16)
_N_STREAM = _O_C + 14
_B_COLD = 10
_B_HOT = _B_COLD + _N_STREAM
N_LANE_ROWS = _B_HOT + _N_STREAM


@core_jit(inline=True)
def _ix(row, ln):
    return row * LANES + ln


@core_jit(inline=True)
def lane_inputs(b, ln, n_cells, m_c, t_c_in, m_h, t_h_in, c_hot, ua, capacity, g_loss, t_amb):
    """Hand one engine's recuperator inputs of this step to lane ``ln`` of ``b``, as :func:`step`
    takes them (``c_hot`` (2, 7) the products' coefficients; the air's, the same in every
    lane, go to :func:`step_lanes` itself)."""
    b[_ix(_B_COLD + _O_M, ln)] = m_c
    b[_ix(_B_COLD + _O_T, ln)] = t_c_in
    b[_ix(_B_HOT + _O_M, ln)] = m_h
    b[_ix(_B_HOT + _O_T, ln)] = t_h_in
    for r in range(2):
        for j in range(7):
            b[_ix(_B_HOT + _O_C + 7 * r + j, ln)] = c_hot[r, j]
    b[_ix(_B_UAC, ln)] = ua / n_cells
    b[_ix(_B_CAPC, ln)] = capacity / n_cells
    b[_ix(_B_GLC, ln)] = g_loss / n_cells
    b[_ix(_B_T_AMB, ln)] = t_amb


@core_jit(inline=True)
def lane_outputs(b, ln):
    """Lane ``ln``'s answer of :func:`step_lanes`: (T_c,out, T_h,out, Q_c, Q_h, Q_loss), as :func:`step`."""
    return (b[_ix(_B_COLD + _O_T, ln)], b[_ix(_B_HOT + _O_T, ln)], b[_ix(_B_Q_C, ln)], b[_ix(_B_Q_H, ln)],
            b[_ix(_B_Q_LOSS, ln)])


@core_jit(inline=True)
def _own_linear(a, t_in, h_in, t_w, em, km, am, c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5):
    """:func:`_own_stream`'s common path written without branches, so that a loop over lanes
    vectorises: (T_out, h_out, E, k, flag, e).

    The same operations in the same order as :func:`_own_stream` when its exponent moves by
    less than ``_SMALL_DX`` (the Taylor factor), its stream is not stagnant over the cell and
    the first secant moves the exponent by less than ``_OWN_DX`` (the linear correction).
    ``flag`` is 0 where all three hold; 1 where only the last fails (the first pass is
    _own_stream's: :func:`_own_passes` goes on from its factor ``e`` and dT/dh ``k``); 2
    otherwise, where the caller runs :func:`_own_stream` on that lane.  c0..c5 are the stream's low-range
    coefficients, d0..d5 its high-range ones; the range of the predicted outlet is chosen by
    selects (a vector blend), as ``h_scalar`` chooses its row.
    """
    x = a * km
    d = x - am * km
    e = _taylor_exp(em, d)
    t = t_w + (t_in - t_w) * e
    lo = t < T_MID
    a0 = c0 if lo else d0
    a1 = c1 if lo else d1
    a2 = c2 if lo else d2
    a3 = c3 if lo else d3
    a4 = c4 if lo else d4
    h = h_poly(t, a0, a1, a2, a3, a4, c5 if lo else d5)
    dtn = t - t_in
    k = dtn / (h - h_in)
    dx = a * k - x
    f = dx * (1.0 + 0.5 * dx)
    g = (t_in - t_w) * e * f
    first = abs(d) < _SMALL_DX and abs(dtn) >= 1e-6
    flag = 0.0 if first and abs(dx) < _OWN_DX else (1.0 if first else 2.0)
    return t + g, h + cp_poly(t, a0, a1, a2, a3, a4) * g, e + e * f, k, flag, e


@core_jit(inline=True)
def _own_passes(a, t_in, h_in, t_w, km, k, e, c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5):
    """:func:`_own_stream`'s two further passes, without branches: (T_out, h_out, E, k, covered).

    For a lane whose first pass :func:`_own_linear` took (flag 1) but whose secant moved the
    exponent by ``_OWN_DX`` or more; ``e`` and ``k`` are that first pass's factor and dT/dh.
    The same operations as _own_stream's loop when both passes update the factor by the
    Taylor factor and the stream is not stagnant over the cell (``covered``; where not, the
    caller runs _own_stream on the lane).  The dT/dh returned is the second secant's, as there.
    """
    x = a * km
    xn = a * k
    d = xn - x
    e1 = _taylor_exp(e, d)
    t1 = t_w + (t_in - t_w) * e1
    lo = t1 < T_MID
    h1 = h_poly(t1, c0 if lo else d0, c1 if lo else d1, c2 if lo else d2, c3 if lo else d3, c4 if lo else d4,
                c5 if lo else d5)
    dt1 = t1 - t_in
    k1 = dt1 / (h1 - h_in)
    d2n = a * k1 - xn
    e2 = _taylor_exp(e1, d2n)
    t2 = t_w + (t_in - t_w) * e2
    lo = t2 < T_MID
    h2 = h_poly(t2, c0 if lo else d0, c1 if lo else d1, c2 if lo else d2, c3 if lo else d3, c4 if lo else d4,
                c5 if lo else d5)
    covered = abs(d) < _SMALL_DX and abs(dt1) >= 1e-6 and abs(d2n) < _SMALL_DX
    return t2, h2, e2, k1, covered


@core_jit(inline=True)
def _coeffs(b, sb, ln, lanewise, cc):
    """A stream's coefficients 0-5 of the low range and of the high range (12 values): from its
    rows of ``b`` where ``lanewise`` (the hot stream: each lane's products), else the 12 in
    ``cc`` (the cold stream: one air for all lanes, held in registers across the loop;
    ``lanewise`` is a constant at each call site, so only one branch is compiled in)."""
    if lanewise:
        return (b[_ix(sb + _O_C, ln)], b[_ix(sb + _O_C + 1, ln)], b[_ix(sb + _O_C + 2, ln)],
                b[_ix(sb + _O_C + 3, ln)], b[_ix(sb + _O_C + 4, ln)], b[_ix(sb + _O_C + 5, ln)],
                b[_ix(sb + _O_C + 7, ln)], b[_ix(sb + _O_C + 8, ln)], b[_ix(sb + _O_C + 9, ln)],
                b[_ix(sb + _O_C + 10, ln)], b[_ix(sb + _O_C + 11, ln)], b[_ix(sb + _O_C + 12, ln)])
    return cc


@core_jit(inline=True)
def _common_path(b, nl, sb, lanewise, cc):
    """:func:`_own_linear` for one stream's cell in every lane (a vector loop); returns how
    many lanes it leaves to :func:`_further_passes` (flag 1).  ``lanewise``, ``cc``: see
    :func:`_coeffs`."""
    n1 = 0
    for ln in range(nl):
        c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5 = _coeffs(b, sb, ln, lanewise, cc)
        t, h, e, kk, fl, er = _own_linear(b[_ix(sb + _O_A, ln)], b[_ix(sb + _O_T, ln)], b[_ix(sb + _O_H, ln)],
                                          b[_ix(sb + _O_TW, ln)], b[_ix(sb + _O_EM, ln)], b[_ix(sb + _O_KM, ln)],
                                          b[_ix(sb + _O_AM, ln)], c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5)
        b[_ix(sb + _O_TN, ln)] = t
        b[_ix(sb + _O_HN, ln)] = h
        b[_ix(sb + _O_EN, ln)] = e
        b[_ix(sb + _O_KN, ln)] = kk
        b[_ix(sb + _O_FL, ln)] = fl
        b[_ix(sb + _O_ER, ln)] = er
        n1 += 1 if fl == 1.0 else 0
    return n1


@core_jit(inline=True)
def _further_passes(b, nl, sb, lanewise, cc):
    """:func:`_own_passes` for one stream's cell in every lane (a vector loop); its answer
    replaces the tentative cell of the lanes with flag 1 that it covers (flag 0 then)."""
    for ln in range(nl):
        c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5 = _coeffs(b, sb, ln, lanewise, cc)
        t, h, e, kk, ok = _own_passes(b[_ix(sb + _O_A, ln)], b[_ix(sb + _O_T, ln)], b[_ix(sb + _O_H, ln)],
                                      b[_ix(sb + _O_TW, ln)], b[_ix(sb + _O_KM, ln)], b[_ix(sb + _O_KN, ln)],
                                      b[_ix(sb + _O_ER, ln)], c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5)
        use = ok and b[_ix(sb + _O_FL, ln)] == 1.0
        b[_ix(sb + _O_TN, ln)] = t if use else b[_ix(sb + _O_TN, ln)]
        b[_ix(sb + _O_HN, ln)] = h if use else b[_ix(sb + _O_HN, ln)]
        b[_ix(sb + _O_EN, ln)] = e if use else b[_ix(sb + _O_EN, ln)]
        b[_ix(sb + _O_KN, ln)] = kk if use else b[_ix(sb + _O_KN, ln)]
        b[_ix(sb + _O_FL, ln)] = 0.0 if use else b[_ix(sb + _O_FL, ln)]


@core_jit(inline=True)
def _scalar_stream(b, sb, ln, c):
    """:func:`_own_stream` on one lane's stream cell, its answer as the tentative cell."""
    (b[_ix(sb + _O_TN, ln)], b[_ix(sb + _O_HN, ln)], b[_ix(sb + _O_EN, ln)],
     b[_ix(sb + _O_KN, ln)]) = _own_stream(c, b[_ix(sb + _O_A, ln)], b[_ix(sb + _O_T, ln)], b[_ix(sb + _O_H, ln)],
                                           b[_ix(sb + _O_TW, ln)], b[_ix(sb + _O_EM, ln)], b[_ix(sb + _O_KM, ln)],
                                           b[_ix(sb + _O_AM, ln)])


@core_jit(inline=True)
def _advance(b, sb, ln):
    """The stream moves on to its tentative cell's outlet: returns the heat it gained, m dh."""
    m = b[_ix(sb + _O_M, ln)]
    q = m * (b[_ix(sb + _O_HN, ln)] - b[_ix(sb + _O_H, ln)]) if m >= _M_MIN else 0.0
    b[_ix(sb + _O_T, ln)] = b[_ix(sb + _O_TN, ln)]
    b[_ix(sb + _O_H, ln)] = b[_ix(sb + _O_HN, ln)]
    b[_ix(sb + _O_E, ln)] = b[_ix(sb + _O_EN, ln)]
    return q


@core_jit(inline=True)
def _start_stream(b, sb, ln, mem_a, c):
    """A stream's start of the walk: exponent, the memory's exponent, inlet enthalpy, no factor."""
    m = b[_ix(sb + _O_M, ln)]
    a = -b[_ix(_B_UAC, ln)] / m if m >= _M_MIN else 0.0
    b[_ix(sb + _O_A, ln)] = a
    b[_ix(sb + _O_AM, ln)] = mem_a
    b[_ix(sb + _O_E, ln)] = 0.0
    b[_ix(sb + _O_H, ln)] = h_scalar(c, b[_ix(sb + _O_T, ln)])
    return a


@core_jit
def step_lanes(nl, n_cells, c_cold, c_hot, b, t_w, mem, dtw, ct, ht, stride):
    """:func:`step` (bounded form) for ``nl`` <= LANES engines side by side, bit for bit.

    ``b`` the lane buffer (N_LANE_ROWS * LANES), its inputs set by :func:`lane_inputs`, its
    answers read by :func:`lane_outputs`.  Cell-indexed arrays, lanes innermost: ``t_w``
    (>= n_cells, LANES) wall temperatures, ``mem`` (4 stride + 3, LANES) the cells' memory
    in :func:`step`'s layout (read and rewritten), ``dtw`` (>= n_cells, LANES) receives
    dT_w/dt, ``ct``, ``ht`` the same shape, scratch.  ``c_cold`` (2, 7) the cold stream's
    coefficients (one air for all lanes), ``c_hot`` (LANES, 2, 7) the hot stream's per lane
    (for the scalar cells; the vector loops read them from ``b``).

    Why it matches :func:`step` exactly: each cell is first computed for every lane by
    :func:`_own_linear` (every cell with memory starts there), then by :func:`_own_passes`
    where that path stops short, and the lanes neither covers (no memory, a stagnant
    stream, a large move of the exponent) are recomputed by :func:`step`'s own cell
    functions; the heats are summed in step's order, and each wall rate is its cold share
    taken from 0 and its hot share added, as in step (where the order of the two is free,
    see there).  No ``fastmath``: LLVM vectorises the lanes without reordering any
    operation.  ``test/test_lanes.py`` compares the two.

    Why one function of this length: each of its loops runs over the lanes of one cell on
    the same local buffers, and LLVM vectorises a loop where it stands; the per-cell
    physics is already in its own functions (:func:`_own_linear`, :func:`_own_passes`, the
    scalar cell functions).  Moving a lane loop into a callee would pass the lane arrays
    through a call per cell (reference counting on each, :func:`mgt_twin.thermo.jit.core_jit`)
    in the innermost loop of the ensemble.
    """
    s4 = 4 * stride
    air = (c_cold[0, 0], c_cold[0, 1], c_cold[0, 2], c_cold[0, 3], c_cold[0, 4], c_cold[0, 5],
           c_cold[1, 0], c_cold[1, 1], c_cold[1, 2], c_cold[1, 3], c_cold[1, 4], c_cold[1, 5])
    for ln in range(nl):
        a_c = _start_stream(b, _B_COLD, ln, mem[s4, ln], c_cold)
        a_h = _start_stream(b, _B_HOT, ln, mem[s4 + 1, ln], c_hot[ln])
        b[_ix(_B_OWN, ln)] = 1.0 if mem[s4 + 2, ln] != 0.0 and a_c < 0.0 and a_h < 0.0 else 0.0
        b[_ix(_B_Q_C, ln)] = 0.0
        b[_ix(_B_Q_H, ln)] = 0.0
        b[_ix(_B_Q_LOSS, ln)] = 0.0
    for i in range(n_cells):
        k = n_cells - 1 - i                  # counterflow: the hot walk runs the other way
        for ln in range(nl):                 # gather the pair's walls and memory (rows vary: scalar)
            b[_ix(_B_COLD + _O_TW, ln)] = t_w[i, ln]
            b[_ix(_B_COLD + _O_EM, ln)] = mem[i, ln]
            b[_ix(_B_COLD + _O_KM, ln)] = mem[stride + i, ln]
            b[_ix(_B_HOT + _O_TW, ln)] = t_w[k, ln]
            b[_ix(_B_HOT + _O_EM, ln)] = mem[2 * stride + k, ln]
            b[_ix(_B_HOT + _O_KM, ln)] = mem[3 * stride + k, ln]
        # the common path (two loops: one of both streams does not vectorise), then the two
        # further passes for all lanes where any lane needs them
        if _common_path(b, nl, _B_COLD, False, air) > 0:
            _further_passes(b, nl, _B_COLD, False, air)
        if _common_path(b, nl, _B_HOT, True, air) > 0:
            _further_passes(b, nl, _B_HOT, True, air)
        # the lanes neither covers: step's own cell functions, as step runs them
        for ln in range(nl):
            own = (b[_ix(_B_OWN, ln)] != 0.0 and b[_ix(_B_COLD + _O_EM, ln)] > 0.0
                   and b[_ix(_B_HOT + _O_EM, ln)] > 0.0)
            if own:
                if b[_ix(_B_COLD + _O_FL, ln)] != 0.0:
                    _scalar_stream(b, _B_COLD, ln, c_cold)
                if b[_ix(_B_HOT + _O_FL, ln)] != 0.0:
                    _scalar_stream(b, _B_HOT, ln, c_hot[ln])
                continue
            (b[_ix(_B_COLD + _O_TN, ln)], b[_ix(_B_COLD + _O_HN, ln)], b[_ix(_B_COLD + _O_EN, ln)],
             b[_ix(_B_COLD + _O_KN, ln)], b[_ix(_B_HOT + _O_TN, ln)], b[_ix(_B_HOT + _O_HN, ln)],
             b[_ix(_B_HOT + _O_EN, ln)], b[_ix(_B_HOT + _O_KN, ln)]) = _pair_cell(
                c_cold, b[_ix(_B_COLD + _O_M, ln)], b[_ix(_B_COLD + _O_A, ln)], b[_ix(_B_COLD + _O_T, ln)],
                b[_ix(_B_COLD + _O_H, ln)], b[_ix(_B_COLD + _O_TW, ln)], b[_ix(_B_COLD + _O_E, ln)], c_hot[ln],
                b[_ix(_B_HOT + _O_M, ln)], b[_ix(_B_HOT + _O_A, ln)], b[_ix(_B_HOT + _O_T, ln)],
                b[_ix(_B_HOT + _O_H, ln)], b[_ix(_B_HOT + _O_TW, ln)], b[_ix(_B_HOT + _O_E, ln)], b[_ix(_B_UAC, ln)])
        for ln in range(nl):                 # heats of the pair, in step's order (vectorised)
            qc = _advance(b, _B_COLD, ln)
            qh = _advance(b, _B_HOT, ln)
            b[_ix(_B_Q_C, ln)] += qc
            b[_ix(_B_Q_H, ln)] -= qh
            ql = b[_ix(_B_GLC, ln)] * (b[_ix(_B_HOT + _O_TW, ln)] - b[_ix(_B_T_AMB, ln)])
            b[_ix(_B_Q_LOSS, ln)] += ql
            cap_cell = b[_ix(_B_CAPC, ln)]
            b[_ix(_B_CT, ln)] = qc / cap_cell
            b[_ix(_B_HT, ln)] = (-qh - ql) / cap_cell
        for ln in range(nl):                 # scatter the pair's memory and wall shares
            mem[i, ln] = b[_ix(_B_COLD + _O_E, ln)]
            mem[stride + i, ln] = b[_ix(_B_COLD + _O_KN, ln)]
            mem[2 * stride + k, ln] = b[_ix(_B_HOT + _O_E, ln)]
            mem[3 * stride + k, ln] = b[_ix(_B_HOT + _O_KN, ln)]
            ct[i, ln] = b[_ix(_B_CT, ln)]
            ht[k, ln] = b[_ix(_B_HT, ln)]
    for i in range(n_cells):
        for ln in range(nl):
            dtw[i, ln] = (0.0 - ct[i, ln]) + ht[i, ln]
    for ln in range(nl):
        a_c = b[_ix(_B_COLD + _O_A, ln)]
        a_h = b[_ix(_B_HOT + _O_A, ln)]
        mem[s4, ln] = a_c
        mem[s4 + 1, ln] = a_h
        mem[s4 + 2, ln] = 1.0 if a_c < 0.0 and a_h < 0.0 else 0.0
