"""Woodward & Colella's double Mach reflection (case `double-mach-reflection`) at t = 0.2.

    python tests/benchmarks/double_mach.py                          # dx = 1/60
    python tests/benchmarks/double_mach.py --dx 0.01 --plot docs/figures/double_mach.png

MLS-WENO M = 2 + ADER (the case's defaults). Prints the particles in the box at the
end (and with the buffers beyond the open faces), the steps, the wall time and the
cost per particle and step, the predictor's and the order reduction's counts; where
the incident shock crosses y = 0.9 (density midway between the states either side of
it) against the exact x_s = 1/6 + (0.9 + 20 t) / sqrt(3); the foot of the Mach stem
on the wall (the same measure along the particles nearest the wall); the largest
density; and the box's mass balance, the change of its mass plus what left through
the open faces (recorded by them), relative to the mass.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time

import numpy as np


def run(dx: float, output: str, t_end: float = 0.2):
    from sphfv import Simulation
    from sphfv.core.testing import front_position
    from sphfv.plugins.cases.double_mach import AHEAD, BEHIND, LEADING_EDGE

    simulation = Simulation.from_config({
        "case": {"name": "double-mach-reflection", "dx": dx},
        "integrator": {"t_end": t_end},
        "output": {"directory": output, "every": 0, "progress": False}})
    box = simulation.boundary.fluid
    state = simulation.state
    inside = box(state.positions)
    mass = float(state.volumes[inside] @ state.conserved[inside, 0])
    start = time.perf_counter()
    state = simulation.run()
    wall = time.perf_counter() - start
    inside = box(state.positions)
    x, rho = state.positions[inside], simulation.primitives(state)[inside, 0]
    left = sum(float(simulation.boundary.left[f, 0]) for f in range(len(simulation.boundary.open)))
    balance = (float(state.volumes[inside] @ state.conserved[inside, 0]) - mass + left) / mass
    band = np.abs(x[:, 1] - 0.9) < dx
    incident = front_position(x[band, 0], rho[band], BEHIND["rho"], AHEAD["rho"])
    wall_row = x[:, 1] < 1.5 * dx
    stem = front_position(x[wall_row, 0], rho[wall_row], BEHIND["rho"], AHEAD["rho"])
    exact = LEADING_EDGE + (0.9 + 20.0 * state.time) / math.sqrt(3.0)
    return {"particles": int(inside.sum()), "all": state.size, "steps": state.step,
            "wall": wall, "summary": simulation.integrator.summary(),
            "incident": incident, "exact": exact, "stem": stem, "max": float(rho.max()),
            "balance": balance, "x": x, "rho": rho, "time": state.time}


def plot(result, dx: float, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.tri as tri

    x, rho = result["x"], result["rho"]
    figure, axes = plt.subplots(2, 1, figsize=(10, 7.2),
                                gridspec_kw={"height_ratios": [1, 1.1]})
    mesh = tri.Triangulation(x[:, 0], x[:, 1])
    # Woodward & Colella's 30 contours, from 1.731 to 20.92.
    levels = np.linspace(1.731, 20.92, 30)
    axes[0].tricontour(mesh, rho, levels=levels, colors="k", linewidths=0.4)
    axes[0].set_xlim(0.0, 3.25)
    axes[0].set_ylim(0.0, 1.0)
    axes[0].set_aspect("equal")
    axes[0].set_title(f"double Mach reflection, t = {result['time']:.3g}, MLS-WENO M = 2 + "
                      f"ADER, dx = 1/{1 / dx:.0f} ({result['particles']:,} particles): "
                      f"30 density contours 1.731-20.92", fontsize=8)
    axes[1].tricontour(mesh, rho, levels=levels, colors="k", linewidths=0.4)
    axes[1].set_xlim(2.0, 3.2)
    axes[1].set_ylim(0.0, 0.7)
    axes[1].set_aspect("equal")
    axes[1].set_title("the Mach stem, triple points and jet", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=130)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dx", type=float, default=1.0 / 60.0)
    parser.add_argument("--t-end", type=float, default=0.2)
    parser.add_argument("--plot", help="PNG of the density contours")
    parser.add_argument("--save", help="the box's particles at the end (.npz: x, rho)")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as output:
        result = run(arguments.dx, output, arguments.t_end)
    cost = result["wall"] / (result["particles"] * result["steps"]) * 1e6
    print(f"dx = 1/{1 / arguments.dx:.0f}: {result['particles']:,} particles in the box "
          f"({result['all']:,} with the buffers), {result['steps']} steps, "
          f"{result['wall']:.0f} s, {cost:.1f} us per particle (in the box) per step")
    print(result["summary"])
    print(f"incident shock at y = 0.9: x = {result['incident']:.4f} (exact "
          f"{result['exact']:.4f}, {(result['incident'] - result['exact']) / arguments.dx:+.2f}"
          f" dx); Mach stem on the wall: x = {result['stem']:.4f}; largest density "
          f"{result['max']:.2f}; mass balance {result['balance']:+.1e}")
    if arguments.save:
        np.savez(arguments.save, x=result["x"], rho=result["rho"])
    if arguments.plot:
        plot(result, arguments.dx, arguments.plot)


if __name__ == "__main__":
    main()
