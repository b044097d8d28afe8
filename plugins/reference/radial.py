"""Radially symmetric Euler equations: reference solutions for 2D/3D blast waves.

Equations (E. F. Toro, *Riemann Solvers and Numerical Methods for Fluid
Dynamics*, 3rd ed., 2009: the Euler equations with geometric source terms of
chapter 1, used for the multidimensional explosion tests of chapter 17):

    U_t + F(U)_r = S(U),    S(U) = -(alpha / r) (rho u, rho u^2, u (E + p)),

with ``U = (rho, rho u, E)``, ``F = (rho u, rho u^2 + p, u (E + p))``,
``E = p / (gamma - 1) + rho u^2 / 2``; ``alpha = 1`` for cylindrical and
``alpha = 2`` for spherical symmetry (``alpha = 0`` is planar flow).
Multiplying by ``r^alpha`` gives the equivalent volume form

    (r^a rho)_t + (r^a rho u)_r = 0,
    (r^a rho u)_t + (r^a (rho u^2 + p))_r = alpha r^(a-1) p,
    (r^a E)_t + (r^a u (E + p))_r = 0,

which is what is discretised: cell ``i`` is ``[r_{i-1/2}, r_{i+1/2}]`` with
face areas ``A = r^alpha`` and volume ``V_i = integral of r^alpha dr``, so
mass and total energy change only through the faces and are conserved to
round-off (``2 pi`` or ``4 pi`` times ``sum V_i rho_i``).  The momentum
source integrates exactly to ``p_s (A_{i+1/2} - A_{i-1/2})`` for a cell
pressure ``p_s``; writing the momentum update as

    V_i d(rho u)_i/dt = -[A_{i+1/2} (F_{i+1/2} - p_s) - A_{i-1/2} (F_{i-1/2} - p_s)]

makes the pressure force vanish exactly, in floating point, for a uniform
state at rest, whose faces all carry the momentum flux ``p_s``.

Scheme: MUSCL-Hancock (Toro chapter 14) on primitive variables ``(rho, u, p)``
with van Leer's limiter.  The half-step predictor evolves the boundary
extrapolated values with the quasi-linear primitive equations including the
geometric source ``-(alpha u / r)(rho, 0, gamma p)``, where ``alpha / r`` is
replaced by its cell average ``(A_{i+1/2} - A_{i-1/2}) / V_i`` (``3 / dr``
rather than ``4 / dr`` in the first spherical cell); a cell whose predicted
values lose positivity falls back to first order.  Face fluxes are HLLC
(Toro chapter 10) with Davis wave speed estimates, written so that equal
states at rest give exactly ``(0, p, 0)``.  ``p_s`` is the mean of the two
predicted face pressures (the half-time cell pressure, as the fluxes).
Boundaries: a reflective wall at ``r = 0`` (no mass or energy flux) and a
transmissive outflow at ``r = R``, or (``closed_tube_solution``: planar flow between
two walls) a reflective wall there too.

Time step ``dt = CFL min_i h_i / (|u_i| + c_i)`` with ``CFL = 0.8`` and the
width ``h_i = 2 V_i / (A_{i-1/2} + A_{i+1/2})`` of the usual unstructured
finite-volume bound: ``h_i = dr`` except near the axis, where for
``alpha = 2`` the first cell (``h_0 = 2 dr / 3``) sees far more flux per
volume than ``dr`` suggests, and a ``dr``-based step at CFL 0.8 lets
round-off perturbations grow to O(0.1) once a wave focuses on the origin.
The last step is clipped to land on ``t``.
"""

import math

import numpy as np
from numba import njit

_CFL = 0.8


@njit(cache=True)
def _van_leer(d_minus, d_plus):
    if d_minus * d_plus <= 0.0:
        return 0.0
    return 2.0 * d_minus * d_plus / (d_minus + d_plus)


@njit(cache=True)
def _physical_flux(rho, u, p, gamma):
    energy = p / (gamma - 1.0) + 0.5 * rho * u * u
    return rho * u, rho * u * u + p, u * (energy + p)


@njit(cache=True)
def _hllc(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma):
    a_l = math.sqrt(gamma * p_l / rho_l)
    a_r = math.sqrt(gamma * p_r / rho_r)
    s_l = min(u_l - a_l, u_r - a_r)
    s_r = max(u_l + a_l, u_r + a_r)
    if s_l >= 0.0:
        return _physical_flux(rho_l, u_l, p_l, gamma)
    if s_r <= 0.0:
        return _physical_flux(rho_r, u_r, p_r, gamma)
    m_l = rho_l * (s_l - u_l)
    m_r = rho_r * (s_r - u_r)
    s_star = (p_r - p_l + m_l * u_l - m_r * u_r) / (m_l - m_r)
    # F* = F_K + S_K (U*_K - U_K) with U*_K - U_K factored as
    # q (rho_K, rho_K S_K, E_K + p_K + m_K S*), q = (S* - u_K) / (S_K - S*):
    # q is exactly zero when S* = u_K, which keeps rest states exact.
    if s_star >= 0.0:
        rho, u, p, s, m = rho_l, u_l, p_l, s_l, m_l
    else:
        rho, u, p, s, m = rho_r, u_r, p_r, s_r, m_r
    f0, f1, f2 = _physical_flux(rho, u, p, gamma)
    energy = p / (gamma - 1.0) + 0.5 * rho * u * u
    sq = s * (s_star - u) / (s - s_star)
    return f0 + sq * rho, f1 + sq * rho * s, f2 + sq * (energy + p + m * s_star)


@njit(cache=True)
def _evolve(rho, mom, ene, area, volume, width, dr, t_end, gamma, cfl, outer_wall):
    """Advance cell averages ``rho, mom, ene`` (shape (n,)) in place to ``t_end``.

    ``area`` (shape (n+1,)) holds ``r^alpha`` at the faces, ``volume``
    (shape (n,)) the cell volumes per unit solid angle and ``width``
    (shape (n,)) the lengths that bound the time step; ``outer_wall``: a reflective
    wall at ``r = R`` instead of the transmissive boundary.
    """
    n = rho.size
    w = np.empty((3, n))
    w_lo = np.empty((3, n))
    w_hi = np.empty((3, n))
    p_src = np.empty(n)
    flux = np.empty((3, n + 1))
    slope = np.empty(3)
    t = 0.0
    last = t_end <= 0.0
    while not last:
        dt = math.inf
        for i in range(n):
            u = mom[i] / rho[i]
            p = (gamma - 1.0) * (ene[i] - 0.5 * mom[i] * u)
            if not (rho[i] > 0.0 and p > 0.0):
                raise ValueError("radial solver lost positivity: rho or p <= 0")
            w[0, i], w[1, i], w[2, i] = rho[i], u, p
            speed = abs(u) + math.sqrt(gamma * p / rho[i])
            dt = min(dt, cfl * width[i] / speed)
        if t + dt >= t_end:
            dt = t_end - t
            last = True

        half = 0.5 * dt / dr
        for i in range(n):
            for k in range(3):
                if i > 0:
                    below = w[k, i - 1]
                else:
                    # Mirror image across the axis: velocity changes sign.
                    below = -w[k, 0] if k == 1 else w[k, 0]
                if i < n - 1:
                    above = w[k, i + 1]
                else:
                    above = -w[k, i] if (k == 1 and outer_wall) else w[k, i]
                slope[k] = _van_leer(w[k, i] - below, above - w[k, i])
            rho_i, u_i, p_i = w[0, i], w[1, i], w[2, i]
            d_rho, d_u, d_p = slope[0], slope[1], slope[2]
            geo = 0.5 * dt * u_i * (area[i + 1] - area[i]) / volume[i]
            c_rho = -half * (u_i * d_rho + rho_i * d_u) - geo * rho_i
            c_u = -half * (u_i * d_u + d_p / rho_i)
            c_p = -half * (gamma * p_i * d_u + u_i * d_p) - geo * gamma * p_i
            lo_rho, hi_rho = rho_i - 0.5 * d_rho + c_rho, rho_i + 0.5 * d_rho + c_rho
            lo_p, hi_p = p_i - 0.5 * d_p + c_p, p_i + 0.5 * d_p + c_p
            if min(lo_rho, hi_rho) > 0.0 and min(lo_p, hi_p) > 0.0:
                w_lo[0, i], w_hi[0, i] = lo_rho, hi_rho
                w_lo[1, i], w_hi[1, i] = u_i - 0.5 * d_u + c_u, u_i + 0.5 * d_u + c_u
                w_lo[2, i], w_hi[2, i] = lo_p, hi_p
            else:
                for k in range(3):
                    w_lo[k, i] = w[k, i]
                    w_hi[k, i] = w[k, i]
            p_src[i] = 0.5 * (w_lo[2, i] + w_hi[2, i])

        _, f_wall, _ = _hllc(
            w_lo[0, 0], -w_lo[1, 0], w_lo[2, 0], w_lo[0, 0], w_lo[1, 0], w_lo[2, 0], gamma
        )
        flux[0, 0], flux[1, 0], flux[2, 0] = 0.0, f_wall, 0.0
        for j in range(1, n):
            f0, f1, f2 = _hllc(
                w_hi[0, j - 1], w_hi[1, j - 1], w_hi[2, j - 1],
                w_lo[0, j], w_lo[1, j], w_lo[2, j], gamma,
            )
            flux[0, j], flux[1, j], flux[2, j] = f0, f1, f2
        if outer_wall:
            _, f_wall, _ = _hllc(w_hi[0, n - 1], w_hi[1, n - 1], w_hi[2, n - 1],
                                 w_hi[0, n - 1], -w_hi[1, n - 1], w_hi[2, n - 1], gamma)
            flux[0, n], flux[1, n], flux[2, n] = 0.0, f_wall, 0.0
        else:
            f0, f1, f2 = _physical_flux(w_hi[0, n - 1], w_hi[1, n - 1], w_hi[2, n - 1], gamma)
            flux[0, n], flux[1, n], flux[2, n] = f0, f1, f2

        for i in range(n):
            lam = dt / volume[i]
            a_lo, a_hi = area[i], area[i + 1]
            rho[i] -= lam * (a_hi * flux[0, i + 1] - a_lo * flux[0, i])
            mom[i] -= lam * (a_hi * (flux[1, i + 1] - p_src[i]) - a_lo * (flux[1, i] - p_src[i]))
            ene[i] -= lam * (a_hi * flux[2, i + 1] - a_lo * flux[2, i])
        t += dt


def _check_state(state, name):
    rho, u, p = (float(v) for v in state)
    if not (rho > 0.0 and p > 0.0 and math.isfinite(u)):
        raise ValueError(f"{name} state needs rho > 0, p > 0 and finite u, got {state!r}")
    return rho, u, p


def radial_solution(inner, outer, r0, t, gamma, radius, cells=4000, alpha=1):
    """Solve the radially symmetric Riemann problem on ``[0, radius]`` up to ``t``.

    Parameters
    ----------
    inner, outer : tuple of 3 floats
        Primitive states ``(rho, u, p)`` for ``r <= r0`` and ``r > r0`` (a cell
        takes the state of its centre); ``u`` is the radial velocity.
    r0 : float
        Radius of the initial discontinuity, ``0 < r0 < radius`` (length units).
    t : float
        Final time >= 0 (time units consistent with lengths and ``u``).
    gamma : float
        Ratio of specific heats, > 1.
    radius : float
        Outer radius ``R`` of the grid; waves reaching it leave through a
        transmissive boundary.
    cells : int
        Number of uniform cells.
    alpha : {0, 1, 2}
        Planar, cylindrical or spherical symmetry.

    Returns
    -------
    (r, rho, u, p) : tuple of ndarray, each of shape (cells,)
        Cell centres and the cell-averaged density, radial velocity and
        pressure at time ``t``.
    """
    if alpha not in (0, 1, 2):
        raise ValueError(f"alpha must be 0, 1 or 2, got {alpha!r}")
    if not gamma > 1.0:
        raise ValueError(f"gamma must exceed 1, got {gamma!r}")
    if not 0.0 < r0 < radius:
        raise ValueError(f"need 0 < r0 < radius, got r0={r0!r}, radius={radius!r}")
    if not t >= 0.0:
        raise ValueError(f"t must be >= 0, got {t!r}")
    if int(cells) != cells or cells < 2:
        raise ValueError(f"cells must be an integer >= 2, got {cells!r}")
    inner = _check_state(inner, "inner")
    outer = _check_state(outer, "outer")
    cells = int(cells)
    dr = radius / cells
    faces = dr * np.arange(cells + 1)
    r = 0.5 * (faces[:-1] + faces[1:])
    area = faces**alpha
    # (r_+^(a+1) - r_-^(a+1)) / (a+1) expanded to avoid cancellation at large r.
    lo, hi = faces[:-1], faces[1:]
    volume = dr * sum(hi**k * lo ** (alpha - k) for k in range(alpha + 1)) / (alpha + 1)

    in_core = r <= r0
    rho = np.where(in_core, inner[0], outer[0])
    u = np.where(in_core, inner[1], outer[1])
    p = np.where(in_core, inner[2], outer[2])
    mom = rho * u
    ene = p / (gamma - 1.0) + 0.5 * rho * u * u
    width = 2.0 * volume / (area[:-1] + area[1:])
    _evolve(rho, mom, ene, area, volume, width, dr, float(t), float(gamma), _CFL, False)
    return (r, *_primitive(rho, mom, ene, gamma, "radial solver"))


def _primitive(rho, mom, ene, gamma, solver):
    """``(rho, u, p)`` from the cell averages; ValueError naming ``solver`` if a density
    or pressure is not positive."""
    u = mom / rho
    p = (gamma - 1.0) * (ene - 0.5 * mom * u)
    if not (np.all(rho > 0.0) and np.all(p > 0.0)):
        raise ValueError(f"{solver} lost positivity: rho or p <= 0")
    return rho, u, p


def closed_tube_solution(states, edges, t, gamma, length=1.0, cells=8000):
    """Planar flow in ``[0, length]`` between two reflective walls (the scheme above
    with ``alpha = 0`` and a wall at both ends), from piecewise constant data: the
    primitive ``states[k] = (rho, u, p)`` between ``edges[k-1]`` and ``edges[k]``
    (``len(states) = len(edges) + 1``, edges increasing inside the tube). Returns
    ``(x, rho, u, p)`` at the ``cells`` cell centres at time ``t``."""
    edges = [float(e) for e in edges]
    if len(states) != len(edges) + 1 or edges != sorted(edges) or not (
            edges and 0.0 < edges[0] and edges[-1] < length):
        raise ValueError("need len(states) = len(edges) + 1 and increasing edges inside "
                         "the tube")
    if not gamma > 1.0 or not t >= 0.0 or int(cells) != cells or cells < 2:
        raise ValueError("need gamma > 1, t >= 0 and an integer cells >= 2")
    states = [_check_state(state, f"states[{k}]") for k, state in enumerate(states)]
    cells = int(cells)
    dr = length / cells
    x = dr * (np.arange(cells) + 0.5)
    region = np.searchsorted(np.asarray(edges), x)
    rho, u, p = (np.array([states[k][m] for k in region]) for m in range(3))
    mom = rho * u
    ene = p / (gamma - 1.0) + 0.5 * rho * u * u
    ones = np.ones(cells + 1)
    _evolve(rho, mom, ene, ones, np.full(cells, dr), np.full(cells, dr), dr, float(t),
            float(gamma), _CFL, True)
    return (x, *_primitive(rho, mom, ene, gamma, "closed tube solver"))
