"""The ``sweep``, ``plot`` and ``example`` commands of the command line (:mod:`maglevsim.cli`).

``maglevsim sweep`` runs a case over a range of speeds and writes a netCDF file
(:mod:`maglevsim.io`); ``maglevsim plot`` draws a figure from such a file (or from a single run's
file); ``maglevsim example NAME`` prints a commented case file. Errors follow :mod:`maglevsim.cli`:
one line ``error: ...`` on stderr, exit code 2 for user mistakes.

This module does not import :mod:`maglevsim.cli` at import time (that module imports this one
to register the commands); the helpers it shares are imported inside the commands.
"""

from __future__ import annotations

import difflib
import math
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click
import numpy as np

from . import __version__, presets
from .cli_options import case_options, coupling_option
from .errors import ParameterError, check_choice
from .sweep import sweep as run_sweep

__all__ = ["register_commands", "sweep_command", "plot_command", "example_command",
           "EXAMPLES", "parse_range"]

#: ``maglevsim example NAME``: name -> (case factory, one-line description)
EXAMPLES: dict[str, tuple[Callable[[], Any], str]] = {
    "default": (lambda: presets.cai_chen(n_cars=2, n_magnets=8),
                "the shipped default case: Cai & Chen's Table 1 as printed, 2 cars x 8 "
                "magnets, simply supported 25 m spans"),
    "two-span": (lambda: presets.cai_chen(n_cars=2, n_magnets=8, guideway="two-span"),
                 "Table 1 as printed, 2 cars x 8 magnets, on two-span continuous units "
                 "(2 x 25 m)"),
    "corrected": (lambda: presets.cai_chen_corrected(n_cars=2, n_magnets=8),
                  "Table 1 with its inferred exponent slips fixed (k_p = 1.45e6, k_s = k_v "
                  "= 2.26e5 N/m; an inference, not the paper's values), 2 cars x 8 magnets, "
                  "single spans"),
}

#: sweep-function parameters -> the options of ``maglevsim sweep`` that set them
_SWEEP_OPTIONS = {"workers": "--workers", "address": "--dask", "scheduler": "--dask",
                  "checkpoint": "--checkpoint"}


# ---------------------------------------------------------------------------------- helpers
def parse_range(option: str, text: str) -> np.ndarray:
    """``START:STOP:NUM`` -> ``numpy.linspace(START, STOP, NUM)`` (both ends included).

    ``0 < START < STOP`` and ``NUM >= 2``, or ``START:START:1`` for a single value.

    >>> parse_range("--speed-ratio", "0.1:0.5:5")
    array([0.1, 0.2, 0.3, 0.4, 0.5])
    >>> parse_range("--speed", "1:0.5:10")
    Traceback (most recent call last):
    ...
    maglevsim.errors.ParameterError: --speed='1:0.5:10' is not allowed: expected START:STOP:NUM \
with 0 < START < STOP (STOP=0.5 is below START=1)
    """
    form = "START:STOP:NUM"
    parts = text.split(":")
    if len(parts) != 3:
        raise ParameterError(option, text, f"{form}, three fields separated by ':' "
                             "(for example 0.05:1:20)")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ParameterError(option, text, f"{form} with START and STOP numbers") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ParameterError(option, text, f"{form} with finite START and STOP")
    try:
        num = int(parts[2])
    except ValueError:
        raise ParameterError(option, text, f"{form} with NUM an integer >= 1") from None
    if num < 1:
        raise ParameterError(option, text, f"{form} with NUM an integer >= 1 (NUM={num})")
    if start <= 0.0:
        raise ParameterError(option, text, f"{form} with 0 < START (START={start:g})")
    if stop < start:
        raise ParameterError(option, text, f"{form} with 0 < START < STOP (STOP={stop:g} is "
                             f"below START={start:g})")
    if num == 1 and stop != start:
        raise ParameterError(option, text, f"{form} with NUM >= 2, or START:START:1 for one "
                             "speed")
    if num > 1 and stop == start:
        raise ParameterError(option, text, f"{form} with START < STOP, or START:START:1 for "
                             "one speed")
    if num > 100000:
        raise ParameterError(option, text, f"{form} with NUM <= 100000")
    return np.linspace(start, stop, num)


def _writable_file(option: str, path: Path) -> None:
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


def _rename(exc: ParameterError, given: dict[str, Any]) -> ParameterError:
    from .cli import _as_option

    if exc.name in _SWEEP_OPTIONS:
        value = given.get(exc.name, exc.value)
        value = str(value) if isinstance(value, Path) else value
        return ParameterError(_SWEEP_OPTIONS[exc.name], value, exc.allowed)
    return _as_option(exc, given)


@contextmanager
def _sweep_progress(enabled: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A rich progress bar on stderr; yields the ``progress(done, total)`` callback."""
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

    columns = (TextColumn("sweeping"), BarColumn(), MofNCompleteColumn(),
               TextColumn("speeds"), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("sweeping", total=None)

        def callback(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield callback


def _save_figure(ax, out: Path, option: str) -> None:
    from .cli import _atomic_write

    fig = ax.figure
    try:
        _atomic_write(out, lambda f: fig.savefig(f, format="png", dpi=120))
    except OSError as exc:
        raise ParameterError(option, str(out),
                             f"a writable file ({exc.strerror or exc})") from None
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def _g(x: float) -> str:
    return f"{x:.4g}"


def _print_sweep(sw, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    v = sw.case.vehicle
    title = (f"{label}: {v.n_cars} x {v.n_magnets} magnets, {sw.case.guideway.span_type}, "
             f"{sw.case.guideway.n_modes} modes, {sw.coupling}; v_c = {_g(sw.critical_speed)} "
             f"m/s, y_m = {_g(sw.static_deflection)} m")
    caption = ("Y_g@xi: max |w| / y_m at x/L = xi; a_car, a_magnet: max |acceleration| "
               "(m/s^2); units: guideway units crossed")
    table = Table(title=title, title_justify="left", caption=caption, caption_justify="left")
    table.add_column("v/v_c", justify="right")
    table.add_column("v m/s", justify="right")
    for xi in sw.obs_xi:
        table.add_column(f"Y_g@{xi:g}", justify="right")
    table.add_column("a_car", justify="right")
    table.add_column("a_magnet", justify="right")
    table.add_column("units", justify="right")
    for i in range(len(sw)):
        table.add_row(_g(sw.speed_ratio[i]), _g(sw.speed[i]),
                      *(_g(r) for r in sw.max_deflection_ratio[i]),
                      _g(sw.max_car_acceleration[i]), _g(sw.max_magnet_acceleration[i]),
                      f"{sw.units_simulated[i]}" + ("" if sw.steady_state[i] else " NOT steady"))
    console = Console()
    console.print(table)
    for name, what in (("deflection_ratio", "max deflection / y_m"),
                       ("car_acceleration", "max car-body acceleration"),
                       ("magnet_acceleration", "max magnet acceleration")):
        p = sw.peak(name)
        unit = "" if name == "deflection_ratio" else " m/s^2"
        console.print(f"peak {what}: {_g(p['value'])}{unit} at v/v_c = {_g(p['speed_ratio'])} "
                      f"(v = {_g(p['speed'])} m/s)", highlight=False)


# ---------------------------------------------------------------------------------- sweep
@click.command("sweep")
@case_options
@click.option("--speed-ratio", "ratio_range", metavar="START:STOP:NUM",
              help="NUM speeds from START to STOP (both included) as fractions of the critical "
                   "speed v_c = (pi/L) sqrt(EI/m).")
@click.option("--speed", "speed_range", metavar="START:STOP:NUM",
              help="NUM speeds from START to STOP m/s (both included).")
@coupling_option
@click.option("--out", type=click.Path(path_type=Path), metavar="FILE.nc", required=True,
              help="netCDF file of the sweep (written atomically; 'maglevsim plot' reads it).")
@click.option("--plot", "plot_path", type=click.Path(path_type=Path), metavar="FIG.png",
              help="Also draw max deflection / y_m against v/v_c into FIG.png.")
@click.option("--workers", type=int, default=1, show_default=True, metavar="K",
              help="Run the speeds in K processes (results identical to a serial run).")
@click.option("--dask", "dask_address", metavar="ADDRESS",
              help="Run the speeds on the Dask scheduler at ADDRESS (tcp://host:8786); needs "
                   "maglevsim[dask].")
@click.option("--checkpoint", type=click.Path(file_okay=False, path_type=Path), metavar="DIR",
              help="Keep each finished speed in DIR; rerunning the same sweep skips them.")
def sweep_command(case_file: Path | None, preset: str | None, n_cars: int | None,
                  n_magnets: int | None, guideway: str | None, n_modes: int | None,
                  damping_ratio: float | None, ratio_range: str | None,
                  speed_range: str | None, coupling: str, out: Path, plot_path: Path | None,
                  workers: int, dask_address: str | None, checkpoint: Path | None) -> None:
    """Simulate a case at a range of speeds and write the steady-state metrics to FILE.nc.

    The case is CASE.toml, or --preset, or (neither given) the shipped default case: preset
    cai-chen, 2 cars x 8 magnets, single span. --cars, --magnets, --guideway, --modes and
    --damping-ratio change it. Give exactly one of --speed-ratio and --speed, each as
    START:STOP:NUM (NUM evenly spaced values, both ends included).

    \b
    Examples:
      maglevsim sweep --preset cai-chen --speed-ratio 0.05:1:96 --out sweep.nc --plot y.png
      maglevsim sweep case.toml --speed 20:250:24 --coupling uncoupled --workers 2 \\
          --checkpoint ckpt/ --out sweep.nc
      maglevsim plot sweep.nc --kind car_acceleration --out car.png
    """
    from .cli import _warn, load_cli_case
    from .io import save

    given = {k: v for k, v in (("n_cars", n_cars), ("n_magnets", n_magnets),
                               ("guideway", guideway), ("n_modes", n_modes),
                               ("damping_ratio", damping_ratio), ("coupling", coupling),
                               ("workers", workers), ("address", dask_address),
                               ("scheduler", dask_address), ("checkpoint", checkpoint))
             if v is not None}
    if case_file is not None and preset is not None:
        raise ParameterError("--preset", preset,
                             f"either a case file or --preset, not both (case file "
                             f"{str(case_file)!r} given)")
    if (ratio_range is None) == (speed_range is None):
        from .config import MISSING

        raise ParameterError("--speed-ratio", ratio_range if ratio_range is not None else
                             MISSING, "exactly one of --speed-ratio and --speed "
                             "(START:STOP:NUM)")
    if ratio_range is not None:
        values = parse_range("--speed-ratio", ratio_range)
    else:
        values = parse_range("--speed", speed_range)
    if dask_address is not None and workers != 1:
        raise ParameterError("--workers", workers, "1 with --dask (the Dask cluster sets the "
                             "parallelism)")
    case, label = load_cli_case(case_file, preset, given, n_cars=n_cars, n_magnets=n_magnets,
                                guideway=guideway, n_modes=n_modes,
                                damping_ratio=damping_ratio)
    _writable_file("--out", out)
    if plot_path is not None:
        _writable_file("--plot", plot_path)
    speeds = {"speed_ratio": values} if ratio_range is not None else {"speed": values}
    try:
        with _sweep_progress(sys.stderr.isatty()) as callback:
            sw = run_sweep(case, **speeds, coupling=coupling, workers=workers,
                           scheduler="dask" if dask_address is not None else "processes",
                           address=dask_address, checkpoint=checkpoint, progress=callback)
    except ParameterError as exc:
        raise _rename(exc, given) from None
    n_bad = int(np.sum(~sw.steady_state))
    if n_bad:
        _warn(f"steady state not reached within {case.solver.max_units} units "
              f"(solver.max_units) at {n_bad} of {len(sw)} speeds; their last unit is reported")
    try:
        save(sw, out)
    except OSError as exc:
        raise ParameterError("--out", str(out), f"a writable file ({exc.strerror or exc})") \
            from None
    if plot_path is not None:
        try:
            from .plotting import plot_sweep
        except Exception as exc:  # any failure to import plotting only costs the plot
            _warn(f"{plot_path} not written: maglevsim.plotting could not be imported "
                  f"({type(exc).__name__}: {exc})")
        else:
            _save_figure(plot_sweep(sw, "deflection_ratio"), plot_path, "--plot")
    _print_sweep(sw, label)
    click.echo(f"sweep written to {out}" + (f", plot to {plot_path}" if plot_path else ""))


# ---------------------------------------------------------------------------------- plot
@click.command("plot")
@click.argument("file", metavar="FILE.nc", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--kind", metavar="KIND",
              help="For a sweep file: deflection_ratio (default), car_acceleration, "
                   "magnet_acceleration, comfort. For a single run's file: midspan_deflection "
                   "(default), car_acceleration, magnet_acceleration.")
@click.option("--out", type=click.Path(path_type=Path), metavar="FIG.png", required=True,
              help="PNG file to write.")
def plot_command(file: Path, kind: str | None, out: Path) -> None:
    """Draw a figure from a file written by 'maglevsim sweep' (or maglevsim.io.save)."""
    from .io import load
    from .results import Result

    obj = load(file)
    try:
        from . import plotting
    except Exception as exc:
        raise ParameterError("--kind", kind, "a plot, but maglevsim.plotting could not be "
                             f"imported ({type(exc).__name__}: {exc})") from None
    if isinstance(obj, Result):
        kinds, what, default = plotting.KINDS, "a single run's file", "midspan_deflection"
    else:
        kinds, what, default = plotting.SWEEP_KINDS, "a sweep file", "deflection_ratio"
    kind = default if kind is None else kind
    if kind not in kinds:
        close = difflib.get_close_matches(kind, list(kinds), n=1)
        raise ParameterError("--kind", kind, "one of " + ", ".join(repr(k) for k in kinds)
                             + f" for {what}" + (f" (did you mean {close[0]!r}?)" if close
                                                 else ""))
    _writable_file("--out", out)
    if isinstance(obj, Result):
        ax = plotting.plot_result(obj, kind)
    else:
        ax = plotting.plot_sweep(obj, kind)
    _save_figure(ax, out, "--out")
    click.echo(f"{kind} plot written to {out}")


# ---------------------------------------------------------------------------------- example
def example_toml(name: str) -> str:
    """The commented case file of ``maglevsim example NAME``."""
    from .config import case_to_toml

    factory, description = EXAMPLES[check_choice("NAME", name, EXAMPLES)]
    case = factory()
    words = f"maglevsim example case {name!r}: {description}.".split()
    lines, line = [], "#"
    for word in words:
        if len(line) + 1 + len(word) > 95:
            lines.append(line)
            line = "#"
        line += " " + word
    lines.append(line)
    lines += [
        "#",
        f"# Written by maglevsim {__version__}: maglevsim example {name} > {name}.toml",
        "# Every value is explicit (SI units; per-magnet values are those of ONE magnet). Edit",
        "# it, then:",
        f"#   maglevsim run {name}.toml --speed-ratio 0.5",
        f"#   maglevsim sweep {name}.toml --speed-ratio 0.05:1:20 --out {name}-sweep.nc",
        "# A case file may also start from a preset: preset = \"cai-chen\" with a",
        "# [preset_options] table (n_cars, n_magnets, guideway), values below overriding it.",
        "",
    ]
    return "\n".join(lines) + "\n" + case_to_toml(case)


@click.command("example")
@click.argument("name", metavar="NAME")
def example_command(name: str) -> None:
    """Print a commented case file to stdout; NAME is one of: default, two-span, corrected.

    \b
    Example:
      maglevsim example two-span > two-span.toml
    """
    click.echo(example_toml(name), nl=False)


def register_commands(group: click.Group) -> None:
    """Add ``sweep``, ``plot`` and ``example`` to the ``maglevsim`` command group."""
    for command in (sweep_command, plot_command, example_command):
        group.add_command(command)
