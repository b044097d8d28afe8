"""Halo states against a deeper halo, for MLS-WENO across MPI ranks.

    python tests/benchmarks/bench_halo_depth.py                 # EP1, 1e5 particles, 2 ranks
    python tests/benchmarks/bench_halo_depth.py --size 1e6

A distributed run fits each particle's MLS-WENO polynomial once, on its owner, and
sends the results (coefficients, bounds, own states) to the ranks whose halo holds
it: five ``of_locals`` exchanges in ``MLSWENO.prepare``. The alternative is a halo
deep enough (the stencil radius beyond the kernel's margin) for every rank to refit
the remote particles its pairs reach. The deeper halo is not built; this script
measures both sides of the choice in a run of EP1 with MLS-WENO M = 2 + ADER on two
ranks (one numba thread each), over ``--steps`` steps after as many untimed ones:

- the exchange: the time of the five calls' all-to-all transfers in ``prepare``,
  each after a barrier so that the wait for the slower rank is counted apart, and
  the time of the five calls whole (with the copy of the locals' rows into the
  extended arrays, which a serial run's ghosts need as well, and so would a deeper
  halo);
- the refit: the time ``prepare`` spends per local particle without the five calls
  (the fits and the bounds), times the particles of the kernel's halo (what a deeper
  halo would refit on each rank), beside the rows of the stencils' band (the halo the
  fits of the local particles need).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time


def worker(size: float, steps: int) -> None:
    from sphfv import Simulation
    from sphfv.core.distributed import HaloParticles, Ranks, world
    from sphfv.reconstructions.mls_weno import MLSWENO

    ranks = world(required=True)
    clock = {"prepare": 0.0, "of_locals": 0.0, "exchange": 0.0, "wait": 0.0, "calls": 0,
             "local": 0, "band": 0}
    in_prepare = [False]
    of_locals, exchange, prepare = HaloParticles.of_locals, Ranks.exchange, MLSWENO.prepare

    def timed_of_locals(self, values):
        if not in_prepare[0]:
            return of_locals(self, values)
        start = time.perf_counter()
        ranks.comm.Barrier()
        clock["wait"] += time.perf_counter() - start
        start = time.perf_counter()
        out = of_locals(self, values)
        clock["of_locals"] += time.perf_counter() - start
        return out

    def timed_exchange(self, outgoing):
        start = time.perf_counter()
        try:
            return exchange(self, outgoing)
        finally:
            if in_prepare[0]:
                clock["exchange"] += time.perf_counter() - start

    def timed_prepare(self, context, out):
        in_prepare[0] = True
        start = time.perf_counter()
        try:
            return prepare(self, context, out)
        finally:
            in_prepare[0] = False
            clock["prepare"] += time.perf_counter() - start
            clock["calls"] += 1
            clock["local"] += context.n_local
            clock["band"] += context.positions.shape[0] - context.n_local

    HaloParticles.of_locals, Ranks.exchange = timed_of_locals, timed_exchange
    MLSWENO.prepare = timed_prepare
    with tempfile.TemporaryDirectory() as output:
        config = {"case": {"name": "ep1", "dx": math.sqrt(math.pi * 1.5 ** 2 / size)},
                  "reconstruction": {"name": "mls-weno", "order": 2},
                  "integrator": {"name": "ader", "max_steps": steps, "t_end": 0.2},
                  "output": {"directory": output, "progress": False, "every": 0}}
        simulation = Simulation.from_config(config, ranks=ranks)
        simulation.run()
        clock.update({key: type(value)(0) for key, value in clock.items()})
        simulation.run()
        kernel_halo = simulation.boundary.halo_rows
    for rank, (c, halo) in enumerate(ranks.allgather((clock, kernel_halo))):
        if not ranks.root:
            break
        calls = c["calls"]
        fit = (c["prepare"] - c["of_locals"] - c["wait"]) / c["local"]
        print(f"| {rank} | {c['local'] // calls:,} | {c['band'] // calls:,} | {halo:,} | "
              f"{c['prepare'] / calls * 1e3:.1f} | {c['wait'] / calls * 1e3:.1f} | "
              f"{c['exchange'] / calls * 1e3:.2f} | {c['of_locals'] / calls * 1e3:.1f} | "
              f"{fit * 1e6:.1f} | {fit * halo * 1e3:.1f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=float, default=1e5)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.worker:
        worker(arguments.size, arguments.steps)
        return
    print("| rank | local | stencil band | kernel halo | prepare ms | wait ms | "
          "all-to-all ms | five of_locals ms | fit us / particle | "
          "refit of the kernel halo ms |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    command = ["mpiexec", "-n", "2", sys.executable, __file__, "--worker", "--size",
               repr(arguments.size), "--steps", str(arguments.steps)]
    result = subprocess.run(command, env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed")


if __name__ == "__main__":
    main()
