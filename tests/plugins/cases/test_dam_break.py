"""The dam break of Martin & Moyce (plugins/cases/dam_break.py) at a CI-sized
resolution, dx = a / 10 (200 particles), with the case's defaults (first order + RK3,
free-surface form) to T = t sqrt(2 g / a) = 3: the mass stays to round-off, every
particle in the tank, no particle's volume collapses, and the surge front stays behind
the ideal shallow-water front. How near the front comes to the measured one is in
docs/comparisons.md, "Dam break", from tests/benchmarks/dam_break.py."""

import numpy as np

from sphfv import Simulation
from sphfv.core.interfaces import Callback
from sphfv.plugins.cases.dam_break import WIDTH, DamBreak


def test_the_column_collapses_keeping_its_mass_its_particles_and_their_volumes(tmp_path):
    simulation = Simulation.from_config({
        "case": {"name": "martin-moyce", "dx": WIDTH / 10},
        "output": {"directory": str(tmp_path), "every": 0, "progress": False}})
    start = simulation.state.copy()
    scale = DamBreak.dimensionless_time(simulation.equation, 1.0)
    track = []

    class Front(Callback):
        name = "front"

        def after_step(self, run, previous, new, dt):
            track.append((new.time * scale, DamBreak.front(new.positions, new.volumes),
                          new.volumes.min()))

    simulation.callbacks.append(Front())
    state = simulation.run()
    T, Z, smallest = np.array(track).T
    assert abs(T[-1] - 3.0) < 1e-12
    mass = start.volumes @ start.conserved[:, 0]
    assert abs(state.volumes @ state.conserved[:, 0] - mass) <= 2.2e-16 * state.step * mass
    assert np.all((state.positions > simulation.domain.lower)
                  & (state.positions < simulation.domain.upper))
    # The conservative form's volumes see the free surface as a fixed face: a leading
    # particle's volume falls to 1.3e-6 of the start's by T = 1.4, its time step with it.
    assert smallest.min() > 0.5 * start.volumes.min()
    # Ritter's shallow-water front, Z = 1 + 2 T, is where a column released at once
    # would be; the liquid starts at rest and accelerates towards its speed.
    assert np.all(Z < 1.0 + 2.0 * T)
    assert Z[-1] > 1.5
