"""Composition of a run in Python from plugin classes, the same validated objects a
configuration builds::

    from sphfv import compose
    from sphfv.equations.euler import Euler
    ...
    simulation = compose(
        case=ShockTube.configure(dx=0.01),
        equation=Euler.configure(gamma=1.4),
        scheme=Vila.configure(reconstruction=MLSWENO.configure(order=2),
                              riemann=Rusanov.configure(), kernel=CubicSpline.configure()),
        integrator=ADER.configure(cfl=0.4, t_end=0.2),
        output={"directory": "output/sod"})

``Plugin.configure(**keys)`` is a :class:`Choice`: the plugin class and the keys of its
configuration section. :func:`compose` turns the choices into the configuration they
stand for and builds the run from it, so a composed run and the configured run are
one and the same (bitwise; tests/core/test_python_api.py), and
``simulation.config.to_toml()`` writes the configuration that reproduces it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .errors import ConfigError
from .interfaces import (Boundary, Callback, Case, Equation, Kernel, Reconstruction,
                         RiemannSolver, Scheme, TimeIntegrator, Writer)
from .registry import default_registry
from .simulation import Simulation

# The configuration section of each plugin kind; a callback is an entry of the list
# [[callbacks]], a boundary the key boundary of [domain].
SECTIONS = ((Case, "case", "case"), (Equation, "equation", "equation"),
            (Kernel, "kernel", "kernel"), (RiemannSolver, "riemann", "riemann"),
            (Reconstruction, "reconstruction", "reconstruction"),
            (TimeIntegrator, "integrator", "integrator"), (Scheme, "scheme", "scheme"),
            (Writer, "output", "writer"), (Callback, "callbacks", "callback"),
            (Boundary, "domain", "boundary"))


@dataclass(frozen=True)
class Choice:
    """A plugin class and the keys of its configuration section (its parameters and the
    section's common keys, such as ``cfl`` and ``t_end`` of ``[integrator]``); values
    may be Choices themselves (a scheme's components)."""

    plugin: type
    keys: dict[str, Any] = field(default_factory=dict)

    @property
    def section(self) -> tuple[str, str]:
        """The section it configures and the plugin kind."""
        for base, section, kind in SECTIONS:
            if issubclass(self.plugin, base):
                return section, kind
        raise ConfigError(f"{self.plugin.__qualname__} is not a plugin of a known kind")


def configuration(*, case: Choice | None = None, equation: Choice | None = None,
                  kernel: Choice | None = None, riemann: Choice | None = None,
                  reconstruction: Choice | None = None, scheme: Choice | None = None,
                  integrator: Choice, domain: dict | None = None,
                  output: Choice | dict | None = None, callbacks=(), limits: dict | None = None,
                  registry=None) -> dict:
    """The configuration (as a dict, the form of a TOML file) the choices stand for. A
    scheme's component choices (``Vila.configure(riemann=Rusanov.configure())``) go to
    their own sections; a plugin class must be the one registered under its name."""
    registry = registry or default_registry()
    raw: dict[str, Any] = {}
    given = {"case": case, "equation": equation, "kernel": kernel, "riemann": riemann,
             "reconstruction": reconstruction, "scheme": scheme, "integrator": integrator}
    if isinstance(output, Choice):
        given["output"] = output
    elif output is not None:
        raw["output"] = dict(output)
    for keyword, choice in given.items():
        if choice is None:
            continue
        if not isinstance(choice, Choice):
            raise ConfigError(f"{keyword}=: expected a plugin's configure(...), got "
                              f"{type(choice).__name__}")
        _place(choice, raw, registry)
    if domain is not None:
        raw["domain"] = {**dict(domain), **raw.get("domain", {})}
    if limits is not None:
        raw["limits"] = dict(limits)
    for choice in callbacks:
        raw.setdefault("callbacks", []).append(_entry(choice, registry, raw))
    return raw


def compose(*, particles=None, registry=None, **choices) -> Simulation:
    """A run composed from Choices (keywords of :func:`configuration`), of the case's
    particles or of ``particles``, an InitialParticles (positions, volumes and
    primitive fields by name) given instead of a case."""
    registry = registry or default_registry()
    raw = configuration(registry=registry, **choices)
    if particles is None:
        return Simulation.from_config(raw, registry=registry)
    return Simulation.from_particles(raw, particles.positions, particles.volumes,
                                     particles.primitives, registry=registry)


def _entry(choice: Choice, registry, raw: dict) -> dict:
    """The section of ``choice`` (name and keys), with nested choices placed in ``raw``."""
    if not isinstance(choice, Choice):
        raise ConfigError(f"expected a plugin's configure(...), got {type(choice).__name__}")
    section, kind = choice.section
    name = getattr(choice.plugin, "name", None)
    if registry.plugins[kind].get(name) is not choice.plugin:
        raise ConfigError(f"{choice.plugin.__qualname__} is not the {kind} registered as "
                          f"{name!r}: register its plugin module first")
    keys = {}
    for key, value in choice.keys.items():
        if isinstance(value, Choice):
            _place(value, raw, registry)
        else:
            keys[key] = value
    return {"name": name, **keys}


def _place(choice: Choice, raw: dict, registry) -> None:
    section, _ = choice.section
    entry = _entry(choice, registry, raw)
    if section == "callbacks":
        raw.setdefault("callbacks", []).append(entry)
    elif section == "domain":
        raw.setdefault("domain", {})["boundary"] = entry["name"]
    else:
        raw[section] = entry
