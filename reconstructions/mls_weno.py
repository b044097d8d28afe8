"""MLS-WENO reconstruction (paper section 2.1, eqs. 12-22; Avesani et al. 2014).

Each particle gets a polynomial of degree M in the rescaled offset
``xi = (x - x_i) / h_mls``, ``h_mls = sigma_mls V_i^(1/d)`` (eq. 22 in d dimensions,
NOTES.md), that passes through the particle's own value: ``u_i(x) = u_i + sum_m w_m
phi_m(xi)`` with the monomials ``phi_m`` of degree 1..M (eqs. 13-16). The coefficients
are the WENO combination (eqs. 18-21) of least-squares fits on a central and several
one-sided stencils (``sphfv.reconstructions.mls_fit``). The Vila scheme evaluates the
polynomials of both particles of a pair at its midpoint (eqs. 8-9).

``variables = "conserved"`` reconstructs q component by component (the paper);
``"primitive"`` reconstructs the primitive variables and converts at the midpoint.

Beyond the paper (docs/theory.md, "Robustness"): a midpoint state whose density or
pressure (the equation's positive primitives) leaves the range of the particle's stencil
neighbourhood, widened by ``bounds_relaxation`` times that range, is replaced by the
particle's own state: an a-posteriori order reduction at that midpoint, in the spirit of
MOOD's discrete maximum principle (Clain, Diot, Loubère 2011; Nogueira et al. 2016).
Without it the strong blast EP2 produces midpoint densities near zero next to the
contact, their sound speeds collapse the time step and M = 3 fails.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ..core.hookspecs import hookimpl
from ..core.interfaces import Columns, PairContext, PluginParameters, Reconstruction
from ..core.neighbours import StencilSearch
from ..core.state import particle_spacing
from ..core.specialise import specialise
from . import mls_fit
from .mls_fit import power

equation = None  # bound per specialisation
DIM = ORDER = NCOEF = 0
PRIMITIVE = False
POSITIVE = (0,)  # indices of the positive primitives, bound per specialisation
# Bound per specialisation: the first columns of the blocks of a particle's row
# (midpoint_layout).
SCALE = OWN_CONSERVED = OWN_PRIMITIVE = BOUNDS = COEFFICIENTS = 0


def midpoint_layout(equation, coefficients: int) -> Columns:
    """A particle's row for polynomial midpoint states: the scale of its offsets (h_mls,
    or the ADER element's half-width), its own state (conserved, primitive: the
    fallback of a rejected midpoint state), the admissible range of the positive
    primitives (lower, upper per primitive) and ``coefficients`` polynomial
    coefficients; shared by MLS-WENO and the ADER predictor."""
    return Columns(scale=1, own_conserved=equation.nvar, own_primitive=equation.nprim,
                   bounds=2 * len(equation.positive_primitives), coefficients=coefficients)


def mirror_midpoint_rows(rows, layout: Columns, signs, equation, exponents, primitive: bool,
                         blocks: int = 1) -> np.ndarray:
    """Rows of ``midpoint_layout`` (``blocks`` of them side by side, one per time node)
    reflected across the axes where ``signs (G, d)`` is -1: the own state's vector
    components flip, and the coefficient of monomial k of variable v (index
    ``v * K + k``, ``exponents (K, d)`` its powers) takes the factor of v times
    ``prod_a signs_a^(exponent_a)``. ``primitive``: the coefficients are of the
    primitive variables, else of the conserved ones."""
    conserved, primitives = equation.mirror_factors(signs)
    variable = primitives if primitive else conserved
    parity = np.prod(np.where(signs[:, None, :] < 0.0, (-1.0) ** exponents[None], 1.0), axis=2)
    factor = (variable[:, :, None] * parity[:, None, :]).reshape(signs.shape[0], -1)
    out = rows.copy()
    for b in range(blocks):
        block = out[:, b * layout.size:(b + 1) * layout.size]
        layout.block(block, "own_conserved")[:] *= conserved
        layout.block(block, "own_primitive")[:] *= primitives
        layout.block(block, "coefficients")[:] *= factor
    return out


@njit(cache=True, inline="always")
def _evaluate(fields, own, coefficients, i, x, y, z, out):
    """out[v] = u_i,v + sum_m w_m,v phi_m(x, y, z) from particle i's row of fields, the
    monomials in the order of ``mls_fit.basis``."""
    for v in range(out.shape[0]):
        value = fields[i, own + v]
        k = 0
        for degree in range(1, ORDER + 1):
            for c in range(degree + 1 if DIM > 2 else 1):
                for b in range(degree - c + 1 if DIM > 1 else 1):
                    value += (fields[i, coefficients + k + NCOEF * v]
                              * power(x, degree - b - c) * power(y, b) * power(z, c))
                    k += 1
        out[v] = value


@njit(cache=True, inline="always")
def keep_within_bounds(fields, i, bounds, positive, own_q, own_w, q_out, w_out):
    """Replace the state ``q_out, w_out`` by particle i's own (``fields[i, own_q:]``,
    ``fields[i, own_w:]``) unless each positive primitive ``positive[m]`` is positive and
    within ``[fields[i, bounds + 2m], fields[i, bounds + 2m + 1]]``.

    ``positive`` is the caller's tuple of indices (its bound ``POSITIVE``): this helper
    reads no constant of its own module, whose ``POSITIVE`` is a placeholder, because
    other templates call it (the ADER predictor's ``predicted_midpoint_state``)."""
    admissible = True
    for m in range(len(positive)):
        value = w_out[positive[m]]
        lower = fields[i, bounds + 2 * m]
        upper = fields[i, bounds + 2 * m + 1]
        # Bitwise, not short-circuit: with 'and' numba kept the reference counting of
        # every array of the pair loop (docs/performance.md, "Design measurements").
        admissible = admissible & (value > 0.0) & (value >= lower) & (value <= upper)
    # A select per entry, not a branch around the copy: the branch made the pair loop
    # several times slower (docs/performance.md, "Design measurements").
    for v in range(q_out.shape[0]):
        q_out[v] = q_out[v] if admissible else fields[i, own_q + v]
    for v in range(w_out.shape[0]):
        w_out[v] = w_out[v] if admissible else fields[i, own_w + v]


@njit(cache=True)
def mls_midpoint_state(fields, column, i, normal, distance, params, q_out, w_out):
    h = fields[i, column + SCALE]
    own_q = column + OWN_CONSERVED
    own_w = column + OWN_PRIMITIVE
    bounds = column + BOUNDS
    coefficients = column + COEFFICIENTS
    x = distance * normal[0] / h
    y = distance * normal[1] / h if DIM > 1 else 0.0
    z = distance * normal[2] / h if DIM > 2 else 0.0
    if PRIMITIVE:
        _evaluate(fields, own_w, coefficients, i, x, y, z, w_out)
        equation.prim2cons(w_out, params, q_out)
    else:
        _evaluate(fields, own_q, coefficients, i, x, y, z, q_out)
        equation.cons2prim(q_out, params, w_out)
    keep_within_bounds(fields, i, bounds, POSITIVE, own_q, own_w, q_out, w_out)


class MLSWENO(Reconstruction):
    """MLS-WENO polynomials of degree M from a central and one-sided stencils."""

    name = "mls-weno"
    midpoint_state = staticmethod(mls_midpoint_state)
    dimensions = (1, 2, 3)

    class Parameters(PluginParameters):
        order: int = Field(2, ge=1, le=3, description="polynomial degree M")
        # Below 2 a 1D central stencil (|r| <= h_mls) holds fewer rows than M = 2 needs
        # (2 floor(sigma_mls) > M + 1) and every fit is dropped: a first-order run that
        # says it is not; above 8 a 2D stencil holds over 800 particles (the default's
        # 193 costs most of a step already).
        sigma_mls: float | None = Field(
            None, ge=2.0, le=8.0,
            description="h_mls = sigma_mls V^(1/d); default 4 in 1D and 2D (the paper), "
                        "2.5 in 3D")
        # The weights omega_s = lambda_s / (epsilon + beta_s)^r of eq. (20): within these
        # ranges lambda / epsilon^r stays below 1e250 and above the smallest float, so
        # neither overflows nor all weights vanish (coefficients silently zero).
        lambda_central: float = Field(1e5, ge=1e-10, le=1e10,
                                      description="linear weight, central stencil")
        lambda_sector: float = Field(1.0, ge=1e-10, le=1e10,
                                     description="linear weight, one-sided stencils")
        epsilon: float = Field(1e-14, ge=1e-30, le=1.0, description="epsilon of eq. (20)")
        power: float = Field(4.0, ge=1.0, le=8.0, description="r of eq. (20)")
        variables: Literal["conserved", "primitive"] | None = Field(
            None, description="what is reconstructed; default: the equation's "
                              "reconstructed_variables (conserved for Euler and Tait, "
                              "primitive for GLM-MHD)")
        # 10: ten times the stencil's range, which no longer bounds anything.
        bounds_relaxation: float = Field(
            0.05, ge=0.0, le=10.0, description="allowed excursion of midpoint density and "
                                               "pressure beyond the stencil's range, as a "
                                               "fraction of it")

    def __init__(self, parameters=None):
        super().__init__(parameters)
        self._searches: dict[int, StencilSearch] = {}
        self._fits: dict[int, object] = {}

    @property
    def degree(self) -> int:
        return self.parameters.order

    def admissible_range(self, fields, equation, positive):
        mine = tuple(int(k) for k in self._positive(equation))
        columns = [mine.index(k) for k in positive]
        bounds = self.layout(equation).block(fields, "bounds")
        return (np.ascontiguousarray(bounds[:, [2 * c for c in columns]]),
                np.ascontiguousarray(bounds[:, [2 * c + 1 for c in columns]]))

    def primitive(self, equation) -> bool:
        """Whether the primitive variables are reconstructed for this equation."""
        chosen = self.parameters.variables or equation.reconstructed_variables
        return chosen == "primitive"

    def coefficient_count(self, dimension: int) -> int:
        return len(self.exponents(dimension))

    def _reconstructed(self, equation) -> int:
        return equation.nprim if self.primitive(equation) else equation.nvar

    def _positive(self, equation) -> np.ndarray:
        return np.array([equation.primitive_variables.index(name)
                         for name in equation.positive_primitives], np.int64)

    def layout(self, equation) -> Columns:
        return midpoint_layout(equation, self.coefficient_count(equation.dimension)
                               * self._reconstructed(equation))

    def exponents(self, dimension: int) -> np.ndarray:
        """The powers ``(NCOEF, d)`` of the monomials in the order of the coefficients
        (``mls_fit.basis``): by degree, then ``x^(degree - b - c) y^b z^c`` by c, then
        by b."""
        powers = [(degree - b - c, b, c)[:dimension]
                  for degree in range(1, self.parameters.order + 1)
                  for c in range(degree + 1 if dimension > 2 else 1)
                  for b in range(degree - c + 1 if dimension > 1 else 1)]
        return np.array(powers, np.int64).reshape(-1, dimension)

    def mirror(self, rows, signs, equation):
        return mirror_midpoint_rows(rows, self.layout(equation), signs, equation,
                                    self.exponents(equation.dimension),
                                    self.primitive(equation))

    def sigma(self, dimension: int) -> float:
        """sigma_mls: the configured one, else 4 (the paper's) in 1D and 2D and 2.5 in 3D,
        where each octant within 2 h_mls then holds about (4/3) pi 2.5^3 = 65 particles
        for the 9 (M = 2) or 19 (M = 3) unknowns: at least the 2D default's ratio of
        particles to unknowns (25 for 5 or 9), for a quarter of the 3D neighbours that 4
        would bring (docs/theory.md)."""
        chosen = self.parameters.sigma_mls
        if chosen is not None:
            return chosen
        return 2.5 if dimension == 3 else 4.0

    def scale(self, volumes: np.ndarray, dimension: int) -> np.ndarray:
        """h_mls = sigma_mls V^(1/d), (M,)."""
        return self.sigma(dimension) * particle_spacing(volumes, dimension)

    def reach(self, volumes: np.ndarray, dimension: int) -> np.ndarray:
        """Each particle's stencil search radius, (M,): slightly beyond 2 h_mls, so that
        the fits' closed spheres (``mls_fit.EDGE_TOLERANCE``) find every neighbour they
        hold."""
        return (2.0 + 2.0 * mls_fit.EDGE_TOLERANCE) * self.scale(volumes, dimension)

    def stencil_radius(self, volumes, dimension):
        return float(self.reach(volumes, dimension).max(initial=0.0))

    def compiled_constants(self, equation, dimension):
        return {"DIM": dimension, "ORDER": self.parameters.order,
                "NCOEF": self.coefficient_count(dimension),
                "PRIMITIVE": self.primitive(equation),
                "POSITIVE": tuple(int(k) for k in self._positive(equation))}

    def fit_module(self, dimension: int):
        if dimension not in self._fits:
            self._fits[dimension] = specialise(mls_fit, {}, {"DIM": dimension,
                                                             "ORDER": self.parameters.order})
        return self._fits[dimension]

    def linear_weights(self, dimension: int) -> np.ndarray:
        """lambda_s of the central stencil, then of the one-sided ones (two in 1D, the
        eight sectors in 2D, the eight octants in 3D)."""
        p = self.parameters
        return np.array([p.lambda_central] + [p.lambda_sector] * (2 if dimension == 1 else 8))

    def _lists(self, positions, volumes, n_local):
        dimension = positions.shape[1]
        if dimension not in self._searches:
            self._searches[dimension] = StencilSearch(dimension)
        return self._searches[dimension](positions, self.reach(volumes, dimension), n_local)

    def coefficients(self, positions, volumes, values, n_local, weights=None, lists=None):
        """WENO coefficients (n_local, ncoef * nv) of ``values (M, nv)`` at positions (M, d)
        with the linear weights ``weights`` (default ``linear_weights``); a weight of zero
        leaves a stencil out."""
        dimension = positions.shape[1]
        scale = self.scale(volumes, dimension)
        neighbours, counts = lists or self._lists(positions, volumes, n_local)
        p = self.parameters
        weights = self.linear_weights(dimension) if weights is None else np.asarray(weights, float)
        out = np.empty((n_local, self.coefficient_count(dimension) * values.shape[1]))
        self.fit_module(dimension).weno_coefficients(
            positions, scale, np.ascontiguousarray(values), n_local, neighbours, counts,
            weights, p.epsilon, p.power, out)
        return out

    def prepare(self, context: PairContext, out):
        equation = context.equation
        n = context.n_local
        dimension = context.positions.shape[1]
        primitive = context.primitives(context.conserved)
        values = primitive if self.primitive(equation) else context.conserved
        lists = self._lists(context.positions, context.volumes, n)
        coefficients = self.coefficients(context.positions, context.volumes, values, n,
                                         lists=lists)
        positive = self._positive(equation)
        lower = np.empty((n, positive.size))
        upper = np.empty((n, positive.size))
        self.fit_module(dimension).local_bounds(primitive, positive,
                                                self.parameters.bounds_relaxation, n,
                                                *lists, lower, upper)
        layout = self.layout(equation)
        layout.block(out, "scale")[:, 0] = self.scale(context.volumes, dimension)
        layout.block(out, "own_conserved")[:] = context.of_locals(context.conserved[:n])
        layout.block(out, "own_primitive")[:] = context.of_locals(primitive[:n])
        bounds = layout.block(out, "bounds")
        bounds[:, 0::2] = context.of_locals(lower)
        bounds[:, 1::2] = context.of_locals(upper)
        layout.block(out, "coefficients")[:] = context.of_locals(coefficients)


@hookimpl
def register_reconstructions(register):
    register(MLSWENO)
