"""The hydrostatic tank (case hydrostatic-tank, issue 15): how far each scheme keeps a
liquid column at rest under gravity. The figures of docs/comparisons.md, "Hydrostatic
tank".

    python tests/benchmarks/tank.py                 # dx = 0.05
    python tests/benchmarks/tank.py --dx 0.05 0.025
    python tests/benchmarks/tank.py --form free-surface --scheme "MLS-WENO M=2 + RK3"
    python tests/benchmarks/tank.py --form free-surface --geometry closed
    python tests/benchmarks/tank.py --form free-surface --wall-images hydrostatic \
        --scheme "MLS-WENO M=2 + RK3" "MLS-WENO M=2 + ADER"

Tait, c0 = 10 sqrt(g H), H = 1, g = 1, walls at the sides and the bottom, free surface,
t = 10 sqrt(H / g) (the case's defaults but for the scheme's form and reconstruction,
which each row sets). Per scheme and form: the largest speed over sqrt(g H) (issue 15's
bound: 1e-3), the largest |p - rho0 g (H - y)| over rho0 g H (bound: 1 %), the top
particle's height against its initial 1 - dx/2, the closest approach to the bottom
wall in spacings, the relative mass change, steps, wall time and microseconds per
particle per step.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

SCHEMES = {
    "first order + RK3": {"reconstruction": {"name": "first-order"},
                          "integrator": {"name": "rk3"}},
    "hydrostatic + RK3": {"reconstruction": {"name": "hydrostatic"},
                          "integrator": {"name": "rk3"}},
    "MLS-WENO M=2 + RK3": {"reconstruction": {"name": "mls-weno", "order": 2},
                           "integrator": {"name": "rk3"}},
    "MLS-WENO M=2 + ADER": {"reconstruction": {"name": "mls-weno", "order": 2},
                            "integrator": {"name": "ader"}},
}

FORMS = ("consistent", "conservative", "free-surface")


def tank(scheme: str, form: str, dx: float, t_end: float = 10.0, geometry: str = "kernel",
         wall_images: str = "mirrored"):
    from sphfv import Simulation
    from sphfv.core.errors import SphfvError

    with tempfile.TemporaryDirectory() as output:
        raw = {"case": {"name": "hydrostatic-tank", "dx": dx},
               "scheme": {"name": "vila", "form": form, "geometry": geometry,
                          "wall_images": wall_images},
               **{key: dict(value) for key, value in SCHEMES[scheme].items()},
               "output": {"directory": output, "every": 0, "progress": False}}
        raw["integrator"]["t_end"] = t_end
        simulation = Simulation.from_config(raw)
        mass = float(simulation.state.volumes @ simulation.state.conserved[:, 0])
        start = time.perf_counter()
        try:
            state = simulation.run()
        except SphfvError as error:
            return str(error).split(";")[0]
        seconds = time.perf_counter() - start
        fields = simulation.primitives(state)
        y = state.positions[:, 1]
        pressure = 100.0 * (fields[:, 0] - 1.0)
        return (np.hypot(fields[:, 1], fields[:, 2]).max(),
                np.abs(pressure - (1.0 - y)).max(), y.max() - (1.0 - 0.5 * dx),
                y.min() / dx, float(state.volumes @ state.conserved[:, 0]) / mass - 1.0,
                state.step, seconds, 1e6 * seconds / (state.size * state.step))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dx", type=float, nargs="+", default=[0.05])
    parser.add_argument("--form", nargs="+", default=list(FORMS), choices=FORMS)
    parser.add_argument("--scheme", nargs="+", default=list(SCHEMES), choices=SCHEMES)
    parser.add_argument("--geometry", default="kernel", choices=("kernel", "closed"),
                        help="closed: with form = free-surface only")
    parser.add_argument("--wall-images", default="mirrored", choices=("mirrored", "hydrostatic"),
                        help="[scheme] wall_images (hydrostatic: not with the hydrostatic "
                             "reconstruction)")
    args = parser.parse_args()
    for scheme in args.scheme:  # compiled outside the timing
        for form in args.form:
            tank(scheme, form, 0.1, t_end=0.05, geometry=args.geometry,
                 wall_images=args.wall_images)
    print(f"{'scheme':20} {'form':13} {'dx':>6} {'|v|max':>8} {'|p-ph|max':>9} "
          f"{'top - y0':>9} {'min y/dx':>8} {'dM/M':>8} {'steps':>6} {'wall s':>7} "
          f"{'us/p/step':>9}")
    for dx in args.dx:
        for scheme in args.scheme:
            for form in args.form:
                result = tank(scheme, form, dx, geometry=args.geometry,
                              wall_images=args.wall_images)
                if isinstance(result, str):
                    print(f"{scheme:20} {form:13} {dx:6.3f} {result}", flush=True)
                    continue
                speed, pressure, top, bottom, mass, steps, seconds, cost = result
                print(f"{scheme:20} {form:13} {dx:6.3f} {speed:8.1e} {pressure:9.1e} "
                      f"{top:+9.1e} {bottom:8.3f} {mass:+8.1e} {steps:6d} {seconds:7.1f} "
                      f"{cost:9.2f}", flush=True)


if __name__ == "__main__":
    main()
