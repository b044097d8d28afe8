"""A column of liquid at rest under gravity in a tank (issue 15's first case): walls at
the sides and the bottom, a free surface on top. Its exact solution is hydrostatic
equilibrium, which it starts in: ``c0^2 drho/dy = -rho g`` for the Tait law, so
``rho = rho0 exp(g (H - y) / c0^2)`` and ``p = c0^2 (rho - rho0)``, zero at the surface
``y = H``, at every time. Lengths in units of H = 1.
"""

from __future__ import annotations

import numpy as np
from ...core.errors import ConfigError
from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles

# The column's height H and the tank's width (g and c0 set the scales: t in sqrt(H/g)).
HEIGHT = 1.0


class HydrostaticTank(Case):
    """A Tait liquid column of height 1 at rest under gravity in a tank of width 1."""

    name = "hydrostatic-tank"
    dimension = 2

    def extent(self):
        return (HEIGHT, HEIGHT)

    @classmethod
    def defaults(cls):
        # c0 = 10 sqrt(g H): the Mach number of a dam break's front, sqrt(2 g H) / c0,
        # stays below 0.15, and the density varies by 1 % over the column.
        return {"case": {"dx": 0.025},
                "equation": {"name": "tait", "c0": 10.0, "rho0": 1.0, "gravity": [0.0, -1.0]},
                # The free surface is a face at zero pressure moving with its particle
                # (docs/theory.md, "Free surfaces").
                "scheme": {"name": "vila", "form": "free-surface"},
                # Piecewise-constant states are not in balance (docs/theory.md,
                # "Hydrostatic balance").
                "reconstruction": {"name": "hydrostatic"},
                "integrator": {"t_end": 10.0},
                "domain": {"lower": [0.0, 0.0], "upper": [1.0, 2.0],
                           "faces": {"x_lower": "wall", "x_upper": "wall",
                                     "y_lower": "wall", "y_upper": "free"}}}

    def _constants(self, equation) -> tuple[float, float, float]:
        if equation.name != "tait":
            raise ConfigError(f"case {self.name} needs [equation] name = 'tait'")
        gx, gy = equation.gravity[:2]
        if gx != 0.0 or gy >= 0.0:
            raise ConfigError(f"case {self.name} needs [equation] gravity = [0, -g] "
                              f"with g > 0")
        return float(equation.parameters.c0), float(equation.parameters.rho0), -float(gy)

    def particles(self, equation):
        self._constants(equation)
        height = HEIGHT
        count = int(round(height / self.dx))
        grid = (np.arange(count) + 0.5) * height / count
        x, y = np.meshgrid(grid, grid, indexing="ij")
        positions = np.column_stack([x.ravel(), y.ravel()])
        return InitialParticles(positions, np.full(count * count, (height / count) ** 2),
                                self.reference(equation, 0.0, positions))

    def reference(self, equation, time, positions):
        c0, rho0, g = self._constants(equation)
        depth = HEIGHT - positions[:, 1]
        zero = np.zeros(positions.shape[0])
        return {"rho": rho0 * np.exp(g * depth / c0 ** 2), "vx": zero, "vy": zero}


@hookimpl
def register_cases(register):
    register(HydrostaticTank)
