"""``maglevsim reproduce``: every figure of the paper, and a report on its claims.

For each preset (Table 1 as printed, and the corrected one) the figures are written as PNG and
PDF under ``OUT/<preset>/``, and one ``report.md`` (and ``report.html`` with the figures
embedded) holds, per preset, the table of the paper's claims with our numbers and verdicts, and
the numerical settings used.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from . import __version__
from .files import atomic_write
from .reproduce import Claim, Study, StudySettings, _criterion, check_claims, run_study

__all__ = ["reproduce", "write_report", "PRESET_TITLES"]

PRESET_TITLES = {
    "cai-chen": "Table 1 as printed",
    "cai-chen-corrected": "Table 1 corrected (k_p = 1.45e6, k_s = k_v = 2.26e5 N/m; inferred)",
}


def _save(fig, path_stem: Path) -> list[Path]:
    out = []
    for ext in ("png", "pdf"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=120)
        out.append(atomic_write(path_stem.with_suffix(f".{ext}"), buf.getvalue()))
    return out


def draw_figures(study: Study, out_dir: Path) -> dict[str, Path]:
    """Draw every figure of ``study`` into ``out_dir``; returns figure name -> PNG path."""
    import matplotlib.pyplot as plt

    from .plotting import paper

    out_dir.mkdir(parents=True, exist_ok=True)
    crit, _ = _criterion()
    made: dict[str, Path] = {}
    figs = set(study.settings.figures)
    plan = [
        ("fig3", bool(study.fig3), lambda: paper.fig3(study), (7, 10)),
        ("fig4", bool(study.fig4), lambda: paper.fig4(study), None),
        ("fig5", bool(study.fig5), lambda: paper.fig5(study), None),
        ("fig6", bool(study.fig6) and "fig6" in figs, lambda: paper.fig6(study), None),
        ("fig7", bool(study.fig6) and "fig7" in figs, lambda: paper.fig7(study), None),
        ("fig8", bool(study.psd_cars) and "fig8" in figs,
         lambda: paper.fig8(study, criterion=crit), None),
        ("fig9", bool(study.psd_speeds), lambda: paper.fig9(study, criterion=crit), None),
    ]
    for name, have, draw, size in plan:
        if not have:
            continue
        axes = draw()
        ax0 = axes[0] if isinstance(axes, (list, tuple, np.ndarray)) else axes
        fig = ax0.figure
        if size is not None:
            fig.set_size_inches(*size)
        made[name] = _save(fig, out_dir / name)[0]
        plt.close(fig)
    return made


def _settings_rows(study: Study) -> list[tuple[str, str]]:
    units, dts, steady = [], [], []
    for sw in [*study.fig3.values(), *study.fig5.values()]:
        units += list(np.atleast_1d(sw.units_simulated))
        dts += list(np.atleast_1d(sw.dt))
        steady += list(np.atleast_1d(sw.steady_state))
    for r in study.all_results:
        units.append(r.units_simulated)
        dts.append(r.dt)
        steady.append(r.steady_state)
    s = study.settings
    case_solver = None
    for r in study.all_results:
        case_solver = r.case.solver
        break
    rows = [
        ("modes", f"{s.n_modes} per span (two-span units of Fig. 3: {2 * s.n_modes}); "
                  "Figs. 4-9: single span"),
        ("time step dt", f"{min(dts):.3g} .. {max(dts):.3g} s (automatic)" if dts else "-"),
        ("steady-state tolerance",
         f"{case_solver.steady_tol:g}" if case_solver else "default"),
        ("units to steady state", f"{min(units)} .. {max(units)} (mean {np.mean(units):.1f})"
         if units else "-"),
        ("points at steady state", f"{int(np.sum(steady))} of {len(steady)}"),
        ("Fig. 3 speed ratios", f"{len(s.speed_ratios)} points, {min(s.speed_ratios):g} .. "
                                f"{max(s.speed_ratios):g}"),
        ("PSD record", f"{s.psd_record:g} s of the periodic steady state, rectangular window"),
        ("maglevsim", __version__),
    ]
    return rows


def _md_table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    def cell(x: str) -> str:
        return str(x).replace("|", "\\|")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_report(studies: dict[str, Study], claims: dict[str, list[Claim]],
                 figures: dict[str, dict[str, Path]], out: Path) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out``."""
    crit, why = _criterion()
    md = ["# maglevsim reproduction of Cai & Chen, *Vehicle/Guideway Interaction and Ride "
          "Comfort in Maglev Systems*", ""]
    md.append("Every number below is computed by maglevsim; each claim of the paper is checked "
              "for Table 1 as printed and for the corrected preset.")
    if crit is None:
        md += ["", f"**UTACV criterion: not shipped.** {why} The PSDs are judged by ISO 2631-1 "
               "(weighted r.m.s. a_w and its comfort band) instead."]
    htm = ["<!doctype html><html><head><meta charset='utf-8'><title>maglevsim reproduction"
           "</title><style>body{font-family:sans-serif;max-width:1000px;margin:auto}"
           "table{border-collapse:collapse}td,th{border:1px solid #999;padding:4px}"
           "img{max-width:100%}</style></head><body>",
           "<h1>maglevsim reproduction of Cai &amp; Chen</h1>"]
    if crit is None:
        htm.append(f"<p><b>UTACV criterion: not shipped.</b> {html.escape(why)}</p>")
    if len(studies) > 1:
        names = list(studies)
        md += ["", "## The claims at a glance", "",
               "Where Table 1 as printed does not reproduce a claim, the other column shows "
               "whether the corrected preset does.", ""]
        first = claims[names[0]]
        rows = []
        for i, c in enumerate(first):
            rows.append((c.claim, *(claims[n][i].verdict if i < len(claims[n]) else "-"
                                    for n in names)))
        md.append(_md_table(("claim", *names), rows))
        htm.append("<h2>The claims at a glance</h2><table><tr><th>claim</th>"
                   + "".join(f"<th>{html.escape(n)}</th>" for n in names) + "</tr>")
        for row in rows:
            htm.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row)
                       + "</tr>")
        htm.append("</table>")
    for preset, study in studies.items():
        title = PRESET_TITLES.get(preset, preset)
        md += ["", f"## {preset}: {title}", "", "### Claims", ""]
        rows = [(c.claim, c.ours, c.verdict, c.explanation) for c in claims[preset]]
        md.append(_md_table(("claim", "maglevsim", "verdict", "explanation"), rows))
        md += ["", "### Numerical settings", ""]
        md.append(_md_table(("setting", "value"), _settings_rows(study)))
        md += ["", "### Figures", ""]
        htm.append(f"<h2>{html.escape(preset)}: {html.escape(title)}</h2><h3>Claims</h3>"
                   "<table><tr><th>claim</th><th>maglevsim</th><th>verdict</th>"
                   "<th>explanation</th></tr>")
        for row in rows:
            htm.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row)
                       + "</tr>")
        htm.append("</table><h3>Numerical settings</h3><table>")
        for k, v in _settings_rows(study):
            htm.append(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>")
        htm.append("</table><h3>Figures</h3>")
        for name, png in figures.get(preset, {}).items():
            rel = png.relative_to(out)
            md.append(f"![{preset} {name}]({rel.as_posix()})")
            md.append("")
            data = base64.b64encode(png.read_bytes()).decode()
            htm.append(f"<p><img alt='{name}' src='data:image/png;base64,{data}'></p>")
    htm.append("</body></html>")
    md_path = atomic_write(out / "report.md", "\n".join(md) + "\n")
    html_path = atomic_write(out / "report.html", "\n".join(htm))
    return md_path, html_path


def reproduce(out: str | Path, *, presets_: tuple[str, ...] = ("cai-chen", "cai-chen-corrected"),
              settings: StudySettings | None = None,
              progress: Callable[[str, int, int, str], None] | None = None) -> Path:
    """Compute every figure for each preset and write figures and report into ``out``.

    ``progress(preset, done, total, label)`` is called after each simulation. Returns the path
    of ``report.md``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    studies, claims, figures = {}, {}, {}
    for p in presets_:
        cb = None if progress is None else (lambda d, t, lab, p=p: progress(p, d, t, lab))
        study = run_study(p, settings, progress=cb)
        studies[p] = study
        claims[p] = check_claims(study)
        figures[p] = draw_figures(study, out / p)
    md, _ = write_report(studies, claims, figures, out)
    return md
