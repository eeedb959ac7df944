"""What the commands share: the error path, the case loader, common options, file checks.

Every user mistake (a value out of range, an unknown key in a case file, an unknown option or
choice, an unreadable case file, an unwritable output) ends in one line ``error: <message>`` on
stderr and exit code 2, without a traceback; a simulation that diverges and a write that fails
(disk full, ``> /dev/full``: the line names the file or "standard output") exit with code 1,
Ctrl-C with 130 (:class:`Group`). A :class:`~maglevsim.errors.ParameterError` raised by the
library names the library's parameter (``n_modes``); the commands rename it after the option
that set it in one call, ``exc.renamed(option_names(given))`` (``--modes``).
"""

from __future__ import annotations

import errno
import os
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import click

from ..errors import MaglevsimError, ParameterError, SimulationDiverged
from ..files import atomic_write
from ..model import params, presets
from ..solver.schemes import SCHEMES  # the registry only: no numba

__all__ = ["Group", "Interrupted", "WriteError", "error", "warn", "import_plotting",
           "OPTION_NAMES", "option_names", "load_cli_case", "check_case_source", "case_options",
           "coupling_option", "write_file", "out_error", "has_passage_table", "write_texts",
           "write_netcdf", "write_figures", "prepare_out", "writable_file", "save_figure",
           "figure_format", "FIGURE_FORMATS", "fmt", "compile_notice", "points_progress"]

#: library parameter names -> the options that set them
OPTION_NAMES = {
    "n_cars": "--cars",
    "n_magnets": "--magnets",
    "guideway": "--guideway",
    "n_modes": "--modes",
    "damping_ratio": "--damping-ratio",
    "dt": "--dt",
    "speed": "--speed",
    "speed_ratio": "--speed-ratio",
    "coupling": "--coupling",
}


# ---------------------------------------------------------------------------------- errors
def error(message: str, code: int) -> None:
    """Print ``error: message`` as one line on stderr and exit with ``code``."""
    click.echo("error: " + " ".join(str(message).split()), err=True)
    sys.exit(code)


def warn(message: str) -> None:
    """Print ``warning: message`` as one line on stderr."""
    click.echo("warning: " + " ".join(str(message).split()), err=True)


def import_plotting(module: str, what: str) -> Any | None:
    """``maglevsim.plotting.<module>`` (the package for ``""``), or ``None`` after one line
    ``warning: <what> not written: ...``: a failure to import plotting only costs the plots."""
    import importlib

    name = "maglevsim.plotting" + (f".{module}" if module else "")
    try:
        return importlib.import_module(name)
    except Exception as exc:  # noqa: BLE001 - any failure to import plotting costs the plots
        warn(f"{what} not written: maglevsim.plotting could not be imported "
             f"({type(exc).__name__}: {exc})")
        return None


def write_texts(out: Path, files) -> list[Path]:
    """Write each ``(file name, text)`` of ``files`` into ``out`` (UTF-8, atomically:
    :func:`write_file`, whose :class:`WriteError` names the file). Returns the files."""
    written = []
    for fname, text in files:
        write_file(out / fname, lambda f, c=text: f.write(c.encode("utf-8")))  # type: ignore[misc]
        written.append(out / fname)
    return written


def write_netcdf(path: Path, save: Callable[[Path], object]) -> Path:
    """``save(path)`` (one of :mod:`maglevsim.io`'s writers); an ``OSError`` is a
    :class:`WriteError` naming the file. Returns ``path``."""
    try:
        save(path)
    except OSError as exc:
        raise WriteError(path, exc) from None
    return path


def write_figures(out: Path, figures: Iterator[tuple[str, Callable[[], Any]]]) -> list[Path]:
    """Draw and write each ``(file name, draw)`` of ``figures`` into ``out`` as PNG (120 dpi):
    ``draw()`` returns an Axes; a failure to draw costs that figure only (one warning line),
    a failure to write is :func:`write_file`'s :class:`WriteError` naming the file. Returns
    the files written."""
    import matplotlib.pyplot as plt

    written = []
    for fname, draw in figures:
        try:
            fig = draw().figure
        except Exception as exc:  # noqa: BLE001 - a failed plot costs that plot only
            warn(f"{fname} not written: plotting failed ({type(exc).__name__}: {exc})")
            continue
        try:
            write_file(out / fname, lambda f, fig=fig: fig.savefig(f, format="png", dpi=120))  # type: ignore[misc]
        finally:
            plt.close(fig)
        written.append(out / fname)
    return written


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """:func:`warnings.showwarning` for the CLI: ``warning: message``, one line."""
    warn(str(message))


class Interrupted(click.ClickException):
    """Ctrl-C: ``error: interrupted ...``, exit code 130 (128 + SIGINT)."""

    exit_code = 130

    @classmethod
    def with_checkpoint(cls, done: int, total: int, unit: str,
                        checkpoint: Path | None) -> Interrupted:
        """``interrupted``, and with a checkpoint directory how much of the work it keeps."""
        kept = ""
        if checkpoint is not None:
            kept = (f"; {done} of {total} {unit} are kept in {checkpoint} (rerun the same "
                    "command to resume)")
        return cls("interrupted" + kept)


class WriteError(click.ClickException):
    """An output could not be written (``path`` None: standard output); exit code 1."""

    exit_code = 1

    def __init__(self, path: str | os.PathLike | None, exc: OSError) -> None:
        what = "standard output" if path is None else str(path)
        super().__init__(f"cannot write {what} ({exc.strerror or exc})")
        self.path = path


#: the errors of a write whose file cannot take the data (the output, not the program, is wrong)
_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EPIPE, errno.EROFS,
                 errno.EBADF}


def _silence_stdout() -> None:
    """Point file descriptor 1 at /dev/null, so that the interpreter's last flush of what is
    still buffered succeeds (no "Exception ignored ... BrokenPipeError" at exit)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - stdout closed/replaced
        pass


def _stdout_fails() -> bool:
    """Whether standard output cannot be written (flushing what it holds raises)."""
    try:
        sys.stdout.flush()
    except (OSError, ValueError):
        return True
    return False


def _os_error(exc: OSError) -> None:
    """An OSError that reached the top: a failing output (one line, exit 1) or a bug."""
    # a write to a file names it (files.atomic_write); what names nothing is standard output
    if exc.filename is None and (exc.errno in _WRITE_ERRNOS or _stdout_fails()):
        _silence_stdout()
        if isinstance(exc, BrokenPipeError):  # `maglevsim run --json | head -c1`: quietly
            sys.stderr = open(os.devnull, "w")
            sys.exit(1)
        error(str(WriteError(None, exc).message), 1)
    if exc.filename is not None:  # an environment error, not a bug: no traceback
        if exc.errno in _WRITE_ERRNOS:
            error(str(WriteError(exc.filename, exc).message), 1)
        error(f"{exc.filename}: {exc.strerror or exc}", 1)
    raise exc


class Group(click.Group):
    """A group whose every failure is one ``error:`` line: click's usage errors (exit 2, with
    a pointer to ``--help``), :class:`ParameterError` (exit 2), other maglevsim errors such
    as :class:`SimulationDiverged` (exit 1), a failing write of an output file or of standard
    output (:class:`WriteError`, exit 1) and Ctrl-C (:class:`Interrupted`, exit 130)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:  # before click turns it into Abort (and an empty line)
            raise Interrupted("interrupted") from None

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True,
             **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, **extra)
        # a Python warning (a recomputed checkpoint, a plausibility note) is one line too
        warnings.showwarning = _show_warning
        try:
            rv = super().main(args, prog_name, complete_var, False, **extra)
            sys.stdout.flush()  # a full disk shows here (output to a file is block-buffered)
        except click.exceptions.NoArgsIsHelpError as exc:
            exc.show()
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            hint = ""
            ctx = getattr(exc, "ctx", None)
            if isinstance(exc, click.UsageError) and ctx is not None:
                hint = f" (see '{ctx.command_path} --help')"
            error(exc.format_message() + hint, exc.exit_code)
        except click.Abort as exc:
            if isinstance(exc.__context__, KeyboardInterrupt):
                error("interrupted", 130)
            error("aborted", 1)
        except KeyboardInterrupt:
            error("interrupted", 130)
        except ParameterError as exc:
            error(str(exc), 2)
        except SimulationDiverged as exc:
            error(f"simulation diverged: {exc}", 1)
        except MaglevsimError as exc:  # pragma: no cover - no other kinds are raised yet
            error(str(exc), 1)
        except OSError as exc:
            _os_error(exc)
        sys.exit(rv if isinstance(rv, int) else 0)


def option_names(given: Mapping[str, Any],
                 options: Mapping[str, str] = OPTION_NAMES) -> dict[str, str]:
    """The renaming for :meth:`ParameterError.renamed`: each parameter given -> its option.

    ``given`` holds the parameters set on the command line; ``dt`` not given there came from
    the case, so it is named ``solver.dt``.

    >>> option_names({"n_modes": 0})
    {'dt': 'solver.dt', 'n_modes': '--modes'}
    """
    names = {"dt": "solver.dt"}
    names.update({key: options[key] for key in given if key in options})
    return names


# ---------------------------------------------------------------------------------- cases
def check_case_source(case_file: Path | None, preset: str | None) -> None:
    """Refuse a case file together with ``--preset``."""
    if case_file is not None and preset is not None:
        raise ParameterError("--preset", preset,
                             f"either a case file or --preset, not both (case file "
                             f"{str(case_file)!r} given)")


def load_cli_case(case_file: Path | None, preset: str | None, given: dict[str, Any],
                  **overrides: Any) -> tuple[Any, str]:
    """The case of a command: CASE.toml, ``--preset`` or the shipped default, with overrides.

    Parameters
    ----------
    case_file : Path, optional
        The case file argument.
    preset : str, optional
        ``--preset``.
    given : dict
        The library parameters set on the command line (their errors name the option).
    **overrides
        Passed to :func:`maglevsim.config.overrides.apply_overrides`; with ``--preset``,
        ``n_cars``
        and ``n_magnets`` default to :data:`PRESET_SHAPE`.

    Returns
    -------
    case : Case
    label : str
        How the case is named in the output.
    """
    from ..config.overrides import apply_overrides, default_case

    if preset is not None:  # a preset has the default case's shape unless told otherwise
        for i, key in enumerate(("n_cars", "n_magnets")):
            if overrides.get(key) is None:
                overrides[key] = PRESET_SHAPE[i]
    try:
        if preset is not None:
            case = presets.get(preset)
            label = preset
        elif case_file is not None:
            from ..config.case import load_case  # pydantic: only for a case file

            case = load_case(case_file)
            label = str(case_file)
        else:  # the shipped default case: known valid, read without pydantic (start-up)
            plain = default_case()
            if plain is None:  # a default file that needs the schema
                from ..config.case import load_case
                from ..config.overrides import default_case_path

                plain = load_case(default_case_path())
            case = plain
            label = "default case"
        case = apply_overrides(case, **overrides)
    except ParameterError as exc:
        raise exc.renamed(option_names(given)) from None
    if case.name and case.name != label:
        label = f"{label} ({case.name})"
    return case, label


#: (cars, magnets per car) of ``--preset NAME`` without ``--cars`` / ``--magnets``, in every
#: command: the shipped default case's (``data/cases/default.toml``), so that ``maglevsim run``
#: and ``maglevsim run --preset cai-chen-corrected`` simulate the same vehicle (checked by a
#: test)
PRESET_SHAPE = (2, 8)

_CASE_DECORATORS = (
    click.argument("case_file", metavar="[CASE.toml]", required=False,
                   type=click.Path(dir_okay=False, path_type=Path)),
    click.option("--preset", type=click.Choice(list(presets.PRESETS)),
                 help="Start from a published case instead of a case file (default "
                      f"{PRESET_SHAPE[0]} cars x {PRESET_SHAPE[1]} magnets, single span, as the "
                      "default case; --cars/--magnets change it)."),
    click.option("--cars", "n_cars", type=int, metavar="M", help="Number of cars."),
    click.option("--magnets", "n_magnets", type=int, metavar="N",
                 help="Magnets per car; per-magnet masses and suspension constants are "
                      "rescaled so that each car's totals stay the same."),
    click.option("--guideway", type=click.Choice(list(params.SPAN_TYPES)),
                 help="Guideway unit."),
    click.option("--modes", "n_modes", type=int, metavar="n", help="Guideway modes per unit."),
    click.option("--damping-ratio", type=float, metavar="z",
                 help="Guideway modal damping ratio, in [0, 1)."),
)

#: ``--coupling`` with its choices and default
coupling_option = click.option("--coupling", type=click.Choice(list(SCHEMES)),
                               default="coupled", show_default=True,
                               help="Vehicle-guideway coupling scheme.")


def case_options(f: Callable) -> Callable:
    """Add ``[CASE.toml] --preset --cars --magnets --guideway --modes --damping-ratio``."""
    for deco in reversed(_CASE_DECORATORS):
        f = deco(f)
    return f


def compile_notice() -> None:
    """One line on stderr when the next run compiles the solver's kernels (numba's cache holds
    none for the current sources): what is happening, about how long, where the cache is."""
    from ..solver import _cache

    if _cache.kernels_cached() is False:
        click.echo(f"note: compiling the solver kernels on first use (about "
                   f"{_cache.COMPILE_SECONDS} s, once; cached in {_cache.cache_dir()})",
                   err=True)


# ---------------------------------------------------------------------------------- files
def has_passage_table(case_file: Path | None) -> bool:
    """Whether ``case_file`` has a ``[passage]`` table (False if it cannot be read: the case
    loader then reports the file's problem); ``run`` and ``sweep`` then run single passages."""
    import tomllib

    if case_file is None:
        return False
    try:
        return "passage" in tomllib.loads(Path(case_file).read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return False


def write_file(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    """Write ``path`` through a temporary file in the same directory (:func:`atomic_write`).

    Raises
    ------
    WriteError
        Naming ``path``, when it cannot be written (disk full, no permission).
    """
    try:
        atomic_write(path, write)
    except OSError as exc:
        raise WriteError(path, exc) from None


def out_error(option: str, out: Path, exc: OSError) -> ParameterError:
    """``--out`` is not a writable directory (``exc`` says why)."""
    return ParameterError(option, str(out),
                          f"a writable directory ({exc.strerror or exc}"
                          + (f": {exc.filename}" if exc.filename else "") + ")")


def prepare_out(out: Path, option: str = "--out") -> None:
    """Make the output directory ``out`` and check that files can be created in it."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = tempfile.TemporaryFile(dir=out)
        probe.close()
    except OSError as exc:
        raise out_error(option, out, exc) from None


def writable_file(option: str, path: Path) -> None:
    """Refuse ``path`` unless a file can be created there (its directory is made if missing)."""
    if path.is_dir():
        raise ParameterError(option, str(path), "a file path, not a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.TemporaryFile(dir=path.parent)
        probe.close()
    except OSError as exc:
        raise ParameterError(option, str(path), "a file in a writable directory "
                             f"({exc.strerror or exc}"
                             + (f": {exc.filename}" if exc.filename else "") + ")") from None


#: figure formats by file suffix (``maglevsim plot --out``, ``sweep --plot``)
FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def figure_format(option: str, out: Path) -> str:
    """The format of the figure file ``out`` from its suffix; refuse any other suffix."""
    fmt_ = FIGURE_FORMATS.get(out.suffix.lower())
    if fmt_ is None:
        raise ParameterError(option, str(out), "a file name ending in "
                             + ", ".join(FIGURE_FORMATS) + " (the format is the suffix's)")
    return fmt_


def save_figure(ax, out: Path, option: str, dpi: float = 120) -> None:
    """Write the figure of ``ax`` to ``out`` in the format of its suffix and close it.

    PNG at ``dpi``; PDF and SVG are vector (``dpi`` only for embedded images), PDFs with
    TrueType fonts embedded (``pdf.fonttype = 42``), SVG text as paths.
    """
    fig = ax.figure
    try:
        fmt_ = figure_format(option, out)
        import matplotlib

        with matplotlib.rc_context({"pdf.fonttype": 42, "ps.fonttype": 42}):
            write_file(out, lambda f: fig.savefig(f, format=fmt_, dpi=dpi))
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def fmt(x: float) -> str:
    """A number in four significant digits, for tables."""
    return f"{x:.4g}"


@contextmanager
def points_progress(enabled: bool, label: str,
                    unit: str) -> Iterator[Callable[[int, int], None] | None]:
    """A rich progress bar with ETA on stderr (``label``, done/total ``unit``); yields the
    ``progress(done, total)`` callback of :func:`maglevsim.batch.sweep.run_points` (None when
    disabled)."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (TextColumn(label), BarColumn(), MofNCompleteColumn(), TextColumn(unit),
               TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(label, total=None)

        def callback(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield callback
