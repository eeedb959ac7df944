"""``stability = true`` in a study file: each point's spectral radius (stability_map.py)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from maglevsim import study
from maglevsim.errors import ParameterError

STUDY = """
name = "primary stiffness x speed"
stability = true
[case]
preset = "cai-chen-corrected"
guideway = { n_modes = 3 }
[axes]
"vehicle.primary_stiffness" = [1.45e6, 1.45e7]
speed = [40.0, 80.0]
"""


def test_study_stability_is_the_monodromy_of_each_point(tmp_path):
    # every point's spectral radius is monodromy() of its own case and speed (the same
    # computation, so equal to the bit), stable iff < 1, and the margin -ln(rho)/T_u
    from maglevsim.stability.monodromy import monodromy

    spec = study.parse(tomllib.loads(STUDY), text=STUDY)
    assert spec.stability
    ds = study.run(spec)
    for (case, coupling, speed), flat in zip(study.cases(spec), range(4), strict=True):
        ix = np.unravel_index(flat, (2, 2))
        m = monodromy(case, speed, coupling)
        rho = float(ds["spectral_radius"].values[ix])
        assert rho == m.spectral_radius
        assert int(ds["stable"].values[ix]) == int(rho < 1)
        assert float(ds["stability_margin"].values[ix]) == pytest.approx(
            -np.log(rho) / (case.guideway.unit_length / speed), rel=1e-12)
    path = study.save(ds, tmp_path / "s.nc")
    back = study.load(path)
    np.testing.assert_array_equal(back["spectral_radius"].values, ds["spectral_radius"].values)
    from maglevsim.plotting.study import plot_study

    ax = plot_study(back, "spectral_radius")
    assert ax.get_ylabel().startswith("spectral radius")
    ax = plot_study(back, "stability_margin", x="vehicle.primary_stiffness", y="speed")
    assert ax is not None


def test_stability_key_is_checked_and_metric_needs_it():
    doc = tomllib.loads(STUDY)
    doc["stability"] = "yes"
    with pytest.raises(ParameterError, match="stability='yes'"):
        study.parse(doc, check_cases=False)
    doc["stability"] = False
    spec = study.parse(doc)
    assert not spec.stability
    import xarray as xr

    from maglevsim.plotting.study import plot_study

    ds = xr.Dataset(attrs={"axes": "[]"})
    with pytest.raises(ParameterError, match="stability = true"):
        plot_study(ds, "spectral_radius")


def test_ems_gain_x_speed_study_is_the_monodromy_of_each_point(tmp_path):
    # a study of EMS cases (the shipped data/cases/ems-two-point.toml, [ems]) over the gap
    # gain and the speed: each point is monodromy() of its case (same numbers), the stable
    # flag is rho < 1, and the plain CLI runs it and writes the file and the map
    from dataclasses import replace
    from pathlib import Path

    from click.testing import CliRunner

    from maglevsim.cli import cli
    from maglevsim.ems import EmsSuspension
    from maglevsim.model.ems_presets import ems_preset
    from maglevsim.solver import ems as control
    from maglevsim.stability.monodromy import monodromy

    case_file = (Path(__file__).resolve().parents[1] / "src" / "maglevsim" / "data" / "cases"
                 / "ems-two-point.toml")
    text = (f'name = "kp x speed"\nstability = true\ncase = "{case_file}"\n[axes]\n'
            '"ems.controller.kp" = [4000.0, 16000.0]\nspeed = [40.0]\n'
            '"guideway.n_modes" = [2]\n')
    path = tmp_path / "s.toml"
    path.write_text(text)
    r = CliRunner().invoke(cli, ["study", str(path), "--out", str(tmp_path / "s.nc"),
                                 "--plot", str(tmp_path / "m.png"), "--metric",
                                 "spectral_radius"])
    assert r.exit_code == 0, r.output
    ds = study.load(tmp_path / "s.nc")
    p = ems_preset("ems-two-point", n_modes=2)
    for i, kp in enumerate([4000.0, 16000.0]):
        case = replace(p.case(), ems=EmsSuspension(p.magnet, replace(p.controller, kp=kp)))
        m = monodromy(case, 40.0, dt=control.default_step(case)[0])
        got = float(ds["spectral_radius"].values.ravel()[i])
        assert got == m.spectral_radius
        assert int(ds["stable"].values.ravel()[i]) == int(got < 1)
    assert list(ds["stable"].values.ravel()) == [1, 0]
    assert (tmp_path / "m.png").exists()
    # without stability = true an EMS study is refused (its runs would be the passive model's)
    path.write_text(text.replace("stability = true\n", ""))
    with pytest.raises(ParameterError, match="stability"):
        study.run(path)
