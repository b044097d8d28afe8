"""The observed order of MLS-WENO with the midpoint and the third-order pair flux.

    python tests/benchmarks/pair_flux_order.py
    python tests/benchmarks/pair_flux_order.py --orders 3 --motion lagrangian

``simple-waves`` (exact smooth nonlinear 1D Euler solution, t = 0.25) at dx = 0.02,
0.01, 0.005, 0.0025, RK3 at the configuration's CFL, for each MLS-WENO degree M of
``--orders`` and each pair flux: L2(rho) (volume-weighted) and the observed orders
between successive spacings. ``--motion`` and ``--geometry`` are the scheme's keys
(default: fixed particles, kernel geometry; in 1D the kernel areas reproduce linear
fields exactly, so ``--areas`` is not needed). The 2D counterpart is
``tests/benchmarks/jittered_advection.py --jitter 0 --order M``.
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

from sphfv import Simulation
from sphfv.core.norms import observed_orders

SPACINGS = (0.02, 0.01, 0.005, 0.0025)


def error(dx: float, order: int, pair_flux: str, arguments) -> float:
    with tempfile.TemporaryDirectory() as output:
        simulation = Simulation.from_config(
            {"case": {"name": "simple-waves", "dx": dx},
             "reconstruction": {"name": "mls-weno", "order": order},
             "integrator": {"name": "rk3"},
             "scheme": {"name": "vila", "geometry": arguments.geometry,
                        "motion": arguments.motion, "pair_flux": pair_flux},
             "output": {"directory": output, "progress": False, "every": 0}})
        state = simulation.run()
    exact = simulation.case.reference(simulation.equation, state.time, state.positions)
    difference = simulation.primitives(state)[:, 0] - exact["rho"]
    return float(np.sqrt(state.volumes @ difference ** 2 / state.volumes.sum()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--orders", type=int, nargs="+", default=[2, 3])
    parser.add_argument("--motion", default="eulerian",
                        choices=("lagrangian", "eulerian", "shifted"))
    parser.add_argument("--geometry", default="kernel", choices=("kernel", "closed"))
    arguments = parser.parse_args()
    print(f"simple-waves, t = 0.25, RK3, geometry {arguments.geometry}, motion "
          f"{arguments.motion}; L2(rho) at dx = {', '.join(map(str, SPACINGS))}, orders")
    for order in arguments.orders:
        for pair_flux in ("midpoint", "third-order"):
            errors = [error(dx, order, pair_flux, arguments) for dx in SPACINGS]
            orders = observed_orders(list(SPACINGS), errors)[1:]
            print(f"M = {order} {pair_flux:>11}: "
                  + " ".join(f"{e:.3e}" for e in errors) + "   "
                  + " ".join(f"{o:.2f}" for o in orders), flush=True)


if __name__ == "__main__":
    main()
