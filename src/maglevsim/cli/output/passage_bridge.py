"""The output of ``maglevsim run CASE.toml --passage --bridge``: a passage's bridge quantities.

Called from the passage path of :mod:`maglevsim.cli.run` (imported inside the command: the
CLI's command modules import only ``cli/common.py`` at the top, as for
:mod:`maglevsim.cli.output.rough`); no physics here; the library,
:func:`maglevsim.bridge.passage_quantities`, is imported inside the functions (start-up).
Prints the per-unit DAF / peak / margin tables and the governing values; ``--out DIR``
writes ``bridge.nc`` (:func:`maglevsim.io.save_passage_bridge`), ``bridge_summary.json``,
``bridge_peaks.csv``, ``bridge_envelope.csv``, ``bridge_reactions.csv`` and the plots of
:data:`maglevsim.plotting.bridge.PASSAGE_BRIDGE_PLOTS`.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from typing import Any

import click

from ...errors import ParameterError
from ..common import fmt, import_plotting, write_figures, write_netcdf, write_texts

__all__ = ["load_checks_option", "check_viaduct", "passage_bridge", "write_outputs", "print_tables",
           "json_safe", "TABLES"]

#: the CSV tables ``--out`` writes: file name -> ``PassageBridge.to_dataframe`` argument
TABLES = {"bridge_peaks.csv": "peaks", "bridge_envelope.csv": "envelope",
          "bridge_reactions.csv": "reactions"}


def load_checks_option(checks: tuple[str, ...]) -> list:
    """The ``--checks`` rows (default: every shipped checks file), read before the run so a
    bad file is one error line without a run."""
    from ...bridge.checks import list_checks, load_checks

    try:
        return load_checks(list(checks) if checks else list_checks())
    except ParameterError as exc:
        raise exc.renamed({"checks": "--checks"}) from None


def check_viaduct(viaduct) -> None:
    """Before the run: the units ``--bridge`` can evaluate (built-in modes), one error line
    naming ``--bridge`` otherwise."""
    from ...bridge.passage import check_built_in

    try:
        check_built_in(viaduct.units)
    except ParameterError as exc:
        raise exc.at("--bridge", True) from None


def passage_bridge(res, *, static_correction: bool, checks: list):
    """:func:`maglevsim.bridge.passage_quantities` of the passage ``res``."""
    from ...bridge import passage_quantities

    return passage_quantities(res, static_correction=static_correction, checks=checks)


def json_safe(doc: dict) -> dict:
    """``doc`` with NaN / inf floats as ``None`` (strict JSON)."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in doc.items()}


def write_outputs(pb, out: Path, *, plots: bool) -> list[Path]:
    """Write the netCDF file, the summary, the CSV tables and (if ``plots``) the plots."""
    from ...io import save_passage_bridge

    texts: list[tuple[str, str]] = [
        ("bridge_summary.json", json.dumps(json_safe(pb.summary()), indent=2) + "\n")]
    texts += [(fname, pb.to_dataframe(which).to_csv(index=False, float_format="%.17g"))
              for fname, which in TABLES.items()]
    written = write_texts(out, texts)
    written.append(write_netcdf(out / "bridge.nc", functools.partial(save_passage_bridge, pb)))
    if not plots:
        return written
    bridge_plots = import_plotting("bridge", "bridge plots")
    if bridge_plots is None:
        return written
    return written + write_figures(out, ((fname, functools.partial(draw, pb)) for fname, draw
                                         in bridge_plots.PASSAGE_BRIDGE_PLOTS.items()))


def _f(x: Any) -> str:
    return "-" if isinstance(x, float) and math.isnan(x) else fmt(x)


def print_tables(pb) -> None:
    """The per-unit DAFs, peaks and margins, then the governing values."""
    from rich.console import Console
    from rich.table import Table

    corr = "static correction" if pb.static_correction else "plain modal sum"
    rows = pb.to_dataframe("peaks").to_dict("records")
    console = Console()
    dafs = Table(title=f"DAF per unit (dynamic max / static max of the same train; {corr}); "
                 "M+ sagging, M- hogging, R reactions", title_justify="left")
    for col in ("unit", "span", "DAF w", "DAF M+", "DAF M-", "DAF V", "DAF R", "mean v m/s"):
        dafs.add_column(col, justify="right")
    for r in rows:
        span = ("2 x " if r["span_type"] == "two-span" else "") + f"{fmt(r['span_length'])} m"
        dafs.add_row(str(r["unit"]), span,
                     *(_f(r[k]) for k in ("daf_deflection", "daf_moment_sagging",
                                          "daf_moment_hogging", "daf_shear", "daf_reaction",
                                          "speed")))
    console.print(dafs)
    peaks = Table(title="peaks per unit: |w| mm, M kN m, |V| kN, R kN (upward), |a| m/s^2",
                  title_justify="left")
    for col in ("unit", "max |w|", "max M+", "max M-", "max |V|", "max R", "min R", "max |a|"):
        peaks.add_column(col, justify="right")
    scale = {"max_deflection": 1e3, "max_moment_sagging": 1e-3, "max_moment_hogging": 1e-3,
             "max_shear": 1e-3, "max_reaction": 1e-3, "min_reaction": 1e-3,
             "max_deck_acceleration": 1.0}
    for r in rows:
        peaks.add_row(str(r["unit"]), *(_f(r[k] * f) for k, f in scale.items()))
    console.print(peaks)
    names = list(dict.fromkeys(c.name for c in pb.checks))
    if names:
        legend = "; ".join(f"C{i + 1} {n}" for i, n in enumerate(names))
        margins = Table(title=f"code-check margins per unit, limit - demand (utilisation): "
                        f"{legend}", title_justify="left")
        margins.add_column("unit", justify="right")
        for i, _n in enumerate(names):
            margins.add_column(f"C{i + 1}", justify="right")
        for r in rows:
            margins.add_row(str(r["unit"]), *(f"{fmt(r['margin_' + n])} "
                                              f"({r['utilisation_' + n]:.3f})" for n in names))
        console.print(margins)
    s = pb.summary()
    gov = Table(title="governing values over the viaduct", title_justify="left")
    for col in ("quantity", "value", "unit", "x m", "t s"):
        gov.add_column(col, justify="right" if col != "quantity" else "left")
    for q in ("deflection", "moment_sagging", "moment_hogging", "shear", "reaction"):
        k = f"daf_{q}"
        if not math.isnan(s[k]):
            gov.add_row(f"DAF {q}", f"{s[k]:.4f}", str(s["governing_unit_" + k]),
                        fmt(s["governing_x_" + k]), fmt(s["governing_time_" + k]))
    for m, units in (("deflection", "m"), ("moment_sagging", "N m"),
                     ("moment_hogging", "N m"), ("shear", "N"), ("reaction", "N"),
                     ("deck_acceleration", "m/s^2")):
        gov.add_row(f"max {m} ({units})", fmt(s[f"max_{m}"]), str(s[f"max_{m}_unit"]),
                    fmt(s[f"max_{m}_x"]), fmt(s[f"max_{m}_time"]))
    gov.add_row("min reaction (N)", fmt(s["min_reaction"]), str(s["min_reaction_unit"]),
                fmt(s["min_reaction_x"]), fmt(s["min_reaction_time"]))
    for n in names:
        ok = "ok" if s[f"passes_{n}"] else "EXCEEDED"
        gov.add_row(f"check {n}: min margin ({ok})", fmt(s[f"min_margin_{n}"]),
                    str(s[f"min_margin_unit_{n}"]), "", "")
    console.print(gov)
    click.echo(f"max |w| / y_m (paper's ratio, whole-train y_m of a unit): "
               f"{s['deflection_ratio_ym']:.4f}")
    if not pb.static_correction:
        click.echo(f"note: moments, shears and reactions are the plain sum of {s['n_modes']} "
                   "or more modes, which converges slowly (docs/architecture.md, \"Bridge "
                   "quantities\"); --static-correction adds the truncated modes' static part")
