"""The output of ``maglevsim run CASE.toml`` for a case with an ``[irregularity]`` table.

Called by :func:`maglevsim.cli.run.run_command` (one branch there, importing this module
inside the command: the CLI's command modules import only ``cli/common.py`` at the top);
prints one table of the statistics (a single run: per car; Monte Carlo, ``samples > 1``:
mean, std and percentiles per car) or, with ``--json``, the summary; ``--out DIR`` writes
``result.nc`` (a single run), ``statistics.csv``, ``histories.csv``, ``profile.csv``,
``summary.json``, ``case.toml`` and the plots of :mod:`maglevsim.plotting.rough`. No physics
here; the library is imported inside.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import click

from ...errors import ParameterError
from ..common import fmt, import_plotting, write_figures, write_netcdf, write_texts

__all__ = ["run_rough", "ROUGH_PLOTS"]

#: plots written by ``--out``: (kind for :meth:`maglevsim.runs.rough.RoughResult.plot`, file)
ROUGH_PLOTS = (("profile", "profile.png"), ("profile_psd", "profile_psd.png"),
               ("acceleration_psd", "acceleration_psd.png"), ("history", "history.png"))


def _csv(df) -> str:
    # 17 significant digits read back exactly (float_format=repr writes "np.float64(...)"
    # under numpy 2); the same format as the bridge tables
    return str(df.to_csv(float_format="%.17g"))


def _single_outputs(res, out: Path, plots: bool, criterion=None) -> None:
    from ...config.case import case_to_toml
    from ...io import save

    write_texts(out, [("summary.json", json.dumps(res.summary(), indent=2) + "\n"),
                 ("case.toml", case_to_toml(res.case)),
                 ("statistics.csv", _csv(res.to_dataframe("statistics"))),
                 ("histories.csv", _csv(res.to_dataframe("vehicle"))),
                 ("profile.csv", _csv(res.to_dataframe("profile")))])
    write_netcdf(out / "result.nc", functools.partial(save, res))
    if not plots:
        return
    if import_plotting("rough", "plots") is None:
        return
    write_figures(out, ((fname, functools.partial(
        res.plot, kind, **({"criterion": criterion} if criterion and kind == "acceleration_psd"
                           else {}))) for kind, fname in ROUGH_PLOTS))


def _print_single(res, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    from ...runs.rough import STATISTICS

    s = res.summary()
    band = ("" if s["spectrum"] in ("", "harmonic", "given")
            else f", band {fmt(s['band'][0])}-{fmt(s['band'][1])} m")
    title = (f"{label}: rough run at {fmt(s['speed'])} m/s, {s['spectrum'] or 'measured'}"
             f"{band}, seed {s['seed']}, {fmt(s['length'])} m ({s['units']} units), "
             f"statistics after {fmt(s['settle'])} m"
             + (", rigid guideway" if s["rigid_guideway"] else ""))
    table = Table(title=title, title_justify="left")
    table.add_column("quantity")
    for i in range(res.n_cars):
        table.add_column(f"car {i + 1}", justify="right")
    table.add_column("unit")
    for name, (units, long) in STATISTICS.items():
        table.add_row(long.split(" (")[0] if name != "n_mv" else "EN 12299 N_MV (vertical "
                      "only: lower bound)", *(fmt(x) for x in s[name]), units)
    table.add_row("ISO 2631-1 comfort band", *s["iso_band"], "")
    table.add_row("EN 12299 comfort band", *s["en_band"], "")
    if not s["rigid_guideway"]:
        table.add_row("max guideway deflection", *[fmt(max(s["max_deflection"]))]
                      + [""] * (res.n_cars - 1), "m")
    Console().print(table)


def _print_mc(mc, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    from ...batch.montecarlo import PERCENTILES
    from ...runs.rough import STATISTICS

    irr = mc.case.irregularity
    title = (f"{label}: Monte Carlo, {mc.samples} samples of master seed {mc.master_seed}, "
             f"{irr.source} at {fmt(mc.speed)} m/s")
    table = Table(title=title, title_justify="left")
    for col in ("statistic", "car", "mean", "std", *(f"p{q:g}" for q in PERCENTILES), "unit"):
        table.add_column(col, justify="left" if col == "statistic" else "right")
    for name, (units, _) in STATISTICS.items():
        for c in range(mc.values[name].shape[1]):
            table.add_row(name, str(c + 1), fmt(mc.mean(name)[c]), fmt(mc.std(name)[c]),
                          *(fmt(mc.percentile(name, q)[c]) for q in PERCENTILES), units)
    Console().print(table)


def run_rough(case, label: str, *, speed, speed_ratio, coupling: str, dt, as_json: bool,
              out: Path | None, plots: bool, workers: int, progress=None,
              criterion=None) -> None:
    """The rough branch of ``maglevsim run`` (module docstring); ``criterion``: a PSD
    criterion file drawn on the acceleration PSD (checked before the run)."""
    from ...batch.montecarlo import monte_carlo
    from ...runs.rough import simulate_rough

    if criterion is not None:
        from ...comfort import load_criterion

        crit = load_criterion(criterion)  # a bad file: its one-line error names the file
        if crit.kind != "psd":
            raise ParameterError("--criterion", str(criterion), "a PSD criterion file "
                                 f"(kind psd; this one is kind {crit.kind})")

    if case.irregularity.samples > 1:
        if dt is not None:
            case = case.with_solver(dt=dt)
        mc = monte_carlo(case, speed=speed, speed_ratio=speed_ratio, coupling=coupling,
                         workers=workers)
        if out is not None:
            write_texts(out, [("summary.json", json.dumps(mc.summary(), indent=2) + "\n"),
                         ("statistics.csv", _csv(mc.to_dataframe("summary"))),
                         ("samples.csv", _csv(mc.to_dataframe("samples")))])
        if as_json:
            click.echo(json.dumps(mc.summary()))
        else:
            _print_mc(mc, label)
    else:
        res = simulate_rough(case, speed=speed, speed_ratio=speed_ratio, coupling=coupling,
                             dt=dt, progress=progress)
        if out is not None:
            _single_outputs(res, out, plots, criterion)
        if as_json:
            click.echo(json.dumps(res.summary()))
        else:
            _print_single(res, label)
    if out is not None and not as_json:
        click.echo(f"results written to {out}")
