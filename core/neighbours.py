"""Cell-linked-list neighbour search, O(N), in 1, 2 or 3 dimensions.

This module is a template (see ``sphfv.core.specialise``): ``DIM`` is bound per
specialisation so the loops over coordinates unroll. ``PairSearch`` is the Python entry.

Pairs are kept once (half lists): particle i's list holds local j with
``|r_i - r_j| < support * h_ij`` (up to the margin ``INSIDE``), ``h_ij = (h_i + h_j)/2``,
found from i's own cell
(later entries only) and the cells within reach with a larger linear index, and every
ghost within reach (ghosts never own a list). Each unordered
local pair therefore appears in exactly one list.

The cells x-SPAN .. x+SPAN of a row have consecutive keys, so with the particles copied
in cell order the candidates of a row are one contiguous range: a search scans
(2 SPAN + 1)^(d-1) ranges (a half search 1 + ((2 SPAN + 1)^(d-1) - 1)/2) rather than
single cells, with the positions one array per axis (docs/performance.md, "Design
measurements").
"""

from __future__ import annotations

import itertools

import numpy as np
from numba import njit, prange

from sphfv.core.threads import PARALLEL, chunk_count

DIM = 0
# A pair within 1e-8 (relative, in r^2) of the support counts as outside, where the
# kernel's gradient is below 1e-16 of its largest anyway: a lattice puts pairs exactly
# there, and the offset to a periodic image, (x_k + shift) - x_i, is not exactly the
# negative of (x_i - shift) - x_k (nor that to a wall's image, x_i - (2c - x_k), that of
# x_k - (2c - x_i)), so round-off kept such a pair in one particle's list and not in its
# partner's, which made the closed geometry's graph Laplacian unsymmetric and its
# conjugate gradients diverge: 768 one-sided pairs on sedov-3d at dx = 0.15 with no
# margin, and with a margin of 1e-12 one pair at a wall of woodward-colella (ADER, 800
# particles) after 1,131 steps, when round-off had moved the lattice's volumes and
# positions by 5e-12 and the pair back into the band.
INSIDE = 1.0 - 1e-8
# Cells are 1/SPAN of the reach, so a particle's candidates lie in the rows of 2 SPAN + 1
# cells within SPAN rows of its own: with SPAN = 2 a half search in 2D tests about 50
# candidates per particle instead of 72, the fastest of SPAN = 1, 2, 3
# (docs/performance.md, "Design measurements").
SPAN = 2


@njit(cache=True, parallel=PARALLEL)
def cell_keys(positions, lower, inverse_cell, ncells, keys):
    """Linear cell index of each particle, clamped into the grid."""
    for i in prange(positions.shape[0]):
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
    """Lower and upper corners (DIM,) of the positions (the origin, for none: a rank
    without particles)."""
    lower = np.zeros(DIM)
    upper = np.zeros(DIM)
    if positions.shape[0] == 0:
        return lower, upper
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


@njit(cache=True, parallel=PARALLEL)
def sorted_positions(positions, order):
    """Positions (DIM, M) in the order ``order``: the candidates of a row of cells are
    then contiguous in memory, one array per axis."""
    out = np.empty((DIM, order.shape[0]))
    for t in prange(order.shape[0]):
        for a in range(DIM):
            out[a, t] = positions[order[t], a]
    return out


@njit(cache=True, parallel=PARALLEL)
def _cell_sorted(positions, smoothing_length, scale, local_order, ghost_order):
    """The particle index of each position in cell order (locals, then ghosts), the
    positions (DIM, M) and ``scale * smoothing_length`` (M,) in that order."""
    n_local = local_order.shape[0]
    sorted_index = np.empty(positions.shape[0], np.int32)
    reach = np.empty(positions.shape[0])
    # Loops, not array expressions: those take seconds to compile.
    for t in prange(positions.shape[0]):
        sorted_index[t] = local_order[t] if t < n_local else n_local + ghost_order[t - n_local]
        reach[t] = scale * smoothing_length[sorted_index[t]]
    return sorted_index, sorted_positions(positions, sorted_index), reach


@njit(cache=True, inline="always")
def _row(key, x, y, z, row, ncells):
    """First and one-past-last cell of the row at offset ``row (2,)`` (along the second
    and third axes) from cell (x, y, z), cells x-SPAN .. x+SPAN clamped to the grid; an
    empty range outside the grid. The cells of a row are consecutive keys, so their
    particles are one contiguous range of a cell-sorted array."""
    yy = y + row[0]
    zz = z + row[1]
    if yy < 0 or yy >= ncells[1] or zz < 0 or zz >= ncells[2]:
        return 0, 0
    base = key + ncells[0] * (row[0] + ncells[1] * row[1])
    return base + max(x - SPAN, 0) - x, base + min(x + SPAN, ncells[0] - 1) - x + 1


@njit(cache=True, inline="always")
def _axes(ordered):
    """The rows of ``ordered (DIM, M)`` as three vectors (repeated beyond DIM, unread)."""
    return ordered[0], ordered[min(1, DIM - 1)], ordered[min(2, DIM - 1)]


@njit(cache=True, inline="always")
def _distance2(x, y, z, t, xi, yi, zi):
    d = x[t] - xi
    r2 = d * d
    if DIM > 1:
        d = y[t] - yi
        r2 += d * d
    if DIM > 2:
        d = z[t] - zi
        r2 += d * d
    return r2


@njit(cache=True, inline="always")
def _half_candidates(first, last, x, y, z, reach, index, xi, yi, zi, reach_i, row, k):
    """Append to ``row`` the candidates ``first .. last-1`` (cell-sorted) within reach of
    particle (xi, yi, zi); ``k`` entries are already there; returns the new count.

    Unsigned indices: numba then drops the negative-index wraparound from every load
    and store (docs/performance.md, "Design measurements")."""
    # The last entry of a row is a scratch slot: candidates are written unconditionally
    # at min(k, cap), so a miss after a full row never overwrites an entry.
    cap = row.shape[0] - 1
    t = np.uint64(first)
    end = np.uint64(last)
    while t < end:
        r2 = _distance2(x, y, z, t, xi, yi, zi)
        both = reach_i + reach[t]
        # Write unconditionally and advance only on a hit: no branch to mispredict on
        # the one candidate in three that is a neighbour.
        row[min(k, cap)] = index[t]
        k += (r2 < both * both * INSIDE) & (r2 > 0.0)
        t += np.uint64(1)
    return k


@njit(cache=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def half_pairs_chunk(c, chunks, ordered, sorted_reach, sorted_index, n_local, ncells, keys,
                     local_start, ghost_start, forward, rows, neighbours, counts):
    """Chunk c of the local particles in cell order (see ``half_pairs``)."""
    x, y, z = _axes(ordered)
    has_ghosts = sorted_index.shape[0] > n_local
    for s in range(c * n_local // chunks, (c + 1) * n_local // chunks):
        i = sorted_index[s]
        key = keys[i]
        cx = key % ncells[0]
        cy = (key // ncells[0]) % ncells[1]
        cz = key // (ncells[0] * ncells[1])
        reach_i = sorted_reach[s]
        row = neighbours[i]
        k = 0
        for o in range(forward.shape[0]):
            first, last = _row(key, cx, cy, cz, forward[o], ncells)
            # The own row (o = 0, always in the grid) starts after i itself: later
            # entries of i's cell, then the cells at +x.
            k = _half_candidates(s + 1 if o == 0 else local_start[first], local_start[last],
                                 x, y, z, sorted_reach, sorted_index, x[s], y[s], z[s],
                                 reach_i, row, k)
        if has_ghosts:
            for o in range(rows.shape[0]):
                first, last = _row(key, cx, cy, cz, rows[o], ncells)
                k = _half_candidates(n_local + ghost_start[first], n_local + ghost_start[last],
                                     x, y, z, sorted_reach, sorted_index, x[s], y[s], z[s],
                                     reach_i, row, k)
        counts[i] = k


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def half_pairs(chunks, positions, smoothing_length, n_local, support, ncells, keys,
               local_start, local_order, ghost_start, ghost_order, forward, rows,
               neighbours, counts):
    """Fill ``neighbours (n_local, cap + 1)`` and ``counts (n_local,)``, in ``chunks``
    chunks of particles on numba's threads.

    The local particles, then the ghosts, are copied in cell order, so that the
    candidates of a row of cells are one contiguous range (``forward`` and ``rows``:
    ``row_offsets``). A count larger than ``cap`` means the row overflowed; the caller
    enlarges ``cap`` and searches again.
    """
    sorted_index, ordered, sorted_reach = _cell_sorted(positions, smoothing_length,
                                                       0.5 * support, local_order, ghost_order)
    for c in prange(chunks):
        # An int64 index: see sphfv.core.pairs.pair_sums.
        half_pairs_chunk(np.int64(c), chunks, ordered, sorted_reach, sorted_index, n_local,
                         ncells, keys, local_start, ghost_start, forward, rows, neighbours,
                         counts)


@njit(cache=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def full_lists_chunk(c, chunks, positions, ordered, order, radius, n_local, ncells, keys,
                     start, rows, neighbours, counts):
    """Chunk c of the local particles (see ``full_lists``)."""
    cap = neighbours.shape[1] - 1
    x, y, z = _axes(ordered)
    for i in range(c * n_local // chunks, (c + 1) * n_local // chunks):
        key = keys[i]
        cx = key % ncells[0]
        cy = (key // ncells[0]) % ncells[1]
        cz = key // (ncells[0] * ncells[1])
        xi = positions[i, 0]
        yi = positions[i, 1] if DIM > 1 else 0.0
        zi = positions[i, 2] if DIM > 2 else 0.0
        reach2 = radius[i] * radius[i]
        row = neighbours[i]
        k = 0
        for o in range(rows.shape[0]):
            first, last = _row(key, cx, cy, cz, rows[o], ncells)
            # Unsigned indices, as in _half_candidates.
            t = np.uint64(start[first])
            end = np.uint64(start[last])
            while t < end:
                j = order[t]
                r2 = _distance2(x, y, z, t, xi, yi, zi)
                row[min(k, cap)] = j
                k += (r2 <= reach2) & (j != i)
                t += np.uint64(1)
        counts[i] = k


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def full_lists(chunks, positions, radius, n_local, ncells, keys, start, order, rows,
               neighbours, counts):
    """For each local particle i, every other particle j (local or ghost) with
    ``|r_j - r_i| <= radius[i]``, in ``neighbours (n_local, cap + 1)`` (the last column is
    scratch) and ``counts``, in ``chunks`` chunks; a count above ``cap`` means the row
    overflowed."""
    ordered = sorted_positions(positions, order)
    for c in prange(chunks):
        # An int64 index: see sphfv.core.pairs.pair_sums.
        full_lists_chunk(np.int64(c), chunks, positions, ordered, order, radius, n_local,
                         ncells, keys, start, rows, neighbours, counts)


def row_offsets(dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows of 2 SPAN + 1 cells (x-SPAN .. x+SPAN) around a cell, as offsets along the
    second and third axes, each (n, 2) int64: the own row then the rows with a larger
    linear index (a half search takes the own row from the particle's successor on), and
    all (2 SPAN + 1)^(d-1) rows."""
    everything = [tuple(reversed(o)) for o in itertools.product(range(-SPAN, SPAN + 1),
                                                                repeat=dimension - 1)]
    def linear(offset):
        return sum(c * (2 * SPAN + 1) ** a for a, c in enumerate(offset))
    pad = (0,) * (3 - dimension)
    zero = (0,) * (dimension - 1)
    forward = [zero] + [o for o in everything if linear(o) > 0]
    return (np.array([o + pad for o in forward], dtype=np.int64).reshape(-1, 2),
            np.array([o + pad for o in everything], dtype=np.int64).reshape(-1, 2))


class _CellSearch:
    """What the searches share: the specialised loops, the cell grid, and list buffers
    kept between calls (a run allocates them once) that grow when a row overflows."""

    initial_capacity = 8

    def __init__(self, dimension: int):
        from . import neighbours as template
        from .specialise import specialise

        self.dimension = dimension
        self.compiled = specialise(template, {}, {"DIM": dimension})
        self.forward, self.rows = row_offsets(dimension)
        self.capacity = self.initial_capacity
        self._neighbours = np.empty((0, self.capacity + 1), np.int32)
        self._counts = np.empty(0, np.int32)

    def grid(self, positions: np.ndarray, reach: float):
        """Cell geometry covering ``positions`` with cells no smaller than ``reach / SPAN``
        (larger if that would make more than about four cells per particle)."""
        lower, upper = self.compiled.bounding_box(positions)
        extent = upper - lower
        cell = max(reach / SPAN, 1e-300)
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
        reach = support * float(smoothing_length.max(initial=0.0))
        keys, ncell, ncells = self._keys(positions, reach)
        local_start, local_order = c.counting_sort(keys[:n_local], ncell)
        ghost_start, ghost_order = c.counting_sort(keys[n_local:], ncell)
        return self._fill(n_local, lambda neighbours, counts: c.half_pairs(
            chunk_count(n_local), positions, smoothing_length, n_local, support, ncells, keys,
            local_start, local_order, ghost_start, ghost_order, self.forward, self.rows,
            neighbours, counts))


class StencilSearch(_CellSearch):
    """Full neighbour lists with a radius per particle (reconstruction stencils)."""

    initial_capacity = 16

    def __call__(self, positions: np.ndarray, radius: np.ndarray,
                 n_local: int) -> tuple[np.ndarray, np.ndarray]:
        """``neighbours (n_local, cap + 1)`` int32 and ``counts (n_local,)``: particle i's
        neighbours within ``radius[i]`` among all M positions (itself excluded)."""
        c = self.compiled
        keys, ncell, ncells = self._keys(positions, float(radius.max(initial=0.0)))
        start, order = c.counting_sort(keys, ncell)
        return self._fill(n_local, lambda neighbours, counts: c.full_lists(
            chunk_count(n_local), positions, radius, n_local, ncells, keys, start, order,
            self.rows, neighbours, counts))


def brute_force_pairs(positions: np.ndarray, smoothing_length: np.ndarray, n_local: int,
                      support: float) -> set[tuple[int, int]]:
    """Every pair (i local, j) within reach, each local pair once as (min, max): the
    O(N^2) definition the cell search is tested against (with its margin ``INSIDE``)."""
    pairs = set()
    for i in range(n_local):
        d = positions - positions[i]
        r2 = (d * d).sum(axis=1)
        reach = support * 0.5 * (smoothing_length[i] + smoothing_length)
        for j in np.nonzero((r2 < reach * reach * INSIDE) & (r2 > 0))[0]:
            j = int(j)
            pairs.add((min(i, j), max(i, j)) if j < n_local else (i, j))
    return pairs
