"""User modal data end to end (issue 11): case files, the per-slot kernel, result files, CLI.

Reference throughout: the built-in simply supported span (exact sine modes, Eq. 21). Its modes
sampled at n_x points and given back as user data are a natural cubic spline of them, whose
error is O(h^4) in the shapes and O(h^3) in the slopes (de Boor 1978, Ch. IV-V); the kernel
evaluates that very spline (``hooks.table_eval`` on ``ModalGuideway.spline_coefficients``),
so a run on sampled modes differs from the built-in run by the spline's interpolation error
only. The tolerances are those of ``tests/test_modal_data.py`` (same sampling, same bound):
the peak deflection within 1e-6 at 41 samples (measured here 7e-8 at constant speed, 8e-8
accelerating), falling by at least 8x per halving of h (observed order >= 3; measured
3.6-4.1), the vehicle accelerations within 1e-4 of their peak (measured 2.4e-5 and 2.7e-5)
with observed order >= 2.5 (the slopes' O(h^3) enters them through u'; measured 2.8-4.4).
"""

from __future__ import annotations

import dataclasses
import shutil
import tomllib
from importlib import resources

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.config.case import case_from_dict, case_to_toml, load_case
from maglevsim.config.passage import load_passage
from maglevsim.errors import ParameterError
from maglevsim.model.modal_data import (
    ModalGuideway,
    load_modal_data,
    modal_guideway,
    write_modal_csv,
)
from maglevsim.model.viaduct import SpeedProfile

CASE = ms.presets.cai_chen(n_modes=6, corrected=True)
GW = CASE.guideway
CASES = resources.files("maglevsim") / "data" / "cases"


def _sampled(nx: int, gw=GW, **kw):
    x = np.linspace(0.0, gw.unit_length, nx)
    phi, _ = gw.shapes(x)
    args = dict(span_length=gw.span_length, mass_per_length=gw.mass_per_length,
                bending_stiffness=gw.bending_stiffness, damping=gw.damping_ratio)
    args.update(kw)
    return x, phi, modal_guideway(x, phi, gw.modes.freq, **args)


def _orders(errs) -> np.ndarray:
    e = np.asarray(errs)
    return np.log2(e[:-1] / e[1:])


# ------------------------------------------------------------------ the kernel
def test_kernel_evaluates_the_same_spline_as_the_guideway():
    # the compiled table_eval against scipy's evaluation of the same piecewise cubic, at
    # points inside the unit and just outside it (a stage position half a step beyond a
    # support: the end pieces are continued, as scipy's spline does): equal to rounding
    # (1e-12 of the largest shape / slope; the two evaluate the cubic in different orders)
    from maglevsim.solver.hooks import table_eval

    _, _, mg = _sampled(41)
    knots, coeffs = mg.spline_coefficients()
    xs = np.r_[-0.05, 0.0, np.random.default_rng(1).uniform(0.0, 25.0, 200), 12.5, 25.0, 25.05]
    kind = np.full(mg.n_modes, 2, dtype=np.int64)
    phi = np.zeros((xs.size, mg.n_modes))
    dphi = np.zeros_like(phi)
    for row, x in enumerate(xs):
        table_eval(float(x), knots.size, knots, coeffs, kind, phi, dphi, row)
    ref, dref = mg.shapes(xs)
    assert np.abs(phi - ref.T).max() <= 1e-12 * np.abs(ref).max()
    assert np.abs(dphi - dref.T).max() <= 1e-12 * np.abs(dref).max()


def _passage_errors(profile=None):
    kw = {"profile": profile} if profile is not None else {"speed": 100.0}
    ref = ms.simulate_passage(CASE, ms.Viaduct((GW, GW, GW), approach=30.0, exit=30.0), **kw)
    peak, hist, acc = [], [], []
    for nx in (41, 81, 161):
        _, _, mg = _sampled(nx)
        res = ms.simulate_passage(CASE, ms.Viaduct((mg, GW, mg), approach=30.0, exit=30.0),
                                  **kw)
        assert res.steps == ref.steps  # same steps: the shapes are the only difference
        peak.append(max(np.abs(res.units[u].max_deflection / ref.units[u].max_deflection
                               - 1).max() for u in (0, 2)))
        # the first mode's history (it carries the deflection; the higher modes' errors,
        # bounded below too, mix signs and phases, so their ratio per halving fluctuates)
        hist.append(max(np.abs(res.units[u].unit_modal[0] - ref.units[u].unit_modal[0]).max()
                        / np.abs(ref.units[u].unit_modal[0]).max() for u in (0, 2)))
        for u in (0, 2):  # every mode's history within the same 1e-6 of the largest
            assert (np.abs(res.units[u].unit_modal - ref.units[u].unit_modal).max()
                    <= 1e-6 * np.abs(ref.units[u].unit_modal).max())
        acc.append(np.abs(res.acceleration - ref.acceleration).max()
                   / np.abs(ref.acceleration).max())
        # the built-in unit between them sees the modal units only through the vehicle
        np.testing.assert_allclose(res.units[1].max_deflection, ref.units[1].max_deflection,
                                   rtol=1e-6, atol=0)
    return peak, hist, acc


def test_passage_mixing_built_in_and_modal_units_matches_the_built_in_and_converges():
    peak, hist, acc = _passage_errors()
    assert peak[0] <= 1e-6 and hist[0] <= 1e-6  # spline interpolation error (docstring)
    assert acc[0] <= 1e-4
    assert np.all(_orders(peak) >= 3.0), peak
    assert np.all(_orders(hist) >= 3.0), hist
    assert np.all(_orders(acc) >= 2.5), acc


def test_accelerating_passage_over_modal_units_matches_the_built_in_and_converges():
    # the motion x0 + v0 t + a t^2 / 2 puts the stage positions off any grid: the kernel
    # evaluates the splines in place (no half-step table)
    peak, hist, acc = _passage_errors(SpeedProfile(kind="accelerating", speed=60.0, accel=2.0))
    assert peak[0] <= 1e-6 and hist[0] <= 1e-6
    assert acc[0] <= 1e-4
    assert np.all(_orders(peak) >= 3.0), peak
    assert np.all(_orders(hist) >= 3.0), hist
    assert np.all(_orders(acc) >= 2.5), acc


def test_two_span_modal_unit_between_built_in_single_spans():
    # slots of different unit types and mode counts in one ring (built-in sines, the
    # two-span unit's symmetric modes, user splines; padded modes): the two-span unit's
    # modes sampled at 161 points of its 50 m (the tolerance of test_modal_data.py's
    # two-span check, 1e-6; measured 8e-9) against the same viaduct with the built-in unit
    case = ms.presets.cai_chen(n_modes=6, corrected=True, guideway="two-span")
    two = case.guideway
    _, _, mg = _sampled(161, two, span_type="two-span")
    via = [ms.Viaduct((GW, g, GW), approach=20.0, exit=10.0) for g in (two, mg)]
    ref, res = (ms.simulate_passage(case, v, speed=90.0) for v in via)
    for a, b in zip(res.units, ref.units, strict=True):
        np.testing.assert_allclose(a.max_deflection, b.max_deflection, rtol=1e-6, atol=0)


def test_viaduct_of_built_in_units_is_unchanged_by_the_table_fields():
    # a viaduct without user data: its slots hold no spline (s_tn = 0), the same arithmetic
    # as before; the per-slot kernel with equal units equals the series kernel bit for bit
    # (tests/test_passage.py); here: the fields are empty placeholders
    from maglevsim.solver.model import viaduct_guideway_model

    gm = viaduct_guideway_model([GW, GW], np.array([0.0, 25.0, 50.0]), 2)
    assert gm.s_tn.tolist() == [0, 0] and gm.s_tc.shape[2] == 0


# ------------------------------------------------------------------ case files
def test_shipped_csv_is_the_built_in_span_sampled():
    # the example file is what its header says: Table 1's span's sine modes at 101 points
    # (the file's numbers, written with repr: equal to the last bit up to the libm's sin)
    gw = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=8).guideway
    lines = [ln for ln in (CASES / "modal-data.csv").read_text().splitlines()
             if not ln.startswith("#")]
    assert lines[1].startswith("frequency_hz,")
    freq = np.array(lines[1].split(",")[1:], dtype=float)
    raw = np.array([ln.split(",") for ln in lines[2:]], dtype=float)
    x = np.linspace(0.0, 25.0, 101)
    np.testing.assert_array_equal(raw[:, 0], x)
    np.testing.assert_allclose(raw[:, 1:].T, gw.shapes(x)[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(freq, gw.modes.freq, rtol=1e-15)
    # read back: normalised so that the spline's (1/L) integral phi^2 = 1 (the sampled
    # sines' spline norm is 1 to within its interpolation error, < NORM_TOL)
    mg = load_modal_data(CASES / "modal-data.csv", span_length=25.0, mass_per_length=1820.0)
    np.testing.assert_allclose(np.array(mg.sample_shapes), gw.shapes(x)[0], rtol=0,
                               atol=1e-3)


def test_case_file_with_sampled_modes_reproduces_the_built_in_steady_run():
    # data/cases/modal-data.toml: the default case's vehicle on the sampled sine modes of
    # its own span (101 points, h = 0.25 m: finer than test_modal_data's 41, same bound 1e-6)
    case = load_case(CASES / "modal-data.toml")
    ref_case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=8)
    gw = case.guideway
    assert type(gw).__name__ == "ModalGuideway" and gw.n_modes == 10
    assert gw.modal_damping == (0.03,) * 10  # the preset's ratio (the file has no row)
    assert gw.bending_stiffness == ref_case.guideway.bending_stiffness
    ref = ms.simulate(ref_case, speed=100.0)
    res = ms.simulate(case, speed=100.0)
    assert res.dt == ref.dt and res.units_simulated == ref.units_simulated
    np.testing.assert_allclose(res.max_deflection, ref.max_deflection, rtol=1e-6, atol=0)


def _write(tmp_path, nx=41, name="deck.csv", scale=1.0, **kw):
    x, phi, _ = _sampled(nx)
    return write_modal_csv(tmp_path / name, x, scale * phi, GW.modes.freq, **kw)


CASE_TEXT = """preset = "cai-chen-corrected"
[guideway]
n_modes = 6
"""


def test_relative_path_options_and_damping_precedence(tmp_path):
    sub = tmp_path / "cases"
    sub.mkdir()
    _write(sub, damping=0.02)
    p = sub / "c.toml"
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.csv"\n')
    gw = load_case(p).guideway  # relative to the case file, not to the working directory
    assert gw.source == str(sub / "deck.csv") and gw.modal_damping == (0.02,) * 6
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.csv"\n'
                 'damping_ratio = 0.05\n')
    assert load_case(p).guideway.modal_damping == (0.05,) * 6  # the table's over the file's
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.csv"\n'
                 'damping_table = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06]\n')
    assert load_case(p).guideway.modal_damping == (0.01, 0.02, 0.03, 0.04, 0.05, 0.06)
    # without a preset: span_length and mass_per_length required, EI optional (default:
    # the uniform span with the same first frequency, modal_data.py)
    p.write_text('[vehicle]\ncar_body_mass = 45700.0\nmagnet_mass = 1016.0\n'
                 'primary_stiffness = 1.45e6\nprimary_damping = 3.45e4\n'
                 'secondary_stiffness = 2.26e5\nsecondary_damping = 2.15e4\n'
                 '[guideway]\nmodal_data = "deck.csv"\nspan_length = 25.0\n'
                 'mass_per_length = 1820.0\n')
    gw = load_case(p).guideway
    assert gw.bending_stiffness == pytest.approx(7.16e9, rel=1e-12)
    # an NPZ of mass-normalised shapes (a finite-element eigensolver's Phi^T M Phi = I)
    x, phi, mg = _sampled(41)
    np.savez(sub / "deck.npz", x=x, shapes=phi / np.sqrt(1820.0 * 25.0),
             frequencies=GW.modes.freq)
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.npz"\n'
                 'normalisation = "mass"\n')
    gw = load_case(p).guideway
    assert gw.normalisation == "mass" and gw.modal_damping == (0.03,) * 6
    np.testing.assert_allclose(np.array(gw.sample_shapes), np.array(mg.sample_shapes),
                               rtol=0, atol=1e-12)  # the same shapes, scaled by sqrt(m L)


def test_case_to_toml_and_result_file_round_trips(tmp_path):
    _write(tmp_path)
    p = tmp_path / "c.toml"
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.csv"\n'
                 'damping_ratio = 0.04\n')
    case = load_case(p)
    text = case_to_toml(case)
    back = case_from_dict(tomllib.loads(text))
    assert back == case and back.guideway.source_sha256 == case.guideway.source_sha256
    res = ms.simulate(case, speed=100.0)
    ms.io.save(res, tmp_path / "r.nc")
    (tmp_path / "deck.csv").unlink()  # the result file is self-contained
    loaded = ms.io.load(tmp_path / "r.nc")
    assert loaded == res and loaded.case == case
    np.testing.assert_array_equal(np.array(loaded.case.guideway.sample_shapes),
                                  np.array(case.guideway.sample_shapes))
    sw = ms.sweep(case, speed=[80.0, 100.0])  # a sweep's file likewise
    ms.io.save(sw, tmp_path / "s.nc")
    assert ms.io.load(tmp_path / "s.nc").case == case
    # the case written, run again from its file: the same run
    _write(tmp_path)
    (tmp_path / "again.toml").write_text(text)
    assert ms.simulate(load_case(tmp_path / "again.toml"), speed=100.0) == res


def test_changed_data_file_is_refused_by_its_sha256(tmp_path):
    _write(tmp_path)
    p = tmp_path / "c.toml"
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.csv"\n')
    text = case_to_toml(load_case(p))
    _write(tmp_path, nx=43)  # the file changed after the case was written
    (tmp_path / "w.toml").write_text(text)
    with pytest.raises(ParameterError, match=r"guideway\.modal_data=.*deck\.csv.*SHA-256"):
        load_case(tmp_path / "w.toml")


def test_passage_units_mix_built_in_and_modal_data(tmp_path):
    case, via, prof = load_passage(CASES / "modal-viaduct.toml")
    kinds = [type(g).__name__ for g in via.units]
    assert kinds == ["Guideway", "ModalGuideway", "Guideway", "ModalGuideway"]
    assert via.units[1].modal_damping == (0.03,) * 10  # the case's ratio
    assert via.units[3].modal_damping == (0.02,) * 10  # the entry's
    assert prof.kind == "accelerating"
    # an entry of a modal case without modal_data inherits the data (and the normalisation
    # they were read with: shapes of any scale here), with its own options
    _write(tmp_path, scale=3.0)
    p = tmp_path / "v.toml"
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "deck.csv"\n'
                 'normalisation = "any"\n'
                 '[passage]\n[[passage.units]]\ncount = 2\n[[passage.units]]\n'
                 'damping_ratio = 0.01\n')
    case, via, _ = load_passage(p)
    assert via.units[0] is case.guideway and via.units[1] is case.guideway
    assert via.units[2].modal_damping == (0.01,) * 6
    assert via.units[2].sample_shapes == case.guideway.sample_shapes


# ------------------------------------------------------------------ the CLI
def invoke(args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_cli_runs_modal_data_steady_and_passage(tmp_path):
    src = tmp_path / "cases"
    shutil.copytree(str(CASES), src)
    r = invoke(["run", src / "modal-data.toml", "--speed", "100", "--json", "--no-plot",
                "--out", tmp_path / "out"])
    assert r.exit_code == 0, r.output
    loaded = ms.io.load(tmp_path / "out" / "result.nc")
    assert type(loaded.case.guideway).__name__ == "ModalGuideway"
    r = invoke(["run", src / "modal-viaduct.toml", "--passage", "--json"])
    assert r.exit_code == 0, r.output
    r = invoke(["run", src / "modal-data.toml", "--speed", "100", "--modes", "4"])
    assert r.exit_code != 0 and r.output.startswith("error: --modes=4")


BAD_FILES = [
    ("missing.csv", None, r"guideway\.modal_data=.*missing\.csv.*existing"),
    ("cols.csv", "x_m,mode1\nfrequency_hz,5.0\n0.0,0.0\n1.0,0.1,0.2\n",
     r"guideway\.modal_data=.*cols\.csv.*same number of columns"),
    ("head.csv", "x_m,mode1\n0.0,0.0\n", r"guideway\.modal_data=.*head\.csv.*frequency_hz"),
    ("text.csv", "x_m,mode1\nfrequency_hz,five\n0.0,0.0\n1.0,0.0\n",
     r"guideway\.modal_data=.*text\.csv.*numbers"),
    ("bin.csv", b"\xff\xfe\x00", r"guideway\.modal_data=.*bin\.csv.*UTF-8"),
    ("modes.npz", "not an npz", r"guideway\.modal_data=.*modes\.npz.*NPZ"),
]


@pytest.mark.parametrize(("name", "content", "words"), BAD_FILES)
def test_bad_data_file_is_one_error_line_naming_key_and_file(tmp_path, name, content, words):
    if isinstance(content, str):
        (tmp_path / name).write_text(content)
    elif content is not None:
        (tmp_path / name).write_bytes(content)
    p = tmp_path / "c.toml"
    p.write_text(f'preset = "cai-chen-corrected"\n[guideway]\nmodal_data = "{name}"\n')
    r = invoke(["run", p, "--speed", "100"])
    lines = r.output.strip().splitlines()
    assert r.exit_code != 0 and len(lines) == 1 and lines[0].startswith("error: "), r.output
    import re

    assert re.search(words, lines[0]), lines[0]


BAD_KEYS = [
    # shapes 3x the stated unit normalisation
    ('modal_data = "deck.csv"\nnormalisation = "mass"\n',
     r"guideway\.modal_data=.*deck\.csv.*normalised as stated"),
    ('modal_data = "deck.csv"\nn_modes = 3\n', r"guideway\.n_modes=3.*no value with modal_data"),
    ('normalisation = "unit"\n', r"guideway\.normalisation=.*without modal_data"),
    ('modal_data = "deck.csv"\nnormalisation = "units"\n',
     r"guideway\.normalisation=.*did you mean 'unit'"),
    ('modal_data = "deck.csv"\ndamping_table = [0.1, 0.2]\n',
     r"guideway\.damping_table=.*one per mode \(6\)"),
    ('modal_data = "deck.csv"\ndamping_ratio = 0.1\ndamping_table = [0.1]\n',
     r"guideway\.damping_table=.*one of the two"),
    ('modal_data = "deck.csv"\nspan_length = 30.0\n',
     r"guideway\.modal_data=.*deck\.csv.*unit length 30"),
    ("modal_data = 3\n", r"guideway\.modal_data=3.*a path"),
]


@pytest.mark.parametrize(("table", "words"), BAD_KEYS)
def test_bad_modal_keys_are_one_error_line(tmp_path, table, words):
    _write(tmp_path)
    p = tmp_path / "c.toml"
    p.write_text('preset = "cai-chen-corrected"\n[guideway]\n' + table)
    r = invoke(["run", p, "--speed", "100"])
    lines = r.output.strip().splitlines()
    assert r.exit_code != 0 and len(lines) == 1 and lines[0].startswith("error: "), r.output
    import re

    assert re.search(words, lines[0]), lines[0]


def test_bad_passage_entry_names_the_entry(tmp_path):
    _write(tmp_path)
    p = tmp_path / "v.toml"
    p.write_text('preset = "cai-chen-corrected"\n[passage]\n[[passage.units]]\n'
                 '[[passage.units]]\nmodal_data = "nothere.csv"\n')
    r = invoke(["run", p, "--passage", "--speed", "100"])
    lines = r.output.strip().splitlines()
    assert r.exit_code != 0 and len(lines) == 1, r.output
    assert "passage.units[1].modal_data=" in lines[0] and "nothere.csv" in lines[0]


def test_modal_guideway_from_arrays_is_not_written_to_a_case_file(tmp_path):
    # built from arrays, it has no file a case file could name: refused (not written wrong)
    _, _, mg = _sampled(41)
    case = dataclasses.replace(CASE, guideway=mg)
    with pytest.raises(ParameterError, match=r"^guideway=<ModalGuideway>.*read from a file"):
        case_to_toml(case)


def test_accelerating_motion_over_a_series_of_modal_units_matches_the_built_in():
    # extension point 4 (x0 + v0 t + a t^2 / 2) on the series of identical units: the scalar
    # core evaluates the splines in place (_shapes_direct); 0.4 s from 60 m/s at 2 m/s^2
    # from the unit's start, the same steps on both: the modal histories within the
    # spline's 1e-6 and converging at order >= 3 (first mode), as above
    from maglevsim.solver import System, advance_chunk, slots_needed

    def run(case):
        sy = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
        nv, nm = case.vehicle.n_dof, case.guideway.n_modes
        y = np.ascontiguousarray(case.vehicle.static_equilibrium(), dtype=float)
        q = np.zeros((sy.n_slots, nm))
        h, done = advance_chunk(sy, "coupled", 4000, 1e-4, 0.0, 60.0, y, np.zeros(nv), q,
                                np.zeros_like(q), accel=2.0)
        assert done == 4000
        return h

    ref = run(CASE)
    errs = []
    for nx in (41, 81, 161):
        _, _, mg = _sampled(nx)
        h = run(dataclasses.replace(CASE, guideway=mg))
        assert np.abs(h.q - ref.q).max() <= 1e-6 * np.abs(ref.q).max()
        errs.append(np.abs(h.q[:, :, 0] - ref.q[:, :, 0]).max() / np.abs(ref.q[:, :, 0]).max())
    assert np.all(_orders(errs) >= 3.0), errs


def test_study_resolves_modal_data_from_the_study_and_case_files(tmp_path, monkeypatch):
    """A study's base case names its modal data relative to the file that holds it (the study
    file for an inline [case], the case file for case = "path"), not the working directory."""
    from maglevsim.study import cases, load_study

    data = resources.files("maglevsim").joinpath("data", "cases", "modal-data.csv")
    (tmp_path / "sub").mkdir()
    shutil.copyfile(str(data), tmp_path / "sub" / "modes.csv")
    inline = tmp_path / "sub" / "inline.toml"
    inline.write_text('[case]\npreset = "cai-chen-corrected"\n[case.guideway]\n'
                      'modal_data = "modes.csv"\n[axes]\nspeed = [50.0, 60.0]\n')
    (tmp_path / "sub" / "case.toml").write_text('preset = "cai-chen-corrected"\n'
                                                '[guideway]\nmodal_data = "modes.csv"\n')
    by_path = tmp_path / "by_path.toml"
    by_path.write_text('case = "sub/case.toml"\n[axes]\nspeed = [50.0]\n')
    monkeypatch.chdir(tmp_path.parent)  # neither file's directory
    for f in (inline, by_path):
        pts = cases(load_study(f))
        assert all(isinstance(p[0].guideway, ModalGuideway) for p in pts)
        assert pts[0][0].guideway.source.endswith("modes.csv")


def test_passage_sweep_reads_modal_units_relative_to_the_case_file(tmp_path, monkeypatch):
    """``sweep CASE.toml`` over a viaduct with a modal-data unit finds the data file beside
    the case file, from any working directory (as ``run`` does); the sweep's point equals
    ``simulate_passage`` of the same viaduct read by ``load_passage``."""
    from maglevsim.batch.passage_sweep import passage_metrics
    from maglevsim.runs.passage import simulate_passage

    data = resources.files("maglevsim").joinpath("data", "cases", "modal-data.csv")
    (tmp_path / "sub").mkdir()
    shutil.copyfile(str(data), tmp_path / "sub" / "modal-data.csv")
    f = tmp_path / "sub" / "v.toml"
    f.write_text('preset = "cai-chen-corrected"\n[preset_options]\nn_cars = 1\nn_magnets = 2\n'
                 '[passage]\napproach = 5.0\nexit = 5.0\n[[passage.units]]\n'
                 'modal_data = "modal-data.csv"\n')
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    out = tmp_path / "ps.nc"
    r = CliRunner().invoke(cli, ["sweep", str(f), "--speed", "80:80:1", "--out", str(out)])
    assert r.exit_code == 0, r.output
    case, via, _ = load_passage(f)
    ref = passage_metrics(simulate_passage(case, via, 80.0))
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert float(ds["max_deflection"][0]) == ref["max_deflection"]
