"""The report's section beyond the paper: foams of many films, tubes of other sizes, the wall.

Nothing here is judged against the paper (it has no such results, only a conjecture: that a sphere
falling through a long foam would move towards the wall); the section states what our runs give.
"""

from __future__ import annotations

import math
from typing import List

import numpy as np

from ..foam import double_attachment, flat_after_each_film, group_runs, offcentre_table, tube_table
from .rules import Results

__all__ = ["beyond_lines"]


def _f(x: float, nd: int = 3) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def _tube_lines(res: Results) -> List[str]:
    s = res.by_kind.get("tube")
    if s is None:
        return []
    table = tube_table(s)
    if not table:
        return ["### Tubes of other sizes", "", "No finished run of the tube sweep yet.", ""]
    radii = sorted({r_c for values in table.values() for r_c, _ in values})
    lines = ["### Tubes of other sizes", "",
             "Largest network drag max Fn_z over the fall of the centred object, one film, by tube radius r_c "
             "and bubble length L (the film rests at z = L; h = 2L). The model is invariant under a shift in z, "
             "so L matters only through the base; r_c changes the film itself.", "",
             "| object | L | " + " | ".join(f"r_c = {r:g}" for r in radii) + " |",
             "|---|---|" + "---|" * len(radii)]
    for obj, values in sorted(table.items()):
        for length in sorted({L for _, L in values}):
            cells = [_f(values.get((r, length), float("nan"))) for r in radii]
            lines.append(f"| {obj} | {length:g} | " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def _position_lines(res: Results) -> List[str]:
    s = res.by_kind.get("position")
    if s is None:
        return []
    runs = [r for r in s.runs if r.row is not None]
    if not runs:
        return []
    touched = [r for r in runs if int(r.value("wall_contact_step", -1)) >= 0]
    detached = sum(1 for r in runs if r.detached)
    lines = ["### The object at the wall (position study)", "",
             f"With frictionless contact at the gap d_c (docs/model.md, \"Contact with the tube\"), {detached} of "
             f"{len(runs)} position runs detach; {len(touched)} met the wall first and slid down it.", ""]
    if touched:
        lines += ["| run | status | first contact z0 | r_xy there | largest wall reaction | detach z0 |",
                  "|---|---|---|---|---|---|"]
        for r in touched:
            lines.append(f"| {r.name} | {r.status} | {_f(float(r.value('wall_contact_z')))} | "
                         f"{_f(float(r.value('wall_contact_r_xy')))} | {_f(float(r.value('wall_reaction_max')))} | "
                         f"{_f(float(r.value('detach_z')))} |")
        lines.append("")
    others = [r for r in runs if not r.detached]
    for r in others:
        lines.append(f"- {r.name} does not detach: {r.status}.")
    if others:
        lines.append("")
    return lines


def _foam_lines(res: Results) -> List[str]:
    s = res.by_kind.get("foam")
    if s is None:
        return []
    lines = ["### Bamboo foams", ""]
    table = offcentre_table(s)
    if table:
        films = max(len(row["r_xy_after"]) for row in table)
        lines += ["Off-centre starts through a foam of films spaced by bubbles of length 5: r_xy/r_c after each "
                  "film the object passed, and where it first met the wall (z0, and the film holding it then).", "",
                  "| run | status | " + " | ".join(f"after film {k}" for k in range(films)) + " | meets the wall |",
                  "|---|---|" + "---|" * films + "---|"]
        for row in table:
            after = [_f(x / row["r_c"]) for x in row["r_xy_after"]] + ["—"] * (films - len(row["r_xy_after"]))
            wall = row["wall"]
            where = "never" if wall is None else \
                f"z0 = {wall['z0']:.2f} ({'film ' + str(wall['film']) if wall['film'] >= 0 else 'no film'})"
            lines.append(f"| {row['name']} | {row['status']} | " + " | ".join(after) + f" | {where} |")
        lines.append("")
    flat = flat_after_each_film(s)
    if flat:
        n_runs = len(group_runs(s, "random"))
        parts = [f"film {k}: {f}/{n} = {_f(f / n if n else float('nan'), 2)} (95 % CI {_f(lo, 2)}–{_f(hi, 2)})"
                 for k, (f, n, (lo, hi)) in enumerate(flat)]
        lines += [f"Cubes (λ = 10) in uniformly random orientations ({n_runs} runs), centred: the fraction flat "
                  "just after each film: " + "; ".join(parts) + ".", ""]
    short = group_runs(s, "short")
    for r in short:
        d = double_attachment(r)
        length = float(r.config.get("bubble_length") or float("nan"))
        if d["steps"]:
            lines.append(f"- {r.name} (bubbles of length {length:g}): two films hold the object for {d['steps']} "
                         f"steps (z0 {d['z_range'][0]:.2f} → {d['z_range'][1]:.2f}, film pairs "
                         f"{', '.join(str(p) for p in d['pairs'])}); the largest summed vertical film force there "
                         f"is {_f(d['max_force'])}, {_f(100 * d['share'], 0)} % of it from the lower film; "
                         f"status {r.status}.")
        else:
            lines.append(f"- {r.name} (bubbles of length {length:g}): never held by two films at once; "
                         f"status {r.status}.")
    if short:
        lines.append("")
    return lines


def beyond_lines(res: Results) -> List[str]:
    """The markdown lines of the section beyond the paper.

    Parameters
    ----------
    res : Results
        The sweeps.

    Returns
    -------
    list of str
        The lines (empty when no tube, foam or position sweep is there).
    """
    body = _tube_lines(res) + _position_lines(res) + _foam_lines(res)
    if not body:
        return []
    return ["## Beyond the paper", "",
            "Results the paper does not show, not judged against it: tubes of other sizes, the object "
            "against the wall, and foams of many films.", ""] + body
