"""The collapse of a liquid column on a dry floor: the dam break of Martin & Moyce (Phil.
Trans. R. Soc. A 244, 1952), their square-based column of width a and height 2a
(n^2 = 2), released at t = 0 against the wall x = 0 of a tank whose floor is y = 0.
What is measured is the surge front, the largest x of the liquid, as Z = x / a against
T = t sqrt(2 g / a); there is no exact solution, and the measured front is in
:data:`MARTIN_MOYCE`.
"""

from __future__ import annotations

import numpy as np

from ...core.hookspecs import hookimpl
from ...core.interfaces import InitialParticles
from .tank import HydrostaticTank

# The column's width a; its height is 2 a = 1 = H, the tank's column height.
WIDTH = 0.5
# The tank reaches 5 a downstream: the front (Z = 4.1 at T = 3.3) meets no wall first.
LENGTH = 5.0 * WIDTH

# Martin & Moyce's surge front for n^2 = 2, a = 2.25 in (their Fig. 3): pairs of
# (T = t sqrt(2 g / a), Z = x / a), as digitised by the PySPH project
# (pysph/examples/db_exp_data.py, "mm_data_2"); the first 3 time units and one point
# past them.
MARTIN_MOYCE = np.array([[0.832, 1.217], [1.219, 1.474], [1.997, 2.292], [2.547, 2.995],
                         [3.345, 4.134]])


class DamBreak(HydrostaticTank):
    """A Tait column of width 0.5 and height 1 at rest under gravity, released at t = 0
    in a tank of length 2.5 (walls at x = 0 and 2.5 and y = 0, free above)."""

    name = "martin-moyce"

    def extent(self):
        return (WIDTH, 2.0 * WIDTH)

    @classmethod
    def defaults(cls):
        defaults = super().defaults()
        # T = 3 at t = 3 / sqrt(2 g / a) = 1.5 (g = 1, a = 0.5).
        defaults["integrator"] = {"t_end": 1.5}
        # Released at once, the column needs no balance at rest; mirror images of
        # piecewise-constant states keep the mass to round-off (docs/theory.md,
        # "Hydrostatic balance").
        defaults["reconstruction"] = {"name": "first-order"}
        defaults["domain"] = {**defaults["domain"], "upper": [LENGTH, 2.0]}
        return defaults

    def particles(self, equation):
        self._constants(equation)
        columns, rows = int(round(WIDTH / self.dx)), int(round(2.0 * WIDTH / self.dx))
        x, y = np.meshgrid((np.arange(columns) + 0.5) * WIDTH / columns,
                           (np.arange(rows) + 0.5) * 2.0 * WIDTH / rows, indexing="ij")
        positions = np.column_stack([x.ravel(), y.ravel()])
        return InitialParticles(positions, np.full(positions.shape[0], WIDTH / columns
                                                   * 2.0 * WIDTH / rows),
                                super().reference(equation, 0.0, positions))

    def reference(self, equation, time, positions):
        return None

    @staticmethod
    def dimensionless_time(equation, time: float) -> float:
        """Martin & Moyce's T = t sqrt(2 g / a)."""
        return time * float(np.sqrt(2.0 * -equation.gravity[1] / WIDTH))

    @staticmethod
    def front(positions: np.ndarray, volumes: np.ndarray) -> float:
        """The surge front Z = x / a at the liquid's edge: the largest ``x_i + V_i^(1/2)
        / 2`` of the particles ``(N, 2)``, ``(N,)`` (a particle reaches half its spacing
        past its centre; Z = 1 at the start)."""
        return float(np.max(positions[:, 0] + 0.5 * np.sqrt(volumes))) / WIDTH


@hookimpl
def register_cases(register):
    register(DamBreak)
