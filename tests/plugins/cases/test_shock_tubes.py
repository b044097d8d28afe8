"""V&BM on Sod's shock tube against the exact solution (Toro ch. 4), in 1D and as a
planar problem in 3D (first order and MLS-WENO M = 2 + ADER)."""

import numpy as np
import pytest

from sphfv import Simulation


def run_sod(tmp_path, **case):
    simulation = Simulation.from_config(
        {"case": {"name": "sod", **case},
         "output": {"directory": str(tmp_path), "progress": False}})
    simulation.run()
    return simulation


@pytest.fixture(scope="module")
def sod(tmp_path_factory):
    return run_sod(tmp_path_factory.mktemp("sod"))


def test_sod_density_error_within_measured_bound_and_state_positive(sod):
    # 400 particles, sigma = 2, Rusanov, RK3, CFL 0.4, consistent form: measured
    # L1(rho) = 0.01327 (NOTES.md's independent trial: 0.0147).
    state = sod.state
    assert state.size == 400 and state.time == pytest.approx(0.2)
    primitive = sod.primitives()
    exact = sod.case.reference(sod.equation, state.time, state.positions)
    error = np.mean(np.abs(primitive[:, 0] - exact["rho"]))
    assert error < 0.0140
    assert primitive[:, 0].min() > 0 and primitive[:, 2].min() > 0


def test_sod_in_a_moving_frame_gives_the_same_profile_shifted(sod, tmp_path):
    moving = run_sod(tmp_path, frame_velocity=1.0)
    assert moving.state.step == sod.state.step
    rest, fast = np.argsort(sod.state.ids), np.argsort(moving.state.ids)
    shift = 1.0 * moving.state.time
    w_rest, w_fast = sod.primitives()[rest], moving.primitives()[fast]
    assert np.max(np.abs(moving.state.positions[fast] - shift - sod.state.positions[rest])) < 1e-12
    assert np.max(np.abs(w_fast[:, 0] - w_rest[:, 0])) < 1e-11
    assert np.max(np.abs(w_fast[:, 2] - w_rest[:, 2])) < 1e-11
    assert np.max(np.abs(w_fast[:, 1] - 1.0 - w_rest[:, 1])) < 1e-11


def shock_tube_3d(tmp_path, reconstruction, integrator):
    """sod-3d at dx = 0.02 (50 x 12 x 12 particles) to t = 0.2."""
    simulation = Simulation.from_config(
        {"case": {"name": "sod-3d", "dx": 0.02}, "reconstruction": reconstruction,
         "integrator": {"name": integrator},
         "output": {"directory": str(tmp_path), "every": 0, "progress": False}})
    simulation.run()
    return simulation


# Measured at dx = 0.02: L1(rho) 0.0446 (first order + RK3; 0.0447 for sod in 1D at the
# same dx), 0.0203 (MLS-WENO M = 2 + ADER; 0.0287 in 1D); the shock at 0.865 and 0.859
# (0.858 and 0.858 in 1D) against the exact 0.8504.
@pytest.mark.parametrize("reconstruction,integrator,measured", [
    ({"name": "first-order"}, "rk3", 0.0446),
    ({"name": "mls-weno", "order": 2}, "ader", 0.0203)])
def test_the_3d_shock_tube_is_planar_and_puts_the_shock_where_the_exact_solution_does(
        tmp_path, reconstruction, integrator, measured):
    from sphfv.core.testing import front_position

    simulation = shock_tube_3d(tmp_path, reconstruction, integrator)
    state = simulation.state
    primitive = simulation.primitives()
    # Periodic in y and z on a lattice: every particle of one initial layer x = const
    # keeps the layer's state and x. Measured spread relative to the largest value:
    # 3e-15 at first order, 4e-15 with M = 2 (serial or parallel loops, 1 or 2 threads);
    # vy, vz within 6e-16. With half-open octants and stencil spheres, 5e-3; with the
    # fits' relative rank tests alone, which fitted the free ends' flat outward octants
    # (mls_fit.NEGLIGIBLE_EXTENT), 1e-11 to 3e-3, depending on how the compiled loops
    # happened to round.
    layer = state.ids // 144
    for values in (primitive[:, 0], primitive[:, 1], state.positions[:, 0]):
        means = np.bincount(layer, weights=values) / 144.0
        assert np.max(np.abs(values - means[layer])) <= 1e-12 * np.abs(values).max()
    assert np.max(np.abs(primitive[:, 2:4])) <= 1e-12
    exact = simulation.case.reference(simulation.equation, state.time, state.positions)
    assert np.mean(np.abs(primitive[:, 0] - exact["rho"])) < 1.1 * measured
    first = np.bincount(layer, weights=state.positions[:, 0]) / 144.0
    density = np.bincount(layer, weights=primitive[:, 0]) / 144.0
    shock = front_position(first, density, 0.26557, 0.125)
    assert abs(shock - 0.8504) < 0.02, shock
