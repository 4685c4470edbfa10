"""A software prefetch for numba kernels: ``prefetch(a, i, j)`` asks the processor to start
loading the cache line of ``a[i, j]`` (a 2D array) and returns at once (LLVM's
``llvm.prefetch``: a read, kept in every cache level).  It never faults and changes no value,
so a kernel's results are the same with or without it; only its memory waits change.

The broad phase (:mod:`auvopt.planning.broadphase`) uses it to fetch the rows of a segment's
next run of centre-tier spheres while it tests the current run: at 100,000 obstacles those rows
(3.2 MB) no longer fit in a core's L2 cache, and each run began with a wait on memory
([large scenes](../guide/large-scenes.md#prefetching-the-next-runs)).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["prefetch"]


@intrinsic
def prefetch(typingctx, a, i, j):
    """Prefetch the cache line of ``a[i, j]`` (no bounds check needed: a prefetch never faults)."""
    if not (isinstance(a, types.Array) and a.ndim == 2):
        return None

    def codegen(context, builder, signature, args):
        array_type = signature.args[0]
        array = context.make_array(array_type)(context, builder, args[0])
        index = [
            context.cast(builder, v, t, types.intp)
            for v, t in zip(args[1:], signature.args[1:], strict=True)
        ]
        ptr = cgutils.get_item_pointer(context, builder, array_type, array, index, wraparound=False)
        i32 = ir.IntType(32)
        fn_type = ir.FunctionType(ir.VoidType(), [ptr.type, i32, i32, i32])
        name = "llvm.prefetch.p0" if getattr(ptr.type, "is_opaque", False) else "llvm.prefetch.p0i8"
        fn = cgutils.get_or_insert_function(builder.module, fn_type, name)
        builder.call(fn, [ptr, i32(0), i32(3), i32(1)])  # read, all cache levels, data
        return context.get_dummy_value()

    return types.void(a, i, j), codegen
