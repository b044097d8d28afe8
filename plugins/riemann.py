"""Riemann solvers for the pair fluxes of the Vila scheme: Rusanov (the paper's), HLL
and HLLC (Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*, 3rd ed.,
ch. 10), all in the frame of the interface (docs/theory.md, "Riemann solvers").

Every solver bounds the waves by Davis's estimate (Toro eq. 10.48) from the equation's
own ``wave_speeds``, shifted into the frame that moves with the interface.
"""

from __future__ import annotations

import math

from numba import njit

from ..core.errors import ConfigError
from ..core.hookspecs import hookimpl
from ..core.interfaces import RiemannSolver

equation = None  # bound per specialisation (sphfv.core.specialise)

# HLLC's star states are those of the Euler layout (Equation.fluid_layout).
FLUID_LAYOUT = "density-momentum-energy"


@njit(cache=True)
def frame_speeds(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params):
    """Davis's bounds (Toro eq. 10.48) in the frame of the interface: ``(slow, fast)``,
    the slowest and fastest of both states' wave speeds along the unit ``normal``
    minus ``frame_speed`` (velocity units)."""
    # One call site for both states (see both_fluxes).
    slow = fast = 0.0
    for side in range(2):
        side_slow, side_fast = equation.wave_speeds(q_minus if side == 0 else q_plus,
                                                    w_minus if side == 0 else w_plus,
                                                    normal, params)
        slow = side_slow if side == 0 else min(slow, side_slow)
        fast = side_fast if side == 0 else max(fast, side_fast)
    return slow - frame_speed, fast - frame_speed


@njit(cache=True)
def both_fluxes(q_minus, w_minus, q_plus, w_plus, normal, params, scratch_minus,
                scratch_plus):
    """``F(q-).n`` into ``scratch_minus`` and ``F(q+).n`` into ``scratch_plus``, from
    one call site of the equation's flux: numba inlines a function's whole tree at
    every call site, and compile time grows with the sites (docs/performance.md,
    "What made the loops fast")."""
    for side in range(2):
        equation.flux(q_minus if side == 0 else q_plus, w_minus if side == 0 else w_plus,
                      normal, params, scratch_minus if side == 0 else scratch_plus)


@njit(cache=True)
def rusanov_flux(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params,
                 scratch_minus, scratch_plus, out):
    """Rusanov flux in the frame of the interface (paper eqs. 8-11).

    ``G.n = 1/2 (H(q-, w) + H(q+, w)).n - c/2 (q+ - q-)``, evaluated as
    ``1/2 (F(q-).n + F(q+).n - (w.n + c) q+ - (w.n - c) q-)``, with
    ``H(q, w).n = F(q).n - q (w.n)``, ``w.n = frame_speed`` the normal speed of the
    interface (the mean fluid velocity of the two states for Lagrangian particles,
    eq. 9) and ``c`` the largest |eigenvalue| of either state's moving-frame Jacobian
    along n: ``max |s - w.n|`` over both states' extreme wave speeds s.
    """
    slow, fast = frame_speeds(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params)
    # max |s - w.n| over the four speeds: with slow <= fast it is at the fastest or
    # at the slowest of them.
    speed = max(fast, -slow)
    both_fluxes(q_minus, w_minus, q_plus, w_plus, normal, params, scratch_minus, scratch_plus)
    for v in range(out.shape[0]):
        out[v] = 0.5 * (scratch_minus[v] + scratch_plus[v] - (frame_speed + speed) * q_plus[v]
                        - (frame_speed - speed) * q_minus[v])
    return speed


@njit(cache=True)
def hll_flux(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params,
             scratch_minus, scratch_plus, out):
    """HLL flux (Harten, Lax & van Leer 1983; Toro eq. 10.21) in the frame of the
    interface.

    With ``s- <= s+`` Davis's bounds relative to the interface (``frame_speeds``) and
    ``H(q).n = F(q).n - w q`` (``w = frame_speed``): ``G.n = H(q-).n`` if ``s- >= 0``,
    ``H(q+).n`` if ``s+ <= 0``, else
    ``(s+ H(q-).n - s- H(q+).n + s- s+ (q+ - q-)) / (s+ - s-)``: the laboratory HLL
    fan sampled on the ray ``x/t = w`` (docs/theory.md). Returns ``max(s+, -s-)``.
    """
    slow, fast = frame_speeds(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params)
    both_fluxes(q_minus, w_minus, q_plus, w_plus, normal, params, scratch_minus, scratch_plus)
    # G.n = a H(q-).n + b H(q+).n + c (q+ - q-) in each of the three cases.
    if slow >= 0.0:
        a, b, c = 1.0, 0.0, 0.0
    elif fast <= 0.0:
        a, b, c = 0.0, 1.0, 0.0
    else:
        a, b, c = fast / (fast - slow), -slow / (fast - slow), slow * fast / (fast - slow)
    for v in range(out.shape[0]):
        out[v] = (a * (scratch_minus[v] - frame_speed * q_minus[v])
                  + b * (scratch_plus[v] - frame_speed * q_plus[v]) + c * (q_plus[v] - q_minus[v]))
    return max(fast, -slow)


@njit(cache=True)
def hllc_flux(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params,
              scratch_minus, scratch_plus, out):
    """HLLC flux (Toro, Spruce & Speares 1994; Toro sec. 10.4) in the frame of the
    interface, for conserved variables ``(rho, rho v_1..d, E)``.

    Laboratory speeds ``S_L <= S_R`` (Davis, eq. 10.48), normal velocities ``u_K``,
    pressures ``p_K = Pi_K - rho_K u_K^2`` from the normal momentum flux
    ``Pi_K = (F(q_K).n)_m . n = rho_K u_K^2 + p_K`` (the layout's momentum flux; the
    core binds no ``pressure`` for a Riemann solver), the contact speed of Batten et
    al. (1997), Toro eq. (10.37),
    ``S* = (p_R - p_L + m_L u_L - m_R u_R) / (m_L - m_R)``, ``m_K = rho_K (S_K - u_K)``,
    and the star states of eq. (10.39) written as
    ``q*_K - q_K = b_K (rho_K, rho_K v_K + m_K n, E_K + p_K + m_K S*)``,
    ``b_K = (S* - u_K) / (S_K - S*)``, exactly zero when ``S* = u_K``. With
    ``w = frame_speed`` and ``H(q).n = F(q).n - w q``:
    ``G.n = H(q_L).n`` if ``w <= S_L``, ``H(q_L).n + (S_L - w)(q*_L - q_L)`` if
    ``S_L < w <= S*`` (eq. 10.38 less ``w q*_L``), the same with R if
    ``S* < w < S_R``, ``H(q_R).n`` if ``w >= S_R``: the HLLC fan sampled on the ray
    ``x/t = w``. Returns ``max(S_R - w, w - S_L)``.

    An equation of another layout is refused by ``HLLC.prepare``; should one reach the
    compiled code anyway (``nvar != d + 2``) the flux is NaN, which the admissibility
    check after the step reports, rather than a read past the state's end.
    """
    d = normal.shape[0]
    slow, fast = frame_speeds(q_minus, w_minus, q_plus, w_plus, normal, frame_speed, params)
    speed = max(fast, -slow)
    if q_minus.shape[0] != d + 2:
        for v in range(out.shape[0]):
            out[v] = math.nan
        return speed
    both_fluxes(q_minus, w_minus, q_plus, w_plus, normal, params, scratch_minus, scratch_plus)
    if slow >= 0.0:
        star_side(q_minus, scratch_minus, 0.0, 0.0, 0.0, 0.0, normal, frame_speed, out)
        return speed
    if fast <= 0.0:
        star_side(q_plus, scratch_plus, 0.0, 0.0, 0.0, 0.0, normal, frame_speed, out)
        return speed
    s_left, s_right = slow + frame_speed, fast + frame_speed
    u_left, pressure_left = normal_velocity_and_pressure(q_minus, scratch_minus, normal)
    u_right, pressure_right = normal_velocity_and_pressure(q_plus, scratch_plus, normal)
    m_left = q_minus[0] * (s_left - u_left)
    m_right = q_plus[0] * (s_right - u_right)
    contact = ((pressure_right - pressure_left + m_left * u_left - m_right * u_right)
               / (m_left - m_right))
    # (S_K - w) b_K: the jump across the outer wave K as the interface sees it.
    if frame_speed <= contact:
        star_side(q_minus, scratch_minus, slow * (contact - u_left) / (s_left - contact),
                  m_left, pressure_left, contact, normal, frame_speed, out)
    else:
        star_side(q_plus, scratch_plus, fast * (contact - u_right) / (s_right - contact),
                  m_right, pressure_right, contact, normal, frame_speed, out)
    return speed


@njit(cache=True)
def star_side(q, flux, jump, m, pressure, contact, normal, frame_speed, out):
    """``out = F(q).n - w q + jump (rho, rho v + m n, E + p + m S*)`` for one side's
    state ``q`` and its normal flux ``flux``: ``jump = (S_K - w) b_K`` in a star region
    of HLLC, 0 outside the fan (``hllc_flux``)."""
    d = normal.shape[0]
    out[0] = flux[0] - frame_speed * q[0] + jump * q[0]
    for a in range(d):
        out[1 + a] = flux[1 + a] - frame_speed * q[1 + a] + jump * (q[1 + a] + m * normal[a])
    out[d + 1] = flux[d + 1] - frame_speed * q[d + 1] + jump * (q[d + 1] + pressure + m * contact)


@njit(cache=True)
def normal_velocity_and_pressure(q, flux, normal):
    """``(u, p)`` of a state ``q = (rho, rho v, E)`` along the unit ``normal`` from its
    normal flux ``flux = F(q).n``, whose momentum part is ``rho v u + p n``."""
    momentum, momentum_flux = 0.0, 0.0
    for a in range(normal.shape[0]):
        momentum += q[1 + a] * normal[a]
        momentum_flux += flux[1 + a] * normal[a]
    u = momentum / q[0]
    return u, momentum_flux - momentum * u


class Rusanov(RiemannSolver):
    """Rusanov (local Lax-Friedrichs) flux in the moving frame, paper eqs. (8)-(11)."""

    name = "rusanov"
    numerical_flux = staticmethod(rusanov_flux)


class HLL(RiemannSolver):
    """HLL flux in the moving frame (Toro eq. 10.21, Davis wave speeds), any equation."""

    name = "hll"
    numerical_flux = staticmethod(hll_flux)


class HLLC(RiemannSolver):
    """HLLC flux in the moving frame (Toro sec. 10.4, Batten et al.'s contact speed):
    resolves contacts and shear; needs conserved variables (rho, rho v, E)."""

    name = "hllc"
    numerical_flux = staticmethod(hllc_flux)

    def prepare(self, equation) -> None:
        """Refuse (ConfigError) an equation whose conserved variables are not
        ``(rho, rho v_1..d, E)`` (``Equation.fluid_layout``)."""
        if equation.fluid_layout != FLUID_LAYOUT or equation.nvar != equation.dimension + 2:
            raise ConfigError(f"[riemann] hllc needs an equation whose conserved variables "
                              f"are (rho, rho v, E) (fluid_layout '{FLUID_LAYOUT}'); "
                              f"'{equation.name}' has fluid_layout {equation.fluid_layout!r} "
                              f"and {equation.nvar} variables in {equation.dimension}D")


@hookimpl
def register_riemann_solvers(register):
    register(Rusanov)
    register(HLL)
    register(HLLC)
