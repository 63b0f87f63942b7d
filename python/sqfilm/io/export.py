"""Mesh export of a trajectory snapshot, for ParaView and other viewers (``sqfilm export``).

A trajectory file (:mod:`sqfilm.io.h5io`) may hold the film mesh of some steps in
``snapshots/<step>`` (``vertices`` N x 3, ``faces`` M x 3, written with ``snapshot_every``).
:func:`export_snapshot` writes one of them with meshio as

- VTU (VTK unstructured grid, binary, float64 points), with the point data ``z`` (the height of
  each vertex), for ParaView / VisIt;
- PLY (binary, float64 points, int32 faces) or OBJ (text, every coordinate written as the shortest
  decimal that reads back to the same float64): plain geometry, no extra data.

Only the requested snapshot is read from the file (not the whole trajectory).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Tuple, Union

import numpy as np

__all__ = ["export_snapshot", "snapshot_steps", "read_snapshot", "FORMATS"]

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


def _open(path: Path):
    """``path`` opened read-only with h5py, or ValueError saying why it cannot be read."""
    import h5py

    if not path.exists():
        raise ValueError(f"{path}: no such file")
    if path.is_dir():
        raise ValueError(f"{path} is a directory, not a trajectory file")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path} is not an sqfilm trajectory file (not an HDF5 file)")
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        # a file still open for writing by another process is locked; it is readable anyway
        if "lock" in str(exc).lower():
            try:
                return h5py.File(path, "r", locking=False)
            except OSError as again:
                exc = again
        raise ValueError(f"cannot read {path}: {' '.join(str(exc).split())}") from None


def _check_trajectory(f, path: Path) -> None:
    missing = [key for key in ("config", "status") if key not in f.attrs]
    if "trajectory" not in f:
        missing.append("trajectory")
    if missing:
        raise ValueError(f"{path} is not an sqfilm trajectory file (missing {', '.join(missing)})")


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
    """The steps that have a snapshot in the trajectory file ``path``, sorted."""
    path = Path(path)
    with _open(path) as f:
        _check_trajectory(f, path)
        return _steps_in(f)


def read_snapshot(path: Union[str, Path], step: Optional[int] = None) -> Tuple[int, np.ndarray, np.ndarray]:
    """``(step, vertices, faces)`` of one snapshot (the last one when ``step`` is None).

    ValueError (one line) if the file is not a trajectory or has no snapshot of that step.
    """
    path = Path(path)
    if step is not None and (isinstance(step, bool) or not isinstance(step, (int, np.integer))):
        raise ValueError(f"step must be an integer, got {step!r}")
    with _open(path) as f:
        _check_trajectory(f, path)
        steps = _steps_in(f)
        if not steps:
            raise ValueError(f"{path} has no snapshots ({_HINT})")
        if step is None:
            step = steps[-1]
        step = int(step)
        if step not in steps:
            raise ValueError(f"no snapshot of step {step} in {path} "
                             f"(snapshots at steps {_steps_text(steps)}; {_HINT})")
        group = f["snapshots"][str(step)]
        vertices = np.asarray(group["vertices"][...], dtype=np.float64)
        faces = np.asarray(group["faces"][...])
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3 \
            or not np.issubdtype(faces.dtype, np.integer):
        raise ValueError(f"the snapshot of step {step} in {path} is not a triangle mesh "
                         f"(vertices {vertices.shape}, faces {faces.dtype} {faces.shape})")
    faces = faces.astype(np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(f"the snapshot of step {step} in {path} has faces referring to missing vertices")
    return step, vertices, faces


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


def export_snapshot(path: Union[str, Path], step: Optional[int] = None, out: Union[str, Path, None] = None,
                    fmt: Optional[str] = None) -> Path:
    """Write the film of one snapshot of the trajectory file ``path`` as a mesh; returns the path.

    ``step=None``: the last snapshot. ``fmt``: ``"vtu"``, ``"ply"`` or ``"obj"``; by default the
    suffix of ``out``, and VTU when ``out`` is not given either. ``out`` defaults to
    ``<run stem>_step<N>.<fmt>`` next to ``path``. Every problem (no such file, not a trajectory,
    no snapshot of that step, unsupported format, unwritable ``out``) is a one-line ValueError.
    """
    path = Path(path)
    out_path = Path(out) if out is not None else None
    fmt = _format_of(out_path, fmt)  # checked before reading: a bad format costs nothing
    step, vertices, faces = read_snapshot(path, step)
    if out_path is None:
        out_path = path.with_name(f"{path.stem}_step{step}.{fmt}")
    if out_path.is_dir():
        raise ValueError(f"{out_path} is a directory, not a file")
    if not out_path.resolve().parent.is_dir():
        raise ValueError(f"cannot write {out_path}: the directory {out_path.resolve().parent} does not exist")
    if out_path.exists() and out_path.resolve() == path.resolve():
        raise ValueError(f"{out_path} is the trajectory file itself")

    try:
        import meshio
    except ImportError as exc:  # a runtime dependency; missing only in a broken install
        raise RuntimeError(f"sqfilm export needs meshio (pip install meshio): {exc}") from None

    if fmt == "vtu":
        mesh = meshio.Mesh(vertices, [("triangle", faces)], point_data={"z": vertices[:, 2].copy()})
    elif fmt == "ply":
        if len(vertices) >= 2**31:
            raise ValueError(f"the snapshot of step {step} has too many vertices for PLY")
        # PLY has no 64-bit integers: write int32 indices (meshio would cast with a warning)
        mesh = meshio.Mesh(vertices, [("triangle", faces.astype(np.int32))])
    else:
        mesh = meshio.Mesh(vertices, [("triangle", faces)])
    try:
        meshio.write(out_path, mesh, file_format=fmt)
    except OSError as exc:
        raise ValueError(f"cannot write {out_path}: {exc.strerror or exc}") from None
    return out_path
