r"""Closed pair geometry: the minimum-norm antisymmetric correction of the kernel areas.

The Vila scheme exchanges between particles i and j the flux through an *area vector*
``A_ij`` (length^(d-1) times volume^0: the kernel area is ``2 V_i V_j grad_i W_ij``). The
update of ``V_i q_i`` is exactly conservative when the areas are antisymmetric,
``A_ji = -A_ij``, and keeps a uniform state uniform when they are closed,
``sum_j A_ij = 0`` for every particle. The kernel areas are antisymmetric but not closed
on an irregular particle set (the closure residual ``b_i = sum_j A_ij`` is of order
``V_i / dx`` on a jittered lattice and at free edges).

The closed geometry adds to every pair the correction ``C_ij = lambda_i - lambda_j`` with
one vector ``lambda_i`` (d components) per particle. It is the antisymmetric correction of
least norm ``sum_pairs |C_ij|^2`` that closes every particle: the constraints
``sum_j C_ij = -b_i`` have the Lagrange condition ``C_ij = lambda_i - lambda_j``, and then

.. math::  (L \lambda)_i = \sum_j (\lambda_i - \lambda_j) = -b_i,

the graph Laplacian of the pair graph (every pair within the kernel support, a periodic
image pair joining i to the image's source). L is symmetric positive semi-definite with
the constants (per connected set of particles) as its null space, and ``sum_i b_i = 0``
by antisymmetry, so the system is consistent and conjugate gradients converge on it.
With walls a wall's image carries its source's lambda reflected (``lambda_j' = s_j'
lambda_j``, s the image's signs): per component the signed graph Laplacian, symmetric
positive semi-definite too (docs/theory.md, "Boundaries"). The solve is warm-started
from the previous correction of the same particles.

This module is a template for ``DIM`` (``sphfv.core.specialise``).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sphfv.core.errors import ClosureError
from sphfv.core.threads import PARALLEL

DIM = None  # bound per specialisation


@njit(cache=True)
def adjacency(neighbours, counts, index, n_local, offsets, columns):
    """The pair graph of the half lists as full rows over the local particles:
    ``offsets (N + 1,)`` and ``columns`` (filled up to ``offsets[N]``, sized by the
    caller as ``2 * counts.sum()``), each entry the ``index (M,)`` of the neighbour:
    ``source`` on one process without walls, where a ghost neighbour's column is its
    source particle's; with walls or across MPI ranks the neighbour's own row among
    the extended particles (whose values ``extend`` makes).
    Returns the number of entries."""
    degree = np.zeros(n_local, np.int64)
    for i in range(n_local):
        for m in range(counts[i]):
            j = neighbours[i, m]
            degree[i] += 1
            if j < n_local:
                degree[j] += 1
    offsets[0] = 0
    for i in range(n_local):
        offsets[i + 1] = offsets[i] + degree[i]
        degree[i] = offsets[i]
    for i in range(n_local):
        for m in range(counts[i]):
            j = neighbours[i, m]
            columns[degree[i]] = index[j]
            degree[i] += 1
            if j < n_local:
                columns[degree[j]] = index[i]
                degree[j] += 1
    return offsets[n_local]


@njit(cache=True, parallel=PARALLEL)
def laplacian(offsets, columns, x, out):
    """``out = L x`` on the N rows of the graph, for ``x (M, DIM)``, M >= N (the rows'
    own values first, then those of the columns beyond them: a wall's images, a
    distributed run's halo):
    ``(L x)_i = sum_j (x_i - x_j)`` over i's row."""
    for i in prange(offsets.shape[0] - 1):
        for a in range(DIM):
            out[i, a] = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = columns[k]
            for a in range(DIM):
                out[i, a] += x[i, a] - x[j, a]


@njit(cache=True, parallel=PARALLEL)
def _residual(offsets, columns, x, b, unknown, out):
    """``out = -b - L x`` on the unknown particles (zero on the others) and the largest
    |component| of it."""
    laplacian(offsets, columns, x, out)
    largest = 0.0
    for i in prange(out.shape[0]):
        for a in range(DIM):
            out[i, a] = (-b[i, a] - out[i, a]) if unknown[i] else 0.0
            largest = max(largest, abs(out[i, a]))
    return largest


@njit(cache=True)
def _store(out, s0, s1, s2):
    """``out[:DIM] = (s0, s1, s2)[:DIM]``: the per-component sums of a parallel
    reduction (numba reduces scalars, not array slots)."""
    out[0] = s0
    if DIM > 1:
        out[1] = s1
    if DIM > 2:
        out[2] = s2


@njit(cache=True, parallel=PARALLEL)
def _dots(x, y, out):
    """``out[a] = sum_i x[i, a] y[i, a]``."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for i in prange(x.shape[0]):
        s0 += x[i, 0] * y[i, 0]
        if DIM > 1:
            s1 += x[i, 1] * y[i, 1]
        if DIM > 2:
            s2 += x[i, 2] * y[i, 2]
    _store(out, s0, s1, s2)


@njit(cache=True, parallel=PARALLEL)
def _product(offsets, columns, direction, unknown, product, pap):
    """``product = L direction`` on the unknowns (zero on the held particles) and
    ``pap[a] = sum_i direction[i, a] product[i, a]`` over the rows, in one parallel
    region (``direction (M, DIM)`` as x of :func:`laplacian`)."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for i in prange(product.shape[0]):
        for a in range(DIM):
            product[i, a] = 0.0
        if unknown[i]:
            for k in range(offsets[i], offsets[i + 1]):
                j = columns[k]
                for a in range(DIM):
                    product[i, a] += direction[i, a] - direction[j, a]
        s0 += direction[i, 0] * product[i, 0]
        if DIM > 1:
            s1 += direction[i, 1] * product[i, 1]
        if DIM > 2:
            s2 += direction[i, 2] * product[i, 2]
    _store(pap, s0, s1, s2)


@njit(cache=True, parallel=PARALLEL)
def _update(x, residual, direction, product, rr, pap, rr_new):
    """The conjugate-gradient step on x and the residual, the new ``rr_new[a] =
    sum_i residual[i, a]^2``, and the largest residual component, in one parallel
    region."""
    largest = 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for i in prange(x.shape[0]):
        for a in range(DIM):
            step = rr[a] / pap[a] if pap[a] > 0.0 else 0.0
            x[i, a] += step * direction[i, a]
            residual[i, a] -= step * product[i, a]
            largest = max(largest, abs(residual[i, a]))
        s0 += residual[i, 0] * residual[i, 0]
        if DIM > 1:
            s1 += residual[i, 1] * residual[i, 1]
        if DIM > 2:
            s2 += residual[i, 2] * residual[i, 2]
    _store(rr_new, s0, s1, s2)
    return largest


@njit(cache=True, parallel=PARALLEL)
def _new_direction(residual, direction, beta):
    for i in prange(residual.shape[0]):
        for a in range(DIM):
            direction[i, a] = residual[i, a] + beta[a] * direction[i, a]


def _same(values):
    return values


def conjugate_gradients(offsets, columns, b, unknown, x, tolerance, max_iterations,
                        extend=_same, total=_same, maximum=_same, precondition=None):
    """Solve ``(L x)_i = -b_i`` on the particles with ``unknown[i]``, with x held at its
    initial value on the others (a Dirichlet condition; with none held, L is singular
    and the consistent system is solved up to a constant), for every component by
    conjugate gradients from the initial ``x (N, DIM)``, until the largest residual
    component (recomputed from x, not the recursive one) is at most ``tolerance``.
    Returns ``(iterations, largest residual)``; ``iterations > max_iterations`` means
    not converged.

    On one process without walls the columns index the rows. Otherwise ``extend``
    gives a local ``(N, DIM)`` array's values on the columns: a wall's image its
    source's reflected, and across MPI ranks the halo's from their owners, where each
    rank holds its rows and ``total`` and ``maximum`` reduce over the ranks, so that
    every rank takes the same iterations. An iteration is one extension, three
    compiled parallel regions (each a wake-up of numba's threads) and three
    reductions.

    ``precondition`` (residual ``(N, DIM)`` -> ``(N, DIM)``, symmetric positive
    definite on the unknowns, zero on the held particles) makes it preconditioned
    conjugate gradients: one more dot product and reduction per iteration."""
    residual, direction, product = np.empty_like(x), np.empty_like(x), np.empty_like(x)
    rz, pap, rr_new, rz_new = np.empty(DIM), np.empty(DIM), np.empty(DIM), np.empty(DIM)
    iterations = 0
    while True:
        largest = maximum(_residual(offsets, columns, extend(x), b, unknown, residual))
        if largest <= tolerance or iterations > max_iterations:
            return iterations, largest
        z = residual if precondition is None else precondition(residual)
        direction[:] = z
        _dots(residual, z, rz)
        rz = total(rz)
        # Restarted from the true residual whenever the recursive one says converged:
        # the recursion drifts from the true residual by round-off.
        while iterations <= max_iterations:
            iterations += 1
            _product(offsets, columns, extend(direction), unknown, product, pap)
            pap = total(pap)
            largest = maximum(_update(x, residual, direction, product, rz, pap, rr_new))
            rr_new = total(rr_new)
            if largest <= 0.5 * tolerance:
                break
            if precondition is None:
                z, rz_new = residual, rr_new
            else:
                z = precondition(residual)
                _dots(residual, z, rz_new)
                rz_new = total(rz_new)
            beta = np.where(rz > 0.0, rz_new / np.where(rz > 0.0, rz, 1.0), 0.0)
            rz = rz_new.copy()
            _new_direction(z, direction, beta)


# The multigrid preconditioner's hierarchy is built again when a solve takes more than
# this many times the iterations of the first solve it preconditioned: the particles have
# moved on from the graph it was built for.
STALE_HIERARCHY = 2.0


def _v_cycle(levels, coarse_solver, b: np.ndarray, level: int = 0) -> np.ndarray:
    """One V-cycle from zero on ``b`` through the hierarchy's ``levels`` (pyamg's, each
    with its operator A, restriction R, prolongation P and Gauss-Seidel smoothers, a
    forward sweep before and a backward one after: a symmetric cycle). pyamg's own
    cycle as a preconditioner also computes two residual norms per cycle, a third of
    its cost here."""
    here = levels[level]
    if len(levels) == 1:
        return coarse_solver(here.A, b)
    x = np.zeros_like(b)
    here.presmoother(here.A, x, b)
    coarse_b = here.R @ (b - here.A @ x)
    if level == len(levels) - 2:
        coarse_x = coarse_solver(levels[-1].A, coarse_b)
    else:
        coarse_x = _v_cycle(levels, coarse_solver, coarse_b, level + 1)
    x += here.P @ coarse_x
    here.postsmoother(here.A, x, b)
    return x


class Multigrid:
    """Smoothed-aggregation algebraic multigrid (pyamg) as the preconditioner of the
    closure's conjugate gradients: one V-cycle per component on the graph Laplacian of
    this process's particles (on several MPI ranks each rank's block, a block-Jacobi
    preconditioner). The hierarchy is kept while the particles are the same (by id) and
    it still preconditions well (:data:`STALE_HIERARCHY`)."""

    def __init__(self):
        self.setups = 0
        self._ids = None
        self._place = None
        self._cycle = None
        self._first = None

    def preconditioner(self, offsets: np.ndarray, columns: np.ndarray, unknown: np.ndarray,
                       ids: np.ndarray):
        """The function ``residual (N, d) -> (N, d)`` for this solve's graph (rows
        ``offsets``, ``columns`` as in :func:`conjugate_gradients`; ``unknown (N,)``;
        ``ids (N,)`` the particles' ids), from the kept hierarchy where it still fits."""
        n = unknown.size
        order = self._order(ids)
        if order is None:
            self._build(offsets, columns, unknown, ids)
            order = np.arange(n)
        cycle = self._cycle

        def apply(residual):
            z = np.empty_like(residual)
            if n:
                for a in range(residual.shape[1]):
                    z[order, a] = cycle(np.ascontiguousarray(residual[order, a]))
            z[~unknown] = 0.0
            return z

        return apply

    def judge(self, iterations: int) -> None:
        """Record a preconditioned solve's iterations; drop the hierarchy once solves take
        STALE_HIERARCHY times the first's."""
        if self._first is None:
            self._first = max(iterations, 1)
        elif iterations > STALE_HIERARCHY * self._first:
            self._ids = None

    def _order(self, ids: np.ndarray) -> np.ndarray | None:
        """The rows of this solve in the hierarchy's order (row k of the hierarchy is
        particle ``order[k]``), or None where the particles are not the hierarchy's."""
        if self._ids is None or ids.size != self._ids.size:
            return None
        if ids.size and (ids.max() >= self._place.size or ids.min() < 0):
            return None
        rows = self._place[ids]
        if np.any(rows < 0):
            return None
        order = np.empty_like(rows)
        order[rows] = np.arange(ids.size)
        return order

    def _build(self, offsets, columns, unknown, ids):
        import pyamg
        import scipy.sparse as sparse

        n = unknown.size
        rows = np.repeat(np.arange(n), np.diff(offsets))
        # The couplings among this process's unknowns; a held particle is its own row.
        local = columns < n
        coupled = local & unknown[rows] & unknown[np.where(local, columns, 0)]
        degree = np.where(unknown, np.diff(offsets), 1).astype(float)
        matrix = (sparse.csr_matrix((-np.ones(int(coupled.sum())),
                                     (rows[coupled], columns[coupled])), shape=(n, n))
                  + sparse.diags(degree)).tocsr()
        matrix.sum_duplicates()
        if n:
            hierarchy = pyamg.smoothed_aggregation_solver(
                matrix, B=np.ones((n, 1)), symmetry="symmetric", max_coarse=100,
                presmoother=("gauss_seidel", {"sweep": "forward"}),
                postsmoother=("gauss_seidel", {"sweep": "backward"}))
            self._cycle = lambda b: _v_cycle(hierarchy.levels, hierarchy.coarse_solver, b)
        self._ids = ids.copy()
        self._place = np.full(int(ids.max()) + 1 if n else 0, -1, np.int64)
        self._place[ids] = np.arange(n)
        self._first = None
        self.setups += 1


class Closure:
    """The closed geometry's correction ``lambda (N, d)`` for one run: solves
    ``L lambda = -b`` on the pair graph of every right-hand side, warm-started from the
    last correction of the same particles (by id); with ``preconditioner =
    "multigrid"`` by conjugate gradients preconditioned with :class:`Multigrid`."""

    def __init__(self, dimension: int, tolerance: float, max_iterations: int,
                 preconditioner: str = "none"):
        from . import geometry as template
        from .specialise import specialise

        self.dimension = dimension
        self.tolerance, self.max_iterations = tolerance, max_iterations
        self.compiled = specialise(template, {}, {"DIM": dimension})
        self._by_id = np.zeros((0, dimension))
        self.multigrid = Multigrid() if preconditioner == "multigrid" else None
        self.solves = 0
        self.iterations = 0
        self.most_iterations = 0

    def solve(self, closure: np.ndarray, scale: float, neighbours: np.ndarray,
              counts: np.ndarray, index: np.ndarray, n_local: int, ids: np.ndarray,
              edge: np.ndarray, ranks=None, extend=None) -> np.ndarray:
        """``lambda (N, d)`` for the kernel closure residuals ``closure (N, d)`` =
        ``sum_j A_ij`` on the half pair lists, with ``scale`` the largest
        ``sum_j |A_ij|``; the particles marked ``edge (N,)`` keep ``lambda = 0`` and
        are not closed (their residual is their boundary face). ``index (M,)`` maps a
        neighbour to its column: on one process without walls the ``source`` of the
        locals and ghosts (a ghost's column is its source particle's). With walls or
        across MPI ``ranks`` the columns are the rows of the extended particles
        (``index = arange(M)``) and ``extend`` gives them the locals' values: a wall's
        image its source's reflected, the halo's from their owners. Raises
        ClosureError, on every rank alike, if conjugate gradients do not reach
        ``tolerance * scale`` within ``max_iterations``."""
        offsets = np.empty(n_local + 1, np.int64)
        columns = np.empty(2 * int(counts[:n_local].sum()), np.int64)
        used = self.compiled.adjacency(neighbours, counts, index, n_local, offsets, columns)
        largest_id = int(ids.max()) + 1 if ids.size else 0
        if self._by_id.shape[0] < largest_id:
            grown = np.zeros((largest_id, self.dimension))
            grown[:self._by_id.shape[0]] = self._by_id
            self._by_id = grown
        correction = np.ascontiguousarray(self._by_id[ids])
        correction[edge] = 0.0
        limit = self.tolerance * scale
        across = {} if extend is None else {"extend": extend}
        if ranks is not None:
            across.update(total=ranks.total, maximum=ranks.maximum)
        if self.multigrid is not None:
            across["precondition"] = self.multigrid.preconditioner(
                offsets, columns[:used], ~edge, ids)
        iterations, residual = self.compiled.conjugate_gradients(
            offsets, columns[:used], closure, ~edge, correction, limit, self.max_iterations,
            **across)
        if self.multigrid is not None:
            self.multigrid.judge(iterations)
        if iterations > self.max_iterations:
            particles = n_local if ranks is None else ranks.total(n_local)
            raise ClosureError(f"closed geometry: conjugate gradients left a closure residual "
                               f"of {residual:.3g} (allowed {limit:.3g}) after "
                               f"{self.max_iterations} iterations on {particles} particles; "
                               f"raise [scheme] closure_iterations or closure_tolerance")
        self._by_id[ids] = correction
        self.solves += 1
        self.iterations += iterations
        self.most_iterations = max(self.most_iterations, iterations)
        return correction
