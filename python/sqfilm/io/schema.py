"""What is in a run file: every dataset's type, shape, units and meaning, and the conventions.

One table of the run-file layout, read by everything that writes or explains a run file: the
writer (:mod:`sqfilm.io.h5io`) puts each entry's ``units`` and ``description`` on its dataset
and the conventions on the file's root, ``sqfilm info`` lists them, and the table in
docs/model.md ("Run files") is checked against it by the tests.

Units follow docs/model.md ("Units"): lengths in units of the object size ``r_s``, forces in
``gamma r_s``, torques in ``gamma r_s^2``, pressures in ``gamma/r_s``; ``1`` marks a
dimensionless number (a count, an index, a code, a flag) and ``n/a`` text.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np

__all__ = ["Field", "FIELDS", "FILM_FIELDS", "EVENT_FIELDS", "MESH_FIELDS", "CHECKPOINT_FIELDS", "CONVENTIONS", "UNITS",
           "TAGS", "dataset_table", "fields_for", "TRAJECTORY_NOTE", "VALID_ROWS"]

LENGTH, AREA, VOLUME = "r_s", "r_s^2", "r_s^3"
FORCE, TORQUE, PRESSURE = "gamma r_s", "gamma r_s^2", "gamma/r_s"
ANGLE, SECONDS, ONE, TEXT = "rad", "s", "1", "n/a"


@dataclass(frozen=True)
class Field:
    """One dataset of a run file.

    Parameters
    ----------
    dtype : numpy type
        The element type on disk (``str`` for variable-length text).
    shape : tuple of int
        The shape of one row (``()`` for a scalar per row, ``(3,)`` for a vector).
    units : str
        The units of the values (docs/model.md, "Units"); ``1`` for dimensionless numbers,
        ``n/a`` for text.
    description : str
        What the values are, in one line.
    """

    dtype: type
    shape: Tuple[int, ...]
    units: str
    description: str

    @property
    def fill(self):
        """The value of rows not yet written: NaN for reals, -1 for integers, False for flags
        (so that a reader who ignores ``valid_rows`` cannot take them for data)."""
        if self.dtype is np.bool_:
            return False
        if self.dtype is np.int64 or self.dtype is np.int8:
            return -1
        return np.nan


#: The trajectory fields, one row per step, in file order (``trajectory/<name>``).
FIELDS: Dict[str, Field] = {
    "step": Field(np.int64, (), ONE, "step number, from 0 (row i is step i)"),
    "centre": Field(np.float64, (3,), LENGTH, "centre c = (x, y, z) of the object; z is the height z0"),
    "R": Field(np.float64, (3, 3), ONE, "orientation of the object: column k, R[:, k], is its body axis N_k "
               "in world coordinates"),
    "alpha": Field(np.float64, (3,), ANGLE, "angles alpha_k = arccos(R[2, k]) between the body axes N_k and "
                   "the z axis"),
    "Fn": Field(np.float64, (3,), FORCE, "network force of the films on the object, 2 gamma times the integral "
                "of sin(theta) n - cos(theta) mu ds along the contact lines (their chords projected onto the "
                "object; theta the contact angle, n ds at 90 degrees)"),
    "Fp": Field(np.float64, (3,), FORCE, "pressure force on the object, -dp times the integral of n dA over "
                "its part in the lower bubble (summed over the films)"),
    "taun": Field(np.float64, (3,), TORQUE, "network torque of the films on the object about its centre"),
    "taup": Field(np.float64, (3,), TORQUE, "pressure torque on the object about its centre (summed over the films)"),
    "area": Field(np.float64, (), AREA, "film area A, all films (the films' energy is 2 gamma A); at a contact angle "
                 "theta other than pi/2, the energy over 2 gamma: A minus cos(theta) times the area of the object "
                 "below the contact lines"),
    "dp": Field(np.float64, (), PRESSURE, "pressure jump dp = p_lower - p_upper across the current film (the lowest "
               "attached, else the next below the object, else the lowest)"),
    "volume_lower": Field(np.float64, (), VOLUME, "gas volume of the bubble below the current film (held at V_t)"),
    "contact_length": Field(np.float64, (), LENGTH, "length of the contact lines on the object (0 while the "
                            "films are free)"),
    "seconds": Field(np.float64, (), SECONDS, "wall time of the step's equilibrium"),
    "attached": Field(np.bool_, (), ONE, "whether a film is attached to the object"),
    "n_vertices": Field(np.int64, (), ONE, "vertices of the film meshes, all films"),
    "solver_iterations": Field(np.int64, (), ONE, "solver iterations of the step's equilibrium"),
    "Fc": Field(np.float64, (3,), FORCE, "force of the tube (wall and base) on the object during the step after "
                "this one: frictionless unilateral contact, 0 where it does not touch"),
    "tauc": Field(np.float64, (3,), TORQUE, "torque of the tube on the object about its centre during the step "
                  "after this one"),
    "wall_reaction": Field(np.float64, (), FORCE, "normal reaction of the tube wall (>= 0; 0 out of contact)"),
    "base_reaction": Field(np.float64, (), FORCE, "normal reaction of the tube base (>= 0; 0 out of contact)"),
}

#: The per-film trajectory fields: one entry per film of the tube, top film first; the shape is
#: that of one film's entry (a row holds ``(films,) + shape``).
FILM_FIELDS: Dict[str, Field] = {
    "film_state": Field(np.int8, (), ONE, "state of each film, top first: 0 above the object, 1 attached to it, "
                        "2 below it (the object has passed)"),
    "film_height": Field(np.float64, (), LENGTH, "mean height of each film where it meets the tube wall (NaN in "
                         "files written before foams)"),
    "film_area": Field(np.float64, (), AREA, "area of each film"),
    "film_dp": Field(np.float64, (), PRESSURE, "pressure jump across each film, gas below minus gas above"),
    "film_volume": Field(np.float64, (), VOLUME, "gas volume below each film, down to the next film or the base"),
    "film_contact_length": Field(np.float64, (), LENGTH, "length of each film's contact line on the object (0 "
                                 "while it is free)"),
    "film_Fn": Field(np.float64, (3,), FORCE, "network force of each film on the object"),
    "film_Fp": Field(np.float64, (3,), FORCE, "pressure force of each film's bubbles on the object"),
}

#: The events (``events/<name>``), one row per attach or detach of a film and per contact of the
#: object with the tube's wall or base (wall_contact, wall_release, base_contact, base_release).
EVENT_FIELDS: Dict[str, Field] = {
    "kind": Field(str, (), TEXT, "what happened: attach (a film meets the object), detach (it leaves it), "
                  "wall_contact, wall_release, base_contact, base_release"),
    "step": Field(np.int64, (), ONE, "the step at which it happened"),
    "film": Field(np.int64, (), ONE, "the film it happened to, top first (-1 for the tube's wall and base)"),
}

#: A film mesh (``snapshots/<step>/<name>`` and ``checkpoint/slot0|1/<name>``; in a tube of
#: several films ``checkpoint/slot0|1/film<j>/<name>``, one per film, and a snapshot holds all the
#: films as one mesh), one row per vertex or triangle.
MESH_FIELDS: Dict[str, Field] = {
    "vertices": Field(np.float64, (3,), LENGTH, "film vertex positions (x, y, z)"),
    "faces": Field(np.int64, (3,), ONE, "film triangles as 0-based vertex indices, counter-clockwise seen from "
                   "the upper bubble"),
    "tags": Field(np.int8, (), ONE, "vertex tags: 0 interior, 1 on the tube wall, 2 on the object"),
}

#: What a checkpoint slot holds besides the mesh: the contact loop of the film's cone-volume
#: reference and the warm predictor's path term and linearisation (the warm solver carries them
#: from step to step; a film restored with them repeats the run's next steps).
CHECKPOINT_FIELDS: Dict[str, Field] = {
    "cone_loop": Field(np.float64, (3,), LENGTH, "contact loop of the film's cone-volume reference in the object's "
                       "body frame (its first n_cone_loop rows; none for a free film)"),
    "path_correction": Field(np.float64, (3,), LENGTH, "what the solver added to the last step's first-order "
                             "prediction of the film, per vertex: the next prediction's second-order term (its first "
                             "n_path rows; none after a step that had none)"),
    "linearisation_points": Field(np.float64, (3,), LENGTH, "the film's vertices where the solver's last "
                                  "factorisation of its Hessian was made, the next prediction's Hessian (its first "
                                  "n_linearisation rows; none after a step that had none)"),
}

#: The vertex tag codes.
TAGS = {0: "interior", 1: "wall", 2: "object"}

#: The units of each kind of quantity (root attributes ``units_<kind>``).
UNITS = {
    "length": LENGTH,
    "area": AREA,
    "volume": VOLUME,
    "force": FORCE,
    "torque": TORQUE,
    "pressure": PRESSURE,
    "angle": ANGLE,
    "wall_time": SECONDS,
}

#: The conventions, one line each (root attributes ``convention_<name>``).
CONVENTIONS = {
    "units": "lengths in units of the object size r_s, forces in gamma r_s, torques in gamma r_s^2, pressures in "
             "gamma/r_s (the film's tension is 2 gamma); see units_* and each dataset's units",
    "orientation": "R = R_z(psi) R_y(theta) R_x(phi), right-handed rotations about the world axes; the columns "
                   "of R are the body axes N_1, N_2, N_3 in world coordinates",
    "forces": "forces and torques are those the film and the bubbles exert on the object; positive z is up, so "
              "a positive z component pulls the object up; torques are about the object's centre",
    "pressure": "dp = p_lower - p_upper, positive when the lower bubble is at the higher pressure",
    "tags": "vertex tags: 0 interior, 1 on the tube wall, 2 on the object",
    "contact_angle": "the film meets the object at the config's contact_angle, measured through the lower bubble; "
                     "a config without it (older files) is at pi/2, the film at a right angle",
    "tube": "a cylinder of radius r_c about the z axis from z = 0 to z = h; the lower bubble is below the film",
}

#: The attribute of every trajectory dataset that counts its complete rows.
VALID_ROWS = "valid_rows"

#: The trajectory group's description (its attribute ``description``).
TRAJECTORY_NOTE = ("one row per step; rows 0 .. n_rows - 1 are complete (each dataset's valid_rows); while the "
                   "file is written, or after a kill, rows past them are unwritten: NaN, -1 or False")


def fields_for(films: int) -> Dict[str, Field]:
    """Every trajectory field of a run of a tube of ``films`` films, in file order.

    Parameters
    ----------
    films : int
        The films of the tube.

    Returns
    -------
    dict of str to Field
        :data:`FIELDS`, then :data:`FILM_FIELDS` with one entry per film (shape ``(films,) + shape``).
    """
    out = dict(FIELDS)
    out.update({name: Field(f.dtype, (int(films),) + f.shape, f.units, f.description)
                for name, f in FILM_FIELDS.items()})
    return out


def dataset_table() -> Dict[str, Field]:
    """Every dataset of a run file by its path pattern, in file order.

    Returns
    -------
    dict of str to Field
        ``trajectory/<name>``, ``events/<name>``, ``snapshots/<step>/<name>`` and
        ``checkpoint/slot<k>/<name>`` (``<step>`` and ``<k>`` stand for the numbers; a tube of
        several films has ``checkpoint/slot<k>/film<j>/<name>``, the same for each film ``j``).
        A per-film field's shape starts with ``"films"``, the number of films.
    """
    table: Dict[str, Field] = {}
    table.update({f"trajectory/{name}": f for name, f in FIELDS.items()})
    table.update({f"trajectory/{name}": Field(f.dtype, ("films",) + f.shape, f.units, f.description)
                  for name, f in FILM_FIELDS.items()})
    table.update({f"events/{name}": f for name, f in EVENT_FIELDS.items()})
    table.update({f"snapshots/<step>/{name}": f for name, f in MESH_FIELDS.items()})
    table.update({f"checkpoint/slot<k>/{name}": f for name, f in MESH_FIELDS.items()})
    table.update({f"checkpoint/slot<k>/{name}": f for name, f in CHECKPOINT_FIELDS.items()})
    return table
