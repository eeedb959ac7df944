"""``maglevsim plot``: a figure from a file of ``maglevsim sweep`` (or of a single run)."""

from __future__ import annotations

import difflib
from pathlib import Path

import click

from ..errors import ParameterError
from .common import FIGURE_FORMATS, figure_format, save_figure, writable_file

__all__ = ["plot_command"]


@click.command("plot")
@click.argument("file", metavar="FILE.nc", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--kind", metavar="KIND",
              help="For a sweep file: deflection_ratio (default), car_acceleration, "
                   "magnet_acceleration, comfort. For a single run's file: midspan_deflection "
                   "(default), car_acceleration, magnet_acceleration. For a rough run's file: "
                   "acceleration_psd (default), profile, profile_psd, history.")
@click.option("--out", type=click.Path(path_type=Path), metavar="FIG", required=True,
              help="Figure file to write; its suffix sets the format: "
                   + ", ".join(FIGURE_FORMATS) + " (PDF with TrueType fonts embedded).")
@click.option("--dpi", type=click.FloatRange(min=10, max=2400), default=120, show_default=True,
              help="Resolution of a PNG (and of images inside a PDF or SVG), dots per inch.")
def plot_command(file: Path, kind: str | None, out: Path, dpi: float = 120) -> None:
    """Draw a figure from a file written by 'maglevsim sweep', 'maglevsim run --out'
    (DIR/result.nc) or maglevsim.io.save."""
    from ..io import load
    from ..runs.result import Result

    figure_format("--out", out)
    obj = load(file)
    try:
        from .. import plotting
    except Exception as exc:
        raise ParameterError("--kind", kind, "a plot, but maglevsim.plotting could not be "
                             f"imported ({type(exc).__name__}: {exc})") from None
    rough = type(obj).__name__ == "RoughResult"  # a rough-guideway run (plotting/rough.py)
    kinds: dict
    if rough:
        from ..plotting import rough as rough_plots

        kinds, what, default = rough_plots.ROUGH_KINDS, "a rough run's file", "acceleration_psd"
    elif isinstance(obj, Result):
        kinds, what, default = plotting.KINDS, "a single run's file", "midspan_deflection"
    else:
        kinds, what, default = plotting.SWEEP_KINDS, "a sweep file", "deflection_ratio"  # type: ignore[assignment]
    kind = default if kind is None else kind
    if kind not in kinds:
        close = difflib.get_close_matches(kind, list(kinds), n=1)
        raise ParameterError("--kind", kind, "one of " + ", ".join(repr(k) for k in kinds)
                             + f" for {what}" + (f" (did you mean {close[0]!r}?)" if close
                                                 else ""))
    writable_file("--out", out)
    if rough:
        ax = rough_plots.plot(obj, kind)
    elif isinstance(obj, Result):
        ax = plotting.plot_result(obj, kind)
    else:
        ax = plotting.plot_sweep(obj, kind)
    save_figure(ax, out, "--out", dpi=dpi)
    click.echo(f"{kind} plot written to {out}")
