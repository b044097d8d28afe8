"""The cell-list search finds exactly the pairs within reach, each local pair once."""

import numpy as np
import pytest

from sphfv.core import neighbours as neighbour_search
from sphfv.core.neighbours import PairSearch, brute_force_pairs


@pytest.mark.parametrize("chunked", [False, True])
@pytest.mark.parametrize("dimension", [1, 2, 3])
def test_half_lists_hold_every_pair_within_reach_exactly_once(dimension, chunked, monkeypatch):
    if chunked:  # the particles split into chunks, as in a large run, whatever the threads
        monkeypatch.setattr(neighbour_search, "chunk_count", lambda n_local: 3)
    rng = np.random.default_rng(dimension)
    n_local, n_ghost = 400, 60
    positions = rng.random((n_local + n_ghost, dimension))
    h = (0.02 if dimension == 1 else 0.08) * (0.5 + rng.random(n_local + n_ghost))
    search = PairSearch(dimension)
    neighbours, counts = search(positions, h, n_local, 2.0)
    found = []
    for i in range(n_local):
        for j in neighbours[i, :counts[i]]:
            j = int(j)
            found.append((min(i, j), max(i, j)) if j < n_local else (i, j))
    assert len(found) == len(set(found)), "a pair appears twice"
    assert set(found) == brute_force_pairs(positions, h, n_local, 2.0)


def test_a_pair_at_the_support_within_the_drift_of_round_off_is_outside():
    """The margin: a lattice pair exactly at the support, moved in by the 5e-12 that
    round-off adds to positions and volumes over a thousand steps, is still outside (a
    wall's image pair kept by one partner only stopped the closed geometry's solve); a
    pair 1e-7 inside is a pair."""
    search = PairSearch(1)
    h = np.full(2, 0.25)
    for inside, paired in ((1e-11, 0), (1e-7, 1)):
        positions = np.array([[0.0], [0.5 * (1.0 - inside)]])
        _, counts = search(positions, h, 2, 2.0)
        assert counts.sum() == paired


def test_capacity_grows_when_a_list_overflows():
    positions = np.random.default_rng(0).random((300, 2)) * 0.1
    search = PairSearch(2)
    neighbours, counts = search(positions, np.full(300, 0.1), 300, 2.0)
    assert counts.max() > 8 and neighbours.shape[1] >= counts.max()


@pytest.mark.parametrize("dimension", [1, 2, 3])
@pytest.mark.parametrize("chunked", [False, True])
def test_stencil_lists_hold_every_particle_within_each_radius(dimension, chunked, monkeypatch):
    from sphfv.core.neighbours import StencilSearch

    if chunked:
        monkeypatch.setattr(neighbour_search, "chunk_count", lambda n_local: 3)
    rng = np.random.default_rng(3)
    n_local, n_ghost = 300, 50
    positions = rng.random((n_local + n_ghost, dimension))
    radius = (0.03 if dimension == 1 else 0.15) * (0.5 + rng.random(n_local + n_ghost))
    neighbours, counts = StencilSearch(dimension)(positions, radius, n_local)
    for i in range(n_local):
        d = np.sqrt(((positions - positions[i]) ** 2).sum(axis=1))
        expected = set(np.nonzero(d <= radius[i])[0]) - {i}
        found = [int(j) for j in neighbours[i, :counts[i]]]
        assert len(found) == len(set(found)) and set(found) == expected
