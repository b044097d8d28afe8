"""The cubic B-spline integrates to one in 1, 2 and 3 dimensions."""

import math

import pytest
from scipy.integrate import quad

from sphfv.plugins.kernels import CubicSpline

SURFACE = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}


@pytest.mark.parametrize("dimension", [1, 2, 3])
def test_cubic_spline_integrates_to_one(dimension):
    kernel = CubicSpline()
    kappa = kernel.normalisation(dimension)
    pieces = [quad(lambda q: kernel.shape(q) * q ** (dimension - 1), a, b, epsabs=1e-14)[0]
              for a, b in ((0, 1), (1, 2))]
    assert abs(kappa * SURFACE[dimension] * sum(pieces) - 1.0) < 1e-6


def test_cubic_spline_derivative_matches_shape():
    kernel = CubicSpline()
    for q in [0.1, 0.7, 1.0, 1.3, 1.9]:
        step = 1e-6
        numeric = (kernel.shape(q + step) - kernel.shape(q - step)) / (2 * step)
        assert abs(kernel.shape_derivative(q) - numeric) < 1e-8
    assert kernel.shape(2.0) == 0.0 and kernel.shape_derivative(2.5) == 0.0
