"""HDF5 files of trajectories: one row per iteration, flushed as it goes (docs/model.md, "Run files").

Layout (plain ``h5py``)::

    /                      attrs: sqfilm_version, config (JSON), kind, status
    /trajectory/<field>    one chunked dataset per field, extendable along axis 0; attrs n_rows
                           = the complete rows (while a file is written, or after a kill, the
                           datasets may run up to one chunk past it; closing trims them)
    /events/kind, step     attach / detach events (variable-length str, int64)
    /snapshots/<step>/     vertices (N, 3) float64, faces (M, 3) int64   (optional)
/checkpoint/slot0|1/    the film after the last two steps, in turn: vertices, faces, tags (0 interior,
                       1 wall, 2 object); attrs step (-1 while written), state, dp, object_below
                       (runs only; what ``--resume`` restarts from)

``status`` is ``running`` while a writer has the file open, then ``detached``, ``stopped``,
``completed`` or ``failed: <reason>``. Every row, event and snapshot is flushed to disk as
soon as it is written, so a process killed half-way leaves a file that :func:`load` reads,
with every finished row and the status ``running``.
"""

from __future__ import annotations

import json
import numbers
from pathlib import Path
from typing import Any, Mapping, Optional, Union

import h5py
import numpy as np

from ..core.status import RunStatus, Status

__all__ = ["TrajectoryWriter", "load", "load_checkpoint", "open_for_reading", "FIELDS"]

#: The trajectory fields, in file order: name -> (dtype, shape of one row).
FIELDS: dict = {
    "step": (np.int64, ()),
    "centre": (np.float64, (3,)),
    "R": (np.float64, (3, 3)),
    "alpha": (np.float64, (3,)),
    "Fn": (np.float64, (3,)),
    "Fp": (np.float64, (3,)),
    "taun": (np.float64, (3,)),
    "taup": (np.float64, (3,)),
    "area": (np.float64, ()),
    "dp": (np.float64, ()),
    "volume_lower": (np.float64, ()),
    "contact_length": (np.float64, ()),
    "seconds": (np.float64, ()),
    "attached": (np.bool_, ()),
    "n_vertices": (np.int64, ()),
    "solver_iterations": (np.int64, ()),
}

_CHUNK_ROWS = 256
_EVENT_CHUNK = 64


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _row_value(name: str, value: Any) -> np.ndarray:
    """``value`` as the field's dtype and shape, or ValueError naming the field."""
    dtype, shape = FIELDS[name]
    if dtype is np.bool_:
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"row field {name!r} must be a bool, got {value!r}")
        return np.asarray(bool(value))
    a = np.asarray(value)
    if dtype is np.int64:
        if a.dtype == np.bool_ or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"row field {name!r} must be an integer, got {value!r}")
    else:
        if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"row field {name!r} must be real numbers, got {value!r}")
    if a.shape != shape:
        raise ValueError(f"row field {name!r} must have shape {shape}, got {a.shape}")
    return a.astype(dtype)


class TrajectoryWriter:
    """Writes a trajectory file row by row (see the module docstring for the layout).

    ``cfg`` is a :class:`~sqfilm.Config` (or a mapping of its fields); ``kind`` names what
    produced the file (``"probe"``, ``"run"``, ...). The file is created (overwritten) at once
    with ``status = "running"``; each :meth:`append`, :meth:`event` and :meth:`snapshot`
    flushes it. Use as a context manager: leaving the block normally closes with
    ``"completed"`` (unless :meth:`close` was already called), an exception closes with
    ``"failed: <message>"`` (``"stopped"`` for KeyboardInterrupt) and propagates.
    """

    def __init__(self, path: Union[str, Path], cfg: Any, kind: str = "probe") -> None:
        from .. import __version__

        if hasattr(cfg, "to_json"):
            config_json = cfg.to_json()
        elif isinstance(cfg, Mapping):
            config_json = json.dumps(dict(cfg))
        else:
            raise TypeError(f"cfg must be a sqfilm.Config or a mapping, got {type(cfg).__name__}")
        self.path = Path(path)
        self.kind = str(kind)
        self.n_rows = 0
        self.status = "running"
        self._datasets: Optional[dict] = None
        self._file: Optional[h5py.File] = h5py.File(self.path, "w")
        try:
            f = self._file
            f.attrs["sqfilm_version"] = str(__version__)
            f.attrs["config"] = config_json
            f.attrs["kind"] = self.kind
            f.attrs["status"] = self.status
            traj = f.create_group("trajectory")
            traj.attrs["n_rows"] = np.int64(0)
            events = f.create_group("events")
            events.create_dataset("kind", shape=(0,), maxshape=(None,), chunks=(_EVENT_CHUNK,),
                                  dtype=h5py.string_dtype())
            events.create_dataset("step", shape=(0,), maxshape=(None,), chunks=(_EVENT_CHUNK,),
                                  dtype=np.int64)
            f.flush()
        except BaseException:
            self._file.close()
            self._file = None
            self._datasets = None
            raise

    @classmethod
    def reopen(cls, path: Union[str, Path], cfg: Any = None) -> "TrajectoryWriter":
        """Open an existing trajectory file to append to it (``sqfilm run --resume``).

        Whatever a killed writer left half-done is cut away first: rows beyond the last
        complete one, and events and snapshots of steps after the last complete row. The
        status becomes ``running`` again until :meth:`close`. ``cfg``, if given, replaces the
        stored config (a resumed run may raise ``max_steps``).
        """
        path = Path(path)
        data = load(path)  # validates the file and finds the complete rows
        self = cls.__new__(cls)
        self.path = path
        self.kind = data["kind"]
        self.n_rows = n = len(data["trajectory"]["step"])
        last_step = int(data["trajectory"]["step"][-1]) if n else -1
        self.status = "running"
        self._datasets = None
        self._file = h5py.File(path, "a")
        try:
            f = self._file
            traj = f["trajectory"]
            for name in FIELDS:
                if name in traj and traj[name].shape[0] != n:
                    traj[name].resize(n, axis=0)
            traj.attrs["n_rows"] = np.int64(n)
            kept = [(k, s) for k, s in data["events"] if s <= last_step]
            for name in ("kind", "step"):
                f["events"][name].resize(len(kept), axis=0)
            if kept:
                f["events"]["kind"][:] = [k for k, _ in kept]
                f["events"]["step"][:] = np.array([s for _, s in kept], dtype=np.int64)
            if "snapshots" in f:
                for name in list(f["snapshots"]):
                    if int(name) > last_step:
                        del f["snapshots"][name]
            if cfg is not None:
                f.attrs["config"] = cfg.to_json() if hasattr(cfg, "to_json") else json.dumps(dict(cfg))
            f.attrs["status"] = self.status
            f.flush()
        except BaseException:
            f.close()
            self._file = None
            raise
        return self

    # ------------------------------------------------------------------ state
    @property
    def closed(self) -> bool:
        return self._file is None

    def _open_file(self) -> h5py.File:
        if self._file is None:
            raise ValueError(f"the trajectory writer of {self.path} is closed")
        return self._file

    # ------------------------------------------------------------------ writing
    def append(self, row: Mapping[str, Any]) -> None:
        """Write one row (keys exactly :data:`FIELDS`) and flush. The row is checked in full
        before anything is written, so a bad row leaves the file unchanged."""
        f = self._open_file()
        keys = set(row)
        if keys != set(FIELDS):
            missing = sorted(set(FIELDS) - keys)
            extra = sorted(str(k) for k in keys - set(FIELDS))
            parts = []
            if missing:
                parts.append(f"missing {', '.join(missing)}")
            if extra:
                parts.append(f"unknown {', '.join(extra)}")
            raise ValueError(f"a trajectory row needs exactly the fields {', '.join(FIELDS)}: {'; '.join(parts)}")
        values = {name: _row_value(name, row[name]) for name in FIELDS}
        traj = f["trajectory"]
        n = self.n_rows
        datasets = self._row_datasets(traj)
        if n >= datasets["step"].shape[0]:
            # Grow a chunk at a time (one resize per dataset every _CHUNK_ROWS rows, not per row):
            # attrs n_rows says how many rows are complete, and close() trims the datasets to it.
            for ds in datasets.values():
                ds.resize(n + _CHUNK_ROWS, axis=0)
        for name, ds in datasets.items():
            ds[n] = values[name]
        self.n_rows = n + 1
        traj.attrs["n_rows"] = np.int64(self.n_rows)
        f.flush()

    def _row_datasets(self, traj) -> dict:
        """The trajectory datasets by name, created on the first row and kept (an h5py lookup by
        name costs more than the write of a row)."""
        if self._datasets is None:
            for name, (dtype, shape) in FIELDS.items():
                if name not in traj:
                    traj.create_dataset(name, shape=(0,) + shape, maxshape=(None,) + shape,
                                        chunks=(_CHUNK_ROWS,) + shape, dtype=dtype)
            self._datasets = {name: traj[name] for name in FIELDS}
        return self._datasets

    def event(self, kind: str, step: int) -> None:
        """Record an event (``"attach"``, ``"detach"``, ...) at ``step`` and flush."""
        f = self._open_file()
        if not isinstance(kind, str) or not kind:
            raise ValueError(f"an event kind must be a non-empty string, got {kind!r}")
        if isinstance(step, bool) or not isinstance(step, numbers.Integral):
            raise ValueError(f"an event step must be an integer, got {step!r}")
        events = f["events"]
        n = min(events["kind"].shape[0], events["step"].shape[0])
        events["step"].resize(n + 1, axis=0)
        events["step"][n] = int(step)
        events["kind"].resize(n + 1, axis=0)
        events["kind"][n] = kind
        f.flush()

    def snapshot(self, step: int, vertices: Any, faces: Any) -> None:
        """Write the mesh at ``step`` to ``snapshots/<step>`` and flush."""
        f = self._open_file()
        if isinstance(step, bool) or not isinstance(step, numbers.Integral):
            raise ValueError(f"a snapshot step must be an integer, got {step!r}")
        v = np.asarray(vertices)
        t = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3 or not (np.issubdtype(v.dtype, np.floating) or np.issubdtype(v.dtype, np.integer)):
            raise ValueError(f"snapshot vertices must be real numbers of shape (N, 3), got {v.dtype} {v.shape}")
        if t.ndim != 2 or t.shape[1] != 3 or not np.issubdtype(t.dtype, np.integer):
            raise ValueError(f"snapshot faces must be integers of shape (M, 3), got {t.dtype} {t.shape}")
        snaps = f.require_group("snapshots")
        name = str(int(step))
        if name in snaps:
            raise ValueError(f"a snapshot of step {int(step)} was already written")
        group = snaps.create_group(name)
        group.create_dataset("vertices", data=v.astype(np.float64))
        group.create_dataset("faces", data=t.astype(np.int64))
        f.flush()

    def checkpoint(self, step: int, state: str, vertices: Any, faces: Any, tags: Any, dp: float,
                   object_below: bool, cone_reference: Optional[tuple] = None) -> None:
        """Save the film after ``step`` (what ``--resume`` restarts from) in ``checkpoint/slot<step % 2>``.

        Two slots, rewritten in place in turn (resizable datasets: the file does not grow with the
        steps). A slot is marked invalid (step -1) while it is written, so a process killed at any
        moment leaves the other slot intact: written before a step's row, the checkpoint of the
        last complete row is always on disk. ``cone_reference`` is the film's cone-volume reference
        ``(loop (m, 3), volume, rebases)`` (``Film.cone_reference``): the warm solver carries it from
        step to step, so a film restored without it continues the run only to quadrature error."""
        f = self._open_file()
        group = f.require_group("checkpoint").require_group(f"slot{int(step) % 2}")
        group.attrs["step"] = np.int64(-1)
        f.flush()
        arrays = {"vertices": np.asarray(vertices, dtype=np.float64), "faces": np.asarray(faces, dtype=np.int64),
                  "tags": np.asarray(tags, dtype=np.int8)}
        if cone_reference is not None:
            arrays["cone_loop"] = np.asarray(cone_reference[0], dtype=np.float64).reshape(-1, 3)
        elif "cone_loop" in group:
            del group["cone_loop"]
        for name, a in arrays.items():
            if name not in group:
                group.create_dataset(name, shape=(0,) + a.shape[1:], maxshape=(None,) + a.shape[1:],
                                     chunks=(1024,) + a.shape[1:], dtype=a.dtype)
            ds = group[name]
            ds.resize(a.shape[0], axis=0)
            ds[...] = a
        group.attrs["state"] = str(state)
        group.attrs["dp"] = float(dp)
        group.attrs["object_below"] = bool(object_below)
        group.attrs["cone_volume"] = float(cone_reference[1]) if cone_reference is not None else 0.0
        group.attrs["cone_rebases"] = int(cone_reference[2]) if cone_reference is not None else 0
        f.flush()
        group.attrs["step"] = np.int64(step)
        f.flush()

    def close(self, status: str) -> None:
        """Set the final status (``detached``, ``stopped``, ``completed`` or ``failed: <reason>``)
        and close the file. Closing a closed writer does nothing."""
        if self._file is None:
            return
        parsed = RunStatus.parse(status)  # ValueError for text that is not a status
        if parsed.kind is Status.RUNNING:
            raise ValueError("a closed trajectory file cannot have status 'running'")
        status = parsed.text
        try:
            for ds in (self._datasets or {}).values():
                ds.resize(self.n_rows, axis=0)  # drop the unused end of the last chunk
            self._file.attrs["status"] = status
            self.status = status
            self._file.flush()
        finally:
            self._file.close()
            self._file = None
            self._datasets = None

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
    if isinstance(value, bytes):
        return value.decode("utf-8")
    return str(value)


def open_for_reading(path: Union[str, Path]) -> h5py.File:
    """The HDF5 file at ``path`` open for reading, also while another process writes it."""
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        # a file still open for writing by another process is locked; it is readable anyway
        if "lock" not in str(exc).lower():
            raise
        return h5py.File(path, "r", locking=False)


def load(path: Union[str, Path]) -> dict:
    """Everything in a trajectory file as plain Python / numpy values::

        {"config": dict, "status": str, "kind": str, "sqfilm_version": str,
         "trajectory": {field: array}, "events": [(kind, step), ...],
         "snapshots": {step: (vertices, faces)}}

    Works on a file whose writer was killed (status ``running``): only complete rows are
    returned (a row half-written when the process died is dropped). A file without rows
    gives zero-length arrays of the right shapes.
    """
    with open_for_reading(path) as f:
        attrs = f.attrs
        missing = [key for key in ("config", "status") if key not in attrs]
        if missing or "trajectory" not in f:
            raise ValueError(f"{path} is not an sqfilm trajectory file (missing {', '.join(missing) or 'trajectory'})")
        out: dict = {
            "config": json.loads(_attr_str(attrs["config"])),
            "status": _attr_str(attrs["status"]),
            "kind": _attr_str(attrs["kind"]) if "kind" in attrs else "",
            "sqfilm_version": _attr_str(attrs["sqfilm_version"]) if "sqfilm_version" in attrs else "",
        }

        traj = f["trajectory"]
        lengths = [traj[name].shape[0] for name in FIELDS if name in traj]
        if len(lengths) < len(FIELDS):
            n = 0  # datasets are created together on the first row: a partial set has no full row
        else:
            n = min(lengths)
            if "n_rows" in traj.attrs:
                n = min(n, int(traj.attrs["n_rows"]))
        trajectory = {}
        for name, (dtype, shape) in FIELDS.items():
            if n and name in traj:
                trajectory[name] = np.asarray(traj[name][:n], dtype=dtype)
            else:
                trajectory[name] = np.zeros((0,) + shape, dtype=dtype)
        out["trajectory"] = trajectory

        events = []
        if "events" in f and "kind" in f["events"] and "step" in f["events"]:
            kinds = f["events"]["kind"].asstr()[...]
            steps = f["events"]["step"][...]
            m = min(len(kinds), len(steps))
            events = [(str(kinds[i]), int(steps[i])) for i in range(m)]
        out["events"] = events

        snapshots = {}
        if "snapshots" in f:
            for name, group in f["snapshots"].items():
                if "vertices" in group and "faces" in group:
                    snapshots[int(name)] = (np.asarray(group["vertices"][...], dtype=np.float64),
                                            np.asarray(group["faces"][...], dtype=np.int64))
        out["snapshots"] = dict(sorted(snapshots.items()))
    return out


def load_checkpoint(path: Union[str, Path], step: Optional[int] = None) -> Optional[dict]:
    """The film saved after ``step`` (default: the latest saved), or None if there is none::

        {"step": int, "state": str, "dp": float, "object_below": bool,
         "vertices": (N, 3), "faces": (M, 3), "tags": (N,), "cone_reference": ((m, 3), float, int) or None}
    """
    with open_for_reading(path) as f:
        if "checkpoint" not in f:
            return None
        slots = []
        for g in f["checkpoint"].values():
            if isinstance(g, h5py.Group) and all(n in g for n in ("vertices", "faces", "tags")) \
                    and int(g.attrs.get("step", -1)) >= 0:
                slots.append(g)
        if step is not None:
            slots = [g for g in slots if int(g.attrs["step"]) == int(step)]
        if not slots:
            return None
        g = max(slots, key=lambda g: int(g.attrs["step"]))
        return {"step": int(g.attrs["step"]), "state": _attr_str(g.attrs["state"]), "dp": float(g.attrs["dp"]),
                "object_below": bool(g.attrs["object_below"]),
                "vertices": np.asarray(g["vertices"][...], dtype=np.float64),
                "faces": np.asarray(g["faces"][...], dtype=np.int64),
                "tags": np.asarray(g["tags"][...], dtype=np.int64),
                "cone_reference": ((np.asarray(g["cone_loop"][...], dtype=np.float64), float(g.attrs["cone_volume"]),
                                    int(g.attrs.get("cone_rebases", 0))) if "cone_loop" in g else None)}
