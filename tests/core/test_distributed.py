"""Runs across MPI ranks (core/distributed.py): the same run on 1, 2 and 3 ranks ends
in the same state, particles and ids survive migration, restarts cross rank counts,
and a missing MPI is refused in one line.

The MPI runs are subprocesses of ``mpiexec`` (pip install 'sphfv[mpi]'); without it
they are skipped, except under CI, which installs it and where they must run."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from importlib.util import find_spec
from pathlib import Path

import h5py
import numba
import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.app.cli import main
from sphfv.core.distributed import KEY_BITS, launched_ranks, morton_keys, world
from sphfv.core.errors import ConfigError


def _mpi_available() -> bool:
    return shutil.which("mpiexec") is not None and find_spec("mpi4py") is not None


needs_mpi = pytest.mark.skipif(not _mpi_available() and not os.environ.get("CI"),
                               reason="mpiexec or mpi4py not installed (pip install "
                                      "'sphfv[mpi]'); CI installs them")


def _mpiexec(ranks: int, *arguments: str, check: bool = True,
             timeout: float = 600) -> subprocess.CompletedProcess:
    """Python with ``arguments`` on ``ranks`` ranks; with ``check``, it must exit 0."""
    command = ["mpiexec", "-n", str(ranks), sys.executable, *arguments]
    result = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    if check and result.returncode != 0:
        raise AssertionError(f"{' '.join(command)} exited {result.returncode}:\n"
                             f"{result.stderr}")
    return result


def _launch(ranks: int, *arguments: str, check: bool = True) -> subprocess.CompletedProcess:
    return _mpiexec(ranks, "-m", "sphfv.core.app.cli", *arguments, check=check)


def _serial(*arguments: str) -> None:
    assert main(list(arguments)) == 0


def _script(tmp_path: Path, text: str, ranks: int, *arguments: str,
            timeout: float = 300) -> str:
    """The standard output of the Python script ``text`` run on ``ranks`` ranks with
    ``arguments``, which must exit 0."""
    script = tmp_path / "script.py"
    script.write_text(text)
    return _mpiexec(ranks, str(script), *arguments, timeout=timeout).stdout


def _final(directory: Path) -> dict[str, np.ndarray]:
    """The last snapshot's per-particle arrays, in the order of the particle ids."""
    path = sorted(directory.glob("snapshot_*.h5"))[-1]
    with h5py.File(path, "r") as f:
        order = np.argsort(f["id"][()])
        data = {name: f[name][()][order] for name in ("id", "position", "volume",
                                                         "conserved")}
        data["attributes"] = dict(f.attrs)
    return data


def _relative_difference(a, b) -> float:
    return max(float(np.max(np.abs(a[k] - b[k])) / np.max(np.abs(a[k])))
               for k in ("position", "volume", "conserved"))


SCHEMES = {
    "first-order": [],
    "rk-weno-2": ["reconstruction.name=mls-weno", "reconstruction.order=2"],
    "ader-weno-2": ["reconstruction.name=mls-weno", "reconstruction.order=2",
                    "integrator.name=ader"],
}
CASES = {
    # EP1 with free edges (a disc of particles) and on the periodic square, the
    # weakly compressible vortex: blast waves move particles across the ranks' cuts.
    "ep1": ["case.name=ep1", "case.dx=0.1", "integrator.t_end=0.15"],
    "ep1-periodic": ["case.name=ep1-periodic", "case.dx=0.12", "integrator.t_end=0.15"],
    "vortex": ["case.name=vortex", "case.dx=0.2", "integrator.t_end=0.3"],
}


def _sets(*groups) -> list[str]:
    return [item for group in groups for value in group for item in ("--set", value)]


# Beyond the acceptance matrix: walls' mirror images across ranks (1D), 3D, GLM-MHD
# (its divergence diagnostic is reduced over the ranks) and standard SPH.
OTHERS = {
    "walls-1d": ["case.name=woodward-colella", "case.dx=0.01", "integrator.t_end=0.01",
                 *SCHEMES["ader-weno-2"]],
    "sod-3d": ["case.name=sod-3d", "case.dx=0.04", "integrator.t_end=0.05",
               *SCHEMES["ader-weno-2"]],
    "orszag-tang": ["case.name=orszag-tang", "case.dx=0.3", "integrator.t_end=0.1",
                    *SCHEMES["ader-weno-2"]],
    "standard-sph": [*CASES["ep1"], "scheme.name=standard-sph"],
    # The closed geometry's solve runs on all ranks together: free edges, periodic images.
    # With multigrid preconditioning each rank's block of the Laplacian (block Jacobi);
    # the plain solve across ranks is the other closed cases'.
    "closed-ep1-multigrid": [*CASES["ep1"], "scheme.geometry=closed",
                             "scheme.closure_preconditioner=multigrid"],
    "closed-ep1-periodic-ader": [*CASES["ep1-periodic"], *SCHEMES["ader-weno-2"],
                                 "scheme.geometry=closed"],
    # Walls under gravity, a free surface above: MLS-WENO's stencils and the ADER
    # predictor's states across the walls' hydrostatic images (their sources' positions
    # from the ranks that hold them).
    "tank-hydrostatic-images": ["case.name=hydrostatic-tank", "case.dx=0.1",
                                "integrator.t_end=0.1", "scheme.wall_images=hydrostatic",
                                *SCHEMES["ader-weno-2"]],
    # No-slip walls: the viscous stress reads the reversal factors of the images the
    # halo brings.
    "dam-break-no-slip": ["case.name=martin-moyce", "case.dx=0.1", "integrator.t_end=0.1",
                          "scheme.viscosity=0.01",
                          'domain.faces={ x_lower = "no-slip", x_upper = "no-slip", '
                          'y_lower = "no-slip", y_upper = "free" }'],
    # The closed geometry between walls, the images' lambda reflected in the solve: the
    # corners' images of images and the halo's images (the free-surface form as well),
    # with the hydrostatic reconstruction's images.
    "closed-tank": ["case.name=hydrostatic-tank", "case.dx=0.1", "integrator.t_end=0.3",
                    "scheme.geometry=closed"],
    # Open faces: particles enter and leave on whichever rank holds the face's layer.
    "wind-tunnel": ["case.name=wind-tunnel", "case.dx=0.05", "integrator.t_end=0.3"],
    "sod-outflow-ader": ["case.name=sod", "case.dx=0.01", "integrator.t_end=0.3",
                         "domain.buffer=0.3",
                         'domain.faces={ x_lower = "outflow", x_upper = "outflow" }',
                         *SCHEMES["ader-weno-2"]],
}
ACCEPTANCE = {f"{case}-{scheme}": [*CASES[case], *SCHEMES[scheme]]
              for case in CASES for scheme in SCHEMES}
RUNS = {**ACCEPTANCE, **OTHERS}


@needs_mpi
@pytest.mark.parametrize("run", RUNS)
def test_one_two_and_three_ranks_end_in_the_same_state(tmp_path, run):
    # The acceptance matrix of issue 17 on 1, 2 and 3 ranks; the runs beyond it on 1
    # and 3 (a middle rank with a neighbour on either side; two ranks, each the other's
    # neighbour on both sides of a periodic box, are the matrix's): each launch costs
    # the suite a few seconds of both cores.
    common = ["integrator.name=rk3", *RUNS[run], "output.progress=false"]
    config = tmp_path / "run.toml"
    config.write_text('[integrator]\nname = "rk3"\nt_end = 0.1\n')
    _serial("run", str(config), *_sets(common, [f"output.directory={tmp_path / 'r1'}"]))
    one = _final(tmp_path / "r1")
    for ranks in (2, 3) if run in ACCEPTANCE else (3,):
        _launch(ranks, "run", str(config),
                *_sets(common, [f"output.directory={tmp_path / f'r{ranks}'}"]))
        many = _final(tmp_path / f"r{ranks}")
        np.testing.assert_array_equal(many["id"], one["id"])
        assert many["attributes"]["step"] == one["attributes"]["step"] > 1
        assert many["attributes"]["ranks"] == ranks
        assert _relative_difference(one, many) < 1e-12, (ranks, _relative_difference(one, many))
        if "particles_left_through_x_upper" in one["attributes"]:
            assert one["attributes"]["particles_left_through_x_upper"] > 0
        # The divergence diagnostic of GLM-MHD, what left through open faces.
        for name in one["attributes"]:
            if name.startswith(("B_divergence", "left_through", "particles_left", "open_")):
                expected = np.asarray(one["attributes"][name], float)
                np.testing.assert_allclose(many["attributes"][name], expected, rtol=0.0,
                                           atol=1e-12 * np.abs(expected).max())


EMPTY_RANK_SCRIPT = """
import sys
from sphfv.core import distributed
from sphfv.core.app.cli import main

cut = distributed.Decomposition._cut


def leave_rank_1_empty(self, keys, weight=1.0):
    cuts = cut(self, keys, weight)
    cuts[1] = cuts[0]
    return cuts


distributed.Decomposition._cut = leave_rank_1_empty
sys.exit(main(sys.argv[1:]))
"""


@needs_mpi
@pytest.mark.parametrize("run", ["sod-outflow-ader", "closed-ep1-multigrid"])
def test_a_rank_without_particles_runs_along_and_changes_nothing(tmp_path, run):
    # Every cut gives rank 1 of 3 an empty piece of the curve: it holds no particle
    # from the start, yet takes part in every collective step (ADER's fits, the open
    # faces, the closure's solve and its preconditioner on no rows).
    common = ["integrator.name=rk3", *RUNS[run], "integrator.t_end=0.05",
              "output.progress=false"]
    config = tmp_path / "run.toml"
    config.write_text('[integrator]\nname = "rk3"\nt_end = 0.1\n')
    _serial("run", str(config), *_sets(common, [f"output.directory={tmp_path / 'one'}"]))
    _script(tmp_path, EMPTY_RANK_SCRIPT, 3, "run", str(config),
            *_sets(common, [f"output.directory={tmp_path}/three"]), timeout=600)
    one, three = _final(tmp_path / "one"), _final(tmp_path / "three")
    np.testing.assert_array_equal(three["id"], one["id"])
    assert three["attributes"]["step"] == one["attributes"]["step"] > 1
    assert _relative_difference(one, three) < 1e-12


@needs_mpi
def test_a_restart_crosses_rank_counts_both_ways(tmp_path):
    common = ["integrator.name=rk3", *CASES["ep1"], *SCHEMES["rk-weno-2"],
              "output.progress=false", "output.every=0.05"]
    config = tmp_path / "run.toml"
    config.write_text('[integrator]\nname = "rk3"\nt_end = 0.1\n')
    _serial("run", str(config), *_sets(common, [f"output.directory={tmp_path / 'whole'}"]))
    whole = _final(tmp_path / "whole")
    _launch(2, "run", str(config), *_sets(common, [f"output.directory={tmp_path / 'two'}"]))
    # One rank's mid-run snapshot continued on two ranks, and two ranks' on one.
    _launch(2, "restart", str(tmp_path / "whole" / "snapshot_0001.h5"),
            "--set", f"output.directory={tmp_path / 'one_to_two'}")
    _serial("restart", str(tmp_path / "two" / "snapshot_0001.h5"),
            "--set", f"output.directory={tmp_path / 'two_to_one'}")
    for name in ("one_to_two", "two_to_one"):
        continued = _final(tmp_path / name)
        np.testing.assert_array_equal(continued["id"], whole["id"])
        assert continued["attributes"]["time"] == pytest.approx(whole["attributes"]["time"])
        assert _relative_difference(whole, continued) < 1e-12, name


MIGRATION_SCRIPT = """
import sys
import numpy as np
from sphfv.core.distributed import Decomposition, world
from sphfv.core.state import ParticleState

ranks = world(required=True)
rng = np.random.default_rng(ranks.rank)
n = 500 + 300 * ranks.rank
ids = np.arange(n) + 10000 * ranks.rank
state = ParticleState(rng.random((n, 2)), np.full(n, 0.5), rng.random((n, 3)), ids)
decomposition = Decomposition(ranks, np.zeros(2), np.ones(2), imbalance=1.05)
before = ranks.allgather((state.ids, state.conserved))
for _ in range(3):
    state = decomposition.migrate(state)
    state.positions = (state.positions + 0.2 * rng.random(state.positions.shape)) % 1.0
state = decomposition.migrate(state)
keys = decomposition.keys(state.positions)
owner = np.searchsorted(decomposition.cuts, keys, side="right")
after = ranks.allgather((state.ids, state.conserved, state.size))
if ranks.root:
    ids0 = np.concatenate([b[0] for b in before]); q0 = np.concatenate([b[1] for b in before])
    ids1 = np.concatenate([a[0] for a in after]); q1 = np.concatenate([a[1] for a in after])
    o0, o1 = np.argsort(ids0), np.argsort(ids1)
    counts = [a[2] for a in after]
    print(f"same ids {int(np.array_equal(ids0[o0], ids1[o1]))}", flush=True)
    print(f"same data {int(np.array_equal(q0[o0], q1[o1]))}", flush=True)
    print(f"imbalance {max(counts) / np.mean(counts)}", flush=True)
print(f"owned {int(np.all(owner == ranks.rank))}", flush=True)
"""


@needs_mpi
def test_migration_keeps_every_particle_and_id_and_balances_the_counts(tmp_path):
    output = _script(tmp_path, MIGRATION_SCRIPT, 3)
    assert "same ids 1" in output and "same data 1" in output, output
    # Cut to equal counts at the start (ranks held 500, 800 and 1100), re-cut when the
    # moves unbalance them beyond 1.05: within it, up to one particle of rounding.
    imbalance = float(re.search(r"imbalance (\S+)", output).group(1))
    assert imbalance <= 1.05 + 3 / 2400
    assert output.count("owned 1") == 3, output


# 1000 random particles per rank in the unit square, cut to equal counts.
PIECES = """
import numpy as np
from sphfv.core.distributed import COST_WINDOW, Decomposition, world
from sphfv.core.state import ParticleState

ranks = world(required=True)
rng = np.random.default_rng(ranks.rank)
n = 1000
state = ParticleState(rng.random((n, 2)), np.full(n, 0.5), np.zeros((n, 1)),
                      np.arange(n) + n * ranks.rank)
decomposition = Decomposition(ranks, np.zeros(2), np.ones(2), imbalance=1.1)
state = decomposition.migrate(state)
"""

COST_SCRIPT = PIECES + """
# Rank 0's particles cost three times the others' per step: each particle carries the
# cost its rank reports for it.
per_particle = 3e-6 if ranks.rank == 0 else 1e-6
state.conserved[:, 0] = per_particle
for _ in range(COST_WINDOW):
    decomposition.measure(per_particle * state.size)
state = decomposition.migrate(state)
costs = ranks.allgather(float(state.conserved[:, 0].sum()))
if ranks.root:
    print(f"cuts {decomposition.history}", flush=True)
    print(f"imbalance {max(costs) / np.mean(costs)}", flush=True)
"""


@needs_mpi
def test_a_rank_that_computes_longer_gets_fewer_particles_at_the_next_cut(tmp_path):
    output = _script(tmp_path, COST_SCRIPT, 3)
    # Cut to equal counts, then, the costs measured 1.67 x their mean on rank 0,
    # re-cut to equal cost: within one particle's cost (3e-6 of a mean 1.67e-3).
    assert "cuts [(0, 'count'), (1, 'cost')]" in output, output
    assert float(re.search(r"imbalance (\S+)", output).group(1)) <= 1.0 + 2 * 3e-6 / 1.67e-3


FIXED_COST_SCRIPT = PIECES + """
smallest = n
for window in range(12):
    # A step's time that does not depend on the count (a small run's fixed costs),
    # rank 0's 1.3 times the others'.
    for _ in range(COST_WINDOW):
        decomposition.measure(1.3 if ranks.rank == 0 else 1.0)
    state = decomposition.migrate(state)
    smallest = min(smallest, min(ranks.allgather(state.size)))
if ranks.root:
    print(f"cuts {[by for _, by in decomposition.history]}", flush=True)
    print(f"smallest {smallest}", flush=True)
"""


@needs_mpi
def test_cost_cuts_on_fixed_costs_do_not_drift_a_rank_to_nothing(tmp_path):
    # Each cost cut gives rank 0 (3.3 / 3.9) of its count: 1000 x 0.846^k, below a
    # quarter of the mean after nine cuts; then the curve is cut to equal counts.
    output = _script(tmp_path, FIXED_COST_SCRIPT, 3)
    cuts = re.search(r"cuts \[(.*)\]", output).group(1)
    assert "'cost'" in cuts and "'count'" in cuts.split(",", 1)[1], output
    assert int(re.search(r"smallest (\d+)", output).group(1)) >= 250, output


@needs_mpi
def test_bad_input_under_mpiexec_is_one_line_and_status_2(tmp_path):
    result = _launch(2, "run", str(tmp_path / "missing.toml"), check=False)
    assert result.returncode == 2, result.stderr
    assert "missing.toml" in result.stderr


def test_morton_keys_interleave_the_axes_and_clamp_outside_the_box():
    cells = 1 << KEY_BITS[2]
    corner = np.array([[0.0, 0.0], [1.0 / cells, 0.0], [0.0, 1.0 / cells],
                       [1.0 / cells, 1.0 / cells], [-5.0, 2.0], [1e300, -1e300]])
    keys = morton_keys(corner, np.zeros(2), np.ones(2), KEY_BITS[2])
    assert list(keys[:4]) == [0, 1, 2, 3]
    # Outside the box: clamped to its edge cells (x below, y above; x above, y below).
    assert keys[4] == morton_keys(np.array([[0.0, 1.0]]), np.zeros(2), np.ones(2),
                                  KEY_BITS[2])[0]
    assert keys[5] == morton_keys(np.array([[1.0, 0.0]]), np.zeros(2), np.ones(2),
                                  KEY_BITS[2])[0]
    assert keys.max() < 1 << 62


def test_a_launcher_without_mpi4py_is_refused_in_one_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "mpi4py", None)
    monkeypatch.setenv("PMI_SIZE", "2")
    assert launched_ranks() == 2
    with pytest.raises(ConfigError, match=r"among 2 ranks, but mpi4py is not installed"):
        world()
    config = tmp_path / "run.toml"
    config.write_text('[case]\nname = "sod"\n[integrator]\nname = "rk3"\nt_end = 0.01\n')
    assert main(["run", str(config)]) == 2
    error = capsys.readouterr().err.strip().split("\n")
    assert len(error) == 1 and "among 2 ranks, but mpi4py is not installed" in error[0]
    monkeypatch.delenv("PMI_SIZE")
    for name in ("PMIX_SIZE", "OMPI_COMM_WORLD_SIZE", "SLURM_NTASKS"):
        monkeypatch.delenv(name, raising=False)
    assert world() is None
    assert main(["run", str(config), "--mpi"]) == 2
    error = capsys.readouterr().err.strip().split("\n")
    assert len(error) == 1 and "--mpi was given, but mpi4py is not installed" in error[0]


OUTPUT_FAILURE_SCRIPT = """
import sys
from sphfv import Simulation
from sphfv.core.errors import OutputError

simulation = Simulation.from_config({"case": {"name": "sod", "dx": 0.05},
                                     "integrator": {"name": "rk3", "t_end": 0.05},
                                     "output": {"directory": sys.argv[1], "every": 0.02,
                                                "progress": False}})
write = simulation.writer.write

def full_disk(snapshot, name=None):
    if snapshot.index == 1:
        raise OutputError("snapshot_0001.h5: No space left on device")
    return write(snapshot, name)

simulation.writer.write = full_disk
try:
    simulation.run()
except OutputError as error:
    print(f"rank {simulation.ranks.rank} stopped: {error}", flush=True)
"""


@needs_mpi
def test_a_snapshot_rank_0_cannot_write_stops_every_rank_with_its_message(tmp_path):
    output = _script(tmp_path, OUTPUT_FAILURE_SCRIPT, 2, str(tmp_path / "out"))
    for rank in (0, 1):
        assert f"rank {rank} stopped: snapshot_0001.h5: No space left on device" in \
            output, output


@needs_mpi
def test_the_progress_line_comes_from_rank_0_and_names_ranks_and_threads(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[case]\nname = "sod"\ndx = 0.05\n[integrator]\nname = "rk3"\n'
                      't_end = 0.02\n[parallel]\nthreads = 1\n')
    result = _launch(2, "run", str(config), "--set", f"output.directory={tmp_path / 'out'}")
    assert result.stderr.count("on 2 ranks x 1 thread") == 1, result.stderr
    assert result.stdout.count("last snapshot") == 1, result.stdout


def test_more_threads_than_numba_has_are_refused(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[case]\nname = "sod"\ndx = 0.05\n[integrator]\nname = "rk3"\n'
                      f't_end = 0.02\n[parallel]\nthreads = {numba.config.NUMBA_NUM_THREADS + 1}\n'
                      f'[output]\ndirectory = "{tmp_path / "out"}"\n')
    with pytest.raises(ConfigError, match=r"\[parallel\] threads = \d+: numba has \d+ threads"):
        Simulation.from_config(str(config))


@needs_mpi
def test_a_convergence_study_across_ranks_measures_every_particle(tmp_path, capsys):
    config = tmp_path / "study.toml"
    config.write_text('[case]\nname = "sod"\n[integrator]\nname = "rk3"\nt_end = 0.05\n'
                      '[output]\nprogress = false\n')
    arguments = ["convergence", str(config), "--dx", "0.04", "0.02"]
    assert main([*arguments, "-o", str(tmp_path / "one")]) == 0
    one = _error_rows(capsys.readouterr().out)
    result = _launch(2, *arguments, "-o", str(tmp_path / "two"))
    assert len(one) == 2 and _error_rows(result.stdout) == one, (one, result.stdout)


def _error_rows(text: str) -> list[str]:
    """The finer spacing's rows of the error tables (L1, L2, Linf and orders)."""
    return [line for line in text.splitlines()
            if line.startswith("| 2.00E-02 |") and "E" in line.split("|")[2]]


@needs_mpi
def test_commands_without_a_run_are_done_once_under_mpiexec():
    listing = _launch(3, "cases").stdout.splitlines()
    assert len(listing) == len(set(listing)) > 10
