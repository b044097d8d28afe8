"""PNG plots of snapshots: a 2D field, or a cut against the case's reference solution."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from .errors import ConfigError
from .state import particle_spacing

AXES = "xyz"


def latest_snapshot(path: str | Path) -> Path:
    """``path`` itself, or the last ``snapshot_NNNN.h5`` of a directory."""
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("snapshot_*.h5"))
        if not files:
            raise ConfigError(f"no snapshot_*.h5 in {str(path)!r}")
        return files[-1]
    if not path.is_file():
        raise ConfigError(f"snapshot {str(path)!r} does not exist")
    return path


def parse_cut(text: str, dimension: int) -> tuple[int, float]:
    """``y=0`` -> (axis held fixed, value)."""
    match = re.fullmatch(r"\s*([xyz])\s*=\s*([-+0-9.eE]+)\s*", text)
    if not match or AXES.index(match.group(1)) >= dimension:
        raise ConfigError(f"--cut {text!r}: expected AXIS=VALUE with AXIS in "
                          f"{', '.join(AXES[:dimension])}")
    return AXES.index(match.group(1)), float(match.group(2))


def reference_for(data: dict, points: np.ndarray):
    """The snapshot's case reference at ``points``, or None."""
    from .config import load_config
    from .registry import default_registry

    registry = default_registry()
    config = load_config(json.loads(data["attributes"]["config"]), registry=registry)
    if config.case is None:
        return None
    case = registry.get("case", config.case.name)(config.case.parameters, config.case.dx)
    equation = registry.get("equation", config.equation.name)(config.equation.parameters,
                                                              points.shape[1])
    return case.reference(equation, float(data["attributes"]["time"]), points)


def plot_snapshot(path: str | Path, field: str = "rho", cut: str | None = None,
                  output: str | Path | None = None) -> Path:
    """Write a PNG of ``field`` and return its path.

    In 1D, or with ``cut`` (``"y=0"``: the particles within half a particle spacing of
    that line), the field is plotted against the free coordinate together with the
    case's reference solution when it has one; in 2D without a cut, as a coloured map.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plugins.writers import read_snapshot

    path = latest_snapshot(path)
    data = read_snapshot(path)
    positions, volumes = data["position"], data["volume"]
    dimension = positions.shape[1]
    if field not in data["primitive"]:
        raise ConfigError(f"--field {field!r}: not in the snapshot; valid: "
                          f"{', '.join(data['primitive'])}")
    values = data["primitive"][field]
    time = float(data["attributes"]["time"])
    figure, axis = plt.subplots(figsize=(7, 5), dpi=120)
    suffix = field
    if dimension == 1 or cut is not None:
        if dimension == 1:
            along, selected = 0, np.ones(len(values), bool)
        else:
            fixed, level = parse_cut(cut, dimension)
            spacing = np.median(particle_spacing(volumes, dimension))
            selected = np.abs(positions[:, fixed] - level) <= 0.5 * spacing
            if dimension > 2:
                raise ConfigError("--cut on 3D snapshots is not supported yet")
            along = 1 - fixed
            suffix += f"_cut_{AXES[fixed]}{level:g}"
        x = positions[selected, along]
        order = np.argsort(x)
        axis.plot(x[order], values[selected][order], "o", ms=2.5, label="sphfv")
        line = np.linspace(x.min(), x.max(), 2000) if x.size else np.zeros(0)
        points = np.zeros((line.size, dimension))
        points[:, along] = line
        if dimension > 1:
            points[:, 1 - along] = level
        reference = reference_for(data, points) if line.size else None
        if reference is not None and field in reference:
            axis.plot(line, reference[field], "-", lw=1.2, color="k", label="reference")
        axis.set_xlabel(AXES[along])
        axis.set_ylabel(field)
        axis.legend()
    else:
        size = 4.0 * (volumes / volumes.max()) ** 0.5
        image = axis.scatter(positions[:, 0], positions[:, 1], c=values, s=size,
                             cmap="viridis", linewidths=0)
        axis.set_aspect("equal")
        axis.set_xlabel("x")
        axis.set_ylabel("y")
        figure.colorbar(image, ax=axis, label=field)
    axis.set_title(f"{path.name}: {field} at t = {time:.4g}")
    output = Path(output) if output else path.with_name(f"{path.stem}_{suffix}.png")
    figure.savefig(output, bbox_inches="tight")
    plt.close(figure)
    return output
