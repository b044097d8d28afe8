"""First-order reconstruction: each particle's state is constant (Vila 1999).

The midpoint state of particle i is q_i itself, so the Vila scheme is first order.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core.hookspecs import hookimpl
from ..core.interfaces import Columns, PairContext, Reconstruction
from ..core.particles import ParticleKernels
from ..equations.gravity import require_hydrostatic_balance, wall_image_displacement

OWN_CONSERVED = OWN_PRIMITIVE = 0  # bound per specialisation: FirstOrder.layout
equation = None  # bound per specialisation


@njit(cache=True)
def constant_midpoint_state(fields, column, i, normal, distance, params, q_out, w_out):
    for v in range(q_out.shape[0]):
        q_out[v] = fields[i, column + OWN_CONSERVED + v]
    for v in range(w_out.shape[0]):
        w_out[v] = fields[i, column + OWN_PRIMITIVE + v]


@njit(cache=True)
def hydrostatic_midpoint_state(fields, column, i, normal, distance, params, q_out, w_out):
    for v in range(w_out.shape[0]):
        w_out[v] = fields[i, column + OWN_PRIMITIVE + v]
    equation.hydrostatic(w_out, normal, distance, params)
    equation.prim2cons(w_out, params, q_out)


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
        own = np.empty((n, primitive.shape[1]))
        context.primitives(context.conserved[:n], own)
        # Ghosts copy their sources' rows (the scheme mirrors those of walls).
        conserved[:] = context.of_locals(context.conserved[:n])
        primitive[:] = context.of_locals(own)

    def mirror(self, rows, signs, equation):
        conserved, primitive = equation.mirror_factors(signs)
        layout = self.layout(equation)
        out = rows.copy()
        layout.block(out, "own_conserved")[:] *= conserved
        layout.block(out, "own_primitive")[:] *= primitive
        return out


class Hydrostatic(FirstOrder):
    """Piecewise hydrostatic states: q_i moved to x_ij in hydrostatic balance under
    the equation's gravity (first order, well balanced; docs/theory.md, "Body forces")."""

    name = "hydrostatic"
    midpoint_state = staticmethod(hydrostatic_midpoint_state)

    def prepare(self, context: PairContext, out: np.ndarray) -> None:
        # A wall's mirror image stands for the liquid continued beyond the wall in
        # hydrostatic balance: its state is its source's moved to where it is, so that
        # both sides of the wall meet in the same state at every pair midpoint.
        super().prepare(context, out)
        if context.mirror is None:
            return
        n = context.n_local
        # Every row's source position, a halo image's from the rank that holds its
        # source (collective across ranks: called whether or not this rank has images).
        sources = context.of_locals(context.positions[:n])
        images = n + np.flatnonzero((context.mirror[n:] < 0.0).any(axis=1))
        if images.size == 0:
            return
        equation = context.equation
        layout = self.layout(equation)
        primitive = layout.block(out, "own_primitive")
        displacement = wall_image_displacement(context.positions[images], sources[images],
                                               context.mirror[images])
        primitive[images] = equation.hydrostatic_states(primitive[images], displacement)
        layout.block(out, "own_conserved")[images] = self._kernels(equation).conserved(
            primitive[images])

    def _kernels(self, equation):
        if getattr(self, "_particle_kernels", None) is None or \
                self._particle_kernels.equation is not equation:
            self._particle_kernels = ParticleKernels(equation)
        return self._particle_kernels

    def compiled_constants(self, equation, dimension):
        require_hydrostatic_balance(equation, "[reconstruction] name = 'hydrostatic'")
        return super().compiled_constants(equation, dimension)


@hookimpl
def register_reconstructions(register):
    register(FirstOrder)
    register(Hydrostatic)
