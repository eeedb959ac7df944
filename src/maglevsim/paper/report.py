"""``maglevsim reproduce``: every figure of the paper, and a report on its claims.

For each preset (Table 1 as printed, and the corrected one) the figures are written as PNG and
vector PDF (TrueType fonts) under ``OUT/<preset>/``, each with a CSV of the numbers it draws
beside it, Figs. 6-9 also under the other reading of Table 1 (``fig7-per-magnet.png``), and
the whole study as ``OUT/<preset>/study.nc``. One ``report.md`` holds the run's provenance,
the rules of the verdicts, the claims with our numbers and verdicts, the readings of Fig. 3,
both readings of Table 1, the paper's numbers beside ours and the figures with captions;
``report.html`` is rendered from the same markdown (markdown-it-py), figures embedded.
"""

from __future__ import annotations

import base64
import datetime as _dt
import io
import subprocess
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from .._version import __version__
from ..files import atomic_write
from ..model import plausibility
from . import verdicts
from .claims import ARGUED, OUTSIDE, STAGGERED_TOL, Claim, check_claims, criterion
from .reproduce import READING_FIGURES, Study, StudySettings, run_study

__all__ = ["reproduce", "write_report", "draw_figures", "render_html", "PRESET_TITLES",
           "CAPTIONS", "provenance"]

PRESET_TITLES = {
    "cai-chen": "Table 1 as printed",
    "cai-chen-corrected": "Table 1 corrected (k_p = 1.45e6, k_s = k_v = 2.26e5 N/m; inferred)",
}

#: one caption per figure (the preset and reading are added)
CAPTIONS = {
    "fig3": "Fig. 3. Largest midspan (and xi = 1.5) deflection over y_m, and the largest magnet "
            "and car-body accelerations, against v/v_c; 1 car x 1 magnet; single span and "
            "two-span continuous unit, coupled (filled, solid) and uncoupled (open, dashed). "
            "Black crosses: the paper's peaks. Accelerations in m/s^2 (the paper's "
            "'acceleration ratios' divide by y_m and are not dimensionless as printed).",
    "fig3-readings": "The Fig. 3 discrepancy: the coupled single-span Y_g under every "
                     "reading of the paper of the table above, the uncoupled baseline dotted, "
                     "the paper's peaks as black crosses; below, the staggered (step-lagged) "
                     "scheme's relative difference from the coupled reference.",
    "fig4": "Fig. 4. Midspan deflection while the 1-car vehicle with 1, 2, 4, 8 magnets crosses "
            "a span at 100 m/s (steady state), continued to the end of the free vibration "
            "(until every mode has decayed to 5 %).",
    "fig5": "Fig. 5. Largest midspan deflection against speed, 1 car with 1, 2, 4, 8 magnets, "
            "coupled. Dotted line: the paper's 50 m/s above which 4 and 8 magnets are "
            "'almost the same'.",
    "fig6": "Fig. 6. Midspan deflection while trains of 1-4 cars (8 magnets each) cross a span "
            "at 100 m/s, to the end of the free vibration.",
    "fig7": "Fig. 7. Car 1 body acceleration for trains of 1-4 cars, one panel per train on a "
            "shared scale; shaded: the last (steady) unit period, over which the peak to peak "
            "is measured.",
    "fig8": "Fig. 8. Line spectrum of car 1 body acceleration, trains of 1-4 cars at 100 m/s: "
            "the mean square of each harmonic of v/L (PSD x resolution, g^2, independent of "
            "the record length). The PSD level of a line is this over the resolution stated "
            "in the legend; the lines of the four trains coincide and are drawn 0.08 Hz apart. "
            "The UTACV curve is not drawn (not shipped).",
    "fig9": "Fig. 9. Line spectrum of car 1 body acceleration, 2 cars at 50-150 m/s: the lines "
            "move with the speed (multiples of v/L).",
}


def _save(fig, path_stem: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    from ..plotting.paper import RC

    out = []
    with plt.rc_context(RC):
        for ext in ("png", "pdf"):
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=150)
            out.append(atomic_write(path_stem.with_suffix(f".{ext}"), buf.getvalue()))
    return out


def draw_figures(study: Study, out_dir: Path, suffix: str = "") -> dict[str, Path]:
    """Draw every figure of ``study`` into ``out_dir`` (PNG, PDF and CSV); returns figure name
    -> PNG path. ``suffix`` is added to the file names (``"-per-magnet"``)."""
    import matplotlib.pyplot as plt

    from ..plotting import paper
    from .tables import write_csvs

    out_dir.mkdir(parents=True, exist_ok=True)
    crit, _ = criterion()
    made: dict[str, Path] = {}
    figs = set(study.settings.figures)
    plan = [
        ("fig3", bool(study.fig3), lambda: paper.fig3(study), (7, 10)),
        ("fig3-readings", bool(study.fig3_variants), lambda: paper.fig3_readings(study),
         (7, 9)),
        ("fig4", bool(study.fig4), lambda: paper.fig4(study), None),
        ("fig5", bool(study.fig5), lambda: paper.fig5(study), None),
        ("fig6", bool(study.fig6) and "fig6" in figs, lambda: paper.fig6(study), None),
        ("fig7", bool(study.fig6) and "fig7" in figs, lambda: paper.fig7(study), None),
        ("fig8", bool(study.psd_cars) and "fig8" in figs,
         lambda: paper.fig8(study, criterion=crit), None),
        ("fig9", bool(study.psd_speeds), lambda: paper.fig9(study, criterion=crit), None),
    ]
    with plt.rc_context(paper.RC):
        for name, have, draw, size in plan:
            if not have:
                continue
            axes = draw()
            ax0 = axes[0] if isinstance(axes, (list, tuple, np.ndarray)) else axes
            fig = ax0.figure
            if size is not None:
                fig.set_size_inches(*size)
            made[name] = _save(fig, out_dir / f"{name}{suffix}")[0]
            plt.close(fig)
    write_csvs(study, out_dir, suffix)
    return made


# ------------------------------------------------------------------------------ provenance
def _commit() -> str:
    here = Path(__file__).resolve().parents[1]  # the package: its files decide "dirty"
    try:
        r = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"],
                           capture_output=True, text=True, timeout=5, check=False)
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--", "."],
                               capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return "unknown (not a git checkout)"
    if r.returncode != 0:
        return "unknown (not a git checkout)"
    return r.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip() else "")


def provenance(command: str | None, seconds: float | None = None) -> list[tuple[str, str]]:
    """Date, command, version and commit of this run (rows of the report's first table)."""
    rows = [("date", _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")),
            ("command", f"`{command}`" if command else "(called from Python)"),
            ("maglevsim", f"{__version__}, commit {_commit()}")]
    if seconds is not None:
        rows.append(("run time", f"{seconds:.0f} s"))
    return rows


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
    tol = next((r.case.solver.steady_tol for r in study.all_results), None)
    return [
        ("modes", f"{s.n_modes} per span (two-span units of Fig. 3: {2 * s.n_modes}); "
                  "Figs. 4-9: single span"),
        ("time step dt", f"{min(dts):.3g} .. {max(dts):.3g} s (automatic)" if dts else "-"),
        ("steady-state tolerance", f"{tol:g}" if tol is not None else "default"),
        ("units to steady state", f"{min(units)} .. {max(units)} (mean {np.mean(units):.1f})"
         if units else "-"),
        ("points at steady state", f"{int(np.sum(steady))} of {len(steady)}"),
        ("Fig. 3 speed ratios", f"{len(s.speed_ratios)} points, {min(s.speed_ratios):g} .. "
                                f"{max(s.speed_ratios):g}"),
        ("spectra", f"{s.psd_record:g} s of the periodic steady state, rectangular window; "
                    "drawn as line mean squares"),
        ("peak to peak", "over the last (steady) unit period"),
    ]


def _md_table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    def cell(x: object) -> str:
        return str(x).replace("|", "\\|").replace("\n", " ")
    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _rules() -> list[str]:
    return [
        "Every verdict is computed by a rule of `maglevsim.paper.verdicts` from the numbers in its "
        "row (`maglevsim.paper.claims`); no verdict is written by hand. The tolerances:",
        "",
        f"- a number the paper prints with one decimal (\"about 1.7 at 0.6\") is matched "
        f"within half a unit of that decimal, {verdicts.PRINTED_DIGIT_TOL:g}, value and "
        "location alike;",
        f"- \"good agreement\", \"remains the same\": within {verdicts.AGREEMENT_TOL:.0%} "
        "(judgement; the paper gives no number);",
        f"- \"almost the same\": within {verdicts.SAME_TOL:.0%} (judgement);",
        f"- \"decreases\": each step lower by more than {verdicts.DECREASE_TOL:.0%} (a smaller "
        "change is flat);",
        f"- the staggered (step-lagged) scheme is adequate when its Y_g is within "
        f"{STAGGERED_TOL:.0%} of the coupled reference (judgement);",
        f"- an explanation the paper gives is confirmed when a computed counter-experiment "
        f"without the cause removes at least {verdicts.CAUSE_SHARE:.0%} of the effect.",
        "",
        f"A claim the paper argues for a speed range is judged on that range (\"{ARGUED}\"); "
        f"the other range is a separate row (\"{OUTSIDE}\"), shown for information.",
    ]


def _variants_section(study: Study) -> list[str]:
    rows = study.fig3_variants
    if not rows:
        return []
    out = ["", "## The Fig. 3 discrepancy: every plausible reading of the paper", "",
           f"The coupled single-span peak, 1 car x 1 magnet, at all {rows[0].speed_ratio.size} "
           "speed ratios, for each reading (Table 1 as printed unless the row says "
           "otherwise); the largest coupled-uncoupled difference below v/v_c = 0.4 is taken "
           "against the uncoupled run of the same reading. Verdict: the paper's 1.5 at 0.4 "
           "by the rule above.", ""]
    table = []
    hits: list[str] = []
    pattern: list[str] = []
    for r in rows:
        value, loc = r.peak
        if r.ran:
            v = verdicts.peak_at(value, loc, 1.5, 0.4)
            if v == verdicts.CONFIRMED:
                hits.append(r.name)
            low, high = r.low_speed_difference, r.high_speed_difference
            if (low <= verdicts.AGREEMENT_TOL < high):
                pattern.append(r.name)
            table.append((r.name, f"{value:.3f}", f"{loc:.2f}", f"{100 * low:.2f} %",
                          f"{100 * high:.2f} %",
                          f"{int(np.sum(r.steady))} of {r.steady.size}", v, r.note))
        else:
            table.append((r.name, "-", "-", "-", "-", "-", verdicts.NOT_CHECKABLE, r.note))
    out.append(_md_table(("reading", "peak Y_g", "at v/v_c", "max |c - u| / u below 0.4",
                          "max |c - u| / u from 0.4", "steady", "paper's 1.5 at 0.4",
                          "what it changes"), table))
    ran = [r for r in rows if r.ran]
    peaks = [r.peak[0] for r in ran]
    locs = sorted({round(r.peak[1], 2) for r in ran})
    out += ["", "**Conclusion.** " + (
        f"No reading reproduces the paper's coupled peak of 1.5 at v/v_c = 0.4: the peaks lie "
        f"between {min(peaks):.3f} and {max(peaks):.3f}, at v/v_c = "
        + ", ".join(f"{x:.2f}" for x in locs)
        + ". The paper's coupled curve is not reproduced by maglevsim under any reading tried;"
        " its uncoupled curve is." if not hits else
        "The paper's coupled peak is matched by: " + ", ".join(hits) + ".")
        + (" The paper's pattern, coupled and uncoupled within "
           f"{verdicts.AGREEMENT_TOL:.0%} below v/v_c = 0.4 and apart by more above, is "
           "shown by: " + ", ".join(pattern) + " (its values are not)." if pattern else
           " No reading shows the paper's pattern (within "
           f"{verdicts.AGREEMENT_TOL:.0%} below v/v_c = 0.4, apart by more above).")]
    return out


def _readings_section(studies: dict[str, Study]) -> list[str]:
    out = ["", "## Both readings of Table 1", "",
           "Table 1 lists one magnet mass and one set of suspension constants. Read **per car** "
           "(maglevsim's default, `table1 = \"per-car\"`), a car on N magnets gives each magnet "
           "1/N of them; read **per magnet** (`table1 = \"per-magnet\"`), each magnet has them "
           "all. The paper most likely used per car: its Figs. 4-5 vary N while \"total force "
           "is held constant\", which only the per-car reading does, and its Fig. 3 vehicle "
           "(N = 1) is the same under both. Figs. 6-9 are drawn for both readings.", ""]
    rows = []
    for preset, st in studies.items():
        for reading, sub in [(st.table1, st), *st.readings.items()]:
            if not sub.fig6:
                continue
            v = next(iter(sub.fig6.values())).case.vehicle
            q = plausibility.quantities(v)
            found = plausibility.check_vehicle(v)
            plaus = ("yes" if not found else "no: " + ", ".join(
                f.split(" gives a ")[1].split(" (plausible")[0] for f in found))
            p2p = ", ".join(f"{m}: {float(r.car_acceleration_peak_to_peak[0]):.3g}"
                            for m, r in sub.fig6.items())
            a_w = ", ".join(f"{m}: {float(r.comfort(duration=0.0, criteria=())[0]['a_w']):.3g}"
                            for m, r in sub.fig6.items())
            rows.append((preset, reading, f"{q['secondary_frequency']:.3g}",
                         f"{q['secondary_deflection']:.3g}", plaus, p2p, a_w))
    out.append(_md_table(("preset", "reading", "car-body heave f_s (Hz), 8 magnets",
                          "car-body static deflection (m)", "plausible vehicle",
                          "car 1 peak to peak by cars (m/s^2)", "car 1 ISO a_w by cars (m/s^2)"),
                         rows))
    out += ["", "Plausibility: the ranges of `maglevsim.model.plausibility` (judgements: static "
            "deflections up to 2.5 m, car-body heave at least 0.2 Hz, magnet heave at least 1 Hz); "
            "`simulate` warns in one line outside them. Read per car, the corrected preset is "
            "a soft vehicle (0.35 Hz, about 2 m of sag) but inside them; read per magnet it "
            "is a common ride suspension (1.0 Hz, 0.25 m). That favours the per-magnet "
            "reading physically, the paper's \"total force held constant\" the per-car one; "
            "the paper does not say."]
    return out


def _anchors_section(claims: dict[str, list[Claim]]) -> list[str]:
    from .numbers import ANCHORS

    out = ["", "## The paper side by side", "",
           "The paper's own numbers and statements, read from its text, beside ours (the "
           "numbered ones are drawn on the figures as black markers).", ""]
    names = list(claims)
    rows = []
    for a in ANCHORS:
        cells = []
        for n in names:
            hit = next((c for c in claims[n] if c.key == a.claim), None)
            cells.append(f"{hit.ours} ({hit.verdict})" if hit else "-")
        rows.append((a.figure, f"\"{a.quote}\"", *cells))
    out.append(_md_table(("figure", "the paper", *names), rows))
    return out


def _figure_md(preset: str, study: Study, figures: dict[str, Path], out: Path) -> list[str]:
    md = []
    for name, png in figures.items():
        reading = study.table1
        if png.stem.endswith("-per-magnet") or png.stem.endswith("-per-car"):
            reading = png.stem.split("-", 1)[1]
        rel = png.relative_to(out).as_posix()
        md += [f"![{preset} {png.stem}]({rel})", "",
               f"*{CAPTIONS.get(name, CAPTIONS.get(name.split('-')[0], name))} Preset "
               f"{preset}, Table 1 "
               f"{reading}. Data: [{png.with_suffix('.csv').name}]"
               f"({png.with_suffix('.csv').relative_to(out).as_posix()}), vector: "
               f"[{png.with_suffix('.pdf').name}]"
               f"({png.with_suffix('.pdf').relative_to(out).as_posix()}).*", ""]
    return md


def report_markdown(studies: dict[str, Study], claims: dict[str, list[Claim]],
                    figures: dict[str, dict[str, Path]], out: Path, *,
                    command: str | None = None, seconds: float | None = None) -> str:
    """The text of ``report.md``."""
    crit, why = criterion()
    md = ["# maglevsim reproduction of Cai & Chen, *Vehicle/Guideway Interaction and Ride "
          "Comfort in Maglev Systems*", ""]
    md.append(_md_table(("run", ""), provenance(command, seconds)
                        + [("presets", "; ".join(f"{p}: {PRESET_TITLES.get(p, p)}, Table 1 "
                                                 f"read {s.table1}"
                                                 + (" (Figs. 6-9 also "
                                                    + ", ".join(s.readings) + ")"
                                                    if s.readings else "")
                                                 for p, s in studies.items()))]))
    md += ["", "## How the verdicts are reached", "", *_rules()]
    if crit is None:
        md += ["", f"**UTACV criterion: not shipped.** {why} ISO 2631-1 (weighted r.m.s. a_w "
               "and its comfort band) is shown instead; it is not the paper's criterion."]
    names = list(studies)
    md += ["", "## The claims at a glance", ""]
    keys: list[tuple[str, str, str]] = []
    for n in names:
        for c in claims[n]:
            if (c.key, c.claim, c.scope) not in keys:
                keys.append((c.key, c.claim, c.scope))
    rows = []
    for key, text, scope in keys:
        cells = []
        for n in names:
            got = next((c for c in claims[n] if c.key == key), None)
            cells.append(got.verdict if got else "-")
        rows.append((text, scope or "whole range", *cells))
    md.append(_md_table(("claim", "range", *names), rows))
    first = studies[names[0]]
    md += _variants_section(first)
    md += _readings_section(studies)
    md += _anchors_section(claims)
    for preset, study in studies.items():
        md += ["", f"## {preset}: {PRESET_TITLES.get(preset, preset)}", "", "### Claims", ""]
        md.append(_md_table(("claim", "range", "maglevsim", "rule", "verdict", "explanation"),
                            [(c.claim, c.scope or "whole range", c.ours, c.rule, c.verdict,
                              c.explanation) for c in claims[preset]]))
        for reading, sub in study.readings.items():
            sub_claims = check_claims(sub)
            if sub_claims:
                md += ["", f"Figs. 6-9 with Table 1 read {reading}:", ""]
                md.append(_md_table(("claim", "maglevsim", "verdict"),
                                    [(c.claim, c.ours, c.verdict) for c in sub_claims]))
        md += ["", "### Numerical settings", ""]
        md.append(_md_table(("setting", "value"), _settings_rows(study)))
        md += ["", "### Figures", "",
               f"The whole study: [{preset}/study.nc]({preset}/study.nc) (netCDF).", ""]
        md += _figure_md(preset, study, figures.get(preset, {}), out)
    return "\n".join(md) + "\n"


def render_html(markdown: str, base: Path, title: str = "maglevsim reproduction") -> str:
    """``markdown`` as a standalone HTML page (markdown-it-py, CommonMark with tables); the
    images are read from ``base`` and embedded as data URIs."""
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark").enable("table")
    default_image = md.renderer.rules["image"]  # type: ignore[attr-defined]

    def image(_renderer, tokens, idx, options, env):
        tok = tokens[idx]
        src = tok.attrGet("src") or ""
        path = base / src
        if src and not src.startswith(("data:", "http:", "https:")) and path.is_file():
            mime = "image/png" if path.suffix == ".png" else "application/octet-stream"
            tok.attrSet("src", f"data:{mime};base64,"
                               + base64.b64encode(path.read_bytes()).decode())
        return default_image(tokens, idx, options, env)

    md.add_render_rule("image", image)
    body = md.render(markdown)
    return ("<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
            f"<title>{title}</title><style>body{{font-family:sans-serif;max-width:1100px;"
            "margin:auto;padding:0 1em}table{border-collapse:collapse;font-size:90%}"
            "td,th{border:1px solid #999;padding:3px 5px;vertical-align:top}"
            "img{max-width:100%}</style></head><body>\n" + body + "</body></html>\n")


def write_report(studies: dict[str, Study], claims: dict[str, list[Claim]],
                 figures: dict[str, dict[str, Path]], out: Path, *,
                 command: str | None = None, seconds: float | None = None
                 ) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` (rendered from it) into ``out``."""
    text = report_markdown(studies, claims, figures, out, command=command, seconds=seconds)
    md_path = atomic_write(out / "report.md", text)
    html_path = atomic_write(out / "report.html", render_html(text, out))
    return md_path, html_path


def reproduce(out: str | Path, *, presets_: tuple[str, ...] = ("cai-chen", "cai-chen-corrected"),
              settings: StudySettings | None = None,
              progress: Callable[[str, int, int, str], None] | None = None,
              command: str | None = None) -> Path:
    """Compute every figure for each preset and write figures, data and report into ``out``.

    The readings of Fig. 3 (:mod:`maglevsim.paper.variants`, all of Table 1 as printed) are
    computed once, with the first preset. ``progress(preset, done, total, label)`` is called
    after each simulation. Returns the path of ``report.md``.
    """
    import time

    from ..io import write_netcdf
    from .tables import study_dataset

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = settings or StudySettings()
    studies, claims, figures = {}, {}, {}
    for i, p in enumerate(presets_):
        cb = None if progress is None else (lambda d, t, lab, p=p: progress(p, d, t, lab))
        with warnings.catch_warnings():  # Table 1 as printed is implausible on purpose: the
            warnings.simplefilter("ignore", plausibility.PlausibilityWarning)  # report says so
            study = run_study(p, s if i == 0 else replace(s, variants=False), progress=cb)
        studies[p] = study
        claims[p] = check_claims(study)
        figures[p] = draw_figures(study, out / p)
        for reading, sub in study.readings.items():
            extra = draw_figures(sub, out / p, suffix=f"-{reading}")
            figures[p].update({f"{k}-{reading}": v for k, v in extra.items()
                               if k in READING_FIGURES})
        write_netcdf(study_dataset(study), out / p / "study.nc")
    md, _ = write_report(studies, claims, figures, out, command=command,
                         seconds=time.perf_counter() - t0)
    return md
