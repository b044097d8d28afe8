"""Cost of the schemes in 3D, per particle per step, and ADER against RK3 over the same
simulated time.

    python tests/benchmarks/bench_3d.py                        # 1e5 and 1e6 particles
    python tests/benchmarks/bench_3d.py --sizes 1e4 --steps 1 --t-end 0.02   # quick look

The 3D analogue of the paper's periodic benchmark: EP1's states (rho, p) = (1, 1) inside
r = 0.5 and (0.125, 0.1) outside on a cubic lattice of the periodic cube [-1.5, 1.5]^3.
For each size and thread count (1, then all cores): first-order V&BM + RK3, RK-WENO-SPH
(MLS-WENO M = 2 + RK3) and ADER-WENO-SPH (M = 2), each warmed up by one step (compiling
every specialisation) and then timed over ``--steps`` steps: microseconds per particle
per step and per phase, the pair neighbours per particle and the MLS stencil (the
neighbours within 2 h_mls). Then, at the smallest size on all cores, RK3 and ADER with
M = 2 run to ``--t-end``: their steps, wall times and the ratio ADER / RK3.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
from bench_ader import recorded_phases

SIZES = {"1e4": 1.0e4, "1e5": 1.0e5, "1e6": 1.0e6}
SCHEMES = {"first order + RK3": ({"name": "first-order"}, "rk3"),
           "RK-WENO M = 2": ({"name": "mls-weno", "order": 2}, "rk3"),
           "ADER-WENO M = 2": ({"name": "mls-weno", "order": 2}, "ader")}


def simulation_for(count: float, reconstruction, integrator, output, t_end=10.0,
                   time_step=None):
    """The periodic 3D blast on a lattice of about ``count`` particles."""
    from sphfv import Simulation

    side = round(count ** (1.0 / 3.0))
    axis = -1.5 + 3.0 * (np.arange(side) + 0.5) / side
    positions = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    inside = np.linalg.norm(positions, axis=1) < 0.5
    stepping = {} if time_step is None or integrator != "ader" else {"time_step": time_step}
    config = {"reconstruction": reconstruction,
              "integrator": {"name": integrator, "t_end": t_end, **stepping},
              "domain": {"lower": [-1.5] * 3, "upper": [1.5] * 3, "periodic": True},
              "output": {"directory": output, "every": 0, "progress": False}}
    return Simulation.from_particles(
        config, positions, np.full(len(positions), (3.0 / side) ** 3),
        {"rho": np.where(inside, 1.0, 0.125), "p": np.where(inside, 1.0, 0.1),
         "vx": 0.0, "vy": 0.0, "vz": 0.0})


def run_steps(simulation, steps: int) -> None:
    """``steps`` more steps (each run counts its steps from zero)."""
    simulation.config.integrator.max_steps = steps
    simulation.run()
    simulation.config.integrator.max_steps = None


def timed_steps(simulation, steps: int) -> tuple[float, dict]:
    """Seconds per step over ``steps`` steps after one untimed step, and the phases'
    seconds per step (the scheme's right-hand-side timings, or ADER's own split)."""
    run_steps(simulation, 1)
    statistics = getattr(simulation.integrator, "statistics", None)
    before = dict(statistics.timings) if statistics else {}
    with recorded_phases(simulation) as phases:
        start = time.perf_counter()
        run_steps(simulation, steps)
        wall = time.perf_counter() - start
    if statistics is not None:
        phases = {k: v - before.get(k, 0.0) for k, v in statistics.timings.items()}
    return wall / steps, {k: v / steps for k, v in phases.items()}


def neighbours(simulation) -> tuple[float, float]:
    """Mean entries of the pair search's lists and mean MLS stencil size (the neighbours
    within 2 h_mls; 0 without MLS) per particle; the stencil counted for the particles
    whose stencil does not reach a periodic face (the search here sees no images)."""
    state = simulation.state
    pairs = float(np.mean(simulation.scheme.search._counts[:state.size]))
    reconstruction = simulation.scheme.reconstruction
    if not hasattr(reconstruction, "_lists"):
        return pairs, 0.0
    _, counts = reconstruction._lists(state.positions, state.volumes, state.size)
    reach = reconstruction.stencil_radius(state.volumes, 3)
    inside = np.all(np.abs(state.positions) < 1.5 - reach, axis=1)
    return pairs, float(np.mean(counts[:state.size][inside]))


def main() -> None:
    import numba

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=["1e5", "1e6"], choices=list(SIZES))
    parser.add_argument("--steps", type=int, default=2)
    parser.add_argument("--t-end", type=float, default=0.05)
    parser.add_argument("--time-step", choices=("element", "particle"), default=None,
                        help="ADER's [integrator] time_step (default: its own, element)")
    args = parser.parse_args()
    cores = numba.config.NUMBA_NUM_THREADS
    print(f"numba {numba.__version__}, numpy {np.__version__}, {os.cpu_count()} cores")
    print(f"{'scheme':>18} {'N':>8} {'threads':>7} {'us/p/step':>10} {'pairs':>6} "
          f"{'stencil':>7}  phases (us/p/step)")
    with tempfile.TemporaryDirectory() as output:
        for size in args.sizes:
            for label, (reconstruction, integrator) in SCHEMES.items():
                simulation = simulation_for(SIZES[size], reconstruction, integrator, output)
                for threads in sorted({1, cores}):
                    numba.set_num_threads(threads)
                    seconds, phases = timed_steps(simulation, args.steps)
                    pairs, stencil = neighbours(simulation)
                    n = simulation.state.size
                    split = ", ".join(f"{k} {1e6 * v / n:.1f}" for k, v in phases.items())
                    print(f"{label:>18} {n:8d} {threads:7d} {1e6 * seconds / n:10.2f} "
                          f"{pairs:6.1f} {stencil:7.1f}  {split}", flush=True)
        numba.set_num_threads(cores)
        size = SIZES[args.sizes[0]]
        walls = {}
        for integrator in ("rk3", "ader"):
            simulation = simulation_for(size, {"name": "mls-weno", "order": 2}, integrator,
                                        output, t_end=args.t_end, time_step=args.time_step)
            run_steps(simulation, 1)
            start = time.perf_counter()
            state = simulation.run()
            walls[integrator] = time.perf_counter() - start
            print(f"{integrator} M = 2 to t = {args.t_end}: {state.step} steps, "
                  f"{walls[integrator]:.1f} s after the first step", flush=True)
        print(f"ADER / RK3 wall time: {walls['ader'] / walls['rk3']:.2f}")


if __name__ == "__main__":
    main()
