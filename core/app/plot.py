"""PNG plots of snapshots: 2D fields or slices of 3D ones, or cuts against the case's
reference solution; several snapshots overlaid on one cut or side by side as maps."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..interfaces import Snapshot
from ..state import particle_spacing

AXES = "xyz"


def _parse_levels(option: str, text: str, dimension: int, count: int):
    """``"y=0,z=0"`` -> ((1, 0.0), (2, 0.0)): ``count`` different axes of a
    ``dimension``-D snapshot, each with a finite value, in the order of the axes."""
    parts = text.split(",")
    pairs = {}
    for part in parts:
        match = re.fullmatch(r"\s*([xyz])\s*=\s*(\S+)\s*", part)
        try:
            value = float(match.group(2)) if match else math.nan
        except ValueError:
            value = math.nan
        if match and AXES.index(match.group(1)) < dimension and math.isfinite(value):
            pairs[AXES.index(match.group(1))] = value
    if len(parts) != count or len(pairs) != count:
        axes = ", ".join(AXES[:dimension])
        if count == 1:
            expected = f"AXIS=VALUE with AXIS in {axes} and VALUE a finite number"
        else:
            expected = (f"A=V,B=W with two different axes A, B in {axes} (the line runs "
                        f"along the third) and V, W finite numbers")
        raise ConfigError(f"{option} {text!r}: expected {expected}")
    return tuple(sorted(pairs.items()))


def parse_cut(text: str, dimension: int) -> tuple[tuple[int, float], ...]:
    """The axes a cut holds fixed, with their values: ``y=0`` in 2D -> ((1, 0.0),),
    ``y=0,z=0`` in 3D -> ((1, 0.0), (2, 0.0)); the line runs along the free axis."""
    return _parse_levels("--cut", text, dimension, dimension - 1)


def parse_slice(text: str) -> tuple[int, float]:
    """``z=0`` -> (the axis normal to the plane of a 3D slice, its value)."""
    ((axis, value),) = _parse_levels("--slice", text, 3, 1)
    return axis, value


def _stored_run(data: Snapshot, dimension: int):
    """The registry, the stored configuration and the equation of a snapshot's run."""
    from ..config import load_config
    from ..registry import default_registry

    registry = default_registry()
    config = load_config(json.loads(data.config_json), registry=registry)
    equation = registry.get("equation", config.equation.name)(config.equation.parameters,
                                                              dimension)
    return registry, config, equation


def reference_for(data: Snapshot, points: np.ndarray):
    """The snapshot's case reference at ``points``, or None."""
    registry, config, equation = _stored_run(data, points.shape[1])
    if config.case is None:
        return None
    case = registry.get("case", config.case.name)(config.case.parameters, config.case.dx)
    return case.reference(equation, data.state.time, points)


def default_fields(data: Snapshot) -> list[str]:
    """What a plot of snapshot ``data`` shows without ``--field``: the plot fields its
    equation declares (``Equation.plot_fields``, by default the first primitive
    variable), or the snapshot's first primitive variable when its run cannot be
    composed here (a plugin of the run not installed)."""
    try:
        _, _, equation = _stored_run(data, data.state.positions.shape[1])
    except ConfigError:
        return list(data.primitive_variables[:1])
    return list(equation.plot_fields)


MARKERS = "os^vD<>px*+"


def describe_run(config: dict) -> str:
    """A short legend label from a snapshot's stored configuration (its JSON as a dict):
    the integrator and the scheme, e.g. ``"ader, mls-weno M=2"``, ``"rk3, first-order"``
    or ``"rk3, standard-sph"``."""
    integrator = config.get("integrator", {}).get("name", "rk3")
    scheme = config.get("scheme", {}).get("name", "vila")
    if scheme != "vila":
        return f"{integrator}, {scheme}"
    reconstruction = config.get("reconstruction", {})
    method = reconstruction.get("name", "first-order")
    if "order" in reconstruction:
        method += f" M={reconstruction['order']}"
    return f"{integrator}, {method}"


def default_labels(paths: list[Path], snapshots: list[Snapshot]) -> list[str]:
    """:func:`describe_run` of each snapshot; where two would be the same, the particle
    spacing, then the time, then the snapshot's directory and name are added to tell
    them apart."""
    configs = [json.loads(data.config_json) for data in snapshots]
    labels = [describe_run(config) for config in configs]

    def spacing(index):
        dx = (configs[index].get("case") or {}).get("dx")
        return f"dx={dx:g}" if dx is not None else ""

    def time(index):
        return f"t={snapshots[index].state.time:.4g}"

    def name(index):
        return f"{paths[index].parent.name}/{paths[index].name}"

    for extra in (spacing, time, name):
        groups: dict[str, list[int]] = {}
        for index, label in enumerate(labels):
            groups.setdefault(label, []).append(index)
        for members in groups.values():
            values = [extra(index) for index in members]
            if len(members) > 1 and len(set(values)) > 1:
                for index, value in zip(members, values):
                    if value:
                        labels[index] += f", {value}"
    return labels


def _near(data: Snapshot, fixed, option: str, what: str, where: str) -> np.ndarray:
    """The mask of the particles within half the median particle spacing of every
    (axis, level) in ``fixed``; none is a ConfigError suggesting the nearest particle's
    coordinates, since lattices often have no particle on a round value (ep1-3d's
    cubic lattice has its planes at +-dx/2, none at 0)."""
    positions, volumes = data.state.positions, data.state.volumes
    half = 0.5 * np.median(particle_spacing(volumes, positions.shape[1]))
    distance = np.max([np.abs(positions[:, axis] - level) for axis, level in fixed], axis=0)
    selected = distance <= half
    if not selected.any():
        nearest = positions[np.argmin(distance)]
        valid = ",".join(f"{AXES[axis]}={nearest[axis]:.4g}" for axis, _ in fixed)
        raise ConfigError(f"{option}: no particle of {where} within half a spacing "
                          f"({half:.4g}) of {what}; valid: values near the particles', "
                          f"e.g. {valid} (the nearest particle's)")
    return selected


def _levels(fixed) -> str:
    return ", ".join(f"{AXES[axis]} = {level:g}" for axis, level in fixed)


def _cut_selection(data: Snapshot, cut: str | None, where: str):
    """The particles a line plot shows: (axis along the line, mask, the fixed
    (axis, level) pairs, file-name suffix)."""
    dimension = data.state.positions.shape[1]
    if dimension == 1:
        if cut is not None:
            raise ConfigError(f"--cut {cut!r}: a 1D snapshot is already a line along x; "
                              f"leave out --cut")
        return 0, np.ones(len(data.state.volumes), bool), (), ""
    fixed = parse_cut(cut, dimension)
    (along,) = set(range(dimension)) - {axis for axis, _ in fixed}
    selected = _near(data, fixed, f"--cut {cut!r}", f"the line {_levels(fixed)}", where)
    suffix = "_cut_" + "_".join(f"{AXES[axis]}{level:g}" for axis, level in fixed)
    return along, selected, fixed, suffix


def _slice_selection(data: Snapshot, slice: str | None, where: str):
    """The particles a map shows: (the two drawn axes, mask, title addition, file-name
    suffix); in 2D all of them, on x and y."""
    if slice is None:
        return (0, 1), np.ones(len(data.state.volumes), bool), "", ""
    normal, level = parse_slice(slice)
    plane = _levels(((normal, level),))
    selected = _near(data, ((normal, level),), f"--slice {slice!r}", f"the plane {plane}",
                     where)
    drawn = tuple(axis for axis in range(3) if axis != normal)
    return drawn, selected, f", slice {plane}", f"_slice_{AXES[normal]}{level:g}"


def _times(snapshots: list[Snapshot]) -> str:
    times = [f"{data.state.time:.4g}" for data in snapshots]
    return ", ".join(dict.fromkeys(times))


def _fill_spacing(figure, markers) -> None:
    """Size each particle's marker to its own spacing V^(1/d) on the drawn axes, so that
    a map has no gaps where the particles have spread apart. ``markers``: (axis,
    scatter, spacings) per map; the figure is laid out once for all of them."""
    figure.canvas.draw()
    for axis, image, spacings in markers:
        width_points = axis.get_window_extent().width * 72.0 / figure.dpi
        lower, upper = axis.get_xlim()
        per_unit = width_points / (upper - lower)
        image.set_sizes((1.05 * spacings * per_unit) ** 2)


def snapshot_figure(paths, fields=None, cut: str | None = None,
                    labels: list[str] | None = None, slice: str | None = None):
    """The figure :func:`plot_snapshots` saves, and the PNG path it defaults to.

    ``paths`` are snapshot files or run directories (their last snapshot); ``fields``
    primitive variables, by default the first snapshot's :func:`default_fields`. In 1D, or
    with ``cut`` (2D ``"y=0"``, 3D ``"y=0,z=0"``: the particles within half a particle
    spacing of that line), every snapshot is drawn against the free coordinate with its
    own marker and colour and legend label, the first snapshot's case reference once as
    a black line, one panel per field (stacked). In 2D without a cut, and in 3D with
    ``slice`` (``"z=0"``: the particles within half a spacing of that plane, drawn on
    the two other axes): a grid of coloured maps, rows = fields, columns = snapshots,
    one colour scale per field. A 3D snapshot needs ``slice`` or ``cut``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize

    from ..registry import default_registry

    if isinstance(paths, (str, Path)):
        paths = [paths]
    if not paths:
        raise ConfigError("no snapshot given")
    if labels is not None and len(labels) != len(paths):
        raise ConfigError(f"--label given {len(labels)} time(s) for {len(paths)} "
                          f"snapshot(s): give one per snapshot, in the same order, or none")
    if slice is not None and cut is not None:
        raise ConfigError(f"--slice {slice!r} and --cut {cut!r} together: give one, --slice "
                          f"AXIS=VALUE for a map of a plane or --cut A=V,B=W for a line")
    registry = default_registry()
    paths = [Path(registry.latest_snapshot(path)) for path in paths]
    snapshots = [registry.snapshot_reader(path).read(str(path)) for path in paths]
    fields = [fields] if isinstance(fields, str) else list(fields or default_fields(snapshots[0]))
    single = len(paths) == 1
    dimensions = [data.state.positions.shape[1] for data in snapshots]
    if len(set(dimensions)) > 1:
        found = ", ".join(f"{str(path)!r} {d}D" for path, d in zip(paths, dimensions))
        raise ConfigError(f"snapshots of different dimensions cannot share a plot: {found}")
    dimension = dimensions[0]
    if slice is not None and dimension < 3:
        raise ConfigError(f"--slice {slice!r}: a {dimension}D snapshot has no plane to slice "
                          f"(--slice is for 3D snapshots); leave out --slice")
    if dimension == 3 and slice is None and cut is None:
        raise ConfigError("a 3D snapshot is drawn on a plane or a line: give --slice "
                          "AXIS=VALUE (a map of that plane) or --cut A=V,B=W (a line "
                          "along the third axis)")
    wheres = ["the snapshot" if single else repr(str(path)) for path in paths]
    for field in fields:
        for where, data in zip(wheres, snapshots):
            if field not in data.primitive_variables:
                raise ConfigError(f"--field {field!r}: not in {where}; valid: "
                                  f"{', '.join(data.primitive_variables)}")
    if single:
        names = [labels[0] if labels else paths[0].name]
    else:
        names = labels if labels is not None else default_labels(paths, snapshots)
    time = _times(snapshots)
    suffix = "_".join(fields)

    if dimension == 1 or cut is not None:
        selections = [_cut_selection(data, cut, where)
                      for data, where in zip(snapshots, wheres)]
        along, _, fixed, cut_suffix = selections[0]
        suffix += cut_suffix
        figure, axes = plt.subplots(len(fields), 1, figsize=(7, 5 if len(fields) == 1
                                    else 3.6 * len(fields)), dpi=120, sharex=True,
                                    squeeze=False)
        xs = [data.state.positions[selected, along] for data, (_, selected, *_) in
              zip(snapshots, selections)]
        every = np.concatenate(xs)
        line = np.linspace(every.min(), every.max(), 2000) if every.size else np.zeros(0)
        points = np.zeros((line.size, dimension))
        points[:, along] = line
        for axis, level in fixed:
            points[:, axis] = level
        reference = reference_for(snapshots[0], points) if line.size else None
        for field, axis in zip(fields, axes[:, 0]):
            for index, (data, x, (_, selected, *_)) in enumerate(zip(snapshots, xs,
                                                                     selections)):
                order = np.argsort(x)
                y = data.primitive(field)[selected][order]
                if single:
                    axis.plot(x[order], y, "o", ms=2.5, label=labels[0] if labels else "sphfv")
                else:
                    axis.plot(x[order], y, MARKERS[index % len(MARKERS)], ms=3.5,
                              mfc="none", mew=0.8, color=f"C{index % 10}", label=names[index])
            if reference is not None and field in reference:
                axis.plot(line, reference[field], "-", lw=1.2, color="k", label="reference")
            axis.set_ylabel(field)
            axis.legend()
            axis.set_title(f"{names[0]}: {field} at t = {time}" if single
                           else f"{field} at t = {time}")
        axes[-1, 0].set_xlabel(AXES[along])
    elif single and len(fields) == 1:
        data, field = snapshots[0], fields[0]
        (horizontal, vertical), selected, plane, slice_suffix = _slice_selection(
            data, slice, wheres[0])
        suffix += slice_suffix
        positions = data.state.positions[selected]
        figure, axis = plt.subplots(figsize=(7, 5), dpi=120)
        image = axis.scatter(positions[:, horizontal], positions[:, vertical],
                             c=data.primitive(field)[selected], s=1.0, cmap="viridis",
                             linewidths=0)
        axis.set_aspect("equal")
        spacings = particle_spacing(data.state.volumes, dimension)[selected]
        _fill_spacing(figure, [(axis, image, spacings)])
        axis.set_xlabel(AXES[horizontal])
        axis.set_ylabel(AXES[vertical])
        figure.colorbar(image, ax=axis, label=field)
        axis.set_title(f"{names[0]}: {field} at t = {time}{plane}")
    else:
        selections = [_slice_selection(data, slice, where)
                      for data, where in zip(snapshots, wheres)]
        (horizontal, vertical), _, plane, slice_suffix = selections[0]
        suffix += slice_suffix
        rows, columns = len(fields), len(snapshots)
        markers = []
        figure, axes = plt.subplots(rows, columns, figsize=(3.8 * columns + 1.4, 3.6 * rows),
                                    dpi=120, sharex=True, sharey=True, squeeze=False,
                                    layout="constrained")
        for row, field in enumerate(fields):
            values = [data.primitive(field)[selected]
                      for data, (_, selected, *_) in zip(snapshots, selections)]
            norm = Normalize(min(float(v.min()) for v in values),
                             max(float(v.max()) for v in values))
            for column, (data, (_, selected, *_)) in enumerate(zip(snapshots, selections)):
                axis = axes[row, column]
                positions = data.state.positions[selected]
                image = axis.scatter(positions[:, horizontal], positions[:, vertical],
                                     c=values[column], s=1.0, cmap="viridis", norm=norm,
                                     linewidths=0)
                axis.set_aspect("equal")
                spacings = particle_spacing(data.state.volumes, dimension)[selected]
                markers.append((axis, image, spacings))
                axis.set_title(names[column] if rows == 1 else f"{names[column]}: {field}")
                if row == rows - 1:
                    axis.set_xlabel(AXES[horizontal])
                if column == 0:
                    axis.set_ylabel(AXES[vertical])
            figure.colorbar(image, ax=list(axes[row, :]), label=field)
        figure.suptitle(f"t = {time}{plane}")
        _fill_spacing(figure, markers)
    if single:
        default = paths[0].with_name(f"{paths[0].stem}_{suffix}.png")
    else:
        default = paths[0].with_name(f"comparison_{suffix}.png")
    return figure, default


def plot_snapshots(paths, fields=None, cut: str | None = None,
                   output: str | Path | None = None, labels: list[str] | None = None,
                   slice: str | None = None) -> Path:
    """Write the PNG of :func:`snapshot_figure` and return its path.

    Default path: ``SNAPSHOT_FIELD[_cut_y0|_slice_z0].png`` beside a single snapshot, or
    ``comparison_FIELDS[_cut_y0|_slice_z0].png`` beside the first of several (a 3D
    cut: ``_cut_y0_z0``); ``output`` a ``.png`` path or a directory (the default name
    in it).
    """
    import matplotlib.pyplot as plt

    output = Path(output) if output else None
    if output is not None and not output.is_dir() and output.suffix.lower() != ".png":
        raise ConfigError(f"-o {str(output)!r}: the plot is a PNG; give a name ending in "
                          f".png or a directory")
    figure, default = snapshot_figure(paths, fields, cut, labels, slice)
    if output is None:
        output = default
    elif output.is_dir():
        output = output / default.name
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(output, bbox_inches="tight")
    except OSError as error:
        raise ConfigError(f"-o {str(output)!r}: {error.strerror or error}") from None
    finally:
        plt.close(figure)
    return output


def plot_snapshot(path: str | Path, field: str | None = None, cut: str | None = None,
                  output: str | Path | None = None, slice: str | None = None) -> Path:
    """Write a PNG of ``field`` (default: the equation's :func:`default_fields`) and
    return its path.

    In 1D, or with ``cut`` (``"y=0"``, in 3D ``"y=0,z=0"``: the particles within half a
    particle spacing of that line), the field is plotted against the free coordinate
    together with the case's reference solution when it has one; in 2D without a cut,
    and in 3D with ``slice`` (``"z=0"``: the particles within half a spacing of that
    plane), as a coloured map.
    """
    return plot_snapshots([path], None if field is None else [field], cut, output,
                          slice=slice)
