"""Wall images that continue the liquid in hydrostatic balance (``[scheme] wall_images =
"hydrostatic"``, plugins/schemes/vila.py and ``continue_image`` in vila_interactions.py).

On the exact Tait column at rest (case hydrostatic-tank) the MLS-WENO polynomials fitted
across a wall to the continued liquid, and every image's midpoint state moved from the
reflected point to its own, meet the particles' states at every pair midpoint: no mass
moves beyond the fits' error, where mirrored images put a kink in the density at the
wall. The same holds for the ADER predictor's states, which the pair loop moves alike.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError


def tank(tmp_path, wall_images, integrator="rk3"):
    return Simulation.from_config({
        "case": {"name": "hydrostatic-tank", "dx": 0.1},
        "scheme": {"name": "vila", "form": "free-surface", "wall_images": wall_images},
        "reconstruction": {"name": "mls-weno", "order": 2},
        "integrator": {"name": integrator, "max_steps": 1},
        "output": {"directory": str(tmp_path), "every": 0, "progress": False}})


def mass_rate(simulation):
    """The largest mass rate over the mass flux of a sound wave of a particle's mass
    across a spacing, V rho c0 / dx."""
    state = simulation.state
    scale = np.abs(state.volumes * state.conserved[:, 0]).max() * 10.0 / 0.1
    return np.abs(simulation.scheme.rhs(state).extensive[:, 0]).max() / scale


def test_mls_weno_states_meet_across_walls_that_continue_the_column_at_rest(tmp_path):
    # Measured: 7.5e-10 (the quadratic fits' error on the exponential column) against
    # 3.5e-4 with mirrored images; the same in the conservative and consistent forms.
    assert mass_rate(tank(tmp_path / "hydrostatic", "hydrostatic")) < 1e-8
    assert mass_rate(tank(tmp_path / "mirrored", "mirrored")) > 1e-5


def test_one_ader_step_keeps_the_column_at_rest_at_hydrostatic_wall_images(tmp_path):
    speeds = {}
    for images in ("hydrostatic", "mirrored"):
        state = tank(tmp_path / images, images, integrator="ader").run()
        speed = np.abs(state.conserved[:, 1:] / state.conserved[:, :1]).max(axis=1)
        # The lower half, by the bottom and side walls: the free surface's own imbalance
        # (docs/comparisons.md, "Hydrostatic tank") moves the top rows either way.
        speeds[images] = speed[state.positions[:, 1] < 0.5].max()
    # Measured, in units of sqrt(g H) = 1: 3.6e-6 against 2.0e-3. The predictor's
    # states at the walls are moved as the reconstruction's are.
    assert speeds["hydrostatic"] < 1e-2 * speeds["mirrored"]


@pytest.mark.parametrize("config, reason", [
    ({"case": {"name": "sod"}}, "needs an equation with gravity"),
    ({"case": {"name": "hydrostatic-tank"},
      "domain": {"faces": {face: "free" for face in ("x_lower", "x_upper", "y_lower",
                                                     "y_upper")}}},
     "needs walls"),
    ({"case": {"name": "hydrostatic-tank"}, "reconstruction": {"name": "hydrostatic"}},
     "continues its wall images itself"),
])
def test_hydrostatic_wall_images_are_refused_where_they_mean_nothing(tmp_path, config,
                                                                      reason):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config({**config, "scheme": {"name": "vila",
                                                     "wall_images": "hydrostatic"},
                                "output": {"directory": str(tmp_path)}})
    message = str(error.value)
    assert "\n" not in message
    assert "[scheme] wall_images = 'hydrostatic'" in message and reason in message
