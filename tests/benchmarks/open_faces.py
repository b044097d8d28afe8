"""Inflow and outflow faces (plugins/open_boundaries.py): the figures of docs/theory.md,
"Boundaries", and docs/comparisons.md, "Open faces".

    python tests/benchmarks/open_faces.py                  # both tables
    python tests/benchmarks/open_faces.py --only tunnel    # or: tube, periodic

``tunnel``: case wind-tunnel (a Mach 2 stream through the box [0, 1] x [0, 0.5],
inflow at x = 0, outflow at x = 1, periodic in y) at dx = 0.05 for ten box-crossing
times, per scheme, pair geometry (the kernel one in its consistent and conservative
forms, and the closed one) and buffer width (in interaction radii R): the largest
deviation of the box's primitives from the stream, the relative mass and energy
balance (box totals at the end minus those at the start plus the recorded outflow,
over the initial totals), the particles that entered and left, wall time and
microseconds per particle per step (buffer particles included in the count).

``tube``: Sod through outflow faces at both ends of [0, 1] at dx = 1/200 against the
same particles in a tube twice as long, at t = 0.3 and 0.4 (the shock leaves at
t = 0.29): the largest difference of rho, u and p over the particles in [0, 1], each
over that field's largest value; and the mass balance of the short run.

``periodic``: the wind tunnel's stream in a box periodic along both axes (no open
face) at dx = 0.025 for ten crossings, MLS-WENO M = 2 + ADER, per geometry: the largest
deviation from the stream, or where the run stopped.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
from scipy.spatial import cKDTree

# The vila scheme's pair geometry and form.
FORMS = {"consistent": {"form": "consistent"}, "conservative": {"form": "conservative"},
         "closed": {"geometry": "closed"}}

SCHEMES = {
    "first order + RK3": {"integrator": {"name": "rk3"}},
    "MLS-WENO M=2 + ADER": {"reconstruction": {"name": "mls-weno", "order": 2},
                            "integrator": {"name": "ader"}},
}


def box_totals(simulation, state):
    inside = simulation.boundary.fluid(state.positions)
    return (state.volumes[inside, None] * state.conserved[inside]).sum(axis=0)


def balance(simulation, before, state):
    """(mass, energy): the box's change plus what the records say left, over the
    box's totals at the start."""
    attributes = simulation.boundary.attributes()
    left = sum(value for key, value in attributes.items() if key.startswith("left_through_"))
    change = box_totals(simulation, state) - before + left
    return change[0] / before[0], change[-1] / before[-1]


def tunnel(scheme: str, form: str, radii: float | None, crossings: int = 10):
    from sphfv import Simulation

    with tempfile.TemporaryDirectory() as output:
        raw = {"case": {"name": "wind-tunnel", "dx": 0.05},
               "scheme": {"name": "vila", **FORMS[form]},
               **{key: dict(value) for key, value in SCHEMES[scheme].items()},
               "output": {"directory": output, "every": 0, "progress": False}}
        raw["integrator"]["t_end"] = crossings / 2.0
        probe = Simulation.from_config(raw)
        if radii is not None:
            reach = probe._reach(probe.state)
            raw["domain"] = {"buffer": radii * reach}
            probe = Simulation.from_config(raw)
        before = box_totals(probe, probe.state)
        size = probe.state.size
        start = time.perf_counter()
        state = probe.run()
        seconds = time.perf_counter() - start
        inside = probe.boundary.fluid(state.positions)
        primitive = probe.primitives(state)[inside]
        stream = np.array([1.0, 2.0, 0.0, 1.0 / 1.4])
        attributes = probe.boundary.attributes()
        mass, energy = balance(probe, before, state)
        return (np.abs(primitive - stream).max(), mass, energy,
                -attributes["particles_left_through_x_lower"],
                attributes["particles_left_through_x_upper"], probe.boundary.width[0],
                seconds, 1e6 * seconds / (size * state.step))


def periodic_stream(form: str) -> str:
    from sphfv import Simulation
    from sphfv.core.errors import SphfvError

    with tempfile.TemporaryDirectory() as output:
        raw = {"case": {"name": "wind-tunnel", "dx": 0.025},
               "scheme": {"name": "vila", **FORMS[form]},
               **{key: dict(value) for key, value in SCHEMES["MLS-WENO M=2 + ADER"].items()},
               "domain": {"periodic": [True, True],
                          "faces": {"x_lower": "periodic", "x_upper": "periodic"}},
               "output": {"directory": output, "every": 0, "progress": False}}
        simulation = Simulation.from_config(raw)
        try:
            state = simulation.run()
        except SphfvError as error:
            return str(error).split(";")[0]
        deviation = np.abs(simulation.primitives(state) - np.array([1.0, 2.0, 0.0, 1 / 1.4]))
        return f"uniform to {deviation.max():.1e}"


def sod(directory, length: float, t_end: float, form: str, dx: float = 1 / 200):
    from sphfv import Simulation

    count = int(round(length / dx))
    x = (np.arange(count) + 0.5) * dx
    left = x < 0.5
    raw = {"equation": {"name": "euler", "gamma": 1.4}, "scheme": {"name": "vila", **FORMS[form]},
           "domain": {"lower": [0.0], "upper": [length],
                      "faces": {"x_lower": "outflow", "x_upper": "outflow"}},
           "integrator": {"name": "rk3", "t_end": t_end},
           "output": {"directory": directory, "every": 0, "progress": False}}
    return Simulation.from_particles(raw, x[:, None], np.full(count, dx),
                                     {"rho": np.where(left, 1.0, 0.125), "vx": 0.0,
                                      "p": np.where(left, 1.0, 0.1)})


def tube(form: str, t_end: float):
    with tempfile.TemporaryDirectory() as output:
        short, long = sod(output + "/s", 1.0, t_end, form), sod(output + "/l", 2.0, t_end, form)
        before = box_totals(short, short.state)
        a, b = short.run(), long.run()
        inside = short.boundary.fluid(a.positions)
        # By position: a layer particle that enters has different ids in the two runs.
        _, same = cKDTree(b.positions).query(a.positions[inside])
        here, there = short.primitives(a)[inside], long.primitives(b)[same]
        difference = np.abs(here - there).max(axis=0) / np.abs(there).max(axis=0)
        return (*difference, balance(short, before, a)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=("tunnel", "tube", "periodic"))
    args = parser.parse_args()
    if args.only in (None, "tunnel"):
        print("wind tunnel, Mach 2, dx = 0.05, ten crossings")
        print(f"{'scheme':22} {'form':13} {'W/R':>5} {'|w - stream|':>12} {'mass bal.':>10} "
              f"{'energy bal.':>11} {'in':>5} {'out':>5} {'W':>5} {'wall s':>7} {'us/p/step':>9}")
        for scheme in SCHEMES:
            for form in FORMS:  # compiled outside the timing
                tunnel(scheme, form, None, crossings=1)
            for form in FORMS:
                for radii in ((None, 2.0, 3.0) if scheme.startswith("first") else (None,)):
                    dev, mass, energy, entered, left, width, seconds, cost = tunnel(
                        scheme, form, radii)
                    label = "auto" if radii is None else f"{radii:g}"
                    print(f"{scheme:22} {form:13} {label:>5} {dev:12.2e} {mass:10.1e} "
                          f"{energy:11.1e} {entered:5d} {left:5d} {width:5.2f} {seconds:7.1f} "
                          f"{cost:9.2f}", flush=True)
    if args.only in (None, "tube"):
        print("\nSod through outflow faces at x = 0 and 1 against a tube twice as long, "
              "dx = 1/200, first order + RK3")
        print(f"{'form':13} {'t':>5} {'rho':>9} {'u':>9} {'p':>9} {'mass bal.':>10}")
        for form in FORMS:
            for t_end in (0.3, 0.4):
                rho, u, p, mass = tube(form, t_end)
                print(f"{form:13} {t_end:5.2f} {rho:9.2e} {u:9.2e} {p:9.2e} {mass:10.1e}",
                      flush=True)

    if args.only in (None, "periodic"):
        print("\nthe stream in a periodic box, dx = 0.025, ten crossings, MLS-WENO M=2 + ADER")
        for form in FORMS:
            print(f"{form:13} {periodic_stream(form)}", flush=True)


if __name__ == "__main__":
    main()
