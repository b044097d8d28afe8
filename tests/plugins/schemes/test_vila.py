"""What each form of the Vila scheme promises, on randomly perturbed particles.

conservative: total mass, momentum, energy and volume are constant to round-off in a
periodic box; consistent: a uniform moving state stays uniform (free-stream
preservation), with periodic and with free boundaries; free-surface: mass, momentum
and energy constant to round-off, and a liquid block at zero pressure moving through
empty space keeps every volume and state.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.config import load_config
from sphfv.core.errors import ConfigError
from sphfv.core.testing import extensive_totals, perturbed_lattice, relative_changes


def config(tmp_path, form, periodic, dimension, integrator="rk3", steps=8):
    return {"scheme": {"form": form},
            "integrator": {"name": integrator, "t_end": 1.0, "max_steps": steps},
            "domain": {"lower": [0.0] * dimension, "upper": [1.0] * dimension,
                       "periodic": periodic},
            "output": {"directory": str(tmp_path), "progress": False}}


@pytest.mark.parametrize("dimension,integrator", [(1, "rk3"), (2, "rk3"), (2, "euler")])
def test_conservative_form_conserves_mass_momentum_energy_and_volume(tmp_path, dimension,
                                                                       integrator):
    rng = np.random.default_rng(7)
    positions, volumes = perturbed_lattice(60 if dimension == 1 else 16, dimension, rng)
    n = positions.shape[0]
    primitives = {"rho": rng.uniform(0.5, 2.0, n), "p": rng.uniform(0.5, 2.0, n),
                  "vx": rng.uniform(-0.5, 0.5, n)}
    if dimension == 2:
        primitives["vy"] = rng.uniform(-0.5, 0.5, n)
    simulation = Simulation.from_particles(config(tmp_path, "conservative", True, dimension,
                                                  integrator), positions, volumes, primitives)
    before = extensive_totals(simulation.state)
    simulation.run()
    after = extensive_totals(simulation.state)
    assert simulation.state.step == 8
    changes = relative_changes(before, after)
    assert np.all(np.abs(changes) <= 1e-12), changes


@pytest.mark.parametrize("dimension,periodic", [(1, True), (2, True), (2, False)])
def test_consistent_form_keeps_a_uniform_moving_state_uniform(tmp_path, dimension, periodic):
    rng = np.random.default_rng(11)
    positions, volumes = perturbed_lattice(60 if dimension == 1 else 16, dimension, rng)
    velocity = {"vx": 0.7, "vy": -0.4}
    primitives = {"rho": 1.3, "p": 0.8, **{k: velocity[k] for k in ["vx", "vy"][:dimension]}}
    simulation = Simulation.from_particles(config(tmp_path, "consistent", periodic, dimension),
                                           positions, volumes, primitives)
    start = simulation.state.copy()
    simulation.run()
    state = simulation.state
    assert np.max(np.abs(state.conserved - start.conserved)) <= 1e-12 * np.abs(start.conserved).max()
    order = np.argsort(state.ids)
    assert np.max(np.abs(state.volumes[order] / start.volumes - 1.0)) <= 1e-12
    if not periodic:
        shift = np.array([velocity[k] for k in ["vx", "vy"][:dimension]]) * state.time
        assert np.max(np.abs(state.positions[order] - start.positions - shift)) <= 1e-12


def test_conservative_form_is_not_free_stream_preserving_on_disordered_particles(tmp_path):
    """The price of exact conservation (NOTES.md): a uniform state does not stay uniform."""
    rng = np.random.default_rng(11)
    positions, volumes = perturbed_lattice(16, 2, rng)
    simulation = Simulation.from_particles(config(tmp_path, "conservative", True, 2),
                                           positions, volumes,
                                           {"rho": 1.3, "p": 0.8, "vx": 0.7, "vy": -0.4})
    start = simulation.state.conserved.copy()
    simulation.run()
    assert np.max(np.abs(simulation.state.conserved - start)) > 1e-6


def test_free_surface_form_conserves_mass_momentum_and_energy(tmp_path):
    rng = np.random.default_rng(7)
    positions, volumes = perturbed_lattice(16, 2, rng)
    n = positions.shape[0]
    primitives = {"rho": rng.uniform(0.5, 2.0, n), "p": rng.uniform(0.5, 2.0, n),
                  "vx": rng.uniform(-0.5, 0.5, n), "vy": rng.uniform(-0.5, 0.5, n)}
    simulation = Simulation.from_particles(config(tmp_path, "free-surface", True, 2),
                                           positions, volumes, primitives)
    before = extensive_totals(simulation.state)
    simulation.run()
    changes = relative_changes(before, extensive_totals(simulation.state))
    assert np.all(np.abs(changes[:-1]) <= 1e-12), changes
    # The volume equation's chi_i term is not antisymmetric: a disordered particle set's
    # total volume moves.
    assert abs(changes[-1]) > 1e-8


@pytest.mark.parametrize("dimension", [1, 2])
def test_free_surface_form_moves_a_liquid_block_at_zero_pressure_unchanged(tmp_path,
                                                                          dimension):
    """The face a free edge leaves (-sum_j A_ij) moves with its particle at zero
    pressure: a Tait block at rho0 translating through empty space is exact, while the
    conservative form, whose volumes see that face as an inflow, compresses its leading
    edge and stretches its trailing one."""
    rng = np.random.default_rng(3)
    positions, volumes = perturbed_lattice(40 if dimension == 1 else 12, dimension, rng)
    velocity = {"vx": 0.7, "vy": -0.4}
    primitives = {"rho": 1.0, **{k: velocity[k] for k in ["vx", "vy"][:dimension]}}
    volume_changes = {}
    for form in ("free-surface", "conservative"):
        settings = config(tmp_path / form, form, False, dimension)
        settings["equation"] = {"name": "tait", "c0": 10.0, "rho0": 1.0}
        simulation = Simulation.from_particles(settings, positions, volumes, primitives)
        start = simulation.state.copy()
        simulation.run()
        state = simulation.state
        order = np.argsort(state.ids)
        volume_changes[form] = np.max(np.abs(state.volumes[order] / start.volumes - 1.0))
        if form == "free-surface":
            assert np.max(np.abs(state.conserved[order] - start.conserved)) <= 1e-12
            shift = np.array([velocity[k] for k in ["vx", "vy"][:dimension]]) * state.time
            assert np.max(np.abs(state.positions[order] - start.positions - shift)) <= 1e-12
    assert volume_changes["free-surface"] <= 1e-12
    assert volume_changes["conservative"] > 1e-3, volume_changes


def test_closed_geometry_with_a_free_surface_edge_lets_a_gas_expand_conserving_it(tmp_path):
    """A gas square at rest in empty space: the closed geometry's free edge as a free
    surface (zero pressure outside) lets it expand, with mass, momentum and energy to
    round-off; as a transmissive face (the particle's own pressure outside) it holds
    the square at rest."""
    positions, volumes = perturbed_lattice(12, 2, np.random.default_rng(5))
    primitives = {"rho": 1.0, "p": 1.0, "vx": 0.0, "vy": 0.0}
    speeds = {}
    for form in ("free-surface", None):
        settings = config(tmp_path / str(form), form, False, 2)
        settings["scheme"]["geometry"] = "closed"
        simulation = Simulation.from_particles(settings, positions, volumes, primitives)
        before = extensive_totals(simulation.state)
        simulation.run()
        changes = relative_changes(before, extensive_totals(simulation.state))[:-1]
        assert np.all(np.abs(changes) <= 1e-12), (form, changes)
        speeds[form] = np.abs(simulation.primitives()[:, 1:3]).max()
    assert speeds["free-surface"] > 1e-2 and speeds[None] <= 1e-12, speeds


def test_the_closed_geometry_takes_only_the_free_surface_form():
    accepted = load_config({"case": {"name": "sod"},
                            "scheme": {"geometry": "closed", "form": "free-surface"}})
    assert accepted.scheme.parameters.form == "free-surface"
    for form in ("consistent", "conservative"):
        with pytest.raises(ConfigError, match=f"form = '{form}' applies to geometry = "
                                              f"'kernel' only") as error:
            load_config({"case": {"name": "sod"}, "scheme": {"geometry": "closed", "form": form}})
        assert "\n" not in str(error.value)


def test_the_free_surface_form_with_fixed_particles_is_refused():
    with pytest.raises(ConfigError, match="form = 'free-surface' needs moving particles") as error:
        load_config({"case": {"name": "sod"},
                     "scheme": {"form": "free-surface", "motion": "eulerian"}})
    assert "\n" not in str(error.value)
