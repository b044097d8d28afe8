"""Boundaries: free faces (no ghosts) and periodic faces (image ghosts)."""

from __future__ import annotations

import itertools

import numpy as np
from numba import njit

from ..core.errors import ConfigError
from ..core.hookspecs import hookimpl
from ..core.interfaces import Boundary, ExtendedParticles


class Free(Boundary):
    """No boundary particles: kernels are truncated at the edge of the particle set."""

    name = "free"

    def extend(self, positions, volumes, conserved, margin):
        n = positions.shape[0]
        return ExtendedParticles(positions, volumes, conserved, np.arange(n), n)


@njit(cache=True)
def _wrap(positions, lower, length, periodic):
    for i in range(positions.shape[0]):
        for a in range(positions.shape[1]):
            if periodic[a]:
                x = (positions[i, a] - lower[a]) % length[a]
                positions[i, a] = lower[a] + x


@njit(cache=True)
def _images(positions, lower, upper, length, shifts, margin, count_only, source, images):
    n_images = 0
    d = positions.shape[1]
    for i in range(positions.shape[0]):
        for s in range(shifts.shape[0]):
            inside = True
            for a in range(d):
                x = positions[i, a] + shifts[s, a] * length[a]
                if x < lower[a] - margin or x > upper[a] + margin:
                    inside = False
                    break
            if inside:
                if not count_only:
                    source[n_images] = i
                    for a in range(d):
                        images[n_images, a] = positions[i, a] + shifts[s, a] * length[a]
                n_images += 1
    return n_images


class Periodic(Boundary):
    """Periodic faces along the axes marked periodic; ghosts are shifted images."""

    name = "periodic"

    def __init__(self, parameters=None, domain=None):
        super().__init__(parameters, domain)
        if domain.lower is None or domain.upper is None:
            raise ConfigError("[domain] lower and upper are required with periodic axes")
        self.lower = np.asarray(domain.lower, float)
        self.upper = np.asarray(domain.upper, float)
        self.length = self.upper - self.lower
        self.periodic = np.asarray(domain.periodic, np.bool_)
        axes = [(-1, 0, 1) if p else (0,) for p in domain.periodic]
        self.shifts = np.array([s for s in itertools.product(*axes) if any(s)],
                               dtype=float).reshape(-1, domain.dimension)

    def wrap(self, positions):
        _wrap(positions, self.lower, self.length, self.periodic)

    def extend(self, positions, volumes, conserved, margin):
        if np.any(margin >= self.length[self.periodic]):
            raise ConfigError(f"periodic domain of length {self.length[self.periodic].min():g} "
                              f"is not larger than the interaction radius {margin:g}")
        wrapped = positions.copy()
        _wrap(wrapped, self.lower, self.length, self.periodic)
        empty_source = np.empty(0, np.int64)
        empty_images = np.empty((0, positions.shape[1]))
        lower = np.where(self.periodic, self.lower, -np.inf)
        upper = np.where(self.periodic, self.upper, np.inf)
        count = _images(wrapped, lower, upper, self.length, self.shifts, margin, True,
                        empty_source, empty_images)
        source = np.empty(count, np.int64)
        images = np.empty((count, positions.shape[1]))
        _images(wrapped, lower, upper, self.length, self.shifts, margin, False, source, images)
        n = positions.shape[0]
        return ExtendedParticles(np.concatenate([wrapped, images]),
                                 np.concatenate([volumes, volumes[source]]),
                                 np.concatenate([conserved, conserved[source]]),
                                 np.concatenate([np.arange(n), source]), n)


@hookimpl
def register_boundaries(register):
    register(Free)
    register(Periodic)
