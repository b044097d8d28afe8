"""Resource limits checked before anything is allocated: a case's particle count and
memory estimated from its extent and dx, the particle spacings along each axis, and
the number of snapshots an output schedule plans (docs/reliability.md)."""

from __future__ import annotations

import math
import os
import sys
from typing import TYPE_CHECKING

import numpy as np
from pydantic import BaseModel

from .errors import LimitError

if TYPE_CHECKING:
    from .config import RunConfig

# A case's lattice must have this many particle spacings along every axis (fewer: the
# lattices' round(L/dx) reaches 0 and every case divides by zero; a kernel support of
# 2h = 4 spacings then already spans the box).
MIN_SPACINGS_PER_AXIS = 4
# dx at least this fraction of the case's extent along every axis: coordinates carry a
# round-off of 2.2e-16 of the extent, which is then at most 2.2e-8 of a spacing, so
# pair offsets r_ij keep eight significant digits.
MIN_RELATIVE_DX = 1e-8
# Peak resident memory per particle of a run, measured (docs/reliability.md: peak RSS
# against N for a first-order Euler run and an MLS-WENO M = 2 ADER run, the larger).
BYTES_PER_PARTICLE = 3100
# Default of [limits] snapshots: far beyond any schedule of the examples (4 to 100).
DEFAULT_MAX_SNAPSHOTS = 10_000
# Time steps a run may plan, estimated from its first step: 1e7 steps of the smallest
# runs (1e3 particles, about 1 ms a step) are three hours.
DEFAULT_MAX_STEPS = 10_000_000


def physical_memory() -> int | None:
    """The machine's physical memory in bytes (POSIX sysconf, or GlobalMemoryStatusEx on
    Windows), or None where neither answers."""
    try:
        pages, page_size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
        if pages > 0 and page_size > 0:
            return int(pages) * int(page_size)
    except (AttributeError, ValueError, OSError):
        pass
    if sys.platform == "win32":
        import ctypes

        class _MemoryStatus(ctypes.Structure):
            _fields_ = [("length", ctypes.c_ulong), ("load", ctypes.c_ulong)] + [
                (name, ctypes.c_ulonglong) for name in (
                    "total_physical", "available_physical", "total_page_file",
                    "available_page_file", "total_virtual", "available_virtual",
                    "available_extended_virtual")]

        status = _MemoryStatus()
        status.length = ctypes.sizeof(status)
        if ctypes.windll.kernel32.GlobalMemoryStatusEx(ctypes.byref(status)):
            return int(status.total_physical)
    return None


def memory_limit(config: RunConfig) -> float | None:
    """``[limits] memory_bytes``, or by default the physical memory (None if unknown)."""
    given = config.limits.memory_bytes
    return given if given is not None else physical_memory()


class CaseSize(BaseModel):
    """What a case would allocate at its dx: the side lengths of the box its particles
    fill, the particle spacings along each axis (extent / dx), the estimated particle
    count (the box's share ``fill`` times the product of spacings + 1 over the axes)
    and memory (count times BYTES_PER_PARTICLE)."""

    extent: tuple[float, ...]
    spacings: tuple[float, ...]
    particles: float
    memory_bytes: float


def case_size(config: RunConfig, registry=None) -> CaseSize | None:
    """The size of ``config``'s case at its dx, without making a particle.

    The extent is the case's ``extent()`` (every built-in case has one; ``fill``, the
    share of that box the particles fill, defaults to 1) or, where it is absent or
    None, the configuration's domain box; None if there is neither (then nothing is
    estimated)."""
    from .registry import default_registry

    if config.case is None:
        return None
    registry = registry or default_registry()
    case = registry.get("case", config.case.name)(config.case.parameters, config.case.dx)
    extent = case.extent() if callable(getattr(case, "extent", None)) else None
    if extent is None and config.domain.lower is not None and config.domain.upper is not None:
        extent = [hi - lo for lo, hi in zip(config.domain.lower, config.domain.upper)]
    if extent is None:
        return None
    extent = tuple(float(v) for v in extent)
    if len(extent) != case.dimension or not all(math.isfinite(v) and v > 0 for v in extent):
        return None  # a box the domain check refuses (compose.domain_of) with its message
    with np.errstate(over="ignore"):
        spacings = np.asarray(extent) / config.case.dx
        # One more particle per axis than spacings: the lattices round L / dx, so this
        # bounds every built-in case's count from above (tests/core/test_inputs.py).
        particles = float(getattr(case, "fill", 1.0)) * float(np.prod(spacings + 1.0))
        memory = particles * BYTES_PER_PARTICLE
    return CaseSize(extent=extent, spacings=tuple(float(v) for v in spacings),
                    particles=particles, memory_bytes=memory)


def _gib(count: float) -> str:
    return f"{count / 2 ** 30:.3g} GiB"


def check_case_size(config: RunConfig, registry=None) -> CaseSize | None:
    """Refuse (LimitError) a case whose dx leaves fewer than MIN_SPACINGS_PER_AXIS
    spacings along an axis, is below MIN_RELATIVE_DX of its extent, or whose estimated
    memory exceeds the memory limit; return its size (None if it cannot be estimated).
    Called by load_config, so before any particle is made."""
    size = case_size(config, registry)
    if size is None:
        return None
    dx, name = config.case.dx, config.case.name
    axes = ("x", "y", "z")
    for axis, (length, count) in enumerate(zip(size.extent, size.spacings)):
        if count < MIN_SPACINGS_PER_AXIS:
            raise LimitError(
                f"[case] dx = {dx:g} is too large for case {name}: {count:.3g} particle "
                f"spacings along {axes[axis]} (extent {length:g}), at least "
                f"{MIN_SPACINGS_PER_AXIS} needed: dx <= {length / MIN_SPACINGS_PER_AXIS:g}")
    for axis, (length, count) in enumerate(zip(size.extent, size.spacings)):
        if count * MIN_RELATIVE_DX > 1.0:
            raise LimitError(
                f"[case] dx = {dx:g} is too small for case {name}: below {MIN_RELATIVE_DX:g} "
                f"of its extent {length:g} along {axes[axis]}: dx >= "
                f"{length * MIN_RELATIVE_DX:g}")
    limit = memory_limit(config)
    if limit is not None and size.memory_bytes > limit:
        origin = ("" if config.limits.memory_bytes is not None
                  else ", by default the physical memory")
        raise LimitError(
            f"[case] dx = {dx:g}: case {name} would make about {size.particles:.3g} "
            f"particles, an estimated {_gib(size.memory_bytes)} at {BYTES_PER_PARTICLE} "
            f"bytes per particle, more than the limit of {_gib(limit)} ([limits] "
            f"memory_bytes = {limit:.4g}{origin}); raise dx or the limit")
    return size


def check_snapshots(config: RunConfig) -> None:
    """Refuse (LimitError) an output schedule of more than ``[limits] snapshots``."""
    every, t_end = config.output.every, config.integrator.t_end
    limit = config.limits.snapshots
    if every <= 0:
        return
    intervals = t_end / every
    # The first snapshot, one per interval, and the last one at t_end.
    if not math.isfinite(intervals) or intervals + 2 > limit:
        raise LimitError(
            f"[output] every = {every:g} plans about {intervals:.3g} snapshots up to "
            f"[integrator] t_end = {t_end:g}, more than [limits] snapshots = {limit}; "
            f"every >= {t_end / max(limit - 2, 1):.3g} or raise the limit")


def check_limits(config: RunConfig, registry=None) -> None:
    """Every resource limit of a validated configuration (load_config calls it)."""
    check_snapshots(config)
    if config.case is not None:
        check_case_size(config, registry)
