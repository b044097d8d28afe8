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
def bounding_box(positions):
    """Lower and upper corners (DIM,) of the positions."""
    lower = np.empty(DIM)
    upper = np.empty(DIM)
    for a in range(DIM):
        lower[a] = positions[0, a]
        upper[a] = positions[0, a]
    for i in range(1, positions.shape[0]):
        for a in range(DIM):
            lower[a] = min(lower[a], positions[i, a])
            upper[a] = max(upper[a], positions[i, a])
    return lower, upper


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
def _neighbour_cell(x, y, z, offset, ncells):
    """Linear index of the cell at ``offset (3,)`` from cell (x, y, z), or -1 outside the
    grid (``ncells`` is padded to 3 axes with ones)."""
    x += offset[0]
    y += offset[1]
    z += offset[2]
    if x < 0 or x >= ncells[0] or y < 0 or y >= ncells[1] or z < 0 or z >= ncells[2]:
        return -1
    return x + ncells[0] * (y + ncells[1] * z)


@njit(cache=True, inline="always")
def _distance2(positions, j, xi, yi, zi):
    d = positions[j, 0] - xi
    r2 = d * d
    if DIM > 1:
        d = positions[j, 1] - yi
        r2 += d * d
    if DIM > 2:
        d = positions[j, 2] - zi
        r2 += d * d
    return r2


@njit(cache=True, parallel=True, error_model="numpy")
def half_pairs(positions, smoothing_length, n_local, support, ncells, keys,
               local_start, local_order, ghost_start, ghost_order, forward, full,
               neighbours, counts):
    """Fill ``neighbours (n_local, cap + 1)`` and ``counts (n_local,)``.

    The local particles are scanned in cell order, from copies of their positions and
    smoothing lengths sorted by cell, so that the candidates of a cell are contiguous
    in memory. A count larger than ``cap`` means the row overflowed; the caller
    enlarges ``cap`` and searches again.
    """
    # The last column is a scratch slot: candidates are written unconditionally at
    # min(k, cap), so a miss after a full row never overwrites an entry.
    cap = neighbours.shape[1] - 1
    sorted_positions = np.empty((n_local, DIM))
    sorted_h = np.empty(n_local)
    for t in prange(n_local):
        for a in range(DIM):
            sorted_positions[t, a] = positions[local_order[t], a]
        sorted_h[t] = smoothing_length[local_order[t]]
    half_reach = 0.5 * support
    for s in prange(n_local):
        i = local_order[s]
        x = keys[i] % ncells[0]
        y = (keys[i] // ncells[0]) % ncells[1]
        z = keys[i] // (ncells[0] * ncells[1])
        hi = sorted_h[s]
        xi = sorted_positions[s, 0]
        yi = sorted_positions[s, 1] if DIM > 1 else 0.0
        zi = sorted_positions[s, 2] if DIM > 2 else 0.0
        k = 0
        for o in range(forward.shape[0]):
            cell = _neighbour_cell(x, y, z, forward[o], ncells)
            if cell < 0:
                continue
            first = local_start[cell]
            if o == 0:
                first = s + 1
            for t in range(first, local_start[cell + 1]):
                r2 = _distance2(sorted_positions, t, xi, yi, zi)
                reach = half_reach * (hi + sorted_h[t])
                # Write unconditionally and advance only on a hit: no branch to
                # mispredict on the one candidate in three that is a neighbour.
                neighbours[i, min(k, cap)] = local_order[t]
                k += (r2 < reach * reach) & (r2 > 0.0)
        if ghost_order.shape[0] > 0:
            for o in range(full.shape[0]):
                cell = _neighbour_cell(x, y, z, full[o], ncells)
                if cell < 0:
                    continue
                for t in range(ghost_start[cell], ghost_start[cell + 1]):
                    j = n_local + ghost_order[t]
                    r2 = _distance2(positions, j, xi, yi, zi)
                    reach = half_reach * (hi + smoothing_length[j])
                    neighbours[i, min(k, cap)] = j
                    k += (r2 < reach * reach) & (r2 > 0.0)
        counts[i] = k


@njit(cache=True, parallel=True, error_model="numpy")
def full_lists(positions, radius, n_local, ncells, keys, start, order, full, neighbours,
               counts):
    """For each local particle i, every other particle j (local or ghost) with
    ``|r_j - r_i| <= radius[i]``, in ``neighbours (n_local, cap + 1)`` (the last column is
    scratch) and ``counts``; a count above ``cap`` means the row overflowed."""
    cap = neighbours.shape[1] - 1
    for i in prange(n_local):
        x = keys[i] % ncells[0]
        y = (keys[i] // ncells[0]) % ncells[1]
        z = keys[i] // (ncells[0] * ncells[1])
        xi = positions[i, 0]
        yi = positions[i, 1] if DIM > 1 else 0.0
        zi = positions[i, 2] if DIM > 2 else 0.0
        reach2 = radius[i] * radius[i]
        k = 0
        for o in range(full.shape[0]):
            cell = _neighbour_cell(x, y, z, full[o], ncells)
            if cell < 0:
                continue
            for t in range(start[cell], start[cell + 1]):
                j = order[t]
                r2 = _distance2(positions, j, xi, yi, zi)
                neighbours[i, min(k, cap)] = j
                k += (r2 <= reach2) & (j != i)
        counts[i] = k


def cell_offsets(dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """The zero offset then the forward half of the 3^d - 1 neighbour offsets, and all
    3^d offsets; each (n, 3) int64, padded with zeros beyond d. Forward means a larger
    linear cell index, with the first axis varying fastest."""
    everything = [tuple(reversed(o)) for o in itertools.product((-1, 0, 1), repeat=dimension)]
    def linear(offset):
        return sum(c * 3 ** a for a, c in enumerate(offset))
    forward = [o for o in everything if linear(o) > 0]
    zero = (0,) * dimension
    pad = (0,) * (3 - dimension)
    return (np.array([o + pad for o in [zero] + forward], dtype=np.int64),
            np.array([o + pad for o in everything], dtype=np.int64))


class _CellSearch:
    """What the searches share: the specialised loops, the cell grid, and list buffers
    kept between calls (a run allocates them once) that grow when a row overflows."""

    initial_capacity = 8

    def __init__(self, dimension: int):
        from . import neighbours as template
        from .specialise import specialise

        self.dimension = dimension
        self.compiled = specialise(template, {}, {"DIM": dimension})
        self.forward, self.full = cell_offsets(dimension)
        self.capacity = self.initial_capacity
        self._neighbours = np.empty((0, self.capacity + 1), np.int32)
        self._counts = np.empty(0, np.int32)

    def grid(self, positions: np.ndarray, reach: float):
        """Cell geometry covering ``positions`` with cells no smaller than ``reach``
        (larger if that would make more than about four cells per particle)."""
        lower, upper = self.compiled.bounding_box(positions)
        extent = upper - lower
        cell = max(reach, 1e-300)
        ncells = np.maximum(np.ceil(extent / cell).astype(np.int64), 1)
        limit = 4 * positions.shape[0] + 64
        while np.prod(ncells) > limit:
            cell *= 1.25
            ncells = np.maximum(np.ceil(extent / cell).astype(np.int64), 1)
        return lower, cell, ncells

    def _keys(self, positions: np.ndarray, reach: float):
        """Cell keys of the positions, the cell count and the grid shape padded to 3."""
        lower, cell, ncells = self.grid(positions, reach)
        keys = np.empty(positions.shape[0], np.int64)
        self.compiled.cell_keys(positions, lower, 1.0 / cell, ncells, keys)
        padded = np.concatenate([ncells, np.ones(3 - self.dimension, np.int64)])
        return keys, int(np.prod(ncells)), padded

    def _fill(self, n_local: int, search) -> tuple[np.ndarray, np.ndarray]:
        """Run ``search(neighbours, counts)`` until no row overflows its capacity."""
        if self._counts.shape[0] < n_local:
            self._counts = np.empty(n_local, np.int32)
        counts = self._counts[:n_local]
        while True:
            if (self._neighbours.shape[0] < n_local
                    or self._neighbours.shape[1] != self.capacity + 1):
                self._neighbours = np.empty((max(n_local, self._neighbours.shape[0]),
                                             self.capacity + 1), np.int32)
            neighbours = self._neighbours[:n_local]
            search(neighbours, counts)
            largest = int(counts.max()) if n_local else 0
            if largest <= self.capacity:
                return neighbours, counts
            self.capacity = largest + largest // 4 + 4


class PairSearch(_CellSearch):
    """Half neighbour lists of the local particles among locals and ghosts."""

    def cell_order(self, positions: np.ndarray, reach: float) -> np.ndarray:
        """The permutation that sorts particles by cell (stable within a cell)."""
        keys, ncell, _ = self._keys(positions, reach)
        return self.compiled.counting_sort(keys, ncell)[1]

    def __call__(self, positions: np.ndarray, smoothing_length: np.ndarray, n_local: int,
                 support: float) -> tuple[np.ndarray, np.ndarray]:
        """``neighbours (n_local, cap + 1)`` int32 and ``counts (n_local,)`` int32: the
        pairs within ``support * h_ij``."""
        c = self.compiled
        keys, ncell, ncells = self._keys(positions, support * float(smoothing_length.max()))
        local_start, local_order = c.counting_sort(keys[:n_local], ncell)
        ghost_start, ghost_order = c.counting_sort(keys[n_local:], ncell)
        return self._fill(n_local, lambda neighbours, counts: c.half_pairs(
            positions, smoothing_length, n_local, support, ncells, keys, local_start,
            local_order, ghost_start, ghost_order, self.forward, self.full, neighbours,
            counts))


class StencilSearch(_CellSearch):
    """Full neighbour lists with a radius per particle (reconstruction stencils)."""

    initial_capacity = 16

    def __call__(self, positions: np.ndarray, radius: np.ndarray,
                 n_local: int) -> tuple[np.ndarray, np.ndarray]:
        """``neighbours (n_local, cap + 1)`` int32 and ``counts (n_local,)``: particle i's
        neighbours within ``radius[i]`` among all M positions (itself excluded)."""
        c = self.compiled
        keys, ncell, ncells = self._keys(positions, float(radius.max()))
        start, order = c.counting_sort(keys, ncell)
        return self._fill(n_local, lambda neighbours, counts: c.full_lists(
            positions, radius, n_local, ncells, keys, start, order, self.full, neighbours,
            counts))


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
