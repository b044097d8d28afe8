"""EP1 with first-order V&BM: close to the radial reference and radially symmetric; its
3D analogue ep1-3d likewise, with the symmetry of its cubic lattice (first order and
MLS-WENO M = 2 + ADER)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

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


# Case ep1-3d at dx = 0.125 (7,208 particles), t = 0.2, against the radial solution
# with alpha = 2. Measured L1(rho): first order + RK3 0.0177 (0.0133 at dx = 0.0625),
# MLS-WENO M = 2 + ADER 0.0127 (0.0082); the shock (the outermost particle beyond
# r = 0.6 above the mean of the reference's peak there and the outer 0.125) at 0.670
# and 0.706 against 0.674.
@pytest.mark.parametrize("reconstruction,integrator,measured", [
    ({"name": "first-order"}, "rk3", 0.0177),
    ({"name": "mls-weno", "order": 2}, "ader", 0.0127)])
def test_the_3d_spherical_blast_follows_the_radial_reference_with_its_cube_symmetry(
        tmp_path, reconstruction, integrator, measured):
    dx = 0.125
    simulation = Simulation.from_config({"case": {"name": "ep1-3d", "dx": dx},
                                         "reconstruction": reconstruction,
                                         "integrator": {"name": integrator},
                                         "output": {"directory": str(tmp_path), "every": 0,
                                                    "progress": False}})
    state = simulation.run()
    assert state.time == pytest.approx(0.2)
    density = simulation.primitives(state)[:, 0]
    reference = simulation.case.reference(simulation.equation, state.time, state.positions)
    assert np.mean(np.abs(density - reference["rho"])) < 1.1 * measured
    r = np.linalg.norm(state.positions, axis=1)
    grid = np.linspace(0.6, RADIUS, 2001)[:, None] * np.array([[1.0, 0.0, 0.0]])
    profile = simulation.case.reference(simulation.equation, state.time, grid)["rho"]
    middle = 0.5 * (profile.max() + 0.125)
    shock = grid[profile > middle, 0].max()
    outer = r > 0.6
    assert abs(r[outer][density[outer] > middle].max() - shock) < dx
    # The lattice is symmetric under a cyclic permutation of the axes: so is the run,
    # to round-off (MLS-WENO's octants hold the neighbours on their bounding planes on
    # both sides; with half-open octants round-off picked a side, measured 5e-5).
    distance, image = cKDTree(state.positions).query(state.positions[:, [1, 2, 0]])
    assert distance.max() < 1e-12 and np.abs(density[image] - density).max() < 1e-13
