"""The pair-loop driver: what every pass over the particle pairs of a scheme shares.

A scheme supplies compiled ``pair`` and ``particle`` functions (the interface of
``sphfv.core.pairs``) and the named columns (:class:`~sphfv.core.columns.Columns`) of
the per-particle ``fields`` they read; the driver finds the ghosts and the neighbour
pairs (:func:`neighbourhood`), specialises the pair template once per interaction with
the columns bound as constants (:class:`PairPass`), keeps its work arrays between
evaluations, cuts the particles into chunks for numba's threads, and runs both passes:
the pair sums, then the particle terms that write the scheme's outputs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from . import pairs
from .columns import Columns
from .interfaces import Boundary, ExtendedParticles
from .neighbours import PairSearch
from .specialise import namespace, specialise
from .threads import chunk_count


@dataclass
class Neighbourhood:
    """The local particles of a state, the ghosts within reach of them and their pairs.

    ``particles``: locals then ghosts (M = N + G rows, ``source (M,)`` the local particle
    each copies); ``smoothing_length (M,)``; ``neighbours (N, cap)`` and ``counts (N,)``
    the half pair lists within the kernel support (each pair once, a ghost only as j).
    """

    particles: ExtendedParticles
    smoothing_length: np.ndarray
    neighbours: np.ndarray
    counts: np.ndarray

    @property
    def size(self) -> int:
        """N, the local particles."""
        return self.particles.n_local

    @property
    def extended_size(self) -> int:
        """M, locals and ghosts."""
        return self.particles.volumes.shape[0]

    def of_locals(self, values: np.ndarray) -> np.ndarray:
        """Values (N, ...) of the local particles extended to all M (a ghost takes its
        source's)."""
        return self.particles.of_locals(values)

    def with_neighbours(self, flags: np.ndarray) -> np.ndarray:
        """The local particles ``(N,)`` (bool) that are flagged in ``flags (N,)`` or pair
        with one that is (the flags widened by one kernel support): a ghost carries its
        source's flag, and since every local lists every ghost within reach, the local
        on the far side of a periodic face, a wall or a rank boundary marks itself from
        its own list."""
        out = np.empty(self.size, np.bool_)
        _widen(self.neighbours, self.counts, self.size, self.of_locals(flags), out)
        return out


@njit(cache=True)
def _widen(neighbours, counts, n_local, marked, out):
    """``out[i]``: particle i or one of its pair neighbours is ``marked (M,)``."""
    for i in range(n_local):
        out[i] = marked[i]
    for i in range(n_local):
        for m in range(counts[i]):
            j = neighbours[i, m]
            if marked[j]:
                out[i] = True
            if marked[i] and j < n_local:
                out[j] = True


def neighbourhood(state, boundary: Boundary, search: PairSearch, smoothing_length: np.ndarray,
                  support: float, margin: float | None = None) -> Neighbourhood:
    """Ghosts within ``margin`` (default: the kernel radius ``support * max h``) of the
    faces and the pairs within ``support * h_ij`` of ``state``'s particles, whose
    smoothing lengths are ``smoothing_length (N,)`` (a ghost has its source's)."""
    radius = support * float(smoothing_length.max(initial=0.0))
    particles = boundary.extend(state.positions, state.volumes, state.conserved,
                                radius if margin is None else max(margin, radius))
    h = particles.of_locals(smoothing_length)
    neighbours, counts = search(particles.positions, h, state.size, support)
    return Neighbourhood(particles, h, neighbours, counts)


def cell_order(state, search: PairSearch, smoothing_length: np.ndarray,
               support: float) -> np.ndarray | None:
    """The permutation that sorts ``state``'s particles by the cells of the neighbour
    search with reach ``support * max h`` (a stable sort), or None for fewer than two."""
    if state.size < 2:
        return None
    return search.cell_order(state.positions, support * float(smoothing_length.max()))


class PairPass:
    """One pass over the pairs: the pair template specialised for the compiled ``pair``
    and ``particle`` of ``functions``, which read the per-particle ``columns`` (bound as
    constants in capitals, with the namespaces and constants of ``bound``), with
    ``accumulators`` sums per particle, for ``equation`` in ``dimension`` dimensions
    with ``kernel``.

    ``key`` tells apart passes whose interactions come from the same file and bind the
    same names (the specialisation hashes the sources, not which function is which)."""

    def __init__(self, functions: dict, columns: Columns, accumulators: int, *,
                 equation, kernel, dimension: int, bound: dict | None = None,
                 key: tuple = ()):
        self.columns = columns
        self.accumulators = accumulators
        self.kappa = kernel.normalisation(dimension)
        interaction = namespace("interaction", functions, **columns.constants(),
                                **(bound or {}))
        self.loops = specialise(
            pairs, {"interaction": interaction,
                    "kernel": namespace("kernel", kernel.compiled_functions(),
                                        **kernel.compiled_constants(dimension))},
            pairs.constants(equation, dimension, accumulators),
            key=(equation.specialisation_key(), *key))
        self._partial = np.empty((0, 0, accumulators))
        self._partial_speed = np.empty((0, 0))
        self._fields = np.empty((0, columns.size))

    def fields(self, m: int) -> np.ndarray:
        """Rows ``(m, columns.size)`` for the fields of M particles, kept between
        evaluations (their contents are the caller's to fill)."""
        if self._fields.shape[0] < m:
            self._fields = np.empty((m, self.columns.size))
        return self._fields[:m]

    def block(self, fields: np.ndarray, name: str) -> np.ndarray:
        """The columns of block ``name`` of ``fields``."""
        return self.columns.block(fields, name)

    def _work(self, chunks: int, n: int):
        """The per-chunk sums, kept between evaluations (fresh arrays cost their page
        faults every time)."""
        if self._partial.shape[0] != chunks or self._partial.shape[1] < n:
            self._partial = np.empty((chunks, n, self.accumulators))
            self._partial_speed = np.empty((chunks, n))
        return self._partial[:, :n], self._partial_speed[:, :n]

    def pair_sums(self, hood: Neighbourhood, fields, settings, params, chunks: int | None = None):
        """The pair sums alone: ``(partial (chunks, N, accumulators), partial_speed
        (chunks, N))``, to be finished by :meth:`particle_terms`."""
        n = hood.size
        chunks = chunk_count(n) if chunks is None else chunks
        partial, partial_speed = self._work(chunks, n)
        self.loops.pair_sums(chunks, hood.particles.positions, hood.smoothing_length, n,
                             hood.neighbours, hood.counts, self.kappa, fields, settings,
                             params, partial, partial_speed)
        return partial, partial_speed

    def particle_terms(self, partial, partial_speed, n: int, conserved, fields, settings,
                       params, first, second, third) -> np.ndarray:
        """The particle function on every local particle with its pair sums summed over
        the chunks of ``partial`` (none: all zero); it writes ``first``, ``second`` and
        ``third``. Returns the largest signal speed of
        each particle's pairs (N,)."""
        speed = np.empty(n)
        # The particles are cut for the threads independently of the pair sums' chunks
        # (``partial`` may have none: a particle pass without pair sums).
        self.loops.particle_terms(chunk_count(n), n, conserved, fields, settings, params,
                                  partial, partial_speed, speed, first, second, third)
        return speed

    def run(self, hood: Neighbourhood, fields, settings, params, conserved, first, second,
            third) -> np.ndarray:
        """Both passes over ``hood``'s pairs with the scheme's ``fields (M, F)``,
        ``settings`` (a tuple of scalars) and the equation's ``params``; the particle
        function writes ``first``, ``second`` and ``third``. Returns the signal speeds
        (N,)."""
        partial, partial_speed = self.pair_sums(hood, fields, settings, params)
        return self.particle_terms(partial, partial_speed, hood.size, conserved, fields,
                                   settings, params, first, second, third)
