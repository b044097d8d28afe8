"""Runs across MPI ranks against one rank: EP1 with first-order V&BM and ADER-WENO-SPH.

    python tests/benchmarks/bench_mpi.py                          # 1e5 and 1e6 particles
    python tests/benchmarks/bench_mpi.py --sizes 1e5 --ranks 2 3 4 --steps 3
    python tests/benchmarks/bench_mpi.py --case ep1-3d --sizes 1e5    # the 3D blast
    python tests/benchmarks/bench_mpi.py --sizes 1e5 --steps 30 --balance count cost
    python tests/benchmarks/bench_mpi.py --sizes 1e5 --steps 40 --balance count cost --shared-core
    python tests/benchmarks/bench_mpi.py --sizes 1e5 --geometry closed    # the closed geometry

For each size (EP1's disc, or with ``--case ep1-3d`` its ball, at the dx that gives
about that many particles) and scheme
(first order + RK3, MLS-WENO M = 2 + ADER), the script launches itself under
``mpiexec -n R`` with one numba thread per rank for R = 1 (the serial code) and each
of ``--ranks``,
runs ``--steps`` steps once to warm the compile caches and ``--steps`` more timed, and
prints per R: wall time of the timed steps (without writing a snapshot), microseconds per particle per step, the
speed-up over one rank, the halo particles per rank (largest and mean over the ranks,
at the last extension), the bytes each rank sent per step (largest and mean), the
largest rank's computing time (its time less its waits in collective operations)
over the mean, and the cuts of the Morton curve (at which migration, by count or by
cost). ``--balance`` runs each rank count with each ``[parallel] balance``; the cost
is judged over 10 steps (``COST_WINDOW``), so give ``--steps`` beyond it.
``--shared-core`` pins rank r to core r and runs a busy loop on core 0 beside rank 0
while the ranks run (a node shared with another job): the ranks' speeds differ and
only a cut by measured cost follows them; the 1-rank baseline runs without it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

SCHEMES = {
    "first order + RK3": {"integrator": {"name": "rk3"}},
    "MLS-WENO M = 2 + ADER": {"reconstruction": {"name": "mls-weno", "order": 2},
                              "integrator": {"name": "ader"}},
}
# EP1's particles fill the disc of radius 1.5, ep1-3d's the ball: the dx of N particles.
SPACING = {"ep1": lambda n: math.sqrt(math.pi * 1.5 ** 2 / n),
           "ep1-3d": lambda n: (4.0 / 3.0 * math.pi * 1.5 ** 3 / n) ** (1.0 / 3.0)}


def worker(case: str, scheme: str, dx: float, steps: int, balance: str, pin: bool,
           geometry: str) -> None:
    from sphfv import Simulation
    from sphfv.core.distributed import world

    ranks = world(required=True)
    if pin:
        os.sched_setaffinity(0, {ranks.rank % os.cpu_count()})
    with tempfile.TemporaryDirectory() as output:
        config = {"case": {"name": case, "dx": dx},
                  "integrator": {"t_end": 0.2, "max_steps": steps},
                  "output": {"directory": output, "progress": False},
                  "parallel": {"balance": balance}, "scheme": {"geometry": geometry}}
        for section, values in SCHEMES[scheme].items():
            config.setdefault(section, {}).update(values)
        # One rank runs the serial code (no halo), the baseline the ranks are measured by.
        simulation = Simulation.from_config(config, ranks=ranks if ranks.size > 1 else None)
        simulation.run()
        # The steps are timed, not the snapshot the output schedule writes at the end.
        simulation.callbacks = [c for c in simulation.callbacks if c.name != "output"]
        sent, communicating = ranks.sent_bytes, ranks.communicating
        ranks.comm.Barrier()
        start = time.perf_counter()
        simulation.run()
        wall = time.perf_counter() - start
        computed = ranks.allgather(wall - (ranks.communicating - communicating))
        ranks.comm.Barrier()
        wall = time.perf_counter() - start
        sent = (ranks.sent_bytes - sent) / steps
        cuts = simulation.decomposition.history if simulation.decomposition else []
        halo = ranks.allgather(getattr(simulation.boundary, "halo_rows", 0))
        sent = ranks.allgather(sent)
        particles = simulation.particle_count()
    if ranks.root:
        print(json.dumps({"wall": wall, "particles": particles, "halo": halo,
                          "sent": sent, "steps": steps, "computed": computed,
                          "cuts": cuts}))


def launch(ranks: int, case: str, scheme: str, dx: float, steps: int, balance: str,
           geometry: str, shared_core: bool = False) -> dict:
    environment = dict(os.environ, NUMBA_NUM_THREADS="1")
    command = ["mpiexec", "-n", str(ranks), sys.executable, __file__, "--worker",
               "--case", case, "--scheme", scheme, "--dx", repr(dx), "--steps", str(steps),
               "--balance", balance, "--geometry", geometry] + (["--shared-core"] if shared_core
                                                                else [])
    hog = None
    if shared_core:
        hog = subprocess.Popen([sys.executable, "-c", "while True: pass"],
                               preexec_fn=lambda: os.sched_setaffinity(0, {0}))
    try:
        result = subprocess.run(command, capture_output=True, text=True, env=environment)
    finally:
        if hog is not None:
            hog.kill()
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{result.stderr}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", nargs="+", type=float, default=[1e5, 1e6])
    parser.add_argument("--ranks", nargs="+", type=int, default=[2])
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--scheme", choices=list(SCHEMES), action="append")
    parser.add_argument("--case", choices=list(SPACING), default="ep1")
    parser.add_argument("--balance", nargs="+", choices=["cost", "count"], default=["cost"])
    parser.add_argument("--shared-core", action="store_true")
    parser.add_argument("--geometry", choices=["kernel", "closed"], default="kernel")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--dx", type=float, help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.worker:
        worker(arguments.case, arguments.scheme[0], arguments.dx, arguments.steps,
               arguments.balance[0], arguments.shared_core, arguments.geometry)
        return
    import mpi4py
    import numba
    import numpy

    print(f"case {arguments.case}, {arguments.geometry} geometry; numba {numba.__version__}, numpy {numpy.__version__}, mpi4py "
          f"{mpi4py.__version__}, Python {sys.version.split()[0]}; one thread per rank"
          + ("; core 0 shared with a busy loop" if arguments.shared_core else ""))
    print("| scheme | particles | ranks | balance | wall s | us / particle / step | "
          "speed-up | halo per rank (max, mean) | MB sent per rank per step (max, mean) | "
          "computing max / mean | cuts |")
    print("|---|---:|---:|---|---:|---:|---:|---|---|---:|---|")
    for size in arguments.sizes:
        dx = SPACING[arguments.case](size)
        for scheme in arguments.scheme or list(SCHEMES):
            one = launch(1, arguments.case, scheme, dx, arguments.steps, "count",
                         arguments.geometry)
            runs = [(1, "-", one)] + [(ranks, balance, launch(ranks, arguments.case, scheme, dx,
                                                              arguments.steps, balance,
                                                              arguments.geometry,
                                                              arguments.shared_core))
                                      for ranks in arguments.ranks
                                      for balance in arguments.balance]
            for ranks, balance, run in runs:
                cost = run["wall"] / (run["particles"] * run["steps"]) * 1e6
                halo, sent = run["halo"], [s / 1e6 for s in run["sent"]]
                computed = run["computed"]
                cuts = ", ".join(f"{by} at {at}" for at, by in run["cuts"]) or "-"
                print(f"| {scheme} | {run['particles']:,} | {ranks} | {balance} | "
                      f"{run['wall']:.2f} | {cost:.2f} | {one['wall'] / run['wall']:.2f} | "
                      f"{max(halo):,}, {sum(halo) / len(halo):,.0f} | "
                      f"{max(sent):.2f}, {sum(sent) / len(sent):.2f} | "
                      f"{max(computed) / (sum(computed) / len(computed)):.3f} | {cuts} |",
                      flush=True)


if __name__ == "__main__":
    main()
