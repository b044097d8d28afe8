"""Moving-least-squares WENO fits (paper eqs. 12-21): a template for
``sphfv.core.specialise`` with the constants ``DIM`` and ``ORDER`` bound.

For each local particle i and each of its stencils (the central one, |r_ij| <= h, then
the one-sided sectors within 2h: 8 sectors of 45 degrees in 2D, left and right in 1D)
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

DIM = 0
ORDER = 0


@njit(cache=True)
def coefficient_count():
    """Unknowns of one fit: monomials of degree 1..ORDER in DIM variables."""
    if DIM == 1:
        return ORDER
    return (ORDER + 1) * (ORDER + 2) // 2 - 1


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
def basis(x, y, row, out):
    """Monomials x^a y^b, a + b = 1..ORDER, ordered by degree then by b."""
    k = 0
    for degree in range(1, ORDER + 1):
        if DIM == 1:
            out[row, k] = power(x, degree)
            k += 1
        else:
            for b in range(degree + 1):
                out[row, k] = power(x, degree - b) * power(y, b)
                k += 1


@njit(cache=True, inline="always")
def in_stencil(s, x, y, distance):
    """Whether a neighbour at scaled offset (x, y) belongs to stencil s."""
    if s == 0:
        return distance <= 1.0
    if distance > 2.0:
        return False
    if DIM == 1:
        return (x < 0.0) if s == 1 else (x > 0.0)
    angle = math.atan2(y, x)
    if angle < 0.0:
        angle += 2.0 * math.pi
    sector = min(int(angle / (0.25 * math.pi)), 7)
    return sector == s - 1


@njit(cache=True)
def least_squares(matrix, rows, rhs, columns, solution, work):
    """Solve min |matrix[:rows] x - rhs[:rows]| for every column of rhs by Householder
    QR, in place. Returns False if the matrix is rank deficient."""
    unknowns = matrix.shape[1]
    largest = 0.0
    for col in range(unknowns):
        norm = 0.0
        for r in range(col, rows):
            norm += matrix[r, col] * matrix[r, col]
        norm = math.sqrt(norm)
        if norm == 0.0:
            return False
        alpha = -norm if matrix[col, col] >= 0.0 else norm
        for r in range(col, rows):
            work[r] = matrix[r, col]
        work[col] -= alpha
        length = 0.0
        for r in range(col, rows):
            length += work[r] * work[r]
        matrix[col, col] = alpha
        largest = max(largest, abs(alpha))
        if length > 0.0:
            for other in range(col + 1, unknowns):
                dot = 0.0
                for r in range(col, rows):
                    dot += work[r] * matrix[r, other]
                factor = 2.0 * dot / length
                for r in range(col, rows):
                    matrix[r, other] -= factor * work[r]
            for v in range(columns):
                dot = 0.0
                for r in range(col, rows):
                    dot += work[r] * rhs[r, v]
                factor = 2.0 * dot / length
                for r in range(col, rows):
                    rhs[r, v] -= factor * work[r]
    for col in range(unknowns):
        if abs(matrix[col, col]) < 1e-10 * largest:
            return False
    for v in range(columns):
        for col in range(unknowns - 1, -1, -1):
            value = rhs[col, v]
            for other in range(col + 1, unknowns):
                value -= matrix[col, other] * solution[other, v]
            solution[col, v] = value / matrix[col, col]
    return True


@njit(cache=True, parallel=True)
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
        offsets = np.empty((capacity, 2))
        distance = np.empty(capacity)
        matrix = np.empty((capacity, ncoef))
        rhs = np.empty((capacity, nv))
        work = np.empty(capacity)
        fitted = np.empty((nstencil, ncoef, nv))
        smoothness = np.empty((nstencil, nv))
        valid = np.empty(nstencil, np.bool_)
        for i in range(c * n_local // chunks, (c + 1) * n_local // chunks):
            h = scale[i]
            count = counts[i]
            for k in range(count):
                j = neighbours[i, k]
                x = (positions[j, 0] - positions[i, 0]) / h
                y = (positions[j, 1] - positions[i, 1]) / h if DIM > 1 else 0.0
                offsets[k, 0] = x
                offsets[k, 1] = y
                distance[k] = math.sqrt(x * x + y * y)
            for s in range(nstencil):
                rows = 0
                for k in range(count):
                    if in_stencil(s, offsets[k, 0], offsets[k, 1], distance[k]):
                        basis(offsets[k, 0], offsets[k, 1], rows, matrix)
                        j = neighbours[i, k]
                        for v in range(nv):
                            rhs[rows, v] = values[j, v] - values[i, v]
                        rows += 1
                valid[s] = rows > ncoef + 1 and least_squares(
                    matrix, rows, rhs, nv, fitted[s], work)
                if valid[s]:
                    for v in range(nv):
                        total = 0.0
                        for m in range(ncoef):
                            total += fitted[s, m, v] * fitted[s, m, v]
                        smoothness[s, v] = total
            for v in range(nv):
                normaliser = 0.0
                for s in range(nstencil):
                    if valid[s]:
                        normaliser += weights[s] / (epsilon + smoothness[s, v]) ** exponent
                for m in range(ncoef):
                    combined = 0.0
                    if normaliser > 0.0:
                        for s in range(nstencil):
                            if valid[s]:
                                omega = weights[s] / (epsilon + smoothness[s, v]) ** exponent
                                combined += omega * fitted[s, m, v]
                        combined /= normaliser
                    out[i, m + ncoef * v] = combined


@njit(cache=True, parallel=True)
def local_bounds(values, columns, relaxation, n_local, neighbours, counts, lower, upper):
    """Bounds of ``values[:, columns]`` over each local particle and its stencil
    neighbours, widened by ``relaxation`` times their range: ``lower``/``upper``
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
            margin = relaxation * (largest - smallest)
            lower[i, k] = smallest - margin
            upper[i, k] = largest + margin
