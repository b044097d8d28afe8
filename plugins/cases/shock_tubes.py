"""Shock tubes: Sod's with its exact solution (Toro, ch. 4), in 1D and as a 3D tube
(``sod-3d``, beyond the paper), and the interacting blast waves of Woodward & Colella
between two walls with a fine-grid reference."""

from __future__ import annotations

import functools

import numpy as np
from pydantic import Field

from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles, PluginParameters
from ..reference.exact_riemann import sample
from ..reference.radial import closed_tube_solution


class Sod(Case):
    """Sod's shock tube on [0, 1]: (rho, u, p) = (1, 0, 1) | (0.125, 0, 0.1) at x0 = 0.5."""

    name = "sod"
    dimension = 1

    class Parameters(PluginParameters):
        left: tuple[float, float, float] = Field((1.0, 0.0, 1.0), description="(rho, u, p) left")
        right: tuple[float, float, float] = Field((0.125, 0.0, 0.1), description="(rho, u, p) right")
        x0: float = Field(0.5, gt=0.0, lt=1.0, description="initial discontinuity")
        frame_velocity: float = Field(0.0, description="velocity added to both states "
                                                       "(the same problem seen from a moving frame)")

    def extent(self):
        """The tube [0, 1] (for the size check)."""
        return (1.0,)

    @property
    def left(self):
        return self.parameters.left

    @property
    def right(self):
        return self.parameters.right

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 1.0 / 400.0}, "equation": {"name": "euler", "gamma": 1.4},
                "integrator": {"t_end": 0.2}, "domain": {"lower": [0.0], "upper": [1.0]}}

    def initial_primitives(self, x):
        """The left and right states at the positions x (K,), seen from the frame."""
        inside = x < self.parameters.x0
        return {"rho": np.where(inside, self.left[0], self.right[0]),
                "vx": np.where(inside, self.left[1], self.right[1])
                + self.parameters.frame_velocity,
                "p": np.where(inside, self.left[2], self.right[2])}

    def particles(self, equation):
        count = int(round(1.0 / self.dx))
        x = (np.arange(count) + 0.5) / count
        return InitialParticles(positions=x[:, None], volumes=np.full(count, 1.0 / count),
                                primitives=self.initial_primitives(x))

    def reference(self, equation, time, positions):
        shift = self.parameters.frame_velocity
        x = positions[:, 0] - shift * time
        rho, u, p = sample(x, time, self.left, self.right, equation.parameters.gamma,
                           self.parameters.x0)
        return {"rho": rho, "vx": u + shift, "p": p}


class Sod3D(Sod):
    """Sod's shock tube in 3D: the states of ``sod`` on [0, 1] x [0, 0.24]^2, periodic in
    y and z, free ends in x; the reference is the 1D exact solution along x."""

    name = "sod-3d"
    dimension = 3
    # 24 spacings at the default dx (57,600 particles); down to dx = 0.02 the periodic
    # cross-section holds twice the MLS-WENO stencil radius (2 h_mls = 5 spacings in 3D).
    WIDTH = 0.24

    def extent(self):
        return (1.0, self.WIDTH, self.WIDTH)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 0.01}, "equation": {"name": "euler", "gamma": 1.4},
                "integrator": {"t_end": 0.2},
                "domain": {"lower": [0.0, 0.0, 0.0], "upper": [1.0, cls.WIDTH, cls.WIDTH],
                           "periodic": [False, True, True]}}

    def particles(self, equation):
        count = int(round(1.0 / self.dx))
        across = int(round(self.WIDTH / self.dx))
        x = (np.arange(count) + 0.5) / count
        y = (np.arange(across) + 0.5) * self.WIDTH / across
        positions = np.stack(np.meshgrid(x, y, y, indexing="ij"), -1).reshape(-1, 3)
        return InitialParticles(
            positions=positions,
            volumes=np.full(len(positions), self.WIDTH ** 2 / (count * across ** 2)),
            primitives={**self.initial_primitives(positions[:, 0]), "vy": 0.0, "vz": 0.0})

    def reference(self, equation, time, positions):
        at_rest = np.zeros(positions.shape[0])
        return {**super().reference(equation, time, positions), "vy": at_rest, "vz": at_rest}


# (rho, u, p) left of x = 0.1, between 0.1 and 0.9, right of 0.9 (Woodward & Colella,
# J. Comput. Phys. 54, 1984, section IV.a).
BLAST_STATES = ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), (1.0, 0.0, 100.0))
BLAST_EDGES = (0.1, 0.9)


@functools.lru_cache(maxsize=8)
def _blast_reference(time: float, gamma: float, cells: int):
    return closed_tube_solution(BLAST_STATES, BLAST_EDGES, time, gamma, 1.0, cells)


class WoodwardColella(Case):
    """Woodward-Colella blast waves: p = 1000 | 0.01 | 100 between walls at 0 and 1, t = 0.038.

    Gas at rest, rho = 1, the pressures split at x = 0.1 and 0.9; at t = 0.038 the two
    blasts have collided (density peak near x = 0.78). The reference is a MUSCL-Hancock
    solution on ``reference_cells`` cells (plugins/reference/radial.py,
    ``closed_tube_solution``), linearly interpolated."""

    name = "woodward-colella"
    dimension = 1

    class Parameters(PluginParameters):
        reference_cells: int = Field(8000, ge=100, le=200000,
                                     description="cells of the fine-grid reference")

    def extent(self):
        """The tube [0, 1] (for the size check)."""
        return (1.0,)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 1.0 / 400.0}, "equation": {"name": "euler", "gamma": 1.4},
                "integrator": {"t_end": 0.038},
                "domain": {"lower": [0.0], "upper": [1.0], "boundary": "wall"}}

    def particles(self, equation):
        count = int(round(1.0 / self.dx))
        x = (np.arange(count) + 0.5) / count
        region = np.searchsorted(np.asarray(BLAST_EDGES), x)
        return InitialParticles(
            positions=x[:, None], volumes=np.full(count, 1.0 / count),
            primitives={"rho": 1.0, "vx": 0.0,
                        "p": np.array([BLAST_STATES[k][2] for k in region])})

    def reference(self, equation, time, positions):
        x, rho, u, p = _blast_reference(float(time), float(equation.parameters.gamma),
                                        self.parameters.reference_cells)
        at = positions[:, 0]
        return {"rho": np.interp(at, x, rho), "vx": np.interp(at, x, u),
                "p": np.interp(at, x, p)}


@hookimpl
def register_cases(register):
    register(Sod)
    register(Sod3D)
    register(WoodwardColella)
