"""The ``sphfv`` command line.

    sphfv run CONFIG [--set section.key=value ...]   run a configuration
    sphfv restart SNAPSHOT [--set ...]               continue a run from a snapshot
    sphfv plugins                                    every plugin by kind: description,
                                                     distribution, parameters
    sphfv cases                                      the registered cases
    sphfv plot SNAPSHOT|DIRECTORY [...] [--field F ...] [--cut y=0 | --slice z=0]
               [--label L ...] [-o PNG]              one snapshot, or several overlaid
                                                     on a cut / side by side as maps
                                                     (3D: maps of a --slice z=0, or a
                                                     --cut y=0,z=0)
    sphfv convergence CONFIG --dx DX DX [DX ...] [--field F ...] [--set ...] [-o DIRECTORY]
                                                     errors and observed orders against
                                                     the case's reference (convergence.md,
                                                     convergence.png)

Bad input (command-line usage, configuration, plugin names, values, files) exits with
status 2 and a one-line message; a run that becomes unphysical exits with status 3;
output that cannot be written during a run with status 4; SIGINT and SIGTERM stop a run
at the end of the current step and write its state as a snapshot, status 130 and 143; a
reader that closes the output early (``| head``) ends a command quietly, status 141. Any
other error is a bug: one line asking for a report, status 1, and with ``sphfv --debug`` the
traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import sys

from ..errors import ConfigError, Interrupted, OutputError, UnphysicalStateError
from ..interfaces import Callback

EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_UNPHYSICAL = 3
EXIT_OUTPUT = 4


class _Parser(argparse.ArgumentParser):
    """argparse with usage errors in one line, like every other bad input (argparse
    prints the usage first; ``--help`` still does)."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


MPI_HELP = ("run across the MPI ranks of mpiexec (implied when mpiexec starts more "
            "than one); needs mpi4py: pip install 'sphfv[mpi]'")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="sphfv", description="Meshless particle "
                     "finite-volume schemes (Vila-Ben Moussa SPH).")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an internal error")
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="run a configuration (TOML or JSON)")
    run.add_argument("config")
    run.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a configuration value (repeatable)")
    run.add_argument("--no-progress", action="store_true", help="no progress line")
    run.add_argument("--mpi", action="store_true", help=MPI_HELP)
    restart = commands.add_parser("restart", help="continue a run from a snapshot")
    restart.add_argument("snapshot")
    restart.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    restart.add_argument("--no-progress", action="store_true")
    restart.add_argument("--mpi", action="store_true", help=MPI_HELP)
    commands.add_parser("plugins", help="list registered plugins by kind, each with its "
                        "description, distribution and parameters (type, default, meaning)")
    commands.add_parser("cases", help="list registered cases")
    plot = commands.add_parser(
        "plot", help="PNG of snapshot fields or cuts; several snapshots are overlaid on a "
        "cut or drawn side by side")
    plot.add_argument("snapshots", nargs="+", metavar="SNAPSHOT",
                      help="snapshot file, or a directory (its last snapshot); several to "
                      "compare runs")
    plot.add_argument("--field", action="append", default=None,
                      help="primitive field (repeatable: one panel row per field; default: "
                      "the plot fields the snapshot's equation declares, its first "
                      "primitive variable unless it says otherwise: rho for euler, tait "
                      "and glm-mhd)")
    plot.add_argument("--cut", default=None, help="e.g. y=0, in 3D y=0,z=0 (a line along "
                      "x): particles within half a spacing of that line against the "
                      "case's reference")
    plot.add_argument("--slice", default=None, metavar="AXIS=VALUE",
                      help="3D only, e.g. z=0: a map of the particles within half a "
                      "spacing of that plane (a 3D snapshot needs --slice or --cut)")
    plot.add_argument("--label", action="append", default=None,
                      help="legend label or panel title, one per snapshot in order "
                      "(default: integrator and scheme from the stored configuration)")
    plot.add_argument("-o", "--output", default=None)
    convergence = commands.add_parser(
        "convergence", help="errors against the case's reference and observed orders "
        "over several particle spacings")
    convergence.add_argument("config")
    # Strings, converted in main(), so that a bad value is a one-line ConfigError.
    convergence.add_argument("--dx", nargs="+", required=True, metavar="DX",
                             help="particle spacings, coarse to fine (at least 2)")
    convergence.add_argument("--field", action="append", default=None,
                             help="primitive field to measure (repeatable; default: the "
                             "convergence fields the equation declares, its first primitive "
                             "variable unless it says otherwise: rho and vx for euler, tait "
                             "and glm-mhd)")
    convergence.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    convergence.add_argument("-o", "--output", default=None, metavar="DIRECTORY",
                             help="default: the configuration's [output] directory")
    return parser


def _spacings(texts) -> list[float]:
    try:
        return [float(text) for text in texts]
    except ValueError:
        raise ConfigError(f"--dx {' '.join(texts)}: expected numbers") from None


def _type_name(annotation) -> str:
    """``float``, ``tuple[float, float]``, ``Literal['state', 'gauss']``, ``str | None``."""
    if isinstance(annotation, type) and not getattr(annotation, "__args__", None):
        return annotation.__name__
    return re.sub(r"\b(typing|typing_extensions|builtins)\.", "", str(annotation))


_BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


def _number(value) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) else repr(value)


def describe_parameter(name: str, info) -> str:
    """One parameter of a plugin's pydantic ``Parameters`` (its ``FieldInfo``):
    ``x0: float (> 0, < 1) = 0.5  # initial discontinuity``."""
    bounds = [f"{symbol} {_number(getattr(item, key))}" for item in info.metadata
              for key, symbol in _BOUNDS if getattr(item, key, None) is not None]
    text = f"{name}: {_type_name(info.annotation)}"
    if bounds:
        text += f" ({', '.join(bounds)})"
    text += " (required)" if info.is_required() else \
        f" = {info.get_default(call_default_factory=True)!r}"
    if info.description:
        text += f"  # {' '.join(info.description.split())}"
    return text


def plugin_listing(registry) -> str:
    """What ``sphfv plugins`` prints: per kind, one line per plugin (name, description,
    distribution) and one indented line per parameter."""
    from ..registry import KINDS

    width = max((len(name) for kind in KINDS for name in registry.names(kind)), default=0)
    lines = []
    for kind in KINDS:
        lines.append(f"{kind}:")
        for name in registry.names(kind):
            cls = registry.get(kind, name)
            lines.append(f"  {name:{width}s}  {cls.description()}  "
                         f"[{registry.distribution(kind, name)}]")
            lines += [f"      {describe_parameter(key, info)}"
                      for key, info in cls.Parameters.model_fields.items()]
    return "\n".join(lines)


class _SignalStop(Callback):
    """Stops a run at the end of the step during which SIGINT or SIGTERM arrived: a
    Python exception raised from a signal handler inside compiled code would surface
    as numba's SystemError, and a step boundary is where the state is complete."""

    name = "signal-stop"

    def __init__(self):
        super().__init__()
        self.received: int | None = None

    def after_step(self, run, previous, new, dt):
        # Across MPI ranks the signal reaches each rank in its own step: all stop at
        # the end of the step in which the first one saw it.
        received = int(run.maximum(-1 if self.received is None else self.received))
        if received >= 0:
            run.state = new
            raise Interrupted(f"interrupted by {signal.Signals(received).name}", received)


@contextlib.contextmanager
def _signals_stop(stop: _SignalStop):
    def receive(number, frame):
        stop.received = number

    previous = {number: signal.signal(number, receive)
                for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _run(simulation, progress: bool) -> int:
    stop = _SignalStop()
    simulation.callbacks.append(stop)
    try:
        with _signals_stop(stop):
            state = simulation.run(progress=progress)
    except Interrupted as error:
        state = simulation.state
        path = simulation.write_snapshot(reason=str(error))
        raise Interrupted(f"{error} at t = {state.time:.6g} (step {state.step}); state kept "
                          f"in {path}: sphfv restart {path} continues", error.signal) from None
    if simulation.root:
        print(f"t = {state.time:.6g} after {state.step} steps; last snapshot "
              f"{simulation.last_snapshot}")
    return 0


def main(argv=None) -> int:
    arguments = _parser().parse_args(argv)
    status = _main(arguments)
    if status == 0:
        return status
    from ..distributed import launched_ranks, world

    if launched_ranks() > 1:
        try:
            ranks = world()
        except ConfigError:
            # No mpi4py under the launcher: the ranks never joined one run, and the
            # message that says so is above.
            return status
        # A rank that fails alone would leave the others waiting in an exchange: the
        # whole run stops, with this rank's message above and its status.
        sys.stderr.flush()
        ranks.abort(status)
    return status


def _main(arguments) -> int:
    try:
        return _command(arguments)
    except KeyboardInterrupt:
        # Outside a run's time loop (composing, compiling, plotting) nothing is to keep.
        print("sphfv: interrupted by SIGINT", file=sys.stderr)
        return 128 + signal.SIGINT
    except ConfigError as error:
        print(f"sphfv: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except UnphysicalStateError as error:
        print(f"sphfv: stopped: {error}", file=sys.stderr)
        return EXIT_UNPHYSICAL
    except OutputError as error:
        print(f"sphfv: stopped: {error}", file=sys.stderr)
        return EXIT_OUTPUT
    except Interrupted as error:
        print(f"sphfv: {error}", file=sys.stderr)
        return 128 + error.signal
    except BrokenPipeError:
        # The reader of the output left (``sphfv plugins | head``): not an error of
        # sphfv's. Quiet, with the status of a process killed by SIGPIPE; stdout goes to
        # /dev/null so that the interpreter's final flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except Exception as error:
        if arguments.debug:
            raise
        message = " ".join(str(error).split())[:300]
        print(f"sphfv: internal error: {type(error).__name__}: {message} (a bug in sphfv "
              f"or a plugin: please report it with the output of sphfv --debug and the "
              f"same command)", file=sys.stderr)
        return EXIT_INTERNAL


def _command(arguments) -> int:
    """Run one parsed command; its exit status."""
    if arguments.command in ("plugins", "cases", "plot"):
        from ..distributed import launched_rank

        # Under an MPI launcher what runs no simulation is done once, by rank 0.
        if launched_rank() > 0:
            return 0
    if arguments.command in ("run", "restart"):
        from ..distributed import world
        from ..simulation import Simulation
        ranks = world(required=arguments.mpi)
        if arguments.command == "run":
            simulation = Simulation.from_config(arguments.config, arguments.set, ranks=ranks)
        else:
            simulation = Simulation.from_snapshot(arguments.snapshot, arguments.set,
                                                  ranks=ranks)
        progress = simulation.config.output.progress and not arguments.no_progress
        return _run(simulation, progress)
    if arguments.command == "plugins":
        from ..registry import default_registry
        print(plugin_listing(default_registry()))
        return 0
    if arguments.command == "cases":
        from ..registry import default_registry
        registry = default_registry()
        names = registry.names("case")
        width = max(map(len, names), default=0)
        for name in names:
            cls = registry.get("case", name)
            print(f"{name:{width}s}  {cls.dimension}D  {cls.description()}")
        return 0
    if arguments.command == "plot":
        from .plot import plot_snapshots
        print(plot_snapshots(arguments.snapshots, arguments.field, arguments.cut,
                             arguments.output, arguments.label, arguments.slice))
        return 0
    from .convergence import run_study  # the last command argparse allows: convergence

    from ..distributed import world

    study = run_study(arguments.config, _spacings(arguments.dx), arguments.field,
                      arguments.set, arguments.output)
    ranks = world()
    if ranks is None or ranks.root:
        print(study.markdown())
        for path in study.save():
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
