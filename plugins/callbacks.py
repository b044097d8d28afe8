"""The built-in callbacks around the time loop: the admissibility stop, the output
schedule, the divergence diagnostic and the progress line. Every run has them, in this
order (``sphfv.core.compose.BUILT_IN_CALLBACKS``), before any the configuration adds
(``[[callbacks]]``)."""

from __future__ import annotations

import math
import sys
import time as wallclock

import numpy as np

from ..core.errors import LimitError, UnphysicalStateError
from ..core.hookspecs import hookimpl
from ..core.interfaces import Callback
from ..core.simulation import TIME_TOLERANCE

# A run stops with UnphysicalStateError (quantity "dt") when its CFL step falls below
# this fraction of the first step's CFL step: the step has collapsed (a particle's
# spacing shrinking or its signal speed growing without bound) and the run would crawl
# on without reaching t_end. Steps cut short to land on t_end or an output time are
# not compared; only the CFL step, cfl min_i V_i^(1/d) / s_i, is.
MIN_DT_RATIO = 1e-6


class AdmissibilityStop(Callback):
    """Stops a run whose new state is inadmissible (a non-finite position or variable,
    a non-positive volume, density or pressure) or whose CFL step collapsed, keeping the
    state before the failing step as ``last_good``."""

    name = "admissibility"

    def __init__(self, parameters=None):
        super().__init__(parameters)
        # The first step's CFL step, the reference of the collapse check; kept across a
        # restart as the snapshot attribute first_dt.
        self.first_dt: float | None = None

    def restore(self, run, attributes):
        first_dt = attributes.get("first_dt")
        self.first_dt = float(first_dt) if first_dt is not None else None

    def snapshot(self, run, state):
        return ({"first_dt": self.first_dt} if self.first_dt is not None else {}), {}

    def after_step(self, run, previous, new, dt):
        found = run.inadmissible(new)
        collapse = None
        if found is None and math.isfinite(dt) and dt > 0:
            first = self.first_dt is None
            collapse = self._collapsed_step(run.step_limit)
            if first and self.first_dt is not None:
                self._refuse_endless(run.config, new)
            if collapse is None:
                return
        kept = run.write_snapshot(previous, name="last_good",
                                  reason=f"state before the failing step {new.step}")
        if collapse is not None:
            step_dt, particle, position = collapse
            where = ", ".join(f"{v:.6g}" for v in position)
            message = (f"time step collapsed at t = {previous.time:.6g} (step {previous.step}): "
                       f"dt = {step_dt:.6g} is below {MIN_DT_RATIO:g} of the first time "
                       f"step {self.first_dt:.6g}, limited by particle {particle} ({where}); "
                       f"last good state kept in {kept}")
            raise UnphysicalStateError(message, time=previous.time, step=previous.step,
                                       particle_id=particle, position=position, quantity="dt",
                                       value=step_dt, last_good=kept)
        if found is None:
            message = (f"time step {dt!r} at t = {previous.time:.6g} (step {previous.step}) "
                       f"is not positive and finite; last good state kept in {kept}")
            raise UnphysicalStateError(message, time=previous.time, step=previous.step,
                                       particle_id=-1, position=(), quantity="dt",
                                       value=float(dt), last_good=kept)
        particle, position, quantity, value = found
        where = ", ".join(f"{v:.6g}" for v in position)
        message = (f"unphysical state at t = {new.time:.6g} (step {new.step}): {quantity} = "
                   f"{value:.6g} at particle {particle} ({where}); last good state "
                   f"(t = {previous.time:.6g}) kept in {kept}")
        raise UnphysicalStateError(message, time=new.time, step=new.step,
                                   particle_id=particle, position=position,
                                   quantity=quantity, value=value, last_good=kept)

    def _refuse_endless(self, config, state) -> None:
        """LimitError if at the first CFL step the run would take more than
        ``[limits] steps`` steps to t_end (unless ``max_steps`` stops it before)."""
        limit, max_steps = config.limits.steps, config.integrator.max_steps
        planned = (config.integrator.t_end - state.time) / self.first_dt
        if planned > limit and (max_steps is None or max_steps > limit):
            raise LimitError(f"[limits] steps: at its first time step ({self.first_dt:.3g}) "
                             f"the run would take about {planned:.3g} steps to t_end = "
                             f"{config.integrator.t_end:g}, above the limit of {limit}; "
                             f"raise [limits] steps, or choose a larger cfl, a coarser dx "
                             f"or [integrator] max_steps")

    def _collapsed_step(self, limit) -> tuple[float, int, tuple[float, ...]] | None:
        """``limit`` (CFL step, particle id, position) if this step's CFL step (not the
        step cut to t_end or an output time) is below MIN_DT_RATIO of the first one,
        else None. The first finite CFL step becomes the reference :attr:`first_dt`."""
        if limit is None or not (math.isfinite(limit[0]) and limit[0] > 0):
            return None
        if self.first_dt is None:
            self.first_dt = limit[0]
            return None
        return limit if limit[0] < MIN_DT_RATIO * self.first_dt else None


class OutputSchedule(Callback):
    """Snapshots at the start, every ``[output] every`` of simulated time (the steps land
    on those times) and at the end."""

    name = "output"

    def __init__(self, parameters=None):
        super().__init__(parameters)
        self.next_output_time = math.inf

    def restore(self, run, attributes):
        every = run.config.output.every
        if "next_output_time" in attributes:
            self.next_output_time = float(attributes["next_output_time"])
        else:
            self.next_output_time = run.state.time + every if every > 0 else math.inf

    def snapshot(self, run, state):
        return {"next_output_time": self.next_output_time}, {}

    def start(self, run):
        if run.snapshot_index == 0:
            run.last_snapshot = run.write_snapshot()

    def next_stop(self, run):
        return self.next_output_time

    def after_step(self, run, previous, new, dt):
        if new.time >= self.next_output_time * (1 - TIME_TOLERANCE):
            self.next_output_time += run.config.output.every
            if new.time < run.config.integrator.t_end * (1 - TIME_TOLERANCE):
                run.last_snapshot = run.write_snapshot(new)

    def finish(self, run):
        run.last_snapshot = run.write_snapshot()


class DivergenceDiagnostic(Callback):
    """For each of the equation's solenoidal fields u (MHD: B), the particle estimate of
    div u in every snapshot, ``derived/div_B (N,)``, and the relative measure
    ``h_i |div u_i| / |u_i|`` (mean and max over the particles where
    ``|u_i| > 0.01 max |u|``: at a null of the field the ratio has no meaning; measured on
    Orszag–Tang at t = 1.5, 10,000 particles, a max of 2.1 with the threshold at
    1e-8 max |u|), attributes ``B_divergence_mean`` and ``B_divergence_max``, also
    printed with the progress line."""

    name = "divergence"

    def snapshot(self, run, state):
        derived, measures = self.measure(run, state)
        if measures and run.reporting:
            sys.stderr.write(f"t = {state.time:.6g}: " + ", ".join(
                f"{key} {value:.3g}" for key, value in measures.items()) + "\n")
        return measures, derived

    @staticmethod
    def measure(run, state) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """``({"div_B": (N,)}, {"B_divergence_mean": .., "B_divergence_max": ..})``, or
        two empty dicts for an equation without solenoidal fields or a scheme without a
        divergence estimate."""
        equation, scheme = run.equation, run.scheme
        derived, measures = {}, {}
        h = scheme.smoothing_length(state.volumes)
        for name, components in equation.solenoidal_fields.items():
            columns = tuple(equation.variables.index(c) for c in components)
            divergence = scheme.divergence(state, columns)
            if divergence is None:
                return {}, {}
            magnitude = np.sqrt(np.sum(state.conserved[:, list(columns)] ** 2, axis=1))
            largest = run.maximum(float(magnitude.max(initial=0.0)))
            present = magnitude > 0.01 * largest if largest > 0 else magnitude > 0
            relative = h[present] * np.abs(divergence[present]) / magnitude[present]
            derived[f"div_{name}"] = divergence
            count, total = run.total(np.array([relative.size, relative.sum()]))
            measures[f"{name}_divergence_mean"] = float(total / count) if count else 0.0
            measures[f"{name}_divergence_max"] = run.maximum(float(relative.max(initial=0.0)))
        return derived, measures


class ProgressReport(Callback):
    """A one-line progress report on stderr when the run reports (``sphfv run``, or
    ``Simulation.run(progress=True)``): simulated time, step, particle updates/s; on a
    terminal redrawn twice a second, otherwise a line every 10 s; at the end the steps,
    the rate and the integrator's summary."""

    name = "progress"

    def __init__(self, parameters=None, stream=None):
        super().__init__(parameters)
        self.stream = stream or sys.stderr
        self.active = False

    def start(self, run):
        self.active = run.reporting
        self.t_end, self.particles = run.config.integrator.t_end, run.particle_count()
        if not self.active:
            return
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.interval = 0.5 if self.tty else 10.0
        self.begin = self.last = wallclock.perf_counter()
        self.steps = 0

    def _rate(self, now: float) -> float:
        return self.steps * self.particles / max(now - self.begin, 1e-9)

    def after_step(self, run, previous, new, dt):
        if not self.active:
            return
        self.steps += 1
        now = wallclock.perf_counter()
        if now - self.last < self.interval:
            return
        self.last = now
        filled = int(30 * min(new.time / self.t_end, 1.0)) if self.t_end > 0 else 30
        line = (f"[{'#' * filled}{'-' * (30 - filled)}] t = {new.time:.5g} / {self.t_end:.5g}  "
                f"step {new.step}  {self._rate(now):.3g} particle updates/s")
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        self.stream.flush()

    def finish(self, run):
        if not self.active:
            return
        now = wallclock.perf_counter()
        self.stream.write(("\r" if self.tty else "") + f"done: {self.steps} steps in "
                          f"{now - self.begin:.3g} s on {run.processes()}, "
                          f"{self._rate(now):.3g} particle updates/s\n")
        summary = run.integrator.summary()
        if summary:
            self.stream.write(summary + "\n")
        self.stream.flush()


@hookimpl
def register_callbacks(register):
    for callback in (AdmissibilityStop, OutputSchedule, DivergenceDiagnostic, ProgressReport):
        register(callback)
