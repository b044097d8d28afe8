"""The interfaces of what surrounds the discretisation: the faces of the domain
(Boundary), the initial condition with its reference solution (Case), the output
(Writer) and what acts around the time loop (Callback)."""

from __future__ import annotations

from abc import abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .plugin import Plugin, PluginParameters
from .records import Domain, ExtendedParticles, InitialParticles, Snapshot

if TYPE_CHECKING:
    from .interfaces import Equation
    from .state import ParticleState


class Boundary(Plugin):
    """What the domain faces do: ghost particles, and wrapping of positions.

    ``mirrors``: whether its ghosts may be mirror images (``ExtendedParticles.mirror``),
    which every scheme must then reflect its per-particle data for.
    """

    mirrors: ClassVar[bool] = False
    # The ranks of a distributed run (sphfv.core.distributed.Ranks), whose halo wraps
    # the boundary (and sets it on the boundary it wraps); None on one process. A
    # method that decides from every rank's particles (a total, a first offender)
    # asks the ranks through global_maximum, global_total and everywhere below.
    ranks = None

    def __init__(self, parameters: PluginParameters | None = None, domain: Domain | None = None):
        super().__init__(parameters)
        self.domain = domain

    @abstractmethod
    def extend(self, positions: np.ndarray, volumes: np.ndarray, conserved: np.ndarray,
               margin: float) -> ExtendedParticles:
        """Locals plus the ghosts within ``margin`` of the faces."""

    def prepare(self, equation: "Equation") -> None:
        """Set up for ``equation`` (called once when a run is composed); raise
        ConfigError if the boundary cannot serve it."""

    def wrap(self, positions: np.ndarray) -> None:
        """Bring positions back into the domain after a step (in place)."""

    def start(self, state: "ParticleState", case: "Case | None", attributes: dict, *,
              reach: float, evaluations: int) -> "ParticleState":
        """The state a run starts from: for a new run (``attributes`` empty) the
        boundary may add its own particles (the layers beyond open faces); a restart
        restores what the boundary keeps from the snapshot's ``attributes``. ``reach``
        is the scheme's interaction radius at ``state`` and ``evaluations`` the
        right-hand sides a step of the integrator evaluates one after another
        (``TimeIntegrator.evaluations``). Default: ``state``."""
        return state

    def initial_volumes(self, state: "ParticleState") -> None:
        """After the scheme's initial volumes of a new run (in place): the boundary's
        own particles may take theirs from the box's. Default: nothing."""

    def update(self, previous: "ParticleState", new: "ParticleState",
               dt: float) -> "ParticleState":
        """The state after a step from ``previous`` to ``new`` (same particles in the
        same order): positions wrapped, and for open faces particles added and removed
        (a new state; ids are never reused). Default: ``wrap`` in place."""
        self.wrap(new.positions)
        return new

    def attributes(self) -> dict:
        """What a snapshot records for this boundary (restored by ``start``)."""
        return {}

    def global_maximum(self, value: float) -> float:
        """The largest ``value`` over the ranks of a distributed run, whose halo is
        the boundary between them (``sphfv.core.distributed.Halo``); on one process
        ``value`` itself. A loop whose count depends on local data ends on it, so that
        every rank runs the same collective exchanges."""
        return value if self.ranks is None else self.ranks.maximum(value)

    def global_total(self, values):
        """The sum over the ranks of a number or an array (every rank the same shape);
        on one process ``values`` itself."""
        return values if self.ranks is None else self.ranks.total(values)

    def everywhere(self, value) -> list:
        """Every rank's ``value`` on every rank, in rank order; ``[value]`` on one
        process."""
        return [value] if self.ranks is None else self.ranks.allgather(value)


class Case(Plugin):
    """An initial condition with its domain, default settings and reference solution."""

    dimension: ClassVar[int]

    def __init__(self, parameters: PluginParameters | None = None, dx: float = 0.01):
        super().__init__(parameters)
        self.dx = dx

    @classmethod
    def defaults(cls) -> dict:
        """Configuration defaults for runs of this case (sections and keys as in TOML)."""
        return {}

    @abstractmethod
    def particles(self, equation: Equation) -> InitialParticles:
        """The initial particles at spacing ``self.dx``."""

    def reference(self, equation: Equation, time: float,
                  positions: np.ndarray) -> dict[str, np.ndarray] | None:
        """Reference primitive fields at ``positions (M, d)`` and ``time``, or None."""
        return None

    def inflow(self, equation: Equation, time: float,
               positions: np.ndarray) -> dict[str, np.ndarray] | None:
        """The primitive state ``(M,)`` per variable that inflow faces impose at
        ``positions (M, d)`` outside the box and ``time``, or None (then
        ``[domain] inflow`` must give one)."""
        return None


class Writer(Plugin):
    """Writes the snapshots of a run, and reads them back for restart and plot.

    ``suffix`` is the file name ending of its snapshots (``".h5"``): restart and plot
    pick the writer that reads a file by it.
    """

    suffix: ClassVar[str]

    def __init__(self, parameters: PluginParameters | None = None, directory: str = "output"):
        super().__init__(parameters)
        self.directory = directory

    @abstractmethod
    def write(self, snapshot: "Snapshot", name: str | None = None) -> str:
        """Write one snapshot atomically and return its path: the next member of the
        series (``snapshot.index``) or, with ``name``, a file ``name + suffix`` outside
        the series (the last good state of a failed run)."""

    @classmethod
    @abstractmethod
    def read(cls, path: str) -> "Snapshot":
        """The snapshot in file ``path``, validated (a damaged or foreign file is a
        ConfigError naming it and what is wrong)."""

    @classmethod
    @abstractmethod
    def series(cls, directory: str) -> dict[int, str]:
        """The snapshots of the series in ``directory``: their paths by index."""

    def prepare(self) -> None:
        """Make the output directory ready before a run computes anything: create it,
        check it can be written (ConfigError naming it otherwise) and remove what
        interrupted writes left behind. Nothing by default."""

    def resume(self, up_to_index: int) -> None:
        """Continue the series of a restarted run, whose snapshots up to
        ``up_to_index`` are already in the directory."""


class Callback(Plugin):
    """Acts around the time loop of a run (``Simulation.run``): limits where a step may
    land, checks each new state, writes output, adds diagnostics to snapshots, reports
    progress. Every method does nothing by default; a run calls its callbacks in order
    (the built-in ones first: admissibility, output, divergence, progress). ``run`` is
    the Simulation: its ``state``, ``config``, ``equation``, ``scheme``, ``integrator``,
    ``write_snapshot`` and ``step_limit`` (the CFL step of the current step and the
    particle that limits it)."""

    def restore(self, run, attributes: dict) -> None:
        """Set up for ``run`` from the attributes of the snapshot it restarts from
        (``{}`` for a new run)."""

    def start(self, run) -> None:
        """Before the first step of ``Simulation.run``."""

    def next_stop(self, run) -> float:
        """A simulated time the next step must land on rather than pass (an output
        time); ``inf`` for none."""
        return float("inf")

    def after_step(self, run, previous: "ParticleState", new: "ParticleState",
                   dt: float) -> None:
        """After each step, before ``new`` becomes the run's state: check it (raise to
        stop the run) or write output."""

    def snapshot(self, run, state: "ParticleState") -> tuple[dict, dict]:
        """Scalar attributes and derived per-particle fields ``(N,)`` this callback adds
        to a snapshot of ``state`` (restore reads the attributes back)."""
        return {}, {}

    def finish(self, run) -> None:
        """After the last step."""
