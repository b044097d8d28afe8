"""The compile cache is the user's own directory and holds everything compiled: created
0700; refused, in one line naming it and why, when others can write there or own it,
when it is a file or cannot be written; a planted index there is never unpickled; a run
leaves no numba file in the package's tree; snapshots are written with the umask's mode.

Where the cache directory must be set before sphfv (and numba) is imported, the test
runs a fresh process with its own SPHFV_CACHE_DIR."""

import json
import os
import pickle
import shlex
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import sphfv
from sphfv.core.cache import compiles_parallel, trusted_directory
from sphfv.core.errors import ConfigError

PACKAGE = Path(sphfv.__file__).parent
# Where numba's caches go in the cache directory: serial loops cache apart.
NUMBA = "numba" if compiles_parallel() else "numba-serial"
# Calls a compiled function of the package (not a specialised one) and nothing else,
# with numba imported before sphfv, as a user's script may do.
CALL_TAKE_ROWS = """
import numba
import numpy as np
from sphfv.core import state
state._take_rows(np.zeros((2, 1)), np.arange(2))
"""


def environment(cache: Path, **extra) -> dict:
    """A process whose only cache setting is SPHFV_CACHE_DIR (this process's sphfv set
    NUMBA_CACHE_DIR, which a child would inherit)."""
    env = {key: value for key, value in os.environ.items()
           if key not in ("NUMBA_CACHE_DIR", "_SPHFV_NUMBA_CACHE_DIR")}
    return {**env, "SPHFV_CACHE_DIR": str(cache), "NUMBA_NUM_THREADS": "1",
            "SPHFV_PLUGINS": "", **extra}


def python(script: str, cache: Path, **extra) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", script], env=environment(cache, **extra),
                          capture_output=True, text=True, timeout=300)


def sod_run(cache: Path, output: Path, umask: int = 0o022) -> subprocess.CompletedProcess:
    """``sphfv run``: sod, dx 0.05, first order, two snapshots."""
    config = output.with_suffix(".json")
    config.write_text(json.dumps({
        "case": {"name": "sod", "dx": 0.05}, "integrator": {"t_end": 0.05},
        "output": {"directory": str(output), "every": 0.05, "progress": False}}))
    return subprocess.run([sys.executable, "-m", "sphfv", "run", str(config)],
                          env=environment(cache), capture_output=True, text=True,
                          timeout=900, umask=umask)


def numba_files() -> dict[Path, int]:
    """numba's files in the package's source tree; hidden directories (a cache directory
    or a virtual environment placed in the clone, as a CI check does) are not the
    package's, and other test processes write to them meanwhile."""
    return {path: path.stat().st_mtime_ns for path in PACKAGE.rglob("*.nb[ic]")
            if not any(part.startswith(".") for part in path.relative_to(PACKAGE).parts)}


def refusal(cache: Path) -> str:
    with pytest.raises(ConfigError) as error:
        trusted_directory()
    message = str(error.value)
    assert "\n" not in message and f"cache directory {cache} " in message
    return message


@pytest.fixture(scope="module")
def cold_run(tmp_path_factory):
    """One run from an empty cache directory (which sphfv creates), and the package's
    numba files before and after it."""
    base = tmp_path_factory.mktemp("cold")
    before = numba_files()
    result = sod_run(base / "cache", base / "out")
    assert result.returncode == 0, result.stderr
    return base / "cache", before, numba_files()


def test_a_run_caches_every_compiled_function_in_the_cache_directory(cold_run):
    cache, before, after = cold_run
    assert after == before, "numba files created or rewritten in the package's tree"
    indexes = list(cache.rglob("*.nbi"))
    assert indexes and all(path.relative_to(cache).parts[0] == NUMBA for path in indexes)
    names = {path.name.split("-")[0] for path in indexes}
    # Module-level functions (they used to cache in core/__pycache__) and specialised ones.
    assert {"state._take_rows", "state._combine"} <= names
    assert any(name.startswith("pairs_") for name in names)
    # Numba makes a function's cache directory when the function is decorated: one for
    # every directory of the package with a cached function, so all of them cache here.
    cached = {path.parent.name for path in PACKAGE.rglob("*.py")
              if path.relative_to(PACKAGE).parts[0] not in ("tests", "docs")
              and not any(part.startswith(".") for part in path.relative_to(PACKAGE).parts)
              and "cache=True" in path.read_text()}
    made = {path.name.rsplit("_", 1)[0] for path in (cache / NUMBA).iterdir()}
    assert cached and cached <= made


def test_the_cache_directory_is_created_owner_only(cold_run, tmp_path, monkeypatch):
    cache, _, _ = cold_run
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700          # by `sphfv run`
    nested = tmp_path / "missing" / "parents" / "cache"
    monkeypatch.setenv("SPHFV_CACHE_DIR", str(nested))
    assert trusted_directory() == nested
    assert stat.S_IMODE(nested.stat().st_mode) == 0o700


@pytest.mark.parametrize("mode,writers", [(0o770, "its group"), (0o707, "others"),
                                          (0o777, "its group and others"),
                                          (0o1777, "its group and others")])
def test_a_cache_directory_others_can_write_is_refused(tmp_path, monkeypatch, mode, writers):
    cache = tmp_path / "cache"
    cache.mkdir()
    cache.chmod(mode)
    monkeypatch.setenv("SPHFV_CACHE_DIR", str(cache))
    assert f"is writable by {writers} (mode {mode:04o})" in refusal(cache)


def test_a_cache_directory_owned_by_another_user_is_refused(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    if os.geteuid() == 0:
        os.chown(cache, 65534, -1)                  # root gives it away for real
        owner = 65534
    else:
        owner = os.geteuid()
        monkeypatch.setattr(os, "geteuid", lambda: owner + 1)
    monkeypatch.setenv("SPHFV_CACHE_DIR", str(cache))
    assert f"is owned by uid {owner}, not by you" in refusal(cache)


class Planted:
    """Unpickling it runs a shell command, as a planted index would."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {shlex.quote(str(self.marker))}",)


def test_a_planted_index_in_a_cache_others_can_write_is_never_loaded(tmp_path):
    cache, marker = tmp_path / "cache", tmp_path / "planted-code-ran"
    result = python(CALL_TAKE_ROWS, cache)
    assert result.returncode == 0, result.stderr
    indexes = list((cache / NUMBA).rglob("state._take_rows-*.nbi"))
    assert indexes                          # where numba itself put it (numba imported first)
    for index in indexes:
        index.write_bytes(pickle.dumps(Planted(marker)))
    cache.chmod(0o777)
    run = sod_run(cache, tmp_path / "out")
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr
    assert f"cache directory {cache} is writable by its group and others" in run.stderr
    # The package's own functions are not loaded from there either: numba is not
    # pointed at a refused directory.
    assert python(CALL_TAKE_ROWS, cache).returncode == 0
    assert not marker.exists()
    # The same directory, the user's own again: the planted index is loaded and runs,
    # which is what the refusal prevents.
    cache.chmod(0o700)
    assert python(CALL_TAKE_ROWS, cache).returncode == 0
    assert marker.exists()


def test_a_file_as_the_cache_directory_is_a_one_line_error(tmp_path):
    file = tmp_path / "file"
    file.write_text("")
    for cache, reason in (
            (file, "is not a directory: set SPHFV_CACHE_DIR to a directory"),
            (file / "cache", "cannot be created (Not a directory): set SPHFV_CACHE_DIR to a "
                             "directory you can create")):
        run = sod_run(cache, tmp_path / "out")
        assert run.returncode == 2
        assert run.stderr == f"sphfv: error: cache directory {cache} {reason}\n"


def test_a_read_only_cache_directory_is_a_one_line_error(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    if os.geteuid() == 0:
        # Root writes through any mode bits: deny the write as a read-only mount would.
        access = os.access

        def read_only(path, mode, **keys):
            return not (Path(path) == cache and mode & os.W_OK) and access(path, mode, **keys)

        monkeypatch.setattr(os, "access", read_only)
    else:
        cache.chmod(0o500)
    monkeypatch.setenv("SPHFV_CACHE_DIR", str(cache))
    assert refusal(cache).endswith("is not writable: set SPHFV_CACHE_DIR to a directory "
                                   "you can write")


@pytest.mark.parametrize("inherited", [False, True])
def test_numba_cache_dir_is_the_users_unless_sphfv_set_it(tmp_path, inherited):
    cache, mine = tmp_path / "cache", tmp_path / "mine"
    extra = {"NUMBA_CACHE_DIR": str(mine)}
    if inherited:                  # a child of a process whose sphfv chose it
        extra["_SPHFV_NUMBA_CACHE_DIR"] = str(mine)
    result = python("import sphfv, numba; print(numba.config.CACHE_DIR)", cache, **extra)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == str(cache / NUMBA if inherited else mine)


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600)])
def test_snapshots_honour_the_umask(cold_run, tmp_path, umask, mode):
    cache, _, _ = cold_run
    output = tmp_path / "out"
    result = sod_run(cache, output, umask=umask)
    assert result.returncode == 0, result.stderr
    files = sorted(output.glob("snapshot_*.h5")) + [output / "snapshots.xdmf"]
    assert len(files) == 3
    assert {path.name: stat.S_IMODE(path.stat().st_mode) for path in files} == \
        {path.name: mode for path in files}
