"""Snapshots hold what the issue promises, are written atomically, form an XDMF time
series, and a run restarted from any of them matches the uninterrupted run."""

import json
import shutil
import xml.etree.ElementTree as ElementTree

import h5py
import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.app.cli import main


def sod_config(directory, **integrator):
    return {"case": {"name": "sod", "dx": 1.0 / 200}, "integrator": {"t_end": 0.2, **integrator},
            "output": {"directory": str(directory), "every": 0.05, "progress": False}}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    directory = tmp_path_factory.mktemp("series")
    simulation = Simulation.from_config(sod_config(directory))
    simulation.run()
    return directory, simulation


def test_snapshot_layout(uninterrupted):
    directory, simulation = uninterrupted
    files = sorted(p.name for p in directory.glob("snapshot_*.h5"))
    assert files == [f"snapshot_{k:04d}.h5" for k in range(5)]
    assert not list(directory.glob("*.tmp"))
    with h5py.File(directory / "snapshot_0004.h5") as f:
        assert f["position"].shape == (200, 1) and f["volume"].shape == (200,)
        assert f["conserved"].shape == (200, 3)
        assert sorted(f["primitive"]) == ["p", "rho", "vx"]
        assert f.attrs["time"] == pytest.approx(0.2) and f.attrs["step"] == simulation.state.step
        assert list(f.attrs["variables"]) == ["rho", "rho_vx", "E"]
        config = json.loads(f.attrs["config"])
        assert config["case"]["name"] == "sod" and config["equation"]["gamma"] == 1.4
        np.testing.assert_array_equal(f["conserved"][()], simulation.state.conserved)


def test_xdmf_lists_the_series_with_times(uninterrupted):
    directory, _ = uninterrupted
    root = ElementTree.parse(directory / "snapshots.xdmf").getroot()
    times = [float(t.get("Value")) for t in root.iter("Time")]
    np.testing.assert_allclose(times, [0.0, 0.05, 0.1, 0.15, 0.2], atol=1e-12)
    paths = [item.text for item in root.iter("DataItem") if item.text and ":/" in item.text]
    for path in paths:
        name, dataset = path.split(":")
        with h5py.File(directory / name) as f:
            assert dataset in f


@pytest.mark.parametrize("index", [1, 3])
def test_restart_from_a_snapshot_matches_the_uninterrupted_run(uninterrupted, tmp_path, index):
    directory, simulation = uninterrupted
    shutil.copy(directory / f"snapshot_{index:04d}.h5", tmp_path)
    restarted = Simulation.from_snapshot(tmp_path / f"snapshot_{index:04d}.h5",
                                         [f"output.directory='{tmp_path}'"])
    restarted.run()
    expected, state = simulation.state, restarted.state
    assert state.step == expected.step and state.time == expected.time
    np.testing.assert_array_equal(state.ids, expected.ids)
    assert np.max(np.abs(state.conserved - expected.conserved)) <= 1e-12
    assert np.max(np.abs(state.positions - expected.positions)) <= 1e-12
    assert sorted(p.name for p in tmp_path.glob("snapshot_*.h5")) == \
        [f"snapshot_{k:04d}.h5" for k in range(index, 5)]


def test_cli_restart_and_plot(uninterrupted, tmp_path, capsys):
    directory, _ = uninterrupted
    shutil.copy(directory / "snapshot_0003.h5", tmp_path)
    assert main(["restart", str(tmp_path / "snapshot_0003.h5"), "--no-progress",
                 "--set", f"output.directory='{tmp_path}'"]) == 0
    assert main(["plot", str(tmp_path)]) == 0
    png = capsys.readouterr().out.strip().splitlines()[-1]
    assert png.endswith("snapshot_0004_rho.png")
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_unphysical_run_stops_with_where_and_when_and_keeps_last_good_state(tmp_path, capsys,
                                                                          monkeypatch):
    # Steps 100 times the CFL step (cfl > 1 is refused as input) drive forward Euler
    # unphysical at the first step.
    choose_dt = Simulation._choose_dt
    monkeypatch.setattr(Simulation, "_choose_dt",
                        lambda self, state, speed: 100.0 * choose_dt(self, state, speed))
    config = sod_config(tmp_path, name="euler")
    path = tmp_path / "run.json"
    path.write_text(json.dumps(config))
    assert main(["run", str(path), "--no-progress"]) == 3
    message = capsys.readouterr().err
    assert "unphysical state at t =" in message and "particle" in message
    with h5py.File(tmp_path / "last_good.h5") as f:
        assert f["conserved"].shape == (200, 3)
        assert np.all(f["primitive"]["p"][()] > 0)
    assert (tmp_path / "snapshot_0000.h5").exists()


def test_a_3d_ader_run_writes_xyz_snapshots_and_a_restart_matches_it(tmp_path):
    # ep1-3d at dx = 0.25 (about 900 particles) with MLS-WENO M = 2 + ADER: its
    # snapshots hold (N, 3) positions and the three velocities, the XDMF index names XYZ
    # geometry, and a restart from the middle snapshot ends in the uninterrupted state.
    def config(directory):
        return {"case": {"name": "ep1-3d", "dx": 0.25},
                "reconstruction": {"name": "mls-weno", "order": 2},
                "integrator": {"name": "ader", "t_end": 0.1},
                "output": {"directory": str(directory), "every": 0.05, "progress": False}}

    whole = Simulation.from_config(config(tmp_path / "whole"))
    whole.run()
    n = whole.state.size
    with h5py.File(tmp_path / "whole" / "snapshot_0002.h5") as f:
        assert f["position"].shape == (n, 3) and f["conserved"].shape == (n, 5)
        assert sorted(f["primitive"]) == ["p", "rho", "vx", "vy", "vz"]
    root = ElementTree.parse(tmp_path / "whole" / "snapshots.xdmf").getroot()
    assert [g.get("GeometryType") for g in root.iter("Geometry")] == ["XYZ"] * 3
    shutil.copy(tmp_path / "whole" / "snapshot_0001.h5", tmp_path)
    restarted = Simulation.from_snapshot(tmp_path / "snapshot_0001.h5",
                                         [f"output.directory='{tmp_path}'"])
    restarted.run()
    expected, state = whole.state, restarted.state
    assert (state.step, state.time) == (expected.step, expected.time)
    np.testing.assert_array_equal(state.ids, expected.ids)
    assert np.max(np.abs(state.conserved - expected.conserved)) <= 1e-12
    assert np.max(np.abs(state.positions - expected.positions)) <= 1e-12
