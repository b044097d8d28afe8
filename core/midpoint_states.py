"""The interfaces of midpoint states: how a particle's state at the midpoint of a pair
is computed from its row of data (``MidpointStates``), and the reconstructions that
write those rows from the neighbours (``Reconstruction``). Imported with every other
interface from ``sphfv.core.interfaces``."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .columns import Columns
from .plugin import Plugin
from .specialise import Namespace, namespace

if TYPE_CHECKING:
    from .interfaces import Equation
    from .records import PairContext


class MidpointStates(ABC):
    """How the state of particle i at the midpoint of one of its pairs is computed from
    i's row of data: a reconstruction's, or what an integrator supplies (ADER's
    predictor, :class:`~sphfv.core.records.Midpoints`).

    The compiled function ``midpoint_state(fields, column, i, normal, distance, params,
    q_out, w_out)`` reads particle i's data from ``fields[i, column:]`` (``columns``
    numbers) and writes its conserved ``(nvar,)`` and primitive ``(nprim,)`` state at
    ``r_i + distance * normal``. The row is declared by ``layout``, whose blocks' first
    columns it reads as constants (``fields[i, column + OWN_CONSERVED + v]``). The
    particle index may be signed (int64) or unsigned (uint64: the pair loop passes j
    so): index with it, do no arithmetic on it (numba makes mixed signed and unsigned
    integers float64).
    """

    compiled_names: ClassVar[tuple[str, ...]] = ("midpoint_state",)

    @abstractmethod
    def layout(self, equation: Equation) -> Columns:
        """The named columns of a particle's data at one time node (its blocks' first
        columns are bound into the compiled functions, core/columns.py)."""

    def columns(self, equation: Equation) -> int:
        """Numbers of data per particle: the layout once per time node."""
        return self.layout(equation).size * len(self.time_quadrature()[0])

    def mirror(self, rows: np.ndarray, signs: np.ndarray, equation: Equation) -> np.ndarray:
        """The rows ``(G, columns)`` of particles seen in a mirror (a wall's ghosts,
        which start as copies of their sources' rows), reflected across the axes where
        ``signs (G, d)`` is -1 (``Equation.mirror_factors``): a new array. Default:
        refused (ConfigError), so that walls never use rows nobody mirrored."""
        from .errors import ConfigError

        raise ConfigError(f"{type(self).__name__} does not say how its midpoint data "
                          f"mirror at a wall (MidpointStates.mirror): walls cannot use it")

    def time_quadrature(self) -> tuple[tuple[float, ...], int]:
        """Weights of the time quadrature of the pair fluxes and the column offset of
        each time node's data: ``((1.0,), 0)`` for states at one time; the ADER
        predictor gives its Gauss–Legendre weights in time."""
        return (1.0,), 0

    def compiled_functions(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.compiled_names}

    def compiled_constants(self, equation: Equation, dimension: int) -> dict[str, Any]:
        """Constants the compiled functions read as globals (frozen when compiled),
        besides the layout's."""
        return {}

    def compiled_namespace(self, equation: Equation, dimension: int,
                           equation_namespace: Namespace) -> Namespace:
        """The compiled functions bound to ``equation_namespace`` (``equation``'s), the
        compiled constants and the layout's columns."""
        return namespace("reconstruction", self.compiled_functions(),
                         equation=equation_namespace,
                         **self.compiled_constants(equation, dimension),
                         **self.layout(equation).constants())


class Reconstruction(Plugin, MidpointStates):
    """States of each particle at the midpoints of its pairs, from its neighbours:
    ``prepare(context, out)`` runs once per right-hand side and writes every local and
    ghost particle's data, ``columns(equation)`` numbers, into the rows of ``out`` (a
    ghost's row as its source's: the scheme mirrors those of walls, ``mirror``);
    ``midpoint_state`` (:class:`MidpointStates`) reads them."""

    @abstractmethod
    def prepare(self, context: "PairContext", out: np.ndarray) -> None:
        """Write the reconstruction data of every local and ghost particle into ``out``."""

    def stencil_radius(self, volumes: np.ndarray, dimension: int) -> float:
        """The largest distance at which a particle's reconstruction reads neighbours
        (ghosts are made that far beyond periodic faces)."""
        return 0.0

    @property
    def degree(self) -> int | None:
        """The polynomial degree M of each particle's reconstruction (0: constant), or
        None if it is not a polynomial; the ADER predictor evolves polynomials of it."""
        return None

    def admissible_range(self, fields: np.ndarray, equation: Equation,
                         positive: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Per local particle ``(N, len(positive))`` lower and upper bounds within which
        the reconstruction keeps the positive primitives ``positive`` (indices) of its
        midpoint states, read from the rows ``fields (N, columns)`` that ``prepare``
        wrote; default: no bounds beyond positivity."""
        count = (fields.shape[0], len(positive))
        return np.full(count, -np.inf), np.full(count, np.inf)
