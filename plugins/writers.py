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

import io
import json
import os
import re
import tempfile
from pathlib import Path

import h5py
import numpy as np

from ..core.errors import ConfigError, OutputError
from ..core.hookspecs import hookimpl
from ..core.interfaces import Snapshot, Writer
from ..core.state import ParticleState

SNAPSHOT_PATTERN = re.compile(r"snapshot_(\d{4,})\.h5$")


def snapshot_name(index: int) -> str:
    return f"snapshot_{index:04d}.h5"


def snapshot_image(snapshot: Snapshot) -> bytes:
    """The bytes of one snapshot file, built in memory. write_snapshot_file then writes
    them with plain writes, so that a full disk or a file-size limit fails there, as an
    OSError with its errno (ENOSPC, EFBIG): inside HDF5 the same failure surfaces as a
    RuntimeError, tracebacks printed by h5py's finalisers, and a crash at exit."""
    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as f:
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
    return buffer.getvalue()


def write_snapshot_file(path: Path, snapshot: Snapshot) -> None:
    """Write one snapshot to ``path`` atomically (temporary file, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    image = snapshot_image(snapshot)
    # Created with mode 0666 less the umask, as any file the user writes (mkstemp's 0600
    # would not honour it); the random part keeps concurrent writers apart.
    temporary = str(path.parent / f"{path.name}{os.urandom(8).hex()}.tmp")
    try:
        with open(temporary, "xb") as stream:
            stream.write(image)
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
    # Mode 0666 less the umask, as in write_snapshot_file.
    temporary = directory / f"snapshots{os.urandom(8).hex()}.tmp"
    try:
        with open(temporary, "x") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return path


#: What every snapshot file holds (write_snapshot_file), besides the group
#: ``primitive``; HDF5.read refuses a file without them.
ARRAYS = ("position", "volume", "conserved", "id")
ATTRIBUTES = ("time", "step", "index", "variables", "primitive_variables", "config")


class HDF5(Writer):
    """HDF5 snapshots (h5py), one file per output time, with an XDMF time series."""

    name = "hdf5"
    suffix = ".h5"

    def __init__(self, parameters=None, directory="output"):
        super().__init__(parameters, directory)
        self._entries: dict[int, tuple] = {}

    def resume(self, up_to_index: int) -> None:
        """Take the snapshots already in the directory, up to ``up_to_index``, into the
        XDMF series (a restarted run continues its predecessor's series)."""
        for index, path in self.series(self.directory).items():
            if index > up_to_index:
                continue
            with h5py.File(path, "r") as f:
                self._entries[index] = (
                    Path(path).name, float(f.attrs["time"]), f["volume"].shape[0],
                    f["position"].shape[1], [str(v) for v in f.attrs["primitive_variables"]])

    def prepare(self):
        directory = Path(self.directory)
        try:
            directory.mkdir(parents=True, exist_ok=True)
            # A probe, not os.access: a read-only mount or a full quota shows only on write.
            with tempfile.TemporaryFile(dir=directory):
                pass
        except OSError as error:
            raise ConfigError(f"[output] directory {str(directory)!r} cannot be written: "
                              f"{error.strerror or error}") from None
        # What a kill -9 during a write leaves: the temporary files of write_snapshot_file
        # and write_xdmf (a complete file is only ever renamed into place).
        for pattern in ("snapshot_*.h5*.tmp", "last_good.h5*.tmp", "snapshots*.tmp"):
            for orphan in directory.glob(pattern):
                orphan.unlink(missing_ok=True)

    def write(self, snapshot, name=None):
        directory = Path(self.directory)
        path = directory / (snapshot_name(snapshot.index) if name is None else name + self.suffix)
        failed = path
        try:
            write_snapshot_file(path, snapshot)
            if name is None:
                self._entries[snapshot.index] = (
                    path.name, snapshot.state.time, snapshot.state.size,
                    snapshot.state.dimension, snapshot.primitive_variables)
                failed = directory / "snapshots.xdmf"
                write_xdmf(directory, [self._entries[k] for k in sorted(self._entries)])
        except OSError as error:
            # Files reach their names complete (renamed from a temporary), so the series
            # on disk holds complete snapshots only.
            series = self.series(str(directory))
            kept = (f"the last complete snapshot is {series[max(series)]}" if series
                    else "no snapshot was written")
            reason = " ".join(str(error.strerror or error).split())
            raise OutputError(f"writing {str(failed)!r} failed: {reason}; {kept}") from None
        return str(path)

    @classmethod
    def series(cls, directory):
        found = {}
        for path in Path(directory).glob("snapshot_*.h5"):
            match = SNAPSHOT_PATTERN.search(path.name)
            if match:
                found[int(match.group(1))] = str(path)
        return dict(sorted(found.items()))

    @classmethod
    def read(cls, path):
        try:
            with h5py.File(path, "r") as f:
                missing = [key for key in (*ARRAYS, "primitive") if key not in f]
                missing += [f"attribute {key}" for key in ATTRIBUTES if key not in f.attrs]
                if missing:
                    raise ConfigError(f"{str(path)!r} is not an sphfv snapshot: no "
                                      f"{', '.join(missing)}")
                arrays = {key: f[key][()] for key in ARRAYS}
                primitive = {name: f["primitive"][name][()] for name in f["primitive"]}
                derived = ({name: f["derived"][name][()] for name in f["derived"]}
                           if "derived" in f else {})
                attributes = {key: (value.decode() if isinstance(value, bytes) else value)
                              for key, value in f.attrs.items()}
        except ConfigError:
            raise
        except (OSError, KeyError, RuntimeError, ValueError, TypeError) as error:
            # A file that is not HDF5 gives h5py's "file signature not found"; a damaged
            # one any of these, from h5py's reading of its metadata.
            raise ConfigError(f"{str(path)!r} is not a readable HDF5 snapshot: "
                              f"{' '.join(str(error).split())}") from None
        return _validated(str(path), arrays, primitive, derived, attributes)


def _validated(path: str, arrays: dict, primitive: dict, derived: dict,
               attributes: dict) -> Snapshot:
    """A Snapshot from a file's contents, once its arrays agree with each other and
    with its attributes: a damaged file must not be read past the end of an array
    (compiled loops do not check bounds) or start a run at a meaningless time."""

    def refuse(what: str) -> ConfigError:
        return ConfigError(f"{path!r} is a damaged snapshot: {what}")

    variables = tuple(str(v) for v in np.atleast_1d(attributes.pop("variables")))
    primitive_variables = tuple(str(v) for v in np.atleast_1d(attributes.pop("primitive_variables")))
    position = arrays["position"]
    if position.ndim != 2 or position.shape[1] not in (1, 2, 3) or position.shape[0] == 0:
        raise refuse(f"position has shape {position.shape}, expected (N, d) with d in 1..3")
    count = position.shape[0]
    expected = {"volume": (count,), "conserved": (count, len(variables)), "id": (count,)}
    for key, shape in expected.items():
        if arrays[key].shape != shape:
            raise refuse(f"{key} has shape {arrays[key].shape}, expected {shape}")
    for key in ("position", "volume", "conserved"):
        if arrays[key].dtype.kind != "f" or not np.all(np.isfinite(arrays[key])):
            raise refuse(f"{key} is not all finite floating-point numbers")
    if arrays["id"].dtype.kind not in "iu" or np.unique(arrays["id"]).size != count:
        raise refuse("id is not one distinct integer per particle")
    if set(primitive) != set(primitive_variables):
        raise refuse(f"primitive datasets {sorted(primitive)} do not match the attribute "
                     f"primitive_variables {list(primitive_variables)}")
    for name, values in (*primitive.items(), *derived.items()):
        if values.shape != (count,):
            raise refuse(f"{name} has shape {values.shape}, expected ({count},)")
    time, step, index = attributes.pop("time"), attributes.pop("step"), attributes.pop("index")
    if not (np.ndim(time) == 0 and np.asarray(time).dtype.kind in "iuf"
            and np.isfinite(time) and time >= 0):
        raise refuse(f"time {time} is not a finite number >= 0")
    for key, value in (("step", step), ("index", index)):
        if not (np.ndim(value) == 0 and np.asarray(value).dtype.kind in "iu" and value >= 0):
            raise refuse(f"{key} {value} is not an integer >= 0")
    config_json = attributes.pop("config")
    try:
        parsed = json.loads(config_json)
    except (TypeError, ValueError):
        parsed = None
    if not isinstance(parsed, dict):
        raise refuse("its configuration attribute is not a JSON object")
    state = ParticleState(np.ascontiguousarray(position, float),
                          np.ascontiguousarray(arrays["volume"], float),
                          np.ascontiguousarray(arrays["conserved"], float),
                          np.ascontiguousarray(arrays["id"], np.int64), float(time), int(step))
    primitives = np.stack([primitive[name] for name in primitive_variables], axis=1)
    return Snapshot(int(index), state, variables, primitive_variables, primitives,
                    config_json, attributes, derived)


@hookimpl
def register_writers(register):
    register(HDF5)
