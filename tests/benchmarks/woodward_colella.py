"""Woodward & Colella's interacting blast waves between two walls (case
``woodward-colella``) against the fine-grid reference, at t = 0.038.

    python tests/benchmarks/woodward_colella.py                       # N = 400, 800
    python tests/benchmarks/woodward_colella.py --count 400 --plot woodward_colella.png
    python tests/benchmarks/woodward_colella.py --form closed

For first order + RK3 and MLS-WENO M = 2 + ADER, in the kernel geometry's consistent
and conservative forms and with the closed geometry: time steps, wall time, the errors
of the density against the case's reference (a MUSCL-Hancock solution on 8,000 cells between walls) as the particle
average of paper eq. 51 (``L1``, as sphfv convergence reports it) and as the integral
``sum_i V_i |rho_i - rho_ref(x_i)|`` over the tube (``L1 (volume)``, the usual measure
of grid methods, which weighs the crowded dense shells of Lagrangian particles by
their size), the largest density against the reference's, and the relative changes of
total mass and energy; a run that goes unphysical is reported where and when it
stopped.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from closed_tube import RUNS

FORMS = ("consistent", "conservative", "closed")


def run(name: str, form: str, count: int):
    from sphfv import Simulation
    from sphfv.core.errors import UnphysicalStateError

    with tempfile.TemporaryDirectory() as output:
        raw = {"case": {"name": "woodward-colella", "dx": 1.0 / count},
               "scheme": ({"name": "vila", "geometry": "closed"} if form == "closed"
                          else {"name": "vila", "form": form}),
               **{key: dict(value) for key, value in RUNS[name].items()},
               "output": {"directory": output, "progress": False}}
        simulation = Simulation.from_config(raw)
        before = simulation.state.volumes[:, None] * simulation.state.conserved
        start = time.perf_counter()
        try:
            state = simulation.run()
        except UnphysicalStateError as error:
            return {"failed": f"stopped at t = {error.time:.4g} (step {error.step}): "
                              f"{error.quantity} = {error.value:.3g} at x = "
                              f"{error.position[0]:.4f}"}
        wall = time.perf_counter() - start
        after = state.volumes[:, None] * state.conserved
        rho = simulation.primitives(state)[:, 0]
        exact = simulation.case.reference(simulation.equation, state.time, state.positions)["rho"]
        order = np.argsort(state.positions[:, 0])
        return {"steps": state.step, "wall": wall,
                "L1": float(np.mean(np.abs(rho - exact))),
                "L1 volume": float(np.sum(state.volumes * np.abs(rho - exact))),
                "max": float(rho.max()), "max exact": float(exact.max()),
                "dM": after[:, 0].sum() / before[:, 0].sum() - 1.0,
                "dE": after[:, -1].sum() / before[:, -1].sum() - 1.0,
                "x": state.positions[order, 0], "rho": rho[order]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, nargs="+", default=[400, 800])
    parser.add_argument("--plot", help="PNG of the density (the first count)")
    parser.add_argument("--form", nargs="+", default=list(FORMS), choices=FORMS,
                        help="the kernel geometry's forms, or closed: the closed geometry")
    arguments = parser.parse_args()
    print(f"{'run':22s} {'form':12s} {'N':>5s} {'steps':>6s} {'wall s':>7s} {'L1':>7s} "
          f"{'L1 vol':>7s} {'max':>6s} {'ref':>6s} {'dM/M':>9s} {'dE/E':>9s}")
    curves = []
    for count in arguments.count:
        for name in RUNS:
            for form in arguments.form:
                r = run(name, form, count)
                if "failed" in r:
                    print(f"{name:22s} {form:12s} {count:5d} {r['failed']}")
                    continue
                print(f"{name:22s} {form:12s} {count:5d} {r['steps']:6d} {r['wall']:7.1f} "
                      f"{r['L1']:7.4f} {r['L1 volume']:7.4f} {r['max']:6.3f} "
                      f"{r['max exact']:6.3f} {r['dM']:+9.1e} {r['dE']:+9.1e}")
                if count == arguments.count[0]:
                    curves.append((f"{name}, {form}", r["x"], r["rho"]))
    if arguments.plot:
        plot(curves, arguments.plot)


def plot(curves, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sphfv.plugins.cases.shock_tubes import _blast_reference

    x, rho, _, _ = _blast_reference(0.038, 1.4, 8000)
    figure, axis = plt.subplots(figsize=(9, 4.5))
    axis.plot(x, rho, "k-", lw=1, label="reference (8000 cells)")
    for name, xs, values in curves:
        axis.plot(xs, values, ".", ms=2, label=name)
    axis.set_xlim(0.5, 0.9)
    axis.set_xlabel("x")
    axis.set_ylabel("density")
    axis.set_title("Woodward-Colella blast waves, t = 0.038")
    axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
