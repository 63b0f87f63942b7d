"""Mesh export of a trajectory snapshot, for ParaView and other viewers (``sqfilm export``).

A trajectory file (:mod:`sqfilm.io.h5io`) may hold the film mesh of some steps in
``snapshots/<step>`` (``vertices`` N x 3, ``faces`` M x 3, written with ``snapshot_every``).
:func:`export_snapshot` writes one of them with meshio as

- VTU (VTK unstructured grid, binary, float64 points), with the point data ``z`` (the height of
  each vertex) and ``tag`` (0 interior, 1 wall, 2 object), for ParaView / VisIt;
- PLY (binary, float64 points, int32 faces) or OBJ (text, every coordinate written as the shortest
  decimal that reads back to the same float64): plain geometry, no extra data.

Only the requested snapshot is read from the file (not the whole trajectory). Every snapshot at
once, with the object, as a ParaView time series: :mod:`sqfilm.io.series`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import NamedTuple, Optional, Tuple, Union

import numpy as np

from .h5io import RunFileError, read_run_file
from .outputs import OutputError, atomic_output, check_output_file

__all__ = ["export_snapshot", "export_target", "snapshot_steps", "read_snapshot", "read_film", "Film", "FORMATS"]

#: The supported formats (also the file suffixes).
FORMATS = ("vtu", "ply", "obj")

_HINT = "write them with --snapshot-every N"


def _formats_text(dot: bool = False) -> str:
    names = [("." if dot else "") + name for name in FORMATS]
    return ", ".join(names[:-1]) + " or " + names[-1]


def _steps_text(steps) -> str:
    """``0, 10, 20`` (long lists shortened to their ends and the count)."""
    steps = [str(s) for s in steps]
    if len(steps) <= 12:
        return ", ".join(steps)
    return f"{', '.join(steps[:5])}, ..., {', '.join(steps[-5:])} ({len(steps)} snapshots)"


def _check_trajectory(f, path: Path) -> None:
    missing = [key for key in ("config", "status") if key not in f.attrs]
    if "trajectory" not in f:
        missing.append("trajectory")
    if missing:
        raise RunFileError(f"{path} is not an sqfilm trajectory file (missing {', '.join(missing)})")


def _steps_in(f) -> list:
    """The steps of the complete snapshot groups of an open file, sorted."""
    steps = []
    if "snapshots" in f:
        for name, group in f["snapshots"].items():
            if not name.lstrip("-").isdigit():
                continue
            if "vertices" in group and "faces" in group:
                steps.append(int(name))
    return sorted(steps)


def snapshot_steps(path: Union[str, Path]) -> list:
    """The steps that have a snapshot in the trajectory file ``path``, sorted.

    Parameters
    ----------
    path : str or Path
        The run file.

    Returns
    -------
    list of int
        The steps.
    """
    path = Path(path)

    def read(f):
        _check_trajectory(f, path)
        return _steps_in(f)

    return read_run_file(path, read)


class Film(NamedTuple):
    """One film snapshot of a run file.

    Parameters
    ----------
    step : int
        The step of the snapshot.
    vertices : ndarray, shape (N, 3)
        Vertex positions (length units).
    faces : ndarray of int64, shape (M, 3)
        Triangles, 0-based vertex indices.
    tags : ndarray of int8, shape (N,)
        Vertex tags, 0 interior, 1 wall, 2 object (stored, or for a file written without them
        found from the mesh: boundary vertices on the wall's circle are wall vertices, the other
        boundary vertices object vertices).
    """

    step: int
    vertices: np.ndarray
    faces: np.ndarray
    tags: np.ndarray


def read_film(path: Union[str, Path], step: Optional[int] = None) -> Film:
    """One snapshot of a run file with its vertex tags.

    Parameters
    ----------
    path : str or Path
        The run file.
    step : int, optional
        The step of the snapshot; the last snapshot if not given.

    Returns
    -------
    Film
        The snapshot's step, vertices, faces and tags.

    Raises
    ------
    ValueError
        One line, if the file is not a trajectory or has no snapshot of that step.
    """
    path = Path(path)
    if step is not None and (isinstance(step, bool) or not isinstance(step, (int, np.integer))):
        raise ValueError(f"step must be an integer, got {step!r}")

    def read(f):
        _check_trajectory(f, path)
        steps = _steps_in(f)
        if not steps:
            raise RunFileError(f"{path} has no snapshots ({_HINT})")
        chosen = steps[-1] if step is None else int(step)
        if chosen not in steps:
            raise RunFileError(f"no snapshot of step {chosen} in {path} "
                               f"(snapshots at steps {_steps_text(steps)}; {_HINT})")
        group = f["snapshots"][str(chosen)]
        tags = np.asarray(group["tags"][...]) if "tags" in group else None
        r_c = float(json.loads(f.attrs["config"]).get("r_c", 4.0)) if tags is None else 0.0
        return (chosen, np.asarray(group["vertices"][...], dtype=np.float64), np.asarray(group["faces"][...]),
                tags, r_c)

    step, vertices, faces, tags, r_c = read_run_file(path, read)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3 \
            or not np.issubdtype(faces.dtype, np.integer):
        raise ValueError(f"the snapshot of step {step} in {path} is not a triangle mesh "
                         f"(vertices {vertices.shape}, faces {faces.dtype} {faces.shape})")
    faces = faces.astype(np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(f"the snapshot of step {step} in {path} has faces referring to missing vertices")
    if tags is None:
        tags = _tags_from_mesh(vertices, faces, r_c)
    elif tags.shape != (len(vertices),):
        raise ValueError(f"the snapshot of step {step} in {path} has {len(tags)} tags for {len(vertices)} vertices")
    return Film(step, vertices, faces, tags.astype(np.int8))


def _tags_from_mesh(vertices: np.ndarray, faces: np.ndarray, r_c: float) -> np.ndarray:
    """The vertex tags of a film from its mesh alone: a boundary vertex (on an edge of one
    triangle) lies on the wall when it is on the wall's circle (to 1e-9 r_c: wall vertices are
    projected onto it exactly), else on the object."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = np.unique(unique[counts == 1])
    tags = np.zeros(len(vertices), dtype=np.int8)
    radius = np.hypot(vertices[boundary, 0], vertices[boundary, 1])
    tags[boundary] = np.where(np.abs(radius - r_c) <= 1e-9 * r_c, 1, 2)
    return tags


def read_snapshot(path: Union[str, Path], step: Optional[int] = None) -> Tuple[int, np.ndarray, np.ndarray]:
    """``(step, vertices, faces)`` of one snapshot (the last one when ``step`` is None).

    Parameters
    ----------
    path : str or Path
        The run file.
    step : int, optional
        The step of the snapshot; the last snapshot if not given.

    Returns
    -------
    step : int
        The snapshot's step.
    vertices : ndarray, shape (N, 3)
        Vertex positions.
    faces : ndarray of int64, shape (M, 3)
        Triangles.

    Raises
    ------
    ValueError
        One line, if the file is not a trajectory or has no snapshot of that step.
    """
    film = read_film(path, step)
    return film.step, film.vertices, film.faces


def _format_of(out: Optional[Path], fmt: Optional[str]) -> str:
    if fmt is not None:
        if not isinstance(fmt, str) or fmt.lower().lstrip(".") not in FORMATS:
            raise ValueError(f"format {fmt!r} is not supported (use {_formats_text()})")
        fmt = fmt.lower().lstrip(".")
        if out is not None and out.suffix and out.suffix.lower() != "." + fmt:
            raise ValueError(f"{out} has the suffix {out.suffix} but the format is {fmt} "
                             f"(use a .{fmt} file or leave the format out)")
        return fmt
    if out is None:
        return "vtu"
    suffix = out.suffix.lower().lstrip(".")
    if suffix not in FORMATS:
        what = f"the suffix {out.suffix} is not a mesh format sqfilm writes" if out.suffix else "it has no suffix"
        raise ValueError(f"cannot write {out}: {what} (use {_formats_text(dot=True)})")
    return suffix


def export_target(path: Union[str, Path], step: Optional[int] = None, out: Union[str, Path, None] = None,
                  fmt: Optional[str] = None) -> Tuple[int, Path, str]:
    """``(step, out, fmt)`` that :func:`export_snapshot` would write with these arguments (the last
    snapshot for ``step=None``, the default ``out`` next to the run), read from the snapshot list
    alone: what a command checks before it writes. ValueError (one line) as export_snapshot.

    Parameters
    ----------
    path : str or Path
        The run file.
    step : int, optional
        The snapshot's step.
    out : str or Path, optional
        The mesh file to write.
    fmt : {"vtu", "ply", "obj"}, optional
        The format.

    Returns
    -------
    step : int
        The snapshot's step.
    out : Path
        The file export_snapshot writes.
    fmt : str
        Its format.
    """
    path = Path(path)
    out_path = Path(out) if out is not None else None
    fmt = _format_of(out_path, fmt)  # checked before reading: a bad format costs nothing
    if step is not None and (isinstance(step, bool) or not isinstance(step, (int, np.integer))):
        raise ValueError(f"step must be an integer, got {step!r}")
    steps = snapshot_steps(path)
    if not steps:
        raise ValueError(f"{path} has no snapshots ({_HINT})")
    chosen = steps[-1] if step is None else int(step)
    if chosen not in steps:
        raise ValueError(f"no snapshot of step {chosen} in {path} (snapshots at steps {_steps_text(steps)}; {_HINT})")
    if out_path is None:
        out_path = path.with_name(f"{path.stem}_step{chosen}.{fmt}")
    return chosen, out_path, fmt


def export_snapshot(path: Union[str, Path], step: Optional[int] = None, out: Union[str, Path, None] = None,
                    fmt: Optional[str] = None, overwrite: bool = False) -> Path:
    """Write the film of one snapshot of the trajectory file ``path`` as a mesh; returns the path.

    ``step=None``: the last snapshot. ``fmt``: ``"vtu"``, ``"ply"`` or ``"obj"``; by default the
    suffix of ``out``, and VTU when ``out`` is not given either. ``out`` defaults to
    ``<run stem>_step<N>.<fmt>`` next to ``path``. Every problem (no such file, not a trajectory,
    no snapshot of that step, unsupported format, unwritable ``out``, an existing ``out`` unless
    ``overwrite``) is a one-line ValueError. The mesh file is written whole or not at all
    (:func:`sqfilm.io.outputs.atomic_output`).

    Parameters
    ----------
    path : str or Path
        The run file.
    step : int, optional
        The snapshot's step.
    out : str or Path, optional
        The mesh file to write.
    fmt : {"vtu", "ply", "obj"}, optional
        The format.
    overwrite : bool, optional
        Replace ``out`` if it exists.

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    step, out_path, fmt = export_target(path, step, out, fmt)
    check_output_file(out_path, "out", force=overwrite)
    if os.path.exists(out_path) and os.path.samefile(out_path, path):
        raise ValueError(f"{out_path} is the trajectory file itself")
    step, vertices, faces, tags = read_film(path, step)

    try:
        import meshio
    except ImportError as exc:  # a runtime dependency; missing only in a broken install
        raise RuntimeError(f"sqfilm export needs meshio (pip install meshio): {exc}") from None

    if fmt == "vtu":
        mesh = meshio.Mesh(vertices, [("triangle", faces)], point_data={"z": vertices[:, 2].copy(), "tag": tags})
    elif fmt == "ply":
        if len(vertices) >= 2**31:
            raise ValueError(f"the snapshot of step {step} has too many vertices for PLY")
        # PLY has no 64-bit integers: write int32 indices (meshio would cast with a warning)
        mesh = meshio.Mesh(vertices, [("triangle", faces.astype(np.int32))])
    else:
        mesh = meshio.Mesh(vertices, [("triangle", faces)])
    try:
        with atomic_output(out_path, overwrite=overwrite) as tmp:
            meshio.write(tmp, mesh, file_format=fmt)
    except OutputError:
        raise
    except OSError as exc:
        raise ValueError(f"cannot write {out_path}: {exc.strerror or exc}") from None
    return out_path
