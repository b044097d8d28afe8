"""A third-party equation, registered through the plugin hooks, runs end to end when
chosen by name in a configuration, and passes the shared equation checks; an installed
package is found through its ``sphfv`` entry point."""

import sys
import textwrap
import types

import numpy as np
import pytest
from numba import njit
from pydantic import Field

from sphfv import Simulation
from sphfv.core.errors import PluginError
from sphfv.core.hookspecs import hookimpl
from sphfv.core.interfaces import Equation, PluginParameters
from sphfv.core.registry import create_registry
from sphfv.core.testing import check_equation


@njit
def identity(a, params, b):
    b[0] = a[0]


@njit
def advection_flux(q, w, normal, params, out):
    out[0] = params[0] * normal[0] * q[0]


@njit
def advection_speeds(q, w, normal, params):
    return params[0] * normal[0], params[0] * normal[0]


@njit
def at_rest(q, w, params, out):
    out[0] = 0.0


class LinearAdvection(Equation):
    """dq/dt + a dq/dx = 0 on fixed (Eulerian) particles."""

    name = "linear-advection"
    dimensions = (1,)

    class Parameters(PluginParameters):
        velocity: float = Field(1.0, description="advection speed a")

    cons2prim = prim2cons = staticmethod(identity)
    flux = staticmethod(advection_flux)
    wave_speeds = staticmethod(advection_speeds)
    velocity = staticmethod(at_rest)
    variables = ("u",)
    primitive_variables = ("u",)

    @property
    def params(self):
        return np.array([self.parameters.velocity])


plugin = types.SimpleNamespace(register_equations=hookimpl(
    lambda register: register(LinearAdvection)))


def test_external_equation_passes_the_shared_checks():
    check_equation(LinearAdvection(LinearAdvection.Parameters(velocity=-0.7), 1))


def test_external_equation_runs_end_to_end_by_name(tmp_path):
    registry = create_registry(load_entry_points=False)
    registry.register(plugin, "linear-advection-plugin")
    count = 200
    x = (np.arange(count) + 0.5) / count
    profile = lambda x: 1.0 + 0.5 * np.sin(2 * np.pi * x)  # noqa: E731
    config = {"equation": {"name": "linear-advection", "velocity": 1.0},
              "integrator": {"t_end": 0.25}, "domain": {"lower": [0.0], "upper": [1.0],
                                                     "periodic": True},
              "output": {"directory": str(tmp_path), "progress": False}}
    simulation = Simulation.from_particles(config, x[:, None], np.full(count, 1.0 / count),
                                           {"u": profile(x)}, registry=registry)
    mass = simulation.state.conserved.sum()
    state = simulation.run()
    u = state.conserved[:, 0]
    assert abs(u.sum() - mass) < 1e-12 * mass
    assert np.max(np.abs(state.positions[:, 0] - x)) < 1e-14  # Eulerian particles
    # A quarter period later the peak has moved from x = 0.25 to 0.5 (first order
    # smears it: measured L1 = 0.0326 against the exact profile, amplitude ratio 0.90).
    assert abs(x[np.argmax(u)] - 0.5) <= 1.0 / count
    assert np.mean(np.abs(u - profile(x - 0.25))) < 0.04


def test_installed_plugin_is_found_through_its_entry_point(tmp_path, monkeypatch):
    (tmp_path / "toy_sphfv_plugin.py").write_text(textwrap.dedent("""
        from sphfv.core.hookspecs import hookimpl
        from sphfv.equations.euler import Euler

        class Toy(Euler):
            '''A renamed Euler system.'''
            name = "toy-euler"

        @hookimpl
        def register_equations(register):
            register(Toy)
    """))
    info = tmp_path / "toy_sphfv_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-sphfv-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[sphfv]\ntoy = toy_sphfv_plugin\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv("SPHFV_PLUGINS", raising=False)
    assert "toy-euler" in create_registry().names("equation")
    monkeypatch.setenv("SPHFV_PLUGINS", "")
    assert "toy-euler" not in create_registry().names("equation")
    sys.modules.pop("toy_sphfv_plugin", None)


def test_duplicate_names_are_refused():
    registry = create_registry(load_entry_points=False)
    clash = types.SimpleNamespace(register_equations=hookimpl(
        lambda register: register(type("Clash", (LinearAdvection,), {"name": "euler"}))))
    registry.register(clash, "clash")
    with pytest.raises(PluginError, match="two plugins register the equation 'euler'"):
        registry.names("equation")
