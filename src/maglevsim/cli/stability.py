"""``maglevsim stability``: linear stability of EMS levitation, or of the periodic steady state.

At rest (default): the state matrix of an EMS preset about its static equilibrium
(:mod:`maglevsim.stability.ems`) on a rigid guideway (``--rigid``) or standing on the flexible
guideway with its front magnet at ``--x-front``; the eigenvalues table, the verdict and margin,
the dominant mode's frequency, damping and shape; ``--plot FILE`` the eigenvalues and a root
locus over ``--locus-gain``. At speed (``--speed``): the spectral radius of the unit-to-unit
map (:mod:`maglevsim.stability.monodromy`) of the EMS preset or of a passive Cai-Chen preset;
``--map-speeds``: a gain x speed map of it.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import MISSING, ParameterError
from .common import compile_notice, fmt, save_figure, writable_file

__all__ = ["stability_command", "STABILITY_PRESETS"]

#: presets of ``maglevsim stability`` (the EMS ones at rest; the passive ones at speed)
STABILITY_PRESETS = ("ems-two-point", "ems-train", "cai-chen", "cai-chen-corrected")
_UNITS = {"kp": "A/m", "kd": "A s/m", "current_gain": "V/A", "ki": "A/(m s)"}


def _parse_range(text: str) -> tuple[float, float, int]:
    parts = text.split(":")
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except (IndexError, ValueError):
        raise ParameterError("--locus-range", text, "LO:HI:N, e.g. 2000:20000:40") from None
    if len(parts) != 3 or not (0 < lo < hi) or not 2 <= n <= 2000:
        raise ParameterError("--locus-range", text, "LO:HI:N with 0 < LO < HI and 2 <= N <= "
                             "2000")
    return lo, hi, n


@click.command("stability")
@click.option("--preset", type=click.Choice(STABILITY_PRESETS), default="ems-two-point",
              show_default=True, help="The case.")
@click.option("--rigid", is_flag=True, help="Rigid guideway (default: standing on the "
              "flexible guideway).")
@click.option("--x-front", type=float, metavar="X", help="Front magnet's position on the "
              "guideway, m (default: the preset's).")
@click.option("--kp", type=float, metavar="A/m", help="Gap feedback gain k_p.")
@click.option("--kd", type=float, metavar="A s/m", help="Rate feedback gain k_d.")
@click.option("--current-gain", type=float, metavar="V/A", help="Current-loop gain k_I.")
@click.option("--rate", type=click.Choice(("gap", "absolute")), help="Rate fed back.")
@click.option("--modes", "n_modes", type=int, metavar="N", help="Modes per unit.")
@click.option("--cars", "n_cars", type=int, metavar="M", help="Cars (ems-train).")
@click.option("--magnets", "n_magnets", type=int, metavar="N", help="Magnets per car "
              "(ems-train).")
@click.option("--gains", type=click.Choice(("high-speed", "medium-low-speed")),
              help="Published gain set (ems-train).")
@click.option("--speed", type=float, metavar="V", help="At speed, m/s: the spectral radius "
              "of the unit-to-unit map (the periodic steady state's stability).")
@click.option("--count", type=int, default=12, show_default=True, metavar="K",
              help="Eigenvalues listed (rightmost first, one of each pair).")
@click.option("--plot", "plot", type=click.Path(path_type=Path), metavar="FILE",
              help="Write the eigenvalue plot and the root locus (.png, .pdf, .svg).")
@click.option("--locus-gain", type=click.Choice(("kp", "kd", "current_gain")),
              default="kp", show_default=True, help="Gain of the root locus.")
@click.option("--locus-range", metavar="LO:HI:N", help="Its values (default: 0.25x-4x the "
              "gain, 40 values, logarithmic).")
@click.option("--map-speeds", metavar="LO:HI:N", help="A gain x speed stability map of the "
              "EMS preset: the spectral radius of the unit-to-unit map at N speeds (m/s) for "
              "the --locus-gain values (default 8 of them); --plot draws it.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object on stdout.")
def stability_command(preset: str, rigid: bool, x_front: float | None, kp: float | None,
                      kd: float | None, current_gain: float | None, rate: str | None,
                      n_modes: int | None, n_cars: int | None, n_magnets: int | None,
                      gains: str | None, speed: float | None, count: int, plot: Path | None,
                      locus_gain: str, locus_range: str | None, map_speeds: str | None,
                      as_json: bool) -> None:
    """Linear stability: eigenvalues, verdict, margin and dominant mode.

    The verdict is Lyapunov's indirect method: stable when every eigenvalue of the state
    matrix has a negative real part (margin = -max Re, 1/s), unstable when one is positive;
    at speed, stable when the spectral radius of the unit-to-unit map is below 1.

    \b
    Examples:
      maglevsim stability
      maglevsim stability --preset ems-two-point --rigid --kp 20000
      maglevsim stability --preset ems-train --gains high-speed --json
      maglevsim stability --preset cai-chen-corrected --speed 50
      maglevsim stability --plot eig.png --locus-gain kp --locus-range 2000:30000:40
      maglevsim stability --map-speeds 20:100:5 --locus-range 3000:12000:4 --plot map.png
    """
    if plot is not None:
        from .common import figure_format

        figure_format("--plot", plot)
        writable_file("--plot", plot)
    if preset in ("cai-chen", "cai-chen-corrected"):
        if speed is None:
            raise ParameterError("--speed", MISSING, "a speed (m/s) for a passive preset (its "
                                 "stability is that of the periodic steady state)")
        _at_speed(preset, speed, n_cars, n_magnets, n_modes, as_json)
        return
    from ..model.ems_presets import ems_preset
    from ..stability import ems as linear

    own = {"ems-two-point": {"current_gain": "--current-gain"},
           "ems-train": {"n_cars": "--cars", "n_magnets": "--magnets", "gains": "--gains",
                         "x_front": "--x-front"}}
    given = {k: v for k, v in (("kp", kp), ("kd", kd), ("n_modes", n_modes),
                               ("current_gain", current_gain), ("n_cars", n_cars),
                               ("n_magnets", n_magnets), ("gains", gains),
                               ("x_front", x_front)) if v is not None}
    other = "ems-train" if preset == "ems-two-point" else "ems-two-point"
    for key, option in own[other].items():
        if key in given and key not in own[preset] and key != "x_front":
            raise ParameterError(option, given[key], f"an option of {other}, not {preset}")
    opts = {k: v for k, v in given.items() if k != "x_front" or preset == "ems-train"}
    names = {"kp": "--kp", "kd": "--kd", "n_modes": "--modes", **own["ems-two-point"],
             **own["ems-train"]}
    try:
        p = ems_preset(preset, **opts)
    except ParameterError as exc:
        raise exc.renamed(names) from None
    ctrl = p.controller
    if rate is not None:
        from dataclasses import replace

        ctrl = replace(ctrl, rate=rate)
    xf = p.x_front if x_front is None else x_front
    gw = None if rigid else p.guideway

    def build(c):
        return linear.linearise(p.vehicle, p.magnet, c, gw, x_front=xf)

    if map_speeds is not None:
        _map(p, ctrl, locus_gain, locus_range, map_speeds, plot, as_json, preset)
        return
    if speed is not None:  # the periodic steady state of the EMS train at speed
        from dataclasses import replace as _replace

        from ..solver import ems as control

        case = _replace(p.case(), ems=_replace(p.ems, controller=ctrl))
        _monodromy_report(preset, case, speed, as_json, control.default_step(case)[0])
        return
    try:
        lin = build(ctrl)
    except ParameterError as exc:
        raise exc.renamed(names) from None
    st = linear.analyse(lin)
    lam = st.eigenvalues
    listed = [z for z in lam if z.imag >= 0][:max(1, count)]
    summary = {"preset": preset, "guideway": "rigid" if rigid else "flexible",
               "x_front": None if rigid else xf, "law": ctrl.law, "kp": ctrl.kp,
               "kd": ctrl.kd, "rate": ctrl.rate, "current_gain": ctrl.current_gain,
               "i0": lin.i0.tolist(), "n_states": lin.n_states, **st.summary(),
               "dominant_shape": [{"state": s, "magnitude": m, "phase_deg": ph}
                                  for s, m, ph in st.shape_table()],
               "eigenvalues": [{"real": float(z.real), "imag": float(z.imag)}
                               for z in listed]}
    if plot is not None:
        base = float(getattr(ctrl, locus_gain))
        lo, hi, n = (_parse_range(locus_range) if locus_range is not None
                     else (0.25 * base, 4.0 * base, 40))
        import numpy as np

        values = np.geomspace(lo, hi, n).tolist()
        rows = linear.root_locus(build, ctrl, locus_gain, values)
        from ..plotting.ems import stability_figure

        ax = stability_figure(st, values, rows, locus_gain, _UNITS.get(locus_gain, ""),
                              title=f"{preset}, {summary['guideway']} guideway: {st.verdict}")
        save_figure(ax, plot, "--plot")
        summary["plot"] = str(plot)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    _print_table(summary, st)


def _print_table(summary: dict, st) -> None:
    import numpy as np
    from rich.console import Console
    from rich.table import Table

    con = Console()
    title = (f"{summary['preset']}, {summary['guideway']} guideway, law {summary['law']} "
             f"(kp {fmt(summary['kp'])} A/m, kd {fmt(summary['kd'])} A s/m, rate "
             f"{summary['rate']}): {summary['n_states']} states")
    t = Table(title=title, title_justify="left")
    for col in ("Re (1/s)", "Im (rad/s)", "f (Hz)", "damping ratio"):
        t.add_column(col, justify="right")
    for z in summary["eigenvalues"]:
        lam = complex(z["real"], z["imag"])
        zeta = -lam.real / abs(lam) if abs(lam) else 0.0
        t.add_row(fmt(lam.real), fmt(lam.imag), fmt(abs(lam.imag) / (2 * np.pi)), fmt(zeta))
    con.print(t)
    con.print(f"verdict: {st.verdict} (spectral abscissa {fmt(st.spectral_abscissa)} 1/s, "
              f"margin {fmt(st.margin)} 1/s)")
    con.print(f"dominant mode: {fmt(st.frequency)} Hz, damping ratio {fmt(st.damping_ratio)}; "
              "shape " + ", ".join(f"{s} {m:.3g}@{ph:.0f}deg"
                                   for s, m, ph in st.shape_table(4)))
    if "plot" in summary:
        con.print(f"wrote {summary['plot']}")


def _at_speed(preset: str, speed: float, n_cars: int | None, n_magnets: int | None,
              n_modes: int | None, as_json: bool) -> None:
    from ..errors import check_positive
    from ..model import presets

    check_positive("--speed", speed)
    kw = {k: v for k, v in (("n_cars", n_cars), ("n_magnets", n_magnets),
                            ("n_modes", n_modes)) if v is not None}
    case = presets.get(preset, **kw)
    _monodromy_report(preset, case, speed, as_json, None)


def _monodromy_report(preset: str, case, speed: float, as_json: bool,
                      dt: float | None) -> None:
    from ..errors import check_positive
    from ..stability.monodromy import UnitMap, monodromy
    from ..stability.periodic import COLUMNS_UP_TO  # the same choice as run and studies

    check_positive("--speed", speed)
    compile_notice()
    size = UnitMap(case, speed, dt=dt).size
    method = "columns" if size <= COLUMNS_UP_TO else "arnoldi"
    m = monodromy(case, speed, method=method, dt=dt)
    out = {"preset": preset, "speed": speed, "method": method, "state_size": size,
           **m.summary(), "multipliers": [{"real": float(z.real), "imag": float(z.imag),
                                           "modulus": float(abs(z))}
                                          for z in m.eigenvalues[:6]]}
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"{preset} at {fmt(speed)} m/s: spectral radius of the unit-to-unit map "
               f"{m.spectral_radius:.6g} ({m.verdict}; rate {fmt(m.rate)} 1/s per "
               f"T_u = {fmt(m.unit_time)} s; {method}, {m.applications} unit periods)")


def _map(p, ctrl, gain: str, locus_range: str | None, map_speeds: str, plot: Path | None,
         as_json: bool, preset: str) -> None:
    from dataclasses import replace

    import numpy as np

    from ..stability_map import gain_speed_map

    try:
        lo, hi, n = _parse_range(map_speeds)
    except ParameterError as exc:
        raise exc.at("--map-speeds") from None
    speeds = np.linspace(lo, hi, n)
    base = float(getattr(ctrl, gain))
    glo, ghi, gn = (_parse_range(locus_range) if locus_range is not None
                    else (0.5 * base, 2.0 * base, 8))
    values = np.geomspace(glo, ghi, gn)
    compile_notice()
    smap = gain_speed_map(replace(p, ems=replace(p.ems, controller=ctrl)), gain, values,
                          speeds)
    out = {"preset": preset, "gain": gain, "values": values.tolist(),
           "speeds": speeds.tolist(),
           "spectral_radius": [[float(x) for x in row] for row in smap["spectral_radius"]],
           "margin_at_rest": smap["margin_at_rest"].tolist()}
    if plot is not None:
        from ..plotting.ems import plot_stability_map

        save_figure(plot_stability_map(smap), plot, "--plot")
        out["plot"] = str(plot)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{preset}: spectral radius of the unit-to-unit map (< 1 stable)",
              title_justify="left")
    t.add_column(f"{gain} \\ v (m/s)")
    for v in speeds:
        t.add_column(fmt(v), justify="right")
    t.add_column("margin at rest (1/s)", justify="right")
    for g, row, rest in zip(values, smap["spectral_radius"], smap["margin_at_rest"],
                            strict=True):
        t.add_row(fmt(g), *(fmt(x) for x in row), fmt(rest))
    Console().print(t)
    if plot is not None:
        Console().print(f"wrote {plot}")
