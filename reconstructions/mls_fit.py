"""Moving-least-squares WENO fits (paper eqs. 12-21): a template for
``sphfv.core.specialise`` with the constants ``DIM`` and ``ORDER`` bound.

For each local particle i and each of its stencils (the central one, |r_ij| <= h, then
the one-sided sectors within 2h: left and right in 1D, 8 sectors of 45 degrees in 2D,
the 8 octants in 3D)
the rescaled Taylor coefficients of ``u(x) = u_i + sum_m w_m phi_m((x - x_i)/h)`` are
fitted to the neighbours' values by least squares (Householder QR of the scaled basis,
so the fit is as well conditioned as the basis itself), and combined with the nonlinear
WENO weights ``omega_s ~ lambda_s / (epsilon + sigma_s)^r``,
``sigma_s = sum_m w_{m,s}^2``, per variable. A stencil with no more particles than the
polynomial has coefficients (n_s <= n_c, the paper's condition n_s > n_c), or whose fit
is rank deficient, is dropped.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphfv.core.threads import PARALLEL

DIM = 0
ORDER = 0
# Reassociation lets LLVM vectorise the fits' dot products over a stencil's rows; no flag
# that assumes finite values, so NaN still reaches the admissibility check.
REDUCTIONS = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True)
def coefficient_count():
    """Unknowns of one fit: monomials of degree 1..ORDER in DIM variables."""
    if DIM == 1:
        return ORDER
    if DIM == 2:
        return (ORDER + 1) * (ORDER + 2) // 2 - 1
    return (ORDER + 1) * (ORDER + 2) * (ORDER + 3) // 6 - 1


@njit(cache=True)
def stencil_count():
    return 3 if DIM == 1 else 9


@njit(cache=True, inline="always")
def power(x, n):
    result = 1.0
    for _ in range(n):
        result *= x
    return result


@njit(cache=True, inline="always")
def basis(x, y, z, row, out):
    """Monomials x^a y^b z^c, a + b + c = 1..ORDER, ordered by degree, then by c, then
    by b (so the 2D order is the 3D one without z), into column ``row`` of
    ``out (ncoef, rows)``."""
    k = 0
    for degree in range(1, ORDER + 1):
        for c in range(degree + 1 if DIM > 2 else 1):
            for b in range(degree - c + 1 if DIM > 1 else 1):
                out[k, row] = power(x, degree - b - c) * power(y, b) * power(z, c)
                k += 1


# Scaled offsets within this of an octant's bounding plane count on both of its sides,
# and neighbours within this beyond h or 2 h as inside the stencil: lattices put
# neighbours exactly on those planes and spheres, where round-off would pick.
EDGE_TOLERANCE = 1e-9
# The octants 1 + [x < 0] + 2 [y < 0] + 4 [z < 0] on the negative side of x, y, z.
NEGATIVE_SIDE = (0b10101010, 0b11001100, 0b11110000)
# A basis column whose part independent of the earlier columns has a root mean square
# over a stencil's rows below this (offsets in units of h_mls, so a monomial of degree k
# in units of h_mls^k) has no extent: the stencil lies on a plane or line through
# particle i, up to round-off or EDGE_TOLERANCE. The fits' own rank tests are relative
# (QR's to the largest column, the normal equations' after equilibrating every column
# to unit norm) and take such a column of round-off for a direction, whose derivative
# is then round-off divided by round-off: a free end's outward octants, which hold only
# the end layer's particles, amplified a planar shock tube's round-off to 3e-3
# (tests/reconstructions/test_mls_weno.py).
NEGLIGIBLE_EXTENT = 1e-6


@njit(cache=True, inline="always")
def sector(x, y):
    """The 2D sector s = 1..8 of the angle of (x, y), [(s-1) pi/4, s pi/4), as the bit
    s - 1, found by comparisons (atan2 for each of ~200 neighbours cost a third of the
    fit)."""
    if y >= 0.0:
        if x > 0.0:
            return 1 if y < x else 2
        return 4 if y > -x else 8
    if x < 0.0:
        return 16 if -y < -x else 32
    return 64 if -y > x else 128


@njit(cache=True, inline="always")
def sectors(x, y, z):
    """The one-sided stencils of a neighbour at scaled offset (x, y, z), as a bit mask
    (bit s - 1 set for stencil s = 1, 2, ...): left or right in 1D; in 2D the 45-degree
    sectors of its angle, in 3D the octants 1 + [x < 0] + 2 [y < 0] + 4 [z < 0]; a
    neighbour within EDGE_TOLERANCE of the lines or planes between them is in the
    stencils on both sides. Lattices put many neighbours on those lines and planes;
    with half-open sectors round-off in their offsets, once particles move, picks their
    side: the lattice's symmetries broke by 4e-3 in a planar shock tube in 3D, and in 2D
    a sum in another order (the pairs of two MPI ranks) moved a reconstruction on a
    lattice row by 3.6e-5 (docs/theory.md)."""
    if DIM == 1:
        return 1 if x < 0.0 else 2
    if DIM == 2:
        # The sectors of the offset turned by the angle that moves it EDGE_TOLERANCE
        # across a line through the origin, either way (first order in the angle: the
        # comparisons do not see the length).
        turn = EDGE_TOLERANCE / max(math.sqrt(x * x + y * y), EDGE_TOLERANCE)
        return (sector(x, y) | sector(x - turn * y, y + turn * x)
                | sector(x + turn * y, y - turn * x))
    # Bit s - 1 of an octant s with a negative offset along axis a is set in
    # NEGATIVE_SIDE[a]; a clear side rules out the octants across it.
    mask = 255
    for axis in range(3):
        offset = x if axis == 0 else (y if axis == 1 else z)
        if offset >= EDGE_TOLERANCE:
            mask &= 255 ^ NEGATIVE_SIDE[axis]
        elif offset <= -EDGE_TOLERANCE:
            mask &= NEGATIVE_SIDE[axis]
    return mask


@njit(cache=True, inline="always")
def negligible(norm, rows):
    """Whether a basis column's independent part, of Euclidean ``norm`` over ``rows``
    rows, has no extent (NEGLIGIBLE_EXTENT)."""
    return not norm >= NEGLIGIBLE_EXTENT * math.sqrt(rows)


@njit(cache=True, inline="always")
def reflect(vector, length, first, rows, b):
    """Apply the Householder reflection I - 2 v v^T / |v|^2 (v = vector[first:rows],
    |v|^2 = length) to b[first:rows] in place."""
    dot = 0.0
    for r in range(first, rows):
        dot += vector[r] * b[r]
    factor = 2.0 * dot / length
    for r in range(first, rows):
        b[r] -= factor * vector[r]


@njit(cache=True, fastmath=REDUCTIONS)
def least_squares(matrix, rows, rhs, columns, solution, work):
    """Solve min |A x - b| for the ``rows`` equations stored transposed, ``matrix
    (unknowns, rows)`` = A^T and ``rhs (columns, rows)`` = B^T (so that every sweep runs
    over contiguous memory), by Householder QR in place. ``solution (unknowns,
    columns)``. Returns False if A is rank deficient."""
    unknowns = matrix.shape[0]
    largest = 0.0
    for col in range(unknowns):
        a = matrix[col]
        norm = 0.0
        for r in range(col, rows):
            norm += a[r] * a[r]
        norm = math.sqrt(norm)
        if norm == 0.0:
            return False
        alpha = -norm if a[col] >= 0.0 else norm
        for r in range(col, rows):
            work[r] = a[r]
        work[col] -= alpha
        length = 0.0
        for r in range(col, rows):
            length += work[r] * work[r]
        a[col] = alpha
        largest = max(largest, abs(alpha))
        if length > 0.0:
            for other in range(col + 1, unknowns):
                reflect(work, length, col, rows, matrix[other])
            for v in range(columns):
                reflect(work, length, col, rows, rhs[v])
    for col in range(unknowns):
        if abs(matrix[col, col]) < 1e-10 * largest or negligible(abs(matrix[col, col]), rows):
            return False
    for v in range(columns):
        for col in range(unknowns - 1, -1, -1):
            value = rhs[v, col]
            for other in range(col + 1, unknowns):
                value -= matrix[other, col] * solution[other, v]
            solution[col, v] = value / matrix[col, col]
    return True


@njit(cache=True, fastmath=REDUCTIONS)
def normal_equations(matrix, rows, rhs, columns, solution, gram, scaling):
    """Solve the same least-squares problem as ``least_squares`` through the normal
    equations of the column-equilibrated matrix, by Cholesky: about a fifth of the
    work of QR, and accurate while cond(A)^2 eps is small: measured worst errors on
    polynomials of degree M from every stencil are 1.1e-13 (M = 2, 2D) here against
    1.6e-11 (M = 3, 2D; 6.8e-14 with QR), so M = 3 keeps QR.
    ``gram (unknowns, unknowns + columns)`` is work space. False if rank deficient."""
    unknowns = matrix.shape[0]
    for a in range(unknowns):
        norm = 0.0
        for r in range(rows):
            norm += matrix[a, r] * matrix[a, r]
        if negligible(math.sqrt(norm), rows):
            return False
        scaling[a] = 1.0 / math.sqrt(norm)
    for a in range(unknowns):
        for b in range(a + 1):
            dot = 0.0
            for r in range(rows):
                dot += matrix[a, r] * matrix[b, r]
            gram[a, b] = dot * scaling[a] * scaling[b]
        for v in range(columns):
            dot = 0.0
            for r in range(rows):
                dot += matrix[a, r] * rhs[v, r]
            gram[a, unknowns + v] = dot * scaling[a]
    smallest = 1.0
    for a in range(unknowns):
        diagonal = gram[a, a]
        for b in range(a):
            diagonal -= gram[a, b] * gram[a, b]
        if diagonal <= 1e-12 or negligible(math.sqrt(diagonal) / scaling[a], rows):
            return False
        smallest = min(smallest, diagonal)
        diagonal = math.sqrt(diagonal)
        gram[a, a] = diagonal
        for c in range(a + 1, unknowns):
            value = gram[c, a]
            for b in range(a):
                value -= gram[c, b] * gram[a, b]
            gram[c, a] = value / diagonal
    for v in range(columns):
        for a in range(unknowns):
            value = gram[a, unknowns + v]
            for b in range(a):
                value -= gram[a, b] * solution[b, v]
            solution[a, v] = value / gram[a, a]
        for a in range(unknowns - 1, -1, -1):
            value = solution[a, v]
            for b in range(a + 1, unknowns):
                value -= gram[b, a] * solution[b, v]
            solution[a, v] = value / gram[a, a]
        for a in range(unknowns):
            solution[a, v] *= scaling[a]
    return True


@njit(cache=True, inline="always")
def combine(fitted, smoothness, valid, weights, epsilon, exponent, omega, out):
    """The WENO combination (eqs. 18-20) of the valid fits ``fitted (stencils, ncoef,
    nv)`` into ``out (ncoef * nv,)``; zero (first order) if no stencil is valid."""
    nstencil, ncoef, nv = fitted.shape
    for v in range(nv):
        normaliser = 0.0
        for s in range(nstencil):
            omega[s] = weights[s] / (epsilon + smoothness[s, v]) ** exponent if valid[s] else 0.0
            normaliser += omega[s]
        for m in range(ncoef):
            combined = 0.0
            for s in range(nstencil):
                combined += omega[s] * fitted[s, m, v] if valid[s] else 0.0
            out[m + ncoef * v] = combined / normaliser if normaliser > 0.0 else 0.0


@njit(cache=True)
def combine_all(fitted, smoothness, valid, weights, epsilon, exponent, out):
    """``combine`` for many particles (fitted (N, stencils, ncoef, nv), ...): the weights'
    share of the reconstruction's cost, for the benchmark."""
    omega = np.empty(fitted.shape[1])
    for i in range(fitted.shape[0]):
        combine(fitted[i], smoothness[i], valid[i], weights, epsilon, exponent, omega, out[i])


@njit(cache=True, parallel=PARALLEL)
def weno_coefficients(positions, scale, values, n_local, neighbours, counts, weights,
                      epsilon, exponent, out):
    """WENO-combined coefficients of every local particle.

    positions (M, DIM); scale (M,) = h_mls; values (M, nv) the reconstructed variables;
    neighbours/counts the lists within 2 h_mls; weights (stencils,) the linear weights
    lambda_s; out (n_local, ncoef * nv), coefficient m of variable v at m + ncoef v.
    """
    ncoef = coefficient_count()
    nstencil = stencil_count()
    nv = values.shape[1]
    capacity = neighbours.shape[1]
    chunks = min(n_local, 64)
    for c in prange(chunks):
        offsets = np.empty((capacity, 3))
        distance = np.empty(capacity)
        masks = np.empty(capacity, np.int64)
        members = np.empty(capacity * (nstencil - 1), np.int64)
        first = np.empty(nstencil + 1, np.int64)
        cursor = np.empty(nstencil + 1, np.int64)
        matrix = np.empty((ncoef, capacity))
        rhs = np.empty((nv, capacity))
        work = np.empty(capacity)
        gram = np.empty((ncoef, ncoef + nv))
        scaling = np.empty(ncoef)
        fitted = np.empty((nstencil, ncoef, nv))
        smoothness = np.empty((nstencil, nv))
        valid = np.empty(nstencil, np.bool_)
        omega = np.empty(nstencil)
        for i in range(c * n_local // chunks, (c + 1) * n_local // chunks):
            h = scale[i]
            count = counts[i]
            for k in range(count):
                j = neighbours[i, k]
                x = (positions[j, 0] - positions[i, 0]) / h
                y = (positions[j, 1] - positions[i, 1]) / h if DIM > 1 else 0.0
                z = (positions[j, 2] - positions[i, 2]) / h if DIM > 2 else 0.0
                offsets[k, 0] = x
                offsets[k, 1] = y
                offsets[k, 2] = z
                distance[k] = math.sqrt(x * x + y * y + z * z)
                masks[k] = sectors(x, y, z)
            # Bucket the neighbours by one-sided stencil (a counting sort), so that each
            # fit reads only its own rows: stencil s holds members[first[s]:first[s+1]].
            for s in range(nstencil + 1):
                first[s] = 0
            for k in range(count):
                if distance[k] <= 2.0 + EDGE_TOLERANCE:
                    for s in range(1, nstencil):
                        first[s] += (masks[k] >> (s - 1)) & 1
            total = 0
            for s in range(nstencil):
                size = first[s]
                first[s] = total
                cursor[s] = total
                total += size
            first[nstencil] = total
            for k in range(count):
                if distance[k] <= 2.0 + EDGE_TOLERANCE:
                    for s in range(1, nstencil):
                        if (masks[k] >> (s - 1)) & 1:
                            members[cursor[s]] = k
                            cursor[s] += 1
            for s in range(nstencil):
                rows = 0
                if s == 0:
                    for k in range(count):
                        if distance[k] <= 1.0 + EDGE_TOLERANCE:
                            basis(offsets[k, 0], offsets[k, 1], offsets[k, 2], rows, matrix)
                            j = neighbours[i, k]
                            for v in range(nv):
                                rhs[v, rows] = values[j, v] - values[i, v]
                            rows += 1
                else:
                    for t in range(first[s], first[s + 1]):
                        k = members[t]
                        basis(offsets[k, 0], offsets[k, 1], offsets[k, 2], rows, matrix)
                        j = neighbours[i, k]
                        for v in range(nv):
                            rhs[v, rows] = values[j, v] - values[i, v]
                        rows += 1
                if ORDER <= 2:
                    valid[s] = rows > ncoef + 1 and normal_equations(
                        matrix, rows, rhs, nv, fitted[s], gram, scaling)
                else:
                    valid[s] = rows > ncoef + 1 and least_squares(
                        matrix, rows, rhs, nv, fitted[s], work)
                if valid[s]:
                    for v in range(nv):
                        total = 0.0
                        for m in range(ncoef):
                            total += fitted[s, m, v] * fitted[s, m, v]
                        smoothness[s, v] = total
            combine(fitted, smoothness, valid, weights, epsilon, exponent, omega, out[i])


RELATIVE_FLOOR = 1e-6


@njit(cache=True, parallel=PARALLEL)
def local_bounds(values, columns, relaxation, n_local, neighbours, counts, lower, upper):
    """Bounds of ``values[:, columns]`` over each local particle and its stencil
    neighbours, widened by ``relaxation`` times their range plus ``RELATIVE_FLOOR``
    times their magnitude: ``lower``/``upper``
    (n_local, len(columns))."""
    for i in prange(n_local):
        for k in range(columns.shape[0]):
            v = columns[k]
            smallest = values[i, v]
            largest = values[i, v]
            for m in range(counts[i]):
                value = values[neighbours[i, m], v]
                smallest = min(smallest, value)
                largest = max(largest, value)
            # The floor keeps round-off of a uniform field (a uniform density under an
            # Alfven wave, measured: every midpoint rejected, order 0.4) from counting
            # as an overshoot; it is far below any excursion the bound is meant to catch.
            margin = relaxation * (largest - smallest) + RELATIVE_FLOOR * max(
                abs(largest), abs(smallest))
            lower[i, k] = smallest - margin
            upper[i, k] = largest + margin
