"""The Tait equation: the shared plugin checks, and its signal speeds v.n -/+ c0."""

import numpy as np
import pytest

from sphfv.core.testing import check_equation
from sphfv.equations.tait import Tait


@pytest.mark.parametrize("dimension", [1, 2, 3])
def test_tait_passes_plugin_checks_with_non_default_parameters(dimension):
    check_equation(Tait(Tait.Parameters(c0=2.5, rho0=0.8), dimension))


@pytest.mark.parametrize("dimension", [1, 2, 3])
def test_wave_speeds_are_normal_velocity_minus_plus_c0_and_match_flux_jacobian(dimension):
    equation = Tait(Tait.Parameters(c0=2.5, rho0=0.8), dimension)
    params = equation.params
    rng = np.random.default_rng(1)
    for w in equation.sample_primitives(rng, 10):
        q = np.empty(equation.nvar)
        equation.prim2cons(w, params, q)
        normal = rng.normal(size=dimension)
        normal /= np.linalg.norm(normal)
        slow, fast = equation.wave_speeds(q, w, normal, params)
        vn = float(w[1:] @ normal)
        assert (slow, fast) == pytest.approx((vn - 2.5, vn + 2.5), rel=1e-14, abs=1e-14)
        # The linearisation: the flux Jacobian along n has eigenvalues v.n -/+ c0 and
        # v.n (shear, d - 1 times). Central differences with step 1e-6 are accurate to
        # about 1e-9 here (step^2 truncation, round-off / step).
        jacobian = np.empty((equation.nvar, equation.nvar))
        step = 1e-6
        for k in range(equation.nvar):
            columns = []
            for sign in (1.0, -1.0):
                qk = q.copy()
                qk[k] += sign * step
                wk = np.empty(equation.nprim)
                equation.cons2prim(qk, params, wk)
                out = np.empty(equation.nvar)
                equation.flux(qk, wk, normal, params, out)
                columns.append(out)
            jacobian[:, k] = (columns[0] - columns[1]) / (2 * step)
        eigenvalues = np.sort(np.linalg.eigvals(jacobian).real)
        expected = np.sort([vn - 2.5, vn + 2.5] + [vn] * (dimension - 1))
        assert eigenvalues == pytest.approx(expected, abs=1e-7)


def test_flux_has_no_pressure_at_reference_density_at_rest():
    equation = Tait(Tait.Parameters(c0=3.0, rho0=1.2), 2)
    w = np.array([1.2, 0.0, 0.0])
    q, out = np.empty(3), np.empty(3)
    equation.prim2cons(w, equation.params, q)
    equation.flux(q, w, np.array([0.6, 0.8]), equation.params, out)
    assert np.all(out == 0.0)
