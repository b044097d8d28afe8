r"""The Vila–Ben Moussa scheme (paper eqs. 2-4, with NOTES.md's reading of eq. 3).

.. math::
    \frac{d}{dt}(V_i q_i) = -\sum_j |A_{ij}|\, G_{ij} + \chi_i H_i\cdot\sum_j A_{ij},\qquad
    \frac{d}{dt}V_i = \sum_j |A_{ij}|\, w_{ij} - \chi_i w_i\cdot\sum_j A_{ij},\qquad
    \frac{d}{dt} r_i = w_i,

with the pair area ``A_ij`` (direction ``m_ij``): ``2 V_i V_j grad W_ij`` for the kernel
geometry (the paper's), plus ``lambda_i - lambda_j`` for the closed geometry
(``sphfv.core.geometry``); ``grad W_ij = grad_i W(|r_i - r_j|, h_ij)``,
``h_i = sigma V_i^(1/d)``; ``G_ij`` the Riemann solver's flux along ``m_ij`` between the
midpoint states of the reconstruction, in the frame of the interface, whose normal
speed ``w_ij`` is the mean of the two particles' velocities ``w`` along ``m_ij``;
``H_i = F(q_i) - q_i (x) w_i``; the particle velocity ``w_i`` is the fluid's
(Lagrangian), zero (Eulerian) or the fluid's plus a shifting velocity. ``chi_i = 1`` in
the *consistent* form of the kernel geometry (a uniform state stays uniform on any
particle set) and on the free edge of the closed one (the flux through the boundary
face ``-sum_j A_ij``); ``chi_i = 0`` in the *conservative* form and off the free edge
of the closed geometry (pairwise antisymmetric: V q and the total volume are conserved
to round-off in a periodic box). docs/theory.md, "Pair geometry and particle motion".

The pair sums, per unit volume of the particle, are ``sum_j |A_ij| G_ij / V_i``,
``sum_j |A_ij| w_ij / V_i`` and ``S_i = sum_j A_ij / V_i``; the particle terms multiply
them by ``V_i`` and add the ``chi_i`` terms with ``S_i``.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from ...core.errors import ConfigError
from ...core.driver import PairPass, neighbourhood
from ...core.geometry import Closure
from ...core.hookspecs import hookimpl
from ...core.interfaces import PairContext, PluginParameters, Reconstruction, Scheme
from ...core.neighbours import PairSearch
from ...core.particles import ParticleKernels
from ...core.specialise import namespace
from ...core.state import Derivatives, particle_spacing

equation = riemann = reconstruction = kernel = None  # bound per specialisation
HAS_SOURCE = False  # bound per specialisation: the equation has a source term
CONSISTENT = True  # bound per specialisation: the form of the scheme (chi = 1)
CLOSED = False  # bound per specialisation: the closed geometry's corrected areas
# How the particles move (their velocity w_i): a run-time setting of the flux pass
# (settings[0]), not a compile-time constant, so that the three motions share one
# compiled loop.
LAGRANGIAN, EULERIAN, SHIFTED = 0, 1, 2
# Bound per specialisation: the reconstruction's time quadrature of the pair flux
# (weights, and the column offset of each time node's data); one node for all but ADER.
TIME_WEIGHTS = (1.0,)
TIME_STRIDE = 0

# Free edges of the closed geometry: a particle is on one when one of the cones of
# half-angle 45 degrees around the directions of {-1, 0, 1}^d (2 in 1D, 8 in 2D, 26 in
# 3D) holds none of its kernel neighbours; bound per specialisation (CONES = 0: no
# free edges).
CONES = 0
CONE_AXES = np.zeros((0, 1))
CONE_COSINE = np.cos(np.pi / 4.0)


def cone_axes(dimension: int) -> np.ndarray:
    """The unit vectors along the non-zero directions of {-1, 0, 1}^d, (3^d - 1, d)."""
    axes = np.array([v for v in np.ndindex(*(3,) * dimension) if any(c != 1 for c in v)],
                    float) - 1.0
    return axes / np.linalg.norm(axes, axis=1)[:, None]


# The initial recomputed volumes: the fixed point of V = 1 / sum_j W(r_ij, h_ij(V)).
VOLUME_TOLERANCE = 1e-14
VOLUME_ITERATIONS = 100

# Columns of the fields array: the volume, then (bound per specialisation) the closed
# geometry's correction lambda_i (d columns) and its free-edge mark (1 on a free edge,
# else 0), the reconstruction's data, and for shifted motion the shifting velocity
# (d columns, last: the other columns do not depend on the motion).
VOLUME = 0
CORRECTION = 1
EDGE = 1
RECONSTRUCTION = 1
SHIFT = 1


@njit(cache=True)
def vila_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus, q_plus,
              w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    nvar = flux.shape[0]
    d = normal.shape[0]
    volume_i = fields[i, VOLUME]
    volume_j = fields[j, VOLUME]
    # The pair's area A_ij = |A_ij| m_ij; the accumulators hold A_ij / V_i for i and
    # A_ji / V_j = -A_ij / V_j for j (the particle terms multiply by the volume).
    direction = vector if CLOSED else normal
    if CLOSED:
        area2 = 0.0
        for a in range(d):
            direction[a] = (2.0 * volume_i * volume_j * grad_w * normal[a]
                            + fields[i, CORRECTION + a] - fields[j, CORRECTION + a])
            area2 += direction[a] * direction[a]
        area = np.sqrt(area2)
        inverse = 1.0 / area if area > 0.0 else 0.0
        for a in range(d):
            direction[a] *= inverse
        weight_i = area / volume_i
        weight_j = -area / volume_j
    else:
        weight_i = 2.0 * volume_j * grad_w
        weight_j = -2.0 * volume_i * grad_w
    motion = settings[0]
    shifting = 0.0
    if motion == SHIFTED:
        for a in range(d):
            shifting += 0.5 * (fields[i, SHIFT + a] + fields[j, SHIFT + a]) * direction[a]
    speed = 0.0
    for k in range(len(TIME_WEIGHTS)):
        column = RECONSTRUCTION + k * TIME_STRIDE
        reconstruction.midpoint_state(fields, column, i, normal, 0.5 * r, params,
                                      q_minus, w_minus)
        reconstruction.midpoint_state(fields, column, j, normal, -0.5 * r, params,
                                      q_plus, w_plus)
        # The interface moves with the mean of the two particles' velocities w: the
        # reconstructed fluid velocities (eq. 9), plus the shifting velocities.
        frame = 0.0
        if motion != EULERIAN:
            equation.velocity(q_minus, w_minus, params, scratch_minus)
            equation.velocity(q_plus, w_plus, params, scratch_plus)
            for a in range(d):
                frame += 0.5 * (scratch_minus[a] + scratch_plus[a]) * direction[a]
            frame += shifting
        s = riemann.numerical_flux(q_minus, w_minus, q_plus, w_plus, direction, frame,
                                   params, scratch_minus, scratch_plus, flux)
        speed = max(speed, s)
        # Written, not accumulated, at the first time node: with one node (all but
        # ADER) the pair is then as cheap as without the quadrature.
        factor_i = TIME_WEIGHTS[k] * weight_i
        factor_j = TIME_WEIGHTS[k] * weight_j
        for v in range(nvar):
            out_i[v] = (out_i[v] if k > 0 else 0.0) + factor_i * flux[v]
            out_j[v] = (out_j[v] if k > 0 else 0.0) + factor_j * flux[v]
        out_i[nvar] = (out_i[nvar] if k > 0 else 0.0) + factor_i * frame
        out_j[nvar] = (out_j[nvar] if k > 0 else 0.0) + factor_j * frame
    for a in range(d):
        out_i[nvar + 1 + a] = weight_i * direction[a]
        out_j[nvar + 1 + a] = weight_j * direction[a]
    return speed


@njit(cache=True)
def vila_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity, flux,
                  source, gradient_sum, dpositions, dvolumes, dextensive):
    nvar = q.shape[0]
    d = gradient_sum.shape[0]
    for v in range(nvar):
        q[v] = conserved[i, v]
    equation.cons2prim(q, params, w)
    motion = settings[0]
    if motion == EULERIAN:
        for a in range(d):
            velocity[a] = 0.0
    else:
        equation.velocity(q, w, params, velocity)
    for a in range(d):
        if motion == SHIFTED:
            velocity[a] += fields[i, SHIFT + a]
        dpositions[i, a] = velocity[a]
        gradient_sum[a] = accumulated[nvar + 1 + a]
    volume = fields[i, VOLUME]
    divergence = accumulated[nvar]
    # The consistent form's H_i term is, with the closed geometry, the flux of the
    # particle's own state through its boundary face -sum_j A_ij (transmissive), on the
    # free edge only: elsewhere the areas are closed.
    if CONSISTENT or (CLOSED and fields[i, EDGE] > 0.0):
        equation.flux(q, w, gradient_sum, params, flux)
        transport = 0.0
        for a in range(d):
            transport += velocity[a] * gradient_sum[a]
        for v in range(nvar):
            dextensive[i, v] = -volume * (accumulated[v] - (flux[v] - q[v] * transport))
        dvolumes[i] = volume * (divergence - transport)
    else:
        for v in range(nvar):
            dextensive[i, v] = -volume * accumulated[v]
        dvolumes[i] = volume * divergence
    if HAS_SOURCE:
        equation.source(q, w, params, source)
        for v in range(nvar):
            dextensive[i, v] += volume * source[v]


@njit(cache=True)
def _repulsion(coefficient, r, spacing, h):
    """``1 + R (W(r) / W(dp))^4``: Lind et al.'s (2012) close-pair factor with
    Monaghan's (2000) exponent; pairs closer than the particle spacing dp push apart
    more than the plain gradient of C would (1 where W(dp) = 0)."""
    reference = kernel.shape(spacing / h)
    if reference <= 0.0:
        return 1.0
    return 1.0 + coefficient * (kernel.shape(r / h) / reference) ** 4


@njit(cache=True)
def geometry_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus,
                  q_plus, w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """The kernel areas' sums per unit volume: ``sum_j 2 V_j grad_i W_ij`` (d),
    ``sum_j 2 V_j |grad_i W_ij|``, the kernel sum ``sum_j V_j W_ij`` and the shifting
    gradient ``sum_j V_j (1 + R (W_ij / W(dp_i))^4) grad_i W_ij`` (d), ``dp_i = V_i^(1/d)``
    (fields: volume, smoothing length; settings: kappa, shifting coefficient, the kernel
    sum below which shifting is off, R)."""
    d = normal.shape[0]
    volume_i = fields[i, VOLUME]
    volume_j = fields[j, VOLUME]
    hij = 0.5 * (fields[i, 1] + fields[j, 1])
    value = settings[0] * kernel.shape(r / hij) / hij ** d
    repulsion_i = _repulsion(settings[3], r, volume_i ** (1.0 / d), hij)
    repulsion_j = _repulsion(settings[3], r, volume_j ** (1.0 / d), hij)
    for a in range(d):
        out_i[a] = 2.0 * volume_j * grad_w * normal[a]
        out_j[a] = -2.0 * volume_i * grad_w * normal[a]
        out_i[d + 2 + a] = repulsion_i * volume_j * grad_w * normal[a]
        out_j[d + 2 + a] = -repulsion_j * volume_i * grad_w * normal[a]
    out_i[d] = 2.0 * volume_j * grad_w
    out_j[d] = 2.0 * volume_i * grad_w
    out_i[d + 1] = volume_j * value
    out_j[d + 1] = volume_i * value
    # normal points from i to j: j lies in i's cone k, i in j's cone k with -normal.
    for k in range(CONES):
        cosine = 0.0
        for a in range(d):
            cosine += normal[a] * CONE_AXES[k, a]
        out_i[2 * d + 2 + k] = 1.0 if cosine >= CONE_COSINE else 0.0
        out_j[2 * d + 2 + k] = 1.0 if -cosine >= CONE_COSINE else 0.0
    return 0.0


@njit(cache=True)
def geometry_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity,
                      flux, source, gradient_sum, closure, area, shift):
    """Per particle: ``closure[i] = sum_j A_ij / V_i`` (d), ``area[i] = sum_j |A_ij| / V_i``,
    the shifting velocity ``shift[i, :d]``, the kernel sum ``shift[i, d]``
    = ``C_i = sum_j V_j W_ij`` (itself included) and ``shift[i, d + 1]`` = 1 where one of
    the CONES cones around i holds no neighbour (a free edge), else 0 (settings as
    ``geometry_pair``'s)."""
    nvar = q.shape[0]
    d = gradient_sum.shape[0]
    for a in range(d):
        closure[i, a] = accumulated[a]
    area[i] = accumulated[d]
    for v in range(nvar):
        q[v] = conserved[i, v]
    equation.cons2prim(q, params, w)
    equation.velocity(q, w, params, velocity)
    magnitude = 0.0
    for a in range(d):
        magnitude += velocity[a] * velocity[a]
    h = fields[i, 1]
    concentration = (accumulated[d + 1]
                     + fields[i, VOLUME] * settings[0] * kernel.shape(0.0) / h ** d)
    # Shifting (Lind et al. 2012, as a velocity): w_i - v_i = -beta h_i |v_i| grad C_i,
    # off where the kernel support is truncated (a free edge), where it would push the
    # edge particles out.
    factor = 0.0
    if concentration >= settings[2]:
        factor = -settings[1] * h * np.sqrt(magnitude)
    for a in range(d):
        shift[i, a] = factor * accumulated[d + 2 + a]
    shift[i, d] = concentration
    empty = 0.0
    for k in range(CONES):
        if accumulated[2 * d + 2 + k] == 0.0:
            empty = 1.0
    shift[i, d + 1] = empty


@njit(cache=True)
def quality_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus, q_plus,
                 w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """The scheme's pair area A_ij (fields: volume, the correction lambda (d columns);
    settings: 1.0 if closed): sums of A_ij, of A_ij (x) (x_j - x_i) and of |A_ij|."""
    d = normal.shape[0]
    volume_i = fields[i, VOLUME]
    volume_j = fields[j, VOLUME]
    magnitude = 0.0
    for a in range(d):
        vector[a] = 2.0 * volume_i * volume_j * grad_w * normal[a]
        if settings[0] > 0.0:
            vector[a] += fields[i, 1 + a] - fields[j, 1 + a]
        magnitude += vector[a] * vector[a]
        out_i[a] = vector[a]
        out_j[a] = -vector[a]
    for a in range(d):
        for b in range(d):
            # A_ji (x) (x_i - x_j) = A_ij (x) (x_j - x_i): the same for both.
            out_i[d + a * d + b] = vector[a] * r * normal[b]
            out_j[d + a * d + b] = vector[a] * r * normal[b]
    out_i[d + d * d] = np.sqrt(magnitude)
    out_j[d + d * d] = np.sqrt(magnitude)
    return 0.0


@njit(cache=True)
def quality_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity,
                     flux, source, gradient_sum, closure, area, reproduction):
    d = gradient_sum.shape[0]
    for a in range(d):
        closure[i, a] = accumulated[a]
        for b in range(d):
            reproduction[i, a * d + b] = accumulated[d + a * d + b]
    area[i] = accumulated[d + d * d]


@njit(cache=True)
def volume_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus, q_plus,
                w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """The kernel sum ``sum_j W(r_ij, h_ij)`` over the neighbours (fields: volume,
    smoothing length; settings: kappa)."""
    hij = 0.5 * (fields[i, 1] + fields[j, 1])
    value = settings[0] * kernel.shape(r / hij) / hij ** normal.shape[0]
    out_i[0] = value
    out_j[0] = value
    return 0.0


@njit(cache=True)
def volume_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity,
                    flux, source, gradient_sum, dpositions, volumes, dextensive):
    """``volumes[i] = 1 / sum_j W(r_ij, h_ij)``, the particle itself included."""
    h = fields[i, 1]
    volumes[i] = 1.0 / (accumulated[0] + settings[0] * kernel.shape(0.0) / h ** gradient_sum.shape[0])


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
        geometry: Literal["kernel", "closed"] = Field(
            "kernel", description="kernel: the pair areas 2 V_i V_j grad W_ij (the paper's); "
                                  "closed: plus the least-norm antisymmetric correction that "
                                  "makes sum_j A_ij = 0 for every particle (conservative and "
                                  "free-stream preserving)")
        form: Literal["consistent", "conservative"] | None = Field(
            None, description="kernel geometry only: consistent: eq. (2) with H_i "
                              "(free-stream preserving; the default); conservative: without "
                              "it (exactly conservative). The closed geometry is both.")
        motion: Literal["lagrangian", "eulerian", "shifted"] = Field(
            "lagrangian", description="particle velocity: the fluid's (lagrangian), zero "
                                      "(eulerian), or the fluid's plus a shifting velocity "
                                      "that keeps the particle set regular (shifted)")
        shifting: float = Field(2.0, gt=0.0, description="shifted motion: w_i = v_i - shifting "
                                "h_i |v_i| grad C_i")
        shifting_repulsion: float = Field(0.2, ge=0.0, description="shifted motion: R of "
                                          "Lind et al.'s close-pair term, grad C_i = sum_j V_j "
                                          "(1 + R (W_ij / W(dp_i))^4) grad W_ij, dp_i = V_i^(1/d)")
        free_surface: float = Field(0.9, gt=0.0, lt=1.0, description="shifted motion: no "
                                    "shifting where the kernel sum C_i is below this (a "
                                    "support truncated by a free edge)")
        closure_tolerance: float = Field(
            1e-13, gt=0.0, lt=1e-3, description="closed geometry: largest |sum_j A_ij| "
                                               "allowed, relative to the largest sum_j |A_ij|")
        closure_iterations: int = Field(20000, ge=1, description="closed geometry: conjugate "
                                        "gradient iterations at most per solve")
        volume: Literal["evolved", "recomputed"] = Field(
            "evolved", description="evolved: V_i by dV/dt (eq. 3); recomputed: V_i = 1 / "
                                   "sum_j W(r_ij, h_ij) from the particle set after every "
                                   "stage, V_i q_i carried over (positive by construction)")
        sigma: float = Field(2.0, gt=0.0, description="h_i = sigma V_i^(1/d)")

        @model_validator(mode="after")
        def _form_of_the_geometry(self):
            if self.geometry == "closed" and self.form is not None:
                raise ValueError("form applies to geometry = 'kernel' only: the closed "
                                 "geometry is conservative and free-stream preserving")
            return self

    def __init__(self, parameters=None, *, equation, kernel, riemann, reconstruction,
                 boundary, dimension):
        super().__init__(parameters)
        self.equation, self.kernel, self.riemann = equation, kernel, riemann
        self.reconstruction, self.boundary, self.dimension = reconstruction, boundary, dimension
        self.params = equation.params
        self.kappa = kernel.normalisation(dimension)
        self.particles = ParticleKernels(equation)
        self.search = PairSearch(dimension)
        parameters = self.parameters
        self.closed = parameters.geometry == "closed"
        domain = boundary.domain
        self.free_edges = domain is None or not all(domain.periodic)
        self.motion = {"lagrangian": LAGRANGIAN, "eulerian": EULERIAN,
                       "shifted": SHIFTED}[parameters.motion]
        consistent = not self.closed and parameters.form != "conservative"
        self.correction_column = 1
        self.edge_column = self.correction_column + dimension
        self.reconstruction_column = self.correction_column + (dimension + 1 if self.closed else 0)
        self.shift_column = self.reconstruction_column + reconstruction.columns(equation)
        equation_ns = namespace("equation", equation.compiled_functions())
        kernel_ns = namespace("kernel", kernel.compiled_functions())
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
                                HAS_SOURCE=equation.has_source, CONSISTENT=consistent,
                                CLOSED=self.closed, CORRECTION=self.correction_column,
                                EDGE=self.edge_column, SHIFT=self.shift_column,
                                RECONSTRUCTION=self.reconstruction_column, **self.namespaces)
        self.fluxes = self._pair_pass(interaction, equation.nvar + 1 + dimension)
        self._geometry_pass = None
        if self.closed or self.motion == SHIFTED:
            axes = cone_axes(dimension) if self.closed and self.free_edges else np.zeros((0, dimension))
            self._geometry_pass = self._pair_pass(namespace(
                "interaction", {"pair": geometry_pair, "particle": geometry_particle},
                equation=equation_ns, kernel=kernel_ns, CONES=axes.shape[0], CONE_AXES=axes),
                2 * dimension + 2 + axes.shape[0])
        self.closure = Closure(dimension, parameters.closure_tolerance,
                               parameters.closure_iterations) if self.closed else None
        self._divergence_pass = None
        self._quality_pass = None
        self._volume_pass = None
        self._fields = np.empty((0, 0))

    def _pair_pass(self, interaction, accumulators: int) -> PairPass:
        return PairPass(interaction, accumulators, equation=self.equation, kernel=self.kernel,
                        dimension=self.dimension)

    def _neighbourhood(self, state, margin: float | None = None):
        """Locals, the ghosts within ``margin`` (at least the kernel radius) and the pairs
        within the kernel support."""
        return neighbourhood(state, self.boundary, self.search,
                             self.smoothing_length(state.volumes), self.kernel.support, margin)

    def divergence(self, state, columns: tuple[int, ...]) -> np.ndarray:
        """The particle estimate ``div u_i = sum_j V_j (u_j - u_i) . grad_i W_ij`` (N,) of
        the vector field u whose components are the conserved columns ``columns`` (d of
        them); exact for linear fields on a complete kernel support."""
        if self._divergence_pass is None:
            self._divergence_pass = self._pair_pass(
                namespace("interaction", {"pair": divergence_pair,
                                          "particle": divergence_particle}), 1)
        n = state.size
        hood = self._neighbourhood(state)
        ext = hood.particles
        fields = np.empty((hood.extended_size, 1 + self.dimension))
        fields[:, VOLUME] = ext.volumes
        fields[:, 1:] = ext.conserved[:, list(columns)]
        divergence = np.empty(n)
        self._divergence_pass.run(hood, fields, (), self.params, state.conserved,
                                  np.empty((n, self.dimension)), divergence,
                                  np.empty((n, self.equation.nvar)))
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
        ext = self.boundary.extend(state.positions, state.volumes, state.conserved,
                                   self.reconstruction.stencil_radius(state.volumes,
                                                                      self.dimension))
        h = ext.of_locals(self.smoothing_length(state.volumes))
        column = self.reconstruction_column
        fields = np.empty((ext.volumes.shape[0], column + self.reconstruction.columns(self.equation)))
        fields[:, VOLUME] = ext.volumes
        no_pairs = np.empty((0, 0), np.int64)
        context = PairContext(ext.positions, ext.volumes, ext.conserved, h, n, ext.source,
                              no_pairs, np.empty(0, np.int64), self.equation,
                              self.particles.primitives)
        self.reconstruction.prepare(context, fields[:, column:])
        return ext, fields, column

    def smoothing_length(self, volumes):
        return self.parameters.sigma * particle_spacing(volumes, self.dimension)

    def spatial_order(self, state):
        """Particles sorted by the cells of the neighbour search (a stable sort)."""
        if state.size < 2:
            return None
        h = self.smoothing_length(state.volumes)
        return self.search.cell_order(state.positions, self.kernel.support * float(h.max()))

    def _fields_buffer(self, m: int, columns: int) -> np.ndarray:
        """The flux pass's fields (M, F), kept between evaluations."""
        if self._fields.shape[0] < m or self._fields.shape[1] != columns:
            self._fields = np.empty((m, columns))
        return self._fields[:m]

    def geometry(self, hood):
        """The kernel areas' sums of the local particles of ``hood``: ``closure (N, d)``
        = ``sum_j A_ij / V_i``, ``area (N,)`` = ``sum_j |A_ij| / V_i``, the shifting
        velocity ``shift (N, d)``, the kernel sum ``C (N,)`` = ``sum_j V_j W_ij`` and the
        particles with an empty cone ``(N,)`` (closed geometry with free edges)."""
        n, d = hood.size, self.dimension
        fields = np.empty((hood.extended_size, 2))
        fields[:, VOLUME] = hood.particles.volumes
        fields[:, 1] = hood.smoothing_length
        settings = (self.kappa, self.parameters.shifting, self.parameters.free_surface,
                    self.parameters.shifting_repulsion)
        closure, area, shift = np.empty((n, d)), np.empty(n), np.empty((n, d + 2))
        self._geometry_pass.run(hood, fields, settings, self.params, hood.particles.conserved,
                                closure, area, shift)
        return closure, area, shift[:, :d], shift[:, d], shift[:, d + 1] > 0.0

    def geometry_quality(self, state) -> dict[str, np.ndarray]:
        """The scheme's pair areas A_ij at ``state``, per local particle:
        ``closure (N, d)`` = ``sum_j A_ij`` (zero where closed), ``area (N,)`` =
        ``sum_j |A_ij|``, ``reproduction (N, d, d)`` = ``sum_j A_ij (x) (x_j - x_i)``
        (``2 V_i I`` where linear fields are reproduced) and ``edge (N,)``, the
        particles on a free edge (closed geometry)."""
        n, d = state.size, self.dimension
        hood = self._neighbourhood(state)
        fields = np.zeros((hood.extended_size, 1 + d))
        fields[:, VOLUME] = hood.particles.volumes
        edge = np.zeros(n, np.bool_)
        if self.closed:
            correction, edge, _ = self._correction(state, hood)
            fields[:, 1:] = hood.of_locals(correction)
        if self._quality_pass is None:
            self._quality_pass = self._pair_pass(namespace(
                "interaction", {"pair": quality_pair, "particle": quality_particle}),
                d + d * d + 1)
        closure, area, reproduction = np.empty((n, d)), np.empty(n), np.empty((n, d * d))
        self._quality_pass.run(hood, fields, (1.0 if self.closed else 0.0,), self.params,
                               state.conserved, closure, area, reproduction)
        return {"closure": closure, "area": area, "reproduction": reproduction.reshape(n, d, d),
                "edge": edge}

    def _correction(self, state, hood):
        """From one pass over the pairs: the closed geometry's ``lambda (N, d)`` and
        free-edge marks ``(N,)`` (None and none marked for the kernel geometry), and
        the shifting velocity ``(N, d)``."""
        n = state.size
        closure, area, shift, _, empty = self.geometry(hood)
        edge = np.zeros(n, np.bool_)
        if not self.closed:
            return None, edge, shift
        source = hood.particles.source
        if self.free_edges:
            self.closure.compiled.widen(hood.neighbours, hood.counts, source, n, empty, edge)
        correction = self.closure.solve(state.volumes[:, None] * closure,
                                        float(np.max(state.volumes * area)), hood.neighbours,
                                        hood.counts, source, n, state.ids, edge)
        return correction, edge, shift

    def kernel_volumes(self, state) -> np.ndarray:
        """``1 / sum_j W(r_ij, h_ij)`` (N,) at ``state`` (its volumes give h)."""
        if self._volume_pass is None:
            self._volume_pass = self._pair_pass(namespace(
                "interaction", {"pair": volume_pair, "particle": volume_particle},
                kernel=namespace("kernel", self.kernel.compiled_functions())), 1)
        n = state.size
        hood = self._neighbourhood(state)
        fields = np.empty((hood.extended_size, 2))
        fields[:, VOLUME] = hood.particles.volumes
        fields[:, 1] = hood.smoothing_length
        volumes = np.empty(n)
        self._volume_pass.run(hood, fields, (self.kappa,), self.params, state.conserved,
                              np.empty((n, self.dimension)), volumes,
                              np.empty((n, self.equation.nvar)))
        return volumes

    def update_volumes(self, state, keep_extensive: bool = True) -> None:
        if self.parameters.volume != "recomputed":
            return
        volumes = self.kernel_volumes(state)
        if keep_extensive:
            state.conserved = state.conserved * (state.volumes / volumes)[:, None]
        state.volumes = volumes

    def initial_volumes(self, state) -> None:
        """The fixed point ``V_i = 1 / sum_j W(r_ij, h_ij(V))`` of the recomputed volumes,
        to VOLUME_TOLERANCE relative, so that particles at rest keep their volumes."""
        if self.parameters.volume != "recomputed":
            return
        for _ in range(VOLUME_ITERATIONS):
            volumes = self.kernel_volumes(state)
            change = float(np.max(np.abs(volumes / state.volumes - 1.0), initial=0.0))
            state.volumes = volumes
            if change <= VOLUME_TOLERANCE:
                return
        raise ConfigError(f"[scheme] volume = 'recomputed': the volumes 1 / sum_j W_ij did "
                          f"not settle within {VOLUME_ITERATIONS} iterations (last relative "
                          f"change {change:.3g}); check the particle set and sigma")

    def particle_velocity(self, state, fluid_velocity):
        """The particles' velocities w_i (N, d) for the fluid velocities v_i (N, d) of
        ``state``: v_i, zero, or v_i plus the shifting velocity, by the motion."""
        if self.motion == LAGRANGIAN:
            return fluid_velocity
        if self.motion == EULERIAN:
            return np.zeros_like(fluid_velocity)
        return fluid_velocity + self.geometry(self._neighbourhood(state))[2]

    def rhs(self, state):
        clock = time.perf_counter
        start = clock()
        n = state.size
        d = self.dimension
        hood = self._neighbourhood(
            state, self.reconstruction.stencil_radius(state.volumes, self.dimension))
        ext = hood.particles
        searched = clock()
        fields = self._fields_buffer(hood.extended_size,
                                     self.shift_column + (d if self.motion == SHIFTED else 0))
        fields[:, VOLUME] = ext.volumes
        timings = {}
        if self._geometry_pass is not None:
            correction, edge, shift = self._correction(state, hood)
            if self.closed:
                column = self.correction_column
                fields[:, column:column + d] = hood.of_locals(correction)
                fields[:, self.edge_column] = hood.of_locals(edge.astype(float))
            if self.motion == SHIFTED:
                column = self.shift_column
                fields[:, column:column + d] = hood.of_locals(shift)
            timings["geometry"] = clock() - searched
        geometry_done = clock()
        context = PairContext(ext.positions, ext.volumes, ext.conserved, hood.smoothing_length,
                              n, ext.source, hood.neighbours, hood.counts, self.equation,
                              self.particles.primitives)
        self.reconstruction.prepare(context,
                                    fields[:, self.reconstruction_column:self.shift_column])
        reconstructed = clock()
        dpositions = np.empty((n, d))
        dvolumes = np.empty(n)
        dextensive = np.empty((n, self.equation.nvar))
        speed = self.fluxes.run(hood, fields, (float(self.motion),), self.params,
                                state.conserved, dpositions, dvolumes, dextensive)
        done = clock()
        timings.update({"search": searched - start, "reconstruction": reconstructed - geometry_done,
                        "fluxes": done - reconstructed})
        return Derivatives(dpositions, dvolumes, dextensive, speed, timings)


@hookimpl
def register_schemes(register):
    register(Vila)
