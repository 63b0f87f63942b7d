"""The ``sqfilm`` command line: a thin shell over the library, one module per command.

Exit codes:

* 0 — success;
* 1 — the computation failed: a solver failure or an unconverged equilibrium (the run file keeps
  its data and says why), a failed run of a sweep, no figure that could be drawn, or the system
  failing under a command that had started (a full disk, an I/O error);
* 2 — bad input, refused before any work is done and before any file is written: an option or a
  config value out of its range (``--help`` states each), a config or run file that is missing,
  not one or damaged (``--resume`` leaves it untouched), an output that exists (without
  ``--force``), is a directory or a device, lies in a missing or read-only directory, has a name
  too long, is being written by another process or is another of the command's files;
* 3 — an internal error of sqfilm (a bug: please report the command line); ``SQFILM_TRACEBACK=1``
  shows its traceback;
* 130 — interrupted (Ctrl-C), also while starting up; every finished step is kept.

Every error is one line ``sqfilm: error: ...`` on stderr, never a traceback. Every command that
writes files takes ``--force`` and checks its outputs with :mod:`sqfilm.io.outputs` before any work.

This module imports nothing heavy itself: numpy, h5py and the core are loaded inside :func:`main`,
so that Ctrl-C while they load is an interruption like any other.
"""

from __future__ import annotations

import os
import sys
from typing import Optional, Sequence

__all__ = ["main", "build_parser", "add_config_options", "add_pose_options", "add_fall_options", "add_force_option",
           "config_from_args", "join_negative_values", "fail", "InputError", "EXIT_OK", "EXIT_FAILED",
           "EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 3
EXIT_INTERRUPTED = 130

PROG = "sqfilm"


def _fail(message: str, code: int) -> int:
    line = " ".join(str(message).split())  # exactly one line
    try:
        print(f"{PROG}: error: {line}", file=sys.stderr)
        sys.stderr.flush()
    except (OSError, ValueError):  # stderr closed: the exit code still says it
        pass
    return code


def _os_error_text(exc: OSError) -> str:
    what = exc.strerror or type(exc).__name__
    name = exc.filename if exc.filename is not None else None
    if name is not None and exc.filename2 is not None:
        return f"cannot write {exc.filename2} ({name}): {what}"
    return f"{name}: {what}" if name is not None else what


#: OSErrors about the paths the user gave (bad input) rather than a system failing at run time.
_PATH_ERRORS = (PermissionError, FileNotFoundError, NotADirectoryError, IsADirectoryError, FileExistsError)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; returns the exit code (see the module docstring).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (0, 1, 2, 3 or 130).
    """
    try:
        from . import commands  # numpy, the Config, the parsers: may take a moment, may be interrupted

        return commands.run(sys.argv[1:] if argv is None else list(argv))
    except KeyboardInterrupt as exc:
        return _fail(f"interrupted: {exc}" if str(exc) else "interrupted", EXIT_INTERRUPTED)
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_BAD_INPUT
    except MemoryError:
        return _fail("out of memory", EXIT_FAILED)
    except OSError as exc:
        return _fail(_os_error_text(exc), EXIT_BAD_INPUT if isinstance(exc, _PATH_ERRORS) else EXIT_FAILED)
    except Exception as exc:  # a bug: one line all the same, unless asked for the traceback
        if os.environ.get("SQFILM_TRACEBACK"):
            raise
        return _fail(f"internal error ({type(exc).__name__}: {exc}); please report it with the command line",
                     EXIT_INTERNAL)


def __getattr__(name: str):
    # the command-line building blocks, loaded on first use (they import numpy)
    if name in ("build_parser", "join_negative_values"):
        from . import commands

        return getattr(commands, name)
    if name in ("add_config_options", "add_pose_options", "add_fall_options", "add_force_option", "config_from_args",
                "fail", "InputError"):
        from . import options

        return getattr(options, name)
    raise AttributeError(f"module 'sqfilm.cli' has no attribute {name!r}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
