"""Borrowed row views for the ensemble kernel: ``row(a, i)`` is ``a[i]`` without a reference count.

Why: every array value numba creates holds a reference to its buffer's meminfo, and
each copy of it is counted with an atomic add and subtract (``NRT_incref`` /
``NRT_decref``).  ``kernel.run`` hands each engine of a block its rows of the block's
state, parameter, output and scratch arrays at every step -- about a dozen row views per
engine and step, whose counts straddle the step's branches, so numba's pruning keeps
them.  Measured with ``perf`` on the 64-engine ensemble (one thread): 6.7 % of all
samples sat on the two atomic instructions.  A row view here carries no meminfo (a NULL
one, which ``NRT_incref`` / ``NRT_decref`` skip), so it costs two pointer operations.

Safe only where the caller keeps the parent alive for as long as the view is used: in
``kernel.run`` the block's arrays live for the whole block, its row views for one step.
"""
from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array


@intrinsic
def row(typingctx, a, i):
    """``a[i]`` of a C-contiguous array of two or more dimensions, as a borrowed view (no meminfo)."""
    if not (isinstance(a, types.Array) and a.ndim >= 2 and a.layout == "C" and isinstance(i, types.Integer)):
        return None
    ret = types.Array(a.dtype, a.ndim - 1, "C")

    def codegen(context, builder, sig, args):
        src = context.make_array(sig.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], sig.args[1], types.intp)
        shape = cgutils.unpack_tuple(builder, src.shape, a.ndim)
        strides = cgutils.unpack_tuple(builder, src.strides, a.ndim)
        base = builder.bitcast(src.data, cgutils.voidptr_t)
        data = builder.bitcast(builder.gep(base, [builder.mul(idx, strides[0])], inbounds=True), src.data.type)
        out = context.make_array(ret)(context, builder)
        populate_array(out, data=data, shape=cgutils.pack_array(builder, shape[1:]),
                       strides=cgutils.pack_array(builder, strides[1:]), itemsize=src.itemsize, meminfo=None)
        return out._getvalue()

    return ret(a, i), codegen
