"""The HDF5 run file (grid, final fields, snapshots, particle histories, optional extra groups
such as the budget ledger, and provenance attributes): :func:`write_run`, :func:`read_run`.

Storage convention: solver arrays are indexed ``[i, j, k]`` (x, y, z).  In
HDF5 every 3-D field is stored transposed to ``(nz, ny, nx)`` (x varies
fastest, as XDMF/ParaView expect) and tagged with the dataset attribute
``layout = "zyx"``; the readers transpose such datasets back to ``[i, j, k]``.
"""

from __future__ import annotations

import contextlib
import json
import os
import types

import h5py
import numpy as np

from .atomic import atomic_output, hdf5_output
from .provenance import _read_attrs, _set_attrs, write_provenance_attrs

RUN_FORMAT = "rollsphere-run-1"
ZYX = "zyx"

GRID_ATTRS = ("nx", "ny", "nz", "lx", "ly", "lz", "dx", "dy", "dz")
GRID_ARRAYS = ("x_centre", "y_centre", "z_centre", "x_face", "y_face", "z_face")
# Root groups with a fixed meaning, and keys of the read_run result that an
# extra group must not shadow.
RESERVED_NAMES = frozenset(
    {"grid", "fields", "snapshots", "particles", "time", "attrs", "scene", "centred",
     "particle_position"}
)


class RunFileError(Exception):
    """A run file could not be read; ``str()`` is ``"<path>: <reason>"`` on one line."""

    def __init__(self, path, reason):
        self.path = str(path)
        self.reason = " ".join(str(reason).split())
        super().__init__(self.path, self.reason)

    def __str__(self):
        return f"{self.path}: {self.reason}"


# --------------------------------------------------------------------------
# HDF5 writing
# --------------------------------------------------------------------------

def _as_stored(a):
    """Float arrays as float64; other dtypes (ints, strings) unchanged."""
    a = np.asarray(a)
    return a.astype(np.float64, copy=False) if a.dtype.kind == "f" else a


# Particle histories (and the checkpoints' copies of them) grow with particles x records: chunked
# along the records (about CHUNK_BYTES a chunk) and compressed losslessly (gzip after the byte
# shuffle: 1.6 times smaller for a 300-grain bed, any HDF5 reader opens it).
CHUNK_BYTES = 1 << 20
HISTORY_COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True}


def write_history(group, name, a):
    """Write a history array (records first) as a chunked, compressed dataset."""
    a = _as_stored(a)
    if a.ndim == 0 or a.size < 2 or a.dtype.kind not in "fiub":
        return group.create_dataset(name, data=a)
    per_record = max(1, a[:1].nbytes)
    chunks = (min(a.shape[0], max(1, CHUNK_BYTES // per_record)),) + a.shape[1:]
    return group.create_dataset(name, data=a, chunks=chunks, **HISTORY_COMPRESSION)


def _write_zyx(group, name, a):
    """Write 3-D array ``a[i, j, k]`` as a (nz, ny, nx) dataset tagged ``layout="zyx"``."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 3:
        raise ValueError(f"{group.name}/{name}: expected a 3-D array, got shape {a.shape}")
    dset = group.create_dataset(name, data=np.ascontiguousarray(a.transpose(2, 1, 0)))
    dset.attrs["layout"] = ZYX
    return dset


def centred_velocity(u, v, w):
    """Return (u, v, w) interpolated to cell centres, each shaped (nx, ny, nz).

    u and w are averaged with their periodic neighbour in x and z; v is
    averaged between the faces j and j+1 (the walls are rows 0 and ny).
    """
    uc = 0.5 * (u + np.roll(u, -1, axis=0))
    vc = 0.5 * (v[:, :-1, :] + v[:, 1:, :])
    wc = 0.5 * (w + np.roll(w, -1, axis=2))
    return uc, vc, wc


def _check_fields(grid, fields, where):
    nx, ny, nz = int(grid.nx), int(grid.ny), int(grid.nz)
    expected = {"u": (nx, ny, nz), "v": (nx, ny + 1, nz), "w": (nx, ny, nz), "p": (nx, ny, nz)}
    for name, shape in expected.items():
        if name not in fields:
            raise ValueError(f"{where}: field {name!r} is missing")
        if np.shape(fields[name]) != shape:
            raise ValueError(
                f"{where}: field {name!r} has shape {np.shape(fields[name])}, expected {shape}"
            )


def _split_state(state):
    """(time, fields, particle_position) of a snapshot-style dict.

    A plain ``{name: array}`` mapping (optionally with a ``time`` key) is
    accepted too, for convenience.
    """
    if "fields" in state:
        return float(state.get("time", 0.0)), state["fields"], state.get("particle_position")
    fields = {k: v for k, v in state.items() if k not in ("time", "particle_position")}
    return float(state.get("time", 0.0)), fields, state.get("particle_position")


def _write_state(group, grid, state):
    """Write one state (final or snapshot) into ``group``.

    Writes attr ``time``, every field (3-D ones transposed), ``centred/{u,v,w,p}``
    and, when given, ``particle_position`` (n_p, 3).
    """
    time, fields, particle_position = _split_state(state)
    _check_fields(grid, fields, group.name)
    group.attrs["time"] = time
    for name, array in fields.items():
        array = np.asarray(array)
        if array.ndim == 3:
            _write_zyx(group, name, array)
        else:
            group.create_dataset(name, data=_as_stored(array))
    u, v, w, p = (np.asarray(fields[n], dtype=np.float64) for n in ("u", "v", "w", "p"))
    centred = group.create_group("centred")
    for name, array in zip(("u", "v", "w"), centred_velocity(u, v, w)):
        _write_zyx(centred, name, array)
    _write_zyx(centred, "p", p)
    if particle_position is not None:
        pos = np.asarray(particle_position, dtype=np.float64).reshape(-1, 3)
        group.create_dataset("particle_position", data=pos)


def _write_grid(f, grid):
    g = f.create_group("grid")
    for name in GRID_ATTRS:
        value = getattr(grid, name)
        g.attrs[name] = int(value) if name in ("nx", "ny", "nz") else float(value)
    for name in GRID_ARRAYS:
        g.create_dataset(name, data=np.asarray(getattr(grid, name), dtype=np.float64))


def _particle_count(particles):
    if "position" in particles:
        return int(np.shape(particles["position"])[1])
    for key, value in particles.items():
        if key != "attrs" and np.ndim(value) >= 2:
            return int(np.shape(value)[1])
    return 0


def _write_particles(f, particles):
    """Write ``/particles``: every entry a dataset, ``particles["attrs"]`` as attributes."""
    if not particles or _particle_count(particles) == 0:
        return
    n_times = len(particles["time"]) if "time" in particles else None
    g = f.create_group("particles")
    for name, value in particles.items():
        if name == "attrs":
            continue
        array = _as_stored(value)
        if n_times is not None and array.ndim >= 1 and array.shape[0] != n_times:
            raise ValueError(
                f"particles[{name!r}] has {array.shape[0]} rows, expected {n_times} (len of time)"
            )
        write_history(g, name, array)
    _set_attrs(g, particles.get("attrs") or {})


def _write_extra(f, extra):
    """Write ``/<group>/<name>`` datasets; names listed in ``_fields3d`` are stored zyx."""
    for group_name, contents in extra.items():
        if group_name in RESERVED_NAMES:
            raise ValueError(f"extra group name {group_name!r} is reserved")
        fields3d = set(contents.get("_fields3d", ()))
        g = f.create_group(group_name)
        for name, value in contents.items():
            if name == "_fields3d":
                continue
            if name in fields3d:
                _write_zyx(g, name, value)
            else:
                g.create_dataset(name, data=_as_stored(value))


def write_run(path, grid, final: dict, snapshots: list, particles: dict | None,
              prov: dict, extra: dict | None = None):
    """Atomically write the HDF5 run file ``path``.

    Layout: ``/grid`` (attrs nx..dz, coordinate datasets), ``/fields`` (the
    final state), ``/snapshots/NNNN`` (one group per snapshot, in order),
    ``/particles`` (only when there is at least one particle), one group per
    entry of ``extra``, and root attributes: the provenance plus
    ``format = "rollsphere-run-1"``.  A state group holds attr ``time``, its
    raw fields (3-D ones stored (nz, ny, nx)), ``centred/{u,v,w,p}`` and, if
    given, ``particle_position``.  Floats are float64; the particle histories are chunked and
    compressed (:func:`write_history`), the rest is not compressed.

    ``final`` and each snapshot are ``{"time", "fields", "particle_position"}``
    dicts.
    """
    with atomic_output(path) as tmp:
        with hdf5_output(tmp) as f:
            f.attrs["format"] = RUN_FORMAT
            write_provenance_attrs(f, prov)
            _write_grid(f, grid)
            _write_state(f.create_group("fields"), grid, final)
            snap_root = f.create_group("snapshots")
            for n, snap in enumerate(snapshots):
                _write_state(snap_root.create_group(f"{n:04d}"), grid, snap)
            _write_particles(f, particles)
            _write_extra(f, extra or {})


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------

def _read_datasets(group) -> dict:
    """Datasets directly inside ``group`` as arrays; ``layout="zyx"`` ones back to [i, j, k]."""
    out = {}
    for name, obj in group.items():
        if not isinstance(obj, h5py.Dataset):
            continue
        data = obj[()]
        layout = obj.attrs.get("layout")
        if isinstance(layout, bytes):
            layout = layout.decode()
        if layout == ZYX and np.ndim(data) == 3:
            data = np.ascontiguousarray(data.transpose(2, 1, 0))
        elif isinstance(data, bytes):
            data = data.decode("utf-8")
        out[name] = data
    return out


def _read_state(group) -> dict:
    fields = _read_datasets(group)
    position = fields.pop("particle_position", None)
    centred = _read_datasets(group["centred"]) if "centred" in group else {}
    return {"time": float(group.attrs["time"]), "fields": fields, "centred": centred,
            "particle_position": position}


def _read_grid(group):
    attrs = {name: group.attrs[name] for name in GRID_ATTRS}
    values = {name: int(v) if name in ("nx", "ny", "nz") else float(v)
              for name, v in attrs.items()}
    values.update({name: group[name][()] for name in GRID_ARRAYS})
    return types.SimpleNamespace(**values)


@contextlib.contextmanager
def _open_for_reading(path):
    """Open ``path`` read-only; every failure becomes a one-line RunFileError."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise RunFileError(path, "file not found")
    if os.path.isdir(path):
        raise RunFileError(path, "is a directory, not a run file")
    try:
        f = h5py.File(path, "r")
    except Exception as exc:
        try:
            is_hdf5 = h5py.is_hdf5(path)
        except Exception:
            is_hdf5 = False
        if not is_hdf5:
            raise RunFileError(path, "not an HDF5 file") from None
        raise RunFileError(path, f"cannot open HDF5 file ({exc})") from None
    try:
        with f:
            yield f
    except RunFileError:
        raise
    except Exception as exc:
        raise RunFileError(
            path, f"corrupt or incomplete file ({type(exc).__name__}: {exc})"
        ) from None


def read_run(path) -> dict:
    """Read a run file written by :func:`write_run` (arrays back in [i, j, k] order).

    Returns a dict with ``grid`` (SimpleNamespace), ``fields``, ``centred``,
    ``time`` and ``particle_position`` of the final state, ``snapshots`` (list of
    ``{time, fields, centred, particle_position}``), ``particles`` (name ->
    array, plus ``attrs`` dict when present; {} without particles), ``attrs``
    (root attributes), ``scene`` (decoded dict) and one entry per extra group.
    Raises RunFileError for any unreadable or non-run file.
    """
    with _open_for_reading(path) as f:
        fmt = f.attrs.get("format")
        if isinstance(fmt, bytes):
            fmt = fmt.decode()
        if fmt is None:
            raise RunFileError(path, "no 'format' attribute: not a rollsphere run file")
        if fmt != RUN_FORMAT:
            raise RunFileError(path, f"unsupported format {fmt!r} (expected {RUN_FORMAT!r})")
        for required in ("grid", "fields"):
            if required not in f:
                raise RunFileError(path, f"missing /{required} group")

        attrs = _read_attrs(f)
        scene_text = attrs.get("scene")
        final = _read_state(f["fields"])
        result = {
            "grid": _read_grid(f["grid"]),
            "fields": final["fields"],
            "centred": final["centred"],
            "time": final["time"],
            "particle_position": final["particle_position"],
            "snapshots": [],
            "particles": {},
            "attrs": attrs,
            "scene": json.loads(scene_text) if isinstance(scene_text, str) else {},
        }
        if "snapshots" in f:
            names = sorted(f["snapshots"], key=int)
            result["snapshots"] = [_read_state(f["snapshots"][n]) for n in names]
        if "particles" in f:
            particles = _read_datasets(f["particles"])
            particle_attrs = _read_attrs(f["particles"])
            if particle_attrs:
                particles["attrs"] = particle_attrs
            result["particles"] = particles
        for name, obj in f.items():
            if name not in RESERVED_NAMES and isinstance(obj, h5py.Group):
                result[name] = _read_datasets(obj)
    return result


def read_group(path, group) -> dict:
    """Datasets directly inside ``group`` of HDF5 file ``path`` as name -> array.

    Datasets tagged ``layout="zyx"`` are transposed back to [i, j, k].  Raises
    RunFileError if the file cannot be read or has no such group.
    """
    with _open_for_reading(path) as f:
        if group not in f or not isinstance(f[group], h5py.Group):
            raise RunFileError(path, f"no group {group!r}")
        return _read_datasets(f[group])
