"""The reproduction report as markdown: a header with the resolution, the claims table, the figures."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, List, Optional, Union

from ...io.outputs import atomic_output
from ..figures import figure_files, make_figures
from ..rundata import find_sweeps
from .claims import evaluate
from .notes import VALIDATION_SECTIONS, Note
from .beyond import beyond_lines
from .rules import VERDICTS, Results, sphere_run

__all__ = ["write_report", "report_files", "FIGURE_CAPTIONS", "place_validation", "validation_source"]


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


#: The first line of a copy of validation.md made by the report (so a later report may refresh it).
COPY_MARK = "<!-- copied here by sqfilm report: the validation the report's notes cite -->"


def validation_source() -> Optional[Path]:
    """docs/validation.md as shipped: the package's copy, else the source tree's (a development
    checkout); None if neither is there.

    Returns
    -------
    Path or None
        The file.
    """
    package = Path(__file__).resolve().parents[2]
    for candidate in (package / "docs" / "validation.md", package.parents[1] / "docs" / "validation.md"):
        if candidate.is_file():
            return candidate
    return None


def place_validation(out_dir: Path) -> str:
    """Make the validation document the report links to reachable from ``out_dir`` and return the
    link: ``validation.md`` next to the report, copied there unless it is already the source itself
    (the repository's docs/) or a file the user put there (left alone); a copy made by an earlier
    report is refreshed.

    Parameters
    ----------
    out_dir : Path
        The report's directory.

    Returns
    -------
    str
        The link to use.
    """
    target = out_dir / "validation.md"
    source = validation_source()
    if source is None:
        return "validation.md"
    if target.exists():
        if target.resolve() == source.resolve():
            return "validation.md"
        try:
            ours = target.read_text(encoding="utf-8").startswith(COPY_MARK)
        except (OSError, UnicodeDecodeError):
            ours = False
        if not ours:
            return "validation.md"  # the user's own file of that name: never overwritten
    text = COPY_MARK + "\n\n" + source.read_text(encoding="utf-8")
    with atomic_output(target, overwrite=True) as tmp:  # only our own copy is ever replaced
        tmp.write_text(text, encoding="utf-8")
    return "validation.md"


def _note_text(note: Note, link: str) -> str:
    """The note with links to the validation sections it cites."""
    if not note.cites:
        return note.text
    cited = "; ".join(f"[{VALIDATION_SECTIONS[c]}]({link})" for c in note.cites)
    return f"{note.text} (validation: {cited})"


FIGURE_CAPTIONS = {
    "shape_forces": "Shape: network drag, pressure drag and film area versus height, one line per λ (paper fig. 2b, d, e).",
    "shape_attach_detach": "Shape: |Fn_z| just after attachment and just before detachment versus λ (fig. 2c).",
    "shape_films": "Shape: the film around one object, coloured by height (fig. 2a).",
    "orientation_stable_forces": "Orientation: drag on the flat, diagonal and rotated cubes and the sphere (fig. 4).",
    "orientation_single_axis": "Orientation: α_2 versus height for the single-axis tilts (fig. 6a).",
    "orientation_alpha_map": "Orientation: (α_2, α_3) start (empty), path (dashed), end (filled) of every run (fig. 6b).",
    "orientation_films": "Orientation: the film around a tilted cube, coloured by height (fig. 7).",
    "position_radial": "Position: radial position versus height for off-centre starts (fig. 9).",
    "position_films": "Position: the film around an off-centre object (fig. 8).",
    "random_classes": "Random orientations: final classes with 95 % Wilson intervals.",
    "random_start_end": "Random orientations: folded angles at the start and end of each fall.",
    "random_films": "Random orientations: the film around one cube.",
    "tube_tube_forces": "Tubes: the largest network drag versus the tube radius, per object and bubble length.",
    "tube_films": "Tubes: the film around one object.",
    "foam_foam_radial": "Foam: radial position versus height of off-centre starts through six films "
                        "(circles: first contact with the wall).",
    "foam_foam_flat": "Foam: fraction of random orientations flat after each film, with 95 % Wilson intervals.",
    "foam_foam_short": "Foam of short bubbles: the vertical force of each film and of all films together "
                       "(shaded: two films attached).",
    "foam_films": "Foam: the films around one object.",
    "aspect_aspect_forces": "Aspect ratio: |Fn_z| just after attachment and just before detachment, and the heights "
                            "of attachment and detachment, versus c/a for spheroids of one volume, axis vertical "
                            "and horizontal (not in the paper).",
    "aspect_aspect_orientation": "Aspect ratio: the angle between the axis and the vertical at the end of the fall "
                                 "of the tilted starts versus c/a (0: axis vertical, π/2: horizontal; not in the paper).",
    "aspect_films": "Aspect ratio: the film around one spheroid, coloured by height.",
    "wetting_wetting": "Contact angle: the largest upward forces, and the heights of attachment and detachment, "
                       "versus the contact angle on the object (sphere and flat λ = 10 cube; not in the paper).",
    "wetting_films": "Contact angle: the film around one object at a contact angle other than 90°.",
}


def report_files(root: Union[str, Path], out_md: Union[str, Path],
                 figures_dir: Optional[Union[str, Path]] = None) -> List[Path]:
    """Every file :func:`write_report` may write (the markdown, then the figures), without
    drawing anything: what a command checks before it starts.

    Parameters
    ----------
    root : str or Path
        A sweep directory or a directory of them.
    out_md : str or Path
        The report to write.
    figures_dir : str or Path, optional
        Where its figures go.

    Returns
    -------
    list of Path
        The files.
    """
    root, out_md = Path(root), Path(out_md)
    figures_dir = Path(figures_dir) if figures_dir is not None else out_md.parent / "figures"
    files = [out_md]
    for s in find_sweeps(root):
        files += figure_files(s.directory, figures_dir, prefix="reproduction_")
    return files


def write_report(root: Union[str, Path], out_md: Union[str, Path], figures_dir: Optional[Union[str, Path]] = None,
                 overwrite: bool = False) -> Path:
    """Write the reproduction report of the sweeps under ``root`` to ``out_md`` (figures into
    ``figures_dir``, default ``figures/`` next to it, named ``reproduction_*``); returns its path.
    ValueError if ``root`` holds no sweep. Every file is written whole or not at all, and an
    existing one replaced only if ``overwrite`` (:func:`report_files` lists them beforehand).

    Parameters
    ----------
    root : str or Path
        A sweep directory or a directory of them.
    out_md : str or Path
        The report to write.
    figures_dir : str or Path, optional
        Where its figures go.
    overwrite : bool, optional
        Replace the report, its figures and its validation copy if they exist.

    Returns
    -------
    Path
        ``out_md``.
    """
    from ... import __version__

    root = Path(root)
    out_md = Path(out_md)
    sweeps = find_sweeps(root)
    res = Results(sweeps)
    out_md.parent.mkdir(parents=True, exist_ok=True)
    figures_dir = Path(figures_dir) if figures_dir is not None else out_md.parent / "figures"
    sphere = sphere_run(res)
    figures: Dict[str, List[Path]] = {}
    for kind, s in res.by_kind.items():  # one sweep per kind: files reproduction_<kind>_<figure>
        figures[kind] = make_figures(s.directory, figures_dir, prefix="reproduction_",
                                     sphere=sphere.path if (kind == "orientation" and sphere is not None
                                                            and sphere.exists) else None, overwrite=overwrite)
    findings = evaluate(res)
    link = place_validation(out_md.parent)

    lines: List[str] = []
    lines.append("# Reproduction of the paper's results")
    lines.append("")
    lines.append(f"Written by `sqfilm report` (sqfilm {__version__}) from the sweeps in `{root}`. "
                 "Every verdict below is computed from the sweep summaries and trajectories by the rule "
                 "in its row (`sqfilm/analysis/report/rules.py`); re-running the report on other sweeps "
                 "re-judges them.")
    lines.append("")
    lines.append("## Resolution")
    lines.append("")
    lines.append("| study | directory | runs with data / in the sweep | finished | edge | edge_far | epsilon | run files by |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for s in sweeps:
        present = s.present
        finished = sum(1 for r in s.runs if r.finished)
        res_ = s.resolution()
        versions = sorted({r.data.get("sqfilm_version", "") for r in present if r.data} - {""})
        lines.append("| " + " | ".join(_cell(x) for x in (
            s.kind, s.directory.name, f"{len(present)} / {len(s.runs)}", str(finished),
            _num(res_["edge"]), _num(res_["edge_far"]) if res_["edge_far"] is not None else "default (min(0.5, 5 edge))",
            _num(res_["epsilon"]), ", ".join("sqfilm " + v for v in versions) or "—")) + " |")
    lines.append("")
    resolutions = {(_num(s.resolution()["edge"]), _num(s.resolution()["epsilon"])) for s in sweeps}
    if len(resolutions) == 1:
        edge, eps = resolutions.pop()
        lines.append(f"All sweeps at edge {edge}, epsilon {eps} (the paper's: epsilon = 1/(400 Bo) = "
                     f"{1 / (400 * 1.95):.5f}; our default edge 0.08).")
    else:
        lines.append("The sweeps differ in resolution (see the table).")
    lines.append("")
    absent = [k for k in ("shape", "orientation", "position", "random", "tube") if k not in res.by_kind]
    if absent:
        lines.append(f"Not swept: {', '.join(absent)} (their claims are marked *not run*).")
        lines.append("")
    counts = {v: sum(1 for _, f in findings if f.verdict == v) for v in VERDICTS}
    lines.append("## Claims")
    lines.append("")
    lines.append(f"{len(findings)} claims of the paper's sections 3.1–3.3 and its conclusions (§4): "
                 f"**{counts['agrees']} agree, {counts['differs']} differ, {counts['not run']} not run.** "
                 f"Where we differ, the last column says why we believe our number; the checks it cites "
                 f"are in [validation.md]({link}).")
    lines.append("")
    lines.append("| # | § | paper's claim | rule | ours | verdict | why we believe ours |")
    lines.append("|---|---|---|---|---|---|---|")
    for claim, f in findings:
        note = _note_text(claim.note, link) if f.verdict == "differs" else ""
        lines.append("| " + " | ".join([_cell(claim.key), _cell(claim.section), _cell(claim.claim), _cell(claim.rule_text()),
                                         _cell(f.measured), f"**{f.verdict}**", _cell(note)]) + " |")
    lines.append("")
    lines += beyond_lines(res)
    lines.append("## Figures")
    lines.append("")
    titles = {"shape": "Variation of shape (§3.1)", "orientation": "Variation of initial orientation (§3.2)",
              "position": "Variation of initial position (§3.3)", "random": "Random orientations (Monte Carlo)",
              "tube": "Tubes of other sizes (beyond the paper)", "foam": "Bamboo foams (beyond the paper)",
              "aspect": "Spheroids of other aspect ratios (beyond the paper)",
              "wetting": "Contact angle on the object (beyond the paper)"}
    if not any(p.suffix == ".png" for ps in figures.values() for p in ps):
        lines.append("No figure could be drawn (no run has trajectory rows yet).")
        lines.append("")
    for kind, paths in figures.items():
        pngs = [p for p in paths if p.suffix == ".png"]
        lines.append(f"### {titles.get(kind, kind)}")
        lines.append("")
        if not pngs:
            lines.append("No figure: no run of this sweep has trajectory rows yet.")
            lines.append("")
        for p in pngs:
            key = p.stem[len("reproduction_"):] if p.stem.startswith("reproduction_") else p.stem
            caption = FIGURE_CAPTIONS.get(key, key.replace("_", " "))
            rel = os.path.relpath(p.resolve(), out_md.parent.resolve()).replace(os.sep, "/")
            lines.append(f"**{caption}** ([PDF]({rel[:-4]}.pdf))")
            lines.append("")
            lines.append(f"![{key}]({rel})")
            lines.append("")
    with atomic_output(out_md, overwrite=overwrite) as tmp:
        tmp.write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    return out_md


def _num(x) -> str:
    if x is None:
        return "—"
    try:
        return f"{float(x):g}"
    except (TypeError, ValueError):
        return str(x)
