"""The stress set: from-scratch attached equilibria over the whole pose space.

200 poses drawn with a fixed seed (tests/stress_set.py): lam in {2, 4, 6, 10, 20}, orientations
uniform on SO(3), (x0, y0) uniform over r_xy <= 1.5, four heights per orientation drawn between
the attachment and the detachment of that pose's own descent. Each pose is solved from scratch
(the core's continuation from the object centred on the rest plane), and must:

* converge (status converged, residual below the solver's tolerance);
* give a mesh that passes the validity check (connectivity, boundary vertices on their surfaces to
  1e-12), keeps every triangle angle above 15 degrees (the bound stated for every film) and does
  not intersect itself (CGAL);
* give the film's generalised force (F, tau / r_s) (contact-line network force + pressure force,
  and their torques) within 1 % of virtual work's (-2 gamma dA/dc, -2 gamma dA/dangle): the
  derivatives of the area at fixed volumes by central differences of equilibria on the same mesh,
  which never look at the contact line. Force and torque are each held to 1 % of that one scale:
  a tilted object near mid-height feels mostly a torque, and there the force alone is small
  (down to 0.06 against a median of 2.75) while its error stays at the mesh's absolute level
  (median 2.6e-3 over the set). docs/validation.md section 4 gives the set's errors and the old
  solver's failures on it.

One height of every descent (the k-th descent's height k mod 4) is solved from scratch a second
time, on the mesh that takes the corrected forces to 0.1 % (docs/validation.md section 3.9:
grading 0.2, edge_far 0.5, curvature_angle 0.15), with the same checks. The continuation follows
its path on the mesh without the curvature's refinement and refines at the pose; following the
whole path on the refined mesh instead leaves 10 of these 50 poses (38 of the 200) with "no
attached state" short of the pose (docs/validation.md section 4).

Ten chunks of five orientations each (one of each lam), so that pytest-xdist spreads the work
(about 12 s of CPU per chunk). The descents' ranges are stored (tests/stress_set_ranges.json);
the first five (one of each lam) are run again here and must give the stored ranges (to 1e-9; a
moved detection moves a range by a whole step), so that a solver whose detection of attachment
or detachment has moved shows it (rewrite the file with python tests/stress_set.py, then the
set's poses follow the solver again).
"""

import dataclasses

import numpy as np
import pytest

from sqfilm.core import equilibria
from sqfilm.core.config import ACCURATE_MESH

import stress_set

CHUNKS = 10


# The accurate preset's mesh (refined where the film turns), whose upkeep the continuation must also survive.
REFINED_MESH = ACCURATE_MESH


def check_from_scratch(cfg, pose, where):
    obj = equilibria.make_object(cfg, pose.centre, pose.R)
    film, cont = equilibria.build_film(cfg, obj, attached=True)
    report = equilibria.solve(cfg, film)
    assert cont.converged and report.converged, f"{where}: {report.reason}"
    assert report.residual < cfg.grad_tol, where
    film.validate(1e-12)
    assert film.quality().min_angle_deg > 15.0, where
    assert not film.self_intersects(), where
    vw = equilibria.film_virtual_work(cfg, film)
    scale = np.linalg.norm(np.concatenate([vw.force, vw.torque / cfg.r_s]))
    assert np.linalg.norm(vw.force_difference) <= 0.01 * scale, where
    assert np.linalg.norm(vw.torque_difference) / cfg.r_s <= 0.01 * scale, where


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_every_pose_of_the_stress_set_converges_from_scratch(chunk):
    per_chunk = stress_set.DESCENTS // CHUNKS
    for k in range(chunk * per_chunk, (chunk + 1) * per_chunk):
        poses = stress_set.poses_of_descent(k)
        for pose in poses:
            where = f"descent {k}: lam {pose.lam}, centre {np.round(pose.centre, 4).tolist()}"
            check_from_scratch(pose.config(), pose, where)
        pose = poses[k % stress_set.HEIGHTS]
        where = f"descent {k}, refined mesh: lam {pose.lam}, centre {np.round(pose.centre, 4).tolist()}"
        check_from_scratch(dataclasses.replace(pose.config(), **REFINED_MESH), pose, where)


@pytest.mark.parametrize("k", range(len(stress_set.LAMS)))
def test_the_stored_descent_ranges_are_what_the_descents_give(k):
    """Descent k run now attaches and detaches at the stored heights. Both are poses of the descent's
    grid (z_start - j dz), so a moved attachment or detachment moves them by a whole step (0.02);
    1e-9 leaves room only for the start's last bits, which the machine's libm may set (the
    object's lowest point)."""
    lam, R, x0, y0 = stress_set.descents()[k]
    now, stored = stress_set.attached_range(lam, R, x0, y0), stress_set.stored_ranges()[k]
    assert np.allclose(now, stored, rtol=0.0, atol=1e-9), (now, stored)
