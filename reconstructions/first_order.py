"""First-order reconstruction: each particle's state is constant (Vila 1999).

The midpoint state of particle i is q_i itself, so the Vila scheme is first order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core.hookspecs import hookimpl
from ..core.interfaces import PairContext, Reconstruction


@njit(cache=True)
def constant_midpoint_state(fields, column, i, normal, distance, params, q_out, w_out):
    nvar = q_out.shape[0]
    for v in range(nvar):
        q_out[v] = fields[i, column + v]
    for v in range(w_out.shape[0]):
        w_out[v] = fields[i, column + nvar + v]


class FirstOrder(Reconstruction):
    """Piecewise-constant states: q(x_ij) = q_i (the first-order V&BM scheme)."""

    name = "first-order"
    midpoint_state = staticmethod(constant_midpoint_state)

    degree = 0

    def columns(self, equation) -> int:
        return equation.nvar + equation.nprim

    def prepare(self, context: PairContext, out: np.ndarray) -> None:
        nvar = context.equation.nvar
        out[:, :nvar] = context.conserved
        context.primitives(context.conserved, out[:, nvar:])


@hookimpl
def register_reconstructions(register):
    register(FirstOrder)
