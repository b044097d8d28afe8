"""Snapshot writers: HDF5 files with an XDMF index for ParaView and VisIt.

Each snapshot ``snapshot_NNNN.h5`` holds ``position (N, d)``, ``volume (N,)``,
``conserved (N, nvar)``, ``id (N,)`` and one dataset per primitive variable in group
``primitive/``, derived per-particle diagnostics (the divergence of B in MHD) in
``derived/``; root attributes ``time``, ``step``, ``index``, ``variables``,
``primitive_variables`` and ``config`` (the whole run configuration as JSON), plus what
restart needs (``next_output_time``). Every file is written to a temporary name and
renamed, so a snapshot on disk is always complete. ``snapshots.xdmf`` beside them lists
the series with its times.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import h5py
import numpy as np

from ..core.errors import ConfigError
from ..core.hookspecs import hookimpl
from ..core.interfaces import Snapshot, Writer

SNAPSHOT_PATTERN = re.compile(r"snapshot_(\d{4,})\.h5$")


def snapshot_name(index: int) -> str:
    return f"snapshot_{index:04d}.h5"


def write_snapshot_file(path: Path, snapshot: Snapshot) -> None:
    """Write one snapshot to ``path`` atomically (temporary file, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(handle)
    try:
        with h5py.File(temporary, "w") as f:
            state = snapshot.state
            f.create_dataset("position", data=state.positions)
            f.create_dataset("volume", data=state.volumes)
            f.create_dataset("conserved", data=state.conserved)
            f.create_dataset("id", data=state.ids)
            group = f.create_group("primitive")
            for k, name in enumerate(snapshot.primitive_variables):
                group.create_dataset(name, data=snapshot.primitives[:, k])
            if snapshot.derived:
                derived = f.create_group("derived")
                for name, values in snapshot.derived.items():
                    derived.create_dataset(name, data=values)
            f.attrs["time"] = state.time
            f.attrs["step"] = state.step
            f.attrs["index"] = snapshot.index
            f.attrs["variables"] = list(snapshot.variables)
            f.attrs["primitive_variables"] = list(snapshot.primitive_variables)
            f.attrs["config"] = snapshot.config_json
            for key, value in snapshot.attributes.items():
                f.attrs[key] = value
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _xdmf_grid(name: str, time: float, count: int, dimension: int,
               primitive_variables) -> str:
    shape = f"{count} {dimension}"
    if dimension == 1:
        geometry = (f'<Geometry GeometryType="X_Y_Z">'
                    f'<DataItem Dimensions="{count}" Format="HDF" NumberType="Float" Precision="8">'
                    f'{name}:/position</DataItem>'
                    f'<DataItem ItemType="Function" Function="0*$0" Dimensions="{count}">'
                    f'<DataItem Dimensions="{count}" Format="HDF" NumberType="Float" Precision="8">'
                    f'{name}:/volume</DataItem></DataItem>'
                    f'<DataItem ItemType="Function" Function="0*$0" Dimensions="{count}">'
                    f'<DataItem Dimensions="{count}" Format="HDF" NumberType="Float" Precision="8">'
                    f'{name}:/volume</DataItem></DataItem></Geometry>')
    else:
        kind = "XY" if dimension == 2 else "XYZ"
        geometry = (f'<Geometry GeometryType="{kind}"><DataItem Dimensions="{shape}" '
                    f'Format="HDF" NumberType="Float" Precision="8">{name}:/position'
                    f'</DataItem></Geometry>')
    attributes = [("volume", f"{name}:/volume")] + [
        (v, f"{name}:/primitive/{v}") for v in primitive_variables]
    items = "".join(
        f'<Attribute Name="{label}" AttributeType="Scalar" Center="Node">'
        f'<DataItem Dimensions="{count}" Format="HDF" NumberType="Float" Precision="8">'
        f'{path}</DataItem></Attribute>' for label, path in attributes)
    return (f'<Grid Name="particles" GridType="Uniform"><Time Value="{time!r}"/>'
            f'<Topology TopologyType="Polyvertex" NumberOfElements="{count}"/>'
            f'{geometry}{items}</Grid>')


def write_xdmf(directory: Path, entries) -> Path:
    """``snapshots.xdmf``: a temporal collection of ``entries``
    ``(file name, time, count, dimension, primitive variables)``."""
    grids = "\n".join(_xdmf_grid(*entry) for entry in entries)
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
            '<Grid Name="series" GridType="Collection" CollectionType="Temporal">\n'
            f"{grids}\n</Grid></Domain></Xdmf>\n")
    path = directory / "snapshots.xdmf"
    handle, temporary = tempfile.mkstemp(dir=directory, prefix="snapshots", suffix=".tmp")
    with os.fdopen(handle, "w") as stream:
        stream.write(text)
    os.replace(temporary, path)
    return path


class HDF5(Writer):
    """HDF5 snapshots (h5py), one file per output time, with an XDMF time series."""

    name = "hdf5"

    def __init__(self, parameters=None, directory="output"):
        super().__init__(parameters, directory)
        self._entries: dict[int, tuple] = {}

    def resume(self, up_to_index: int) -> None:
        """Take the snapshots already in the directory, up to ``up_to_index``, into the
        XDMF series (a restarted run continues its predecessor's series)."""
        for path in sorted(Path(self.directory).glob("snapshot_*.h5")):
            match = SNAPSHOT_PATTERN.search(path.name)
            if not match or int(match.group(1)) > up_to_index:
                continue
            with h5py.File(path, "r") as f:
                self._entries[int(match.group(1))] = (
                    path.name, float(f.attrs["time"]), f["volume"].shape[0],
                    f["position"].shape[1], [str(v) for v in f.attrs["primitive_variables"]])

    def write(self, snapshot):
        directory = Path(self.directory)
        path = directory / snapshot_name(snapshot.index)
        write_snapshot_file(path, snapshot)
        self._entries[snapshot.index] = (path.name, snapshot.state.time, snapshot.state.size,
                                         snapshot.state.dimension, snapshot.primitive_variables)
        write_xdmf(directory, [self._entries[k] for k in sorted(self._entries)])
        return str(path)


#: What every snapshot file holds (write_snapshot_file), besides the group
#: ``primitive``; read_snapshot refuses a file without them.
ARRAYS = ("position", "volume", "conserved", "id")
ATTRIBUTES = ("time", "step", "index", "variables", "primitive_variables", "config")


def read_snapshot(path: str | Path) -> dict:
    """The arrays and attributes of a snapshot file, as a dict of numpy arrays/values.
    A file that is not HDF5, or lacks what a snapshot holds, is a ConfigError."""
    try:
        with h5py.File(path, "r") as f:
            missing = [key for key in (*ARRAYS, "primitive") if key not in f]
            missing += [f"attribute {key}" for key in ATTRIBUTES if key not in f.attrs]
            if missing:
                raise ConfigError(f"{str(path)!r} is not an sphfv snapshot: no "
                                  f"{', '.join(missing)}")
            data = {key: f[key][()] for key in ARRAYS}
            data["primitive"] = {name: f["primitive"][name][()] for name in f["primitive"]}
            data["derived"] = ({name: f["derived"][name][()] for name in f["derived"]}
                               if "derived" in f else {})
            data["attributes"] = {key: (value.decode() if isinstance(value, bytes) else value)
                                  for key, value in f.attrs.items()}
    except OSError as error:
        # h5py's message for a file that is not HDF5: "Unable to synchronously open
        # file (file signature not found)".
        raise ConfigError(f"{str(path)!r} is not a readable HDF5 snapshot: {error}") from None
    for key in ("variables", "primitive_variables"):
        data["attributes"][key] = [str(v) for v in np.atleast_1d(data["attributes"][key])]
    return data


@hookimpl
def register_writers(register):
    register(HDF5)
