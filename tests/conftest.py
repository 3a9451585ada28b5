"""Shared fixtures: the command line run in this process, and the check that its stderr is clean."""

import contextlib
import io
import re

import pytest

from sphpy import cli as sphpy_cli

#: The one warning a run may print unasked: the course's own dt (CFL 0.98), kept as the
#: course has it (pyproject.toml's filterwarnings lets the same message through).
COURSE_DT_WARNING = re.compile(
    r"sphpy: warning: dt = \S+ s breaks the acoustic condition .*\(CFL number 0\.98\); use a smaller dt"
)


def unexpected_warnings(stderr: str) -> list[str]:
    """The `sphpy: warning:` lines of a run's stderr, but the course's own dt warning."""
    return [
        line for line in stderr.splitlines() if line.startswith("sphpy: warning:") and not COURSE_DT_WARNING.match(line)
    ]


def run_cli(*argv, warns: bool = False):
    """Run `sphpy ARGV...` in this process: (exit code, stdout, stderr).

    cli.main shows warnings as one `sphpy: warning:` line each instead of
    raising them, so pytest's filterwarnings cannot fail a run that warns:
    this does. A test that expects a warning passes warns=True and checks it.
    """
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = sphpy_cli.main([str(a) for a in argv])
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
    if not warns:
        assert not unexpected_warnings(err.getvalue()), err.getvalue()
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="session")
def cli():
    """run_cli: `cli("run", "course", "--frames", 2)` -> (exit code, stdout, stderr)."""
    return run_cli
