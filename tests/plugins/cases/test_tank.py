"""The hydrostatic tank (plugins/cases/tank.py): its reference is the Tait column in
hydrostatic balance; with its defaults (free-surface form, hydrostatic states) the
column keeps its mass to round-off and every particle in the tank; wrong equations
and upward gravity are refused with one line; its scheme defaults give way to another
scheme."""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.config import load_config
from sphfv.core.errors import ConfigError


def test_the_reference_is_the_tait_column_in_hydrostatic_balance(tmp_path):
    simulation = Simulation.from_config({"case": {"name": "hydrostatic-tank"},
                                         "output": {"directory": str(tmp_path)}})
    y = np.linspace(0.0, 1.0, 201)
    positions = np.column_stack([np.full_like(y, 0.5), y])
    rho = simulation.case.reference(simulation.equation, 3.0, positions)["rho"]
    # c0^2 drho/dy = -rho g (c0 = 10, g = 1), to the central difference's h^2.
    slope = np.gradient(rho, y)[1:-1]
    assert np.abs(100.0 * slope + rho[1:-1]).max() < 1e-8
    assert rho[-1] == 1.0  # p = 0 at the surface


@pytest.mark.parametrize("reconstruction", ["first-order", "hydrostatic"])
def test_the_column_keeps_every_particle_in_the_tank_and_its_mass(tmp_path, reconstruction):
    simulation = Simulation.from_config({
        "case": {"name": "hydrostatic-tank", "dx": 0.1}, "integrator": {"t_end": 1.0},
        "reconstruction": {"name": reconstruction},
        "output": {"directory": str(tmp_path), "every": 0, "progress": False}})
    before = simulation.state.volumes @ simulation.state.conserved[:, 0]
    state = simulation.run()
    x, y = state.positions.T
    assert x.min() > 0.0 and x.max() < 1.0 and y.min() > 0.0 and y.max() < 1.0
    change = abs(state.volumes @ state.conserved[:, 0] - before) / before
    if reconstruction == "first-order":
        # The walls' mirror symmetry cancels their mass fluxes: round-off, a unit per step.
        assert change < 2.2e-16 * state.step
    else:
        # The hydrostatic images are not mirror images of their sources' states, so
        # a moving liquid exchanges mass with them (docs/theory.md, "Hydrostatic
        # balance"): measured 1.8e-9 here.
        assert 1e-12 < change < 1e-7


def test_the_column_stays_at_rest_within_the_bounds_of_issue_15(tmp_path):
    """With its defaults (hydrostatic states, free-surface form) at dx = 0.05, after
    t = 10 sqrt(H/g): speeds below 1e-3 sqrt(gH), pressures within 1 % of rho0 g (H - y)
    (measured 5.2e-4 and 0.91 %; the conservative form gave 1.1e-3 and 1.2 %, and at
    dx = 0.1 this form gives 1.0e-3 and 1.8 %: docs/comparisons.md, "Hydrostatic
    tank")."""
    simulation = Simulation.from_config({
        "case": {"name": "hydrostatic-tank", "dx": 0.05},
        "output": {"directory": str(tmp_path), "every": 0, "progress": False}})
    state = simulation.run()
    assert abs(state.time - 10.0) < 1e-12
    fields = simulation.primitives(state)
    speed = np.hypot(fields[:, 1], fields[:, 2]).max()
    # p = c0^2 (rho - rho0) with c0 = 10, rho0 = 1; rho0 g H = 1.
    pressure = 100.0 * (fields[:, 0] - 1.0)
    assert speed < 1e-3
    assert np.abs(pressure - (1.0 - state.positions[:, 1])).max() < 1e-2


@pytest.mark.parametrize("override, message", [
    ({"equation": {"name": "euler", "gravity": [0.0, -1.0]}},
     "case hydrostatic-tank needs [equation] name = 'tait'"),
    ({"equation": {"gravity": [0.0, 1.0]}},
     "case hydrostatic-tank needs [equation] gravity = [0, -g] with g > 0")])
def test_a_tank_without_a_tait_liquid_under_downward_gravity_is_refused(
        tmp_path, override, message):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config({"case": {"name": "hydrostatic-tank"}, **override,
                                "output": {"directory": str(tmp_path)}})
    assert str(error.value) == message


def test_the_cases_scheme_and_reconstruction_defaults_give_way_to_other_plugins():
    config = load_config({"case": {"name": "hydrostatic-tank"},
                          "scheme": {"name": "standard-sph"},
                          "reconstruction": {"name": "mls-weno"}})
    assert config.scheme.name == "standard-sph" and config.reconstruction.name == "mls-weno"
    assert config.reconstruction.parameters.order == 2
    default = load_config({"case": {"name": "hydrostatic-tank"}})
    assert default.scheme.parameters.form == "free-surface"
    assert default.reconstruction.name == "hydrostatic"
