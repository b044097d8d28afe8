"""Compile time of a run's loops: the first step of each configuration with an empty cache.

    python tests/benchmarks/bench_compile.py                 # five configurations, 2 rounds
    python tests/benchmarks/bench_compile.py --rounds 3 --only 3 4

For each configuration (the weakly compressible vortex at dx = 0.25 with a scheme,
reconstruction and integrator, below) one step runs in a fresh process with an empty
``SPHFV_CACHE_DIR`` and the loops compiled serial (``SPHFV_PARALLEL=0``, as the test
suite compiles them), so that every compiled function of the run is compiled. Prints
each configuration's CPU seconds from composition to the end of the step (the
package's import not counted; the plugin modules composition imports are), the fastest of ``--rounds`` rounds that alternate over the configurations
(this guest's speed varies for minutes at a time), and their sum.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CONFIGURATIONS = {
    "first order + RK3": ({"name": "first-order"}, "rk3", {}),
    "MLS-WENO M = 2 + RK3": ({"name": "mls-weno", "order": 2}, "rk3", {}),
    "MLS-WENO M = 2 + ADER": ({"name": "mls-weno", "order": 2}, "ader", {}),
    "MLS-WENO M = 2 + RK3, closed, corrected, third-order": (
        {"name": "mls-weno", "order": 2}, "rk3",
        {"geometry": "closed", "areas": "corrected", "pair_flux": "third-order"}),
    "MLS-WENO M = 2 + ADER, viscous": ({"name": "mls-weno", "order": 2}, "ader",
                                       {"viscosity": 0.01}),
}

CHILD = """
import json, sys, tempfile, time
from sphfv import Simulation
reconstruction, integrator, scheme = json.loads(sys.argv[1])
start = time.process_time()
with tempfile.TemporaryDirectory() as output:
    Simulation.from_config({
        "case": {"name": "vortex", "dx": 0.25}, "scheme": scheme,
        "reconstruction": reconstruction,
        "integrator": {"name": integrator, "max_steps": 1},
        "output": {"directory": output, "every": 0, "progress": False}}).run()
print(time.process_time() - start)
"""


def compile_seconds(configuration) -> float:
    """CPU seconds of one configuration's first step in a fresh process, empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        environment = dict(os.environ, SPHFV_CACHE_DIR=cache, SPHFV_PARALLEL="0")
        result = subprocess.run([sys.executable, "-c", CHILD, json.dumps(configuration)],
                                env=environment, capture_output=True, text=True, check=True)
    return float(result.stdout.split()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--only", type=int, nargs="+", metavar="K",
                        help="the configurations numbered K (from 1) only")
    arguments = parser.parse_args()
    names = list(CONFIGURATIONS)
    if arguments.only:
        names = [names[k - 1] for k in arguments.only]
    best: dict[str, float] = {}
    for _ in range(arguments.rounds):
        for name in names:
            seconds = compile_seconds(CONFIGURATIONS[name])
            best[name] = min(seconds, best.get(name, seconds))
    for name in names:
        print(f"{best[name]:7.1f} s  {name}")
    print(f"{sum(best.values()):7.1f} s  in all")


if __name__ == "__main__":
    main()
