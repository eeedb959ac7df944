"""``maglevsim study STUDY.toml``: a grid over any case parameter, one netCDF file, a design map.

The study file is read and run by :mod:`maglevsim.study` (imported when the command runs);
``maglevsim study --example`` prints a commented study file.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .common import (
    Interrupted,
    WriteError,
    compile_notice,
    figure_format,
    import_plotting,
    points_progress,
    save_figure,
    warn,
    writable_file,
)

__all__ = ["study_command"]

#: run() parameters -> the options that set them
_OPTIONS = {"workers": "--workers", "checkpoint": "--checkpoint", "address": "--dask",
            "scheduler": "--dask"}


#: --metric -> the metric of a [passage] study (maglevsim.batch.passage_sweep.passage_metrics)
PASSAGE_METRIC = {"deflection_ratio": "max_deflection_ratio", "deflection": "max_deflection",
                  "car_acceleration": "max_car_acceleration",
                  "magnet_acceleration": "max_magnet_acceleration", "a_w": "a_w",
                  "sperling_wz": "sperling_wz"}


def _progress(enabled: bool):
    """The progress bar of the command (:func:`.common.points_progress`)."""
    return points_progress(enabled, "study", "points")


@click.command("study")
@click.argument("study_file", metavar="STUDY.toml", required=False,
                type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), metavar="FILE.nc",
              help="netCDF file of the study (default: STUDY.nc beside the study file).")
@click.option("--plot", "plot_path", type=click.Path(path_type=Path), metavar="FIG.png",
              help="Also draw the study: lines over one dimension, a design map over two, "
                   "with the study's limits and optimum.")
@click.option("--metric", default="deflection_ratio", show_default=True,
              type=click.Choice(["deflection_ratio", "deflection", "car_acceleration",
                                 "magnet_acceleration", "a_w", "sperling_wz",
                                 "spectral_radius", "stability_margin"]),
              help="What --plot draws.")
@click.option("--workers", type=int, default=1, show_default=True, metavar="K",
              help="Run the points in K processes (results identical to a serial run).")
@click.option("--dask", "dask_address", metavar="ADDRESS",
              help="Run the points on the Dask scheduler at ADDRESS; needs maglevsim[dask].")
@click.option("--checkpoint", type=click.Path(file_okay=False, path_type=Path), metavar="DIR",
              help="Keep each finished point in DIR; rerunning the same study skips them.")
@click.option("--yes", is_flag=True, help="Run a grid larger than the study's max_points.")
@click.option("--example", is_flag=True, help="Print a commented study file and exit.")
def study_command(study_file: Path | None, out: Path | None, plot_path: Path | None,
                  metric: str, workers: int, dask_address: str | None,
                  checkpoint: Path | None, yes: bool, example: bool) -> None:
    """Run a design study: a base case and a grid over any of its parameters.

    STUDY.toml names the base case (a preset with options, or a case file), the axes
    (speed or speed_ratio, coupling, vehicle.*, guideway.*, solver.* ... as lists or
    START:STOP:NUM), and optionally limits (deflection_limit = "L/800",
    acceleration_limit_g = 0.05) and an optimum to mark. Every point runs to the steady
    state; all metrics go to one netCDF file with a dimension per axis. A base case with a
    [passage] table runs a single passage per point instead (axes also passage.approach,
    passage.exit, passage.units.<i>.<key>; speed in m/s).

    \b
    Examples:
      maglevsim study --example > study.toml
      maglevsim study study.toml --out study.nc --plot map.png --workers 2
    """
    from ..errors import ParameterError

    if example:
        from ..study import example_text

        click.echo(example_text(), nl=False)
        return
    if study_file is None:
        raise ParameterError("STUDY.toml", "(none)", "a study file (or --example)")
    from .. import study as st

    spec = st.load_study(study_file, yes=yes)
    passage = "passage" in spec.base  # single passages (maglevsim.batch.passage_sweep)
    if passage and plot_path is not None and spec.grid == "zip":
        raise ParameterError("--plot", str(plot_path), "no --plot for a zipped [passage] "
                             "study (its speed is not a dimension: plot from its Dataset)")
    if passage and plot_path is not None and metric not in PASSAGE_METRIC:
        raise ParameterError("--metric", metric, "one of " + ", ".join(PASSAGE_METRIC)
                             + " for a study over a [passage] case")
    out = out if out is not None else study_file.with_suffix(".nc")
    writable_file("--out", out)
    if plot_path is not None:
        figure_format("--plot", plot_path)  # an unknown suffix is refused before the run
        writable_file("--plot", plot_path)
    compile_notice()
    done = [0]
    try:
        with _progress(sys.stderr.isatty()) as bar:
            def progress(n: int, total: int) -> None:
                done[0] = n
                if bar is not None:
                    bar(n, total)

            ds = st.run(spec, workers=workers,
                        scheduler="dask" if dask_address is not None else "processes",
                        address=dask_address, checkpoint=checkpoint, progress=progress)
    except KeyboardInterrupt:
        raise Interrupted.with_checkpoint(done[0], spec.n_points, "points", checkpoint) \
            from None
    except ParameterError as exc:
        raise exc.renamed(_OPTIONS) from None
    n_bad = 0 if passage else int((ds["steady_state"] == 0).sum())
    if n_bad:
        warn(f"steady state not reached at {n_bad} of {spec.n_points} points (solver.max_units);"
             " their last unit is reported")
    try:
        st.save(ds, out)
    except OSError as exc:
        raise WriteError(out, exc) from None
    if plot_path is not None and passage:  # each metric against speed, a line per design
        plotting = import_plotting("passage_sweep", str(plot_path))
        if plotting is not None:
            save_figure(plotting.plot_metric(ds, PASSAGE_METRIC[metric]), plot_path, "--plot")
    elif plot_path is not None:
        plotting = import_plotting("study", str(plot_path))
        if plotting is not None:
            save_figure(plotting.plot_study(ds, metric), plot_path, "--plot")
    best = st.optimum(ds)
    dims = " x ".join(f"{d} ({ds.sizes[d]})" for d in spec.dims)
    click.echo(f"study {spec.name or study_file}: {spec.n_points} points, {dims}")
    if spec.optimum:
        if best is None:
            click.echo("optimum: no design meets every limit")
        else:
            where = ", ".join(f"{k} = {v}" for k, v in best["design"].items())
            click.echo(f"optimum (least {best['parameter']} meeting every limit): {where}")
    click.echo(f"study written to {out}" + (f", plot to {plot_path}" if plot_path else ""))
