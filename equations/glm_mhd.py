r"""Ideal MHD with mixed GLM divergence cleaning in 1, 2 or 3 dimensions (paper eqs. 52-53;
Dedner et al. 2002, J. Comput. Phys. 175, 645).

.. math::
    \partial_t \begin{pmatrix}\rho\\ \rho\mathbf v\\ E\\ \mathbf B\\ \psi\end{pmatrix}
    + \nabla\cdot\begin{pmatrix}\rho\mathbf v\\
    \rho\mathbf v\otimes\mathbf v + (p + \tfrac f2 B^2) I - f\,\mathbf B\otimes\mathbf B\\
    (E + p + \tfrac f2 B^2)\,\mathbf v - f\,(\mathbf v\cdot\mathbf B)\,\mathbf B\\
    \mathbf B\otimes\mathbf v - \mathbf v\otimes\mathbf B + \psi I\\
    c_h^2\,\mathbf B\end{pmatrix}
    = \begin{pmatrix}0\\ 0\\ 0\\ 0\\ -(c_h^2/c_p^2)\,\psi\end{pmatrix},\qquad
    E = \frac{p}{\gamma - 1} + \tfrac12\rho|\mathbf v|^2 + \tfrac f2 B^2.

(the flux rows are written as the tensors whose contraction with n gives the flux along
n: induction ``B (v.n) - v (B.n) + psi n``, psi ``c_h^2 B.n``). The magnetic factor f is
1 in Heaviside-Lorentz units (magnetic pressure ``B^2/2``, Maxwell stress ``B_i B_j``)
and ``1/(4 pi)`` in Gaussian units (``B^2/(8 pi)``, ``B_i B_j/(4 pi)``, as printed in the
paper's eq. 52); ``B_HL = B_Gauss / sqrt(4 pi)`` describes the same physics.

This is Dedner's mixed hyperbolic/parabolic GLM system in its conservative form: psi is
not part of E and the momentum and energy equations carry no psi terms (not the
"extended" EGLM variant with non-conservative sources). The cleaning speed ``c_h`` is a
constant (the paper uses 4). The damping constant ``c_p`` defaults to
``sqrt(0.18 * 4) = 0.8485...``: Dedner et al. (2002) recommend ``c_p^2 / c_h = 0.18``
(the value usually quoted from their tests, e.g. by Mignone & Tzeferacos 2010,
J. Comput. Phys. 229, 2117), so with the default ``c_h = 4`` the damping rate is
``c_h^2 / c_p^2 = c_h / 0.18 = 22.2``. The default ``c_p`` does not follow
``cleaning_speed``: set ``damping = sqrt(0.18 c_h)`` to keep that ratio for another c_h.
With ``cleaning = false`` the GLM terms are off (no psi in the induction flux, zero psi
flux and source, ``c_h`` not in the signal speeds): ideal MHD with psi a passive
constant.

Velocity and field always have three components, also in 1D and 2D (the derivatives
along the missing axes vanish): conserved ``(rho, rho_vx, rho_vy, rho_vz, E, Bx, By, Bz,
psi)``, primitive ``(rho, vx, vy, vz, p, Bx, By, Bz, psi)``. Particles move with the
first d components of the fluid velocity. Signal speeds along the unit normal n, in the
laboratory frame: ``min(v.n - c_f, -c_h)`` and ``max(v.n + c_f, c_h)`` (the GLM waves
travel at ``-/+ c_h`` independently of the flow), ``v.n -/+ c_f`` without cleaning, with
the fast magnetosonic speed

.. math::
    c_f^2 = \tfrac12\left(a^2 + b^2 + \sqrt{(a^2 + b^2)^2 - 4 a^2 b_n^2}\right),\quad
    a^2 = \frac{\gamma p}{\rho},\ b^2 = \frac{f B^2}{\rho},\ b_n^2 = \frac{f (\mathbf B
    \cdot\mathbf n)^2}{\rho}.

``params = [gamma, f, c_h or 0, c_h^2/c_p^2 or 0, d]`` (0 when cleaning is off; d, the
space dimension, because the number of variables does not reveal it).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ..core.hookspecs import hookimpl
from ..core.interfaces import Equation, PluginParameters

#: Default damping constant c_p: Dedner et al.'s c_p^2 = 0.18 c_h at the default c_h = 4.
DEFAULT_DAMPING = math.sqrt(0.18 * 4.0)


@njit(cache=True)
def cons2prim(q, params, w):
    gamma, f = params[0], params[1]
    rho = q[0]
    w[0] = rho
    kinetic = 0.0
    magnetic = 0.0
    for a in range(3):
        v = q[1 + a] / rho
        w[1 + a] = v
        kinetic += q[1 + a] * v
        b = q[5 + a]
        w[5 + a] = b
        magnetic += b * b
    w[4] = (gamma - 1.0) * (q[4] - 0.5 * kinetic - 0.5 * f * magnetic)
    w[8] = q[8]


@njit(cache=True)
def prim2cons(w, params, q):
    gamma, f = params[0], params[1]
    rho = w[0]
    q[0] = rho
    kinetic = 0.0
    magnetic = 0.0
    for a in range(3):
        q[1 + a] = rho * w[1 + a]
        kinetic += w[1 + a] * w[1 + a]
        b = w[5 + a]
        q[5 + a] = b
        magnetic += b * b
    q[4] = w[4] / (gamma - 1.0) + 0.5 * rho * kinetic + 0.5 * f * magnetic
    q[8] = w[8]


@njit(cache=True)
def flux(q, w, normal, params, out):
    f, ch = params[1], params[2]
    d = normal.shape[0]
    vn = 0.0
    bn = 0.0
    for a in range(d):
        vn += w[1 + a] * normal[a]
        bn += w[5 + a] * normal[a]
    magnetic = 0.0
    vb = 0.0
    for a in range(3):
        magnetic += w[5 + a] * w[5 + a]
        vb += w[1 + a] * w[5 + a]
    total = w[4] + 0.5 * f * magnetic
    psi = w[8] if ch > 0.0 else 0.0
    out[0] = q[0] * vn
    for a in range(3):
        n = normal[a] if a < d else 0.0
        out[1 + a] = q[1 + a] * vn + total * n - f * w[5 + a] * bn
        out[5 + a] = w[5 + a] * vn - w[1 + a] * bn + psi * n
    out[4] = (q[4] + total) * vn - f * vb * bn
    out[8] = ch * ch * bn


@njit(cache=True)
def wave_speeds(q, w, normal, params):
    gamma, f, ch = params[0], params[1], params[2]
    d = normal.shape[0]
    vn = 0.0
    bn = 0.0
    for a in range(d):
        vn += w[1 + a] * normal[a]
        bn += w[5 + a] * normal[a]
    magnetic = 0.0
    for a in range(3):
        magnetic += w[5 + a] * w[5 + a]
    rho = w[0]
    sound2 = gamma * w[4] / rho
    alfven2 = f * magnetic / rho
    sum2 = sound2 + alfven2
    # (a^2 + b^2)^2 - 4 a^2 b_n^2 >= (a^2 - b^2)^2 >= 0; the max guards round-off.
    discriminant = max(sum2 * sum2 - 4.0 * sound2 * f * bn * bn / rho, 0.0)
    fast = math.sqrt(0.5 * (sum2 + math.sqrt(discriminant)))
    slowest = vn - fast
    fastest = vn + fast
    if ch > 0.0:
        slowest = min(slowest, -ch)
        fastest = max(fastest, ch)
    return slowest, fastest


@njit(cache=True)
def source(q, w, params, out):
    for v in range(8):
        out[v] = 0.0
    out[8] = -params[3] * w[8]


@njit(cache=True)
def pressure(q, w, params):
    """The thermal pressure p (not p + f B^2/2)."""
    return w[4]


@njit(cache=True)
def velocity(q, w, params, out):
    for a in range(int(params[4])):
        out[a] = w[1 + a]


class GLMMHD(Equation):
    """Ideal MHD with mixed GLM divergence cleaning (Dedner et al. 2002)."""

    name = "glm-mhd"

    class Parameters(PluginParameters):
        # As for Euler: above 10 the cases' states (orszag-tang's rho = gamma^2) overflow.
        gamma: float = Field(5.0 / 3.0, gt=1.0, le=10.0, description="ratio of specific "
                             "heats (> 1, at most 10)")
        units: Literal["heaviside-lorentz", "gaussian"] = Field(
            "heaviside-lorentz", description="magnetic units: 'heaviside-lorentz' (magnetic "
            "pressure B^2/2) or 'gaussian' (B^2/(8 pi))")
        cleaning_speed: float = Field(4.0, gt=0.0, description="GLM cleaning speed c_h "
                                      "(> 0, constant; the paper uses 4)")
        damping: float = Field(DEFAULT_DAMPING, gt=0.0, description="GLM damping constant "
                               "c_p (> 0): psi decays at the rate c_h^2/c_p^2; default "
                               "sqrt(0.18 x 4), Dedner's c_p^2 = 0.18 c_h at c_h = 4")
        cleaning: bool = Field(True, description="GLM divergence cleaning on (false: plain "
                               "ideal MHD, psi passive)")

    has_source = True
    cons2prim = staticmethod(cons2prim)
    prim2cons = staticmethod(prim2cons)
    flux = staticmethod(flux)
    wave_speeds = staticmethod(wave_speeds)
    velocity = staticmethod(velocity)
    source = staticmethod(source)
    pressure = staticmethod(pressure)

    @property
    def variables(self):
        return ("rho", "rho_vx", "rho_vy", "rho_vz", "E", "Bx", "By", "Bz", "psi")

    @property
    def primitive_variables(self):
        return ("rho", "vx", "vy", "vz", "p", "Bx", "By", "Bz", "psi")

    @property
    def positive_primitives(self):
        return ("rho", "p")

    @property
    def vectors(self):
        # psi is not mirrored: with Bn odd across a wall, the GLM equations
        # (d_t Bn + d_n psi = 0, d_t psi + c_h^2 d_n Bn = 0) keep psi even.
        return (("rho_vx", "rho_vy", "rho_vz"), ("vx", "vy", "vz"), ("Bx", "By", "Bz"))

    @property
    def convergence_fields(self):
        # Density and velocity, as for the Euler and Tait equations.
        return ("rho", "vx")

    @property
    def magnetic_factor(self) -> float:
        """f: 1 in Heaviside-Lorentz units, 1/(4 pi) in Gaussian units."""
        return 1.0 if self.parameters.units == "heaviside-lorentz" else 1.0 / (4.0 * math.pi)

    # The thermal pressure is E minus kinetic and magnetic energies: reconstructed from
    # conserved variables it carries the error of all three, and the a-posteriori bound
    # on p rejected every midpoint of a smooth Alfven wave (measured: L2(By) order 0.4
    # with conserved variables, 3.1 with primitive ones, M = 2).
    reconstructed_variables = "primitive"

    @property
    def solenoidal_fields(self):
        return {"B": ("Bx", "By", "Bz")[:self.dimension]}

    @property
    def params(self):
        p = self.parameters
        ch = p.cleaning_speed if p.cleaning else 0.0
        rate = (p.cleaning_speed / p.damping) ** 2 if p.cleaning else 0.0
        return np.array([p.gamma, self.magnetic_factor, ch, rate, float(self.dimension)])


@hookimpl
def register_equations(register):
    register(GLMMHD)
