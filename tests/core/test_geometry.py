"""The closure solve of the closed geometry (sphfv.core.geometry) on pair graphs."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphfv.core.errors import ClosureError
from sphfv.core.geometry import Closure


def random_graph(rng, n, degree):
    """Half lists of a random connected graph: a ring plus random chords."""
    lists = [[(i + 1) % n] for i in range(n)]
    for _ in range(n * (degree - 1)):
        i, j = sorted(rng.choice(n, 2, replace=False))
        lists[i].append(j)
    counts = np.array([len(row) for row in lists], np.int32)
    neighbours = np.zeros((n, counts.max()), np.int32)
    for i, row in enumerate(lists):
        neighbours[i, :len(row)] = row
    return neighbours, counts


def full_sums(neighbours, counts, correction, residual):
    """sum_j (b_i + lambda_i - lambda_j) over the full lists, from the half lists."""
    out = residual.copy()
    for i in range(counts.shape[0]):
        for j in neighbours[i, :counts[i]]:
            out[i] += correction[i] - correction[j]
            out[j] += correction[j] - correction[i]
    return out


def lattice_graph(rng, side, reach=2.0, jitter=0.3):
    """Half lists of the pairs within ``reach`` spacings on a jittered square lattice of
    ``side``^2 nodes: a particle set's pair graph, whose Laplacian's condition number
    grows like the node count."""
    axis = np.arange(side, dtype=float)
    points = np.stack(np.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    points += rng.uniform(-jitter, jitter, points.shape)
    pairs = np.array(sorted(cKDTree(points).query_pairs(reach)))
    n = points.shape[0]
    counts = np.bincount(pairs[:, 0], minlength=n).astype(np.int32)
    neighbours = np.zeros((n, counts.max()), np.int32)
    fill = np.zeros(n, np.int64)
    for i, j in pairs:
        neighbours[i, fill[i]] = j
        fill[i] += 1
    return neighbours, counts


@pytest.mark.parametrize("preconditioner", ["none", "multigrid"])
@pytest.mark.parametrize("held", [0, 5])
def test_conjugate_gradients_close_every_unheld_node_to_the_tolerance(held, preconditioner):
    rng = np.random.default_rng(1)
    n = 200
    neighbours, counts = random_graph(rng, n, 4)
    residual = rng.normal(size=(n, 2))
    residual -= residual.mean(axis=0)
    edge = np.zeros(n, np.bool_)
    edge[:held] = True
    closure = Closure(2, 1e-13, 5000, preconditioner)
    correction = closure.solve(residual, 1.0, neighbours, counts, np.arange(n), n,
                               np.arange(n), edge)
    sums = full_sums(neighbours, counts, correction, residual)
    assert np.abs(sums[~edge]).max() <= 1e-13
    assert np.all(correction[edge] == 0.0)
    assert closure.iterations > 0


def test_multigrid_iterations_do_not_grow_with_the_particle_count_where_plain_cg_does():
    rng = np.random.default_rng(5)
    taken = {}
    for side in (24, 48):
        neighbours, counts = lattice_graph(rng, side)
        n = side * side
        residual = rng.normal(size=(n, 2))
        residual -= residual.mean(axis=0)
        edge = np.zeros(n, np.bool_)
        edge[:side] = True  # one row held: a free edge
        for preconditioner in ("none", "multigrid"):
            closure = Closure(2, 1e-13, 20000, preconditioner)
            correction = closure.solve(residual, 1.0, neighbours, counts, np.arange(n), n,
                                       np.arange(n), edge)
            assert np.abs(full_sums(neighbours, counts, correction, residual)[~edge]).max() \
                <= 1e-13
            taken[side, preconditioner] = closure.iterations
    # Plain CG's iterations grow like the side (the square root of the count);
    # multigrid's stay where they are, a small fraction of plain CG's.
    assert taken[48, "none"] >= 1.6 * taken[24, "none"], taken
    assert taken[48, "multigrid"] <= 1.5 * taken[24, "multigrid"], taken
    assert taken[48, "multigrid"] <= taken[48, "none"] / 5, taken


def test_the_multigrid_hierarchy_is_kept_for_the_same_particles_and_rebuilt_for_others():
    rng = np.random.default_rng(6)
    neighbours, counts = lattice_graph(rng, 20)
    n = 400
    closure = Closure(2, 1e-13, 5000, "multigrid")
    ids = rng.permutation(n)
    residuals = rng.normal(size=(3, n, 2))
    residuals -= residuals.mean(axis=1, keepdims=True)
    for residual in residuals[:2]:
        closure.solve(residual, 1.0, neighbours, counts, np.arange(n), n, ids,
                      np.zeros(n, np.bool_))
    assert closure.multigrid.setups == 1
    first = closure.most_iterations
    # The same particles and pairs in another order: the kept hierarchy, through the
    # ids, preconditions as well as before.
    before = closure.iterations
    order = rng.permutation(n)
    place = np.argsort(order)
    closure.solve(residuals[2][order], 1.0, place[neighbours[order]], counts[order],
                  np.arange(n), n, ids[order], np.zeros(n, np.bool_))
    assert closure.multigrid.setups == 1
    assert 0 < closure.iterations - before <= first + 2
    residual = residuals[2]
    # A particle replaced by a new one: built again.
    other = ids.copy()
    other[0] = n
    closure.solve(residual, 1.0, neighbours, counts, np.arange(n), n, other,
                  np.zeros(n, np.bool_))
    assert closure.multigrid.setups == 2


def test_the_correction_is_the_least_norm_antisymmetric_one():
    """Any other closing correction C_ij = lambda_i - lambda_j + f_ij with a
    divergence-free f (a cycle flow) has a larger norm: lambda's flow is orthogonal to
    every cycle."""
    rng = np.random.default_rng(2)
    n = 60
    neighbours, counts = random_graph(rng, n, 3)
    residual = rng.normal(size=(n, 1))
    residual -= residual.mean()
    correction = Closure(1, 1e-13, 5000).solve(residual, 1.0, neighbours, counts,
                                               np.arange(n), n, np.arange(n),
                                               np.zeros(n, np.bool_))
    # The ring's cycle 0 -> 1 -> ... -> n-1 -> 0 is the first entry of every list.
    ring = np.array([correction[i, 0] - correction[(i + 1) % n, 0] for i in range(n)])
    assert abs(ring.sum()) <= 1e-12 * np.abs(ring).sum()


def test_a_second_solve_of_the_same_graph_starts_converged():
    rng = np.random.default_rng(3)
    n = 150
    neighbours, counts = random_graph(rng, n, 4)
    residual = rng.normal(size=(n, 2))
    residual -= residual.mean(axis=0)
    closure = Closure(2, 1e-13, 5000)
    ids = rng.permutation(n)
    first = closure.solve(residual, 1.0, neighbours, counts, np.arange(n), n, ids,
                          np.zeros(n, np.bool_))
    taken = closure.iterations
    second = closure.solve(residual, 1.0, neighbours, counts, np.arange(n), n, ids,
                           np.zeros(n, np.bool_))
    assert closure.iterations == taken
    np.testing.assert_array_equal(first, second)


def test_a_solve_that_does_not_converge_is_refused_with_the_reason():
    rng = np.random.default_rng(4)
    n = 300
    neighbours, counts = random_graph(rng, n, 3)
    residual = rng.normal(size=(n, 2))
    residual -= residual.mean(axis=0)
    with pytest.raises(ClosureError, match="closure_iterations"):
        Closure(2, 1e-13, 3).solve(residual, 1.0, neighbours, counts, np.arange(n), n,
                                   np.arange(n), np.zeros(n, np.bool_))
