"""``sqfilm export``: a snapshot of a real probe written as VTU / PLY / OBJ and read back with meshio
to the exact vertices and faces; the default step and file name; bad input is one line, exit 2."""

import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

meshio = pytest.importorskip("meshio")

import sqfilm
from sqfilm.io.export import FORMATS, export_snapshot
from sqfilm.io.h5io import TrajectoryWriter, load
from sqfilm.engine.probe import descent_poses, probe

SNAPSHOT_EVERY = 2  # 5 poses -> snapshots at steps 0, 2, 4: a missing step (3) lies between two


def run_sqfilm(args, cwd):
    return subprocess.run([sys.executable, "-m", "sqfilm", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """A real probe of the lam = 2 sphere, z = 6.1 -> 5.9 in steps of 0.05 (free film at step 0, attached
    from step 2 on), snapshots every 2 poses. (The path must start with the object clear of the film:
    a probe starting at z = 5.0, through the film, is refused.)"""
    cfg = sqfilm.Config(lam=2, edge=0.16)
    path = tmp_path_factory.mktemp("export") / "run.h5"
    traj = probe(cfg, descent_poses(cfg, 6.1, 5.9, 0.05), out=path, snapshot_every=SNAPSHOT_EVERY)
    assert traj.status.text == "completed" and len(traj.rows) == 5
    snapshots = load(path)["snapshots"]
    assert sorted(snapshots) == [0, 2, 4]
    return path, snapshots


@pytest.fixture
def local_run(run_file, tmp_path):
    """The run file copied into this test's directory (for outputs written next to it)."""
    path, snapshots = run_file
    shutil.copy(path, tmp_path / "run.h5")
    return tmp_path / "run.h5", snapshots


def assert_mesh_is(path, vertices, faces, fmt):
    """The mesh file holds exactly `vertices` and `faces` (bit for bit: VTU and binary PLY store
    float64, and OBJ is text of numpy's shortest repr, which reads back to the same float64), one
    block of triangles, and point data z and tag only in VTU (PLY/OBJ are plain geometry): the tags
    are a wall ring (1) at r_c = 4, interior vertices (0) and, once attached, object vertices (2)."""
    mesh = meshio.read(path)
    assert mesh.points.dtype == np.float64
    np.testing.assert_array_equal(mesh.points, vertices)
    assert [block.type for block in mesh.cells] == ["triangle"]
    np.testing.assert_array_equal(mesh.cells[0].data, faces)
    if fmt == "vtu":
        assert set(mesh.point_data) == {"z", "tag"}
        np.testing.assert_array_equal(mesh.point_data["z"], vertices[:, 2])
        tags = mesh.point_data["tag"]
        assert set(np.unique(tags)) <= {0, 1, 2} and (tags == 1).any() and (tags == 0).any()
        np.testing.assert_allclose(np.hypot(*vertices[tags == 1, :2].T), 4.0, rtol=1e-12)
    else:
        assert dict(mesh.point_data) == {}


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_format_holds_the_snapshot_exactly(run_file, tmp_path, fmt):
    """`sqfilm export RUN --step 2 --out film.<fmt>` exits 0, prints the path, and the file read back
    with meshio has exactly (tolerance 0, see assert_mesh_is) the vertices and faces of snapshots/2."""
    path, snapshots = run_file
    proc = run_sqfilm(["export", str(path), "--step", "2", "--out", f"film.{fmt}"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert proc.stdout.strip() == f"film.{fmt}"
    assert_mesh_is(tmp_path / f"film.{fmt}", *snapshots[2], fmt)


def test_default_is_the_last_snapshot_as_vtu_next_to_the_run(local_run):
    """Without --step/--out/--format: the last snapshot (step 4, not 2), written as run_step4.vtu
    next to run.h5."""
    path, snapshots = local_run
    proc = run_sqfilm(["export", "run.h5"], path.parent)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "run_step4.vtu"
    # so the check below tells them apart (different meshes, or the same one moved)
    a, b = snapshots[4][0], snapshots[2][0]
    assert len(a) != len(b) or np.abs(np.asarray(a) - np.asarray(b)).max() > 1e-6
    assert_mesh_is(path.parent / "run_step4.vtu", *snapshots[4], "vtu")


def test_format_option_without_out_names_the_file_by_format(local_run):
    """--format ply without --out writes run_step<N>.ply; --format with a matching --out also works."""
    path, snapshots = local_run
    proc = run_sqfilm(["export", "run.h5", "--step", "0", "--format", "ply"], path.parent)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "run_step0.ply"
    assert_mesh_is(path.parent / "run_step0.ply", *snapshots[0], "ply")
    proc = run_sqfilm(["export", "run.h5", "--format", "obj", "--out", "film.OBJ"], path.parent)
    assert proc.returncode == 0, proc.stderr
    assert_mesh_is(path.parent / "film.OBJ", *snapshots[4], "obj")


def test_python_api_returns_the_written_path(run_file, tmp_path):
    """export_snapshot(path, step, out) returns the Path it wrote; step=None is the last snapshot."""
    path, snapshots = run_file
    out = export_snapshot(path, out=tmp_path / "film.vtu")
    assert out == tmp_path / "film.vtu"
    assert_mesh_is(out, *snapshots[4], "vtu")
    assert export_snapshot(str(path), step=0, out=str(tmp_path / "f.obj")) == tmp_path / "f.obj"


# ---------------------------------------------------------------------- bad input
def _non_trajectory_h5(directory):
    with h5py.File(directory / "other.h5", "w") as f:
        f["data"] = np.arange(3)
    return "other.h5"


def _not_hdf5(directory):
    (directory / "notes.h5").write_text("not an HDF5 file\n")
    return "notes.h5"


def _without_snapshots(directory):
    with TrajectoryWriter(directory / "bare.h5", sqfilm.Config(lam=2)) as writer:
        writer.close("completed")
    return "bare.h5"


BAD_EXPORTS = {
    # name: (args after the run file, expected text in the error line)
    "step between snapshots": (["--step", "3"], "no snapshot of step 3 in run.h5 (snapshots at steps 0, 2, 4;"),
    "step after the last": (["--step", "7"], "no snapshot of step 7"),
    "step not an integer": (["--step", "last"], "--step"),
    "unknown --format": (["--format", "stl"], "--format"),
    "unknown suffix": (["--out", "film.stl"], ".vtu, .ply or .obj"),
    "no suffix": (["--out", "film"], ".vtu, .ply or .obj"),
    "suffix against --format": (["--out", "film.ply", "--format", "vtu"], "film.ply"),
    "missing directory": (["--out", "nowhere/film.vtu"], "does not exist"),
}


@pytest.mark.parametrize("args, expected", BAD_EXPORTS.values(), ids=BAD_EXPORTS.keys())
def test_bad_options_are_one_line_exit_2(local_run, args, expected, assert_one_line_error):
    """A step without a snapshot (the message lists the steps that have one), an unknown format or
    suffix, or an unwritable --out: exit 2, one line, and no file is written."""
    path, _ = local_run
    before = sorted(p.name for p in path.parent.iterdir())
    proc = run_sqfilm(["export", "run.h5", *args], path.parent)
    assert_one_line_error(proc, expected)
    assert proc.stdout == ""
    assert sorted(p.name for p in path.parent.iterdir()) == before


BAD_FILES = {
    "missing file": (lambda d: "nothing.h5", "nothing.h5: no such file"),
    "a directory": (lambda d: (d / "adir").mkdir() or "adir", "is a directory"),
    "not HDF5": (_not_hdf5, "notes.h5 is not an sqfilm trajectory file"),
    "HDF5, not a trajectory": (_non_trajectory_h5, "other.h5 is not an sqfilm trajectory file"),
    "trajectory without snapshots": (_without_snapshots, "bare.h5 has no snapshots"),
}


@pytest.mark.parametrize("make, expected", BAD_FILES.values(), ids=BAD_FILES.keys())
def test_bad_run_files_are_one_line_exit_2(tmp_path, make, expected, assert_one_line_error):
    """A missing file, a directory, a file that is not HDF5, an HDF5 file that is not an sqfilm
    trajectory, and a trajectory without snapshots: exit 2, one line naming the file, no output."""
    name = make(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = run_sqfilm(["export", name], tmp_path)
    assert_one_line_error(proc, expected)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_python_api_errors_are_value_errors(run_file, tmp_path):
    """The library raises one-line ValueErrors (the CLI's exit 2) for a bad format, a missing step and
    a step that is not an integer, before writing anything."""
    path, _ = run_file
    with pytest.raises(ValueError, match=r"^format 'stl' is not supported \(use vtu, ply or obj\)$"):
        export_snapshot(path, fmt="stl")
    with pytest.raises(ValueError, match=r"^no snapshot of step 1 in .*run\.h5 \(snapshots at steps 0, 2, 4;"):
        export_snapshot(path, step=1, out=tmp_path / "f.vtu")
    with pytest.raises(ValueError, match="step must be an integer"):
        export_snapshot(path, step=2.0, out=tmp_path / "f.vtu")
    assert list(tmp_path.iterdir()) == []
