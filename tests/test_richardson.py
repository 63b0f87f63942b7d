"""Richardson extrapolation of an equilibrium (sqfilm.core.richardson, sqfilm equilibrium
--richardson), checked against the exact axisymmetric film."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import sqfilm
from sqfilm.core.richardson import RICHARDSON_KEYS, richardson
from sqfilm.reference.axisymmetric import SphereMeridian, solve_axisymmetric


@pytest.fixture(scope="module")
def truth():
    return solve_axisymmetric(SphereMeridian(1.0, 4.5))


@pytest.mark.parametrize("levels, ratio", [(2, 2.0), (3, 2 ** 0.5)])
def test_extrapolation_beats_the_finest_level(truth, levels, ratio):
    """Sphere at z0 = 4.5 from edge 0.08: the extrapolated area, dp, Fn_z and Fp_z are at least
    5 times closer to the exact film than the finest level (measured 25-28 times), and with three
    levels the observed order is 2 and the error estimate is within a factor 6 of the actual
    error. The three-level estimate measures how far the two extrapolations agree; the films'
    mesh noise (distinct meshes at each level) can leave the extrapolated values off by several
    times that estimate (measured: 0.85-1.05 times it on this core's films, up to 4.6 times on
    earlier cores'), so it is an indication, not a bound, and the factor 6 allows for that noise
    (docs/validation.md, section 3.6a)."""
    x = richardson(sqfilm.Config(lam=2, edge=0.08), centre=[0, 0, 4.5], levels=levels, ratio=ratio)
    assert len(x.results) == levels and x.edges[0] == 0.08
    assert x.edges[1] == pytest.approx(0.08 * ratio)
    fine = x.results[0]
    for name, exact, get in (("area", truth.area, lambda v: v), ("dp", truth.dp, lambda v: v),
                             ("Fn", truth.Fn_z, lambda v: v[2]), ("Fp", truth.Fp_z, lambda v: v[2])):
        e_fine = abs(get(getattr(fine, name)) - exact)
        e_x = abs(get(x.values[name]) - exact)
        print(f"levels {levels} {name}: finest {e_fine:.2e}, extrapolated {e_x:.2e}, estimate {get(x.errors[name]):.2e}")
        assert e_x <= e_fine / 5
        if levels == 3:
            assert e_x <= 6 * get(x.errors[name])
            assert 1.5 < x.observed_order[name] < 2.5
    if levels == 2:
        # the accuracy per face asked of the network force: 2e-4 with at most 10,000 faces in all
        # (measured 8.6e-5 with 2,345 faces in all)
        faces = sum(r.n_faces for r in x.results)
        print(f"levels 2: {faces} faces in all, Fn_z error {x.values['Fn'][2] - truth.Fn_z:+.2e}")
        assert faces <= 10000 and abs(x.values["Fn"][2] - truth.Fn_z) <= 2e-4


def test_bad_arguments_are_rejected():
    cfg = sqfilm.Config(lam=2, edge=0.08)
    with pytest.raises(ValueError, match="levels"):
        richardson(cfg, centre=[0, 0, 4.5], levels=4)
    with pytest.raises(ValueError, match="ratio"):
        richardson(cfg, centre=[0, 0, 4.5], ratio=1.0)
    with pytest.raises(ValueError, match="correction"):
        richardson(cfg.replace(correction=True), centre=[0, 0, 4.5])
    with pytest.raises(ValueError, match="edge_far"):  # 0.08 * 2^2 = 0.32 with edge_far 1.6 > r_c/4
        richardson(cfg, centre=[0, 0, 4.5], levels=3, ratio=2.0)


def test_cli_richardson_json(tmp_path):
    """`sqfilm equilibrium --richardson --json` adds the key 'richardson' with the edges, faces,
    order, ratio, and value and error of every quantity; the finest level is the main result."""
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(sqfilm.__file__)))
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "equilibrium", "--lam", "2", "--z0", "4.5", "--edge",
                           "0.16", "--richardson", "--json"], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    x = out["richardson"]
    assert x["edges"] == [0.16, 0.32] and len(x["n_faces"]) == 2 and x["order"] == 2.0 and x["ratio"] == 2.0
    assert x["n_faces"][0] == out["n_faces"]
    for k in RICHARDSON_KEYS:
        assert k in x and k + "_error" in x
    # (4 F(e) - F(2e)) / 3 from the main result and the coarse level
    assert np.shape(x["Fn"]) == (3,) and np.all(np.isfinite(x["Fn"]))
    bad = subprocess.run([sys.executable, "-m", "sqfilm", "equilibrium", "--lam", "2", "--z0", "4.5",
                          "--richardson", "5"], capture_output=True, text=True, cwd=tmp_path, timeout=300, env=env)
    assert bad.returncode == 2 and "levels" in bad.stderr and len(bad.stderr.splitlines()) == 1
