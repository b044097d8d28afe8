r"""The Vila–Ben Moussa scheme (paper eqs. 2-4, with NOTES.md's reading of eq. 3).

.. math::
    \frac{d}{dt}(V_i q_i) = -\sum_j V_i V_j\, 2\,(G_{ij} - \chi H_i)\cdot\nabla W_{ij},\qquad
    \frac{d}{dt}V_i = V_i \sum_j V_j\, 2\,(\bar v_{ij} - \chi v_i)\cdot\nabla W_{ij},\qquad
    \frac{d}{dt} r_i = v_i,

with ``grad W_ij = grad_i W(|r_i - r_j|, h_ij)``, ``h_i = sigma V_i^(1/d)``, ``G_ij`` the
numerical flux of the Riemann solver between the midpoint states of the reconstruction,
``H_i = F(q_i) - q_i (x) v_i`` and ``chi = 1`` in the *consistent* form (a uniform state
stays uniform on any particle set) or ``chi = 0`` in the *conservative* form (pairwise
antisymmetric, so V q and total volume are conserved to round-off in a periodic box).

The pair sums are ``A_i = sum_j V_j 2 |grad W_ij| G_ij.n_ij``,
``D_i = sum_j V_j 2 |grad W_ij| v_bar_ij.n_ij`` and ``S_i = sum_j V_j grad W_ij``; then
``d(V q)_i/dt = -V_i (A_i - 2 chi (F(q_i).S_i - q_i v_i.S_i)) + V_i S(q_i)`` and
``dV_i/dt = V_i (D_i - 2 chi v_i.S_i)``.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ...core import pairs
from ...core.hookspecs import hookimpl
from ...core.interfaces import PairContext, PluginParameters, Reconstruction, Scheme
from ...core.neighbours import PairSearch
from ...core.particles import ParticleKernels
from ...core.specialise import namespace, specialise
from ...core.state import Derivatives, particle_spacing
from ...core.threads import chunk_count

equation = riemann = reconstruction = None  # bound per specialisation
HAS_SOURCE = False  # bound per specialisation: the equation has a source term
CONSISTENT = True  # bound per specialisation: the form of the scheme (chi = 1)
# Bound per specialisation: the reconstruction's time quadrature of the pair flux
# (weights, and the column offset of each time node's data); one node for all but ADER.
TIME_WEIGHTS = (1.0,)
TIME_STRIDE = 0


VOLUME = 0  # column of the volume in the fields array; the reconstruction's data follow
RECONSTRUCTION = 1


@njit(cache=True)
def vila_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus, q_plus,
              w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    nvar = flux.shape[0]
    weight_i = fields[j, VOLUME] * grad_w
    weight_j = -fields[i, VOLUME] * grad_w
    speed = 0.0
    for k in range(len(TIME_WEIGHTS)):
        column = RECONSTRUCTION + k * TIME_STRIDE
        reconstruction.midpoint_state(fields, column, i, normal, 0.5 * r, params,
                                      q_minus, w_minus)
        reconstruction.midpoint_state(fields, column, j, normal, -0.5 * r, params,
                                      q_plus, w_plus)
        vn, s = riemann.numerical_flux(q_minus, w_minus, q_plus, w_plus, normal, params,
                                       scratch_minus, scratch_plus, flux)
        speed = max(speed, s)
        # Written, not accumulated, at the first time node: with one node (all but
        # ADER) the pair is then as cheap as without the quadrature (measured 7% apart).
        factor_i = 2.0 * TIME_WEIGHTS[k] * weight_i
        factor_j = 2.0 * TIME_WEIGHTS[k] * weight_j
        for v in range(nvar):
            out_i[v] = (out_i[v] if k > 0 else 0.0) + factor_i * flux[v]
            out_j[v] = (out_j[v] if k > 0 else 0.0) + factor_j * flux[v]
        out_i[nvar] = (out_i[nvar] if k > 0 else 0.0) + factor_i * vn
        out_j[nvar] = (out_j[nvar] if k > 0 else 0.0) + factor_j * vn
    for a in range(normal.shape[0]):
        out_i[nvar + 1 + a] = weight_i * normal[a]
        out_j[nvar + 1 + a] = weight_j * normal[a]
    return speed


@njit(cache=True)
def vila_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity, flux,
                  source, gradient_sum, dpositions, dvolumes, dextensive):
    nvar = q.shape[0]
    d = gradient_sum.shape[0]
    for v in range(nvar):
        q[v] = conserved[i, v]
    equation.cons2prim(q, params, w)
    equation.velocity(q, w, params, velocity)
    for a in range(d):
        dpositions[i, a] = velocity[a]
        gradient_sum[a] = accumulated[nvar + 1 + a]
    volume = fields[i, VOLUME]
    divergence = accumulated[nvar]
    if CONSISTENT:
        equation.flux(q, w, gradient_sum, params, flux)
        transport = 0.0
        for a in range(d):
            transport += velocity[a] * gradient_sum[a]
        for v in range(nvar):
            dextensive[i, v] = -volume * (accumulated[v] - 2.0 * (flux[v] - q[v] * transport))
        dvolumes[i] = volume * (divergence - 2.0 * transport)
    else:
        for v in range(nvar):
            dextensive[i, v] = -volume * accumulated[v]
        dvolumes[i] = volume * divergence
    if HAS_SOURCE:
        equation.source(q, w, params, source)
        for v in range(nvar):
            dextensive[i, v] += volume * source[v]


@njit(cache=True)
def divergence_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus,
                    q_plus, w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """(u_j - u_i) . grad_i W_ij, weighted by V_j for i and by V_i for j (fields: volume,
    then the d components of u)."""
    difference = 0.0
    for a in range(normal.shape[0]):
        difference += (fields[j, 1 + a] - fields[i, 1 + a]) * normal[a]
    out_i[0] = fields[j, VOLUME] * grad_w * difference
    out_j[0] = fields[i, VOLUME] * grad_w * difference
    return 0.0


@njit(cache=True)
def divergence_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity,
                        flux, source, gradient_sum, dpositions, dvolumes, dextensive):
    dvolumes[i] = accumulated[0]


class Vila(Scheme):
    """Vila–Ben Moussa meshless finite volumes: a Riemann problem between every pair."""

    name = "vila"

    class Parameters(PluginParameters):
        form: Literal["consistent", "conservative"] = Field(
            "consistent", description="consistent: eq. (2) with H_i (free-stream preserving); "
                                      "conservative: without it (exactly conservative)")
        sigma: float = Field(2.0, gt=0.0, description="h_i = sigma V_i^(1/d)")

    def __init__(self, parameters=None, *, equation, kernel, riemann, reconstruction,
                 boundary, dimension):
        super().__init__(parameters)
        self.equation, self.kernel, self.riemann = equation, kernel, riemann
        self.reconstruction, self.boundary, self.dimension = reconstruction, boundary, dimension
        self.params = equation.params
        self.kappa = kernel.normalisation(dimension)
        self.particles = ParticleKernels(equation)
        self.search = PairSearch(dimension)
        equation_ns = namespace("equation", equation.compiled_functions())
        # The compiled components of the run, also what the ADER integrator binds its
        # predictor to (the same equation and reconstruction namespaces).
        self.namespaces = dict(
            equation=equation_ns,
            riemann=namespace("riemann", riemann.compiled_functions(), equation=equation_ns),
            reconstruction=namespace(
                "reconstruction", reconstruction.compiled_functions(), equation=equation_ns,
                **reconstruction.compiled_constants(equation, dimension)))
        time_weights, time_stride = reconstruction.time_quadrature()
        interaction = namespace("interaction", {"pair": vila_pair, "particle": vila_particle},
                                TIME_WEIGHTS=time_weights, TIME_STRIDE=time_stride,
                                HAS_SOURCE=equation.has_source,
                                CONSISTENT=self.parameters.form == "consistent",
                                **self.namespaces)
        self.nacc = equation.nvar + 1 + dimension
        self.loops = self._pair_loops(interaction, self.nacc)
        self._divergence_loops = None
        self._partial = np.empty((0, 0, self.nacc))
        self._partial_speed = np.empty((0, 0))
        self._fields = np.empty((0, 0))

    def _pair_loops(self, interaction, nacc: int):
        """The pair loop template specialised for ``interaction`` with ``nacc`` sums."""
        return specialise(pairs, {"interaction": interaction,
                                  "kernel": namespace("kernel", self.kernel.compiled_functions())},
                          pairs.constants(self.equation, self.dimension, nacc),
                          key=self.equation.specialisation_key())

    def _extend(self, state, h_local, margin: float):
        """Local and ghost particles within ``margin`` of periodic faces, and the
        smoothing lengths of all of them from the local ones ``h_local`` (a ghost has
        its source's)."""
        ext = self.boundary.extend(state.positions, state.volumes, state.conserved, margin)
        return ext, ext.of_locals(h_local)

    def _kernel_radius(self, h_local) -> float:
        return self.kernel.support * float(h_local.max())

    def divergence(self, state, columns: tuple[int, ...]) -> np.ndarray:
        """The particle estimate ``div u_i = sum_j V_j (u_j - u_i) . grad_i W_ij`` (N,) of
        the vector field u whose components are the conserved columns ``columns`` (d of
        them); exact for linear fields on a complete kernel support."""
        if self._divergence_loops is None:
            self._divergence_loops = self._pair_loops(
                namespace("interaction", {"pair": divergence_pair,
                                          "particle": divergence_particle}), 1)
        n = state.size
        h_local = self.smoothing_length(state.volumes)
        ext, h = self._extend(state, h_local, self._kernel_radius(h_local))
        neighbours, counts = self.search(ext.positions, h, n, self.kernel.support)
        fields = np.empty((ext.volumes.shape[0], 1 + self.dimension))
        fields[:, VOLUME] = ext.volumes
        fields[:, 1:] = ext.conserved[:, list(columns)]
        partial = np.empty((1, n, 1))
        partial_speed = np.empty((1, n))
        loops = self._divergence_loops
        loops.pair_sums(1, ext.positions, h, n, neighbours, counts, self.kappa, fields,
                         (), self.params, partial, partial_speed)
        divergence = np.empty(n)
        unused = np.empty((n, self.dimension)), np.empty((n, self.equation.nvar))
        loops.particle_terms(1, n, state.conserved, fields, (), self.params, partial,
                             partial_speed, np.empty(n), unused[0], divergence, unused[1])
        return divergence

    def with_reconstruction(self, reconstruction: Reconstruction) -> "Vila":
        """The same scheme with another reconstruction (the ADER predictor's)."""
        return Vila(self.parameters, equation=self.equation, kernel=self.kernel,
                    riemann=self.riemann, reconstruction=reconstruction,
                    boundary=self.boundary, dimension=self.dimension)

    def reconstruct(self, state):
        """The reconstruction at ``state`` alone, without pair fluxes: returns the local
        and ghost particles, their data ``fields (M, F)`` and the column where the
        reconstruction's data start (its compiled ``midpoint_state`` reads them)."""
        n = state.size
        ext, h = self._extend(state, self.smoothing_length(state.volumes),
                              self.reconstruction.stencil_radius(state.volumes, self.dimension))
        fields = np.empty((ext.volumes.shape[0],
                           RECONSTRUCTION + self.reconstruction.columns(self.equation)))
        fields[:, VOLUME] = ext.volumes
        no_pairs = np.empty((0, 0), np.int64)
        context = PairContext(ext.positions, ext.volumes, ext.conserved, h, n, ext.source,
                              no_pairs, np.empty(0, np.int64), self.equation,
                              self.particles.primitives)
        self.reconstruction.prepare(context, fields[:, RECONSTRUCTION:])
        return ext, fields, RECONSTRUCTION

    def smoothing_length(self, volumes):
        return self.parameters.sigma * particle_spacing(volumes, self.dimension)

    def spatial_order(self, state):
        """Particles sorted by the cells of the neighbour search (a stable sort)."""
        if state.size < 2:
            return None
        return self.search.cell_order(state.positions,
                                      self._kernel_radius(self.smoothing_length(state.volumes)))

    def _buffers(self, chunks, n, m, columns):
        if (self._partial.shape[0] != chunks or self._partial.shape[1] < n
                or self._fields.shape[0] < m or self._fields.shape[1] != columns):
            self._partial = np.empty((chunks, n, self.nacc))
            self._partial_speed = np.empty((chunks, n))
            self._fields = np.empty((m, columns))
        return self._partial[:, :n], self._partial_speed[:, :n], self._fields[:m]

    def rhs(self, state):
        clock = time.perf_counter
        start = clock()
        n = state.size
        h_local = self.smoothing_length(state.volumes)
        ext, h = self._extend(state, h_local, max(
            self._kernel_radius(h_local),
            self.reconstruction.stencil_radius(state.volumes, self.dimension)))
        m = ext.volumes.shape[0]
        neighbours, counts = self.search(ext.positions, h, n, self.kernel.support)
        searched = clock()
        chunks = chunk_count(n)
        columns = RECONSTRUCTION + self.reconstruction.columns(self.equation)
        partial, partial_speed, fields = self._buffers(chunks, n, m, columns)
        context = PairContext(ext.positions, ext.volumes, ext.conserved, h, n, ext.source,
                              neighbours, counts, self.equation, self.particles.primitives)
        fields[:, VOLUME] = ext.volumes
        self.reconstruction.prepare(context, fields[:, RECONSTRUCTION:])
        reconstructed = clock()
        settings = ()
        loops = self.loops
        loops.pair_sums(chunks, ext.positions, h, n, neighbours, counts, self.kappa, fields,
                        settings, self.params, partial, partial_speed)
        speed = np.empty(n)
        dpositions = np.empty((n, self.dimension))
        dvolumes = np.empty(n)
        dextensive = np.empty((n, self.equation.nvar))
        loops.particle_terms(chunks, n, state.conserved, fields, settings, self.params,
                             partial, partial_speed, speed, dpositions, dvolumes, dextensive)
        done = clock()
        return Derivatives(dpositions, dvolumes, dextensive, speed,
                           {"search": searched - start, "reconstruction": reconstructed - searched,
                            "fluxes": done - reconstructed})


@hookimpl
def register_schemes(register):
    register(Vila)
