"""Convergence studies: one configuration run at several particle spacings, its error
against the case's reference solution in the norms of the paper's eq. (51), and the
observed orders between consecutive spacings, reported as the paper's Tables 3-4 and
Figure 7.

    study = run_study("sod.toml", [1 / 100, 1 / 200, 1 / 400], fields=("rho",))
    print(study.markdown())
    study.plot("convergence.png")
"""

from __future__ import annotations

import json
import math
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import load_config
from ..errors import ConfigError
from ..norms import error_norms, observed_orders
from ..registry import default_registry
from ..simulation import Simulation

NORMS = ("L1", "L2", "Linf")
MARKDOWN_NAME = "convergence.md"
PLOT_NAME = "convergence.png"


@dataclass(frozen=True)
class Resolution:
    """One run of a study.

    dx: initial particle spacing (length units); particles: particle count; steps: time
    steps taken; time: simulated time reached, at which the errors are measured;
    wall_time: seconds spent in :meth:`Simulation.run`, including JIT compilation on a
    cold cache; directory: where its snapshots are; errors: ``{field: {"L1", "L2",
    "Linf"}}`` in the field's units.
    """

    dx: float
    particles: int
    steps: int
    time: float
    wall_time: float
    directory: str
    errors: dict[str, dict[str, float]]


@dataclass
class Study:
    """The runs of a convergence study, in the order of the spacings given."""

    description: str
    fields: tuple[str, ...]
    directory: str
    resolutions: list[Resolution] = field(default_factory=list)

    @property
    def dxs(self) -> list[float]:
        return [r.dx for r in self.resolutions]

    def errors(self, name: str, norm: str) -> list[float]:
        """The ``norm`` ("L1", "L2" or "Linf") of field ``name``'s error, per run."""
        return [r.errors[name][norm] for r in self.resolutions]

    def orders(self, name: str, norm: str) -> list[float | None]:
        """Observed orders of ``errors(name, norm)``; None for the first run."""
        return observed_orders(self.dxs, self.errors(name, norm))

    def markdown(self) -> str:
        """One table per field in the layout of the paper's Tables 3-4, then the runs."""
        header = "| dx | L1 | L2 | Linf | O(L1) | O(L2) | O(Linf) |"
        lines = [f"Convergence: {self.description}", ""]
        for name in self.fields:
            orders = {norm: self.orders(name, norm) for norm in NORMS}
            lines += [f"### {name}", "", header, "|" + "---|" * 7]
            for k, run in enumerate(self.resolutions):
                cells = [_scientific(run.dx)]
                cells += [_scientific(run.errors[name][norm]) for norm in NORMS]
                cells += [_order(orders[norm][k]) for norm in NORMS]
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
        lines += ["### runs", "", "| dx | particles | steps | wall time (s) |",
                  "|" + "---|" * 4]
        lines += [f"| {_scientific(r.dx)} | {r.particles} | {r.steps} | {r.wall_time:.3g} |"
                  for r in self.resolutions]
        return "\n".join(lines) + "\n"

    def plot(self, path: str | Path) -> Path:
        """Write a PNG of the L2 error against dx, log-log, one panel per field (like
        the paper's Figure 7), with slopes 1 and 2 through the coarsest run; return the
        path."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        dx = np.array(self.dxs)
        figure, axes = plt.subplots(1, len(self.fields), figsize=(5.5 * len(self.fields), 4.5),
                                    dpi=120, squeeze=False)
        for axis, name in zip(axes[0], self.fields):
            error = np.array(self.errors(name, "L2"))
            axis.loglog(dx, error, "o-", label="sphfv")
            anchor = int(np.argmax(np.where(error > 0, dx, -np.inf)))
            # Without a positive error there is nothing to anchor the slopes to.
            if error[anchor] > 0:
                line = np.array([dx.min(), dx.max()])
                for order, style in ((1, "--"), (2, ":")):
                    axis.loglog(line, error[anchor] * (line / dx[anchor]) ** order, style,
                                color="k", lw=1, label=f"order {order}")
            axis.set_xlabel("dx")
            axis.set_ylabel(f"L2 error of {name}")
            axis.set_title(name)
            axis.legend()
        figure.suptitle(self.description, fontsize="small")
        path = Path(path)
        figure.savefig(path, bbox_inches="tight")
        plt.close(figure)
        return path

    def save(self) -> tuple[Path, Path]:
        """Write ``convergence.md`` and ``convergence.png`` into :attr:`directory`."""
        directory = Path(self.directory)
        directory.mkdir(parents=True, exist_ok=True)
        markdown = directory / MARKDOWN_NAME
        markdown.write_text(self.markdown())
        return markdown, self.plot(directory / PLOT_NAME)


def _scientific(value: float) -> str:
    return f"{value:.2E}"


def _order(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def run_study(config_source, dxs, fields=None, overrides=(),
              output_directory=None) -> Study:
    """Run ``config_source`` (TOML/JSON path or dict) at each particle spacing of ``dxs``
    and measure the error of ``fields`` against the case's reference at the final time;
    ``fields`` defaults to the equation's ``convergence_fields`` (rho and vx for the
    built-in equations, the first primitive variable unless an equation says otherwise).

    dxs: spacings (length units), at least two, positive and distinct, in the order the
    orders are to be taken (the paper's: coarse to fine). overrides: ``section.key=value``
    applied before the spacing and output directory. Resolution ``dx`` writes its
    snapshots to ``<output_directory>/dx_<dx>``; output_directory defaults to the
    configuration's ``[output] directory``. Raises ConfigError on bad spacings, on a
    field that is not a primitive variable, or one the case's reference lacks.
    """
    dxs = [float(v) for v in dxs]
    if len(dxs) < 2:
        raise ConfigError(f"a convergence study needs at least 2 spacings dx, got {len(dxs)}")
    if not all(v > 0 and math.isfinite(v) for v in dxs):
        raise ConfigError(f"spacings dx must be positive and finite, got "
                          f"{', '.join(f'{v:g}' for v in dxs)}")
    if len(set(dxs)) != len(dxs):
        raise ConfigError(f"spacings dx must be distinct, got {', '.join(f'{v:g}' for v in dxs)}")
    overrides = list(overrides)
    registry = default_registry()
    config = load_config(config_source, overrides, registry)
    if config.case is None:
        raise ConfigError("[case] is required: a convergence study compares with the "
                          "case's reference solution")
    dimension = registry.get("case", config.case.name).dimension
    equation = registry.get("equation", config.equation.name)(config.equation.parameters,
                                                              dimension)
    fields = tuple(dict.fromkeys(equation.convergence_fields if fields is None else fields))
    if not fields:
        raise ConfigError("a convergence study needs at least one field")
    names = equation.primitive_variables
    for name in fields:
        if name not in names:
            raise ConfigError(f"field {name!r}: not a primitive variable of "
                              f"{equation.name}; valid: {', '.join(names)}")
    # Every resolution's size limits before the first runs: a too fine dx is refused
    # before the coarse ones have taken their time.
    for dx in dxs:
        load_config(config_source, [*overrides, f"case.dx={dx!r}"], registry)
    directory = Path(output_directory if output_directory is not None
                     else config.output.directory)
    description = (f"case {config.case.name}, t = {config.integrator.t_end:g}, scheme "
                   f"{config.scheme.name}, reconstruction {config.reconstruction.name}, "
                   f"Riemann solver {config.riemann.name}, integrator {config.integrator.name}")
    study = Study(description, fields, str(directory))
    for dx in dxs:
        study.resolutions.append(_run_one(config_source, overrides, dx, directory, fields))
    return study


def _run_one(config_source, overrides, dx: float, directory: Path, fields) -> Resolution:
    run_directory = directory / f"dx_{dx}"
    # A JSON string is a valid TOML basic string, so any path survives the override.
    simulation = Simulation.from_config(config_source, [
        *overrides, f"case.dx={dx!r}",
        f"output.directory={json.dumps(str(run_directory), ensure_ascii=False)}"])
    names = simulation.equation.primitive_variables
    start = wallclock.perf_counter()
    # Across MPI ranks, the errors of all particles on every rank.
    state = simulation.whole_state(simulation.run(progress=False))
    wall_time = wallclock.perf_counter() - start
    case_name = simulation.config.case.name
    reference = simulation.case.reference(simulation.equation, state.time, state.positions)
    if reference is None:
        raise ConfigError(f"field {fields[0]!r}: case {case_name!r} has no reference "
                          f"solution to measure errors against")
    primitives = simulation.primitives(state)
    errors = {}
    for name in fields:
        if name not in reference:
            raise ConfigError(f"field {name!r}: not in the reference of case {case_name!r}; "
                              f"it has {', '.join(reference)}")
        errors[name] = error_norms(primitives[:, names.index(name)], reference[name])
    return Resolution(dx, state.size, simulation.timings["steps"], state.time, wall_time,
                      str(run_directory), errors)
