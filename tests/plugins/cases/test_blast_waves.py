"""EP1 with first-order V&BM: close to the radial reference and radially symmetric."""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.plugins.cases.blast_waves import RADIUS, ring_lattice


def test_ring_lattice_fills_the_circle_exactly():
    positions, volumes = ring_lattice(0.05, RADIUS)
    assert volumes.sum() == pytest.approx(np.pi * RADIUS ** 2, rel=1e-12)
    assert np.hypot(*positions.T).max() < RADIUS


def test_ep1_cut_near_radial_reference_and_symmetric(tmp_path):
    dx = 0.03
    simulation = Simulation.from_config({"case": {"name": "ep1", "dx": dx},
                                         "output": {"directory": str(tmp_path)}})
    simulation.run()
    state = simulation.state
    assert state.time == pytest.approx(0.2)
    density = simulation.primitives()[:, 0]
    reference = simulation.case.reference(simulation.equation, state.time, state.positions)
    # 7854 particles: measured L1(rho) = 0.0211 over all particles.
    assert np.mean(np.abs(density - reference["rho"])) < 0.0225
    # The cut at y = 0 (the paper's Figure 3c): measured L1(rho) = 0.0358.
    cut = np.abs(state.positions[:, 1]) < 0.5 * dx
    assert np.mean(np.abs(density[cut] - reference["rho"][cut])) < 0.038
    # Particles that started on one ring stay at one radius: their densities agree
    # to 0.12% (measured); the bound is 0.3%.
    initial, _ = ring_lattice(dx, RADIUS)
    ring = np.rint(np.hypot(*initial.T) / dx - 0.5).astype(int)[state.ids]
    spread = max(np.ptp(density[ring == k]) / density[ring == k].mean() for k in np.unique(ring))
    assert spread < 0.003
