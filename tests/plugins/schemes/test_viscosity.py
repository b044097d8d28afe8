"""The laminar viscous stress of the Vila scheme (``[scheme] viscosity``,
``viscous_flux`` in plugins/schemes/vila_interactions.py).

A shear wave ``v_x = U sin(2 pi y)`` in a periodic box decays as ``exp(-nu (2 pi)^2 t)``
under the viscous stress; the scheme's own (Riemann) dissipation decays it too, so the
viscous rate is the ratio of a viscous run to an inviscid one with the same steps. The
pair terms are antisymmetric: mass, momentum and total energy stay to round-off.

No-slip walls (``[domain] faces = "no-slip"``): the start-up of plane Poiseuille flow,
a channel between two no-slip walls driven from rest by a body force along it, against
its exact Fourier series; slip walls instead let the whole channel accelerate freely.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError
from sphfv.core.testing import perturbed_lattice
from sphfv.plugins.reference.poiseuille import channel_lattice, start_up

KINEMATIC = 0.005  # nu = mu / rho with rho = 1
AMPLITUDE = 0.1


def shear_wave(tmp_path, count, viscosity):
    """The wave's amplitude at t = 1 over its start's, and the largest change of the
    totals of the conserved variables."""
    positions, volumes = perturbed_lattice(count, 2, np.random.default_rng(1),
                                           amplitude=0.0, volume_spread=0.0)
    config = {"equation": {"name": "euler"}, "riemann": {"name": "hllc"},
              "scheme": {"motion": "eulerian", "viscosity": viscosity},
              "reconstruction": {"name": "first-order"},
              "integrator": {"name": "rk3", "t_end": 1.0},
              "domain": {"lower": [0.0, 0.0], "upper": [1.0, 1.0], "periodic": True},
              "output": {"directory": str(tmp_path / f"{count}-{viscosity}"), "every": 0,
                         "progress": False}}
    wave = np.sin(2 * np.pi * positions[:, 1])
    simulation = Simulation.from_particles(config, positions, volumes,
                                           {"rho": 1.0, "vx": AMPLITUDE * wave, "vy": 0.0,
                                            "p": 1.0})
    before = simulation.state.volumes @ simulation.state.conserved
    state = simulation.run()
    velocity = state.conserved[:, 1] / state.conserved[:, 0]
    # The run keeps the particles in the order of its cells, not the start's.
    wave = np.sin(2 * np.pi * state.positions[:, 1])
    change = np.abs(state.volumes @ state.conserved - before).max()
    return (velocity @ wave) / (wave @ wave) / AMPLITUDE, change


def test_a_shear_wave_decays_at_the_viscous_rate_as_the_spacing_falls(tmp_path):
    exact = np.exp(-KINEMATIC * (2 * np.pi) ** 2)
    errors = []
    for count in (16, 32):
        viscous, change = shear_wave(tmp_path, count, KINEMATIC)
        inviscid, _ = shear_wave(tmp_path, count, 0.0)
        errors.append(abs(viscous / inviscid / exact - 1.0))
        assert change < 1e-13
    # Measured (first order, HLLC): 1.1 % at 16^2, 0.36 % at 32^2.
    assert errors[1] < 0.005
    assert errors[1] < 0.5 * errors[0]


def pair_rate(tmp_path, pair_flux, viscosity, primitives):
    """d(V q)/dt (N, nvar) at one state of a 1D periodic gas of 32 particles (MLS-WENO
    M = 2, HLLC), ``primitives`` a function of the positions (N,)."""
    count = 32
    positions = ((np.arange(count) + 0.5) / count)[:, None]
    config = {"equation": {"name": "euler"}, "riemann": {"name": "hllc"},
              "scheme": {"viscosity": viscosity, "pair_flux": pair_flux},
              "reconstruction": {"name": "mls-weno", "order": 2},
              "integrator": {"name": "rk3", "t_end": 1.0},
              "domain": {"lower": [0.0], "upper": [1.0], "periodic": True},
              "output": {"directory": str(tmp_path / f"{pair_flux}-{viscosity}")}}
    simulation = Simulation.from_particles(config, positions, np.full(count, 1.0 / count),
                                           primitives(positions[:, 0]))
    return simulation.scheme.rhs(simulation.state).extensive


def smooth_gas(x):
    return {"rho": 1.0 + 0.1 * np.sin(2 * np.pi * x), "vx": 0.2 * np.cos(2 * np.pi * x),
            "p": 1.0}


def viscous_rate(tmp_path, pair_flux):
    """The rate with viscosity 0.02 less the rate with 0.01 of the smooth gas: the stress
    of viscosity 0.01, since the rate is affine in the viscosity, with one compiled pair
    loop per pair flux instead of two (compilation is most of the test's time)."""
    return (pair_rate(tmp_path, pair_flux, 0.02, smooth_gas)
            - pair_rate(tmp_path, pair_flux, 0.01, smooth_gas))


def test_the_viscous_stress_adds_the_same_to_either_pair_flux(tmp_path):
    # The stress is taken between the particles' own states; the third-order pair flux's
    # second difference between the midpoint states must not see them (it read them,
    # and so vanished, while the stress was computed before it).
    third, midpoint = viscous_rate(tmp_path, "third-order"), viscous_rate(tmp_path, "midpoint")
    assert np.abs(midpoint).max() > 1e-3
    np.testing.assert_allclose(third, midpoint, rtol=0.0, atol=1e-13)


def test_across_a_compressive_step_the_third_order_flux_moves_what_the_midpoint_flux_does(
        tmp_path):
    # The third-order flux's correction is a second difference, off where the data are
    # not smooth (docs/theory.md, "pair_flux"). Without that switch its frame terms,
    # -(q_i - q_j)(w_i - w_j) / 12, moved mass across a step between particles that both
    # move with the gas: the two rates were 0.0195 apart at the step (measured with the
    # pair loop of bf472c7). In this file for its compiled loops: the viscous test's.
    def step(x):
        left = (x > 0.25) & (x < 0.75)
        return {"rho": np.where(left, 1.0, 0.25), "vx": np.where(left, 0.5, 0.0), "p": 1.0}

    third = pair_rate(tmp_path, "third-order", 0.01, step)
    midpoint = pair_rate(tmp_path, "midpoint", 0.01, step)
    assert np.abs(midpoint[:, 0]).max() > 0.05
    np.testing.assert_allclose(third, midpoint, rtol=0.0,
                               atol=1e-12 * np.abs(midpoint).max())


CHANNEL_VISCOSITY = 0.1  # nu, with rho = 1
CHANNEL_FORCE = 0.8  # g along x; the steady centre-line speed g H^2 / (8 nu) is 1
CHANNEL_TIME = 0.5


def channel(tmp_path, rows, walls, integrator="rk3", run=True):
    """The channel at t = 0.5 from rest: positions and velocities (or, with
    ``run=False``, the simulation at rest). Euler with HLLC (its shear needs no Riemann
    dissipation along the rows) and a low sound speed (c = 1.7, Mach 0.2 at the centre
    line): the acoustic dissipation of the diagonal pairs' first-order Riemann problems
    grows with it."""
    positions, volumes, length = channel_lattice(rows)
    config = {"equation": {"name": "euler", "gravity": [CHANNEL_FORCE, 0.0]},
              "riemann": {"name": "hllc"},
              "scheme": {"viscosity": CHANNEL_VISCOSITY},
              "reconstruction": {"name": "first-order"},
              "integrator": {"name": integrator, "t_end": CHANNEL_TIME},
              "domain": {"lower": [0.0, 0.0], "upper": [length, 1.0],
                         "periodic": [True, False],
                         "faces": {"y_lower": walls, "y_upper": walls}},
              "output": {"directory": str(tmp_path / f"{rows}-{walls}"), "every": 0,
                         "progress": False}}
    simulation = Simulation.from_particles(config, positions, volumes,
                                           {"rho": 1.0, "vx": 0.0, "vy": 0.0, "p": 2.0})
    if not run:
        return simulation
    state = simulation.run()
    return state.positions, state.conserved[:, 1:3] / state.conserved[:, :1]


def test_no_slip_walls_give_the_start_up_of_poiseuille_flow_as_the_spacing_falls(tmp_path):
    errors = []
    for rows in (16, 32):
        positions, velocity = channel(tmp_path, rows, "no-slip")
        exact = start_up(positions[:, 1], CHANNEL_TIME, CHANNEL_FORCE, CHANNEL_VISCOSITY)
        errors.append(np.abs(velocity[:, 0] - exact).mean() / np.abs(exact).mean())
    # Measured: 4.7 % at 16 rows, 2.7 % at 32, most of it in the rows within a kernel
    # radius of the walls (docs/theory.md, "No-slip walls").
    assert errors[1] < 0.035
    assert errors[1] < 0.7 * errors[0]


def test_slip_walls_exert_no_friction_on_the_channel(tmp_path):
    _, velocity = channel(tmp_path, 16, "wall")
    assert np.abs(velocity[:, 0] - CHANNEL_FORCE * CHANNEL_TIME).max() < 1e-12
    assert np.abs(velocity[:, 1]).max() < 1e-12


def test_aders_step_keeps_within_the_viscous_diffusion_limit(tmp_path):
    # ADER chooses its step before any pair flux (Scheme.step_speeds); in the channel
    # the viscous speed 4 nu / r = 6.4 exceeds the sound speed 1.7, so both integrators'
    # first steps are the diffusion limit's. Without it ADER's step was 3.7 times
    # longer, and the channel blew up at 64 rows.
    ader, rk3 = (first_step(tmp_path, integrator) for integrator in ("ader", "rk3"))
    assert abs(ader / rk3 - 1.0) < 1e-12


class Chosen(Exception):
    """Carries the step an integrator chose, before it takes it."""


def first_step(tmp_path, integrator):
    """The first step the integrator chooses in the 16-row no-slip channel. It stops the
    step there: compiling ADER's predictor and update is most of a run's time here, and
    they are not what is tested."""
    simulation = channel(tmp_path, 16, "no-slip", integrator, run=False)

    def choose(state, speed):
        raise Chosen(simulation._choose_dt(state, speed))

    with pytest.raises(Chosen) as chosen:
        simulation.integrator.step(simulation.state, simulation.scheme, choose)
    return chosen.value.args[0]


@pytest.mark.parametrize("case, scheme, expected", [
    ("martin-moyce", {"name": "vila"}, "a no-slip wall acts through the viscous stress"),
    ("martin-moyce", {"name": "standard-sph"},
     "no-slip walls need a scheme with a viscous stress"),
    ("sod", {"name": "vila", "viscosity": 0.01}, "a no-slip wall in 1D has no tangential")])
def test_no_slip_walls_that_cannot_act_are_refused_with_one_line(tmp_path, case, scheme,
                                                                 expected):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config({"case": {"name": case, "dx": 0.1}, "scheme": scheme,
                                "domain": {"faces": {"x_lower": "no-slip"}},
                                "output": {"directory": str(tmp_path)}})
    message = str(error.value)
    assert "\n" not in message
    assert expected in message


def test_viscosity_of_a_non_fluid_equation_is_refused_with_one_line(tmp_path):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config({"case": {"name": "orszag-tang"},
                                "scheme": {"name": "vila", "viscosity": 0.01},
                                "output": {"directory": str(tmp_path)}})
    message = str(error.value)
    assert "\n" not in message
    assert "[scheme] viscosity = 0.01 needs a fluid equation" in message
