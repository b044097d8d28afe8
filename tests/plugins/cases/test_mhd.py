"""GLM-MHD runs: with B = 0 the Euler solution, Brio–Wu against a fine-grid reference,
the order of accuracy on an exact Alfvén wave (and the 3D wave's initial state), and
what divergence cleaning does on the Orszag–Tang vortex."""

import numpy as np

from sphfv import Simulation
from sphfv.core.norms import error_norms, observed_orders
from sphfv.plugins.callbacks import DivergenceDiagnostic


def run(tmp_path, name, **sections):
    config = {"case": {"name": name}, "output": {"directory": str(tmp_path / name),
                                                 "progress": False}}
    for key, value in sections.items():
        config[key] = {**config.get(key, {}), **value}
    simulation = Simulation.from_config(config)
    return simulation, simulation.run()


def test_without_field_and_cleaning_the_mhd_equations_give_the_euler_solution(tmp_path):
    base = {"case": {"name": "sod", "dx": 0.01}, "integrator": {"t_end": 0.1},
            "reconstruction": {"name": "mls-weno", "variables": "conserved"}}
    euler = Simulation.from_config({**base, "output": {"directory": str(tmp_path / "e")}})
    mhd = Simulation.from_particles(
        {**{k: v for k, v in base.items() if k != "case"},
         "equation": {"name": "glm-mhd", "gamma": 1.4, "cleaning": False},
         "output": {"directory": str(tmp_path / "m")}},
        euler.state.positions, euler.state.volumes,
        {"rho": euler.primitives()[:, 0], "vx": 0.0, "vy": 0.0, "vz": 0.0,
         "p": euler.primitives()[:, 2], "Bx": 0.0, "By": 0.0, "Bz": 0.0, "psi": 0.0})
    a, b = euler.run(), mhd.run()
    assert a.step == b.step
    w_euler, w_mhd = euler.primitives(a), mhd.primitives(b)
    for k_euler, k_mhd in ((0, 0), (1, 1), (2, 4)):
        assert np.max(np.abs(w_euler[:, k_euler] - w_mhd[:, k_mhd])) < 1e-12


def test_brio_wu_with_ader_is_positive_and_close_to_the_fine_grid_reference(tmp_path):
    """200 particles, t = 0.1. Measured: L1(rho) = 0.0149 (ADER, M = 2) against the
    4,000-cell reference (plugins/reference/mhd_1d.py); first-order V&BM 0.0367."""
    simulation, state = run(tmp_path, "brio-wu", case={"dx": 1.0 / 200},
                            reconstruction={"name": "mls-weno", "order": 2},
                            integrator={"name": "ader"})
    w = simulation.primitives(state)
    exact = simulation.case.reference(simulation.equation, state.time, state.positions)
    assert w[:, 0].min() > 0 and w[:, 4].min() > 0
    assert error_norms(w[:, 0], exact["rho"])["L1"] < 0.0165


def test_alfven_wave_converges_at_second_order_or_better_with_ader(tmp_path):
    """Circularly polarised Alfvén wave, t = 0.5, M = 2. Measured L2(By): 1.11e-2,
    1.30e-3, 1.55e-4 at dx = 1/32, 1/64, 1/128 (orders 3.1, 3.1)."""
    dxs = [1.0 / 32, 1.0 / 64]
    errors = []
    for dx in dxs:
        simulation, state = run(tmp_path / str(dx), "alfven-wave", case={"dx": dx},
                                reconstruction={"name": "mls-weno", "order": 2},
                                integrator={"name": "ader", "t_end": 0.5})
        k = simulation.equation.primitive_variables.index("By")
        exact = simulation.case.reference(simulation.equation, state.time, state.positions)
        errors.append(error_norms(simulation.primitives(state)[:, k], exact["By"])["L2"])
    assert observed_orders(dxs, errors)[1] >= 1.5, errors


def test_orszag_tang_cleaning_keeps_the_divergence_of_b_small(tmp_path):
    """48 x 48 particles, t = 0.5, ADER M = 2. Measured h |div B| / |B|: mean 1.9e-3,
    max 0.060 with cleaning; 3.6e-3 and 0.094 without."""
    measures = {}
    for cleaning in (True, False):
        simulation, state = run(tmp_path / str(cleaning), "orszag-tang",
                                case={"dx": 2 * np.pi / 48},
                                equation={"cleaning": cleaning},
                                reconstruction={"name": "mls-weno", "order": 2},
                                integrator={"name": "ader"})
        w = simulation.primitives(state)
        assert np.all(np.isfinite(w)) and w[:, 4].min() > 0
        measures[cleaning] = DivergenceDiagnostic.measure(simulation, state)[1]
    assert measures[True]["B_divergence_max"] < 0.08, measures
    assert measures[False]["B_divergence_mean"] > 1.5 * measures[True]["B_divergence_mean"]
    assert measures[False]["B_divergence_max"] > 1.3 * measures[True]["B_divergence_max"]


def test_the_3d_alfven_wave_starts_as_the_exact_wave_along_the_diagonal(tmp_path):
    """alfven-wave-3d: B = n + a (sin e1 + cos e2), v = n - B with n the cube's diagonal,
    so B . n = 1 (the field varies only along n: divergence free), |B - n| = a, rho and
    p uniform; the reference repeats after one period 1/sqrt(3) and is the initial
    state at t = 0."""
    simulation = Simulation.from_config({"case": {"name": "alfven-wave-3d", "dx": 1.0 / 12},
                                         "integrator": {"t_end": 0.0},
                                         "output": {"directory": str(tmp_path)}})
    names = simulation.equation.primitive_variables
    w = simulation.primitives()
    field = w[:, [names.index(c) for c in ("Bx", "By", "Bz")]]
    velocity = w[:, [names.index(c) for c in ("vx", "vy", "vz")]]
    n = np.ones(3) / np.sqrt(3.0)
    assert np.max(np.abs(field @ n - 1.0)) < 1e-15
    assert np.max(np.abs(np.linalg.norm(field - n, axis=1) - 0.1)) < 1e-15
    assert np.max(np.abs(velocity - (n - field))) < 1e-15
    positions = simulation.state.positions
    start = simulation.case.reference(simulation.equation, 0.0, positions)
    later = simulation.case.reference(simulation.equation, 1.0 / np.sqrt(3.0), positions)
    for name in names:
        assert np.max(np.abs(w[:, names.index(name)] - start[name])) < 1e-15
        assert np.max(np.abs(later[name] - start[name])) < 1e-13
