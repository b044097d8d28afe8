"""MLS-WENO reconstruction: exact for polynomials of degree <= M from every stencil,
order close to M + 1 on smooth data (1D, 2D, 3D), no visible overshoot at a step."""

import itertools

import numpy as np
import pytest

from sphfv.core.testing import perturbed_lattice
from sphfv.reconstructions.mls_weno import MLSWENO


def lattice(count, dimension, rng, amplitude=0.3):
    """A lattice on the unit box, each particle moved by up to amplitude dx, equal volumes."""
    return perturbed_lattice(count, dimension, rng, amplitude, volume_spread=0.0)


def evaluate(coefficients, value, scale, offsets, exponents):
    """u_i + sum_m w_m phi_m(offset / h) for one particle, the monomials' powers
    ``exponents (ncoef, d)`` in the order of the coefficients: offsets (K, d) -> (K, nv)."""
    xi = offsets / scale
    result = np.tile(value, (len(offsets), 1))
    for v in range(len(value)):
        for m, powers in enumerate(exponents):
            result[:, v] += coefficients[m + len(exponents) * v] * np.prod(xi ** powers, axis=1)
    return result


def random_polynomial(order, dimension, rng):
    """Two polynomials of total degree ``order``: a function of points (K, d) -> (K, 2)."""
    terms = [e for e in itertools.product(range(order + 1), repeat=dimension) if sum(e) <= order]
    weights = rng.normal(size=(len(terms), 2))
    return lambda points: sum(np.prod((points - 0.5) ** np.array(e), axis=1)[:, None] * w
                              for e, w in zip(terms, weights))


def interior(positions, scale):
    """Particles whose 2 h_mls disc lies inside the unit box."""
    margin = 0.5 - 2.05 * scale[:, None]
    return np.nonzero(np.all(np.abs(positions - 0.5) < margin, axis=1))[0]


def probed_first(positions, volumes, reconstruction, most):
    """The particle set reordered so that up to ``most`` interior particles (evenly
    spaced through the interior) come first: the fits are made for those alone (n_local),
    which keeps a 3D test cheap. Returns positions, volumes, the count of probed ones."""
    scale = reconstruction.scale(volumes, positions.shape[1])
    inside = interior(positions, scale)
    chosen = inside[np.linspace(0, inside.size - 1, min(most, inside.size)).astype(int)]
    order = np.concatenate([chosen, np.setdiff1d(np.arange(len(positions)), chosen)])
    return positions[order], volumes[order], chosen.size


# 3D lattices need 4.1 sigma_mls = 10.25 spacings of margin at the default sigma_mls = 2.5.
EXACTNESS_COUNT = {1: 200, 2: 34, 3: 26}


@pytest.mark.parametrize("dimension,order", [(d, m) for d in (1, 2, 3) for m in (1, 2, 3)])
def test_polynomials_of_degree_m_are_exact_from_every_stencil(dimension, order):
    rng = np.random.default_rng(10 * dimension + order)
    positions, volumes = lattice(EXACTNESS_COUNT[dimension], dimension, rng)
    reconstruction = MLSWENO(MLSWENO.Parameters(order=order))
    positions, volumes, probed = probed_first(positions, volumes, reconstruction, 60)
    assert probed > 20
    exact = random_polynomial(order, dimension, rng)
    values = exact(positions)
    scale = reconstruction.scale(volumes, dimension)
    stencils = 3 if dimension == 1 else 9
    probes = rng.uniform(-1.5, 1.5, (16, dimension))
    powers = reconstruction.exponents(dimension)
    worst = 0.0
    for s in range(stencils):
        weights = np.zeros(stencils)
        weights[s] = 1.0
        coefficients = reconstruction.coefficients(positions, volumes, values, probed, weights)
        for i in range(probed):
            offsets = probes * scale[i]
            got = evaluate(coefficients[i], values[i], scale[i], offsets, powers)
            expected = exact(positions[i] + offsets)
            worst = max(worst, np.max(np.abs(got - expected)) / np.max(np.abs(expected)))
    assert worst <= 1e-10


@pytest.mark.parametrize("dimension,order", [(d, m) for d in (2, 3) for m in (1, 2, 3)])
def test_a_stencil_flat_to_round_off_is_dropped_not_fitted(dimension, order):
    # A particle at the middle of a lattice's top face: its first one-sided stencil (the
    # sector [0, pi/4) in 2D, the octant x, y, z >= 0 in 3D) holds only the face's other
    # particles. Lifted by round-off (1e-12 spacings) or within the octants' plane
    # tolerance (2e-9 spacings), the stencil has no extent across the face and its fit
    # must be dropped (coefficients zero); the fits' relative rank tests took it for a
    # direction and fitted noise divided by the lift. Lifted by half a spacing to
    # one, the same stencil is a thin but genuine one and is fitted; its sphere 2 h_mls
    # of 12 (2D) and 6 (3D) spacings holds enough of the face for a cubic's 9 or 19.
    rng = np.random.default_rng(dimension + 10 * order)
    count, sigma_mls = {2: (28, 6.0), 3: (16, 3.0)}[dimension]
    axes = np.meshgrid(*[(np.arange(count) + 0.5) / count] * dimension, indexing="ij")
    lattice_points = np.stack(axes, -1).reshape(-1, dimension)
    centre = np.full(dimension, (count // 2 + 0.5) / count)
    centre[-1] = (count - 0.5) / count
    probe = int(np.argmin(np.sum((lattice_points - centre) ** 2, axis=1)))
    face = np.nonzero(np.isclose(lattice_points[:, -1], centre[-1]))[0]
    face = face[face != probe]
    order_first = np.concatenate([[probe], np.setdiff1d(np.arange(len(lattice_points)), [probe])])
    values = rng.normal(size=(len(lattice_points), 1))
    reconstruction = MLSWENO(MLSWENO.Parameters(order=order, sigma_mls=sigma_mls))
    only_first = np.zeros(9)
    only_first[1] = 1.0
    fitted = {}
    for lift in (1e-12, 2e-9, 1.0):
        positions = lattice_points.copy()
        positions[face, -1] += lift / count * rng.uniform(0.5, 1.0, face.size)
        volumes = np.full(len(positions), count ** -dimension)
        fitted[lift] = reconstruction.coefficients(positions[order_first], volumes,
                                                   values[order_first], 1, only_first)[0]
    assert np.all(fitted[1e-12] == 0.0) and np.all(fitted[2e-9] == 0.0)
    assert np.all(np.isfinite(fitted[1.0])) and np.abs(fitted[1.0]).max() > 0.0


@pytest.mark.parametrize("dimension", [2, 3])
def test_a_lattice_reconstruction_does_not_depend_on_the_sign_of_round_off(dimension):
    # A lattice puts neighbours exactly on the lines (2D) and planes (3D) between the
    # one-sided stencils. Offsets of round-off size, of either sign (what sums in
    # another order leave, as across MPI ranks), must leave each such neighbour in the
    # stencils of both sides: with half-open sectors a lattice row's reconstruction
    # moved by 3.6e-5 of its values in 2D.
    rng = np.random.default_rng(dimension)
    count = {2: 24, 3: 16}[dimension]
    axes = np.meshgrid(*[(np.arange(count) + 0.5) / count] * dimension, indexing="ij")
    points = np.stack(axes, -1).reshape(-1, dimension)
    volumes = np.full(len(points), count ** -dimension)
    values = np.sin(7 * points[:, :1]) + points[:, -1:] ** 2
    reconstruction = MLSWENO(MLSWENO.Parameters(order=2))
    probe = int(np.argmin(np.sum((points - 0.5 - 0.5 / count) ** 2, axis=1)))
    first = np.concatenate([[probe], np.setdiff1d(np.arange(len(points)), [probe])])
    exact = reconstruction.coefficients(points[first], volumes, values[first], 1)[0]
    for _ in range(4):
        jittered = points + rng.choice([-1.0, 1.0], points.shape) * 1e-16
        got = reconstruction.coefficients(jittered[first], volumes, values[first], 1)[0]
        assert np.max(np.abs(got - exact)) <= 1e-9 * np.max(np.abs(exact))


def smooth_field(points):
    """sin(2 pi x) cos(2 pi y) cos(2 pi z), in as many of x, y, z as points have: (K, 1)."""
    value = np.sin(2 * np.pi * points[:, 0])
    for a in range(1, points.shape[1]):
        value = value * np.cos(2 * np.pi * points[:, a])
    return value[:, None]


def midpoint_error(count, dimension, order, seed=5, most=None):
    """Largest error of the WENO reconstruction of a smooth field at the midpoints of the
    pairs (|r_ij| < 4 dx) of the interior particles (or of ``most`` of them)."""
    rng = np.random.default_rng(seed)
    positions, volumes = lattice(count, dimension, rng, amplitude=0.2)
    reconstruction = MLSWENO(MLSWENO.Parameters(order=order))
    positions, volumes, probed = probed_first(positions, volumes, reconstruction,
                                              most or len(positions))
    values = smooth_field(positions)
    coefficients = reconstruction.coefficients(positions, volumes, values, probed)
    scale = reconstruction.scale(volumes, dimension)
    powers = reconstruction.exponents(dimension)
    spacing = volumes ** (1.0 / dimension)
    worst = 0.0
    for i in range(probed):
        d = positions - positions[i]
        r = np.sqrt((d * d).sum(axis=1))
        near = np.nonzero((r > 0) & (r < 4.0 * spacing[i]))[0]
        offsets = 0.5 * d[near]
        got = evaluate(coefficients[i], values[i], scale[i], offsets, powers)
        worst = max(worst, float(np.max(np.abs(got - smooth_field(positions[i] + offsets)))))
    return worst


# Measured orders (max error at pair midpoints, sin * cos (* cos) data, default sigma_mls):
# 1D 100->200->400: M=1 2.08, 1.91; M=2 2.89, 2.98; M=3 3.68, 4.03;
# 2D 40^2 -> 80^2:  M=1 1.79;      M=2 2.92;       M=3 3.87;
# 3D 30^3 -> 60^3 (300 interior particles): see docs/theory.md.
@pytest.mark.parametrize("dimension,order,counts,lowest", [
    (1, 1, (100, 200, 400), 1.7), (1, 2, (100, 200, 400), 2.6), (1, 3, (100, 200, 400), 3.5),
    (2, 1, (40, 80), 1.6), (2, 2, (40, 80), 2.5), (2, 3, (40, 80), 3.3),
    (3, 1, (30, 60), 1.6), (3, 2, (30, 60), 2.5), (3, 3, (30, 60), 3.3)])
def test_smooth_data_converge_at_order_m_plus_one(dimension, order, counts, lowest):
    most = 300 if dimension == 3 else None
    errors = [midpoint_error(count, dimension, order, most=most) for count in counts]
    orders = [np.log2(errors[k] / errors[k + 1]) for k in range(len(errors) - 1)]
    assert min(orders) >= lowest, (errors, orders)


def test_weno_does_not_overshoot_a_step_where_the_central_fit_does():
    rng = np.random.default_rng(2)
    positions, volumes = lattice(200, 1, rng, amplitude=0.2)
    values = np.where(positions[:, 0] < 0.5, 1.0, 0.0)[:, None]
    reconstruction = MLSWENO(MLSWENO.Parameters(order=2))
    scale = reconstruction.scale(volumes, 1)
    spacing = volumes

    def overshoot(weights):
        coefficients = reconstruction.coefficients(positions, volumes, values, len(positions),
                                                   weights)
        worst = 0.0
        for i in interior(positions, scale):
            offsets = np.array([[-0.5 * spacing[i]], [0.5 * spacing[i]]])
            got = evaluate(coefficients[i], values[i], scale[i], offsets,
                           reconstruction.exponents(1))[:, 0]
            worst = max(worst, got.max() - 1.0, -got.min())
        return worst

    weno = overshoot(None)
    central = overshoot([1.0, 0.0, 0.0])
    # Measured: WENO overshoots the unit jump by 5e-52, the central stencil alone by 0.092.
    assert weno < 1e-3
    assert central > 0.05


@pytest.fixture(scope="module")
def first_order_sod_error(tmp_path_factory):
    from sphfv import Simulation

    simulation = Simulation.from_config({"case": {"name": "sod"}, "output": {
        "directory": str(tmp_path_factory.mktemp("sod1"))}})
    simulation.run()
    exact = simulation.case.reference(simulation.equation, simulation.state.time,
                                      simulation.state.positions)
    return float(np.mean(np.abs(simulation.primitives()[:, 0] - exact["rho"])))


# RK-WENO-SPH on Sod, 400 particles, t = 0.2, the paper's constants (lambda_0 = 1e5,
# conserved variables): measured L1(rho) = 0.00744 (M = 1), 0.00840 (M = 2),
# 0.00702 (M = 3), against 0.01327 for first-order V&BM.
@pytest.mark.parametrize("order,bound", [(1, 0.0085), (2, 0.0093), (3, 0.0080)])
def test_sod_with_rk_weno_sph_stays_positive_and_beats_first_order(tmp_path, order, bound,
                                                                   first_order_sod_error):
    from sphfv import Simulation

    simulation = Simulation.from_config({
        "case": {"name": "sod"}, "reconstruction": {"name": "mls-weno", "order": order},
        "output": {"directory": str(tmp_path)}})
    simulation.run()
    primitive = simulation.primitives()
    exact = simulation.case.reference(simulation.equation, simulation.state.time,
                                      simulation.state.positions)
    error = float(np.mean(np.abs(primitive[:, 0] - exact["rho"])))
    assert primitive[:, 0].min() > 0 and primitive[:, 2].min() > 0
    assert error < bound
    assert error < 0.7 * first_order_sod_error
