"""Scratch vectors on the stack, for the compiled hot loops.

A vector from ``np.empty`` lives on the heap behind numba's reference-counted memory
manager; LLVM must assume that a store into it may change any other array, so every
value an inlined plugin function writes there goes through memory and every load after
it is repeated. ``scratch_vector(n)`` with a compile-time constant ``n`` (a constant a
template binds, such as ``NVAR``) is an LLVM ``alloca`` instead: once the loops over its
``n`` entries are unrolled, LLVM keeps the entries in registers (scalar replacement of
aggregates); the gain is in docs/performance.md, "Design measurements".

The vector is valid until the compiled function that allocated it returns, so it must
not be returned or stored in an array; it is not initialised.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

_VECTOR = types.Array(types.float64, 1, "C")


@intrinsic
def scratch_vector(typingctx, size):
    """An uninitialised float64 vector ``(size,)`` on the stack; ``size`` must be a
    compile-time integer constant."""
    if not isinstance(size, types.IntegerLiteral):
        raise TypingError(f"scratch_vector needs a compile-time constant size, not {size}")
    n = max(int(size.literal_value), 1)

    def codegen(context, builder, signature, arguments):
        intp = context.get_value_type(types.intp)
        data = cgutils.alloca_once(builder, context.get_value_type(types.float64), size=n)
        vector = context.make_array(_VECTOR)(context, builder)
        context.populate_array(vector, data=data,
                               shape=cgutils.pack_array(builder, [intp(int(size.literal_value))]),
                               strides=cgutils.pack_array(builder, [intp(8)]),
                               itemsize=intp(8), meminfo=None)
        return vector._getvalue()

    return _VECTOR(size), codegen
