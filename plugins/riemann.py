"""Riemann solvers for the pair fluxes of the Vila scheme."""

from __future__ import annotations

from numba import njit

from ..core.hookspecs import hookimpl
from ..core.interfaces import RiemannSolver

equation = None  # bound per specialisation (sphfv.core.specialise)


@njit(cache=True)
def rusanov_flux(q_minus, w_minus, q_plus, w_plus, normal, params, scratch_minus,
                 scratch_plus, out):
    """Rusanov flux in the frame of the interface (paper eqs. 8-11).

    ``G.n = 1/2 (H(q-, v_bar) + H(q+, v_bar)).n - c/2 (q+ - q-)``, evaluated as
    ``1/2 (F(q-).n + F(q+).n - (v_bar.n + c) q+ - (v_bar.n - c) q-)``, with
    ``H(q, v).n = F(q).n - q (v.n)``, ``v_bar = (v(q-) + v(q+))/2`` and ``c`` the largest
    |eigenvalue| of either state's moving-frame Jacobian along n:
    ``max |s - v_bar.n|`` over both states' extreme wave speeds s.
    """
    d = normal.shape[0]
    equation.velocity(q_minus, w_minus, params, scratch_minus)
    equation.velocity(q_plus, w_plus, params, scratch_plus)
    vn = 0.0
    for a in range(d):
        vn += 0.5 * (scratch_minus[a] + scratch_plus[a]) * normal[a]
    slow_minus, fast_minus = equation.wave_speeds(q_minus, w_minus, normal, params)
    slow_plus, fast_plus = equation.wave_speeds(q_plus, w_plus, normal, params)
    # max |s - v_bar.n| over the four speeds: with slow <= fast it is at the fastest or
    # at the slowest of them.
    speed = max(max(fast_minus, fast_plus) - vn, vn - min(slow_minus, slow_plus))
    equation.flux(q_minus, w_minus, normal, params, scratch_minus)
    equation.flux(q_plus, w_plus, normal, params, scratch_plus)
    for v in range(out.shape[0]):
        out[v] = 0.5 * (scratch_minus[v] + scratch_plus[v] - (vn + speed) * q_plus[v]
                        - (vn - speed) * q_minus[v])
    return vn, speed


class Rusanov(RiemannSolver):
    """Rusanov (local Lax-Friedrichs) flux in the moving frame, paper eqs. (8)-(11)."""

    name = "rusanov"
    numerical_flux = staticmethod(rusanov_flux)


@hookimpl
def register_riemann_solvers(register):
    register(Rusanov)
