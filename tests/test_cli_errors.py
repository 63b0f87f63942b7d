"""The command line never shows a traceback: Ctrl-C while it starts up is exit 130 with one line, a
failure of the system under a running command one line with exit 1, a bug one line with exit 3
(its traceback only when asked for), and every command's --help exits 0 and offers --force if it
writes files."""

import argparse
import errno
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sqfilm import cli

import sqfilm  # noqa: E402

#: the directory holding the sqfilm this interpreter imports (the installed package, or the source
#: tree on PYTHONPATH): subprocesses must run the same one, with its compiled core
PYTHON_DIR = Path(sqfilm.__file__).resolve().parent.parent

# A startup hook: a real SIGINT sent to the process the moment it starts importing `module`, as
# Ctrl-C pressed while the command loads numpy or h5py.  Ctrl-C at a terminal reaches a foreground
# process; a suite run from a background job (`cmd &` in a script) starts every process with
# SIGINT ignored, so the hook first gives the process a foreground one's SIGINT.
_CTRL_C_AT_IMPORT = textwrap.dedent("""
    import os, signal, sys

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {{signal.SIGINT}})

    class CtrlC:
        def find_spec(self, name, path=None, target=None):
            if name == {module!r}:
                sys.meta_path.remove(self)
                os.kill(os.getpid(), signal.SIGINT)
            return None

    sys.meta_path.insert(0, CtrlC())
""")


@pytest.mark.parametrize("module", ["numpy", "h5py"])
@pytest.mark.parametrize("entry", ["python -m sqfilm", "console script"])
def test_ctrl_c_while_starting_up_is_exit_130_in_one_line(tmp_path, module, entry):
    (tmp_path / "sitecustomize.py").write_text(_CTRL_C_AT_IMPORT.format(module=module))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(PYTHON_DIR)]))
    args = ["run", "--lam", "2", "--out", str(tmp_path / "r.h5"), "--quiet"]
    if entry == "python -m sqfilm":
        command = [sys.executable, "-m", "sqfilm", *args]
    else:  # what the installed `sqfilm` script does
        command = [sys.executable, "-c", "import sys; from sqfilm.cli import main; sys.exit(main())", *args]
    proc = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.splitlines() == ["sqfilm: error: interrupted"], proc.stderr
    assert not (tmp_path / "r.h5").exists()


def test_a_bug_is_one_line_exit_3_and_its_traceback_on_request(monkeypatch, capsys):
    from sqfilm.cli import equilibrium

    def broken(args):
        raise TypeError("an unexpected type deep inside")

    monkeypatch.setattr(equilibrium, "run", broken)  # the parser, built by main, takes this handler
    code = cli.main(["equilibrium"])
    out, err = capsys.readouterr()
    assert code == 3 and err.splitlines() == [
        "sqfilm: error: internal error (TypeError: an unexpected type deep inside); please report it with the "
        "command line"]
    monkeypatch.setenv("SQFILM_TRACEBACK", "1")
    with pytest.raises(TypeError, match="deep inside"):
        cli.main(["equilibrium"])


def test_a_full_disk_while_writing_is_one_line_exit_1(tmp_path, monkeypatch, capsys):
    """An OSError of the system (not of the paths given) under a command that had started: one line
    naming the file, exit 1; no half file left (the figure is written under a temporary name)."""
    import matplotlib.figure

    from test_outputs import synthetic_run

    def full(self, fname, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(fname))

    synthetic_run(tmp_path / "run.h5")
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", full)
    code = cli.main(["plot", str(tmp_path / "run.h5"), "--out", str(tmp_path / "figs")])
    out, err = capsys.readouterr()
    assert code == 1, err
    assert len(err.splitlines()) == 1 and "No space left on device" in err and "Traceback" not in err
    assert not any(p.is_file() for p in (tmp_path / "figs").iterdir())


def _subcommands():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


WRITERS = {"run", "probe", "equilibrium", "export", "movie", "plot", "report", "sweep"}


def test_every_writing_command_offers_force():
    """--force, documented in each --help, on every command that writes files."""
    for name, parser in _subcommands().items():
        flags = {s for a in parser._actions for s in a.option_strings}
        assert ("--force" in flags) == (name in WRITERS), name
        if name in WRITERS:
            help_text = " ".join(parser.format_help().split())
            assert "--force" in help_text and "an existing file is an error" in help_text, name


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_help_exits_0(name, capsys):
    assert cli.main([name, "--help"]) == 0
    assert "usage: sqfilm" in capsys.readouterr().out


def test_figure_notes_go_to_the_stderr_of_the_moment(monkeypatch):
    """The figures' notes reach the sys.stderr current when they are logged, also after the stream
    current at the first command was replaced and closed (a second command in one process, or a
    test's capture): no logging traceback, the note in the new stream."""
    import io
    import logging

    from sqfilm.cli.plot import notes_to_stderr

    first = io.StringIO()
    monkeypatch.setattr(sys, "stderr", first)
    notes_to_stderr()
    first.close()
    second = io.StringIO()
    monkeypatch.setattr(sys, "stderr", second)
    notes_to_stderr()  # a second command: still one handler
    logging.getLogger("sqfilm.figures").info("note: a figure was skipped")
    assert second.getvalue() == "note: a figure was skipped\n"


def test_a_command_line_starts_without_scipy_spatial():
    """Loading the command line (every subcommand's module) and sqfilm does not import
    scipy.spatial, whose import is half a second of every command's start; the rotation helpers
    import it where they need it (Euler angles of a matrix, random rotations)."""
    probe = "import sys, sqfilm, sqfilm.cli.commands; print(sorted(m for m in sys.modules if m.startswith('scipy.spatial')))"
    env = dict(os.environ, PYTHONPATH=str(PYTHON_DIR))
    proc = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]", proc.stdout
