r"""The local space-time Galerkin predictor of ADER-WENO-SPH (paper eqs. 23-39): a
template for ``sphfv.core.specialise``.

Bound per specialisation: ``equation`` and ``reconstruction`` (namespaces of compiled
functions), ``DIM``, ``NVAR``, ``NPRIM``, the degree ``ORDER`` = M and the tables of
``sphfv.timesteppers.ader.GaussLegendre`` (``NODES``, ``MONOMIAL``,
``DERIVATIVE``, ``PICARD``, ``WEIGHTS``, ``CENTRE``, ``CENTRE_DERIVATIVE``), the indices
``POSITIVE`` of the positive primitives, ``HAS_SOURCE``, ``GAUSS`` (store every time
node instead of the time average) and the columns of a particle's row
(``sphfv.reconstructions.mls_weno.midpoint_layout``: ``SCALE``, ``OWN_CONSERVED``,
``OWN_PRIMITIVE``, ``BOUNDS``, ``COEFFICIENTS``; ``BLOCK`` columns per time node).

Particle i's element is the square ``x_i(t) + l_i [-1, 1]^d`` translating with the
particle's velocity ``v_i`` at t^n, ``x_i(t) = x_i^n + v_i (t - t^n)``; reference
coordinates ``xi = (x - x_i(t) + l_i) / (2 l_i)`` in [0, 1]^d and
``tau = (t - t^n) / dt``. In them the balance law becomes

    dQ/dtau = -(dt / (2 l)) sum_a d/dxi_a H_a(Q) + dt S(Q),   H_a(Q) = F_a(Q) - v_{i,a} Q,

(the moving-frame flux of the Vila scheme, NOTES.md's ``H*``: frame motion as advection).
Q is a tensor product of Lagrange polynomials of degree M through the Gauss–Legendre
points in space and time. The Galerkin form with time integrated by parts (eq. 35) is,
because the nodal mass matrices of Gauss–Legendre points are diagonal, one small system
per spatial node s: ``Q_{s,k} = u_s + sum_l PICARD_{kl} R_{s,l}``, with u the
reconstruction at t^n at the spatial nodes and R the right-hand side above at the
space-time nodes. It is solved by the fixed-point (Picard) iteration of eq. (35).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphfv.core.threads import PARALLEL
from sphfv.reconstructions.mls_fit import power
from sphfv.reconstructions.mls_weno import keep_within_bounds

equation = reconstruction = None
DIM = NVAR = NPRIM = ORDER = 0
# Spatial nodes (M+1)^DIM and the index strides (M+1)^a of the axes: constants, because
# numba's integer power has an error exit that keeps reference counting in hot loops.
NSPATIAL = 0
STRIDE = (1,)
# The tensor-product monomials of total degree <= M that the pair loop reads: their
# exponents (NTERMS, 3); monomial t is the spatial index sum_a TERM_EXPONENTS[t, a] STRIDE[a].
NTERMS = 1
TERM_EXPONENTS = np.zeros((1, 3), np.int64)
HAS_SOURCE = False
GAUSS = False
POSITIVE = (0,)
NODES = np.zeros(1)
MONOMIAL = np.zeros((1, 1))
DERIVATIVE = np.zeros((1, 1))
PICARD = np.zeros((1, 1))
WEIGHTS = np.zeros(1)
CENTRE = np.zeros(1)
CENTRE_DERIVATIVE = np.zeros(1)
SCALE = OWN_CONSERVED = OWN_PRIMITIVE = BOUNDS = COEFFICIENTS = BLOCK = 0


@njit(cache=True, inline="always")
def coordinate(s, a):
    """Index along axis a of spatial node s (s = sum_a c_a STRIDE[a])."""
    return (s // STRIDE[a]) % (ORDER + 1)


@njit(cache=True, inline="always")
def monomial_sum(fields, i, first, x, y, z, out):
    """out[v] = sum_t C_t,v x^a_t y^b_t z^c_t over the monomials of total degree <= M
    (``TERM_EXPONENTS[t]`` = (a_t, b_t, c_t)), the coefficients of variable v at
    ``fields[i, first + v NTERMS + t]``."""
    for v in range(NVAR):
        out[v] = 0.0
    for t in range(NTERMS):
        monomial = power(x, TERM_EXPONENTS[t, 0])
        if DIM > 1:
            monomial *= power(y, TERM_EXPONENTS[t, 1])
        if DIM > 2:
            monomial *= power(z, TERM_EXPONENTS[t, 2])
        for v in range(NVAR):
            out[v] += monomial * fields[i, first + v * NTERMS + t]


@njit(cache=True)
def predicted_midpoint_state(fields, column, i, normal, distance, params, q_out, w_out):
    """The predictor of particle i at offset ``distance * normal`` from the element's
    centre: the time average (or, with GAUSS, one time node: the block at ``column``),
    replaced by particle i's state at t^n where its density or pressure leaves the
    reconstruction's admissible range (the a-posteriori order reduction of MLS-WENO)."""
    scale = distance / fields[i, column + SCALE]
    own_q = column + OWN_CONSERVED
    own_w = column + OWN_PRIMITIVE
    bounds = column + BOUNDS
    x = scale * normal[0]
    y = scale * normal[1] if DIM > 1 else 0.0
    z = scale * normal[2] if DIM > 2 else 0.0
    monomial_sum(fields, i, column + COEFFICIENTS, x, y, z, q_out)
    equation.cons2prim(q_out, params, w_out)
    keep_within_bounds(fields, i, bounds, POSITIVE, own_q, own_w, q_out, w_out)


@njit(cache=True, inline="always")
def along_axes(matrix, values, scratch):
    """Apply ``matrix`` along every axis of the tensor-product nodal array
    ``values (NS, NVAR)`` in place: out[s] = sum_p matrix[c_a(s), p] in[s with c_a = p]."""
    npoints = ORDER + 1
    nspatial = NSPATIAL
    for a in range(DIM):
        stride = STRIDE[a]
        for s in range(nspatial):
            c = coordinate(s, a)
            for v in range(NVAR):
                total = 0.0
                for p in range(npoints):
                    total += matrix[c, p] * values[s + (p - c) * stride, v]
                scratch[s, v] = total
        for s in range(nspatial):
            for v in range(NVAR):
                values[s, v] = scratch[s, v]


@njit(cache=True, inline="always")
def frame_speed(q, w, frame, params, normal):
    """The largest signal speed of the state (q, w) relative to the frame velocity
    ``frame (DIM,)`` along the coordinate directions (``normal`` is scratch)."""
    fastest = 0.0
    for a in range(DIM):
        for b in range(DIM):
            normal[b] = 1.0 if a == b else 0.0
        slow, fast = equation.wave_speeds(q, w, normal, params)
        fastest = max(fastest, abs(slow - frame[a]), abs(fast - frame[a]))
    return fastest


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def initial_data(fields, column, conserved, n_local, half_width, params, nodes_out,
                 velocity_out, speed_out, own_state):
    """The reconstruction at t^n at the spatial nodes of every local element,
    ``nodes_out (N, NS, NVAR)``; the frame velocity v_i ``(N, DIM)``; and the largest
    signal speed relative to the frame over the coordinate directions, ``speed_out
    (N,)``, from which the step is chosen: of the particle's state at t^n with
    ``own_state``, else over the element's nodes."""
    nspatial = NSPATIAL
    chunks = min(n_local, 64)
    for c in prange(chunks):
        q = np.empty(NVAR)
        w = np.empty(NPRIM)
        frame = np.empty(DIM)
        offset = np.empty(DIM)
        normal = np.zeros(DIM)
        for i in range(c * n_local // chunks, (c + 1) * n_local // chunks):
            for v in range(NVAR):
                q[v] = conserved[i, v]
            equation.cons2prim(q, params, w)
            equation.velocity(q, w, params, frame)
            for a in range(DIM):
                velocity_out[i, a] = frame[a]
            fastest = frame_speed(q, w, frame, params, normal) if own_state else 0.0
            for s in range(nspatial):
                length = 0.0
                for a in range(DIM):
                    offset[a] = half_width[i] * (2.0 * NODES[coordinate(s, a)] - 1.0)
                    length += offset[a] * offset[a]
                length = math.sqrt(length)
                for a in range(DIM):
                    normal[a] = offset[a] / length if length > 0.0 else 0.0
                reconstruction.midpoint_state(fields, column, i, normal, length, params, q, w)
                for v in range(NVAR):
                    nodes_out[i, s, v] = q[v]
                if not own_state:
                    fastest = max(fastest, frame_speed(q, w, frame, params, normal))
            speed_out[i] = fastest


@njit(cache=True, inline="always")
def residual(state, frame, coefficient, dt, params, fluxes, sources, q, w, flux, normal,
             out, first):
    """out[k, s] = -(dt / 2l) sum_a D_a H_a(Q)[k, s] + dt S(Q[k, s]); with ``first`` all
    time nodes of ``state`` are equal and only k = 0 is evaluated."""
    npoints = ORDER + 1
    nspatial = NSPATIAL
    ntime = 1 if first else npoints
    for k in range(ntime):
        for s in range(nspatial):
            for v in range(NVAR):
                q[v] = state[k, s, v]
            equation.cons2prim(q, params, w)
            for a in range(DIM):
                for b in range(DIM):
                    normal[b] = 1.0 if a == b else 0.0
                equation.flux(q, w, normal, params, flux)
                for v in range(NVAR):
                    fluxes[a, k, s, v] = flux[v] - frame[a] * q[v]
            if HAS_SOURCE:
                equation.source(q, w, params, flux)
                for v in range(NVAR):
                    sources[k, s, v] = flux[v]
    for k in range(ntime):
        for s in range(nspatial):
            for v in range(NVAR):
                out[k, s, v] = 0.0
            for a in range(DIM):
                c = coordinate(s, a)
                stride = STRIDE[a]
                for p in range(npoints):
                    weight = DERIVATIVE[c, p]
                    other = s + (p - c) * stride
                    for v in range(NVAR):
                        out[k, s, v] += weight * fluxes[a, k, other, v]
            for v in range(NVAR):
                out[k, s, v] *= -coefficient
                if HAS_SOURCE:
                    out[k, s, v] += dt * sources[k, s, v]
    if first:
        for k in range(1, npoints):
            for s in range(nspatial):
                for v in range(NVAR):
                    out[k, s, v] = out[0, s, v]


@njit(cache=True, parallel=PARALLEL, error_model="numpy")
def predict(nodes, velocity, half_width, conserved, primitives, lower, upper, dt, params,
            tolerance, max_iterations, rows, centre, divergence, iterations, status):
    """Solve every local particle's predictor and write its data for the pair loop.

    nodes (N, NS, NVAR) the reconstruction at t^n at the spatial nodes; velocity (N, DIM)
    the frame velocities; half_width (N,); conserved/primitives (N, ·) the particles'
    states at t^n (the fallback of a rejected midpoint state); lower/upper (N, npos)
    the reconstruction's admissible range. Writes ``rows (N, blocks * block width)``
    (one block, the time average, or with GAUSS one per time node), the time-averaged
    state at the element centre ``centre (N, NVAR)``, the divergence of its velocity
    there ``divergence (N,)``, the iterations taken and a status per particle: 0
    converged, 1 not converged within ``max_iterations``, 2 inadmissible (a density or
    pressure not positive at a space-time node). A particle with status 1 or 2 keeps
    its reconstruction at t^n, unevolved (first order in time there).

    Convergence: ``max |Q^(m+1) - Q^m| <= tolerance * max |u|`` over the element's
    nodes and variables.
    """
    npoints = ORDER + 1
    nspatial = NSPATIAL
    n_local = nodes.shape[0]
    blocks = npoints if GAUSS else 1
    chunks = min(n_local, 64)
    for c in prange(chunks):
        state = np.empty((npoints, nspatial, NVAR))
        change = np.empty((npoints, nspatial, NVAR))
        fluxes = np.empty((DIM, npoints, nspatial, NVAR))
        sources = np.empty((npoints, nspatial, NVAR))
        average = np.empty((nspatial, NVAR))
        speeds = np.empty((nspatial, DIM))
        monomials = np.empty((nspatial, NVAR))
        initial = np.empty(len(POSITIVE))
        falling = np.empty(len(POSITIVE))
        rising = np.empty(len(POSITIVE))
        scratch = np.empty((nspatial, NVAR))
        q = np.empty(NVAR)
        w = np.empty(NPRIM)
        flux = np.empty(NVAR)
        normal = np.empty(DIM)
        frame = np.empty(DIM)
        for i in range(c * n_local // chunks, (c + 1) * n_local // chunks):
            for a in range(DIM):
                frame[a] = velocity[i, a]
            scale = 0.0
            for s in range(nspatial):
                for v in range(NVAR):
                    scale = max(scale, abs(nodes[i, s, v]))
                    for k in range(npoints):
                        state[k, s, v] = nodes[i, s, v]
            coefficient = dt / (2.0 * half_width[i])
            outcome = 1
            taken = 0
            for iteration in range(max_iterations):
                residual(state, frame, coefficient, dt, params, fluxes, sources, q, w, flux,
                         normal, change, iteration == 0)
                largest = 0.0
                for k in range(npoints):
                    for s in range(nspatial):
                        for v in range(NVAR):
                            value = nodes[i, s, v]
                            for p in range(npoints):
                                value += PICARD[k, p] * change[p, s, v]
                            largest = max(largest, abs(value - state[k, s, v]))
                            state[k, s, v] = value
                taken = iteration + 1
                # Written so that NaN counts as not converged.
                if not largest <= tolerance * scale:
                    continue
                outcome = 0
                break
            if outcome == 0:
                for k in range(npoints):
                    for s in range(nspatial):
                        for v in range(NVAR):
                            q[v] = state[k, s, v]
                        equation.cons2prim(q, params, w)
                        for m in range(len(POSITIVE)):
                            if not w[POSITIVE[m]] > 0.0:
                                outcome = 2
            if outcome != 0:
                for k in range(npoints):
                    for s in range(nspatial):
                        for v in range(NVAR):
                            state[k, s, v] = nodes[i, s, v]
            iterations[i] = taken
            status[i] = outcome
            for s in range(nspatial):
                for v in range(NVAR):
                    total = 0.0
                    for k in range(npoints):
                        total += WEIGHTS[k] * state[k, s, v]
                    average[s, v] = total
            # The time-averaged state at the centre and the divergence of its velocity.
            for v in range(NVAR):
                centre[i, v] = 0.0
            for s in range(nspatial):
                weight = 1.0
                for a in range(DIM):
                    weight *= CENTRE[coordinate(s, a)]
                for v in range(NVAR):
                    centre[i, v] += weight * average[s, v]
                for v in range(NVAR):
                    q[v] = average[s, v]
                equation.cons2prim(q, params, w)
                equation.velocity(q, w, params, normal)
                for a in range(DIM):
                    speeds[s, a] = normal[a]
            total = 0.0
            for s in range(nspatial):
                for a in range(DIM):
                    weight = CENTRE_DERIVATIVE[coordinate(s, a)]
                    for b in range(DIM):
                        if b != a:
                            weight *= CENTRE[coordinate(s, b)]
                    total += weight * speeds[s, a]
            divergence[i] = total / (2.0 * half_width[i])
            # The admissible range of the predicted states: the reconstruction's range at
            # t^n, widened by the predicted change at the element's nodes (at every stored
            # time node), so that a neighbourhood that changes in time as a whole (a
            # flattening crest) is not taken for an overshoot (measured on a smooth simple
            # wave, M = 2: order 0.6 with the range at t^n, 1.6 moved by the centre's
            # change, 2.0 with this).
            for m in range(len(POSITIVE)):
                falling[m] = 0.0
                rising[m] = 0.0
            for s in range(nspatial):
                for v in range(NVAR):
                    q[v] = nodes[i, s, v]
                equation.cons2prim(q, params, w)
                for m in range(len(POSITIVE)):
                    initial[m] = w[POSITIVE[m]]
                for b in range(blocks):
                    for v in range(NVAR):
                        q[v] = state[b, s, v] if GAUSS else average[s, v]
                    equation.cons2prim(q, params, w)
                    for m in range(len(POSITIVE)):
                        moved = w[POSITIVE[m]] - initial[m]
                        falling[m] = min(falling[m], moved)
                        rising[m] = max(rising[m], moved)
            for b in range(blocks):
                start = b * BLOCK
                rows[i, start + SCALE] = half_width[i]
                for v in range(NVAR):
                    rows[i, start + OWN_CONSERVED + v] = conserved[i, v]
                for v in range(NPRIM):
                    rows[i, start + OWN_PRIMITIVE + v] = primitives[i, v]
                for m in range(len(POSITIVE)):
                    rows[i, start + BOUNDS + 2 * m] = lower[i, m] + falling[m]
                    rows[i, start + BOUNDS + 2 * m + 1] = upper[i, m] + rising[m]
                first = start + COEFFICIENTS
                for s in range(nspatial):
                    for v in range(NVAR):
                        monomials[s, v] = state[b, s, v] if GAUSS else average[s, v]
                along_axes(MONOMIAL, monomials, scratch)
                for t in range(NTERMS):
                    node = 0
                    for a in range(DIM):
                        node += TERM_EXPONENTS[t, a] * STRIDE[a]
                    for v in range(NVAR):
                        rows[i, first + v * NTERMS + t] = monomials[node, v]
