"""Faults end a command cleanly: SIGINT and SIGTERM keep the run's state as a snapshot a
restart continues from (exit 130 and 143, no traceback); a write that fails mid-run
(disk full) stops with one line naming the file and the last complete snapshot (exit
4), leaving no partial file; an unwritable output path is refused before anything
runs; leftovers of killed writes are removed; a bug is one line asking for a report
(exit 1), its traceback behind --debug; bad plot arguments are one line."""

import errno
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.app.cli import main
from sphfv.plugins.writers import HDF5


def sod(directory, t_end=0.02, every=0.005, dx=0.02):
    return {"case": {"name": "sod", "dx": dx}, "integrator": {"t_end": t_end},
            "output": {"directory": str(directory), "every": every, "progress": False}}


def write(path, config):
    path.write_text(json.dumps(config))
    return str(path)


def one_line(text):
    return text.count("\n") == 1 and "Traceback" not in text


@pytest.mark.parametrize("name,status", [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_signal_keeps_the_state_for_a_restart_and_exits_without_a_traceback(tmp_path, name,
                                                                               status):
    run = tmp_path / "run"
    config = write(tmp_path / "long.json", sod(run, t_end=1e3, every=0.0, dx=0.005))
    environment = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    process = subprocess.Popen([sys.executable, "-m", "sphfv", "run", config],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=environment)
    deadline = time.monotonic() + 300
    while not (run / "snapshot_0000.h5").exists():
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.2)
    time.sleep(1.0)  # into the time loop
    process.send_signal(getattr(signal, name))
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == status, stderr
    assert one_line(stderr) and f"interrupted by {name} at t = " in stderr, stderr
    kept = stderr.split("state kept in ")[1].split(":")[0]
    snapshot = HDF5.read(kept)
    assert snapshot.state.step > 0 and snapshot.attributes["reason"] == f"interrupted by {name}"
    assert not list(run.glob("*.tmp"))
    restarted = Simulation.from_snapshot(kept, [f"integrator.t_end={snapshot.state.time + 1e-3}"])
    assert restarted.state.step == snapshot.state.step
    assert restarted.run().time == pytest.approx(snapshot.state.time + 1e-3, rel=1e-12)


def test_a_full_disk_stops_with_one_line_and_keeps_every_complete_snapshot(tmp_path, capsys,
                                                                           monkeypatch):
    run = tmp_path / "run"
    config = write(tmp_path / "sod.json", sod(run))
    original, written = h5py.File, []

    def file(name, mode="r", *args, **kwargs):
        if mode == "w":
            written.append(name)
            if len(written) == 3:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return original(name, mode, *args, **kwargs)

    monkeypatch.setattr(h5py, "File", file)
    assert main(["run", config]) == 4
    stderr = capsys.readouterr().err
    assert one_line(stderr) and "No space left on device" in stderr
    assert "snapshot_0002.h5" in stderr and str(run / "snapshot_0001.h5") in stderr
    monkeypatch.setattr(h5py, "File", original)
    assert sorted(HDF5.series(str(run))) == [0, 1]
    assert all(HDF5.read(path).state.size == 50 for path in HDF5.series(str(run)).values())
    assert not list(run.glob("*.tmp"))


def test_an_output_path_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    config = write(tmp_path / "sod.json", sod(blocker / "run"))
    assert main(["run", config]) == 2
    stderr = capsys.readouterr().err
    assert one_line(stderr) and "[output] directory" in stderr and "cannot be written" in stderr


def test_leftovers_of_killed_writes_are_removed_when_a_run_starts(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    orphans = [run / "snapshot_0003.h5abc123.tmp", run / "snapshotsq1w2.tmp",
               run / "last_good.h5x.tmp"]
    for orphan in orphans:
        orphan.write_bytes(b"partial")
    keep = run / "notes.tmp"
    keep.write_text("the user's")
    Simulation.from_config(sod(run))
    assert not any(orphan.exists() for orphan in orphans) and keep.exists()


def test_a_bug_is_one_line_asking_for_a_report_and_debug_shows_the_traceback(tmp_path, capsys,
                                                                             monkeypatch):
    config = write(tmp_path / "sod.json", sod(tmp_path / "run"))

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a plugin divided by zero")

    monkeypatch.setattr(Simulation, "from_config", broken)
    assert main(["run", config]) == 1
    stderr = capsys.readouterr().err
    assert one_line(stderr) and "internal error: ZeroDivisionError: a plugin divided by zero" \
        in stderr and "--debug" in stderr
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "run", config])


@pytest.fixture(scope="module")
def snapshot_directory(tmp_path_factory):
    directory = tmp_path_factory.mktemp("plot")
    Simulation.from_config({"case": {"name": "ep1", "dx": 0.1},
                            "integrator": {"t_end": 0.005},
                            "output": {"directory": str(directory), "progress": False}}).run()
    return directory


@pytest.mark.parametrize("arguments,message", [
    (["--cut", "y=--"], "--cut 'y=--': expected AXIS=VALUE"),
    (["--cut", "y=nan"], "VALUE a finite number"),
    (["-o", "plot.txt"], "the plot is a PNG"),
])
def test_bad_plot_arguments_are_one_line(snapshot_directory, tmp_path, capsys, monkeypatch,
                                         arguments, message):
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(snapshot_directory), *arguments]) == 2
    stderr = capsys.readouterr().err
    assert one_line(stderr) and message in stderr
    assert not list(tmp_path.iterdir())


def test_plot_into_a_directory_writes_and_prints_the_file_in_it(snapshot_directory, tmp_path,
                                                                capsys):
    assert main(["plot", str(snapshot_directory), "-o", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.strip().splitlines()[-1]
    assert os.path.dirname(printed) == str(tmp_path) and printed.endswith(".png")
    with open(printed, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert np.all([p.suffix == ".png" for p in tmp_path.iterdir()])


@pytest.mark.parametrize("command", [["plugins"], ["cases"]])
def test_a_reader_that_leaves_early_ends_a_listing_quietly(command):
    # The read end closed before sphfv writes: its writes fail with EPIPE.
    read, write_end = os.pipe()
    os.close(read)
    result = subprocess.run([sys.executable, "-m", "sphfv", *command], stdout=write_end,
                            stderr=subprocess.PIPE, text=True, timeout=300)
    os.close(write_end)
    assert result.returncode == 128 + signal.SIGPIPE
    assert result.stderr == ""
