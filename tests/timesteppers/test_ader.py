"""ADER-WENO-SPH: the local space-time predictor is exact where it must be, the one-step
scheme reaches its order on a smooth problem with an exact solution, and keeps the
conservation and free-stream properties of the Vila scheme."""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.errors import ConfigError
from sphfv.core.interfaces import Midpoints
from sphfv.core.norms import error_norms, observed_orders
from sphfv.core.testing import extensive_totals, perturbed_lattice, relative_changes
from sphfv.timesteppers.ader import GaussLegendre

# The advected polynomials: the density u0 carried by a uniform flow of velocity
# ADVECTION at the uniform pressure PRESSURE, on elements moving with FRAME. With v and
# p uniform the Euler equations are linear advection of every conserved variable
# (rho v = rho ADVECTION, E = PRESSURE / (gamma - 1) + rho |ADVECTION|^2 / 2), so the
# exact solution is u0(x + (b - a) t) in the element's frame for each of them.
ADVECTION = np.array([0.7, -0.4, 0.2])
FRAME = np.array([-0.3, 0.5, -0.1])
PRESSURE = 0.8


def euler_run(tmp_path, dimension, order, flux_average):
    """An Euler run with MLS-WENO of degree ``order`` and ADER: the specialisation of
    the predictor is the one the runs below compile (state) or its own (gauss)."""
    rng = np.random.default_rng(3)
    positions, volumes = perturbed_lattice({1: 40, 2: 12, 3: 6}[dimension], dimension, rng)
    config = {"reconstruction": {"name": "mls-weno", "order": order},
              "integrator": {"name": "ader", "t_end": 1.0, "flux_average": flux_average},
              "output": {"directory": str(tmp_path), "progress": False}}
    velocity = dict(zip(["vx", "vy", "vz"][:dimension], ADVECTION))
    primitives = {"rho": 1.0, "p": PRESSURE, **velocity}
    return Simulation.from_particles(config, positions, volumes, primitives)


# Every (dimension, time average) is checked at the highest degree the runs use (M = 2,
# shared with the runs below) or allowed (M = 3); a lower degree is the same code with
# fewer nodes.
@pytest.mark.parametrize("dimension,order,flux_average", [
    (1, 2, "state"), (1, 3, "gauss"), (2, 2, "state"), (2, 3, "gauss"), (3, 2, "state"),
    (3, 3, "gauss")])
def test_predictor_reproduces_the_exact_space_time_solution_of_advected_polynomials(
        tmp_path, dimension, order, flux_average):
    """u0 of degree <= M, advected with speed a on an element moving with b: the
    predictor is u0(x + (b - a) t) exactly, time-averaged or at each Gauss time, in
    every conserved variable of the Euler equations at uniform velocity and pressure."""
    simulation = euler_run(tmp_path, dimension, order, flux_average)
    integrator = simulation.integrator
    _, predictor, loops, _ = integrator._bound
    equation = simulation.equation
    params = equation.params
    rng = np.random.default_rng(dimension * 10 + order)
    exponents = [e for e in np.ndindex(*([order + 1] * dimension)) if sum(e) <= order]
    coefficients = rng.uniform(-1.0, 1.0, len(exponents))

    def u0(x):
        return 5.0 + sum(c * np.prod(x ** np.array(e), axis=-1)
                         for c, e in zip(coefficients, exponents))

    advection = ADVECTION[:dimension]
    gamma = params[0]

    def conserved(rho):
        """(..., nvar): the conserved variables of density rho at velocity a and
        pressure PRESSURE, each affine in rho."""
        return np.concatenate([rho[..., None], rho[..., None] * advection,
                               (PRESSURE / (gamma - 1.0)
                                + 0.5 * rho * float(advection @ advection))[..., None]], -1)

    n, npoints, nvar = 3, order + 1, equation.nvar
    tables = GaussLegendre(order).tables()
    nodes_1d = tables["NODES"]
    centres = rng.uniform(-0.5, 0.5, (n, dimension))
    half_width = np.array([0.3, 0.1, 0.05])
    grid = np.array([[2.0 * nodes_1d[(s // npoints ** a) % npoints] - 1.0
                      for a in range(dimension)] for s in range(npoints ** dimension)])
    nodes = conserved(u0(centres[:, None, :] + half_width[:, None, None] * grid[None]))
    frame = np.tile(FRAME[:dimension], (n, 1))
    dt = 0.04  # element CFL |b - a| dt / (2 l) up to 0.4, as in a run
    columns = predictor.columns(equation)
    rows, centre = np.empty((n, columns)), np.empty((n, nvar))
    divergence, iterations, status = np.empty(n), np.empty(n, np.int64), np.empty(n, np.int64)
    state = conserved(u0(centres))
    primitive = np.empty((n, equation.nprim))
    for i in range(n):
        equation.cons2prim(state[i], params, primitive[i])
    positive = len(predictor.positive)
    loops.predict(nodes, frame, half_width, state, primitive, np.zeros((n, positive)),
                  np.full((n, positive), np.inf), dt, params, 1e-13, 40, rows, centre,
                  divergence, iterations, status)
    assert np.all(status == 0), iterations

    offsets = rng.uniform(-1.0, 1.0, (5, dimension))
    layout = predictor.layout(equation)
    block = layout.size
    _, powers = predictor.terms()
    terms = len(powers)
    first = layout.start("coefficients")
    times = (tables["NODES"] if flux_average == "gauss" else [None])
    for b, tau in enumerate(times):
        for v in range(nvar):
            start = b * block + first + v * terms
            coefficients_b = rows[:, start:start + terms]
            for i in range(n):
                for xi in offsets:
                    predicted = sum(coefficients_b[i, t] * np.prod(xi ** powers[t])
                                    for t in range(terms))
                    point = centres[i] + half_width[i] * xi
                    shift = (frame[i] - advection)
                    if tau is None:
                        t, w = np.polynomial.legendre.leggauss(npoints)
                        exact = sum(0.5 * wk * conserved(u0(point + shift * 0.5 * (tk + 1.0) * dt))
                                    for tk, wk in zip(t, w))[v]
                    else:
                        exact = conserved(u0(point + shift * tau * dt))[v]
                    assert abs(predicted - exact) <= 1e-11 * 5.0, (b, v, i, predicted, exact)
    assert np.allclose(divergence, 0.0, atol=1e-12)


def simple_waves_error(tmp_path, dx, integrator, order=2):
    """L2 density error of the exact two-simple-wave solution (``simple-waves`` case)."""
    simulation = Simulation.from_config({
        "case": {"name": "simple-waves", "dx": dx},
        "reconstruction": {"name": "mls-weno", "order": order},
        "integrator": {"name": integrator},
        "output": {"directory": str(tmp_path / f"{integrator}{dx}"), "progress": False}})
    state = simulation.run()
    exact = simulation.case.reference(simulation.equation, state.time, state.positions)
    return error_norms(simulation.primitives(state)[:, 0], exact["rho"])["L2"]


def test_ader_reaches_second_order_on_a_smooth_nonlinear_wave_within_20_percent_of_rk3(tmp_path):
    """Refined in space and time together at CFL 0.4, M = 2. Measured: ADER L2(rho)
    3.29e-4, 7.53e-5, 1.85e-5 (orders 2.13, 2.02); RK3 3.47e-4, 7.87e-5, 1.88e-5."""
    dxs = [1.0 / 50, 1.0 / 100, 1.0 / 200]
    ader = [simple_waves_error(tmp_path, dx, "ader") for dx in dxs]
    rk3 = [simple_waves_error(tmp_path, dx, "rk3") for dx in dxs]
    orders = observed_orders(dxs, ader)
    assert min(orders[1:]) >= 2.0, (ader, orders)
    assert all(a <= 1.2 * r for a, r in zip(ader, rk3)), (ader, rk3)


def config(tmp_path, form, periodic, dimension):
    return {"scheme": {"form": form},
            "reconstruction": {"name": "mls-weno", "order": 2},
            "integrator": {"name": "ader", "t_end": 1.0, "max_steps": 6},
            "domain": {"lower": [0.0] * dimension, "upper": [1.0] * dimension,
                       "periodic": periodic},
            "output": {"directory": str(tmp_path), "progress": False}}


# A 3D periodic box needs twice the MLS stencil radius, 2 x 2 sigma_mls = 10 spacings.
LATTICE = {2: 16, 3: 12}


@pytest.mark.parametrize("dimension", [2, 3])
def test_ader_conservative_form_conserves_mass_momentum_energy_and_volume(tmp_path, dimension):
    rng = np.random.default_rng(7)
    positions, volumes = perturbed_lattice(LATTICE[dimension], dimension, rng)
    n = positions.shape[0]
    primitives = {"rho": rng.uniform(0.5, 2.0, n), "p": rng.uniform(0.5, 2.0, n),
                  **{name: rng.uniform(-0.5, 0.5, n) for name in ["vx", "vy", "vz"][:dimension]}}
    simulation = Simulation.from_particles(config(tmp_path, "conservative", True, dimension),
                                           positions, volumes, primitives)
    before = extensive_totals(simulation.state)
    simulation.run()
    after = extensive_totals(simulation.state)
    assert simulation.state.step == 6
    changes = relative_changes(before, after)
    assert np.all(np.abs(changes) <= 1e-12), changes


@pytest.mark.parametrize("dimension,periodic", [(2, True), (2, False), (3, True), (3, False)])
def test_ader_consistent_form_keeps_a_uniform_moving_state_uniform(tmp_path, dimension, periodic):
    rng = np.random.default_rng(11)
    positions, volumes = perturbed_lattice(LATTICE[dimension], dimension, rng)
    velocity = dict(zip(["vx", "vy", "vz"], ADVECTION[:dimension]))
    simulation = Simulation.from_particles(config(tmp_path, "consistent", periodic, dimension),
                                           positions, volumes,
                                           {"rho": 1.3, "p": 0.8, **velocity})
    start = simulation.state.copy()
    simulation.run()
    state = simulation.state
    order = np.argsort(state.ids)
    assert np.max(np.abs(state.conserved - start.conserved)) <= 1e-12 * np.abs(start.conserved).max()
    assert np.max(np.abs(state.volumes[order] / start.volumes - 1.0)) <= 1e-12
    if not periodic:
        shift = ADVECTION[:dimension] * state.time
        assert np.max(np.abs(state.positions[order] - start.positions - shift)) <= 1e-12


def test_ader_refuses_a_scheme_without_reconstructed_pair_fluxes(tmp_path):
    with pytest.raises(ConfigError, match="ader"):
        Simulation.from_config({"case": {"name": "sod"}, "scheme": {"name": "standard-sph"},
                                "integrator": {"name": "ader"},
                                "output": {"directory": str(tmp_path)}})


def test_ader_reports_its_predictor_in_snapshots_and_at_the_end_of_a_run(tmp_path, capsys):
    from sphfv.plugins.writers import HDF5

    simulation = Simulation.from_config({
        "case": {"name": "sod", "dx": 0.01}, "reconstruction": {"name": "mls-weno"},
        "integrator": {"name": "ader", "max_steps": 3},
        "output": {"directory": str(tmp_path)}})
    simulation.run(progress=True)
    attributes = HDF5.read(simulation.last_snapshot).attributes
    assert int(attributes["predictor_particles"]) == 3 * simulation.state.size
    assert int(attributes["predictor_not_converged"]) == 0
    assert "Picard iterations per particle" in capsys.readouterr().err


def test_ader_chooses_its_step_from_the_particles_states_or_from_the_element_nodes(tmp_path):
    """On smooth simple waves, relative to the particle the fastest signal of its own
    state is its sound speed, so ``time_step = "particle"`` gives dt = CFL min_i V_i /
    c_i exactly; the element's nodes carry the neighbourhood's other velocities, so
    ``"element"`` gives a shorter step (measured: by 3.8e-5 relative, the waves being
    smooth on the element)."""
    steps = {}
    for time_step in ("element", "particle"):
        simulation = Simulation.from_config({
            "case": {"name": "simple-waves", "dx": 0.01},
            "reconstruction": {"name": "mls-weno"},
            "integrator": {"name": "ader", "max_steps": 1, "cfl": 0.4,
                           "time_step": time_step},
            "output": {"directory": str(tmp_path / time_step), "progress": False,
                       "every": 0}})
        first = simulation.state
        rho, _, p = simulation.primitives(first).T
        exact = 0.4 * np.min(first.volumes / np.sqrt(simulation.equation.parameters.gamma
                                                     * p / rho))
        steps[time_step] = simulation.run().time - first.time
    assert steps["particle"] == pytest.approx(exact, rel=1e-12)
    assert steps["element"] < steps["particle"]


def blast_between_walls(tmp_path, order_reduction):
    """Woodward & Colella's blasts at 100 particles, closed geometry, MLS-WENO M = 2 +
    ADER to t = 0.025: without the order reduction a pressure goes negative at t =
    0.0226 (measured), where the blasts' shocks meet the walls' reflections."""
    return Simulation.from_config({
        "case": {"name": "woodward-colella", "dx": 0.01},
        "scheme": {"name": "vila", "geometry": "closed"},
        "reconstruction": {"name": "mls-weno", "order": 2},
        "integrator": {"name": "ader", "cfl": 0.4, "t_end": 0.025,
                       "order_reduction": order_reduction},
        "output": {"directory": str(tmp_path / str(order_reduction)), "progress": False}})


def test_ader_order_reduction_carries_a_blast_past_a_negative_pressure_conserving(tmp_path):
    from sphfv.core.errors import UnphysicalStateError

    with pytest.raises(UnphysicalStateError, match="unphysical state .*: p = "):
        blast_between_walls(tmp_path, 0).run()
    simulation = blast_between_walls(tmp_path, 3)
    before = extensive_totals(simulation.state)
    state = simulation.run()
    assert state.time == pytest.approx(0.025)
    assert simulation.integrator.statistics.reduced > 0
    # The walls exert a force: mass and energy are what the scheme conserves.
    mass, _, energy, _ = relative_changes(before, extensive_totals(state))
    assert abs(mass) < 1e-12 and abs(energy) < 1e-12, (mass, energy)


def test_ader_vortex_errors_are_within_20_percent_of_rk3_at_the_same_particles(tmp_path):
    """The paper's finding (Tables 3-4) on the weakly compressible vortex, M = 2, at
    dx = 0.048 to t = 1. Measured at t = 2 (docs/comparisons.md): L1(rho) 7.19e-5 (ADER)
    against 7.47e-5 (RK3), L2 4.30e-4 against 4.31e-4."""
    errors = {}
    for integrator in ("ader", "rk3"):
        simulation = Simulation.from_config({
            "case": {"name": "vortex", "dx": 0.048},
            "reconstruction": {"name": "mls-weno", "order": 2},
            "integrator": {"name": integrator, "t_end": 1.0},
            "output": {"directory": str(tmp_path / integrator), "progress": False}})
        state = simulation.run()
        exact = simulation.case.reference(simulation.equation, state.time, state.positions)
        errors[integrator] = error_norms(simulation.primitives(state)[:, 0], exact["rho"])
    for norm in ("L1", "L2"):
        assert errors["ader"][norm] <= 1.2 * errors["rk3"][norm], errors


def test_ader_blast_wave_ep1_is_as_accurate_as_rk3_and_better_than_first_order(tmp_path):
    """EP1 at dx = 0.05, t = 0.2, L1(rho) against the radial reference. Measured: ADER
    0.01730, RK3 0.01714, V&BM 0.02468 (dx = 0.03: 0.01613, 0.01635, 0.02109)."""
    errors = {}
    for label, integrator, reconstruction in (("ader", "ader", {"name": "mls-weno"}),
                                              ("rk3", "rk3", {"name": "mls-weno"}),
                                              ("vbm", "rk3", {"name": "first-order"})):
        simulation = Simulation.from_config({
            "case": {"name": "ep1", "dx": 0.05}, "reconstruction": reconstruction,
            "integrator": {"name": integrator},
            "output": {"directory": str(tmp_path / label), "progress": False}})
        state = simulation.run()
        exact = simulation.case.reference(simulation.equation, state.time, state.positions)
        errors[label] = error_norms(simulation.primitives(state)[:, 0], exact["rho"])["L1"]
    assert errors["ader"] <= 1.1 * errors["rk3"], errors
    assert errors["ader"] <= 0.8 * errors["vbm"], errors


def test_ader_midpoint_states_keep_every_positive_primitive_within_its_bounds(tmp_path):
    """A predicted midpoint state whose pressure (Euler's second positive primitive) is
    outside the particle's admissible range, or whose density is, is replaced by the
    particle's own state at t^n (the a-posteriori order reduction); one within both
    ranges is kept. Checked on the specialised predictor's ``predicted_midpoint_state``
    and in the pair loop of the ADER step (through its right-hand side). The helper
    that decides, ``keep_within_bounds`` of mls_weno, takes the positive primitives from
    its caller: it used to read mls_weno's placeholder ``POSITIVE = (0,)``, so the
    specialised predictor module's function checked the density only (the pair loop's
    inline copy, which ``_inline_copy`` rebinds, checked both)."""
    simulation = Simulation.from_config({
        "case": {"name": "sod", "dx": 0.01}, "reconstruction": {"name": "mls-weno"},
        "integrator": {"name": "ader"},
        "output": {"directory": str(tmp_path), "progress": False}})
    _, predictor, loops, _ = simulation.integrator._bound
    equation = simulation.equation
    nvar, nprim, params = equation.nvar, equation.nprim, equation.params
    assert [equation.primitive_variables[k] for k in predictor.positive] == ["rho", "p"]
    state = simulation.state
    own_w = simulation.primitives(state)
    n, terms = state.size, len(predictor.terms()[0])

    def rows(factors):
        """Predictor data: range [0.5, 2] x own value for density and pressure, and a
        constant predictor, the own primitives times ``factors`` (rho, vx, p)."""
        layout = predictor.layout(equation)
        out = np.zeros((n, predictor.columns(equation)))
        layout.block(out, "scale")[:] = 0.01
        layout.block(out, "own_conserved")[:] = state.conserved
        layout.block(out, "own_primitive")[:] = own_w
        bounds = layout.block(out, "bounds")
        for m, k in enumerate(predictor.positive):
            bounds[:, 2 * m] = 0.5 * own_w[:, k]
            bounds[:, 2 * m + 1] = 2.0 * own_w[:, k]
        coefficients = layout.block(out, "coefficients")
        q = np.empty(nvar)
        for i in range(n):
            equation.prim2cons(own_w[i] * np.asarray(factors), params, q)
            coefficients[i, :nvar * terms:terms] = q
        return out

    normal, q_out, w_out = np.ones(1), np.empty(nvar), np.empty(nprim)

    def midpoint(data):
        loops.predicted_midpoint_state(data, 0, 0, normal, 0.005, params, q_out, w_out)
        return w_out.copy()

    def rate(data):
        return simulation.scheme.rhs(state, Midpoints(predictor, data)).extensive

    own_rate = rate(rows((1.0, 1.0, 1.0)))
    for factors in [(1.0, 1.0, 3.0), (1.0, 1.0, 0.3), (3.0, 1.0, 1.0)]:
        data = rows(factors)
        assert np.array_equal(midpoint(data), own_w[0]), factors
        assert np.array_equal(rate(data), own_rate), factors
    admissible = rows((1.0, 1.0, 1.5))
    assert midpoint(admissible)[2] == pytest.approx(1.5 * own_w[0, 2])
    assert not np.allclose(rate(admissible), own_rate)


def density_wave_error_3d(tmp_path, count):
    """Volume-weighted L1(rho) of ``rho = 1 + 0.2 sin(2 pi (x + y + z))`` at p = 1 carried
    by the velocity (1, 1, 1) through the periodic unit cube to t = 0.05, on fixed
    particles (``motion = "eulerian"``) of a lattice jittered by up to 0.1 spacings."""
    positions, volumes = perturbed_lattice(count, 3, np.random.default_rng(1), 0.1,
                                           volume_spread=0.0)
    simulation = Simulation.from_particles(
        {"scheme": {"motion": "eulerian"}, "reconstruction": {"name": "mls-weno", "order": 2},
         "integrator": {"name": "ader", "t_end": 0.05},
         "domain": {"lower": [0.0] * 3, "upper": [1.0] * 3, "periodic": True},
         "output": {"directory": str(tmp_path / str(count)), "every": 0, "progress": False}},
        positions, volumes, {"rho": 1.0 + 0.2 * np.sin(2 * np.pi * positions.sum(axis=1)),
                             "p": 1.0, "vx": 1.0, "vy": 1.0, "vz": 1.0})
    state = simulation.run()
    exact = 1.0 + 0.2 * np.sin(2 * np.pi * (state.positions.sum(axis=1) - 3.0 * state.time))
    return float(state.volumes @ np.abs(simulation.primitives()[:, 0] - exact)
                 / state.volumes.sum())


def test_ader_m2_converges_at_second_order_on_a_smooth_3d_wave(tmp_path):
    """12^3, 16^3, 24^3 particles. Measured L1(rho): 2.852e-2, 1.510e-2, 5.651e-3
    (orders 2.21, 2.42; with the predictor's tensor-product terms 3.160e-2, 1.631e-2,
    5.902e-3; 2.18 from 32^3 to 64^3, docs/comparisons.md)."""
    counts = [12, 16, 24]
    errors = [density_wave_error_3d(tmp_path, count) for count in counts]
    orders = observed_orders([1.0 / count for count in counts], errors)[1:]
    assert min(orders) >= 2.0, (errors, orders)
