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
