"""The compile cache's directory: where it is, and whether it can be trusted.

Everything sphfv compiles is cached under one directory, ``$SPHFV_CACHE_DIR``, else
``$XDG_CACHE_HOME/sphfv``, else ``~/.cache/sphfv``: the generated modules in
``specialised/`` (core/specialise.py) and numba's cache of every compiled function,
specialised or not, in ``numba/`` (``NUMBA_CACHE_DIR``, set by ``point_numba_here``
when the package is imported, before numba is; ``numba-serial/`` for serial loops,
``compiles_parallel``).

Numba's index files (``*.nbi``) are read with pickle and the generated modules are
imported, so whoever can write in that directory runs code in every process that uses
it. The directory is therefore created owner-only (0700), and on POSIX one that is
writable by group or others, or owned by another user, is refused, as is one that is
not a directory or cannot be written (docs/reliability.md, "The compile cache").
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

from .errors import ConfigError

# The value sphfv gave NUMBA_CACHE_DIR, so that a child process (which inherits both
# variables) tells it from a user's own choice and follows its own SPHFV_CACHE_DIR.
_SET_BY_SPHFV = "_SPHFV_NUMBA_CACHE_DIR"
# Directories that passed the check in this process.
_trusted: set[Path] = set()


def cache_directory() -> Path:
    """Where generated modules and numba's caches live (an absolute path)."""
    explicit = os.environ.get("SPHFV_CACHE_DIR")
    if explicit:
        return Path(os.path.abspath(explicit))
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(os.path.abspath(base)) / "sphfv"


def _writers(mode: int) -> str:
    bits = (("its group", stat.S_IWGRP), ("others", stat.S_IWOTH))
    return " and ".join(who for who, bit in bits if mode & bit)


def trusted_directory() -> Path:
    """The cache directory, created with mode 0700 if it is missing; ConfigError (one
    line, naming the directory and what is wrong) if it cannot be used or trusted."""
    directory = cache_directory()
    if directory in _trusted:
        return directory
    where = f"cache directory {directory}"
    try:
        # The mode applies to the directory itself; missing parents get the usual one.
        directory.mkdir(mode=0o700, parents=True, exist_ok=True)
    except FileExistsError:
        raise ConfigError(f"{where} is not a directory: set SPHFV_CACHE_DIR to a "
                          "directory") from None
    except OSError as error:
        raise ConfigError(f"{where} cannot be created ({error.strerror}): set "
                          "SPHFV_CACHE_DIR to a directory you can create") from None
    status = directory.stat()
    if hasattr(os, "geteuid"):
        if status.st_uid != os.geteuid():
            raise ConfigError(
                f"{where} is owned by uid {status.st_uid}, not by you (uid {os.geteuid()}), "
                "and the cache holds code that every run executes: set SPHFV_CACHE_DIR to "
                "a directory of your own")
        writers = _writers(status.st_mode)
        if writers:
            raise ConfigError(
                f"{where} is writable by {writers} (mode {stat.S_IMODE(status.st_mode):04o}), "
                "and the cache holds code that every run executes: "
                f"chmod go-w {directory}, or set SPHFV_CACHE_DIR to a directory of your own")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise ConfigError(f"{where} is not writable: set SPHFV_CACHE_DIR to a directory "
                          "you can write")
    _trusted.add(directory)
    return directory


def compiles_parallel() -> bool:
    """Whether the loops compile with numba's ``parallel=True`` (``prange`` over threads):
    yes unless ``SPHFV_PARALLEL=0``. The test suite sets 0: it runs one numba thread
    per worker anyway, and serial compilation costs about a third less (docs/
    performance.md). Serial code caches apart, in ``numba-serial/`` and under its own
    keys, since numba's cache does not tell the two apart."""
    value = os.environ.get("SPHFV_PARALLEL", "1")
    if value not in ("0", "1"):
        raise ConfigError(f"SPHFV_PARALLEL={value!r}: expected 1 (parallel loops, the "
                          "default) or 0 (serial)")
    return value == "1"


def decorated_parallel() -> bool:
    """The ``parallel`` flag the loops are decorated with: ``compiles_parallel()``, or
    its default (True) while a bad value waits to be refused by the first
    specialisation (the package must import for the CLI to report it in one line)."""
    try:
        return compiles_parallel()
    except ConfigError:
        return True


def point_numba_here() -> None:
    """Make numba cache every compiled function in ``<cache directory>/numba``.

    Called by the package's ``__init__`` before numba is imported: numba chooses where a
    function caches when it is decorated, from NUMBA_CACHE_DIR, and the package's
    functions are decorated as its modules are imported. A NUMBA_CACHE_DIR the user set
    is left alone. A cache directory that fails ``trusted_directory`` is left alone too:
    numba keeps its default (each module's ``__pycache__``), so nothing is loaded from
    that directory, and the first specialisation raises the check's error (as it does
    for a bad SPHFV_PARALLEL).
    """
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen is not None and chosen != os.environ.get(_SET_BY_SPHFV):
        return
    try:
        directory = trusted_directory()
    except ConfigError:
        return
    subdirectory = "numba" if decorated_parallel() else "numba-serial"
    os.environ["NUMBA_CACHE_DIR"] = os.environ[_SET_BY_SPHFV] = str(directory / subdirectory)
    # Imported already (by the user's code, before sphfv): numba reads the variable again
    # only before its next compilation, after the package's functions are decorated.
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.reload_config()
