"""A run: its components composed from a validated configuration (core/compose.py),
and the time loop: the integrator advances the scheme's right-hand side by
``dt = cfl min_i V_i^(1/d) / s_i``; callbacks around the loop keep the output schedule,
stop an inadmissible run, add diagnostics and report progress (plugins/callbacks.py)."""

from __future__ import annotations

import time as wallclock

import numpy as np

from .compose import case_state, check_initial_state, compose, particle_state, restart
from .config import RunConfig, load_config
from .distributed import Decomposition, decomposition_box, gather_state, world
from .errors import ConfigError, OutputError
from .interfaces import Callback, Snapshot
from .particles import ParticleKernels
from .registry import default_registry
from .state import ParticleState, cfl_step, sort_by_cell
from .threads import thread_count

# Relative slack when comparing simulated times, so that round-off in the sum of time
# steps does not leave a vanishing last step.
TIME_TOLERANCE = 1e-12


class Simulation:
    """A composed run, built by :meth:`from_config`, :meth:`from_particles` or
    :meth:`from_snapshot` (whose ``attributes`` the callbacks restore their schedules
    from); :meth:`run` advances :attr:`state` to ``[integrator] t_end``.

    Started by an MPI launcher among several ranks (or given ``ranks``,
    ``sphfv.core.distributed.Ranks``), every rank builds the same run and keeps its
    piece of the particles: :attr:`state` is then the rank's particles, and
    :meth:`whole_state` all of them."""

    def __init__(self, config: RunConfig, state: ParticleState, *, registry=None,
                 case=None, snapshot_index: int = 0, attributes: dict | None = None,
                 ranks=None):
        self.registry = registry or default_registry()
        self.config, self.case = config, case
        set_threads(config.parallel.threads)
        self.ranks = ranks if ranks is not None else world()
        parts = compose(config, state.dimension, self.registry, self.ranks)
        # The components as attributes: simulation.equation, .scheme, .callbacks, ...
        vars(self).update(vars(parts))
        self.decomposition = None
        if self.ranks is not None:
            lower, upper = decomposition_box(self.domain, state)
            self.decomposition = Decomposition(self.ranks, lower, upper,
                                               config.parallel.imbalance,
                                               config.parallel.balance)
            state = self.decomposition.distribute(state)
        self.particle_kernels = ParticleKernels(self.equation)
        state = self.boundary.start(state, case, attributes or {}, reach=self._reach(state),
                                    evaluations=self.integrator.evaluations)
        if state.step == 0 and not attributes:
            self.scheme.initial_volumes(state)
            self.boundary.initial_volumes(state)
        self.state = state
        self.snapshot_index = snapshot_index
        # (CFL step, id, position of the limiting particle), for the callbacks.
        self.step_limit: tuple[float, int, tuple[float, ...]] | None = None
        self.timings: dict[str, float] = {}
        self.reporting = False
        self.last_snapshot: str | None = None
        check_initial_state(self.particle_kernels, state)
        for callback in self.callbacks:
            callback.restore(self, attributes or {})

    def _reach(self, state: ParticleState) -> float:
        """The scheme's interaction radius at ``state``: the kernel's support or the
        reconstruction's stencil, whichever reaches further."""
        largest = float(self.scheme.smoothing_length(state.volumes).max(initial=0.0))
        support = self.kernel.support * largest
        reach = max(support, self.reconstruction.stencil_radius(state.volumes, state.dimension))
        return self.boundary.global_maximum(reach)

    @classmethod
    def from_config(cls, source, overrides=(), registry=None, ranks=None) -> "Simulation":
        """A run of the case named in ``[case]`` of a TOML/JSON file or dict."""
        registry = registry or default_registry()
        config = load_config(source, overrides, registry)
        case, state = case_state(config, registry)
        return cls(config, state, registry=registry, case=case, ranks=ranks)

    @classmethod
    def from_particles(cls, source, positions, volumes, primitives, overrides=(),
                       registry=None, ranks=None) -> "Simulation":
        """A run of the user's particles: ``positions (N, d)``, ``volumes (N,)`` and
        primitive fields by name (``{"rho": ..., "vx": ..., "p": ...}``, arrays (N,)
        or scalars); ``source`` is a configuration without ``[case]``."""
        registry = registry or default_registry()
        config = load_config(source, overrides, registry)
        return cls(config, particle_state(config, registry, positions, volumes, primitives),
                   registry=registry, ranks=ranks)

    @classmethod
    def from_snapshot(cls, path, overrides=(), registry=None, ranks=None) -> "Simulation":
        """Continue a run from one of its snapshots in the snapshot's directory, with
        the snapshot's configuration and ``overrides`` (``section.key=value``) applied
        (``sphfv.core.compose.restart``)."""
        registry = registry or default_registry()
        config, snapshot, case, resume = restart(path, overrides, registry)
        simulation = cls(config, snapshot.state, registry=registry, case=case,
                         snapshot_index=snapshot.index + 1, attributes=snapshot.attributes,
                         ranks=ranks)
        if resume:
            simulation.writer.resume(snapshot.index)
        return simulation

    @property
    def root(self) -> bool:
        """Whether this process writes the snapshots and reports: the only one, or rank 0
        of a distributed run."""
        return self.ranks is None or self.ranks.root

    def callback(self, name: str) -> Callback:
        """The run's callback ``name`` (the first, if the configuration repeats it)."""
        return next(c for c in self.callbacks if c.name == name)

    def whole_state(self, state: ParticleState | None = None) -> ParticleState:
        """All particles of a state (default: the current one) in the order of their
        ids; on one process the state itself. Collective under MPI."""
        state = state or self.state
        if self.ranks is None:
            return state
        return gather_state(self.ranks, state)[0]

    def processes(self) -> str:
        """What the run runs on: '1 rank x 2 threads', '2 ranks x 1 thread'."""
        threads = thread_count()
        ranks = 1 if self.ranks is None else self.ranks.size
        return (f"{ranks} rank{'s' if ranks != 1 else ''} x {threads} "
                f"thread{'s' if threads != 1 else ''}")

    def particle_count(self) -> int:
        """The particles of the run over all ranks."""
        n = self.state.size
        return n if self.ranks is None else int(self.ranks.total(n))

    def total(self, values):
        """The sum over the ranks of a number or an array; the value on one process."""
        return values if self.ranks is None else self.ranks.total(values)

    def maximum(self, value: float) -> float:
        """The largest value over the ranks; the value on one process."""
        return value if self.ranks is None else self.ranks.maximum(value)

    def inadmissible(self, state: ParticleState):
        """``(id, position, quantity, value)`` of the first inadmissible particle of
        ``state`` (over all ranks, the lowest rank's first), or None."""
        i, quantity, value = self.particle_kernels.first_inadmissible(
            state.volumes, state.conserved, state.positions)
        found = None
        if i >= 0:
            found = (int(state.ids[i]), tuple(float(v) for v in state.positions[i]),
                     quantity, value)
        if self.ranks is None:
            return found
        return next((f for f in self.ranks.allgather(found) if f is not None), None)

    def primitives(self, state: ParticleState | None = None) -> np.ndarray:
        """Primitive variables (N, nprim) of a state (default: the current one)."""
        return self.particle_kernels.primitives((state or self.state).conserved)

    def write_snapshot(self, state: ParticleState | None = None, *, name: str | None = None,
                       reason: str | None = None) -> str:
        """Write a snapshot of ``state`` (default: the current one) and return its path:
        the next of the series, or with ``name`` a file outside it."""
        from .. import __version__

        state = state or self.state
        attributes = {"dimension": state.dimension, "sphfv_version": __version__,
                      "ranks": 1 if self.ranks is None else self.ranks.size,
                      "threads_per_rank": thread_count(),
                      **self.integrator.diagnostics(), **self.boundary.attributes()}
        derived = {}
        for callback in self.callbacks:
            more_attributes, more_derived = callback.snapshot(self, state)
            attributes.update(more_attributes)
            derived.update(more_derived)
        if reason:
            attributes["reason"] = reason
        if self.ranks is not None:
            names = list(derived)
            gathered = gather_state(self.ranks, state, *(derived[k] for k in names), root=True)
            if gathered is not None:
                state, values = gathered
                derived = dict(zip(names, values))
        # A file outside the series carries the index of the series' last snapshot, so a
        # restart from it continues the numbering without a gap.
        index = self.snapshot_index if name is None else self.snapshot_index - 1
        path, failure = None, None
        if self.root:
            snapshot = Snapshot(index, state, self.equation.variables,
                                self.equation.primitive_variables, self.primitives(state),
                                self.config.to_json(), attributes, derived)
            try:
                path = self.writer.write(snapshot, name)
            except OutputError as error:
                if self.ranks is None:
                    raise
                failure = error
        if self.ranks is not None:
            # Every rank stops when rank 0 could not write, with its message.
            path, message = self.ranks.broadcast((path, None if failure is None
                                                  else str(failure)))
            if failure is not None:
                raise failure
            if message is not None:
                raise OutputError(message)
        if name is None:
            self.snapshot_index += 1
        return path

    def _choose_dt(self, state: ParticleState, speed: np.ndarray) -> float:
        """The CFL step (kept with the particle that limits it as :attr:`step_limit`),
        cut to land on t_end or the next stop a callback asks for."""
        self.step_limit = cfl_step(state, speed, self.config.integrator.cfl)
        if self.ranks is not None:
            self.step_limit = min(self.ranks.allgather(self.step_limit), key=lambda s: s[0])
        stop = min([self.config.integrator.t_end] + [c.next_stop(self) for c in self.callbacks])
        return min(self.step_limit[0], stop - state.time)

    def run(self, progress: bool = False) -> ParticleState:
        """Advance to ``[integrator] t_end`` (or ``max_steps``); the callbacks write the
        snapshots and stop an inadmissible run (UnphysicalStateError, with the state at
        the start of the failing step kept as ``last_good``)."""
        t_end, max_steps = self.config.integrator.t_end, self.config.integrator.max_steps
        self.reporting = progress and self.root
        for callback in self.callbacks:
            callback.start(self)
        steps, start = 0, wallclock.perf_counter()
        while self.state.time < t_end * (1 - TIME_TOLERANCE) - TIME_TOLERANCE:
            if max_steps is not None and steps >= max_steps:
                break
            if self.decomposition is not None:
                self.state = self.decomposition.migrate(self.state)
                began = (wallclock.perf_counter(), self.ranks.communicating)
            sort_by_cell(self.state, self.scheme)
            previous, self.step_limit = self.state, None
            new, dt = self.integrator.step(previous, self.scheme, self._choose_dt)
            new = self.boundary.update(previous, new, dt)
            if self.decomposition is not None:
                self.decomposition.measure(wallclock.perf_counter() - began[0]
                                           - (self.ranks.communicating - began[1]))
            for callback in self.callbacks:
                callback.after_step(self, previous, new, dt)
            self.state = new
            steps += 1
        self.timings.update(run=wallclock.perf_counter() - start, steps=steps)
        for callback in self.callbacks:
            callback.finish(self)
        return self.state


def set_threads(threads: int | None) -> None:
    """Run numba's loops on ``threads`` threads (None: leave numba's count)."""
    if threads is None:
        return
    import numba

    available = numba.config.NUMBA_NUM_THREADS
    if threads > available:
        raise ConfigError(f"[parallel] threads = {threads}: numba has {available} threads "
                          f"(NUMBA_NUM_THREADS) in this process")
    numba.set_num_threads(threads)
