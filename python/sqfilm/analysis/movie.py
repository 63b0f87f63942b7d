"""A movie of a fall (``sqfilm movie RUN.h5 --out fall.mp4``): one frame per snapshot of the film.

Each frame shows the film coloured by height (one colour scale for the whole movie) and the
object's surface at its pose (:func:`sqfilm.core.surface.object_surface`), from the side
(orthographic, 3 degrees above the horizontal, looking along +y: x across, z up) and in
perspective, with the step, the height z0, the contact state and the z components of the
network, pressure and total forces written above. Frames are drawn with matplotlib (Agg, no
window) and encoded with imageio: MP4 (H.264) through imageio-ffmpeg's own ffmpeg, GIF through
Pillow.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

import numpy as np

from ..core.config import Config
from ..core.surface import object_surface
from ..io.outputs import atomic_output, check_output_file

__all__ = ["make_movie", "movie_format", "MOVIE_FORMATS"]

#: The movie formats (file suffixes) :func:`make_movie` writes.
MOVIE_FORMATS = ("mp4", "gif")

# 1280 x 640 pixels: both multiples of 16, the macro-block size of H.264 (no rescaling by ffmpeg)
_SIZE_INCHES = (12.8, 6.4)
_DPI = 100
_OBJECT_GRID = 10
_OBJECT_GREY = np.array([0.78, 0.78, 0.80])
_LIGHT = np.array([-0.4, -0.6, 0.7]) / np.linalg.norm([-0.4, -0.6, 0.7])


def movie_format(out: Union[str, Path]) -> str:
    """The format of a movie file, from its suffix.

    Parameters
    ----------
    out : str or Path
        The movie file.

    Returns
    -------
    str
        ``"mp4"`` or ``"gif"``.

    Raises
    ------
    ValueError
        For any other suffix.
    """
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in MOVIE_FORMATS:
        what = f"the suffix {out.suffix}" if out.suffix else "no suffix"
        raise ValueError(f"cannot write the movie {out}: {what} is not a movie format (use .mp4 or .gif)")
    return fmt


def _shade(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Face colours of the object: grey, lit from above the viewer (Lambert, with ambient light)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    light = 0.45 + 0.55 * np.clip(normal @ _LIGHT, 0.0, 1.0)
    return np.column_stack([light[:, None] * _OBJECT_GREY[None, :], np.ones(len(faces))])


def _limits(cfg: Config, films: list, poses: list) -> tuple:
    """The z range of the movie: every film and the object at every pose, with a margin."""
    low = min(min(v[:, 2].min() for v in films), min(c[2] for c, _ in poses) - cfg.object_reach)
    high = max(max(v[:, 2].max() for v in films), max(c[2] for c, _ in poses) + cfg.object_reach)
    margin = 0.05 * (high - low)
    return low - margin, high + margin


class _Frames:
    """The figure of the movie, drawn once (axes, tube, colour bar, text) and updated per frame
    (the film and object triangles, the text): about half the time of drawing it anew each frame."""

    def __init__(self, fig, cfg: Config, z_range: tuple, norm) -> None:
        from matplotlib import colormaps
        from matplotlib.cm import ScalarMappable

        self.cfg, self.norm = cfg, norm
        self.cmap = colormaps["viridis"]
        self.axes, self.collections = [], []
        # the side view 3 degrees above the horizontal: a flat film shows as a thin band, not a line
        views = (("side view", 3.0, -90.0, "ortho"), ("perspective view", 22.0, -58.0, "persp"))
        for k, (title, elev, azim, projection) in enumerate(views):
            ax = fig.add_axes((0.01 + 0.47 * k, 0.02, 0.46, 0.84), projection="3d")
            theta = np.linspace(0.0, 2.0 * np.pi, 97)
            for z in z_range:  # the tube wall at the ends of the view
                ax.plot(cfg.r_c * np.cos(theta), cfg.r_c * np.sin(theta), np.full_like(theta, z), color="0.55",
                        lw=0.6)
            ax.set_xlim(-cfg.r_c, cfg.r_c)
            ax.set_ylim(-cfg.r_c, cfg.r_c)
            ax.set_zlim(*z_range)
            ax.set_box_aspect((2 * cfg.r_c, 2 * cfg.r_c, z_range[1] - z_range[0]))
            ax.view_init(elev=elev, azim=azim)
            ax.set_proj_type(projection)
            ax.set_xlabel("x [r_s]")
            ax.set_zlabel("z [r_s]")
            if projection == "ortho":
                ax.set_yticks([])  # along the line of sight
            else:
                ax.set_ylabel("y [r_s]")
            ax.set_title(title, fontsize=10)
            self.axes.append(ax)
        bar = fig.colorbar(ScalarMappable(norm=norm, cmap=self.cmap), ax=self.axes, fraction=0.02, pad=0.01)
        bar.set_label("film height z [r_s]")
        self.state = fig.text(0.02, 0.95, "", fontsize=13, family="monospace")
        self.forces = fig.text(0.02, 0.905, "", fontsize=11, family="monospace")
        fig.text(0.98, 0.95, f"lam = {cfg.lam}", fontsize=11, ha="right", family="monospace")

    def draw(self, film, centre, R, row: dict) -> None:
        """Show the film and the object at one step, with its values."""
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        cfg = self.cfg
        vertices, faces = film.vertices, film.faces
        body, body_faces = object_surface(cfg.lam, cfg.r_s, centre, R, _OBJECT_GRID, shape=cfg.shape)
        # film and object in one collection: its triangles are drawn back to front together
        polygons = np.concatenate([vertices[faces], body[body_faces]])
        colours = np.concatenate([self.cmap(self.norm(vertices[faces, 2].mean(axis=1))), _shade(body, body_faces)])
        for collection in self.collections:
            collection.remove()
        self.collections = [ax.add_collection3d(Poly3DCollection(polygons, facecolors=colours, edgecolors="none",
                                                                 linewidths=0.0)) for ax in self.axes]
        fn, fp = float(row["Fn"][2]), float(row["Fp"][2])
        total = fn + fp - cfg.weight
        state = "attached" if bool(row["attached"]) else "free film"
        self.state.set_text(f"step {int(row['step'])}    z0 = {float(centre[2]):.4f} r_s    {state}")
        self.forces.set_text(f"F^n_z = {fn:+.4f}   F^p_z = {fp:+.4f}   F_z = F^n_z + F^p_z - W = {total:+.4f}"
                             f"   [gamma r_s]")


def make_movie(path: Union[str, Path], out: Union[str, Path], fps: float = 8.0,
               steps: Optional[list] = None, overwrite: bool = False) -> Path:
    """Write a movie of a run's fall, one frame per snapshot.

    Parameters
    ----------
    path : str or Path
        The run file (with snapshots: ``sqfilm run --snapshot-every N``).
    out : str or Path
        The movie to write: ``.mp4`` (H.264, needs imageio-ffmpeg) or ``.gif``.
    fps : float, optional
        Frames per second (default 8).
    steps : list of int, optional
        The snapshot steps to show (default: every snapshot of a recorded step).
    overwrite : bool, optional
        Replace ``out`` if it exists (else an OutputError, before any frame is drawn). The movie is
        written whole or not at all (:func:`sqfilm.io.outputs.atomic_output`).

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    ValueError
        One line, for a file that is not a run file or has no snapshots, or an ``out`` that cannot
        be written.
    RuntimeError
        If imageio (or, for MP4, imageio-ffmpeg) is not installed.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    from ..io.export import read_film, snapshot_steps
    from ..io.h5io import load

    path, out = Path(path), Path(out)
    fmt = movie_format(out)
    check_output_file(out, "out", force=overwrite)
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and 0.1 <= fps <= 60):
        raise ValueError(f"fps must be a number between 0.1 and 60, got {fps!r}")
    available = snapshot_steps(path)  # ValueError for a file that is not a run file
    data = load(path)
    cfg = Config.from_dict(data["config"])
    t = data["trajectory"]
    rows = {int(s): {name: t[name][i] for name in t} for i, s in enumerate(t["step"])}
    wanted = available if steps is None else [int(s) for s in steps]
    missing = [s for s in wanted if s not in available]
    if missing:
        raise ValueError(f"no snapshot of step(s) {', '.join(map(str, missing))} in {path}")
    wanted = [s for s in wanted if s in rows]  # a snapshot whose row a kill cut off has no pose
    if not wanted:
        raise ValueError(f"{path} has no snapshots of recorded steps (write them with --snapshot-every N)")
    try:
        import imageio.v2 as imageio
    except ImportError as exc:
        raise RuntimeError(f"sqfilm movie needs imageio (pip install 'sqfilm[movie]'): {exc}") from None
    if fmt == "mp4":
        try:
            import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary imageio uses)
        except ImportError as exc:
            raise RuntimeError(f"an MP4 movie needs imageio-ffmpeg (pip install 'sqfilm[movie]'), "
                               f"or write a .gif: {exc}") from None

    films = [read_film(path, s) for s in wanted]
    poses = [(rows[s]["centre"], rows[s]["R"]) for s in wanted]
    z_range = _limits(cfg, [f.vertices for f in films], poses)
    all_z = np.concatenate([f.vertices[:, 2] for f in films])
    norm = Normalize(vmin=float(all_z.min()), vmax=float(all_z.max()) if np.ptp(all_z) > 0 else float(all_z.min()) + 1)

    fig = Figure(figsize=_SIZE_INCHES, dpi=_DPI)
    canvas = FigureCanvasAgg(fig)
    frames = _Frames(fig, cfg, z_range, norm)
    if fmt == "mp4":
        # the temporary file has no .mp4 suffix: ffmpeg is told the container
        options = dict(fps=fps, codec="libx264", quality=7, pixelformat="yuv420p", macro_block_size=16,
                       ffmpeg_log_level="error", output_params=["-f", "mp4"])
    else:
        options = dict(duration=1000.0 / fps, loop=0)
    with atomic_output(out, overwrite=overwrite) as tmp:
        with imageio.get_writer(tmp, format="." + fmt, mode="I", **options) as writer:  # the format by name: tmp has no suffix
            for film, (centre, R), step in zip(films, poses, wanted):
                frames.draw(film, centre, R, rows[step])
                canvas.draw()
                writer.append_data(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return out
