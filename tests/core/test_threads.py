"""The test suite compiles serial loops (SPHFV_PARALLEL=0, tests/conftest.py); the
parallel loops users run compute the same numbers. A 2D run large enough to be cut
into two chunks (the closed geometry, MLS-WENO M = 2 and the ADER predictor: every
template with a parallel loop) gives the same state compiled parallel and compiled
serial on the same two chunks, each in a process of its own: equal to round-off, not
bitwise, because the closed geometry's conjugate gradients sum their dot products as
numba's parallel reductions, whose order follows the threads (measured: volumes of 30
of 4,096 particles 1 ulp apart; with the kernel geometry bitwise equal). A bad value
of the switch is refused with one line."""

import os
import subprocess
import sys

import numpy as np
import pytest

from sphfv.core.cache import compiles_parallel
from sphfv.core.errors import ConfigError
from sphfv.core.threads import PARALLEL_THRESHOLD

SCRIPT = f"""
import numpy as np
from sphfv import Simulation
from sphfv.core.threads import PARALLEL, chunk_count
raw = {{"case": {{"name": "isentropic-vortex"}},
        "scheme": {{"name": "vila", "geometry": "closed"}},
        "reconstruction": {{"name": "mls-weno", "order": 2}},
        "integrator": {{"name": "ader", "cfl": 0.4, "t_end": 0.05}},
        "output": {{"directory": OUTPUT, "every": 1.0, "progress": False}}}}
simulation = Simulation.from_config(raw)
state = simulation.run()
assert state.size >= {PARALLEL_THRESHOLD} and chunk_count(state.size) == 2
np.savez(OUTPUT + ".npz", positions=state.positions, volumes=state.volumes,
         conserved=state.conserved)
print(PARALLEL, state.step)
"""


def run(parallel: str, directory):
    """(PARALLEL as the run saw it, steps, final state's arrays)."""
    env = {**os.environ, "SPHFV_PARALLEL": parallel, "NUMBA_NUM_THREADS": "2"}
    script = f"OUTPUT = {str(directory)!r}\n" + SCRIPT
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                            text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    flag, steps = result.stdout.split()
    return flag, int(steps), np.load(f"{directory}.npz")


def test_parallel_and_serial_loops_give_the_same_state_to_round_off(tmp_path):
    flag, steps, parallel = run("1", tmp_path / "parallel")
    serial_flag, serial_steps, serial = run("0", tmp_path / "serial")
    assert (flag, serial_flag) == ("True", "False")
    assert steps == serial_steps > 1
    for name in ("positions", "volumes", "conserved"):
        assert np.allclose(parallel[name], serial[name], rtol=1e-13, atol=0.0), name


@pytest.mark.parametrize("value", ["yes", "2", ""])
def test_a_bad_switch_is_refused_with_one_line(monkeypatch, value):
    monkeypatch.setenv("SPHFV_PARALLEL", value)
    with pytest.raises(ConfigError, match=r"^SPHFV_PARALLEL='.*': expected 1 .* or 0"):
        compiles_parallel()


def test_a_bad_switch_stops_the_cli_with_one_line_and_status_2(tmp_path):
    config = tmp_path / "sod.toml"
    config.write_text(f'[case]\nname = "sod"\n[output]\ndirectory = "{tmp_path / "run"}"\n')
    env = {**os.environ, "SPHFV_PARALLEL": "yes"}
    result = subprocess.run([sys.executable, "-m", "sphfv", "run", str(config)], env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip().splitlines() == [
        "sphfv: error: SPHFV_PARALLEL='yes': expected 1 (parallel loops, the default) or 0 (serial)"]
