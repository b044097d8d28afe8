"""First-order reconstruction: each particle's state is constant (Vila 1999).

The midpoint state of particle i is q_i itself, so the Vila scheme is first order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core.hookspecs import hookimpl
from ..core.interfaces import PairContext, Reconstruction


@njit(cache=True)
def constant_midpoint_state(data, i, normal, distance, params, q_out, w_out):
    conserved, primitive = data
    for v in range(q_out.shape[0]):
        q_out[v] = conserved[i, v]
    for v in range(w_out.shape[0]):
        w_out[v] = primitive[i, v]


class FirstOrder(Reconstruction):
    """Piecewise-constant states: q(x_ij) = q_i (the first-order V&BM scheme)."""

    name = "first-order"
    midpoint_state = staticmethod(constant_midpoint_state)

    def prepare(self, context: PairContext) -> tuple:
        primitive = np.empty((context.conserved.shape[0], context.equation.nprim))
        context.primitives(context.conserved, primitive)
        return (context.conserved, primitive)


@hookimpl
def register_reconstructions(register):
    register(FirstOrder)
