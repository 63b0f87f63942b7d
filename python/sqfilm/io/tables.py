"""Run-file data as pandas tables: one column per scalar, vectors and matrices split by component."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .schema import FIELDS

__all__ = ["trajectory_frame", "column_names"]

#: How the components of a (3,) field are named: by world axis, or (alpha) by body axis.
_COMPONENTS = {"alpha": ("1", "2", "3")}
_AXES = ("x", "y", "z")


def column_names(name: str) -> list:
    """The table columns of the run-file field ``name``.

    Parameters
    ----------
    name : str
        A trajectory field (:data:`sqfilm.io.schema.FIELDS`).

    Returns
    -------
    list of str
        ``[name]`` for a scalar; ``name_x, name_y, name_z`` for a world vector, ``alpha_1 ..
        alpha_3`` for the angles of the body axes; ``R_11 .. R_33`` (row, column; 1-based) for R.
    """
    shape = FIELDS[name].shape
    if shape == ():
        return [name]
    if shape == (3,):
        return [f"{name}_{c}" for c in _COMPONENTS.get(name, _AXES)]
    if shape == (3, 3):
        return [f"{name}_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]
    raise ValueError(f"no table columns for the field {name!r} of shape {shape}")


def trajectory_frame(columns: Mapping[str, np.ndarray]):
    """A trajectory (``field -> array``, as :func:`sqfilm.load` returns it) as a DataFrame.

    Parameters
    ----------
    columns : mapping of str to ndarray
        One array per run-file field, rows first.

    Returns
    -------
    pandas.DataFrame
        One row per step, indexed by ``step``; the columns of :func:`column_names`, in field order.
    """
    import pandas as pd

    n = len(columns["step"])
    data = {}
    for name in FIELDS:
        if name == "step":
            continue
        values = np.asarray(columns[name]).reshape(n, -1)
        for k, column in enumerate(column_names(name)):
            data[column] = values[:, k]
    return pd.DataFrame(data, index=pd.Index(np.asarray(columns["step"], dtype=np.int64), name="step"))
