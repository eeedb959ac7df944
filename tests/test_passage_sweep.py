"""Speed sweeps and design studies of single passages (``maglevsim.batch.passage_sweep``, issue 11).

Each test names its independent reference and why its tolerance is what it is. The cases are
small on purpose (1 car x 1-2 magnets, 2 modes per unit, 2 units, a few speeds).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import maglevsim as ms
from maglevsim import study
from maglevsim.batch import passage_sweep as psw
from maglevsim.cli import cli
from maglevsim.config.case import case_from_dict
from maglevsim.config.passage import passage_from_dict
from maglevsim.errors import BudgetExceeded, ParameterError
from maglevsim.model.viaduct import Viaduct
from maglevsim.runs.passage import simulate_passage

CASE = """preset = "cai-chen"

[preset_options]
n_cars = 1
n_magnets = 2

[guideway]
n_modes = 2

[passage]
approach = 5.0
exit = 5.0

[[passage.units]]
count = 1

[[passage.units]]
span_length = 20.0
"""

SPEEDS = [40.0, 60.0]


def _case():
    case = ms.presets.cai_chen(n_modes=2, n_cars=1, n_magnets=2)
    g = case.guideway
    return case, Viaduct((g, dataclasses.replace(g, span_length=20.0)), approach=5.0, exit=5.0)


def _file(tmp_path, text=CASE, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ------------------------------------------------------------------ a point is the passage
def test_sweep_point_is_simulate_passage_bit_for_bit_serial_and_two_processes():
    """Reference: ``simulate_passage`` + ``passage_metrics`` at each speed, run by hand.
    Tolerance: none (bit for bit: the same compiled code on the same data, in this process
    or in a spawned worker)."""
    case, via = _case()
    serial = psw.sweep_passage(case, via, SPEEDS)
    for i, v in enumerate(SPEEDS):
        ref = psw.passage_metrics(simulate_passage(case, via, v))
        assert list(ref) == serial.names
        for name, value in ref.items():
            assert serial.values[name][i] == value, name
    par = psw.sweep_passage(case, via, SPEEDS, workers=2)
    assert par == serial


def test_dask_is_bit_identical_to_serial():
    """Reference: the serial sweep (bit for bit: the same work function on the same data)."""
    distributed = pytest.importorskip("dask.distributed")
    case, via = _case()
    serial = psw.sweep_passage(case, via, SPEEDS)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        by_dask = psw.sweep_passage(case, via, SPEEDS, scheduler="dask",
                                    address=cluster.scheduler_address)
    assert by_dask == serial


def test_metrics_are_the_passage_result_peaks():
    """Reference: the PassageResult's own per-unit peaks and summary (the metrics must be
    those numbers, not a recomputation that could differ). Tolerance: none."""
    case, via = _case()
    res = simulate_passage(case, via, 60.0)
    m = psw.passage_metrics(res)
    s = res.summary()
    assert m["max_deflection"] == s["max_deflection"]
    assert m["max_deflection_unit"] == s["max_deflection_unit"]
    u = res.units[s["max_deflection_unit"]]
    assert m["max_deflection_ratio"] == s["max_deflection"] / u.static_deflection
    for r in res.units:
        assert m[f"unit{r.index}_max_deflection"] == r.max_deflection.max()
    assert m["max_car_acceleration"] == s["max_car_acceleration"]
    assert all(np.isfinite(v) for v in m.values())


def test_comfort_over_the_passage_is_the_record_rms():
    """Reference: the r.m.s. (mean removed) of the raw, non-uniformly sampled car-body
    acceleration by the trapezoidal rule over the same record, with no resampling and no
    FFT (Parseval: the rectangular-window PSD of the whole record integrates to its mean
    square). Tolerance 5e-3 relative: the resampled record's end-point weights differ from
    the trapezoid's by O(dt / T) = 1.6e-3 here (measured 1.0e-3)."""
    case, via = _case()
    res = simulate_passage(case, via, 60.0)
    m = psw.passage_metrics(res)
    a, t = res.car_acceleration()[0], res.time
    mean = np.trapezoid(a, t) / t[-1]
    rms = np.sqrt(np.trapezoid((a - mean) ** 2, t) / t[-1])
    assert m["rms_car_acceleration"] == pytest.approx(rms, rel=5e-3)
    assert 0.0 < m["a_w"] and 0.0 < m["sperling_wz"]


def test_slow_speed_limit_of_each_unit_is_its_static_deflection_ratio():
    """Reference: the static midspan deflection of a simply supported span under a point
    load W at midspan, with the 2 modes kept: mode 1 only (mode 2 vanishes at midspan),
    ``2 W L^3 / (pi^4 EI)``, i.e. ``96 / pi^4 = 0.98555 y_m`` for any L and EI (each unit's
    own y_m). As v -> 0 the dynamic part vanishes (like (v / v_c)^2 and the vehicle's slow
    bounce). Tolerance: 1e-4 at 0.5 m/s (v / v_c = 0.002; measured 1.6e-5 and 1.8e-5), and
    the deviation at 0.5 m/s below that at 4 m/s (measured 5.8e-4 for unit 0)."""
    case = ms.presets.cai_chen(n_modes=2, n_cars=1, n_magnets=1)
    g = case.guideway
    via = Viaduct((g, dataclasses.replace(g, span_length=20.0, bending_stiffness=5e9)),
                  approach=2.0, exit=2.0)
    ps = psw.sweep_passage(case, via, [4.0, 0.5])
    ref = 96.0 / np.pi**4
    for k in (0, 1):
        dev = np.abs(ps.metric(f"unit{k}_max_deflection_ratio") - ref)
        assert dev[1] < 1e-4, (k, dev)
    assert np.abs(ps.metric("unit0_max_deflection_ratio")[1] - ref) < np.abs(
        ps.metric("unit0_max_deflection_ratio")[0] - ref)


# ------------------------------------------------------------------ checkpoints, files
def test_checkpoints_resume_without_recomputing(tmp_path, monkeypatch):
    """Reference: the first sweep's results (bit for bit) and a count of the passages run:
    a rerun with the same directory runs none, a rerun with one more speed runs one."""
    case, via = _case()
    first = psw.sweep_passage(case, via, SPEEDS, checkpoint=tmp_path / "ck")
    assert len(list((tmp_path / "ck").glob("point-*.json"))) == 2
    import maglevsim.runs.passage as passage

    calls = []
    real = passage.simulate_passage

    def counting(*args, **kw):
        calls.append(args[2])
        return real(*args, **kw)

    monkeypatch.setattr(passage, "simulate_passage", counting)
    seen = []
    again = psw.sweep_passage(case, via, SPEEDS, checkpoint=tmp_path / "ck",
                              progress=lambda done, total: seen.append((done, total)))
    assert calls == [] and again == first
    assert seen == [(2, 2)]  # all found in the checkpoint: reported once, at the start
    more = psw.sweep_passage(case, via, [*SPEEDS, 50.0], checkpoint=tmp_path / "ck")
    assert calls == [50.0]
    for name in first.names:
        assert np.array_equal(more.values[name][:2], first.values[name])
    # a damaged file is not trusted: its point is recomputed, with one warning
    import json

    from maglevsim.batch.sweep import CheckpointWarning

    path = sorted((tmp_path / "ck").glob("point-*.json"))[0]
    doc = json.loads(path.read_text())
    doc["metrics"]["max_deflection"] *= 2.0  # edited: the checksum no longer matches
    path.write_text(json.dumps(doc))
    calls.clear()
    with pytest.warns(CheckpointWarning, match="checksum does not match"):
        fixed = psw.sweep_passage(case, via, [*SPEEDS, 50.0], checkpoint=tmp_path / "ck")
    assert len(calls) == 1 and fixed == more


def test_netcdf_csv_and_dataframe_round_trip(tmp_path):
    """Reference: the sweep itself (netCDF float64 and repr'd CSV floats are exact)."""
    case, via = _case()
    ps = psw.sweep_passage(case, via, SPEEDS)
    assert psw.load(psw.save(ps, tmp_path / "ps.nc")) == ps
    ds = xr.open_dataset(tmp_path / "ps.nc")
    assert ds["max_deflection"].attrs["units"] == "m"
    assert ds["unit1_max_deflection_ratio"].attrs["long_name"].startswith("peak |deflection|")
    df = ps.to_dataframe()
    assert list(df.index) == SPEEDS and df["a_w"].tolist() == ps.values["a_w"].tolist()
    rows = [line.split(",") for line in ps.to_csv().splitlines()]
    assert rows[0][0] == "speed_m_s" and "max_deflection_m" in rows[0]
    col = rows[0].index("max_deflection_ratio")
    assert [float(r[col]) for r in rows[1:]] == ps.values["max_deflection_ratio"].tolist()


# ------------------------------------------------------------------ studies
def _study_doc(axes):
    base = _toml(CASE)
    return {"name": "t", "case": base, "axes": axes}


def _toml(text):
    import tomllib

    return tomllib.loads(text)


def test_study_over_a_unit_span_length_is_the_case_run_by_hand():
    """Reference: the case file with ``passage.units[1].span_length`` edited by hand, its
    viaduct built by ``passage_from_dict`` and run by ``simulate_passage``. Tolerance: none
    (bit for bit)."""
    spans, speeds = [20.0, 22.0], [50.0]
    ds = study.run(study.parse(_study_doc({"passage.units.1.span_length": spans,
                                           "speed": speeds})))
    assert ds.attrs["study_kind"] == "passage"
    assert ds["max_deflection"].dims == ("passage.units.1.span_length", "speed")
    for i, span in enumerate(spans):
        d = _toml(CASE)
        d["passage"]["units"][1]["span_length"] = span
        case = case_from_dict(copy.deepcopy(d))
        via, _ = passage_from_dict(d["passage"], case.guideway)
        assert via.units[1].span_length == span and via.units[0].span_length == 25.0
        ref = psw.passage_metrics(simulate_passage(case, via, speeds[0]))
        for name, value in ref.items():
            assert ds[name].values[i, 0] == value, name


@pytest.mark.parametrize("axes, match", [
    ({"passage.units.2.span_length": [20.0]}, r"axes\.passage\.units\.2\.span_length.*"
     r"entry index 0\.\.1"),
    ({"passage.units.0.spn_length": [20.0]}, r"'spn_length' does not exist \(did you mean "
     r"'span_length'"),
    ({"passage.bogus": [1.0]}, r"axes\.passage\.bogus.*passage\.approach, passage\.exit"),
    ({"passage.units.0.span_length": [-1.0]}, r"span_length\[0\]=-1\.0"),
    ({"passage.speed.speed": [1.0]}, r"the axis speed"),
])
def test_bad_passage_addresses_are_one_line(axes, match):
    """Reference: the error's message (one line, naming the address and what is allowed)."""
    with pytest.raises(ParameterError, match=match) as info:
        study.parse(_study_doc({**axes, "speed": [40.0]}))
    assert "\n" not in str(info.value)


def test_passage_study_refusals():
    """A speed ratio, a varying profile, limits: one line each, before any run."""
    with pytest.raises(ParameterError, match="axes.speed_ratio"):
        study.parse(_study_doc({"speed_ratio": [0.2]}))
    doc = _study_doc({"speed": [40.0]})
    doc["case"]["passage"]["speed"] = {"kind": "accelerating", "speed": 50.0, "accel": -1.0}
    with pytest.raises(ParameterError, match=r"passage\.speed\.kind='accelerating'"):
        study.parse(doc)
    doc = _study_doc({"speed": [40.0]})
    doc["limits"] = {"deflection_limit": "L/800"}
    with pytest.raises(ParameterError, match=r"no \[limits\] in a \[passage\] study"):
        study.parse(doc)
    doc = {"case": {"preset": "cai-chen"}, "axes": {"passage.approach": [1.0],
                                                      "speed": [40.0]}}
    with pytest.raises(ParameterError, match="needs a \\[passage\\] table"):
        study.parse(doc)


# ------------------------------------------------------------------ budget
def test_budget_refuses_before_any_run(monkeypatch):
    """Reference: ``passage_plan``'s step count of each point (the same numbers the run
    would be refused with one at a time): a budget just below their sum refuses the sweep
    naming max_steps; a budget below one point's refuses naming that point's speed."""
    case, via = _case()
    items = [(case, "coupled", v, via) for v in SPEEDS]
    steps = [p.steps for p in psw.check_budget(items)]
    import maglevsim.runs.passage as passage

    monkeypatch.setattr(passage, "simulate_passage", None)  # nothing may run
    tight = case.with_solver(max_steps=sum(steps) - 1)
    with pytest.raises(BudgetExceeded, match=rf"max_steps.*{sum(steps)} steps in all"):
        psw.sweep_passage(tight, via, SPEEDS)
    tiny = case.with_solver(max_steps=min(steps) - 1)
    with pytest.raises(BudgetExceeded, match=r"max_steps.*\(at speed 40 m/s\)"):
        psw.sweep_passage(tiny, via, SPEEDS)
    small = case.with_solver(max_memory=1.5 * max(p.memory for p in psw.check_budget(items)))
    psw.check_budget([(small, "coupled", v, via) for v in SPEEDS], workers=1)
    with pytest.raises(BudgetExceeded, match=r"max_memory.*2 passages at a time"):
        psw.check_budget([(small, "coupled", v, via) for v in SPEEDS], workers=2)


# ------------------------------------------------------------------ CLI
def invoke(args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_cli_sweep_writes_netcdf_csv_and_plots(tmp_path):
    """Reference: the API's sweep of the same case file (bit for bit through the file)."""
    p = _file(tmp_path)
    out = tmp_path / "o" / "ps.nc"
    r = invoke(["sweep", p, "--speed", "40:60:2", "--out", out])
    assert r.exit_code == 0, r.output
    assert out.exists() and out.with_suffix(".csv").exists() and out.with_suffix(".png").exists()
    case, via = _case()
    api = psw.sweep_passage(case, via, SPEEDS)
    got = psw.load(out)
    for name in api.names:
        assert np.array_equal(got.values[name], api.values[name]), name
    r = invoke(["study", _study_file(tmp_path), "--out", tmp_path / "st.nc", "--plot",
                tmp_path / "st.png", "--metric", "car_acceleration"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "st.nc").exists() and (tmp_path / "st.png").exists()


def _study_file(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text('case = "case.toml"\n[axes]\n"passage.approach" = [5.0, 10.0]\n'
                 'speed = [40.0]\n')
    return p


def test_cli_one_line_refusals(tmp_path):
    """--speed-ratio and a varying [passage.speed] with --speed: one ``error:`` line, exit 2."""
    p = _file(tmp_path)
    r = invoke(["sweep", p, "--speed-ratio", "0.1:0.2:2", "--out", tmp_path / "x.nc"])
    assert r.exit_code == 2 and "--speed-ratio" in r.output
    assert len(r.output.strip().splitlines()) == 1
    q = _file(tmp_path, CASE + '\n[passage.speed]\nkind = "accelerating"\nspeed = 50.0\n'
              'accel = -1.0\n', "braking.toml")
    r = invoke(["sweep", q, "--speed", "40:60:2", "--out", tmp_path / "x.nc"])
    assert r.exit_code == 2 and "varying [passage.speed] profile" in r.output
    assert len(r.output.strip().splitlines()) == 1
    r = invoke(["study", _study_file(tmp_path), "--out", tmp_path / "s.nc", "--plot",
                tmp_path / "s.png", "--metric", "spectral_radius"])
    assert r.exit_code == 2 and "--metric" in r.output


def test_checkpoint_metrics_check():
    """A checkpoint whose checksum matches but whose metrics are incomplete or non-finite
    (written by other code) is not trusted."""
    good = {"max_deflection": 0.01, "max_deflection_ratio": 0.9, "max_car_acceleration": 0.1,
            "a_w": 0.01}
    assert psw._check(good) is None
    assert "missing" in psw._check({k: v for k, v in good.items() if k != "a_w"})
    assert "finite" in psw._check({**good, "a_w": float("nan")})
    assert "finite" in psw._check({**good, "a_w": "0.01"})
