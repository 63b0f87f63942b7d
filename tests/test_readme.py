"""Every command in README.md runs as written.

The commands are read from the README's code blocks (indented blocks of ``.venv/bin/...`` and
``bash ...`` lines, ``&&`` chains split, comments dropped, and the fenced ``python`` blocks) and run
in order in one scratch directory, so that later commands find the files earlier ones wrote (a
resume its run, ``plot``/``report`` the study, ``export``/``movie`` the fall). ``.venv/bin/sqfilm``
is this interpreter's ``-m sqfilm`` and ``.venv/bin/python`` this interpreter: the suite runs in
the environment the README's ``scripts/install.sh`` builds.

Where the README's default would take minutes, options are appended and nothing else changed;
:data:`APPENDED` lists them with the reason. Three commands are not run here, for the reasons in
:data:`NOT_RUN`.
"""

import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: A coarse mesh (edge 0.25 instead of 0.08) and eight times the paper's step (epsilon 0.01): a
#: fall of about 80 steps instead of 625, a few seconds, through the same code.
SMALL = ["--edge", "0.25", "--epsilon", "0.01"]

#: Options appended to a README command (keyed by the command as written, without its comment).
APPENDED = {
    ".venv/bin/sqfilm run --out fall.h5": SMALL,
    ".venv/bin/sqfilm run --lam 10 --phi0 0.2pi --out tilted.h5": SMALL,
    ".venv/bin/sqfilm run --snapshot-every 50 --out film.h5": SMALL,
    # 371 poses: the coarse mesh and a step of 0.05 instead of 0.01 (75 poses)
    ".venv/bin/sqfilm probe --lam 10 --z-from 6.2 --z-to 2.5 --dz 0.01 --out probe.h5": ["--edge", "0.25", "--dz", "0.05"],
    ".venv/bin/sqfilm run --films 6 --bubble-length 5 --out foam.h5": SMALL,
    # studies of 10, 38, 24, 200, 16 and 108 runs: one run of each (plot and report then draw and
    # judge what they can, and say what is missing)
    ".venv/bin/sqfilm sweep shape --out study/shape": SMALL + ["--select", "lam10", "--workers", "1"],
    ".venv/bin/sqfilm sweep orientation --out study/orientation": SMALL + ["--select", "diagonal", "--workers", "1"],
    ".venv/bin/sqfilm sweep position --out study/position": SMALL + ["--select", "sphere_r0.125", "--workers", "1"],
    ".venv/bin/sqfilm sweep random --n 200 --out study/random": SMALL + ["--select", "random_0000", "--workers", "1"],
    ".venv/bin/sqfilm sweep tube --out study/tube": SMALL + ["--select", "sphere_rc3_L5", "--workers", "1"],
    ".venv/bin/sqfilm sweep foam --out study/foam": SMALL + ["--select", "short_sphere", "--workers", "1"],
    ".venv/bin/sqfilm equilibrium --lam 2 --z0 4.5 --contact-angle 120deg": ["--edge", "0.25"],
    # 18 runs: one that passes the film
    ".venv/bin/sqfilm sweep wetting --out study/wetting": SMALL + ["--select", "sphere_theta060", "--workers", "1"],
    ".venv/bin/sqfilm equilibrium --lam 2 --axes 0.7,0.7,1.4 --theta0 pi/6 --z0 4.5": ["--edge", "0.25"],
    # 27 runs: the sphere of the study, on a mesh fine enough for the study's flattest spheroid
    # (every semi-axis at least 2 edges: c = 0.30 at c/a = 0.25), which is checked before one is picked
    ".venv/bin/sqfilm sweep aspect --out study/aspect": ["--edge", "0.14", "--epsilon", "0.01", "--select",
                                                          "aspect1.00_vertical", "--workers", "1"],
}

#: README commands not run here, and why.
NOT_RUN = {
    "bash scripts/install.sh": "installs the system packages and .venv; CI (.ci/run) runs it before this suite, "
                               "which cannot run without it",
    "bash scripts/test.sh": "the test suites themselves, this one among them (CI runs it)",
    ".venv/bin/python -m sphinx -W -b html docs/api docs/_build/html":
        "scripts/test.sh builds the API pages with this command after this suite (-q added, the same "
        "warnings as errors): a second build here would double its 25 s; "
        "test_the_api_pages_command_is_the_one_the_test_script_runs holds the two alike",
}

#: Commands the README says to interrupt with Ctrl-C: they get SIGINT once their file has rows.
INTERRUPTED = {".venv/bin/sqfilm run --lam 10 --phi0 0.2pi --out tilted.h5"}


def readme_commands(text: str) -> list:
    """``[("shell", command) | ("python", code)]`` in README order.

    Shell commands are the lines of indented code blocks (four spaces or more, outside fenced
    blocks); every such line must be a command (``.venv/bin/...`` or ``bash ...``), so that none
    is skipped unseen.
    """
    commands, fence, block = [], None, []
    for line in text.splitlines():
        stripped = line.strip()
        if fence is not None:
            if stripped.startswith("```"):
                if fence == "python":
                    commands.append(("python", "\n".join(block)))
                fence, block = None, []
            else:
                block.append(line)
            continue
        if stripped.startswith("```"):
            fence = stripped[3:].strip() or "text"
            continue
        if line.startswith("    ") and stripped:
            code = " ".join(shlex.split(stripped, comments=True))
            assert code.startswith((".venv/bin/", "bash ")), f"a README code line that is not a command: {line!r}"
            commands += [("shell", part.strip()) for part in code.split(" && ")]
    return commands


def _argv(command: str) -> list:
    words = shlex.split(command)
    program, rest = words[0], words[1:]
    if program == ".venv/bin/sqfilm":
        return [sys.executable, "-m", "sqfilm", *rest]
    if program == ".venv/bin/python":
        return [sys.executable, *rest]
    raise AssertionError(f"no way to run {command!r}")


import sqfilm  # noqa: E402


def _env():
    env = dict(os.environ)
    python = str(Path(sqfilm.__file__).resolve().parent.parent)  # the sqfilm under test, with its core
    env["PYTHONPATH"] = os.pathsep.join([python] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def _interrupt(argv, cwd: Path, out: Path):
    """Run ``argv``, press Ctrl-C (SIGINT) once ``out`` holds three rows; (returncode, stdout, stderr)."""
    from sqfilm.io.h5io import load

    proc = subprocess.Popen(argv, cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
            try:
                if len(load(out)["trajectory"]["step"]) >= 3:
                    proc.send_signal(signal.SIGINT)
                    break
            except (OSError, ValueError, KeyError):  # not created yet, or caught mid-write
                continue
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc.returncode, stdout, stderr


def test_the_readme_lists_what_this_test_expects():
    """The README's commands include every command this test appends options to or interrupts (no
    stale entry), and every command not run here has its reason."""
    commands = [c for kind, c in readme_commands(README.read_text(encoding="utf-8")) if kind == "shell"]
    assert set(APPENDED) <= set(commands), set(APPENDED) - set(commands)
    assert INTERRUPTED <= set(commands) and set(NOT_RUN) <= set(commands)
    assert len(commands) >= 20


def test_the_api_pages_command_is_the_one_the_test_script_runs():
    """The README's documentation build, not run by the test below, is the build scripts/test.sh
    runs (CI's test command): the same words, up to the script's -q (quiet)."""
    (build,) = [c for kind, c in readme_commands(README.read_text(encoding="utf-8"))
                if kind == "shell" and "-m sphinx" in c]
    assert build in NOT_RUN
    script = (ROOT / "scripts" / "test.sh").read_text(encoding="utf-8")
    runs = [" ".join(w for w in shlex.split(line) if w != "-q") for line in script.splitlines()
            if "-m sphinx" in line and not line.lstrip().startswith("#")]
    assert runs == [build], (runs, build)


def test_every_readme_command_runs_as_written(tmp_path):
    """Each README command exits 0 (the interrupted one 130, with its file kept as status stopped,
    before its resume finishes it as detached); one failing command fails the test, naming it."""
    from sqfilm.io.h5io import load

    failures, ran = [], []
    for kind, command in readme_commands(README.read_text(encoding="utf-8")):
        if kind == "python":
            argv = [sys.executable, "-c", command]
            label = "python block: " + command.strip().splitlines()[0]
        elif command in NOT_RUN:
            continue
        else:
            argv = _argv(command) + APPENDED.get(command, [])
            label = command
        if command in INTERRUPTED:
            out = tmp_path / shlex.split(command)[shlex.split(command).index("--out") + 1]
            code, stdout, stderr = _interrupt(argv, tmp_path, out)
            if code != 130 or load(out)["status"] != "stopped":
                failures.append(f"{label}: exit {code}, status {load(out)['status'] if out.exists() else '-'}; "
                                f"{stderr.strip()[-300:]}")
            ran.append(label)
            continue
        proc = subprocess.run(argv, cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=900)
        ran.append(label)
        if proc.returncode != 0:
            failures.append(f"{label}: exit {proc.returncode}; {proc.stderr.strip()[-500:]}")
    assert not failures, "\n".join(failures)
    assert load(tmp_path / "tilted.h5")["status"] == "detached"  # the resume finished the interrupted run
    assert len(ran) >= 18
