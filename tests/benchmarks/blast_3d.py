"""The spherical blast wave ep1-3d (EP1's states in 3D) against the radial reference
with alpha = 2: the figures of docs/comparisons.md, "Spherical blast wave (3D)".

    python tests/benchmarks/blast_3d.py                    # dx = 0.125 and 0.0625
    python tests/benchmarks/blast_3d.py --dx 0.125 0.0625 0.05
    python tests/benchmarks/blast_3d.py --order 2 --integrator ader [--sigma-mls 2]

First-order V&BM (or MLS-WENO of degree ``--order``) + RK3 (``--integrator``) to
t = 0.2. Per dx: particles, steps, L1(rho) (the particle
average of |rho - rho_ref|), the shock radius (the outermost particle beyond r = 0.6
whose density exceeds the mean of the reference's peak there and the outer 0.125)
against the reference's, wall time and microseconds per particle per step.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np


def run(dx: float, args):
    from sphfv import Simulation

    reconstruction = {"name": "first-order"}
    if args.order > 0:
        reconstruction = {"name": "mls-weno", "order": args.order}
        if args.sigma_mls is not None:
            reconstruction["sigma_mls"] = args.sigma_mls
    with tempfile.TemporaryDirectory() as output:
        simulation = Simulation.from_config({
            "case": {"name": "ep1-3d", "dx": dx}, "reconstruction": reconstruction,
            "integrator": {"name": args.integrator},
            "output": {"directory": output, "every": 0, "progress": False}})
        start = time.perf_counter()
        state = simulation.run()
        return simulation, state, time.perf_counter() - start


def blast(dx: float, args):
    simulation, state, seconds = run(dx, args)
    density = simulation.primitives(state)[:, 0]
    reference = simulation.case.reference(simulation.equation, state.time, state.positions)
    grid = np.linspace(0.6, 1.5, 4001)[:, None] * np.array([[1.0, 0.0, 0.0]])
    profile = simulation.case.reference(simulation.equation, state.time, grid)["rho"]
    middle = 0.5 * (profile.max() + 0.125)
    r = np.linalg.norm(state.positions, axis=1)
    outer = r > 0.6
    return (state.size, state.step, float(np.mean(np.abs(density - reference["rho"]))),
            float(r[outer][density[outer] > middle].max()),
            float(grid[profile > middle, 0].max()), seconds,
            1e6 * seconds / (state.size * state.step))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dx", type=float, nargs="+", default=[0.125, 0.0625])
    parser.add_argument("--order", type=int, default=0, help="MLS-WENO degree M (0: first order)")
    parser.add_argument("--sigma-mls", type=float, default=None)
    parser.add_argument("--integrator", default="rk3", choices=("rk3", "ader"))
    args = parser.parse_args()
    run(0.25, args)  # compiles outside the timing
    print(f"{'dx':>7} {'N':>8} {'steps':>6} {'L1 rho':>8} {'shock':>7} {'exact':>7} "
          f"{'wall s':>7} {'us/p/step':>9}")
    for dx in args.dx:
        size, steps, error, shock, exact, seconds, cost = blast(dx, args)
        print(f"{dx:7.4f} {size:8d} {steps:6d} {error:8.4f} {shock:7.4f} {exact:7.4f} "
              f"{seconds:7.1f} {cost:9.2f}", flush=True)


if __name__ == "__main__":
    main()
