"""Per-particle loops over an equation's compiled functions (a template: ``equation``
is bound per specialisation, see ``sphfv.core.specialise``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphfv.core.threads import PARALLEL

equation = None


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def primitives(conserved, params, primitive):
    """``primitive (M, nprim)`` from ``conserved (M, nvar)``."""
    for i in prange(conserved.shape[0]):
        equation.cons2prim(conserved[i], params, primitive[i])


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def conserved_from_primitives(primitive, params, conserved):
    """``conserved (M, nvar)`` from ``primitive (M, nprim)``."""
    for i in prange(primitive.shape[0]):
        equation.prim2cons(primitive[i], params, conserved[i])


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def velocities(conserved, params, primitive, velocity):
    """``velocity (M, 3)``: in its first d columns the velocity each state's particle
    moves with (the equation's ``velocity``), using ``primitive (M, nprim)``."""
    for i in prange(conserved.shape[0]):
        equation.cons2prim(conserved[i], params, primitive[i])
        equation.velocity(conserved[i], primitive[i], params, velocity[i])


# What ``inadmissibility`` returns for an admissible particle.
ADMISSIBLE = -4


@njit(cache=True, inline="always")
def inadmissibility(i, positions, volumes, conserved, params, positive, primitive):
    """What is wrong with particle i: ``-3`` a non-finite position (checked only if
    ``positions`` has a row per particle; pass an empty array to skip), ``-2`` a
    non-finite conserved variable, ``-1`` a non-positive or non-finite volume,
    ``k >= 0`` primitive variable k non-positive or non-finite (k indexes
    ``positive``), else ``ADMISSIBLE``. Fills ``primitive[i]``."""
    if positions.shape[0] == conserved.shape[0]:
        for a in range(positions.shape[1]):
            if not math.isfinite(positions[i, a]):
                return -3
    for v in range(conserved.shape[1]):
        if not math.isfinite(conserved[i, v]):
            return -2
    if not (volumes[i] > 0.0 and math.isfinite(volumes[i])):
        return -1
    equation.cons2prim(conserved[i], params, primitive[i])
    for k in range(positive.shape[0]):
        value = primitive[i, positive[k]]
        if not (value > 0.0 and math.isfinite(value)):
            return k
    return ADMISSIBLE


@njit(cache=True)
def first_inadmissible(positions, volumes, conserved, params, positive, primitive):
    """The first particle whose state is not admissible, and what is wrong: ``(i,
    code)``, ``i = -1`` if all are admissible, ``code`` as ``inadmissibility``'s."""
    for i in range(conserved.shape[0]):
        code = inadmissibility(i, positions, volumes, conserved, params, positive, primitive)
        if code != ADMISSIBLE:
            return i, code
    return -1, 0


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def admissible(volumes, conserved, params, positive, primitive, out):
    """``out (N,)``: whether each particle is admissible (``inadmissibility``, without
    positions). Fills ``primitive``."""
    no_positions = np.empty((0, 1))
    for i in prange(conserved.shape[0]):
        out[i] = inadmissibility(i, no_positions, volumes, conserved, params, positive,
                                 primitive) == ADMISSIBLE


class ParticleKernels:
    """The per-particle loops of one equation, compiled once."""

    def __init__(self, equation_plugin):
        from . import particles as template
        from .specialise import namespace, specialise

        self.equation = equation_plugin
        bound = namespace("equation", equation_plugin.compiled_functions())
        self.compiled = specialise(template, {"equation": bound},
                                   key=equation_plugin.specialisation_key())
        self.params = equation_plugin.params
        self.positive = np.array([equation_plugin.primitive_variables.index(name)
                                  for name in equation_plugin.positive_primitives], np.int64)

    def primitives(self, conserved: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        if out is None:
            out = np.empty((conserved.shape[0], self.equation.nprim))
        self.compiled.primitives(conserved, self.params, out)
        return out

    def conserved(self, primitive: np.ndarray) -> np.ndarray:
        out = np.empty((primitive.shape[0], self.equation.nvar))
        self.compiled.conserved_from_primitives(np.ascontiguousarray(primitive), self.params, out)
        return out

    def velocities(self, conserved: np.ndarray, dimension: int) -> np.ndarray:
        """The velocity ``(M, d)`` particles with states ``conserved (M, nvar)`` move with."""
        primitive = np.empty((conserved.shape[0], self.equation.nprim))
        velocity = np.zeros((conserved.shape[0], 3))
        self.compiled.velocities(conserved, self.params, primitive, velocity)
        return velocity[:, :dimension]

    def admissible(self, volumes: np.ndarray, conserved: np.ndarray) -> np.ndarray:
        """Whether each particle ``(N,)`` is admissible (bool): positive finite volume,
        finite conserved variables, positive finite density and pressure (the
        equation's positive primitives)."""
        out = np.empty(conserved.shape[0], np.bool_)
        self.compiled.admissible(volumes, conserved, self.params, self.positive,
                                 np.empty((conserved.shape[0], self.equation.nprim)), out)
        return out

    def first_inadmissible(self, volumes: np.ndarray, conserved: np.ndarray,
                           positions: np.ndarray | None = None) -> tuple[int, str, float]:
        """``(i, quantity, value)`` of the first inadmissible particle, or (-1, '', 0).

        With ``positions (N, d)`` a non-finite coordinate is one too (quantity ``x``,
        ``y`` or ``z``); without, positions are not checked."""
        primitive = np.empty((conserved.shape[0], self.equation.nprim))
        if positions is None:
            positions = np.empty((0, 1))
        i, code = self.compiled.first_inadmissible(positions, volumes, conserved, self.params,
                                                   self.positive, primitive)
        if i < 0:
            return -1, "", 0.0
        if code == -3:
            axis = int(np.nonzero(~np.isfinite(positions[i]))[0][0])
            return i, "xyz"[axis], float(positions[i, axis])
        if code == -2:
            bad = int(np.nonzero(~np.isfinite(conserved[i]))[0][0])
            return i, self.equation.variables[bad], float(conserved[i, bad])
        if code == -1:
            return i, "volume", float(volumes[i])
        k = int(self.positive[code])
        return i, self.equation.primitive_variables[k], float(primitive[i, k])
