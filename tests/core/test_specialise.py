"""Specialisation by source: one compiled module per combination of bound functions."""

import numpy as np
from numba import njit

from sphfv.core import particles
from sphfv.core.specialise import namespace, specialise


@njit
def double(q, params, w):
    for v in range(q.shape[0]):
        w[v] = 2.0 * q[v]


@njit
def triple(q, params, w):
    for v in range(q.shape[0]):
        w[v] = 3.0 * q[v]


def test_two_bindings_from_one_file_compile_to_two_modules():
    results = []
    for function in (double, triple):
        bound = namespace("equation", {"cons2prim": function, "prim2cons": function})
        module = specialise(particles, {"equation": bound})
        out = np.empty((2, 1))
        module.primitives(np.ones((2, 1)), np.zeros(1), out)
        results.append(out[0, 0])
    assert results == [2.0, 3.0]
