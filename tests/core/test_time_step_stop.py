"""A run whose CFL step collapses (below MIN_DT_RATIO of the first step's) stops with an
UnphysicalStateError that names the limiting particle and keeps last_good.h5; steps cut
short to land on t_end or an output time do not count, and a restart keeps the first
step as its reference.

The collapse is provoked by multiplying one particle's signal speed in the scheme's
right-hand side, from a chosen step on.
"""

import h5py
import numpy as np
import pytest

import sphfv
from sphfv import Simulation
from sphfv.plugins import callbacks as callbacks_module
from sphfv.core.errors import LimitError, UnphysicalStateError

COUNT = 20
LIMITING = 7  # the id of the particle whose signal speed is raised


def uniform_flow(tmp_path, **integrator):
    """A uniform flow on a periodic line; the ids run opposite to x, so after the sort
    by cells a particle's index is not its id."""
    config = {"integrator": {"name": "euler", "t_end": 1.0, "max_steps": 6, **integrator},
              "domain": {"lower": [0.0], "upper": [1.0], "periodic": True},
              "output": {"directory": str(tmp_path), "progress": False}}
    x = (np.arange(COUNT)[::-1] + 0.5) / COUNT
    return Simulation.from_particles(config, x[:, None], np.full(COUNT, 1.0 / COUNT),
                                     {"rho": 1.0, "vx": 0.5, "p": 1.0})


def raise_signal_speed(simulation, monkeypatch, factor, from_step=0):
    """From step ``from_step`` on, particle LIMITING's signal speed is ``factor`` times
    the scheme's; returns the list of the states the right-hand side saw from then on."""
    original = simulation.scheme.rhs
    seen = []

    def rhs(state):
        rate = original(state)
        if state.step >= from_step:
            seen.append(state.copy())
            speed = rate.signal_speed.copy()
            speed[state.ids == LIMITING] *= factor
            rate.signal_speed = speed
        return rate

    monkeypatch.setattr(simulation.scheme, "rhs", rhs)
    return seen


def by_id(state_ids, array):
    return np.asarray(array)[np.argsort(state_ids)]


def test_collapsed_step_stops_naming_the_particle_and_keeps_the_state_before(tmp_path,
                                                                              monkeypatch):
    simulation = uniform_flow(tmp_path)
    seen = raise_signal_speed(simulation, monkeypatch, 1e7, from_step=3)
    with pytest.raises(UnphysicalStateError) as caught:
        simulation.run()
    error = caught.value
    before = seen[-1]  # the state at the start of the failing step
    assert len(seen) == 1 and before.step == 3
    index = int(np.flatnonzero(before.ids == LIMITING)[0])
    assert index != LIMITING  # the message must give the id, not the index
    position = tuple(float(v) for v in before.positions[index])

    assert error.quantity == "dt"
    assert error.particle_id == LIMITING
    assert error.position == position
    assert error.time == before.time and error.step == 3
    first = simulation.callback("admissibility").first_dt
    assert first is not None and first > 0
    assert error.value == pytest.approx(first / 1e7, rel=1e-6)
    assert error.value < callbacks_module.MIN_DT_RATIO * first

    message = str(error)
    assert "\n" not in message
    assert message.startswith(f"time step collapsed at t = {before.time:.6g} (step 3): ")
    assert f"dt = {error.value:.6g} " in message
    assert f"first time step {first:.6g}" in message
    assert f"particle {LIMITING} ({position[0]:.6g})" in message
    assert error.last_good == str(tmp_path / "last_good.h5") and error.last_good in message

    # the run did not advance past the state before the failing step ...
    assert simulation.state.step == 3 and simulation.state.time == before.time
    # ... and that state is what last_good.h5 holds
    with h5py.File(tmp_path / "last_good.h5") as f:
        assert f.attrs["step"] == 3 and f.attrs["time"] == before.time
        assert f.attrs["first_dt"] == first
        assert "failing step 4" in f.attrs["reason"]
        ids = f["id"][()]
        assert np.array_equal(by_id(ids, f["position"][()]), by_id(before.ids, before.positions))
        assert np.array_equal(by_id(ids, f["conserved"][()]),
                              by_id(before.ids, before.conserved))


def test_a_small_but_not_collapsed_step_does_not_stop(tmp_path, monkeypatch):
    simulation = uniform_flow(tmp_path)
    raise_signal_speed(simulation, monkeypatch, 1e5, from_step=3)  # 1e-5 of the first
    state = simulation.run()
    assert state.step == 6
    assert not (tmp_path / "last_good.h5").exists()


def test_the_threshold_is_the_module_constant(tmp_path, monkeypatch):
    monkeypatch.setattr(callbacks_module, "MIN_DT_RATIO", 1e-4)
    simulation = uniform_flow(tmp_path)
    raise_signal_speed(simulation, monkeypatch, 1e5, from_step=3)
    with pytest.raises(UnphysicalStateError, match="below 0.0001 of the first time step"):
        simulation.run()


def test_a_restart_keeps_the_first_step_as_reference(tmp_path, monkeypatch):
    simulation = uniform_flow(tmp_path, max_steps=2)
    simulation.run()
    first = simulation.callback("admissibility").first_dt
    with h5py.File(simulation.last_snapshot) as f:
        assert f.attrs["first_dt"] == first
    restarted = Simulation.from_snapshot(simulation.last_snapshot)
    assert restarted.callback("admissibility").first_dt == first
    # raised from the restart's first step on: only the stored reference can catch it
    raise_signal_speed(restarted, monkeypatch, 1e7)
    with pytest.raises(UnphysicalStateError, match=f"particle {LIMITING} ") as caught:
        restarted.run()
    assert caught.value.step == 2 and caught.value.quantity == "dt"


def test_a_normal_sod_run_does_not_stop(tmp_path):
    simulation = sphfv.Simulation.from_config({
        "case": {"name": "sod", "dx": 0.02}, "integrator": {"t_end": 0.01},
        "output": {"directory": str(tmp_path), "progress": False}})
    state = simulation.run()
    assert state.size == 50
    assert state.time == pytest.approx(0.01, rel=1e-12)
    assert simulation.callback("admissibility").first_dt > 0
    assert not (tmp_path / "last_good.h5").exists()


@pytest.mark.parametrize("target", ["t_end", "output"])
def test_a_step_cut_short_to_land_on_t_end_or_an_output_time_does_not_stop(tmp_path, target):
    simulation = uniform_flow(tmp_path, max_steps=3)
    simulation.run()
    start, first = simulation.state.time, simulation.callback("admissibility").first_dt
    landing = start + 1e-8 * first  # a step of 1e-8 of the first one
    simulation.config.integrator.max_steps = None
    if target == "t_end":
        simulation.config.integrator.t_end = landing
    else:
        simulation.config.integrator.max_steps = 3
        simulation.config.output.every = 1.0
        simulation.callback("output").next_output_time = landing
    trace = []
    step = simulation.integrator.step

    def traced(state, scheme, choose_dt):
        new, dt = step(state, scheme, choose_dt)
        trace.append(dt)
        return new, dt

    simulation.integrator.step = traced
    state = simulation.run()
    assert trace[0] < callbacks_module.MIN_DT_RATIO * first  # the cut step is tiny
    assert state.step == (4 if target == "t_end" else 6)
    if target == "t_end":
        assert state.time == pytest.approx(landing, rel=1e-14)
    assert not (tmp_path / "last_good.h5").exists()


def test_a_run_that_would_take_more_steps_than_the_limit_is_refused_after_its_first(tmp_path):
    # Lagrangian particles of a uniform flow: the step is cfl * spacing / c, c = sqrt(1.4).
    config = {"integrator": {"name": "euler", "t_end": 10.0, "cfl": 0.4},
              "domain": {"lower": [0.0], "upper": [1.0], "periodic": True},
              "limits": {"steps": 100},
              "output": {"directory": str(tmp_path), "progress": False}}
    x = (np.arange(COUNT) + 0.5) / COUNT
    primitives = {"rho": 1.0, "vx": 0.5, "p": 1.0}
    simulation = Simulation.from_particles(config, x[:, None], np.full(COUNT, 1.0 / COUNT),
                                           primitives)
    dt = 0.4 / COUNT / np.sqrt(1.4)
    planned = f"{(10.0 - dt) / dt:.3g}"
    with pytest.raises(LimitError, match=rf"^\[limits\] steps: at its first time step "
                                         rf"\({dt:.3g}\) the run would take about {planned} "
                                         rf"steps to t_end = 10, above the limit of 100; ") as error:
        simulation.run()
    assert "\n" not in str(error.value)
    # max_steps below the limit stops the run first: not refused.
    config["integrator"]["max_steps"] = 50
    config["output"]["directory"] = str(tmp_path / "bounded")
    bounded = Simulation.from_particles(config, x[:, None], np.full(COUNT, 1.0 / COUNT),
                                        primitives)
    assert bounded.run().step == 50
