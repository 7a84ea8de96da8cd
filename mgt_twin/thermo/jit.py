"""The one numba decorator of the compiled core: ``@core_jit`` (``@core_jit(parallel=True)``).

Every compiled function of ``thermo``, ``components``, ``control`` and ``model`` uses it, so
they share two choices made once:

* ``cache=True`` -- machine code cached in the directory :mod:`mgt_twin.model.jitcache`
  keys to the core's sources (this file included: it lives in ``thermo``, the lowest layer
  of the compiled core, so every layer imports it without a cycle);
* ``error_model="numpy"`` -- a float division by zero gives inf or NaN instead of raising
  ``ZeroDivisionError``.  Why: an exception raised inside the ensemble's ``prange``
  (:func:`mgt_twin.model.kernel.run`) cannot be carried back reliably -- numba lost it, or
  failed with ``SystemError: <function _numba_unpickle ...> returned a result with an
  exception set`` once its thread pool had run.  The kernel reports a non-finite state as
  the status bit ``S.NONFINITE`` instead, and dropping the zero checks makes the step
  cheaper (x 0.91 by ``mgt-twin bench --against``, docs/benchmarks.md).

``test/test_architecture.py`` fails on a bare ``@njit`` in the core.
"""
from __future__ import annotations

from numba import njit

ERROR_MODEL = "numpy"


def core_jit(fn=None, *, parallel: bool = False, inline: bool = False):
    """``njit(cache=True, error_model=ERROR_MODEL)``, as ``@core_jit``, ``@core_jit(parallel=True)``
    or ``@core_jit(inline=True)``.

    ``inline=True`` (numba's ``inline="always"``) inlines the function into its callers at
    numba-IR level.  Why: a call between compiled functions passes every array as an exploded
    struct and increments and decrements its reference count around the call (an atomic
    operation each; two per array per call), because a callee may raise and its caller must
    then release what it holds.  A caller whose callees are all inlined has no such exit,
    and numba's reference-count pruning can remove the pairs (all of them in
    ``kernel._cycle_residual``; pairs that straddle branches stay, docs/benchmarks.md).
    Only for functions with few call sites: every site gets its own copy, so compile
    time grows with each (inlining every core function took > 14 min).
    """
    deco = njit(cache=True, parallel=parallel, error_model=ERROR_MODEL, inline="always" if inline else "never")
    return deco if fn is None else deco(fn)
