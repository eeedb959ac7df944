"""``maglevsim sweep``: one case over a range of speeds, written to a netCDF file.

The file is written by :mod:`maglevsim.io`; ``maglevsim plot`` draws it.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click
import numpy as np

from ..errors import MISSING, ParameterError
from .common import (
    Interrupted,
    WriteError,
    case_options,
    check_case_source,
    compile_notice,
    coupling_option,
    figure_format,
    fmt,
    has_passage_table,
    import_plotting,
    load_cli_case,
    option_names,
    points_progress,
    save_figure,
    warn,
    writable_file,
)

__all__ = ["sweep_command", "parse_range", "SWEEP_OPTIONS"]

#: sweep-function parameters -> the options of ``maglevsim sweep`` that set them
SWEEP_OPTIONS = {"workers": "--workers", "address": "--dask", "scheduler": "--dask",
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


def _sweep_progress(enabled: bool):
    """The progress bar of the command (:func:`.common.points_progress`)."""
    return points_progress(enabled, "sweeping", "speeds")


def _print_sweep(sw, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    v = sw.case.vehicle
    title = (f"{label}: {v.n_cars} x {v.n_magnets} magnets, {sw.case.guideway.span_type}, "
             f"{sw.case.guideway.n_modes} modes, {sw.coupling}; v_c = {fmt(sw.critical_speed)} "
             f"m/s, y_m = {fmt(sw.static_deflection)} m")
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
        table.add_row(fmt(sw.speed_ratio[i]), fmt(sw.speed[i]),
                      *(fmt(r) for r in sw.max_deflection_ratio[i]),
                      fmt(sw.max_car_acceleration[i]), fmt(sw.max_magnet_acceleration[i]),
                      f"{sw.units_simulated[i]}" + ("" if sw.steady_state[i] else " NOT steady"))
    console = Console()
    console.print(table)
    for name, what in (("deflection_ratio", "max deflection / y_m"),
                       ("car_acceleration", "max car-body acceleration"),
                       ("magnet_acceleration", "max magnet acceleration")):
        p = sw.peak(name)
        unit = "" if name == "deflection_ratio" else " m/s^2"
        console.print(f"peak {what}: {fmt(p['value'])}{unit} at v/v_c = {fmt(p['speed_ratio'])} "
                      f"(v = {fmt(p['speed'])} m/s)", highlight=False)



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
@click.option("--bridge", is_flag=True,
              help="With a [passage] table: add each passage's bridge figures (governing "
                   "DAFs, largest moments, shears, reactions, deck accelerations, code-check "
                   "margins: maglevsim.bridge) as bridge_* metrics.")
@click.option("--static-correction", is_flag=True,
              help="With --bridge, add the static response of the truncated modes to "
                   "moments and shears.")
@click.option("--checks", "checks", multiple=True, metavar="NAME|FILE",
              help="With --bridge, code-check files to report margins against (repeatable; "
                   "default: every shipped checks file, as run --bridge).")
def sweep_command(case_file: Path | None, preset: str | None, n_cars: int | None,
                  n_magnets: int | None, guideway: str | None, n_modes: int | None,
                  damping_ratio: float | None, ratio_range: str | None,
                  speed_range: str | None, coupling: str, out: Path, plot_path: Path | None,
                  workers: int, dask_address: str | None, checkpoint: Path | None,
                  bridge: bool = False, static_correction: bool = False,
                  checks: tuple[str, ...] = ()) -> None:
    """Simulate a case at a range of speeds and write the steady-state metrics to FILE.nc.

    A CASE.toml with a [passage] table runs one single passage over its viaduct per speed
    (--speed only, constant speeds; a varying [passage.speed] profile is refused) and writes
    FILE.nc, FILE.csv and the plots of every metric against speed (FILE.png, or --plot).

    The case is CASE.toml, or --preset, or (neither given) the shipped default case: preset
    cai-chen-corrected, 2 cars x 8 magnets, single span. --cars, --magnets, --guideway, --modes and
    --damping-ratio change it. Give exactly one of --speed-ratio and --speed, each as
    START:STOP:NUM (NUM evenly spaced values, both ends included).

    \b
    Examples:
      maglevsim sweep --preset cai-chen --speed-ratio 0.05:1:96 --out sweep.nc --plot y.png
      maglevsim sweep case.toml --speed 20:250:24 --coupling uncoupled --workers 2 \\
          --checkpoint ckpt/ --out sweep.nc
      maglevsim plot sweep.nc --kind car_acceleration --out car.png
      maglevsim sweep viaduct.toml --speed 40:120:5 --out passages.nc
      maglevsim sweep viaduct.toml --speed 40:120:5 --bridge --static-correction \\
          --checks maglev-deflection --out passages.nc
    """
    from ..io import save

    given = {k: v for k, v in (("n_cars", n_cars), ("n_magnets", n_magnets),
                               ("guideway", guideway), ("n_modes", n_modes),
                               ("damping_ratio", damping_ratio), ("coupling", coupling),
                               ("workers", workers), ("address", dask_address),
                               ("scheduler", dask_address),
                               ("checkpoint", None if checkpoint is None else str(checkpoint)))
             if v is not None}
    check_case_source(case_file, preset)
    if (ratio_range is None) == (speed_range is None):
        raise ParameterError("--speed-ratio", ratio_range if ratio_range is not None else
                             MISSING, "exactly one of --speed-ratio and --speed "
                             "(START:STOP:NUM)")
    if ratio_range is not None:
        values = parse_range("--speed-ratio", ratio_range)
    else:
        values = parse_range("--speed", speed_range)  # type: ignore[arg-type]  # cli being reworked (issue 10)
    if dask_address is not None and workers != 1:
        raise ParameterError("--workers", workers, "1 with --dask (the Dask cluster sets the "
                             "parallelism)")
    passages = preset is None and has_passage_table(case_file)
    if (static_correction or checks) and not bridge:
        raise ParameterError("--static-correction" if static_correction else "--checks",
                             True if static_correction else list(checks), "only with --bridge")
    if bridge and not passages:
        raise ParameterError("--bridge", True, "a CASE.toml with a [passage] table (the bridge "
                             "figures of single passages; for the steady state over identical "
                             "units: maglevsim run --bridge at one speed)")
    if passages:  # single passages (passage_sweep_output.py)
        from .output.passage_sweep import passage_sweep_command

        passage_sweep_command(case_file, given,  # type: ignore[arg-type]
                              values=None if speed_range is None else values,
                              ratio_range=ratio_range, speed_text=speed_range,
                              coupling=coupling, out=out,
                              plot_path=plot_path, workers=workers, dask_address=dask_address,
                              checkpoint=checkpoint, names=SWEEP_OPTIONS, n_cars=n_cars,
                              n_magnets=n_magnets, guideway=guideway, n_modes=n_modes,
                              damping_ratio=damping_ratio, bridge=bridge,
                              static_correction=static_correction, checks=checks)
        return
    case, label = load_cli_case(case_file, preset, given, n_cars=n_cars, n_magnets=n_magnets,
                                guideway=guideway, n_modes=n_modes,
                                damping_ratio=damping_ratio)
    writable_file("--out", out)
    if plot_path is not None:
        figure_format("--plot", plot_path)  # an unknown suffix is refused before the run
        writable_file("--plot", plot_path)
    speeds = {"speed_ratio": values} if ratio_range is not None else {"speed": values}
    from ..batch.sweep import sweep as run_sweep  # the solver and numba: here, not for --help

    compile_notice()
    done = [0]  # speeds finished (found in the checkpoint or computed)
    try:
        with _sweep_progress(sys.stderr.isatty()) as bar:
            def progress(n: int, total: int) -> None:
                done[0] = n
                if bar is not None:
                    bar(n, total)

            sw = run_sweep(case, **speeds, coupling=coupling, workers=workers,  # type: ignore[arg-type]
                           scheduler="dask" if dask_address is not None else "processes",
                           address=dask_address, checkpoint=checkpoint, progress=progress)
    except KeyboardInterrupt:
        # the pool is shut down and every finished point is in the checkpoint directory
        raise Interrupted.with_checkpoint(done[0], len(values), "speeds", checkpoint) from None
    except ParameterError as exc:
        # the sweep's own arguments are always named after their options
        names = {**option_names(given), **SWEEP_OPTIONS}
        raise exc.renamed(names, values={k: v for k, v in given.items()
                                         if k in SWEEP_OPTIONS}) from None
    n_bad = int(np.sum(~sw.steady_state))
    if n_bad:
        warn(f"steady state not reached within {case.solver.max_units} units "
              f"(solver.max_units) at {n_bad} of {len(sw)} speeds; their last unit is reported")
    try:
        save(sw, out)
    except OSError as exc:
        raise WriteError(out, exc) from None
    if plot_path is not None:
        plotting = import_plotting("", str(plot_path))
        if plotting is not None:
            save_figure(plotting.plot_sweep(sw, "deflection_ratio"), plot_path, "--plot")
    _print_sweep(sw, label)
    click.echo(f"sweep written to {out}" + (f", plot to {plot_path}" if plot_path else ""))
