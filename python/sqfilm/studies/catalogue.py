"""The paper's studies as lists of runs.

A study is a list of :class:`Run` — a name (the file name of its trajectory), its
:class:`~sqfilm.Config` and a few labels that the summary table, the figures and the report group
by. :func:`runs_of` builds them from a base config (which sets everything the study does not vary:
edge length, epsilon, ...).
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence


from ..core.config import Config
from ..core.foam import default_start
from ..core.rotations import euler_angles, uniform_rotations

__all__ = ["Run", "KINDS", "NAMED", "POSITION_OBJECTS", "RADIAL_FRACTIONS", "ROTATED_THETA0", "START_CLEARANCE",
           "TUBE_OBJECTS", "TUBE_RADII", "TUBE_BUBBLES", "FOAM_OBJECTS", "FOAM_FRACTIONS", "FOAM_FILMS",
           "FOAM_RANDOM_FILMS", "FOAM_BUBBLE", "FOAM_SHORT_BUBBLE", "FOAM_SHORT_FILMS", "ASPECT_RATIOS", "ASPECT_POSES",
           "ASPECT_RADIUS", "WETTING_ANGLES_DEG", "WETTING_OBJECTS", "runs_of", "select", "start_above_film", "tube"]

KINDS = ("shape", "orientation", "position", "random", "tube", "foam", "aspect", "wetting")

PI = math.pi
#: The rotated orientation (a body diagonal vertical): phi0 = pi/4, theta0 = -arctan(1/sqrt 2).
ROTATED_THETA0 = -math.atan(1.0 / math.sqrt(2.0))

#: The named orientations of the cube: (phi0, theta0).
NAMED = {
    "flat": (0.0, 0.0),
    "diagonal": (PI / 4, 0.0),  # an edge horizontal along x, two faces at 45 degrees
    "rotated": (PI / 4, ROTATED_THETA0),
}


#: How far above the free film a run of a study starts at least (the object falls freely until it
#: is within d_c of the film, so a higher start only adds cheap steps).
START_CLEARANCE = 0.1


def start_above_film(cfg: Config) -> Config:
    """``cfg`` with z0 raised, if needed, so the object starts START_CLEARANCE above the free (top)
    film (a tilted cube reaches lower than a flat one, and a study uses one base z0 for all), or
    as high as the tube's lid allows where the top bubble is short.

    Parameters
    ----------
    cfg : Config
        A run's config.

    Returns
    -------
    Config
        ``cfg`` itself, or a copy with z0 raised (rounded to 1e-6).
    """
    z_min, _ = cfg.initial_z_extent()
    need = cfg.flat_height_above + START_CLEARANCE + (cfg.z0 - z_min)
    if cfg.z0 >= need:
        return cfg
    return cfg.replace(z0=round(min(need, cfg.h - cfg.object_reach - 1e-3), 6))


@dataclass(frozen=True)
class Run:
    """One run of a study.

    Parameters
    ----------
    name : str
        The run's name (its file is ``runs/<name>.h5``).
    cfg : Config
        Its parameters.
    labels : dict, optional
        What the summary, figures and report group it by (``orientation``, ``group``, ...).
    """
    name: str
    cfg: Config
    labels: Dict[str, object] = field(default_factory=dict, compare=False, hash=False)


def _pi_name(x: float) -> str:
    """0.1pi -> '0.10pi' (names sort in order and read as the angle)."""
    return f"{x / PI:.2f}pi"


def shape_runs(base: Config) -> List[Run]:
    """lam = 2, 4, ..., 20, flat, centred."""
    return [Run(f"lam{lam:02d}", base.replace(lam=lam, phi0=0.0, theta0=0.0, psi0=0.0, x0=0.0, y0=0.0),
                {"lam": lam, "orientation": "sphere" if lam == 2 else "flat"})
            for lam in range(2, 21, 2)]


def orientation_runs(base: Config) -> List[Run]:
    """lam = 10, centred: the flat, diagonal and rotated cubes; the single-axis family (a tilt
    phi0 about x, alpha_1 = pi/2 throughout: 0.1pi ... 0.4pi, with 0 = flat and pi/4 = diagonal);
    and the paper's 6 x 6 grid of (phi0, theta0) in {0, 0.1pi, ..., 0.5pi}. Grid points that repeat
    a run above are not run twice."""
    b = base.replace(lam=10, psi0=0.0, x0=0.0, y0=0.0)
    runs = [Run(name, b.replace(phi0=p, theta0=t), {"group": "named", "orientation": name})
            for name, (p, t) in NAMED.items()]
    for k in (1, 2, 3, 4):
        phi0 = k * PI / 10
        runs.append(Run(f"tilt_x_{_pi_name(phi0)}", b.replace(phi0=phi0, theta0=0.0),
                        {"group": "single_axis", "orientation": f"tilt {_pi_name(phi0)}"}))
    seen = {(r.cfg.phi0, r.cfg.theta0) for r in runs}
    for i in range(6):
        for j in range(6):
            phi0, theta0 = i * PI / 10, j * PI / 10
            if (phi0, theta0) in seen:
                continue
            runs.append(Run(f"grid_phi{_pi_name(phi0)}_theta{_pi_name(theta0)}", b.replace(phi0=phi0, theta0=theta0),
                            {"group": "grid", "orientation": "grid"}))
    return runs


#: The position study's objects: name -> (lam, phi0, theta0).
POSITION_OBJECTS = {
    "sphere": (2, 0.0, 0.0),
    "flat06": (6, 0.0, 0.0),
    "flat10": (10, 0.0, 0.0),
    "diagonal_x": (10, PI / 4, 0.0),  # its horizontal edge along the radial (x) direction
    "diagonal_y": (10, 0.0, PI / 4),  # its horizontal edge across it
    "rotated": (10, PI / 4, ROTATED_THETA0),
}
RADIAL_FRACTIONS = (0.125, 0.25, 0.375, 0.5)


def position_runs(base: Config) -> List[Run]:
    """r_xy / r_c = 0.125, 0.25, 0.375, 0.5 (along x) for the sphere, flat lam = 6 and 10, the two
    diagonal cubes and the rotated cube: 24 runs."""
    runs = []
    for name, (lam, phi0, theta0) in POSITION_OBJECTS.items():
        for frac in RADIAL_FRACTIONS:
            cfg = base.replace(lam=lam, phi0=phi0, theta0=theta0, psi0=0.0, x0=frac * base.r_c, y0=0.0)
            runs.append(Run(f"{name}_r{frac:.3f}", cfg, {"object": name, "r_fraction": frac}))
    return runs


def random_runs(base: Config, n: int = 100, seed: int = 0) -> List[Run]:
    """n lam = 10 cubes (the base's lam) dropped centrally in orientations uniform on SO(3)."""
    runs = []
    for k, R in enumerate(uniform_rotations(n, seed)):
        phi0, theta0, psi0 = euler_angles(R)
        runs.append(Run(f"random_{k:04d}", base.replace(phi0=phi0, theta0=theta0, psi0=psi0, x0=0.0, y0=0.0),
                        {"sample": k, "sample_seed": seed}))
    return runs


#: The tube study: the objects (lam, phi0, theta0), the tube radii and the bubble lengths.
TUBE_OBJECTS = {"sphere": (2, 0.0, 0.0), "flat10": (10, 0.0, 0.0)}
TUBE_RADII = (3.0, 4.0, 5.0, 6.0)
TUBE_BUBBLES = (5.0, 8.0)


def tube(base: Config, r_c: float, bubble_length: float, films: int = 1) -> Config:
    """``base`` in a tube of radius ``r_c`` holding ``films`` films spaced by ``bubble_length``,
    started above the top film (:func:`~sqfilm.core.foam.default_start`).

    Parameters
    ----------
    base : Config
        What the tube does not change.
    r_c : float
        The tube's radius [r_s].
    bubble_length : float
        The length of each bubble [r_s].
    films : int, optional
        How many films.

    Returns
    -------
    Config
        The config in that tube.
    """
    h = (films + 1) * bubble_length
    # The fall is as long as the tube: the base's step budget is for its own height, so a taller
    # tube gets proportionally more steps (six films of bubbles of 5 take 3.5 times the paper's).
    max_steps = max(base.max_steps, int(math.ceil(base.max_steps * h / base.h)))
    return base.replace(r_c=r_c, films=films, bubble_length=bubble_length, h=h, max_steps=max_steps,
                        z0=round(default_start(films, h, base.object_reach), 6))


def tube_runs(base: Config) -> List[Run]:
    """The sphere and the flat lam = 10 cube, centred, in tubes of r_c = 3, 4, 5, 6 and one film
    between bubbles of length 5 (the paper's) and 8: does the size of the bubbles change the
    forces? 16 runs."""
    runs = []
    for name, (lam, phi0, theta0) in TUBE_OBJECTS.items():
        for r_c in TUBE_RADII:
            for length in TUBE_BUBBLES:
                cfg = tube(base.replace(lam=lam, phi0=phi0, theta0=theta0, psi0=0.0, x0=0.0, y0=0.0), r_c, length)
                runs.append(Run(f"{name}_rc{r_c:g}_L{length:g}", cfg,
                                {"object": name, "r_c": r_c, "bubble_length": length}))
    return runs


#: The foam study: films and bubble lengths of its three parts.
FOAM_FILMS = 6
FOAM_RANDOM_FILMS = 4
FOAM_BUBBLE = 5.0
#: The short bubbles, about 2.5 r_s: the object reaches the next film before it leaves the last.
FOAM_SHORT_BUBBLE = 2.5
FOAM_SHORT_FILMS = 4
FOAM_OBJECTS = {"sphere": (2, 0.0, 0.0), "flat06": (6, 0.0, 0.0), "flat10": (10, 0.0, 0.0)}
FOAM_FRACTIONS = (0.125, 0.25)


def foam_runs(base: Config, n: int = 100, seed: int = 0) -> List[Run]:
    """Beyond the paper, falls through a bamboo foam of films spaced by bubbles:

    * ``offcentre``: the sphere and the flat lam = 6 and 10 cubes from r_xy/r_c = 0.125 and 0.25
      through 6 films (bubbles of length 5): where after each film, and where it meets the wall;
    * ``random``: ``n`` lam = 10 cubes in orientations uniform on SO(3), centred, through 4 films:
      the orientation after each film;
    * ``short``: the sphere and the flat lam = 10 cube, centred, through 4 films spaced by 2.5 r_s,
      where two films hold the object at once.
    """
    runs = []
    centred = base.replace(x0=0.0, y0=0.0, psi0=0.0)
    for name, (lam, phi0, theta0) in FOAM_OBJECTS.items():
        for frac in FOAM_FRACTIONS:
            cfg = tube(centred.replace(lam=lam, phi0=phi0, theta0=theta0), base.r_c, FOAM_BUBBLE, FOAM_FILMS)
            runs.append(Run(f"offcentre_{name}_r{frac:.3f}", cfg.replace(x0=frac * base.r_c),
                            {"group": "offcentre", "object": name, "r_fraction": frac}))
    for k, R in enumerate(uniform_rotations(n, seed)):
        phi0, theta0, psi0 = euler_angles(R)
        cfg = tube(base.replace(lam=10, x0=0.0, y0=0.0), base.r_c, FOAM_BUBBLE, FOAM_RANDOM_FILMS)
        runs.append(Run(f"random_{k:04d}", cfg.replace(phi0=phi0, theta0=theta0, psi0=psi0),
                        {"group": "random", "sample": k, "sample_seed": seed}))
    for name in ("sphere", "flat10"):
        lam, phi0, theta0 = FOAM_OBJECTS[name]
        cfg = tube(centred.replace(lam=lam, phi0=phi0, theta0=theta0), base.r_c, FOAM_SHORT_BUBBLE, FOAM_SHORT_FILMS)
        runs.append(Run(f"short_{name}", cfg, {"group": "short", "object": name}))
    return runs


#: The aspect study's ratios c/a of the spheroid's polar to equatorial semi-axis (0.25 to 4, evenly
#: in log), its poses (name -> theta0, the tilt of the axis N3 about y) and the radius of the sphere
#: of equal volume [r_s]: 0.75 keeps the longest spheroid (c = 4^(2/3) 0.75 = 1.89) inside the
#: default tube when it starts upright above the film.
ASPECT_RATIOS = (0.25, 0.35, 0.5, 0.71, 1.0, 1.41, 2.0, 2.83, 4.0)
ASPECT_POSES = {"vertical": 0.0, "horizontal": PI / 2, "tilted": PI / 6}
ASPECT_RADIUS = 0.75


def aspect_runs(base: Config) -> List[Run]:
    """Spheroids (lam_h = lam_v = 2) of one volume, that of a sphere of radius ASPECT_RADIUS r_s,
    with c/a in ASPECT_RATIOS, centred, the axis vertical, horizontal (along x) and tilted by pi/6
    (which way it ends up); 27 runs. The Bond number is base.bond / ASPECT_RADIUS^2: the sphere of
    equal volume has the base's Bond number in its own radius (the paper's sphere, scaled)."""
    runs = []
    bond = base.bond / ASPECT_RADIUS**2
    for k in ASPECT_RATIOS:
        a = ASPECT_RADIUS * k ** (-1.0 / 3.0)
        axes = (round(a, 9), round(a, 9), round(k * a, 9))
        for pose, theta0 in ASPECT_POSES.items():
            cfg = base.replace(lam=2, axes=axes, lam_h=2.0, lam_v=2.0, bond=bond, phi0=0.0, theta0=theta0, psi0=0.0,
                               x0=0.0, y0=0.0)
            runs.append(Run(f"aspect{k:.2f}_{pose}", cfg, {"aspect": k, "pose": pose}))
    return runs


#: The wetting study's contact angles (degrees) and objects (name -> lam, flat and centred).
WETTING_ANGLES_DEG = (30, 45, 60, 75, 90, 105, 120, 135, 150)
WETTING_OBJECTS = {"sphere": 2, "flat10": 10}


def wetting_runs(base: Config) -> List[Run]:
    """The paper's sphere and flat lam = 10 cube (whatever shape the base has), centred, at contact
    angles 30 to 150 degrees: 18 runs. The consistency correction (right angles only) is kept at 90 degrees alone."""
    runs = []
    for name, lam in WETTING_OBJECTS.items():
        for deg in WETTING_ANGLES_DEG:
            cfg = base.replace(lam=lam, axes=None, lam_h=None, lam_v=None, phi0=0.0, theta0=0.0, psi0=0.0, x0=0.0,
                               y0=0.0, contact_angle=math.pi / 2 if deg == 90 else math.radians(deg),
                               correction=base.correction and deg == 90)
            runs.append(Run(f"{name}_theta{deg:03d}", cfg, {"object": name, "contact_angle_deg": deg}))
    return runs


def runs_of(kind: str, base: Config, n: int = 100, seed: int = 0) -> List[Run]:
    """The runs of study ``kind`` (one of :data:`KINDS`) on top of ``base``; each starts at the
    base's z0 (the tube and foam studies: above their top film) or, if its object would reach into
    the film there, just above the film.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`: ``"shape"``, ``"orientation"``, ``"position"``, ``"random"``,
        ``"tube"``, ``"foam"``, ``"aspect"`` or ``"wetting"``.
    base : Config
        What the study does not vary (mesh, epsilon, z0, ...).
    n : int, optional
        Number of random orientations (``random`` and ``foam`` only).
    seed : int, optional
        Seed of the random orientations.

    Returns
    -------
    list of Run
        The study's runs, in order.
    """
    if kind in ("random", "foam") and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ValueError(f"n must be an integer >= 1 (the number of random orientations), got {n!r}")
    if kind == "shape":
        runs = shape_runs(base)
    elif kind == "orientation":
        runs = orientation_runs(base)
    elif kind == "position":
        runs = position_runs(base)
    elif kind == "random":
        runs = random_runs(base, n, seed)
    elif kind == "tube":
        runs = tube_runs(base)
    elif kind == "foam":
        runs = foam_runs(base, n, seed)
    elif kind == "aspect":
        runs = aspect_runs(base)
    elif kind == "wetting":
        runs = wetting_runs(base)
    else:
        raise ValueError(f"the study must be one of {', '.join(KINDS)}, got {kind!r}")
    return [Run(r.name, start_above_film(r.cfg), r.labels) for r in runs]


def select(runs: Sequence[Run], patterns: Optional[Sequence[str]]) -> List[Run]:
    """The runs whose names match one of the glob ``patterns`` (all runs if None); an error if a
    pattern matches nothing (a typo would otherwise silently run nothing).

    Parameters
    ----------
    runs : sequence of Run
        The runs to choose from.
    patterns : sequence of str or None
        Glob patterns of run names (``'lam1*'``).

    Returns
    -------
    list of Run
        The matching runs, in their order.
    """
    if not patterns:
        return list(runs)
    chosen = []
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(r.name, pattern) for r in runs):
            names = ", ".join(r.name for r in runs[:6]) + (", ..." if len(runs) > 6 else "")
            raise ValueError(f"--select pattern {pattern!r} matches no run of this study (runs: {names})")
    for r in runs:
        if any(fnmatch.fnmatchcase(r.name, p) for p in patterns):
            chosen.append(r)
    return chosen
