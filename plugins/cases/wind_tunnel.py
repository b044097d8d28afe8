"""A uniform stream through a box: in through the inflow face x = 0, out through the
outflow face x = 1, periodic in y (by default; at an angle to x, other faces can let
it in and out). The exact solution is the stream itself, at every
time, while particles enter and leave: a test of the open faces (plugins/open_boundaries.py).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from ...core.errors import ConfigError
from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles, PluginParameters

HEIGHT = 0.5


class WindTunnel(Case):
    """A stream of ideal gas (rho = 1, sound speed 1, Mach 2) in at x = 0, out at x = 1,
    along x or at an angle to it."""

    name = "wind-tunnel"
    dimension = 2

    class Parameters(PluginParameters):
        mach: float = Field(2.0, gt=0.0, le=100.0, description="the stream's Mach number")
        angle: float = Field(0.0, gt=-90.0, lt=90.0, description="the stream's angle to "
                                                                 "the x axis, degrees")

    def extent(self):
        return (1.0, HEIGHT)

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 0.025}, "equation": {"name": "euler"},
                "integrator": {"t_end": 5.0},
                "domain": {"lower": [0.0, 0.0], "upper": [1.0, HEIGHT],
                           "periodic": [False, True],
                           "faces": {"x_lower": "inflow", "x_upper": "outflow"}}}

    def stream(self, equation) -> dict[str, float]:
        if equation.name != "euler":
            raise ConfigError("case wind-tunnel needs [equation] name = 'euler'")
        gamma = equation.parameters.gamma
        angle = math.radians(self.parameters.angle)
        return {"rho": 1.0, "vx": self.parameters.mach * math.cos(angle),
                "vy": self.parameters.mach * math.sin(angle), "p": 1.0 / gamma}

    def particles(self, equation):
        nx, ny = int(round(1.0 / self.dx)), int(round(HEIGHT / self.dx))
        x, y = np.meshgrid((np.arange(nx) + 0.5) / nx, (np.arange(ny) + 0.5) * HEIGHT / ny,
                           indexing="ij")
        positions = np.column_stack([x.ravel(), y.ravel()])
        return InitialParticles(positions, np.full(nx * ny, HEIGHT / (nx * ny)),
                                self.stream(equation))

    def reference(self, equation, time, positions):
        return {k: np.full(positions.shape[0], v) for k, v in self.stream(equation).items()}

    def inflow(self, equation, time, positions):
        return self.stream(equation)


@hookimpl
def register_cases(register):
    register(WindTunnel)
