"""The weakly compressible vortex: the balanced velocity is a steady state of the Tait
equations, the printed one is not, and first-order V&BM keeps the steady state."""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError
from sphfv.equations.euler import Euler
from sphfv.equations.tait import Tait
from sphfv.plugins.cases.vortex import RADIUS, Vortex, angular_velocity, density

RHO0, RHO_M, R0, C0 = 1.0, 1.01, 0.1, 1.0


def radial_terms(velocity):
    """rho u_theta^2 / r and c0^2 drho/dr on r in (0, 1.6], drho/dr derived by hand."""
    r = np.linspace(RADIUS / 20000, RADIUS, 20000)
    s = 2.0 * r / R0
    pressure_gradient = C0 ** 2 * (RHO_M - RHO0) * (2.0 / R0) * s * np.exp(-s)
    u = r * angular_velocity(r, RHO0, RHO_M, R0, C0, velocity)
    return r, density(r, RHO0, RHO_M, R0) * u ** 2 / r, pressure_gradient


def test_hand_derived_density_gradient_matches_fourth_order_differences():
    r, _, pressure_gradient = radial_terms("balanced")
    h = 1e-4
    rho = [density(r + k * h, RHO0, RHO_M, R0) for k in (-2, -1, 1, 2)]
    difference = (rho[0] - 8 * rho[1] + 8 * rho[2] - rho[3]) / (12 * h)
    # Measured 2.7e-11 of the largest gradient (truncation and round-off of the stencil).
    error = np.max(np.abs(C0 ** 2 * difference - pressure_gradient))
    assert error < 1e-9 * pressure_gradient.max()


def test_balanced_velocity_is_in_radial_balance_to_round_off():
    _, centripetal, pressure_gradient = radial_terms("balanced")
    # Measured: 9.8e-16 pointwise relative, 7.5e-16 of the largest gradient.
    assert np.max(np.abs(centripetal / pressure_gradient - 1.0)) < 1e-13


def test_printed_velocity_leaves_up_to_71_percent_of_the_pressure_gradient_unbalanced():
    r, centripetal, pressure_gradient = radial_terms("printed")
    residual = np.abs(centripetal - pressure_gradient)
    # Measured 0.7077 of the largest gradient, at r = 0.72 r0; pointwise the unbalanced
    # fraction is 1 - exp(-2r/r0), close to 1 beyond a few r0.
    assert residual.max() / pressure_gradient.max() > 0.7
    assert r[np.argmax(residual)] == pytest.approx(0.72 * R0, abs=0.01 * R0)
    assert np.max(residual / pressure_gradient) > 0.99


def test_vortex_needs_the_tait_equation_and_rho_m_at_least_rho0():
    case = Vortex(Vortex.Parameters(), dx=0.2)
    with pytest.raises(ConfigError, match="needs the equation 'tait'"):
        case.particles(Euler(Euler.Parameters(), 2))
    with pytest.raises(ConfigError, match="must be >= rho0"):
        case.particles(Tait(Tait.Parameters(rho0=1.02), 2))


def test_first_order_vila_keeps_the_steady_vortex_over_a_short_run(tmp_path):
    dx = 0.08
    simulation = Simulation.from_config({"case": {"name": "vortex", "dx": dx},
                                         "integrator": {"t_end": 0.1},
                                         "output": {"directory": str(tmp_path)}})
    simulation.run()
    state = simulation.state
    assert state.time == pytest.approx(0.1)
    primitive = simulation.primitives()
    reference = simulation.case.reference(simulation.equation, state.time, state.positions)
    # 1257 particles, 4 RK3 steps: measured L1(rho) = 3.33e-5 (the vortex's density dip
    # is 0.01 deep and spans about two rings at this dx, so diffusion dominates) and
    # L1(vx) = 6.51e-4.
    assert np.mean(np.abs(primitive[:, 0] - reference["rho"])) < 3.5e-5
    assert np.mean(np.abs(primitive[:, 1] - reference["vx"])) < 6.8e-4
    assert np.hypot(*state.positions.T).max() < RADIUS + dx
    assert np.all(primitive[:, 0] > 0.0)
