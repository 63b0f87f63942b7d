"""The aspect study (`sqfilm sweep aspect`): spheroids of one volume from oblate to prolate, and its
figures in `sqfilm plot`."""
import math

import numpy as np
import pytest

import sqfilm
from sqfilm.analysis import figures
from sqfilm.analysis.rundata import Sweep
from sqfilm.studies.catalogue import ASPECT_POSES, ASPECT_RADIUS, ASPECT_RATIOS, runs_of, select
from sqfilm.studies.sweep import run_sweep


def test_the_aspect_study_is_spheroids_of_one_volume():
    """27 runs: c/a from 0.25 to 4 (each ratio to 1e-9), volume 4/3 pi 0.75^3 for all (1e-8
    relative: the semi-axes are rounded to 1e-9), centred, the axis vertical / horizontal /
    tilted by pi/6, the Bond number scaled by 1/0.75^2 (the equal-volume sphere's own Bond number
    is the base's), and every start clear of the film."""
    base = sqfilm.Config()
    runs = runs_of("aspect", base)
    assert len(runs) == len(ASPECT_RATIOS) * len(ASPECT_POSES) == 27
    assert len({r.name for r in runs}) == 27
    volume = 4.0 / 3.0 * math.pi * ASPECT_RADIUS**3
    for r in runs:
        a, b, c = r.cfg.shape_axes
        assert a == b and c / a == pytest.approx(r.labels["aspect"], rel=1e-8)
        assert r.cfg.object_volume == pytest.approx(volume, rel=1e-8)
        assert r.cfg.theta0 == ASPECT_POSES[r.labels["pose"]] and r.cfg.x0 == 0.0 and r.cfg.y0 == 0.0
        assert r.cfg.bond == pytest.approx(base.bond / ASPECT_RADIUS**2, rel=1e-15)
        r.cfg.check_fall_start()
    assert sorted({r.labels["aspect"] for r in runs}) == list(ASPECT_RATIOS)


@pytest.fixture(scope="module")
def aspect_sweep(tmp_path_factory):
    """Two runs of the study on a coarse mesh (edge 0.14, epsilon 0.01): the prolate spheroid
    c/a = 2 tilted and upright."""
    base = sqfilm.Config(edge=0.14, epsilon=0.01)
    runs = select(runs_of("aspect", base), ["aspect2.00_tilted", "aspect2.00_vertical"])
    top = tmp_path_factory.mktemp("aspect")
    result = run_sweep("aspect", runs, top / "aspect", base=base, workers=1)
    assert not result.failed, result.rows
    return top / "aspect"


def test_aspect_sweep_runs_and_its_figures_are_drawn(aspect_sweep, tmp_path):
    """The runs pass through the film (each attaches and detaches), and `sqfilm plot` draws the
    study's two figures (PNG and PDF) and the films figure is skipped without snapshots."""
    rows = {r.name: r for r in Sweep(aspect_sweep).runs}
    for name, r in rows.items():
        assert r.row is not None, name
        assert math.isfinite(float(r.value("attach_z"))) and math.isfinite(float(r.value("detach_z"))), name
    written = figures.make_figures(aspect_sweep, tmp_path)
    stems = {p.stem for p in written}
    assert {s.rsplit("_", 2)[-2] + "_" + s.rsplit("_", 2)[-1] for s in stems} == {"aspect_forces",
                                                                               "aspect_orientation"}
    assert len(written) == 4 and all(p.stat().st_size > 1000 for p in written)


def test_a_tilted_prolate_spheroid_turns(aspect_sweep):
    """A tilted spheroid's axis leaves its start angle pi/6 during the fall: the film's torque turns
    the prolate spheroid (c/a = 2) by more than 0.05 rad (the direction is the study's result,
    printed, not asserted)."""
    rows = {r.name: r for r in Sweep(aspect_sweep).runs}
    for name in ("aspect2.00_tilted",):
        r = rows[name]
        start, end = float(r.value("alpha3_start")), float(r.value("alpha3_end"))
        print(f"{name}: alpha_3 {start:.4f} -> {end:.4f}")
        assert start == pytest.approx(math.pi / 6, abs=1e-12)
        assert abs(end - start) > 0.05
        assert np.isfinite(end)


def test_the_report_states_the_aspect_results(aspect_sweep, tmp_path, markdown_table):
    """`sqfilm report` on the aspect sweep: its section beyond the paper has one row per run with
    the summary's attachment and detachment heights, max Fn_z and final α_3 (printed to 3 decimals:
    within 5e-4 of the summary), says a run passes exactly when its status is detached, names where
    the axis ends from the folded final angle min(α_3, π − α_3) (within CLASS_TOL of 0: vertical,
    of π/2: horizontal), and embeds the study's two figures with their captions."""
    from sqfilm.analysis import report
    from sqfilm.analysis.report.markdown import FIGURE_CAPTIONS
    from sqfilm.studies.outcomes import CLASS_TOL

    md = report.write_report(aspect_sweep, tmp_path / "report.md")
    text = md.read_text()
    header, *rows = markdown_table(text, "### Spheroids of other aspect ratios")
    col = {name: i for i, name in enumerate(header)}
    runs = [r for r in Sweep(aspect_sweep).runs if r.row is not None]
    assert len(rows) == len(runs) == 2
    for r in runs:
        (row,) = [x for x in rows if float(x[col["c/a"]]) == pytest.approx(r.labels["aspect"], abs=5e-3)
                  and x[col["pose"]] == r.labels["pose"]]
        for key, column in (("attach_z", "attach z0"), ("detach_z", "detach z0"), ("Fnz_max", "max Fn_z")):
            assert float(row[col[column]]) == pytest.approx(float(r.value(key)), abs=5e-4), (r.name, key)
        start, end = (float(x) for x in row[col["α_3 start → end [rad]"]].split("→"))
        assert start == pytest.approx(float(r.value("alpha3_start")), abs=5e-4)
        assert end == pytest.approx(float(r.value("alpha3_end")), abs=5e-4)
        assert (row[col["passes"]] == "passes (detached)") == r.detached, row
        beta = min(float(r.value("alpha3_end")), math.pi - float(r.value("alpha3_end")))
        expected = ("axis vertical" if beta <= CLASS_TOL else "axis horizontal" if abs(beta - math.pi / 2) <= CLASS_TOL
                    else "in between")
        assert row[col["axis ends"]].startswith(expected), row
        if r.labels["pose"] == "tilted":
            assert f"{row[col['axis ends']].split(' (')[0]}: c/a = 2" in text.split("Tilted starts, by where the axis ends")[1]
    for key in ("aspect_aspect_forces", "aspect_aspect_orientation"):
        assert f"**{FIGURE_CAPTIONS[key]}**" in text
        assert (tmp_path / "figures" / f"reproduction_{key}.png").is_file()
