"""The command line: parses arguments, calls the API, writes files; no physics.

``maglevsim run`` simulates one case at one speed (:mod:`.run`), ``maglevsim sweep`` a range
of speeds (:mod:`.sweep`), ``maglevsim plot`` draws a file (:mod:`.plot`), ``maglevsim
example`` prints a case file (:mod:`.example`), ``maglevsim reproduce`` writes the paper's
figures and the claims report (:mod:`.reproduce`) and ``maglevsim presets`` lists the
published cases. What they share (the error path, the case loader, the common options) is in
:mod:`.common`; the command modules import only that, never each other.

Every user mistake (a value out of range, an unknown key in a case file, an unknown option or
choice, an unreadable case file, an unwritable output directory, an unstable step) ends in one
line ``error: <message>`` on stderr and exit code 2, without a traceback; a simulation that
diverges exits with code 1.
"""

from __future__ import annotations

import os
import sys


def _interrupted() -> None:
    """Ctrl-C before the group runs (while this module imports): one line, exit 130."""
    sys.stderr.write("error: interrupted\n")
    sys.stderr.flush()
    raise SystemExit(130) from None


# The command modules are light: they import the library (numpy's solver, numba, pydantic,
# xarray, matplotlib) inside the command functions, so that `--help` starts at once; an
# interrupt while they import is one line too (and in a command: Group.invoke).
try:
    import click

    from .._version import __version__
    from .common import Group
    from .example import example_command
    from .plot import plot_command
    from .reproduce import reproduce_command
    from .run import DEMO_SPEED, PLOTS, presets_command, run_command
    from .stability import stability_command
    from .study import study_command
    from .sweep import sweep_command
except KeyboardInterrupt:
    _interrupted()

__all__ = ["cli", "main", "DEMO_SPEED", "PLOTS"]


@click.group(cls=Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="maglevsim",
                      message="%(prog)s %(version)s")
def cli() -> None:
    """Maglev vehicle / flexible guideway interaction and ride comfort (after Cai & Chen).

    Every error is one line 'error: ...' on stderr; user mistakes exit with code 2.
    """


for _command in (run_command, presets_command, sweep_command, plot_command, example_command,
                 reproduce_command):
    cli.add_command(_command)
cli.add_command(study_command)
cli.add_command(stability_command)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``maglevsim`` command (exits the process)."""
    os.environ.setdefault("MPLBACKEND", "Agg")  # files only: never open a window
    cli.main(args=argv, prog_name="maglevsim")
