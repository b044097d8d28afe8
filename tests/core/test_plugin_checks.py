"""Plugins that cannot work are refused when they are registered or composed, with one
line that names them, not at their first use."""

import types

import numpy as np
import pytest
from pydantic import Field

from sphfv import Simulation
from sphfv.core.errors import ConfigError, PluginError
from sphfv.core.hookspecs import hookimpl
from sphfv.core.interfaces import Equation, Kernel, PluginParameters, Scheme
from sphfv.core.registry import create_registry


def registry_with(hook: str, cls: type):
    registry = create_registry(load_entry_points=False)
    registry.register(types.SimpleNamespace(**{hook: hookimpl(lambda register: register(cls))}),
                      "broken")
    return registry


def test_a_plugin_missing_an_abstract_method_is_refused_naming_it():
    class HalfScheme(Scheme):
        name = "half"

        def smoothing_length(self, volumes):
            return volumes

    registry = registry_with("register_schemes", HalfScheme)
    with pytest.raises(PluginError, match=r"plugin broken: scheme .*HalfScheme does not "
                                          r"implement rhs of Scheme"):
        registry.names("scheme")


def test_a_plugin_without_a_name_or_with_bad_dimensions_is_refused():
    class Nameless(Kernel):
        support = 2.0

        def compiled_functions(self):
            return {}

        def normalisation(self, dimension):
            return 1.0

    with pytest.raises(PluginError, match="has no name"):
        registry_with("register_kernels", Nameless).names("kernel")
    flat = type("Flat", (Nameless,), {"name": "flat", "dimensions": (4,)})
    with pytest.raises(PluginError, match="dimensions must be"):
        registry_with("register_kernels", flat).names("kernel")


def test_a_reconstruction_is_refused_in_a_dimension_it_does_not_handle(tmp_path):
    """A reconstruction that declares 1D and 2D (here MLS-WENO restricted, as a plugin
    written for x and y would be) is refused in 3D before anything is compiled, not run
    with the z direction ignored."""
    from sphfv.reconstructions.mls_weno import MLSWENO

    planar = type("Planar", (MLSWENO,), {"name": "planar-mls", "dimensions": (1, 2)})
    positions = np.random.default_rng(0).uniform(0.0, 1.0, (64, 3))
    config = {"reconstruction": {"name": "planar-mls"},
              "integrator": {"name": "rk3", "t_end": 0.1},
              "domain": {"lower": [0.0] * 3, "upper": [1.0] * 3, "periodic": True},
              "output": {"directory": str(tmp_path), "progress": False}}
    with pytest.raises(ConfigError, match=r"^\[reconstruction\] planar-mls works in 1D, 2D "
                                          r"only, not in 3D$"):
        Simulation.from_particles(config, positions, np.full(64, 1 / 64),
                                  {"rho": 1.0, "p": 1.0, "vx": 0.0, "vy": 0.0, "vz": 0.0},
                                  registry=registry_with("register_reconstructions", planar))


def test_an_equation_parameter_declared_once_reaches_the_compiled_params():
    """A float field of Parameters is in params without a second declaration (the old
    default handed the compiled code a zero for every parameter)."""
    class Scaled(Equation):
        name = "scaled"
        variables = primitive_variables = ("u",)

        class Parameters(PluginParameters):
            speed: float = Field(2.0, gt=0.0)
            label: str = "a"
            damping: float = 0.5

    assert Scaled(Scaled.Parameters(speed=3.0), 1).params.tolist() == [3.0, 0.5]
