"""mgt_twin.model.rows.row: ``a[i]`` as a borrowed view, for the ensemble kernel's per-engine rows.

It must be ``a[i]`` exactly -- same shape, same elements, writes reaching the parent -- for
2-D and 3-D arrays and any row, and refuse what it cannot view that way (a 1-D or a
non-contiguous array: numba then reports no matching signature at compile time).
"""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from mgt_twin.model.rows import row


@njit(cache=False)
def _rows_2d(a, out):
    for i in range(a.shape[0]):
        r = row(a, i)
        for j in range(r.shape[0]):
            out[i, j] = r[j]
        r[0] = -r[0]                      # a write through the view reaches the parent


@njit(cache=False)
def _rows_3d(c, out):
    for i in range(c.shape[0]):
        q = row(c, i)
        for j in range(q.shape[0]):
            for k in range(q.shape[1]):
                out[i, j, k] = q[j, k]
        q[1, 2] = 7.0


@njit(cache=False)
def _shape_of_row(a, i):
    r = row(a, i)
    return r.shape[0], r.strides[0]


def test_row_is_a_i_for_every_row_and_writes_through():
    a = np.arange(4 * 5, dtype=np.float64).reshape(4, 5)
    ref = a.copy()
    out = np.zeros_like(a)
    _rows_2d(a, out)
    assert np.array_equal(out, ref)
    assert np.array_equal(a[:, 0], -ref[:, 0]) and np.array_equal(a[:, 1:], ref[:, 1:])
    assert _shape_of_row(a, 3) == (5, 8)

    c = np.random.default_rng(0).normal(size=(3, 2, 7))
    ref = c.copy()
    out = np.zeros_like(c)
    _rows_3d(c, out)
    assert np.array_equal(out, ref)
    assert np.all(c[:, 1, 2] == 7.0)
    ref[:, 1, 2] = 7.0
    assert np.array_equal(c, ref)


def test_row_refuses_what_it_cannot_view():
    with pytest.raises(TypingError):
        _shape_of_row(np.zeros(4), 0)                 # 1-D: no row
    with pytest.raises(TypingError):
        _shape_of_row(np.zeros((4, 6))[:, ::2], 0)    # not C-contiguous
