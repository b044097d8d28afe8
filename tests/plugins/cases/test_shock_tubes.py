"""First-order V&BM on Sod's shock tube against the exact solution (Toro ch. 4)."""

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
