"""Particle data, structure of arrays.

A run's particles live in a :class:`ParticleState`: positions ``(N, d)``, volumes
``(N,)`` and conserved variables per unit volume ``(N, nvar)``, plus a persistent id per
particle (the order of the arrays changes when the core sorts particles by cell). The
Vila scheme evolves the extensive quantities ``V_i q_i``, so a right-hand side is a
:class:`Derivatives` of positions, volumes and ``V q``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from .errors import ConfigError
from .interfaces import InitialParticles
from .threads import PARALLEL


@dataclass
class ParticleState:
    """The local particles at one time.

    positions: (N, d) float64, length units. volumes: (N,) float64, V_i > 0.
    conserved: (N, nvar) float64, q_i per unit volume. ids: (N,) int64, stable labels.
    """

    positions: np.ndarray
    volumes: np.ndarray
    conserved: np.ndarray
    ids: np.ndarray
    time: float = 0.0
    step: int = 0

    @property
    def size(self) -> int:
        return self.positions.shape[0]

    @property
    def dimension(self) -> int:
        return self.positions.shape[1]

    def copy(self) -> "ParticleState":
        return ParticleState(self.positions.copy(), self.volumes.copy(), self.conserved.copy(),
                             self.ids.copy(), self.time, self.step)

    def permute(self, order: np.ndarray) -> None:
        """Reorder all particle arrays in place: new particle k is old particle order[k]."""
        self.positions = _take_rows(self.positions, order)
        self.volumes = self.volumes[order]
        self.conserved = _take_rows(self.conserved, order)
        self.ids = self.ids[order]


@dataclass
class Derivatives:
    """Time derivatives of a state: dr/dt (N, d), dV/dt (N,), d(V q)/dt (N, nvar).

    ``signal_speed`` (N,) is, per particle, the largest signal speed of the numerical
    fluxes it took part in; the time step is chosen from it.
    """

    positions: np.ndarray
    volumes: np.ndarray
    extensive: np.ndarray
    signal_speed: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)


def particle_spacing(volumes: np.ndarray, dimension: int) -> np.ndarray:
    """V_i^(1/d), the length a particle's volume stands for, (N,)."""
    if dimension == 1:
        return volumes
    return np.sqrt(volumes) if dimension == 2 else np.cbrt(volumes)


def sort_by_cell(state: "ParticleState", scheme) -> None:
    """Permute ``state`` in place into ``scheme``'s spatial order (neighbouring
    particles close in memory), if the scheme has one."""
    order = scheme.spatial_order(state)
    if order is not None:
        state.permute(order)


def cfl_step(state: "ParticleState", speed: np.ndarray,
             cfl: float) -> tuple[float, int, tuple[float, ...]]:
    """``(dt, id, position)``: the CFL step ``cfl min_i V_i^(1/d) / s_i`` over the
    particles with a signal speed ``s_i > 0`` (``speed (N,)``), and the id and position of
    the particle that limits it; ``(inf, -1, ())`` when nothing moves."""
    moving = np.flatnonzero(speed > 0.0)
    if not moving.size:
        return math.inf, -1, ()
    ratio = particle_spacing(state.volumes[moving], state.dimension) / speed[moving]
    k = int(np.argmin(ratio))
    i = int(moving[k])
    return cfl * float(ratio[k]), int(state.ids[i]), tuple(float(v) for v in state.positions[i])


@njit(cache=True, parallel=PARALLEL)
def _take_rows(a, order):
    out = np.empty((order.shape[0], a.shape[1]), dtype=a.dtype)
    for k in prange(order.shape[0]):
        for c in range(a.shape[1]):
            out[k, c] = a[order[k], c]
    return out


@njit(cache=True, parallel=PARALLEL)
def _combine(a, positions_a, volumes_a, conserved_a, b, positions_b, volumes_b, conserved_b,
             dt, dpositions, dvolumes, dextensive, positions_out, volumes_out, conserved_out):
    for i in prange(volumes_a.shape[0]):
        for k in range(positions_a.shape[1]):
            positions_out[i, k] = (a * positions_a[i, k]
                                   + b * (positions_b[i, k] + dt * dpositions[i, k]))
        volume = a * volumes_a[i] + b * (volumes_b[i] + dt * dvolumes[i])
        volumes_out[i] = volume
        for v in range(conserved_a.shape[1]):
            extensive = (a * volumes_a[i] * conserved_a[i, v]
                         + b * (volumes_b[i] * conserved_b[i, v] + dt * dextensive[i, v]))
            conserved_out[i, v] = extensive / volume


def combine(a: float, state_a: ParticleState, b: float, state_b: ParticleState, dt: float,
            derivatives: Derivatives) -> ParticleState:
    """The stage ``a X_a + b (X_b + dt L(X_b))`` on X = (r, V, V q), as a new state.

    Every explicit Runge–Kutta scheme in Shu–Osher form is a sequence of these; the
    conserved variables per unit volume follow as (V q) / V.
    """
    out = ParticleState(np.empty_like(state_b.positions), np.empty_like(state_b.volumes),
                        np.empty_like(state_b.conserved), state_b.ids, state_b.time, state_b.step)
    _combine(a, state_a.positions, state_a.volumes, state_a.conserved,
             b, state_b.positions, state_b.volumes, state_b.conserved,
             dt, derivatives.positions, derivatives.volumes, derivatives.extensive,
             out.positions, out.volumes, out.conserved)
    return out


def real_array(name: str, value, expected: str) -> np.ndarray:
    """``value`` as a contiguous float64 array; ConfigError naming ``name`` and the
    ``expected`` shape if it is not an array of real numbers (strings, objects,
    complex numbers, booleans, ragged lists). Shapes are the caller's to check."""
    try:
        array = np.asarray(value)
    except (ValueError, TypeError):
        raise ConfigError(f"{name} must be an array of real numbers of shape {expected}, got "
                          f"a ragged or unreadable {type(value).__name__}") from None
    if array.dtype.kind not in "iuf":
        raise ConfigError(f"{name} must be an array of real numbers of shape {expected}, got "
                          f"dtype {array.dtype}")
    # order="C", not np.ascontiguousarray, which makes a scalar an array of shape (1,).
    return np.asarray(array, dtype=float, order="C")


def state_from_particles(particles: InitialParticles, equation) -> ParticleState:
    """A ParticleState from positions, volumes and named primitive fields, checked.

    positions (N, d), volumes (N,) or a scalar, and each primitive field (N,) or a
    scalar must hold real numbers (no strings, objects, complex numbers, booleans or
    ragged lists) and be finite; volumes and the equation's positive primitives must be
    positive. Anything else is a one-line ConfigError naming the array and the expected
    shape or dtype, or the first offending particle and its value."""
    from collections.abc import Mapping

    from .particles import ParticleKernels

    dimension = equation.dimension
    positions = real_array("positions", particles.positions, f"(N, {dimension})")
    if positions.ndim != 2 or positions.shape[1] != dimension:
        raise ConfigError(f"positions must have shape (N, {dimension}), got {positions.shape}")
    count = positions.shape[0]
    if count == 0:
        raise ConfigError("no particles")

    def where(i: int) -> str:
        return ", ".join(f"{v:g}" for v in positions[i])

    def first_bad(ok: np.ndarray, what: str, values: np.ndarray) -> None:
        # ok (N,): the particles that pass; the first one that does not is named.
        bad = np.flatnonzero(~ok)
        if bad.size:
            i = int(bad[0])
            raise ConfigError(f"initial state: {what}, got {values[i]:g} at particle {i} "
                              f"({where(i)})")

    bad = np.flatnonzero(~np.all(np.isfinite(positions), axis=1))
    if bad.size:
        raise ConfigError(f"initial state: positions must be finite, got ({where(int(bad[0]))}) "
                          f"at particle {int(bad[0])}")
    volumes = real_array("volumes", particles.volumes, f"({count},)")
    if volumes.shape not in ((), (count,)):
        raise ConfigError(f"volumes must have shape ({count},), one per particle, or be a "
                          f"scalar, got {volumes.shape}")
    volumes = np.ascontiguousarray(np.broadcast_to(volumes, (count,)))
    if not isinstance(particles.primitives, Mapping):
        raise ConfigError(f"primitive fields must be a mapping of names to arrays, got "
                          f"{type(particles.primitives).__name__}")
    given = dict(particles.primitives)
    names = equation.primitive_variables
    missing = [n for n in names if n not in given]
    unknown = [n for n in given if n not in names]
    if missing or unknown:
        raise ConfigError(f"primitive fields: missing {missing}, unknown {unknown}; "
                          f"{equation.name} needs {', '.join(names)}")
    primitive = np.empty((count, len(names)))
    for k, name in enumerate(names):
        value = real_array(f"primitive field {name!r}", given[name], f"({count},) or a scalar")
        if value.shape not in ((), (count,)):
            raise ConfigError(f"primitive field {name!r} has shape {value.shape}, "
                              f"expected ({count},) or a scalar")
        primitive[:, k] = value
        # Before positivity, so that NaN is reported as what it is.
        first_bad(np.isfinite(primitive[:, k]), f"{name} must be finite", primitive[:, k])
    for name in equation.positive_primitives:
        column = primitive[:, names.index(name)]
        first_bad(column > 0, f"{name} must be positive", column)
    first_bad(np.isfinite(volumes) & (volumes > 0), "volume must be positive and finite",
              volumes)
    kernels = ParticleKernels(equation)
    conserved = kernels.conserved(primitive)
    # Finite primitives can still make an infinite conserved variable (rho v^2 > 1e308).
    finite = np.isfinite(conserved)
    if not finite.all():
        v = int(np.argwhere(~finite)[0][1])
        first_bad(np.isfinite(conserved[:, v]), f"{equation.variables[v]} must be finite "
                  f"(the primitive fields overflow it)", conserved[:, v])
    # ... or lose a positive primitive to round-off (p = 1e-300 beside a kinetic energy
    # of 0.5 comes back as p = 0 from E): the state the run starts from is checked.
    i, quantity, value = kernels.first_inadmissible(volumes, conserved, positions)
    if i >= 0:
        raise ConfigError(f"initial state: {quantity} is {value:g} once converted to "
                          f"conserved variables (lost to round-off) at particle {i} ({where(i)})")
    return ParticleState(positions, volumes, conserved, np.arange(count, dtype=np.int64))
