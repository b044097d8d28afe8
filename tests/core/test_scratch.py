"""Scratch vectors on the stack hold what is written to them and need a constant size."""

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from sphfv.core.scratch import scratch_vector

SIZE = 5


@njit
def _running_sums(values):
    out = np.empty(values.shape[0])
    partial = scratch_vector(SIZE)
    for k in range(SIZE):
        partial[k] = 0.0
    for i in range(values.shape[0]):
        partial[i % SIZE] += values[i]
        out[i] = partial[i % SIZE]
    return out, partial.shape[0]


def test_scratch_vector_keeps_values_between_iterations():
    values = np.arange(12.0)
    out, size = _running_sums(values)
    expected = np.array([values[k::SIZE][: i // SIZE + 1].sum() for i, k in
                         zip(range(12), np.arange(12) % SIZE)])
    assert size == SIZE
    np.testing.assert_array_equal(out, expected)


def test_scratch_vector_refuses_a_size_known_only_at_run_time():
    @njit
    def sized(n):
        return scratch_vector(n).shape[0]

    with pytest.raises(TypingError, match="compile-time constant"):
        sized(3)
