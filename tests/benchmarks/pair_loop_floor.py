"""How far the generic V&BM pair loop is from a pair written out by hand.

    python tests/benchmarks/pair_loop_floor.py [--particles 1e5]

Runs the core's pair-loop template (``sphfv.core.pairs``) on EP1 (2D Euler, first order,
Rusanov, sigma = 2, one thread) twice: with the Vila scheme's generic pair (midpoint
states from the reconstruction, the flux from the Riemann solver and the equation's
compiled functions) and with a pair written for 2D Euler alone, every quantity a
scalar and the Rusanov flux simplified by hand. Prints microseconds per particle for
each (best of nine) and the largest difference between their pair sums: the cost of the
plugin composition, and what scalar code reaches in this loop.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time

import numba
import numpy as np
from numba import njit

from sphfv import Simulation
from sphfv.core import pairs
from sphfv.core.specialise import namespace, specialise
from sphfv.core.state import sort_by_cell


@njit
def euler_2d_pair(fields, settings, params, i, j, normal, r, grad_w, q_minus, w_minus,
                  q_plus, w_plus, scratch_minus, scratch_plus, flux, vector, out_i, out_j):
    """The V&BM pair sums of 2D Euler (fields: volume, q (4), w (4)) by hand."""
    gamma = params[0]
    nx = normal[0]
    ny = normal[1]
    rho_i, mx_i, my_i, e_i = fields[i, 1], fields[i, 2], fields[i, 3], fields[i, 4]
    vx_i, vy_i, p_i = fields[i, 6], fields[i, 7], fields[i, 8]
    rho_j, mx_j, my_j, e_j = fields[j, 1], fields[j, 2], fields[j, 3], fields[j, 4]
    vx_j, vy_j, p_j = fields[j, 6], fields[j, 7], fields[j, 8]
    vn_i = vx_i * nx + vy_i * ny
    vn_j = vx_j * nx + vy_j * ny
    vn = 0.5 * (vn_i + vn_j)
    a = vn_i - vn
    b = vn_j - vn
    speed = max(abs(a) + math.sqrt(gamma * p_i / rho_i),
                abs(b) + math.sqrt(gamma * p_j / rho_j))
    g0 = 0.5 * (rho_i * a + rho_j * b) - 0.5 * speed * (rho_j - rho_i)
    g1 = 0.5 * (mx_i * a + mx_j * b + (p_i + p_j) * nx) - 0.5 * speed * (mx_j - mx_i)
    g2 = 0.5 * (my_i * a + my_j * b + (p_i + p_j) * ny) - 0.5 * speed * (my_j - my_i)
    g3 = (0.5 * ((e_i + p_i) * vn_i - e_i * vn + (e_j + p_j) * vn_j - e_j * vn)
          - 0.5 * speed * (e_j - e_i))
    weight_i = 2.0 * fields[j, 0] * grad_w
    weight_j = -2.0 * fields[i, 0] * grad_w
    for k, g in enumerate((g0, g1, g2, g3)):
        out_i[k] = weight_i * g
        out_j[k] = weight_j * g
    out_i[4], out_j[4] = weight_i * vn, weight_j * vn
    out_i[5], out_i[6] = 0.5 * weight_i * nx, 0.5 * weight_i * ny
    out_j[5], out_j[6] = 0.5 * weight_j * nx, 0.5 * weight_j * ny
    return speed


@njit
def no_particle_terms(conserved, fields, settings, params, i, accumulated, q, w, velocity,
                      flux, source, gradient_sum, dpositions, dvolumes, dextensive):
    return


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=float, default=1e5)
    count = parser.parse_args().particles
    numba.set_num_threads(1)
    with tempfile.TemporaryDirectory() as output:
        simulation = Simulation.from_config({
            "case": {"name": "ep1", "dx": math.sqrt(math.pi * 1.5 ** 2 / count)},
            "output": {"directory": output}})
    sort_by_cell(simulation.state, simulation.scheme)
    state, scheme = simulation.state, simulation.scheme
    scheme.rhs(state)
    n = state.size
    hood = scheme._neighbourhood(state)
    ext, h, neighbours, counts = hood.particles, hood.smoothing_length, hood.neighbours, hood.counts
    fluxes = scheme._flux_pass(scheme.reconstruction)
    fields = fluxes.fields(hood.extended_size).copy()
    accumulators = fluxes.accumulators
    by_hand = specialise(
        pairs, {"interaction": namespace("interaction", {"pair": euler_2d_pair,
                                                         "particle": no_particle_terms}),
                "kernel": namespace("kernel", scheme.kernel.compiled_functions(),
                                    **scheme.kernel.compiled_constants(scheme.dimension))},
        pairs.constants(scheme.equation, 2, accumulators), key=("pair-loop floor",))

    def measure(loops, settings):
        partial = np.empty((1, n, accumulators))
        speed = np.empty((1, n))
        arguments = (1, ext.positions, h, n, neighbours, counts, scheme.kappa, fields,
                     settings, scheme.params, partial, speed)
        loops.pair_sums(*arguments)
        best = math.inf
        for _ in range(9):
            start = time.perf_counter()
            loops.pair_sums(*arguments)
            best = min(best, time.perf_counter() - start)
        return 1e6 * best / n, partial[0].copy()

    # The scheme's run-time setting: the particle motion (0, Lagrangian).
    generic, sums = measure(fluxes.loops, (0.0,))
    hand, hand_sums = measure(by_hand, ())
    print(f"N = {n}, {np.mean(counts):.1f} pairs per particle, one thread, us/particle: "
          f"generic pair {generic:.3f}, by hand {hand:.3f}; largest difference of the "
          f"sums {np.abs(sums - hand_sums).max():.1e} (largest sum {np.abs(sums).max():.1e})")


if __name__ == "__main__":
    main()
