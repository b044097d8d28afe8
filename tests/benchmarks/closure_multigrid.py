"""Would algebraic multigrid make the closed geometry's solve cheap enough?

    python -m pip install pyamg          # not a dependency of sphfv
    python tests/benchmarks/closure_multigrid.py --per-axis 100 316

The closed geometry solves ``L lambda = -b`` with L the graph Laplacian of the pair
graph (docs/theory.md, "Pair geometry and particle motion"). This builds that graph for
a periodic unit square of ``n^2`` particles on a lattice jittered by up to 0.3 spacings,
with every pair closer than 4 spacings a link (the cubic spline's support at
sigma = 2, about 50 neighbours), and for a random right-hand side with zero sum it
times pyamg's smoothed-aggregation and Ruge-Stuben hierarchies used as preconditioners
of conjugate gradients to 1e-13 relative: setup, iterations, solve, and one product
with L for scale. The figures are wall seconds; compare them with a right-hand side of
the same N from tests/benchmarks/bench_vila.py.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.sparse as sparse
from scipy.spatial import cKDTree


def laplacian(per_axis: int, rng) -> sparse.csr_matrix:
    spacing = 1.0 / per_axis
    axis = (np.arange(per_axis) + 0.5) * spacing
    positions = np.stack(np.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    positions = (positions + rng.uniform(-0.3, 0.3, positions.shape) * spacing) % 1.0
    pairs = cKDTree(positions, boxsize=1.0).query_pairs(4 * spacing, output_type="ndarray")
    n = positions.shape[0]
    adjacency = sparse.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                                  shape=(n, n)).tocsr()
    adjacency = adjacency + adjacency.T
    return (sparse.diags(np.asarray(adjacency.sum(axis=1)).ravel()) - adjacency).tocsr()


def main() -> None:
    try:
        import pyamg
    except ImportError:
        raise SystemExit("this benchmark needs pyamg: python -m pip install pyamg") from None
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-axis", type=int, nargs="+", default=[100, 316])
    arguments = parser.parse_args()
    rng = np.random.default_rng(1)
    for per_axis in arguments.per_axis:
        matrix = laplacian(per_axis, rng)
        n = matrix.shape[0]
        rhs = rng.standard_normal(n)
        rhs -= rhs.mean()
        start = time.perf_counter()
        matrix @ rhs
        product = time.perf_counter() - start
        print(f"N = {n}, {matrix.nnz / n:.1f} entries per row, one product with L "
              f"{product:.4f} s", flush=True)
        for label, build in (
                ("smoothed aggregation", lambda: pyamg.smoothed_aggregation_solver(
                    matrix, B=np.ones((n, 1)))),
                ("Ruge-Stuben", lambda: pyamg.ruge_stuben_solver(matrix))):
            start = time.perf_counter()
            hierarchy = build()
            setup = time.perf_counter() - start
            residuals: list[float] = []
            start = time.perf_counter()
            solution = hierarchy.solve(rhs, tol=1e-13, accel="cg", residuals=residuals,
                                       maxiter=500)
            solve = time.perf_counter() - start
            reached = np.abs(rhs - matrix @ solution).max() / np.abs(rhs).max()
            print(f"  {label}: {len(hierarchy.levels)} levels, setup {setup:.3f} s, "
                  f"{len(residuals) - 1} iterations, solve {solve:.3f} s "
                  f"({solve / product:.0f} products), reached {reached:.1e}", flush=True)


if __name__ == "__main__":
    main()
