"""The double Mach reflection (plugins/cases/double_mach.py): its inflow faces impose a
state that changes in time (the top face's incident shock) and meet at a corner, its
floor is a wall: the box's mass balance holds to round-off and the incident shock,
away from the reflection, runs at its exact speed."""

import math

import numpy as np

from sphfv import Simulation
from sphfv.core.testing import front_position
from sphfv.plugins.cases.double_mach import AHEAD, BEHIND, LEADING_EDGE

DX = 0.05


def test_the_incident_shock_runs_at_its_speed_and_the_box_balances_its_mass(tmp_path):
    simulation = Simulation.from_config({
        "case": {"name": "double-mach-reflection", "dx": DX},
        "reconstruction": {"name": "first-order"}, "integrator": {"name": "rk3",
                                                                  "t_end": 0.05},
        "output": {"directory": str(tmp_path), "progress": False, "every": 0}})
    box = simulation.boundary.fluid
    first = simulation.state
    inside = box(first.positions)
    mass = first.volumes[inside] @ first.conserved[inside, 0]
    state = simulation.run()
    inside = box(state.positions)
    left = simulation.boundary.left[:, 0].sum()
    assert abs(state.volumes[inside] @ state.conserved[inside, 0] - mass + left) < 1e-12 * mass
    x, rho = state.positions[inside], simulation.primitives(state)[inside, 0]
    row = np.abs(x[:, 1] - 0.9) < DX
    shock = front_position(x[row, 0], rho[row], BEHIND["rho"], AHEAD["rho"])
    exact = LEADING_EDGE + (0.9 + 20.0 * state.time) / math.sqrt(3.0)
    # Within a particle spacing (measured: 0.87 dx ahead; MLS-WENO M = 2 + ADER 0.86 dx
    # at t = 0.2, tests/benchmarks/double_mach.py).
    assert abs(shock - exact) < DX, (shock, exact)
