"""The paper's performance benchmark (section 3.1.1): ADER-WENO-SPH against RK-WENO-SPH.

    python tests/benchmarks/bench_ader.py                 # 22,500 particles, M = 2, t = 0.2
    python tests/benchmarks/bench_ader.py --t-end 0.02 --set case.dx=0.04   # quick look

Both schemes run the ``ep1-periodic`` case (EP1 data on the periodic square
[-1.5, 1.5]^2, Cartesian lattice) over the same simulated time with the same
reconstruction (MLS-WENO, M = 2 by default); the script prints each one's wall time,
steps, microseconds per particle per step and time split (neighbour search,
reconstruction, predictor, fluxes), and the ratio of the wall times. Caches are warmed
by a short run of each first, so compilation is not timed; the two schemes then run
alternately ``--repeats`` times and the fastest run of each counts (wall times on this
machine vary by about 7% between runs).
"""

from __future__ import annotations

import argparse
import contextlib
import tempfile
import time


@contextlib.contextmanager
def recorded_phases(simulation):
    """The scheme's right-hand-side timings (seconds per phase), summed into the dict
    this yields while the block runs."""
    phases: dict[str, float] = {}
    scheme_rhs = simulation.scheme.rhs

    def timed_rhs(state, midpoints=None):
        rate = scheme_rhs(state, midpoints)
        for key, value in rate.timings.items():
            phases[key] = phases.get(key, 0.0) + value
        return rate

    simulation.scheme.rhs = timed_rhs
    try:
        yield phases
    finally:
        simulation.scheme.rhs = scheme_rhs


def run(integrator: str, t_end: float, overrides, max_steps=None) -> dict:
    from sphfv import Simulation

    with tempfile.TemporaryDirectory() as output:
        config = {"case": {"name": "ep1-periodic"},
                  "reconstruction": {"name": "mls-weno", "order": 2},
                  "integrator": {"name": integrator, "t_end": t_end, "max_steps": max_steps},
                  "output": {"directory": output, "progress": False}}
        simulation = Simulation.from_config(config, overrides)
        with recorded_phases(simulation) as phases:
            start = time.perf_counter()
            simulation.run()
            wall = time.perf_counter() - start
        statistics = getattr(simulation.integrator, "statistics", None)
        if statistics is not None:
            phases = dict(statistics.timings)
        steps = simulation.timings["steps"]
        return {"wall": wall, "steps": steps, "particles": simulation.state.size,
                "phases": phases, "summary": statistics.summary() if statistics else ""}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=0.2)
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    parser.add_argument("--repeats", type=int, default=2,
                        help="runs of each scheme, alternating; the fastest counts")
    arguments = parser.parse_args()
    for integrator in ("rk3", "ader"):
        run(integrator, arguments.t_end, arguments.set, max_steps=2)
    results = {}
    for _ in range(arguments.repeats):
        for integrator in ("rk3", "ader"):
            result = run(integrator, arguments.t_end, arguments.set)
            if integrator not in results or result["wall"] < results[integrator]["wall"]:
                results[integrator] = result
    for integrator, result in results.items():
        per_step = 1e6 * result["wall"] / (result["steps"] * result["particles"])
        split = "  ".join(f"{key} {1e6 * value / (result['steps'] * result['particles']):.2f}"
                          for key, value in result["phases"].items())
        print(f"{integrator}: N = {result['particles']}, {result['steps']} steps, wall "
              f"{result['wall']:.2f} s, {per_step:.2f} us/particle/step ({split})", flush=True)
        if result["summary"]:
            print("  " + result["summary"])
    ratio = results["ader"]["wall"] / results["rk3"]["wall"]
    print(f"ADER / RK3 wall time: {ratio:.3f} (paper: about 0.5; target 0.40 or lower)")


if __name__ == "__main__":
    main()
