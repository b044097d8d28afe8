"""Every bad input of issue 13's validation rows is refused before any work, with a
one-line ConfigError naming the file, key or array and what was expected; the CLI
exits with status 2. Two property-based fuzzers (hypothesis) try thousands of
configurations and particle sets and assert that only the framework's own errors
occur and that no case allocates beyond the limits (docs/reliability.md)."""

import copy
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphfv import Simulation
from sphfv.core import config as config_module
from sphfv.core.app.cli import main
from sphfv.core.config import RunConfig, load_config
from sphfv.core.limits import BYTES_PER_PARTICLE, case_size, memory_limit, physical_memory
from sphfv.core.errors import ConfigError, LimitError
from sphfv.core.interfaces import InitialParticles
from sphfv.core.particles import ParticleKernels
from sphfv.core.registry import default_registry
from sphfv.core.state import state_from_particles
from sphfv.equations.euler import Euler

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
REGISTRY = default_registry()


def refused(source, overrides=(), match=""):
    """The one-line ConfigError message load_config raises for ``source``."""
    with pytest.raises(ConfigError) as error:
        load_config(source, overrides)
    text = str(error.value)
    assert "\n" not in text and match in text, text
    return text


def cli_refuses(capsys, path, *arguments, match=""):
    assert main(["run", str(path), "--no-progress", *arguments]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and match in err, err
    return err


# ------------------------------------------------------------------ 1. files
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_non_utf8_config_file_is_refused_naming_the_file(tmp_path, capsys, suffix):
    path = tmp_path / f"latin1{suffix}"
    path.write_bytes('[case]\nname = "sod" # caf\xe9\n'.encode("latin-1"))
    assert str(path) in refused(path, match="not UTF-8 text")
    cli_refuses(capsys, path, match="not UTF-8 text")


@pytest.mark.parametrize("text,kind", [("[1, 2]", "array"), ("3.5", "number"),
                                       ("null", "null"), ('"sod"', "string"),
                                       ("true", "boolean")])
@pytest.mark.parametrize("overrides", [(), ("integrator.cfl=0.3",)])
def test_top_level_json_that_is_not_a_table_is_refused_with_or_without_set(
        tmp_path, capsys, text, kind, overrides):
    path = tmp_path / "run.json"
    path.write_text(text)
    message = refused(path, overrides, match=f"a configuration is a table of sections, "
                                             f"got a JSON {kind}")
    assert str(path) in message
    cli_refuses(capsys, path, *[f"--set={o}" for o in overrides], match="table of sections")


DEEP = {"json-arrays": (".json", "[" * 100_000 + "]" * 100_000),
        "json-objects": (".json", '{"case": ' * 100_000 + "{}" + "}" * 100_000),
        "toml-arrays": (".toml", "a = " + "[" * 100_000 + "]" * 100_000)}


@pytest.mark.parametrize("kind", sorted(DEEP))
def test_json_or_toml_nested_100000_deep_is_refused(tmp_path, capsys, kind):
    suffix, text = DEEP[kind]
    path = tmp_path / f"deep{suffix}"
    path.write_text(text)
    assert str(path) in refused(path, match="nested too deeply")
    cli_refuses(capsys, path, match="nested too deeply")


def test_nesting_past_max_depth_is_refused_naming_the_section():
    deep = 0.1
    for _ in range(40):
        deep = [deep]
    refused({"case": {"name": "sod", "left": deep}}, match="[case] left: nested deeper than 16")
    cyclic = {"name": "sod"}
    cyclic["self"] = cyclic  # a dict source that contains itself
    refused({"case": cyclic}, match="nested deeper than")


def test_a_directory_or_a_non_path_is_refused(tmp_path):
    refused(tmp_path, match="is not a file")
    refused(["case"], match="a configuration is a TOML or JSON file or a dict, not list")


def test_json_integer_of_5000_digits_is_refused_as_unparsable(tmp_path):
    path = tmp_path / "big.json"
    path.write_text('{"integrator": {"max_steps": ' + "9" * 5000 + "}}")
    refused(path, match="cannot parse")


# ------------------------------------------------------------------ 2. strict types
SOD = {"case": {"name": "sod"}}


def sod(**sections):
    raw = copy.deepcopy(SOD)
    for section, keys in sections.items():
        raw.setdefault(section, {}).update(keys)
    return raw


@pytest.mark.parametrize("raw,match", [
    (sod(case={"dx": True}), "[case] dx: Input should be a valid number (got True)"),
    (sod(integrator={"cfl": True}), "[integrator] cfl: Input should be a valid number"),
    (sod(integrator={"max_steps": True}), "[integrator] max_steps: Input should be a valid integer"),
    (sod(equation={"gamma": False}), "[equation] gamma: Input should be a valid number"),
    ({"case": {"name": "ep1", "reference_cells": True}}, "[case] reference_cells: Input should"),
    (sod(limits={"snapshots": True}), "[limits] snapshots: Input should be a valid integer"),
])
def test_true_for_a_number_is_refused(raw, match):
    refused(raw, match=match)


@pytest.mark.parametrize("raw,match", [
    (sod(domain={"periodic": "yes"}), "[domain] periodic: expected true, false or one "
                                      "boolean per axis (got 'yes')"),
    (sod(domain={"periodic": [1, 0]}), "[domain] periodic: expected true, false"),
    (sod(output={"progress": "yes"}), "[output] progress: Input should be a valid boolean"),
    (sod(output={"progress": 1}), "[output] progress: Input should be a valid boolean"),
    (sod(equation={"name": "glm-mhd", "cleaning": "false"}), "[equation] cleaning: Input "
                                                              "should be a valid boolean"),
    ({"case": {"name": "mhd-rotor", "taper": "no"}}, "[case] taper: Input should be a valid "
                                                     "boolean"),
])
def test_a_string_or_number_for_a_boolean_is_refused(raw, match):
    refused(raw, match=match)


@pytest.mark.parametrize("raw,match", [
    (sod(case={"dx": "0.01"}), "[case] dx: Input should be a valid number (got '0.01')"),
    (sod(integrator={"max_steps": 10.5}), "[integrator] max_steps: Input should be a valid "
                                          "integer"),
    (sod(case={"left": [1.0, 0.0, "1"]}), "[case] left.2: Input should be a valid number"),
    (sod(case={"left": [1.0, 0.0]}), "[case] left: entry 2 is missing"),
    ({"case": {"name": "sod"}, "integrator": 5}, "[integrator]: expected a table of keys (got 5)"),
    (sod(equation={"name": 3}), "[equation] name: Input should be a valid string"),
    ({"case": {"name": "sod", "dx": 1979}, "x": {1: 2}}, "[x]: key 1 is not a string"),
    (sod(output={"directory": {1, 2}}), "[output] directory: expected a string, number, "
                                        "boolean, array or table, got set"),
    (sod(output={"directory": "\ud800"}), "[output] directory: not valid Unicode text"),
    (sod(equation={"name": "eu\nler"}), "[equation] name: 'eu\\nler' is no plugin name"),
    (sod(equation={"g\namma": 1.4}), "[equation] unknown key 'g\\namma'"),
])
def test_other_wrong_types_are_refused_naming_the_key(raw, match):
    refused(raw, match=match)


def test_ints_for_floats_and_arrays_for_tuples_still_load(tmp_path):
    config = load_config({"case": {"name": "sod", "left": [2, 0, 2], "x0": 0.5},
                          "integrator": {"t_end": 1, "cfl": 1}, "equation": {"gamma": 2}})
    assert config.case.parameters.left == (2.0, 0.0, 2.0)
    assert config.integrator.t_end == 1.0 and config.equation.parameters.gamma == 2.0
    path = tmp_path / "run.toml"
    path.write_text('[case]\nname = "sod"\nright = [1, 0, 1]\n[domain]\nperiodic = [false]\n')
    config = load_config(path, ["case.left=[3, 0, 3]", "integrator.max_steps=7"])
    assert config.case.parameters.left == (3.0, 0.0, 3.0)
    assert config.case.parameters.right == (1.0, 0.0, 1.0) and config.integrator.max_steps == 7
    # numpy scalars are the numbers they hold
    config = load_config({"case": {"name": "sod", "dx": np.float64(0.01)},
                          "integrator": {"max_steps": np.int64(3)}})
    assert config.case.dx == 0.01 and config.integrator.max_steps == 3


def test_every_example_configuration_and_every_builtin_case_still_loads():
    examples = sorted(EXAMPLES.glob("*.toml"))
    assert len(examples) >= 9
    for path in examples:
        again = load_config(load_config(path).as_dict())  # and round-trips strictly
        assert again.as_dict() == load_config(path).as_dict()
    for name in REGISTRY.names("case"):
        config = load_config({"case": {"name": name}})
        assert load_config(config.as_dict()).as_dict() == config.as_dict()


@pytest.mark.parametrize("value", ["inf", "-inf", "nan"])
def test_non_finite_numbers_are_refused_as_the_parameter_they_are(tmp_path, value):
    # gamma = inf used to pass gt=1 and be blamed on the initial state.
    message = refused(SOD, [f"equation.gamma={value}"],
                      match="[equation] gamma: must be a finite number")
    assert "initial state" not in message
    path = tmp_path / "run.toml"
    path.write_text(f'[case]\nname = "sod"\n[integrator]\nt_end = {value}\n')
    refused(path, match="[integrator] t_end: must be a finite number")
    path = tmp_path / "run.json"
    path.write_text('{"case": {"name": "sod", "left": [1, 0, Infinity]}}')
    refused(path, match="[case] left.2: must be a finite number (got inf)")


# ------------------------------------------------------------------ 3. sizes
@pytest.mark.parametrize("dx,match", [
    (100, "[case] dx = 100 is too large for case sod: 0.01 particle spacings along x"),
    (1e300, "[case] dx = 1e+300 is too large"),
    (0.3, "at least 4 needed: dx <= 0.25"),
    (float("inf"), "[case] dx: must be a finite number (got inf)"),
    (float("nan"), "[case] dx: must be a finite number (got nan)"),
    (0, "[case] dx: Input should be greater than 0 (got 0; valid: dx > 0)"),
    (-0.01, "[case] dx: Input should be greater than 0"),
    (1e-9, "[case] dx = 1e-09 is too small for case sod: below 1e-08 of its extent 1"),
])
def test_dx_too_large_non_finite_zero_negative_or_too_small_is_refused(dx, match):
    refused({"case": {"name": "sod", "dx": dx}}, match=match)


def test_dx_at_the_bounds_loads():
    load_config({"case": {"name": "sod", "dx": 0.25}})
    load_config({"case": {"name": "ep1", "dx": 0.75}})  # 4 spacings across the disc


@pytest.mark.parametrize("case,dx", [("orszag-tang", 1e-5), ("ep1", 1e-5), ("sod", 1e-7),
                                     ("mhd-rotor", 1e-5)])
def test_a_case_beyond_the_memory_limit_is_refused_with_count_and_estimate(case, dx):
    start = time.perf_counter()
    with pytest.raises(LimitError) as error:
        load_config({"case": {"name": case, "dx": dx}, "limits": {"memory_bytes": 2e9}})
    text = str(error.value)
    assert time.perf_counter() - start < 1.0  # not 33 s of Python loops
    assert f"[case] dx = {dx:g}: case {case} would make about" in text
    assert "particles, an estimated" in text and f"{BYTES_PER_PARTICLE} bytes per particle" in text
    assert "more than the limit of 1.86 GiB ([limits] memory_bytes = 2e+09)" in text


def test_the_memory_limit_defaults_to_the_physical_memory_and_is_configurable():
    memory = physical_memory()
    assert memory is not None and memory > 2 ** 28
    assert memory_limit(load_config(SOD)) == memory
    # ep1 at dx = 0.01: 70,686 particles; refused under 100 MB, loaded under 1 GB
    with pytest.raises(LimitError, match="more than the limit of 0.0931 GiB"):
        load_config({"case": {"name": "ep1", "dx": 0.01}, "limits": {"memory_bytes": 1e8}})
    load_config({"case": {"name": "ep1", "dx": 0.01}, "limits": {"memory_bytes": 1e9}})
    refused(SOD, ["limits.memory_bytes=0"], match="[limits] memory_bytes: Input should be "
                                                 "greater than 0")


def test_a_refused_size_allocates_nothing_and_makes_no_particle(monkeypatch):
    from sphfv.plugins.cases.blast_waves import EP1
    from sphfv.plugins.cases.shock_tubes import Sod

    def forbidden(self, equation):
        raise AssertionError("particles() called for a refused dx")

    monkeypatch.setattr(EP1, "particles", forbidden)
    monkeypatch.setattr(Sod, "particles", forbidden)
    for raw in ({"case": {"name": "sod", "dx": 1e-9}}, {"case": {"name": "ep1", "dx": 1e-5}}):
        tracemalloc.start()
        try:
            with pytest.raises(LimitError):
                Simulation.from_config(raw)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < 5e6, peak  # sod at dx = 1e-9 used to allocate 7.45 GiB


def test_the_size_estimate_bounds_every_builtin_case_from_above():
    for name in REGISTRY.names("case"):
        for halve in (False, True):
            config = load_config({"case": {"name": name}})
            if halve:
                config = load_config({"case": {"name": name, "dx": config.case.dx / 2}})
            case = REGISTRY.get("case", name)(config.case.parameters, config.case.dx)
            equation = REGISTRY.get("equation", config.equation.name)(
                config.equation.parameters, case.dimension)
            count = case.particles(equation).positions.shape[0]
            size = case_size(config)
            assert count <= size.particles <= 1.1 * count, (name, count, size.particles)
            assert size.memory_bytes == size.particles * BYTES_PER_PARTICLE


def test_cli_refuses_a_tiny_dx_with_status_2(tmp_path, capsys):
    path = tmp_path / "run.toml"
    path.write_text('[case]\nname = "orszag-tang"\n')
    cli_refuses(capsys, path, "--set", "case.dx=1e-5", "--set", "limits.memory_bytes=1e9",
                match="would make about 3.95e+11 particles")


# ------------------------------------------------------------------ 4. liveness
@pytest.mark.parametrize("value,match", [
    (1e-300, "[integrator] cfl: Input should be greater than or equal to 0.001 (got 1e-300; "
             "valid: 0.001 <= cfl <= 1)"),
    (0.0, "[integrator] cfl: Input should be greater than or equal to 0.001"),
    (1.5, "[integrator] cfl: Input should be less than or equal to 1 (got 1.5"),
    (40.0, "valid: 0.001 <= cfl <= 1"),
])
def test_cfl_outside_what_the_integrators_allow_is_refused(value, match):
    for integrator in ("rk3", "euler", "ader"):
        raw = sod(integrator={"name": integrator, "cfl": value})
        if integrator == "ader":
            raw["reconstruction"] = {"name": "mls-weno"}
        refused(raw, match=match)
    load_config(sod(integrator={"cfl": 1.0}))
    load_config(sod(integrator={"cfl": 1e-3}))


@pytest.mark.parametrize("value,match", [
    (float("inf"), "must be a finite number"), (float("nan"), "must be a finite number"),
    (-0.1, "[integrator] t_end: Input should be greater than or equal to 0"),
])
def test_t_end_infinite_nan_or_negative_is_refused(value, match):
    refused(sod(integrator={"t_end": value}), match=match)


def test_an_output_schedule_beyond_the_snapshot_limit_is_refused():
    with pytest.raises(LimitError) as error:
        load_config(sod(output={"every": 1e-9}))
    assert str(error.value) == (
        "[output] every = 1e-09 plans about 2e+08 snapshots up to [integrator] t_end = 0.2, "
        "more than [limits] snapshots = 10000; every >= 2e-05 or raise the limit")
    refused(sod(output={"every": 1e-4}, limits={"snapshots": 100}), match="snapshots = 100")
    refused(sod(output={"every": 5e-324}), match="[output] every = 4.94066e-324 plans about inf")
    load_config(sod(output={"every": 1e-4}))  # 2,000 snapshots
    load_config(sod(output={"every": 1e-9}, limits={"snapshots": 300_000_000}))


@pytest.mark.parametrize("scheme", ["vila", "standard-sph"])
@pytest.mark.parametrize("value,match", [
    (1e-6, "[scheme] sigma: Input should be greater than or equal to 1 (got 1e-06; "
           "valid: 1 <= sigma <= 4)"),
    (0.5, "valid: 1 <= sigma <= 4"), (5.0, "less than or equal to 4"),
    (float("inf"), "[scheme] sigma: must be a finite number"),
])
def test_sigma_without_neighbours_or_without_bound_is_refused(scheme, value, match):
    refused({"case": {"name": "ep1"}, "scheme": {"name": scheme, "sigma": value}}, match=match)
    load_config({"case": {"name": "ep1"}, "scheme": {"name": scheme, "sigma": 1}})
    load_config({"case": {"name": "ep1"}, "scheme": {"name": scheme, "sigma": 4}})


@pytest.mark.parametrize("section,name,key,values", [
    ("reconstruction", "mls-weno", "order", [0, 4]),
    ("reconstruction", "mls-weno", "sigma_mls", [1.0, 1e-6, 9.0]),
    ("reconstruction", "mls-weno", "lambda_central", [0.0, 1e-11, 1e11]),
    ("reconstruction", "mls-weno", "lambda_sector", [0.0, 1e11]),
    ("reconstruction", "mls-weno", "epsilon", [0.0, 1e-31, 2.0]),
    ("reconstruction", "mls-weno", "power", [0.0, 0.5, 9.0]),
    ("reconstruction", "mls-weno", "bounds_relaxation", [-0.1, 11.0]),
    ("integrator", "ader", "tolerance", [0.0, 1e-17, 2.0]),
    ("integrator", "ader", "max_iterations", [0, 1001]),
    ("integrator", "ader", "element_size", [0.0, 0.05, 11.0]),
    ("scheme", "vila", "closure_iterations", [0, 100_001]),
    ("case", "ep1", "reference_cells", [99, 1_000_001]),
])
def test_mls_and_ader_parameters_outside_their_range_are_refused(section, name, key, values):
    for value in values:
        raw = {"case": {"name": "ep1"}, "reconstruction": {"name": "mls-weno"},
               section: {"name": name, key: value}}
        refused(raw, match=f"[{section}] {key}: Input should be ")
        text = refused(raw, match=f"(got {value!r}; valid: ")
        assert f" {key} " in text.split("valid: ")[1]
    load_config({"case": {"name": "ep1"}, "reconstruction": {"name": "mls-weno"},
                 "integrator": {"name": "ader"}})  # the defaults are inside


# ------------------------------------------------------------------ 5. from_particles
@pytest.fixture(scope="module")
def euler():
    """One Euler equation in 1D, its particle loops compiled once for the module."""
    equation = Euler(Euler.Parameters(), dimension=1)
    ParticleKernels(equation).conserved(np.array([[1.0, 0.0, 1.0]]))
    return equation


def particles(count=4, **given):
    fields = {"positions": np.linspace(0.1, 0.9, count)[:, None],
              "volumes": np.full(count, 1.0 / count),
              "primitives": {"rho": np.ones(count), "vx": np.zeros(count), "p": np.ones(count)}}
    fields.update({k: v for k, v in given.items() if k in fields})
    fields["primitives"] = {**fields["primitives"],
                            **{k: v for k, v in given.items() if k not in fields}}
    return InitialParticles(**fields)


def state_refused(euler, match, **given):
    with pytest.raises(ConfigError) as error:
        state_from_particles(particles(**given), euler)
    text = str(error.value)
    assert "\n" not in text and match in text, text


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_or_infinite_positions_are_refused(euler, bad):
    positions = np.linspace(0.1, 0.9, 4)[:, None]
    positions[2, 0] = bad
    state_refused(euler, f"initial state: positions must be finite, got ({bad:g}) at "
                         f"particle 2", positions=positions)


@pytest.mark.parametrize("volumes,match", [
    (np.full(3, 0.25), "volumes must have shape (4,), one per particle, or be a scalar, got (3,)"),
    (np.full((4, 1), 0.25), "volumes must have shape (4,), one per particle, or be a scalar, "
                            "got (4, 1)"),
    (np.array(["a"] * 4), "volumes must be an array of real numbers of shape (4,), got dtype <U1"),
    (np.array([0.25, None, 0.25, 0.25], dtype=object), "got dtype object"),
    (np.full(4, 0.25 + 1j), "got dtype complex128"),
    (np.ones(4, bool), "got dtype bool"),
    ([[0.25], [0.25, 0.25]], "volumes must be an array of real numbers of shape (4,), got a "
                             "ragged or unreadable list"),
    (np.r_[0.25, np.inf, 0.25, 0.25], "initial state: volume must be positive and finite, got inf"),
])
def test_volumes_of_wrong_length_shape_or_dtype_are_refused(euler, volumes, match):
    state_refused(euler, match, volumes=volumes)


@pytest.mark.parametrize("given,match", [
    ({"positions": np.array([["a"], ["b"], ["c"], ["d"]])},
     "positions must be an array of real numbers of shape (N, 1), got dtype <U1"),
    ({"positions": np.zeros((4, 2))}, "positions must have shape (N, 1), got (4, 2)"),
    ({"positions": np.zeros((0, 1))}, "no particles"),
    ({"rho": ["1", "1", "1", "1"]}, "primitive field 'rho' must be an array of real numbers of "
                                    "shape (4,) or a scalar, got dtype <U1"),
    ({"p": np.ones(4) * (1 + 1j)}, "primitive field 'p' must be an array of real numbers"),
    ({"vx": np.zeros((4, 1))}, "primitive field 'vx' has shape (4, 1), expected (4,) or a scalar"),
    ({"vx": np.r_[0.0, np.nan, 0.0, 0.0]}, "initial state: vx must be finite, got nan at "
                                           "particle 1"),
    ({"rho": np.r_[1.0, 1.0, np.nan, 1.0]}, "initial state: rho must be finite, got nan"),
    ({"vx": np.r_[0.0, 1e200, 0.0, 0.0]}, "initial state: E must be finite (the primitive "
                                          "fields overflow it), got inf at particle 1"),
])
def test_position_and_field_arrays_of_wrong_dtype_shape_or_value_are_refused(euler, given, match):
    state_refused(euler, match, **given)


def test_nan_velocity_is_reported_as_not_finite_not_as_rho_vx_positive():
    positions = np.linspace(0.05, 0.95, 10)[:, None]
    vx = np.zeros(10)
    vx[3] = np.nan
    with pytest.raises(ConfigError) as error:
        Simulation.from_particles({"integrator": {"t_end": 0.1}}, positions, np.full(10, 0.1),
                                  {"rho": 1.0, "vx": vx, "p": 1.0})
    assert str(error.value) == "initial state: vx must be finite, got nan at particle 3 (0.35)"


def test_primitives_that_are_not_a_mapping_are_refused(euler):
    with pytest.raises(ConfigError, match="primitive fields must be a mapping of names to "
                                          "arrays, got list"):
        state_from_particles(InitialParticles(np.zeros((2, 1)), np.ones(2), [1.0, 0.0, 1.0]),
                             euler)


def test_the_admissibility_check_reports_non_finite_positions(euler):
    kernels = ParticleKernels(euler)
    state = state_from_particles(particles(), euler)
    positions = state.positions.copy()
    assert kernels.first_inadmissible(state.volumes, state.conserved, positions) == (-1, "", 0.0)
    positions[2, 0] = np.inf
    assert kernels.first_inadmissible(state.volumes, state.conserved, positions) == \
        (2, "x", np.inf)
    # without positions (the call of a caller that does not pass them) they are not looked at
    assert kernels.first_inadmissible(state.volumes, state.conserved)[0] == -1


# ------------------------------------------------------------------ 6. fuzzers
# Valid configurations of several cases, schemes and integrators, each mutated by the
# fuzzer. The memory limit is small, so a configuration that passes makes few particles.
BASES = [
    {"case": {"name": "sod"}},
    {"case": {"name": "ep1", "dx": 0.05}},
    {"case": {"name": "vortex"}, "reconstruction": {"name": "mls-weno", "order": 2},
     "integrator": {"name": "ader"}},
    {"case": {"name": "orszag-tang"}, "scheme": {"geometry": "closed"}},
    {"case": {"name": "brio-wu"}, "integrator": {"name": "euler"}, "output": {"every": 0.01}},
    {"case": {"name": "sedov", "dx": 0.05}, "scheme": {"name": "standard-sph"}},
    {"case": {"name": "isentropic-vortex"}, "domain": {"periodic": [True, True]}},
    {"case": {"name": "mhd-rotor", "dx": 0.02}},
]
FUZZ_MEMORY = 64 * 2 ** 20


def _known_keys() -> dict[str, list[str]]:
    keys = {}
    for section, field in RunConfig.model_fields.items():
        model = config_module._section_model(section)
        keys[section] = list(model.model_fields) if model else []
        kind = config_module.PLUGIN_SECTIONS.get(section)
        for name in REGISTRY.names(kind) if kind else ():
            keys[section] += list(REGISTRY.get(kind, name).Parameters.model_fields)
        keys[section] = sorted(set(keys[section])) + ["nokey", "", "a\nb"]
    return keys


KEYS = _known_keys()


def _keys_of(raw: dict, section: str) -> list[str]:
    """The keys valid in ``section`` of ``raw`` for its chosen plugin (or the default)."""
    model = config_module._section_model(section)
    keys = list(model.model_fields) if model else ["name"]
    kind = config_module.PLUGIN_SECTIONS.get(section)
    table = raw.get(section)
    name = table.get("name") if isinstance(table, dict) else None
    name = name if isinstance(name, str) else (model.model_fields["name"].default
                                               if kind and model else None)
    if kind and name in REGISTRY.names(kind):
        keys += list(REGISTRY.get(kind, name).Parameters.model_fields)
    return keys
NAMES = sorted({n for kind in config_module.PLUGIN_SECTIONS.values()
                for n in REGISTRY.names(kind)})
# Values a user might write for a key (most of them valid somewhere) ...
plausible = st.one_of(
    st.builds(lambda e: 10.0 ** e, st.floats(-12, 4)), st.integers(-2, 20), st.booleans(),
    st.sampled_from(NAMES + ["conserved", "primitive", "closed", "kernel", "gauss", "state",
                             "shifted", "eulerian", "recomputed", "gaussian", "printed"]))
# ... and anything else TOML, JSON or a Python dict can hold.
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70), st.floats(),
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300, -1.0, "yes", "1", "inf", ""]),
    st.text(max_size=4), st.builds(np.float64, st.floats()),
    st.builds(np.int64, st.integers(-5, 5)))
values = st.one_of(scalars, st.lists(scalars, max_size=4),
                   st.dictionaries(st.one_of(st.text(max_size=3), st.integers(0, 2)),
                                   scalars, max_size=2))
sections = st.sampled_from(sorted(KEYS) + ["nonsense"])


@st.composite
def mutated_configurations(draw):
    raw = copy.deepcopy(draw(st.sampled_from(BASES)))
    raw["limits"] = {"memory_bytes": FUZZ_MEMORY}
    for _ in range(draw(st.integers(1, 3))):
        action = draw(st.sampled_from(["plausible"] * 5 + ["dx"] * 2 + ["any"] * 3 +
                                      ["delete", "replace", "deep"]))
        if action == "dx" and isinstance(raw.get("case"), dict):
            raw["case"]["dx"] = draw(st.builds(lambda e: 10.0 ** e, st.floats(-12, 3)))
            continue
        section = draw(st.sampled_from(sorted(KEYS)) if action == "plausible" else sections)
        if action == "replace":
            raw[section] = draw(values)
            continue
        table = raw.setdefault(section, {})
        if not isinstance(table, dict):
            continue
        key = draw(st.sampled_from(_keys_of(raw, section) if action == "plausible"
                                   else KEYS.get(section, ["name"])))
        if action == "delete":
            table.pop(key, None)
        elif action == "deep":
            value = draw(scalars)
            for _ in range(draw(st.integers(10, 40))):
                value = [value]
            table[key] = value
        elif action == "plausible" and key == "name":
            kind = config_module.PLUGIN_SECTIONS.get(section, "boundary")
            table[key] = draw(st.sampled_from(REGISTRY.names(kind)))
        else:
            table[key] = draw(plausible if action == "plausible" else values)
    return raw


@settings(max_examples=2500, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(raw=mutated_configurations())
def test_fuzzed_configurations_raise_only_config_errors_and_stay_within_the_limits(raw):
    try:
        config = load_config(raw, registry=REGISTRY)
    except ConfigError as error:
        assert str(error) and "\n" not in str(error)
        return
    size = case_size(config, REGISTRY)
    if size is None:  # no case: nothing to allocate
        assert config.case is None
        return
    assert size.memory_bytes <= memory_limit(config)
    if size.memory_bytes > FUZZ_MEMORY:
        return  # the fuzzer raised the limit itself: allowed, but not made here
    case = REGISTRY.get("case", config.case.name)(config.case.parameters, config.case.dx)
    try:
        equation = REGISTRY.get("equation", config.equation.name)(
            config.equation.parameters, case.dimension)
        made = case.particles(equation)
    except ConfigError as error:  # a case that needs another equation, say
        assert "\n" not in str(error)
        return
    assert made.positions.shape[0] <= size.particles


floats = st.one_of(st.floats(0.1, 2.0), st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0,
                                                         1e300, 1e-300]))


@st.composite
def array_inputs(draw, count: int, columns: int | None):
    """Arrays of the right shape and good values, or of another shape, dtype or value."""
    shape = (count,) if columns is None else (count, columns)
    kind = draw(st.sampled_from(["good"] * 6 + ["value", "shape", "dtype", "list", "scalar"]))
    if kind == "scalar":
        return draw(floats)
    if kind == "shape":
        shape = draw(st.sampled_from([(count + 1,), (max(count - 1, 0),), (count, 1), (count, 2),
                                      (0,), (count, 1, 1), ()]))
    size = int(np.prod(shape))
    good = draw(st.lists(st.floats(0.1, 2.0), min_size=size, max_size=size))
    array = np.array(good, float).reshape(shape)
    if kind == "value" and size:
        array.flat[draw(st.integers(0, size - 1))] = draw(floats)
    if kind == "dtype":
        dtype = draw(st.sampled_from(["U4", object, complex, bool, np.int64, np.float32]))
        array = array.astype(dtype)
    if kind == "list":
        array = [list(row) if np.ndim(row) else row for row in array.tolist()]
        if array and draw(st.booleans()):
            array[0] = [array[0], "x"]  # ragged
    return array


@st.composite
def particle_inputs(draw):
    count = draw(st.integers(0, 5))
    positions = draw(array_inputs(count, 1))
    volumes = draw(array_inputs(count, None))
    primitives = {name: draw(array_inputs(count, None)) for name in ("rho", "vx", "p")}
    change = draw(st.sampled_from(["none"] * 4 + ["missing", "unknown", "list"]))
    if change == "missing":
        primitives.pop(draw(st.sampled_from(sorted(primitives))))
    elif change == "unknown":
        primitives["T"] = 1.0
    elif change == "list":
        primitives = list(primitives.values())
    return InitialParticles(positions, volumes, primitives)


@settings(max_examples=600, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(given_particles=particle_inputs())
def test_fuzzed_particle_sets_raise_only_config_errors_or_give_a_finite_state(
        euler, given_particles):
    try:
        state = state_from_particles(given_particles, euler)
    except ConfigError as error:
        assert str(error) and "\n" not in str(error)
        return
    count = state.size
    assert state.positions.shape == (count, 1) and state.conserved.shape == (count, 3)
    assert np.all(np.isfinite(state.positions)) and np.all(np.isfinite(state.conserved))
    assert np.all(state.volumes > 0) and np.all(np.isfinite(state.volumes))
    assert ParticleKernels(euler).first_inadmissible(state.volumes, state.conserved,
                                                     state.positions)[0] == -1


def test_a_positive_pressure_lost_to_round_off_in_the_energy_is_refused(euler):
    # Found by the particle-set fuzzer: p = 1e-300 beside a kinetic energy of 0.5 is
    # positive as given and zero once E = p / (gamma - 1) + rho v^2 / 2 is formed.
    given = InitialParticles(np.array([[0.0], [1.0]]), np.ones(2),
                             {"rho": np.ones(2), "vx": np.ones(2), "p": 1e-300})
    with pytest.raises(ConfigError, match="initial state: p is 0 once converted to conserved "
                                          r"variables \(lost to round-off\) at particle 0"):
        state_from_particles(given, euler)
