"""The laminar viscous stress of the Vila scheme (``[scheme] viscosity``,
``viscous_flux`` in plugins/schemes/vila_interactions.py).

A shear wave ``v_x = U sin(2 pi y)`` in a periodic box decays as ``exp(-nu (2 pi)^2 t)``
under the viscous stress; the scheme's own (Riemann) dissipation decays it too, so the
viscous rate is the ratio of a viscous run to an inviscid one with the same steps. The
pair terms are antisymmetric: mass, momentum and total energy stay to round-off.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError
from sphfv.core.testing import perturbed_lattice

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


def test_viscosity_of_a_non_fluid_equation_is_refused_with_one_line(tmp_path):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config({"case": {"name": "orszag-tang"},
                                "scheme": {"name": "vila", "viscosity": 0.01},
                                "output": {"directory": str(tmp_path)}})
    message = str(error.value)
    assert "\n" not in message
    assert "[scheme] viscosity = 0.01 needs a fluid equation" in message
