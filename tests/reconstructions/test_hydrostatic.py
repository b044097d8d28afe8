"""The hydrostatic reconstruction (reconstructions/first_order.py, ``hydrostatic``).

Each particle's state moved to its pair midpoints in hydrostatic balance: on the exact
Tait column at rest (case hydrostatic-tank) the two states of every pair, and of every
particle and its mirror image beyond a wall, meet, so no mass moves at all, where the
piecewise-constant states diffuse it; between walls with gravity along a periodic axis
a run does not depend on where the lattice stands along that axis (the images across
the periodic seam move along their wall's axis only); it needs gravity and is refused
with one line without it.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError
from sphfv.core.testing import perturbed_lattice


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


def channel_run(tmp_path, shift):
    """Tait between walls at y = 0 and 1, periodic in x, gravity with a component along
    x, a state that depends on y only; the lattice moved by ``shift`` along x (mod 1).
    The final state in the order of the start's particles."""
    positions, volumes = perturbed_lattice(10, 2, np.random.default_rng(0), amplitude=0.0,
                                           volume_spread=0.0)
    positions[:, 0] = (positions[:, 0] + shift) % 1.0
    config = {"equation": {"name": "tait", "c0": 10.0, "gravity": [0.5, -1.0]},
              "reconstruction": {"name": "hydrostatic"},
              "integrator": {"name": "rk3", "t_end": 1.0, "max_steps": 10},
              "domain": {"lower": [0.0, 0.0], "upper": [1.0, 1.0], "periodic": [True, False],
                         "faces": {"y_lower": "wall", "y_upper": "wall"}},
              "output": {"directory": str(tmp_path / f"{shift}"), "every": 0,
                         "progress": False}}
    simulation = Simulation.from_particles(
        config, positions, volumes,
        {"rho": 1.0 + 0.01 * (1.0 - positions[:, 1]), "vx": 0.0, "vy": 0.0})
    state = simulation.run()
    order = np.argsort(state.ids)
    return state.positions[order], state.conserved[order]


def test_wall_images_across_the_periodic_seam_move_only_along_their_mirrored_axis(tmp_path):
    # An image of a wall's corner region is a periodic copy mirrored in the wall: its
    # state is its source's moved to it in hydrostatic balance along y only. Moved by its
    # whole displacement, the periodic shift included, its density was off by
    # exp(g_x L / c0^2) = 1.005, at particles that a shift of the lattice along x changes.
    positions, conserved = channel_run(tmp_path, 0.0)
    shifted_positions, shifted_conserved = channel_run(tmp_path, 0.5)
    # The x offset less half a period, wrapped into [-1/2, 1/2).
    offset = (shifted_positions[:, 0] - positions[:, 0]) % 1.0 - 0.5
    assert np.abs(offset).max() < 1e-12
    assert np.abs(shifted_positions[:, 1] - positions[:, 1]).max() < 1e-12
    assert np.abs(shifted_conserved - conserved).max() < 1e-12 * np.abs(conserved).max()
    # The x component of gravity has moved the liquid.
    assert conserved[:, 1].min() > 0.0
