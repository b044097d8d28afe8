r"""Weakly compressible flow with the Tait law in 1, 2 or 3 dimensions (paper eqs. 49-50).

.. math::
    \partial_t \begin{pmatrix}\rho\\ \rho\mathbf v\end{pmatrix}
    + \nabla\cdot\begin{pmatrix}\rho\mathbf v\\ \rho\mathbf v\otimes\mathbf v + p I
    \end{pmatrix} = 0,\qquad
    p = c_0^2\,(\rho - \rho_0).

The pressure is relative (zero at the reference density ``rho0``), so it may be negative;
there is no energy equation; with ``gravity`` the right-hand side is the body force
of equations/gravity.py. Conserved ``(rho, rho_vx, [rho_vy, [rho_vz]])``, primitive
``(rho, vx, [vy, [vz]])``: the pressure is a function of the density and is not stored.
Particles move with the fluid velocity. Signal speeds along n: ``v.n -/+ c0``, since
``dp/drho = c0^2`` for every state.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydantic import Field

from ..core.hookspecs import hookimpl
from ..core.interfaces import Equation, PluginParameters
from .gravity import Gravity, gravity_field, gravity_source, shift_density_rows, shift_density

AXES = ("x", "y", "z")


@njit(cache=True)
def cons2prim(q, params, w):
    d = q.shape[0] - 1
    rho = q[0]
    w[0] = rho
    for a in range(d):
        w[1 + a] = q[1 + a] / rho


@njit(cache=True)
def prim2cons(w, params, q):
    d = w.shape[0] - 1
    rho = w[0]
    q[0] = rho
    for a in range(d):
        q[1 + a] = rho * w[1 + a]


@njit(cache=True)
def flux(q, w, normal, params, out):
    c0, rho0 = params[0], params[1]
    d = q.shape[0] - 1
    vn = 0.0
    for a in range(d):
        vn += w[1 + a] * normal[a]
    p = c0 * c0 * (w[0] - rho0)
    out[0] = q[0] * vn
    for a in range(d):
        out[1 + a] = q[1 + a] * vn + p * normal[a]


@njit(cache=True)
def wave_speeds(q, w, normal, params):
    c0 = params[0]
    d = q.shape[0] - 1
    vn = 0.0
    for a in range(d):
        vn += w[1 + a] * normal[a]
    return vn - c0, vn + c0


@njit(cache=True)
def pressure(q, w, params):
    """p = c0^2 (rho - rho0), eq. (49)."""
    return params[0] * params[0] * (w[0] - params[1])


@njit(cache=True)
def velocity(q, w, params, out):
    for a in range(q.shape[0] - 1):
        out[a] = w[1 + a]


@njit(cache=True)
def source(q, w, params, out):
    """Gravity, ``g = params[2:5]`` (equations/gravity.py)."""
    gravity_source(q, q[0], 2, -1, params, out)


@njit(cache=True)
def hydrostatic(w, normal, distance, params):
    """``w`` in place, moved ``distance`` along ``normal`` in hydrostatic balance."""
    shift_density(w, normal, distance, 2, params[0], params)


class Tait(Gravity, Equation):
    """Weakly compressible flow with the Tait law p = c0^2 (rho - rho0)."""

    name = "tait"

    class Parameters(PluginParameters):
        c0: float = Field(1.0, gt=0.0, description="speed of sound (> 0)")
        rho0: float = Field(1.0, gt=0.0, description="reference density, where p = 0 (> 0)")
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
    fluid_layout = "density-momentum"

    def hydrostatic_states(self, primitive, displacement):
        """Primitive states ``(G, nprim)`` moved by ``displacement (G, d)`` in
        hydrostatic balance (what ``hydrostatic`` does to one state)."""
        moved = np.array(primitive, float)
        shift_density_rows(moved, np.ascontiguousarray(displacement, float), 2,
                           float(self.parameters.c0), self.params)
        return moved

    @property
    def variables(self):
        return ("rho",) + tuple(f"rho_v{AXES[a]}" for a in range(self.dimension))

    @property
    def primitive_variables(self):
        return ("rho",) + tuple(f"v{AXES[a]}" for a in range(self.dimension))

    @property
    def positive_primitives(self):
        return ("rho",)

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
    register(Tait)
