"""Bad input is refused before anything runs, with a one-line message naming it.

Through the CLI it exits with status 2 and prints no traceback.
"""

import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.app.cli import main
from sphfv.core.config import load_config
from sphfv.core.errors import ConfigError

BAD = [
    ({"case": {"name": "sod"}, "integrator": {"cfll": 0.4}},
     "[integrator] unknown key 'cfll'; valid keys: name, cfl, t_end, max_steps"),
    ({"case": {"name": "sod"}, "equation": {"gama": 1.4}},
     "[equation] unknown key 'gama'; valid keys: name, gamma"),
    ({"case": {"name": "sod"}, "equation": {"name": "eulr"}},
     "unknown equation 'eulr'; valid choices: euler"),
    ({"case": {"name": "sodd"}}, "unknown case 'sodd'; valid choices: alfven-wave, alfven-wave-3d, brio-wu, double-mach-reflection, ep1,"),
    ({"case": {"name": "sod"}, "riemann": {"name": "roe"}}, "unknown riemann 'roe'"),
    ({"case": {"name": "sod"}, "nonsense": {}}, "unknown section [nonsense]"),
    ({"case": {"name": "sod"}, "equation": {"gamma": 1.0}}, "[equation] gamma: Input should be greater than 1"),
    ({"case": {"name": "sod"}, "integrator": {"cfl": 0.0}},
     "[integrator] cfl: Input should be greater than or equal to 0.001 (got 0.0; valid: "
     "0.001 <= cfl <= 1)"),
    ({"case": {"name": "sod"}, "integrator": {"t_end": -0.1}},
     "[integrator] t_end: Input should be greater than or equal to 0"),
    ({"case": {"name": "sod", "dx": -1}}, "[case] dx: Input should be greater than 0"),
    ({"case": {"name": "sod", "left": [-1.0, 0.0, 1.0]}}, "initial state: rho must be positive"),
    ({"case": {"name": "sod", "right": [0.125, 0.0, 0.0]}}, "initial state: p must be positive"),
    ({"equation": {"name": "euler"}}, "[integrator]: required"),
    ({"case": {"name": "sod"}, "domain": {"periodic": [True, False]}}, "[domain] periodic: 2 entries"),
]


@pytest.mark.parametrize("raw,message", BAD, ids=[m[:40] for _, m in BAD])
def test_bad_input_is_refused_with_a_message_naming_it(raw, message):
    with pytest.raises(ConfigError) as error:
        Simulation.from_config(raw)
    text = str(error.value)
    assert message in text and "\n" not in text


@pytest.mark.parametrize("raw,message", BAD[:4] + BAD[6:8] + BAD[10:11],
                         ids=[m[:40] for _, m in BAD[:4] + BAD[6:8] + BAD[10:11]])
def test_cli_exits_with_status_2_and_one_line(tmp_path, capsys, raw, message):
    import json
    path = tmp_path / "run.json"
    path.write_text(json.dumps(raw))
    assert main(["run", str(path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_set_overrides_validate_like_the_file(tmp_path, capsys):
    path = tmp_path / "run.toml"
    path.write_text('[case]\nname = "sod"\n')
    assert main(["run", str(path), "--set", "integrator.cfl=-1"]) == 2
    assert "[integrator] cfl" in capsys.readouterr().err
    assert main(["run", str(path), "--set", "nodot=1"]) == 2
    assert "expected section.key=value" in capsys.readouterr().err


def test_missing_file_and_unparsable_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "absent.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("[case\n")
    assert main(["run", str(bad)]) == 2
    assert "cannot parse" in capsys.readouterr().err


def test_user_particles_with_non_positive_pressure_are_refused():
    raw = {"integrator": {"t_end": 0.1}}
    positions = np.linspace(0, 1, 10)[:, None]
    with pytest.raises(ConfigError, match="initial state: p must be positive, got -1"):
        Simulation.from_particles(raw, positions, np.full(10, 0.1),
                                  {"rho": 1.0, "vx": 0.0, "p": np.r_[np.ones(9), -1.0]})
    with pytest.raises(ConfigError, match=r"missing \['p'\]"):
        Simulation.from_particles(raw, positions, np.full(10, 0.1), {"rho": 1.0, "vx": 0.0})


def test_defaults_are_filled_and_round_trip_through_json():
    config = load_config({"case": {"name": "sod"}})
    assert config.integrator.cfl == 0.4 and config.integrator.t_end == 0.2
    assert config.equation.parameters.gamma == 1.4
    again = load_config(config.as_dict())
    assert again.as_dict() == config.as_dict()


def test_a_cases_equation_defaults_apply_only_to_the_equation_they_were_written_for():
    # simple-waves defaults to Euler with gamma = 3: with tait chosen, gamma is not
    # passed on to tait (which has no such key), and with euler it still is.
    tait = load_config({"case": {"name": "simple-waves"}, "equation": {"name": "tait"}})
    assert tait.equation.name == "tait" and "gamma" not in tait.as_dict()["equation"]
    assert load_config({"case": {"name": "simple-waves"},
                        "equation": {"name": "euler"}}).equation.parameters.gamma == 3.0
    assert load_config({"case": {"name": "simple-waves"}}).equation.parameters.gamma == 3.0
