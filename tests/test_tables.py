"""One shape for the same data: the Trajectory a fall returns gives the same columns as the file it
wrote (``Trajectory.columns()`` equals ``load(path)["trajectory"]``), the same rows read back
(``Trajectory.from_file``), and a pandas table of a trajectory (a sweep's: test_sweep.py)."""

import numpy as np
import pytest

pd = pytest.importorskip("pandas")

import sqfilm
from sqfilm.engine.fall import simulate
from sqfilm.io.h5io import load
from sqfilm.io.recorder import Trajectory
from sqfilm.io.schema import FIELDS, fields_for
from sqfilm.io.tables import column_names


@pytest.fixture(scope="module")
def fall(tmp_path_factory):
    """A real fall (the sphere, coarse, epsilon 0.01: 83 steps) returned by simulate and written to a file."""
    path = tmp_path_factory.mktemp("tables") / "fall.h5"
    traj = simulate(sqfilm.Config(lam=2, edge=0.25, epsilon=0.01), out=path, progress=False)
    assert traj.status.text == "detached"
    return traj, path


def test_columns_of_the_returned_trajectory_are_the_files(fall):
    """simulate's Trajectory.columns() is load(path)["trajectory"]: the same fields, dtypes, shapes
    and values, bit for bit (the file stores the float64 values the run computed)."""
    traj, path = fall
    mine, stored = traj.columns(), load(path)["trajectory"]
    fields = fields_for(1)  # the run's fields and the per-film fields of its one film
    assert list(mine) == list(stored) == list(fields)
    for name in fields:
        assert mine[name].dtype == stored[name].dtype, name
        assert mine[name].shape == stored[name].shape == (len(traj.rows),) + fields[name].shape, name
        np.testing.assert_array_equal(mine[name], stored[name], err_msg=name)


def test_from_file_gives_back_the_trajectory(fall):
    """Trajectory.from_file(path) has the run's status, events and rows (every field equal)."""
    traj, path = fall
    back = Trajectory.from_file(path)
    assert back.status == traj.status and back.events == traj.events
    assert len(back.rows) == len(traj.rows)
    for name in fields_for(1):
        np.testing.assert_array_equal(back.columns()[name], traj.columns()[name])


def test_to_pandas_has_one_row_per_step_and_every_component(fall):
    """Trajectory.to_pandas(): index step 0..n-1; each vector split into its components (centre_z is
    z0, Fn_z the network drag), R into R_ij with column j the body axis N_j (R_33 = 1 for the
    sphere's identity), alpha by body axis; dtypes kept (attached bool, n_vertices int64)."""
    traj, path = fall
    df = traj.to_pandas()
    columns = traj.columns()
    n = len(traj.rows)
    assert df.index.name == "step" and list(df.index) == list(range(n))
    assert list(df.columns) == [c for name in FIELDS if name != "step" for c in column_names(name)]
    np.testing.assert_array_equal(df["centre_z"], columns["centre"][:, 2])
    np.testing.assert_array_equal(df["Fn_z"], columns["Fn"][:, 2])
    np.testing.assert_array_equal(df["R_23"], columns["R"][:, 1, 2])  # row 2, column 3 (1-based)
    np.testing.assert_array_equal(df["alpha_3"], columns["alpha"][:, 2])
    assert (df["R_33"] == 1.0).all()
    assert df["attached"].dtype == bool and df["n_vertices"].dtype == np.int64
    assert df.loc[traj.events[0][1], "attached"]
    pd.testing.assert_frame_equal(df, Trajectory.from_file(path).to_pandas())
