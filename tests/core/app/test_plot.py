"""`sphfv plot` draws one snapshot as before, or several: overlaid on one cut with one
legend entry each and the case reference once, or as a grid of maps (rows = fields,
columns = snapshots) with one colour scale per field."""

import json

import matplotlib.pyplot as plt
import numpy as np
import pytest

from sphfv import Simulation
from sphfv.core.app.cli import main
from sphfv.core.errors import ConfigError
from sphfv.core.interfaces import Snapshot
from sphfv.core.registry import default_registry
from sphfv.core.state import ParticleState
from sphfv.core.app.plot import (default_labels, describe_run, plot_snapshots, reference_for,
                                 snapshot_figure)

PNG = b"\x89PNG\r\n\x1a\n"


def _run(directory, case, dx, t_end, **sections):
    config = {"case": {"name": case, "dx": dx}, "integrator": {"t_end": t_end},
              "output": {"directory": str(directory), "progress": False}, **sections}
    Simulation.from_config(config).run()
    return str(directory)


@pytest.fixture(scope="module")
def ep1_runs(tmp_path_factory):
    """Two tiny EP1 runs (about 700 particles, a few steps): V&BM and RK-WENO M = 2."""
    root = tmp_path_factory.mktemp("ep1")
    return (_run(root / "vbm", "ep1", 0.1, 0.02),
            _run(root / "weno", "ep1", 0.1, 0.02,
                 reconstruction={"name": "mls-weno", "order": 2}))


@pytest.fixture(scope="module")
def sod_run(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("sod"), "sod", 0.02, 0.05)


def _legend(axis):
    return [text.get_text() for text in axis.get_legend().get_texts()]


def _maps(figure):
    return [axis for axis in figure.axes if axis.get_label() != "<colorbar>"]


def _one_line_error(capsys):
    err = capsys.readouterr().err
    assert err.startswith("sphfv: error: ") and err.count("\n") == 1, err
    return err


def test_overlaid_cut_writes_a_png_whose_legend_holds_both_labels(ep1_runs, tmp_path, capsys):
    output = tmp_path / "figures" / "ep1_cut.png"
    assert main(["plot", *ep1_runs, "--cut", "y=0", "--label", "V&BM", "--label", "RK3",
                 "-o", str(output)]) == 0
    assert capsys.readouterr().out.strip() == str(output)
    assert output.read_bytes()[:8] == PNG
    figure, _ = snapshot_figure(ep1_runs, ["rho"], "y=0", ["V&BM", "RK3"])
    try:
        (axis,) = figure.axes
        assert _legend(axis) == ["V&BM", "RK3", "reference"]
        runs = axis.get_lines()[:2]
        assert len({line.get_marker() for line in runs}) == 2
        assert len({line.get_color() for line in runs}) == 2
        assert all(len(line.get_xdata()) > 10 for line in runs)
        assert axis.get_lines()[2].get_linestyle() == "-"
    finally:
        plt.close(figure)


def test_default_labels_come_from_the_stored_configuration(ep1_runs):
    figure, default = snapshot_figure(ep1_runs, ["rho", "p"], "y=0")
    try:
        assert [_legend(axis) for axis in figure.axes] == \
            [["rk3, first-order", "rk3, mls-weno M=2", "reference"]] * 2
    finally:
        plt.close(figure)
    assert default.name == "comparison_rho_p_cut_y0.png"
    assert describe_run({"integrator": {"name": "ader"},
                         "reconstruction": {"name": "mls-weno", "order": 3}}) == \
        "ader, mls-weno M=3"
    assert describe_run({"integrator": {"name": "rk3"}, "scheme": {"name": "standard-sph"}}) \
        == "rk3, standard-sph"


def test_identical_descriptions_are_told_apart_by_spacing_then_time(tmp_path):
    def snapshot(dx, time):
        config = {"case": {"name": "sod", "dx": dx}, "integrator": {"name": "rk3"}}
        state = ParticleState(np.zeros((1, 1)), np.ones(1), np.ones((1, 3)), np.zeros(1, int),
                              time)
        return Snapshot(0, state, ("rho", "rho_vx", "E"), ("rho", "vx", "p"), np.ones((1, 3)),
                        json.dumps(config), {})

    paths = [tmp_path / "a" / "snapshot_0001.h5", tmp_path / "b" / "snapshot_0001.h5",
             tmp_path / "c" / "snapshot_0002.h5"]
    labels = default_labels(paths, [snapshot(0.01, 0.2), snapshot(0.02, 0.2),
                                    snapshot(0.02, 0.1)])
    assert labels == ["rk3, first-order, dx=0.01", "rk3, first-order, dx=0.02, t=0.2",
                      "rk3, first-order, dx=0.02, t=0.1"]


def test_grid_of_two_fields_by_two_snapshots_writes_a_png(ep1_runs, tmp_path, capsys):
    output = tmp_path / "grid.png"
    assert main(["plot", *ep1_runs, "--field", "rho", "--field", "p", "--label", "V&BM",
                 "--label", "RK3", "-o", str(output)]) == 0
    assert output.read_bytes()[:8] == PNG
    figure, _ = snapshot_figure(ep1_runs, ["rho", "p"], None, ["V&BM", "RK3"])
    try:
        maps = _maps(figure)
        assert [axis.get_title() for axis in maps] == \
            ["V&BM: rho", "RK3: rho", "V&BM: p", "RK3: p"]
        # One colour scale per row (field), shared by the snapshots in it.
        limits = [axis.collections[0].get_clim() for axis in maps]
        assert limits[0] == limits[1] and limits[2] == limits[3]
        assert len(figure.axes) == 4 + 2  # and one colour bar per row
    finally:
        plt.close(figure)


def test_row_of_maps_for_several_snapshots_titled_by_label(ep1_runs, tmp_path):
    path = plot_snapshots(ep1_runs, ["rho"], output=tmp_path / "row.png")
    assert path.read_bytes()[:8] == PNG
    figure, _ = snapshot_figure(ep1_runs)
    try:
        titles = [axis.get_title() for axis in _maps(figure)]
        assert titles == ["rk3, first-order", "rk3, mls-weno M=2"]
    finally:
        plt.close(figure)


def test_one_snapshot_is_drawn_as_before(ep1_runs, sod_run):
    figure, default = snapshot_figure([ep1_runs[0]], ["rho"], "y=0")
    try:
        (axis,) = figure.axes
        assert _legend(axis) == ["sphfv", "reference"]
        assert axis.get_title() == "snapshot_0001.h5: rho at t = 0.02"
    finally:
        plt.close(figure)
    assert default.name == "snapshot_0001_rho_cut_y0.png"
    figure, default = snapshot_figure(sod_run, "p")
    try:
        assert _legend(figure.axes[0]) == ["sphfv", "reference"]
    finally:
        plt.close(figure)
    assert default.name == "snapshot_0001_p.png"


def test_label_count_must_match_the_snapshots(ep1_runs, capsys):
    assert main(["plot", *ep1_runs, "--cut", "y=0", "--label", "only one"]) == 2
    err = _one_line_error(capsys)
    assert "--label given 1 time(s) for 2 snapshot(s)" in err
    with pytest.raises(ConfigError):
        snapshot_figure(ep1_runs, labels=["a", "b", "c"])


@pytest.mark.parametrize("arguments, message", [
    (["--field", "rho", "--field", "q"], "--field 'q': not in"),
    (["--cut", "z=0"], "--cut 'z=0': expected AXIS=VALUE with AXIS in x, y"),
    (["--cut", "y0"], "--cut 'y0'"),
    (["--cut", "y=7"], "--cut 'y=7': no particle of '"),
])
def test_bad_plot_input_exits_with_status_2_and_one_line(ep1_runs, capsys, arguments, message):
    assert main(["plot", *ep1_runs, *arguments]) == 2
    assert message in _one_line_error(capsys)


def test_a_cut_of_a_1d_snapshot_and_mixed_dimensions_are_refused(ep1_runs, sod_run, capsys):
    assert main(["plot", sod_run, "--cut", "y=0"]) == 2
    assert "a 1D snapshot is already a line" in _one_line_error(capsys)
    assert main(["plot", sod_run, ep1_runs[0]]) == 2
    assert "different dimensions" in _one_line_error(capsys)


# ------------------------------------------------------------------ 3D: slices and cuts
@pytest.fixture(scope="module")
def blast_3d(tmp_path_factory):
    """ep1-3d at dx = 0.25 after one step: 912 particles whose lattice planes lie at
    +-0.125, +-0.375, ... (none at 0), with volumes that differ by a few per cent."""
    root = tmp_path_factory.mktemp("ep1_3d")
    Simulation.from_config({"case": {"name": "ep1-3d", "dx": 0.25},
                            "integrator": {"name": "rk3", "max_steps": 1},
                            "output": {"directory": str(root), "progress": False}}).run()
    return str(root)


def _last_snapshot(run):
    registry = default_registry()
    path = registry.latest_snapshot(run)
    return registry.snapshot_reader(path).read(str(path))


def _within_half_a_spacing(data, fixed):
    """The direct selection: every (axis, level) of ``fixed`` within half the median
    V^(1/3) of the particles."""
    positions = data.state.positions
    half = 0.5 * np.median(np.cbrt(data.state.volumes))
    return np.all([np.abs(positions[:, axis] - level) <= half for axis, level in fixed], axis=0)


@pytest.mark.parametrize("plane, normal, drawn", [
    ("z=0.125", 2, (0, 1)), ("y=-0.375", 1, (0, 2)), ("x=0.125", 0, (1, 2))])
def test_a_slice_maps_exactly_the_particles_within_half_a_spacing_of_its_plane(
        blast_3d, plane, normal, drawn):
    data = _last_snapshot(blast_3d)
    level = float(plane.split("=")[1])
    selected = _within_half_a_spacing(data, [(normal, level)])
    # One lattice plane, not a projection of the ball.
    assert 40 < selected.sum() < len(selected) / 4
    figure, default = snapshot_figure(blast_3d, ["rho"], slice=plane)
    try:
        (axis,) = _maps(figure)
        (image,) = axis.collections
        np.testing.assert_array_equal(image.get_offsets(),
                                      data.state.positions[selected][:, list(drawn)])
        np.testing.assert_array_equal(image.get_array(), data.primitive("rho")[selected])
        assert (axis.get_xlabel(), axis.get_ylabel()) == tuple("xyz"[a] for a in drawn)
        assert axis.get_title().endswith(f", slice {plane.replace('=', ' = ')}")
    finally:
        plt.close(figure)
    assert default.name == f"snapshot_0001_rho_slice_{plane.replace('=', '')}.png"


def test_markers_span_each_particles_spacing_v_to_the_one_over_d(blast_3d, ep1_runs):
    for run, slice, exponent in ((blast_3d, "z=0.125", 1 / 3), (ep1_runs[0], None, 1 / 2)):
        data = _last_snapshot(run)
        selected = (_within_half_a_spacing(data, [(2, 0.125)]) if slice
                    else np.ones(len(data.state.volumes), bool))
        volumes = data.state.volumes[selected]
        figure, _ = snapshot_figure(run, ["rho"], slice=slice)
        try:
            diameters = np.sqrt(_maps(figure)[0].collections[0].get_sizes())
        finally:
            plt.close(figure)
        assert np.ptp(volumes) > 0.01 * volumes.mean()  # so that the exponent shows
        ratio = diameters / volumes ** exponent
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)


def test_slices_of_several_snapshots_share_one_colour_scale_per_field(blast_3d):
    runs = [f"{blast_3d}/snapshot_0000.h5", f"{blast_3d}/snapshot_0001.h5"]
    counts = [_within_half_a_spacing(_last_snapshot(run), [(2, 0.125)]).sum() for run in runs]
    figure, default = snapshot_figure(runs, ["rho", "p"], slice="z=0.125")
    try:
        maps = _maps(figure)
        assert len(maps) == 4 and figure.get_suptitle().endswith(", slice z = 0.125")
        assert [len(axis.collections[0].get_offsets()) for axis in maps] == counts * 2
        limits = [axis.collections[0].get_clim() for axis in maps]
        assert limits[0] == limits[1] and limits[2] == limits[3]
        assert [(axis.get_xlabel(), axis.get_ylabel()) for axis in maps[2:]] == \
            [("x", "y"), ("x", "")]
    finally:
        plt.close(figure)
    assert default.name == "comparison_rho_p_slice_z0.125.png"


def test_a_3d_cut_draws_the_particles_on_its_line_and_the_reference_along_it(blast_3d):
    data = _last_snapshot(blast_3d)
    selected = _within_half_a_spacing(data, [(1, 0.125), (2, -0.125)])
    assert 4 < selected.sum() < 20  # one lattice line across the ball
    figure, default = snapshot_figure(blast_3d, ["rho"], "z=-0.125,y=0.125")
    try:
        (axis,) = figure.axes
        assert _legend(axis) == ["sphfv", "reference"] and axis.get_xlabel() == "x"
        run, reference = axis.get_lines()
        x = data.state.positions[selected, 0]
        np.testing.assert_array_equal(run.get_xdata(), np.sort(x))
        np.testing.assert_array_equal(run.get_ydata(),
                                      data.primitive("rho")[selected][np.argsort(x)])
        # The reference is the radial solution on the line itself, at y = 0.125 and
        # z = -0.125, not on the x axis.
        line = reference.get_xdata()
        points = np.column_stack([line, np.full_like(line, 0.125), np.full_like(line, -0.125)])
        np.testing.assert_array_equal(reference.get_ydata(), reference_for(data, points)["rho"])
        on_axis = reference_for(data, np.column_stack([line, 0 * line, 0 * line]))["rho"]
        assert not np.allclose(reference.get_ydata(), on_axis)
    finally:
        plt.close(figure)
    assert default.name == "snapshot_0001_rho_cut_y0.125_z-0.125.png"


def test_a_slice_and_a_3d_cut_write_pngs_with_their_suffixes(blast_3d, tmp_path, capsys):
    for option, value, name in (("--slice", "z=0.125", "snapshot_0001_rho_slice_z0.125.png"),
                                ("--cut", "y=0.125,z=0.125",
                                 "snapshot_0001_rho_cut_y0.125_z0.125.png")):
        assert main(["plot", blast_3d, option, value, "-o", str(tmp_path)]) == 0
        assert capsys.readouterr().out.strip() == str(tmp_path / name)
        assert (tmp_path / name).read_bytes()[:8] == PNG


@pytest.mark.parametrize("arguments, message", [
    ([], "a 3D snapshot is drawn on a plane or a line: give --slice AXIS=VALUE (a map of "
         "that plane) or --cut A=V,B=W (a line along the third axis)"),
    (["--slice", "z=0.125", "--cut", "y=0.125,z=0.125"],
     "--slice 'z=0.125' and --cut 'y=0.125,z=0.125' together: give one"),
    (["--slice", "w=0"], "--slice 'w=0': expected AXIS=VALUE with AXIS in x, y, z and VALUE "
                         "a finite number"),
    (["--slice", "z=nan"], "--slice 'z=nan': expected AXIS=VALUE"),
    (["--slice", "z=0.125,y=0"], "--slice 'z=0.125,y=0': expected AXIS=VALUE"),
    (["--cut", "y=0.125"], "--cut 'y=0.125': expected A=V,B=W with two different axes A, B "
                           "in x, y, z (the line runs along the third) and V, W finite"),
    (["--cut", "y=0.125,y=0.375"], "--cut 'y=0.125,y=0.375': expected A=V,B=W"),
    (["--cut", "y=0.125,z=inf"], "--cut 'y=0.125,z=inf': expected A=V,B=W"),
    (["--cut", "y=0.125,w=0"], "--cut 'y=0.125,w=0': expected A=V,B=W"),
    # The lattice has no plane at z = 0: the message offers the nearest particle's.
    (["--slice", "z=0"], "--slice 'z=0': no particle of the snapshot within half a spacing "
                         "(0.1249) of the plane z = 0; valid: values near the particles', "
                         "e.g. z=-0.125"),
    (["--slice", "x=9"], "--slice 'x=9': no particle of the snapshot"),
    (["--cut", "y=0,z=0"], "--cut 'y=0,z=0': no particle of the snapshot within half a "
                           "spacing (0.1249) of the line y = 0, z = 0; valid: values near"),
])
def test_bad_3d_plot_input_exits_with_status_2_and_one_line(blast_3d, tmp_path, capsys,
                                                            arguments, message):
    output = tmp_path / "x.png"
    assert main(["plot", blast_3d, *arguments, "-o", str(output)]) == 2
    assert message in _one_line_error(capsys)
    assert not output.exists()


def test_a_slice_of_a_1d_or_2d_snapshot_is_refused(ep1_runs, sod_run, capsys):
    assert main(["plot", ep1_runs[0], "--slice", "z=0"]) == 2
    assert "--slice 'z=0': a 2D snapshot has no plane to slice (--slice is for 3D " \
        "snapshots); leave out --slice" in _one_line_error(capsys)
    assert main(["plot", sod_run, "--slice", "z=0"]) == 2
    assert "a 1D snapshot has no plane to slice" in _one_line_error(capsys)
    with pytest.raises(ConfigError, match="no plane to slice"):
        plot_snapshots(ep1_runs, slice="x=0")
