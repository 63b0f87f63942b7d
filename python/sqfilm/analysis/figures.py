"""The paper's figures from our results: sweeps and single trajectories.

:func:`make_figures` draws, from

* a sweep directory (``sweep.json`` + ``runs/<name>.h5`` + ``summary.csv``, see
  :mod:`sqfilm.studies.sweep`), the figures of its study (dispatch on the ``kind`` in ``sweep.json``):

  - shape: Fn_z, Fp_z and film area versus z0, one line per lam (the paper's figure 2b, d, e);
    ``|Fn_z|`` just after attachment and just before detachment versus lam (figure 2c);
  - orientation: Fn_z and Fp_z versus z0 for the flat, diagonal and rotated cubes (and the sphere,
    when a lam = 2 run is at hand; figure 4); alpha_2 versus z0 of the single-axis family (figure
    6a); the (alpha_2, alpha_3) map of every run: start, path, end (figure 6b);
  - position: r_xy / r_c versus z0, one panel per object, one line per start (figure 9);
  - random: the final classes with 95 % Wilson intervals, and the start -> end map of the folded
    angles;
  - tube: the largest network drag versus the tube radius, per object and bubble length;
  - foam: r_xy / r_c versus z0 through the films (off-centre starts, with the first wall
    contact), the fraction flat after each film (random orientations, Wilson intervals), and the
    vertical force of each film and of all together with short bubbles;
  - for every study, the film of one run with snapshots at three moments (attach, mid, just
    before detachment), coloured by height (the paper's surface plots);

* a directory of sweep directories: each of them;
* one trajectory file: its fall at a glance, and its film snapshots (if it has any).

Every figure is a matplotlib Figure on its own Agg canvas (no pyplot state), written as PNG (at
:data:`DPI`, exactly :data:`FIGSIZE` inches, so ``FIGSIZE[name] * DPI`` pixels) and PDF. A figure
whose data is absent from a reduced sweep is skipped with a logged note (logger
``sqfilm.figures``), never an error.
"""

from __future__ import annotations

import logging
import math
import re
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Union

import numpy as np

from ..io.outputs import atomic_output
from .plotting import draw_film, new_figure, superquadric_outline, trajectory_figure
from .rundata import RunData, Sweep, events_of, find_sweeps, load_trajectory, read_snapshots

__all__ = ["make_figures", "figure_files", "STUDY_FIGURES", "FIGSIZE", "DPI", "figure_name", "folded"]

log = logging.getLogger("sqfilm.figures")

#: Resolution of the PNGs (dots per inch); a figure ``name`` is FIGSIZE[name] * DPI pixels.
DPI = 100

#: Size (width, height) in inches of each figure, by the name that ends its file name.
FIGSIZE: Dict[str, tuple] = {
    "forces": (14.0, 4.4),          # shape: Fn_z, Fp_z, area vs z0
    "attach_detach": (6.4, 4.8),    # shape: |Fn_z| after attach / before detach vs lam
    "stable_forces": (12.0, 4.6),   # orientation: flat / diagonal / rotated (+ sphere)
    "single_axis": (9.0, 5.0),      # orientation: alpha_2 vs z0
    "alpha_map": (6.6, 6.2),        # orientation: (alpha_2, alpha_3) start, path, end
    "radial": (13.0, 7.6),          # position: r_xy / r_c vs z0 per object
    "classes": (6.4, 4.8),          # random: final classes with Wilson intervals
    "start_end": (6.6, 6.2),        # random: folded (beta_2, beta_3) start -> end
    "tube_forces": (11.0, 4.6),     # tube: max Fn_z and its height versus r_c, per object and bubble length
    "foam_radial": (12.0, 5.0),     # foam: r_xy / r_c versus z0 through six films, off-centre starts
    "foam_flat": (6.8, 4.8),        # foam: fraction flat after each film, random orientations
    "foam_short": (12.0, 4.8),      # foam: per-film and total vertical force with short bubbles
    "wetting": (13.0, 4.6),         # wetting: drag, attach / detach heights vs contact angle
    "films": (15.0, 5.4),           # three film snapshots of one run
    "fall": (10.0, 7.0),            # one trajectory at a glance
    "aspect_forces": (12.0, 4.6),   # aspect: |Fn_z| at attach / detach and their heights vs c/a
    "aspect_orientation": (6.4, 4.8),  # aspect: final tilt of the axis of the tilted starts vs c/a
}

PI = math.pi


def figure_name(path: Union[str, Path]) -> str:
    """The figure name (a key of :data:`FIGSIZE`) that ends a figure file's name.

    Parameters
    ----------
    path : str or Path
        A figure file.

    Returns
    -------
    str
        The figure's name ('' if none).
    """
    stem = Path(path).stem
    for name in sorted(FIGSIZE, key=len, reverse=True):
        if stem == name or stem.endswith("_" + name):
            return name
    raise ValueError(f"{path} is not named like a figure of sqfilm.figures")


def folded(alpha) -> np.ndarray:
    """alpha folded into [0, pi/2]: min(alpha, pi - alpha) (a cube looks the same upside down).

    Parameters
    ----------
    alpha : array_like
        Angles [rad].

    Returns
    -------
    ndarray
        The folded angles [rad].
    """
    a = np.asarray(alpha, dtype=float)
    return np.minimum(a, PI - a)


# ---------------------------------------------------------------------- helpers
def _save(fig, out_dir: Path, stem: str, overwrite: bool = False) -> List[Path]:
    png, pdf = out_dir / f"{stem}.png", out_dir / f"{stem}.pdf"
    for path, fmt in ((png, "png"), (pdf, "pdf")):
        with atomic_output(path, overwrite=overwrite) as tmp:  # whole files; replaced only if asked
            fig.savefig(tmp, format=fmt, dpi=DPI)
    return [png, pdf]


def _figure(name: str):
    return new_figure(FIGSIZE[name], dpi=DPI)


def _z(t: dict) -> np.ndarray:
    return np.asarray(t["centre"])[:, 2]


def _events_z(data: dict) -> list:
    """[(kind, z0 at that step)] of the attach / detach events."""
    t = data["trajectory"]
    index = {int(s): i for i, s in enumerate(t["step"])}
    return [(kind, float(t["centre"][index[step], 2])) for kind, step in data["events"] if step in index]


def _pi_ticks(ax, axis: str, top: float) -> None:
    ticks = np.arange(0.0, top + 1e-9, PI / 4)
    labels = ["0", r"$\pi/4$", r"$\pi/2$", r"$3\pi/4$", r"$\pi$"][:len(ticks)]
    getattr(ax, f"set_{axis}ticks")(ticks)
    getattr(ax, f"set_{axis}ticklabels")(labels)


def _lam_colours(lams: Sequence[int]):
    from matplotlib import colormaps
    from matplotlib.colors import Normalize

    lo, hi = min(lams), max(lams)
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1)
    return colormaps["viridis"], norm


def _label_of(run: RunData) -> str:
    return str(run.labels.get("orientation") or run.name)


ORIENT_STYLE = {"sphere": ("0.35", ":"), "flat": ("C0", "-"), "diagonal": ("C1", "--"), "rotated": ("C3", "-.")}
CLASS_COLOURS = {"flat": "C0", "diagonal": "C1", "rotated": "C3", "other": "0.5"}


# ---------------------------------------------------------------------- shape
def shape_forces_figure(sweep: Sweep):
    runs = sorted((r for r in sweep.present), key=lambda r: r.lam)
    if not runs:
        log.info("note: shape: no run has trajectory rows yet; skipping the forces figure")
        return None
    fig = _figure("forces")
    axes = fig.subplots(1, 3)
    cmap, norm = _lam_colours([r.lam for r in runs])
    for r in runs:
        t = r.trajectory
        z = _z(t)
        colour = cmap(norm(r.lam))
        axes[0].plot(z, t["Fn"][:, 2], color=colour, lw=1.2)
        axes[1].plot(z, t["Fp"][:, 2], color=colour, lw=1.2)
        axes[2].plot(z, t["area"], color=colour, lw=1.2, label=rf"$\lambda={r.lam}$")
    for ax, label, tag in zip(axes, (r"network drag $F^n_z$", r"pressure drag $F^p_z$", r"film area $E = A$"),
                              ("(b)", "(d)", "(e)")):
        ax.set_xlabel(r"$z_0$")
        ax.set_ylabel(label)
        ax.set_title(f"{tag} {label.split('$')[0].strip() or label}", fontsize=10)
        ax.invert_xaxis()
        ax.grid(alpha=0.3)
    for ax in axes[:2]:
        ax.axhline(0.0, color="0.6", lw=0.8)
    if len(runs) > 1:
        from matplotlib.cm import ScalarMappable

        sm = ScalarMappable(norm=norm, cmap=cmap)
        fig.colorbar(sm, ax=list(axes), label=r"$\lambda$", fraction=0.025, pad=0.015)
        fig.subplots_adjust(left=0.05, right=0.9, bottom=0.13, top=0.88, wspace=0.3)
    else:
        axes[2].legend()
        fig.subplots_adjust(left=0.05, right=0.98, bottom=0.13, top=0.88, wspace=0.3)
    fig.suptitle("Variation of the shape parameter: forces and film area versus the object's height "
                 "(flat, centred)", fontsize=11)
    return fig


def shape_attach_detach_figure(sweep: Sweep):
    runs = sorted((r for r in sweep.runs if r.row is not None), key=lambda r: r.lam)
    pts = [(r.lam, abs(r.value("Fnz_after_attach")), abs(r.value("Fnz_before_detach"))) for r in runs]
    pts = [p for p in pts if math.isfinite(p[1]) or math.isfinite(p[2])]
    if not pts:
        log.info("note: shape: no run has attached yet; skipping the attach/detach force figure")
        return None
    lam, after, before = (np.array(v, dtype=float) for v in zip(*pts))
    fig = _figure("attach_detach")
    ax = fig.add_subplot()
    ax.plot(lam, after, "o-", label="just after attachment")
    ax.plot(lam, before, "s-", label="just before detachment")
    r_s = float(sweep.base.get("r_s", 1.0))
    gamma2 = 2.0 * float(sweep.base.get("gamma", 0.5))
    ax.axhline(2 * PI * r_s * gamma2, color="0.5", ls="--", lw=1.0, label=r"$2\pi r_s$ (2$\gamma$ = 1)")
    ax.set_xlabel(r"$\lambda$")
    ax.set_ylabel(r"$|F^n_z|$")
    ax.set_title(r"(c) network drag after attachment and before detachment", fontsize=10)
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.12, top=0.92)
    return fig


# ---------------------------------------------------------------------- aspect
def _aspect_points(sweep: Sweep, pose: str, keys: Sequence[str]):
    """(c/a, values of ``keys``) of the aspect study's runs of ``pose`` that have a summary row,
    sorted by c/a, as arrays (NaN where a run has no such event)."""
    runs = sorted((r for r in sweep.runs if r.row is not None and r.labels.get("pose") == pose),
                  key=lambda r: float(r.labels.get("aspect", 0.0)))
    k = np.array([float(r.labels.get("aspect", np.nan)) for r in runs], dtype=float)
    return k, [np.array([float(r.value(key)) for r in runs], dtype=float) for key in keys]


def aspect_forces_figure(sweep: Sweep):
    """Spheroids of one volume, axis vertical and horizontal: (a) the network drag |Fn_z| just after
    attachment and just before detachment, (b) the heights of the centre at attachment and
    detachment, against the aspect ratio c/a (log scale)."""
    keys = ("Fnz_after_attach", "Fnz_before_detach", "attach_z", "detach_z")
    data = {pose: _aspect_points(sweep, pose, keys) for pose in ("vertical", "horizontal")}
    if not any(len(k) for k, _ in data.values()):
        log.info("note: aspect: no vertical or horizontal run has a summary yet; skipping the aspect forces")
        return None
    fig = _figure("aspect_forces")
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for pose, colour in (("vertical", "C0"), ("horizontal", "C1")):
        k, (after, before, z_att, z_det) = data[pose]
        if not len(k):
            continue
        ax1.plot(k, np.abs(after), "o-", color=colour, label=f"{pose}, after attachment")
        ax1.plot(k, np.abs(before), "s--", color=colour, label=f"{pose}, before detachment")
        ax2.plot(k, z_att, "o-", color=colour, label=f"{pose}, attachment")
        ax2.plot(k, z_det, "s--", color=colour, label=f"{pose}, detachment")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel("aspect ratio c/a")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax1.set_ylabel(r"$|F^n_z|$")
    ax1.set_ylim(bottom=0.0)
    ax1.set_title("(a) network drag at attachment and detachment", fontsize=10)
    ax2.set_ylabel(r"centre height $z_0$")
    ax2.set_title("(b) where the film attaches and detaches", fontsize=10)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.91, wspace=0.22)
    return fig


def aspect_orientation_figure(sweep: Sweep):
    """The spheroids started with the axis tilted by pi/6: the angle alpha_3 between the axis and
    the vertical at the end of the fall against c/a (0: upright, pi/2: lying), the start dashed."""
    k, (start, end) = _aspect_points(sweep, "tilted", ("alpha3_start", "alpha3_end"))
    if not len(k):
        log.info("note: aspect: no tilted run has a summary yet; skipping the final orientations")
        return None
    fig = _figure("aspect_orientation")
    ax = fig.add_subplot()
    ax.plot(k, end, "o-", label="end of the fall")
    ax.plot(k, start, "k--", lw=1.0, label="start")
    ax.set_xscale("log")
    ax.set_xlabel("aspect ratio c/a")
    ax.set_ylabel(r"$\alpha_3$ (axis to vertical)")
    ax.set_ylim(0.0, PI / 2)
    ax.set_yticks([0.0, PI / 6, PI / 3, PI / 2], ["0", r"$\pi/6$", r"$\pi/3$", r"$\pi/2$"])
    ax.set_title("tilted starts: which way the spheroid ends up", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.12, top=0.92)
    return fig


# ---------------------------------------------------------------------- orientation
def _named_runs(sweep: Sweep) -> Dict[str, RunData]:
    out = {}
    for r in sweep.present:
        name = str(r.labels.get("orientation", r.name))
        if r.labels.get("group") == "named" or r.name in ORIENT_STYLE:
            out[name if name in ORIENT_STYLE else r.name] = r
        elif r.lam == 2 and "sphere" not in out:
            out["sphere"] = r
    return out


def stable_forces_figure(sweep: Sweep, sphere: Optional[RunData] = None):
    named = _named_runs(sweep)
    if sphere is not None and "sphere" not in named and sphere.trajectory is not None:
        named["sphere"] = sphere
    order = [k for k in ("flat", "diagonal", "rotated", "sphere") if k in named]
    if not any(k in named for k in ("flat", "diagonal", "rotated")):
        log.info("note: orientation: no flat / diagonal / rotated run; skipping the stable-orientation forces")
        return None
    fig = _figure("stable_forces")
    axes = fig.subplots(1, 2)
    for key in order:
        t = named[key].trajectory
        colour, ls = ORIENT_STYLE[key]
        label = key + (r" ($\lambda$ = 2)" if key == "sphere" else r" ($\lambda$ = %d)" % named[key].lam)
        axes[0].plot(_z(t), t["Fn"][:, 2], color=colour, ls=ls, lw=1.3, label=label)
        axes[1].plot(_z(t), t["Fp"][:, 2], color=colour, ls=ls, lw=1.3, label=label)
    for ax, label, tag in zip(axes, (r"$F^n_z$", r"$F^p_z$"), ("(a) network drag", "(b) pressure drag")):
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xlabel(r"$z_0$")
        ax.set_ylabel(label)
        ax.set_title(tag, fontsize=10)
        ax.invert_xaxis()
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=9)
    fig.suptitle("Drag on a cube falling centrally in the flat, diagonal and rotated orientations", fontsize=11)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.87, wspace=0.25)
    return fig


def _single_axis_family(sweep: Sweep) -> List[RunData]:
    fam = [r for r in sweep.present if r.labels.get("group") == "single_axis"]
    if not fam:
        return []
    for r in sweep.present:  # flat and diagonal are the family's 0 and pi/4 members
        if r.labels.get("group") == "named" and r.labels.get("orientation") in ("flat", "diagonal"):
            fam.append(r)
    return sorted(fam, key=lambda r: float(r.trajectory["alpha"][0, 1]))


def single_axis_figure(sweep: Sweep):
    fam = _single_axis_family(sweep)
    if not fam:
        log.info("note: orientation: no single-axis run (group single_axis); skipping the alpha_2 figure")
        return None
    from matplotlib import colormaps

    cmap = colormaps["plasma"]
    fig = _figure("single_axis")
    ax = fig.add_subplot()
    for r in fam:
        t = r.trajectory
        a2 = t["alpha"][:, 1]
        ax.plot(_z(t), a2 / PI, color=cmap(0.85 * a2[0] / (PI / 2)), lw=1.4,
                label=rf"$\alpha_2(0) = {a2[0] / PI:.2f}\pi$ ({_label_of(r)})")
    ax.set_xlabel(r"$z_0$")
    ax.set_ylabel(r"$\alpha_2 / \pi$")
    ax.set_ylim(-0.03, 0.53)
    ax.invert_xaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.set_title(r"(a) single-axis tilts ($\alpha_1 = \pi/2$, $\alpha_3 = \pi/2 - \alpha_2$), $\lambda$ = 10",
                 fontsize=10)
    fig.subplots_adjust(left=0.09, right=0.7, bottom=0.11, top=0.92)
    return fig


def _start_end_map(name: str, runs: Sequence[RunData], fold: bool, title: str):
    fig = _figure(name)
    ax = fig.add_subplot()
    top = PI / 2
    for r in runs:
        a = np.asarray(r.trajectory["alpha"], dtype=float)
        a = folded(a) if fold else a
        top = max(top, float(a[:, 1:].max()))
        end_class = str(r.value("class_end", "")) if r.row else ""
        colour = CLASS_COLOURS.get(end_class, "k")  # by the final class
        ax.plot(a[:, 1], a[:, 2], ls="--", lw=0.8, color=colour, alpha=0.7)
        ax.plot(a[0, 1], a[0, 2], "o", mfc="none", mec=colour, ms=8, mew=1.2)
        ax.plot(a[-1, 1], a[-1, 2], "o", color=colour, ms=5)
    top = PI if top > PI / 2 + 0.1 else PI / 2  # a few mrad past pi/2 is still the [0, pi/2] square
    pad = 0.06 * top
    ax.set_xlim(-pad, top + pad)
    ax.set_ylim(-pad, top + pad)
    _pi_ticks(ax, "x", top)
    _pi_ticks(ax, "y", top)
    ax.set_aspect("equal")
    sym = r"\beta" if fold else r"\alpha"
    ax.set_xlabel(rf"${sym}_2$")
    ax.set_ylabel(rf"${sym}_3$")
    ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], marker="o", ls="none", mfc="none", mec="k", label="start"),
               Line2D([], [], ls="--", color="k", label="path"),
               Line2D([], [], marker="o", ls="none", color="k", label="end")]
    handles += [Line2D([], [], marker="s", ls="none", color=c, label=f"ends {k}") for k, c in CLASS_COLOURS.items()]
    # lower left: cos² α2 + cos² α3 ≤ 1 keeps every orientation out of that corner
    ax.legend(handles=handles, fontsize=8, loc="lower left", framealpha=0.8)
    ax.set_title(title, fontsize=10)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.1, top=0.93)
    return fig


def alpha_map_figure(sweep: Sweep):
    runs = [r for r in sweep.present if r.lam != 2]
    if not runs:
        log.info("note: orientation: no run has trajectory rows; skipping the (alpha_2, alpha_3) map")
        return None
    return _start_end_map("alpha_map", runs, fold=False,
                          title=r"(b) orientation during the fall: $(\alpha_2, \alpha_3)$, $\lambda$ = 10")


# ---------------------------------------------------------------------- position
POSITION_TITLES = {
    "sphere": "(a) sphere", "flat06": r"(b) flat cube, $\lambda$ = 6", "flat10": r"(c) flat cube, $\lambda$ = 10",
    "diagonal_x": "(d) diagonal, vertical face to the wall", "diagonal_y": "(e) diagonal, slanted faces to the wall",
    "rotated": r"(f) rotated cube, $\lambda$ = 10",
}


def radial_figure(sweep: Sweep):
    runs = sweep.present
    if not runs:
        log.info("note: position: no run has trajectory rows; skipping the radial-position figure")
        return None
    from ..studies.catalogue import POSITION_OBJECTS, RADIAL_FRACTIONS

    objects = [o for o in POSITION_OBJECTS if any(r.position_object == o for r in runs)]
    objects += sorted({r.position_object for r in runs} - set(objects))
    fig = _figure("radial")
    axes = fig.subplots(2, 3).ravel()  # not shared: the panels in use show their own ticks
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    fracs = sorted(set(RADIAL_FRACTIONS) | {r.r_fraction for r in runs})
    span = max(fracs) if fracs else 1.0
    for ax, obj in zip(axes, objects[:6]):
        for r in sorted((r for r in runs if r.position_object == obj), key=lambda run: run.r_fraction):
            t = r.trajectory
            c = np.asarray(t["centre"])
            r_c = float(r.config.get("r_c", 4.0))
            frac = r.r_fraction
            colour = cmap(0.9 * frac / span)
            ax.plot(c[:, 2], np.hypot(c[:, 0], c[:, 1]) / r_c, color=colour, lw=1.3,
                    label=rf"$r_{{xy}}/r_c = {frac:.3g}$")
            if not r.detached:  # a run that stopped before detaching (e.g. the solver gave up near the wall)
                ax.plot(c[-1, 2], math.hypot(c[-1, 0], c[-1, 1]) / r_c, "x", color=colour, ms=7, mew=1.5)
            wall = np.flatnonzero(np.asarray(t["wall_reaction"]) > 0)
            if len(wall):  # where the object slid along the wall
                ax.plot(c[wall, 2], np.hypot(c[wall, 0], c[wall, 1]) / r_c, ".", color=colour, ms=3)
        ax.set_title(POSITION_TITLES.get(obj, obj), fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    for ax in axes[len(objects[:6]):]:
        ax.set_axis_off()
    used = [ax for ax in axes if ax.axison]
    x_lo = min(ax.get_xlim()[0] for ax in used)
    x_hi = max(ax.get_xlim()[1] for ax in used)
    y_lo = min(ax.get_ylim()[0] for ax in used)
    y_hi = max(ax.get_ylim()[1] for ax in used)
    for ax in used:
        ax.set_xlim(x_hi, x_lo)  # the object falls: time runs left to right
        ax.set_ylim(y_lo, y_hi)
        ax.set_xlabel(r"$z_0$")
        ax.set_ylabel(r"$r_{xy} / r_c$")
    if len(objects) > 6:
        log.info("note: position: %d objects, only the first six drawn", len(objects))
    fig.suptitle("Radial position versus height for off-centre starts (dots: sliding along the wall; x marks a "
                 "run that stopped before detaching)", fontsize=11)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=0.9, wspace=0.22, hspace=0.32)
    return fig


# ---------------------------------------------------------------------- random
def classes_figure(sweep: Sweep):
    from ..studies.outcomes import class_fractions

    rows = [r.row for r in sweep.runs if r.row is not None]
    fractions = class_fractions(rows)
    n = fractions.n
    if n == 0:
        log.info("note: random: no detached run; skipping the class histogram")
        return None
    names = list(fractions.classes)
    frac = np.array([fractions[k][1] for k in names])
    lo = np.array([fractions[k][2][0] for k in names])
    hi = np.array([fractions[k][2][1] for k in names])
    fig = _figure("classes")
    ax = fig.add_subplot()
    ax.bar(names, frac, color=[CLASS_COLOURS[k] for k in names], yerr=np.vstack([frac - lo, hi - frac]),
           capsize=6, edgecolor="k", lw=0.6)
    for i, k in enumerate(names):
        ax.annotate(f"{fractions[k][0]}/{n}", (i, hi[i]), textcoords="offset points", xytext=(0, 4),
                    ha="center", fontsize=9)
    ax.set_ylim(0.0, 1.1)
    ax.set_ylabel("fraction of runs")
    left_out = fractions.left_out_text()
    ax.set_title(f"Final orientation of {n} cubes dropped centrally in uniformly random orientations\n"
                 f"(error bars: 95 % Wilson intervals{'; ' + left_out if left_out else ''})", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.09, top=0.87)
    return fig


def start_end_figure(sweep: Sweep):
    runs = [r for r in sweep.present if r.lam != 2]
    if not runs:
        log.info("note: random: no run has trajectory rows; skipping the start -> end map")
        return None
    return _start_end_map("start_end", runs, fold=True,
                          title=r"folded angles $\beta_k = \min(\alpha_k, \pi - \alpha_k)$: start $\to$ end")


# ---------------------------------------------------------------------- tube and foam
def tube_forces_figure(sweep: Sweep):
    from .foam import tube_table

    table = tube_table(sweep)
    if not table:
        log.info("note: tube: no finished run; skipping the tube-size figure")
        return None
    fig = _figure("tube_forces")
    axes = fig.subplots(1, 2)
    markers = {"sphere": "o", "flat10": "s"}
    for obj, values in sorted(table.items()):
        for k, length in enumerate(sorted({L for _, L in values})):
            pts = sorted((r_c, v) for (r_c, L), v in values.items() if L == length)
            r_c, v = np.array(pts).T
            label = f"{obj}, bubble length {length:g}"
            axes[0].plot(r_c, v, marker=markers.get(obj, "^"), ls="-" if k == 0 else "--", label=label)
            axes[1].plot(r_c, v / v[np.argmin(np.abs(r_c - 4.0))], marker=markers.get(obj, "^"),
                         ls="-" if k == 0 else "--", label=label)
    axes[0].set_ylabel(r"max $F^n_z$ over the fall")
    axes[1].set_ylabel(r"max $F^n_z$ / its value at $r_c = 4$")
    axes[1].axhspan(0.95, 1.05, color="0.85", zorder=0, label="±5 %")
    for ax in axes:
        ax.set_xlabel(r"tube radius $r_c$")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.suptitle("Bubble size: the largest network drag of the centred sphere and flat cube in tubes of radius "
                 r"$r_c$ and bubble length $L$ ($h = 2L$)", fontsize=10)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.88, wspace=0.25)
    return fig


def foam_radial_figure(sweep: Sweep):
    from .foam import group_runs, wall_contact

    runs = group_runs(sweep, "offcentre")
    if not runs:
        log.info("note: foam: no off-centre run has trajectory rows; skipping the radial figure")
        return None
    fig = _figure("foam_radial")
    ax = fig.add_subplot()
    objects = sorted({r.position_object for r in runs})
    styles = {o: ls for o, ls in zip(objects, ("-", "--", ":", "-."))}
    fracs = sorted({r.r_fraction for r in runs})
    colours = {f: f"C{i}" for i, f in enumerate(fracs)}
    for r in runs:
        t = r.trajectory
        c = np.asarray(t["centre"])
        r_c = float(r.config.get("r_c", 4.0))
        ax.plot(c[:, 2], np.hypot(c[:, 0], c[:, 1]) / r_c, ls=styles[r.position_object],
                color=colours[r.r_fraction], lw=1.2, label=f"{r.position_object}, start {r.r_fraction:g}")
        wall = wall_contact(r)
        if wall is not None:
            ax.plot(wall["z0"], wall["r_xy"] / r_c, "o", mfc="none", color=colours[r.r_fraction], ms=8)
    specs = runs[0].config
    films, h = int(specs.get("films", 1)), float(specs.get("h", 10.0))
    for k in range(films):
        ax.axvline((films - k) * h / (films + 1), color="0.6", lw=0.8, ls="--")
    ax.set_xlim(ax.get_xlim()[::-1] if ax.get_xlim()[0] < ax.get_xlim()[1] else ax.get_xlim())
    ax.set_xlabel(r"$z_0$ (dashed: the films' rest planes)")
    ax.set_ylabel(r"$r_{xy} / r_c$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    fig.suptitle("Off-centre objects through a bamboo foam: radial position versus height (circles: first "
                 "contact with the wall)", fontsize=10)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.9)
    return fig


def foam_flat_figure(sweep: Sweep):
    from .foam import flat_after_each_film

    fractions = flat_after_each_film(sweep)
    if not fractions or not any(n for _, n, _ in fractions):
        log.info("note: foam: no random-orientation run passed a film; skipping the flat-fraction figure")
        return None
    fig = _figure("foam_flat")
    ax = fig.add_subplot()
    k = np.arange(1, len(fractions) + 1)
    frac = np.array([f / n if n else np.nan for f, n, _ in fractions])
    lo = np.array([ci[0] for _, _, ci in fractions])
    hi = np.array([ci[1] for _, _, ci in fractions])
    ax.errorbar(k, frac, yerr=np.vstack([frac - lo, hi - frac]), fmt="o-", capsize=5)
    for x, (f, n, _), top in zip(k, fractions, hi):
        ax.annotate(f"{f}/{n}", (x, top), textcoords="offset points", xytext=(0, 4), ha="center", fontsize=9)
    ax.set_xticks(k)
    ax.set_xlabel("films passed")
    ax.set_ylabel("fraction flat")
    ax.set_ylim(0.0, 1.1)
    ax.grid(alpha=0.3)
    ax.set_title("Cubes in uniformly random orientations through a foam: fraction flat after each film\n"
                 "(error bars: 95 % Wilson intervals)", fontsize=10)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.12, top=0.86)
    return fig


def foam_short_figure(sweep: Sweep):
    from .foam import group_runs

    runs = group_runs(sweep, "short")
    if not runs:
        log.info("note: foam: no short-bubble run has trajectory rows; skipping its force figure")
        return None
    fig = _figure("foam_short")
    axes = fig.subplots(1, len(runs), squeeze=False)[0]
    for ax, r in zip(axes, runs):
        t = r.trajectory
        z = _z(t)
        fz = np.asarray(t["film_Fn"])[:, :, 2] + np.asarray(t["film_Fp"])[:, :, 2]
        state = np.asarray(t["film_state"])
        for k in range(fz.shape[1]):
            on = state[:, k] == 1
            ax.plot(np.where(on, z, np.nan), np.where(on, fz[:, k], np.nan), lw=1.0, label=f"film {k}")
        ax.plot(z, fz.sum(axis=1), color="k", lw=1.6, label="all films")
        both = (state == 1).sum(axis=1) >= 2
        if both.any():
            ax.fill_between(z, 0, 1, where=both, color="0.85", transform=ax.get_xaxis_transform(), zorder=0,
                            label="two films attached")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.invert_xaxis()
        ax.set_xlabel(r"$z_0$")
        ax.set_ylabel(r"$F^n_z + F^p_z$")
        ax.set_title(f"{r.position_object}: bubbles of length {float(r.config.get('bubble_length') or 0):g}",
                     fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Short bubbles: the vertical force of each film and of all films together", fontsize=10)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.88, wspace=0.22)
    return fig


# ---------------------------------------------------------------------- film snapshots
def _pick_snapshots(steps: Sequence[int], events: dict, n: int = 3) -> List[int]:
    """Up to n snapshot steps: the first after attachment, one in the middle, the last before
    detachment (all snapshots when the run has no attached ones)."""
    steps = sorted(int(s) for s in steps)
    a = events.get("attach")
    d = events.get("detach")
    attached = [s for s in steps if (a is None or s >= a) and (d is None or s < d)] if a is not None else []
    pool = attached or steps
    if len(pool) <= n:
        return pool
    idx = np.unique(np.round(np.linspace(0, len(pool) - 1, n)).astype(int))
    return [pool[i] for i in idx]


def films_figure(path: Union[str, Path], data: Optional[dict] = None, title: Optional[str] = None):
    """Three snapshots of one run's film, coloured by height on one shared scale, with the object's
    outline. None (and a note) if the run has no snapshots."""
    path = Path(path)
    data = data if data is not None else load_trajectory(path)
    chosen = _pick_snapshots(data.get("snapshot_steps", []), events_of(data))
    if not chosen:
        log.info("note: %s has no film snapshots (run with --snapshot-every N); skipping its film figure", path)
        return None
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

    meshes = read_snapshots(path, chosen)
    t = data["trajectory"]
    cfg = data["config"]
    index = {int(s): i for i, s in enumerate(t["step"])}
    z_all = np.concatenate([v[:, 2] for v, _ in meshes.values()])
    norm = Normalize(vmin=float(z_all.min()), vmax=float(max(z_all.max(), z_all.min() + 1e-6)))
    fig = _figure("films")
    surface = None
    events = events_of(data)
    for k in range(3):
        ax = fig.add_axes([0.005 + 0.305 * k, 0.0, 0.30, 0.93], projection="3d", computed_zorder=False)
        if k >= len(chosen):
            ax.set_axis_off()
            continue
        step = chosen[k]
        vertices, faces = meshes[step]
        outline = None
        label = f"step {step}"
        if step in index:
            i = index[step]
            centre = t["centre"][i]
            outline = superquadric_outline(int(cfg.get("lam", 10)), float(cfg.get("r_s", 1.0)), centre, t["R"][i])
            label += f", $z_0$ = {centre[2]:.2f}"
        if events.get("attach") is not None and step >= events["attach"] and (
                events.get("detach") is None or step < events["detach"]):
            label += " (attached)"
        surface = draw_film(ax, vertices, faces, object_outline=outline, norm=norm, rasterized=True, zoom=1.1)
        ax.view_init(elev=18, azim=-60)
        ax.set_title(label, fontsize=10)
    if surface is not None:
        fig.colorbar(surface, cax=fig.add_axes([0.94, 0.2, 0.01, 0.6]), label="film height z")
    lam = cfg.get("lam")
    fig.suptitle(title or f"{path.stem}: film coloured by height (lam = {lam})", fontsize=11)
    return fig


def fall_figure(path: Union[str, Path], data: Optional[dict] = None):
    """A run file's fall at a glance (forces, area, orientation, radial position versus z0, with its
    events), or None if it has fewer than two rows: the figure of ``sqfilm run`` and ``sqfilm plot``."""
    path = Path(path)
    data = data if data is not None else load_trajectory(path)
    t = data["trajectory"]
    if len(t["step"]) < 2:
        log.info("note: %s has fewer than two rows; skipping its fall figure", path)
        return None
    cfg = data["config"]
    title = (f"{path.stem}: lam = {cfg.get('lam')}, start ({cfg.get('x0', 0):g}, {cfg.get('y0', 0):g}, "
             f"{cfg.get('z0', 0):g}), status {data['status'][:60]}")
    return trajectory_figure(t, title=title, events=_events_z(data), figsize=FIGSIZE["fall"], dpi=DPI)


# ---------------------------------------------------------------------- wetting
def wetting_figure(sweep: Sweep):
    """Per object, versus the contact angle: (a) the largest upward network and pressure forces of
    the fall (the drag) next to the weight; (b) the heights z0 of attachment and detachment, with
    an x at the last height of a run that never detached (the film holds the object, or the run
    ended first)."""
    from ..core.config import Config

    by_object: Dict[str, list] = {}
    for r in sweep.runs:
        if r.row is None:
            continue
        deg = r.labels.get("contact_angle_deg")
        if deg is None:
            deg = math.degrees(float(r.config.get("contact_angle", PI / 2)))
        by_object.setdefault(str(r.labels.get("object", f"lam {r.lam}")), []).append((float(deg), r))
    if not by_object:
        log.info("note: wetting: no run has a summary row yet; skipping the wetting figure")
        return None
    fig = _figure("wetting")
    ax_f, ax_z = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for k, (name, pts) in enumerate(sorted(by_object.items())):
        pts.sort(key=lambda p: p[0])
        deg = np.array([p[0] for p in pts])
        colour = f"C{k}"
        fn = np.array([p[1].value("Fnz_max") for p in pts], dtype=float)
        fp = np.array([p[1].value("Fpz_max") for p in pts], dtype=float)
        ax_f.plot(deg, fn, "o-", color=colour, label=f"{name}: $F^n_z$ max")
        ax_f.plot(deg, fp, "s--", color=colour, ms=4, label=f"{name}: $F^p_z$ max")
        try:
            weight = Config.from_dict(pts[0][1].config).weight
            ax_f.axhline(weight, color=colour, lw=0.8, ls=":", label=f"{name}: weight")
        except (ValueError, TypeError):
            pass
        za = np.array([p[1].value("attach_z") for p in pts], dtype=float)
        zd = np.array([p[1].value("detach_z") for p in pts], dtype=float)
        ax_z.plot(deg, za, "o-", color=colour, label=f"{name}: attach")
        ax_z.plot(deg, zd, "s--", color=colour, label=f"{name}: detach")
        held = [(d, p[1]) for d, p, z in zip(deg, pts, zd) if not math.isfinite(z)]
        last = []
        for d, r in held:
            t = r.trajectory
            if t is not None and len(t["centre"]):
                last.append((d, float(np.asarray(t["centre"])[-1, 2])))
        if last:
            ax_z.plot(*zip(*last), "x", color=colour, ms=9, mew=2, label=f"{name}: no detachment (last z0)")
    for ax in (ax_f, ax_z):
        ax.set_xlabel(r"contact angle $\theta$ [deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax_f.set_ylabel(r"force [$\gamma r_s$]")
    ax_f.set_title("(a) the largest upward forces of the fall", fontsize=10)
    ax_z.set_ylabel(r"$z_0$")
    ax_z.set_title("(b) attachment and detachment heights", fontsize=10)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.91, wspace=0.22)
    return fig


#: For each study, the runs whose film figure is preferred (the paper's snapshot figures), in order.
FILM_PREFERENCE = {
    "shape": ("lam20", "lam10", "lam04"),
    "orientation": ("tilt_x_0.20pi", "tilt_x_0.30pi", "rotated"),  # the paper's figure 7: alpha_2 = 0.3 pi
    "position": ("flat10_r0.250", "sphere_r0.250"),  # the paper's figure 8
    "random": (),
    "tube": ("flat10_rc4_L5",),
    "foam": ("short_flat10", "offcentre_flat10_r0.250"),
    "aspect": ("aspect2.00_tilted", "aspect0.50_tilted"),
    "wetting": ("sphere_theta060", "flat10_theta060"),
}


def _snapshot_run(sweep: Sweep) -> Optional[RunData]:
    with_snaps = [r for r in sweep.present if r.data.get("snapshot_steps")]
    if not with_snaps:
        return None
    by_name = {r.name: r for r in with_snaps}
    for name in FILM_PREFERENCE.get(sweep.kind, ()):
        if name in by_name:
            return by_name[name]
    if sweep.kind == "shape":
        return max(with_snaps, key=lambda r: r.lam)
    return with_snaps[0]


# ---------------------------------------------------------------------- dispatch
def _safe_tag(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "sweep"


#: The figures of each study, by the name that ends their files (the film figure, "films", is
#: drawn for every study; a trajectory file gets "fall" and "films").
STUDY_FIGURES: Dict[str, tuple] = {
    "shape": ("forces", "attach_detach"),
    "orientation": ("stable_forces", "single_axis", "alpha_map"),
    "position": ("radial",),
    "random": ("classes", "start_end"),
    "tube": ("tube_forces",),
    "foam": ("foam_radial", "foam_flat", "foam_short"),
    "aspect": ("aspect_forces", "aspect_orientation"),
    "wetting": ("wetting",),
}


def _sweep_figures(sweep: Sweep, out_dir: Path, stem: str, sphere: Optional[RunData] = None,
                   overwrite: bool = False) -> List[Path]:
    kind = sweep.kind
    draw = {
        "forces": lambda: shape_forces_figure(sweep),
        "attach_detach": lambda: shape_attach_detach_figure(sweep),
        "stable_forces": lambda: stable_forces_figure(sweep, sphere),
        "single_axis": lambda: single_axis_figure(sweep),
        "alpha_map": lambda: alpha_map_figure(sweep),
        "radial": lambda: radial_figure(sweep),
        "classes": lambda: classes_figure(sweep),
        "start_end": lambda: start_end_figure(sweep),
        "tube_forces": lambda: tube_forces_figure(sweep),
        "foam_radial": lambda: foam_radial_figure(sweep),
        "foam_flat": lambda: foam_flat_figure(sweep),
        "foam_short": lambda: foam_short_figure(sweep),
        "aspect_forces": lambda: aspect_forces_figure(sweep),
        "aspect_orientation": lambda: aspect_orientation_figure(sweep),
        "wetting": lambda: wetting_figure(sweep),
    }
    if kind not in STUDY_FIGURES:
        log.info("note: %s: unknown sweep kind %r; drawing only its film snapshots", sweep.directory, kind)
    if not sweep.present:
        log.info("note: %s: no run file with trajectory rows yet", sweep.directory)
    written: List[Path] = []
    for name in STUDY_FIGURES.get(kind, ()):
        fig = draw[name]()
        if fig is not None:
            written += _save(fig, out_dir, f"{stem}_{name}", overwrite)
    run = _snapshot_run(sweep)
    if run is None:
        log.info("note: %s: no run has film snapshots (sweep with --snapshot-every N); skipping the film figure",
                 sweep.directory)
    else:
        fig = films_figure(run.path, run.data, title=f"{kind} study, run {run.name}: film coloured by height")
        if fig is not None:
            written += _save(fig, out_dir, f"{stem}_films", overwrite)
    return written


def _sphere_run(sweeps: Sequence[Sweep]) -> Optional[RunData]:
    for s in sweeps:
        for r in s.present:
            if r.lam == 2 and float(r.config.get("x0", 0.0)) == 0.0 and float(r.config.get("y0", 0.0)) == 0.0:
                return r
    return None


def figure_files(source: Union[str, Path], out_dir: Union[str, Path], prefix: str = "") -> List[Path]:
    """Every file :func:`make_figures` may write for ``source`` into ``out_dir`` (each figure whose
    data may be present, PNG and PDF), found from names alone (the kind in ``sweep.json``, the
    directory and file names) without reading a trajectory: what a command checks before drawing.
    ValueError for a source that is none of a trajectory file, a sweep or a directory of sweeps.

    Parameters
    ----------
    source : str or Path
        A sweep directory, a directory of sweeps, or a run file.
    out_dir : str or Path
        Where the figures go.
    prefix : str, optional
        Put before every file name.

    Returns
    -------
    list of Path
        The files.
    """
    source, out_dir = Path(source), Path(out_dir)
    if source.is_file():
        stems = [(prefix + _safe_tag(source.stem), ("fall", "films"))]
    elif (source / "sweep.json").is_file():
        sweep = Sweep(source)
        stems = [(prefix + _safe_tag(sweep.kind), STUDY_FIGURES.get(sweep.kind, ()) + ("films",))]
    elif source.is_dir():
        stems = [(prefix + _safe_tag(s.directory.name), STUDY_FIGURES.get(s.kind, ()) + ("films",))
                 for s in find_sweeps(source)]
    else:
        raise ValueError(f"no such file or directory: {source}")
    return [out_dir / f"{stem}_{name}.{ext}" for stem, names in stems for name in names for ext in ("png", "pdf")]


def make_figures(source: Union[str, Path], out_dir: Union[str, Path], prefix: str = "",
                 sphere: Optional[Union[str, Path]] = None, overwrite: bool = False) -> List[Path]:
    """Draw the figures of ``source`` into ``out_dir`` (created if needed); returns the files
    written, each figure's PNG followed by its PDF.

    ``source``: a sweep directory, a directory of sweep directories, or one trajectory file.
    Files are named ``<prefix><kind>_<figure>`` (a sweep; ``<prefix><subdirectory>_<figure>`` for
    each sweep in a directory of sweeps) or ``<prefix><file stem>_<figure>`` (a trajectory), with
    ``<figure>`` a key of :data:`FIGSIZE`. ``sphere``: a lam = 2 trajectory file to add to the
    orientation study's force figure (found automatically in a directory of sweeps).
    ValueError for a source that is none of these (or an unreadable file). Each file is written
    whole or not at all; an existing one is replaced only if ``overwrite`` (else an OutputError,
    which :func:`figure_files` lets a caller avoid before drawing anything).

    Parameters
    ----------
    source : str or Path
        A sweep directory, a directory of sweeps, or a run file.
    out_dir : str or Path
        Where the figures go.
    prefix : str, optional
        Put before every file name.
    sphere : str or Path, optional
        A sphere's run file for the orientation study's force figure.
    overwrite : bool, optional
        Replace figure files that exist.

    Returns
    -------
    list of Path
        The files written.
    """
    source = Path(source)
    out_dir = Path(out_dir)
    if not source.exists():
        raise ValueError(f"no such file or directory: {source}")
    sphere_run = None
    if sphere is not None:
        sphere_path = Path(sphere)
        holder = _FileSweep(sphere_path)
        sphere_run = holder.runs[0]
    if source.is_file():
        data = load_trajectory(source)  # ValueError if it is not one
        out_dir.mkdir(parents=True, exist_ok=True)
        stem = prefix + _safe_tag(source.stem)
        written: List[Path] = []
        fig = fall_figure(source, data)
        if fig is not None:
            written += _save(fig, out_dir, f"{stem}_fall", overwrite)
        fig = films_figure(source, data)
        if fig is not None:
            written += _save(fig, out_dir, f"{stem}_films", overwrite)
        return written
    if (source / "sweep.json").is_file():
        sweep = Sweep(source)
        out_dir.mkdir(parents=True, exist_ok=True)
        return _sweep_figures(sweep, out_dir, prefix + _safe_tag(sweep.kind), sphere_run, overwrite)
    sweeps = find_sweeps(source)
    out_dir.mkdir(parents=True, exist_ok=True)
    if sphere_run is None:
        sphere_run = _sphere_run([s for s in sweeps if s.kind == "shape"])
    written = []
    for sweep in sweeps:
        written += _sweep_figures(sweep, out_dir, prefix + _safe_tag(sweep.directory.name),
                                  sphere_run if sweep.kind == "orientation" else None, overwrite)
    return written


class _FileSweep(Sweep):
    """A single trajectory file seen as a one-run sweep (for ``sphere=``)."""

    def __init__(self, path: Path):  # noqa: D401 (no manifest)
        self.directory = path.parent
        self.kind = "file"
        self.base = {}
        self.summary = {}
        data = load_trajectory(path)
        run = RunData(self, path.stem, {}, data["config"])
        run.path = path
        run._data = data
        self.runs = [run]
