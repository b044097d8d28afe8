"""First-order reconstruction: each particle's state is constant (Vila 1999).

The midpoint state of particle i is q_i itself, so the Vila scheme is first order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core.hookspecs import hookimpl
from ..core.interfaces import Columns, PairContext, Reconstruction

OWN_CONSERVED = OWN_PRIMITIVE = 0  # bound per specialisation: FirstOrder.layout


@njit(cache=True)
def constant_midpoint_state(fields, column, i, normal, distance, params, q_out, w_out):
    for v in range(q_out.shape[0]):
        q_out[v] = fields[i, column + OWN_CONSERVED + v]
    for v in range(w_out.shape[0]):
        w_out[v] = fields[i, column + OWN_PRIMITIVE + v]


class FirstOrder(Reconstruction):
    """Piecewise-constant states: q(x_ij) = q_i (the first-order V&BM scheme)."""

    name = "first-order"
    midpoint_state = staticmethod(constant_midpoint_state)

    degree = 0

    def layout(self, equation) -> Columns:
        return Columns(own_conserved=equation.nvar, own_primitive=equation.nprim)

    def prepare(self, context: PairContext, out: np.ndarray) -> None:
        layout, n = self.layout(context.equation), context.n_local
        conserved = layout.block(out, "own_conserved")
        primitive = layout.block(out, "own_primitive")
        conserved[:n] = context.conserved[:n]
        context.primitives(context.conserved[:n], primitive[:n])
        # Ghosts copy their sources' rows (the scheme mirrors those of walls).
        conserved[n:] = conserved[context.source[n:]]
        primitive[n:] = primitive[context.source[n:]]

    def mirror(self, rows, signs, equation):
        conserved, primitive = equation.mirror_factors(signs)
        layout = self.layout(equation)
        out = rows.copy()
        layout.block(out, "own_conserved")[:] *= conserved
        layout.block(out, "own_primitive")[:] *= primitive
        return out


@hookimpl
def register_reconstructions(register):
    register(FirstOrder)
