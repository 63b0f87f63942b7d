"""What one run file holds, in a few lines (``sqfilm info``): its config, status, events, a summary
of the trajectory, and its datasets with their units and meaning.

:func:`run_info` gathers it as plain JSON values; :func:`info_text` writes it for a person.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Union

import numpy as np

from ..core.config import Config
from ..io.schema import UNITS, dataset_table

__all__ = ["run_info", "info_text"]

_PATTERNS = [(re.compile("^" + re.escape(pattern).replace(re.escape("<step>"), r"-?\d+")
                         .replace(re.escape("<k>"), r"\d+") + "$"), pattern)
             for pattern in dataset_table()]


def _pattern_of(name: str):
    for regex, pattern in _PATTERNS:
        if regex.match(name):
            return pattern
    return None


def _text(value) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _described(path: Path) -> tuple:
    """The run file's conventions (its root attributes ``convention_<name>``, by name) and its
    datasets by path pattern (``snapshots/<step>/vertices`` for every snapshot): dtype, the shape
    of the first one found, the number found, units and description as stored."""
    from ..io.h5io import open_for_reading

    import h5py

    found: dict = {}
    table = dataset_table()

    def visit(name, obj):
        if not isinstance(obj, h5py.Dataset):
            return
        pattern = _pattern_of(name) or name
        entry = found.get(pattern)
        if entry is None:
            # a file written before datasets described themselves: the layout's own words, marked so
            known = table.get(pattern)
            stored = "units" in obj.attrs and "description" in obj.attrs
            found[pattern] = {"dtype": str(obj.dtype) if h5py.check_string_dtype(obj.dtype) is None else "str",
                              "shape": list(obj.shape), "count": 1, "stored": stored,
                              "units": _text(obj.attrs["units"]) if stored else (known.units if known else ""),
                              "description": (_text(obj.attrs["description"]) if stored else
                                              (known.description if known else ""))}
        else:
            entry["count"] += 1

    with open_for_reading(path) as f:
        f.visititems(visit)
        conventions = {key[len("convention_"):]: _text(value) for key, value in f.attrs.items()
                       if key.startswith("convention_")}
    order = {pattern: i for i, pattern in enumerate(dataset_table())}
    return conventions, dict(sorted(found.items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0])))


def _summary(data: dict, cfg: Config) -> dict:
    from ..studies.outcomes import classify, outcome

    t = data["trajectory"]
    n = len(t["step"])
    if n == 0:
        return {"steps": 0}
    row = outcome(Path(data.get("path", "run")).stem, data)
    z = t["centre"][:, 2]
    attached = t["attached"]

    def extremes(values):
        return [float(values.min()), float(values.max())] if len(values) else None

    force = np.array([0.0, 0.0, -cfg.weight]) + t["Fn"] + t["Fp"]
    return {
        "steps": n,
        "first_step": int(t["step"][0]),
        "last_step": int(t["step"][-1]),
        "z0_start": float(z[0]),
        "z0_end": float(z[-1]),
        "attach_step": row["attach_step"] if row["attach_step"] >= 0 else None,
        "attach_z": row["attach_z"] if row["attach_step"] >= 0 else None,
        "detach_step": row["detach_step"] if row["detach_step"] >= 0 else None,
        "detach_z": row["detach_z"] if row["detach_step"] >= 0 else None,
        "attached_steps": int(attached.sum()),
        "Fn_z": extremes(t["Fn"][attached, 2]),
        "Fp_z": extremes(t["Fp"][attached, 2]),
        "F_z": extremes(force[:, 2]),
        "area": extremes(t["area"]),
        "dp": extremes(t["dp"]),
        "alpha_start": [float(a) for a in t["alpha"][0]],
        "alpha_end": [float(a) for a in t["alpha"][-1]],
        "orientation_end": "sphere" if cfg.is_sphere else classify(t["alpha"][-1]),
        "R_end": t["R"][-1].tolist(),
        "centre_end": t["centre"][-1].tolist(),
        "r_xy": [row["r_xy_start"], row["r_xy_end"]],
        "n_vertices": [int(t["n_vertices"].min()), int(t["n_vertices"].max())],
        "solver_iterations": [int(t["solver_iterations"].min()), int(t["solver_iterations"].max())],
        "wall_seconds": float(t["seconds"].sum()),
    }


def run_info(path: Union[str, Path]) -> dict:
    """Everything ``sqfilm info`` reports about a run file, as JSON values.

    Parameters
    ----------
    path : str or Path
        A run or probe file.

    Returns
    -------
    dict
        ``file``, ``kind``, ``status``, ``sqfilm_version``; ``config`` (the fields as given),
        ``resolved`` (the values used), ``derived`` (object volume, bubble volume, weight, the free
        film's heights); ``events`` (kind, step, z0); ``snapshots`` (their steps); ``summary``
        (steps, z0 at start and end, attach and detach steps and heights, the extremes of
        F^n_z and F^p_z over the attached steps and of the total F_z, area and dp, the start
        and end angles alpha and the end orientation class, R and the centre at the end, the
        radial position at start and end, the mesh sizes, solver iterations and the wall time);
        ``units`` (of each kind of quantity), ``conventions`` (as stored in the file, by name) and
        ``datasets`` (by path pattern: dtype, shape,
        count, units, description as stored in the file).

    Raises
    ------
    ValueError
        One line, if the file is not an sqfilm trajectory.
    """
    from .rundata import load_trajectory

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file" if not path.exists() else f"{path} is not a run file")
    data = load_trajectory(path)
    data["path"] = str(path)
    cfg = Config.from_dict(data["config"])
    from ..io.h5io import derived_quantities, resolved_config

    resolved = data.get("resolved") or resolved_config(cfg)
    t = data["trajectory"]
    index = {int(s): i for i, s in enumerate(t["step"])}
    conventions, datasets = _described(path)
    events = [{"kind": kind, "step": step,
               "z0": float(t["centre"][index[step], 2]) if step in index else None}
              for kind, step in data["events"]]
    return {
        "file": str(path),
        "kind": data["kind"],
        "status": data["status"],
        "sqfilm_version": data["sqfilm_version"],
        "config": data["config"],
        "resolved": resolved,
        "derived": derived_quantities(cfg),
        "events": events,
        "snapshots": list(data["snapshot_steps"]),
        "summary": _summary(data, cfg),
        "units": dict(UNITS),
        "conventions": conventions,
        "datasets": datasets,
    }


def _g(x, digits: int = 6) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def _range(pair, unit: str = "", digits: int = 5) -> str:
    if pair is None:
        return "-"
    text = f"{_g(pair[0], digits)} .. {_g(pair[1], digits)}"
    return f"{text} {unit}".rstrip()


def info_text(info: dict) -> str:
    """:func:`run_info` as text for a person: a few aligned lines per section.

    Parameters
    ----------
    info : dict
        What :func:`run_info` returned.

    Returns
    -------
    str
        The text, ending with a newline.
    """
    u = info["units"]
    length, force, angle = f"[{u['length']}]", f"[{u['force']}]", f"[{u['angle']}]"
    lines = [f"{info['file']}: {info['kind'] or 'trajectory'} file, status {info['status']} "
             f"(sqfilm {info['sqfilm_version'] or 'unknown'})", ""]
    cfg, resolved = info["config"], info["resolved"] or {}
    lines.append("config (as given; * = default filled in):")
    items = []
    for key, value in cfg.items():
        shown = resolved.get(key, value) if value is None else value
        items.append(f"{key} = {_g(shown) if isinstance(shown, float) else shown}{'*' if value is None else ''}")
    for k in range(0, len(items), 6):
        lines.append("  " + ", ".join(items[k:k + 6]))
    d = info["derived"]
    lines.append(f"  object volume {_g(d['object_volume'])} [{u['volume']}], bubble volume V_t "
                 f"{_g(d['target_volume'])} [{u['volume']}], weight W {_g(d['weight'])} {force}, "
                 f"free film at z = {_g(d['flat_height_above'])} {length}")
    lines.append("")
    if info["events"]:
        lines.append("events: " + "; ".join(f"{e['kind']} at step {e['step']} (z0 = {_g(e['z0'])})"
                                            for e in info["events"]))
    else:
        lines.append("events: none")
    s = info["summary"]
    lines.append("")
    if not s.get("steps"):
        lines.append("summary: no steps recorded")
    else:
        rows = [
            ("steps", f"{s['steps']} (steps {s['first_step']} .. {s['last_step']}; {s['attached_steps']} attached)"),
            ("z0", f"{_g(s['z0_start'])} -> {_g(s['z0_end'])} {length}"),
            ("attach, detach at z0", f"{_g(s['attach_z'])}, {_g(s['detach_z'])} {length}"),
            ("F^n_z (attached)", _range(s["Fn_z"], force)),
            ("F^p_z (attached)", _range(s["Fp_z"], force)),
            ("F_z (total, with W)", _range(s["F_z"], force)),
            ("film area", _range(s["area"], f"[{u['area']}]")),
            ("dp = p_lower - p_upper", _range(s["dp"], f"[{u['pressure']}]")),
            ("alpha at start", "(" + ", ".join(f"{a:.4f}" for a in s["alpha_start"]) + f") {angle}"),
            ("alpha at end", "(" + ", ".join(f"{a:.4f}" for a in s["alpha_end"]) + f") {angle}: "
                             f"{s['orientation_end']}"),
            ("centre at end", "(" + ", ".join(f"{x:.4f}" for x in s["centre_end"]) + f") {length}"),
            ("r_xy start, end", f"{_g(s['r_xy'][0], 4)}, {_g(s['r_xy'][1], 4)} {length}"),
            ("film vertices", f"{s['n_vertices'][0]} .. {s['n_vertices'][1]}"),
            ("solver iterations", f"{s['solver_iterations'][0]} .. {s['solver_iterations'][1]} per step"),
            ("wall time", f"{s['wall_seconds']:.1f} s ({1e3 * s['wall_seconds'] / s['steps']:.1f} ms per step)"),
        ]
        lines.append("summary:")
        width = max(len(name) for name, _ in rows)
        lines += [f"  {name:<{width}}  {value}" for name, value in rows]
    snaps = info["snapshots"]
    lines.append("")
    lines.append(f"snapshots: {len(snaps)}" + (f" (steps {snaps[0]} .. {snaps[-1]})" if snaps else
                                               " (write them with --snapshot-every N)"))
    lines.append("")
    if info["conventions"]:
        lines.append("conventions:")
        width = max(len(name) for name in info["conventions"])
        lines += [f"  {name:<{width}}  {text}" for name, text in info["conventions"].items()]
        lines.append("")
    lines.append("datasets (count x (shape), dtype, [units], description):")
    width = max((len(p) for p in info["datasets"]), default=0)
    for pattern, entry in info["datasets"].items():
        shape = "x".join(str(n) for n in entry["shape"]) or "scalar"
        count = f"{entry['count']} x " if entry["count"] > 1 else ""
        note = "" if entry.get("stored", True) else " (not stored in the file: the layout's description)"
        lines.append(f"  {pattern:<{width}}  {count}({shape}) {entry['dtype']} [{entry['units']}] "
                     f"{entry['description']}{note}")
    return "\n".join(lines) + "\n"
