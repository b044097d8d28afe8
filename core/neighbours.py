"""Cell-linked-list neighbour search, O(N), in 1, 2 or 3 dimensions.

This module is a template (see ``sphfv.core.specialise``): ``DIM`` is bound per
specialisation so the loops over coordinates unroll. ``PairSearch`` is the Python entry.

Pairs are kept once (half lists): particle i's list holds local j with
``|r_i - r_j| < support * h_ij``, ``h_ij = (h_i + h_j)/2``, found from i's own cell
(later entries only) and the cells with a larger linear index among its 3^d - 1
neighbours, and every ghost within reach (ghosts never own a list). Each unordered
local pair therefore appears in exactly one list.
"""

from __future__ import annotations

import itertools

import numpy as np
from numba import njit, prange

DIM = 0


@njit(cache=True)
def cell_keys(positions, lower, inverse_cell, ncells, keys):
    """Linear cell index of each particle, clamped into the grid."""
    for i in range(positions.shape[0]):
        key = 0
        stride = 1
        for a in range(DIM):
            c = int(np.floor((positions[i, a] - lower[a]) * inverse_cell))
            c = min(max(c, 0), ncells[a] - 1)
            key += c * stride
            stride *= ncells[a]
        keys[i] = key


@njit(cache=True)
def counting_sort(keys, ncell):
    """``start (ncell+1,)`` and ``order``: the entries of cell c are
    ``order[start[c]:start[c+1]]``, in their original order (a stable sort)."""
    start = np.zeros(ncell + 1, np.int64)
    for i in range(keys.shape[0]):
        start[keys[i] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(keys.shape[0], np.int64)
    for i in range(keys.shape[0]):
        order[fill[keys[i]]] = i
        fill[keys[i]] += 1
    return start, order


@njit(cache=True, inline="always")
def _neighbour_cell(key, offset, ncells):
    """Linear index of the cell at ``offset`` from cell ``key``, or -1 outside the grid."""
    stride = 1
    remainder = key
    result = 0
    for a in range(DIM):
        c = remainder % ncells[a] + offset[a]
        remainder //= ncells[a]
        if c < 0 or c >= ncells[a]:
            return -1
        result += c * stride
        stride *= ncells[a]
    return result


@njit(cache=True, parallel=True, error_model="numpy")
def half_pairs(positions, smoothing_length, n_local, support, ncells, keys,
               local_start, local_order, ghost_start, ghost_order, forward, full,
               neighbours, counts):
    """Fill ``neighbours (n_local, cap)`` and ``counts (n_local,)``.

    A count larger than ``cap`` means the row overflowed; the caller enlarges ``cap``
    and searches again.
    """
    cap = neighbours.shape[1]
    for s in prange(n_local):
        i = local_order[s]
        key = keys[i]
        hi = smoothing_length[i]
        k = 0
        for o in range(forward.shape[0]):
            cell = _neighbour_cell(key, forward[o], ncells)
            if cell < 0:
                continue
            first = local_start[cell]
            if o == 0:
                first = s + 1
            for t in range(first, local_start[cell + 1]):
                j = local_order[t]
                r2 = 0.0
                for a in range(DIM):
                    d = positions[j, a] - positions[i, a]
                    r2 += d * d
                reach = support * 0.5 * (hi + smoothing_length[j])
                if r2 < reach * reach and r2 > 0.0:
                    if k < cap:
                        neighbours[i, k] = j
                    k += 1
        if ghost_order.shape[0] > 0:
            for o in range(full.shape[0]):
                cell = _neighbour_cell(key, full[o], ncells)
                if cell < 0:
                    continue
                for t in range(ghost_start[cell], ghost_start[cell + 1]):
                    j = n_local + ghost_order[t]
                    r2 = 0.0
                    for a in range(DIM):
                        d = positions[j, a] - positions[i, a]
                        r2 += d * d
                    reach = support * 0.5 * (hi + smoothing_length[j])
                    if r2 < reach * reach and r2 > 0.0:
                        if k < cap:
                            neighbours[i, k] = j
                        k += 1
        counts[i] = k


def cell_offsets(dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """The zero offset then the forward half of the 3^d - 1 neighbour offsets, and all
    3^d offsets; each (n, d) int64. Forward means a larger linear cell index, with the
    first axis varying fastest."""
    everything = [tuple(reversed(o)) for o in itertools.product((-1, 0, 1), repeat=dimension)]
    def linear(offset):
        return sum(c * 3 ** a for a, c in enumerate(offset))
    forward = [o for o in everything if linear(o) > 0]
    zero = (0,) * dimension
    return (np.array([zero] + forward, dtype=np.int64).reshape(-1, dimension),
            np.array(everything, dtype=np.int64).reshape(-1, dimension))


class PairSearch:
    """Half neighbour lists of the local particles among locals and ghosts.

    Buffers are kept between calls, so a run allocates them once.
    """

    def __init__(self, dimension: int):
        from . import neighbours as template
        from .specialise import specialise

        self.dimension = dimension
        self.compiled = specialise(template, {}, {"DIM": dimension})
        self.forward, self.full = cell_offsets(dimension)
        self.capacity = 8
        self._neighbours = np.empty((0, self.capacity), np.int32)
        self._counts = np.empty(0, np.int32)

    def grid(self, positions: np.ndarray, reach: float):
        """Cell geometry covering ``positions`` with cells no smaller than ``reach``."""
        lower = positions.min(axis=0)
        extent = np.maximum(positions.max(axis=0) - lower, 0.0)
        cell = max(reach, 1e-300)
        ncells = np.maximum(np.ceil(extent / cell).astype(np.int64), 1)
        limit = 4 * positions.shape[0] + 64
        while np.prod(ncells) > limit:
            cell *= 1.25
            ncells = np.maximum(np.ceil(extent / cell).astype(np.int64), 1)
        return lower, cell, ncells

    def __call__(self, positions: np.ndarray, smoothing_length: np.ndarray, n_local: int,
                 support: float) -> tuple[np.ndarray, np.ndarray]:
        """``neighbours (n_local, cap)`` int32 and ``counts (n_local,)`` int32."""
        c = self.compiled
        reach = support * float(smoothing_length.max())
        lower, cell, ncells = self.grid(positions, reach)
        keys = np.empty(positions.shape[0], np.int64)
        c.cell_keys(positions, lower, 1.0 / cell, ncells, keys)
        ncell = int(np.prod(ncells))
        local_start, local_order = c.counting_sort(keys[:n_local], ncell)
        ghost_start, ghost_order = c.counting_sort(keys[n_local:], ncell)
        if self._counts.shape[0] < n_local:
            self._counts = np.empty(n_local, np.int32)
        counts = self._counts[:n_local]
        while True:
            if self._neighbours.shape[0] < n_local or self._neighbours.shape[1] != self.capacity:
                self._neighbours = np.empty((max(n_local, self._neighbours.shape[0]),
                                             self.capacity), np.int32)
            neighbours = self._neighbours[:n_local]
            c.half_pairs(positions, smoothing_length, n_local, support, ncells, keys,
                         local_start, local_order, ghost_start, ghost_order,
                         self.forward, self.full, neighbours, counts)
            largest = int(counts.max()) if n_local else 0
            if largest <= self.capacity:
                return neighbours, counts
            self.capacity = largest + largest // 4 + 4


def brute_force_pairs(positions: np.ndarray, smoothing_length: np.ndarray, n_local: int,
                      support: float) -> set[tuple[int, int]]:
    """Every pair (i local, j) within reach, each local pair once as (min, max): the
    O(N^2) definition the cell search is tested against."""
    pairs = set()
    for i in range(n_local):
        d = positions - positions[i]
        r = np.sqrt((d * d).sum(axis=1))
        reach = support * 0.5 * (smoothing_length[i] + smoothing_length)
        for j in np.nonzero((r < reach) & (r > 0))[0]:
            j = int(j)
            pairs.add((min(i, j), max(i, j)) if j < n_local else (i, j))
    return pairs
