"""Sod in a closed tube (walls at x = 0 and 1) past the shock's reflection, against the
exact solution with the reflected shock (plugins/reference, ``wall_reflection``).

    python tests/benchmarks/closed_tube.py                 # dx = 1/200, 1/400, t = 0.38
    python tests/benchmarks/closed_tube.py --dx 0.005 --plot closed_tube.png

For first order + RK3 and MLS-WENO M = 2 + ADER, each in the consistent and the
conservative form of the kernel geometry, one row per run: the reflected shock's
position (where the pressure, right of the rarefaction, crosses the mean of the
pressures on the shock's two sides, interpolated between particles) and its offset
from the exact one in units of dx; the mean density and pressure between the shock
and the wall (5 dx away from both) relative to the exact state behind the reflected
shock; the largest |u| there; L1 of the density over the tube against the exact
solution (mean over particles, |rho - rho_exact|); and the relative changes of the
total mass and energy. ``--plot`` draws density and pressure against x with the exact
solution.
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

GAMMA = 1.4
LEFT, RIGHT = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)
RUNS = {
    "first order + RK3": {"integrator": {"name": "rk3", "cfl": 0.4}},
    "MLS-WENO M=2 + ADER": {"reconstruction": {"name": "mls-weno", "order": 2},
                            "integrator": {"name": "ader", "cfl": 0.4}},
}


def run(name: str, form: str, dx: float, t_end: float):
    from sphfv import Simulation

    with tempfile.TemporaryDirectory() as output:
        raw = {"case": {"name": "sod", "dx": dx}, "domain": {"boundary": "wall"},
               "scheme": {"name": "vila", "form": form},
               **{key: dict(value) for key, value in RUNS[name].items()},
               "output": {"directory": output, "progress": False}}
        raw["integrator"]["t_end"] = t_end
        simulation = Simulation.from_config(raw)
        before = simulation.state.volumes[:, None] * simulation.state.conserved
        state = simulation.run()
        after = state.volumes[:, None] * state.conserved
        order = np.argsort(state.positions[:, 0])
        return (state.positions[order, 0], simulation.primitives(state)[order],
                after[:, 0].sum() / before[:, 0].sum() - 1.0,
                after[:, -1].sum() / before[:, -1].sum() - 1.0)


def measure(x, w, dx, t):
    from sphfv.plugins.reference.exact_riemann import star_state, wall_reflection

    rho, _, _, position = wall_reflection(x, t, LEFT, RIGHT, GAMMA, 0.5, 1.0)
    p_star, u_star = star_state(LEFT, RIGHT, GAMMA)
    at_wall = wall_reflection(np.array([1.0]), t, LEFT, RIGHT, GAMMA, 0.5, 1.0)
    rho3, p3 = at_wall[0][0], at_wall[2][0]
    middle = 0.5 * (p_star + p3)
    right = x > 0.5 + u_star * t - 0.1
    xr, pr = x[right], w[right, 2]
    k = np.flatnonzero((pr[:-1] - middle) * (pr[1:] - middle) <= 0.0)
    found = (xr[k[0]] + (middle - pr[k[0]]) * (xr[k[0] + 1] - xr[k[0]]) / (pr[k[0] + 1] - pr[k[0]])
             if k.size else np.nan)
    behind = (x > position + 5 * dx) & (x < 1.0 - 5 * dx)
    return {"shock": found, "exact": position, "offset_dx": (found - position) / dx,
            "rho": np.mean(w[behind, 0]) / rho3 - 1.0, "p": np.mean(w[behind, 2]) / p3 - 1.0,
            "u": np.abs(w[behind, 1]).max(), "L1": np.mean(np.abs(w[:, 0] - rho))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dx", type=float, nargs="+", default=[1 / 200, 1 / 400])
    parser.add_argument("--t-end", type=float, default=0.38)
    parser.add_argument("--plot", help="PNG of density and pressure (the first dx)")
    arguments = parser.parse_args()
    print(f"{'run':22s} {'form':12s} {'N':>5s} {'shock':>7s} {'exact':>7s} {'off/dx':>7s} "
          f"{'rho3':>7s} {'p3':>7s} {'max|u|':>7s} {'L1 rho':>8s} {'dM/M':>9s} {'dE/E':>9s}")
    curves = []
    for dx in arguments.dx:
        for name in RUNS:
            for form in ("consistent", "conservative"):
                x, w, mass, energy = run(name, form, dx, arguments.t_end)
                m = measure(x, w, dx, arguments.t_end)
                print(f"{name:22s} {form:12s} {x.size:5d} {m['shock']:7.4f} {m['exact']:7.4f} "
                      f"{m['offset_dx']:+7.2f} {m['rho']:+7.3f} {m['p']:+7.3f} {m['u']:7.4f} "
                      f"{m['L1']:8.5f} {mass:+9.1e} {energy:+9.1e}")
                if dx == arguments.dx[0]:
                    curves.append((f"{name}, {form}", x, w))
    if arguments.plot:
        plot(curves, arguments.t_end, arguments.plot)


def plot(curves, t, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sphfv.plugins.reference.exact_riemann import wall_reflection

    fine = np.linspace(0.0, 1.0, 4001)
    rho, _, p, _ = wall_reflection(fine, t, LEFT, RIGHT, GAMMA, 0.5, 1.0)
    figure, axes = plt.subplots(1, 2, figsize=(11, 4))
    for axis, exact, column, label in ((axes[0], rho, 0, "density"), (axes[1], p, 2, "pressure")):
        axis.plot(fine, exact, "k-", lw=1, label="exact")
        for name, x, w in curves:
            axis.plot(x, w[:, column], ".", ms=2, label=name)
        axis.set_xlabel("x")
        axis.set_title(f"{label}, t = {t:g}")
    axes[0].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
