"""The output of ``maglevsim sweep CASE.toml`` for a case with a ``[passage]`` table: one
single passage per constant speed (:func:`maglevsim.batch.passage_sweep.sweep_passage`).

Called by :func:`maglevsim.cli.sweep.sweep_command` (one branch there, importing this module
inside the command: the CLI's command modules import only ``cli/common.py`` at the top, as
for :mod:`maglevsim.cli.output.rough`); the library is imported inside the functions, so that
``--help`` starts at once.
"""

from __future__ import annotations

import functools
import sys
import tomllib
from pathlib import Path
from typing import Any

import click

from ...errors import MISSING, ParameterError
from ..common import (
    Interrupted,
    compile_notice,
    figure_format,
    fmt,
    import_plotting,
    load_cli_case,
    option_names,
    points_progress,
    save_figure,
    writable_file,
    write_netcdf,
    write_texts,
)

__all__ = ["passage_sweep_command"]


def _print(ps, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    v = ps.case.vehicle
    table = Table(title=f"{label}: single passages, {v.n_cars} x {v.n_magnets} magnets, "
                  f"{ps.viaduct.n_units} units, {ps.coupling}", title_justify="left",
                  caption="max |w|: the largest of any unit (its unit: the governing one); "
                  "/ y_m: over that unit's y_m; a_car: max |car-body acceleration|; a_w: "
                  "ISO 2631-1 over the passage record (worst car)", caption_justify="left")
    for col in ("v m/s", "max |w| m", "unit", "max |w| / y_m", "a_car m/s^2", "a_w m/s^2"):
        table.add_column(col, justify="right")
    val = ps.values
    for i in range(len(ps)):
        table.add_row(fmt(ps.speed[i]), fmt(val["max_deflection"][i]),
                      f"{int(val['max_deflection_unit'][i])}",
                      fmt(val["max_deflection_ratio"][i]), fmt(val["max_car_acceleration"][i]),
                      fmt(val["a_w"][i]))
    Console().print(table)


def passage_sweep_command(case_file: Path, given: dict[str, Any], *, values,
                          ratio_range: str | None, coupling: str, out: Path,
                          speed_text: str | None, plot_path: Path | None, workers: int,
                          dask_address: str | None,
                          checkpoint: Path | None, names: dict[str, str],
                          bridge: bool = False, static_correction: bool = False,
                          checks: tuple[str, ...] = (), **overrides: Any) -> None:
    """Run, print and write a speed sweep of single passages (``values``: the speeds, m/s)."""
    if ratio_range is not None:
        raise ParameterError("--speed-ratio", ratio_range, "--speed START:STOP:NUM (m/s) for "
                             "a case with a [passage] table: a viaduct's units have different "
                             "critical speeds")
    if values is None:
        raise ParameterError("--speed", MISSING, "--speed START:STOP:NUM (m/s)")
    case, label = load_cli_case(case_file, None, given, **overrides)
    from ...config.passage import passage_from_dict

    doc = tomllib.loads(Path(case_file).read_bytes().decode("utf-8"))
    try:
        viaduct, profile = passage_from_dict(doc["passage"], case.guideway,
                                             Path(case_file).parent)
    except ParameterError as exc:
        raise exc.in_file(case_file) from None
    if profile is not None and profile.varies:
        raise ParameterError("--speed", speed_text, "no --speed with a varying "
                             f"[passage.speed] profile (kind {profile.kind!r} in "
                             f"{Path(case_file).name}): a sweep runs each passage at a "
                             "constant speed; leave the table out, or run the profile with "
                             "'maglevsim run'")
    writable_file("--out", out)
    csv_path = out.with_suffix(".csv")
    fig_path = plot_path if plot_path is not None else out.with_suffix(".png")
    figure_format("--plot", fig_path)
    writable_file("--plot", fig_path)
    from ...batch import passage_sweep as psw  # the solver and numba: here, not for --help

    metrics = None
    if bridge:  # as run --passage --bridge: units and checks files refused before any run,
        #          every shipped checks file by default
        from ...batch.passage_bridge import BridgeMetrics
        from . import passage_bridge as pbc

        pbc.check_viaduct(viaduct)
        metrics = BridgeMetrics(static_correction, tuple(pbc.load_checks_option(checks)))

    compile_notice()
    done = [0]
    try:
        with points_progress(sys.stderr.isatty(), "sweeping", "passages") as bar:
            def progress(n: int, total: int) -> None:
                done[0] = n
                if bar is not None:
                    bar(n, total)

            ps = psw.sweep_passage(case, viaduct, values, coupling=coupling, workers=workers,
                                   scheduler="dask" if dask_address is not None
                                   else "processes", address=dask_address,
                                   checkpoint=checkpoint, progress=progress,
                                   metrics=metrics)
    except KeyboardInterrupt:
        raise Interrupted.with_checkpoint(done[0], len(values), "speeds", checkpoint) from None
    except ParameterError as exc:
        raise exc.renamed({**option_names(given), **names},
                          values={k: v for k, v in given.items() if k in names}) from None
    write_netcdf(out, functools.partial(psw.save, ps))
    write_texts(csv_path.parent, [(csv_path.name, ps.to_csv())])
    plotting = import_plotting("passage_sweep", str(fig_path))
    if plotting is not None:
        save_figure(plotting.plot_metrics(ps.to_xarray()), fig_path, "--plot")
    _print(ps, label)
    click.echo(f"passage sweep written to {out}, {csv_path}"
               + (f", plots to {fig_path}" if plotting is not None else ""))
