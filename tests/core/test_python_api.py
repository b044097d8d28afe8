"""A run composed in Python from plugin classes (``sphfv.compose``) is the configured run:
every built-in scheme composed so gives the configured run's final state bitwise, a
third party's classes compose the same way, the composed configuration round-trips
through TOML, and a class that is not the registered plugin is refused."""

import tomllib

import numpy as np
import pytest

from sphfv import Simulation, compose
from sphfv.core.config import load_config
from sphfv.core.errors import ConfigError
from sphfv.core.hookspecs import hookimpl
from sphfv.core.interfaces import InitialParticles
from sphfv.core.python_api import configuration
from sphfv.core.registry import create_registry
from sphfv.equations.euler import Euler
from sphfv.plugins.callbacks import OutputSchedule
from sphfv.plugins.cases.shock_tubes import Sod
from sphfv.plugins.kernels import CubicSpline
from sphfv.plugins.riemann import Rusanov
from sphfv.plugins.schemes.standard_sph import StandardSPH
from sphfv.plugins.schemes.vila import Vila
from sphfv.reconstructions.first_order import FirstOrder
from sphfv.reconstructions.mls_weno import MLSWENO
from sphfv.timesteppers.ader import ADER
from sphfv.timesteppers.explicit import TVDRungeKutta3


def schemes(directory):
    """(composed choices, the same run as a configuration) for each built-in scheme:
    V&BM first order + RK3, RK-WENO-SPH (M = 2), ADER-WENO-SPH (M = 2), standard SPH."""
    base = {"case": {"name": "sod", "dx": 0.02}, "output": {"directory": str(directory),
                                                          "progress": False}}
    return {
        "vbm": (dict(scheme=Vila.configure(reconstruction=FirstOrder.configure(),
                                           riemann=Rusanov.configure(),
                                           kernel=CubicSpline.configure()),
                     integrator=TVDRungeKutta3.configure(cfl=0.4, t_end=0.02)),
                {**base, "integrator": {"name": "rk3", "cfl": 0.4, "t_end": 0.02}}),
        "rk-weno": (dict(scheme=Vila.configure(reconstruction=MLSWENO.configure(order=2)),
                         integrator=TVDRungeKutta3.configure(t_end=0.02)),
                    {**base, "reconstruction": {"name": "mls-weno", "order": 2},
                     "integrator": {"name": "rk3", "t_end": 0.02}}),
        "ader": (dict(scheme=Vila.configure(reconstruction=MLSWENO.configure(order=2)),
                      integrator=ADER.configure(cfl=0.4, t_end=0.02)),
                 {**base, "reconstruction": {"name": "mls-weno", "order": 2},
                  "integrator": {"name": "ader", "cfl": 0.4, "t_end": 0.02}}),
        "standard-sph": (dict(scheme=StandardSPH.configure(density="continuity"),
                              integrator=TVDRungeKutta3.configure(t_end=0.02)),
                         {**base, "scheme": {"name": "standard-sph", "density": "continuity"},
                          "integrator": {"name": "rk3", "t_end": 0.02}}),
    }


@pytest.mark.parametrize("name", ["vbm", "rk-weno", "ader", "standard-sph"])
def test_every_built_in_scheme_composed_in_python_equals_the_configured_run_bitwise(
        tmp_path, name):
    choices, config = schemes(tmp_path / "composed")[name]
    composed = compose(case=Sod.configure(dx=0.02), equation=Euler.configure(gamma=1.4),
                       output={"directory": str(tmp_path / "composed"), "progress": False},
                       **choices)
    configured = Simulation.from_config({**config, "output": {
        "directory": str(tmp_path / "configured"), "progress": False}})
    assert composed.config.as_dict()["scheme"] == configured.config.as_dict()["scheme"]
    a, b = composed.run(), configured.run()
    assert a.step == b.step > 0 and a.time == b.time
    for field in ("positions", "volumes", "conserved", "ids"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field


def test_a_composed_configuration_round_trips_through_toml(tmp_path):
    simulation = compose(case=Sod.configure(dx=0.02),
                         scheme=Vila.configure(reconstruction=MLSWENO.configure(order=3),
                                               geometry="closed"),
                         integrator=ADER.configure(t_end=0.1, flux_average="gauss"),
                         domain={"periodic": False},
                         output={"directory": str(tmp_path), "every": 0.05},
                         callbacks=[OutputSchedule.configure()])
    text = simulation.config.to_toml()
    again = load_config(tomllib.loads(text))
    assert again.as_dict() == simulation.config.as_dict()
    assert again.to_toml() == text
    assert '[[callbacks]]\nname = "output"' in text


def test_particles_given_in_python_compose_like_from_particles(tmp_path):
    x = (np.arange(40) + 0.5) / 40
    particles = InitialParticles(x[:, None], np.full(40, 1 / 40),
                                 {"rho": 1.0 + 0.1 * np.sin(2 * np.pi * x), "vx": 0.5, "p": 1.0})
    integrator = TVDRungeKutta3.configure(t_end=0.05)
    output = {"directory": str(tmp_path), "progress": False}
    domain = {"lower": [0.0], "upper": [1.0], "periodic": True}
    a = compose(particles=particles, integrator=integrator, domain=domain, output=output).run()
    b = Simulation.from_particles(configuration(integrator=integrator, domain=domain,
                                                output=output),
                                  particles.positions, particles.volumes,
                                  particles.primitives).run()
    assert np.array_equal(a.conserved, b.conserved) and a.step == b.step


class Doubled(Euler):
    """A third party's equation (Euler's, under its own name)."""

    name = "euler-doubled"


class ThirdParty:
    @hookimpl
    def register_equations(register):
        register(Doubled)


def test_a_third_partys_classes_compose_once_registered_and_not_before(tmp_path):
    output = {"directory": str(tmp_path), "progress": False}
    with pytest.raises(ConfigError, match="register its plugin module first"):
        compose(case=Sod.configure(dx=0.05), equation=Doubled.configure(gamma=1.4),
                integrator=TVDRungeKutta3.configure(t_end=0.01), output=output)
    registry = create_registry()
    registry.register(ThirdParty, "third-party")
    simulation = compose(case=Sod.configure(dx=0.05), equation=Doubled.configure(gamma=1.4),
                         integrator=TVDRungeKutta3.configure(t_end=0.01), output=output,
                         registry=registry)
    assert simulation.equation.name == "euler-doubled"


def test_a_bad_key_of_a_composed_plugin_is_the_configuration_error(tmp_path):
    with pytest.raises(ConfigError, match=r"\[reconstruction\] order"):
        compose(case=Sod.configure(dx=0.02),
                scheme=Vila.configure(reconstruction=MLSWENO.configure(order=7)),
                integrator=ADER.configure(t_end=0.1), output={"directory": str(tmp_path)})


@pytest.mark.parametrize("keyword", ["integrator", "scheme", "case"])
def test_a_plugin_section_given_as_a_dict_is_refused_naming_the_keyword(keyword, tmp_path):
    choices = dict(case=Sod.configure(dx=0.02), integrator=ADER.configure(t_end=0.1))
    choices[keyword] = {"name": "whatever"}
    with pytest.raises(ConfigError, match=rf"^{keyword}=: expected a plugin's configure"):
        configuration(**choices, output={"directory": str(tmp_path)})
