"""EMS cases through files and the command line: the ``[ems]`` table, the shipped case file,
``maglevsim run`` at speed and ``--hover``, netCDF round trips, one-line errors.

The numbers printed are those of the library's drivers (checked against independent
references in ``tests/test_ems.py``); here they are compared with the library's own result
of the same run, exactly (same code path, same bits).
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from importlib import resources

import numpy as np
import pytest
from click.testing import CliRunner

from maglevsim import io
from maglevsim.cli import cli
from maglevsim.config import case as config
from maglevsim.config import tables as config_tables
from maglevsim.ems import GapController
from maglevsim.errors import ParameterError
from maglevsim.model.ems_presets import ems_preset
from maglevsim.runs.ems import hover, transit

CASE = resources.files("maglevsim").joinpath("data", "cases", "ems-two-point.toml")


def invoke(args):
    res = CliRunner().invoke(cli, [str(a) for a in args])
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    return res


def _short_case(tmp_path, **ems):
    """The shipped case file with [ems] entries changed (a shorter hover for the tests)."""
    doc = tomllib.loads(CASE.read_text())
    doc["ems"].update(ems)
    text = CASE.read_text().split("[ems]")[0] + "[ems]\n" + "".join(
        f"{k} = {config_tables._toml_value(v)}\n" for k, v in doc["ems"].items()
        if not isinstance(v, dict))
    for sub in ("magnet", "controller"):
        text += f"\n[ems.{sub}]\n" + "".join(
            f"{k} = {config_tables._toml_value(v)}\n" for k, v in doc["ems"][sub].items())
    path = tmp_path / "ems.toml"
    path.write_text(text)
    return path


def test_shipped_case_is_the_preset():
    # every number of the case file traces to the preset file's sources
    assert config.load_case(CASE) == ems_preset("ems-two-point").case()


@pytest.mark.parametrize("controller", [
    None,
    GapController(law="pid", kp=5500.0, kd=50.0, ki=2000.0, derivative_filter=1e-3,
                  current_lag=2e-3, rate="absolute", anti_windup=False),
])
def test_case_file_round_trip(controller):
    case = ems_preset("ems-two-point").case()
    if controller is not None:
        case = dataclasses.replace(case, ems=dataclasses.replace(case.ems,
                                                                 controller=controller))
    assert config.case_from_dict(tomllib.loads(config.case_to_toml(case))) == case


@pytest.mark.parametrize("edit, name", [
    (lambda d: d["ems"]["magnet"].update(turns=0), "ems.magnet.turns"),
    (lambda d: d["ems"]["magnet"].update(turns=270.5), "ems.magnet.turns"),
    (lambda d: d["ems"]["magnet"].pop("pole_area"), "ems.magnet.pole_area"),
    (lambda d: d["ems"]["controller"].update(kpp=1.0), "ems.controller.kpp"),
    (lambda d: d["ems"]["controller"].update(kp=-1.0), "ems.controller.kp"),
    (lambda d: d["ems"].pop("controller"), "ems.controller"),
    (lambda d: d["ems"].update(duration=0.0), "ems.duration"),
    (lambda d: d["ems"]["magnet"].update(nominal_gap=0.03), "ems.magnet.nominal_gap"),
])
def test_case_file_errors_name_the_entry(edit, name):
    doc = tomllib.loads(CASE.read_text())
    edit(doc)
    with pytest.raises(ParameterError) as exc:
        config.case_from_dict(doc)
    assert exc.value.name == name and "\n" not in str(exc.value)


def test_run_hover_json_is_the_library_result(tmp_path):
    path = _short_case(tmp_path, duration=0.2)
    res = invoke(["run", path, "--hover", "--json"])
    assert res.exit_code == 0, res.stderr
    got = json.loads(res.stdout)
    case = config.load_case(path)
    ref = hover(case, 14.4, 0.2, gap_error=1e-4).summary()
    assert got == json.loads(json.dumps(ref))
    assert got["status"] == "ok" and got["event_time"] is None


def test_run_at_speed_table_and_status_line(tmp_path):
    path = _short_case(tmp_path, n_units=1)
    res = invoke(["run", path, "--speed", "60", "--out", tmp_path / "out", "--no-stability"])
    assert res.exit_code == 0, res.stderr
    assert "status: ok" in res.stdout and "magnet1.2" in res.stdout
    back = io.load_ems(tmp_path / "out" / "result.nc")
    ref = transit(config.load_case(path), 60.0, 1, gap_error=1e-4)
    for name in ("time", "gap", "current", "voltage", "magnet_force", "modal"):
        assert np.array_equal(getattr(back, name), getattr(ref, name)), name
    assert back.case == ref.case and back.status == "ok"
    # the stability at speed (on by default; its number: tests/test_steady_stability.py)
    assert "stability: not computed: not requested" in res.stdout


def test_run_ends_on_loss_of_levitation_with_one_line(tmp_path):
    # 12 mm too low and 40 A at most: the magnets cannot pull up, levitation is lost
    doc_path = _short_case(tmp_path, gap_error=0.012, duration=1.0, stop_at_limits=False)
    text = doc_path.read_text().replace("current_max = 60.0", "current_max = 40.0")
    doc_path.write_text(text)
    res = invoke(["run", doc_path, "--hover"])
    assert res.exit_code == 0, res.stderr
    line = [s for s in res.stdout.splitlines() if s.startswith("status:")]
    assert len(line) == 1 and "loss_of_levitation" in line[0] and "magnet" in line[0]
    assert "t = " in line[0]


@pytest.mark.parametrize("args, text", [
    (["run", "--preset", "cai-chen", "--hover"], "--hover=True is not allowed"),
    (["run", CASE, "--hover", "--duration", "-1"], "--duration=-1.0 is not allowed"),
    (["run", CASE], "--speed=<missing>"),
])
def test_cli_errors_are_one_line(args, text):
    res = invoke(args)
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and text in res.stderr
    assert res.stderr.count("\n") == 1


def test_load_ems_refuses_other_files(tmp_path):
    import maglevsim as ms

    r = ms.simulate(ms.presets.cai_chen(n_modes=3), speed_ratio=0.3, coupling="uncoupled")
    io.save(r, tmp_path / "passive.nc")
    with pytest.raises(ParameterError, match="maglevsim_kind"):
        io.load_ems(tmp_path / "passive.nc")
