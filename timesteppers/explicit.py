"""Explicit one-step methods in Shu–Osher form on X = (r, V, V q)."""

from __future__ import annotations

from ..core.hookspecs import hookimpl
from ..core.interfaces import TimeIntegrator
from ..core.state import combine


class ForwardEuler(TimeIntegrator):
    """Forward Euler: X^{n+1} = X^n + dt L(X^n)."""

    name = "euler"

    def step(self, state, scheme, choose_dt):
        rate = scheme.rhs(state)
        dt = choose_dt(state, rate.signal_speed)
        new = combine(0.0, state, 1.0, state, dt, rate)
        scheme.update_volumes(new)
        new.time, new.step = state.time + dt, state.step + 1
        return new, dt


class TVDRungeKutta3(TimeIntegrator):
    """Third-order TVD Runge–Kutta (Shu & Osher 1988); the neighbour search and the
    reconstruction are redone in every stage, as in the paper's RK-WENO-SPH.

    X1 = X + dt L(X);  X2 = 3/4 X + 1/4 (X1 + dt L(X1));  X^{n+1} = 1/3 X + 2/3 (X2 + dt L(X2)).
    """

    name = "rk3"
    evaluations = 3

    def step(self, state, scheme, choose_dt):
        rate = scheme.rhs(state)
        dt = choose_dt(state, rate.signal_speed)
        first = combine(0.0, state, 1.0, state, dt, rate)
        scheme.update_volumes(first)
        second = combine(0.75, state, 0.25, first, dt, scheme.rhs(first))
        scheme.update_volumes(second)
        new = combine(1.0 / 3.0, state, 2.0 / 3.0, second, dt, scheme.rhs(second))
        scheme.update_volumes(new)
        new.time, new.step = state.time + dt, state.step + 1
        return new, dt


@hookimpl
def register_time_integrators(register):
    register(ForwardEuler)
    register(TVDRungeKutta3)
