"""Every snapshot of a run as a ParaView time series (``sqfilm export RUN.h5 --all --out DIR``).

For each step with a snapshot, two VTU files (meshio) and one PVD collection over them::

    DIR/<run>.pvd                 the collection: one time step per snapshot, time = the step;
                                  part 0 the film, part 1 the object
    DIR/<run>_film_<step>.vtu     the film: point data z and tag (0 interior, 1 wall, 2 object)
    DIR/<run>_object_<step>.vtu   the object's surface at its pose (sqfilm.core.surface), point data z

Each VTU also carries the step's values as field data (``step``, ``z0``, ``attached``, ``area``,
``dp``, ``Fn``, ``Fp``, ``F`` (the total with the weight), ``taun``, ``taup``), which ParaView
shows in its spreadsheet view and can print on the picture (a Python Annotation of ``z0``).
Opening ``<run>.pvd`` in ParaView and pressing play shows the fall.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Tuple, Union
from xml.etree import ElementTree

import numpy as np

from ..core.config import Config
from ..core.surface import object_surface
from .export import read_film, snapshot_steps
from .outputs import OutputError, atomic_output, check_output_directory, check_output_file

__all__ = ["export_series", "series_files", "SERIES_FIELDS"]

#: The field data of every VTU file of a series (trajectory values of its step).
SERIES_FIELDS = ("step", "z0", "attached", "area", "dp", "Fn", "Fp", "F", "taun", "taup")

_OBJECT_GRID = 16  # cube-sphere intervals per edge: 3074 vertices, smooth enough for a picture


def _rows_by_step(path: Path) -> Tuple[Dict[int, dict], Config]:
    """The trajectory rows of a run file by step (complete rows only), and its config."""
    from .h5io import load

    data = load(path)
    t = data["trajectory"]
    rows = {int(s): {name: t[name][i] for name in t} for i, s in enumerate(t["step"])}
    return rows, Config.from_dict(data["config"])


def _field_data(row: dict, cfg: Config) -> Dict[str, np.ndarray]:
    weight = np.array([0.0, 0.0, -cfg.weight])
    return {
        "step": np.array([int(row["step"])], dtype=np.int64),
        "z0": np.array([float(row["centre"][2])]),
        "attached": np.array([int(bool(row["attached"]))], dtype=np.int64),
        "area": np.array([float(row["area"])]),
        "dp": np.array([float(row["dp"])]),
        "Fn": np.asarray(row["Fn"], dtype=float).reshape(1, 3),
        "Fp": np.asarray(row["Fp"], dtype=float).reshape(1, 3),
        "F": (weight + row["Fn"] + row["Fp"]).reshape(1, 3),
        "taun": np.asarray(row["taun"], dtype=float).reshape(1, 3),
        "taup": np.asarray(row["taup"], dtype=float).reshape(1, 3),
    }


def _add_field_data(path: Path, fields: Dict[str, np.ndarray]) -> None:
    """Insert a ``<FieldData>`` block into a VTU file written by meshio (whose writer has none;
    its reader and VTK's read it): ASCII arrays, one tuple each, before the first piece."""
    parts = []
    for name, values in fields.items():
        vtk_type = "Int64" if np.issubdtype(values.dtype, np.integer) else "Float64"
        text = " ".join(repr(float(v)) if vtk_type == "Float64" else str(int(v)) for v in values.ravel())
        components = values.shape[1] if values.ndim == 2 else 1
        parts.append(f'<DataArray type="{vtk_type}" Name="{name}" NumberOfComponents="{components}" '
                     f'NumberOfTuples="1" format="ascii">{text}</DataArray>')
    block = "<FieldData>" + "".join(parts) + "</FieldData>"
    text = path.read_text(encoding="utf-8")
    marker = "<UnstructuredGrid>"
    at = text.index(marker) + len(marker)
    path.write_text(text[:at] + block + text[at:], encoding="utf-8")


def _write_vtu(path: Path, vertices: np.ndarray, faces: np.ndarray, point_data: dict, fields: dict,
               overwrite: bool) -> None:
    import meshio

    with atomic_output(path, overwrite=overwrite) as tmp:
        meshio.write(tmp, meshio.Mesh(vertices, [("triangle", faces)], point_data=point_data), file_format="vtu")
        _add_field_data(tmp, fields)


def _collection(entries: List[tuple]) -> str:
    """PVD text: one ``DataSet`` per (time, part, name, file)."""
    root = ElementTree.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ElementTree.SubElement(root, "Collection")
    for time, part, name, file in entries:
        ElementTree.SubElement(collection, "DataSet", timestep=str(time), group="", part=str(part), name=name,
                               file=file)
    ElementTree.indent(root)
    return '<?xml version="1.0"?>\n' + ElementTree.tostring(root, encoding="unicode") + "\n"


def _series_plan(path: Path, out) -> Tuple[Path, List[int], Dict[int, dict], Config]:
    """The directory, the snapshot steps with a recorded row, those rows and the config."""
    steps = snapshot_steps(path)  # the file's own errors first (missing, not a run file, damaged)
    if not steps:
        raise ValueError(f"{path} has no snapshots (write them with --snapshot-every N)")
    rows, cfg = _rows_by_step(path)
    steps = [s for s in steps if s in rows]  # a snapshot of a step whose row a kill cut off has no pose
    if not steps:
        raise ValueError(f"{path} has no snapshot of a recorded step")
    directory = Path(out) if out is not None else path.with_name(f"{path.stem}_series")
    return directory, steps, rows, cfg


def _names(path: Path, steps: List[int]) -> Tuple[Dict[int, Tuple[str, str]], str]:
    width = len(str(steps[-1]))
    names = {step: (f"{path.stem}_film_{step:0{width}d}.vtu", f"{path.stem}_object_{step:0{width}d}.vtu")
             for step in steps}
    return names, f"{path.stem}.pvd"


def series_files(path: Union[str, Path], out: Union[str, Path, None] = None) -> Tuple[Path, List[Path]]:
    """The directory and the files :func:`export_series` would write, from the run file's
    snapshot list alone (what a command checks before it writes).

    Parameters
    ----------
    path : str or Path
        The run file.
    out : str or Path, optional
        The directory (default ``<run>_series`` next to the run file).

    Returns
    -------
    directory : Path
        The directory.
    files : list of Path
        Every VTU file, then the ``.pvd`` collection.

    Raises
    ------
    ValueError
        One line, if the file is not a run file or holds no snapshot of a recorded step.
    """
    path = Path(path)
    directory, steps, _, _ = _series_plan(path, out)
    names, collection = _names(path, steps)
    files = [directory / name for step in steps for name in names[step]]
    return directory, files + [directory / collection]


def export_series(path: Union[str, Path], out: Union[str, Path, None] = None, object_grid: int = _OBJECT_GRID,
                  overwrite: bool = False) -> Path:
    """Write every snapshot of a run, film and object, as a ParaView time series.

    Every file is checked before any is written (an existing one is refused unless
    ``overwrite``) and then written whole or not at all
    (:func:`sqfilm.io.outputs.atomic_output`).

    Parameters
    ----------
    path : str or Path
        The run file (with snapshots: ``sqfilm run --snapshot-every N``).
    out : str or Path, optional
        The directory to write into (created if missing; its parent must exist). Default: a
        directory ``<run>_series`` next to the run file.
    object_grid : int, optional
        Intervals per cube edge of the object's surface mesh (:func:`sqfilm.core.surface.object_surface`).
    overwrite : bool, optional
        Replace files of the series that exist.

    Returns
    -------
    Path
        The ``.pvd`` collection (time = step; part 0 the film, part 1 the object).

    Raises
    ------
    ValueError
        One line, if the file is not a run file or holds no snapshot of a recorded step, or if
        ``out`` cannot be a directory or a file of the series exists (without ``overwrite``).
    """
    path = Path(path)
    directory, steps, rows, cfg = _series_plan(path, out)
    check_output_directory(directory, "out")
    names, collection_name = _names(path, steps)
    planned = [directory / name for step in steps for name in names[step]] + [directory / collection_name]
    if directory.is_dir():
        for file in planned:
            check_output_file(file, "out", force=overwrite)
    else:
        directory.mkdir(parents=True)
    entries = []
    for step in steps:
        film = read_film(path, step)
        row = rows[step]
        fields = _field_data(row, cfg)
        film_name, object_name = names[step]
        _write_vtu(directory / film_name, film.vertices, film.faces,
                   {"z": film.vertices[:, 2].copy(), "tag": film.tags}, fields, overwrite)
        vertices, faces = object_surface(cfg.lam, cfg.r_s, row["centre"], row["R"], object_grid, shape=cfg.shape)
        _write_vtu(directory / object_name, vertices, faces, {"z": vertices[:, 2].copy()}, fields, overwrite)
        entries += [(step, 0, "film", film_name), (step, 1, "object", object_name)]
    collection = directory / collection_name
    try:
        with atomic_output(collection, overwrite=overwrite) as tmp:
            tmp.write_text(_collection(entries), encoding="utf-8")
    except OutputError:
        raise
    except OSError as exc:
        raise ValueError(f"cannot write {collection}: {exc.strerror or exc}") from None
    return collection
