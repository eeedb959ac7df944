"""``maglevsim run`` (one case at one speed) and ``maglevsim presets``.

``maglevsim run`` simulates one case at one speed to the steady state and prints a summary
table (or, with ``--json``, one JSON object); ``maglevsim presets`` lists the published cases.
"""

from __future__ import annotations

import functools
import json
import sys
import tomllib
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import click

from ..errors import MISSING, ParameterError
from ..model import presets
from .common import (
    OPTION_NAMES,
    PRESET_SHAPE,
    case_options,
    check_case_source,
    compile_notice,
    coupling_option,
    fmt,
    has_passage_table,
    import_plotting,
    load_cli_case,
    option_names,
    points_progress,
    prepare_out,
    warn,
    write_figures,
    write_netcdf,
    write_texts,
)

__all__ = ["run_command", "presets_command", "DEMO_SPEED", "PLOTS", "PRESET_SHAPE",
           "histories_csv"]

#: speed of the demo, ``maglevsim run`` without a case and without a speed, m/s
DEMO_SPEED = 100.0

#: plots written by ``--out``: (kind for :meth:`maglevsim.Result.plot`, file name)
PLOTS = (("midspan_deflection", "midspan_deflection.png"),
         ("car_acceleration", "car_acceleration.png"))


# ---------------------------------------------------------------------------------- files
def histories_csv(result) -> str:
    """The run's time histories as CSV text, units in the column names.

    Columns: ``time_s``; the reported unit's deflection at each observation point,
    ``w_xi<xi>_m``; each car body's heave acceleration, ``car<i>_acc_m_s2``; each magnet's
    acceleration, ``magnet<i>.<j>_acc_m_s2``. Rows are the union of the vehicle's samples
    (:attr:`~maglevsim.Result.time`) and the unit's (passage and free vibration,
    :attr:`~maglevsim.Result.unit_time`; the two grids share their common samples); a cell
    is empty where its quantity has no sample (the accelerations after the rear magnet left
    the unit). Numbers are written in full precision (``repr``).
    """
    import numpy as np

    t = np.union1d(result.time, result.unit_time)
    columns: list[tuple[str, np.ndarray]] = [("time_s", t)]

    def spread(times: np.ndarray, row: np.ndarray) -> np.ndarray:
        col = np.full(t.size, np.nan)
        col[np.searchsorted(t, times)] = row
        return col

    for xi, row in zip(result.obs_xi, result.deflection(result.obs_xi), strict=True):
        columns.append((f"w_xi{xi:g}_m", spread(result.unit_time, row)))
    labels = [lab for lab in result.dof_labels if lab.startswith("car")]
    for lab, row in zip(labels, result.car_acceleration, strict=True):
        columns.append((f"{lab}_acc_m_s2", spread(result.time, row)))
    labels = [lab for lab in result.dof_labels if lab.startswith("magnet")]
    for lab, row in zip(labels, result.magnet_acceleration, strict=True):
        columns.append((f"{lab}_acc_m_s2", spread(result.time, row)))
    table = np.column_stack([c for _, c in columns]).tolist()
    lines = [",".join(name for name, _ in columns)]
    lines += [",".join("" if v != v else repr(v) for v in row) for row in table]
    return "\n".join(lines) + "\n"


def _write_outputs(result, out: Path, *, plots: bool) -> list[Path]:
    """Write ``summary.json``, ``case.toml``, ``histories.csv``, ``result.nc`` and (if
    ``plots``) the PNGs into ``out``."""
    from ..config.case import case_to_toml
    from ..io import save

    text = json.dumps(result.summary(), indent=2) + "\n"
    written = write_texts(out, (("summary.json", text), ("case.toml", case_to_toml(result.case)),
                                ("histories.csv", histories_csv(result))))
    written.append(write_netcdf(out / "result.nc", functools.partial(save, result)))
    if not plots:
        return written
    if import_plotting("", "plots") is None:  # lazy: the CLI works without it
        return written
    return written + write_figures(out, ((fname, functools.partial(result.plot, kind))
                                         for kind, fname in PLOTS))


def _write_bridge_outputs(bridged, out: Path, *, plots: bool) -> list[Path]:
    """Write ``bridge.nc``, ``bridge_envelope.csv``, ``bridge_reactions.csv`` and (if
    ``plots``) the bridge plots (:data:`maglevsim.plotting.bridge.BRIDGE_PLOTS`) into ``out``."""
    from ..io import save_bridge

    written = write_texts(out, ((fname, bridged.to_dataframe(which).to_csv(float_format="%.17g"))
                                for fname, which in (("bridge_envelope.csv", "envelope"),
                                                     ("bridge_reactions.csv", "reactions"))))
    written.append(write_netcdf(out / "bridge.nc", functools.partial(save_bridge, bridged)))
    if not plots:
        return written
    bridge_plots = import_plotting("bridge", "bridge plots")
    if bridge_plots is None:
        return written
    return written + write_figures(out, ((fname, functools.partial(draw, bridged)) for fname, draw
                                         in bridge_plots.BRIDGE_PLOTS.items()))


# ---------------------------------------------------------------------------------- output
@contextmanager
def _progress(enabled: bool, max_units: int) -> Iterator[Callable[[int, int, float], None]
                                                        | None]:
    """A rich progress bar on stderr; yields the ``progress`` callback (or ``None``)."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    columns = (TextColumn("simulating"), BarColumn(),
               TextColumn("unit {task.completed:.0f}/{task.total:.0f}"),
               TextColumn("change {task.fields[change]}"), TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("simulating", total=max_units, change="-")

        def callback(units_done: int, units_max: int, change: float) -> None:
            bar.update(task, completed=units_done, total=units_max, change=f"{change:.2e}")

        yield callback


def _print_summary(result, case_label: str) -> None:
    """The summary as a rich table on stdout."""
    from rich.console import Console
    from rich.table import Table

    s = result.summary()
    v = result.case.vehicle
    title = (f"{case_label}: {v.n_cars} x {v.n_magnets} magnets, {s['guideway']}, "
             f"{s['n_modes']} modes, {s['coupling']}")
    table = Table(title=title, title_justify="left")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("unit")
    table.add_row("speed v", fmt(s["speed"]), "m/s")
    table.add_row("speed ratio v/v_c", fmt(s["speed_ratio"]), "-")
    table.add_row("critical speed v_c", fmt(s["critical_speed"]), "m/s")
    table.add_row("static midspan deflection y_m", fmt(s["static_deflection"]), "m")
    for xi, ratio in s["max_deflection_ratio"].items():
        table.add_row(f"max deflection / y_m at x/L = {xi}", fmt(ratio), "-")
    table.add_row("max car-body acceleration", fmt(s["max_car_acceleration"]),
                  f"m/s^2 ({fmt(s['max_car_acceleration_g'])} g)")
    for i, ptp in enumerate(s["car_acceleration_peak_to_peak"]):
        table.add_row(f"car {i + 1} acceleration, peak to peak", fmt(ptp), "m/s^2")
    table.add_row("max magnet acceleration", fmt(s["max_magnet_acceleration"]),
                  f"m/s^2 ({fmt(s['max_magnet_acceleration_g'])} g)")
    table.add_row("units simulated", str(s["units_simulated"]),
                  "steady state" if s["steady_state"] else "NOT steady")
    table.add_row("step dt", fmt(s["dt"]), f"s ({s['dt_criterion']})")
    Console().print(table)
    if result.stability is not None:  # one line, below the table (its layout unchanged)
        click.echo(f"stability: {result.stability.text()}")


#: the budget options of ``run`` -> the solver settings they set
BUDGET_OPTIONS = {"max_steps": "--max-steps", "max_memory": "--max-memory"}


# ---------------------------------------------------------------------------------- commands
@dataclass(frozen=True)
class RunFeatures:
    """The options of ``maglevsim run`` beyond the case, the speed and the output: the
    budgets and the switches of the passage, bridge, EMS, vehicle-library and rough-guideway
    runs (click passes them by name: see the options of :func:`run_command`)."""

    max_steps: int | None = None
    max_memory: float | None = None
    passage: bool = False
    bridge: bool = False
    static_correction: bool = False
    checks: tuple[str, ...] = ()
    hover: bool = False
    duration: float | None = None
    vehicle: str | None = None
    workers: int = 1
    criterion: Path | None = None
    no_stability: bool = False


@click.command("run")
@case_options
@click.option("--speed", type=float, metavar="V", help="Vehicle speed, m/s.")
@click.option("--speed-ratio", type=float, metavar="A",
              help="Speed as a fraction of the critical speed v_c = (pi/L) sqrt(EI/m).")
@coupling_option
@click.option("--dt", type=float, metavar="s",
              help="Fixed RK4 step, s (default: chosen automatically; refused beyond RK4's "
                   "stability limit).")
@click.option("--json", "as_json", is_flag=True,
              help="Print the summary as one JSON object on stdout (no table, no progress bar).")
@click.option("--out", type=click.Path(path_type=Path), metavar="DIR",
              help="Write DIR/summary.json, DIR/case.toml, the time histories "
                   "DIR/histories.csv (units in the header) and DIR/result.nc (netCDF, for "
                   "'maglevsim plot' and maglevsim.io.load), and the plots "
                   "DIR/midspan_deflection.png, DIR/car_acceleration.png.")
@click.option("--no-plot", is_flag=True, help="With --out, do not draw the plots.")
@click.option("--max-steps", type=int, metavar="N",
              help="Budget of RK4 steps (steps per unit x max_units; default solver.max_steps, "
                   "1e9): a run beyond it is refused before it starts.")
@click.option("--max-memory", type=float, metavar="BYTES",
              help="Budget of memory in bytes (default solver.max_memory, 2e9): a run whose "
                   "estimate exceeds it is refused before it starts.")
@click.option("--passage", is_flag=True,
              help="A single passage over the viaduct of the case file's [passage] table "
                   "(also without this flag when the table is there): per-unit peaks and the "
                   "passage summary; --out writes summary.json, peaks.csv, histories.csv, "
                   "passage.nc. The speed: --speed or [passage.speed] (a profile).")
@click.option("--bridge", "bridge", is_flag=True,
              help="Also report the reported unit's bending moments, shears, support "
                   "reactions and deck accelerations, their DAFs against the same train's "
                   "static maxima, and code-check margins (maglevsim.bridge); with --out, "
                   "DIR/bridge.nc, DIR/bridge_envelope.csv, DIR/bridge_reactions.csv and "
                   "the bridge plots. With a single passage: every unit of the viaduct "
                   "(per-unit tables, governing values; also DIR/bridge_peaks.csv, "
                   "DIR/bridge_summary.json).")
@click.option("--static-correction", is_flag=True,
              help="With --bridge, add the static response of the truncated modes "
                   "(mode-acceleration method: moments and shears converge much faster).")
@click.option("--checks", "checks", multiple=True, metavar="NAME|FILE",
              help="With --bridge, code-check files to report margins against (repeatable; "
                   "default all shipped: en1990-a2-deck-acceleration, maglev-deflection).")
@click.option("--hover", is_flag=True,
              help="EMS case: hover at standstill (v = 0) at the [ems] table's x_front "
                   "instead of running at speed.")
@click.option("--duration", type=float, metavar="s",
              help="With --hover: the hover duration, s (default: the [ems] table's, 2 s).")
@click.option("--vehicle", metavar="NAME",
              help="Replace the case's vehicle by one of the vehicle library "
                   "('maglevsim presets' lists them; e.g. moving-force, quarter-car); its "
                   "coupling scheme is used unless --coupling is given. The rigid contacts "
                   "(moving-mass, sprung-mass, biggs) run with --passage only.")
@click.option("--workers", type=click.IntRange(1, 4096), default=1, show_default=True,
              help="Processes for the Monte Carlo samples of a rough run ([irregularity] "
                   "samples > 1).")
@click.option("--criterion", type=click.Path(dir_okay=False, path_type=Path), metavar="CSV",
              help="A rough run with --out: draw this PSD comfort criterion file (format: "
                   "maglevsim/data/criteria/README.md) on acceleration_psd.png.")
@click.option("--no-stability", is_flag=True,
              help="Do not compute the stability of the periodic steady state (the spectral "
                   "radius of the unit-to-unit map, reported by default with a steady-state "
                   "or EMS run at speed; it costs about 2n unit periods for an entry state "
                   "of n <= 64, 8n with EMS magnets, ARPACK above).")
def run_command(case_file: Path | None, preset: str | None, n_cars: int | None,
                n_magnets: int | None, guideway: str | None, speed: float | None,
                speed_ratio: float | None, coupling: str, n_modes: int | None,
                damping_ratio: float | None, dt: float | None, as_json: bool,
                out: Path | None, no_plot: bool, **features: Any) -> None:
    """Simulate one case at one speed until the guideway response is steady.

    The case is CASE.toml, or --preset, or (neither given) the shipped default case: preset
    cai-chen-corrected (Table 1 with its exponent slips fixed; as printed, cai-chen, it is no
    vehicle), 2 cars x 8 magnets, single span. A --preset has the same default shape, 2 cars
    x 8 magnets (so 'run' and 'run --preset cai-chen-corrected' are the same vehicle). --cars,
    --magnets, --guideway, --modes and --damping-ratio change it. Give exactly one of --speed
    and --speed-ratio; only the demo, 'maglevsim run' with neither a case nor a speed,
    assumes the default case at 100 m/s.

    \b
    Examples:
      maglevsim run
      maglevsim run --preset cai-chen --cars 2 --magnets 8 --speed-ratio 0.5 --json
      maglevsim run my_case.toml --speed 120 --coupling iterated --out results/
      maglevsim run viaduct.toml --passage --out results/
      maglevsim run my_case.toml --speed 120 --bridge --static-correction --out results/
    """
    opts = RunFeatures(**features)
    given = {k: v for k, v in (("n_cars", n_cars), ("n_magnets", n_magnets),
                               ("guideway", guideway), ("n_modes", n_modes),
                               ("damping_ratio", damping_ratio), ("dt", dt), ("speed", speed),
                               ("speed_ratio", speed_ratio), ("coupling", coupling),
                               ("max_steps", opts.max_steps), ("max_memory", opts.max_memory))
             if v is not None}
    check_case_source(case_file, preset)
    if (opts.static_correction or opts.checks) and not opts.bridge:  # before any work
        raise ParameterError("--static-correction" if opts.static_correction else "--checks",
                             True if opts.static_correction else list(opts.checks),
                             "only with --bridge")
    if opts.passage or has_passage_table(case_file):  # a single passage (below)
        passage_command(case_file if preset is None else None, given, speed=speed,
                        speed_ratio=speed_ratio, coupling=coupling, dt=dt, as_json=as_json,
                        out=out, no_plot=no_plot, vehicle=opts.vehicle, n_cars=n_cars,
                        n_magnets=n_magnets, guideway=guideway, n_modes=n_modes,
                        damping_ratio=damping_ratio, bridge=opts if opts.bridge else None)
        return
    hover = opts.hover or _file_hovers(case_file)  # an EMS case hovering needs no speed
    if speed is not None and speed_ratio is not None:
        raise ParameterError("--speed", speed,
                             "exactly one of --speed (m/s) and --speed-ratio (v/v_c), not both")
    if speed is None and speed_ratio is None and not hover:
        if case_file is None and preset is None:
            speed = DEMO_SPEED
        else:
            raise ParameterError("--speed", MISSING,
                                 "exactly one of --speed (m/s) and --speed-ratio (v/v_c); "
                                 "only 'maglevsim run' without a case assumes 100 m/s")
    case, label = load_cli_case(case_file, preset, given, n_cars=n_cars, n_magnets=n_magnets,
                                guideway=guideway,
                                n_modes=n_modes, damping_ratio=damping_ratio)
    names = option_names(given, {**OPTION_NAMES, **BUDGET_OPTIONS})
    budgets = {k: given[k] for k in BUDGET_OPTIONS if k in given}
    if budgets:
        try:
            case = case.with_solver(**budgets)
        except ParameterError as exc:
            raise exc.renamed(names) from None
    if opts.vehicle is not None:
        if case.ems is not None or hover:
            raise ParameterError("--vehicle", opts.vehicle, "no --vehicle with an EMS case or "
                                 "--hover (not yet: the library vehicles are passive)")
        case, coupling, label = _library_vehicle(case, label, opts.vehicle, coupling, n_cars,
                                                 n_magnets)
    if case.ems is not None or hover:  # EMS magnets: the section "EMS cases" below
        try:
            _run_ems(case, label, case_file, hover=hover, speed=speed, speed_ratio=speed_ratio,
                    dt=dt, duration=opts.duration, as_json=as_json, out=out,
                    stability=not opts.no_stability)
        except ParameterError as exc:
            raise exc.renamed(names) from None
        return
    if out is not None:
        prepare_out(out)
    if opts.criterion is not None and case.irregularity is None:
        raise ParameterError("--criterion", str(opts.criterion), "a criterion only for a rough run "
                             "(a case with an [irregularity] table)")
    if case.irregularity is not None:  # a rough guideway: a fixed-length run
        from .output.rough import run_rough

        compile_notice()
        try:
            run_rough(case, label, speed=speed, speed_ratio=speed_ratio, coupling=coupling,
                      dt=dt, as_json=as_json, out=out, plots=not no_plot, workers=opts.workers,
                      criterion=opts.criterion)
        except ParameterError as exc:
            raise exc.renamed(names) from None
        return
    from ..runs.steady import LagWarning, simulate  # the solver and numba: here, not for --help

    compile_notice()
    show_bar = not as_json and sys.stderr.isatty()
    try:
        with _progress(show_bar, case.solver.max_units) as callback, \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", LagWarning)
            result = simulate(case, speed=speed, speed_ratio=speed_ratio, coupling=coupling,
                              dt=dt, progress=callback, stability=not opts.no_stability)
    except ParameterError as exc:
        raise exc.renamed(names) from None
    for w in caught:  # the library's warnings, one line each
        if issubclass(w.category, LagWarning):
            warn(str(w.message))
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if not result.steady_state:
        warn(f"steady state not reached within {case.solver.max_units} units "
             "(solver.max_units); the last unit is reported")
    bridged = _bridge_quantities(result, opts) if opts.bridge else None
    if out is not None:
        _write_outputs(result, out, plots=not no_plot)
        if bridged is not None:
            _write_bridge_outputs(bridged, out, plots=not no_plot)
    if as_json:
        doc = result.summary()
        if bridged is not None:
            doc["bridge"] = bridged.summary()
        click.echo(json.dumps(doc))
    else:
        _print_summary(result, label)
        if bridged is not None:
            click.echo(bridged.text())
        if out is not None:
            click.echo(f"results written to {out}")


def _bridge_quantities(result, opts: RunFeatures):
    """``--bridge``: the moments, shears, reactions and deck accelerations of ``result``
    (:func:`maglevsim.bridge.quantities`), with ``--static-correction`` and ``--checks``."""
    from ..bridge import quantities
    from ..bridge.checks import list_checks

    try:
        return quantities(result, static_correction=opts.static_correction,
                          checks=list(opts.checks) if opts.checks else list_checks())
    except ParameterError as exc:
        raise exc.renamed({"checks": "--checks"}) from None


def _library_vehicle(case, label: str, name: str, coupling: str, n_cars: int | None,
                     n_magnets: int | None):
    """``run --vehicle NAME``: the case with the library vehicle, the coupling to use (the
    vehicle's unless ``--coupling`` was given) and the label. ``--cars`` / ``--magnets`` shape
    the ``moving-forces`` train and are refused with the other library vehicles."""
    from ..model import vehicles  # numpy only

    shape = {k: v for k, v in (("n_cars", n_cars), ("n_magnets", n_magnets)) if v is not None}
    rename = {"vehicle": "--vehicle", "n_cars": "--cars", "n_magnets": "--magnets"}
    if shape and name != "moving-forces":
        key = next(iter(shape))
        raise ParameterError(rename[key], shape[key], "no --cars / --magnets with "
                             f"--vehicle {name} (only the moving-forces train takes a shape)")
    try:
        lib = vehicles.get(name, **(shape if name == "moving-forces" else {}))
    except ParameterError as exc:
        raise exc.renamed(rename) from None
    source = click.get_current_context().get_parameter_source("coupling")
    if source is None or source.name == "DEFAULT":
        coupling = lib.coupling
    elif lib.coupling == "uncoupled" and coupling != "uncoupled":
        raise ParameterError("--coupling", coupling, f"'uncoupled' with --vehicle {name} (a "
                             "moving force loads the guideway with its static load only)")
    return vehicles.with_vehicle(case, lib), coupling, f"{label}, vehicle {name}"


@click.command("presets")
def presets_command() -> None:
    """List the published cases usable with 'maglevsim run --preset NAME'."""
    from ..config.case import default_case_path

    width = max(len(name) for name in presets.PRESETS)
    for name, func in presets.PRESETS.items():
        doc = (func.__doc__ or "").strip().splitlines()
        click.echo(f"{name:<{width}}  {doc[0] if doc else ''}")
    click.echo(f"\ndefault case file ('maglevsim run' without a case): {default_case_path()}")
    from ..model import vehicles  # numpy only

    click.echo("\nvehicle library ('maglevsim run --vehicle NAME'):")
    width = max(len(name) for name in [*vehicles.LIBRARY, *vehicles.NOT_YET])
    for name in vehicles.LIBRARY:
        click.echo(f"{name:<{width}}  {vehicles.get(name).model}")
    from ..model.contact import RIGID_MODELS  # numpy only

    for name in vehicles.NOT_YET:
        click.echo(f"{name:<{width}}  {RIGID_MODELS[name]}; with --passage only")


# ------------------------------------------------------------------ single passage (issue 11)
# ``run CASE.toml`` with a [passage] table, or ``--passage``: maglevsim.runs.passage; the library is
# imported inside passage_command (start-up)
def passage_command(case_file: Path | None, given: dict[str, Any], *, speed: float | None,
                    speed_ratio: float | None, coupling: str, dt: float | None,
                    as_json: bool, out: Path | None, no_plot: bool,
                    vehicle: str | None = None, bridge: RunFeatures | None = None,
                    **overrides: Any) -> None:
    """Run and report a single passage (``run --passage``); ``vehicle``: ``--vehicle NAME``,
    a library vehicle instead of the case's (a rigid contact: :mod:`maglevsim.runs.contact`);
    ``bridge``: the ``--bridge`` options, its bridge quantities
    (:mod:`maglevsim.cli.output.passage_bridge`)."""
    names = option_names(given)
    if case_file is None:
        raise ParameterError("--passage", "given", "a case file CASE.toml with a [passage] "
                             "table (the viaduct's units), not --preset or the default case")
    if speed_ratio is not None:
        raise ParameterError("--speed-ratio", speed_ratio,
                             "--speed (m/s) or a [passage.speed] table: a viaduct's units "
                             "have different critical speeds")
    case, label = load_cli_case(case_file, None, given, **overrides)
    budgets = {k: given[k] for k in BUDGET_OPTIONS if k in given}
    if budgets:  # --max-steps / --max-memory: the passage's and its bridge quantities' budgets
        try:
            case = case.with_solver(**budgets)
        except ParameterError as exc:
            raise exc.renamed(option_names(given, {**OPTION_NAMES, **BUDGET_OPTIONS})) from None
    from ..config.passage import passage_from_dict

    doc = tomllib.loads(Path(case_file).read_bytes().decode("utf-8"))
    if doc.get("passage") is None:
        raise ParameterError("--passage", "given", f"a case file with a [passage] table "
                             f"({case_file} has none)")
    try:
        viaduct, profile = passage_from_dict(doc["passage"], case.guideway,
                                             Path(case_file).parent)
    except ParameterError as exc:
        raise exc.in_file(case_file) from None
    if profile is not None and speed is not None:
        raise ParameterError("--speed", speed, "no --speed with a [passage.speed] table (the "
                             "case file's speed profile), or leave that table out")
    if profile is None and speed is None:
        raise ParameterError("--speed", MISSING, "--speed (m/s) or a [passage.speed] table "
                             "in the case file")
    rigid = None
    if vehicle is not None:  # --vehicle NAME: a rigid contact, or a vehicle of the library
        from ..errors import check_choice
        from ..model import vehicles
        from ..model.contact import RIGID_LIBRARY  # numpy only

        check_choice("--vehicle", vehicle, [*vehicles.LIBRARY, *RIGID_LIBRARY])
        if vehicle in RIGID_LIBRARY:
            shape = [(k, overrides.get(k)) for k in ("n_cars", "n_magnets")
                     if overrides.get(k) is not None]
            if shape:
                raise ParameterError(OPTION_NAMES.get(shape[0][0], shape[0][0]), shape[0][1],
                                     f"no --cars / --magnets with --vehicle {vehicle} (only "
                                     "the moving-forces train takes a shape)")
            rigid, label = RIGID_LIBRARY[vehicle], f"{label}, vehicle {vehicle}"
        else:
            case, coupling, label = _library_vehicle(case, label, vehicle, coupling,
                                                     overrides.get("n_cars"),
                                                     overrides.get("n_magnets"))
    if bridge is not None:  # --bridge: the checks files read before the run
        from .output import passage_bridge as pbc

        bridge_checks = pbc.load_checks_option(bridge.checks)
        pbc.check_viaduct(viaduct)
    if out is not None:
        prepare_out(out)
    from ..runs.passage import simulate_passage  # the solver and numba: here, not for --help

    compile_notice()
    try:
        if rigid is not None:
            from ..runs.contact import simulate_passage as simulate_rigid

            res = simulate_rigid(rigid, viaduct, speed, profile=profile, coupling=coupling,
                                 dt=dt, solver=case.solver, name=case.name)
        else:
            with points_progress(sys.stderr.isatty(), "passage", "ms") as bar:
                res = simulate_passage(case, viaduct, speed, profile=profile,
                                       coupling=coupling, dt=dt, progress=bar)
    except ParameterError as exc:
        raise exc.renamed(names) from None
    pb = None
    if bridge is not None:
        try:
            pb = pbc.passage_bridge(res, static_correction=bridge.static_correction,
                                    checks=bridge_checks)
        except ParameterError as exc:
            raise exc.renamed(names) from None
    if out is not None:
        _write_passage(res, out)
        if pb is not None:
            pbc.write_outputs(pb, out, plots=not no_plot)
    if as_json:
        doc = {"summary": res.summary(), "units": res.peaks()}
        if pb is not None:
            doc["bridge"] = pbc.json_safe(pb.summary())
        click.echo(json.dumps(doc))
        return
    _print_passage(res, label)
    if pb is not None:
        pbc.print_tables(pb)
# ---------------------------------------------------------------------------------- EMS cases
# ``maglevsim run`` on an EMS case (``Case.ems``, an ``[ems]`` table): at speed or ``--hover``;
# a table of the magnets' extremes and one status line (``status: ok`` or the event with its
# time and magnet), or the summary as JSON; ``--out DIR`` writes summary.json, case.toml and
# result.nc (``maglevsim.io.save_ems``).
def _file_hovers(case_file: Path | None) -> bool:
    """Whether ``case_file`` says ``[ems] hover = true`` (False if it cannot be read: the
    case loader reports that)."""
    if case_file is None:
        return False
    try:
        doc = tomllib.loads(Path(case_file).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return False
    ems = doc.get("ems")
    return isinstance(ems, dict) and ems.get("hover") is True


def _run_options(case_file: Path | None):
    from ..config.ems import run_options
    from ..runs.ems import EmsRun

    if case_file is None:
        return EmsRun()
    doc = tomllib.loads(Path(case_file).read_text(encoding="utf-8"))
    try:
        return run_options(doc)
    except ParameterError as exc:
        raise exc.in_file(case_file) from None


def _run_ems(case, label: str, case_file: Path | None, *, hover: bool, speed: float | None,
            speed_ratio: float | None, dt: float | None, duration: float | None,
            as_json: bool, out: Path | None, stability: bool = True) -> None:
    """Run the EMS case and print / write its results."""
    if case.ems is None:
        raise ParameterError("--hover", True, "a case with EMS magnets (an [ems] table with "
                             "[ems.magnet] and [ems.controller])")
    from ..errors import check_positive

    if duration is not None:
        check_positive("--duration", duration)
    opts = _run_options(case_file)
    hover = hover or opts.hover
    if not hover and speed is None and speed_ratio is None:
        raise ParameterError("--speed", None, "a speed (--speed or --speed-ratio) or --hover "
                             "for an EMS case")
    if case.irregularity is not None:  # a rough guideway: ems_rough_output.py
        if hover:
            raise ParameterError("irregularity", "an [irregularity] table", "none with "
                                 "--hover (hovering over a rough guideway: not yet; an EMS "
                                 "case runs over its irregularity at speed)")
        from .output.ems_rough import run_ems_rough

        run_ems_rough(case, label, speed=speed, speed_ratio=speed_ratio, dt=dt, opts=opts,
                      as_json=as_json, out=out)
        return
    if out is not None:
        prepare_out(out)
    from ..runs.ems import hover as run_hover
    from ..runs.ems import transit
    from ..runs.steady import resolve_speed

    compile_notice()
    if hover:
        res = run_hover(case, opts.position(case), duration if duration is not None
                        else opts.duration, dt=dt, gap_error=opts.gap_error,
                        stop_at_limits=opts.stop_at_limits)
    else:
        v = resolve_speed(case, speed, speed_ratio)
        res = transit(case, v, opts.n_units, dt=dt, gap_error=opts.gap_error,
                      stop_at_limits=opts.stop_at_limits, stability=stability)
    summary = res.summary()
    if out is not None:
        _write_ems(res, summary, out)
    if as_json:
        click.echo(json.dumps(summary))
        return
    _print_ems(res, summary, label)
    click.echo(f"status: {res.message}")
    if res.stability is not None:
        click.echo(f"stability: {res.stability.text()}")
    if out is not None:
        click.echo(f"results written to {out}")


def _print_passage(res, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    s = res.summary()
    v = res.case.vehicle
    shape = (f"{v.n_cars} x {v.n_magnets} magnets" if hasattr(v, "n_cars")
             else f"{v.n_contacts} rigid contact{'s' if v.n_contacts > 1 else ''}")
    table = Table(title=f"{label}: single passage, {shape}, "
                  f"{s['units']} units, {s['coupling']}", title_justify="left")
    for col in ("unit", "start m", "span", "x/L", "max |w| m", "max |w| / y_m", "at t s"):
        table.add_column(col, justify="right")
    for r in res.peaks():
        table.add_row(str(r["unit"]), fmt(r["start"]),
                      f"{r['span_type']} {fmt(r['span_length'])} m", fmt(r["xi"]),
                      fmt(r["max_deflection"]), fmt(r["max_deflection_ratio"]),
                      fmt(r["peak_time"]))
    console = Console()
    console.print(table)
    summ = Table(title="passage", title_justify="left")
    summ.add_column("quantity")
    summ.add_column("value", justify="right")
    summ.add_column("unit")
    summ.add_row("viaduct length", fmt(s["viaduct_length"]), "m")
    summ.add_row("duration", fmt(s["duration"]), "s")
    summ.add_row("speed min / max", f"{fmt(s['speed_min'])} / {fmt(s['speed_max'])}", "m/s")
    summ.add_row("max deflection", fmt(s["max_deflection"]),
                 f"m (unit {s['max_deflection_unit']}, x/L = {fmt(s['max_deflection_xi'])}, "
                 f"t = {fmt(s['max_deflection_time'])} s)")
    if any(lab.startswith("car") for lab in res.dof_labels):  # a moving mass has no body
        summ.add_row("max car-body acceleration", fmt(s["max_car_acceleration"]), "m/s^2")
    summ.add_row("steps", str(s["steps"]), f"({s['n_slots']} slots)")
    console.print(summ)


def _write_passage(res, out: Path) -> None:
    """``summary.json``, ``peaks.csv``, ``histories.csv`` and ``passage.nc`` into ``out``."""
    from ..io.passage import passage_histories_csv, peaks_csv, save_passage

    write_texts(out, (("summary.json", json.dumps({"summary": res.summary(),
                                                   "units": res.peaks()}, indent=2) + "\n"),
                      ("peaks.csv", peaks_csv(res)), ("histories.csv", passage_histories_csv(res))))
    write_netcdf(out / "passage.nc", functools.partial(save_passage, res))
def _write_ems(res, summary: dict, out: Path) -> None:
    from ..config.case import case_to_toml
    from ..io import save_ems

    files = (("summary.json", json.dumps(summary, indent=2) + "\n"),
             ("case.toml", case_to_toml(res.case)))
    write_texts(out, files)
    write_netcdf(out / "result.nc", functools.partial(save_ems, res))


def _print_ems(res, s: dict, label: str) -> None:
    from rich.console import Console
    from rich.table import Table

    mode = "hover at standstill" if res.speed == 0 else f"at {fmt(res.speed)} m/s"
    table = Table(title=f"{label}: EMS, {mode}, dt {fmt(res.dt)} s; gaps and margin in m, "
                  "current in A, voltage in V, force in N", title_justify="left")
    table.add_column("magnet", no_wrap=True)
    for col in ("gap min", "gap max", "margin", "i max", "|u| max", "F max"):
        table.add_column(col, justify="right", no_wrap=True)
    for i, lab in enumerate(res.magnet_labels):
        table.add_row(lab, fmt(s["min_gap"][i]), fmt(s["max_gap"][i]),
                      fmt(s["min_gap_margin"][i]), fmt(s["max_current"][i]),
                      fmt(s["max_voltage"][i]), fmt(s["max_magnet_force"][i]))
    Console().print(table)
