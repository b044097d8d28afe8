r"""Standard SPH (Gingold & Monaghan 1977) with Monaghan's artificial viscosity.

Particle i carries the mass ``m_i = V_i rho_i``, which is constant: the scheme returns
``d(V rho)_i/dt = 0`` exactly. With ``P_i = p_i / rho_i^2``, ``v_ij = v_i - v_j``,
``r_ij = r_i - r_j`` and ``grad_i W_ij = grad_i W(|r_ij|, h_ij)``, ``h_ij = (h_i + h_j)/2``,
``h_i = sigma V_i^(1/d)``, the symmetric forms (Monaghan 1992, 2005) are

.. math::
    \frac{d}{dt}(m_i v_i) = -\sum_j m_i m_j (P_i + P_j + \Pi_{ij})\,\nabla_i W_{ij},

    \frac{d}{dt}(m_i e_i) = -\sum_j m_i m_j \left(P_i v_j + P_j v_i
        + \Pi_{ij} \tfrac12 (v_i + v_j)\right)\cdot\nabla_i W_{ij},

    \frac{d}{dt} r_i = v_i,

``e`` the specific total energy (Euler only; the Tait equation has no energy). Every
pair adds opposite amounts to i and j, so total mass, momentum and energy are conserved
to round-off in a periodic box, by any integrator that combines states linearly.

Monaghan's viscosity (Monaghan & Gingold 1983; Monaghan 1992):
``Pi_ij = (-alpha cbar_ij mu_ij + beta mu_ij^2) / rhobar_ij`` with
``mu_ij = h_ij v_ij.r_ij / (|r_ij|^2 + eta^2)``, ``eta^2 = 0.01 h_ij^2``, if
``v_ij.r_ij < 0`` (approaching), else ``Pi_ij = 0``; ``cbar_ij``, ``rhobar_ij`` the means.

Density, ``[scheme] density``:

- ``summation`` (the default; Gingold & Monaghan's): ``rho_i = m_i W(0, h_i) +
  sum_j m_j W_ij``, a pair pass over kernel values before the force pass. The pressure,
  sound speed and forces use it, with the state's specific velocity and energy (``q_i``
  scaled by ``rho_i / q_i[0]``): the state is read as ``V_i = m_i / rho_i``. The
  integrators combine ``(r, V, V q)``, and this scheme does not set ``V_i`` after a
  stage (``Scheme.update_volumes``, which V&BM's recomputed volumes use, would allow
  it), so ``dV_i/dt = -(V_i/rho_i) d rho_i/dt`` is returned as in the continuity form,
  which moves ``h_i`` with the density. The dynamics depend on the state's ``V_i`` only
  through ``h_i`` (the masses and the ``V_i q_i`` are combined exactly), but the state's
  own density ``m_i / V_i`` is the continuity-evolved one: ``primitives(state)`` gives
  the primitive variables as the forces see them (on Sod at t = 0.2 the two densities
  differ by up to 71%, at the contact).
- ``continuity``: ``d rho_i/dt = sum_j m_j v_ij.grad_i W_ij`` and
  ``dV_i/dt = -(V_i/rho_i) d rho_i/dt``; the state's ``V_i`` and ``m_i/V_i`` are the
  evolved ones. It keeps a density jump sharp, and at a contact between particles of
  unequal mass (Sod on equal spacing) the first light particle sees ``P_i = p_i/rho_i^2``
  6.4 times its heavy neighbour's and is ejected (its density falls from 0.125 to
  0.019 by t = 0.0026). It suits weakly compressible flow (Tait), where ``p = 0`` at
  ``rho0`` also makes a free edge force-free.

At a free edge (no ghosts) with ``p > 0`` the sums are one-sided: the edge is a free
surface and the gas expands into vacuum, unlike V&BM's consistent form.

Pressure and sound speed: ``c_i = (s_max - s_min)/2`` from the equation's wave speeds
along any unit vector; the pressure from the equation's compiled ``pressure`` (Euler:
the last primitive variable; Tait: ``c0^2 (rho - rho0)``), and its ``fluid_layout``
says where density, momentum and energy are.

Signal speed per pair, for the time step: half of Monaghan's (1997)
``v_sig = c_i + c_j - 3 min(0, v_ij.r_ij/|r_ij|)``, so that for a pair at rest it is the
sound speed, as for V&BM's Riemann solvers, and ``[integrator] cfl`` means the same.

It uses no Riemann solver and no reconstruction: a run that configures either (other
than the defaults) is refused.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ...core.columns import Columns
from ...core.driver import PairPass, cell_order, neighbourhood
from ...core.errors import ConfigError
from ...core.hookspecs import hookimpl
from ...core.interfaces import PluginParameters, Scheme
from ...core.neighbours import PairSearch
from ...core.particles import ParticleKernels
from ...core.specialise import namespace
from ...core.state import Derivatives, particle_spacing

equation = kernel = eos = None  # bound per specialisation
SUMMATION = False  # bound per specialisation: density by summation (else continuity)
ENERGY = True  # bound per specialisation: the equation has a total energy variable
HAS_SOURCE = False  # bound per specialisation: the equation has a source term
DIM = 1  # bound per specialisation
KAPPA = 1.0  # bound per specialisation: the kernel's normalisation in DIM dimensions

# eta^2 / h_ij^2 in mu_ij: keeps mu bounded for close pairs (Monaghan 1992).
ETA2 = 0.01

# Bound per specialisation: the first columns of the blocks of the fields, one row per
# local or ghost particle (StandardSPH.columns).
VOLUME = MASS = SMOOTHING_LENGTH = DENSITY = PRESSURE = SOUND = VELOCITY = 0


@njit(cache=True)
def density_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus,
                 q_plus, w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """m_j W_ij to i's density sum, m_i W_ij to j's (W_ij at h_ij, the same for both)."""
    hij = 0.5 * (fields[i, SMOOTHING_LENGTH] + fields[j, SMOOTHING_LENGTH])
    weight = KAPPA * kernel.shape(r / hij) / hij ** DIM
    out_i[0] = fields[j, MASS] * weight
    out_j[0] = fields[i, MASS] * weight
    return 0.0


@njit(cache=True)
def density_particle(conserved, fields, settings, params, i, accumulated, q, w, velocity,
                     flux, source, normal, dpositions, dvolumes, dextensive):
    """Fill particle i's density, P_i = p_i/rho_i^2, sound speed and velocity."""
    for v in range(q.shape[0]):
        q[v] = conserved[i, v]
    if SUMMATION:
        h = fields[i, SMOOTHING_LENGTH]
        rho = accumulated[0] + fields[i, MASS] * KAPPA * kernel.shape(0.0) / h ** DIM
        scale = rho / q[0]
        for v in range(q.shape[0]):
            q[v] *= scale
    else:
        rho = q[0]
    equation.cons2prim(q, params, w)
    p = eos.pressure(q, w, params)
    normal[0] = 1.0
    for a in range(1, DIM):
        normal[a] = 0.0
    slowest, fastest = equation.wave_speeds(q, w, normal, params)
    equation.velocity(q, w, params, velocity)
    fields[i, DENSITY] = rho
    fields[i, PRESSURE] = p / (rho * rho)
    fields[i, SOUND] = 0.5 * (fastest - slowest)
    for a in range(DIM):
        fields[i, VELOCITY + a] = velocity[a]


@njit(cache=True)
def force_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus, q_plus,
               w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """Accumulators: d(m v)/dt (DIM), d(m e)/dt if ENERGY, then d rho/dt."""
    alpha, beta = settings
    vi_n = 0.0
    vj_n = 0.0
    for a in range(DIM):
        vi_n += fields[i, VELOCITY + a] * normal[a]
        vj_n += fields[j, VELOCITY + a] * normal[a]
    # normal points from i to j, so v_ij.r_ij = -r vn and the pair approaches if vn > 0.
    vn = vi_n - vj_n
    sound = 0.5 * (fields[i, SOUND] + fields[j, SOUND])
    viscosity = 0.0
    if vn > 0.0:
        hij = 0.5 * (fields[i, SMOOTHING_LENGTH] + fields[j, SMOOTHING_LENGTH])
        mu = -hij * r * vn / (r * r + ETA2 * hij * hij)
        viscosity = (beta * mu - alpha * sound) * mu / (0.5 * (fields[i, DENSITY]
                                                              + fields[j, DENSITY]))
    mass_i = fields[i, MASS]
    mass_j = fields[j, MASS]
    pressure_i = fields[i, PRESSURE]
    pressure_j = fields[j, PRESSURE]
    weight = mass_i * mass_j * grad_w
    push = weight * (pressure_i + pressure_j + viscosity)
    for a in range(DIM):
        out_i[a] = -push * normal[a]
        out_j[a] = push * normal[a]
    if ENERGY:
        work = weight * (pressure_i * vj_n + pressure_j * vi_n + viscosity * 0.5 * (vi_n + vj_n))
        out_i[DIM] = -work
        out_j[DIM] = work
    last = out_i.shape[0] - 1
    out_i[last] = mass_j * grad_w * vn
    out_j[last] = mass_i * grad_w * vn
    return sound + 1.5 * max(vn, 0.0)


@njit(cache=True)
def force_particle(conserved, fields, settings, params, i, accumulated, q, w, scratch, flux,
                   source, vector, dpositions, dvolumes, dextensive):
    dextensive[i, 0] = 0.0
    for a in range(DIM):
        dpositions[i, a] = fields[i, VELOCITY + a]
        dextensive[i, 1 + a] = accumulated[a]
    if ENERGY:
        dextensive[i, DIM + 1] = accumulated[DIM]
    density_rate = accumulated[accumulated.shape[0] - 1]
    dvolumes[i] = -fields[i, VOLUME] / fields[i, DENSITY] * density_rate
    if HAS_SOURCE:
        # The equation's source per unit volume at the SPH density, times the
        # particle's volume m_i / rho_i (gravity: m_i g and m_i v_i.g).
        rho = fields[i, DENSITY]
        scale = rho / conserved[i, 0]
        for v in range(q.shape[0]):
            q[v] = conserved[i, v] * scale
        equation.cons2prim(q, params, w)
        equation.source(q, w, params, source)
        for v in range(q.shape[0]):
            dextensive[i, v] += fields[i, MASS] / rho * source[v]


class StandardSPH(Scheme):
    """Standard SPH (Gingold–Monaghan) with Monaghan's artificial viscosity."""

    name = "standard-sph"
    components = ("equation", "kernel", "boundary")

    class Parameters(PluginParameters):
        density: Literal["continuity", "summation"] = Field(
            "summation", description="continuity: d rho/dt = sum_j m_j v_ij.grad W_ij; "
                                      "summation: rho_i = sum_j m_j W_ij")
        alpha: float = Field(1.0, ge=0.0, description="linear artificial viscosity (Monaghan)")
        beta: float = Field(2.0, ge=0.0, description="quadratic artificial viscosity (Monaghan)")
        # Below 1 the cubic spline's support 2h holds hardly a neighbour (below 0.5 none:
        # the state never changes); above 4 a particle has over 200 neighbours in 2D and
        # 2,000 in 3D (sigma = inf: one pair list of every particle).
        sigma: float = Field(2.0, ge=1.0, le=4.0, description="h_i = sigma V_i^(1/d)")

    def __init__(self, parameters=None, *, equation, kernel, riemann, reconstruction,
                 boundary, dimension):
        super().__init__(parameters, equation=equation, kernel=kernel, riemann=riemann,
                         reconstruction=reconstruction, boundary=boundary,
                         dimension=dimension)
        if equation.pressure is None or equation.fluid_layout is None:
            raise ConfigError(f"scheme 'standard-sph' needs a fluid equation with a pressure "
                              f"(Equation.fluid_layout and Equation.pressure); "
                              f"'{equation.name}' has none")
        pressure = equation.pressure
        energy = equation.fluid_layout == "density-momentum-energy"
        self.params = equation.params
        self.kappa = kernel.normalisation(dimension)
        self.search = PairSearch(dimension)
        self.particle_kernels = ParticleKernels(equation)
        self.summation = self.parameters.density == "summation"
        self.settings = (float(self.parameters.alpha), float(self.parameters.beta))
        kernel_ns = namespace("kernel", kernel.compiled_functions(),
                              **kernel.compiled_constants(dimension))
        bound = dict(equation=namespace("equation", equation.compiled_functions()),
                         eos=namespace("eos", {"pressure": pressure}), kernel=kernel_ns,
                         SUMMATION=self.summation, ENERGY=energy, DIM=dimension,
                         KAPPA=self.kappa, HAS_SOURCE=equation.has_source)
        self.nacc = dimension + (2 if energy else 1)
        # The particle pass of the density fills the columns the forces read.
        columns = Columns(volume=1, mass=1, smoothing_length=1, density=1, pressure=1,
                          sound=1, velocity=dimension)
        self.density_pass = PairPass(
            {"pair": density_pair, "particle": density_particle}, columns, 1, bound=bound,
            equation=equation, kernel=kernel, dimension=dimension)
        self.force_pass = PairPass(
            {"pair": force_pair, "particle": force_particle}, columns, self.nacc,
            bound=bound, equation=equation, kernel=kernel, dimension=dimension)

    def smoothing_length(self, volumes):
        return self.parameters.sigma * particle_spacing(volumes, self.dimension)

    def spatial_order(self, state):
        """Particles sorted by the cells of the neighbour search (a stable sort)."""
        return cell_order(state, self.search, self.smoothing_length(state.volumes),
                          self.kernel.support)

    def _particle_data(self, state):
        """Ghosts, pairs and the fields of every local and ghost particle (the
        summation pass first in that form); what the force pass needs."""
        n = state.size
        hood = neighbourhood(state, self.boundary, self.search,
                             self.smoothing_length(state.volumes), self.kernel.support)
        ext = hood.particles
        m = hood.extended_size
        searched = time.perf_counter()
        fields = self.density_pass.fields(m)
        block = self.density_pass.block
        block(fields, "volume")[:, 0] = ext.volumes
        block(fields, "mass")[:, 0] = ext.volumes * ext.conserved[:, 0]
        block(fields, "smoothing_length")[:, 0] = hood.smoothing_length
        if self.summation:
            density, density_speed = self.density_pass.pair_sums(hood, fields, self.settings,
                                                                 self.params)
        else:
            # No pair sums: the particle pass alone fills the fields from the state.
            density, density_speed = np.empty((0, n, 1)), np.empty((0, n))
        self.density_pass.particle_terms(density, density_speed, n, state.conserved, fields,
                                         self.settings, self.params,
                                         np.empty((n, self.dimension)), np.empty(n),
                                         np.empty((n, self.equation.nvar)))
        if m > n:
            fields[:] = hood.of_locals(fields[:n])
            if ext.mirror is not None:
                block(fields, "velocity")[:] *= ext.mirror
        return hood, fields, searched

    def primitives(self, state):
        """Primitive variables (N, nprim) as the forces see them: in the summation form
        with the summation density and the state's specific velocity and energy; in the
        continuity form the state's own."""
        fields = self._particle_data(state)[1]
        density = self.density_pass.block(fields, "density")[:state.size, 0]
        scale = density / state.conserved[:, 0]
        return self.particle_kernels.primitives(state.conserved * scale[:, None])

    def rhs(self, state, midpoints=None):
        if midpoints is not None:
            raise ConfigError("scheme 'standard-sph' has no pair midpoint states to replace")
        clock = time.perf_counter
        start = clock()
        n = state.size
        hood, fields, searched = self._particle_data(state)
        prepared = clock()
        dpositions = np.empty((n, self.dimension))
        dvolumes = np.empty(n)
        dextensive = np.empty((n, self.equation.nvar))
        speed = self.force_pass.run(hood, fields, self.settings, self.params, state.conserved,
                                    dpositions, dvolumes, dextensive)
        done = clock()
        return Derivatives(dpositions, dvolumes, dextensive, speed,
                           {"search": searched - start, "density": prepared - searched,
                            "forces": done - prepared})


@hookimpl
def register_schemes(register):
    register(StandardSPH)
