"""What the standard SPH baseline promises: exact conservation, Sod and EP1 within
measured errors, a uniform Tait state at rest stays at rest."""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.testing import perturbed_lattice
from sphfv.core.errors import ConfigError
from sphfv.plugins.reference.exact_riemann import sample
from sphfv.plugins.schemes.standard_sph import StandardSPH

SOD_LEFT, SOD_RIGHT = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)


def periodic_config(tmp_path, dimension, upper=1.0, **scheme):
    return {"scheme": {"name": "standard-sph", **scheme},
            "integrator": {"t_end": 1.0, "max_steps": 8},
            "domain": {"lower": [0.0] * dimension, "upper": [upper] * dimension,
                       "periodic": True},
            "output": {"directory": str(tmp_path), "progress": False}}


@pytest.mark.parametrize("density", ["continuity", "summation"])
@pytest.mark.parametrize("dimension", [1, 2])
def test_total_mass_momentum_and_energy_conserved_to_round_off_in_a_periodic_box(
        tmp_path, density, dimension):
    rng = np.random.default_rng(7)
    positions, volumes = perturbed_lattice(60 if dimension == 1 else 16, dimension, rng)
    n = positions.shape[0]
    primitives = {"rho": rng.uniform(0.5, 2.0, n), "p": rng.uniform(0.5, 2.0, n),
                  "vx": rng.uniform(-0.5, 0.5, n)}
    if dimension == 2:
        primitives["vy"] = rng.uniform(-0.5, 0.5, n)
    simulation = Simulation.from_particles(periodic_config(tmp_path, dimension, density=density),
                                           positions, volumes, primitives)
    before = (simulation.state.volumes[:, None] * simulation.state.conserved).sum(axis=0)
    simulation.run()
    after = (simulation.state.volumes[:, None] * simulation.state.conserved).sum(axis=0)
    assert simulation.state.step == 8
    # The particles moved and exchanged momentum and energy: the test is not vacuous.
    assert np.max(np.abs(simulation.state.conserved[:, 1] / simulation.state.conserved[:, 0]
                         - primitives["vx"])) > 1e-3
    assert np.all(np.abs(after - before) <= 1e-12 * np.abs(before).max()), after - before


def mirrored_sod(directory, t_end, **scheme):
    """Sod's tube and its mirror image in a periodic box [0, 2], 400 particles each:
    by symmetry the same as reflecting walls at x = 0 and 1. Standard SPH is not
    consistent at a free end (the pressure pushes the end particles into vacuum, and
    that rarefaction reaches x = 0.24 by t = 0.2), and no wall boundary exists yet.
    Returns the run and the mask of the tube's particles."""
    count = 400
    x = (np.arange(2 * count) + 0.5) / count
    left = (x < 0.5) | (x > 1.5)
    primitives = {"rho": np.where(left, SOD_LEFT[0], SOD_RIGHT[0]), "vx": 0.0,
                  "p": np.where(left, SOD_LEFT[2], SOD_RIGHT[2])}
    config = periodic_config(directory, 1, upper=2.0, **scheme)
    config["integrator"] = {"t_end": t_end}
    simulation = Simulation.from_particles(config, x[:, None], np.full(2 * count, 1.0 / count),
                                           primitives)
    simulation.run()
    return simulation, simulation.state.ids < count


@pytest.fixture(scope="module")
def sod(tmp_path_factory):
    return mirrored_sod(tmp_path_factory.mktemp("sod"), 0.2)


def test_sod_density_error_and_contact_overshoot_within_measured_bounds(sod):
    simulation, tube = sod
    state = simulation.state
    assert state.time == pytest.approx(0.2) and np.count_nonzero(tube) == 400
    x = state.positions[tube, 0]
    assert x.min() > 0.0 and x.max() < 1.0
    primitive = simulation.scheme.primitives(state)[tube]
    rho, _, p = sample(x, state.time, SOD_LEFT, SOD_RIGHT, 1.4, 0.5)
    assert primitive[:, 0].min() > 0 and primitive[:, 2].min() > 0
    # Summation density, alpha = 1, beta = 2, sigma = 2, RK3, CFL 0.4: measured
    # L1(rho) = 0.00244 (first-order V&BM on the same tube: 0.0133).
    assert np.mean(np.abs(primitive[:, 0] - rho)) < 0.0027
    contact = 0.5 + 0.92745 * state.time
    near = np.abs(x - contact) < 0.05
    # Density near the contact: measured at most 0.16% above the plateau 0.42632 on
    # its left. The pressure "blip" of standard SPH at a contact between particles of
    # unequal mass: measured 15.1% off p* = 0.30313.
    assert primitive[near, 0].max() < 1.005 * 0.42632
    blip = np.max(np.abs(primitive[near, 2] - 0.30313)) / 0.30313
    assert 0.10 < blip < 0.17


def test_sod_state_density_is_the_continuity_evolved_one_in_the_summation_form(sod):
    """The integrators combine (r, V, Vq) only, so the state's m/V is not the summation
    density (module docstring): measured, they differ by up to 71%, at the contact,
    where the state's m/V overshoots the plateau by 36%."""
    simulation, tube = sod
    state_density = simulation.primitives()[tube, 0]
    summation = simulation.scheme.primitives(simulation.state)[tube, 0]
    assert np.max(np.abs(state_density / summation - 1.0)) > 0.5


def test_continuity_form_ejects_the_first_light_particle_at_sods_contact(tmp_path):
    """Why summation is the default: the light particle next to the contact sees
    P = p/rho^2 = 6.4 against its heavy neighbours' 1 (measured: its density 0.019 at
    t = 0.0026; the run fails soon after)."""
    simulation, tube = mirrored_sod(tmp_path, 0.0026, density="continuity")
    density = simulation.primitives()
    assert density[tube, 0].min() < 0.03
    assert simulation.state.ids[np.argmin(density[:, 0])] in (200, 599)


def test_ep1_runs_to_t_0_2_with_its_error_against_the_radial_reference(tmp_path):
    dx = 0.03
    simulation = Simulation.from_config({"case": {"name": "ep1", "dx": dx},
                                         "scheme": {"name": "standard-sph"},
                                         "output": {"directory": str(tmp_path)}})
    simulation.run()
    state = simulation.state
    assert state.time == pytest.approx(0.2)
    primitive = simulation.scheme.primitives(state)
    assert primitive[:, 0].min() > 0 and primitive[:, 3].min() > 0
    density = primitive[:, 0]
    error = np.abs(density - simulation.case.reference(simulation.equation, state.time,
                                                       state.positions)["rho"])
    r = np.hypot(*state.positions.T)
    cut = np.abs(state.positions[:, 1]) < 0.5 * dx
    interior = r < 1.25
    # 7854 particles, summation density; first-order V&BM at the same dx in brackets
    # (tests/plugins/cases/test_blast_waves.py and the same masks):
    # L1(rho) over all particles 0.0280 (V&BM 0.0211), on the cut y = 0 0.0204 (0.0358),
    # over r < 1.25 0.0167 (0.0299). The free edge at r = 1.5 is a free surface for
    # standard SPH: the gas there expands into vacuum (rarefaction to r = 1.29 by
    # t = 0.2, particles out to r = 1.75), which dominates the error over all particles.
    assert np.mean(error) < 0.0295
    assert np.mean(error[cut]) < 0.0215
    assert np.mean(error[interior]) < 0.0175
    assert r.max() > 1.6


@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_tait_uniform_state_at_rest_stays_at_rest(tmp_path, density):
    # A regular lattice in a periodic box, at a density above rho0 so that the pressure
    # (c0^2 (rho - rho0) = 2) is not zero: the forces cancel by symmetry.
    count = 16
    axis = (np.arange(count) + 0.5) / count
    positions = np.stack(np.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    config = periodic_config(tmp_path, 2, density=density)
    config["equation"] = {"name": "tait", "c0": 10.0, "rho0": 1.0}
    simulation = Simulation.from_particles(config, positions, 1.0 / count ** 2,
                                           {"rho": 1.02, "vx": 0.0, "vy": 0.0})
    start = simulation.state.copy()
    simulation.run()
    state = simulation.state
    assert state.step == 8
    velocity = state.conserved[:, 1:] / state.conserved[:, :1]
    assert np.max(np.abs(velocity)) < 1e-12 * 10.0
    order = np.argsort(state.ids)
    assert np.max(np.abs(state.positions[order] - start.positions)) < 1e-14
    assert np.max(np.abs(state.conserved[order] - start.conserved)) < 1e-12


def test_equations_without_a_pressure_are_a_config_error():
    class Burgers:
        name = "burgers"
        pressure = None
        fluid_layout = None

    with pytest.raises(ConfigError, match="needs a fluid equation with a pressure"):
        StandardSPH(equation=Burgers(), kernel=None, riemann=None, reconstruction=None,
                    boundary=None, dimension=1)
