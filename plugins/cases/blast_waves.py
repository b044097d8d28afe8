"""Circular blast waves EP1 and EP2 (paper section 3.1, Tables 1-2).

Particles fill the circle of radius 1.5 on a regular, radially symmetric lattice:
rings at r_k = (k - 1/2) dx, k = 1..K, K = round(1.5/dx), each with
n_k = round(2 pi r_k / dx) equally spaced particles (every other ring rotated by half a
spacing) of volume 2 pi r_k dx / n_k, so the volumes add up to pi 1.5^2 exactly. The
state is the inner one for r <= 0.5. The reference is the 1D radial Euler solution with
the geometric source term (Toro 17.5), ``sphfv.plugins.reference.radial``.

``ep1-3d`` is EP1's states in 3D (beyond the paper): a cubic lattice cut to the ball of
radius 1.5, against the radial solution with the spherical source (alpha = 2).

``ep1-periodic`` is the paper's performance benchmark (section 3.1.1): the EP1 state on
the periodic square [-1.5, 1.5]^2 filled by a Cartesian lattice, 150 x 150 = 22,500
particles at the default dx = 0.02.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from pydantic import Field

from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles, PluginParameters
from ..reference.radial import radial_solution

RADIUS = 1.5
INNER_RADIUS = 0.5
# The share of its bounding square a disc of ring-lattice particles fills: the size
# check estimates the count as DISC_FILL (2 R / dx)^2 = pi (R / dx)^2, the lattice's
# sum of round(2 pi (k - 1/2)) over its R / dx rings.
DISC_FILL = math.pi / 4.0


def ring_lattice(dx: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, 2) and volumes (N,) of the radially symmetric lattice."""
    rings = int(round(radius / dx))
    width = radius / rings
    positions, volumes = [], []
    for k in range(1, rings + 1):
        r = (k - 0.5) * width
        count = max(1, int(round(2.0 * np.pi * r / width)))
        angle = (np.arange(count) + 0.5 * (k % 2)) * (2.0 * np.pi / count)
        positions.append(np.column_stack([r * np.cos(angle), r * np.sin(angle)]))
        volumes.append(np.full(count, 2.0 * np.pi * r * width / count))
    return np.concatenate(positions), np.concatenate(volumes)


@lru_cache(maxsize=16)
def _radial(inner, outer, time, gamma, cells, alpha):
    return radial_solution(inner, outer, INNER_RADIUS, time, gamma, RADIUS, cells, alpha)


class _BlastWave(Case):
    dimension = 2
    inner: tuple[float, float, float]
    outer: tuple[float, float, float]
    t_end: float

    class Parameters(PluginParameters):
        # Above 10^6 cells the reference (several arrays of that length per time) costs
        # more than the runs it is compared with.
        reference_cells: int = Field(4000, ge=100, le=1_000_000,
                                     description="cells of the radial reference")

    # The size check before any particle is made (sphfv.core.limits.check_case_size):
    # the disc fills DISC_FILL of its bounding square.
    fill = DISC_FILL

    def extent(self):
        """The bounding square of the disc of radius 1.5."""
        return (2.0 * RADIUS, 2.0 * RADIUS)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 0.02}, "equation": {"name": "euler", "gamma": 1.4},
                "integrator": {"t_end": cls.t_end}}

    def particles(self, equation):
        positions, volumes = ring_lattice(self.dx, RADIUS)
        inside = np.hypot(positions[:, 0], positions[:, 1]) <= INNER_RADIUS
        return InitialParticles(positions, volumes, {
            "rho": np.where(inside, self.inner[0], self.outer[0]), "vx": 0.0, "vy": 0.0,
            "p": np.where(inside, self.inner[2], self.outer[2])})

    def reference(self, equation, time, positions):
        """The radial solution with the geometric source of d dimensions (alpha = d - 1)."""
        dimension = positions.shape[1]
        r_grid, rho, u, p = _radial(self.inner, self.outer, float(time),
                                    float(equation.parameters.gamma),
                                    self.parameters.reference_cells, dimension - 1)
        r = np.linalg.norm(positions, axis=1)
        radial_velocity = np.interp(r, r_grid, u)
        fields = {"rho": np.interp(r, r_grid, rho)}
        with np.errstate(invalid="ignore", divide="ignore"):
            for axis in range(dimension):
                direction = np.where(r > 0, positions[:, axis] / r, 0.0)
                fields["v" + "xyz"[axis]] = radial_velocity * direction
        fields["p"] = np.interp(r, r_grid, p)
        return fields


class EP1(_BlastWave):
    """Circular blast wave EP1: (1, 0, 0, 1) inside r = 0.5, (0.125, 0, 0, 0.1) outside."""

    name = "ep1"
    inner = (1.0, 0.0, 1.0)
    outer = (0.125, 0.0, 0.1)
    t_end = 0.2


class EP2(_BlastWave):
    """Circular blast wave EP2: (3, 0, 0, 1000) inside r = 0.5, (2, 0, 0, 0.1) outside."""

    name = "ep2"
    inner = (3.0, 0.0, 1000.0)
    outer = (2.0, 0.0, 0.1)
    t_end = 0.02


class EP1Sphere(_BlastWave):
    """Spherical blast wave, EP1's states in 3D: inside r = 0.5 of a ball of radius 1.5."""

    name = "ep1-3d"
    dimension = 3
    inner, outer, t_end = EP1.inner, EP1.outer, EP1.t_end
    # A cubic lattice cut to the ball fills pi / 6 of its bounding cube.
    fill = math.pi / 6.0

    def extent(self):
        """The bounding cube of the ball of radius 1.5."""
        return (2.0 * RADIUS,) * 3

    @classmethod
    def defaults(cls):
        # 113,000 particles; EP1's dx = 0.02 would make 1.8 million.
        return {**super().defaults(), "case": {"dx": 0.05}}

    def particles(self, equation):
        count = int(round(2.0 * RADIUS / self.dx))
        width = 2.0 * RADIUS / count
        axis = -RADIUS + (np.arange(count) + 0.5) * width
        lattice = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
        radius = np.linalg.norm(lattice, axis=1)
        positions = lattice[radius <= RADIUS]
        inside = radius[radius <= RADIUS] <= INNER_RADIUS
        return InitialParticles(positions, np.full(positions.shape[0], width ** 3), {
            "rho": np.where(inside, self.inner[0], self.outer[0]), "vx": 0.0, "vy": 0.0,
            "vz": 0.0, "p": np.where(inside, self.inner[2], self.outer[2])})


class EP1Periodic(Case):
    """EP1 data on the periodic square [-1.5, 1.5]^2, Cartesian lattice (paper 3.1.1)."""

    name = "ep1-periodic"
    dimension = 2

    def extent(self):
        """The periodic square the lattice fills (for the size check)."""
        return (2.0 * RADIUS, 2.0 * RADIUS)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 3.0 / 150}, "equation": {"name": "euler", "gamma": 1.4},
                "integrator": {"t_end": EP1.t_end},
                "domain": {"periodic": True, "lower": [-RADIUS, -RADIUS],
                           "upper": [RADIUS, RADIUS]}}

    def particles(self, equation):
        count = int(round(2.0 * RADIUS / self.dx))
        width = 2.0 * RADIUS / count
        axis = -RADIUS + (np.arange(count) + 0.5) * width
        x, y = np.meshgrid(axis, axis, indexing="ij")
        positions = np.column_stack([x.ravel(), y.ravel()])
        inside = np.hypot(positions[:, 0], positions[:, 1]) <= INNER_RADIUS
        return InitialParticles(positions, np.full(count * count, width * width), {
            "rho": np.where(inside, EP1.inner[0], EP1.outer[0]), "vx": 0.0, "vy": 0.0,
            "p": np.where(inside, EP1.inner[2], EP1.outer[2])})


@hookimpl
def register_cases(register):
    register(EP1)
    register(EP2)
    register(EP1Periodic)
    register(EP1Sphere)
