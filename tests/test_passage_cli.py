"""The [passage] case-file table and ``maglevsim run --passage`` (issue 11)."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.config.passage import load_passage
from maglevsim.errors import ParameterError

BASE = """preset = "cai-chen"
[guideway]
n_modes = 2
[passage]
approach = 5.0
exit = 2.0
"""


def _file(tmp_path, text):
    p = tmp_path / "case.toml"
    p.write_text(text)
    return p


def invoke(args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_case_file_units_and_profile(tmp_path):
    """The issue's example sequence: 5 x 25 m, a 2 x 30 m two-span unit, 3 x 24.768 m."""
    p = _file(tmp_path, BASE + """
[[passage.units]]
count = 5
[[passage.units]]
span_type = "two-span"
span_length = 30.0
start = 125.0
[[passage.units]]
count = 3
span_length = 24.768
[passage.speed]
kind = "t-table"
t = [0.0, 1.0]
v = [80.0, 90.0]
""")
    case, via, prof = load_passage(p)
    assert via.n_units == 9 and via.approach == 5.0 and via.exit == 2.0
    assert np.allclose(via.bounds, [0, 25, 50, 75, 100, 125, 185, 209.768, 234.536, 259.304])
    assert via.units[5].span_type == "two-span" and via.units[5].n_modes == 2
    assert via.units[0].bending_stiffness == case.guideway.bending_stiffness
    assert prof.kind == "t-table" and prof.v == (80.0, 90.0)


@pytest.mark.parametrize("units, name, words", [
    ('[[passage.units]]\ncount = 2\n[[passage.units]]\nstart = 51.0\n',
     "passage.units[1].start", "units must connect"),
    ('[[passage.units]]\n[[passage.units]]\nspan_length = 0.0\n',
     "passage.units[1].span_length", "> 0"),
    ('[[passage.units]]\nspan_lenght = 20.0\n', "passage.units[0].span_lenght",
     "did you mean 'span_length'"),
    ('[[passage.units]]\n[passage.speed]\nkind = "x-table"\nx = [0.0, 5.0, 5.0]\n'
     'v = [1.0, 2.0, 3.0]\n', "passage.speed.x[2]", "increasing in x"),
    ('[[passage.units]]\n[passage.speed]\nkind = "t-table"\nt = [0.0, 5.0]\n'
     'v = [1.0, -2.0]\n', "passage.speed.v[1]", ">= 0"),
    ('[passage.speed]\nkind = "constant"\nspeed = 3.0\n', "passage.units", "non-empty"),
])
def test_case_file_bad_input(tmp_path, units, name, words):
    p = _file(tmp_path, BASE + units)
    with pytest.raises(ParameterError) as info:
        load_passage(p)
    assert info.value.name == name and words in str(info.value), str(info.value)
    res = invoke(["run", p, "--speed", "50"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines() if res.stderr else res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and name in lines[0]


def test_run_passage_json_and_out(tmp_path):
    p = _file(tmp_path, BASE + "[[passage.units]]\ncount = 2\n")
    res = invoke(["run", p, "--speed", "60", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["summary"]["units"] == 2 and len(doc["units"]) == 2
    # the same numbers as the library
    case, via, _ = load_passage(p)
    lib = ms.simulate_passage(case, via, 60.0)
    assert doc["units"][1]["max_deflection"] == lib.units[1].max_deflection[0]
    out = tmp_path / "out"
    res = invoke(["run", p, "--passage", "--speed", "60", "--out", out])
    assert res.exit_code == 0, res.output
    assert "max |w| / y_m" in res.stdout
    import xarray as xr

    with xr.open_dataset(out / "passage.nc", engine="h5netcdf") as ds:
        assert ds["max_deflection"].shape == (2, 1)
        assert float(ds["max_deflection"][1, 0]) == lib.units[1].max_deflection[0]
        assert np.array_equal(ds["unit1_modal"].values, lib.units[1].unit_modal)
    assert (out / "peaks.csv").read_text().splitlines()[0].startswith("unit,start_m")


@pytest.mark.parametrize("args, name", [
    (["--speed", "50", "--speed-ratio", "0.2"], "--speed-ratio"),
    ([], "--speed"),
])
def test_run_passage_speed_options(tmp_path, args, name):
    p = _file(tmp_path, BASE + "[[passage.units]]\n")
    res = invoke(["run", p, *args])
    assert res.exit_code == 2 and res.stderr.startswith(f"error: {name}")


def test_passage_flag_needs_a_table(tmp_path):
    p = _file(tmp_path, 'preset = "cai-chen"\n')
    res = invoke(["run", p, "--passage", "--speed", "50"])
    assert res.exit_code == 2 and "[passage] table" in res.stderr


def test_shipped_example_case_runs():
    """``data/cases/viaduct.toml``: the issue's sequence of units, braking."""
    path = resources.files("maglevsim") / "data" / "cases" / "viaduct.toml"
    case, via, prof = load_passage(path)
    assert via.n_units == 9 and prof.varies
    res = invoke(["run", path, "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["summary"]["speed_max"] == 120.0 and doc["summary"]["speed_min"] < 120.0


def test_steady_state_refuses_a_varying_speed():
    case = ms.presets.cai_chen(n_modes=2)
    with pytest.raises(ParameterError, match="undefined when the speed varies"):
        ms.simulate(case, speed=ms.SpeedProfile.accelerating(50.0, 1.0))
    a = ms.simulate(case, speed=ms.SpeedProfile.constant(50.0))
    assert a == ms.simulate(case, speed=50.0)
