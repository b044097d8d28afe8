"""Sedov-Taylor point blast in 2D (cylindrical symmetry) on a periodic square, and in
3D (spherical symmetry, ``sedov-3d``, beyond the paper) on a periodic cube.

Particles fill the periodic square [-1.2, 1.2]^2 (cube [-1.2, 1.2]^3) on a Cartesian
lattice: ``count = round(2.4 / dx)`` per axis, spacing ``w = 2.4 / count`` and volume
``w^d`` each; with an even count no particle sits at the origin, and the 2^d nearest
are at ``w sqrt(d) / 2``. The gas is at rest with density ``density`` (rho0) and the small
pressure ``ambient_pressure`` (the similarity solution has zero pressure, which the
scheme cannot start from). The energy ``energy`` (E; in 2D per unit length of the
axis) is added as internal energy to the particles within ``r0 = deposit_spacings * w`` of the
origin, with the weight of the cubic B-spline, ``f(2 r / r0)`` of
``sphfv.plugins.kernels`` (support ``r0``):

    e_i = E f(2 r_i / r0) / sum_j V_j f(2 r_j / r0),    p_i = p_ambient + (gamma - 1) e_i,

so that ``sum_i V_i e_i = E`` up to round-off and the initial state holds the total
energy ``E + p_ambient (2.4)^d / (gamma - 1)``. ``deposit_spacings >= 1`` keeps at
least the 2^d central particles in the deposit.

The reference is the similarity solution ``sphfv.plugins.reference.sedov`` for ``E``,
``rho0`` and the equation's ``gamma``; it ignores the ambient pressure (zero pressure
ahead of the shock). At the default ``t_end = 0.7`` (E = rho0 = 1, gamma = 1.4) the
shock radius is 0.840 = 0.70 of the half-width, its speed 0.60 and the post-shock
pressure 0.30, 3e5 times the default ambient pressure (shock Mach number 510). The
shock stays 0.36 from the faces and the gas ahead of it is at rest, so the periodic
images do not interact before ``t_end``. In 3D (default dx = 0.05, 48^3 particles)
the default ``t_end = 0.5`` puts the shock at 0.783 (alpha = 0.851 of ``E = alpha rho0 R^5 / t^2``), 0.42 from the faces.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ...core.errors import ConfigError
from ...core.hookspecs import hookimpl
from ...core.interfaces import Case, InitialParticles, PluginParameters
from ..kernels import cubic_spline_shape
from ..reference.sedov import sample

HALF_WIDTH = 1.2
VELOCITY = ("vx", "vy", "vz")


def _gamma(equation):
    if equation.name != "euler":
        raise ConfigError(f"case 'sedov' needs the equation 'euler', not '{equation.name}'")
    return float(equation.parameters.gamma)


class Sedov(Case):
    """Sedov-Taylor point blast, E = 1 in rho0 = 1, periodic square [-1.2, 1.2]^2."""

    name = "sedov"
    dimension = 2

    class Parameters(PluginParameters):
        energy: float = Field(1.0, gt=0.0, description="blast energy E (per unit length in 2D)")
        density: float = Field(1.0, gt=0.0, description="ambient density rho0")
        ambient_pressure: float = Field(1e-6, gt=0.0, description="ambient pressure "
                                        "(zero in the similarity solution)")
        deposit_spacings: float = Field(2.0, ge=1.0, description="radius r0 of the energy "
                                        "deposit, in lattice spacings")

    def extent(self):
        """The periodic box [-1.2, 1.2]^d (for the size check)."""
        return (2.0 * HALF_WIDTH,) * self.dimension

    @classmethod
    def defaults(cls):
        return {"case": {"dx": 0.02}, "equation": {"name": "euler", "gamma": 1.4},
                "integrator": {"t_end": 0.7},
                "domain": {"periodic": True, "lower": [-HALF_WIDTH] * cls.dimension,
                           "upper": [HALF_WIDTH] * cls.dimension}}

    def particles(self, equation):
        gamma = _gamma(equation)
        d = self.dimension
        count = int(round(2.0 * HALF_WIDTH / self.dx))
        width = 2.0 * HALF_WIDTH / count
        axis = -HALF_WIDTH + (np.arange(count) + 0.5) * width
        positions = np.stack(np.meshgrid(*([axis] * d), indexing="ij"), -1).reshape(-1, d)
        volumes = np.full(count ** d, width ** d)
        r0 = self.parameters.deposit_spacings * width
        r = np.linalg.norm(positions, axis=1)
        weight = np.zeros(r.size)
        inside = np.flatnonzero(r < r0)
        weight[inside] = [cubic_spline_shape(2.0 * r[i] / r0) for i in inside]
        internal = self.parameters.energy * weight / np.dot(volumes, weight)
        return InitialParticles(positions, volumes, {
            "rho": self.parameters.density, **dict.fromkeys(VELOCITY[:d], 0.0),
            "p": self.parameters.ambient_pressure + (gamma - 1.0) * internal})

    def reference(self, equation, time, positions):
        d = self.dimension
        r = np.linalg.norm(positions[:, :d], axis=1)
        rho, radial_velocity, p = sample(r, float(time), self.parameters.energy,
                                         self.parameters.density, _gamma(equation), d)
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = np.where(r[:, None] > 0, positions[:, :d] / r[:, None], 0.0)
        return {"rho": rho, "p": p, **{name: radial_velocity * direction[:, a]
                                        for a, name in enumerate(VELOCITY[:d])}}


class Sedov3D(Sedov):
    """Sedov-Taylor point blast, E = 1 in rho0 = 1, periodic cube [-1.2, 1.2]^3."""

    name = "sedov-3d"
    dimension = 3

    @classmethod
    def defaults(cls):
        defaults = super().defaults()
        # 110,592 particles, as ep1-3d's 0.05 gives 113,000.
        defaults["case"]["dx"] = 0.05
        defaults["integrator"]["t_end"] = 0.5
        return defaults


@hookimpl
def register_cases(register):
    register(Sedov)
    register(Sedov3D)
