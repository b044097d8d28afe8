"""The pair loop: every symmetric pair interaction of a scheme runs through it.

A template (see ``sphfv.core.specialise``): ``interaction`` (a scheme's compiled
``pair`` and ``particle`` functions), ``kernel`` and the constants ``DIM``, ``NVAR``,
``NPRIM`` and ``NACC`` (accumulated quantities per particle) are bound per
specialisation.

For each pair (i, j) of the half lists the loop computes the geometry (unit vector
``n_ij = (r_j - r_i)/|r_j - r_i|``, ``h_ij = (h_i + h_j)/2`` and the kernel gradient
magnitude ``|grad_i W_ij| = -kappa_d f'(r/h_ij) / h_ij^(d+1)``, so that
``grad_i W_ij = |grad_i W_ij| n_ij``) and calls ::

    interaction.pair(fields, settings, params, i, j, normal, r, grad_w,
                     q_minus, w_minus, q_plus, w_plus, scratch_minus, scratch_plus,
                     flux, vector, out_i, out_j) -> signal speed

which writes what the pair adds to particle i's and to particle j's accumulators
(``out_i``, ``out_j``, length NACC). ``j`` is unsigned (uint64): numba then drops the
negative-index wraparound from every load of j's data (docs/performance.md, "Design
measurements");
a pair function indexes with it and does no arithmetic on it. ``fields (M, F)`` holds
the scheme's per-particle data, one row per particle (a pair reads all of j's data from
one row);
``settings`` is a tuple of scalars. The scratch vectors (``q_*`` and ``flux`` of
length NVAR, ``w_*`` NPRIM, ``scratch_*`` NSCRATCH = max(NVAR, NPRIM, DIM), ``vector``
DIM) are on the stack (``sphfv.core.scratch``), allocated once per chunk and passed one
by one: a tuple of arrays unpacked in every pair costs a reference-count update per
array that numba cannot prune (docs/performance.md, "Design measurements").

Sums are collected per chunk of particles and added in chunk order, so results do not
depend on thread scheduling. ``pair_sums`` and ``particle_terms`` run the chunks on
numba's threads (``prange`` over chunks): the neighbour search and the reconstruction
use the same threads, where a separate pool of Python threads competed with numba's
spinning workers (tests/benchmarks/bench_vila.py at 1e4 particles: a two-thread
speed-up of 0.88x with the pool, 1.87x with ``prange``, together with the scratch
vectors on the stack).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sphfv.core.scratch import scratch_vector
from sphfv.core.threads import PARALLEL

# Floating-point contraction (FMA), reciprocals and signless zeros, nothing that
# assumes finite values: NaN still reaches the admissibility check (faster than signless
# zeros alone: docs/performance.md, "Design measurements").
FASTMATH = {"contract", "arcp", "nsz"}

# Bound per specialisation (``constants``); left unbound, compiling fails instead of
# giving vectors of length zero.
interaction = None
kernel = None
DIM = NVAR = NPRIM = NACC = NSCRATCH = None


def constants(equation, dimension: int, nacc: int) -> dict:
    """The constants a specialisation of this template binds for ``equation`` in
    ``dimension`` dimensions with ``nacc`` sums per particle."""
    return {"DIM": dimension, "NVAR": equation.nvar, "NPRIM": equation.nprim, "NACC": nacc,
            "NSCRATCH": max(equation.nvar, equation.nprim, dimension)}


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def pair_chunk(c, chunks, positions, smoothing_length, n_local, neighbours, counts, kappa,
               fields, settings, params, partial, partial_speed):
    """Chunk c of the pair sums: pairs owned by particles c*N/chunks .. (c+1)*N/chunks.

    Writes what those pairs add to every particle into ``partial[c] (n_local, NACC)``
    and the pairs' largest signal speeds into ``partial_speed[c] (n_local,)``.
    """
    first = c * n_local // chunks
    last = (c + 1) * n_local // chunks
    q_minus = scratch_vector(NVAR)
    q_plus = scratch_vector(NVAR)
    w_minus = scratch_vector(NPRIM)
    w_plus = scratch_vector(NPRIM)
    scratch_minus = scratch_vector(NSCRATCH)
    scratch_plus = scratch_vector(NSCRATCH)
    flux = scratch_vector(NVAR)
    vector = scratch_vector(DIM)
    normal = scratch_vector(DIM)
    out_i = scratch_vector(NACC)
    out_j = scratch_vector(NACC)
    sum_i = scratch_vector(NACC)
    for i in range(n_local):
        for k in range(NACC):
            partial[c, i, k] = 0.0
        partial_speed[c, i] = 0.0
    for i in range(first, last):
        for k in range(NACC):
            sum_i[k] = 0.0
        speed_i = partial_speed[c, i]
        hi = smoothing_length[i]
        for m in range(counts[i]):
            j = np.uint64(neighbours[i, m])
            r2 = 0.0
            for a in range(DIM):
                normal[a] = positions[j, a] - positions[i, a]
                r2 += normal[a] * normal[a]
            r = np.sqrt(r2)
            inverse_r = 1.0 / r
            for a in range(DIM):
                normal[a] *= inverse_r
            hij = 0.5 * (hi + smoothing_length[j])
            inverse_h = 1.0 / hij
            scale = kappa * inverse_h
            for a in range(DIM):
                scale *= inverse_h
            grad_w = -scale * kernel.shape_derivative(r * inverse_h)
            s = interaction.pair(fields, settings, params, i, j, normal, r, grad_w,
                                 q_minus, w_minus, q_plus, w_plus, scratch_minus,
                                 scratch_plus, flux, vector, out_i, out_j)
            for k in range(NACC):
                sum_i[k] += out_i[k]
            if s > speed_i:
                speed_i = s
            if j < np.uint64(n_local):
                for k in range(NACC):
                    partial[c, j, k] += out_j[k]
                if s > partial_speed[c, j]:
                    partial_speed[c, j] = s
        for k in range(NACC):
            partial[c, i, k] += sum_i[k]
        partial_speed[c, i] = speed_i


@njit(cache=True, error_model="numpy")
def particle_chunk(c, chunks, n_local, conserved, fields, settings, params, partial,
                   partial_speed, speed, dpositions, dvolumes, dextensive):
    """The per-particle part of the right-hand side: sum the chunks' partial sums (in
    chunk order), take the largest signal speed, and call
    ``interaction.particle(conserved, fields, settings, params, i, accumulated, q, w,
    scratch, flux, source, vector, dpositions, dvolumes, dextensive)`` with
    ``accumulated (NACC,)`` particle i's pair sums."""
    accumulated = scratch_vector(NACC)
    q = scratch_vector(NVAR)
    w = scratch_vector(NPRIM)
    scratch = scratch_vector(NSCRATCH)
    flux = scratch_vector(NVAR)
    source = scratch_vector(NVAR)
    vector = scratch_vector(DIM)
    for i in range(c * n_local // chunks, (c + 1) * n_local // chunks):
        fastest = 0.0
        for k in range(NACC):
            accumulated[k] = 0.0
        for b in range(partial.shape[0]):
            for k in range(NACC):
                accumulated[k] += partial[b, i, k]
            fastest = max(fastest, partial_speed[b, i])
        speed[i] = fastest
        interaction.particle(conserved, fields, settings, params, i, accumulated, q, w,
                             scratch, flux, source, vector, dpositions, dvolumes, dextensive)


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def pair_sums(chunks, positions, smoothing_length, n_local, neighbours, counts, kappa,
              fields, settings, params, partial, partial_speed):
    """``pair_chunk`` for every chunk, on numba's threads."""
    for c in prange(chunks):
        # An int64 index as outside the parallel region: numba types the index of
        # the region's own copy unsigned, which would compile the chunk twice.
        pair_chunk(np.int64(c), chunks, positions, smoothing_length, n_local, neighbours,
                   counts, kappa, fields, settings, params, partial, partial_speed)


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def particle_terms(chunks, n_local, conserved, fields, settings, params, partial,
                   partial_speed, speed, dpositions, dvolumes, dextensive):
    """``particle_chunk`` for every chunk, on numba's threads."""
    for c in prange(chunks):
        # An int64 index: see pair_sums.
        particle_chunk(np.int64(c), chunks, n_local, conserved, fields, settings, params,
                       partial, partial_speed, speed, dpositions, dvolumes, dextensive)
