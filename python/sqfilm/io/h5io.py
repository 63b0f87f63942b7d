"""HDF5 files of trajectories: one row per iteration, on disk as it goes (docs/model.md, "Run files").

Layout (plain ``h5py``; :mod:`sqfilm.io.schema` has every dataset's dtype, shape, units and
description, which the writer puts on the dataset as the attributes ``units`` and
``description``)::

    /                      attrs: sqfilm_version, config (JSON, the fields as given), resolved
                           (JSON, the values used), derived (JSON), kind, status,
                           convention_<name> and units_<kind> (one line each)
    /trajectory/<field>    one chunked dataset per field, extendable along axis 0; attrs n_rows
                           = the complete rows, and valid_rows (the same) on every dataset
                           (while a file is written, or after a kill, the datasets have room
                           for more rows past it, filled with NaN / -1 / False; closing trims them);
                           the per-film fields (film_*) have one column per film, top film first
    /events/kind, step, film   attach / detach events of a film (film: its index) and wall_contact /
                           wall_release / base_contact / base_release (film -1)
    /snapshots/<step>/     vertices (N, 3) float64, faces (M, 3) int64, tags (N,) int8 (optional)
    /checkpoint/slot0|1/   the film after the last two steps, in turn: vertices, faces, tags (0
                           interior, 1 wall, 2 object); attrs step (-1 while written), state, dp,
                           object_below, n_vertices, n_faces (while a file is written the datasets
                           may have room for a larger film: the film is their first n_vertices /
                           n_faces rows); cone_loop (its first n_cone_loop rows), cone_volume,
                           cone_rebases: the film's cone-volume reference (none for a free film);
                           path_correction (its first n_path rows), path_dmu, path_dcentre,
                           path_drotation: the warm predictor's path term (none after a step
                           without one); linearisation_points (its first n_linearisation rows),
                           linearisation_mu, linearisation_shift: where the solver's last
                           factorisation was made, the next prediction's Hessian (none after a
                           step without one).
                           In a tube of several films the slot holds one group film<j> per film
                           (top first) with these datasets and attributes (its own attribute step
                           stays on the slot); a film left unchanged since the slot last took it
                           (attribute version) is not written again. Runs only; what ``--resume``
                           restarts from.

A file written before foams and wall contact (no contact reaction, no per-film fields, no events'
film) reads as a one-film tube: no reaction, the film's columns those of the run.

``status`` is ``running`` while a writer has the file open, then ``detached``, ``rested``,
``held``, ``stopped``, ``completed`` or ``failed: <reason>``.

How a file survives a kill at any instant
-----------------------------------------
HDF5 is not crash-safe: a change of a file's structure (a new group, dataset or attribute, a
dataset that grows, a string on the file's heap) rewrites several blocks of the file, and a process
killed between two of those writes leaves a file HDF5 cannot open. So a writer changes its file in
two ways only:

* in place, within room allocated beforehand: a row into the trajectory datasets, a film into a
  checkpoint slot, fixed-size attributes (``n_rows``, a slot's ``step``, ...). These rewrite
  blocks that exist already, and flushes order them so that what commits them (``n_rows``, the
  slot's ``step``) reaches the file after them: after a kill the rows up to ``n_rows`` are
  complete and the checkpoint of the last of them is valid;
* by replacement, for every change of structure (creating the file, room for more rows or a
  larger film, an event, a snapshot, closing): the file is copied to a temporary name, changed
  there and renamed over the original, which is atomic: a kill leaves the old version or the new
  one, each complete.

One writer per file: a writer holds a :class:`~sqfilm.io.outputs.FileLock` on it from before its
first byte until it is closed; a second writer fails at once and leaves the file alone, and the
lock dies with its process. Readers take no lock: they read the version in place when they open it.
:func:`load` checks what it reads and raises :class:`RunFileError` (one line) for a file that is
missing, not a run file or damaged, instead of returning rows that were never written.
"""

from __future__ import annotations

import contextlib
import json
import math
import numbers
import os
import shutil
from pathlib import Path
from typing import Any, Callable, List, Mapping, Optional, Sequence, Union

import h5py
import numpy as np

from ..core.config import Config
from ..core.foam import FILM_STATE_CODES
from ..core.status import RunStatus, Status
from .outputs import FileLock, publish, remove_stale_temporaries, sigint_deferred, temporary_name
from .schema import (CHECKPOINT_FIELDS, CONVENTIONS, EVENT_FIELDS, FIELDS, FILM_FIELDS, MESH_FIELDS, TRAJECTORY_NOTE,
                     UNITS, VALID_ROWS, Field, fields_for)

__all__ = ["TrajectoryWriter", "RunFileError", "load", "load_checkpoint", "checkpoint_steps", "open_for_reading",
           "open_run_file", "read_run_file", "resolved_config", "derived_quantities", "FIELDS", "FILM_FIELDS",
           "fields_for", "FILM_STATE_CODES", "ROW_CAPACITY"]

#: Rows a new file has room for; the room doubles (one replacement of the file) when it is full.
ROW_CAPACITY = 256
_CHUNK_ROWS = 256
# No real value of a trajectory row reaches this magnitude (see _read_rows).
_LARGEST_VALUE = 1e15
_EVENT_CHUNK = 64
_SLOT_CHUNK = 1024
# A checkpoint slot gets room for this many times the film it first holds (meshes grow and shrink
# by a few per cent from step to step: the room rarely needs to grow).
_SLOT_HEADROOM = 1.5
_STATE_DTYPE = "S16"
_VERSION_DTYPE = "S64"
_LOOP_CHUNK = 256
# the fixed-size attributes of a saved film (and "step" on its slot)
_FILM_ATTRS = {"n_vertices": np.int64, "n_faces": np.int64, "state": _STATE_DTYPE, "dp": np.float64,
               "object_below": np.bool_, "version": _VERSION_DTYPE,
               "n_cone_loop": np.int64, "cone_volume": np.float64, "cone_rebases": np.int64,
               "n_path": np.int64, "path_dmu": np.float64, "path_dcentre": np.float64, "path_drotation": np.float64,
               "n_linearisation": np.int64, "linearisation_mu": np.float64, "linearisation_shift": np.float64}
# the attributes that are 3-vectors (all others are scalars)
_VECTOR_ATTRS = ("path_dcentre", "path_drotation")
_SLOT_ATTRS = {"step": np.int64, **_FILM_ATTRS}
_MESH = ("vertices", "faces", "tags")
# the datasets of a saved film: its mesh, its cone-volume reference loop and the warm predictor's state
_FILM_DATASETS = _MESH + ("cone_loop", "path_correction", "linearisation_points")

#: The trajectory fields added with foams and wall contact: a file written before has none of them
#: (it reads as a one-film tube), a file with only some of them is damaged.
_FOAM_FIELDS = ("Fc", "tauc", "wall_reaction", "base_reaction") + tuple(FILM_FIELDS)


class RunFileError(ValueError):
    """A run file that cannot be used: missing, not a run file, or damaged (one line)."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _config_json(cfg: Any) -> str:
    if hasattr(cfg, "to_json"):
        return cfg.to_json()
    if isinstance(cfg, Mapping):
        return json.dumps(dict(cfg))
    raise TypeError(f"cfg must be a sqfilm.Config or a mapping, got {type(cfg).__name__}")


def _films_of(config: Any) -> int:
    """The films of the tube of a config (a mapping of its fields; 1 if it does not say)."""
    films = config.get("films", 1) if isinstance(config, Mapping) else getattr(config, "films", 1)
    return int(films) if isinstance(films, numbers.Integral) and not isinstance(films, bool) and films >= 1 else 1


def _describe(ds, field: Field) -> None:
    """Put the field's units and description on the dataset ``ds``."""
    ds.attrs["units"] = field.units
    ds.attrs["description"] = field.description


def _as_config(cfg: Any) -> Optional[Config]:
    """``cfg`` as a Config (a mapping of its fields is validated), None if it is not one."""
    if isinstance(cfg, Config):
        return cfg
    try:
        return Config.from_dict(cfg)
    except (ValueError, TypeError):
        return None


def resolved_config(cfg: Any) -> Optional[dict]:
    """The values a run uses: every Config field with its default filled in (``epsilon``,
    ``edge_far``) and the growth of the target edge length per unit distance (``sizing_growth`` =
    edge / grading).

    Parameters
    ----------
    cfg : Config or mapping
        The run's parameters as given.

    Returns
    -------
    dict or None
        None if ``cfg`` is a mapping that is not a valid Config.
    """
    cfg = _as_config(cfg)
    if cfg is None:
        return None
    values = cfg.to_dict()
    values.update(epsilon=cfg.epsilon_value, edge_far=cfg.edge_far_value, sizing_growth=cfg.edge / cfg.grading)
    return values


def derived_quantities(cfg: Config) -> dict:
    """The model's quantities that follow from a Config (docs/model.md).

    Parameters
    ----------
    cfg : Config
        The parameters.

    Returns
    -------
    dict
        ``object_axes`` [r_s], ``object_lam_h`` and ``object_lam_v`` (the super-ellipsoid, the
        paper's defaults filled in), ``object_volume`` [r_s^3], ``object_reach`` [r_s],
        ``target_volume`` (V_t) [r_s^3], ``weight`` (W) [gamma r_s], ``flat_height_above`` and
        ``flat_height_below`` (the free film's heights) [r_s].
    """
    return {"object_axes": list(cfg.shape_axes), "object_lam_h": cfg.shape_lam_h, "object_lam_v": cfg.shape_lam_v,
            "object_volume": cfg.object_volume, "object_reach": cfg.object_reach,
            "target_volume": cfg.target_volume, "weight": cfg.weight,
            "flat_height_above": cfg.flat_height_above, "flat_height_below": cfg.flat_height_below}


def _write_description(f: h5py.File, cfg: Any) -> None:
    """The root's conventions, units and resolved parameters, the trajectory group's note and the
    events' units and descriptions (inside a creation or replacement of the file)."""
    for name, text in CONVENTIONS.items():
        f.attrs[f"convention_{name}"] = text
    for kind, units in UNITS.items():
        f.attrs[f"units_{kind}"] = units
    config = _as_config(cfg)
    if config is not None:
        f.attrs["resolved"] = json.dumps(resolved_config(config))
        f.attrs["derived"] = json.dumps(derived_quantities(config))
    f["trajectory"].attrs["description"] = TRAJECTORY_NOTE
    for name, field in EVENT_FIELDS.items():
        if name in f["events"]:
            _describe(f["events"][name], field)


def _row_value(name: str, value: Any, fields: Mapping[str, Field] = FIELDS) -> np.ndarray:
    """``value`` as the field's dtype and shape, or ValueError naming the field."""
    dtype, shape = fields[name].dtype, fields[name].shape
    if dtype is np.bool_:
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"row field {name!r} must be a bool, got {value!r}")
        return np.asarray(bool(value))
    a = np.asarray(value)
    if dtype is np.int64 or dtype is np.int8:
        if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"row field {name!r} must be an integer, got {value!r}")
    else:
        if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"row field {name!r} must be real numbers, got {value!r}")
    if a.shape != shape:
        raise ValueError(f"row field {name!r} must have shape {shape}, got {a.shape}")
    return a.astype(dtype)


_INT64_TYPE = h5py.h5t.py_create(np.dtype(np.int64))  # the row counts' in-memory type, made once


class _RowWriter:
    """Writes row n of one trajectory dataset through h5py's low-level calls. ``ds[n] = value``
    builds a selection from Python objects on every call, ~0.1 ms, which made the writes of a row
    cost more than a warm equilibrium of a coarse film; the hyperslab here is one C call."""

    __slots__ = ("_id", "_row", "_memory", "_space", "_zeros", "_dtype", "_type")

    def __init__(self, ds) -> None:
        self._id = ds.id
        self._row = (1,) + tuple(ds.shape[1:])
        self._memory = h5py.h5s.create_simple(self._row)
        # The file space of the dataset's extent now: the writer lives no longer than the extent
        # (a resize replaces the file, and the writers with it).
        self._space = self._id.get_space()
        self._zeros = (0,) * (len(self._row) - 1)
        self._dtype = ds.dtype
        self._type = h5py.h5t.py_create(ds.dtype)  # else made anew for every write

    def write(self, n: int, value: np.ndarray) -> None:
        self._space.select_hyperslab((n,) + self._zeros, self._row)
        self._id.write(self._memory, self._space, np.ascontiguousarray(value, dtype=self._dtype).reshape(self._row),
                       self._type)


# ---------------------------------------------------------------------- room allocated beforehand
def _early_dcpl():
    """Dataset creation properties that allocate every chunk when the extent is set (at creation
    and at each resize), so that writes within the extent never change the file's structure."""
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    return dcpl


def _is_early(ds) -> bool:
    return ds.id.get_create_plist().get_alloc_time() == h5py.h5d.ALLOC_TIME_EARLY


def _room(group, name: str, rows: int, used: int, field: Field, chunk: int) -> None:
    """Give ``group[name]`` room for ``rows`` rows, keeping its first ``used`` rows (and its
    attributes); rows past ``used`` hold the field's fill value (NaN, -1, False: never zeros that
    could pass for data). Only inside a replacement of the file."""
    shape, dtype = field.shape, field.dtype
    if name in group and _is_early(group[name]) and group[name].shape[1:] == shape:
        ds = group[name]
        ds.resize(min(used, ds.shape[0]), axis=0)  # drops what lay past the used rows
        ds.resize(rows, axis=0)
        return
    kept, attrs = None, {}
    if name in group:  # created without room (an older file): build it again
        old = group[name]
        kept = np.asarray(old[: min(used, old.shape[0])])
        attrs = {k: old.attrs[k] for k in old.attrs}
        del group[name]
    ds = group.create_dataset(name, shape=(rows,) + shape, maxshape=(None,) + shape, chunks=(chunk,) + shape,
                              dtype=dtype, dcpl=_early_dcpl(), fillvalue=field.fill)
    if kept is not None and len(kept):
        ds[: len(kept)] = kept.astype(dtype)
    for k, v in attrs.items():
        ds.attrs[k] = v
    _describe(ds, field)


def _rows_room(traj, used: int, rows: int, fields: Mapping[str, Field] = FIELDS,
               initial: Optional[Mapping[str, np.ndarray]] = None) -> None:
    """Room for ``rows`` rows in every trajectory dataset, ``used`` of them complete (their
    ``valid_rows``, a fixed-size attribute the writer then updates in place with every row).
    ``initial``: the first ``used`` rows of datasets the file lacks (a file from before them)."""
    for name, field in fields.items():
        new = name not in traj
        _room(traj, name, rows, used, field, _CHUNK_ROWS)
        ds = traj[name]
        if new and used and initial is not None:
            ds[:used] = np.asarray(initial[name][:used], dtype=field.dtype)
        if VALID_ROWS in ds.attrs:
            del ds.attrs[VALID_ROWS]
        ds.attrs.create(VALID_ROWS, np.int64(used))


def _slot_room(group, vertices: int, faces: int, loop: int, attrs: Mapping[str, Any] = _SLOT_ATTRS) -> None:
    """A checkpoint slot (or a film group of one) with room for ``vertices``, ``faces`` and ``loop``
    cone-reference loop vertices and every attribute of a fixed size (so that writing the next film
    and its attributes is done in place), marked invalid (no step, no version)."""
    used_v = int(group.attrs["n_vertices"]) if "n_vertices" in group.attrs else 0
    used_f = int(group.attrs["n_faces"]) if "n_faces" in group.attrs else 0
    used_l = int(group.attrs["n_cone_loop"]) if "n_cone_loop" in group.attrs else 0
    used_p = int(group.attrs["n_path"]) if "n_path" in group.attrs else 0
    used_q = int(group.attrs["n_linearisation"]) if "n_linearisation" in group.attrs else 0
    _room(group, "vertices", vertices, used_v, MESH_FIELDS["vertices"], _SLOT_CHUNK)
    _room(group, "faces", faces, used_f, MESH_FIELDS["faces"], _SLOT_CHUNK)
    _room(group, "tags", vertices, used_v, MESH_FIELDS["tags"], _SLOT_CHUNK)
    _room(group, "cone_loop", loop, used_l, CHECKPOINT_FIELDS["cone_loop"], _LOOP_CHUNK)
    _room(group, "path_correction", vertices, used_p, CHECKPOINT_FIELDS["path_correction"], _SLOT_CHUNK)
    _room(group, "linearisation_points", vertices, used_q, CHECKPOINT_FIELDS["linearisation_points"], _SLOT_CHUNK)
    old = {k: group.attrs[k] for k in group.attrs}
    for name, dtype in attrs.items():
        if name in group.attrs:
            del group.attrs[name]
        default = {"state": b"", "object_below": False, "version": b""}.get(name, 0)
        if name in _VECTOR_ATTRS:
            default = np.zeros(3)
            if name in old and np.shape(old[name]) != (3,):
                del old[name]
        value = old.get(name, default) if name != "version" else b""
        if name == "state":
            value = value.encode() if isinstance(value, str) else bytes(value)
        group.attrs.create(name, np.asarray(value, dtype=dtype))
    if "step" in attrs:
        group.attrs.modify("step", np.int64(-1))
        for name in [n for n in group if n.startswith("film")]:  # a slot of several films before
            del group[name]


def _slot_step_attr(slot) -> None:
    """The slot of a tube of several films: its fixed-size attribute step, invalid (-1), and no
    film datasets of its own."""
    for name in _FILM_DATASETS:
        if name in slot:
            del slot[name]
    for name in list(slot.attrs):
        if name != "step":
            del slot.attrs[name]
    if "step" in slot.attrs:
        del slot.attrs["step"]
    slot.attrs.create("step", np.int64(-1))


def _slot_room_of(group, attrs: Mapping[str, Any] = _SLOT_ATTRS) -> Optional[tuple]:
    """(vertices, faces, cone-reference loop vertices) a slot (or a film group of one) has room for, if it has the fixed-size
    attributes and the room allocated beforehand that in-place writing needs; else None."""
    try:
        if any(name not in group.attrs or group.attrs.get_id(name).dtype != np.dtype(dtype)
               for name, dtype in attrs.items()):
            return None
        if any(group.attrs.get_id(name).shape != (3,) for name in _VECTOR_ATTRS if name in attrs):
            return None
        if not all(_is_early(group[n]) for n in _FILM_DATASETS):
            return None
        return (min(group["vertices"].shape[0], group["tags"].shape[0], group["path_correction"].shape[0],
                    group["linearisation_points"].shape[0]),
                group["faces"].shape[0], group["cone_loop"].shape[0])
    except (KeyError, AttributeError):
        return None


def _write_rows(dsid, a: np.ndarray, mtype=None) -> None:
    """Write ``a`` over the first len(a) rows of the dataset ``dsid`` (low level, see _RowWriter;
    ``mtype`` the HDF5 type of a's dtype, made here if not given)."""
    if not len(a):
        return
    space = dsid.get_space()
    space.select_hyperslab((0,) * a.ndim, a.shape)
    dsid.write(h5py.h5s.create_simple(a.shape), space, np.ascontiguousarray(a), mtype)


class _SlotFilm:
    """One film's group of a checkpoint slot with its datasets and fixed-size attributes kept
    open, and the version it holds (remembered, not read back: only this writer changes it)."""

    def __init__(self, group, attrs: Mapping[str, Any]) -> None:
        self._datasets = {name: group[name].id for name in _FILM_DATASETS}
        self._dtypes = {name: group[name].dtype for name in _FILM_DATASETS}
        # HDF5 types of the in-memory arrays, made once (h5py makes one per write otherwise).
        self._types = {name: h5py.h5t.py_create(dtype) for name, dtype in self._dtypes.items()}
        self._attrs = {name: h5py.h5a.open(group.id, name.encode()) for name in attrs if name != "step"}
        self._attr_dtypes = {name: a.dtype for name, a in self._attrs.items()}
        self._attr_types = {name: h5py.h5t.py_create(dtype) for name, dtype in self._attr_dtypes.items()}
        self.version = bytes(group.attrs["version"])

    def write_rows(self, name: str, a: np.ndarray) -> None:
        _write_rows(self._datasets[name], np.asarray(a, dtype=self._dtypes[name]), self._types[name])

    def write_attrs(self, **values: Any) -> None:
        for name, value in values.items():
            self._attrs[name].write(np.asarray(value, dtype=self._attr_dtypes[name]), self._attr_types[name])

    def write_version(self, version: bytes) -> None:
        self._attrs["version"].write(np.asarray(version, dtype=_VERSION_DTYPE), self._attr_types["version"])
        self.version = version


class TrajectoryWriter:
    """Writes a trajectory file row by row (see the module docstring for the layout and for how
    every change of the file survives a kill).

    ``cfg`` is a :class:`~sqfilm.Config` (or a mapping of its fields); ``kind`` names what
    produced the file (``"probe"``, ``"run"``, ...). The file is created at once with
    ``status = "running"``; an existing file is an :class:`~sqfilm.io.outputs.OutputError`
    unless ``overwrite`` (and even then while another process writes it). ``lock``: a
    :class:`~sqfilm.io.outputs.FileLock` already held on ``path`` (the writer takes it over).
    Each :meth:`append`, :meth:`event`, :meth:`snapshot` and :meth:`checkpoint` is on disk when
    it returns. Use as a context manager: leaving the block normally closes with ``"completed"``
    (unless :meth:`close` was already called), an exception closes with ``"failed: <message>"``
    (``"stopped"`` for KeyboardInterrupt) and propagates.

    Parameters
    ----------
    path : str or Path
        The file to create.
    cfg : Config or mapping
        The run's parameters.
    kind : str, optional
        What writes the file.
    overwrite : bool, optional
        Replace an existing file at ``path`` (else an OutputError).
    lock : FileLock, optional
        A lock already held on ``path``, handed to the writer.
    """

    def __init__(self, path: Union[str, Path], cfg: Any, kind: str = "probe", overwrite: bool = False,
                 lock: Optional[FileLock] = None) -> None:
        from .. import __version__

        config_json = _config_json(cfg)
        self._init_state(path, str(kind))
        self.films = _films_of(json.loads(config_json))
        self.fields = fields_for(self.films)
        version = str(__version__)

        def build(f: h5py.File) -> None:
            f.attrs["sqfilm_version"] = version
            f.attrs["config"] = config_json
            f.attrs["kind"] = self.kind
            f.attrs["status"] = self.status
            traj = f.create_group("trajectory")
            traj.attrs.create("n_rows", np.int64(0))
            _rows_room(traj, 0, ROW_CAPACITY, self.fields)
            events = f.create_group("events")
            events.create_dataset("kind", shape=(0,), maxshape=(None,), chunks=(_EVENT_CHUNK,),
                                  dtype=h5py.string_dtype())
            for name in ("step", "film"):
                events.create_dataset(name, shape=(0,), maxshape=(None,), chunks=(_EVENT_CHUNK,), dtype=np.int64)
            _write_description(f, cfg)

        self._create(build, overwrite, lock)

    def _init_state(self, path, kind: str) -> None:
        self.path = Path(path)
        self.kind = kind
        self.films = 1
        self.fields = fields_for(1)
        self.n_rows = 0
        self.status = "running"
        self._target = self.path  # the file written (a symbolic link's target)
        self._file: Optional[h5py.File] = None
        self._lock: Optional[FileLock] = None
        self._capacity = 0
        self._forget_handles()

    @classmethod
    def reopen(cls, path: Union[str, Path], cfg: Any = None, lock: Optional[FileLock] = None) -> "TrajectoryWriter":
        """Open an existing trajectory file to append to it (``sqfilm run --resume``).

        The file is checked first (:func:`load`: a damaged file is a :class:`RunFileError` and is
        left as it is), under ``lock`` (taken if not given: another writer is an OutputError).
        Whatever a killed writer left half-done is cut away: rows beyond the last complete one,
        and events and snapshots of steps after the last complete row. The status becomes
        ``running`` again until :meth:`close`. ``cfg``, if given, replaces the stored config (a
        resumed run may raise ``max_steps``).

        Parameters
        ----------
        path : str or Path
            The run file.
        cfg : Config or mapping, optional
            The config to store instead.
        lock : FileLock, optional
            A lock already held on ``path``.

        Returns
        -------
        TrajectoryWriter
            The writer, open to append.
        """
        path = Path(path)
        own = lock is None
        if own:
            try:
                lock = FileLock.acquire(path)
            except FileNotFoundError:
                raise RunFileError(f"{path}: no such file") from None
        try:
            data = load(path)
            remove_stale_temporaries(path)
            self = cls.__new__(cls)
            self._init_state(path, data["kind"])
            self.films = _films_of(data["config"])
            self.fields = fields_for(self.films)
            fields = self.fields
            self._lock = lock
            self._target = Path(os.path.realpath(path))  # a link stays a link: its file is replaced
            n = len(data["trajectory"]["step"])
            last_step = int(data["trajectory"]["step"][-1]) if n else -1
            kept = [(k, s, film) for (k, s), film in zip(data["events"], data["event_films"]) if s <= last_step]
            config_json = _config_json(cfg) if cfg is not None else None
            capacity = ROW_CAPACITY
            while capacity <= n:
                capacity *= 2

            def change(g: h5py.File) -> None:
                traj = g["trajectory"]
                # a file from before foams gets the columns load() derived for it
                _rows_room(traj, n, capacity, fields, initial=data["trajectory"])
                if "n_rows" in traj.attrs:
                    del traj.attrs["n_rows"]
                traj.attrs.create("n_rows", np.int64(n))
                events = g.require_group("events")
                for name in ("kind", "step", "film"):
                    if name in events:
                        del events[name]
                events.create_dataset("kind", data=np.array([k for k, _, _ in kept], dtype=object),
                                      maxshape=(None,), chunks=(_EVENT_CHUNK,), dtype=h5py.string_dtype())
                events.create_dataset("step", data=np.array([s for _, s, _ in kept], dtype=np.int64),
                                      maxshape=(None,), chunks=(_EVENT_CHUNK,), dtype=np.int64)
                events.create_dataset("film", data=np.array([film for _, _, film in kept], dtype=np.int64),
                                      maxshape=(None,), chunks=(_EVENT_CHUNK,), dtype=np.int64)
                if "snapshots" in g:
                    for name in list(g["snapshots"]):
                        if int(name) > last_step:
                            del g["snapshots"][name]
                if config_json is not None:
                    g.attrs["config"] = config_json
                _write_description(g, cfg if cfg is not None else data["config"])
                g.attrs["status"] = "running"

            self._replace(change)
            self.n_rows = n
        except BaseException:
            if own:
                lock.release()
            raise
        return self

    # ------------------------------------------------------------------ the two kinds of change
    def _create(self, build: Callable[[h5py.File], None], overwrite: bool, lock: Optional[FileLock]) -> None:
        """Build the file under a temporary name and publish it (no-replace unless ``overwrite``)."""
        remove_stale_temporaries(self.path)
        old = lock
        if old is None and overwrite and os.path.lexists(self.path) and os.path.isfile(self.path):
            with contextlib.suppress(FileNotFoundError):
                old = FileLock.acquire(self.path)  # another process writing it: OutputError, untouched
        tmp = temporary_name(self.path)
        try:
            with sigint_deferred():
                with h5py.File(tmp, "w", locking=False) as f:
                    build(f)
                new = FileLock.acquire(tmp)
                try:
                    target = publish(tmp, self.path, overwrite=overwrite or old is not None, locked=old is not None)
                except BaseException:
                    new.release()
                    raise
                new.moved_to(target)
                self._target = target
                self._lock = new
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            if old is not None:
                old.release()
        self._open()

    def _open(self) -> None:
        self._file = h5py.File(self._target, "r+", locking=False)
        self._forget_handles()
        self._capacity = int(self._file["trajectory"]["step"].shape[0])

    def _forget_handles(self) -> None:
        """Drop what is kept open or remembered about the file between steps (its version is
        replaced whenever its structure changes)."""
        self._datasets: Optional[dict] = None
        self._row_writers: dict = {}  # field -> _RowWriter of its dataset
        self._valid_rows: list = []  # the valid_rows attributes of the row datasets, open for writing in place
        self._n_rows_attr = None
        self._slots: dict = {}  # (slot name, film) -> the (vertices, faces) room it was checked to have
        self._slot_films: dict = {}  # (slot name, film) -> _SlotFilm, its group and attributes kept open

    def _replace(self, change: Callable[[h5py.File], None], final: bool = False) -> None:
        """Change the file's structure atomically: apply ``change`` to a copy, rename it over the
        file (the lock moves to the new version first). ``final``: the file is left closed."""
        if self._file is not None:
            self._file.flush()
        tmp = temporary_name(self._target)
        try:
            shutil.copyfile(self._target, tmp)
            with h5py.File(tmp, "r+", locking=False) as g:
                change(g)
            with sigint_deferred():  # the swap of file, lock and handle is not torn by Ctrl-C
                new = FileLock.acquire(tmp)
                try:
                    os.replace(tmp, self._target)
                except BaseException:
                    new.release()
                    raise
                new.moved_to(self._target)
                old, self._lock = self._lock, new
                if self._file is not None:
                    self._file.close()  # the old version: no longer the file's
                    self._file = None
                self._forget_handles()
                if old is not None:
                    old.release()
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if final:
            self._lock.release()
        else:
            self._open()

    # ------------------------------------------------------------------ state
    @property
    def closed(self) -> bool:
        """Whether the writer has closed its file.

        Returns
        -------
        bool
            True after :meth:`close`.
        """
        return self._file is None

    def _open_file(self) -> h5py.File:
        if self._file is None:
            raise ValueError(f"the trajectory writer of {self.path} is closed")
        return self._file

    # ------------------------------------------------------------------ writing
    def append(self, row: Mapping[str, Any]) -> None:
        """Write one row (keys exactly those of :func:`~sqfilm.io.schema.fields_for` the tube's
        films); on disk when it returns. The row is checked in full before anything is written,
        so a bad row leaves the file unchanged.

        Parameters
        ----------
        row : mapping
            Field -> value of one step (:data:`sqfilm.io.schema.FIELDS` and, one entry per film,
            :data:`sqfilm.io.schema.FILM_FIELDS`).
        """
        self._open_file()
        fields = self.fields
        keys = set(row)
        if keys != set(fields):
            missing = sorted(set(fields) - keys)
            extra = sorted(str(k) for k in keys - set(fields))
            parts = []
            if missing:
                parts.append(f"missing {', '.join(missing)}")
            if extra:
                parts.append(f"unknown {', '.join(extra)}")
            raise ValueError(f"a trajectory row needs exactly the fields {', '.join(fields)}: {'; '.join(parts)}")
        values = {name: _row_value(name, row[name], fields) for name in fields}
        n = self.n_rows
        if n >= self._capacity:
            capacity = max(2 * self._capacity, n + 1)
            self._replace(lambda g: _rows_room(g["trajectory"], n, capacity, fields))
        f = self._file
        if self._datasets is None:
            self._row_datasets(f["trajectory"])
        for name, writer in self._row_writers.items():
            writer.write(n, values[name])
        f.flush()  # the row on disk before the count that makes it part of the file
        count = np.array(n + 1, dtype=np.int64)
        for attribute in self._valid_rows:  # in place, through handles kept open (h5py's attrs cost 0.1 ms each)
            attribute.write(count, _INT64_TYPE)
        self._n_rows_attr.write(count, _INT64_TYPE)
        f.flush()
        self.n_rows = n + 1

    def _row_datasets(self, traj) -> dict:
        """The trajectory datasets by name, kept between rows with their row writers and the
        attributes that count the rows (an h5py lookup by name costs more than the write of a row)."""
        if self._datasets is None:
            self._datasets = {name: traj[name] for name in self.fields}
            self._row_writers = {name: _RowWriter(ds) for name, ds in self._datasets.items()}
            self._valid_rows = [h5py.h5a.open(ds.id, VALID_ROWS.encode()) for ds in self._datasets.values()]
            self._n_rows_attr = h5py.h5a.open(traj.id, b"n_rows")
        return self._datasets

    def event(self, kind: str, step: int, film: int = 0) -> None:
        """Record an event (``"attach"``, ``"detach"``, ``"wall_contact"``, ...) at ``step``; on
        disk when it returns.

        Parameters
        ----------
        kind : str
            What happened.
        step : int
            When.
        film : int, optional
            The film it happened to, top first (-1 for the tube's wall and base).
        """
        self._open_file()
        if not isinstance(kind, str) or not kind:
            raise ValueError(f"an event kind must be a non-empty string, got {kind!r}")
        if isinstance(step, bool) or not isinstance(step, numbers.Integral):
            raise ValueError(f"an event step must be an integer, got {step!r}")
        if isinstance(film, bool) or not isinstance(film, numbers.Integral) or not -1 <= film < self.films:
            raise ValueError(f"an event's film must be an index between 0 and {self.films - 1}, or -1, got {film!r}")

        def change(g: h5py.File) -> None:
            events = g["events"]
            n = min(events[name].shape[0] for name in ("kind", "step", "film"))
            events["step"].resize(n + 1, axis=0)
            events["step"][n] = int(step)
            events["film"].resize(n + 1, axis=0)
            events["film"][n] = int(film)
            events["kind"].resize(n + 1, axis=0)
            events["kind"][n] = kind

        self._replace(change)

    def snapshot(self, step: int, vertices: Any, faces: Any, tags: Any = None) -> None:
        """Write the mesh at ``step`` to ``snapshots/<step>``; on disk when it returns.

        Parameters
        ----------
        step : int
            The step of the film.
        vertices : array_like, shape (N, 3)
            The film's vertex positions.
        faces : array_like of int, shape (M, 3)
            Its triangles (0-based vertex indices).
        tags : array_like of int, shape (N,), optional
            The vertex tags (0 interior, 1 wall, 2 object); not written if not given.
        """
        f = self._open_file()
        if isinstance(step, bool) or not isinstance(step, numbers.Integral):
            raise ValueError(f"a snapshot step must be an integer, got {step!r}")
        v = np.asarray(vertices)
        t = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3 or not (np.issubdtype(v.dtype, np.floating) or np.issubdtype(v.dtype, np.integer)):
            raise ValueError(f"snapshot vertices must be real numbers of shape (N, 3), got {v.dtype} {v.shape}")
        if t.ndim != 2 or t.shape[1] != 3 or not np.issubdtype(t.dtype, np.integer):
            raise ValueError(f"snapshot faces must be integers of shape (M, 3), got {t.dtype} {t.shape}")
        arrays = {"vertices": v.astype(np.float64), "faces": t.astype(np.int64)}
        if tags is not None:
            g = np.asarray(tags)
            if g.shape != (len(v),) or not np.issubdtype(g.dtype, np.integer) or (g.size and not (
                    g.min() >= 0 and g.max() <= 2)):
                raise ValueError(f"snapshot tags must be one code 0, 1 or 2 per vertex, got {g.dtype} {g.shape}")
            arrays["tags"] = g.astype(np.int8)
        name = str(int(step))
        if "snapshots" in f and name in f["snapshots"]:
            raise ValueError(f"a snapshot of step {int(step)} was already written")

        def change(g: h5py.File) -> None:
            group = g.require_group("snapshots").create_group(name)
            for key, a in arrays.items():
                _describe(group.create_dataset(key, data=a), MESH_FIELDS[key])

        self._replace(change)

    def checkpoint(self, step: int, films: Sequence[Mapping[str, Any]]) -> None:
        """Save the films after ``step`` (what ``--resume`` restarts from) in ``checkpoint/slot<step % 2>``.

        Two slots, rewritten in place in turn (the file does not grow with the steps). A slot is
        marked invalid (step -1) on disk before its films are overwritten and valid again only
        after, so a process killed at any moment leaves the other slot intact: written before a
        step's row, the checkpoint of the last complete row is always on disk. The one film of a
        one-film tube is saved in the slot itself, the films of a foam in its groups
        ``film<j>``; a film given with the ``version`` the slot already holds it at is not
        written again (a free film left alone since). Each film's cone-volume reference goes with
        it: the warm solver carries it from step to step, so a film restored without it continues
        the run only to quadrature error.

        Parameters
        ----------
        step : int
            The step just equilibrated.
        films : sequence of mapping
            One per film of the tube, top first, each with ``state`` (the tracker's state:
            ``above``, ``attached``, ``below``), ``vertices`` (N, 3) [r_s], ``faces`` (M, 3),
            ``tags`` (N,), ``dp`` (its pressure jump [gamma/r_s]), ``object_below`` (whether the
            object is below it), optionally ``cone_reference`` (``(loop (m, 3) in the body
            frame, cone volume, rebases)`` as ``Film.cone_reference`` gives it; None or absent
            for a free film), optionally ``path_term`` (``(correction (N, 3), dmu, dcentre (3,),
            drotation (3,))`` as ``Film.path_term`` gives it; None or absent for none),
            optionally ``linearisation`` (``(points (N, 3), mu, shift)`` as
            ``Film.linearisation`` gives it; None or absent for none) and optionally ``version``
            (a text that changes whenever the film does).
        """
        f = self._open_file()
        if len(films) != self.films:
            raise ValueError(f"a checkpoint of a tube of {self.films} film(s) needs as many films, got {len(films)}")
        name = f"slot{int(step) % 2}"
        single = self.films == 1
        checked = []
        for k, film in enumerate(films):
            v = np.asarray(film["vertices"], dtype=np.float64)
            t = np.asarray(film["faces"], dtype=np.int64)
            g = np.asarray(film["tags"], dtype=np.int8)
            if v.ndim != 2 or v.shape[1] != 3 or t.ndim != 2 or t.shape[1] != 3 or g.shape != (len(v),):
                raise ValueError(f"a checkpoint needs vertices (N, 3), faces (M, 3) and tags (N,), got "
                                 f"{v.shape}, {t.shape}, {g.shape}")
            state_bytes = str(film["state"]).encode()
            if not state_bytes or len(state_bytes) > int(_STATE_DTYPE[1:]):
                raise ValueError(f"a checkpoint state must be a short non-empty name, got {film['state']!r}")
            version = film.get("version")
            version_bytes = str(version).encode() if version is not None else b""
            if len(version_bytes) > int(_VERSION_DTYPE[1:]):
                raise ValueError(f"a checkpoint film's version must be at most {_VERSION_DTYPE[1:]} bytes, "
                                 f"got {version!r}")
            cone_reference = film.get("cone_reference")
            if cone_reference is None:
                loop, cone_volume, rebases = np.zeros((0, 3)), 0.0, 0
            else:
                loop = np.asarray(cone_reference[0], dtype=np.float64)
                cone_volume, rebases = float(cone_reference[1]), int(cone_reference[2])
                if loop.ndim != 2 or loop.shape[1] != 3 or not np.all(np.isfinite(loop)) or \
                        not math.isfinite(cone_volume):
                    raise ValueError(f"a checkpoint's cone_reference needs a finite loop (m, 3) and volume, got "
                                     f"{loop.shape}, {cone_volume!r}")
            path_term = film.get("path_term")
            if path_term is None:
                path = (np.zeros((0, 3)), 0.0, np.zeros(3), np.zeros(3))
            else:
                path = (np.asarray(path_term[0], dtype=np.float64), float(path_term[1]),
                        np.asarray(path_term[2], dtype=np.float64), np.asarray(path_term[3], dtype=np.float64))
                if path[0].shape != v.shape or path[2].shape != (3,) or path[3].shape != (3,) or not (
                        np.all(np.isfinite(path[0])) and math.isfinite(path[1]) and np.all(np.isfinite(path[2]))
                        and np.all(np.isfinite(path[3]))):
                    raise ValueError(f"a checkpoint's path_term needs a finite correction of the vertices' shape "
                                     f"{v.shape} and a finite move, got {path[0].shape}")
            linearisation = film.get("linearisation")
            if linearisation is None:
                lin = (np.zeros((0, 3)), 0.0, 0.0)
            else:
                lin = (np.asarray(linearisation[0], dtype=np.float64), float(linearisation[1]),
                       float(linearisation[2]))
                if lin[0].shape != v.shape or not (np.all(np.isfinite(lin[0])) and math.isfinite(lin[1])
                                                   and math.isfinite(lin[2]) and lin[2] >= 0):
                    raise ValueError(f"a checkpoint's linearisation needs finite points of the vertices' shape "
                                     f"{v.shape}, a finite multiplier and a shift >= 0, got {lin[0].shape}")
            checked.append((v, t, g, state_bytes, version_bytes, float(film["dp"]), bool(film["object_below"]),
                            (loop, cone_volume, rebases), path, lin))

        def group_of(h, k):
            slot = h["checkpoint"][name]
            return slot if single else slot[f"film{k}"]

        film_attrs = _SLOT_ATTRS if single else _FILM_ATTRS
        # Every film of the slot already checked in this version of the file: its structure is
        # known, nothing needs to be looked up.
        known = all((name, k) in self._slots for k in range(len(checked)))
        rooms = {}
        grow = []
        slot_ok = known or ("checkpoint" in f and name in f["checkpoint"] and (
            single or ("step" in f["checkpoint"][name].attrs and
                       f["checkpoint"][name].attrs.get_id("step").dtype == np.dtype(np.int64) and
                       not any(n in f["checkpoint"][name] for n in _MESH))))
        for k, (v, t, *_rest, (loop, _, _), _path, _lin) in enumerate(checked):
            room = self._slots.get((name, k))
            if room is None and slot_ok and (single or f"film{k}" in f["checkpoint"][name]):
                room = _slot_room_of(group_of(f, k), film_attrs)
            if room is None or room[0] < len(v) or room[1] < len(t) or room[2] < len(loop):
                room = (max(_SLOT_CHUNK, int(math.ceil(_SLOT_HEADROOM * len(v)))),
                        max(_SLOT_CHUNK, int(math.ceil(_SLOT_HEADROOM * len(t)))),
                        max(_LOOP_CHUNK, int(math.ceil(_SLOT_HEADROOM * len(loop)))))
                grow.append(k)
            rooms[k] = room
        if grow or not slot_ok:
            def change(h: h5py.File) -> None:
                slot = h.require_group("checkpoint").require_group(name)
                if not single:
                    if not slot_ok:
                        _slot_step_attr(slot)
                    for k in grow:
                        _slot_room(slot.require_group(f"film{k}"), *rooms[k], attrs=_FILM_ATTRS)
                else:
                    _slot_room(slot, *rooms[0])
                slot.attrs.modify("step", np.int64(-1))

            self._replace(change)
            f = self._file
        for k in rooms:
            self._slots[(name, k)] = rooms[k]
        step_attr = self._slot_films.get((name, None))
        if step_attr is None:
            step_attr = self._slot_films[(name, None)] = h5py.h5a.open(f["checkpoint"][name].id, b"step")
        step_attr.write(np.array(-1, dtype=np.int64))
        f.flush()  # invalid on disk before its films are overwritten
        for k, (v, t, g, state_bytes, version_bytes, dp, object_below, (loop, cone_volume, rebases), path, lin) in \
                enumerate(checked):
            film = self._slot_films.get((name, k))
            if film is None:
                film = self._slot_films[(name, k)] = _SlotFilm(group_of(f, k), film_attrs)
            if version_bytes and film.version == version_bytes:
                continue  # the slot holds this film as it is
            film.write_rows("vertices", v)
            film.write_rows("faces", t)
            film.write_rows("tags", g)
            if len(loop):
                film.write_rows("cone_loop", loop)
            if len(path[0]):
                film.write_rows("path_correction", path[0])
            if len(lin[0]):
                film.write_rows("linearisation_points", lin[0])
            film.write_attrs(n_vertices=np.int64(len(v)), n_faces=np.int64(len(t)),
                             state=np.asarray(state_bytes, dtype=_STATE_DTYPE), dp=np.float64(dp),
                             object_below=np.bool_(object_below), n_cone_loop=np.int64(len(loop)),
                             cone_volume=np.float64(cone_volume), cone_rebases=np.int64(rebases),
                             n_path=np.int64(len(path[0])), path_dmu=np.float64(path[1]), path_dcentre=path[2],
                             path_drotation=path[3], n_linearisation=np.int64(len(lin[0])),
                             linearisation_mu=np.float64(lin[1]), linearisation_shift=np.float64(lin[2]))
            film.write_version(version_bytes)
        f.flush()  # the films on disk before the step that makes the slot valid
        step_attr.write(np.array(step, dtype=np.int64))
        f.flush()

    def close(self, status: str) -> None:
        """Set the final status (``detached``, ``rested``, ``held``, ``stopped``, ``completed`` or
        ``failed: <reason>``) and close the file (trimmed to its rows and films). Closing a closed writer does nothing.

        Parameters
        ----------
        status : str
            The final status.
        """
        if self._file is None:
            return
        parsed = RunStatus.parse(status)  # ValueError for text that is not a status
        if parsed.kind is Status.RUNNING:
            raise ValueError("a closed trajectory file cannot have status 'running'")
        status = parsed.text
        n = self.n_rows

        def change(g: h5py.File) -> None:
            traj = g["trajectory"]
            for name in self.fields:
                if name in traj:
                    traj[name].resize(n, axis=0)  # drop the room past the rows
                    if VALID_ROWS in traj[name].attrs:
                        traj[name].attrs.modify(VALID_ROWS, np.int64(n))
            for slot in (g["checkpoint"].values() if "checkpoint" in g else ()):
                if not isinstance(slot, h5py.Group):
                    continue
                for group in [slot] + [h for n, h in slot.items() if n.startswith("film") and isinstance(h, h5py.Group)]:
                    if "n_vertices" in group.attrs and "n_faces" in group.attrs:
                        nv, nf = int(group.attrs["n_vertices"]), int(group.attrs["n_faces"])
                        nl = int(group.attrs["n_cone_loop"]) if "n_cone_loop" in group.attrs else 0
                        npath = int(group.attrs["n_path"]) if "n_path" in group.attrs else 0
                        nlin = int(group.attrs["n_linearisation"]) if "n_linearisation" in group.attrs else 0
                        for key, rows in (("vertices", nv), ("tags", nv), ("faces", nf), ("cone_loop", nl),
                                          ("path_correction", npath), ("linearisation_points", nlin)):
                            if key in group and group[key].shape[0] > rows:
                                group[key].resize(rows, axis=0)
            g.attrs["status"] = status

        try:
            self._replace(change, final=True)
            self.status = status
        finally:
            if self._file is not None:  # the replacement failed: the file stays as it was (running)
                self._file.close()
                self._file = None
            if self._lock is not None:
                self._lock.release()
            self._forget_handles()

    # ------------------------------------------------------------------ context manager
    def __enter__(self) -> "TrajectoryWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self._file is None:
            return False
        if exc_type is None:
            self.close("completed")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.close("stopped")
        else:
            message = _one_line(str(exc)) or exc_type.__name__
            self.close(f"failed: {message}")
        return False  # the exception (if any) propagates

    def __repr__(self) -> str:
        state = "closed" if self.closed else "open"
        return f"<TrajectoryWriter {str(self.path)!r} kind={self.kind!r} rows={self.n_rows} {state} status={self.status!r}>"


# ---------------------------------------------------------------------- reading
def _attr_str(value: Any) -> str:
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8")
    return str(value)


def open_for_reading(path: Union[str, Path]) -> h5py.File:
    """The HDF5 file at ``path`` open for reading, also while a writer has it (readers take no
    lock; they see the version of the file in place when they open it).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    h5py.File
        Open read-only.
    """
    return h5py.File(path, "r", locking=False)


def open_run_file(path: Union[str, Path]) -> h5py.File:
    """``path`` open for reading, or a RunFileError saying why not (one line): no such file, a
    directory or a device (never opened: a pipe would block), not HDF5, unreadable.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    h5py.File
        Open read-only.
    """
    path = Path(path)
    if not path.exists():
        raise RunFileError(f"{path}: no such file")
    if path.is_dir():
        raise RunFileError(f"{path} is a directory, not a run file")
    if not path.is_file():
        raise RunFileError(f"{path} is not a regular file")
    try:
        return open_for_reading(path)
    except OSError as exc:
        if isinstance(exc, PermissionError):
            raise RunFileError(f"cannot read {path}: permission denied") from None
        try:
            is_hdf5 = h5py.is_hdf5(path)
        except OSError:
            is_hdf5 = False
        if not is_hdf5:
            raise RunFileError(f"{path} is not an sqfilm trajectory file (not an HDF5 file)") from None
        raise RunFileError(f"{path} is damaged: {_one_line(exc)}") from None


def _damaged(path: Path, what: str) -> RunFileError:
    return RunFileError(f"{path} is damaged: {what}")


def _present_fields(path: Path, traj, fields: Mapping[str, Field]) -> dict:
    """The fields the file holds: all of ``fields``, or (a file written before foams and wall
    contact) all but :data:`_FOAM_FIELDS`; RunFileError for a file with only some of those."""
    newer = [name for name in _FOAM_FIELDS if name in traj]
    if not newer:
        return {name: field for name, field in fields.items() if name not in _FOAM_FIELDS}
    missing = [name for name in _FOAM_FIELDS if name not in traj]
    if missing:
        raise _damaged(path, f"trajectory/{missing[0]} is missing (trajectory/{newer[0]} is there)")
    return dict(fields)


def _row_count(path: Path, traj, fields: Mapping[str, Field] = FIELDS) -> int:
    """The number of complete rows, checked against the datasets (RunFileError if they disagree)."""
    present = [name for name in fields if name in traj]
    lengths = {name: int(traj[name].shape[0]) for name in present}
    if "n_rows" in traj.attrs:
        raw = traj.attrs["n_rows"]
        if not isinstance(raw, (numbers.Integral, np.integer)) or int(raw) < 0:
            raise _damaged(path, f"trajectory/n_rows is {raw!r}, not a count of rows")
        n = int(raw)
        if n == 0:
            return 0
        missing = [name for name in fields if name not in traj]
        if missing:
            raise _damaged(path, f"trajectory/{missing[0]} is missing ({n} rows recorded)")
        short = min(lengths, key=lengths.get)
        if lengths[short] < n:
            raise _damaged(path, f"trajectory/n_rows is {n} but trajectory/{short} holds {lengths[short]} rows")
        return n
    if not present:
        return 0
    if len(present) < len(fields) or len(set(lengths.values())) != 1:
        missing = [name for name in fields if name not in traj]
        what = f"trajectory/{missing[0]} is missing" if missing else "its trajectory datasets differ in length"
        raise _damaged(path, f"trajectory/n_rows is missing and {what}")
    return next(iter(lengths.values()))  # a file of an earlier writer: datasets exactly the rows


def _read_rows(path: Path, traj, n: int, fields: Mapping[str, Field] = FIELDS) -> dict:
    trajectory = {}
    for name, field in fields.items():
        dtype, shape = field.dtype, field.shape
        if n == 0:
            trajectory[name] = np.zeros((0,) + shape, dtype=dtype)
            continue
        ds = traj[name]
        if ds.shape[1:] != shape:
            raise _damaged(path, f"trajectory/{name} has rows of shape {ds.shape[1:]}, not {shape}")
        trajectory[name] = np.asarray(ds[:n], dtype=dtype)
    if n:
        # A row never written holds the fill value (-1, NaN; zeros in a file of an earlier writer): its
        # step is not its index and its R is not a rotation.
        bad = np.flatnonzero(trajectory["step"] != np.arange(n))
        if len(bad):
            k = int(bad[0])
            raise _damaged(path, f"row {k} of {n} was never written completely (its step is "
                                 f"{int(trajectory['step'][k])}, not {k})")
        R = trajectory["R"].reshape(n, 9)
        zero = np.flatnonzero(~np.isfinite(R).all(axis=1) | ~np.any(R != 0.0, axis=1))
        if len(zero):
            what = "zero" if np.isfinite(R[zero[0]]).all() else "not a number"
            raise _damaged(path, f"row {int(zero[0])} of {n} was never written completely (its R is {what})")
        # Bytes overwritten inside the rows: random bytes read as float64 are almost surely of a
        # magnitude no run writes (lengths, forces and areas stay far below 1e15 within the limits
        # of the parameters), so a row holding one is not taken for data.
        for name, values in trajectory.items():
            if values.dtype == np.float64:
                wild = np.flatnonzero((np.abs(values) > _LARGEST_VALUE).reshape(n, -1).any(axis=1))
                if len(wild):
                    k = int(wild[0])
                    value = values[k].reshape(-1)[np.abs(values[k].reshape(-1)) > _LARGEST_VALUE][0]
                    raise _damaged(path, f"row {k} of {n} holds {name} = {value:g}, beyond any value a run writes")
    return trajectory


def _derived_column(name: str, trajectory: dict, events: list, n: int, films: int) -> np.ndarray:
    """A field a file written before foams and wall contact lacks, from what the file has: no
    contact reaction, and the one film's values those of the run (its height is not recorded:
    NaN; its state from the attached flag and the detach event)."""
    field = fields_for(films)[name]
    dtype, shape = field.dtype, field.shape
    if n == 0 or name in FIELDS:
        return np.zeros((n,) + shape, dtype=dtype)
    if name == "film_state":
        steps = trajectory["step"]
        state = np.where(trajectory["attached"], FILM_STATE_CODES["attached"], FILM_STATE_CODES["above"])
        for kind, step in events:
            if kind == "detach":
                state[steps >= step] = FILM_STATE_CODES["below"]
        return state.astype(dtype).reshape((n,) + shape)
    source = {"film_area": "area", "film_dp": "dp", "film_volume": "volume_lower",
              "film_contact_length": "contact_length", "film_Fn": "Fn", "film_Fp": "Fp"}.get(name)
    if source is None:
        return np.full((n,) + shape, np.nan, dtype=dtype)
    return np.asarray(trajectory[source], dtype=dtype).reshape((n,) + shape)


def _read(path: Path, f: h5py.File) -> dict:
    attrs = f.attrs
    missing = [key for key in ("config", "status") if key not in attrs]
    if missing or "trajectory" not in f:
        raise RunFileError(f"{path} is not an sqfilm trajectory file (missing {', '.join(missing) or 'trajectory'})")
    try:
        config = json.loads(_attr_str(attrs["config"]))
    except ValueError as exc:
        raise _damaged(path, f"its config is not valid JSON ({exc})") from None
    if not isinstance(config, dict):
        raise _damaged(path, "its config is not a table of parameters")
    try:
        resolved = json.loads(_attr_str(attrs["resolved"])) if "resolved" in attrs else {}
    except ValueError as exc:
        raise _damaged(path, f"its resolved parameters are not valid JSON ({exc})") from None
    out: dict = {
        "config": config,
        "resolved": resolved,
        "status": _attr_str(attrs["status"]),
        "kind": _attr_str(attrs["kind"]) if "kind" in attrs else "",
        "sqfilm_version": _attr_str(attrs["sqfilm_version"]) if "sqfilm_version" in attrs else "",
    }
    traj = f["trajectory"]
    if not isinstance(traj, h5py.Group):
        raise _damaged(path, "trajectory is not a group")
    films = _films_of(config)
    fields = fields_for(films)

    events, event_films = [], []
    if "events" in f and "kind" in f["events"] and "step" in f["events"]:
        kinds = f["events"]["kind"].asstr()[...]
        steps = f["events"]["step"][...]
        m = min(len(kinds), len(steps))
        film_of = f["events"]["film"][...] if "film" in f["events"] else None
        if film_of is not None:
            m = min(m, len(film_of))
        events = [(str(kinds[i]), int(steps[i])) for i in range(m)]
        # a file from before foams: its attach and detach are of its one film, the rest of the tube
        event_films = [int(film_of[i]) if film_of is not None else (0 if kinds[i] in ("attach", "detach") else -1)
                       for i in range(m)]
    out["events"] = events
    out["event_films"] = event_films

    present = _present_fields(path, traj, fields)
    n = _row_count(path, traj, present)
    trajectory = _read_rows(path, traj, n, present)
    for name in fields:
        if name not in trajectory:
            trajectory[name] = _derived_column(name, trajectory, events, n, films)
    out["trajectory"] = {name: trajectory[name] for name in fields}

    snapshots = {}
    if "snapshots" in f:
        for name, group in f["snapshots"].items():
            if not name.lstrip("-").isdigit():
                raise _damaged(path, f"snapshots/{name} is not named by a step")
            if isinstance(group, h5py.Group) and "vertices" in group and "faces" in group:
                snapshots[int(name)] = (np.asarray(group["vertices"][...], dtype=np.float64),
                                        np.asarray(group["faces"][...], dtype=np.int64))
    out["snapshots"] = dict(sorted(snapshots.items()))
    return out


def read_run_file(path: Union[str, Path], read: Callable[[h5py.File], Any]) -> Any:
    """``read(f)`` on the file opened by :func:`open_run_file`; any failure of HDF5 inside (a
    damaged file) becomes one RunFileError line.

    Parameters
    ----------
    path : str or Path
        The file.
    read : callable
        ``read(f) -> value`` on the open file.

    Returns
    -------
    object
        What ``read`` returned.
    """
    path = Path(path)
    with open_run_file(path) as f:
        try:
            return read(f)
        except RunFileError:
            raise
        except (OSError, RuntimeError, KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            text = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc  # no quotes around it
            raise _damaged(path, _one_line(text) or type(exc).__name__) from None


def load(path: Union[str, Path]) -> dict:
    """Everything in a trajectory file as plain Python / numpy values::

        {"config": dict, "resolved": dict, "status": str, "kind": str, "sqfilm_version": str,
         "trajectory": {field: array}, "events": [(kind, step), ...], "event_films": [film, ...],
         "snapshots": {step: (vertices, faces)}}

``config`` holds the fields as given (``Config.from_dict(data["config"])`` is the run's Config),
``resolved`` the values used, defaults filled in (empty for a file written without them).

    Works on a file whose writer was killed (status ``running``): the complete rows are returned
    (a row half-written when the process died is not one of them). A file without rows gives
    zero-length arrays of the right shapes. ``event_films`` has the film of each event (-1 for
    the wall and the base). A file written before foams and wall contact gets the columns it
    implies (no reaction; its one film's values those of the run, its height NaN). A missing,
    foreign or damaged file (a dataset missing, ``n_rows`` beyond the datasets, a row never
    written) is a :class:`RunFileError`.

    Parameters
    ----------
    path : str or Path
        A run or probe file.

    Returns
    -------
    dict
        As above.
    """
    path = Path(path)
    return read_run_file(path, lambda f: _read(path, f))


def _slot_films(slot) -> list:
    """The film groups of a slot: the slot itself (one film), or its groups film0, film1, ..."""
    if any(n in slot for n in _MESH) or "film0" not in slot:
        return [("", slot)]
    groups = []
    while f"film{len(groups)}" in slot:
        groups.append((f"/film{len(groups)}", slot[f"film{len(groups)}"]))
    return groups


def _valid_slots(path: Path, f: h5py.File) -> list:
    """The checkpoint slots that hold complete films (step >= 0), each checked: (step, name, [(sub, group)])."""
    slots = []
    for name, g in f["checkpoint"].items():
        if not isinstance(g, h5py.Group):
            raise _damaged(path, f"checkpoint/{name} is not a group")
        step = int(g.attrs.get("step", -1))
        if step < 0:
            continue  # being written when the writer stopped: the other slot holds the films before
        films = _slot_films(g)
        for sub, h in films:
            if not isinstance(h, h5py.Group):
                raise _damaged(path, f"checkpoint/{name}{sub} is not a group")
            missing = [k for k in _MESH if k not in h] + \
                      [k for k in ("state", "dp", "object_below") if k not in h.attrs]
            if missing:
                raise _damaged(path, f"checkpoint/{name}{sub} (step {step}) lacks {', '.join(missing)}")
        slots.append((step, name, films))
    return slots


def _slot_film(path: Path, name: str, g, step: int) -> dict:
    nv = int(g.attrs["n_vertices"]) if "n_vertices" in g.attrs else g["vertices"].shape[0]
    nf = int(g.attrs["n_faces"]) if "n_faces" in g.attrs else g["faces"].shape[0]
    where = f"checkpoint/{name} (step {step})"
    if not (0 < nv <= g["vertices"].shape[0] and nv <= g["tags"].shape[0] and 0 < nf <= g["faces"].shape[0]):
        raise _damaged(path, f"{where} claims {nv} vertices and {nf} faces but holds fewer")
    vertices = np.asarray(g["vertices"][:nv], dtype=np.float64)
    faces = np.asarray(g["faces"][:nf])
    tags = np.asarray(g["tags"][:nv])
    if vertices.shape != (nv, 3) or faces.shape != (nf, 3) or not np.issubdtype(faces.dtype, np.integer):
        raise _damaged(path, f"{where} is not a triangle mesh")
    if not np.all(np.isfinite(vertices)):
        raise _damaged(path, f"{where} has vertices that are not finite")
    if faces.min() < 0 or faces.max() >= nv:
        raise _damaged(path, f"{where} has faces referring to missing vertices")
    if not np.all(np.isin(tags, (0, 1, 2))):
        raise _damaged(path, f"{where} has vertex tags other than 0, 1, 2")
    dp = float(g.attrs["dp"])
    if not math.isfinite(dp):
        raise _damaged(path, f"{where} has a pressure jump that is not finite")
    cone_reference = None
    nl = int(g.attrs["n_cone_loop"]) if "n_cone_loop" in g.attrs else 0
    if nl > 0:
        if "cone_loop" not in g or g["cone_loop"].shape[0] < nl:
            raise _damaged(path, f"{where} claims {nl} cone-reference loop vertices but holds fewer")
        loop = np.asarray(g["cone_loop"][:nl], dtype=np.float64)
        cone_volume = float(g.attrs["cone_volume"])
        if loop.shape != (nl, 3) or not np.all(np.isfinite(loop)) or not math.isfinite(cone_volume):
            raise _damaged(path, f"{where} has a cone-volume reference that is not finite")
        cone_reference = (loop, cone_volume, int(g.attrs["cone_rebases"]))
    path_term = None
    npath = int(g.attrs["n_path"]) if "n_path" in g.attrs else 0  # none in a file from before the path term
    if npath > 0:
        if npath != nv or "path_correction" not in g or g["path_correction"].shape[0] < npath or not all(
                name in g.attrs for name in ("path_dmu", "path_dcentre", "path_drotation")):
            raise _damaged(path, f"{where} claims a path term of {npath} rows for {nv} vertices but does not hold it")
        correction = np.asarray(g["path_correction"][:npath], dtype=np.float64)
        dmu = float(g.attrs["path_dmu"])
        dcentre = np.asarray(g.attrs["path_dcentre"], dtype=np.float64)
        drotation = np.asarray(g.attrs["path_drotation"], dtype=np.float64)
        if correction.shape != (nv, 3) or dcentre.shape != (3,) or drotation.shape != (3,) or not (
                np.all(np.isfinite(correction)) and math.isfinite(dmu) and np.all(np.isfinite(dcentre))
                and np.all(np.isfinite(drotation))):
            raise _damaged(path, f"{where} has a path term that is not finite")
        path_term = (correction, dmu, dcentre, drotation)
    linearisation = None
    nlin = int(g.attrs["n_linearisation"]) if "n_linearisation" in g.attrs else 0  # none in older files
    if nlin > 0:
        if nlin != nv or "linearisation_points" not in g or g["linearisation_points"].shape[0] < nlin or not all(
                name in g.attrs for name in ("linearisation_mu", "linearisation_shift")):
            raise _damaged(path, f"{where} claims a linearisation of {nlin} rows for {nv} vertices but does not hold it")
        points = np.asarray(g["linearisation_points"][:nlin], dtype=np.float64)
        mu, shift = float(g.attrs["linearisation_mu"]), float(g.attrs["linearisation_shift"])
        if points.shape != (nv, 3) or not (np.all(np.isfinite(points)) and math.isfinite(mu)
                                           and math.isfinite(shift) and shift >= 0):
            raise _damaged(path, f"{where} has a linearisation that is not finite")
        linearisation = (points, mu, shift)
    return {"state": _attr_str(g.attrs["state"]), "dp": dp,
            "object_below": bool(g.attrs["object_below"]), "vertices": vertices,
            "faces": faces.astype(np.int64), "tags": tags.astype(np.int64), "cone_reference": cone_reference,
            "path_term": path_term, "linearisation": linearisation}


def checkpoint_steps(path: Union[str, Path]) -> list:
    """The steps whose film a run file's checkpoint holds, sorted ([] without a checkpoint);
    RunFileError for a damaged checkpoint.

    Parameters
    ----------
    path : str or Path
        A run file.

    Returns
    -------
    list of int
        The steps.
    """
    path = Path(path)

    def read(f):
        if "checkpoint" not in f:
            return []
        return sorted(step for step, _, _ in _valid_slots(path, f))

    return read_run_file(path, read)


def load_checkpoint(path: Union[str, Path], step: Optional[int] = None) -> Optional[dict]:
    """The films saved after ``step`` (default: the latest saved), or None if there are none::

        {"step": int, "films": [{"state": str, "dp": float, "object_below": bool,
                                 "vertices": (N, 3), "faces": (M, 3), "tags": (N,),
                                 "cone_reference": (loop (m, 3), volume, rebases) or None,
                                 "path_term": (correction (N, 3), dmu, dcentre (3,), drotation (3,)) or None,
                                 "linearisation": (points (N, 3), mu, shift) or None}, ...]}

    one entry per film, top first (one for a one-film tube). A slot that cannot be read, or whose
    mesh is inconsistent, is a :class:`RunFileError`.

    Parameters
    ----------
    path : str or Path
        A run file.
    step : int, optional
        The step of the film wanted.

    Returns
    -------
    dict or None
        As above.
    """
    path = Path(path)

    def read(f):
        if "checkpoint" not in f:
            return None
        slots = _valid_slots(path, f)
        if step is not None:
            slots = [item for item in slots if item[0] == int(step)]
        if not slots:
            return None
        s, name, films = max(slots, key=lambda item: item[0])
        return {"step": s, "films": [_slot_film(path, name + sub, g, s) for sub, g in films]}

    return read_run_file(path, read)
