"""Inflow and outflow faces (plugins/open_boundaries.py): a uniform stream stays uniform
to round-off for ten box-crossing times while particles enter and leave; what the box
gains and loses is recorded so that, with a conservative scheme, in minus out equals
the change to round-off; a shock leaves through an outflow face onto the exact state
behind it; ids are never reused; a restart continues bitwise; the snapshots' counts
change; bad open faces are refused with one line."""

import h5py
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphfv import Simulation
from sphfv.core.app.cli import main
from sphfv.core.errors import ConfigError
from sphfv.core.interfaces import Callback

ADER_M2 = {"reconstruction": {"name": "mls-weno", "order": 2}, "integrator": {"name": "ader"}}


def run(directory, raw, **sections):
    raw = {**raw, "output": {"directory": str(directory), "progress": False, "every": 0}}
    for key, value in sections.items():
        raw[key] = {**raw.get(key, {}), **value}
    return Simulation.from_config(raw)


def box_totals(simulation, state):
    inside = simulation.boundary.fluid(state.positions)
    return (state.volumes[inside, None] * state.conserved[inside]).sum(axis=0)


def wind_tunnel(directory, crossings, **sections):
    sections["integrator"] = {"t_end": crossings / 2.0, **sections.get("integrator", {})}
    return run(directory, {"case": {"name": "wind-tunnel", "dx": 0.05}}, **sections)


@pytest.mark.parametrize("scheme", ["first order + RK3", "first order, walls along y",
                                    "ADER-WENO M = 2"])
def test_a_uniform_stream_stays_uniform_while_particles_enter_and_leave(tmp_path, scheme):
    crossings = 10 if scheme == "first order + RK3" else 2
    sections = {"first order + RK3": {"integrator": {"name": "rk3"}},
                "first order, walls along y": {
                    "integrator": {"name": "rk3"},
                    "domain": {"periodic": [False, False],
                               "faces": {"y_lower": "wall", "y_upper": "wall"}}},
                "ADER-WENO M = 2": ADER_M2}[scheme]
    simulation = wind_tunnel(tmp_path, crossings, **sections)
    first = simulation.state.copy()
    before = box_totals(simulation, first)
    state = simulation.run()
    primitive = simulation.primitives(state)
    stream = np.array([1.0, 2.0, 0.0, 1.0 / 1.4])
    inside = simulation.boundary.fluid(state.positions)
    assert np.abs(primitive[inside] - stream).max() < 1e-12
    attributes = simulation.boundary.attributes()
    # Every particle of the box at the start has left, and as many came in.
    assert attributes["particles_left_through_x_upper"] >= crossings * 200
    assert attributes["particles_left_through_x_lower"] == -attributes[
        "particles_left_through_x_upper"]
    left = attributes["left_through_x_lower"] + attributes["left_through_x_upper"]
    assert np.abs(before - left - box_totals(simulation, state)).max() < 1e-12 * before[0]
    assert np.unique(state.ids).size == state.size
    assert state.ids.max() < attributes["open_next_id"]
    assert not np.isin(first.ids[simulation.boundary.fluid(first.positions)], state.ids).any()


def sod_through_open_ends(directory, t_end, form, dx=1 / 200):
    return run(directory, {"case": {"name": "sod", "dx": dx}},
               scheme={"name": "vila", "form": form}, integrator={"name": "rk3", "t_end": t_end},
               domain={"faces": {"x_lower": "outflow", "x_upper": "outflow"}})


def test_in_minus_out_equals_the_change_to_round_off_when_a_shock_leaves(tmp_path):
    # The conservative form: what the box's particles give the buffer particles within
    # a step is what those gain, and the particles that cross carry the rest.
    simulation = sod_through_open_ends(tmp_path, 0.35, "conservative")
    before = box_totals(simulation, simulation.state)
    state = simulation.run()
    attributes = simulation.boundary.attributes()
    assert attributes["particles_left_through_x_upper"] > 10
    left = attributes["left_through_x_lower"] + attributes["left_through_x_upper"]
    change = box_totals(simulation, state) - before
    assert abs(left[0]) > 1e-2 and abs(left[2]) > 1e-2  # mass and energy did leave
    assert np.abs(change + left).max() < 1e-13 * np.abs(before).max()


def sod_from_particles(directory, length, t_end, dx=1 / 200):
    count = int(round(length / dx))
    x = (np.arange(count) + 0.5) * dx
    left = x < 0.5
    raw = {"equation": {"name": "euler", "gamma": 1.4}, "scheme": {"name": "vila"},
           "domain": {"lower": [0.0], "upper": [length],
                      "faces": {"x_lower": "outflow", "x_upper": "outflow"}},
           "integrator": {"name": "rk3", "t_end": t_end},
           "output": {"directory": str(directory), "every": 0, "progress": False}}
    return Simulation.from_particles(raw, x[:, None], np.full(count, dx),
                                     {"rho": np.where(left, 1.0, 0.125), "vx": 0.0,
                                      "p": np.where(left, 1.0, 0.1)})


def test_a_shock_leaves_through_an_outflow_face_as_if_the_tube_went_on(tmp_path):
    # Sod's shock passes x = 1 at t = 0.29; at t = 0.4 each particle still in [0, 1]
    # must hold what the same particle holds in a tube twice as long, whose far face
    # nothing has reached: a reflecting or truncated face would differ by the shock's
    # jump (tens of percent). Measured, of each field's largest value: 0.04 % (rho), 0.21 % (u),
    # 0.07 % (p), with the consistent form.
    short = sod_from_particles(tmp_path / "short", 1.0, 0.4)
    long = sod_from_particles(tmp_path / "long", 2.0, 0.4)
    a, b = short.run(), long.run()
    assert short.boundary.attributes()["particles_left_through_x_upper"] > 20
    inside = short.boundary.fluid(a.positions)
    # Matched by position, not id: a layer particle that enters has different ids in
    # the two runs (each numbers its layers after its own particles).
    distance, same = cKDTree(b.positions).query(a.positions[inside])
    assert distance.max() < 0.05 / 200
    here = short.primitives(a)[inside]
    there = long.primitives(b)[same]
    scale = np.abs(there).max(axis=0)
    assert (np.abs(here - there).max(axis=0) < 3e-3 * scale).all()


def test_a_restart_continues_an_open_run_bitwise_and_the_counts_of_its_snapshots_change(
        tmp_path):
    raw = {"case": {"name": "sod", "dx": 1 / 200},
           "domain": {"faces": {"x_lower": "outflow", "x_upper": "outflow"}},
           "integrator": {"name": "rk3", "t_end": 0.35},
           "output": {"directory": str(tmp_path / "a"), "progress": False, "every": 0.1}}
    whole = Simulation.from_config(raw)
    final = whole.run()
    series = sorted((tmp_path / "a").glob("snapshot_*.h5"))
    counts = []
    for path in series:
        with h5py.File(path) as f:
            counts.append(f["volume"].shape[0])
    assert len(set(counts)) > 1
    xdmf = (tmp_path / "a" / "snapshots.xdmf").read_text()
    for count in counts:
        assert f'NumberOfElements="{count}"' in xdmf
    resumed = Simulation.from_snapshot(series[2], [f"output.directory={tmp_path / 'b'}"])
    again = resumed.run()
    assert np.array_equal(again.ids, final.ids)
    assert np.array_equal(again.positions, final.positions)
    assert np.array_equal(again.conserved, final.conserved)
    for key, value in whole.boundary.attributes().items():
        assert np.array_equal(resumed.boundary.attributes()[key], value), key


def test_an_oblique_stream_through_two_inflow_faces_and_their_corner_stays_uniform(tmp_path):
    """A stream at -30 degrees comes in through x = 0 and y = 0.5 and leaves through
    x = 1 and y = 0: the layers beyond the inflow faces drift along them and meet at
    their corner, and are kept filled upstream along the stream (a layer fed along the
    normal would empty at one end of each face, and the box behind it)."""
    simulation = wind_tunnel(
        tmp_path, 2, case={"angle": -30.0}, integrator={"name": "euler"},
        domain={"periodic": [False, False],
                "faces": {"x_lower": "inflow", "x_upper": "outflow",
                          "y_lower": "outflow", "y_upper": "inflow"}})
    box = simulation.boundary.fluid
    first = simulation.state.copy()
    before = box_totals(simulation, first)
    counts = []

    class Count(Callback):
        name = "count"

        def after_step(self, run, previous, new, dt):
            counts.append(int(box(new.positions).sum()))

    simulation.callbacks.append(Count())
    state = simulation.run()
    stream = np.array([1.0, 2.0 * np.cos(np.pi / 6), -2.0 * np.sin(np.pi / 6), 1.0 / 1.4])
    inside = box(state.positions)
    assert np.abs(simulation.primitives(state)[inside] - stream).max() < 1e-12
    # Every particle that was in the box has left, and the box has stayed filled: a
    # lattice moving obliquely through a box holds a count that varies by about its
    # particles along the edges (measured: 183 to 208 of 200, mean 0.7 % below), so the
    # mean within 3 % and no step below 85 % (with each new particle put a layer's
    # depth behind along the normal, measured: a mean of 70 and, at one step, none).
    assert not np.isin(first.ids[box(first.positions)], state.ids[inside]).any()
    start = int(box(first.positions).sum())
    assert abs(np.mean(counts) / start - 1.0) < 0.03 and min(counts) > 0.85 * start, (
        np.mean(counts), min(counts), max(counts), start)
    attributes = simulation.boundary.attributes()
    left = sum(attributes[f"left_through_{face}"]
               for face in ("x_lower", "x_upper", "y_lower", "y_upper"))
    assert np.abs(before - left - box_totals(simulation, state)).max() < 1e-12 * before[0]


@pytest.mark.parametrize("change, message", [
    ({"domain": {"inflow": {"rho": 1.0, "vx": 2.0, "p": 1.0}}},
     r"^\[domain\] inflow: missing variable 'vy' \(equation 'euler' has rho, vx, vy, p\)$"),
    ({"domain": {"inflow": {"rho": 1.0, "vx": -1.0, "vy": 0.0, "p": 1.0}}},
     r"^\[domain\] faces.x_lower = 'inflow': the imposed velocity's component into the "
     r"box is -1; it must not be negative$"),
    ({"scheme": {"name": "vila", "motion": "eulerian"}},
     r"^\[scheme\] motion = 'eulerian' keeps the particles in place: inflow and outflow "
     r"faces need moving particles$"),
    ({"domain": {"buffer": 0.15}},
     r"^\[domain\] buffer = 0.15 is less than the interaction radius 0.2$"),
])
def test_open_faces_that_cannot_work_are_refused_with_one_line(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message):
        wind_tunnel(tmp_path, 1, **change).run()


def test_an_inflow_face_without_a_state_is_refused_with_one_line(tmp_path):
    with pytest.raises(ConfigError, match=r"^\[domain\] faces.x_lower = 'inflow' needs a "
                                          r"state: set \[domain\] inflow = \{rho = \.\.\., "
                                          r"vx = \.\.\., p = \.\.\.\} \(the case gives none\)$"):
        run(tmp_path, {"case": {"name": "sod", "dx": 0.01}},
            domain={"faces": {"x_lower": "inflow"}})


@pytest.mark.parametrize("domain, message", [
    ('faces = { x_upper = "sink" }', "[domain] faces.x_upper: "),
    ("inflow = { rho = 1.0 }", "[domain] inflow: a state is given but no face is an inflow face"),
    ("buffer = 0.1", "[domain] buffer: no face is an inflow or outflow face"),
])
def test_bad_open_faces_exit_2_from_the_command_line(tmp_path, capsys, domain, message):
    config = tmp_path / "run.toml"
    config.write_text(f'[case]\nname = "sod"\ndx = 0.01\n[domain]\n{domain}\n')
    assert main(["run", str(config)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"sphfv: error: {message}") and err.count("\n") == 1, err
