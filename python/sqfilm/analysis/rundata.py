"""Reading results back: a sweep directory and its runs, without modifying them."""

from __future__ import annotations

import json
import logging
import math
import re
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Union

import numpy as np

from ..core.config import default_epsilon
from ..core.status import RunStatus, Status

__all__ = ["RunData", "Sweep", "find_sweeps", "load_trajectory", "read_snapshots", "events_of"]

log = logging.getLogger("sqfilm.figures")


def load_trajectory(path: Union[str, Path]) -> dict:
    """:func:`sqfilm.io.h5io.load` without the snapshot meshes (only their steps, as
    ``snapshot_steps``); ValueError for a file that is not an sqfilm trajectory.

    Parameters
    ----------
    path : str or Path
        A run file.

    Returns
    -------
    dict
        As :func:`sqfilm.io.h5io.load`, with ``snapshot_steps`` instead of ``snapshots``.
    """
    from ..io.h5io import load

    path = Path(path)
    try:
        data = load(path)
    except OSError as exc:
        raise ValueError(f"{path} is not an sqfilm trajectory file ({' '.join(str(exc).split())})") from None
    except (KeyError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} is not an sqfilm trajectory file ({exc})") from None
    data["snapshot_steps"] = sorted(data.pop("snapshots", {}))
    return data


def read_snapshots(path: Union[str, Path], steps: Iterable[int]) -> Dict[int, tuple]:
    """The film meshes ``{step: (vertices, faces)}`` of the given snapshot steps of a run file.

    Parameters
    ----------
    path : str or Path
        A run file.
    steps : iterable of int
        Snapshot steps.

    Returns
    -------
    dict
        Step -> (vertices, faces).
    """
    from ..io.h5io import open_for_reading

    out = {}
    with open_for_reading(path) as f:
        for step in steps:
            group = f["snapshots"][str(int(step))]
            out[int(step)] = (np.asarray(group["vertices"][...], dtype=float),
                              np.asarray(group["faces"][...], dtype=np.int64))
    return out


def events_of(data: dict) -> dict:
    """The events of a loaded run file as ``{kind: step}``.

    Parameters
    ----------
    data : dict
        A loaded run file.

    Returns
    -------
    dict
        Kind -> step.
    """
    return {kind: step for kind, step in data.get("events", [])}


class RunData:
    """One run of a sweep: name, labels, config (dict), its summary row and (lazily) trajectory.

    Parameters
    ----------
    sweep : Sweep
        The sweep it belongs to.
    name : str
        The run's name.
    labels : dict
        Its labels (from ``sweep.json``).
    config : dict
        Its config (from ``sweep.json``).
    """

    def __init__(self, sweep: "Sweep", name: str, labels: dict, config: dict):
        self.sweep = sweep
        self.name = name
        self.labels = dict(labels or {})
        self.config = dict(config or {})
        self.path = sweep.directory / "runs" / f"{name}.h5"
        self._data: Optional[dict] = None
        self._row: Optional[dict] = None

    @property
    def exists(self) -> bool:
        """Whether the run's file exists.

        Returns
        -------
        bool
            True if ``runs/<name>.h5`` is a file.
        """
        return self.path.is_file()

    @property
    def data(self) -> Optional[dict]:
        """The loaded trajectory file (without snapshot meshes), or None if absent or unreadable."""
        if self._data is None and self.exists:
            try:
                self._data = load_trajectory(self.path)
            except ValueError as exc:
                log.info("note: skipping %s: %s", self.path, exc)
                self._data = None
        return self._data

    @property
    def trajectory(self) -> Optional[dict]:
        """The trajectory columns, or None if the run has no rows (or no readable file).

        Returns
        -------
        dict or None
            Field -> array.
        """
        d = self.data
        if d is None or len(d["trajectory"]["step"]) == 0:
            return None
        return d["trajectory"]

    @property
    def row(self) -> Optional[dict]:
        """The summary row (from summary.csv, else computed from the trajectory file)."""
        if self._row is None:
            self._row = self.sweep.summary.get(self.name)
            if self._row is None and self.data is not None:
                from ..studies.outcomes import outcome

                self._row = outcome(self.name, self.data)
        return self._row

    @property
    def status(self) -> str:
        """The run's status text, or ``"absent"`` for a run without a file or summary row."""
        row = self.row
        return str(row["status"]) if row else "absent"

    @property
    def run_status(self) -> Optional[RunStatus]:
        """The run's :class:`~sqfilm.core.status.RunStatus`, None for an absent run."""
        row = self.row
        return RunStatus.parse(row["status"]) if row else None

    @property
    def finished(self) -> bool:
        """Whether the run ended on its own (detached, rested, held or completed).

        Returns
        -------
        bool
            See :attr:`sqfilm.core.status.RunStatus.finished`.
        """
        status = self.run_status
        return status is not None and status.finished

    @property
    def detached(self) -> bool:
        """Whether the run ended with the object past every film (it then falls straight on)."""
        status = self.run_status
        return status is not None and status.kind is Status.DETACHED

    @property
    def lam(self) -> int:
        """The run's shape exponent λ.

        Returns
        -------
        int
            λ (10 if the config does not say).
        """
        return int(self.config.get("lam", 10))

    @property
    def position_object(self) -> str:
        """The object of a position-study run (its label, else the name without ``_r<fraction>``)."""
        return str(self.labels.get("object") or re.sub(r"_r[0-9.]+$", "", self.name))

    @property
    def r_fraction(self) -> float:
        """The start's radial position as a fraction of the tube radius, r_xy / r_c."""
        if "r_fraction" in self.labels:
            return float(self.labels["r_fraction"])
        r_c = float(self.config.get("r_c", 4.0))
        return math.hypot(float(self.config.get("x0", 0.0)), float(self.config.get("y0", 0.0))) / r_c

    def value(self, key: str, default=float("nan")):
        """One value of the run's summary row.

        Parameters
        ----------
        key : str
            A summary column.
        default : optional
            What to return without a row or column.

        Returns
        -------
        object
            The value.
        """
        row = self.row
        if not row or key not in row:
            return default
        return row[key]

    def __repr__(self) -> str:
        return f"<RunData {self.sweep.kind}/{self.name} {self.status}>"


class Sweep:
    """A sweep directory (see :mod:`sqfilm.studies.sweep`), read without modifying it.

    Parameters
    ----------
    directory : str or Path
        The sweep directory (with ``sweep.json``).
    """

    def __init__(self, directory: Union[str, Path]):
        self.directory = Path(directory)
        manifest = self.directory / "sweep.json"
        try:
            doc = json.loads(manifest.read_text())
        except OSError as exc:
            raise ValueError(f"{self.directory} is not a sweep directory (no readable sweep.json: "
                             f"{exc.strerror or exc})") from None
        except ValueError as exc:
            raise ValueError(f"{manifest} is not valid JSON ({exc})") from None
        if not isinstance(doc, dict) or "kind" not in doc or not isinstance(doc.get("runs", []), list):
            raise ValueError(f"{manifest} is not an sqfilm sweep manifest (needs 'kind' and 'runs')")
        self.kind = str(doc["kind"])
        self.base = dict(doc.get("base") or {})
        self.summary: Dict[str, dict] = {}
        if (self.directory / "summary.csv").is_file():
            from ..studies.sweep import read_summary

            try:
                self.summary = {row["name"]: row for row in read_summary(self.directory)}
            except (ValueError, KeyError, OSError) as exc:
                log.info("note: %s/summary.csv unreadable (%s); rows computed from the run files",
                         self.directory, exc)
        self.runs: List[RunData] = [RunData(self, str(r["name"]), r.get("labels"), r.get("config"))
                                    for r in doc.get("runs", []) if isinstance(r, dict) and "name" in r]

    def run(self, name: str) -> Optional[RunData]:
        """The run of that name.

        Parameters
        ----------
        name : str
            A run's name.

        Returns
        -------
        RunData or None
            The run, None if the sweep has none of that name.
        """
        for r in self.runs:
            if r.name == name:
                return r
        return None

    @property
    def present(self) -> List[RunData]:
        """The runs that have at least one trajectory row."""
        return [r for r in self.runs if r.trajectory is not None]

    def to_pandas(self):
        """The summary table of the sweep as a :class:`pandas.DataFrame`, one row per run.

        Returns
        -------
        pandas.DataFrame
            Indexed by run name, in the order of ``sweep.json``: the summary columns
            (:data:`sqfilm.studies.outcomes.SUMMARY_COLUMNS`, from ``summary.csv`` or, for a run
            missing there, computed from its file) and the run's labels that are not summary
            columns already (``group``, ``orientation``, ``object``, ...). Runs without a file or
            a summary row are left out.
        """
        import pandas as pd

        from ..studies.outcomes import SUMMARY_COLUMNS

        records, names = [], []
        for r in self.runs:
            row = r.row
            if not row:
                continue
            record = {c: row.get(c) for c in SUMMARY_COLUMNS if c != "name"}
            record.update({k: v for k, v in r.labels.items() if k not in SUMMARY_COLUMNS})
            records.append(record)
            names.append(r.name)
        columns = [c for c in SUMMARY_COLUMNS if c != "name"]
        columns += sorted({k for rec in records for k in rec} - set(columns))
        return pd.DataFrame.from_records(records, columns=columns, index=pd.Index(names, name="name"))

    def resolution(self) -> dict:
        """edge, edge_far, epsilon of the base config (epsilon None -> the default from bond).

        Returns
        -------
        dict
            ``{"edge", "edge_far", "epsilon"}``.
        """
        b = self.base
        eps = b.get("epsilon")
        if eps is None and b.get("bond"):
            eps = default_epsilon(float(b["bond"]))
        return {"edge": b.get("edge"), "edge_far": b.get("edge_far"), "epsilon": eps}

    def __repr__(self) -> str:
        return f"<Sweep {self.kind} {self.directory} ({len(self.runs)} runs)>"


def find_sweeps(root: Union[str, Path]) -> List[Sweep]:
    """``root`` itself if it is a sweep directory, else the sweep directories directly in it
    (shape, orientation, position, random, then others; by name within a kind); ValueError if
    there is none.

    Parameters
    ----------
    root : str or Path
        A sweep directory or a directory of them.

    Returns
    -------
    list of Sweep
        The sweeps.
    """
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"no such directory: {root}")
    if (root / "sweep.json").is_file():
        return [Sweep(root)]
    from ..studies.catalogue import KINDS

    sweeps = [Sweep(d) for d in sorted(root.iterdir()) if d.is_dir() and (d / "sweep.json").is_file()]
    order = {k: i for i, k in enumerate(KINDS)}
    sweeps.sort(key=lambda s: (order.get(s.kind, len(order)), s.directory.name))  # the paper's order
    if not sweeps:
        raise ValueError(f"{root} holds no sweep (no sweep.json in it or in its subdirectories)")
    return sweeps
