"""The report's section beyond the paper: foams of many films, tubes of other sizes, the wall,
spheroids of other aspect ratios and contact angles other than 90°.

Nothing here is judged against the paper (it has no such results, only a conjecture: that a sphere
falling through a long foam would move towards the wall; and, in its conclusions, ellipsoids and
other contact angles as next steps); the section states what our runs give.
"""

from __future__ import annotations

import math
from typing import List

import numpy as np

from ...core.config import Config
from ...core.status import Status
from ...studies.outcomes import CLASS_TOL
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
                         f"is {_f(d['max_force'])} (upper film {_f(d['upper'])}, lower film {_f(d['lower'])}); "
                         f"status {r.status}.")
        else:
            lines.append(f"- {r.name} (bubbles of length {length:g}): never held by two films at once; "
                         f"status {r.status}.")
    if short:
        lines.append("")
    return lines


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _passage(r) -> tuple:
    """Whether the run passed the film: ``(outcome, words)`` with outcome ``"passes"``, ``"held"``
    (the film still holds it when the run ended: its last step, or at rest on the base or off it) or
    ``"failed"`` (the run ended before saying: the words give the reason)."""
    status = r.run_status
    if status is None:
        return "failed", "no data"
    if status.kind is Status.DETACHED:
        return "passes", "passes (detached)"
    t = r.trajectory
    last = f" (last z0 = {_f(float(np.asarray(t['centre'])[-1, 2]))})" if t is not None and len(t["centre"]) else ""
    if status.kind is Status.COMPLETED:
        steps = r.config.get("max_steps")
        cap = f"all its max_steps = {int(steps)} steps" if steps is not None else "all its steps"
        return "held", f"not passed: still attached after {cap}{last}"
    if status.kind is Status.RESTED:
        return "held", f"not passed: at rest on the base, held by the film{last}"
    if status.kind is Status.HELD:
        return "held", f"not passed: at rest off the base, held by the film{last}"
    if status.reason:
        return "failed", f"unknown: the run {status.kind.value.replace('_', ' ')}: {status.reason}"
    return "failed", f"unknown: the run is {status.kind.value}{last}"


def _weight(r) -> float:
    try:
        return Config.from_dict(r.config).weight
    except (ValueError, TypeError):
        return float("nan")


def _volume(r) -> float:
    try:
        return Config.from_dict(r.config).object_volume
    except (ValueError, TypeError):
        return float("nan")


#: The aspect study's poses in the order the table gives them.
_POSES = ("vertical", "horizontal", "tilted")


def _axis_end(r) -> str:
    """Which way the spheroid's axis ends: upright, lying, or in between (the folded angle
    min(α_3, π − α_3) within CLASS_TOL of 0 or π/2, as the cube's orientations are named)."""
    if abs(float(r.labels.get("aspect", float("nan"))) - 1.0) < 1e-9:
        return "sphere (no axis)"
    alpha = float(r.value("alpha3_end"))
    if not math.isfinite(alpha):
        return "—"
    beta = min(alpha, math.pi - alpha)
    if beta <= CLASS_TOL:
        return "axis vertical"
    if abs(beta - math.pi / 2) <= CLASS_TOL:
        return "axis horizontal"
    return f"in between ({beta / math.pi:.2f}π from the vertical)"


def _aspect_lines(res: Results) -> List[str]:
    s = res.by_kind.get("aspect")
    if s is None:
        return []
    runs = [r for r in s.runs if r.row is not None]
    head = ["### Spheroids of other aspect ratios", ""]
    if not runs:
        return head + ["No run of the aspect sweep has a summary yet.", ""]
    order = {p: i for i, p in enumerate(_POSES)}
    runs.sort(key=lambda r: (float(r.labels.get("aspect", float("nan"))),
                             order.get(str(r.labels.get("pose")), len(order)), r.name))
    volumes = sorted({round(_volume(r), 6) for r in runs})
    volume = f"volume {_f(volumes[0], 4)}" if len(volumes) == 1 else "volumes " + ", ".join(_f(v, 4) for v in volumes)
    lines = head + [
        f"Spheroids (λ = 2, {volume}), centred, by aspect ratio c/a and the start of their axis (vertical, "
        "horizontal, or tilted from the vertical): the heights z0 of the centre where the film attaches and "
        "detaches, the largest network drag max Fn_z of the fall, whether the spheroid passes the film, and the "
        "angle α_3 between its axis and the vertical at the start and the end of the fall.", "",
        "| c/a | pose | attach z0 | detach z0 | max Fn_z | passes | α_3 start → end [rad] | axis ends |",
        "|---|---|---|---|---|---|---|---|"]
    for r in runs:
        lines.append(f"| {float(r.labels.get('aspect', float('nan'))):g} | {r.labels.get('pose', '—')} | "
                     f"{_f(float(r.value('attach_z')))} | {_f(float(r.value('detach_z')))} | "
                     f"{_f(float(r.value('Fnz_max')))} | {_cell(_passage(r)[1])} | "
                     f"{_f(float(r.value('alpha3_start')))} → {_f(float(r.value('alpha3_end')))} | {_axis_end(r)} |")
    lines.append("")
    tilted = [r for r in runs if r.labels.get("pose") == "tilted" and abs(float(r.labels.get("aspect", 1.0)) - 1.0) >= 1e-9]
    if tilted:
        ends: dict = {}
        for r in tilted:
            end = _axis_end(r)
            name, _, angle = end.partition(" (")
            ends.setdefault(name, []).append(f"{float(r.labels['aspect']):g}" + (f" ({angle}" if angle else ""))
        lines.append("Tilted starts, by where the axis ends (α_3 folded into [0, π/2], named within "
                     f"{CLASS_TOL:g} rad of 0 or π/2): " +
                     "; ".join(f"{end}: c/a = {', '.join(ks)}" for end, ks in ends.items()) + ".")
        lines.append("")
    return lines


def _wetting_lines(res: Results) -> List[str]:
    s = res.by_kind.get("wetting")
    if s is None:
        return []
    head = ["### Contact angles other than 90°", ""]
    by_object: dict = {}
    for r in s.runs:
        if r.row is None:
            continue
        deg = r.labels.get("contact_angle_deg")
        if deg is None:
            deg = math.degrees(float(r.config.get("contact_angle", math.pi / 2)))
        by_object.setdefault(str(r.labels.get("object", f"lam {r.lam}")), []).append((float(deg), r))
    if not by_object:
        return head + ["No run of the wetting sweep has a summary yet.", ""]
    lines = head + [
        "The centred object at contact angle θ on its surface (measured through the lower bubble; the wall keeps "
        "90°): the largest upward network and pressure forces of the fall, the heights z0 of the centre where "
        "the film attaches and detaches, and whether the object passes the film.", "",
        "| object | θ [deg] | max Fn_z | max Fp_z | attach z0 | detach z0 | passes |",
        "|---|---|---|---|---|---|---|"]
    for name, pts in by_object.items():
        for deg, r in sorted(pts, key=lambda p: p[0]):
            lines.append(f"| {name} | {deg:g} | {_f(float(r.value('Fnz_max')))} | {_f(float(r.value('Fpz_max')))} | "
                         f"{_f(float(r.value('attach_z')))} | {_f(float(r.value('detach_z')))} | {_cell(_passage(r)[1])} |")
    lines.append("")
    words = {"passes": "passes the film", "held": "still held by it when the run ended",
             "failed": "the run ended without passing or being held"}
    for name, pts in by_object.items():
        outcomes: dict = {}
        for deg, r in sorted(pts, key=lambda p: p[0]):
            outcomes.setdefault(_passage(r)[0], []).append(f"{deg:g}")
        lines.append(f"- {name} (weight {_f(_weight(pts[0][1]))}): " +
                     "; ".join(f"{words[k]} at θ = {', '.join(outcomes[k])}" for k in words if k in outcomes) + ".")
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
        The lines (empty when no tube, position, foam, aspect or wetting sweep is there).
    """
    body = _tube_lines(res) + _position_lines(res) + _foam_lines(res) + _aspect_lines(res) + _wetting_lines(res)
    if not body:
        return []
    return ["## Beyond the paper", "",
            "Results the paper does not show, not judged against it: tubes of other sizes, the object "
            "against the wall, foams of many films, spheroids of other aspect ratios and contact angles other "
            "than 90° (the last two are next steps the paper's conclusions name).", ""] + body
