"""The paper's studies on a reduced grid: data, claims and their verdicts, figures and report.

Each verdict is checked twice: the rule applied to the claim's own numbers gives the verdict
(``verdicts.judge``), and the numbers are recomputed here from the study's arrays, by code
that does not go through :mod:`maglevsim.paper.claims`.
"""

import re

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.paper import verdicts
from maglevsim.paper.report import draw_figures, write_report
from maglevsim.paper.reproduce import FIGURES, StudySettings, check_claims, run_study

SMALL = StudySettings(speed_ratios=(0.2, 0.4, 0.6), fig5_speeds=(40.0, 100.0),
                      fig9_speeds=(100.0,), n_modes=3, psd_record=2.0)


@pytest.fixture(scope="module")
def study():
    return run_study("cai-chen-corrected", SMALL)


@pytest.fixture(scope="module")
def claims(study):
    return {c.key: c for c in check_claims(study)}


def test_study_has_every_figure(study):
    assert set(study.fig3) == {(g, c) for g in ("single", "two-span")
                               for c in ("coupled", "uncoupled")}
    assert set(study.fig4) == {1, 2, 4, 8} and set(study.fig5) == {1, 2, 4, 8}
    assert set(study.fig6) == {1, 2, 3, 4} and set(study.psd_cars) == {1, 2, 3, 4}
    assert set(study.fig6_no_kv) == {1, 2, 3, 4}
    assert all(r.case.vehicle.intercar_stiffness == 0.0 for r in study.fig6_no_kv.values())
    assert all(r.steady_state for r in study.all_results)
    # the two-span unit of Fig. 3 has the same modes per span as the single span
    assert study.fig3[("two-span", "coupled")].case.guideway.n_modes == 6
    # Figs. 6-9 under the other reading of Table 1: each magnet has Table 1's magnet mass
    other = study.readings["per-magnet"]
    assert other.table1 == "per-magnet" and set(other.fig6) == {1, 2, 3, 4}
    assert other.fig6[1].case.vehicle.magnet_mass == ms.presets.TABLE1["magnet_mass"]
    # the readings of Fig. 3 cover every speed ratio of the study
    assert all(r.speed_ratio.tolist() == list(SMALL.speed_ratios)
               for r in study.fig3_variants)


def test_every_verdict_follows_its_rule(claims):
    assert len(claims) >= 20
    for c in claims.values():
        assert c.verdict in verdicts.VERDICTS
        assert verdicts.judge(c.rule_name, c.numbers) == c.verdict, c.key
        assert c.rule  # the rule in words is shown with the verdict


def _yg(sw, xi=0.5):
    k = [float(x) for x in sw.obs_xi].index(xi)
    return sw.max_deflection[:, k] / sw.static_deflection


def test_fig3_numbers_recomputed(study, claims):
    a = np.array(SMALL.speed_ratios)
    yu = _yg(study.fig3[("single", "uncoupled")])
    yc = _yg(study.fig3[("single", "coupled")])
    n = claims["fig3-uncoupled-peak"].numbers
    assert (n["value"], n["location"]) == (yu.max(), a[np.argmax(yu)])
    n = claims["fig3-coupled-peak"].numbers
    assert (n["value"], n["location"]) == (yc.max(), a[np.argmax(yc)])
    # maglevsim's coupled peak is not the paper's 1.5 at 0.4 on this grid: not confirmed
    assert claims["fig3-coupled-peak"].verdict == "not confirmed"
    low = a < 0.4
    assert claims["fig3-agree-low"].numbers["value"] == pytest.approx(
        np.max(np.abs(yc[low] - yu[low]) / yu[low]), rel=1e-12)
    # the two-span rows are split at the paper's v/v_c = 0.5
    argued = claims["fig3-two-span-smaller-argued"].numbers
    assert len(argued["values"]) == int(np.sum(a < 0.5))
    assert claims["fig3-two-span-smaller-argued"].scope != \
        claims["fig3-two-span-smaller-outside"].scope


def test_fig7_cause_from_the_counter_experiment(study, claims):
    def p2p(res):  # over the last unit period: the last steps_per_unit samples
        return np.ptp(res.car_acceleration[0][-res.steps_per_unit:])
    with_kv = {m: p2p(r) for m, r in study.fig6.items()}
    no_kv = {m: p2p(r) for m, r in study.fig6_no_kv.items()}
    assert claims["fig7-p2p"].numbers["values"] == [with_kv[m] for m in (2, 3, 4)]
    shares = [((1 - with_kv[m] / with_kv[1]) - (1 - no_kv[m] / no_kv[1]))
              / (1 - with_kv[m] / with_kv[1]) for m in (2, 3, 4)]
    assert claims["fig7-cause"].numbers["value"] == pytest.approx(min(shares), rel=1e-9)


def test_staggered_and_from_rest_numbers(study, claims):
    rows = {r.name: r for r in study.fig3_variants}
    stag, base = rows["staggered (the paper's sequence)"], rows[
        "baseline (Table 1 as printed, per car)"]
    err = np.abs(stag.coupled - base.coupled) / base.coupled
    a = stag.speed_ratio
    assert claims["staggered-argued"].numbers["value"] == err[a <= 0.5].max()
    units, steady = study.spans_from_rest
    assert units.shape == (3,) and units.min() >= 2
    c = claims["steady-from-rest"]
    assert c.numbers["value"] == (units.max() if steady.all() else 200)


def test_variants_table_rows(study):
    rows = {r.name: r for r in study.fig3_variants}
    # one magnet: the per-magnet reading is the per-car vehicle, so the same numbers
    assert np.array_equal(rows["Table 1 per magnet"].coupled,
                          rows["baseline (Table 1 as printed, per car)"].coupled)
    k21 = rows["printed factor 2 in K21"]
    assert not k21.ran and "statically unstable" in k21.note
    # a fixed number of units from rest is not a steady state
    rest = rows["from rest, 100 spans (printed)"]
    assert not rest.steady.any() and np.all(np.isfinite(rest.coupled))


def test_psd_lines_do_not_depend_on_record_length(study):
    from maglevsim.paper.claims import line_powers
    from maglevsim.paper.reproduce import _spectrum

    res = study.fig6[2]
    f0 = res.speed / res.case.guideway.span_length
    short, long_ = _spectrum(res, 2.0), _spectrum(res, 7.0)
    assert short.resolution != long_.resolution
    # a line's mean square (PSD x resolution) is the record's, not the record length's:
    # the same to round-off (1e-9)
    np.testing.assert_allclose(line_powers(long_, f0), line_powers(short, f0), rtol=1e-9)


def test_figures_csv_and_report_are_written(study, tmp_path):
    figs = draw_figures(study, tmp_path / "p")
    assert set(figs) == set(FIGURES) | {"fig3-readings"}
    for png in figs.values():
        assert png.stat().st_size > 5000
        pdf = png.with_suffix(".pdf").read_bytes()
        # TrueType (Type 42) fonts embedded, no Type 3 (the journal's requirement)
        assert b"/FontFile2" in pdf and b"/Type3" not in pdf
        header = png.with_suffix(".csv").read_text().splitlines()[0]
        assert len(header.split(",")) >= 2
    md, html = write_report({"cai-chen-corrected": study},
                            {"cai-chen-corrected": check_claims(study)},
                            {"cai-chen-corrected": figs}, tmp_path, command="test")
    text = md.read_text()
    assert "| claim | range | maglevsim | rule | verdict | explanation |" in text
    assert "fig3.png" in text and "commit" in text and "`test`" in text
    page = html.read_text()
    # rendered from the same markdown: one <img> per figure, one <table> per markdown table
    assert page.count("<img") == text.count("![")
    assert page.count("<table>") == len(re.findall(r"^\|---", text, re.M))
    assert "data:image/png;base64," in page


def test_spectrum_figure_spans_at_most_12_decades(study):
    import matplotlib

    matplotlib.use("Agg")
    from maglevsim.plotting import paper

    ax = paper.fig8(study)
    lo, hi = ax.get_ylim()
    assert np.log10(hi / lo) <= 12.0
    import matplotlib.pyplot as plt
    plt.close(ax.figure)


def test_study_netcdf(study, tmp_path):
    import xarray as xr

    from maglevsim.io import write_netcdf
    from maglevsim.paper.tables import study_dataset

    path = write_netcdf(study_dataset(study), tmp_path / "study.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["fig3_Y_g_single_xi0.5_coupled"].values,
                                      _yg(study.fig3[("single", "coupled")]))
        assert ds["variant_Y_g_coupled"].shape == (len(study.fig3_variants), 3)


def test_result_comfort():
    res = ms.simulate(ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=3),
                      speed=100.0)
    out = res.comfort(duration=2.0)
    assert len(out) == 2
    for car in out:
        assert car["a_w"] > 0 and np.isfinite(car["sperling_wz"])
        assert car["spectrum"].units == "g^2/Hz"


def test_cli_reproduce_subset(tmp_path):
    r = CliRunner().invoke(cli, ["reproduce", "--out", str(tmp_path), "--figures", "fig4",
                                 "--preset", "cai-chen-corrected", "--workers", "1"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "cai-chen-corrected" / "fig4.png").exists()
    assert (tmp_path / "cai-chen-corrected" / "fig4.csv").exists()
    assert (tmp_path / "report.md").exists() and (tmp_path / "report.html").exists()


@pytest.mark.parametrize("args,fragment", [
    (["--figures", "fig10"], "did you mean"),
    (["--points", "1"], "--points=1"),
    (["--workers", "0"], "--workers=0"),
])
def test_cli_reproduce_bad_input(tmp_path, args, fragment):
    r = CliRunner().invoke(cli, ["reproduce", "--out", str(tmp_path), *args])
    assert r.exit_code == 2
    assert fragment in r.output
    assert "Traceback" not in r.output


@pytest.mark.parametrize("reading", ["per-car", "per-magnet"])
def test_paper_sweeps_are_the_shipped_study_files(reading):
    """``reproduce`` runs Figs. 3 and 5 from ``data/studies/fig3.toml`` / ``fig5.toml`` (what
    ``maglevsim study`` runs): their grids, with the preset, the reading and the modes set,
    are the cases the figures were built from before (the preset functions')."""
    from maglevsim.model import presets
    from maglevsim.paper.reproduce import paper_sweeps

    fig3 = paper_sweeps("fig3", "cai-chen-corrected", reading, {"speed_ratio": (0.1, 0.5)},
                        {"guideway.n_modes": (3, 6)})
    assert list(fig3) == [(gw, c) for gw in ("single", "two-span")
                          for c in ("coupled", "uncoupled")]
    for (gw, _), (case, speeds) in fig3.items():
        assert case == presets.get("cai-chen-corrected", table1=reading, guideway=gw,
                                   n_modes=3 if gw == "single" else 6)
        assert speeds == {"speed_ratio": [0.1, 0.5]}
    fig5 = paper_sweeps("fig5", "cai-chen", reading, {"speed": (10.0, 20.0)},
                        {"guideway.n_modes": 3})
    assert list(fig5) == [(n, "coupled") for n in (1, 2, 4, 8)]
    for (n, _), (case, _) in fig5.items():
        assert case == presets.get("cai-chen", table1=reading, n_magnets=n, n_modes=3)
