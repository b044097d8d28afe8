"""Exact Riemann solver for the 1D Euler equations of an ideal gas.

Reference: E. F. Toro, *Riemann Solvers and Numerical Methods for Fluid
Dynamics*, 3rd ed., Springer 2009, chapter 4; equation numbers below are the
book's.

The Riemann problem is ``U_t + F(U)_x = 0`` with ``U = (rho, rho u, E)``,
``F = (rho u, rho u^2 + p, u (E + p))``, ``E = p / (gamma - 1) + rho u^2 / 2``
and piecewise constant data ``W_L = (rho_L, u_L, p_L)`` for ``x < x0``,
``W_R`` for ``x > x0``.  Its solution is self-similar in ``xi = (x - x0) / t``:
a left and a right nonlinear wave (shock or rarefaction) enclose the star
region, split by a contact ``xi = u*`` across which only the density jumps.

Star pressure (4.5)-(4.8): ``p*`` is the root of

    f(p) = f_L(p) + f_R(p) + (u_R - u_L) = 0,

    f_K(p) = (p - p_K) sqrt(A_K / (p + B_K))                     if p > p_K (shock),
    f_K(p) = 2 a_K / (gamma - 1) [(p / p_K)^((gamma-1)/(2 gamma)) - 1]  if p <= p_K (rarefaction),

    A_K = 2 / ((gamma + 1) rho_K),   B_K = (gamma - 1) / (gamma + 1) p_K,

with ``a_K = sqrt(gamma p_K / rho_K)``; then (4.9)
``u* = (u_L + u_R) / 2 + (f_R(p*) - f_L(p*)) / 2``.  ``f`` is monotone and
concave (4.37 gives ``f_K'``), so Newton's method (4.44) converges from a
starting guess chosen as in section 4.3.2: the PVRS estimate (4.47) when the
pressure ratio is small and it lies between ``p_L`` and ``p_R``, otherwise the
two-rarefaction (4.46) or two-shock (4.48) estimate.  A star region exists
only if the pressure positivity condition (4.40)

    2 (a_L + a_R) / (gamma - 1) > u_R - u_L

holds; otherwise the data generate vacuum and a ``ValueError`` is raised.

Sampling (section 4.5).  Left shock: ``rho*_L`` from (4.50) and speed
``S_L = u_L - a_L sqrt((gamma+1)/(2 gamma) p*/p_L + (gamma-1)/(2 gamma))``
(4.52).  Left rarefaction: ``rho*_L = rho_L (p*/p_L)^(1/gamma)`` (4.53), head
``u_L - a_L`` and tail ``u* - a*_L`` (4.54)-(4.55), fan state (4.56).  The
right waves (4.57)-(4.63) follow by the reflection ``x -> -x``, ``u -> -u``,
which is how they are computed here.
"""

import math

import numpy as np

_NEWTON_RTOL = 1e-12
_NEWTON_MAXITER = 200
# Toro's switch (section 4.3.2): trust PVRS only for mild pressure ratios.
_PVRS_MAX_PRESSURE_RATIO = 2.0


def _check_state(state, name):
    rho, u, p = (float(v) for v in state)
    if not (rho > 0.0 and p > 0.0 and math.isfinite(u)):
        raise ValueError(f"{name} state needs rho > 0, p > 0 and finite u, got {state!r}")
    return rho, u, p


def _pressure_function(p, rho_k, p_k, a_k, gamma):
    """Return ``f_K(p)`` (4.6)-(4.7) and its derivative (4.37)."""
    if p > p_k:
        a_coef = 2.0 / ((gamma + 1.0) * rho_k)
        b_coef = (gamma - 1.0) / (gamma + 1.0) * p_k
        root = math.sqrt(a_coef / (p + b_coef))
        return (p - p_k) * root, root * (1.0 - 0.5 * (p - p_k) / (b_coef + p))
    ratio = p / p_k
    exponent = (gamma - 1.0) / (2.0 * gamma)
    f = 2.0 * a_k / (gamma - 1.0) * (ratio**exponent - 1.0)
    return f, ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * a_k)


def _initial_guess(left, right, a_l, a_r, gamma):
    rho_l, u_l, p_l = left
    rho_r, u_r, p_r = right
    du = u_r - u_l
    p_pv = max(0.5 * (p_l + p_r) - 0.125 * du * (rho_l + rho_r) * (a_l + a_r), 0.0)
    p_min, p_max = min(p_l, p_r), max(p_l, p_r)
    if p_max / p_min <= _PVRS_MAX_PRESSURE_RATIO and p_min <= p_pv <= p_max:
        return p_pv
    if p_pv < p_min:
        z = (gamma - 1.0) / (2.0 * gamma)
        # Positive because the vacuum check has passed.
        numerator = a_l + a_r - 0.5 * (gamma - 1.0) * du
        return (numerator / (a_l / p_l**z + a_r / p_r**z)) ** (1.0 / z)
    g_l = math.sqrt(2.0 / ((gamma + 1.0) * rho_l) / (p_pv + (gamma - 1.0) / (gamma + 1.0) * p_l))
    g_r = math.sqrt(2.0 / ((gamma + 1.0) * rho_r) / (p_pv + (gamma - 1.0) / (gamma + 1.0) * p_r))
    p_ts = (g_l * p_l + g_r * p_r - du) / (g_l + g_r)
    # The bracketed Newton iteration accepts any positive start.
    return p_ts if p_ts > 0.0 else p_pv


def star_state(left, right, gamma):
    """Pressure and velocity in the star region.

    Parameters
    ----------
    left, right : tuple of 3 floats
        Primitive states ``(rho, u, p)``: density, velocity, pressure in any
        consistent units.
    gamma : float
        Ratio of specific heats, > 1.

    Returns
    -------
    (p_star, u_star) : tuple of floats
        Star pressure (units of ``p``) and contact velocity (units of ``u``).

    Raises
    ------
    ValueError
        If a state is not physical or the data generate vacuum (4.40).
    """
    if not gamma > 1.0:
        raise ValueError(f"gamma must exceed 1, got {gamma!r}")
    left = _check_state(left, "left")
    right = _check_state(right, "right")
    rho_l, u_l, p_l = left
    rho_r, u_r, p_r = right
    a_l = math.sqrt(gamma * p_l / rho_l)
    a_r = math.sqrt(gamma * p_r / rho_r)
    du = u_r - u_l
    du_crit = 2.0 * (a_l + a_r) / (gamma - 1.0)
    if du >= du_crit:
        raise ValueError(
            "initial data generate vacuum: pressure positivity condition "
            f"2 (a_L + a_R) / (gamma - 1) = {du_crit:.6g} > u_R - u_L = {du:.6g} "
            "is violated (Toro eq. 4.40), so no star region exists"
        )

    # f is increasing with f(0) < 0 (no vacuum), so [lo, hi] brackets p*; a
    # Newton step can only leave it after an overshoot (f > 0, hi finite),
    # and then bisection takes over.
    lo, hi = 0.0, math.inf
    p = _initial_guess(left, right, a_l, a_r, gamma)
    for _ in range(_NEWTON_MAXITER):
        f_l, df_l = _pressure_function(p, rho_l, p_l, a_l, gamma)
        f_r, df_r = _pressure_function(p, rho_r, p_r, a_r, gamma)
        f = f_l + f_r + du
        if f == 0.0:
            break
        if f < 0.0:
            lo = p
        else:
            hi = p
        p_new = p - f / (df_l + df_r)
        if not lo < p_new < hi:
            p_new = 0.5 * (lo + hi)
        converged = abs(p_new - p) <= _NEWTON_RTOL * 0.5 * (p_new + p)
        p = p_new
        if converged:
            break
    else:
        raise RuntimeError(f"Newton iteration for p* did not converge for {left}, {right}")

    f_l, _ = _pressure_function(p, rho_l, p_l, a_l, gamma)
    f_r, _ = _pressure_function(p, rho_r, p_r, a_r, gamma)
    return p, 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l)


def _sample_left(xi, state, p_star, u_star, gamma):
    """Solution left of the contact at similarity coordinates ``xi`` (shape (m,))."""
    rho_k, u_k, p_k = state
    a_k = math.sqrt(gamma * p_k / rho_k)
    ratio = p_star / p_k
    rho = np.empty_like(xi)
    u = np.empty_like(xi)
    p = np.empty_like(xi)
    if p_star > p_k:
        g = (gamma - 1.0) / (gamma + 1.0)
        rho_star = rho_k * (ratio + g) / (g * ratio + 1.0)
        speed = u_k - a_k * math.sqrt((gamma + 1.0) / (2.0 * gamma) * ratio + (gamma - 1.0) / (2.0 * gamma))
        ahead = xi <= speed
        rho[ahead], u[ahead], p[ahead] = rho_k, u_k, p_k
        rho[~ahead], u[~ahead], p[~ahead] = rho_star, u_star, p_star
        return rho, u, p
    head = u_k - a_k
    tail = u_star - a_k * ratio ** ((gamma - 1.0) / (2.0 * gamma))
    ahead = xi <= head
    behind = xi >= tail
    fan = ~(ahead | behind)
    rho[ahead], u[ahead], p[ahead] = rho_k, u_k, p_k
    rho[behind], u[behind], p[behind] = rho_k * ratio ** (1.0 / gamma), u_star, p_star
    base = 2.0 / (gamma + 1.0) + (gamma - 1.0) / ((gamma + 1.0) * a_k) * (u_k - xi[fan])
    rho[fan] = rho_k * base ** (2.0 / (gamma - 1.0))
    u[fan] = 2.0 / (gamma + 1.0) * (a_k + 0.5 * (gamma - 1.0) * u_k + xi[fan])
    p[fan] = p_k * base ** (2.0 * gamma / (gamma - 1.0))
    return rho, u, p


def sample(x, t, left, right, gamma, x0=0.0):
    """Exact solution of the Riemann problem at positions ``x`` and time ``t``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Positions (length units).
    t : float
        Time >= 0 (time units consistent with ``x`` and ``u``).  At ``t == 0``
        the initial data are returned, with ``x <= x0`` taking the left state.
    left, right : tuple of 3 floats
        Primitive states ``(rho, u, p)`` left and right of ``x0``.
    gamma : float
        Ratio of specific heats, > 1.
    x0 : float
        Position of the initial discontinuity.

    Returns
    -------
    (rho, u, p) : tuple of ndarray, each of shape (n,) (the shape of ``x``)
    """
    x = np.asarray(x, dtype=float)
    if not t >= 0.0:
        raise ValueError(f"t must be >= 0, got {t!r}")
    p_star, u_star = star_state(left, right, gamma)
    left = _check_state(left, "left")
    right = _check_state(right, "right")
    if t == 0.0:
        on_left = x <= x0
        return tuple(np.where(on_left, wl, wr) for wl, wr in zip(left, right))

    xi = ((x - x0) / t).ravel()
    rho = np.empty_like(xi)
    u = np.empty_like(xi)
    p = np.empty_like(xi)
    on_left = xi <= u_star
    rho[on_left], u[on_left], p[on_left] = _sample_left(xi[on_left], left, p_star, u_star, gamma)
    mirrored = (right[0], -right[1], right[2])
    rho_r, u_r, p_r = _sample_left(-xi[~on_left], mirrored, p_star, -u_star, gamma)
    rho[~on_left], u[~on_left], p[~on_left] = rho_r, -u_r, p_r
    return rho.reshape(x.shape), u.reshape(x.shape), p.reshape(x.shape)


def _behind_shock(rho, p, p_new, gamma):
    """Density behind a shock into ``(rho, p)`` that raises the pressure to ``p_new``
    (Rankine-Hugoniot, Toro 4.50)."""
    ratio = (gamma - 1.0) / (gamma + 1.0)
    return rho * (p_new / p + ratio) / (ratio * p_new / p + 1.0)


def wall_reflection(x, t, left, right, gamma, x0, wall):
    """The Riemann problem at ``x0`` whose right wave is a shock, with a wall at rest at
    ``wall > x0`` that the shock reflects from: ``(rho, u, p)`` at ``x`` and time ``t``,
    and the reflected shock's position (None before the shock reaches the wall).

    The reflection is the Riemann problem of the post-shock state ``(rho2, u*, p*)``
    against its mirror image ``(rho2, -u*, p*)`` at the wall: two shocks and the gas
    between them at rest, ``(rho3, 0, p3)``; the reflected shock's speed is
    ``S = -rho2 u* / (rho3 - rho2)`` (mass across it). Valid until the reflected shock
    meets the contact (ValueError after) and while the left waves reach no boundary
    (the caller's to check)."""
    left = _check_state(left, "left")
    right = _check_state(right, "right")
    p_star, u_star = star_state(left, right, gamma)
    if not p_star > right[2] or right[1] != 0.0:
        raise ValueError("wall_reflection needs a right shock into gas at rest")
    rho2 = _behind_shock(right[0], right[2], p_star, gamma)
    hit = (wall - x0) / (u_star * rho2 / (rho2 - right[0]))
    rho, u, p = sample(x, t, left, right, gamma, x0)
    if t <= hit:
        return rho, u, p, None
    p3, _ = star_state((rho2, u_star, p_star), (rho2, -u_star, p_star), gamma)
    rho3 = _behind_shock(rho2, p_star, p3, gamma)
    position = wall - rho2 * u_star / (rho3 - rho2) * (t - hit)
    if position <= x0 + u_star * t:
        raise ValueError(f"at t = {t:g} the reflected shock has met the contact")
    behind = np.asarray(x) >= position
    return (np.where(behind, rho3, rho), np.where(behind, 0.0, u),
            np.where(behind, p3, p), position)
