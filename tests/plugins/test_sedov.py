"""The Sedov-Taylor similarity solution and the 'sedov' case: the profile holds the
released energy and the swept-up mass, solves the radial Euler equations and meets the
strong-shock jump conditions; the shock radius follows the similarity law; the cases'
initial states (2D and 3D) hold E plus the ambient energy, and their references are
radial."""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError
from sphfv.equations.euler import Euler
from sphfv.equations.tait import Tait
from sphfv.plugins.cases.sedov import HALF_WIDTH, Sedov, Sedov3D
from sphfv.plugins.reference.sedov import sample, shock_radius

GAMMA = 1.4
# Deliberately not 1, so that a misplaced factor of E or rho0 shows.
ENERGY, RHO0 = 2.5, 0.7
SURFACE = {1: 2.0, 2: 2.0 * np.pi, 3: 4.0 * np.pi}
# The profile is smooth on [0, R]: 64 Gauss-Legendre nodes integrate it to about 1e-12
# (measured; 48 and 400 nodes give the same).
NODES, WEIGHTS = np.polynomial.legendre.leggauss(64)


def integral_over_ball(integrand, radius, d):
    """sigma_d * integral_0^radius integrand(r) r^(d-1) dr."""
    r = 0.5 * radius * (NODES + 1.0)
    return SURFACE[d] * 0.5 * radius * np.sum(WEIGHTS * integrand(r) * r ** (d - 1))


def shock_speed(t, d):
    """dR/dt by a central difference: for R ~ t^delta its relative truncation error is
    (1 - delta)(2 - delta) (h/t)^2 / 6, below 2e-11 for h = 1e-5 t, as is the round-off."""
    h = 1e-5 * t
    return (shock_radius(t + h, ENERGY, RHO0, GAMMA, d)
            - shock_radius(t - h, ENERGY, RHO0, GAMMA, d)) / (2.0 * h)


@pytest.mark.parametrize("gamma", [GAMMA, 5.0 / 3.0])
@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("t", [0.3, 2.0])
def test_similarity_profile_holds_the_released_energy(d, t, gamma):
    def energy_density(r):
        rho, u, p = sample(r, t, ENERGY, RHO0, gamma, d)
        return 0.5 * rho * u**2 + p / (gamma - 1.0)

    radius = shock_radius(t, ENERGY, RHO0, gamma, d)
    # Measured: relative error at most 1.3e-12 for every gamma, d and t.
    assert integral_over_ball(energy_density, radius, d) == pytest.approx(ENERGY, rel=1e-6)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_similarity_profile_holds_the_swept_up_mass(d):
    t = 0.8
    radius = shock_radius(t, ENERGY, RHO0, GAMMA, d)
    mass = integral_over_ball(lambda r: sample(r, t, ENERGY, RHO0, GAMMA, d)[0], radius, d)
    assert mass == pytest.approx(RHO0 * SURFACE[d] * radius**d / d, rel=1e-6)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_shock_radius_grows_like_t_to_the_2_over_d_plus_2(d):
    times = np.geomspace(1e-3, 1e2, 6)
    radii = np.array([shock_radius(t, ENERGY, RHO0, GAMMA, d) for t in times])
    slope = np.polyfit(np.log(times), np.log(radii), 1)[0]
    assert slope == pytest.approx(2.0 / (d + 2), abs=1e-12)
    # At a fixed time R scales as (E / rho0)^(1/(d+2)).
    ratio = shock_radius(1.0, 16.0 * ENERGY, RHO0, GAMMA, d) / shock_radius(
        1.0, ENERGY, 0.5 * RHO0, GAMMA, d)
    assert ratio == pytest.approx(8.0 ** (1.0 / (d + 2)), rel=1e-12)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_post_shock_state_satisfies_strong_shock_rankine_hugoniot(d):
    t = 0.4
    radius = shock_radius(t, ENERGY, RHO0, GAMMA, d)
    speed = shock_speed(t, d)
    r = radius * np.array([1.0 - 1e-12, 1.0, 1.0 + 1e-12])
    rho, u, p = sample(r, t, ENERGY, RHO0, GAMMA, d)
    np.testing.assert_allclose(rho[:2], RHO0 * (GAMMA + 1.0) / (GAMMA - 1.0), rtol=1e-8)
    np.testing.assert_allclose(u[:2], 2.0 / (GAMMA + 1.0) * speed, rtol=1e-8)
    np.testing.assert_allclose(p[:2], 2.0 / (GAMMA + 1.0) * RHO0 * speed**2, rtol=1e-8)
    # Ahead of the shock: the ambient gas, at rest and without pressure.
    assert (rho[2], u[2], p[2]) == (RHO0, 0.0, 0.0)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_profile_solves_the_radial_euler_equations(d):
    # The volume form of radial.py's equations: (r^n U)_t + (r^n F)_r = (0, n r^(n-1) p, 0),
    # n = d - 1, by central differences of step h inside the shocked region.
    t, h, n = 1.0, 1e-5, d - 1
    radius = shock_radius(t, ENERGY, RHO0, GAMMA, d)
    r = radius * np.linspace(0.05, 0.95, 19)

    def volume_terms(r, t):
        rho, u, p = sample(r, t, ENERGY, RHO0, GAMMA, d)
        total = 0.5 * rho * u**2 + p / (GAMMA - 1.0)
        density = np.array([rho, rho * u, total]) * r**n
        flux = np.array([rho * u, rho * u**2 + p, u * (total + p)]) * r**n
        return density, flux, p

    time_derivative = (volume_terms(r, t + h)[0] - volume_terms(r, t - h)[0]) / (2.0 * h)
    space_derivative = (volume_terms(r + h, t)[1] - volume_terms(r - h, t)[1]) / (2.0 * h)
    source = np.zeros_like(time_derivative)
    source[1] = n * r ** (n - 1) * volume_terms(r, t)[2]
    residual = time_derivative + space_derivative - source
    scale = np.max(np.abs(time_derivative), axis=1, keepdims=True)
    # Measured: below 5e-9 of each equation's largest term (the differences' truncation).
    assert np.max(np.abs(residual) / scale) < 1e-6


@pytest.mark.parametrize("name,dimension,dx", [("sedov", 2, 0.05), ("sedov-3d", 3, 0.15)])
def test_sedov_case_initial_state_holds_e_plus_the_ambient_energy(name, dimension, dx):
    energy, p_ambient = 2.0, 3e-6
    simulation = Simulation.from_config(
        {"case": {"name": name, "dx": dx, "energy": energy, "ambient_pressure": p_ambient,
                  "deposit_spacings": 3.0},
         "integrator": {"t_end": 0.0}})
    state = simulation.state
    assert state.dimension == dimension
    volume = (2.0 * HALF_WIDTH) ** dimension
    assert state.volumes.sum() == pytest.approx(volume, rel=1e-14)
    assert state.conserved[:, -1] @ state.volumes == pytest.approx(
        energy + p_ambient * volume / (GAMMA - 1.0), rel=1e-13)
    # The energy sits within r0 = 3 spacings; outside it is the ambient gas at rest.
    heated = simulation.primitives()[:, -1] > p_ambient
    assert np.linalg.norm(state.positions[heated], axis=1).max() < 3.0 * dx
    np.testing.assert_array_equal(state.conserved[:, 1:1 + dimension], 0.0)
    assert state.conserved[:, 0] @ state.volumes == pytest.approx(volume, rel=1e-14)


@pytest.mark.parametrize("case_class,dimension", [(Sedov, 2), (Sedov3D, 3)])
def test_sedov_case_reference_is_radial_and_ambient_ahead_of_the_shock(case_class, dimension):
    case = case_class(case_class.Parameters(), dx=0.05)
    equation = Euler(Euler.Parameters(gamma=GAMMA), dimension)
    t = 0.7
    radius = shock_radius(t, 1.0, 1.0, GAMMA, dimension)
    r = radius * np.array([0.0, 0.3, 0.9, 1.01])
    direction = np.array([0.6, -0.48, 0.64][:dimension])
    direction /= np.linalg.norm(direction)
    positions = r[:, None] * direction
    reference = case.reference(equation, t, positions)
    rho, u, p = sample(r, t, 1.0, 1.0, GAMMA, dimension)
    np.testing.assert_allclose(reference["rho"], rho, rtol=1e-14)
    np.testing.assert_allclose(reference["p"], p, rtol=1e-14)
    for a, name in enumerate(["vx", "vy", "vz"][:dimension]):
        np.testing.assert_allclose(reference[name], u * direction[a], rtol=1e-14)
    assert reference["rho"][-1] == 1.0 and reference["p"][-1] == 0.0


def test_sedov_case_needs_the_euler_equation():
    case = Sedov(Sedov.Parameters(), dx=0.2)
    with pytest.raises(ConfigError, match="needs the equation 'euler'"):
        case.particles(Tait(Tait.Parameters(), 2))
