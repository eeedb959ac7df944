"""``maglevsim reproduce``: every figure of the paper and the claims report, with progress."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import ParameterError, check_choice
from .common import compile_notice, prepare_out

__all__ = ["reproduce_command"]

#: the figures (= :data:`maglevsim.paper.reproduce.FIGURES`, a test checks; not imported from there:
#: that module imports the solver, and ``--help`` should not)
FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9")


def _figures(value: str | None) -> tuple[str, ...]:
    if not value:
        return FIGURES
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    for n in names:
        check_choice("--figures", n, FIGURES)
    return names


@click.command("reproduce")
@click.option("--out", type=click.Path(path_type=Path), required=True, metavar="DIR",
              help="Directory for report.md, report.html and <preset>/figN.png|pdf.")
@click.option("--figures", metavar="LIST", default=None,
              help="Comma-separated subset of " + ", ".join(FIGURES) + " (default: all).")
@click.option("--preset", "presets_", multiple=True,
              type=click.Choice(["cai-chen", "cai-chen-corrected"]),
              help="Only this preset (repeatable; default: both).")
@click.option("--points", type=int, default=96, show_default=True, metavar="N",
              help="Speed ratios of Fig. 3 (0.05 .. 1.0).")
@click.option("--workers", type=int, default=2, show_default=True, metavar="K",
              help="Processes for the sweeps.")
def reproduce_command(out: Path, figures: str | None, presets_: tuple[str, ...], points: int,
                      workers: int) -> None:
    """Compute every figure of Cai & Chen and write a report checking its claims.

    For Table 1 as printed and for the corrected preset: PNG and PDF figures (Figs. 3-9; Figs.
    6-9 under both readings of Table 1) with a CSV of each, the study as netCDF, report.md
    (the paper's claims with our numbers and verdicts from stated rules, every reading of
    Fig. 3, the paper's numbers beside ours) and report.html rendered from it.
    """
    import numpy as np

    from ..paper.report import reproduce
    from ..paper.reproduce import StudySettings

    names = _figures(figures)
    if points < 2:
        raise ParameterError("--points", points, "an integer >= 2")
    if workers < 1:
        raise ParameterError("--workers", workers, "an integer >= 1")
    prepare_out(out)
    settings = StudySettings(speed_ratios=tuple(np.round(np.linspace(0.05, 1.0, points), 6)),
                             workers=workers, figures=names)
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    compile_notice()
    chosen = presets_ or ("cai-chen", "cai-chen-corrected")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[label]}"), TimeElapsedColumn(),
                  TextColumn("ETA"), TimeRemainingColumn(),
                  console=Console(stderr=True), transient=False) as bar:
        tasks = {p: bar.add_task(p, total=None, label="") for p in chosen}

        def progress(preset: str, done: int, total: int, label: str) -> None:
            bar.update(tasks[preset], completed=done, total=total, label=label)

        import sys

        command = "maglevsim " + " ".join(sys.argv[1:]) if sys.argv[1:] else None
        md = reproduce(out, presets_=chosen, settings=settings, progress=progress,
                       command=command)
    click.echo(f"report written to {md} (and {md.with_suffix('.html')})")
