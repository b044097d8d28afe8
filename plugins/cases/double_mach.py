"""Woodward & Colella's double Mach reflection (J. Comput. Phys. 54, 1984, section
IV c): a Mach 10 shock in air (gamma = 1.4) meets a wall at 60 degrees, to t = 0.2.

The usual box [0, 4] x [0, 1] holds the exact post-shock state below x = 1/6 on its
floor and the wall beyond. Here the box starts at the wall's leading edge, x = 1/6:
every point of the face x = 1/6 lies behind the incident shock for all times, and the
post-shock stream crosses it supersonically (7.14 against a sound speed of 4.51), so
imposing the post-shock state there is the same problem, and the floor is a wall
along its whole length. The top face imposes the exact solution of the unreflected
shock, post-shock behind ``x_s(t) = 1/6 + (1 + 20 t) / sqrt(3)`` and the gas at rest
ahead of it; the right face is an outflow face. docs/comparisons.md, "Double Mach
reflection".
"""

from __future__ import annotations

import math

import numpy as np
from ...core.errors import ConfigError
from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles

LEADING_EDGE = 1.0 / 6.0
# Beyond x = 3.05, where the incident shock meets the top at t = 0.2.
RIGHT_END = 3.5
# The incident shock: Mach 10 into (rho, p) = (1.4, 1), at 60 degrees to the wall.
AHEAD = {"rho": 1.4, "vx": 0.0, "vy": 0.0, "p": 1.0}
BEHIND = {"rho": 8.0, "vx": 8.25 * math.cos(math.pi / 6.0),
          "vy": -8.25 * math.sin(math.pi / 6.0), "p": 116.5}
SHOCK_SPEED = 10.0


class DoubleMachReflection(Case):
    """The incident shock through (1/6, 0) at t = 0, at 60 degrees to the floor."""

    name = "double-mach-reflection"
    dimension = 2

    def extent(self):
        return (RIGHT_END - LEADING_EDGE, 1.0)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 1.0 / 60.0}, "equation": {"name": "euler", "gamma": 1.4},
                "reconstruction": {"name": "mls-weno", "order": 2},
                "integrator": {"name": "ader", "t_end": 0.2},
                "domain": {"lower": [LEADING_EDGE, 0.0], "upper": [RIGHT_END, 1.0],
                           "periodic": [False, False],
                           "faces": {"x_lower": "inflow", "x_upper": "outflow",
                                     "y_lower": "wall", "y_upper": "inflow"}}}

    def shocked(self, time: float, positions: np.ndarray) -> np.ndarray:
        """Which ``positions (M, 2)`` lie behind the unreflected incident shock."""
        return positions[:, 0] < LEADING_EDGE + (positions[:, 1]
                                                 + 2.0 * SHOCK_SPEED * time) / math.sqrt(3.0)

    def state(self, equation, time: float, positions: np.ndarray) -> dict[str, np.ndarray]:
        if equation.name != "euler" or equation.parameters.gamma != 1.4:
            raise ConfigError("case double-mach-reflection needs [equation] name = 'euler' "
                              "with gamma = 1.4")
        behind = self.shocked(time, positions)
        return {name: np.where(behind, BEHIND[name], AHEAD[name]) for name in AHEAD}

    def particles(self, equation):
        length = RIGHT_END - LEADING_EDGE
        nx, ny = int(round(length / self.dx)), int(round(1.0 / self.dx))
        x, y = np.meshgrid(LEADING_EDGE + (np.arange(nx) + 0.5) * length / nx,
                           (np.arange(ny) + 0.5) / ny, indexing="ij")
        positions = np.column_stack([x.ravel(), y.ravel()])
        return InitialParticles(positions, np.full(nx * ny, length / (nx * ny)),
                                self.state(equation, 0.0, positions))

    def inflow(self, equation, time, positions):
        return self.state(equation, time, positions)


@hookimpl
def register_cases(register):
    register(DoubleMachReflection)
