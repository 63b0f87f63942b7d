"""Pictures of the film (matplotlib, headless Agg canvas; no pyplot global state)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from ..io.outputs import atomic_output

__all__ = ["plot_film", "superquadric_outline", "draw_film", "trajectory_figure",
           "new_figure"]


def superquadric_outline(
    lam: int, r_s: float, centre: Sequence[float], R: np.ndarray, n: int = 200, shape=None
) -> list:
    """Three closed curves on the object's surface: its sections by the body planes
    ``p1 = 0``, ``p2 = 0``, ``p3 = 0``, in world coordinates, each (n, 3) float64.

    Parameters
    ----------
    lam : int
        The shape exponent.
    r_s : float
        The object size [r_s].
    centre : sequence of float
        The object's centre [r_s].
    R : ndarray, shape (3, 3)
        Its orientation.
    n : int, optional
        Points per curve.
    shape : tuple, optional
        ``(axes, lam_h, lam_v)`` of a general super-ellipsoid (:attr:`sqfilm.Config.shape`); then
        ``lam`` and ``r_s`` are not used.

    Returns
    -------
    list of ndarray
        The three curves.
    """
    t = np.linspace(0.0, 2.0 * np.pi, n)
    c, s, z = np.cos(t), np.sin(t), np.zeros_like(t)
    R = np.asarray(R, dtype=float)
    centre = np.asarray(centre, dtype=float)
    curves = []
    for u in (np.stack([z, c, s], 1), np.stack([c, z, s], 1), np.stack([c, s, z], 1)):
        if shape is not None:
            from ..core.shape import superellipsoid_F

            body = u / superellipsoid_F(u, *shape)[:, None]
        else:
            norm = np.sum(np.abs(u) ** lam, axis=1) ** (1.0 / lam)
            body = r_s * u / norm[:, None]
        curves.append(centre + body @ R.T)
    return curves


def _agg():
    """Select the headless Agg backend (harmless when already selected); no pyplot involved."""
    import matplotlib

    matplotlib.use("Agg")


def new_figure(figsize: Sequence[float], dpi: float = 100):
    """A matplotlib Figure on its own Agg canvas (no pyplot global state).

    Parameters
    ----------
    figsize : sequence of float
        Width and height [inches].
    dpi : float, optional
        Dots per inch.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    _agg()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=tuple(figsize), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def draw_film(ax, vertices: np.ndarray, faces: np.ndarray, object_outline: Optional[Sequence[np.ndarray]] = None,
              norm=None, cmap: str = "viridis", rasterized: bool = False, zoom: float = 1.0):
    """Draw the film on a 3D axes ``ax`` as a surface coloured by height (``norm``: a shared
    colour scale, e.g. for several snapshots), with the object outline in black; set true-proportion
    limits (``zoom`` > 1 fills more of the axes). Returns the surface (for a colour bar).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The axes.
    vertices : ndarray, shape (N, 3)
        The film's vertices [r_s].
    faces : ndarray, shape (M, 3)
        Its triangles.
    object_outline : sequence of ndarray, optional
        Polylines drawn in black.
    norm : matplotlib.colors.Normalize, optional
        The colour scale of the height.
    cmap : str, optional
        The colour map.
    rasterized : bool, optional
        Rasterise the surface (smaller PDFs).
    zoom : float, optional
        How much more of the axes the film fills.

    Returns
    -------
    mpl_toolkits.mplot3d.art3d.Poly3DCollection
        The surface.
    """
    from matplotlib.ticker import MaxNLocator

    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 3:
        raise ValueError(f"vertices must have shape (N, 3) with N >= 3, got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) < 1:
        raise ValueError(f"faces must have shape (M, 3) with M >= 1, got {faces.shape}")
    x, y, z = vertices.T
    kwargs = {} if norm is None else {"norm": norm}
    surface = ax.plot_trisurf(x, y, z, triangles=faces, cmap=cmap, linewidth=0.1,
                              edgecolor=(0, 0, 0, 0.15), antialiased=True, zorder=1, **kwargs)
    if rasterized:  # a PDF of thousands of triangles stays small and fast to open
        surface.set_rasterized(True)

    points = [vertices]
    for curve in object_outline or ():
        curve = np.asarray(curve, dtype=float)
        ax.plot(curve[:, 0], curve[:, 1], curve[:, 2], color="k", linewidth=1.2, zorder=3)
        points.append(curve)
    allp = np.concatenate(points)
    low, high = allp.min(axis=0), allp.max(axis=0)
    mid = 0.5 * (low + high)
    span = np.maximum(high - low, 1e-9)
    ax.set_xlim(mid[0] - span[0] / 2, mid[0] + span[0] / 2)
    ax.set_ylim(mid[1] - span[1] / 2, mid[1] + span[1] / 2)
    ax.set_zlim(mid[2] - span[2] / 2, mid[2] + span[2] / 2)
    # true proportions, but keep a thin (nearly flat) film visible
    ax.set_box_aspect(np.maximum(span, 0.3 * span.max()), zoom=zoom)
    ax.zaxis.set_major_locator(MaxNLocator(4))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    return surface


def plot_film(
    vertices: np.ndarray,
    faces: np.ndarray,
    path: Union[str, Path],
    title: Optional[str] = None,
    object_outline: Optional[Sequence[np.ndarray]] = None,
    overwrite: bool = False,
) -> Path:
    """Draw the film as a 3D surface coloured by height and write it to ``path`` (PNG).

    vertices: (N, 3) float; faces: (M, 3) int; object_outline: optional sequence of (K, 3)
    polylines (e.g. from :func:`superquadric_outline`) drawn in black. Returns the path.
    Bad shapes are a ValueError (from :func:`draw_film`), before anything is written. The file is
    written whole or not at all, and an existing one is replaced only if ``overwrite``
    (:func:`sqfilm.io.outputs.atomic_output`).

    Parameters
    ----------
    vertices : ndarray, shape (N, 3)
        The film's vertices [r_s].
    faces : ndarray, shape (M, 3)
        Its triangles.
    path : str or Path
        The PNG to write.
    title : str, optional
        The figure's title.
    object_outline : sequence of ndarray, optional
        Polylines drawn in black.
    overwrite : bool, optional
        Replace ``path`` if it exists.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)

    fig = new_figure((7.0, 6.0), dpi=100)
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

    # computed_zorder=False: the object outline is drawn over the film, not hidden by it
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    surface = draw_film(ax, vertices, faces, object_outline=object_outline)
    fig.colorbar(surface, ax=ax, shrink=0.6, pad=0.12, label="z")
    if title:
        ax.set_title(title)
    with atomic_output(path, overwrite=overwrite) as tmp:
        fig.savefig(tmp, format="png")
    return path


def trajectory_figure(trajectory: dict, title: Optional[str] = None, events: Sequence = (),
                      figsize: Sequence[float] = (10.0, 7.0), dpi: float = 100):
    """A fall (or probe) at a glance versus the centre height z0 (decreasing to the right, as the
    object falls): network and pressure drag Fn_z, Fp_z; film area; orientation angles alpha_k;
    distance from the axis r_xy. ``trajectory``: the ``trajectory`` dict of
    :func:`sqfilm.io.h5io.load`; ``events``: optional ``(kind, z)`` pairs drawn as dotted vertical
    lines (attach, detach). Returns the Figure (Agg canvas, not saved).

    Parameters
    ----------
    trajectory : dict
        Field -> array, as :func:`sqfilm.io.h5io.load` gives it.
    title : str, optional
        The figure's title.
    events : sequence of (str, float), optional
        ``(kind, z0)`` of the events.
    figsize : sequence of float, optional
        Width and height [inches].
    dpi : float, optional
        Dots per inch.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    z = np.asarray(trajectory["centre"])[:, 2]
    if len(z) < 2:
        raise ValueError("the trajectory needs at least two rows to plot")
    fig = new_figure(figsize, dpi=dpi)
    axes = fig.subplots(2, 2, sharex=True)
    ax = axes[0, 0]
    ax.plot(z, np.asarray(trajectory["Fn"])[:, 2], label=r"$F^n_z$")
    ax.plot(z, np.asarray(trajectory["Fp"])[:, 2], label=r"$F^p_z$")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_ylabel(r"vertical force on the object [$\gamma\, r_s$]")
    ax.legend()
    axes[0, 1].plot(z, trajectory["area"])
    axes[0, 1].set_ylabel(r"film area [$r_s^2$]")
    alpha = np.asarray(trajectory["alpha"])
    for k in range(3):
        axes[1, 0].plot(z, alpha[:, k] / np.pi, label=rf"$\alpha_{k + 1}$")
    axes[1, 0].set_ylabel(r"angle of $N_k$ with $z$, $\alpha_k / \pi$")
    axes[1, 0].legend()
    c = np.asarray(trajectory["centre"])
    axes[1, 1].plot(z, np.hypot(c[:, 0], c[:, 1]))
    axes[1, 1].set_ylabel(r"distance from the axis $r_{xy}$ [$r_s$]")
    for a in axes[1]:
        a.set_xlabel(r"height of the centre $z_0$ [$r_s$]")
    for kind, z_event in events:
        for a in axes.ravel():
            a.axvline(z_event, color="0.4", lw=0.8, ls=":")
        axes[0, 0].annotate(kind, (z_event, 1.0), xycoords=("data", "axes fraction"), fontsize=8,
                            ha="left", va="top", rotation=90, color="0.3")
    # The object falls: time runs left to right. The axes share x, so one inversion inverts them
    # all (inverting each would toggle the shared axis back and forth).
    axes[0, 0].invert_xaxis()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
