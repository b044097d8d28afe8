"""The hydrostatic reconstruction (reconstructions/first_order.py, ``hydrostatic``).

Each particle's state moved to its pair midpoints in hydrostatic balance: on the exact
Tait column at rest (case hydrostatic-tank) the two states of every pair, and of every
particle and its mirror image beyond a wall, meet, so no mass moves at all, where the
piecewise-constant states diffuse it; it needs gravity and is refused with one line
without it.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError


def tank(tmp_path, reconstruction, form):
    return Simulation.from_config({
        "case": {"name": "hydrostatic-tank", "dx": 0.1},
        "scheme": {"name": "vila", "form": form},
        "reconstruction": {"name": reconstruction},
        "output": {"directory": str(tmp_path), "every": 0, "progress": False}})


@pytest.mark.parametrize("form", ["consistent", "conservative"])
def test_no_mass_moves_in_the_tait_column_at_rest_with_hydrostatic_states(tmp_path, form):
    simulation = tank(tmp_path / "hydrostatic", "hydrostatic", form)
    state = simulation.state
    rate = simulation.scheme.rhs(state)
    # The mass flux of a sound wave of the particles' mass across a spacing: V rho c0 / dx.
    scale = np.abs(state.volumes * state.conserved[:, 0]).max() * 10.0 / 0.1
    assert np.abs(rate.extensive[:, 0]).max() < 1e-13 * scale
    # Piecewise-constant states differ across each pair by the column's density step,
    # which the Riemann solver's dissipation turns into mass fluxes.
    constant = tank(tmp_path / "constant", "first-order", form)
    mass_rate = np.abs(constant.scheme.rhs(constant.state).extensive[:, 0]).max()
    assert mass_rate > 1e-6 * scale


def test_the_hydrostatic_reconstruction_without_gravity_is_refused_with_one_line(tmp_path):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config({"case": {"name": "sod"},
                                "reconstruction": {"name": "hydrostatic"},
                                "output": {"directory": str(tmp_path)}})
    message = str(error.value)
    assert "\n" not in message
    assert "[reconstruction] name = 'hydrostatic' needs an equation with gravity" in message
