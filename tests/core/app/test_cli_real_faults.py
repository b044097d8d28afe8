"""Real faults against a real ``sphfv`` process (``python -m sphfv``, one numba thread),
not mocks: a Sod tube of 500 particles writing a snapshot every few steps (51 in all).

- kill -9 during writes: the run is killed three times, in the middle of writing
  ``snapshots.xdmf``, in the middle of writing a snapshot and between two writes (the
  process is stopped when the output directory shows that moment, and killed only if
  it is still there: a kill "in the middle of a write" left the write's temporary file
  behind). After every kill each ``snapshot_*.h5`` on disk is complete, readable by the
  writer's reader and equal to the same snapshot of an uninterrupted run, the series has
  no gap and the XDMF index is well formed; ``sphfv restart`` from the last snapshot
  removes the orphaned temporary files and, once not killed, exits 0 with the whole
  series of the uninterrupted run, bitwise. The runs are niced below the polling test,
  and a sequence whose run finished before the poll saw a moment is repeated (at most
  three times): under load, writes of a few milliseconds were all missed.
- a full file system: a file-size limit (``RLIMIT_FSIZE``, SIGXFSZ ignored, so a write
  past it fails with EFBIG; no root needed), below the size of one snapshot and below
  the size the XDMF index grows to, and a 1 MiB tmpfs (mounted where this process may:
  root; skipped elsewhere) that fills up. Each stops the run with exit status 4 and one
  line naming the file whose write failed and the last complete snapshot, keeps every
  snapshot written before intact and leaves no temporary file.
"""

import errno
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest

from sphfv.core.registry import default_registry
from sphfv.plugins.writers import HDF5

# 500 particles, 339 steps, a snapshot every 0.002 (indices 0 to 50): about one second of
# time loop after a start-up of about 1.5 s, a write every few milliseconds.
T_END, EVERY, DX, PARTICLES = 0.1, 0.002, 0.002, 500
LAST_INDEX = round(T_END / EVERY)
SNAPSHOT_TEMPORARY = re.compile(r"snapshot_\d{4,}\.h5[0-9a-f]+\.tmp")
XDMF_TEMPORARY = re.compile(r"snapshots[0-9a-f]+\.tmp")
TMPFS_BYTES = 1 << 20
ENVIRONMENT = {**os.environ, "NUMBA_NUM_THREADS": "1"}
DEADLINE = 300  # seconds a run may take to reach a moment (a cold compile cache included)


def sod(directory) -> dict:
    return {"case": {"name": "sod", "dx": DX}, "integrator": {"t_end": T_END},
            "output": {"directory": str(directory), "every": EVERY, "progress": False}}


def write_config(path: Path, directory: Path) -> str:
    path.write_text(json.dumps(sod(directory)))
    return str(path)


def sphfv(*arguments, preexec_fn=None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "sphfv", *map(str, arguments)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENVIRONMENT, preexec_fn=preexec_fn)


def finish(process: subprocess.Popen) -> tuple[int, str, str]:
    stdout, stderr = process.communicate(timeout=DEADLINE)
    return process.returncode, stdout, stderr


def one_line(text: str) -> bool:
    return text.count("\n") == 1 and text.endswith("\n") and "Traceback" not in text


def temporaries(directory: Path) -> set[str]:
    try:
        return {name for name in os.listdir(directory) if name.endswith(".tmp")}
    except FileNotFoundError:
        return set()


def read(path) -> object:
    """A snapshot through the reader the registry chooses for it (as restart and plot do)."""
    return default_registry().snapshot_reader(path).read(str(path))


def xdmf_entries(directory: Path) -> list[tuple[str, float]]:
    """``(file, time)`` of every grid ``snapshots.xdmf`` lists; it must parse as XML."""
    root = ElementTree.parse(directory / "snapshots.xdmf").getroot()
    entries = []
    for grid in root.iter("Grid"):
        if grid.get("GridType") != "Uniform":
            continue
        item = next(grid.iter("DataItem"))
        entries.append((item.text.split(":")[0], float(grid.find("Time").get("Value"))))
    return entries


def assert_same_snapshot(snapshot, expected, where):
    assert snapshot.index == expected.index, where
    assert snapshot.state.size == PARTICLES, where
    assert (snapshot.state.time, snapshot.state.step) == \
        (expected.state.time, expected.state.step), where
    for name in ("positions", "volumes", "conserved", "ids"):
        assert np.array_equal(getattr(snapshot.state, name), getattr(expected.state, name)), \
            f"{where}: {name} differs from the uninterrupted run's"


def assert_complete_series(directory: Path, reference: dict, where: str) -> dict:
    """Every snapshot under its final name is complete (readable, its arrays and time
    those of the uninterrupted run's snapshot of the same index), the indices have no
    gap, and the XDMF index (if any) parses and lists a prefix of them with their times.
    The series (index: path)."""
    series = HDF5.series(str(directory))
    assert sorted(series) == list(range(len(series))), f"{where}: a gap in {sorted(series)}"
    for index, path in series.items():
        assert_same_snapshot(read(path), reference[index], f"{where}: {Path(path).name}")
    if (directory / "snapshots.xdmf").exists():
        entries = xdmf_entries(directory)
        expected = [(Path(series[k]).name, reference[k].state.time) for k in range(len(entries))]
        assert entries == expected, f"{where}: snapshots.xdmf lists {entries}"
    return series


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory) -> Path:
    """The output directory of the uninterrupted run, through the CLI. It also fills the
    compile cache for the runs below (under a file-size limit a cache write would fail)."""
    directory = tmp_path_factory.mktemp("reference")
    status, _, stderr = finish(sphfv("run", write_config(directory / "sod.json",
                                                         directory / "run")))
    assert status == 0, stderr
    return directory / "run"


@pytest.fixture(scope="module")
def reference(reference_run) -> dict:
    """The uninterrupted run's snapshots by index: 0 to 50."""
    series = HDF5.series(str(reference_run))
    assert sorted(series) == list(range(LAST_INDEX + 1))
    return {index: read(path) for index, path in series.items()}


def wait_for_progress(process, directory: Path, count: int) -> None:
    """Until the process has written a snapshot beyond the first ``count``."""
    deadline = time.monotonic() + DEADLINE
    while len(HDF5.series(str(directory))) <= count:
        assert process.poll() is None, f"the run ended early: {finish(process)}"
        assert time.monotonic() < deadline, "no snapshot written"
        time.sleep(0.005)


class MissedMoment(Exception):
    """The run finished before the poll saw the moment to kill it at: a write lasts
    milliseconds, and a loaded machine can deschedule the poll through all of them."""


def kill_at(process, directory: Path, moment: str) -> set[str]:
    """SIGKILL ``process`` at ``moment``: "snapshot" while a snapshot is being written
    (its temporary file exists), "index" while snapshots.xdmf is, "between" while nothing
    is. The process is stopped (SIGSTOP) when the directory shows the moment and killed
    only if, stopped, it still is there; otherwise it continues. The temporary files the
    kill left."""
    pattern = {"snapshot": SNAPSHOT_TEMPORARY, "index": XDMF_TEMPORARY}.get(moment)

    def there(names):
        return not names if pattern is None else any(map(pattern.fullmatch, names))

    deadline = time.monotonic() + DEADLINE
    while True:
        if process.poll() is not None:
            raise MissedMoment(f"the run ended before a kill {moment}: {finish(process)}")
        assert time.monotonic() < deadline, f"no moment {moment} seen"
        if not there(temporaries(directory)):
            continue  # a write lasts milliseconds: poll without sleeping
        os.kill(process.pid, signal.SIGSTOP)
        _, status = os.waitpid(process.pid, os.WUNTRACED)
        assert os.WIFSTOPPED(status), f"the run ended before a kill {moment} ({status})"
        left = temporaries(directory)
        if there(left):
            process.kill()
            finish(process)
            assert process.returncode == -signal.SIGKILL
            return left
        os.kill(process.pid, signal.SIGCONT)


def below_the_poll():  # in the child, before it runs sphfv
    os.nice(10)


def kill_three_times(reference, run: Path, config: Path) -> tuple[int, str, str]:
    """Kill the run at each moment, check the series after each kill and restart it
    from its last snapshot; the last restart's exit status and output. The runs are
    niced below the poll, so that a loaded machine deschedules them, not the poll."""
    process = sphfv("run", write_config(config, run), preexec_fn=below_the_poll)
    try:
        orphans, written = set(), 0
        # The shortest write first, while the most writes are ahead.
        for moment in ("index", "snapshot", "between"):
            wait_for_progress(process, run, written)
            # The restart (or run) removed the temporaries its predecessor's kill left.
            assert not orphans & temporaries(run), f"orphans kept: {orphans & temporaries(run)}"
            left = kill_at(process, run, moment)
            where = f"after a kill at the moment {moment!r}"
            # A kill during a write came before its rename: the partial file is only there
            # under its temporary name.
            pattern = {"snapshot": SNAPSHOT_TEMPORARY, "index": XDMF_TEMPORARY}.get(moment)
            assert any(map(pattern.fullmatch, left)) if pattern else not left, f"{where}: {left}"
            series = assert_complete_series(run, reference, where)
            assert series, where
            orphans, written = left, len(series)
            process = sphfv("restart", series[max(series)], preexec_fn=below_the_poll)
        return finish(process)
    finally:
        if process.poll() is None:  # a failed assertion: no run left behind
            process.kill()
            process.communicate()


def test_kill_9_during_writes_leaves_only_complete_snapshots_and_restart_continues_without_gap(
        reference, tmp_path):
    # A moment missed is the poll's luck, not the writer's fault: the whole sequence
    # again, in a new directory, up to three times.
    for attempt in range(3):
        run = tmp_path / f"run{attempt}"
        try:
            status, stdout, stderr = kill_three_times(reference, run,
                                                      tmp_path / f"sod{attempt}.json")
            break
        except MissedMoment as missed:
            last_miss = missed
    else:
        pytest.fail(f"three attempts missed a moment; the last: {last_miss}")
    assert status == 0, stderr
    assert stdout.strip().endswith(f"last snapshot {run / f'snapshot_{LAST_INDEX:04d}.h5'}")
    assert not temporaries(run), temporaries(run)
    series = assert_complete_series(run, reference, "after the last restart")
    assert sorted(series) == sorted(reference)
    assert len(xdmf_entries(run)) == LAST_INDEX + 1


def assert_stopped_cleanly(status, stderr, directory: Path, reference: dict, reason: str,
                           failed_name: str | None = None) -> None:
    """Exit 4, one line naming the file whose write failed (``failed_name`` if given) and
    the last complete snapshot; every snapshot before it intact, no temporary file."""
    assert status == 4, f"exit status {status}: {stderr}"
    assert one_line(stderr), stderr
    message = re.fullmatch(r"sphfv: stopped: writing '(.+?)' failed: (.+?); (?:the last "
                           r"complete snapshot is (.+)|no snapshot was written)\n", stderr)
    assert message, stderr
    failed, why, last = Path(message[1]), message[2], message[3]
    assert why == reason, stderr
    assert failed.parent == directory, stderr
    series = assert_complete_series(directory, reference, stderr)
    assert last == (series[max(series)] if series else None), stderr
    if failed_name is not None:
        assert failed.name == failed_name, stderr
    if failed.name == "snapshots.xdmf":
        # The index failed after the snapshot reached its name: the series ends with it.
        assert series and len(xdmf_entries(directory)) == len(series) - 1, stderr
    else:
        # The snapshot that failed is the next of the series, and not on disk.
        assert failed.name == f"snapshot_{len(series):04d}.h5", stderr
        assert not failed.exists(), f"{stderr}: the failed snapshot is on disk"
    assert not temporaries(directory), temporaries(directory)


@pytest.mark.skipif(sys.platform == "win32", reason="RLIMIT_FSIZE is POSIX")
@pytest.mark.parametrize("place", ["first snapshot", "index"])
def test_a_file_size_limit_stops_the_run_with_one_line_exit_4_and_keeps_every_snapshot(
        reference_run, reference, tmp_path, place):
    import resource

    one = max(path.stat().st_size for path in reference_run.glob("snapshot_*.h5"))
    # Below one snapshot's size the first write fails inside the snapshot. Above it the
    # snapshots fit, and the XDMF index, 1.4 kB longer per snapshot, outgrows the limit
    # after some 30 of them.
    limit = one // 2 if place == "first snapshot" else one + 4000

    def limited():  # in the child, before it runs sphfv
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    run = tmp_path / "run"
    status, _, stderr = finish(sphfv("run", write_config(tmp_path / "sod.json", run),
                                     preexec_fn=limited))
    assert_stopped_cleanly(status, stderr, run, reference, os.strerror(errno.EFBIG),
                           "snapshot_0000.h5" if place == "first snapshot" else "snapshots.xdmf")
    if place == "index":
        assert 10 < len(HDF5.series(str(run))) < LAST_INDEX


@pytest.fixture
def small_file_system(tmp_path):
    """A 1 MiB tmpfs at a fresh mount point, unmounted afterwards; skipped where this
    process may not mount one (not root, no CAP_SYS_ADMIN, not Linux)."""
    if not sys.platform.startswith("linux") or shutil.which("mount") is None:
        pytest.skip("tmpfs: not Linux, or no mount command")
    point = tmp_path / "tmpfs"
    point.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={TMPFS_BYTES},mode=0755",
                              "tmpfs", str(point)], capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN): "
                    f"{' '.join(mounted.stderr.split()) or mounted.returncode}")
    try:
        yield point
    finally:
        if subprocess.run(["umount", str(point)], capture_output=True).returncode != 0:
            subprocess.run(["umount", "-l", str(point)], capture_output=True)


def test_a_full_tmpfs_stops_the_run_with_one_line_exit_4_and_keeps_every_snapshot(
        reference, tmp_path, small_file_system):
    run = small_file_system / "run"
    status, _, stderr = finish(sphfv("run", write_config(tmp_path / "sod.json", run)))
    assert_stopped_cleanly(status, stderr, run, reference, os.strerror(errno.ENOSPC))
    # It filled up part way: some snapshots fit, not the whole series.
    assert 5 < len(HDF5.series(str(run))) < LAST_INDEX
