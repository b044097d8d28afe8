"""Checks every plugin must pass, for the project's tests and third parties'.

Run them on your own plugins with::

    from sphfv.core.testing import check_equation, check_kernel, check_riemann_solver
    check_equation(MyEquation(MyEquation.Parameters(), dimension=2))
    check_riemann_solver(MySolver(), Euler(Euler.Parameters(), dimension=2))
    check_kernel(MyKernel(), dimension=2)

Each check raises AssertionError naming the property that failed (a Riemann solver that
refuses the equation, in its ``prepare``, raises its ConfigError). ``check_equation``:

- variable names: ``nvar`` conserved and ``nprim`` primitive names, unique, and the
  positive primitives among them;
- ``params``: a finite 1-D float64 array that every float field of ``Parameters``
  reaches (``_check_params`` gives the rule);
- conversions: ``prim2cons(cons2prim(q)) == q``;
- linearity of the flux in the normal: ``F(q).(a n) == a F(q).n``;
- wave speeds: ``smin <= smax``, and they bound the real parts of the eigenvalues of
  the flux Jacobian ``d(F.n)/dq`` by central differences;
- and ``check_riemann_solver`` with its Riemann solver (Rusanov unless given).

``check_riemann_solver``: consistency ``G(q, q, n, w) == F(q).n - q w`` (at the fluid's
``w = v.n`` and at other frame speeds), antisymmetry
``G(q_l, q_r, n, w) == -G(q_r, q_l, -n, -w)`` (what makes a pair's exchange
conservative), and a finite signal speed of at least ``max |s - w|`` over both states'
wave speeds s. ``check_kernel``: ``shape(support) == 0``, normalisation to one by
quadrature (``kernel_moment``), ``shape_derivative`` equal to central differences of
``shape``, and a non-increasing ``shape``.

The compiled functions are compiled once per process, set of functions and
compile-time constants (``compiled_namespace``), so checking a plugin again costs no
compilation; a kernel's are compiled once per dimension (``DIM`` is one of its
constants, ``Kernel.compiled_constants``).
"""

from __future__ import annotations

import math

import numpy as np

from .specialise import namespace

_COMPILED: dict = {}


def compiled_namespace(name: str, functions: dict, **bound):
    """``sphfv.core.specialise.namespace(name, functions, **bound)``, memoised on the
    function objects and the bound namespaces, so that each check compiles a plugin's
    functions once per process."""
    key = (name, tuple(functions.items()), tuple(bound.items()))
    if key not in _COMPILED:
        _COMPILED[key] = namespace(name, functions, **bound)
    return _COMPILED[key]


def perturbed_lattice(count: int, dimension: int, rng: np.random.Generator,
                      amplitude: float = 0.25, volume_spread: float = 0.2):
    """Positions (count^d, d) of a Cartesian lattice on the unit box, each moved by up to
    ``amplitude`` spacings, and volumes (count^d,) of 1/count^d scaled by factors in
    [1 - volume_spread, 1 + volume_spread]: a disordered particle set for tests."""
    axis = (np.arange(count) + 0.5) / count
    grid = np.stack(np.meshgrid(*([axis] * dimension), indexing="ij"), -1).reshape(-1, dimension)
    grid += rng.uniform(-amplitude, amplitude, grid.shape) / count
    volumes = np.full(grid.shape[0], 1.0 / grid.shape[0])
    if volume_spread > 0.0:
        volumes *= rng.uniform(1.0 - volume_spread, 1.0 + volume_spread, grid.shape[0])
    return grid, volumes


def extensive_totals(state) -> np.ndarray:
    """``sum_i V_i q_i`` per conserved variable and then ``sum_i V_i``, (nvar + 1,): what
    a conservative scheme keeps to round-off in a periodic box."""
    extensive = state.volumes[:, None] * state.conserved
    return np.concatenate([extensive.sum(axis=0), [state.volumes.sum()]])


def relative_changes(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """``(after - before) / scale`` per total of ``extensive_totals``, ``scale`` the
    larger of the total's magnitude and the largest total's: round-off is relative to
    the largest (a zero momentum total moves at the round-off of the others)."""
    scale = np.maximum(np.abs(before), np.abs(before).max())
    return (after - before) / scale


def front_position(x: np.ndarray, values: np.ndarray, behind: float, ahead: float) -> float:
    """Where ``values`` sampled at ``x (N,)`` last fall through ``(behind + ahead) / 2``
    going towards larger x (a shock running into the state ``ahead < behind``), by
    linear interpolation between the two samples either side."""
    order = np.argsort(x)
    x, values = x[order], values[order]
    middle = 0.5 * (behind + ahead)
    k = int(np.nonzero(values >= middle)[0].max())
    return float(x[k] + (x[k + 1] - x[k]) * (values[k] - middle) / (values[k] - values[k + 1]))


def _close(actual, expected, rtol, what):
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    scale = max(1.0, float(np.max(np.abs(expected))) if expected.size else 1.0)
    error = float(np.max(np.abs(actual - expected))) if expected.size else 0.0
    assert error <= rtol * scale, f"{what}: |difference| = {error:.3e} > {rtol:g} x {scale:.3g}"


def _unit_normal(rng: np.random.Generator, dimension: int) -> np.ndarray:
    normal = rng.normal(size=dimension)
    return normal / np.linalg.norm(normal)


def _states(equation, eq, params, rng, count):
    """``count`` admissible states ``(q, w)``, w recomputed from q as the core does."""
    states = []
    for w in equation.sample_primitives(rng, count):
        q, back = np.empty(equation.nvar), np.empty(equation.nprim)
        eq.prim2cons(w, params, q)
        eq.cons2prim(q, params, back)
        states.append((q, back))
    return states


def check_equation(equation, riemann=None, count: int = 20, seed: int = 0,
                   rtol: float = 1e-12, jacobian_rtol: float = 1e-6) -> None:
    """Run every check on ``equation`` (an instance), with the Rusanov flux unless
    another RiemannSolver instance is given. ``jacobian_rtol``: the slack of the
    eigenvalue bound, relative to the largest speed (and at least 1)."""
    names = equation.variables
    primitive_names = equation.primitive_variables
    assert len(names) == equation.nvar and len(set(names)) == len(names), \
        f"variables {names} must be {equation.nvar} unique names"
    assert len(set(primitive_names)) == len(primitive_names), \
        f"primitive variables {primitive_names} must be unique"
    missing = set(equation.positive_primitives) - set(primitive_names)
    assert not missing, f"positive primitives {sorted(missing)} are not primitive variables"
    params = _check_params(equation)

    eq = compiled_namespace("equation", equation.compiled_functions())
    rng = np.random.default_rng(seed)
    d, nvar, nprim = equation.dimension, equation.nvar, equation.nprim
    for q, back in _states(equation, eq, params, rng, count):
        again = np.empty(nvar)
        eq.prim2cons(back, params, again)
        _close(again, q, rtol, f"prim2cons(cons2prim(q)) == q for q = {q}")
        normal = _unit_normal(rng, d)
        flux, scaled = np.empty(nvar), np.empty(nvar)
        eq.flux(q, back, normal, params, flux)
        eq.flux(q, back, 2.5 * normal, params, scaled)
        _close(scaled, 2.5 * flux, rtol, "flux linear in the normal")
        slow, fast = eq.wave_speeds(q, back, normal, params)
        assert slow <= fast, f"wave_speeds: smin {slow} > smax {fast}"
        _check_wave_speeds_bound_the_jacobian(eq, q, normal, params, nprim, slow, fast,
                                              jacobian_rtol)
    if riemann is None:
        from ..plugins.riemann import Rusanov
        riemann = Rusanov()
    check_riemann_solver(riemann, equation, count, seed, rtol)


def _check_params(equation) -> np.ndarray:
    """``equation.params``, checked against ``Parameters``.

    The rule: every float field of ``Parameters`` must reach the compiled functions,
    which see nothing but ``params``. Changing the field by a relative 1e-3 (up, or
    down where its bounds refuse that) in the equation's own parameters must change
    ``params``; where a switch makes the field inert there (glm-mhd's
    ``cleaning = false`` turns off ``cleaning_speed`` and ``damping``), it must change
    ``params`` at the default parameters instead. ``params`` must keep its length, since
    compiled code reads fixed positions. The default ``params`` (the float fields in
    declaration order) passes by construction; an override may hold derived values
    (glm-mhd's ``(c_h / c_p)^2``), so the values themselves are not compared.
    """
    params = np.asarray(equation.params)
    assert params.dtype == np.float64 and params.ndim == 1, "params must be a 1-D float64 array"
    assert np.all(np.isfinite(params)), f"params {params} must be finite"
    model = type(equation.parameters)
    for name, field in model.model_fields.items():
        if field.annotation is not float:
            continue
        changed = _params_with_changed(equation, equation.parameters, name)
        if changed is None:
            continue
        assert changed.shape == params.shape, \
            (f"params has {params.size} values, {changed.size} once Parameters field "
             f"'{name}' changes: compiled code reads fixed positions")
        if np.array_equal(changed, params):
            defaults = model()
            base = np.asarray(type(equation)(defaults, equation.dimension).params)
            at_defaults = _params_with_changed(equation, defaults, name)
            assert at_defaults is not None and not np.array_equal(at_defaults, base), \
                (f"Parameters field '{name}' does not reach params {params.tolist()}: "
                 f"the compiled functions never see it")
    return params


def _params_with_changed(equation, parameters, name: str) -> np.ndarray | None:
    """``params`` of the equation built with float field ``name`` of ``parameters``
    changed by a relative 1e-3, or None if its bounds refuse both directions."""
    value = float(getattr(parameters, name))
    for changed in (value * (1.0 + 1e-3) + 1e-3, value * (1.0 - 1e-3) - 1e-3):
        try:
            other = type(parameters).model_validate({**parameters.model_dump(), name: changed})
            return np.asarray(type(equation)(other, equation.dimension).params)
        except ValueError:  # pydantic's ValidationError and ConfigError are ValueErrors
            continue
    return None


def _check_wave_speeds_bound_the_jacobian(eq, q, normal, params, nprim, slow, fast, rtol):
    """``slow <= min Re(lambda)`` and ``fast >= max Re(lambda)`` (to ``rtol`` of the
    largest speed) for the eigenvalues lambda of ``A = d(F.n)/dq`` at ``q``, by central
    differences of step ``eps^(1/3) max(1, |q_k|)`` (error O(step^2) ~ 1e-11).

    Exempt: one zero eigenvalue for each combination ``l.q`` that the flux does not
    transport along n at q (``l.F(q).n = 0`` and ``l A = 0``, from the left singular
    vectors of A): such a quantity does not move, so the wave speeds need not reach
    0 for it (ideal MHD's ``B.n`` and a passive ``psi`` with glm-mhd's cleaning off,
    whose seven waves are the bounds). At a state with a genuine zero eigenvalue
    (Euler's contact at rest) the exemption is harmless: 0 lies inside the bounds.
    """
    nvar = q.shape[0]
    jacobian = np.empty((nvar, nvar))
    w, above, below, flux = np.empty(nprim), np.empty(nvar), np.empty(nvar), np.empty(nvar)
    for k in range(nvar):
        step = 6e-6 * max(1.0, abs(q[k]))
        shifted = q.copy()
        shifted[k] = q[k] + step
        eq.cons2prim(shifted, params, w)
        eq.flux(shifted, w, normal, params, above)
        shifted[k] = q[k] - step
        eq.cons2prim(shifted, params, w)
        eq.flux(shifted, w, normal, params, below)
        jacobian[:, k] = (above - below) / (2.0 * step)
    eigenvalues = np.linalg.eigvals(jacobian).real
    scale = max(1.0, abs(slow), abs(fast), float(np.max(np.abs(eigenvalues))))
    eq.cons2prim(q, params, w)
    eq.flux(q, w, normal, params, flux)
    left, singular, _ = np.linalg.svd(jacobian)
    untransported = sum(1 for k in range(nvar) if singular[k] <= rtol * scale
                        and abs(left[:, k] @ flux) <= rtol * max(1.0, np.max(np.abs(flux))))
    kept = eigenvalues[np.argsort(np.abs(eigenvalues))[untransported:]]
    if kept.size == 0:
        return
    lowest, highest, slack = float(kept.min()), float(kept.max()), rtol * scale
    assert slow <= lowest + slack, \
        (f"wave_speeds: smin {slow:.9g} is above the smallest eigenvalue {lowest:.9g} of "
         f"the flux Jacobian d(F.n)/dq at q = {q}, n = {normal}")
    assert fast >= highest - slack, \
        (f"wave_speeds: smax {fast:.9g} is below the largest eigenvalue {highest:.9g} of "
         f"the flux Jacobian d(F.n)/dq at q = {q}, n = {normal}")


def check_riemann_solver(riemann, equation, count: int = 20, seed: int = 0,
                         rtol: float = 1e-12) -> None:
    """Check ``riemann`` (a RiemannSolver instance) on ``equation`` (an instance) at
    ``count`` pairs of admissible states: consistency, antisymmetry and its signal
    speed (module docstring). The solver's ``prepare(equation)`` is asked first (HLLC
    raises ConfigError for an equation without the Euler layout)."""
    riemann.prepare(equation)
    params = np.asarray(equation.params)
    eq = compiled_namespace("equation", equation.compiled_functions())
    solver = compiled_namespace("riemann", riemann.compiled_functions(), equation=eq,
                                **riemann.compiled_constants(equation.dimension))
    rng = np.random.default_rng(seed)
    d, nvar, nprim = equation.dimension, equation.nvar, equation.nprim
    size = max(nvar, nprim, d)
    name = riemann.name

    def flux(q_minus, w_minus, q_plus, w_plus, normal, frame):
        out = np.empty(nvar)
        # NaN scratch: a solver that reads its scratch before writing it shows up.
        speed = solver.numerical_flux(q_minus, w_minus, q_plus, w_plus, normal, frame,
                                      params, np.full(size, np.nan), np.full(size, np.nan),
                                      out)
        return out, speed

    states = _states(equation, eq, params, rng, 2 * count)
    velocity, physical = np.empty(size), np.empty(nvar)
    for k in range(count):
        (q_l, w_l), (q_r, w_r) = states[2 * k], states[2 * k + 1]
        normal = _unit_normal(rng, d)
        eq.velocity(q_l, w_l, params, velocity)
        eq.flux(q_l, w_l, normal, params, physical)
        slow_l, fast_l = eq.wave_speeds(q_l, w_l, normal, params)
        slow_r, fast_r = eq.wave_speeds(q_r, w_r, normal, params)
        fluid = float(velocity[:d] @ normal)
        # The fluid's speed, another one, and frames beyond either end of the fan.
        frames = (fluid, 0.3 * fluid - 0.7, min(slow_l, slow_r) - 0.5,
                  max(fast_l, fast_r) + 0.5)
        for frame in frames:
            g, _ = flux(q_l, w_l, q_l.copy(), w_l.copy(), normal, frame)
            _close(g, physical - q_l * frame, rtol,
                   f"consistency {name}(q, q, n, w) == F(q).n - q w at w = {frame:.6g}")
            g_lr, speed = flux(q_l, w_l, q_r, w_r, normal, frame)
            g_rl, _ = flux(q_r, w_r, q_l, w_l, -normal, -frame)
            _close(g_lr, -g_rl, rtol,
                   f"antisymmetry {name}(ql, qr, n, w) == -G(qr, ql, -n, -w) at w = {frame:.6g}")
            bound = max(abs(s - frame) for s in (slow_l, fast_l, slow_r, fast_r))
            assert math.isfinite(speed) and speed >= bound - rtol * max(1.0, bound), \
                (f"signal speed of {name}: {speed:.9g} below max |s - w| = {bound:.9g} over "
                 f"both states' wave speeds at w = {frame:.6g}")


# The surface of the unit sphere in d dimensions (the two end points in 1D).
_SURFACE = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}


def _compiled_kernel(kernel, dimension: int):
    """``shape`` and ``shape_derivative`` of ``kernel`` compiled with its constants for
    ``dimension`` (``Kernel.compiled_constants``), vectorised over arrays of q."""
    functions = compiled_namespace("kernel", kernel.compiled_functions(),
                                   **kernel.compiled_constants(dimension))
    return (np.vectorize(functions.shape, otypes=[float]),
            np.vectorize(functions.shape_derivative, otypes=[float]))


def kernel_moment(kernel, dimension: int, power: int = 0) -> float:
    """``int (r / h)^power W(r, h) dV`` over R^d (dimensionless: the same for every h),
    ``kappa_d S_d int_0^support f_d(q) q^(d-1+power) dq`` with ``S_d`` the unit sphere's
    surface (2, 2 pi, 4 pi; the two end points in 1D), by Gauss-Legendre quadrature with
    8 nodes on each of 512 panels of [0, support] (exact for polynomial pieces of degree
    up to 15 that break on panel edges). Power 0 gives 1 for a normalised kernel, power
    2 gives ``d (sigma_W / h)^2``, the kernel's squared width as Dehnen & Aly (2012)
    compare kernels."""
    shape = _compiled_kernel(kernel, dimension)[0]
    nodes, weights = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(0.0, float(kernel.support), 513)
    half = 0.5 * np.diff(edges)[:, None]
    points = (0.5 * (edges[:-1] + edges[1:]))[:, None] + half * nodes
    integral = float(np.sum(half * weights * shape(points) * points ** (dimension - 1 + power)))
    return kernel.normalisation(dimension) * _SURFACE[dimension] * integral


def check_kernel(kernel, dimension: int, rtol: float = 1e-6) -> None:
    """Check ``kernel`` (a Kernel instance) in ``dimension`` dimensions, with
    ``f = shape`` of ``q = r / h`` compiled with the kernel's constants for that
    dimension (``Kernel.compiled_constants``): ``f(support) == 0`` (to 1e-12 of its
    largest value); ``kernel_moment(kernel, dimension) == 1`` to ``rtol``, the
    normalisation by quadrature; ``shape_derivative`` equal to the central difference
    of ``f`` (step 1e-6 support) to ``rtol max(1, max |f'|)`` at 200 points spread over
    (0, support); and ``f`` not increasing on 4001 points of [0, support] (``|grad W|``
    in the pair loop is ``-kappa_d f' / h^(d+1)``, which must not be negative)."""
    assert dimension in kernel.dimensions, \
        f"kernel '{kernel.name}' does not declare dimension {dimension}"
    shape, derivative = _compiled_kernel(kernel, dimension)
    support = float(kernel.support)
    grid = np.linspace(0.0, support, 4001)
    values = shape(grid)
    peak = float(np.max(np.abs(values)))
    end = float(shape(support))
    assert abs(end) <= 1e-12 * peak, \
        f"kernel '{kernel.name}': shape(support = {support:g}) = {end:.3e}, not 0"

    total = kernel_moment(kernel, dimension)
    assert abs(total - 1.0) <= rtol, \
        (f"kernel '{kernel.name}': kappa_{dimension} = {kernel.normalisation(dimension):.9g} "
         f"normalises it to {total:.9f} in {dimension}D, not 1")

    step = 1e-6 * support
    # Points of (0, support) by the golden-ratio sequence: none on a round breakpoint.
    samples = support * (0.01 + 0.98 * ((np.arange(1, 201) * 0.6180339887498949) % 1.0))
    expected = (shape(samples + step) - shape(samples - step)) / (2.0 * step)
    actual = derivative(samples)
    scale = max(1.0, float(np.max(np.abs(expected))))
    worst = int(np.argmax(np.abs(actual - expected)))
    assert abs(actual[worst] - expected[worst]) <= rtol * scale, \
        (f"kernel '{kernel.name}': shape_derivative({samples[worst]:.6g}) = "
         f"{actual[worst]:.9g}, central difference of shape {expected[worst]:.9g}")

    rises = np.nonzero(np.diff(values) > 1e-14 * peak)[0]
    assert rises.size == 0, \
        (f"kernel '{kernel.name}': shape increases from {values[rises[0]]:.9g} at "
         f"q = {grid[rises[0]]:.6g} to {values[rises[0] + 1]:.9g} at "
         f"q = {grid[rises[0] + 1]:.6g}; it must not increase")
