"""``sqfilm export RUN.h5 --all --out DIR``: every snapshot of a real run, the film with its tags and
the object at its pose, as VTU files that meshio reads back and a .pvd collection whose times are
the steps; the object's surface mesh itself (sqfilm.core.surface)."""

import subprocess
import sys
from xml.etree import ElementTree

import numpy as np
import pytest

meshio = pytest.importorskip("meshio")

import sqfilm
from sqfilm.core.surface import object_surface
from sqfilm.io.export import read_film
from sqfilm.io.h5io import load


@pytest.fixture(scope="module")
def series(small_fall, tmp_path_factory):
    directory = tmp_path_factory.mktemp("series")
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "export", str(small_fall), "--all", "--out",
                           str(directory / "paraview")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    pvd = directory / "paraview" / "fall.pvd"
    assert proc.stdout.strip() == str(pvd)
    return pvd


def test_the_collection_lists_film_and_object_at_every_snapshot_step(series, small_fall):
    """The .pvd holds two datasets (part 0 film, part 1 object) per snapshot, time = the step, in
    step order, and every file it names exists next to it."""
    root = ElementTree.parse(series).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    entries = [(int(d.get("timestep")), int(d.get("part")), d.get("name"), d.get("file"))
               for d in root.iter("DataSet")]
    steps = sorted(load(small_fall)["snapshots"])
    assert steps == list(range(0, 161, 20))
    assert [(t, p, n) for t, p, n, _ in entries] == [(s, p, n) for s in steps for p, n in ((0, "film"), (1, "object"))]
    for *_, name in entries:
        assert (series.parent / name).is_file(), name


def test_every_film_file_reads_back_with_its_tags_and_the_steps_values(series, small_fall):
    """Each film VTU read with meshio has exactly the snapshot's vertices and faces (binary float64:
    tolerance 0), the point data z and tag (the stored tags: a wall ring, object vertices exactly
    when attached), and as field data the step and its z0 and forces from the trajectory."""
    data = load(small_fall)
    t = data["trajectory"]
    cfg = sqfilm.Config.from_dict(data["config"])
    for step in data["snapshots"]:
        film = read_film(small_fall, step)
        mesh = meshio.read(series.parent / f"fall_film_{step:03d}.vtu")
        np.testing.assert_array_equal(mesh.points, film.vertices)
        np.testing.assert_array_equal(mesh.cells_dict["triangle"], film.faces)
        np.testing.assert_array_equal(mesh.point_data["z"], film.vertices[:, 2])
        tags = mesh.point_data["tag"]
        np.testing.assert_array_equal(tags, film.tags)
        assert set(np.unique(tags)) == ({0, 1, 2} if t["attached"][step] else {0, 1})
        fields = mesh.field_data
        assert int(fields["step"].ravel()[0]) == step
        assert float(fields["z0"].ravel()[0]) == t["centre"][step, 2]
        np.testing.assert_array_equal(fields["Fn"].ravel(), t["Fn"][step])
        # the total, summed in the writer's order (weight first): equal to the last bit
        np.testing.assert_array_equal(fields["F"].ravel(), np.array([0.0, 0.0, -cfg.weight]) + t["Fn"][step] + t["Fp"][step])


def test_every_object_file_is_the_object_at_its_pose(series, small_fall):
    """Each object VTU holds a closed surface whose points satisfy ||R^T (x - c)||_lam = r_s with the
    step's centre and R (to 1e-12), and carries the same z0 as the film of that step."""
    data = load(small_fall)
    t = data["trajectory"]
    for step in data["snapshots"]:
        mesh = meshio.read(series.parent / f"fall_object_{step:03d}.vtu")
        p = (mesh.points - t["centre"][step]) @ t["R"][step]
        assert np.abs(np.sum(np.abs(p) ** 10, axis=1) ** 0.1 - 1.0).max() < 1e-12
        assert float(mesh.field_data["z0"].ravel()[0]) == t["centre"][step, 2]
        assert len(mesh.cells_dict["triangle"]) == 12 * 16**2


@pytest.mark.parametrize("lam", [2, 10, 40])
def test_object_surface_is_closed_outward_and_converges_to_the_volume(lam):
    """object_surface: vertices on the surface (1e-12), every edge shared by exactly two triangles
    (closed; Euler characteristic 2), normals outward (positive signed volume), and the enclosed
    volume tends to V_obj = 8 G(1+1/lam)^3 / G(1+3/lam) at second order: from n = 32 to n = 64 the
    error falls more than 3.5x (second order: 4x; measured 4.00, 3.99, 3.78 for lam = 2, 10, 40, whose
    sharper edges reach the asymptotic rate later) and is below 1e-3 at n = 64 (measured 2.6e-4 to
    5.5e-4)."""
    cfg = sqfilm.Config(lam=lam)
    R = cfg.replace(phi0=0.3, theta0=-0.7, psi0=1.1).initial_rotation()
    c = np.array([0.2, -0.1, 5.0])
    errors = []
    for n in (32, 64):
        v, f = object_surface(lam, 1.0, c, R, n)
        p = (v - c) @ R
        top = np.abs(p).max(axis=1)
        assert np.abs(top * np.sum((np.abs(p) / top[:, None]) ** lam, axis=1) ** (1 / lam) - 1).max() < 1e-12
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        _, counts = np.unique(edges, axis=0, return_counts=True)
        assert set(counts) == {2}
        assert len(v) - len(counts) + len(f) == 2
        a, b, d = v[f[:, 0]] - c, v[f[:, 1]] - c, v[f[:, 2]] - c
        per_triangle = np.einsum("ij,ij->i", a, np.cross(b, d))
        assert (per_triangle > 0).all()
        errors.append(abs(per_triangle.sum() / 6 / cfg.object_volume - 1))
    assert errors[1] < errors[0] / 3.5 and errors[1] < 1e-3


def test_tags_of_a_file_without_them_are_found_from_the_mesh(small_fall, tmp_path):
    """A snapshot written without tags (older files): read_film finds them from the mesh (boundary
    vertices on the wall circle: 1, other boundary: 2), identical to the stored ones of the run."""
    import shutil

    import h5py

    copy = tmp_path / "old.h5"
    shutil.copy(small_fall, copy)
    with h5py.File(copy, "a") as f:
        for group in f["snapshots"].values():
            del group["tags"]
    for step in load(small_fall)["snapshots"]:
        np.testing.assert_array_equal(read_film(copy, step).tags, read_film(small_fall, step).tags)


def test_bad_series_requests_are_one_line_exit_2(small_fall, tmp_path, assert_one_line_error):
    """--all with --step, a run without snapshots, and --out naming a file: exit 2, one line."""
    from sqfilm.io.h5io import TrajectoryWriter

    def run(*args):
        return subprocess.run([sys.executable, "-m", "sqfilm", "export", *args], capture_output=True, text=True,
                              cwd=tmp_path, timeout=120)

    assert_one_line_error(run(str(small_fall), "--all", "--step", "20"), "--step")
    TrajectoryWriter(tmp_path / "bare.h5", sqfilm.Config()).close("stopped")
    assert_one_line_error(run("bare.h5", "--all", "--out", "d"), "has no snapshots")
    assert not (tmp_path / "d").exists()
    (tmp_path / "afile").write_text("x")
    assert_one_line_error(run(str(small_fall), "--all", "--out", "afile"), "must be a directory, got the file afile")


def test_an_existing_series_is_refused_unless_force(small_fall, tmp_path, assert_one_line_error):
    """A second `export --all` into the same directory refuses (exit 2, one line, every file as it
    was) until --force, which rewrites the series (the .pvd's time stamp changes, the files stay
    the same set)."""
    def run(*args):
        return subprocess.run([sys.executable, "-m", "sqfilm", "export", str(small_fall), "--all", "--out", "s",
                               *args], capture_output=True, text=True, cwd=tmp_path, timeout=300)

    assert run().returncode == 0
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "s").iterdir()}
    assert_one_line_error(run(), "already exists (--force replaces it)")
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "s").iterdir()} == before
    proc = run("--force")
    assert proc.returncode == 0, proc.stderr
    after = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "s").iterdir()}
    assert set(after) == set(before) and after["fall.pvd"] > before["fall.pvd"]
