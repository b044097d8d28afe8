"""Smoothing kernels."""

from __future__ import annotations

import math

from numba import njit

from ..core.hookspecs import hookimpl
from ..core.interfaces import Kernel


@njit(cache=True)
def cubic_spline_shape(q):
    """f(q) of the cubic B-spline (Monaghan 2005; paper eq. 5 as corrected in NOTES.md)."""
    if q < 1.0:
        return 2.0 / 3.0 - q * q + 0.5 * q * q * q
    if q < 2.0:
        t = 2.0 - q
        return t * t * t / 6.0
    return 0.0


@njit(cache=True)
def cubic_spline_shape_derivative(q):
    """f'(q) of the cubic B-spline; non-positive."""
    if q < 1.0:
        return -2.0 * q + 1.5 * q * q
    if q < 2.0:
        t = 2.0 - q
        return -0.5 * t * t
    return 0.0


class CubicSpline(Kernel):
    """Cubic B-spline, support 2h: W = kappa_d/h^d {2/3 - q^2 + q^3/2; (2-q)^3/6; 0}."""

    name = "cubic-spline"
    support = 2.0
    shape = staticmethod(cubic_spline_shape)
    shape_derivative = staticmethod(cubic_spline_shape_derivative)

    def normalisation(self, dimension: int) -> float:
        return {1: 1.0, 2: 15.0 / (7.0 * math.pi), 3: 3.0 / (2.0 * math.pi)}[dimension]


@hookimpl
def register_kernels(register):
    register(CubicSpline)
