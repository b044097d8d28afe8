r"""Uniform gravity as a body force of the fluid equations (Euler, Tait):

.. math::
    S(q) = \begin{pmatrix} 0 \\ \rho\,\mathbf g \\ \rho\mathbf v\cdot\mathbf g\end{pmatrix}

(the energy row for equations with a total energy). It is linear in the conserved
variables, so a scheme that evaluates it at its time nodes integrates it as exactly as
its fluxes (docs/theory.md, "Body forces"). ``[equation] gravity`` holds ``g``, one
component per space dimension; an empty vector (the default) means no body force and
no source term in the compiled loops.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydantic import Field

from ..core.errors import ConfigError


def gravity_field():
    """The ``gravity`` parameter of a fluid equation."""
    return Field((), description="gravitational acceleration g, one component per space "
                                 "dimension (length/time^2); default: none")


@njit(cache=True)
def no_hydrostatic_balance(w, normal, distance, params):
    """What a compiled loop binds for ``hydrostatic`` where the equation has none (the
    loop's constants then never call it): ``w`` unchanged."""


def require_hydrostatic_balance(equation, key: str) -> None:
    """Refuse ``key`` (a configuration setting, as the user writes it) with one line
    unless ``equation`` has gravity and its hydrostatic balance (``hydrostatic``)."""
    balance = getattr(equation, "hydrostatic", None)
    if balance is None or not equation.has_source:
        raise ConfigError(f"{key} needs an equation with gravity and its hydrostatic "
                          f"balance (euler or tait with [equation] gravity); "
                          f"'{equation.name}' has {'no gravity' if balance else 'none'}")


def wall_image_displacement(positions: np.ndarray, sources: np.ndarray,
                            mirror: np.ndarray) -> np.ndarray:
    """``(G, d)``: how far a wall image at ``positions (G, d)`` stands from its source at
    ``sources (G, d)`` along the axes it is mirrored in (``mirror (G, d)`` signs, -1 on
    those), zero along the others. The liquid beyond a wall is continued in hydrostatic
    balance by this displacement; along a periodic axis an image is the same liquid a
    period away, not liquid continued beyond a wall."""
    return np.where(mirror < 0.0, positions - sources, 0.0)


def gravity_vector(parameters, dimension: int) -> np.ndarray:
    """``g`` padded to three components, after checking it has ``dimension`` (or none;
    also for a subclass whose ``Parameters`` declare no ``gravity``)."""
    given = tuple(getattr(parameters, "gravity", ()))
    if given and len(given) != dimension:
        raise ConfigError(f"[equation] gravity has {len(given)} components; a "
                          f"{dimension}D run needs {dimension}")
    vector = np.zeros(3)
    vector[:len(given)] = given
    return vector


class Gravity:
    """What a fluid equation with a ``gravity`` field in its ``Parameters`` shares (a
    base before :class:`Equation`): ``gravity`` (3,), ``g`` padded with zeros; a source
    term only when it is not zero; ``params`` followed by ``g``."""

    def __init__(self, parameters=None, dimension=1):
        super().__init__(parameters, dimension)
        self.gravity = gravity_vector(self.parameters, dimension)

    @property
    def has_source(self):
        return bool(self.gravity.any())

    @property
    def params(self):
        return np.concatenate([super().params, self.gravity])


@njit(cache=True)
def gravity_source(q, rho, first, energy, params, out):
    """``out = S(q)`` with ``g = params[first:first + d]``, the momentum rows after
    ``rho`` (index 0) and the energy row ``energy`` (-1: none)."""
    d = q.shape[0] - 1 if energy < 0 else q.shape[0] - 2
    out[0] = 0.0
    power = 0.0
    for a in range(d):
        g = params[first + a]
        out[1 + a] = rho * g
        power += q[1 + a] * g
    if energy >= 0:
        out[energy] = power


@njit(cache=True)
def _drop(normal, first, params):
    """``g.normal`` with ``g = params[first:first + d]``."""
    drop = 0.0
    for a in range(normal.shape[0]):
        drop += params[first + a] * normal[a]
    return drop


@njit(cache=True)
def shift_pressure(w, normal, distance, first, params):
    """``w`` in place: the pressure (the last primitive) moved a ``distance`` along
    ``normal`` in hydrostatic balance, ``p + rho g.(normal distance)``, with
    ``g = params[first:first + d]``."""
    w[w.shape[0] - 1] += w[0] * _drop(normal, first, params) * distance


@njit(cache=True)
def shift_density(w, normal, distance, first, sound_speed, params):
    """``w`` in place: the density (the first primitive) of a barotropic liquid with
    ``dp/drho = sound_speed^2`` moved a ``distance`` along ``normal`` in hydrostatic
    balance, ``rho exp(g.(normal distance) / c0^2)``."""
    w[0] *= np.exp(_drop(normal, first, params) * distance / (sound_speed * sound_speed))


@njit(cache=True)
def shift_pressure_rows(w, displacement, first, params):
    """``shift_pressure`` of each row of ``w (G, nprim)`` by ``displacement (G, d)``."""
    for k in range(w.shape[0]):
        shift_pressure(w[k], displacement[k], 1.0, first, params)


@njit(cache=True)
def shift_density_rows(w, displacement, first, sound_speed, params):
    """``shift_density`` of each row of ``w (G, nprim)`` by ``displacement (G, d)``."""
    for k in range(w.shape[0]):
        shift_density(w[k], displacement[k], 1.0, first, sound_speed, params)
