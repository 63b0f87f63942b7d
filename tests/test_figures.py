"""The paper's figures and the reproduction report, drawn from REAL runs: a tiny sweep of each
study (edge 0.2, epsilon 0.005, snapshots every 20 steps, 2-3 runs each) made once for the module.

Every PNG is read back and checked for its size (FIGSIZE x DPI) and for not being blank; every PDF
starts with ``%PDF``. The report has one row per claim with a verdict from the rule set, and every
image it embeds exists. ``sqfilm plot`` / ``sqfilm report`` are run as subprocesses.
"""

import logging
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sqfilm
from sqfilm.analysis import figures, report, rundata
from sqfilm.analysis.report.beyond import beyond_lines
from sqfilm.studies.catalogue import runs_of, select
from sqfilm.studies.sweep import run_sweep

#: the runs of the module's sweeps (2-3 per study; about 70 s in all on one core)
SELECTION = {
    "shape": ["lam02", "lam10"],
    "orientation": ["flat", "rotated", "tilt_x_0.10pi"],
    "position": ["flat10_r0.125", "diagonal_x_r0.125"],
    "random": ["random_000[01]"],
    "tube": ["flat10_rc3_L5", "flat10_rc4_L5"],
    "foam": ["offcentre_sphere_r0.125", "random_0000", "short_flat10"],  # through two films, not four or six
    "wetting": ["sphere_theta045", "sphere_theta060"],
}

#: The figures a complete tiny sweep gives (every study has snapshots, so every one has films).
EXPECTED = {
    "shape_forces", "shape_attach_detach", "shape_films",
    "orientation_stable_forces", "orientation_single_axis", "orientation_alpha_map", "orientation_films",
    "position_radial", "position_films",
    "random_classes", "random_start_end", "random_films",
    "tube_tube_forces", "tube_films",
    "foam_foam_radial", "foam_foam_flat", "foam_foam_short", "foam_films",
    "wetting_wetting", "wetting_films",
}


def _two_films(run):
    """A foam run of the study through two of its films (same bubbles, start and labels)."""
    from sqfilm.studies.catalogue import Run, start_above_film, tube

    cfg = tube(run.cfg, run.cfg.r_c, run.cfg.bubble_length, films=2)
    return Run(run.name, start_above_film(cfg), run.labels)

#: Non-blank, two ways. (1) The pixel standard deviation (RGB in [0, 1]) exceeds MIN_STD: a blank
#: canvas has 0 and one holding only a title line stays below 0.03 (test_blank_threshold_is_meaningful);
#: every figure here measures 0.08 or more. (2) At least MIN_COLOURED of the pixels are coloured
#: (channels differ by > 0.1): frames, ticks and text are grey-scale, so a figure whose axes hold no
#: data has none (measured 0), while the data (lines, markers, bars, surfaces) are drawn in colour.
#: 5e-4 of a 1300 x 760 figure is ~500 pixels, about one 1.3 pt line across one panel; the sparsest
#: figure here (two lines in each of two panels) has 1.7e-3.
MIN_STD = 0.05
MIN_COLOURED = 5e-4


def run_sqfilm(args, cwd):
    return subprocess.run([sys.executable, "-m", "sqfilm", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    base = sqfilm.Config(edge=0.2, epsilon=0.005, snapshot_every=20)
    top = tmp_path_factory.mktemp("sweeps")
    for kind, patterns in SELECTION.items():
        runs = select(runs_of(kind, base, n=2), patterns)
        if kind == "foam":
            runs = [_two_films(r) for r in runs]
        result = run_sweep(kind, runs, top / kind, base=base, workers=1)
        assert not result.failed, result.rows
    return top


@pytest.fixture(scope="module")
def drawn(root, tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    return out, figures.make_figures(root, out)


def _coloured(image) -> float:
    rgb = image[..., :3]
    return float(np.mean(rgb.max(axis=-1) - rgb.min(axis=-1) > 0.1))


def _check_png(path: Path) -> float:
    import matplotlib.image

    image = matplotlib.image.imread(str(path))
    w, h = figures.FIGSIZE[figures.figure_name(path)]
    assert image.shape[:2] == (round(h * figures.DPI), round(w * figures.DPI)), path
    std = float(image[..., :3].std())
    assert std > MIN_STD, (path, std)
    assert _coloured(image) > MIN_COLOURED, (path, _coloured(image))
    return std


def _check_pdf(path: Path) -> None:
    with open(path, "rb") as f:
        assert f.read(5) == b"%PDF-", path
    assert path.stat().st_size > 1000


def test_every_figure_is_drawn_from_the_real_sweeps(drawn):
    out, written = drawn
    stems = {p.stem for p in written}
    assert stems == EXPECTED
    assert len(written) == 2 * len(EXPECTED)  # PNG and PDF each
    for p in written:
        assert p.parent == out and p.is_file()
        if p.suffix == ".png":
            _check_png(p)
            _check_pdf(p.with_suffix(".pdf"))


def test_blank_threshold_is_meaningful(tmp_path):
    """A canvas with only a title stays below MIN_STD; empty axes with labels have no coloured pixels."""
    import matplotlib.image

    from sqfilm.analysis.plotting import new_figure

    for name in figures.FIGSIZE:
        fig = new_figure(figures.FIGSIZE[name], dpi=figures.DPI)
        fig.suptitle("a title and nothing else")
        fig.savefig(tmp_path / "title.png", dpi=figures.DPI)
        image = matplotlib.image.imread(str(tmp_path / "title.png"))
        assert 0.0 < float(image[..., :3].std()) < MIN_STD, name
        ax = fig.add_subplot()
        ax.set_xlabel("z0")
        ax.set_ylabel("F")
        fig.savefig(tmp_path / "axes.png", dpi=figures.DPI)
        assert _coloured(matplotlib.image.imread(str(tmp_path / "axes.png"))) < MIN_COLOURED, name


def test_one_trajectory_file_gives_its_fall_and_films(root, tmp_path):
    written = figures.make_figures(root / "shape" / "runs" / "lam10.h5", tmp_path)
    assert [p.name for p in written] == ["lam10_fall.png", "lam10_fall.pdf", "lam10_films.png", "lam10_films.pdf"]
    for p in written:
        if p.suffix == ".png":
            _check_png(p)
        else:
            _check_pdf(p)


def test_a_single_sweep_directory_and_the_sphere_from_elsewhere(root, tmp_path):
    written = figures.make_figures(root / "orientation", tmp_path, prefix="x_",
                                   sphere=root / "shape" / "runs" / "lam02.h5")
    assert {p.stem for p in written} == {"x_orientation_" + n for n in
                                         ("stable_forces", "single_axis", "alpha_map", "films")}


def test_a_reduced_sweep_skips_what_it_lacks_with_a_note(root, tmp_path, caplog):
    """An orientation sweep holding only the rotated cube and no snapshots: the single-axis figure
    and the film figure are skipped (logged), the others drawn."""
    import json

    reduced = tmp_path / "orientation"
    (reduced / "runs").mkdir(parents=True)
    doc = json.loads((root / "orientation" / "sweep.json").read_text())
    doc["runs"] = [r for r in doc["runs"] if r["name"] == "rotated"]
    (reduced / "sweep.json").write_text(json.dumps(doc))
    import h5py

    shutil.copy(root / "orientation" / "runs" / "rotated.h5", reduced / "runs" / "rotated.h5")
    with h5py.File(reduced / "runs" / "rotated.h5", "a") as f:
        del f["snapshots"]
    with caplog.at_level(logging.INFO, logger="sqfilm.figures"):
        written = figures.make_figures(reduced, tmp_path / "out")
    assert {p.stem for p in written} == {"orientation_stable_forces", "orientation_alpha_map"}
    notes = " ".join(r.getMessage() for r in caplog.records)
    assert "single-axis" in notes and "snapshots" in notes
    for p in written:
        if p.suffix == ".png":
            _check_png(p)


def test_bad_sources_are_value_errors(tmp_path):
    (tmp_path / "notes.txt").write_text("not hdf5")
    with pytest.raises(ValueError, match="not an sqfilm trajectory file"):
        figures.make_figures(tmp_path / "notes.txt", tmp_path / "out")
    with pytest.raises(ValueError, match="no such file"):
        figures.make_figures(tmp_path / "missing.h5", tmp_path / "out")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="holds no sweep"):
        figures.make_figures(tmp_path / "empty", tmp_path / "out")


# ---------------------------------------------------------------------- the report
def _table(text: str):
    """The claims table's rows: lists of cells (escaped pipes kept inside their cell)."""
    rows = []
    inside = False
    for line in text.splitlines():
        if line.startswith("| # |"):
            inside = True
            continue
        if inside:
            if not line.startswith("|"):
                break
            if line.startswith("|---"):
                continue
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            rows.append(cells)
    return rows


@pytest.fixture(scope="module")
def cli_report(root, tmp_path_factory):
    """``sqfilm report study`` on a copy of the module's sweeps, run from a directory that holds a
    docs/reproduction.md of its own (a source checkout's): (cwd, study, the command's output).
    One report for the tests below, as drawing its figures takes most of its 20 s."""
    cwd = tmp_path_factory.mktemp("report")
    (cwd / "docs").mkdir()
    (cwd / "docs" / "reproduction.md").write_text("the repository's report")
    study = cwd / "study"
    shutil.copytree(root, study)
    return cwd, study, run_sqfilm(["report", str(study)], cwd)


def test_report_has_one_row_per_claim_with_a_rule_verdict_and_existing_images(cli_report):
    _, study, proc = cli_report
    assert proc.returncode == 0, proc.stderr
    md = study / "reproduction.md"
    text = md.read_text()
    rows = _table(text)
    assert [r[0] for r in rows] == [c.key for c in report.CLAIMS]
    verdicts = [r[5].strip("*") for r in rows]
    assert set(verdicts) <= set(report.VERDICTS)
    # every section of the paper's results and the conclusions has rows
    assert {r[1] for r in rows} == {"3.1", "3.2", "3.3", "4"}
    for r, v in zip(rows, verdicts):
        if v == "differs":
            assert "validation.md" in r[6], r  # why we believe our number
        if v == "not run":
            assert r[4].startswith("—"), r
    by_key = dict(zip((r[0] for r in rows), verdicts))
    assert by_key["C4"] in ("agrees", "differs")  # the tube sweep varies r_c
    assert "r_c = 3, 4" in rows[[r[0] for r in rows].index("C4")][4]
    assert "## Beyond the paper" in text and "### Bamboo foams" in text and "### Tubes of other sizes" in text
    assert "### Contact angles other than 90°" in text
    assert by_key["P4"] == "not run"  # only one diagonal cube was run
    assert by_key["S3"] == "agrees" and by_key["S6"] == "agrees"  # robust at any resolution
    # header: version and resolution from the sweeps' base configs
    assert f"sqfilm {sqfilm.__version__}" in text
    assert re.search(r"\| shape \| shape \| 2 / 2 \| 2 \| 0\.2 \| .* \| 0\.005 \|", text)
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert len(images) == len(EXPECTED)
    for rel in images:
        assert rel.startswith("figures/reproduction_") and (md.parent / rel).is_file(), rel
        _check_png(md.parent / rel)


def test_verdicts_follow_the_data(root):
    """The rules judge the numbers: reversing the trend of |Fn_z| before detachment flips S3."""
    res = report.Results(rundata.find_sweeps(root))
    claim = next(c for c in report.CLAIMS if c.key == "S3")
    assert claim.check(res, report.TOLERANCES).verdict == "agrees"
    runs = sorted(res.sweep("shape").runs, key=lambda r: r.lam)
    a, b = (float(r.row["Fnz_before_detach"]) for r in runs)
    runs[0].row["Fnz_before_detach"], runs[1].row["Fnz_before_detach"] = b, a
    assert claim.check(res, report.TOLERANCES).verdict == "differs"
    only_shape = report.Results([res.sweep("shape")])
    found = dict((c.key, f.verdict) for c, f in report.evaluate(only_shape))
    assert all(v == "not run" for k, v in found.items() if k[0] in "OP")


def test_report_states_each_films_part_where_two_hold_the_object(root):
    """The short-bubble foam run (two films 2.5 apart) is held by both films at once; the report
    gives the summed vertical film force at its largest and the two films' parts there, which add
    up to it (the lower film may pull the other way, so a share of the sum would mean nothing)."""
    from sqfilm.analysis.foam import double_attachment

    res = report.Results(rundata.find_sweeps(root))
    run = next(r for r in res.sweep("foam").runs if r.name == "short_flat10")
    d = double_attachment(run)
    assert d["steps"] > 0 and d["pairs"] == [(0, 1)]
    assert d["upper"] + d["lower"] == pytest.approx(d["max_force"], rel=1e-12, abs=1e-12)
    line = next(x for x in beyond_lines(res) if x.startswith("- short_flat10"))
    assert f"upper film {d['upper']:.3f}, lower film {d['lower']:.3f}" in line, line


def _wetting_rows(lines, markdown_table):
    header, *rows = markdown_table("\n".join(lines), "### Contact angles other than 90°")
    return [dict(zip(header, row)) for row in rows]


def test_report_states_the_wetting_results(root, markdown_table):
    """The section beyond the paper has one row per wetting run with the summary's max Fn_z,
    max Fp_z, attachment and detachment heights (printed to 3 decimals: within 5e-4 of the
    summary), and says the run passes exactly when its status is detached."""
    res = report.Results(rundata.find_sweeps(root))
    rows = _wetting_rows(beyond_lines(res), markdown_table)
    runs = [r for r in res.sweep("wetting").runs if r.row is not None]
    assert len(rows) == len(runs) == len(SELECTION["wetting"])
    for r in runs:
        (row,) = [x for x in rows if x["object"] == r.labels["object"]
                  and float(x["θ [deg]"]) == r.labels["contact_angle_deg"]]
        for key, column in (("Fnz_max", "max Fn_z"), ("Fpz_max", "max Fp_z"), ("attach_z", "attach z0"),
                            ("detach_z", "detach z0")):
            assert float(row[column]) == pytest.approx(float(r.value(key)), abs=5e-4), (r.name, key)
        assert (row["passes"] == "passes (detached)") == r.detached, row


def test_wetting_passage_follows_the_status(root, markdown_table):
    """A run still attached at its last step is reported held, with its max_steps and the last
    height of its trajectory; a failed one with its reason; the object's line sorts the angles
    by outcome. (The statuses are set on the summary rows in memory; the files are not touched.)"""
    res = report.Results(rundata.find_sweeps(root))
    held, failed = sorted((r for r in res.sweep("wetting").runs if r.row is not None),
                          key=lambda r: r.labels["contact_angle_deg"])
    reason = "step 7 (z0 = 5.0000): iteration cap reached before convergence"
    held.row["status"], failed.row["status"] = "completed", f"failed: {reason}"
    lines = beyond_lines(res)
    rows = {float(x["θ [deg]"]): x["passes"] for x in _wetting_rows(lines, markdown_table)}
    last_z = float(np.asarray(held.trajectory["centre"])[-1, 2])
    assert rows[held.labels["contact_angle_deg"]] == (
        f"not passed: still attached after all its max_steps = {held.config['max_steps']} steps "
        f"(last z0 = {last_z:.3f})")
    assert rows[failed.labels["contact_angle_deg"]] == f"unknown: the run failed: {reason}"
    summary = [line for line in lines if line.startswith(f"- {held.labels['object']} (weight ")]
    assert len(summary) == 1
    assert (f"still held by it when the run ended at θ = {held.labels['contact_angle_deg']}; "
            f"the run ended without passing or being held at θ = {failed.labels['contact_angle_deg']}.") in summary[0]


def test_report_on_a_subset_marks_the_rest_not_run(root, tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    shutil.copytree(root / "position", sub / "position")
    md = report.write_report(sub, tmp_path / "r.md", figures_dir=tmp_path / "figs")
    rows = _table(md.read_text())
    assert len(rows) == len(report.CLAIMS)
    for r in rows:
        if r[1] in ("3.1", "3.2"):
            assert r[5] == "**not run**", r
    assert "Not swept: shape, orientation, random" in md.read_text()
    assert sorted(p.name for p in (tmp_path / "figs").glob("*.png")) == [
        "reproduction_position_films.png", "reproduction_position_radial.png"]


# ---------------------------------------------------------------------- the command line
def test_sqfilm_plot_and_report(root, cli_report, tmp_path):
    proc = run_sqfilm(["plot", str(root / "shape" / "runs" / "lam02.h5"), "--out", str(tmp_path / "plots")], tmp_path)
    assert proc.returncode == 0, proc.stderr
    printed = proc.stdout.split()
    assert [Path(p).name for p in printed] == ["lam02_fall.png", "lam02_fall.pdf", "lam02_films.png", "lam02_films.pdf"]
    assert all(Path(p).is_file() for p in printed)

    # The default report goes into the sweeps' directory, never into a docs/ of the working directory
    # (which in a source checkout would be the repository's own report).
    cwd, study, proc = cli_report
    assert proc.returncode == 0, proc.stderr
    md = study / "reproduction.md"
    assert proc.stdout.strip() == str(md) and md.is_file()
    assert (cwd / "docs" / "reproduction.md").read_text() == "the repository's report"
    pngs = sorted((study / "figures").glob("reproduction_*.png"))
    assert {p.stem[len("reproduction_"):] for p in pngs} == EXPECTED
    assert len(_table(md.read_text())) == len(report.CLAIMS)
    _check_links(md)
    # elsewhere with its directory, the report's links still hold
    moved = tmp_path / "elsewhere" / "study"
    shutil.copytree(study, moved)
    _check_links(moved / "reproduction.md")


def _check_links(md: Path) -> None:
    """Every link and image of the markdown file resolves to a file next to it (relative links),
    the validation document it cites included."""
    text = md.read_text()
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert "validation.md" in targets
    for rel in set(targets):
        assert not rel.startswith("/") and (md.parent / rel).is_file(), rel


def test_a_report_written_away_from_its_sweeps_keeps_its_figures_and_links_next_to_it(root, tmp_path):
    """write_report with the report outside the sweeps' directory returns the path asked for, and
    puts its figures (figures/ by default) and the validation document it cites next to the
    report, not next to the sweeps. (One sweep: where the files go does not depend on what was
    swept.)"""
    out = tmp_path / "docs" / "reproduction.md"
    assert report.write_report(root / "position", out) == out
    pngs = sorted((out.parent / "figures").glob("reproduction_*.png"))
    assert {p.stem[len("reproduction_"):] for p in pngs} == {"position_radial", "position_films"}
    _check_links(out)
    assert not list((root / "position").glob("*.md")) and not (root / "position" / "figures").exists()


def test_report_keeps_a_validation_md_it_did_not_write(root, tmp_path):
    """A validation.md of the user's own next to the report is never overwritten. (One sweep is
    enough: the copy does not depend on what was swept, and each report draws its figures.)"""
    study = tmp_path / "study"
    shutil.copytree(root / "position", study / "position")
    (study / "validation.md").write_text("my notes")
    report.write_report(study, study / "reproduction.md")
    assert (study / "validation.md").read_text() == "my notes"
    (study / "validation.md").unlink()
    # now a copy of ours, refreshed by the next report (over the first report: overwrite, as --force)
    report.write_report(study, study / "reproduction.md", overwrite=True)
    assert (study / "validation.md").read_text().startswith("<!-- copied here by sqfilm report")


def test_sqfilm_plot_and_report_bad_input(root, tmp_path, assert_one_line_error):
    (tmp_path / "notes.h5").write_text("not hdf5")
    (tmp_path / "empty").mkdir()
    (tmp_path / "file.txt").write_text("x")
    cases = [
        (["plot", str(tmp_path / "missing.h5"), "--out", str(tmp_path / "o")], "no such file"),
        (["plot", str(tmp_path / "notes.h5"), "--out", str(tmp_path / "o")], "not an sqfilm trajectory file"),
        (["plot", str(tmp_path / "empty"), "--out", str(tmp_path / "o")], "holds no sweep"),
        (["plot", str(root / "shape"), "--out", str(tmp_path / "file.txt")], "--out must be a directory"),
        (["plot", str(root / "shape")], "--out"),
        (["report", str(tmp_path / "missing")], "no such directory"),
        (["report", str(tmp_path / "empty"), "--out", str(tmp_path / "r.md")], "holds no sweep"),
        (["report", str(root), "--out", str(tmp_path / "nowhere" / "r.md")], "does not exist"),
    ]
    for args, expected in cases:
        proc = run_sqfilm(args, tmp_path)
        assert_one_line_error(proc, expected)
    assert not (tmp_path / "o").exists() and not (tmp_path / "r.md").exists()
