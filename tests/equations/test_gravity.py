"""Gravity as a body force of the fluid equations (equations/gravity.py).

A uniform gas falls freely: its velocity grows by g t exactly (every scheme and
integrator, on jittered particles for the pair-flux schemes); with a conservative
geometry the total momentum changes by M g t and the total energy by the work of
gravity, to round-off with RK3 and converging with resolution with ADER (whose
predictor is local); a gravity vector of the wrong length is refused with one line.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.app.cli import main
from sphfv.core.errors import ConfigError
from sphfv.core.testing import check_equation
from sphfv.equations.euler import Euler
from sphfv.equations.tait import Tait

GRAVITY = (0.3, -1.0)

SCHEMES = {
    "first order + RK3": {"integrator": {"name": "rk3"}},
    "MLS-WENO M = 2 + RK3": {"reconstruction": {"name": "mls-weno", "order": 2},
                             "integrator": {"name": "rk3"}},
    "MLS-WENO M = 2 + ADER": {"reconstruction": {"name": "mls-weno", "order": 2},
                              "integrator": {"name": "ader"}},
    "standard SPH": {"scheme": {"name": "standard-sph"}, "integrator": {"name": "rk3"}},
}


def lattice(count, jitter, seed=1):
    grid = (np.arange(count) + 0.5) / count
    x, y = np.meshgrid(grid, grid, indexing="ij")
    positions = np.column_stack([x.ravel(), y.ravel()])
    return positions + np.random.default_rng(seed).uniform(-jitter, jitter,
                                                           positions.shape) / count


def periodic_run(tmp_path, equation, scheme, positions, primitive, t_end=0.4, **vila):
    raw = {"equation": {"name": equation, "gravity": list(GRAVITY)},
           "scheme": {"name": "vila", **vila},
           "domain": {"lower": [0.0, 0.0], "upper": [1.0, 1.0], "periodic": True},
           "output": {"directory": str(tmp_path), "every": 0, "progress": False}}
    for section, values in SCHEMES[scheme].items():
        raw[section] = dict(values)
    raw["integrator"]["t_end"] = t_end
    return Simulation.from_particles(raw, positions, np.full(len(positions),
                                                             1.0 / len(positions)), primitive)


@pytest.mark.parametrize("equation", [Euler, Tait])
def test_fluid_equations_with_gravity_pass_the_plugin_checks(equation):
    check_equation(equation(equation.Parameters(gravity=(0.5, -2.0, 1.0)), 3))


@pytest.mark.parametrize("equation, scheme", [
    ("euler", "first order + RK3"), ("euler", "MLS-WENO M = 2 + RK3"),
    ("euler", "MLS-WENO M = 2 + ADER"), ("euler", "standard SPH"),
    ("tait", "first order + RK3"), ("tait", "MLS-WENO M = 2 + ADER")])
def test_a_uniform_gas_falls_freely_with_velocity_v0_plus_g_t(tmp_path, equation, scheme):
    # Standard SPH is exact on a lattice only; the pair-flux schemes on any particles.
    jitter = 0.0 if scheme == "standard SPH" else 0.2
    primitive = {"rho": 1.0, "vx": 0.1, "vy": 0.2}
    if equation == "euler":
        primitive["p"] = 1.0
    simulation = periodic_run(tmp_path, equation, scheme, lattice(10, jitter), primitive)
    state = simulation.run()
    assert state.time == pytest.approx(0.4, abs=1e-14) and state.step >= 10
    fields = simulation.primitives(state)
    expected = [1.0, 0.1 + GRAVITY[0] * state.time, 0.2 + GRAVITY[1] * state.time]
    if equation == "euler":
        expected.append(1.0)  # the work of gravity goes into kinetic energy only
    assert np.abs(fields - np.array(expected)).max() < 1e-13


def totals(state):
    return (state.volumes[:, None] * state.conserved).sum(axis=0)


def momentum_and_energy_errors(tmp_path, scheme, count):
    """Relative errors of the total momentum against P0 + M g t and of the total
    energy against E0 + g.P0 t + M |g|^2 t^2 / 2, for a smooth non-uniform gas."""
    positions = lattice(count, 0.2)
    x, y = positions.T
    primitive = {"rho": 1.0 + 0.3 * np.sin(2 * np.pi * x) * np.cos(2 * np.pi * y),
                 "vx": 0.2 * np.sin(2 * np.pi * y), "vy": 0.1,
                 "p": 1.0 + 0.2 * np.cos(2 * np.pi * x)}
    simulation = periodic_run(tmp_path, "euler", scheme, positions, primitive, t_end=0.3,
                              geometry="closed")
    before = totals(simulation.state)
    state = simulation.run()
    after, t, g = totals(state), state.time, np.array(GRAVITY)
    mass, momentum = before[0], before[1:3]
    expected_momentum = momentum + mass * g * t
    expected_energy = before[3] + g @ momentum * t + 0.5 * mass * (g @ g) * t * t
    assert abs(after[0] - mass) < 1e-14 * mass
    return (np.abs(after[1:3] - expected_momentum).max() / np.abs(expected_momentum).max(),
            abs(after[3] - expected_energy) / expected_energy)


@pytest.mark.parametrize("scheme", ["first order + RK3", "MLS-WENO M = 2 + RK3"])
def test_gravity_changes_total_momentum_by_m_g_t_and_energy_by_its_work_to_round_off(
        tmp_path, scheme):
    momentum, energy = momentum_and_energy_errors(tmp_path, scheme, 12)
    assert momentum < 1e-13 and energy < 1e-13


def test_with_ader_the_momentum_gravity_gives_converges_with_resolution(tmp_path):
    # ADER's update takes the source at the predictor's local centre states, whose
    # total mass is not exactly M: measured 2.2e-6, 2.3e-7, 6.6e-8 at 12^2, 24^2, 48^2
    # (orders 3.2 and 1.8; with the time step from the nodes within l, tried, 1.0e-6,
    # 4.0e-7, 2.5e-8: one doubling is not a reliable order). Over the two doublings, at
    # least order 2.
    coarse, _ = momentum_and_energy_errors(tmp_path / "a", "MLS-WENO M = 2 + ADER", 12)
    fine, _ = momentum_and_energy_errors(tmp_path / "b", "MLS-WENO M = 2 + ADER", 48)
    assert coarse < 1e-5 and fine < coarse / 16


def test_a_gravity_vector_of_the_wrong_length_is_refused_with_one_line(tmp_path, capsys):
    with pytest.raises(ConfigError, match=r"\[equation\] gravity has 3 components; a 1D "
                                          r"run needs 1"):
        Simulation.from_config({"case": {"name": "sod"},
                                "equation": {"gravity": [0.0, 0.0, -1.0]}})
    path = tmp_path / "run.toml"
    path.write_text('[case]\nname = "ep1"\n[equation]\ngravity = [0, -1, 0]\n')
    assert main(["run", str(path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "gravity has 3 components; a 2D run needs 2" in err
