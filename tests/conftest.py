"""Shared test helpers."""

import pytest


def _assert_one_line_error(proc, expected):
    """A CLI error: exit code 2, exactly one 'sqfilm: error: ...' line naming `expected`."""
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("sqfilm: error: ")
    assert expected in lines[0]


@pytest.fixture(name="assert_one_line_error")
def assert_one_line_error_fixture():
    return _assert_one_line_error


#: A short real fall for the tests of what a run file gives a user (info, the ParaView series, the
#: movie): the flat lam = 10 cube on a coarse mesh (edge 0.2) with four times the paper's step
#: (epsilon 0.005): 161 steps, attached at step 7, detached at step 160, snapshots every 20 steps
#: (9 of them); about 5 s.
SMALL_FALL_ARGS = ["--lam", "10", "--edge", "0.2", "--epsilon", "0.005", "--snapshot-every", "20"]


@pytest.fixture(scope="session")
def small_fall(tmp_path_factory):
    """The path of a run file written by ``sqfilm run`` (SMALL_FALL_ARGS), detached normally."""
    import subprocess
    import sys

    directory = tmp_path_factory.mktemp("small_fall")
    proc = subprocess.run([sys.executable, "-m", "sqfilm", "run", *SMALL_FALL_ARGS, "--out", "fall.h5", "--quiet"],
                          capture_output=True, text=True, cwd=directory, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return directory / "fall.h5"


def _markdown_table(text, heading):
    """The rows (lists of stripped cells; escaped pipes kept inside their cell) of the first table
    after the line ``heading`` of a markdown text, header row first; AssertionError if none."""
    import re

    lines = text.splitlines()
    assert heading in lines, heading
    rows = []
    for line in lines[lines.index(heading) + 1:]:
        if line.startswith("#"):
            break
        if line.startswith("|"):
            if not line.startswith("|---"):
                rows.append([c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]])
        elif rows:
            break
    assert rows, f"no table under {heading}"
    return rows


@pytest.fixture(name="markdown_table")
def markdown_table_fixture():
    return _markdown_table
