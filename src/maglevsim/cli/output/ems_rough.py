"""``maglevsim run`` on an EMS case with an ``[irregularity]`` table: the run at speed over
the rough guideway (:func:`maglevsim.runs.ems_rough.rough_transit`), a table of the magnets'
statistics and the cars' ride statistics after settling, one ``status:`` line; ``--json``
the summary; ``--out DIR`` summary.json, case.toml and result.nc
(:func:`maglevsim.io.save_ems`: the EMS histories).

Called by :func:`maglevsim.cli.run.run_command` (its EMS branch, importing this module inside
the command, as ``rough_output.py``: the CLI's command modules import only ``cli/common.py``).
No physics here; the library is imported inside."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import click

from ..common import compile_notice, fmt, prepare_out, write_netcdf, write_texts

__all__ = ["run_ems_rough"]


def run_ems_rough(case, label: str, *, speed: float | None, speed_ratio: float | None,
                  dt: float | None, opts, as_json: bool, out: Path | None) -> None:
    """Run and print / write (module docstring); ``opts`` the ``[ems]`` run keys
    (:class:`maglevsim.runs.ems.EmsRun`)."""
    from ...errors import ParameterError
    from ...runs.ems_rough import rough_transit

    if speed is None and speed_ratio is None:
        raise ParameterError("--speed", None, "a speed (--speed or --speed-ratio) for an EMS "
                             "case over a rough guideway")
    if out is not None:
        prepare_out(out)
    compile_notice()
    rough = rough_transit(case, speed, speed_ratio=speed_ratio, dt=dt,
                          gap_error=opts.gap_error, stop_at_limits=opts.stop_at_limits)
    summary = rough.summary()
    if out is not None:
        _write(rough, summary, out)
    if as_json:
        click.echo(json.dumps(summary))
        return
    _print(rough, label)
    click.echo(f"status: {rough.result.message}")
    if out is not None:
        click.echo(f"results written to {out}")


def _write(rough, summary: dict, out: Path) -> None:
    from ...config.case import case_to_toml
    from ...io import save_ems

    files = (("summary.json", json.dumps(summary, indent=2) + "\n"),
             ("case.toml", case_to_toml(rough.result.case)))
    write_texts(out, files)
    write_netcdf(out / "result.nc", functools.partial(save_ems, rough.result))


def _print(rough, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    res, st = rough.result, rough.statistics
    con = Console()
    guideway = "rigid" if res.case.irregularity.rigid_guideway else "flexible"
    head = (f"{label}: EMS at {fmt(res.speed)} m/s over a rough {guideway} guideway "
            f"({rough.spectrum or 'measured profile'}), {rough.units} units, statistics after "
            f"{fmt(rough.settle)} m")
    if not st:
        con.print(head + ": no statistics (the run ended by an event)")
        return
    t = Table(title=head + "; m and A", title_justify="left")
    t.add_column("magnet", no_wrap=True)
    for col in ("min gap", "min gap margin", "current rms", "current fluct. rms"):
        t.add_column(col, justify="right")
    for i, lab in enumerate(res.magnet_labels):
        t.add_row(lab, fmt(st["min_gap"][i]), fmt(st["min_gap_margin"][i]),
                  fmt(st["current_rms"][i]), fmt(st["current_fluctuation_rms"][i]))
    con.print(t)
    c = Table(title="car bodies: acceleration (m/s^2) and comfort", title_justify="left")
    for col in ("car", "rms", "max", "a_w", "ISO 2631 band", "Wz", "N_MV", "EN 12299 band"):
        c.add_column(col, justify="right")
    for k in range(len(st["rms"])):
        c.add_row(str(k + 1), fmt(st["rms"][k]), fmt(st["max"][k]), fmt(st["a_w"][k]),
                  st["iso_band"][k], fmt(st["sperling_wz"][k]), fmt(st["n_mv"][k]),
                  st["en_band"][k])
    con.print(c)
