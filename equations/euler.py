r"""Ideal-gas Euler equations in 1, 2 or 3 dimensions (paper eqs. 43-46).

.. math::
    \partial_t \begin{pmatrix}\rho\\ \rho\mathbf v\\ E\end{pmatrix}
    + \nabla\cdot\begin{pmatrix}\rho\mathbf v\\ \rho\mathbf v\otimes\mathbf v + p I\\
    (E + p)\mathbf v\end{pmatrix} = 0,\qquad
    p = (\gamma - 1)\left(E - \tfrac12\rho|\mathbf v|^2\right).

Conserved ``(rho, rho_vx, [rho_vy, [rho_vz]], E)``, primitive ``(rho, vx, [vy, [vz]], p)``.
With ``gravity`` the right-hand side is the body force of equations/gravity.py.
Particles move with the fluid velocity. Signal speeds along n: ``v.n -/+ c``,
``c = sqrt(gamma p / rho)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydantic import Field

from ..core.hookspecs import hookimpl
from ..core.interfaces import Equation, PluginParameters
from .gravity import Gravity, gravity_field, gravity_source, shift_pressure_rows, shift_pressure

AXES = ("x", "y", "z")


@njit(cache=True)
def cons2prim(q, params, w):
    gamma = params[0]
    d = q.shape[0] - 2
    rho = q[0]
    w[0] = rho
    kinetic = 0.0
    for a in range(d):
        v = q[1 + a] / rho
        w[1 + a] = v
        kinetic += q[1 + a] * v
    w[d + 1] = (gamma - 1.0) * (q[d + 1] - 0.5 * kinetic)


@njit(cache=True)
def prim2cons(w, params, q):
    gamma = params[0]
    d = w.shape[0] - 2
    rho = w[0]
    q[0] = rho
    kinetic = 0.0
    for a in range(d):
        q[1 + a] = rho * w[1 + a]
        kinetic += w[1 + a] * w[1 + a]
    q[d + 1] = w[d + 1] / (gamma - 1.0) + 0.5 * rho * kinetic


@njit(cache=True)
def flux(q, w, normal, params, out):
    d = q.shape[0] - 2
    vn = 0.0
    for a in range(d):
        vn += w[1 + a] * normal[a]
    p = w[d + 1]
    out[0] = q[0] * vn
    for a in range(d):
        out[1 + a] = q[1 + a] * vn + p * normal[a]
    out[d + 1] = (q[d + 1] + p) * vn


@njit(cache=True)
def wave_speeds(q, w, normal, params):
    d = q.shape[0] - 2
    vn = 0.0
    for a in range(d):
        vn += w[1 + a] * normal[a]
    c = math.sqrt(params[0] * w[d + 1] / w[0])
    return vn - c, vn + c


@njit(cache=True)
def pressure(q, w, params):
    return w[w.shape[0] - 1]


@njit(cache=True)
def velocity(q, w, params, out):
    for a in range(q.shape[0] - 2):
        out[a] = w[1 + a]


@njit(cache=True)
def source(q, w, params, out):
    """Gravity, ``g = params[1:4]`` (equations/gravity.py)."""
    gravity_source(q, q[0], 1, q.shape[0] - 1, params, out)


@njit(cache=True)
def hydrostatic(w, normal, distance, params):
    """``w`` in place, moved ``distance`` along ``normal`` in hydrostatic balance."""
    shift_pressure(w, normal, distance, 1, params)


class Euler(Gravity, Equation):
    """Compressible Euler equations of an ideal gas."""

    name = "euler"

    class Parameters(PluginParameters):
        # Gases have gamma <= 5/3 (3 for the 1D simple waves); above 10 gamma^2 and the
        # sound speeds of the cases' states head for overflow (gamma = 1e154 raised
        # OverflowError in orszag-tang's rho = gamma^2).
        gamma: float = Field(1.4, gt=1.0, le=10.0, description="ratio of specific heats "
                             "(> 1, at most 10)")
        gravity: tuple[float, ...] = gravity_field()

    cons2prim = staticmethod(cons2prim)
    prim2cons = staticmethod(prim2cons)
    flux = staticmethod(flux)
    wave_speeds = staticmethod(wave_speeds)
    velocity = staticmethod(velocity)
    pressure = staticmethod(pressure)
    source = staticmethod(source)
    hydrostatic = staticmethod(hydrostatic)
    compiled_names = Equation.compiled_names + ("hydrostatic",)
    fluid_layout = "density-momentum-energy"

    def hydrostatic_states(self, primitive, displacement):
        """Primitive states ``(G, nprim)`` moved by ``displacement (G, d)`` in
        hydrostatic balance (what ``hydrostatic`` does to one state)."""
        moved = np.array(primitive, float)
        shift_pressure_rows(moved, np.ascontiguousarray(displacement, float), 1,
                            self.params)
        return moved

    @property
    def variables(self):
        return ("rho",) + tuple(f"rho_v{AXES[a]}" for a in range(self.dimension)) + ("E",)

    @property
    def primitive_variables(self):
        return ("rho",) + tuple(f"v{AXES[a]}" for a in range(self.dimension)) + ("p",)

    @property
    def positive_primitives(self):
        return ("rho", "p")

    @property
    def vectors(self):
        return (tuple(f"rho_v{axis}" for axis in AXES[:self.dimension]),
                tuple(f"v{axis}" for axis in AXES[:self.dimension]))

    @property
    def convergence_fields(self):
        # The paper's Tables 3-4 report density and velocity.
        return ("rho", "vx")


@hookimpl
def register_equations(register):
    register(Euler)
